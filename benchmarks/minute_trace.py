"""Benchmark: where the wall time of a simulated minute goes, along its critical path.

Runs ``pvcosim run`` (one building pool, every service its own process, Zenoh on loopback)
with ``PVCOSIM_TRACE_DIR`` set: every service then stamps, on the machine's one monotonic
clock, each message it receives (in the Zenoh callback), the start and end of each step and
the end of its publishing (pvcosim/bus/transport.py, ``TRACE``). The critical path of a
minute k in the default schedule is pool step k -> grid step k -> controller step k -> pool
step k+1; this script splits it into the steps, the publishing (encode and put), the hops
(from the end of the sender's put to the receiver's callback: Zenoh's threads, the router
and the sockets) and the receiving (from the callback to the step: decoding, the main
thread's wake-up, the message check), and prints the median and 90th percentile of each over
the minutes after the first hour. The default scenario is Case 3, whose controller acts: in
Cases 1 and 2 the pools take no commands and the chain is a pipeline with no such path
(docs/architecture.md).

    python benchmarks/minute_trace.py [--houses 100] [--minutes 600] [--scenario case3]

Writes ``benchmarks/results/minute_trace_<scenario>.json`` (``minute_trace.json``: Case 1 of
2026-12-18, when its pools still waited for the controller).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from bench_common import free_port, write_result

ROOT = Path(__file__).resolve().parents[1]

#: The critical path: each stage, the topic it sends on, and the stage that waits for it.
CHAIN = (("pool", "houses", "grid"), ("grid", "grid", "controller"),
         ("controller", "commands", "pool"))  # fmt: skip


def segments() -> list[tuple[str, str, str, str, str]]:
    """``(label, service, event, service, event)`` of every segment along :data:`CHAIN`: a
    stage's step, its publishing, the hop to the next and the next one's receiving (the pool's
    receiving ends at its step of the next minute)."""
    out = []
    for me, topic, nxt in CHAIN:
        to_step = "step+1" if nxt == "pool" else "step"
        out += [
            (f"{me} step", me, "step", me, "stepped"),
            (f"{me} publish", me, "stepped", me, "published"),
            (f"hop {me} -> {nxt}", me, "published", nxt, f"rx:{topic}"),
            (f"{nxt} receive (decode, wake-up, check)", nxt, f"rx:{topic}", nxt, to_step),
        ]
    return out


def events(trace: list, first: int) -> dict[str, dict[int, int]]:
    """``{event: {minute: ns}}`` of one service; a received topic's n-th message is of
    minute ``first + n`` (each comes once, in order)."""
    out: dict[str, dict[int, int]] = {}
    seen: dict[str, int] = {}
    for t, what, arg in trace:
        if what == "rx":
            parts = str(arg).split("/")
            if len(parts) != 5 or parts[2] != "data":
                continue
            name = f"rx:{parts[3]}"
            n = seen.get(name, 0)
            seen[name] = n + 1
            out.setdefault(name, {})[first + n] = t
        else:
            out.setdefault(what, {})[int(arg)] = t
    return out


def analyse(traces: dict[str, list], first: int, skip: int) -> dict[str, dict[str, float]]:
    ev = {k: events(v, first) for k, v in traces.items()}
    ev["pool"]["step+1"] = {k - 1: t for k, t in ev["pool"]["step"].items()}
    minutes = sorted(set(ev["controller"]["published"]))[skip:-1]
    rows = {}
    for label, a, ea, b, eb in segments():
        d = np.array([(ev[b][eb][k] - ev[a][ea][k]) / 1e3 for k in minutes])
        rows[label] = {"median_us": float(np.median(d)), "p90_us": float(np.percentile(d, 90))}
    period = np.diff([ev["pool"]["step"][k] for k in minutes]) / 1e3
    rows["minute (pool step to pool step)"] = {
        "median_us": float(np.median(period)),
        "p90_us": float(np.percentile(period, 90)),
    }
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--houses", type=int, default=100)
    ap.add_argument("--minutes", type=int, default=600)
    ap.add_argument("--scenario", default="case3")
    ap.add_argument("--skip", type=int, default=60, help="first minutes left out")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        traces_dir = Path(tmp) / "trace"
        traces_dir.mkdir()
        scenario, out = ROOT / f"deploy/scenarios/{args.scenario}.toml", Path(tmp) / "out"
        cmd = [sys.executable, "-P", "-m", "pvcosim", "run", str(scenario), "--out", str(out),
               "--houses", str(args.houses), "--pools", "1", "--minutes", str(args.minutes),
               "--warmup", "0", "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet"]  # fmt: skip
        env = {**os.environ, "PVCOSIM_TRACE_DIR": str(traces_dir)}
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
        traces = {
            "pool": json.loads((traces_dir / "pool-1.json").read_text()),
            "grid": json.loads((traces_dir / "grid.json").read_text()),
            "controller": json.loads((traces_dir / "controller.json").read_text()),
        }
        plan_first = min(int(a) for _, what, a in traces["pool"] if what == "step")
    rows = analyse(traces, plan_first, args.skip)
    steps = sum(v["median_us"] for k, v in rows.items() if k.endswith(" step"))
    for label, v in rows.items():
        print(f"{label:40s} median {v['median_us']:7.0f} us   p90 {v['p90_us']:7.0f} us")
    print(f"{'the three steps (medians)':40s}        {steps:7.0f} us")
    write_result(f"minute_trace_{args.scenario}", {"houses": args.houses, "minutes": args.minutes,
                                  "scenario": args.scenario, "segments": rows})  # fmt: skip


if __name__ == "__main__":
    main()
