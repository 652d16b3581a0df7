"""Benchmark: the Case 1 day with every model stepped in one process, no bus.

The same service classes the processes run (``BuildingPool`` around ``HousePool``, ``PvService``,
``GridService``, ``ControllerService``) are built from the same plan
(:func:`pvcosim.plan.make_plan`) and their ``setup()``/``step()`` are called directly, in the
stage order of the scenario's schedule, with the input dicts the bus would deliver (the lags of
:func:`pvcosim.bus.lockstep.input_lags`: an earlier stage's output of minute k, the same or a
later stage's of minute k-1). Nothing is encoded, sent or recorded. The weather of minute k is
the orchestrator's payload (``WEATHER_FIELDS`` as floats).

Then it runs ``pvcosim run`` on the same scenario and checks that the bus voltages and the house
powers of the first ``--check-minutes`` minutes are equal (exactly, or to ``--tol``), and reports
coupling overhead = lockstep ``wall_s`` of ``pvcosim run`` / in-process time - 1. Peak RSS of the
building pool process (``VmHWM``) is sampled from ``/proc`` while ``pvcosim run`` works.

    python benchmarks/in_process.py [--houses 100 1000] [--minutes 1440] [--check-minutes 300]
        [--pairs 5] [--scenario deploy/scenarios/case3.toml] [--step-s 60]

Writes ``benchmarks/results/in_process.json`` (``in_process_<scenario>.json`` for another
``--scenario``); ``benchmarks/coupling_report.py`` merges it into ``coupling.json``.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from bench_common import free_port, service_pids, write_result

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "deploy/scenarios/case1.toml"


def rss_kb(field: str = "VmRSS", pid: int | str = "self") -> int:
    """A memory field of /proc/<pid>/status in kB (0 if the process is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def build_plan(houses: int, minutes: int, pools: int = 1, scenario_path: Path = SCENARIO,
               overrides: dict | None = None):  # fmt: skip
    from pvcosim.plan import make_plan
    from pvcosim.scenario import load

    # No warm-up: a benchmark day is 1440 stepped minutes (docs/performance.md).
    overrides = {"houses.count": houses, "run.minutes": minutes, "deploy.pools": pools,
                 "run.warmup_min": 0, **(overrides or {})}  # fmt: skip
    s = load(scenario_path, overrides)
    return make_plan(s, "inproc", out_dir=tempfile.gettempdir())


def make_models(plan, names=None):
    """Every simulator participant of the plan (or those in ``names``), set up."""
    from pvcosim.services.building_pool.service import BuildingPool
    from pvcosim.services.controller.service import ControllerService
    from pvcosim.services.grid.service import GridService
    from pvcosim.services.pv.service import PvService

    classes = {
        "building_pool": BuildingPool,
        "pv": PvService,
        "grid": GridService,
        "controller": ControllerService,
    }
    models = {}
    for p in plan.participants:
        cls = classes.get(p["kind"])
        if cls is not None and (names is None or p["name"] in names):
            m = cls(plan, p["name"])
            m.setup()
            models[p["name"]] = m
    return models


def weather_of(plan):
    """The orchestrator's weather message of step k (the weather at the run's step, as
    ``Orchestrator.release`` computes it)."""
    from pvcosim.interfaces import WEATHER_FIELDS
    from pvcosim.timebase import data_step
    from pvcosim.weather.sources import load_weather
    from pvcosim.weather.steps import weather_at_steps

    s = plan.scenario
    w = load_weather(dict(s["weather"]), s["run"]["seed"], plan.clock.data_span()[1])
    ks = list(plan.clock.step_range())
    d = np.array([data_step(k, plan.clock.step_s) for k in ks], dtype=np.int64)
    at = weather_at_steps(w, plan.clock.step_s, d)
    row = {k: i for i, k in enumerate(ks)}
    return lambda k: {"step": k, "sender": "orchestrator",
                      **{f: float(at[f][row[k]]) for f in WEATHER_FIELDS}}  # fmt: skip


class InProcessRun:
    """The lockstep without a bus: stages in order, inputs looked up by (topic, sender, minute)."""

    def __init__(self, plan, check_minutes: int = 0, codec: bool = False):
        from pvcosim.bus.lockstep import input_lags

        self.plan = plan
        self.models = make_models(plan)
        self.weather = weather_of(plan)
        self.lags = {n: input_lags(plan, m.kind) for n, m in self.models.items()}
        self.stages = [
            [n for kind in stage for n in plan.names_of(kind) if n in self.models]
            for stage in plan.schedule.stages
        ]
        self.check_minutes = check_minutes
        self.codec = codec  # round-trip every payload through the bus codec (msgpack)
        self.v_pu: list[np.ndarray] = []
        self.p_house: list[np.ndarray] = []

    def run(self) -> float:
        from pvcosim.bus.codec import decode, encode

        plan = self.plan
        first = plan.clock.first_step
        store: dict[tuple[str, str], dict[int, dict]] = {}
        t0 = time.perf_counter()
        for k in plan.clock.step_range():
            store[("weather", "orchestrator")] = {k: self.weather(k)}
            for stage in self.stages:
                for name in stage:
                    if not plan.schedule.acts_at(self.models[name].kind, k):
                        continue  # the controller between its periods
                    inputs: dict[str, dict] = {}
                    for topic, sender, lag in self.lags[name]:
                        want = k - lag
                        sent = want >= first and plan.schedule.produces_at(sender, want)
                        msg = store[(topic, sender)][want] if sent else None
                        inputs.setdefault(topic, {})[sender] = msg
                    out = self.models[name].step(k, inputs)
                    for topic, payload in out.items():
                        msg = {"step": k, "sender": name, **payload}
                        if self.codec:
                            msg = decode(encode(msg))
                        series = store.setdefault((topic, name), {})
                        series[k] = msg
                        series.pop(k - 2, None)
            if k - first < self.check_minutes:
                grid = store[("grid", "grid")][k]
                self.v_pu.append(np.array(grid["v_pu"], dtype=float))
                p = np.zeros(plan.n_houses)
                for name in plan.names_of("building_pool"):
                    msg = store[("houses", name)][k]
                    p[np.asarray(msg["house"]) - 1] = msg["p_kw"]
                self.p_house.append(p)
        return time.perf_counter() - t0

    def close(self) -> None:
        for m in self.models.values():
            m.close()


def in_process(
    houses: int,
    minutes: int,
    check_minutes: int,
    codec: bool = False,
    scenario: Path = SCENARIO,
    step_s: int = 60,
) -> dict:
    import fmpy  # noqa: F401 - imported before the baseline so RSS counts the models only

    import pvcosim.services.building_pool.service  # noqa: F401
    import pvcosim.services.controller.service  # noqa: F401
    import pvcosim.services.grid.service  # noqa: F401

    rss0 = rss_kb()
    t0 = time.perf_counter()
    plan = build_plan(houses, minutes, scenario_path=scenario, overrides={"run.step_s": step_s})
    r = InProcessRun(plan, plan.clock.steps_in(check_minutes), codec=codec)
    setup_s = time.perf_counter() - t0
    rss_setup = rss_kb()
    try:
        wall = r.run()
    finally:
        r.close()
    return {
        "houses": houses,
        "minutes": minutes,
        "step_s": step_s,
        "steps": plan.clock.steps,
        "codec_roundtrip": codec,
        "wall_s": wall,
        "setup_s": setup_s,
        "ms_per_minute": 1000.0 * wall / minutes,
        "ms_per_step": 1000.0 * wall / plan.clock.steps,
        "rss_before_models_kb": rss0,
        "rss_after_setup_kb": rss_setup,
        "peak_rss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        "model_rss_per_house_kb": (rss_setup - rss0) / houses,
        "_v_pu": np.array(r.v_pu),
        "_p_house": np.array(r.p_house),
    }


class HwmSampler(threading.Thread):
    """Samples VmHWM of every descendant of a process, by the service module in its cmdline."""

    def __init__(self, pid: int):
        super().__init__(daemon=True)
        self.pid = pid
        self.hwm: dict[str, int] = {}
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.5):
            for name, c in service_pids(self.pid).items():
                v = rss_kb("VmHWM", c)
                self.hwm[name] = max(self.hwm.get(name, 0), v)


