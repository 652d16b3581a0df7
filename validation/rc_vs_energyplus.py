"""The RC house model against EnergyPlus on the same draws (docs/house_model.md, "RC against
EnergyPlus").

For each engine (``houses.model`` "rc" and "energyplus"; "rc_fixed" is the RC model with the
coil of earlier versions, ``houses.coil = "fixed_shr"`` at its eq (2) factor 0.78, to show
what the recalibration changed) and seed, the Case 1 day of the
first ``--houses`` houses is stepped in-process (:class:`pvcosim.houses.pool.HousePool`, the
class the building pool service runs, with the default pre-warm days and the day of warm-up),
beside a copy of the same houses that gets one off command at ``--shed-hour`` (every unit
running, free of its lock-out and in the lower half of its band, as
``validation/house_lag.py shed`` does) and is stepped four hours on. Per engine:

- the day's HVAC and water-heater energy per house, by IECC edition;
- the hourly run-time fraction of the whole population (its range over the day);
- HVAC cycles per unit and day; the eq (1) fit of Nmax per unit against the drawn one;
- shed persistence: minutes a commanded unit stays off (the 4-minute lock-out, then its
  thermostat until the zone reaches the top of its band); the electricity it defers;
- the restart draw: the unit's power in its first minute back on over its power in its last
  minute before the command (1: no restart peak).

    .venv/bin/python validation/rc_vs_energyplus.py --houses 15 --seeds 2019 2020 \\
        --json validation/rc_vs_energyplus.json --figure docs/figures/rc_vs_energyplus.png
    .venv/bin/python validation/rc_vs_energyplus.py --from-json validation/rc_vs_energyplus.json
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
#: The engines compared, in the tables' order, and their labels.
MODELS = ("rc_fixed", "rc", "energyplus")
LABEL = {"rc_fixed": "RC FMU, fixed SHR (earlier)", "rc": "RC FMU", "energyplus": "EnergyPlus 25.2"}
SETPOINT_C = 23.0


def _pools(model: str, seed: int, n: int):
    from pvcosim import scenario as S
    from pvcosim.houses.pool import HousePool
    from pvcosim.plan import house_bus_of
    from pvcosim.timebase import data_span, minute_bounds
    from pvcosim.weather.sources import load_weather

    over = {"run.seed": seed, "houses.model": "rc" if model == "rc_fixed" else model}
    if model == "rc_fixed":
        over |= {"houses.coil": "fixed_shr", "houses.nmax_realised": 0.78}
    s = S.load(REPO / "deploy/scenarios/case1.toml", over)
    b = minute_bounds(s)
    _, hi = data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])
    weather = load_weather(dict(s["weather"]), seed, hi)
    ids = np.arange(1, n + 1)
    hb = house_bus_of(s)
    return s, HousePool(s, ids, hb), HousePool(s, ids, hb), weather, b


def compare(model: str, seed: int, n: int, shed_hour: float = 18.0) -> dict:
    """One engine, one seed: the day's measures (see the module)."""
    from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime
    from pvcosim.timebase import data_minute

    t0 = time.perf_counter()
    s, base, shed, weather, b = _pools(model, seed, n)
    rec = {k: np.zeros((n, 1440)) for k in ("hvac_on", "t_zone_c", "p_hvac_kw", "p_dhw_kw")}
    k0, k_end = int(round(60 * shed_hour)), int(round(60 * shed_hour)) + 240
    state = np.zeros(n, int)  # 0 not yet, 1 commanded, 2 off, 3 back on
    t_cmd = np.full(n, -1)
    off_min = np.full(n, np.nan)
    deferred_kwh = np.zeros(n)
    restart = np.full(n, np.nan)
    p_before = np.full(n, np.nan)  # the unit's power in its last minute before the command
    cmd = np.zeros(n, np.int64)
    prev_on = np.zeros(n, bool)
    try:
        for k in range(b["first"], 1440):
            w = weather.at(data_minute(k))
            out_b = base.step(k, w, None)
            if k < 0:
                prev_on = np.asarray(out_b["hvac_on"], bool)
                shed.step(k, w, None)
                continue
            for key in rec:
                rec[key][:, k] = out_b[key]
            if shed is None:
                continue
            msg = None
            if cmd.any():
                msg = {"house": shed.ids, "hvac_cmd": cmd.copy(), "dhw_cmd": np.zeros(n, np.int64)}
            out = shed.step(k, w, msg)
            cmd[:] = 0
            on = np.asarray(out["hvac_on"], bool)
            p_b, p_s = np.asarray(out_b["p_hvac_kw"]), np.asarray(out["p_hvac_kw"])
            off = (state == 2) & ~on
            deferred_kwh[off] += (p_b - p_s)[off] / 60.0
            started = (state == 1) & ~on & (t_cmd == k)
            state[started] = 2
            deferred_kwh[started] += (p_b - p_s)[started] / 60.0
            back = (state == 2) & on
            off_min[back] = k - t_cmd[back]
            restart[back] = p_s[back] / p_before[back]
            state[back] = 3
            if k >= k0 - 1:
                tz = np.asarray(out["t_zone_c"])
                ready = (state == 0) & on & (np.asarray(out["hvac_lockout_s"]) == 0)
                ready &= (tz <= SETPOINT_C) & (tz > SETPOINT_C - 0.25)
                cmd[ready] = -1
                t_cmd[ready] = k + 1
                p_before[ready] = p_s[ready]
                state[ready] = 1
            if k >= k_end:
                shed.close()
                shed = None
        params = base.params
    finally:
        base.close()
        if shed is not None:
            shed.close()
    on = rec["hvac_on"].astype(bool)
    prev = np.concatenate([prev_on[:, None], on[:, :-1]], axis=1)
    starts = (on & ~prev).sum(axis=1)
    n_h, x_h = hourly_cycles_and_runtime(on)
    fitted = fit_nmax(n_h, x_h)
    ratio = fitted / np.asarray(params["nmax_cyc_h"])
    hourly_x = on.mean(axis=0).reshape(24, 60).mean(axis=1)
    vint = np.asarray(params["iecc_vintage"])
    editions = sorted(set(vint.tolist()))
    hvac_kwh = rec["p_hvac_kw"].sum(axis=1) / 60.0
    dhw_kwh = rec["p_dhw_kw"].sum(axis=1) / 60.0
    done = np.isfinite(off_min)
    half = 0.5 * float(s["houses"]["deadband_c"])
    return {
        "model": model,
        "seed": seed,
        "houses": n,
        "wall_s": round(time.perf_counter() - t0, 1),
        "hvac_kwh_per_house": float(hvac_kwh.mean()),
        "hvac_kwh_by_vintage": {str(v): float(hvac_kwh[vint == v].mean()) for v in editions},
        "dhw_kwh_per_house": float(dhw_kwh.mean()),
        "runtime_fraction_hourly": [round(float(x), 3) for x in hourly_x],
        "runtime_fraction_range": [float(hourly_x.min()), float(hourly_x.max())],
        "cycles_per_unit": float(starts.mean()),
        "cycles_by_vintage": {str(v): float(starts[vint == v].mean()) for v in editions},
        "nmax_ratio_median": float(np.nanmedian(ratio)),
        "nmax_ratio_p10_p90": [float(np.nanpercentile(ratio, q)) for q in (10, 90)],
        "nmax_fitted_range": [float(np.nanmin(fitted)), float(np.nanmax(fitted))],
        "zone_excursion_max_c": float(np.max(np.abs(rec["t_zone_c"] - SETPOINT_C) - half)),
        "shed_houses": int(done.sum()),
        "shed_minutes_off_median": float(np.median(off_min[done])) if done.any() else None,
        "shed_minutes_off_p10_p90": [float(np.percentile(off_min[done], q)) for q in (10, 90)]
        if done.any() else None,
        "shed_deferred_kwh_median": float(np.median(deferred_kwh[done])) if done.any() else None,
        "restart_draw_ratio_median": float(np.nanmedian(restart[done])) if done.any() else None,
        "restart_draw_ratio_range": [float(np.nanmin(restart[done])),
                                     float(np.nanmax(restart[done]))] if done.any() else None,
        "hvac_kw_hourly_mean_house": [
            round(float(x), 3) for x in rec["p_hvac_kw"].mean(axis=0).reshape(24, 60).mean(axis=1)
        ],
    }  # fmt: skip


