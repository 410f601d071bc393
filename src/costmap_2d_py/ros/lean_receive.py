"""Receiving a subscribed connection's messages with less Python per wake.

Each connection rospy subscribes to has its own thread running
TCPROSTransport.receive_loop, which calls receive_once() for every wake:
that sets the socket blocking again, receives up to 64 KB as a new bytes
object, writes it into a BytesIO, seeks and reads each message back out of
it (another copy), truncates or rebuilds the BytesIO, and checks for
shutdown at each step. On the costmap node a tick brings 13 messages in
about six wakes (tf in bursts, two scans, the clock), and in this sort of
VM the first pass through that code after a wake is what costs: the same
lookups done again right away run three times faster.

receive_once() below gives receive_loop the same list of messages for the
same bytes: every complete message in the buffer, all but the newest
queue_size dropped when the subscription has one, each deserialized by the
subscription's class and given the connection's header; the connection's
statistics and latched message kept as rospy keeps them. It reads with
recv_into into one buffer per connection (started from what the handshake
left over, grown for a large message and shrunk again after it) and hands
receive_loop rospy's own exceptions, so its error handling (reconnect,
close, logs) is unchanged.

install(impl) puts it on every connection of a rospy _SubscriberImpl, the
ones it has and the ones it will get. The connection's thread picks it up
at its next call.

install(impl, batch_callback=cb), for a raw (rospy.AnyMsg) subscription
whose only callback is `cb`: the messages one receive brings (a burst of
/tf, ten a tick from a bag) come as one RawBatch instead of one AnyMsg
each, so rospy's dispatch and the callback's own steps run once per
receive. With any other callback on the topic, a latched connection or a
single message, the messages come one by one as before.
"""

import socket
import struct

import genpy
import rospy
from genpy import DeserializationError
from rosgraph_msgs.msg import Clock
from rospy.exceptions import TransportException, TransportTerminated

_LENGTH = struct.Struct("<I")
_CLOCK = struct.Struct("<II")
_NSEC_PER_SEC = 1000000000


def _clock_message(body):
    """rosgraph_msgs/Clock from its 8 bytes, as Clock().deserialize(body)
    gives it (clock a genpy.Time, secs and nsecs as on the wire), without
    its constructor chain; anything else (a short body, nsecs to carry)
    goes through genpy's own deserialize."""
    if len(body) == _CLOCK.size:
        secs, nsecs = _CLOCK.unpack(body)
        if nsecs < _NSEC_PER_SEC:
            stamp = object.__new__(genpy.Time)
            stamp.secs = secs
            stamp.nsecs = nsecs
            msg = object.__new__(Clock)
            msg.clock = stamp
            return msg
    return Clock().deserialize(body)


class RawBatch:
    """The serialized messages (`bodies`, in order) that one receive brought
    on one connection, for a callback that takes them together; with the
    connection's header as `_connection_header`, as an AnyMsg has it."""

    __slots__ = ("bodies", "_connection_header")

    def __init__(self, bodies):
        self.bodies = bodies
        self._connection_header = None


# rospy's receive size; the buffer returns to it after a larger message.
_BUFFER_BYTES = 65536
_SHRINK_ABOVE_BYTES = 1 << 20


