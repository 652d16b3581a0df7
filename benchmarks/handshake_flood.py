"""Benchmark: how long a handshake flood shuts a newcomer out of a TLS router.

A Zenoh router built as pvcosim's (:func:`pvcosim.bus.security.router_config`, mutual TLS with
certificates of a CA made here) takes ``--count`` connections that stay silent (half-open) or
send 64 random bytes (garbage); once Zenoh's 10-s TLS handshake timeout has passed
(``--wait``), a client of the same CA connects and the time it waits is measured. Each kind of
flood runs against the router as pvcosim opens it (``open_session``, which sets
``TCP_DEFER_ACCEPT`` on its listener: :func:`pvcosim.bus.config.defer_accept`) and, as the
baseline, against the same router opened with ``zenoh.open`` alone. Writes
``benchmarks/results/handshake_flood.json``; docs/security.md quotes it.

    python benchmarks/handshake_flood.py [--count 300] [--wait 11]
"""

from __future__ import annotations

import argparse
import os
import socket
import tempfile
import time
from pathlib import Path

import zenoh
from bench_common import free_port, write_result

from pvcosim.bus.config import open_session, zenoh_config
from pvcosim.bus.security import _tls_link, router_config
from pvcosim.bus.topics import base
from pvcosim.launch.certs import make_ca, make_cert, pem_cert, pem_key


def certificates(folder: Path) -> dict[str, dict[str, str]]:
    """A CA and certificates for ``router`` and ``client``: {name: {ca, cert, key}}."""
    ca_key, ca_cert = make_ca(days=1)
    (folder / "ca.pem").write_text(pem_cert(ca_cert))
    out = {}
    for name in ("router", "client"):
        key, cert = make_cert(ca_key, ca_cert, name, ["127.0.0.1"], days=1)
        (folder / f"{name}.pem").write_text(pem_cert(cert))
        (folder / f"{name}.key").write_text(pem_key(key))
        out[name] = {"ca": str(folder / "ca.pem"), "cert": str(folder / f"{name}.pem"),
                     "key": str(folder / f"{name}.key")}  # fmt: skip
    return out


def one(kind: str, deferred: bool, count: int, wait_s: float, certs) -> float:
    """Seconds a client waited to join after ``count`` connections of ``kind``."""
    port = free_port()
    acl = {"enabled": False}
    conf = router_config(f"tls/127.0.0.1:{port}", None, acl, certs["router"])
    router = open_session(conf) if deferred else zenoh.open(conf)
    held = []
    try:
        for _ in range(count):
            s = socket.create_connection(("127.0.0.1", port))
            if kind == "garbage":
                s.sendall(os.urandom(64))
                s.close()
            else:
                held.append(s)
        time.sleep(wait_s)  # past Zenoh's TLS handshake timeout: the floods' failures are in
        client = zenoh_config("client", connect=[f"tls/127.0.0.1:{port}"], connect_timeout_s=600)
        _tls_link(client, certs["client"], listen=False)
        t0 = time.monotonic()
        with zenoh.open(client) as s:
            s.put(f"{base('bench')}/joined", b"1")
        return time.monotonic() - t0
    finally:
        for s in held:
            s.close()
        router.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=300, help="connections of each flood")
    ap.add_argument("--wait", type=float, default=11.0, help="seconds before the client tries")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        certs = certificates(Path(tmp))
        for kind in ("half-open", "garbage"):
            for deferred in (False, True):
                joined_s = one(kind, deferred, args.count, args.wait, certs)
                rows.append({"flood": kind, "count": args.count, "defer_accept": deferred,
                             "client_waited_s": round(joined_s, 2)})  # fmt: skip
                print(rows[-1], flush=True)
    write_result("handshake_flood", {"wait_s": args.wait, "rows": rows})


if __name__ == "__main__":
    main()
