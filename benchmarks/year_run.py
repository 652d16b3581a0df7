"""Benchmark: a year of Case 1 through ``pvcosim run``, its memory over time, beside the
in-process run of the same models.

Runs ``pvcosim run deploy/scenarios/case1.toml --houses H --days D --checkpoint-every 1440``
from 1 January on the shipped Tucson typical year (``weather.source = "epw"``,
``houses.hvac_mode = "auto"``: heating in winter, cooling in summer), with the scenario's
warm-up day and pre-warm days, and samples the resident memory (``VmRSS``) of every service
every ``--sample-s`` seconds: the memory is flat if no service grows after its first week.
Beside it, in the same script, the same models stepped in one process (no bus:
``benchmarks/in_process.py``) over ``--baseline-days`` days of the same scenario give the
cost of the models alone per simulated day.

    python benchmarks/year_run.py [--houses 100] [--days 365] [--baseline-days 3]
    python benchmarks/year_run.py --houses 1000 --days 7 --name year_run_1000_week

Writes ``benchmarks/results/<name>.json`` (default ``year_run``); the results folder of the
run is kept with ``--keep DIR`` (its ``pvcosim report`` draws the year figures).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from bench_common import free_port, service_pids, write_result
from in_process import InProcessRun, build_plan, rss_kb

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "deploy/scenarios/case1.toml"
YEAR = {"weather.source": '"epw"', "weather.date": '"01-01"', "houses.hvac_mode": '"auto"'}


class RssTimeline(threading.Thread):
    """``VmRSS`` of every service of a run (by its ``--name``) every ``every_s`` seconds."""

    def __init__(self, pid: int, every_s: float):
        super().__init__(daemon=True)
        self.pid, self.every_s = pid, every_s
        self.samples: list[tuple[float, dict[str, int]]] = []
        self.stop = threading.Event()

    def run(self) -> None:
        t0 = time.monotonic()
        while not self.stop.wait(self.every_s):
            row = {name: rss_kb("VmRSS", c) for name, c in service_pids(self.pid).items()}
            if row:
                self.samples.append((time.monotonic() - t0, row))


def pvcosim_year(houses: int, days: int, every_s: float, keep: Path | None) -> dict:
    tmp = tempfile.mkdtemp(prefix="pvcosim-year-")
    out = Path(tmp) / "out"
    sets = [a for k, v in YEAR.items() for a in ("--set", f"{k}={v}")]
    cmd = [sys.executable, "-P", "-m", "pvcosim", "run", str(SCENARIO), "--out", str(out),
           "--houses", str(houses), "--days", str(days), "--checkpoint-every", "1440",
           "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet", *sets]  # fmt: skip
    try:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        timeline = RssTimeline(proc.pid, every_s)
        timeline.start()
        _stdout, stderr = proc.communicate()
        timeline.stop.set()
        total = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"pvcosim run failed: {stderr.decode()[-2000:]}")
        m = json.loads((out / "metrics.json").read_text())
        peak = json.loads((out / "logs" / "peak_rss.json").read_text())
        n_days = sum(1 for _ in open(out / "days.csv")) - 1
        files = len(list((out / "house.parquet").glob("day-*.parquet")))
        if keep is not None:
            shutil.rmtree(keep, ignore_errors=True)
            shutil.copytree(out, keep)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    # flat memory: every service's RSS at the end against its RSS once a week had passed
    after_week = [row for t, row in timeline.samples if t >= total * min(1.0, 7.0 / days)]
    first = after_week[0] if after_week else (timeline.samples[0][1] if timeline.samples else {})
    last = timeline.samples[-1][1] if timeline.samples else {}
    # (a run of a week or less has no "after the first week": None)
    growth = {n: (last[n] - first[n]) / 1024.0 for n in last if n in first} if days > 7 else None
    return {
        "houses": houses,
        "days": days,
        "recorded_days": n_days,
        "house_day_files": files,
        "command_s": total,
        "lockstep_wall_s": m["wall_s"],
        "s_per_simulated_day": m["wall_s"] / (days + 1),  # + the warm-up day
        "peak_rss_mib": peak,
        "rss_growth_after_first_week_mib": growth,
        "rss_timeline_mib": [
            (round(t, 1), {k: round(v / 1024.0, 1) for k, v in row.items()})
            for t, row in timeline.samples[:: max(1, len(timeline.samples) // 60)]
        ],
        "metrics": {k: m[k] for k in ("min_voltage_pu", "max_voltage_pu", "hvac_cycles_per_unit")},
    }


def in_process_days(houses: int, days: int) -> dict:
    from pvcosim.scenario import parse_assignment

    overrides = dict(parse_assignment(f"{k}={v}") for k, v in YEAR.items())
    plan = build_plan(houses, 1440 * days, overrides=overrides)
    r = InProcessRun(plan, 0)
    try:
        wall = r.run()
    finally:
        r.close()
    return {"houses": houses, "days": days, "wall_s": wall, "s_per_simulated_day": wall / days}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--houses", type=int, default=100)
    ap.add_argument("--days", type=int, default=365)
    ap.add_argument("--baseline-days", type=int, default=3)
    ap.add_argument("--sample-s", type=float, default=10.0)
    ap.add_argument("--name", default="year_run")
    ap.add_argument("--keep", type=Path, default=None, help="keep the results folder here")
    a = ap.parse_args()
    base = in_process_days(a.houses, a.baseline_days)
    print(f"in-process: {base['s_per_simulated_day']:.2f} s per simulated day "
          f"({a.houses} houses, {a.baseline_days} days)")  # fmt: skip
    run = pvcosim_year(a.houses, a.days, a.sample_s, a.keep)
    print(f"pvcosim run: {a.days} days of {a.houses} houses in {run['command_s']:.0f} s "
          f"(lockstep {run['lockstep_wall_s']:.0f} s, {run['s_per_simulated_day']:.2f} s per "
          f"simulated day); peak RSS {run['peak_rss_mib']}; growth after the first week "
          f"{run['rss_growth_after_first_week_mib']} MiB")  # fmt: skip
    write_result(a.name, {"in_process": base, "pvcosim": run})


if __name__ == "__main__":
    main()
