"""Benchmark: how much a live monitor slows a running co-simulation.

Runs the Case 1 day (100 houses by default) through ``pvcosim run`` with nothing attached,
with ``pvcosim monitor`` (the minute line: grid, flexibility, status) and with a monitor that
also prints every house-state message (``pvcosim/*/data/houses/*``), interleaved over
``--repeat`` rounds so that drift of the shared machine hits every variant alike. Each monitor
is started right after the launcher and attaches as soon as the router listens, so it watches
the whole day. Records the lockstep wall time (``metrics.json: wall_s``); the slowdown is the
median with a monitor over the median without. Writes ``benchmarks/results/monitor_<houses>.json``.

    python benchmarks/monitor_overhead.py [--houses 100] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_common import free_port, write_result

ROOT = Path(__file__).resolve().parents[1]
#: A minute line of ``pvcosim monitor`` (its time of day, then the step).
MINUTE_LINE = re.compile(r"^ *(d\d+ )?\d\d:\d\d(:\d\d)? +-?\d+ ")
VARIANTS = {
    "none": None,
    "monitor": [],
    "monitor_houses": ["pvcosim/case1/data/houses/*"],
}


def one_run(houses: int, minutes: int, monitor_args: list[str] | None) -> dict:
    router = f"tcp/127.0.0.1:{free_port()}"
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        cmd = [
            sys.executable, "-P", "-m", "pvcosim", "run", str(ROOT / "deploy/scenarios/case1.toml"),
            "--out", str(out), "--houses", str(houses), "--minutes", str(minutes),
            "--warmup", "0", "--router", router, "--quiet",
        ]  # fmt: skip
        run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        mon = None
        mon_path = Path(tmp) / "monitor.txt"
        if monitor_args is not None:
            cred = out / "monitor.json"  # the run's monitor identity, while it runs
            deadline = time.monotonic() + 60
            while not cred.exists() and run.poll() is None and time.monotonic() < deadline:
                time.sleep(0.02)
            with mon_path.open("w") as mon_file:  # a file: a full pipe would stall the monitor
                mon = subprocess.Popen(
                    [sys.executable, "-P", "-m", "pvcosim", "monitor", "--credentials", str(cred),
                     "--seconds", "600", *monitor_args],
                    stdout=mon_file, stderr=subprocess.DEVNULL,
                )  # fmt: skip
        try:
            _, err = run.communicate(timeout=900)
            if run.returncode != 0:
                raise RuntimeError(f"pvcosim run failed: {err[-2000:]}")
            lines = 0
            if mon is not None:
                mon.wait(timeout=60)
                lines = sum(1 for ln in mon_path.read_text().splitlines() if MINUTE_LINE.match(ln))
        finally:
            for p in (run, mon):
                if p is not None and p.poll() is None:
                    p.kill()
                    p.wait()
        m = json.loads((out / "metrics.json").read_text())
    return {"lockstep_wall_s": m["wall_s"], "monitor_lines": lines}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--houses", type=int, default=100)
    ap.add_argument("--minutes", type=int, default=1440)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    runs: dict[str, list[dict]] = {v: [] for v in VARIANTS}
    for r in range(args.repeat):
        for name, extra in VARIANTS.items():
            res = one_run(args.houses, args.minutes, extra)
            runs[name].append(res)
            print(f"round {r + 1} {name:15s} {res['lockstep_wall_s']:6.2f} s "
                  f"({res['monitor_lines']} monitor lines)", flush=True)  # fmt: skip
    base = statistics.median(x["lockstep_wall_s"] for x in runs["none"])
    summary = {}
    for name, rs in runs.items():
        med = statistics.median(x["lockstep_wall_s"] for x in rs)
        summary[name] = {
            "median_wall_s": med,
            "walls_s": [x["lockstep_wall_s"] for x in rs],
            "slowdown_pct": 100.0 * (med / base - 1.0),
        }
    result = {
        "houses": args.houses,
        "minutes": args.minutes,
        "repeat": args.repeat,
        "variants": summary,
    }
    write_result(f"monitor_{args.houses}", result)
    print("| monitor | median day [s] | slowdown |")
    print("| --- | --- | --- |")
    for name, v in summary.items():
        print(f"| {name} | {v['median_wall_s']:.2f} | {v['slowdown_pct']:+.1f} % |")


if __name__ == "__main__":
    main()