def pvcosim_run(
    houses: int, minutes: int, pools: int = 1, scenario: Path = SCENARIO, step_s: int = 60
) -> dict:
    """``pvcosim run`` of the same scenario; returns timings, peak RSS and the checked columns."""
    import pyarrow.parquet as pq

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        cmd = [
            sys.executable, "-P", "-m", "pvcosim", "run", str(scenario), "--out", str(out),
            "--houses", str(houses), "--pools", str(pools), "--minutes", str(minutes),
            "--warmup", "0", "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet",
            "--step-s", str(step_s),
        ]  # fmt: skip
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        sampler = HwmSampler(proc.pid)
        sampler.start()
        stdout, stderr = proc.communicate()
        sampler.stop.set()
        total = time.perf_counter() - t0
        if proc.returncode != 0:
            raise RuntimeError(f"pvcosim run failed: {stderr.decode()[-2000:]}")
        m = json.loads((out / "metrics.json").read_text())
        bus = pq.read_table(out / "bus.parquet", columns=["t_s", "bus", "v_pu"]).to_pandas()
        house = pq.read_table(out / "house.parquet", columns=["t_s", "house", "p_kw"]).to_pandas()
    bus = bus.sort_values(["t_s", "bus"])
    house = house.sort_values(["t_s", "house"])
    steps = minutes * 60 // step_s
    nb = bus["bus"].nunique()
    return {
        "houses": houses,
        "pools": pools,
        "minutes": minutes,
        "step_s": step_s,
        "steps": steps,
        "lockstep_wall_s": m["wall_s"],
        "command_s": total,
        "ms_per_minute": 1000.0 * m["wall_s"] / minutes,
        "ms_per_step": 1000.0 * m["wall_s"] / steps,
        "peak_rss_kb": sampler.hwm,
        "_v_pu": bus["v_pu"].to_numpy().reshape(-1, nb),
        "_p_house": house["p_kw"].to_numpy().reshape(-1, houses),
    }


