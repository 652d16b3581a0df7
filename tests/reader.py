"""A reader of a run as its own process (tests/test_readers.py): it subscribes to everything its
identity may read and counts it, like a monitor or a dashboard, but with a callback per sample.

``python reader.py CREDENTIALS [--peer] [--once] [--small-buffers]`` (``--small-buffers``: a
64-kB socket receive buffer, as on a thin link; ``--peer``: as a Zenoh peer under the
credentials' certificate, without access control of its own, as an edited ``monitor.json``
would join: it tries to link to the services directly). It prints ``reading S`` once its first
sample came, S seconds after it started to connect (``--once``: and exits), and at SIGTERM one
JSON object: ``received`` (samples by the run's key, mirror or not) and ``peer_links`` (direct
links it made to the run's services).
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time

import zenoh

from pvcosim.bus.security import client_config, peer_config, read_identity


def main(argv: list[str]) -> int:
    ident = read_identity(argv[0])
    if "--peer" in argv:
        conf = peer_config(ident, {"enabled": False}, connect_timeout_s=10)
    else:
        conf = client_config(ident, connect_timeout_s=10)
    if "--small-buffers" in argv:  # a reader on a thin link: little room before it is full
        conf.insert_json5("transport/link/tls/so_rcvbuf", "65536")
    t0 = time.monotonic()
    received: dict[str, int] = {}
    first = threading.Event()
    done = threading.Event()

    def on(sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        received[key] = received.get(key, 0) + 1
        if not first.is_set():
            first.set()
            print(f"reading {time.monotonic() - t0:.2f}", flush=True)

    signal.signal(signal.SIGTERM, lambda *_: done.set())
    with zenoh.open(conf) as s:
        # Everything of the run (which its identity may not read) and the readers' copy.
        subs = [
            s.declare_subscriber(f"pvcosim/{ident.run_id}/{k}", on) for k in ("**", "mirror/**")
        ]
        while not done.wait(0.2):
            if "--once" in argv and first.is_set():
                return 0
        links = len(s.info.peers_zid())
        for sub in subs:
            sub.undeclare()
    print(json.dumps({"received": received, "peer_links": links}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
