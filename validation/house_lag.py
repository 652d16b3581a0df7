"""Calibration and thermal-lag measurements of the house model (docs/calibration.md).

Every number of docs/calibration.md's baseline, shed-persistence, peak and Case 1 / Case 4
tables is printed (and written as JSON with ``--json``) by one of these commands, run from the
checkout with its venv::

    .venv/bin/python validation/house_lag.py baseline --json baseline.json
    .venv/bin/python validation/house_lag.py shed --json shed.json
    .venv/bin/python validation/house_lag.py budget --json budget.json
    .venv/bin/python validation/house_lag.py peak RUN_DIR            # house_peak_kw of a run
    .venv/bin/python validation/house_lag.py cost                    # stepping cost
    .venv/bin/python validation/house_lag.py cases --out DIR --port 7740 --seeds 2019 2020 2021
    .venv/bin/python validation/house_lag.py summarise DIR [DIR_OLD] --json cases.json

``baseline``, ``shed`` and ``budget`` step the 100 houses in-process
(``pvcosim.houses.pool.HousePool``, the class the building pool service runs; Case 1 has no
controller commands, so this is the Case 1 run's house side) with the defaults' warm-up: the
pool's pre-warm-up when it is created (``houses.prewarm_days``, default 3; ``--prewarm-days``)
and ``--warmup-min`` (default 1440) minutes before minute 0. ``cases`` runs whole co-simulations
of deploy/scenarios/case1.toml and case4.toml (copies with ``run.seed`` and ``run.warmup_min``
set, the default pre-warm-up, written into DIR) one at a time with ``pvcosim run``;
``summarise`` reads their result folders. The old model's numbers come from the same commands
run on a copy of the tree at the old commit (``git archive``; see docs/calibration.md); that
tree has no pre-warm-up, so its warm-up is ``--warmup-min`` alone.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SETPOINT_C = 23.0


def _scenario(seed: int, warmup_min: int, prewarm_days: int | None = None) -> dict:
    """The default scenario with ``run.seed``, ``run.warmup_min`` and, when given,
    ``houses.prewarm_days`` (otherwise the default; a tree without that key, such as the old
    model's, gets none)."""
    from pvcosim.scenario import from_dict

    d: dict = {"run": {"seed": seed, "warmup_min": warmup_min}}
    if prewarm_days is not None:
        d["houses"] = {"prewarm_days": prewarm_days}
    return from_dict(d)


def _pool_and_weather(s: dict):
    from pvcosim.houses.pool import HousePool
    from pvcosim.plan import house_bus_of
    from pvcosim.timebase import data_span
    from pvcosim.weather.sources import load_weather

    try:
        from pvcosim.timebase import minute_bounds
    except ImportError:  # a tree from before houses.prewarm_days (the old model's)
        minute_bounds = None
    run = s["run"]
    if minute_bounds is not None:
        b = minute_bounds(s)  # the pool pre-warms its houses (houses.prewarm_days) when created
        _, hi = data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])
    else:
        first = int(run["start_minute"]) - int(run["warmup_min"])
        _, hi = data_span(first, int(run["warmup_min"]) + int(run["minutes"]))
    weather = load_weather(dict(s["weather"]), run["seed"], hi)
    n = int(s["houses"]["count"])
    return HousePool(s, np.arange(1, n + 1), house_bus_of(s)), weather


def _node_names(pool) -> list[tuple[str, str]]:
    """(temperature variable, capacitance parameter) of every capacitive envelope node."""
    names = set(pool.fmus._vr_map)
    out = []
    for c in sorted(n for n in names if n.startswith("c_") and n.endswith("_j_k")):
        t = "t_" + c[2:-4] + "_c"
        if t in names:
            out.append((t, c))
    return out


