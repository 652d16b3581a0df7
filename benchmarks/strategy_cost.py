"""Benchmark: what the strategy API costs per controller step, beside the bare procurement.

The controller's work of one minute on the same inputs (house states of a random community in
every group, the grid's voltages and sensitivities), at 100 and 1,000 houses:

- ``bare``: what the controller service did before the strategy API (issue 12): classify the
  units (:class:`pvcosim.control.voltage_control.Units`), the house sensitivities and
  :func:`pvcosim.control.voltage_control.procure`, the flexibility of the groups;
- ``runner``: :meth:`pvcosim.control.enforce.StrategyRunner.step` with the paper's ``priority``
  strategy: the observation, the strategy (the same procurement), the check of its commands,
  the enforcement (a second classification at the new setpoints) and the payloads;
- ``runner`` with ``local_droop``, ``broadcast`` and ``precool``, for scale.

Writes ``benchmarks/results/strategy_cost.json`` and prints the table (median of ``--repeat``
timings of ``--n`` steps each).

    python benchmarks/strategy_cost.py [--n 500] [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from bench_common import write_result

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_strategies import grid_msg, random_houses  # noqa: E402

from pvcosim.control import flexibility as fx  # noqa: E402
from pvcosim.control import voltage_control as vc  # noqa: E402
from pvcosim.control.enforce import StrategyRunner  # noqa: E402
from pvcosim.plan import make_plan  # noqa: E402
from pvcosim.scenario import from_dict  # noqa: E402


def plan_of(n: int, strategy: str):
    s = from_dict(
        {
            "run": {"minutes": 60, "warmup_min": 0},
            "houses": {"count": n},
            "controller": {"mode": "voltage_support", "strategy": strategy},
        }
    )
    return make_plan(s, "bench")


def bare_step(
    runner: StrategyRunner, h: dict, grid: dict, settings: vc.ControlSettings, rates
) -> None:
    """The pre-API controller step: groups, learned zone rates, sensitivities, the comfort
    guard (on by default), procurement, flexibility."""
    st = runner.setup
    hvac = vc.Units.from_state(
        h["hvac_on"], h["hvac_lockout_s"], h["t_zone_c"], h["hvac_setpoint_c"],
        st.hvac_deadband_c, h["hvac_mode"], h["p_hvac_nom_kw"],
    )  # fmt: skip
    dhw = vc.Units.from_state(
        h["dhw_on"], h["dhw_lockout_s"], h["t_tank_c"], h["dhw_setpoint_c"],
        st.dhw_deadband_c, -1, h["p_dhw_nom_kw"],
    )  # fmt: skip
    b = runner.bus_index_of_house[h["house"] - 1]
    dv_dp, dv_dq = grid["dv_dp_pu_per_kw"], grid["dv_dq_pu_per_kvar"]
    sens = vc.house_sensitivity(dv_dp, dv_dq, b, runner.scale, runner.pf)
    rates.update(h["hvac_on"], h["t_zone_c"])
    allowed = {d: vc.comfort_guard(hvac, rates, d, st.min_on_min, st.min_off_min, 0.0)
               for d in (vc.ON, vc.OFF)}  # fmt: skip
    res = vc.procure(float(grid["v_pu"][runner.control]), sens, hvac, dhw, settings, allowed)
    fx.available_flexibility(hvac.group, h["p_hvac_nom_kw"])
    fx.available_flexibility(dhw.group, h["p_dhw_nom_kw"])
    res.used_kw()


def timed(fn, n: int, repeat: int) -> float:
    """Median time of one call [ms] over ``repeat`` batches of ``n``."""
    fn()  # warm
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t0) / n * 1e3)
    return statistics.median(out)


def measure(houses: int, n: int, repeat: int) -> dict:
    """One row of the table: every variant on the same community."""
    rng = np.random.default_rng(0)
    h = random_houses(rng, houses)
    grid = grid_msg(0.98)  # under the 1 +- 0.0125 band of Case 3: the procurement works
    weather = {"ghi_w_m2": 500.0}
    runners = {
        s: StrategyRunner(plan_of(houses, s))
        for s in ("priority", "local_droop", "broadcast", "precool")
    }
    settings = runners["priority"].strategy.settings
    row = {"houses": houses}
    rates = vc.ZoneRates()
    row["bare_ms"] = timed(
        lambda: bare_step(runners["priority"], h, grid, settings, rates), n, repeat
    )
    for name, r in runners.items():
        minutes = iter(range(10**9))
        row[f"{name}_ms"] = timed(
            lambda r=r, m=minutes: r.step(next(m) % 1440, h, grid, weather), n, repeat
        )
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rows = [measure(houses, args.n, args.repeat) for houses in (100, 1000)]
    names = ("bare", "priority", "local_droop", "broadcast", "precool")
    print(f"{'houses':>7} " + " ".join(f"{n:>12}" for n in names) + "   [ms per step]")
    for r in rows:
        print(f"{r['houses']:>7} " + " ".join(f"{r[n + '_ms']:12.3f}" for n in names))
    write_result("strategy_cost", {"n": args.n, "repeat": args.repeat, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
