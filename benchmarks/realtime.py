"""A run held to the wall clock with a device in the loop (issue 14, docs/realtime.md).

Runs a Case 3 evening (from 18:00, after ``--warmup`` unpaced minutes) twice through
``pvcosim run`` at ``--step-s`` steps:

1. the baseline: as fast as it goes (no pacing), the same houses and minutes, its lockstep
   time per step;
2. ``--realtime FACTOR`` with house 1's thermostat the stand-in device
   (docs/examples/device_thermostat.py, its own process, zenoh and msgpack only).

It prints and writes (``benchmarks/results/realtime.json``) the paced run's lag per step
(``realtime.csv``: when every simulator had reported the step, after the end of its slot;
negative: within the slot) and release delay (how late the orchestrator released a step after
its slot began), as median, 99th percentile and maximum, and the steps that ended after their
slot. (That pacing changes no result is tests/test_realtime.py's.)

    python benchmarks/realtime.py [--houses 100] [--minutes 10] [--step-s 1] [--factor 1]
        [--warmup 10]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
from bench_common import free_port, write_result

ROOT = Path(__file__).resolve().parents[1]
CASE3 = ROOT / "deploy" / "scenarios" / "case3.toml"
DEVICE = ROOT / "docs" / "examples" / "device_thermostat.py"


def run_args(args, out: Path) -> list[str]:
    return [sys.executable, "-P", "-m", "pvcosim", "run", str(CASE3), "--out", str(out), "--router",
            f"tcp/127.0.0.1:{free_port()}", "--quiet", "--houses", str(args.houses),
            "--minutes", str(args.minutes), "--warmup", str(args.warmup),
            "--step-s", str(args.step_s), "--set", "run.start_minute=1080"]  # fmt: skip


def paced_with_device(args, out: Path) -> float:
    """The paced run with the device; returns the command's wall time [s]."""
    t0 = time.perf_counter()
    cmd = run_args(args, out) + ["--realtime", str(args.factor), "--device", "1"]
    launcher = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    device = None
    try:
        for line in launcher.stdout:
            if line.startswith("external device-1: join with "):
                break
        else:
            raise SystemExit(f"no join line: {launcher.stderr.read()}")
        join = line.split("join with ", 1)[1].split()
        device = subprocess.Popen([sys.executable, str(DEVICE), *join], stderr=subprocess.PIPE,
                                  text=True)  # fmt: skip
        drain = threading.Thread(target=launcher.stdout.read)
        drain.start()
        if launcher.wait(timeout=24 * 3600) != 0:
            raise SystemExit(f"the paced run failed: {launcher.stderr.read()}")
        drain.join()
        if device.wait(timeout=60) != 0:
            raise SystemExit(f"the device failed: {device.stderr.read()}")
    finally:
        for p in (launcher, device):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
    return time.perf_counter() - t0


def stats(x: np.ndarray) -> dict[str, float]:
    return {
        "median_ms": 1000 * float(np.median(x)),
        "p99_ms": 1000 * float(np.percentile(x, 99)),
        "max_ms": 1000 * float(x.max()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--houses", type=int, default=100)
    ap.add_argument("--minutes", type=int, default=10)
    ap.add_argument("--step-s", type=int, default=1)
    ap.add_argument("--factor", type=float, default=1.0)
    ap.add_argument("--warmup", type=int, default=10)
    ap.add_argument("--name", default="realtime")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="pvcosim-realtime-") as tmp:
        fast, paced = Path(tmp) / "fast", Path(tmp) / "paced"
        t0 = time.perf_counter()
        res = subprocess.run(run_args(args, fast), capture_output=True, text=True)
        if res.returncode != 0:
            raise SystemExit(f"the baseline failed: {res.stderr}")
        fast_cmd_s = time.perf_counter() - t0
        paced_cmd_s = paced_with_device(args, paced)
        rows = pd.read_csv(paced / "realtime.csv")
        fast_m = json.loads((fast / "metrics.json").read_text())
        paced_m = json.loads((paced / "metrics.json").read_text())
        steps_total = (args.minutes + args.warmup) * 60 // args.step_s
    slot_s = args.step_s / args.factor
    lag, late = rows.lag_s.to_numpy(), rows.release_late_s.to_numpy()
    body = {
        "houses": args.houses,
        "minutes": args.minutes,
        "warmup_min": args.warmup,
        "step_s": args.step_s,
        "factor": args.factor,
        "slot_s": slot_s,
        "paced_steps": len(rows),
        "lag": stats(lag),
        "release_late": stats(late),
        "steps_after_their_slot": int((lag > 0).sum()),
        "steps_more_than_100ms_behind": int((lag > 0.1).sum()),
        "baseline_wall_s": fast_m["wall_s"],
        "baseline_ms_per_step": 1000 * fast_m["wall_s"] / steps_total,
        "baseline_command_s": fast_cmd_s,
        "paced_wall_s": paced_m["wall_s"],
        "paced_command_s": paced_cmd_s,
    }
    write_result(args.name, body)
    print(f"| {args.houses} houses, {args.minutes} min at {args.step_s}-s steps, x{args.factor:g}"
          f" | lag median {body['lag']['median_ms']:.1f} ms, p99 {body['lag']['p99_ms']:.1f} ms,"
          f" max {body['lag']['max_ms']:.1f} ms | release late p99 "
          f"{body['release_late']['p99_ms']:.2f} ms, max {body['release_late']['max_ms']:.2f} ms"
          f" | {body['steps_after_their_slot']} of {len(rows)} steps after their slot"
          f" | unpaced {body['baseline_ms_per_step']:.2f} ms/step |")  # fmt: skip


if __name__ == "__main__":
    main()