# ------------------------------------------------------------------------------------- baseline
def baseline(seed: int = 2019, warmup_min: int = 1440, prewarm_days: int | None = None) -> dict:
    """Case 1 day in-process: run-time range, cycles, excursion, energy, peak, eq (1) fit."""
    from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime
    from pvcosim.timebase import data_minute

    s = _scenario(seed, warmup_min, prewarm_days)
    pool, weather = _pool_and_weather(s)
    n = len(pool.ids)
    keys = ("hvac_on", "t_zone_c", "p_kw", "p_hvac_kw", "p_dhw_kw")
    rec = {k: np.zeros((n, 1440)) for k in keys}
    extra = ("t_attic_c", "t_wall_out_c", "t_roof_c", "t_slab_c", "t_star_c", "q_cool_kw")
    have = [k for k in extra if k in pool.fmus._vr_map]
    rec.update({k: np.zeros((n, 1440)) for k in have})
    prev_on = np.zeros(n, bool)
    try:
        for k in range(-warmup_min, 1440):
            out = pool.step(k, weather.at(data_minute(k)), None)
            if k < 0:
                prev_on = np.asarray(out["hvac_on"], bool)
                continue
            for key in keys:
                rec[key][:, k] = out[key]
            if have:
                got = pool.fmus.get(have)
                for key in have:
                    rec[key][:, k] = got[key]
        params = pool.params
    finally:
        pool.close()
    on = rec["hvac_on"].astype(bool)
    prev = np.concatenate([prev_on[:, None], on[:, :-1]], axis=1)
    starts = (on & ~prev).sum(axis=1)
    hourly_x = on.mean(axis=0).reshape(24, 60).mean(axis=1)
    half = 0.5 * float(s["houses"]["deadband_c"])
    exc = float(np.max(np.abs(rec["t_zone_c"] - SETPOINT_C) - half, initial=0.0))
    n_h, x_h = hourly_cycles_and_runtime(on)
    fitted = fit_nmax(n_h, x_h)
    drawn = params["nmax_cyc_h"]
    mean_house = rec["p_kw"].mean(axis=0)
    peak15 = float(mean_house.reshape(96, 15).mean(axis=1).max())
    vint = np.asarray(params["iecc_vintage"])
    hvac_kwh = rec["p_hvac_kw"].sum(axis=1) / 60.0
    dhw_kwh = rec["p_dhw_kw"].sum(axis=1) / 60.0
    out = {
        "seed": seed,
        "warmup_min": warmup_min,
        "prewarm_days": s["houses"].get("prewarm_days", 0),
        "runtime_fraction_hourly_min": float(hourly_x.min()),
        "runtime_fraction_hourly_max": float(hourly_x.max()),
        "runtime_fraction_hourly": [round(float(x), 3) for x in hourly_x],
        "cycles_per_unit_day": float(starts.mean()),
        "cycles_per_unit_range": [int(starts.min()), int(starts.max())],
        "zone_excursion_max_c": exc,
        "hvac_kwh_per_house_day": float(hvac_kwh.mean()),
        "hvac_kwh_range": [float(hvac_kwh.min()), float(hvac_kwh.max())],
        "hvac_kwh_by_vintage": {
            str(v): float(hvac_kwh[vint == v].mean()) for v in sorted(set(vint.tolist()))
        },
        "dhw_kwh_per_house_day": float(dhw_kwh.mean()),
        "hvac_kw_hourly_mean_house": [
            round(float(x), 3) for x in rec["p_hvac_kw"].mean(axis=0).reshape(24, 60).mean(axis=1)
        ],
        "house_peak_kw_15min": peak15,
        "house_peak_hour": float(np.argmax(mean_house.reshape(96, 15).mean(axis=1)) / 4.0),
        "nmax_fitted_range": [float(np.nanmin(fitted)), float(np.nanmax(fitted))],
        "nmax_ratio_median": float(np.nanmedian(fitted / drawn)),
        "nmax_ratio_range": [float(np.nanmin(fitted / drawn)), float(np.nanmax(fitted / drawn))],
        "nmax_corr": float(np.corrcoef(fitted, drawn)[0, 1]),
        "c_zone_mj_k_range": [
            float(np.min(params["c_zone_j_k"]) / 1e6),
            float(np.max(params["c_zone_j_k"]) / 1e6),
        ],
    }
    for key in have:
        if key.startswith("t_"):
            out[f"{key}_max_mean_house"] = float(rec[key].mean(axis=0).max())
            out[f"{key}_hour_of_max"] = float(np.argmax(rec[key].mean(axis=0)) / 60.0)
    if "t_star_c" in have:  # interior surfaces against the zone air in the evening
        ev = slice(18 * 60, 20 * 60)
        out["t_star_minus_zone_18_20h_k"] = float(
            (rec["t_star_c"][:, ev] - rec["t_zone_c"][:, ev]).mean()
        )
    if "t_attic_c" in have:
        t_out = np.array([weather.at(k)["t_out_c"] for k in range(1440)])
        out["t_out_max_c"] = float(t_out.max())
        attic_max = float(rec["t_attic_c"].mean(axis=0).max())
        out["attic_minus_outdoor_at_peak_k"] = attic_max - float(t_out.max())
    return out


