"""ros/lean_receive.py against rospy's own TCPROSTransport.receive_once (no master).

Two real TCPROSTransport objects of a subscription read the same bytes from
two socket pairs, one with rospy's receive_once and one with the lean one,
and must hand receive_loop the same messages call after call: whatever
way the stream is cut into sends, with bytes the handshake read ahead,
with a queue_size that drops all but the newest, a latched connection, a
message larger than the buffer, typed and AnyMsg classes; and the same
exceptions at the end of the stream and for a message that does not
deserialize.
"""

import io
import random
import socket
import struct
import threading

import pytest
import rospy
from rospy.exceptions import TransportException, TransportTerminated
from rospy.impl.tcpros_base import TCPROSTransport
from rospy.impl.tcpros_pubsub import TCPROSSub
from rosgraph_msgs.msg import Clock

from costmap_2d_py.ros import lean_receive


def _frame(body):
    return struct.pack("<I", len(body)) + body


def _clock(secs, nsecs):
    buffer = io.BytesIO()
    Clock(clock=rospy.Time(secs, nsecs)).serialize(buffer)
    return buffer.getvalue()


def _connection(data_class, queue_size, leftover=b"", latched=False):
    """A subscriber transport as rospy's connect() leaves it, on one end of a socket pair."""
    ours, theirs = socket.socketpair()
    transport = TCPROSTransport(TCPROSSub("/topic", data_class, queue_size=queue_size), "/topic")
    transport.socket = ours
    transport.header = {"type": data_class._type, "md5sum": data_class._md5sum, "callerid": "/pub"}
    transport.is_latched = latched
    transport.read_buff.write(leftover)  # what the handshake read past its header
    return transport, theirs


def _comparable(messages):
    out = []
    for m in messages:
        if isinstance(m, rospy.AnyMsg):
            out.append(("any", m._buff))
        elif isinstance(m, Clock):
            out.append(("clock", m.clock.secs, m.clock.nsecs))
        else:
            raise AssertionError("unexpected message %r" % (m,))
    return out


def _read_both(stream, cuts, data_class, queue_size, leftover_bytes=0, latched=False):
    """Both receivers' returned lists, call by call, until the stream ends."""
    leftover, stream = stream[:leftover_bytes], stream[leftover_bytes:]
    results = []
    for lean in (False, True):
        transport, peer = _connection(data_class, queue_size, leftover, latched)
        if lean:
            lean_receive.install(type("Impl", (), {"connections": [transport], "add_connection": None})())
        sender = threading.Thread(target=_send_in_pieces, args=(peer, stream, cuts))
        sender.start()
        calls = []
        while True:
            try:
                calls.append(_comparable(transport.receive_once()))
            except TransportTerminated:
                break
        sender.join()
        results.append((calls, transport.stat_num_msg, transport.stat_bytes,
                        _comparable([transport.latch]) if transport.latch is not None else None))
        transport.socket.close()
    return results


def _send_in_pieces(peer, stream, cuts):
    start = 0
    for end in sorted(cuts) + [len(stream)]:
        if end > start:
            peer.sendall(stream[start:end])
            start = end
    peer.close()


def _stream(rng, count, sizes=(0, 1, 7, 300, 5000)):
    bodies = [bytes(rng.getrandbits(8) for _ in range(rng.choice(sizes))) for _ in range(count)]
    return b"".join(_frame(b) for b in bodies), bodies


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("queue_size", [None, 1, 3])
def test_any_messages_equal_rospys_however_the_stream_is_cut(seed, queue_size):
    rng = random.Random(seed)
    stream, bodies = _stream(rng, 25)
    cuts = rng.sample(range(1, len(stream)), min(len(stream) - 1, rng.choice([1, 5, 40])))
    # the sends arrive as the kernel pleases: compare what both got in total, in order
    leftover = rng.choice([0, 3, 11])
    rospys, leans = _read_both(stream, cuts, rospy.AnyMsg, queue_size, leftover_bytes=leftover)
    flat = [[m for call in calls for m in call] for calls, *_ in (rospys, leans)]
    if queue_size is None:
        assert flat[0] == flat[1] == [("any", b) for b in bodies]
    else:
        # the messages kept are a subsequence ending with the last one
        for got in flat:
            assert got[-1] == ("any", bodies[-1])
            assert all(m in [("any", b) for b in bodies] for m in got)
    # the bytes counted are those received after the handshake's
    assert rospys[2] == leans[2] == len(stream) - leftover


def test_one_burst_gives_the_same_calls_as_rospy():
    """Bytes that are all there before the first read: the same list per call."""
    rng = random.Random(7)
    stream, _ = _stream(rng, 30)
    for queue_size in (None, 1, 4):
        for leftover in (0, 2, 6):
            rospys, leans = _read_both(stream, [], rospy.AnyMsg, queue_size, leftover_bytes=leftover)
            assert rospys == leans


def test_typed_messages_and_the_latched_one():
    stream = b"".join(_frame(_clock(100 + k, 1000 * k)) for k in range(6))
    rospys, leans = _read_both(stream, [], Clock, None, latched=True)
    assert rospys == leans
    calls, count, _, latch = leans
    assert [m for call in calls for m in call] == [("clock", 100 + k, 1000 * k) for k in range(6)]
    assert count == 6 and latch == [("clock", 105, 5000)]


