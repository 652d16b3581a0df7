"""Benchmark: what a closed, checked bus costs, side by side with an open one.

1. **One bus hop**: two processes ping-pong a house-state message (msgpack, 100 houses)
   through a router, ``--n`` times, the way a pool and the controller exchange data: the pinger
   under the identity ``pool-1`` puts ``data/houses/pool-1``, the echo under ``controller``
   answers on ``data/commands/controller``. ``open``: the router as it was before issue 11 (no
   authentication, no access control); ``closed``: pvcosim's router (user-password
   authentication and the run's access-control policy, ``pvcosim.bus.security``); ``peers``:
   the one-host bus of ``pvcosim run`` since issue 14 (a certificate per identity, both ends
   Zenoh peers under the run's access control, the message over their direct mutual-TLS link).
2. **Checking a message**: :class:`pvcosim.bus.schema.InboundCheck` on each topic's message at
   100 and 1000 houses, beside decoding the same message (what every receiver did already).

Writes ``benchmarks/results/security_cost.json`` and prints both tables.

    python benchmarks/security_cost.py [--n 3000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import queue
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
import zenoh
from bench_common import free_port, write_result

from pvcosim import interfaces
from pvcosim.bus import schema, security
from pvcosim.bus.codec import decode, encode
from pvcosim.bus.config import zenoh_config
from pvcosim.plan import make_plan
from pvcosim.scenario import from_dict

RUN = "bench"
VARIANTS = ("open", "closed", "peers")


def plan_of(houses: int):
    # the controller acting, so that the pools take its commands (Cases 3-5)
    sc = {"houses": {"count": houses}, "controller": {"mode": "voltage_support"}}
    return make_plan(from_dict(sc), RUN)


def houses_message(plan, minute: int = 0) -> dict:
    ids = np.asarray(plan.participant("pool-1")["houses"], dtype=np.int64)
    n = len(ids)
    msg = {"run": RUN, "step": minute, "sender": "pool-1", "house": ids,
           "bus": plan.house_bus[ids - 1]}  # fmt: skip
    for name, f in schema.HOUSES.items():
        if name not in msg:
            msg[name] = np.ones(n, {"float": float, "int": np.int64, "bool": bool}[f.kind])
    msg["hvac_mode"] = np.ones(n, np.int64)
    return msg


def client(router: str, ident: security.Identity | None) -> zenoh.Config:
    if ident is None:
        return zenoh_config("client", connect=[router], connect_timeout_s=30)
    if ident.mode == "peer":
        acl = security.access_control(plan_of(100), [security.LAUNCHER], "cert_common_names", True)
        return security.peer_config(ident, acl, connect_timeout_s=30)
    return security.client_config(ident, connect_timeout_s=30)


def certificates(plan, router: str, folder: Path) -> dict[str, dict[str, str]]:
    """A CA and a certificate per identity and the router, as ``pvcosim run`` makes them."""
    from pvcosim.launch import certs

    ca_key, ca_cert = certs.make_ca(days=1)
    ca = folder / "ca.pem"
    ca.write_text(certs.pem_cert(ca_cert))
    out = {}
    for name in [*security.identities(plan, [security.LAUNCHER]), security.ROUTER]:
        key, cert = certs.make_cert(ca_key, ca_cert, name, ["127.0.0.1", "localhost"], days=1)
        (folder / f"{name}.pem").write_text(certs.pem_cert(cert))
        security.write_private(folder / f"{name}.key", certs.pem_key(key))
        out[name] = {"ca": str(ca), "cert": str(folder / f"{name}.pem"),
                     "key": str(folder / f"{name}.key")}  # fmt: skip
    return out


def echo(router: str, cred: str, n: int) -> None:
    ident = security.read_identity(cred) if cred != "-" else None
    with zenoh.open(client(router, ident)) as s:
        pub = s.declare_publisher(
            f"pvcosim/{RUN}/data/commands/controller",
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        q: queue.Queue = queue.Queue()
        sub = s.declare_subscriber(
            f"pvcosim/{RUN}/data/houses/*", lambda smp: q.put(smp.payload.to_bytes())
        )
        for _ in range(n):
            pub.put(q.get(timeout=30))
        q.get(timeout=30)
        del sub


def one_hop(variant: str, n: int, warmup: int = 100) -> dict:
    """``variant``: ``open``, ``closed`` (through the closed router) or ``peers`` (pvcosim run's
    one-host bus: certificates, both ends peers with the access control, a direct link)."""
    plan = plan_of(100)
    closed = variant != "open"
    router = f"{'tls' if variant == 'peers' else 'tcp'}/127.0.0.1:{free_port()}"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        idents = {}
        if variant == "peers":
            certs = certificates(plan, router, tmp)
            acl = security.access_control(plan, [security.LAUNCHER], by="cert_common_names")
            rconf = security.router_config(router, None, acl, certs[security.ROUTER], peers=True)
            for u in ("pool-1", "controller"):
                idents[u] = security.Identity(RUN, u, "", router, certs[u], "peer")
                security.write_identity(tmp / f"{u}.json", idents[u])
        elif closed:
            names = security.identities(plan, [security.LAUNCHER])
            pw = {u: security.new_password() for u in names}
            dictionary = security.write_private(tmp / "users", security.dictionary_text(pw))
            acl = security.access_control(plan, [security.LAUNCHER])
            rconf = security.router_config(router, dictionary, acl, {})
            for u in ("pool-1", "controller"):
                idents[u] = security.Identity(RUN, u, pw[u], router)
                security.write_identity(tmp / f"{u}.json", idents[u])
        else:
            rconf = zenoh_config("router", listen=[router])
        with zenoh.open(rconf):
            cred = str(tmp / "controller.json") if closed else "-"
            child = subprocess.Popen(
                [sys.executable, __file__, "--echo", router, cred, str(n + warmup)]
            )
            try:
                with zenoh.open(client(router, idents.get("pool-1"))) as s:
                    pub = s.declare_publisher(
                        f"pvcosim/{RUN}/data/houses/pool-1",
                        congestion_control=zenoh.CongestionControl.BLOCK,
                    )
                    q: queue.Queue = queue.Queue()
                    sub = s.declare_subscriber(
                        f"pvcosim/{RUN}/data/commands/*", lambda smp: q.put(smp.payload)
                    )
                    payload = encode(houses_message(plan))
                    deadline = time.monotonic() + 30
                    while True:  # until the echo answers (its subscription has arrived)
                        pub.put(payload)
                        try:
                            q.get(timeout=0.2)
                            break
                        except queue.Empty:
                            if time.monotonic() > deadline:
                                raise RuntimeError("the echo never answered") from None
                    for _ in range(warmup - 1):
                        pub.put(payload)
                        q.get(timeout=30)
                    t0 = time.perf_counter()
                    for _ in range(n):
                        pub.put(payload)
                        q.get(timeout=30)
                    dt = time.perf_counter() - t0
                    pub.put(payload)
                    del sub
                child.wait(timeout=30)
            finally:
                if child.poll() is None:
                    child.kill()
                    child.wait()
    return {"rtt_us": 1e6 * dt / n, "bytes": len(payload)}


def check_costs(houses: int, number: int = 2000) -> dict:
    """Microseconds to decode and to check one message of each topic."""
    plan = plan_of(houses)
    n_bus = 33
    ones = np.ones(n_bus)
    msgs = {
        "houses": houses_message(plan, 5),
        # a release block's weather (minute 5 to the block's end, as the orchestrator sends it)
        "weather": {"steps": plan.schedule.block_end(5) - 4,
                    **{f: np.ones(plan.schedule.block_end(5) - 4) for f in interfaces.WEATHER}},
        "pv": {"bus": np.arange(1, n_bus + 1), "p_pv_kw": ones},
        "grid": {**{f: ones for f, s in schema.GRID.items() if s.length},
                 "bus": np.arange(1, n_bus + 1), "tap": None, "tap_moves": 0,
                 "monitored_bus": 33, "iterations": 3, "lin_err_worst_bus": 18, "sens_bus": 33,
                 "v_control_pu": 1.0, "p_loss_kw": 1.0, "lin_err_max_pu": 0.0,
                 "lin_err_mean_pu": 0.0},
        "commands": {"house": np.arange(1, houses + 1), "hvac_cmd": np.zeros(houses, np.int8),
                     "dhw_cmd": np.zeros(houses, np.int8), "hvac_setpoint_c": np.ones(houses)},
    }  # fmt: skip
    consumer = {"houses": "grid", "weather": "pv", "pv": "grid", "grid": "controller",
                "commands": "building_pool"}  # fmt: skip
    sender = {"houses": "pool-1", "weather": "orchestrator", "pv": "pv", "grid": "grid",
              "commands": "controller"}  # fmt: skip
    out = {}
    for topic, body in msgs.items():
        msg = {"run": RUN, "step": 5, "sender": sender[topic], **body}
        raw = encode(msg)
        got = decode(raw)
        check = schema.InboundCheck(plan, consumer[topic], ahead_steps=2)
        key = f"pvcosim/{RUN}/data/{topic}/{sender[topic]}"
        check.data(key, got, 5)  # it passes
        t_dec = timeit.timeit(lambda raw=raw: decode(raw), number=number) / number
        t_chk = timeit.timeit(lambda c=check, k=key, g=got: c.data(k, g, 5), number=number)
        out[topic] = {"decode_us": 1e6 * t_dec, "check_us": 1e6 * t_chk / number,
                      "bytes": len(raw)}  # fmt: skip
    return out


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--echo":
        echo(sys.argv[2], sys.argv[3], int(sys.argv[4]))
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    hops: dict[str, list] = {v: [] for v in VARIANTS}
    for _ in range(args.repeat):  # alternated, so drift of the machine hits both alike
        for variant in VARIANTS:
            hops[variant].append(one_hop(variant, args.n))
    hop = {v: statistics.median(r["rtt_us"] for r in rs) for v, rs in hops.items()}
    checks = {h: check_costs(h) for h in (100, 1000)}
    write_result("security_cost", {"n": args.n, "repeat": args.repeat, "hops": hops,
                                   "median_rtt_us": hop, "checks": checks})  # fmt: skip
    print(f"| router | round trip [us] (median of {args.repeat}) |")
    print("| --- | --- |")
    for v, us in hop.items():
        print(f"| {v} | {us:.0f} |")
    print("\n| houses | topic | bytes | decode [us] | check [us] |")
    print("| --- | --- | --- | --- | --- |")
    for h, per in checks.items():
        for topic, c in per.items():
            print(f"| {h} | {topic} | {c['bytes']} | {c['decode_us']:.1f} | {c['check_us']:.1f} |")


if __name__ == "__main__":
    main()
