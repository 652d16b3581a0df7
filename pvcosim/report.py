"""Figures from recorded results, after the paper's (matplotlib, a pvcosim dependency).

``pvcosim report DIR`` writes PNG files into ``DIR/figures``:

- ``fig03_cycling.png``: HVAC cycles per hour against run-time fraction, every house, with the
  eq (1) bell curve at the fitted community Nmax (paper Fig. 3);
- ``fig05_occupancy.png``: active occupants of every house over the day (Fig. 5);
- ``fig07_pv_load.png``: PV output and total building load (Fig. 7);
- ``fig08_voltage.png``: voltage of buses 6 and 33 (Fig. 8, 16);
- ``fig09_flexibility.png``: HVAC and DHW power with the available ramp-up and ramp-down
  flexibility (Fig. 9) and, with voltage support, the procured flexibility (Figs. 12, 15, 18);
- ``fig13_zone_temperatures.png``: zone temperatures of every house with the deadband (Fig. 13).

A run over several days draws these for its first day, and the figures of the whole run:

- ``year01_daily.png``: tap operations (with an SVR) and the lowest and highest voltage of every
  day, with the ANSI limits;
- ``year02_monthly_energy.png``: the energy of each month: feeder load, PV, HVAC, water heaters;
- ``year03_voltage_heatmap.png``: the monitored bus's voltage by day and minute of the day.

Every table is read a day at a time (``days.csv`` and the day files), so a year draws in flat
memory.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (imported only when drawing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _hours(ax) -> None:
    ax.set_xlabel("minute of the day")
    ax.grid(alpha=0.3)


def save_figure(fig, path: Path) -> Path:
    """Lay out, write as PNG and close a figure; returns the path."""
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path


def make_report(results_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Draw every figure of one run; returns the PNG paths."""
    plt = pyplot()
    d = Path(results_dir)
    out = Path(out_dir) if out_dir else d / "figures"
    out.mkdir(parents=True, exist_ok=True)
    day_files = sorted((d / "bus.parquet").glob("day-*.parquet"))
    first = day_files[0].name if day_files else None  # the day figures show the first day
    bus = _read_day(d, "bus", first)
    house = _read_day(d, "house", first)
    system = _read_day(d, "system", first)
    # Runs of any step: the x-axis is the time of each step's start in minutes (float), one
    # point a step; the controller's columns (NaN between its periods) hold their last value.
    step_s = int(json.loads((d / "manifest.json").read_text())["scenario"]["run"].get("step_s", 60))
    for df in (bus, house, system):
        if "t_s" in df.columns and step_s != 60:
            df["minute"] = df["t_s"] / 60.0
    system = system.set_index("minute")
    if step_s != 60:
        system = system.ffill()
    scenario = json.loads((d / "manifest.json").read_text())["scenario"]
    sp = scenario["houses"]["hvac_setpoint_c"]
    half = 0.5 * scenario["houses"]["deadband_c"]
    paths = []

    # Fig. 3: cycles per hour vs run-time fraction with the eq (1) fit.
    on = house.pivot(index="house", columns="minute", values="hvac_on").to_numpy().astype(bool)
    per_hour = 3600 // step_s if step_s <= 3600 else 1
    if on.shape[1] >= per_hour and 3600 % step_s == 0:
        n, x = hourly_cycles_and_runtime(on, per_hour)
        nmax = fit_nmax(n, x)
        fig, ax = plt.subplots(figsize=(6, 4.5))
        jitter = np.random.default_rng(0).uniform(-0.08, 0.08, n.shape)  # display only
        ax.scatter(x.ravel(), (n + jitter).ravel(), s=4, alpha=0.3, label="house-hours")
        xs = np.linspace(0, 1, 101)
        med = float(np.nanmedian(nmax))
        ax.plot(xs, 4 * med * xs * (1 - xs), "k", label=f"eq (1), median fitted Nmax = {med:.2f}")
        lo, hi = np.nanmin(nmax), np.nanmax(nmax)
        ax.fill_between(xs, 4 * lo * xs * (1 - xs), 4 * hi * xs * (1 - xs), color="k", alpha=0.1,
                        label=f"fitted Nmax range {lo:.2f}-{hi:.2f}")  # fmt: skip
        ax.set_xlabel("run-time fraction X")
        ax.set_ylabel("cycles per hour N")
        ax.set_title("HVAC cycling rate vs run-time fraction (cf. paper Fig. 3)")
        ax.legend(loc="upper right", fontsize=8)
        paths.append(save_figure(fig, out / "fig03_cycling.png"))

    # Fig. 5: occupancy of every house.
    if "occupants" in house.columns:
        occ = house.pivot(index="house", columns="minute", values="occupants")
        fig, ax = plt.subplots(figsize=(9, 4.5))
        im = ax.imshow(occ.to_numpy(), aspect="auto", interpolation="nearest", cmap="viridis",
                       extent=(occ.columns[0], occ.columns[-1] + 1, occ.index[-1] + 0.5,
                               occ.index[0] - 0.5))  # fmt: skip
        fig.colorbar(im, ax=ax, label="active occupants")
        ax.set_ylabel("house")
        ax.set_title("Occupancy schedules of all houses (cf. paper Fig. 5)")
        _hours(ax)
        paths.append(save_figure(fig, out / "fig05_occupancy.png"))

    # Fig. 7: PV and total building load on the feeder.
    feeder = bus.groupby("minute")[["p_load_kw", "p_pv_kw"]].sum() / 1000.0
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(feeder.index, feeder.p_load_kw, label="building load (scaled to the buses)")
    ax.plot(feeder.index, feeder.p_pv_kw, label="PV")
    ax.set_ylabel("MW")
    ax.legend(loc="upper left")
    ax.set_title("PV output and total building load (cf. paper Fig. 7)")
    _hours(ax)
    paths.append(save_figure(fig, out / "fig07_pv_load.png"))

    # Fig. 8 / 16: voltages.
    fig, ax = plt.subplots(figsize=(9, 4))
    for b in (6, 33):
        v = bus[bus.bus == b].set_index("minute").v_pu
        ax.plot(v.index, v, label=f"bus {b}", lw=0.9)
    ax.axhline(0.95, color="k", lw=0.8, ls="--", label="ANSI C84.1 0.95 / 1.05 p.u.")
    ax.axhline(1.05, color="k", lw=0.8, ls="--")
    ax.set_ylabel("voltage [p.u.]")
    ax.legend(loc="lower left")
    ax.set_title("Feeder voltage (cf. paper Fig. 8 and 16)")
    _hours(ax)
    paths.append(save_figure(fig, out / "fig08_voltage.png"))

    # Fig. 9: power and available flexibility.
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for ax, col, up, down, name, kind in (
        (axes[0], "p_hvac_kw", "flex_hvac_up_kw", "flex_hvac_down_kw", "HVAC", "hvac"),
        (axes[1], "p_dhw_kw", "flex_dhw_up_kw", "flex_dhw_down_kw", "DHW", "dhw"),
    ):
        p = house.groupby("minute")[col].sum()
        ax.fill_between(p.index, p, p + system[up], color="tab:red", alpha=0.3,
                        label="ramp-up flexibility")  # fmt: skip
        ax.fill_between(p.index, np.maximum(p - system[down], 0), p, color="tab:blue", alpha=0.3,
                        label="ramp-down flexibility")  # fmt: skip
        ax.plot(p.index, p, color="k", lw=0.8, label=f"{name} power")
        used_up, used_down = system[f"used_{kind}_up_kw"], system[f"used_{kind}_down_kw"]
        if (used_up > 0).any() or (used_down > 0).any():  # procured (paper Figs. 12, 15, 18)
            ax.vlines(used_up.index, p, p + used_up, color="darkred", lw=0.6,
                      label="procured ramp-up")  # fmt: skip
            ax.vlines(used_down.index, p - used_down, p, color="navy", lw=0.6,
                      label="procured ramp-down")  # fmt: skip
        ax.set_ylabel("kW (houses, unscaled)")
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title(f"{name} power and available flexibility (cf. paper Fig. 9)")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("minute of the day")
    paths.append(save_figure(fig, out / "fig09_flexibility.png"))

    # Fig. 13: zone temperatures with the deadband.
    tz = house.pivot(index="minute", columns="house", values="t_zone_c")
    fig, ax = plt.subplots(figsize=(9, 4))
    ax.plot(tz.index, tz.to_numpy(), lw=0.3, alpha=0.5)
    ax.axhline(sp + half, color="k", ls="--", lw=0.8)
    ax.axhline(sp - half, color="k", ls="--", lw=0.8, label="deadband")
    ax.set_ylabel("zone temperature [C]")
    ax.legend(loc="upper left")
    ax.set_title("Zone temperatures of all houses (cf. paper Fig. 13)")
    _hours(ax)
    paths.append(save_figure(fig, out / "fig13_zone_temperatures.png"))
    if len(day_files) > 1 and (d / "days.csv").exists():
        paths.extend(year_figures(d, out))
    return paths


