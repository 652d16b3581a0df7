"""The figures of one run's (first) day, after the paper's (:func:`make_report`, ``pvcosim
report``): Figs. 3, 5, 7, 8 (16), 9 (12, 15, 18) and 13; a run of several days adds the year
figures (:func:`pvcosim.report.year.year_figures`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from pvcosim.grid.network import engine_of
from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime
from pvcosim.local_time import run_start, times
from pvcosim.report.axes import ansi_lines, band_span, day_span, legend_below, svr_band, time_axis
from pvcosim.report.notes import NothingRecorded, aborted_note, partial_note
from pvcosim.report.style import COLORS, parse_formats, pyplot, save_figure
from pvcosim.report.year import year_figures
from pvcosim.scenario_keys import setting


def make_report(
    results_dir: str | Path,
    out_dir: str | Path | None = None,
    formats: Iterable[str] = ("png",),
    log: Callable[[str], None] | None = None,
    day: int | None = None,
) -> list[Path]:
    """Draw every figure of one run: the day figures of one day and, for a run of several
    days drawn without ``day``, the figures of the whole run.

    Parameters
    ----------
    results_dir : str or Path
        The run's results folder.
    out_dir : str or Path, optional
        Where to write (default ``results_dir/figures``; with ``day``,
        ``results_dir/figures/day-<day>``).
    formats : iterable of str
        Of :data:`pvcosim.report.FORMATS` (``("png", "svg", "pdf")``: all three); default PNG only.
    log : callable, optional
        Told, one line each, of a figure the run cannot give (fig03 needs a whole hour) and,
        for an aborted run, of what is partial (:func:`partial_note`).
    day : int, optional
        The day the day figures show (day ``d``: minutes ``1440 d`` to ``1440 (d + 1)`` of the
        run, as :meth:`pvcosim.api.Results.read` and ``days.csv`` number them; any day of
        :func:`recorded_days`). Default: the first day recorded, and the figures of the whole
        run (``year*``) beside them; with ``day`` only that day's figures.

    Returns
    -------
    list of Path
        Every file written.

    Raises
    ------
    NothingRecorded
        The run recorded no step (nothing is written).
    NoSuchDay
        ``day`` is not a day the run recorded (nothing is written).
    """
    plt = pyplot()
    formats = parse_formats(list(formats))
    d = Path(results_dir)
    out = Path(out_dir) if out_dir else d / "figures" / ("" if day is None else f"day-{day}")
    manifest = json.loads((d / "manifest.json").read_text())
    scenario = manifest["scenario"]
    note = aborted_note(d)
    day_files = sorted((d / "bus.parquet").glob("day-*.parquet"))
    chosen = _day_file(d, day_files, day)
    recorded = bool(day_files) or (d / "bus.parquet").is_file()  # (a folder of before days)
    if recorded:
        bus = _read_day(d, "bus", chosen)
        house = _read_day(d, "house", chosen)
        system = _read_day(d, "system", chosen)
    if not recorded or not len(system):
        why = f": {manifest['abort_reason']}" if manifest.get("abort_reason") else ""
        raise NothingRecorded(f"{d}: the run recorded no step ({manifest.get('status')}{why}): "
                              "nothing to draw")  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    partial = partial_note(d)
    if partial is not None and log is not None:
        log(f"{d}: {partial}")
    # Runs of any step: each step's start in minutes (float), one point a step; the
    # controller's columns (NaN between its periods) hold their last value.
    step_s = int(setting(scenario, "run.step_s"))
    for df in (bus, house, system):
        if "t_s" in df.columns and step_s != 60:
            df["minute"] = df["t_s"] / 60.0
    system = system.set_index("minute")
    if step_s != 60:
        system = system.ffill()
    start = run_start(d)
    span = day_span(start, system.index, step_s)

    def save(fig, name):
        return save_figure(fig, out / f"{name}.png", formats, note)

    paths: list[Path] = []
    fig03 = _fig03(plt, house, step_s, save)
    if not fig03 and log is not None:
        log(f"{d}: no fig03_cycling: cycles per hour need at least one whole hour of steps "
            f"(the run recorded {len(system.index) * step_s / 60:g} min)")  # fmt: skip
    paths += fig03
    paths += _fig05(plt, house, step_s, start, span, save)
    paths += _fig07(plt, bus, start, span, save)
    paths += _fig08(plt, bus, system, scenario, start, span, save)
    paths += _fig09(plt, house, system, start, span, save, step_s)
    paths += _fig13(plt, house, scenario, start, span, save)
    if len(day_files) > 1 and day is None:
        paths.extend(year_figures(d, out, formats, log=log))
    return paths


class NoSuchDay(ValueError):
    """A day the run did not record (:func:`make_report`'s ``day``)."""


def recorded_days(results_dir: str | Path) -> list[int]:
    """The days a run recorded (its day files ``day-<d>.parquet``; ``[0]`` for a folder of
    before the day files), in order."""
    from pvcosim.results.tables import day_of_file

    bus = Path(results_dir) / "bus.parquet"
    if bus.is_file():
        return [0]
    return sorted(day_of_file(f) for f in bus.glob("day-*.parquet"))


def _day_file(d: Path, day_files: list[Path], day: int | None) -> str | None:
    """The name of the day file the day figures show: ``day``'s, or the first day's; None for
    a folder without day files."""
    if day is None:
        return day_files[0].name if day_files else None
    from pvcosim.results.tables import day_of_file

    days = recorded_days(d)
    if day not in days:
        have = (f"days {days[0]}-{days[-1]}" if len(days) > 1 else f"day {days[0]}"
                if days else "no day")  # fmt: skip
        raise NoSuchDay(f"{d}: no day {day}: the run recorded {have}")
    return next((f.name for f in day_files if day_of_file(f) == day), None)


def _fig03(plt, house: pd.DataFrame, step_s: int, save) -> list[Path]:
    """Fig. 3: cycles per hour against run-time fraction with the eq (1) fit."""
    on = house.pivot(index="house", columns="minute", values="hvac_on").to_numpy().astype(bool)
    per_hour = 3600 // step_s if step_s <= 3600 else 1
    if on.shape[1] < per_hour or 3600 % step_s != 0:
        return []
    n, x = hourly_cycles_and_runtime(on, per_hour)
    nmax = fit_nmax(n, x)
    fig, ax = plt.subplots(figsize=(5.0, 4.8))
    j = 0.08
    jitter = np.random.default_rng(0).uniform(-j, j, n.shape)  # display only
    ax.scatter(x.ravel(), (n + jitter).ravel(), s=4, alpha=0.3, color=COLORS["bus6"],
               linewidths=0, label=f"house-hours ({n.size})")  # fmt: skip
    xs = np.linspace(0, 1, 101)
    med = float(np.nanmedian(nmax))
    ax.plot(xs, 4 * med * xs * (1 - xs), color=COLORS["ref"],
            label=f"eq (1), median fitted $N_{{max}}$ = {med:.2f} h$^{{-1}}$")  # fmt: skip
    lo, hi = np.nanmin(nmax), np.nanmax(nmax)
    text = f"fitted $N_{{max}}$ range {lo:.2f}-{hi:.2f} h$^{{-1}}$"
    ax.fill_between(xs, 4 * lo * xs * (1 - xs), 4 * hi * xs * (1 - xs), color=COLORS["ref"],
                    alpha=0.12, lw=0, label=text)  # fmt: skip
    ax.set_xlim(0, 1)
    ax.set_ylim(bottom=-0.3)
    ax.set_xlabel("run-time fraction X in the hour")
    ax.set_ylabel("cycles per hour N (h$^{-1}$)")
    ax.set_title("HVAC cycling rate vs run-time fraction")
    # below the axes: inside them it covered the points of 3-6 cycles an hour
    fig.legend(loc="outside lower center", ncol=1, title_fontsize=7, markerscale=3,
               title=f"N of the points jittered by ±{j} h$^{{-1}}$ (uniform) for display only; "
               "the fit uses the counts")  # fmt: skip
    return save(fig, "fig03_cycling")


def _fig05(plt, house, step_s: int, start, span, save) -> list[Path]:
    """Fig. 5: the active occupants of every house over the day (none without occupancy)."""
    if "occupants" not in house.columns:
        return []
    import matplotlib.dates as mdates

    occ = house.pivot(index="house", columns="minute", values="occupants")
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    x0, x1 = times(start, [occ.columns[0], occ.columns[-1] + step_s / 60.0])
    top = max(int(np.nanmax(occ.to_numpy())), 1)
    im = ax.imshow(occ.to_numpy(), aspect="auto", interpolation="nearest",
                   cmap=plt.get_cmap("viridis", top + 1), vmin=-0.5, vmax=top + 0.5,
                   extent=(mdates.date2num(x0), mdates.date2num(x1), occ.index[-1] + 0.5,
                           occ.index[0] - 0.5))  # fmt: skip
    fig.colorbar(im, ax=ax, label="active occupants", ticks=range(top + 1))
    ax.set_ylabel("house")
    ax.grid(False)
    ax.set_title("Occupancy schedules of all houses")
    time_axis(ax, *span)
    return save(fig, "fig05_occupancy")


def _fig07(plt, bus, start, span, save) -> list[Path]:
    """Fig. 7: PV output and the total building load on the feeder."""
    feeder = bus.groupby("minute")[["p_load_kw", "p_pv_kw"]].sum() / 1000.0
    t = times(start, feeder.index)
    fig, ax = plt.subplots(figsize=(7.0, 3.0))
    ax.plot(t, feeder.p_load_kw, color=COLORS["load"], label="building load (scaled to the buses)")
    ax.plot(t, feeder.p_pv_kw, color=COLORS["pv"], label="PV output")
    ax.set_ylabel("power (MW)")
    ax.set_ylim(bottom=0)
    legend_below(fig, [ax])
    ax.set_title("PV output and total building load on the feeder")
    time_axis(ax, *span)
    return save(fig, "fig07_pv_load")


def _fig08(plt, bus, system, scenario, start, span, save) -> list[Path]:
    """Fig. 8 / 16: voltages of buses 6 and 33; with an SVR its band and, in a panel below,
    its tap position. On an OpenDSS feeder (its regulators' ``tap_<name>`` columns):
    :func:`_fig08_phases`."""
    regulators = [c for c in system.columns if c.startswith("tap_") and c not in _TAP_SUMS]
    if engine_of(scenario["grid"]) == "opendss" and "v_a_pu" in bus.columns:
        return _fig08_phases(plt, bus, system, scenario, regulators, start, span, save)
    band = svr_band(scenario)
    has_tap = band is not None and "tap" in system.columns and system["tap"].notna().any()
    if has_tap:
        fig, (ax, tax) = plt.subplots(2, 1, figsize=(7.0, 4.6), sharex=True,
                                      gridspec_kw={"height_ratios": [3, 1]})  # fmt: skip
    else:
        fig, ax = plt.subplots(figsize=(7.0, 3.6))
    band_span(ax, band)
    for b in (6, 33):
        v = bus[bus.bus == b].set_index("minute").v_pu
        ax.plot(times(start, v.index), v, color=COLORS[f"bus{b}"], lw=0.9, label=f"bus {b}")
    ansi_lines(ax)
    ax.set_ylabel("voltage (p.u.)")
    axes = [ax]
    title = "Feeder voltage"
    if has_tap:
        from matplotlib.ticker import MaxNLocator

        tap = system["tap"]
        tax.step(times(start, tap.index), tap.to_numpy(), where="post", color=COLORS["tap"],
                 lw=1.0, label="SVR tap position")  # fmt: skip
        lo_t, hi_t = np.nanmin(tap), np.nanmax(tap)
        tax.set_ylim(lo_t - 0.5, hi_t + 0.5)
        tax.yaxis.set_major_locator(MaxNLocator(integer=True, nbins=4))
        tax.set_ylabel("SVR tap")
        time_axis(ax, *span, label=False)
        axes.append(tax)
        title = "Feeder voltage, SVR band and tap position"
    time_axis(axes[-1], *span)
    legend_below(fig, axes)
    ax.set_title(title)
    return save(fig, "fig08_voltage")


#: The system table's tap columns that are not a regulator's.
_TAP_SUMS = ("tap_moves", "tap_backstop")


def _fig08_phases(plt, bus, system, scenario, regulators, start, span, save) -> list[Path]:
    """Fig. 8 on a three-phase feeder: each phase of the monitored bus, the lowest and the
    highest phase voltage of the feeder at every step, and every regulator's tap below."""
    b = int(scenario["grid"]["monitored_bus"])
    rows = 2 if regulators else 1
    fig, axes = plt.subplots(rows, 1, figsize=(7.0, 4.8), sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.3][:rows]})  # fmt: skip
    ax = axes[0][0]
    phases = bus[["minute", "v_a_pu", "v_b_pu", "v_c_pu"]]
    env = phases.set_index("minute").stack().groupby(level=0).agg(["min", "max"])
    t = times(start, env.index)
    ax.fill_between(t, env["min"], env["max"], color="#bbbbbb", alpha=0.6, lw=0,
                    label="lowest to highest phase voltage, any bus")  # fmt: skip
    mine = bus[bus.bus == b].set_index("minute")
    for ph, color in zip("abc", ("#0072B2", "#D55E00", "#000000"), strict=True):
        v = mine[f"v_{ph}_pu"]
        if v.notna().any():
            ax.plot(times(start, v.index), v, color=color, lw=0.9, label=f"bus {b}, phase {ph}")
    ansi_lines(ax)
    ax.set_ylabel("voltage (p.u.)")
    ax.set_title(f"Feeder voltage by phase{' and regulator taps' if regulators else ''}")
    used = [ax]
    if regulators:
        tax = axes[1][0]
        for col in regulators:
            tap = system[col]
            tax.step(times(start, tap.index), tap.to_numpy(), where="post", lw=0.9,
                     label=col[4:])  # fmt: skip
        tax.set_ylabel("taps")
        time_axis(ax, *span, label=False)
        used.append(tax)
    time_axis(used[-1], *span)
    legend_below(fig, used)
    return save(fig, "fig08_voltage")


