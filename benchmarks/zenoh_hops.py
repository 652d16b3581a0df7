"""Benchmark: what one bus hop costs, through the router (pvcosim today) and peer to peer.

Two processes ping-pong a 200-byte message ``--n`` times over Zenoh on loopback, the way the
participants exchange data (Python callback subscriber feeding a queue, publisher with
CongestionControl.BLOCK). Modes:

- ``client``: both are clients of a router (opened in this process, as the launcher does);
  every message goes client -> router -> client.
- ``peer``: both are peers that know only the router's endpoint; gossip over that TCP link
  (no multicast) tells each the other's listening endpoint, and the data goes peer to peer.

Reports the round-trip time and this process's CPU per round trip (the router's included in
client mode). Writes ``benchmarks/results/zenoh_hops.json``.

    python benchmarks/zenoh_hops.py [--n 3000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import queue
import resource
import socket
import statistics
import subprocess
import sys
import time

import zenoh
from bench_common import write_result


def config(mode: str, router: str, gossip: bool = False) -> zenoh.Config:
    """pvcosim's settings (no multicast, explicit endpoints, no shm); ``gossip`` over the TCP
    links for the peer mesh (the router must gossip too, or the peers never meet)."""
    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "true" if gossip else "false")
    if mode == "router":
        c.insert_json5("listen/endpoints", json.dumps([router]))
    else:
        c.insert_json5(
            "listen/endpoints", json.dumps(["tcp/127.0.0.1:0"] if mode == "peer" else [])
        )
        c.insert_json5("connect/endpoints", json.dumps([router]))
    c.insert_json5("transport/shared_memory/enabled", "false")
    return c


def echo(mode: str, router: str, n: int) -> None:
    with zenoh.open(config(mode, router, gossip=mode == "peer")) as s:
        pub = s.declare_publisher("hop/pong", congestion_control=zenoh.CongestionControl.BLOCK)
        q: queue.Queue = queue.Queue()
        sub = s.declare_subscriber("hop/ping", lambda smp: q.put(smp.payload.to_bytes()))
        token = s.liveliness().declare_token("hop/echo")  # dropped means undeclared: keep it
        for _ in range(n):
            pub.put(q.get(timeout=30))
        q.get(timeout=30)  # the closing message: leave only after the last answer went out
        del sub, token


def one(mode: str, n: int, warmup: int = 100) -> dict:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        router = f"tcp/127.0.0.1:{sock.getsockname()[1]}"
    with zenoh.open(config("router", router, gossip=mode == "peer")):
        child = subprocess.Popen(
            [sys.executable, __file__, "--echo", mode, router, str(n + warmup)]
        )
        try:
            with zenoh.open(config(mode, router, gossip=mode == "peer")) as s:
                pub = s.declare_publisher(
                    "hop/ping", congestion_control=zenoh.CongestionControl.BLOCK
                )
                q: queue.Queue = queue.Queue()
                sub = s.declare_subscriber("hop/pong", lambda smp: q.put(smp.payload.to_bytes()))
                joined: queue.Queue = queue.Queue()
                alive = s.liveliness().declare_subscriber(
                    "hop/echo", lambda smp: joined.put(1), history=True
                )
                joined.get(timeout=30)
                payload = b"x" * 200
                for _ in range(warmup):  # also lets the peers find each other
                    pub.put(payload)
                    q.get(timeout=30)
                r0, t0 = resource.getrusage(resource.RUSAGE_SELF), time.perf_counter()
                for _ in range(n):
                    pub.put(payload)
                    q.get(timeout=30)
                dt, r1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF)
                pub.put(payload)
                del sub, alive
            child.wait(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
    cpu = (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
    return {"rtt_us": 1e6 * dt / n, "cpu_us_per_rtt": 1e6 * cpu / n}


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--echo":
        echo(sys.argv[2], sys.argv[3], int(sys.argv[4]))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    res = {m: [one(m, args.n) for _ in range(args.repeat)] for m in ("client", "peer")}
    summary = {
        m: {k: statistics.median(r[k] for r in rs) for k in ("rtt_us", "cpu_us_per_rtt")}
        for m, rs in res.items()
    }
    out = {
        "zenoh": zenoh.__version__ if hasattr(zenoh, "__version__") else None,
        "n": args.n,
        "repeat": args.repeat,
        "runs": res,
        "median": summary,
    }
    write_result("zenoh_hops", out)
    for m, v in summary.items():
        print(f"{m:6s} round trip {v['rtt_us']:5.0f} us, CPU {v['cpu_us_per_rtt']:5.0f} us")


if __name__ == "__main__":
    main()