# ------------------------------------------------------------------------------------- budget
BUDGET_NAMES = ("t_zone_c", "t_star_c", "t_wall_in_c", "t_wall_out_c", "t_ceil_c",
                "t_ceil_top_c", "t_slab_c", "q_solar_w", "q_internal_w", "q_cool_kw")  # fmt: skip


def budget(seed: int = 2019, warmup_min: int = 1440, prewarm_days: int | None = None) -> dict:
    """Daily sensible heat budget of the conditioned space per house [kWh_th], Case 1.

    Heat into the conditioned nodes through each path, from the recorded node temperatures:
    windows' transmitted solar, internal gains, infiltration and ventilation
    ``ua_vent (T_out - T_zone)``, window conduction ``ua_win (T_out - T_star)``, walls
    ``ua_wall (T_wall_out - T_wall_in)``, ceiling ``ua_ceil (T_ceil_top - T_ceil)``, slab
    ``ua_slab_ground (T_ground - T_slab) + ua_slab_edge (T_out - T_slab)``; and the sensible
    heat the heat pumps removed (``q_cool_kw``). Means per IECC edition and over all houses.
    """
    from pvcosim.timebase import data_minute

    s = _scenario(seed, warmup_min, prewarm_days)
    pool, weather = _pool_and_weather(s)
    n = len(pool.ids)
    rec = {k: np.zeros((n, 1440)) for k in BUDGET_NAMES}
    t_out, t_gnd = np.zeros(1440), np.zeros(1440)
    try:
        for k in range(-warmup_min, 1440):
            w = weather.at(data_minute(k))
            pool.step(k, w, None)
            if k >= 0:
                got = pool.fmus.get(BUDGET_NAMES)
                for key in BUDGET_NAMES:
                    rec[key][:, k] = got[key]
                t_out[k], t_gnd[k] = w["t_out_c"], w["t_ground_c"]
        p = pool.params
    finally:
        pool.close()

    def kwh(w_per_minute):
        return w_per_minute.sum(axis=1) / 60.0 / 1000.0

    g = {k: np.asarray(v, float)[:, None] for k, v in p.items() if k.startswith("ua_")}
    flows = {
        "window_solar": kwh(rec["q_solar_w"]),
        "internal": kwh(rec["q_internal_w"]),
        "infiltration_ventilation": kwh(g["ua_vent_w_k"] * (t_out - rec["t_zone_c"])),
        "window_conduction": kwh(g["ua_win_w_k"] * (t_out - rec["t_star_c"])),
        "walls": kwh(g["ua_wall_w_k"] * (rec["t_wall_out_c"] - rec["t_wall_in_c"])),
        "ceiling": kwh(g["ua_ceil_w_k"] * (rec["t_ceil_top_c"] - rec["t_ceil_c"])),
        "slab": kwh(
            g["ua_slab_ground_w_k"] * (t_gnd - rec["t_slab_c"])
            + g["ua_slab_edge_w_k"] * (t_out - rec["t_slab_c"])
        ),  # fmt: skip
        "sensible_cooling_removed": kwh(1000.0 * rec["q_cool_kw"]),
    }
    vint = np.asarray(p["iecc_vintage"])
    out = {"seed": seed, "warmup_min": warmup_min, "kwh_th_per_house_day": {}}
    out["prewarm_days"] = s["houses"].get("prewarm_days", 0)
    out["kwh_th_per_house_day"]["all"] = {k: round(float(v.mean()), 2) for k, v in flows.items()}
    for v in sorted(set(vint.tolist())):
        sel = vint == v
        out["kwh_th_per_house_day"][str(v)] = {
            k: round(float(x[sel].mean()), 2) for k, x in flows.items()
        }
    return out