def test_clock_bodies_decode_as_genpy_decodes_them():
    """The clock's own decoder: same class, same time fields and types as
    Clock().deserialize, a carried nsecs normalised as genpy does, and
    genpy's DeserializationError for a short body."""
    import genpy

    bodies = [struct.pack("<II", s, n) for s, n in
              ((0, 0), (1000, 5), (1000, 999999999), (4294967295, 999999999), (7, 1000000000), (7, 4294967295))]
    for body in bodies:
        ours, theirs = lean_receive._clock_message(body), Clock().deserialize(body)
        assert type(ours) is Clock and type(ours.clock) is type(theirs.clock) is genpy.Time
        assert (ours.clock.secs, ours.clock.nsecs) == (theirs.clock.secs, theirs.clock.nsecs)
    carried = lean_receive._clock_message(struct.pack("<II", 7, 1000000001)).clock
    assert (carried.secs, carried.nsecs) == (8, 1)
    for short in (b"", b"\x01\x02\x03"):
        with pytest.raises(genpy.DeserializationError):
            lean_receive._clock_message(short)
    # through the transport: a carried one among plain ones, then one too short
    stream = b"".join(_frame(_clock(100 + k, 1000 * k)) for k in range(3)) + _frame(struct.pack("<II", 5, 2 * 10**9))
    rospys, leans = _read_both(stream, [], Clock, None)
    assert rospys == leans
    assert [m for call in leans[0] for m in call][-1] == ("clock", 7, 0)
    transport, peer = _connection(Clock, None)
    lean_receive.install(type("Impl", (), {"connections": [transport], "add_connection": None})())
    peer.sendall(_frame(b"\x01\x02"))
    with pytest.raises(TransportException, match="DeserializationError"):
        transport.receive_once()
    peer.close()
    transport.socket.close()


def test_a_message_larger_than_the_buffer_then_small_ones():
    big = bytes(range(256)) * 20000  # 5 MB: the buffer grows for it, then shrinks
    stream = _frame(b"a") + _frame(big) + _frame(b"b") + _frame(b"c")
    transport, peer = _connection(rospy.AnyMsg, None)
    lean_receive.install(type("Impl", (), {"connections": [transport], "add_connection": None})())
    sender = threading.Thread(target=_send_in_pieces, args=(peer, stream, [3, 70000, 2000000]))
    sender.start()
    got = []
    with pytest.raises(TransportTerminated):
        while True:
            got.extend(m._buff for m in transport.receive_once())
    sender.join()
    assert got == [b"a", big, b"b", b"c"]
    assert len(transport._lean_reader.buffer) == lean_receive._BUFFER_BYTES


def test_a_message_that_does_not_deserialize_is_a_transport_exception_as_in_rospy():
    stream = _frame(b"\x01\x02\x03")  # a Clock needs 8 bytes
    for lean in (False, True):
        transport, peer = _connection(Clock, None)
        if lean:
            lean_receive.install(type("Impl", (), {"connections": [transport], "add_connection": None})())
        peer.sendall(stream)
        with pytest.raises(TransportException) as caught:
            transport.receive_once()
        assert "DeserializationError" in str(caught.value) and not isinstance(caught.value, TransportTerminated)
        peer.close()
        transport.socket.close()


def test_install_covers_the_connections_to_come_once():
    added = []

    class Impl:
        connections = []

        def add_connection(self, connection):
            added.append(connection)
            return True

    impl = Impl()
    lean_receive.install(impl)
    wrapped = impl.add_connection
    lean_receive.install(impl)  # a second subscription on the topic: nothing more
    assert impl.add_connection is wrapped
    transport, peer = _connection(rospy.AnyMsg, None)
    assert impl.add_connection(transport) is True and added == [transport]
    assert transport.receive_once == transport._lean_reader.receive_once
    peer.close()
    transport.socket.close()


class _BatchImpl:
    """A _SubscriberImpl's fields the batch rule reads."""

    def __init__(self, transport, callbacks):
        self.connections = [transport]
        self.add_connection = None
        self.callbacks = callbacks
        self.statistics_logger = None


def _batch_reader(callback_count=1, latched=False, statistics=False):
    transport, peer = _connection(rospy.AnyMsg, None, latched=latched)
    transport.header = {"type": "tf2_msgs/TFMessage", "md5sum": "*", "callerid": "/pub"}

    def on_tf(raw):
        pass

    callbacks = [(on_tf, None)] + [(lambda raw: None, None)] * (callback_count - 1)
    impl = _BatchImpl(transport, callbacks)
    impl.statistics_logger = object() if statistics else None
    lean_receive.install(impl, batch_callback=on_tf)
    return transport, peer


def test_a_burst_comes_as_one_batch_to_the_only_callback_and_one_message_alone():
    transport, peer = _batch_reader()
    bodies = [bytes([k]) * (10 + k) for k in range(5)]
    peer.sendall(b"".join(_frame(b) for b in bodies))
    got = transport.receive_once()
    assert len(got) == 1 and type(got[0]) is lean_receive.RawBatch
    assert got[0].bodies == bodies and got[0]._connection_header is transport.header
    assert transport.stat_num_msg == 5
    peer.sendall(_frame(b"single"))
    got = transport.receive_once()
    assert _comparable(got) == [("any", b"single")] and transport.stat_num_msg == 6
    peer.close()


@pytest.mark.parametrize("reader", [dict(callback_count=2), dict(latched=True), dict(statistics=True)])
def test_no_batch_with_another_callback_a_latched_connection_or_statistics(reader):
    transport, peer = _batch_reader(**reader)
    bodies = [b"one", b"two", b"three"]
    peer.sendall(b"".join(_frame(b) for b in bodies))
    assert _comparable(transport.receive_once()) == [("any", b) for b in bodies]
    assert transport.stat_num_msg == 3
    peer.close()
