"""Figures from recorded results, after the paper's (matplotlib, a pvcosim dependency).

``pvcosim report DIR`` writes into ``DIR/figures``, as PNG (200 dpi) and, asked for, SVG and
PDF (vector; ``formats``):

- ``fig03_cycling``: HVAC cycles per hour against run-time fraction, every house-hour, with the
  eq (1) bell curve at the fitted community Nmax (paper Fig. 3);
- ``fig05_occupancy``: active occupants of every house over the day (Fig. 5);
- ``fig07_pv_load``: PV output and total building load (Fig. 7);
- ``fig08_voltage``: voltage of buses 6 and 33 with the ANSI C84.1 limits and, with a step
  voltage regulator, its band and tap position (Fig. 8, 16);
- ``fig09_flexibility``: HVAC and DHW power with the available ramp-up and ramp-down
  flexibility (Fig. 9) and, with voltage support, the procured flexibility in a panel of its
  own (Figs. 12, 15, 18);
- ``fig13_zone_temperatures``: the houses' zone temperatures as median, 5-95 % and min-max
  bands with the deadband (Fig. 13).

A run over several days draws these for its first day, and the figures of the whole run:

- ``year01_daily``: tap operations (with an SVR) and the lowest and highest voltage of every
  day, with the ANSI limits;
- ``year02_monthly_energy``: the energy of each month: feeder load, PV, HVAC, water heaters;
- ``year03_voltage_heatmap``: the monitored bus's voltage by day and time of day.

Every figure has the same style (:data:`STYLE`, set by :func:`pyplot`), the local time of the
scenario's date on its time axis (:func:`time_axis`) and, for a run the manifest marks
aborted, "aborted at minute k" above it (:func:`aborted_note`); :func:`make_report` also tells
its ``log`` in one line what of such a run is partial (:func:`partial_note`), and a folder that
holds no step is :class:`NothingRecorded`. Every table is read a day at a
time (``days.csv`` and the day files), so a year draws in flat memory.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime
from pvcosim.scenario_keys import setting

#: Resolution of the PNG files [dots per inch].
DPI = 200
#: The file formats :func:`save_figure` writes: PNG (raster, :data:`DPI`), SVG and PDF (vector).
FORMATS = ("png", "svg", "pdf")

#: Colours of the quantities every figure shares (Okabe-Ito, colour-blind safe).
COLORS = {
    "bus6": "#0072B2",
    "bus33": "#D55E00",
    "load": "#0072B2",
    "pv": "#E69F00",
    "up": "#D55E00",
    "down": "#0072B2",
    "up_used": "#8B1A00",
    "down_used": "#002F6C",
    "band": "#009E73",
    "tap": "#555555",
    "ref": "#222222",
    "temp": "#CC79A7",
    "aborted": "#B22222",
}
#: One colour per case, the same in every cross-case figure.
CASE_COLORS = {
    "case1": "#000000",
    "case2": "#E69F00",
    "case3": "#0072B2",
    "case4": "#009E73",
    "case5": "#CC79A7",
}
#: ANSI C84.1 range A service voltage limits [p.u.].
ANSI_PU = (0.95, 1.05)

#: matplotlib settings of every pvcosim figure (fonts, sizes, grid, colours, resolution).
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.5,
    "axes.linewidth": 0.8,
    "lines.linewidth": 1.0,
    "legend.framealpha": 0.9,
    "legend.edgecolor": "0.8",
    "figure.constrained_layout.use": True,
    "savefig.dpi": DPI,
    "svg.fonttype": "none",  # text stays text in SVG
    "svg.hashsalt": "pvcosim",  # the same ids every time: files differ only when figures do
    "pdf.fonttype": 42,  # TrueType: editable text in PDF
}


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend with :data:`STYLE` and the
    Okabe-Ito colour cycle set (imported only when drawing)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from cycler import cycler

    plt.rcParams.update(STYLE)
    plt.rcParams["axes.prop_cycle"] = cycler(
        color=["#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9", "#000000"]
    )
    return plt


def parse_formats(text: str | Iterable[str] | None) -> tuple[str, ...]:
    """``"png,svg,pdf"`` (or a list of them) -> ``("png", "svg", "pdf")``.

    Parameters
    ----------
    text : str or iterable of str, optional
        Comma-separated formats of :data:`FORMATS`; None or empty: PNG only.

    Returns
    -------
    tuple of str
        The formats, in the order given, each once.

    Raises
    ------
    ValueError
        If a format is not one of :data:`FORMATS`.
    """
    if text is None:
        return ("png",)
    items = text.split(",") if isinstance(text, str) else list(text)
    out: list[str] = []
    for item in items:
        f = item.strip().lower().lstrip(".")
        if not f:
            continue
        if f not in FORMATS:
            raise ValueError(f"unknown figure format {item!r} (known: {', '.join(FORMATS)})")
        if f not in out:
            out.append(f)
    return tuple(out) or ("png",)


#: File metadata that would change with every drawing, left out (the same figure, the same file).
_NO_DATE = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}


def save_figure(
    fig, path: str | Path, formats: Iterable[str] = ("png",), note: str | None = None
) -> list[Path]:
    """Write a figure in every format asked for and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        The file to write, its suffix replaced by each format's (``fig08_voltage.png`` ->
        ``fig08_voltage.svg``, ...).
    formats : iterable of str
        Of :data:`FORMATS`: ``png`` at :data:`DPI`, ``svg`` and ``pdf`` as vector graphics.
    note : str, optional
        A line drawn in red above the figure (the "aborted at minute k" of an aborted run).

    Returns
    -------
    list of Path
        The files written, one per format.
    """
    import matplotlib.pyplot as plt

    if note:
        old = fig.get_suptitle()
        fig.suptitle(note + (f"\n{old}" if old else ""), color=COLORS["aborted"],
                     fontsize=STYLE["axes.titlesize"], fontweight="bold")  # fmt: skip
    base = Path(path)
    paths = []
    for f in parse_formats(list(formats)):
        p = base.with_suffix(f".{f}")
        fig.savefig(p, format=f, dpi=DPI, metadata=_NO_DATE[f])
        paths.append(p)
    plt.close(fig)
    return paths


# --------------------------------------------------------------------------- time axes
def utc_offset(start: pd.Timestamp) -> str:
    """``"UTC-07:00"``: the offset of a local time from UTC (the scenario's standard time)."""
    off = start.strftime("%z")
    if not off:
        return "local time"
    return f"UTC{off[:3]}:{off[3:]}"


def _clock(end: float, tz):
    """``HH:MM`` of local time, the midnight that ends the axis (``end``) as ``24:00``."""
    import matplotlib.dates as mdates
    from matplotlib.ticker import FuncFormatter

    hm = mdates.DateFormatter("%H:%M", tz=tz)

    def text(x, pos=None):
        t = hm(x, pos)
        return "24:00" if t == "00:00" and abs(x - end) < 1e-6 else t

    return FuncFormatter(text)


def time_axis(ax, start: pd.Timestamp, end: pd.Timestamp | None = None, label: bool = True):
    """The local time of day on ``ax``'s x axis (the scenario's date and time zone).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes whose x data are time-zone aware timestamps (:attr:`pvcosim.api.Results.bus`'s
        index, or :func:`times`).
    start : pandas.Timestamp
        The first time shown (local, time-zone aware: the run's minute 0 or its first day).
    end : pandas.Timestamp, optional
        The last; default a day after ``start``. Up to a day and a half: ``HH:MM`` ticks
        (every 3 h for a day, closer for a shorter span) and the date in the axis label;
        longer: dates.
    label : bool
        Set the axis label (False for the upper panels of a shared x axis).
    """
    import matplotlib.dates as mdates

    tz = start.tzinfo
    end = end if end is not None else start + pd.Timedelta(days=1)
    span_h = (end - start) / pd.Timedelta(hours=1)
    if span_h <= 36:
        if span_h <= 3:
            loc = mdates.MinuteLocator(byminute=[0, 15, 30, 45], tz=tz)
        elif span_h <= 8:
            loc = mdates.HourLocator(tz=tz)
        else:
            loc = mdates.HourLocator(byhour=range(0, 24, 3), tz=tz)
        ax.xaxis.set_major_locator(loc)
        ax.xaxis.set_major_formatter(_clock(mdates.date2num(end), tz))
        text = f"local time on {start.day} {start:%B %Y} ({utc_offset(start)})"
    else:
        loc = mdates.AutoDateLocator(tz=tz, maxticks=10)
        ax.xaxis.set_major_locator(loc)
        ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(loc, tz=tz))
        text = f"local date and time from {start.day} {start:%B %Y} ({utc_offset(start)})"
    ax.set_xlim(start, end)
    if label:
        ax.set_xlabel(text)