# ------------------------------------------------------------------------------------- shed
def shed(
    seed: int = 2019, warmup_min: int = 1440, start_hours=(18.0, 19.0), prewarm_days=None
) -> dict:
    """Shed persistence: each unit is switched off from mid-band once after ``start_hour``.

    Two copies of the 100 houses are stepped side by side: the baseline (Case 1, thermostats
    only) and the shed copy, in which from ``start_hour`` on every house whose unit is running,
    free of its lock-out and at or below the setpoint (the middle of its band, still inside it)
    gets one off command; its thermostat then keeps it off until the zone reaches the upper
    bound. Per house: minutes off; the cooling the baseline delivered meanwhile (the thermal
    energy deferred) and its electricity; the extra heat held by the shed house when its unit
    restarts, sum of C_i (T_i,shed - T_i,base) over the envelope nodes (what the house stored
    in place of the cooling). Natural off periods of the baseline (lower to upper bound) that
    end in the two hours after ``start_hour`` are given for comparison, and the eq (1)-(2)
    estimate of an off time from mid-band, 1 / (8 Nmax X) h at run-time fraction X.
    """
    from pvcosim.timebase import data_minute

    res = {"seed": seed, "warmup_min": warmup_min, "start_hours": {}}
    res["prewarm_days"] = _scenario(seed, warmup_min, prewarm_days)["houses"].get("prewarm_days", 0)
    for start_hour in start_hours:
        s = _scenario(seed, warmup_min, prewarm_days)
        base, weather = _pool_and_weather(s)
        pool, _ = _pool_and_weather(s)
        n = len(pool.ids)
        nodes = _node_names(pool)
        temps = [t for t, _ in nodes]
        cap = {t: np.asarray(pool.params[c], float) for t, c in nodes}
        k0 = int(round(start_hour * 60))
        state = np.zeros(n, int)  # 0 not yet, 1 commanded, 2 off, 3 back on
        t_off = np.full(n, -1)
        minutes_off = np.full(n, np.nan)
        deferred_th = np.zeros(n)
        deferred_el = np.zeros(n)
        extra_heat = np.full(n, np.nan)
        cmd = np.zeros(n, np.int64)
        natural: list[int] = []
        run_off = np.zeros(n, int)
        was_on = np.zeros(n, bool)
        on_count = np.zeros(n)
        prev_shed = prev_base = {t: np.zeros(n) for t in temps}
        try:
            for k in range(-warmup_min, k0 + 240):
                w = weather.at(data_minute(k))
                msg = None
                if cmd.any():
                    msg = {"house": pool.ids, "hvac_cmd": cmd.copy(),
                           "dhw_cmd": np.zeros(n, np.int64)}  # fmt: skip
                out_b = base.step(k, w, None)
                out = pool.step(k, w, msg)
                cmd[:] = 0
                on_b = np.asarray(out_b["hvac_on"], bool)
                if k0 <= k < k0 + 120:
                    ended = on_b & ~was_on
                    natural.extend(int(v) for v in run_off[ended & (run_off > 0)])
                    on_count += on_b
                run_off = np.where(on_b, 0, run_off + 1)
                was_on = on_b
                if k < k0 - 1:
                    continue
                on = np.asarray(out["hvac_on"], bool)
                off_now = state == 2
                if off_now.any():
                    q_b = base.fmus.get(["q_cool_kw"])["q_cool_kw"]
                    deferred_th[off_now] += q_b[off_now] / 60.0
                    deferred_el[off_now] += (
                        np.asarray(out_b["p_hvac_kw"]) - np.asarray(out["p_hvac_kw"])
                    )[off_now] / 60.0
                started = (state == 1) & ~on & (t_off == k)
                state[started] = 2
                if started.any():  # the first minute off counts too
                    q_b = base.fmus.get(["q_cool_kw"])["q_cool_kw"]
                    deferred_th[started] += q_b[started] / 60.0
                    deferred_el[started] += (
                        np.asarray(out_b["p_hvac_kw"]) - np.asarray(out["p_hvac_kw"])
                    )[started] / 60.0
                back = (state == 2) & on
                if back.any():
                    # undo this minute (already running again) from the deferred sums
                    q_b = base.fmus.get(["q_cool_kw"])["q_cool_kw"]
                    deferred_th[back] -= q_b[back] / 60.0
                    deferred_el[back] -= (
                        np.asarray(out_b["p_hvac_kw"]) - np.asarray(out["p_hvac_kw"])
                    )[back] / 60.0
                    # heat held at the end of the last minute off: previous minute's states
                    e = np.zeros(n)
                    for t in temps:
                        e += cap[t] * (prev_shed[t] - prev_base[t])
                    extra_heat[back] = e[back] / 3.6e6
                    minutes_off[back] = k - t_off[back]
                    state[back] = 3
                prev_shed = pool.fmus.get(temps)
                prev_base = base.fmus.get(temps)
                ready = (state == 0) & on & (np.asarray(out["hvac_lockout_s"]) == 0)
                tz = np.asarray(out["t_zone_c"])
                ready &= (tz <= SETPOINT_C) & (tz > SETPOINT_C - 0.25)
                if ready.any():
                    cmd[ready] = -1
                    t_off[ready] = k + 1
                    state[ready] = 1
            nmax = np.asarray(pool.params["nmax_cyc_h"])
        finally:
            pool.close()
            base.close()
        done = np.isfinite(minutes_off)
        x = on_count / 120.0
        est = 60.0 / (8.0 * nmax * np.maximum(x, 1e-3))
        res["start_hours"][str(start_hour)] = {
            "houses_shed": int(done.sum()),
            "minutes_off_median": float(np.median(minutes_off[done])),
            "minutes_off_p10_p90": [float(np.percentile(minutes_off[done], q)) for q in (10, 90)],
            "minutes_off_mean": float(np.mean(minutes_off[done])),
            "eq2_estimate_minutes_median": float(np.median(est)),
            "runtime_fraction_mean": float(x.mean()),
            "natural_off_minutes_median": float(np.median(natural)) if natural else None,
            "deferred_cooling_kwh_th_median": float(np.median(deferred_th[done])),
            "deferred_cooling_kwh_th_sum": float(np.sum(deferred_th[done])),
            "deferred_electric_kwh_median": float(np.median(deferred_el[done])),
            "deferred_electric_kwh_sum": float(np.sum(deferred_el[done])),
            "extra_heat_held_kwh_th_median": float(np.median(extra_heat[done])),
            "nodes": temps,
        }
    return res


