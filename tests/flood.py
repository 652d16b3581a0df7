"""A handshake flood as its own process (tests/test_readers.py, test_netns.py).

``python flood.py HOST PORT HALF_OPEN GARBAGE``: opens HALF_OPEN TCP connections to HOST:PORT
and sends nothing on them (half-open, as far as a TLS listener is concerned), makes GARBAGE
connections that send 64 random bytes and close, prints ``flooded``, and holds the half-open
connections until SIGTERM.
"""

from __future__ import annotations

import os
import signal
import socket
import sys
import threading


def main(argv: list[str]) -> int:
    host, port, half_open, garbage = argv[0], int(argv[1]), int(argv[2]), int(argv[3])
    held = [socket.create_connection((host, port)) for _ in range(half_open)]
    for _ in range(garbage):
        with socket.create_connection((host, port)) as s:
            s.sendall(os.urandom(64))
    print("flooded", flush=True)
    done = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: done.set())
    done.wait()
    for s in held:
        s.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
