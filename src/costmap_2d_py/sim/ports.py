"""A free TCP port on the loopback interface, for a private ROS master (the demo, the benchmarks)."""

import socket


def free_port():
    """A port on 127.0.0.1 that nothing listened on a moment ago (the OS picks it)."""
    sock = socket.socket()
    try:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]
    finally:
        sock.close()