# ------------------------------------------------------------------------------------- peak
def peak(run_dir: Path) -> dict:
    """15-minute coincident peak of the mean house of a run (scenario houses.house_peak_kw)."""
    import pandas as pd

    h = pd.read_parquet(run_dir / "house.parquet", columns=["minute", "p_kw"])
    mean_house = h.groupby("minute")["p_kw"].mean().sort_index().to_numpy()
    m = len(mean_house) // 15 * 15
    blocks = mean_house[:m].reshape(-1, 15).mean(axis=1)
    return {"run": str(run_dir), "house_peak_kw_15min": float(blocks.max()),
            "hour": float(np.argmax(blocks) / 4.0)}  # fmt: skip


# ------------------------------------------------------------------------------------- cost
def cost(reps: int = 5) -> dict:
    """Stepping cost of the building pool's houses [us per house and minute], best of ``reps``.

    The default day's 100 houses stepped in-process by ``HousePool.step`` (the thermostats,
    timers and the FMU calls of the building pool service), with no co-simulated warm-up; their
    pre-warm-up runs when the pool is created and is not timed. The FMU part is the time spent
    in ``HouseFmuSet.step`` (the C loop over the instances' fmi2SetReal / DoStep / GetReal).
    """
    import time

    from pvcosim.timebase import data_minute

    best_pool = best_fmu = float("inf")
    for _ in range(reps):
        pool, weather = _pool_and_weather(_scenario(2019, 0))
        spent = [0.0]
        inner = pool.fmus.step

        def timed(*args, inner=inner, spent=spent, **kwargs):  # (minute, inputs[, step_s])
            t0 = time.perf_counter()
            out = inner(*args, **kwargs)
            spent[0] += time.perf_counter() - t0
            return out

        pool.fmus.step = timed
        t0 = time.perf_counter()
        try:
            for k in range(1440):
                pool.step(k, weather.at(data_minute(k)), None)
        finally:
            total = time.perf_counter() - t0
            pool.close()
        best_pool, best_fmu = min(best_pool, total), min(best_fmu, spent[0])
    n = 100 * 1440
    return {"reps": reps, "pool_step_us_per_house_minute": best_pool / n * 1e6,
            "fmu_us_per_house_minute": best_fmu / n * 1e6}  # fmt: skip


