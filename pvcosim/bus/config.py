"""The one Zenoh configuration helper every pvcosim process uses.

Zenoh's defaults are not loopback-safe (a default peer joins UDP multicast 224.0.0.224:7446 and
listens on every interface; a default client scouts for 3 s). pvcosim therefore always builds an
explicit configuration: multicast and gossip scouting off, explicit listen and connect endpoints,
and shared memory off unless asked for (network namespaces do not isolate /dev/shm, so emulated
hosts must not use it).
"""

from __future__ import annotations

import json
import os
import socket

import zenoh

DEFAULT_ROUTER = "tcp/127.0.0.1:7447"


def zenoh_config(
    mode: str,
    *,
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    connect_timeout_s: float = 30.0,
    shared_memory: bool = False,
) -> zenoh.Config:
    """Build a Zenoh configuration.

    Parameters
    ----------
    mode : {"router", "client", "peer"}
        Zenoh session mode. The launcher opens a ``router`` session; every service is a ``client``.
    listen : list of str, optional
        Endpoints to listen on, e.g. ``["tcp/127.0.0.1:7447"]``. Nothing is listened on otherwise.
    connect : list of str, optional
        Endpoints to connect to (the router).
    connect_timeout_s : float
        How long a client keeps retrying to reach the router before ``zenoh.open`` fails [s].
    shared_memory : bool
        Enable Zenoh shared-memory transport (off by default; see module notes).

    Returns
    -------
    zenoh.Config
    """
    if mode not in ("router", "client", "peer"):
        raise ValueError(f"zenoh mode must be router, client or peer, got {mode!r}")
    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    conf.insert_json5("listen/endpoints", json.dumps(list(listen or [])))
    conf.insert_json5("connect/endpoints", json.dumps(list(connect or [])))
    if connect:
        timeout_ms = max(1, int(connect_timeout_s * 1000))
        conf.insert_json5("connect/timeout_ms", str(timeout_ms))
        conf.insert_json5("connect/exit_on_failure", "true")
    conf.insert_json5("transport/shared_memory/enabled", "true" if shared_memory else "false")
    return conf


def open_session(conf: zenoh.Config) -> zenoh.Session:
    """Open a session; use it in a ``with`` block so it is always closed. A session that
    listens (the router, a peer) has its listeners' accepting deferred (:func:`defer_accept`)."""
    session = zenoh.open(conf)
    if json.loads(conf.get_json("listen/endpoints")):
        defer_accept()
    return session


#: How long a new connection to a pvcosim listener may stay silent before the kernel drops it
#: without handing it to Zenoh (:func:`defer_accept`) [s].
DEFER_ACCEPT_S = 5


def defer_accept(seconds: int = DEFER_ACCEPT_S) -> int:
    """Have the kernel hand this process's listening TCP sockets (Zenoh's) a connection only
    once its first bytes have come (``TCP_DEFER_ACCEPT``), and drop it after ``seconds`` of
    silence.

    A half-open connection (connected, then silent) otherwise reaches Zenoh's TLS listener,
    which gives up on it after 10 s and then pauses its accept loop for 100 ms (zenoh-link-tls's
    ``TLS_ACCEPT_THROTTLE_TIME``, fixed when Zenoh is built): 300 of them shut a new session out
    for 30 s (docs/security.md). Call it once the session listens. Linux only; elsewhere (no
    ``/proc``) it does nothing.

    Returns
    -------
    int
        The number of listening sockets set.
    """
    done = 0
    for fd in listening_fds():
        try:
            sock = socket.socket(fileno=os.dup(fd))
        except OSError:
            continue
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_DEFER_ACCEPT, int(seconds))
            done += 1
        except OSError:
            pass
        finally:
            sock.close()
    return done


def listening_fds(pid: int | str = "self") -> dict[int, int]:
    """The listening TCP sockets of process ``pid``: ``{file descriptor: port}`` (from
    ``/proc``; empty where there is none)."""
    ports = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = open(table).read().splitlines()[1:]  # noqa: SIM115 - a small kernel table
        except OSError:
            continue
        for row in rows:
            cols = row.split()
            if len(cols) > 9 and cols[3] == "0A":  # state LISTEN; column 9 is the inode
                ports[f"socket:[{cols[9]}]"] = int(cols[1].rsplit(":", 1)[1], 16)
    out = {}
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return out
    for fd in fds:
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link in ports:
            out[int(fd)] = ports[link]
    return out
