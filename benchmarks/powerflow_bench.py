"""Benchmark: power-flow time per simulated minute, ours beside pandapower, and LinDistFlow.

For each feeder (IEEE 33-bus, IEEE 69-bus, a synthetic radial feeder of 1000 buses) it runs
``--minutes`` minutes whose per-bus loads follow a seeded multiplicative random walk (a few %
per minute, clipped to 0.5 .. 1.5 x the standard load) and times, per minute:

- ``nr_model``: :meth:`pvcosim.grid.powerflow.PowerFlowModel.solve` (network prepared
  once), warm-started from the previous minute: what the grid service does;
- ``nr_warm``: the one-shot :func:`pvcosim.grid.powerflow.newton_raphson` (prepares the
  network on every call), warm-started likewise;
- ``nr_flat``: the same from a flat start;
- ``pp_warm``: ``pandapower.runpp(net, algorithm="nr", init="results")`` on the same network
  built by :func:`pvcosim.grid.pandapower_io.to_pandapower` (load update not timed); ``pp_flat``
  with ``init="flat"``; both with ``tolerance_mva`` equal to our tolerance (1e-6 kVA) and
  ``numba=False`` (numba is not installed here; pandapower would fall back anyway);
- ``lin``: :meth:`pvcosim.grid.lindistflow.LinDistFlow.voltages` (surrogate built once;
  build time reported separately).

Medians over the minutes are written to ``benchmarks/results/powerflow.json`` and printed as a
markdown table; the largest |V| difference between ours and pandapower over all minutes and
the largest surrogate error are recorded too. A benchmark, not a test.

    python benchmarks/powerflow_bench.py [--minutes 200] [--seed 1]
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import platform
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

from pvcosim.grid.feeders import ieee33, ieee69, synthetic_radial
from pvcosim.grid.lindistflow import LinDistFlow, surrogate_error
from pvcosim.grid.pandapower_io import to_pandapower
from pvcosim.grid.powerflow import PowerFlowModel, newton_raphson

ROOT = Path(__file__).resolve().parents[1]
TOL_KVA = 1e-6


def load_walk(feeder, minutes: int, seed: int, step: float = 0.03):
    """Per-minute loads: each bus's factor does a random walk of ``step`` (std) a minute."""
    rng = np.random.default_rng(seed)
    steps = rng.normal(0.0, step, (minutes, feeder.n_bus))
    factor = np.clip(np.exp(np.cumsum(steps, axis=0)), 0.5, 1.5)
    return factor * feeder.p_kw, factor * feeder.q_kvar


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def bench_feeder(feeder, minutes: int, seed: int) -> dict:
    import pandapower as pp

    p, q = load_walk(feeder, minutes, seed)
    t = {k: [] for k in ("nr_model", "nr_warm", "nr_flat", "pp_warm", "pp_flat", "lin")}
    model = PowerFlowModel(feeder)
    iters_warm, iters_flat, pp_iters = [], [], []
    dv_pp = 0.0
    lin_err = 0.0

    t0 = time.perf_counter()
    lin = LinDistFlow(feeder)
    lin_build = time.perf_counter() - t0

    net = to_pandapower(feeder)
    load_pos = feeder.index_of(net.load.bus.to_numpy() + 1)
    tol_mva = TOL_KVA / 1e3
    v_prev = th_prev = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        # one untimed warm-up of everything (imports, caches)
        newton_raphson(feeder, p[0], q[0])
        pp.runpp(net, algorithm="nr", tolerance_mva=tol_mva, numba=False)
        lin.voltages(p[0], q[0])
        for k in range(minutes):
            s = time.perf_counter()
            res_m = model.solve(p[k], q[k], v0=v_prev, theta0=th_prev, tol_kva=TOL_KVA)
            t["nr_model"].append(time.perf_counter() - s)
            s = time.perf_counter()
            res = newton_raphson(feeder, p[k], q[k], v0=v_prev, theta0=th_prev, tol_kva=TOL_KVA)
            assert np.array_equal(res_m.v_pu, res.v_pu)  # the same solve
            t["nr_warm"].append(time.perf_counter() - s)
            res.raise_if_failed(f"{feeder.name} minute {k}")
            iters_warm.append(res.iterations)
            v_prev, th_prev = res.v_pu, res.theta_rad

            s = time.perf_counter()
            flat = newton_raphson(feeder, p[k], q[k], tol_kva=TOL_KVA)
            t["nr_flat"].append(time.perf_counter() - s)
            iters_flat.append(flat.iterations)

            net.load["p_mw"] = p[k, load_pos] / 1e3
            net.load["q_mvar"] = q[k, load_pos] / 1e3
            s = time.perf_counter()
            pp.runpp(net, algorithm="nr", init="results", tolerance_mva=tol_mva, numba=False)
            t["pp_warm"].append(time.perf_counter() - s)
            pp_iters.append(int(net._ppc["iterations"]) if "iterations" in net._ppc else -1)
            vm_pp = net.res_bus.vm_pu.loc[feeder.bus - 1].to_numpy()
            dv_pp = max(dv_pp, float(np.abs(vm_pp - res.v_pu).max()))

            s = time.perf_counter()
            pp.runpp(net, algorithm="nr", init="flat", tolerance_mva=tol_mva, numba=False)
            t["pp_flat"].append(time.perf_counter() - s)

            s = time.perf_counter()
            v_lin = lin.voltages(p[k], q[k])
            t["lin"].append(time.perf_counter() - s)
            lin_err = max(lin_err, surrogate_error(res.v_pu, v_lin, feeder.bus)["max_abs_pu"])
    out = {
        "feeder": feeder.name,
        "n_bus": feeder.n_bus,
        "minutes": minutes,
        **{f"{k}_ms": 1e3 * statistics.median(v) for k, v in t.items()},
        **{f"{k}_p90_ms": 1e3 * float(np.percentile(v, 90)) for k, v in t.items()},
        "nr_warm_iterations_median": statistics.median(iters_warm),
        "nr_flat_iterations_median": statistics.median(iters_flat),
        "pp_warm_iterations_median": statistics.median(pp_iters),
        "lin_build_ms": 1e3 * lin_build,
        "max_abs_dv_vs_pandapower_pu": dv_pp,
        "max_surrogate_error_pu": lin_err,
    }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks/results/powerflow.json")
    args = ap.parse_args(argv)
    import pandapower
    import scipy

    feeders = [ieee33(), ieee69(), synthetic_radial(1000, seed=3)]
    rows = [bench_feeder(f, args.minutes, args.seed) for f in feeders]
    doc = {
        "date": dt.date.today().isoformat(),
        "machine": {
            "cpu": _cpu(),
            "cpus": __import__("os").cpu_count(),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "pandapower": pandapower.__version__,
            "numba": False,
        },
        "settings": {"tol_kva": TOL_KVA, "load_step_std": 0.03, "seed": args.seed},
        "rows": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=2) + "\n")
    print(
        "| feeder | buses | NR prepared, warm [ms] | NR one-shot, warm [ms] | iters | "
        "NR flat [ms] | pandapower warm [ms] | "
        "pandapower flat [ms] | LinDistFlow [ms] | max dV vs pp [p.u.] | max lin err [p.u.] |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['feeder']} | {r['n_bus']} | {r['nr_model_ms']:.3f} | {r['nr_warm_ms']:.3f} | "
            f"{r['nr_warm_iterations_median']:g} | {r['nr_flat_ms']:.3f} | "
            f"{r['pp_warm_ms']:.2f} | {r['pp_flat_ms']:.2f} | {r['lin_ms']:.4f} | "
            f"{r['max_abs_dv_vs_pandapower_pu']:.1e} | {r['max_surrogate_error_pu']:.4f} |"
        )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
