"""ros/direct_publish: messages sent from the publishing thread, a slow subscriber never blocking it (no master)."""

import socket
import threading

import pytest

rospy = pytest.importorskip("rospy")

from rospy.exceptions import TransportTerminated  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from costmap_2d_py.ros import direct_publish  # noqa: E402


class FakeTransport:
    """The part of rospy's TCPROSTransport a publisher connection uses, over one end of a socketpair."""

    def __init__(self, sock):
        self.socket = sock
        self.done = False
        self.stat_bytes = 0
        self.stat_num_msg = 0
        self.endpoint_id = "fake-%d" % id(self)
        self.closed = 0
        self.cleanup_cb = None

    def fileno(self):
        return self.socket.fileno()

    def set_cleanup_callback(self, callback):
        self.cleanup_cb = callback

    def write_data(self, data):
        if self.done:
            raise TransportTerminated("connection closed")
        self.socket.sendall(data)
        self.stat_bytes += len(data)
        self.stat_num_msg += 1
        return True

    def close(self):
        if self.done:
            return  # as rospy's transports: closing twice does nothing
        self.closed += 1
        self.done = True
        if self.cleanup_cb is not None:
            self.cleanup_cb(self)


def _pair(buffer_bytes=None):
    ours, theirs = socket.socketpair()
    if buffer_bytes is not None:
        ours.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, buffer_bytes)
        theirs.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, buffer_bytes)
    return ours, theirs


def _read_exactly(sock, size):
    chunks, got = [], 0
    sock.settimeout(10.0)
    while got < size:
        chunk = sock.recv(min(1 << 16, size - got))
        assert chunk, "the publisher side closed after %d of %d bytes" % (got, size)
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _write_in_thread(connection, data):
    """write_data(data) on another thread; True if it returned (it must never wait for the subscriber)."""
    done = threading.Event()

    def run():
        connection.write_data(data)
        done.set()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return done.wait(10.0)


def test_a_message_the_socket_takes_is_sent_at_once_without_a_writer_thread():
    ours, theirs = _pair()
    transport = FakeTransport(ours)
    connection = direct_publish.DirectConnection(transport, queue_size=1)
    assert connection.write_data(b"first message")
    assert connection.write_data(b"second")
    assert _read_exactly(theirs, len(b"first message") + len(b"second")) == b"first messagesecond"
    assert connection.direct_sends == 2
    assert connection.handed_off == 0
    assert connection._thread is None
    assert (transport.stat_num_msg, transport.stat_bytes) == (2, 19)
    # the transport's own attributes show through the proxy, as with rospy's QueuedConnection
    assert connection.endpoint_id == transport.endpoint_id


def test_a_subscriber_that_does_not_read_never_blocks_the_publisher_and_keeps_the_newest_queue_size():
    ours, theirs = _pair(buffer_bytes=4096)
    transport = FakeTransport(ours)
    connection = direct_publish.DirectConnection(transport, queue_size=2)
    big = bytes(range(256)) * 4096  # 1 MiB: far more than the socket buffers hold
    assert _write_in_thread(connection, big), "write_data waited for the subscriber"
    assert connection.handed_off == 1
    # while the writer thread still owns the socket, later messages queue; the oldest go first
    for k in range(5):
        assert _write_in_thread(connection, b"small %d;" % k), "write_data waited for the subscriber"
    received = _read_exactly(theirs, len(big) + len(b"small 3;small 4;"))
    assert received[:len(big)] == big
    assert received[len(big):] == b"small 3;small 4;"
    assert transport.stat_num_msg == 3
    # once the writer is idle again, the next message goes out directly
    with connection._lock:
        while connection._busy:
            connection._wake.wait(0.05)
    assert connection.write_data(b"after")
    assert _read_exactly(theirs, 5) == b"after"
    assert connection.direct_sends == 1


def test_a_closed_subscriber_ends_the_connection_with_transport_terminated():
    ours, theirs = _pair()
    transport = FakeTransport(ours)
    connection = direct_publish.DirectConnection(transport, queue_size=1)
    theirs.close()
    with pytest.raises(TransportTerminated):
        for _ in range(100):  # the first sends may still land in the socket buffer
            connection.write_data(b"x" * 1024)
    assert transport.closed == 1
    with pytest.raises(TransportTerminated):
        connection.write_data(b"more")


def test_install_makes_a_rospy_publisher_impl_send_through_direct_connections():
    impl = rospy.topics._PublisherImpl("/direct_publish_test", String)
    direct_publish.install(impl, 1)
    direct_publish.install(impl, 5)  # once per impl: the first queue size stays
    assert impl._direct_queue_size == 1
    seen = []

    class Listener(rospy.SubscribeListener):
        def peer_subscribe(self, topic_name, topic_publish, peer_publish):
            seen.append(topic_name)

    impl.add_subscriber_listener(Listener())
    impl.enable_latch()
    impl.latch = String(data="latched")
    ours, theirs = _pair()
    transport = FakeTransport(ours)
    assert impl.add_connection(transport)
    assert seen == ["/direct_publish_test"]
    (connection,) = impl.connections
    assert isinstance(connection, direct_publish.DirectConnection)
    impl.publish(String(data="hello"))
    # each message: 4-byte length, then the String: 4-byte length and its bytes
    assert _read_exactly(theirs, 4 + 4 + 7) == b"\x0b\x00\x00\x00\x07\x00\x00\x00latched"
    assert _read_exactly(theirs, 4 + 4 + 5) == b"\x09\x00\x00\x00\x05\x00\x00\x00hello"
    assert connection.direct_sends == 2
    impl.close()



class FakePublisherImpl:
    """The part of rospy's _PublisherImpl that publish_packed uses."""

    def __init__(self, connections):
        self.publock = threading.RLock()
        self.closed = False
        self.connections = connections
        self.seq = 0
        self.message_data_sent = 0


class RecordingConnection:
    def __init__(self, fail=None):
        self.sent = []
        self.fail = fail
        self.closed = 0
        self.endpoint_id = "recording"

    def write_data(self, data):
        if self.fail is not None:
            raise self.fail
        self.sent.append(bytes(data))
        return True

    def close(self):
        self.closed += 1


def test_publish_packed_numbers_sends_and_counts_as_rospy_publish_does():
    impl = FakePublisherImpl([])
    asked = []

    def pack(seq):
        asked.append(seq)
        return b"\x03\0\0\0" + bytes([seq, 1, 2])

    # nobody listens: nothing packed, nothing numbered
    assert direct_publish.publish_packed(impl, pack) is False
    assert asked == [] and impl.seq == 0
    good, broken = RecordingConnection(), RecordingConnection(fail=TransportTerminated("gone"))
    impl.connections = [broken, good]
    assert direct_publish.publish_packed(impl, pack) is True
    assert direct_publish.publish_packed(impl, pack) is True
    assert asked == [1, 2] and impl.seq == 2
    assert good.sent == [b"\x03\0\0\0\x01\x01\x02", b"\x03\0\0\0\x02\x01\x02"]
    assert impl.message_data_sent == 14
    # a connection that fails is closed (each time it fails), the others still get the message
    assert broken.closed == 2
    impl.closed = True
    with pytest.raises(rospy.ROSException):
        direct_publish.publish_packed(impl, pack)
    assert asked == [1, 2]


def test_publish_packed_holds_the_publish_lock():
    impl = FakePublisherImpl([RecordingConnection()])
    held = []
    direct_publish.publish_packed(impl, lambda seq: held.append(impl.publock._is_owned()) or b"\0\0\0\0")
    assert held == [True]