def _read_day(d: Path, table: str, day_name: str | None) -> pd.DataFrame:
    """One day of a table (the whole table of a folder without day files)."""
    if day_name is None:
        return pd.read_parquet(d / f"{table}.parquet")
    return pd.read_parquet(d / f"{table}.parquet" / day_name)


def year_figures(d: Path, out: Path) -> list[Path]:
    """The figures of a run of several days (``year*.png``), from ``days.csv`` and the
    monitored bus's voltage read a day file at a time."""
    import pyarrow.parquet as pq

    plt = pyplot()
    from pvcosim.api import load

    run = load(d)
    scenario = run.scenario
    days = run.days
    start = days.index[0] - pd.Timedelta(days=int(days["day"].iloc[0]))
    date = pd.Series(days.index.tz_localize(None), index=days.index)
    paths = []

    taps = days["svr_tap_operations"]
    has_svr = taps.notna().any()
    fig, axes = plt.subplots(2 if has_svr else 1, 1, figsize=(10, 6 if has_svr else 3.5),
                             sharex=True, squeeze=False)  # fmt: skip
    ax = axes[0, 0]
    ax.fill_between(date, days["min_voltage_pu"], days["max_voltage_pu"], alpha=0.4,
                    label="lowest to highest voltage of the day (any bus)")  # fmt: skip
    ax.axhline(0.95, color="k", lw=0.8, ls="--", label="ANSI C84.1 0.95 / 1.05 p.u.")
    ax.axhline(1.05, color="k", lw=0.8, ls="--")
    ax.set_ylabel("voltage [p.u.]")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("Daily voltage range")
    ax.grid(alpha=0.3)
    if has_svr:
        axes[1, 0].bar(date, taps.fillna(0), width=1.0)
        axes[1, 0].set_ylabel("SVR tap operations per day")
        axes[1, 0].grid(alpha=0.3)
    axes[-1, 0].set_xlabel("date")
    paths.append(save_figure(fig, out / "year01_daily.png"))

    month = date.dt.to_period("M")
    energy = days.groupby(month.to_numpy())[["load_kwh", "pv_kwh", "hvac_kwh", "dhw_kwh"]].sum()
    fig, ax = plt.subplots(figsize=(10, 4))
    x = np.arange(len(energy))
    bars = (("load_kwh", "feeder load"), ("pv_kwh", "PV"), ("hvac_kwh", "HVAC"),
            ("dhw_kwh", "water heaters"))  # fmt: skip
    for i, (col, name) in enumerate(bars):
        ax.bar(x + (i - 1.5) * 0.2, energy[col] / 1000.0, width=0.2, label=name)
    ax.set_xticks(x, [str(m) for m in energy.index])
    ax.set_ylabel("MWh per month (houses unscaled)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Monthly energy")
    ax.grid(alpha=0.3, axis="y")
    paths.append(save_figure(fig, out / "year02_monthly_energy.png"))

    bus_id = int(scenario["grid"]["monitored_bus"])
    n_days = int(days["day"].max() - days["day"].min() + 1)
    day0 = int(days["day"].min())
    grid = np.full((n_days, 1440), np.nan)
    for f in sorted((d / "bus.parquet").glob("day-*.parquet")):
        t = pq.read_table(f, columns=["minute", "v_pu"], filters=[("bus", "=", bus_id)])
        m = t.column("minute").to_numpy()
        grid[m // 1440 - day0, m % 1440] = t.column("v_pu").to_numpy()
    fig, ax = plt.subplots(figsize=(10, 5))
    im = ax.imshow(grid, aspect="auto", interpolation="nearest", cmap="RdYlBu_r",
                   extent=(0, 24, n_days, 0))  # fmt: skip
    fig.colorbar(im, ax=ax, label=f"bus {bus_id} voltage [p.u.]")
    ax.set_xlabel("hour of the day (local standard time)")
    ax.set_ylabel(f"day (from {start.date()})")
    ax.set_title(f"Voltage at bus {bus_id} by day and minute")
    paths.append(save_figure(fig, out / "year03_voltage_heatmap.png"))
    return paths
