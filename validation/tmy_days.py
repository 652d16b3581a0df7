"""Typical-year days: a table of one month's days, and the accuracy of the 1-minute series.

Made for picking ensemble days (a clear hot day, a volatile monsoon day) for ``weather.source =
"epw"`` and for the numbers in docs/weather_pv.md. Run from the checkout::

    .venv/bin/python validation/tmy_days.py table --month 7
    .venv/bin/python validation/tmy_days.py accuracy --seed 2019

``table`` prints a Markdown table (paste it into docs/weather_pv.md). Columns, per day of the
typical year (the file's hourly values, and the 1-minute series ``pvcosim`` builds from them
with the given seed):

* ``GHI kWh/m2``: daily global horizontal irradiation (the file's hours; the minutes keep it);
* ``kc day``: daily clear-sky index, GHI over the 1-minute Ineichen clear sky of the day;
* ``cloudy h``: daylight hours given sub-hourly cloud passages (beam index between the clear
  and overcast limits, pvcosim.weather.tmy_clouds.cover_fraction);
* ``VI``: variability index of the 1-minute GHI (Stein, Hansen & Reno 2012: length of the GHI
  curve over that of the clear-sky curve, 1-minute steps; 1 = clear, > 5 = highly variable);
* ``ramps``: 1-minute GHI changes above 200 W/m2;
* ``Tmax``, ``Tmin``: extremes of the file's hourly dry-bulb temperature [C].

``accuracy`` builds the whole year at 1-minute resolution and prints, per irradiance
component, the largest difference between the hourly means of the minutes and the file's
hourly values, by mean solar elevation of the hour, and the annual energy difference.

References: J. S. Stein, C. W. Hansen and M. J. Reno, "The variability index: a new and novel
metric for quantifying irradiance and PV output variability", World Renewable Energy Forum,
Denver, 2012.
"""

from __future__ import annotations

import argparse
import calendar

import numpy as np

from pvcosim.weather import tmy, tmy_clouds, tmy_day
from pvcosim.weather.series import CloudParams


def variability_index(ghi_w_m2: np.ndarray, ghi_cs_w_m2: np.ndarray, dt_min: float = 1.0) -> float:
    """Stein et al. (2012) variability index of a 1-minute GHI series [-]."""
    num = np.sum(np.sqrt(np.diff(ghi_w_m2) ** 2 + dt_min**2))
    den = np.sum(np.sqrt(np.diff(ghi_cs_w_m2) ** 2 + dt_min**2))
    return float(num / den)


def day_row(year: tmy.TypicalYear, month: int, day: int, seed: int) -> dict[str, float]:
    """The table's numbers for one day."""
    date = f"{month:02d}-{day:02d}"
    w = tmy_day.typical_year_weather(year, date, 1440, seed, CloudParams())
    cs = tmy_day.clear_sky(year, date, 1440)
    h0 = 24 * tmy.day_index(month, day) - year.first_hour
    ghi_h = year.ghi_w_m2[h0 : h0 + 24]
    dcs_h = cs["dni_w_m2"].reshape(24, 60).mean(axis=1)
    gcs_h = cs["ghi_w_m2"].reshape(24, 60).mean(axis=1)
    kb_h = np.divide(year.dni_w_m2[h0 : h0 + 24], dcs_h, out=np.zeros(24), where=dcs_h > 0)
    f = tmy_clouds.cover_fraction(kb_h, CloudParams().beam_transmittance)
    n_shade = np.rint(60 * f)
    cloudy = (gcs_h >= tmy_clouds.GHI_CLEAR_CLOUDS_MIN_W_M2) & (n_shade > 0) & (n_shade < 60)
    t = year.t_out_c[h0 : h0 + 24]
    return {
        "ghi_kwh_m2": float(ghi_h.sum()) / 1000.0,
        "kc_day": float(w.ghi_w_m2.sum() / cs["ghi_w_m2"].sum()),
        "cloudy_h": int(cloudy.sum()),
        "vi": variability_index(w.ghi_w_m2, cs["ghi_w_m2"]),
        "ramps": int(np.count_nonzero(np.abs(np.diff(w.ghi_w_m2)) > 200.0)),
        "t_max_c": float(t.max()),
        "t_min_c": float(t.min()),
    }


def table(month: int, seed: int, path: str | None = None, kind: str = "epw") -> str:
    """Markdown table of every day of ``month``."""
    year = tmy.read_typical_year(path or tmy.default_path(), kind)
    src = year.month_source_years().get(month, "?")
    lines = [
        f"Typical-year {calendar.month_name[month]} (month taken from {src}), "
        f"1-minute series with seed {seed}:",
        "",
        "| day | GHI kWh/m2 | kc day | cloudy h | VI | ramps | Tmax C | Tmin C |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for day in range(1, calendar.monthrange(2019, month)[1] + 1):
        r = day_row(year, month, day, seed)
        lines.append(
            f"| {month:02d}-{day:02d} | {r['ghi_kwh_m2']:.2f} | {r['kc_day']:.2f} | "
            f"{r['cloudy_h']} | {r['vi']:.1f} | {r['ramps']} | {r['t_max_c']:.1f} | "
            f"{r['t_min_c']:.1f} |"
        )
    return "\n".join(lines)


def accuracy(seed: int, path: str | None = None, kind: str = "epw") -> str:
    """Hourly means of the 1-minute series of the whole year against the file's hours."""
    year = tmy.read_typical_year(path or tmy.default_path(), kind)
    if not year.full_year:
        raise SystemExit(f"{year.path}: an excerpt ({year.days_label()}); need the full year")
    w = tmy_day.typical_year_weather(year, "01-01", 365 * 1440, seed, CloudParams())
    smooth = tmy_day.typical_year_weather(
        year, "01-01", 365 * 1440, seed, CloudParams(enabled=False)
    )
    elev = 90.0 - w.sun_zenith_deg.reshape(-1, 60).mean(axis=1)
    classes = (("all hours", elev > -90.0), ("elevation > 5 deg", elev > 5.0),
               ("elevation > 15 deg", elev > 15.0))  # fmt: skip
    lines = [
        f"Whole year, seed {seed}: |hourly mean of the minutes - file| [W/m2], max (p99)",
        "",
        "| component | series | " + " | ".join(c for c, _ in classes) + " | annual energy |",
        "| --- | --- |" + " ---: |" * (len(classes) + 1),
    ]
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2"):
        ref = getattr(year, name)
        for label, series in (("with clouds", w), ("smooth", smooth)):
            err = np.abs(getattr(series, name).reshape(-1, 60).mean(axis=1) - ref)
            cells = [f"{err[m].max():.2f} ({np.percentile(err[m], 99):.2f})" for _, m in classes]
            energy = getattr(series, name).sum() / 60.0 / ref.sum() - 1.0
            lines.append(f"| {name} | {label} | " + " | ".join(cells) + f" | {energy:+.3%} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    t = sub.add_parser("table", help="Markdown table of the days of a month")
    t.add_argument("--month", type=int, default=7, help="month 1..12 (default 7)")
    a = sub.add_parser("accuracy", help="hourly-mean errors of the 1-minute series, whole year")
    for p in (t, a):
        p.add_argument("--seed", type=int, default=2019, help="scenario seed (default 2019)")
        p.add_argument("--path", default=None, help="typical-year file (default: shipped EPW)")
        p.add_argument("--kind", default="epw", choices=tmy.KINDS)
    args = ap.parse_args()
    if args.cmd == "table":
        print(table(args.month, args.seed, args.path, args.kind))
    else:
        print(accuracy(args.seed, args.path, args.kind))


if __name__ == "__main__":
    main()