def figure(rows: list[dict], path: Path) -> None:
    """Hourly run-time fraction and mean HVAC power of the two engines, and the day's HVAC
    energy by IECC edition."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    hours = np.arange(24) + 0.5
    styles = {
        m: (c, LABEL[m]) for m, c in zip(MODELS, ("tab:gray", "tab:blue", "tab:red"), strict=True)
    }
    for r in rows:
        c, label = styles[r["model"]]
        ls = "-" if r["seed"] == rows[0]["seed"] else "--"
        lab = f"{label}, seed {r['seed']}"
        ax[0].plot(hours, r["runtime_fraction_hourly"], color=c, ls=ls, label=lab)
        ax[1].plot(hours, r["hvac_kw_hourly_mean_house"], color=c, ls=ls, label=lab)
    shown = [m for m in MODELS if any(r["model"] == m for r in rows)]
    width = 0.8 / len(shown)
    for j, model in enumerate(shown):
        got = [r for r in rows if r["model"] == model]
        v = sorted(got[0]["hvac_kwh_by_vintage"])
        mean = [np.mean([r["hvac_kwh_by_vintage"][x] for r in got]) for x in v]
        ax[2].bar(np.arange(len(v)) + width * (j + 0.5) - 0.4, mean, width, color=styles[model][0],
                  label=styles[model][1])  # fmt: skip
        ax[2].set_xticks(np.arange(len(v)), v)
    ax[0].set(xlabel="hour", ylabel="run-time fraction [-]", title="HVAC run-time fraction")
    ax[1].set(xlabel="hour", ylabel="kW per house", title="HVAC power, mean house")
    ax[2].set(xlabel="IECC edition", ylabel="kWh per house", title="HVAC energy of the day")
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[2].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    print(f"wrote {path}")


def markdown(rows: list[dict]) -> str:
    """The comparison tables (docs/house_model.md): each measure's mean over the seeds and its
    range, per engine; the day's HVAC energy and cycles by IECC edition."""
    models = [m for m in MODELS if any(r["model"] == m for r in rows)]
    label = LABEL

    def cell(model, key, fmt="{:.3g}", pick=lambda v: v):
        vals = [pick(r[key]) for r in rows if r["model"] == model and r[key] is not None]
        if not vals:
            return "-"
        mean = fmt.format(float(np.mean(vals)))
        return (
            mean if len(vals) == 1 else f"{mean} [{fmt.format(min(vals))}-{fmt.format(max(vals))}]"
        )

    measures = [
        ("HVAC electricity per house and day [kWh]", "hvac_kwh_per_house", "{:.1f}", None),
        ("water heater electricity per house and day [kWh]", "dhw_kwh_per_house", "{:.2f}", None),
        ("hourly run-time fraction, lowest hour", "runtime_fraction_range", "{:.2f}",
         lambda v: v[0]),
        ("hourly run-time fraction, highest hour", "runtime_fraction_range", "{:.2f}",
         lambda v: v[1]),
        ("HVAC cycles per unit and day", "cycles_per_unit", "{:.1f}", None),
        ("fitted / drawn Nmax, median over units", "nmax_ratio_median", "{:.3f}", None),
        ("largest zone excursion outside the band [C]", "zone_excursion_max_c", "{:.3f}", None),
        ("shed persistence: minutes off after the off command, median", "shed_minutes_off_median",
         "{:.1f}", None),
        ("electricity deferred by the shed, median per unit [kWh]", "shed_deferred_kwh_median",
         "{:.3f}", None),
        ("restart draw / draw before the command, median", "restart_draw_ratio_median",
         "{:.3f}", None),
    ]  # fmt: skip
    seeds = sorted({r["seed"] for r in rows})
    lines = [f"{rows[0]['houses']} houses, seeds {', '.join(map(str, seeds))}; mean over the "
             "seeds [range]", "", "| measure | " + " | ".join(label[m] for m in models) + " |",
             "| --- |" + " --- |" * len(models)]  # fmt: skip
    for text, key, fmt, pick in measures:
        cells = [cell(m, key, fmt, pick or (lambda v: v)) for m in models]
        lines.append(f"| {text} | " + " | ".join(cells) + " |")
    vint = sorted(rows[0]["hvac_kwh_by_vintage"])
    lines += ["", "| IECC edition | " + " | ".join(
        f"{label[m]} kWh | {label[m]} cycles" for m in models) + " |",
        "| --- |" + " --- | --- |" * len(models)]  # fmt: skip
    for v in vint:
        cells = []
        for m in models:
            got = [r for r in rows if r["model"] == m]
            cells.append(f"{np.mean([r['hvac_kwh_by_vintage'][v] for r in got]):.1f}")
            cells.append(f"{np.mean([r['cycles_by_vintage'][v] for r in got]):.1f}")
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--houses", type=int, default=50)
    ap.add_argument("--seeds", type=int, nargs="+", default=[2019])
    ap.add_argument("--models", nargs="+", default=["rc_fixed", "rc", "energyplus"],
                    choices=MODELS)  # fmt: skip
    ap.add_argument("--shed-hour", type=float, default=18.0)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--figure", type=Path, default=None)
    ap.add_argument("--from-json", type=Path, default=None,
                    help="print the tables (and draw --figure) from an earlier --json")  # fmt: skip
    args = ap.parse_args(argv)
    if args.from_json:
        rows = json.loads(args.from_json.read_text())["rows"]
        print(markdown(rows))
        if args.figure:
            figure(rows, args.figure)
        return 0
    rows = []
    for seed in args.seeds:
        for model in args.models:
            r = compare(model, seed, args.houses, args.shed_hour)
            rows.append(r)
            print(json.dumps({k: v for k, v in r.items() if not isinstance(v, list | dict)}),
                  flush=True)  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps({"houses": args.houses, "rows": rows}, indent=1) + "\n")
        print(f"wrote {args.json}")
    if args.figure:
        figure(rows, args.figure)
    print(markdown(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