# ------------------------------------------------------------------------------------- cases
def write_case_scenarios(
    out: Path, seeds, warmup_min: int, house_peak_kw: float | None = None
) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for case in (1, 4):
        src = (REPO / "deploy" / "scenarios" / f"case{case}.toml").read_text()
        for seed in seeds:
            text = src.replace("seed = 2019", f"seed = {seed}\nwarmup_min = {warmup_min}", 1)
            if house_peak_kw is not None:
                text = text.replace("count = 100", f"count = 100\nhouse_peak_kw = {house_peak_kw}")
            if text == src or (house_peak_kw is not None and "house_peak_kw" not in text):
                raise RuntimeError(f"case{case}.toml: no 'seed = 2019' / 'count = 100' line")
            p = out / f"case{case}_s{seed}.toml"
            p.write_text(text)
            paths.append(p)
    return paths


def run_cases(
    out: Path, seeds, port: int, warmup_min: int, house_peak_kw: float | None = None
) -> None:
    exe = Path(sys.executable).with_name("pvcosim")
    for p in write_case_scenarios(out, seeds, warmup_min, house_peak_kw):
        res = out / p.stem
        if (res / "metrics.json").exists():
            continue
        cmd = [str(exe), "run", str(p), "--out", str(res), "--quiet",
               "--router", f"tcp/127.0.0.1:{port}"]  # fmt: skip
        print("+", " ".join(cmd), flush=True)
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


BLOCKS = ((0, 6), (6, 12), (12, 15), (15, 18), (18, 21), (21, 24))