def compare(a: dict, b: dict, n: int) -> dict:
    """Largest absolute differences of the first n steps' bus voltages and house powers."""
    dv = np.abs(a["_v_pu"][:n] - b["_v_pu"][:n])
    dp = np.abs(a["_p_house"][:n] - b["_p_house"][:n])
    return {
        "steps_compared": int(min(len(a["_v_pu"]), len(b["_v_pu"]), n)),
        "max_abs_dv_pu": float(dv.max()),
        "max_abs_dp_kw": float(dp.max()),
        "identical": bool((dv == 0).all() and (dp == 0).all()),
    }


def public(row: dict) -> dict:
    return {k: v for k, v in row.items() if not k.startswith("_")}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--houses", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--minutes", type=int, default=1440)
    ap.add_argument("--check-minutes", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=1, help="in-process repetitions (best kept)")
    ap.add_argument("--pairs", type=int, default=1,
                    help="in-process and pvcosim runs taken in turn this many times; the pair "
                    "of the median coupling is reported, every pair's figures kept")  # fmt: skip
    ap.add_argument("--tol", type=float, default=1e-12)
    ap.add_argument("--no-pvcosim", action="store_true", help="in-process only")
    ap.add_argument("--scenario", type=Path, default=SCENARIO)
    ap.add_argument("--step-s", type=int, default=60, help="run.step_s of both runs")
    ap.add_argument("--no-codec", action="store_true", help="skip the msgpack round-trip run")
    ap.add_argument("--name", default=None, help="results file name (default from the scenario)")
    args = ap.parse_args()
    args.scenario = args.scenario.resolve()
    rows = []
    for h in args.houses:
        pairs = []  # (in-process, pvcosim) runs taken one right after the other
        for _ in range(args.pairs):
            runs = [
                in_process(
                    h, args.minutes, args.check_minutes, scenario=args.scenario, step_s=args.step_s
                )  # fmt: skip
                for _ in range(args.repeat)
            ]
            ip = min(runs, key=lambda r: r["wall_s"])
            pv = None
            if not args.no_pvcosim:
                pv = pvcosim_run(h, args.minutes, scenario=args.scenario, step_s=args.step_s)
            pairs.append((ip, pv))
        if args.no_pvcosim:
            ip, pv = pairs[0]
        else:  # the pair of the median coupling: drift of the machine hits both of a pair
            pairs.sort(key=lambda p: p[1]["ms_per_step"] - p[0]["ms_per_step"])
            ip, pv = pairs[len(pairs) // 2]
        codec = (
            None
            if args.no_codec
            else in_process(
                h, args.minutes, 0, codec=True, scenario=args.scenario, step_s=args.step_s
            )
        )
        row = {"houses": h, "minutes": args.minutes, "step_s": args.step_s,
               "in_process": public(ip)}  # fmt: skip
        row["in_process_codec"] = None if codec is None else public(codec)
        rt = "-" if codec is None else f"{codec['wall_s']:6.2f} s"
        print(
            f"houses {h:5d}  in-process {ip['wall_s']:6.2f} s  (+msgpack round trip "
            f"{rt})  model RSS {ip['model_rss_per_house_kb']:.0f} kB/house",
            flush=True,
        )
        if not args.no_pvcosim:
            if len(pairs) > 1:
                row["pairs"] = [
                    {"in_process_s": a["wall_s"], "pvcosim_lockstep_s": b["lockstep_wall_s"],
                     "coupling_ms_per_step": b["ms_per_step"] - a["ms_per_step"]}
                    for a, b in pairs
                ]  # fmt: skip
                print(f"houses {h:5d}  {len(pairs)} pairs, coupling [ms a step]: "
                      + ", ".join(f"{p['coupling_ms_per_step']:.2f}" for p in row["pairs"]),
                      flush=True)  # fmt: skip
            cmp = compare(ip, pv, args.check_minutes * 60 // args.step_s)
            ok = cmp["max_abs_dv_pu"] <= args.tol and cmp["max_abs_dp_kw"] <= args.tol
            row["pvcosim"] = public(pv)
            row["check"] = {**cmp, "tol": args.tol, "ok": ok}
            row["coupling_overhead"] = pv["lockstep_wall_s"] / ip["wall_s"] - 1.0
            # the issue-14 figure: pvcosim's step time less the in-process step time [ms]
            row["coupling_ms_per_step"] = pv["ms_per_step"] - ip["ms_per_step"]
            pool_kb = max((v for k, v in pv["peak_rss_kb"].items() if "pool" in k), default=0)
            row["pool_process_peak_rss_kb"] = pool_kb
            row["pool_peak_rss_per_house_kb"] = pool_kb / h
            print(
                f"houses {h:5d}  pvcosim run {pv['lockstep_wall_s']:6.2f} s "
                f"(command {pv['command_s']:.2f} s)  "
                f"overhead {100 * row['coupling_overhead']:.0f} % "
                f"({row['coupling_ms_per_step']:.2f} ms a step)"
                f"  check {cmp}  pool VmHWM {pool_kb / 1024:.0f} MB",
                flush=True,
            )
        rows.append(row)
    stem = "" if args.scenario == SCENARIO else "_" + args.scenario.stem
    stem += "" if args.step_s == 60 else f"_step{args.step_s}"
    stem += "_no_pvcosim" if args.no_pvcosim else ""
    write_result(
        args.name or f"in_process{stem}",
        {"scenario": str(args.scenario.relative_to(ROOT)), "rows": rows},
    )


if __name__ == "__main__":
    main()
