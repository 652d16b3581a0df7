"""The run's own weather as an EnergyPlus weather file (EPW), one record a minute.

EnergyPlus reads the EPW the building pool writes from the run's weather source, so the
houses, the PV and the grid see the same sky: with 60 records an hour and 60 timesteps an hour
EnergyPlus takes each minute's record as it is (no interpolation between hours).
"""

from __future__ import annotations

import datetime as _dt
import pathlib

import numpy as np

from pvcosim.houses.params import pressure_pa
from pvcosim.timebase import MIN_PER_DAY, data_minute

__all__ = ["WIND_M_S", "dew_point_c", "pressure_pa", "write_epw"]

#: Outdoor wind speed [m/s]: the RC model's exterior convection assumption
#: (:data:`pvcosim.houses.params.WIND_M_S`); the weather sources carry no wind.
WIND_M_S = 3.0


def dew_point_c(t_c: np.ndarray, rh_pct: np.ndarray) -> np.ndarray:
    """Dew point from dry bulb and relative humidity [C] (Magnus form, Alduchov & Eskridge
    1996: b = 17.625, c = 243.04 C; within 0.35 C from -40 to 50 C)."""
    b, c = 17.625, 243.04
    rh = np.clip(np.asarray(rh_pct, dtype=float), 0.1, 100.0) / 100.0
    g = np.log(rh) + b * np.asarray(t_c) / (c + np.asarray(t_c))
    return c * g / (b - g)


def write_epw(
    path: str | pathlib.Path,
    weather,
    first_day: int,
    days: int,
    elevation_m: float,
    location: str = "pvcosim",
) -> tuple[_dt.date, _dt.date]:
    """Write the days ``first_day .. first_day + days - 1`` of the run (day 0: the weather's
    date; negative days repeat day 0 as :func:`pvcosim.timebase.data_minute` does) as an EPW.

    Parameters
    ----------
    path : path
        The EPW to write.
    weather : pvcosim.weather.series.Weather
        The run's weather (minute values from local standard midnight of its date).
    first_day, days : int
        The run days, counted from the weather's date. Minutes past the weather's end repeat
        its last minute (the rest of a run's last day, which its houses never simulate).
    elevation_m : float
        Site elevation [m] (the pressure at it).
    location : str
        The LOCATION line's city.

    Returns
    -------
    (datetime.date, datetime.date)
        The calendar dates of the first and last day written.
    """
    day0 = _dt.date.fromisoformat(weather.date)
    d_first = day0 + _dt.timedelta(days=first_day)
    d_last = d_first + _dt.timedelta(days=days - 1)
    tz = weather.tz
    offset = _tz_hours(tz, day0)
    p_pa = pressure_pa(elevation_m)
    minutes = np.arange(first_day * MIN_PER_DAY, (first_day + days) * MIN_PER_DAY)
    # minutes past the weather's end (the rest of the run's last day: never simulated, the
    # pool stops its states at the run's end) repeat its last minute
    idx = np.minimum(np.array([data_minute(int(m)) for m in minutes]), len(weather) - 1)
    t = weather.t_out_c[idx]
    rh = weather.rh_pct[idx]
    td = dew_point_c(t, rh)
    ghi, dni, dhi = weather.ghi_w_m2[idx], weather.dni_w_m2[idx], weather.dhi_w_m2[idx]
    lines = [
        f"LOCATION,{location},-,-,pvcosim,000000,{weather.latitude:.4f},"
        f"{weather.longitude:.4f},{offset:.1f},{elevation_m:.1f}",
        "DESIGN CONDITIONS,0",
        "TYPICAL/EXTREME PERIODS,0",
        "GROUND TEMPERATURES,0",
        "HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0",
        f"COMMENTS 1,written by pvcosim from the run's weather ({weather.source})",
        "COMMENTS 2,one record a minute; wind and sky cover are pvcosim's assumptions",
        f"DATA PERIODS,1,60,Data,{d_first.strftime('%A')},{d_first.month}/{d_first.day},"
        f"{d_last.month}/{d_last.day}",
    ]
    for j, m in enumerate(minutes):
        date = day0 + _dt.timedelta(days=int(m // MIN_PER_DAY))
        hour, minute = divmod(int(m % MIN_PER_DAY), 60)
        lines.append(
            f"{date.year},{date.month},{date.day},{hour + 1},{minute + 1},pvcosim,"
            f"{t[j]:.2f},{td[j]:.2f},{rh[j]:.1f},{p_pa:.0f},9999,9999,9999,"
            f"{ghi[j]:.1f},{dni[j]:.1f},{dhi[j]:.1f},999999,999999,999999,9999,"
            f"0,{WIND_M_S:.1f},0,0,9999,99999,9,999999999,999,0.999,999,99,0.20,0,0"
        )
    pathlib.Path(path).write_text("\n".join(lines) + "\n")
    return d_first, d_last


def _tz_hours(tz, date: _dt.date) -> float:
    """The standard-time offset of a time zone from UTC [h]."""
    import pandas as pd

    ts = pd.Timestamp(date.isoformat()).tz_localize(tz)
    off = ts.utcoffset() - (ts.dst() or _dt.timedelta(0))
    return off.total_seconds() / 3600.0