#: The means fig09 draws a day of short steps as [min] (a line a minute flickers unreadably).
FLEX_BIN_MIN = 15


def _fig09(plt, house, system, start, span, save, step_s: int = 60) -> list[Path]:
    """Fig. 9: power with the available flexibility; the procured in a panel below each unit
    that was procured from. Over more than 6 h of steps shorter than :data:`FLEX_BIN_MIN`,
    each drawn as its :data:`FLEX_BIN_MIN`-minute means (said on the axis; the energies in the
    text are the steps' own)."""
    units = (("p_hvac_kw", "hvac", "HVAC"), ("p_dhw_kw", "dhw", "Water heater (DHW)"))
    used = [bool((system[f"used_{k}_up_kw"].fillna(0) > 0).any()
                 or (system[f"used_{k}_down_kw"].fillna(0) > 0).any())
            for _, k, _ in units]  # fmt: skip
    ratios = [r for u in used for r in ([3, 1.2] if u else [3])]
    fig, axes = plt.subplots(len(ratios), 1, figsize=(7.0, 3.0 + 1.25 * len(ratios)),
                             sharex=True, gridspec_kw={"height_ratios": ratios})  # fmt: skip
    axes = np.atleast_1d(axes)
    hours = len(system.index) * step_s / 3600.0
    bin_min = FLEX_BIN_MIN if step_s < FLEX_BIN_MIN * 60 and hours > 6 else 0
    mean = f" ({FLEX_BIN_MIN}-min means)" if bin_min else ""
    row = 0
    for (col, kind, name), u in zip(units, used, strict=True):
        f = pd.DataFrame({"p": house.groupby("minute")[col].sum()})
        for c in ("flex_up", "flex_down", "used_up", "used_down"):
            side = c.split("_")[1]
            f[c] = system[f"{c.split('_')[0]}_{kind}_{side}_kw"].reindex(f.index).fillna(0)
        kwh = f[["used_up", "used_down"]].sum() * step_s / 3600.0
        f = _binned(f, bin_min, step_s)
        t, p = times(start, f.index), f["p"].to_numpy()
        ax = axes[row]
        ax.fill_between(t, p, p + f["flex_up"], step="post", color=COLORS["up"], alpha=0.25,
                        lw=0, label="available ramp-up flexibility")  # fmt: skip
        low = np.maximum(p - f["flex_down"], 0)
        ax.fill_between(t, low, p, step="post", lw=0, color=COLORS["down"], alpha=0.3,
                        label="available ramp-down flexibility")  # fmt: skip
        ax.step(t, p, where="post", color="k", lw=0.8,
                label="power of the units (houses, unscaled)")  # fmt: skip
        ax.set_ylabel("power (kW)" + mean.replace(" (", "\n("))
        ax.set_ylim(bottom=0)
        ax.set_title(f"{name} power and available flexibility")
        time_axis(ax, *span, label=False)
        row += 1
        if u:
            _procured_panel(axes[row], t, f, kwh, mean, span)
            row += 1
    time_axis(axes[-1], *span)
    legend_below(fig, list(axes), ncol=2)
    return save(fig, "fig09_flexibility")


