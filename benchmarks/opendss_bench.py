"""Benchmark: the OpenDSS engine's step cost beside pvcosim's Newton-Raphson (the baseline).

Per simulated minute, with per-bus loads following the seeded random walk of
``powerflow_bench.load_walk`` (3 % a minute, 0.5-1.5 x the standard load), medians over
``--minutes``:

- ``ieee33``: :meth:`PowerFlowModel.solve` warm (what the grid service does on the pvcosim
  engine) beside :meth:`OpenDssEngine.solve` of the same feeder as a balanced OpenDSS circuit
  (every bus's load shared among its three phases: 99 node loads set each minute), and the
  largest difference of their voltages;
- ``ieee123``: :meth:`OpenDssEngine.solve` with every loaded node's load changed each minute,
  the whole :meth:`ThreePhaseGrid.step` (the solve, the seven regulators' compensated
  voltages and pvcosim's rule, the phasors, the unbalance) and the LinDistFlow surrogate and
  sensitivities of its positive-sequence feeder (the rest of the grid service's step);
- ``sensitivity_123``: how well those sensitivities (what the controller predicts with)
  match OpenDSS's own at the monitored bus and phase (:func:`sensitivity_123`).

Written to ``benchmarks/results/opendss.json`` and printed as a markdown table. A benchmark,
not a test::

    python benchmarks/opendss_bench.py [--minutes 500] [--seed 1]
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import platform
import statistics
import time
from pathlib import Path

import numpy as np
from powerflow_bench import load_walk

from pvcosim.grid.feeders import ieee33
from pvcosim.grid.lindistflow import LinDistFlow, surrogate_error
from pvcosim.grid.opendss import OpenDssEngine, dss_script_of, read_network
from pvcosim.grid.powerflow import PowerFlowModel
from pvcosim.grid.three_phase import RegulatorRule, ThreePhaseGrid

ROOT = Path(__file__).resolve().parents[1]


def _ms(times: list[float]) -> float:
    return 1e3 * statistics.median(times)


def bench_33(minutes: int, seed: int) -> dict:
    feeder = ieee33()
    p, q = load_walk(feeder, minutes, seed)
    model, engine = PowerFlowModel(feeder), OpenDssEngine(feeder)
    t_nr, t_dss, worst = [], [], 0.0
    v0 = th0 = None
    for k in range(minutes):
        t = time.perf_counter()
        res = model.solve(p[k], q[k], v0=v0, theta0=th0, tol_kva=1e-6)
        t_nr.append(time.perf_counter() - t)
        v0, th0 = res.v_pu, res.theta_rad
        pn, qn = np.repeat(p[k][:, None] / 3, 3, 1), np.repeat(q[k][:, None] / 3, 3, 1)
        t = time.perf_counter()
        v = engine.solve(pn, qn)
        t_dss.append(time.perf_counter() - t)
        worst = max(worst, float(np.abs(v - res.v_pu[:, None]).max()))
    return {"nr_ms": _ms(t_nr), "opendss_ms": _ms(t_dss), "max_dv_pu": worst}


def bench_123(minutes: int, seed: int) -> dict:
    net = read_network(dss_script_of("ieee123"))
    p_node, q_node = net.node_loads()
    nodes = (p_node != 0) | (q_node != 0)
    rng = np.random.default_rng(seed)
    walk = np.clip(np.exp(np.cumsum(rng.normal(0, 0.03, (minutes, *p_node.shape)), 0)), 0.5, 1.5)
    engine = OpenDssEngine(net, load_nodes=nodes)
    grid = ThreePhaseGrid(OpenDssEngine(net, load_nodes=nodes),
                          RegulatorRule(True, 60.0, 0.0, 1, math.inf))  # fmt: skip
    lin = LinDistFlow(net.feeder)
    control = [int(net.feeder.index_of(85))]
    t_solve, t_step, t_lin, moves = [], [], [], 0
    for k in range(minutes):
        pk, qk = p_node * walk[k], q_node * walk[k]
        t = time.perf_counter()
        engine.solve(pk, qk)
        t_solve.append(time.perf_counter() - t)
        t = time.perf_counter()
        res = grid.step(pk, qk, 60.0, None)
        t_step.append(time.perf_counter() - t)
        moves += sum(res.moves.values())
        t = time.perf_counter()
        v_lin = lin.voltages(pk.sum(axis=1), qk.sum(axis=1) - net.capacitor_kvar())
        surrogate_error(res.v_pu, v_lin, bus=net.feeder.bus)
        lin.sensitivities(v_pu=res.v_pu, rows=control)
        t_lin.append(time.perf_counter() - t)
    return {"loads_set": int(nodes.sum()), "opendss_solve_ms": _ms(t_solve),
            "three_phase_step_ms": _ms(t_step), "lindistflow_ms": _ms(t_lin),
            "tap_moves": moves}  # fmt: skip


def sensitivity_123(monitored: str = "85", phase: int = 2, step_kw: float = 10.0) -> dict:
    """The controller's sensitivities on the 123-node feeder against the engine's: the
    positive-sequence LinDistFlow's change of the monitored bus's voltage per kW at each
    loaded node's bus, beside OpenDSS's own (a ``step_kw`` rise of that node's load, solved
    again) at the monitored phase, at the script's loads. Their correlation over the nodes,
    the median ratio, and the ratio of their sums (every node at once)."""
    net = read_network(dss_script_of("ieee123"))
    p, q = net.node_loads()
    nodes = (p != 0) | (q != 0)
    engine = OpenDssEngine(net, load_nodes=nodes)
    v0 = engine.solve(p, q)
    row = net.bus_names.index(monitored)
    dv_dp, _ = LinDistFlow(net.feeder).sensitivities(v_pu=np.nanmean(v0, axis=1), rows=[row])
    fd, lin = [], []
    for b, ph in zip(*np.nonzero(nodes), strict=True):
        dp = p.copy()
        dp[b, ph] += step_kw
        fd.append((engine.solve(dp, q)[row, phase] - v0[row, phase]) / step_kw)
        lin.append(dv_dp[0][b])
    fd, lin = np.array(fd), np.array(lin)
    return {
        "bus": monitored,
        "phase": "abc"[phase],
        "nodes": len(fd),
        "correlation": float(np.corrcoef(fd, lin)[0, 1]),
        "median_ratio": float(np.median(lin / fd)),
        "sum_ratio": float(lin.sum() / fd.sum()),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="OpenDSS step cost beside Newton-Raphson")
    ap.add_argument("--minutes", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    out = {
        "date": dt.date.today().isoformat(),
        "python": platform.python_version(),
        "minutes": a.minutes,
        "ieee33": bench_33(a.minutes, a.seed),
        "ieee123": bench_123(a.minutes, a.seed),
        "sensitivity_123": sensitivity_123(),
    }
    path = ROOT / "benchmarks" / "results" / "opendss.json"
    path.write_text(json.dumps(out, indent=2) + "\n")
    b33, b123 = out["ieee33"], out["ieee123"]
    print("| feeder | NR prepared, warm [ms] | OpenDSS solve [ms] | OpenDSS grid step [ms] | "
          "LinDistFlow + sensitivities [ms] | max \\|V_dss - V_nr\\| [p.u.] |")  # fmt: skip
    print("| --- | --- | --- | --- | --- | --- |")
    print(f"| ieee33 (balanced) | {b33['nr_ms']:.3f} | {b33['opendss_ms']:.3f} | - | - | "
          f"{b33['max_dv_pu']:.1e} |")  # fmt: skip
    print(f"| ieee123 ({b123['loads_set']} node loads) | - | {b123['opendss_solve_ms']:.3f} | "
          f"{b123['three_phase_step_ms']:.3f} | {b123['lindistflow_ms']:.3f} | - |")  # fmt: skip
    sens = out["sensitivity_123"]
    print(f"\nsurrogate dV/dP at bus {sens['bus']} (phase {sens['phase']}) against OpenDSS's, "
          f"{sens['nodes']} nodes: correlation {sens['correlation']:.2f}, median ratio "
          f"{sens['median_ratio']:.2f}, ratio of sums {sens['sum_ratio']:.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
