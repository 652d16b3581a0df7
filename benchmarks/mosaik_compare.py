"""Benchmark: the same Case 1 simulators coupled by mosaik 3 against ``pvcosim run``.

Wraps the pvcosim service classes as mosaik simulators (``benchmarks/mosaik_sims.py``): one
weather simulator (the orchestrator's part), one per building pool, PV, grid and controller, with
the controller's commands fed back time-shifted (``time_shifted=True``, ``initial_data`` None:
the commands of minute k apply at k+1, as on the bus). Two modes: one process per simulator
(mosaik's ``cmd`` starter, TCP + JSON) and, for reference, all simulators in mosaik's own process
(``python`` starter, no serialisation). In the same script run it runs ``pvcosim run`` for the
same houses and minutes and checks that the bus voltages and house powers of every simulated
minute are equal. Needs mosaik, which is not a pvcosim dependency: run it from a separate venv::

    python3 -m venv .venv-mosaik   # from the checkout; any folder outside the project venv
    .venv-mosaik/bin/pip install -e . mosaik mosaik-api-v3
    .venv-mosaik/bin/python benchmarks/mosaik_compare.py --houses 100 --minutes 1440

Writes ``benchmarks/results/mosaik_compare.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_common import RESULTS, write_result  # noqa: E402
from in_process import build_plan, compare, public, pvcosim_run  # noqa: E402


def mosaik_run(houses: int, minutes: int, mode: str, pools: int = 1, check: int = 1440) -> dict:
    import mosaik

    with tempfile.TemporaryDirectory() as tmp:
        plan = build_plan(houses, minutes, pools)
        plan_path = Path(tmp) / "plan.json"
        plan.save(plan_path)
        record = str(Path(tmp) / "grid.npz")
        if mode == "cmd":
            conf = {"Sim": {"cmd": f"{sys.executable} {HERE / 'mosaik_sims.py'} %(addr)s"}}
        else:
            conf = {"Sim": {"python": "mosaik_sims:PvcosimSim"}}
        t0 = time.perf_counter()
        # init() builds the models (10,000 FMU instances take ~15 s): more than mosaik's
        # default 10 s start timeout.
        world = mosaik.World(conf, mosaik_config={"start_timeout": 600, "stop_timeout": 60})
        js = mode == "cmd"
        ents = {}

        def start(kind, name, **kw):
            sim = world.start("Sim", sim_id=name, kind=kind, name=name, plan=str(plan_path),
                              json=js, **kw)  # fmt: skip
            ents[name] = sim.Model()
            return ents[name]

        weather = start("weather", "orchestrator")
        pools_e = [start("building_pool", n) for n in plan.names_of("building_pool")]
        pv = start("pv", "pv")
        grid = start("grid", "grid", record=record, record_minutes=min(minutes, check))
        ctrl = start("controller", "controller")
        for p in pools_e:
            world.connect(weather, p, "weather")
            world.connect(p, grid, "houses")
            world.connect(p, ctrl, "houses")
            world.connect(ctrl, p, "commands", time_shifted=True, initial_data={"commands": None})
        world.connect(weather, pv, "weather")
        world.connect(pv, grid, "pv")
        world.connect(grid, ctrl, "grid")
        setup_s = time.perf_counter() - t0
        t1 = time.perf_counter()
        world.run(until=minutes, print_progress=False)
        wall = time.perf_counter() - t1
        rec = np.load(record)
        v_pu, p_house = rec["v_pu"], rec["p_house"]
    return {
        "mode": mode,
        "houses": houses,
        "minutes": minutes,
        "wall_s": wall,
        "setup_s": setup_s,
        "ms_per_minute": 1000.0 * wall / minutes,
        "s_per_day": 1440.0 * wall / minutes,
        "_v_pu": v_pu,
        "_p_house": p_house,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--houses", type=int, nargs="+", default=[100])
    ap.add_argument("--minutes", type=int, nargs="+", default=[1440],
                    help="minutes per house count (one value or one per --houses)")  # fmt: skip
    ap.add_argument("--modes", nargs="+", default=["cmd", "python"])
    ap.add_argument("--tol", type=float, default=1e-12)
    ap.add_argument("--check-minutes", type=int, default=1440,
                    help="minutes whose voltages and house powers are compared (the grid "
                    "simulator records them and saves them when mosaik stops it)")  # fmt: skip
    args = ap.parse_args()
    mins = args.minutes * len(args.houses) if len(args.minutes) == 1 else args.minutes
    rows = []
    for h, n in zip(args.houses, mins, strict=True):
        pv = pvcosim_run(h, n)
        row = {"houses": h, "minutes": n, "pvcosim": public(pv)}
        print(f"houses {h:5d}  minutes {n}  pvcosim run {pv['lockstep_wall_s']:6.2f} s", flush=True)
        for mode in args.modes:
            m = mosaik_run(h, n, mode, check=args.check_minutes)
            cmp = compare(m, pv, min(n, args.check_minutes))
            cmp["ok"] = cmp["max_abs_dv_pu"] <= args.tol and cmp["max_abs_dp_kw"] <= args.tol
            row[f"mosaik_{mode}"] = {**public(m), "check": cmp}
            row[f"mosaik_{mode}_over_pvcosim"] = m["wall_s"] / pv["lockstep_wall_s"]
            print(
                f"houses {h:5d}  mosaik {mode:6s} {m['wall_s']:6.2f} s (setup {m['setup_s']:.2f})"
                f"  x{m['wall_s'] / pv['lockstep_wall_s']:.2f} of pvcosim  check {cmp}",
                flush=True,
            )
        rows.append(row)
    import mosaik

    path = RESULTS / "mosaik_compare.json"
    if path.exists():  # keep the rows of house counts not run this time
        done = {r["houses"] for r in rows}
        old = [r for r in json.loads(path.read_text())["rows"] if r["houses"] not in done]
        rows = sorted(old + rows, key=lambda r: r["houses"])
    mosaik_version = getattr(mosaik, "__version__", "3.x")
    # the venv as a path relative to the checkout, or only its name: no machine path in results
    prefix, root = Path(sys.prefix).resolve(), Path(__file__).resolve().parents[1]
    venv = str(prefix.relative_to(root)) if prefix.is_relative_to(root) else prefix.name
    write_result("mosaik_compare", {"mosaik": mosaik_version, "venv": venv, "rows": rows})


if __name__ == "__main__":
    main()