def _binned(f: pd.DataFrame, bin_min: int, step_s: int) -> pd.DataFrame:
    """``f`` (indexed by the steps' start minute) as the means of ``bin_min``-minute bins
    (unchanged for 0), with a last row at the end of the last bin or step, so that a step
    drawing covers it."""
    if bin_min:
        f = f.groupby((np.floor(f.index / bin_min) * bin_min).astype(float)).mean()
        last = f.index[-1] + bin_min
    else:
        last = f.index[-1] + step_s / 60.0
    return pd.concat([f, f.iloc[[-1]].set_axis([last])])


def _procured_panel(pax, t, f: pd.DataFrame, kwh: pd.Series, mean: str, span) -> None:
    """The procured ramp-up (above 0) and ramp-down (below 0) nominal power, with the energies
    procured [kWh]."""
    uu, ud = f["used_up"].to_numpy(), f["used_down"].to_numpy()
    up_label = "procured ramp-up (nominal power)" if uu.any() else None
    down_label = "procured ramp-down (nominal power, below 0)" if ud.any() else None
    pax.fill_between(t, 0, uu, step="post", color=COLORS["up_used"], lw=0.6, label=up_label)
    pax.fill_between(t, -ud, 0, step="post", color=COLORS["down_used"], lw=0.6, label=down_label)
    pax.axhline(0, color="k", lw=0.5)
    lim = max(float(uu.max(initial=0)), float(ud.max(initial=0)), 1.0) * 1.25
    pax.set_ylim(-lim, lim)
    pax.set_ylabel("procured (kW)" + mean.replace(" (", "\n("))
    text = f"procured: {kwh['used_up']:.1f} kWh up, {kwh['used_down']:.1f} kWh down"
    pax.text(0.995, 0.93, text, transform=pax.transAxes, ha="right", va="top", fontsize=7)
    time_axis(pax, *span, label=False)


