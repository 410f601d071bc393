"""Publishing without a hand-off thread per subscriber, and without blocking on a slow one.

rospy gives every subscriber of a publisher created with a queue_size a
QueuedConnection: publish() appends the bytes to a queue, notifies that
connection's thread, and sleeps(0) so that the thread can write them.
Every message then costs two thread switches and the GIL passing back and
forth, which on the costmap node (a footprint every cycle, a costmap every
other) was a tenth of its CPU per cycle.

DirectConnection keeps what the queue is for (a subscriber that does not
read never blocks the publisher; at most queue_size messages wait for it,
the oldest dropped first) and drops the hand-off: publish() sends the bytes
at once with a non-blocking send from the publishing thread. Only when the
socket cannot take all of them (the subscriber is behind, or a message is
larger than the socket's buffer) does the rest go to a writer thread, made
on first need, which sends it and then whatever was queued meanwhile, in
order; while it has work, publish() only queues.

install(impl, queue_size) makes a rospy _PublisherImpl wrap its new
connections in DirectConnection instead of QueuedConnection; it repeats
the three things rospy's add_connection does besides wrapping (add the
connection, tell the subscriber listeners, send the latched message).

publish_packed(impl, pack) publishes a message whose bytes are packed
already (the footprint and the grid updates, every cycle) as rospy's
publish would, without its steps around them: no message object, no
BytesIO written, read back and truncated: the packer puts the length in
front as it packs.
"""

import collections
import errno
import logging
import socket
import threading

from rospy.core import is_shutdown
from rospy.exceptions import ROSException, TransportTerminated
from rospy.topics import _TopicImpl

_logger = logging.getLogger("rospy.topics")

_CLOSED_ERRNOS = (errno.EPIPE, errno.ECONNRESET, errno.ENOTCONN, errno.EBADF, errno.ESHUTDOWN)


class DirectConnection:
    """A rospy transport proxy (like rospy's QueuedConnection) that sends from
    the caller's thread when the socket can take the message whole."""

    def __init__(self, connection, queue_size):
        self._connection = connection
        self._queue_size = queue_size
        self._lock = threading.Lock()
        self._wake = threading.Condition(self._lock)
        self._queue = collections.deque()
        self._rest = None  # the unsent end of a message the direct send began
        self._busy = False  # the writer thread owns the socket until it has sent everything
        self._thread = None
        self._error = None
        self.direct_sends = 0  # statistics (tests, profiling)
        self.handed_off = 0
        connection.set_cleanup_callback(self._on_closed)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self._connection, name)

    def _on_closed(self, _connection):
        with self._lock:
            self._wake.notify()

    def write_data(self, data):
        """Send `data` (one serialized message) now when possible, else queue it."""
        connection = self._connection
        closed_by = None
        with self._lock:
            if self._error is not None:
                error, self._error = self._error, None
                raise error
            if connection.done:
                raise TransportTerminated("connection closed")
            if self._busy:
                if self._queue_size > 0 and len(self._queue) >= self._queue_size:
                    self._queue.popleft()
                self._queue.append(data)
                self._wake.notify()
                return True
            sock = connection.socket
            if sock is None or sock.gettimeout() is not None:
                sent = 0  # not a plain blocking socket: leave it all to the writer
            else:
                try:
                    sent = sock.send(data, socket.MSG_DONTWAIT)
                except (BlockingIOError, InterruptedError):
                    sent = 0
                except OSError as error:
                    if error.errno not in _CLOSED_ERRNOS:
                        raise
                    closed_by = error
                    sent = -1
            if closed_by is not None:
                pass  # closed below, with the lock released: the transport's close calls back into _on_closed
            elif sent == len(data):
                connection.stat_bytes += sent
                connection.stat_num_msg += 1
                self.direct_sends += 1
            else:
                self._rest = memoryview(data)[sent:]
                connection.stat_bytes += sent
                self._busy = True
                self.handed_off += 1
                if self._thread is None:
                    self._thread = threading.Thread(target=self._run, name="direct_publish_writer", daemon=True)
                    self._thread.start()
                else:
                    self._wake.notify()
        if closed_by is not None:
            connection.close()
            raise TransportTerminated(str(closed_by))
        return True

    def _run(self):
        connection = self._connection
        while True:
            with self._lock:
                while self._rest is None and not self._queue and not connection.done:
                    self._busy = False
                    self._wake.wait()
                if connection.done:
                    return
                rest, self._rest = self._rest, None
                batch = list(self._queue)
                self._queue.clear()
            try:
                if rest is not None:
                    connection.socket.sendall(rest)
                    connection.stat_bytes += len(rest)
                    connection.stat_num_msg += 1
                for data in batch:
                    connection.write_data(data)
            except Exception as error:  # handed to the next publish(), as rospy's QueuedConnection does
                with self._lock:
                    self._error = error
                    self._queue.clear()
                    self._busy = False
                if isinstance(error, OSError) and error.errno in _CLOSED_ERRNOS:
                    connection.close()
                    with self._lock:
                        self._error = TransportTerminated(str(error))
                return


def install(impl, queue_size):
    """New connections of the rospy _PublisherImpl `impl` get a DirectConnection
    holding up to `queue_size` messages (0: no limit); once per impl."""
    if getattr(impl, "_direct_queue_size", None) is not None:
        return
    impl._direct_queue_size = int(queue_size)

    def add_connection(connection):
        connection = DirectConnection(connection, impl._direct_queue_size)
        if not _TopicImpl.add_connection(impl, connection):
            return False

        def publish_single(data):
            impl.publish(data, connection_override=connection)

        for listener in impl.subscriber_listeners:
            listener.peer_subscribe(impl.resolved_name, impl.publish, publish_single)
        if impl.is_latch and impl.latch is not None:
            with impl.publock:
                impl.publish(impl.latch, connection_override=connection)
        return True

    impl.add_connection = add_connection


def publish_packed(impl, pack):
    """Publish on the rospy _PublisherImpl `impl` the message whose serialized
    bytes, after their 4-byte little-endian length (what TCPROS sends),
    `pack(seq)` returns, as impl.publish would: under the publish lock,
    numbered impl.seq + 1 and counted only when a subscriber is connected
    (`pack` is not called otherwise), sent to every connection, a connection
    that fails closed. For a publication that does not latch (rospy keeps a
    latched topic's message object to send to later subscribers). Returns
    whether anything was sent."""
    failed = []
    with impl.publock:
        if impl.closed:
            if is_shutdown():
                return False  # rospy's rule: no guarantee for what is published during shutdown
            raise ROSException("publish() to a closed topic")
        connections = impl.connections
        if not connections:
            return False
        seq = impl.seq + 1
        data = pack(seq)
        impl.seq = seq
        for connection in connections:
            try:
                if not is_shutdown():
                    connection.write_data(data)
            except Exception as error:  # rospy drops the connection, whatever went wrong
                _logger.debug("publisher connection to [%s] terminated: %s", connection.endpoint_id, error)
                failed.append(connection)
        impl.message_data_sent += len(data)
    for connection in failed:
        try:
            connection.close()
        except Exception:
            pass
    return True