def summarise_run(d: Path) -> dict:
    import pandas as pd

    m = json.loads((d / "metrics.json").read_text())
    b = pd.read_parquet(d / "bus.parquet", filters=[("bus", "==", 33)]).set_index("minute")
    v = b["v_pu"].sort_index().to_numpy()
    exc = np.maximum(0.95 - v, 0) + np.maximum(v - 1.05, 0)
    below = v < 0.95
    edges = np.diff(np.r_[0, below.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    sysdf = pd.read_parquet(d / "system.parquet").sort_values("minute")
    h = pd.read_parquet(d / "house.parquet", columns=["minute", "p_hvac_kw", "dhw_on"])
    hvac = h.groupby("minute")["p_hvac_kw"].sum().sort_index().to_numpy()
    hours = np.arange(len(v)) // 60
    blocks = {}
    for a, z in BLOCKS:
        sel = (hours >= a) & (hours < z)
        blocks[f"{a:02d}-{z:02d}"] = {
            "excursion_pu_min": float(exc[sel].sum()),
            "flex_hvac_down_kw": float(sysdf["flex_hvac_down_kw"].to_numpy()[sel].mean()),
            "hvac_kw": float(hvac[sel].mean()),
        }
    return {
        "excursion_pu_min": float(exc.sum()),
        "minutes_below_095": int(below.sum()),
        "episodes": int(len(starts)),
        "longest_episode_min": int((ends - starts).max()) if len(starts) else 0,
        "min_v33_pu": float(v.min()),
        "min_v33_hour": float(np.argmin(v) / 60.0),
        "hvac_cycles_per_unit": m["hvac_cycles_per_unit"],
        "zone_excursion_max_c": m["zone_temp_excursion_max_c"],
        "hvac_switches_against_band": m.get("hvac_switches_against_band"),
        "flex_mean_kw": {
            c: float(sysdf[f"flex_{c}_kw"].mean())
            for c in ("hvac_up", "hvac_down", "dhw_up", "dhw_down")
        },
        "dhw_on_fraction": float(h["dhw_on"].mean()),
        "blocks": blocks,
    }


def summarise(dirs: list[Path]) -> dict:
    out = {}
    for d in dirs:
        runs = {}
        for sub in sorted(p for p in d.iterdir() if (p / "metrics.json").exists()):
            runs[sub.name] = summarise_run(sub)
        out[str(d)] = runs
    return out


def _print_cases(summary: dict) -> None:
    for d, runs in summary.items():
        print(f"== {d}")
        for name, r in runs.items():
            print(
                f"{name:14s} exc {r['excursion_pu_min']:.3f} p.u.-min, {r['minutes_below_095']} min"
                f" <0.95 in {r['episodes']} episodes (longest {r['longest_episode_min']}), "
                f"min {r['min_v33_pu']:.4f} at {r['min_v33_hour']:.1f} h, cycles "
                f"{r['hvac_cycles_per_unit']:.1f}, zone exc {r['zone_excursion_max_c']:.2f} C, "
                f"flex mean {', '.join(f'{k} {v:.0f}' for k, v in r['flex_mean_kw'].items())} kW, "
                f"DHW on {100 * r['dhw_on_fraction']:.1f} %"
            )
            print(
                "   " + "  ".join(
                    f"{k}: {b['excursion_pu_min']:.2f}/{b['flex_hvac_down_kw']:.0f}kW/"
                    f"{b['hvac_kw']:.0f}kW" for k, b in r["blocks"].items()
                )
            )  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a_b = sub.add_parser("baseline", help="Case 1 day in-process: the baseline table")
    a_s = sub.add_parser("shed", help="shed persistence in the evening")
    a_g = sub.add_parser("budget", help="daily sensible heat budget per path")
    a_p = sub.add_parser("peak", help="houses.house_peak_kw from a run folder")
    a_t = sub.add_parser("cost", help="stepping cost per house and minute")
    a_t.add_argument("--reps", type=int, default=5)
    a_c = sub.add_parser("cases", help="run Case 1 and Case 4 for several seeds")
    a_m = sub.add_parser("summarise", help="Case 1 / Case 4 table from run folders")
    for a in (a_b, a_s, a_g):
        a.add_argument("--seed", type=int, default=2019)
        a.add_argument("--warmup-min", type=int, default=1440)
        a.add_argument("--prewarm-days", type=int, default=None,
                       help="houses.prewarm_days (default: the scenario default)")  # fmt: skip
    a_s.add_argument("--start-hours", type=float, nargs="+", default=[18.0, 19.0])
    a_p.add_argument("run_dir", type=Path)
    a_c.add_argument("--out", type=Path, required=True)
    a_c.add_argument("--port", type=int, default=7740)
    a_c.add_argument("--seeds", type=int, nargs="+", default=[2019, 2020, 2021])
    a_c.add_argument("--warmup-min", type=int, default=1440)
    a_c.add_argument(
        "--house-peak-kw", type=float, default=None, help="houses.house_peak_kw of the copies"
    )
    a_m.add_argument("dirs", type=Path, nargs="+")
    for a in (a_b, a_s, a_g, a_p, a_t, a_c, a_m):
        a.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    a = ap.parse_args(argv)
    if a.cmd == "baseline":
        res = baseline(a.seed, a.warmup_min, a.prewarm_days)
    elif a.cmd == "shed":
        res = shed(a.seed, a.warmup_min, tuple(a.start_hours), a.prewarm_days)
    elif a.cmd == "budget":
        res = budget(a.seed, a.warmup_min, a.prewarm_days)
    elif a.cmd == "peak":
        res = peak(a.run_dir)
    elif a.cmd == "cost":
        res = cost(a.reps)
    elif a.cmd == "cases":
        run_cases(a.out, a.seeds, a.port, a.warmup_min, a.house_peak_kw)
        res = summarise([a.out])
        _print_cases(res)
    else:
        res = summarise(a.dirs)
        _print_cases(res)
    if a.cmd in ("baseline", "shed", "budget", "peak", "cost"):
        print(json.dumps(res, indent=1))
    if a.json:
        a.json.write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
