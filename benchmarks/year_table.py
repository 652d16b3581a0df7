"""The month table and the facts of docs/cases/year.md, from a year's results folder.

    python benchmarks/year_table.py out/year

(``out/year`` from ``python benchmarks/year_run.py --houses 100 --days 365 --keep out/year``.)
Prints, in Markdown: a row per month and one for the run from ``days.csv`` (lowest and highest
voltage of any bus but the substation, the ANSI excursion at the monitored bus, the days with
one, the energies, HVAC cycles per unit and day), then what the page's prose cites: the minute
of the lowest voltage (its time, the outdoor temperature, how many heat pumps ran and their mean
power), each month's share of the excursion, the months of the highest voltages, and the
checks of the thermostat bands over the run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pvcosim  # noqa: E402
from pvcosim.houses.thermostat import HEATING  # noqa: E402
from pvcosim.plan import feeder_of  # noqa: E402


def month_table(days: pd.DataFrame) -> pd.DataFrame:
    """A row per month of ``days`` (``days.csv`` with a ``month`` column) and one for all."""

    def row(d: pd.DataFrame) -> dict:
        return {
            "lowest voltage [p.u.]": f"{d.min_voltage_pu.min():.3f}",
            "highest [p.u.]": f"{d.max_voltage_pu.max():.3f}",
            "ANSI excursion at the monitored bus [p.u.-min]": (
                f"{d.voltage_excursion_pu_min.sum():.1f}"
            ),
            "days with an excursion": f"{int((d.voltage_excursion_pu_min > 0).sum())}",
            "feeder load [MWh]": f"{d.load_kwh.sum() / 1e3:,.0f}",
            "PV [MWh]": f"{d.pv_kwh.sum() / 1e3:,.0f}",
            "HVAC [MWh]": f"{d.hvac_kwh.sum() / 1e3:,.1f}",
            "water heaters [MWh]": f"{d.dhw_kwh.sum() / 1e3:,.1f}",
            "HVAC cycles per unit and day": f"{d.hvac_cycles_per_unit.mean():.1f}",
        }

    rows = {m.strftime("%b"): row(d) for m, d in days.groupby("month", sort=True)}
    rows["run"] = row(days)
    return pd.DataFrame.from_dict(rows, orient="index")


def markdown(table: pd.DataFrame, first: str) -> str:
    cols = [first, *table.columns]
    lines = ["| " + " | ".join(cols) + " |", "| --- |" + " ---: |" * len(table.columns)]
    lines += ["| " + " | ".join([str(i), *map(str, r)]) + " |" for i, r in table.iterrows()]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, help="the results folder of a long run")
    args = ap.parse_args(argv)
    res = pvcosim.load(args.results)
    days = pd.read_csv(args.results / "days.csv")
    start = res.start_time.normalize()
    days["date"] = [start + pd.Timedelta(days=int(d)) for d in days.day]
    days["month"] = [pd.Timestamp(d.year, d.month, 1) for d in days.date]
    table = month_table(days)
    print(markdown(table, "month"))

    # The lowest voltage of the run: its minute, the weather and the heat pumps then.
    low_day = int(days.day[days.min_voltage_pu.idxmin()])
    bus = res.read("bus", ["bus", "v_pu"], days=low_day)
    bus = bus[bus.bus != feeder_of(res.scenario).bus[0]]  # the substation, as days.csv
    i = int(bus.v_pu.to_numpy().argmin())
    at, low = bus.index[i], bus.iloc[i]
    k = int(low.minute)
    system = res.read("system", ["t_out_c"], days=low_day)
    houses = res.read("house", ["hvac_on", "hvac_mode", "p_hvac_kw"], days=low_day)
    now = houses[houses.minute == k]
    heating = now.hvac_on & (now.hvac_mode == HEATING)
    n = len(now)
    t_out_c = round(float(system.t_out_c[system.minute == k].iloc[0]), 1) + 0.0  # no "-0.0"
    print(
        f"\nlowest voltage {low.v_pu:.3f} p.u. at bus {int(low.bus)}, {at:%d %B %H:%M} "
        f"(minute {k}); outdoor {t_out_c:.1f} C; "
        f"{int(heating.sum())} of {n} heat pumps running, {now.p_hvac_kw.mean():.1f} kW of HVAC "
        "per house on average"
    )
    exc = days.groupby("month").voltage_excursion_pu_min.sum()
    total = float(exc.sum())
    share = ", ".join(f"{m:%b} {100 * v / total:.0f} %" for m, v in exc.items())
    print(f"share of the run's excursion ({total:.1f} p.u.-min): {share}")
    high = days.groupby("month").max_voltage_pu.max().sort_values(ascending=False)
    print(
        "highest voltages: "
        + ", ".join(f"{m:%b} {v:.3f}" for m, v in high.head(4).items())
        + f"; days at or above 1.05 p.u.: {int((days.max_voltage_pu >= 1.05).sum())}"
    )
    m = res.metrics
    print(
        f"switched against the band: {int(days.hvac_switches_against_band.sum())}, lock-outs "
        f"broken: {int(days.hvac_lockouts_broken.sum())}, largest zone excursion outside its "
        f"band: {m.get('zone_temp_excursion_max_c', np.nan):.2f} C; days: {len(days)}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