def times(start: pd.Timestamp, minutes) -> pd.DatetimeIndex:
    """Local times of minutes from the scenario's minute 0 (``minute`` or ``t_s / 60``)."""
    return pd.DatetimeIndex(start + pd.to_timedelta(np.asarray(minutes, float) * 60.0, unit="s"))


def run_start(d: str | Path) -> pd.Timestamp:
    """Local time (time-zone aware) of a results folder's minute 0."""
    from pvcosim.api import _start_time

    scenario = json.loads((Path(d) / "manifest.json").read_text())["scenario"]
    spec = json.dumps(scenario["weather"], sort_keys=True)
    return _start_time(spec, int(scenario["run"]["seed"]))


def aborted_note(d: str | Path) -> str | None:
    """``"run aborted at minute k of n"`` for a folder whose manifest says it was aborted
    (``k``: the first minute its tables do not hold; ``n`` the minutes planned, ``of a-b``
    their span for a run that starts at minute ``a`` > 0), else None."""
    import pyarrow.parquet as pq

    d = Path(d)
    try:
        manifest = json.loads((d / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    if manifest.get("status") != "aborted":
        return None
    run = manifest.get("scenario", {}).get("run", {})
    planned = int(run.get("days") or 0) * 1440 or int(run.get("minutes") or 0)
    path = d / "system.parquet"
    files = sorted(path.glob("day-*.parquet")) if path.is_dir() else [path]
    k = start = int(run.get("start_minute") or 0)  # nothing recorded: the first one planned
    if files and files[-1].exists():
        cols = [c for c in ("minute", "t_s") if c in pq.read_schema(files[-1]).names]
        t = pq.read_table(files[-1], columns=cols).to_pandas()
        if len(t):
            step_s = int(setting(manifest.get("scenario", {}), "run.step_s"))
            last_s = float(t["t_s"].max()) if "t_s" in t.columns else 60.0 * t["minute"].max()
            k = int((last_s + step_s) // 60)
    of = (f" of {start}-{start + planned}" if start else f" of {planned}") if planned else ""
    return f"run aborted at minute {k}{of} (manifest.json: abort_reason): the data end there"


class NothingRecorded(ValueError):
    """A results folder whose tables hold no step (a run stopped before its first recorded
    minute): there is nothing to draw. The message says so, naming the folder."""


def partial_note(d: str | Path) -> str | None:
    """One line saying what is partial in an aborted run's folder (None: not aborted): where
    the data end (:func:`aborted_note`), the last recorded day, from when to when it holds
    steps, and, for a run of several days, whether the daily figures (``year01``, ``year02``,
    from ``days.csv``) have it: a day the recorder did not end has no row there, so they
    leave it out, while the heatmap (``year03``) shows it as far as it goes."""
    import pyarrow.parquet as pq

    from pvcosim.results.tables import day_of_file

    d = Path(d)
    note = aborted_note(d)
    files = sorted((d / "system.parquet").glob("day-*.parquet"))
    if note is None or not files:
        return None
    names = pq.read_schema(files[-1]).names
    t = pq.read_table(files[-1], columns=[c for c in ("minute", "t_s") if c in names])
    t_s = t.column("t_s").to_numpy() if "t_s" in names else 60 * t.column("minute").to_numpy()
    if not len(t_s):
        return None
    day = day_of_file(files[-1])
    step_s = int(setting(_manifest_scenario(d), "run.step_s"))
    first_min = (float(t_s.min()) / 60.0) - 1440 * day
    end_min = (float(t_s.max()) + step_s) / 60.0 - 1440 * day
    line = (f"{note}; the last day recorded, day {day}, holds {_hhmm(first_min)}-"
            f"{_hhmm(end_min)} ({len(np.unique(t_s)) * step_s / 60.0:g} min)")  # fmt: skip
    if len(files) > 1:
        rows = pd.read_csv(d / "days.csv")["day"] if (d / "days.csv").exists() else []
        if day in set(rows):
            line += ": its row of days.csv (year01, year02) covers only those"
        else:
            line += (": year03 shows it so far; year01 and year02 leave it out (days.csv has a "
                     "row for each day that ended)")  # fmt: skip
    return line


def _manifest_scenario(d: Path) -> dict[str, Any]:
    return json.loads((d / "manifest.json").read_text()).get("scenario", {})


def _hhmm(minute: float) -> str:
    """Minutes from a day's midnight as ``HH:MM`` (``24:00`` the next midnight)."""
    return f"{int(minute // 60):02d}:{int(minute % 60):02d}"


def ansi_lines(ax, label: bool = True) -> None:
    """The ANSI C84.1 range A limits, labelled in the legend and at the right end."""
    lo, hi = ANSI_PU
    text = f"ANSI C84.1 range A, {lo:.2f} / {hi:.2f} p.u." if label else None
    ax.axhline(lo, color=COLORS["ref"], lw=0.8, ls="--", label=text)
    ax.axhline(hi, color=COLORS["ref"], lw=0.8, ls="--")
    for v in ANSI_PU:
        ax.annotate(f"{v:.2f} p.u.", xy=(1.0, v), xycoords=("axes fraction", "data"),
                    xytext=(3, 0), textcoords="offset points", ha="left", va="center",
                    fontsize=7, color=COLORS["ref"], annotation_clip=False)  # fmt: skip


def band_label(band: tuple[int, float, float]) -> str:
    """Legend text of :func:`svr_band`'s band: ``"SVR band at bus 6: 1.000 ± 0.0125 p.u."``."""
    b, lo, hi = band
    return f"SVR band at bus {b}: {(lo + hi) / 2:.3f} ± {(hi - lo) / 2:.4f} p.u."


def band_span(ax, band: tuple[int, float, float] | None) -> None:
    """The SVR's band (:func:`svr_band`) shaded and labelled on ``ax``; nothing when None."""
    if band is not None:
        ax.axhspan(band[1], band[2], color=COLORS["band"], alpha=0.18, lw=0,
                   label=band_label(band))  # fmt: skip


def svr_band(scenario: dict[str, Any]) -> tuple[int, float, float] | None:
    """(regulated bus, lower, upper bound [p.u.]) of a scenario's step voltage regulator:
    ``setpoint_pu -+ deadband_pu`` (``deadband_pu`` is the band's half-width,
    :func:`pvcosim.grid.svr.svr_control`); None without one."""
    if not scenario.get("grid", {}).get("svr", {}).get("enabled"):
        return None
    sp = float(setting(scenario, "grid.svr.setpoint_pu"))
    half = float(setting(scenario, "grid.svr.deadband_pu"))
    return int(setting(scenario, "grid.svr.to_bus")), sp - half, sp + half


# --------------------------------------------------------------------------- the day figures
def make_report(
    results_dir: str | Path,
    out_dir: str | Path | None = None,
    formats: Iterable[str] = ("png",),
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """Draw every figure of one run.

    Parameters
    ----------
    results_dir : str or Path
        The run's results folder.
    out_dir : str or Path, optional
        Where to write (default ``results_dir/figures``).
    formats : iterable of str
        Of :data:`FORMATS` (``("png", "svg", "pdf")``: all three); default PNG only.
    log : callable, optional
        Told, one line each, of a figure the run cannot give (fig03 needs a whole hour) and,
        for an aborted run, of what is partial (:func:`partial_note`).

    Returns
    -------
    list of Path
        Every file written.

    Raises
    ------
    NothingRecorded
        The run recorded no step (nothing is written).
    """
    plt = pyplot()
    formats = parse_formats(list(formats))
    d = Path(results_dir)
    out = Path(out_dir) if out_dir else d / "figures"
    manifest = json.loads((d / "manifest.json").read_text())
    scenario = manifest["scenario"]
    note = aborted_note(d)
    day_files = sorted((d / "bus.parquet").glob("day-*.parquet"))
    first = day_files[0].name if day_files else None  # the day figures show the first day
    recorded = bool(day_files) or (d / "bus.parquet").is_file()  # (a folder of before days)
    if recorded:
        bus = _read_day(d, "bus", first)
        house = _read_day(d, "house", first)
        system = _read_day(d, "system", first)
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

    # Fig. 5: occupancy of every house.
    if "occupants" in house.columns:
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
        ax.set_title("Occupancy schedules of all houses (cf. paper Fig. 5)")
        time_axis(ax, *span)
        paths += save(fig, "fig05_occupancy")

    # Fig. 7: PV and total building load on the feeder.
    feeder = bus.groupby("minute")[["p_load_kw", "p_pv_kw"]].sum() / 1000.0
    t = times(start, feeder.index)
    fig, ax = plt.subplots(figsize=(7.0, 3.0))
    ax.plot(t, feeder.p_load_kw, color=COLORS["load"], label="building load (scaled to the buses)")
    ax.plot(t, feeder.p_pv_kw, color=COLORS["pv"], label="PV output")
    ax.set_ylabel("power (MW)")
    ax.set_ylim(bottom=0)
    legend_below(fig, [ax])
    ax.set_title("PV output and total building load on the feeder (cf. paper Fig. 7)")
    time_axis(ax, *span)
    paths += save(fig, "fig07_pv_load")

    paths += _fig08(plt, bus, system, scenario, start, span, save)
    paths += _fig09(plt, house, system, start, span, save)
    paths += _fig13(plt, house, scenario, start, span, save)
    if len(day_files) > 1:
        paths.extend(year_figures(d, out, formats, log=log))
    return paths


def day_span(start: pd.Timestamp, minutes: pd.Index, step_s: int):
    """(first, last) time of the day figures' x axis: the whole local day of the first minute
    when the data cover most of it, else the data's own span."""
    if not len(minutes):
        return start, start + pd.Timedelta(days=1)
    m0, m1 = float(minutes.min()), float(minutes.max()) + step_s / 60.0
    midnight = start + pd.Timedelta(days=int(m0 // 1440))
    if m1 - m0 > 20 * 60:
        return midnight, midnight + pd.Timedelta(days=1)
    return tuple(times(start, [m0, m1]))


def _fig03(plt, house: pd.DataFrame, step_s: int, save) -> list[Path]:
    """Fig. 3: cycles per hour against run-time fraction with the eq (1) fit."""
    on = house.pivot(index="house", columns="minute", values="hvac_on").to_numpy().astype(bool)
    per_hour = 3600 // step_s if step_s <= 3600 else 1
    if on.shape[1] < per_hour or 3600 % step_s != 0:
        return []
    n, x = hourly_cycles_and_runtime(on, per_hour)
    nmax = fit_nmax(n, x)
    fig, ax = plt.subplots(figsize=(5.0, 3.8))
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
    ax.set_title("HVAC cycling rate vs run-time fraction (cf. paper Fig. 3)")
    ax.legend(loc="upper right", title=f"N of the points jittered by ±{j} h$^{{-1}}$ (uniform)\n"
              "for display only; the fit uses the counts", title_fontsize=7)  # fmt: skip
    return save(fig, "fig03_cycling")


def legend_below(fig, axes, ncol: int = 3) -> None:
    """One legend for the whole figure, below its axes: every labelled artist of ``axes``,
    each label once (nothing drawn over the data)."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    if handles:
        fit = max(1, 104 // max(len(lab) + 8 for lab in labels))  # 7-inch figure, 8 pt text
        fig.legend(handles, labels, loc="outside lower center", ncol=min(ncol, len(labels), fit))


def _fig08(plt, bus, system, scenario, start, span, save) -> list[Path]:
    """Fig. 8 / 16: voltages of buses 6 and 33; with an SVR its band and, in a panel below,
    its tap position."""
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
    title = "Feeder voltage (cf. paper Figs. 8 and 16)"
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
        title = "Feeder voltage, SVR band and tap position (cf. paper Figs. 8 and 16)"
    time_axis(axes[-1], *span)
    legend_below(fig, axes)
    ax.set_title(title)
    return save(fig, "fig08_voltage")


def _fig09(plt, house, system, start, span, save) -> list[Path]:
    """Fig. 9: power with the available flexibility; the procured in a panel below each unit
    that was procured from."""
    units = (("p_hvac_kw", "hvac", "HVAC"), ("p_dhw_kw", "dhw", "Water heater (DHW)"))

    def procured(kind, side):
        return system[f"used_{kind}_{side}_kw"].fillna(0).to_numpy()

    used = [bool((procured(k, "up") > 0).any() or (procured(k, "down") > 0).any())
            for _, k, _ in units]  # fmt: skip
    ratios = [r for u in used for r in ([3, 1.2] if u else [3])]
    fig, axes = plt.subplots(len(ratios), 1, figsize=(7.0, 3.0 + 1.25 * len(ratios)),
                             sharex=True, gridspec_kw={"height_ratios": ratios})  # fmt: skip
    row = 0
    for (col, kind, name), u in zip(units, used, strict=True):
        ax = axes[row]
        p = house.groupby("minute")[col].sum()
        t = times(start, p.index)
        up, down = system[f"flex_{kind}_up_kw"], system[f"flex_{kind}_down_kw"]
        ax.fill_between(t, p, p + up, color=COLORS["up"], alpha=0.25, lw=0,
                        label="available ramp-up flexibility")  # fmt: skip
        ax.fill_between(t, np.maximum(p - down, 0), p, color=COLORS["down"], alpha=0.3, lw=0,
                        label="available ramp-down flexibility")  # fmt: skip
        ax.plot(t, p, color="k", lw=0.8, label="power of the units (houses, unscaled)")
        ax.set_ylabel("power (kW)")
        ax.set_ylim(bottom=0)
        ax.set_title(f"{name} power and available flexibility (cf. paper Fig. 9)")
        time_axis(ax, *span, label=False)
        row += 1
        if u:
            pax = axes[row]
            row += 1
            uu, ud = procured(kind, "up"), procured(kind, "down")
            up_label = "procured ramp-up (nominal power)" if uu.any() else None
            down_label = "procured ramp-down (nominal power, below 0)" if ud.any() else None
            pax.fill_between(t, 0, uu, step="post", color=COLORS["up_used"], lw=0.6,
                             label=up_label)  # fmt: skip
            pax.fill_between(t, -ud, 0, step="post", color=COLORS["down_used"], lw=0.6,
                             label=down_label)  # fmt: skip
            pax.axhline(0, color="k", lw=0.5)
            lim = max(float(uu.max(initial=0)), float(ud.max(initial=0)), 1.0) * 1.25
            pax.set_ylim(-lim, lim)
            pax.set_ylabel("procured\n(kW)")
            text = f"procured: {uu.sum() / 60:.1f} kWh up, {ud.sum() / 60:.1f} kWh down"
            pax.text(0.995, 0.93, text, transform=pax.transAxes, ha="right", va="top",
                     fontsize=7)  # fmt: skip
            time_axis(pax, *span, label=False)
    time_axis(axes[-1], *span)
    legend_below(fig, axes, ncol=2)
    return save(fig, "fig09_flexibility")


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
    ax.set_title("Zone temperatures of all houses (cf. paper Fig. 13)")
    time_axis(ax, *span)
    return save(fig, "fig13_zone_temperatures")


def _read_day(d: Path, table: str, day_name: str | None) -> pd.DataFrame:
    """One day of a table (the whole table of a folder without day files)."""
    if day_name is None:
        return pd.read_parquet(d / f"{table}.parquet")
    return pd.read_parquet(d / f"{table}.parquet" / day_name)


# --------------------------------------------------------------------------- the year figures
def year_figures(
    d: Path,
    out: Path,
    formats: Iterable[str] = ("png",),
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """The figures of a run of several days (``year*``), from ``days.csv`` and the
    monitored bus's voltage read a day file at a time.

    ``days.csv`` has a row for each day that ended: an aborted run's last, partial day is in
    the heatmap (as far as it was recorded) but not in the daily and monthly figures, which a
    run without a day that ended (no row) does not get (``log`` is told).

    Parameters
    ----------
    d : Path
        The results folder.
    out : Path
        Where to write.
    formats : iterable of str
        Of :data:`FORMATS`.
    log : callable, optional
        Told, in one line, of figures the run cannot give.

    Returns
    -------
    list of Path
        Every file written.
    """
    import pyarrow.parquet as pq

    from pvcosim.results.metrics import DAILY_COLUMNS
    from pvcosim.results.tables import day_of_file

    plt = pyplot()
    from pvcosim.api import load

    formats = parse_formats(list(formats))
    note = aborted_note(d)
    run = load(d)
    scenario = run.scenario
    day_files = sorted((d / "bus.parquet").glob("day-*.parquet"))
    if (d / "days.csv").exists():
        days = run.days
    else:  # the recorder stopped before the first midnight it reached
        days = pd.DataFrame({c: pd.Series(dtype=float) for c in DAILY_COLUMNS})
    start = run_start(d)
    zone = utc_offset(start)
    paths: list[Path] = []
    if len(days):
        paths += _daily_figures(plt, days, zone, out, formats, note)
    elif log is not None:
        log(f"{d}: no year01_daily or year02_monthly_energy: no day of the run ended "
            "(days.csv has no row)")  # fmt: skip

    bus_id = int(scenario["grid"]["monitored_bus"])
    numbers = [day_of_file(f) for f in day_files] + [int(k) for k in days["day"]]
    day0 = min(numbers)
    n_days = max(numbers) - day0 + 1
    grid = np.full((n_days, 1440), np.nan)
    for f in day_files:
        t = pq.read_table(f, columns=["minute", "v_pu"], filters=[("bus", "=", bus_id)])
        m = t.column("minute").to_numpy()
        grid[m // 1440 - day0, m % 1440] = t.column("v_pu").to_numpy()
    first = (start + pd.Timedelta(days=day0)).tz_localize(None)
    fig, ax = plt.subplots(figsize=(7.0, 4.2 if n_days > 20 else 3.2))
    from matplotlib.colors import TwoSlopeNorm

    lo_v, hi_v = float(np.nanmin(grid)), float(np.nanmax(grid))
    norm = TwoSlopeNorm(1.0, lo_v, hi_v) if lo_v < 1.0 < hi_v else None  # 1 p.u. white
    im = ax.imshow(grid, aspect="auto", interpolation="nearest", cmap="RdYlBu_r", norm=norm,
                   extent=(0, 24, n_days, 0))  # fmt: skip
    fig.colorbar(im, ax=ax, label=f"bus {bus_id} voltage (p.u.)")
    ax.set_xticks(range(0, 25, 3), [f"{h:02d}:00" for h in range(0, 25, 3)])
    ax.set_xlabel(f"local time of day ({zone})")
    dates = pd.date_range(first, periods=n_days, freq="D")
    if n_days <= 31:  # a tick on every day (or every k-th), at the middle of its row
        k = -(-n_days // 16)
        ax.set_yticks(np.arange(0, n_days, k) + 0.5, [f"{t.day} {t:%b}" for t in dates[::k]])
    else:  # a tick on the first of every month, at the top of its row
        firsts = [i for i, t in enumerate(dates) if t.day == 1] or [0]
        ax.set_yticks(firsts, [f"{dates[i]:%b}" for i in firsts])
    ax.set_ylabel(f"local date ({first.year})")
    ax.grid(False)
    ax.set_title(f"Voltage at bus {bus_id} by day and time of day")
    paths += save_figure(fig, out / "year03_voltage_heatmap.png", formats, note)
    return paths


def _daily_figures(plt, days: pd.DataFrame, zone: str, out: Path, formats, note) -> list[Path]:
    """``year01_daily`` and ``year02_monthly_energy`` from ``days.csv``'s rows."""
    import matplotlib.dates as mdates

    date = pd.Series(days.index.tz_localize(None), index=days.index)
    paths: list[Path] = []

    def date_axis(ax):
        loc = mdates.AutoDateLocator(maxticks=14)
        ax.xaxis.set_major_locator(loc)
        ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(loc))

    taps = days["svr_tap_operations"]
    has_svr = taps.notna().any()
    fig, axes = plt.subplots(2 if has_svr else 1, 1, figsize=(7.0, 5.0 if has_svr else 3.2),
                             sharex=True, squeeze=False)  # fmt: skip
    ax = axes[0, 0]
    noon = date + pd.Timedelta(hours=12)  # a day's bar over its own day
    lo_v, hi_v = days["min_voltage_pu"], days["max_voltage_pu"]
    ax.bar(noon, hi_v - lo_v, bottom=lo_v, width=0.8 if len(days) <= 60 else 1.0,
           color=COLORS["bus6"], alpha=0.6, lw=0,
           label="lowest to highest voltage of the day (any bus but the substation)")  # fmt: skip
    ansi_lines(ax)
    ax.set_ylabel("voltage (p.u.)")
    ax.set_title("Daily voltage range")
    legend_below(fig, [ax], ncol=1)
    if has_svr:
        axes[1, 0].bar(noon, taps.fillna(0), width=0.8 if len(days) <= 60 else 1.0,
                       color=COLORS["tap"])  # fmt: skip
        axes[1, 0].set_ylabel("SVR tap operations\nper day")
    date_axis(axes[-1, 0])
    axes[-1, 0].set_xlabel(f"local date ({zone})")
    paths += save_figure(fig, out / "year01_daily.png", formats, note)

    month = date.dt.to_period("M")
    energy = days.groupby(month.to_numpy())[["load_kwh", "pv_kwh", "hvac_kwh", "dhw_kwh"]].sum()
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    x = np.arange(len(energy))
    bars = (("load_kwh", "feeder load", COLORS["load"]), ("pv_kwh", "PV", COLORS["pv"]),
            ("hvac_kwh", "HVAC (houses, unscaled)", COLORS["band"]),
            ("dhw_kwh", "water heaters (houses, unscaled)", COLORS["temp"]))  # fmt: skip
    for i, (col, name, color) in enumerate(bars):
        ax.bar(x + (i - 1.5) * 0.2, energy[col] / 1000.0, width=0.2, label=name, color=color)
    ax.set_xticks(x, [m.strftime("%b %Y") if len(energy) < 6 else m.strftime("%b")
                      for m in energy.index])  # fmt: skip
    ax.set_xlabel("month" + (f" of {energy.index[0].year}" if len(energy) >= 6 else ""))
    ax.set_ylabel("energy per month (MWh)")
    legend_below(fig, [ax], ncol=2)  # off the bars: a legend inside covered the summer's
    ax.set_title("Monthly energy")
    ax.grid(False, axis="x")
    paths += save_figure(fig, out / "year02_monthly_energy.png", formats, note)
    return paths