class _Reader:
    """receive_once for one connection: the buffer and what is in it."""

    def __init__(self, connection, batch=None):
        self.connection = connection
        # (the subscription's impl, the callback that takes a RawBatch) or None
        self.batch = batch
        self.sock = None
        self.buffer = bytearray(_BUFFER_BYTES)
        self.held = 0

    def _start(self, sock):
        # the handshake read ahead into rospy's buffer: those bytes come first
        read_buff = self.connection.read_buff
        leftover = read_buff.getvalue()[:read_buff.tell()] if read_buff is not None else b""
        if len(leftover) > len(self.buffer):
            self.buffer = bytearray(len(leftover))
        self.buffer[:len(leftover)] = leftover
        self.held = len(leftover)
        sock.setblocking(True)
        self.sock = sock

    def _take_messages(self):
        """The complete messages at the front of the buffer, removed from it."""
        buffer, held = self.buffer, self.held
        bodies = []
        start = 0
        while held - start >= 4:
            (size,) = _LENGTH.unpack_from(buffer, start)
            end = start + 4 + size
            if end > held:
                if end - start > len(buffer):
                    # a message larger than the buffer: room for all of it
                    grown = bytearray(end - start)
                    grown[:held - start] = buffer[start:held]
                    self.buffer, self.held = grown, held - start
                    return bodies
                break
            bodies.append(bytes(buffer[start + 4:end]))
            start = end
        if start:
            rest = held - start
            if rest == 0 and len(buffer) > _SHRINK_ABOVE_BYTES:
                self.buffer = bytearray(_BUFFER_BYTES)
            elif rest:
                buffer[:rest] = buffer[start:held]
            self.held = rest
        return bodies

    def receive_once(self):
        connection = self.connection
        sock = connection.socket
        if sock is None:
            raise TransportException("connection not initialized")
        if sock is not self.sock:
            self._start(sock)
        protocol = connection.protocol
        messages = []
        bodies = ()
        try:
            while not messages and not connection.done and not rospy.is_shutdown():
                bodies = self._take_messages()
                if not bodies:
                    with memoryview(self.buffer) as view:
                        received = sock.recv_into(view[self.held:])
                    if not received:
                        raise TransportTerminated("unable to receive data from sender, check sender's logs for details")
                    connection.stat_bytes += received
                    self.held += received
                    continue
                if protocol.queue_size is not None:
                    bodies = bodies[-protocol.queue_size:]
                data_class = protocol.recv_data_class
                if data_class is Clock:  # the simulated clock: one per tick, and its constructors cost
                    messages = [_clock_message(body) for body in bodies]
                elif self._batched(bodies, data_class):
                    messages = [RawBatch(bodies)]
                else:
                    messages = [data_class().deserialize(body) for body in bodies]
        except TransportTerminated:
            raise
        except socket.error as error:
            raise TransportTerminated("unable to receive data from sender (%s)" % error) from None
        except DeserializationError as error:
            raise TransportException("receive_once[%s]: DeserializationError %s" % (connection.name, error)) from None
        except Exception as error:  # rospy's receive_once turns anything else into this too
            raise TransportException("receive_once[%s]: unexpected error %s" % (connection.name, error)) from None
        connection.stat_num_msg += len(bodies) if messages else 0  # a RawBatch counts its bodies
        header = connection.header
        for message in messages:
            message._connection_header = header
        if connection.is_latched and messages:
            connection.latch = messages[-1]
        return messages

    def _batched(self, bodies, data_class):
        """Whether these raw bodies go to the batch callback as one RawBatch:
        more than one, not latched (rospy hands the latched message to a
        callback added later), that callback alone on the topic, and no
        topic statistics (/enable_statistics counts messages one by one)."""
        batch = self.batch
        if batch is None or len(bodies) < 2 or data_class is not rospy.AnyMsg or self.connection.is_latched:
            return False
        impl, callback = batch
        callbacks = impl.callbacks
        return len(callbacks) == 1 and callbacks[0] == (callback, None) and not getattr(impl, "statistics_logger", None)


def _lean(connection, batch=None):
    if getattr(connection, "_lean_reader", None) is None:
        reader = _Reader(connection, batch)
        connection._lean_reader = reader
        connection.receive_once = reader.receive_once  # receive_loop calls self.receive_once()
    return connection


def install(impl, batch_callback=None):
    """The rospy _SubscriberImpl `impl` receives on its connections, present
    and future, with _Reader.receive_once; once per impl. With
    `batch_callback` (the subscription's callback, which takes a RawBatch
    as well as an AnyMsg), what one receive brings may come as one RawBatch."""
    if getattr(impl, "_lean_receive", False):
        return
    impl._lean_receive = True
    batch = (impl, batch_callback) if batch_callback is not None else None
    add_connection = impl.add_connection

    def add_lean_connection(connection):
        return add_connection(_lean(connection, batch))

    impl.add_connection = add_lean_connection
    for connection in list(impl.connections):
        _lean(connection, batch)