def _fig13(plt, house, scenario, start, span, save) -> list[Path]:
    """Fig. 13: zone temperatures as percentile bands over the houses, with the deadband."""
    tz = house.pivot(index="minute", columns="house", values="t_zone_c")
    t = times(start, tz.index)
    q = np.nanpercentile(tz.to_numpy(), [0, 5, 50, 95, 100], axis=1)
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    c = COLORS["temp"]
    ax.fill_between(t, q[0], q[4], color=c, alpha=0.15, lw=0, label="min-max of the houses")
    ax.fill_between(t, q[1], q[3], color=c, alpha=0.4, lw=0, label="5-95 % of the houses")
    ax.plot(t, q[2], color="#7A2E5F", lw=1.0, label=f"median of {tz.shape[1]} houses")
    h = scenario["houses"]
    half = 0.5 * float(h["deadband_c"])
    bands = [("cooling", float(h["hvac_setpoint_c"]))]
    if "hvac_mode" in house.columns and (house["hvac_mode"] == -1).any():
        bands = [("heating", float(setting(scenario, "houses.hvac_heating_setpoint_c")))] + (
            bands if (house["hvac_mode"] == 1).any() else [])  # fmt: skip
    base = "base " if scenario.get("controller", {}).get("mode") == "setpoint_reset" else ""
    for i, (mode, sp) in enumerate(bands):
        ls = "--" if i == 0 else ":"
        ax.axhline(sp - half, color=COLORS["ref"], lw=0.8, ls=ls,
                   label=f"{base}{mode} deadband {sp - half:g}-{sp + half:g} °C")  # fmt: skip
        ax.axhline(sp + half, color=COLORS["ref"], lw=0.8, ls=ls)
    ax.set_ylabel("zone temperature (°C)")
    legend_below(fig, [ax])
    ax.set_title("Zone temperatures of all houses")
    time_axis(ax, *span)
    return save(fig, "fig13_zone_temperatures")


def _read_day(d: Path, table: str, day_name: str | None) -> pd.DataFrame:
    """One day of a table (the whole table of a folder without day files)."""
    if day_name is None:
        return pd.read_parquet(d / f"{table}.parquet")
    return pd.read_parquet(d / f"{table}.parquet" / day_name)
