"""Measured 1-minute weather: an NREL MIDC raw-data file, such as the UAT station's.

:func:`read_midc` reads one through pvlib's reader and fills its gaps by linear interpolation
in time. See ``docs/weather_pv.md`` ("Measured data"). pandas and pvlib are imported inside
:func:`read_midc`, not at module level (about 2 s of CPU that a process whose weather the cache
keeps never pays).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim import userfiles
from pvcosim.weather.series import Weather
from pvcosim.weather.station import TUCSON_LATITUDE, TUCSON_LONGITUDE
from pvcosim.weather.temperatures import mains_temperature_c

log = logging.getLogger(__name__)

__all__ = ["MIDC_MISSING", "MIDC_COLUMNS", "read_midc"]

MIDC_MISSING = -7999.0  #: MIDC missing-value flag

#: Weather field -> candidate MIDC column names, in order of preference.
MIDC_COLUMNS: dict[str, tuple[str, ...]] = {
    # The platform pyranometer is fixed and levelled, the same geometry as the horizontal
    # arrays the model assumes; the "tracker" global rides on the sun tracker (its readings
    # are lost or disturbed when the tracker stalls or parks). Fall back to it only if absent.
    "ghi_w_m2": (
        "Global Horiz (platform) [W/m^2]",
        "Global Horiz (tracker) [W/m^2]",
        "Global Horiz [W/m^2]",
    ),
    "dni_w_m2": ("Direct Normal [W/m^2]",),
    "dhi_w_m2": ("Diffuse Horiz [W/m^2]",),
    "t_out_c": ("Air Temperature [deg C]",),
    "rh_pct": ("Rel Humidity [%]",),
}
_MIDC_TIME = ("Year", "DOY", "MST")


def read_midc(
    path: str | Path,
    *,
    latitude: float = TUCSON_LATITUDE,
    longitude: float = TUCSON_LONGITUDE,
) -> Weather:
    """Read an NREL MIDC raw 1-minute file with ``pvlib.iotools.read_midc(raw_data=True)``.

    Parameters
    ----------
    path : str or pathlib.Path
        The file, e.g. one day from station UAT as the MIDC raw-data service returns it.
    latitude, longitude : float
        Station coordinates (the files do not carry them); default the UAT station.

    Returns
    -------
    Weather
        Minute ``k = 1440 * (day - first day) + 60 * HH + MM`` from the ``MST`` HHMM stamps,
        from midnight of the first day to the last stamp (a full day gives 1440). Missing
        minutes and ``-7999`` flags are filled by linear interpolation in time (held
        at the ends); their count is ``n_filled`` and is logged. Negative irradiance (night
        offsets of thermopile pyranometers) is clipped to 0. ``t_mains_c`` is the Burch &
        Christensen value for Tucson at the file's first date.

    Raises
    ------
    ValueError
        Naming the file and the column if a needed column is absent, or on bad time stamps;
        a :class:`pvcosim.userfiles.UserFileError` if it is not a regular file or larger
        than a year of minutes (:data:`pvcosim.userfiles.WEATHER_LIMIT_BYTES`).
    """
    import pvlib  # here, not at module level: see the module docstring

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"MIDC file not found: {path}")
    userfiles.check_regular(path, userfiles.WEATHER_LIMIT_BYTES, "a weather file")
    chosen = _columns(path)
    try:
        df = pvlib.iotools.read_midc(path, raw_data=True)
    except (ValueError, KeyError, TypeError, OverflowError) as exc:
        raise ValueError(f"{path}: cannot read as a MIDC raw-data file: {exc}") from exc
    if df.empty:
        raise ValueError(f"{path}: no data rows")
    df.columns = [str(c).strip() for c in df.columns]
    k, midnight0 = _row_minutes(path, df)
    n_min = int(k.max()) + 1
    arrays, n_filled = _filled_columns(path, df, chosen, k, n_min)
    n_gap_minutes = n_min - k.size
    if n_filled:
        log.warning(
            "%s: filled %d values by linear interpolation (%d missing minutes)",
            path,
            n_filled,
            n_gap_minutes,
        )
    date0 = midnight0.date()
    t_mains = np.full(n_min, mains_temperature_c(date0, latitude))
    return Weather(
        **arrays,
        t_mains_c=t_mains,
        source=f"midc:{path}",
        latitude=latitude,
        longitude=longitude,
        date=date0.isoformat(),
        n_filled=n_filled,
    )


def _columns(path: Path) -> dict[str, str]:
    """The file's column of each weather field (:data:`MIDC_COLUMNS`), from its header, once
    the time columns are checked to be where pvlib's reader expects them."""
    import pandas as pd  # here, not at module level: see the module docstring

    try:
        header = pd.read_csv(path, nrows=0)
    except (ValueError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot parse as a MIDC CSV file: {exc}") from exc
    names = [str(c).strip() for c in header.columns]
    for col in _MIDC_TIME:
        if col not in names:
            raise ValueError(f"{path}: missing column {col!r}")
    if names.index("MST") != 3:
        raise ValueError(
            f"{path}: column 'MST' is column {names.index('MST') + 1}, a MIDC raw-data file "
            "has it fourth (a station column, Year, DOY, MST; pvlib.iotools.read_midc)"
        )
    chosen: dict[str, str] = {}
    for name, candidates in MIDC_COLUMNS.items():
        col = next((c for c in candidates if c in names), None)
        if col is None:
            raise ValueError(
                f"{path}: missing column {candidates[0]!r} (needed for {name}; "
                f"also accepted: {list(candidates[1:])})"
            )
        chosen[name] = col
    return chosen


def _row_minutes(path: Path, df: Any) -> tuple[np.ndarray, Any]:
    """Minute of each row from midnight of the first day, and that midnight (a local
    standard time stamp), the HHMM times checked and no minute given twice."""
    import pandas as pd  # here, not at module level: see the module docstring

    hhmm = df["MST"].to_numpy(np.int64)
    hh, mm = hhmm // 100, hhmm % 100
    if np.any(mm >= 60) or np.any(hh >= 24) or np.any(hhmm < 0):
        bad = hhmm[(mm >= 60) | (hh >= 24) | (hhmm < 0)][0]
        raise ValueError(f"{path}: column 'MST' has an invalid HHMM time {bad}")
    # pvlib stamps every row in local standard time from Year, DOY and the HHMM column
    stamps = df.index
    midnight0 = stamps.min().normalize()
    k = ((stamps - midnight0) // pd.Timedelta(minutes=1)).to_numpy(np.int64)
    if np.unique(k).size != k.size:
        raise ValueError(f"{path}: duplicate time stamps")
    return k, midnight0


def _filled_columns(
    path: Path, df: Any, chosen: dict[str, str], k: np.ndarray, n_min: int
) -> tuple[dict[str, np.ndarray], int]:
    """Each field over minutes ``0 .. n_min - 1``, the rows at minutes ``k``, the missing
    minutes and flags filled by linear interpolation in time, and how many were filled."""
    import pandas as pd  # here, not at module level: see the module docstring

    arrays: dict[str, np.ndarray] = {}
    n_filled = 0
    grid = np.arange(n_min)
    for name, col in chosen.items():
        vals = pd.to_numeric(df[col], errors="coerce").to_numpy(np.float64)
        vals = np.where((vals <= MIDC_MISSING + 0.5) | ~np.isfinite(vals), np.nan, vals)
        full = np.full(n_min, np.nan)
        full[k] = vals
        missing = np.isnan(full)
        n_filled += int(missing.sum())
        good = ~missing
        if not good.any():
            raise ValueError(f"{path}: column {col!r} holds no valid values")
        full = np.interp(grid, grid[good], full[good])
        if name.endswith("_w_m2"):
            full = np.clip(full, 0.0, None)
        arrays[name] = full
    arrays["rh_pct"] = np.clip(arrays["rh_pct"], 0.0, 100.0)
    return arrays, n_filled
