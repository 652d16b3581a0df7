"""Typical-year weather files (EPW, TMY3, PSM3): read, checked, and their calendar.

A typical meteorological year (TMY3, Wilcox & Marion 2008) holds 8760 hourly rows, each month
taken from a real year of one station. :func:`read_typical_year` reads one with pvlib
(``pvlib.iotools.read_epw``, ``read_tmy3``, or the NSRDB PSM3 reader ``read_psm3``, named
``read_nsrdb_psm4`` since pvlib 0.13) into a :class:`TypicalYear`; :func:`parse_tmy_date`,
:func:`day_index` and :func:`span_minutes_left` place a run's days in it. Its minutes are made
by :func:`pvcosim.weather.tmy_day.typical_year_weather`.

See ``docs/weather_pv.md`` ("Typical-year days") for the method, its sources and its accuracy.
The shipped file is the Tucson International Airport TMY3 year in EPW form
(:data:`TUCSON_EPW`); nothing is downloaded. pandas and pvlib are imported inside the reader,
not at module level (about 2 s of CPU that a process whose weather the cache keeps never pays).
"""

from __future__ import annotations

import datetime as _dt
import functools
import io
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim import userfiles
from pvcosim.resources import data_dir

log = logging.getLogger(__name__)

__all__ = [
    "KINDS",
    "HOURS",
    "TMY_YEAR",
    "TUCSON_EPW",
    "TypicalYear",
    "TypicalYearError",
    "default_path",
    "read_typical_year",
    "parse_tmy_date",
    "span_minutes_left",
    "day_index",
]

#: File kinds and the pvlib reader of each.
KINDS = ("epw", "tmy3", "psm3")
#: Hours of a typical year (365 days; a TMY has no 29 February).
HOURS = 8760
#: Nominal calendar year of the minutes built from a typical year: the months of a TMY come
#: from different years, so, as EnergyPlus does with a TMY file and as pvlib's ``coerce_year``
#: does, the data are placed in one fixed non-leap year. 2019 is the year of the paper's
#: measurements (and of the synthetic day), so ``Weather.date`` reads e.g. ``2019-07-15``.
TMY_YEAR = 2019
#: Shipped weather file (package data of ``pvcosim.deploy``, gzipped): Tucson International
#: Airport, WMO 722740, TMY3 in EnergyPlus format (see deploy/weather/README.md).
TUCSON_EPW = "USA_AZ_Tucson.Intl.AP.722740_TMY3.epw.gz"

# EPW missing-value codes (EnergyPlus Auxiliary Programs, "Data Field Descriptions"): 99.9 for
# dry-bulb and dew point, 9999 for irradiance. TMY3 marks missing values -9900 (Wilcox & Marion
# 2008). Anything outside these physical bounds is taken as missing.
_BOUNDS = {
    "ghi_w_m2": (0.0, 2000.0),
    "dni_w_m2": (0.0, 2000.0),
    "dhi_w_m2": (0.0, 2000.0),
    "t_out_c": (-90.0, 70.0),
    "t_dew_c": (-90.0, 70.0),
}
_PVLIB_COLUMNS = {
    "ghi_w_m2": "ghi",
    "dni_w_m2": "dni",
    "dhi_w_m2": "dhi",
    "t_out_c": "temp_air",
    "t_dew_c": "temp_dew",
}


class TypicalYearError(ValueError):
    """A typical-year file that cannot be used; the message names the file and the problem."""


@dataclass(frozen=True)
class TypicalYear:
    """The hourly rows of a typical meteorological year (all 8760, or an excerpt of days).

    Row ``i`` is the hour ``[first_hour + i, first_hour + i + 1)`` h from 1 January 00:00 local
    standard time; its stamp is the end of that hour (EPW ``hour = 1 .. 24``, TMY3
    ``01:00 .. 24:00``). A full file has ``first_hour = 0`` and 8760 rows; an excerpt holds
    consecutive whole days.

    Attributes
    ----------
    ghi_w_m2, dni_w_m2, dhi_w_m2 : numpy.ndarray
        Irradiance of the hour ending at the stamp [W/m2] (= its energy in Wh/m2).
    t_out_c, t_dew_c : numpy.ndarray
        Dry-bulb and dew-point temperature at the stamp [C].
    source_year : numpy.ndarray
        Year each row was taken from (a TMY's months come from different years).
    latitude, longitude : float
        Site [deg N, deg E].
    altitude_m : float
        Site altitude [m].
    utc_offset_h : float
        Local standard time minus UTC [h] (Tucson: -7).
    station : str
        Station name and identifier from the file's header.
    kind : str
        ``"epw"``, ``"tmy3"`` or ``"psm3"``.
    path : str
        The file read.
    n_filled : int
        Hourly values that were missing in the file and filled by linear interpolation.
    first_hour : int
        Hour of the year of the first row (a multiple of 24; 0 for a full year).
    temp_stamp_h : float
        Time of a row's temperatures after the start of its hour [h]: 1 for EPW and TMY3 (at
        the stamp, the hour's end), the stamp's minutes / 60 for PSM3 (e.g. 0.5 at HH:30).
    """

    ghi_w_m2: np.ndarray
    dni_w_m2: np.ndarray
    dhi_w_m2: np.ndarray
    t_out_c: np.ndarray
    t_dew_c: np.ndarray
    source_year: np.ndarray
    latitude: float
    longitude: float
    altitude_m: float
    utc_offset_h: float
    station: str
    kind: str
    path: str
    n_filled: int = 0
    first_hour: int = 0
    temp_stamp_h: float = 1.0

    @property
    def first_day(self) -> int:
        """Day of the year of the first row (0 = 1 January)."""
        return self.first_hour // 24

    @property
    def n_days(self) -> int:
        """Number of whole days held."""
        return self.ghi_w_m2.shape[0] // 24

    @property
    def full_year(self) -> bool:
        """True if all 365 days are held."""
        return self.n_days == 365

    def days_label(self) -> str:
        """The days held, e.g. ``"01-01 .. 12-31"``."""
        month, day, _ = _calendar()
        a, b = self.first_hour, self.first_hour + 24 * self.n_days - 1
        return f"{month[a]:02d}-{day[a]:02d} .. {month[b]:02d}-{day[b]:02d}"

    def month_source_years(self) -> dict[int, int]:
        """Source year of each month held (the first row's, if a month mixes years)."""
        month = _calendar()[0][self.first_hour : self.first_hour + self.ghi_w_m2.shape[0]]
        return {
            int(m): int(self.source_year[np.flatnonzero(month == m)[0]]) for m in np.unique(month)
        }

    def annual_mean_c(self) -> float | None:
        """Annual mean dry-bulb temperature [C] (None for an excerpt)."""
        return float(self.t_out_c.mean()) if self.full_year else None

    def monthly_range_c(self) -> float | None:
        """Warmest minus coldest monthly mean dry-bulb temperature [C] (None for an excerpt)."""
        if not self.full_year:
            return None
        month = _calendar()[0]
        means = [float(self.t_out_c[month == m].mean()) for m in range(1, 13)]
        return max(means) - min(means)


@functools.cache
def _calendar() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Month, day and EPW hour (1 .. 24, hour ending) of each of the 8760 rows."""
    start = _dt.datetime(TMY_YEAR, 1, 1)
    stamps = [start + _dt.timedelta(hours=i) for i in range(HOURS)]
    month = np.array([s.month for s in stamps], np.int64)
    day = np.array([s.day for s in stamps], np.int64)
    hour = np.array([s.hour + 1 for s in stamps], np.int64)
    return month, day, hour


def default_path() -> Path:
    """The shipped Tucson EPW file (data of the ``deploy`` folder)."""
    return data_dir("deploy") / "weather" / TUCSON_EPW


def _text_buffer(path: Path) -> io.StringIO:
    limit = userfiles.WEATHER_LIMIT_BYTES
    raw = userfiles.read_bytes(path, limit, "a weather file")
    if raw[:2] == b"\x1f\x8b":
        raw = userfiles.gunzip_limited(raw, path, limit, "a weather file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # EPW headers of non-English station names
    return io.StringIO(text)


def _read_epw(pvlib: Any, buf: io.StringIO, path: Path):
    """The rows of an EPW file: (month, day, hour, year), the data, station and site."""
    # pvlib < 0.11 reads buffers with parse_epw; later versions with read_epw itself.
    reader = getattr(pvlib.iotools, "parse_epw", None) or pvlib.iotools.read_epw
    data, meta = reader(buf)
    month, day, hour = (data[c].to_numpy(np.int64) for c in ("month", "day", "hour"))
    year = data["year"].to_numpy(np.int64)
    station = f"{meta.get('city', '?')} (WMO {meta.get('WMO_code', '?')})"
    site = (meta["latitude"], meta["longitude"], meta["altitude"], meta["TZ"])
    return (month, day, hour, year), data, station, site


def _read_tmy3(pvlib: Any, buf: io.StringIO, path: Path):
    """The rows of a TMY3 file, as :func:`_read_epw`."""
    data, meta = pvlib.iotools.read_tmy3(buf, map_variables=True)
    date = data["Date (MM/DD/YYYY)"].astype(str).str.split("/", expand=True)
    month = date[0].astype(int).to_numpy(np.int64)
    day = date[1].astype(int).to_numpy(np.int64)
    year = date[2].astype(int).to_numpy(np.int64)
    hhmm = data["Time (HH:MM)"].astype(str).str.split(":", expand=True)
    hour = hhmm[0].astype(int).to_numpy(np.int64)
    if np.any(hhmm[1].astype(int).to_numpy() != 0):
        raise TypicalYearError(f"{path}: TMY3 rows must be on the hour (HH:00)")
    station = f"{str(meta.get('Name', '?')).strip(chr(34))} (USAF {meta.get('USAF', '?')})"
    site = (meta["latitude"], meta["longitude"], meta["altitude"], meta["TZ"])
    return (month, day, hour, year), data, station, site


def _read_psm3(pvlib: Any, buf: io.StringIO, path: Path):
    """The rows of an NSRDB PSM3 file, as :func:`_read_epw`, and the time of its temperatures
    after the start of their hour [h].

    pvlib's read_psm3, renamed read_nsrdb_psm4 in pvlib 0.13 (the PSM3 and PSM4 files share the
    layout). A row stamped HH:MM is the hour [HH, HH+1) local standard time (60-minute NSRDB
    values are instantaneous at HH:30, the hour's middle); its temperatures are at HH:MM. A
    leap year's 29 February is dropped.
    """
    reader = getattr(pvlib.iotools, "read_nsrdb_psm4", None) or pvlib.iotools.read_psm3
    data, meta = reader(buf, map_variables=True)
    month, day, hh, mm, year = (
        data[c].to_numpy(np.int64) for c in ("Month", "Day", "Hour", "Minute", "Year")
    )
    keep = ~((month == 2) & (day == 29))
    if not keep.all():
        data = data[keep]
        month, day, hh, mm, year = month[keep], day[keep], hh[keep], mm[keep], year[keep]
    if mm.size and np.any(mm != mm[0]):
        raise TypicalYearError(f"{path}: PSM3 rows must all have the same minute (hourly)")
    hour = hh + 1  # hour ending, as the EPW's
    station = f"{meta.get('City', '?')} (NSRDB {meta.get('Location ID', '?')})"
    site = (meta["latitude"], meta["longitude"], meta["altitude"], meta["Time Zone"])
    temp_stamp_h = float(mm[0]) / 60.0 if mm.size else 0.5
    return (month, day, hour, year), data, station, site, temp_stamp_h


def _pvlib_read(path: Path, kind: str):
    import pvlib  # here, not at module level: see the module docstring

    buf = _text_buffer(path)
    if kind == "psm3":
        stamps, data, station, site, temp_stamp_h = _read_psm3(pvlib, buf, path)
    else:
        reader = _read_epw if kind == "epw" else _read_tmy3
        stamps, data, station, site = reader(pvlib, buf, path)
        temp_stamp_h = 1.0  # EPW and TMY3: temperatures at the stamp, the hour's end
    columns = {name: data[col] for name, col in _PVLIB_COLUMNS.items()}
    return *stamps, columns, station, site, temp_stamp_h


def read_typical_year(path: str | Path, kind: str = "epw") -> TypicalYear:
    """Read a typical-year file (EPW or TMY3, optionally gzipped) with pvlib.

    Parameters
    ----------
    path : str or pathlib.Path
        The file. Gzip compression is recognised by its magic bytes.
    kind : {"epw", "tmy3", "psm3"}
        ``"epw"``: EnergyPlus weather (``pvlib.iotools.read_epw``); ``"tmy3"``: NREL TMY3 CSV
        (``pvlib.iotools.read_tmy3``); ``"psm3"``: NSRDB PSM3 CSV, typical or single year
        (``pvlib.iotools.read_nsrdb_psm4``, formerly ``read_psm3``).

    Returns
    -------
    TypicalYear
        Cached per file (path, size, modification time): reading twice costs nothing.

    Raises
    ------
    TypicalYearError
        Naming the file: not a regular file, larger than a year of minutes (also once
        decompressed; :data:`pvcosim.userfiles.WEATHER_LIMIT_BYTES`), unreadable, its rows
        not the hours 1 .. 24 of consecutive whole days of a non-leap year in order (all
        8760, or an excerpt), a needed column entirely missing, or a bad site in the header.
        Isolated missing values (EPW 99.9 / 9999, TMY3 -9900) are filled by linear
        interpolation in time and counted in ``n_filled``.

    References
    ----------
    .. [1] S. Wilcox and W. Marion, *Users Manual for TMY3 Data Sets*, NREL/TP-581-43156,
       2008.
    .. [2] U.S. DOE, *EnergyPlus Auxiliary Programs*, "Weather Converter Program / EnergyPlus
       Weather File (EPW) Data Dictionary".

    Examples
    --------
    The shipped Tucson year:

    >>> from pvcosim.weather.tmy import default_path, read_typical_year
    >>> year = read_typical_year(default_path())
    >>> year.station, year.days_label(), year.latitude, year.utc_offset_h
    ('Tucson International Ap (WMO 722740)', '01-01 .. 12-31', 32.13, -7.0)
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    path = Path(path)
    try:
        st = userfiles.check_regular(path, userfiles.WEATHER_LIMIT_BYTES, "a weather file")
    except userfiles.UserFileError as exc:
        raise TypicalYearError(str(exc)) from None
    except OSError as exc:
        raise TypicalYearError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return _read_cached(str(path), kind, st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=8)
def _read_cached(path_str: str, kind: str, size: int, mtime_ns: int) -> TypicalYear:
    path = Path(path_str)
    label = {"epw": "an EPW", "tmy3": "a TMY3", "psm3": "a PSM3"}[kind]
    try:
        month, day, hour, year, columns, station, site, temp_stamp_h = _pvlib_read(path, kind)
    except TypicalYearError:
        raise
    except userfiles.UserFileError as exc:  # grown past the limit, or a gzip bomb
        raise TypicalYearError(str(exc)) from None
    except Exception as exc:  # a parser on arbitrary input: any failure means "not this format"
        text = str(exc).strip()
        msg = f"{type(exc).__name__}: {text.splitlines()[0]}" if text else type(exc).__name__
        raise TypicalYearError(f"{path}: cannot read as {label} file ({msg})") from None

    first_hour = _first_hour(path, month, day, hour)
    lat, lon, alt, tz = _site(path, site)
    arrays, n_filled = _hourly_columns(path, columns, month.shape[0])
    year.setflags(write=False)
    return TypicalYear(
        **arrays,
        source_year=year,
        latitude=lat,
        longitude=lon,
        altitude_m=alt,
        utc_offset_h=tz,
        station=station,
        kind=kind,
        path=str(path),
        n_filled=n_filled,
        first_hour=first_hour,
        temp_stamp_h=temp_stamp_h,
    )


def _first_hour(path: Path, month: np.ndarray, day: np.ndarray, hour: np.ndarray) -> int:
    """Hour of the year of the first row, once the rows are checked to be the hours 1 .. 24
    of consecutive whole days of a non-leap year, in order."""
    n = month.shape[0]
    if n == 0 or n % 24 or n > HOURS:
        raise TypicalYearError(
            f"{path}: holds {n} hourly rows; a typical year has {HOURS} (365 days, no 29 "
            "February), an excerpt a whole number of days"
        )
    try:
        first_hour = 24 * day_index(int(month[0]), int(day[0]))
    except ValueError:
        first_hour = -1
    if first_hour < 0 or hour[0] != 1 or first_hour + n > HOURS:
        raise TypicalYearError(
            f"{path}: the first row is {month[0]:02d}-{day[0]:02d} hour {hour[0]}; the rows must "
            "start at hour 1 of a day of a non-leap year and not run past 31 December"
        )
    exp_month, exp_day, exp_hour = (c[first_hour : first_hour + n] for c in _calendar())
    bad = np.flatnonzero((month != exp_month) | (day != exp_day) | (hour != exp_hour))
    if bad.size:
        i = int(bad[0])
        raise TypicalYearError(
            f"{path}: row {i + 1} is {month[i]:02d}-{day[i]:02d} hour {hour[i]}, expected "
            f"{exp_month[i]:02d}-{exp_day[i]:02d} hour {exp_hour[i]} (rows must be the hours "
            "1..24 of consecutive days of a non-leap year, in order)"
        )
    return first_hour


def _site(path: Path, site: tuple[Any, ...]) -> tuple[float, float, float, float]:
    """Latitude, longitude [deg], altitude [m] and UTC offset [h] of the header, checked."""
    try:
        lat, lon, alt, tz = (float(v) for v in site)
    except (TypeError, ValueError):
        raise TypicalYearError(f"{path}: bad site in the header: {site!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and -1000 <= alt <= 9000 and -14 <= tz <= 14):
        raise TypicalYearError(
            f"{path}: bad site in the header (latitude {lat}, longitude {lon}, "
            f"altitude {alt} m, UTC offset {tz} h)"
        )
    return lat, lon, alt, tz


def _hourly_columns(
    path: Path, columns: dict[str, Any], n: int
) -> tuple[dict[str, np.ndarray], int]:
    """The needed columns (``n`` rows) as read-only float arrays, missing values (outside
    :data:`_BOUNDS`) filled by linear interpolation in time, and how many were filled."""
    import pandas as pd  # here, not at module level: see the module docstring

    arrays: dict[str, np.ndarray] = {}
    n_filled = 0
    t = np.arange(n, dtype=np.float64)
    for name, series in columns.items():
        vals = pd.to_numeric(series, errors="coerce").to_numpy(np.float64)
        lo, hi = _BOUNDS[name]
        good = np.isfinite(vals) & (vals >= lo) & (vals <= hi)
        if not good.any():
            raise TypicalYearError(f"{path}: column {_PVLIB_COLUMNS[name]!r} holds no valid values")
        if not good.all():
            n_filled += int((~good).sum())
            vals = np.interp(t, t[good], vals[good])
        vals.setflags(write=False)
        arrays[name] = vals
    if n_filled:
        log.warning("%s: filled %d missing hourly values by linear interpolation", path, n_filled)
    return arrays, n_filled


def parse_tmy_date(value: Any) -> tuple[int, int]:
    """Month and day of a ``weather.date`` for a typical year.

    Parameters
    ----------
    value : str or datetime.date
        ``"MM-DD"``, or an ISO date ``"YYYY-MM-DD"`` (or a TOML date) whose year is ignored:
        a typical year's months come from different years.

    Returns
    -------
    tuple of int
        ``(month, day)``.

    Raises
    ------
    ValueError
        A message (without the key) saying what is wrong; 29 February is refused (a typical
        year has no leap day).

    Examples
    --------
    >>> from pvcosim.weather.tmy import parse_tmy_date
    >>> parse_tmy_date("07-15"), parse_tmy_date("2021-12-31")
    ((7, 15), (12, 31))
    """
    if isinstance(value, _dt.datetime) or not isinstance(value, (str, _dt.date)):
        raise ValueError(f'must be a day "MM-DD" or an ISO date YYYY-MM-DD, got {value!r}')
    if isinstance(value, _dt.date):
        month, day = value.month, value.day
    else:
        parts = value.split("-")
        ok = len(parts) in (2, 3) and all(p.isdigit() for p in parts)
        ok = ok and [len(p) for p in parts] in ([2, 2], [4, 2, 2])
        if not ok:
            raise ValueError(f'bad date {value!r} (expected "MM-DD" or YYYY-MM-DD)')
        month, day = int(parts[-2]), int(parts[-1])
        try:
            _dt.date(2000, month, day)  # a leap year: 29 Feb is a real date, refused below
        except ValueError:
            raise ValueError(f"bad date {value!r} (no such day)") from None
    if (month, day) == (2, 29):
        raise ValueError(f"{value!r}: a typical year has no 29 February")
    return month, day


def day_index(month: int, day: int) -> int:
    """Day of the typical year, 0 for 1 January .. 364 for 31 December.

    Examples
    --------
    >>> from pvcosim.weather.tmy import day_index
    >>> day_index(1, 1), day_index(7, 15), day_index(12, 31)
    (0, 195, 364)
    """
    return _dt.date(TMY_YEAR, month, day).timetuple().tm_yday - 1


def span_minutes_left(year: TypicalYear, month: int, day: int) -> int:
    """Minutes the file holds from local midnight of ``month``-``day`` to its end (negative
    or 0 if the day is outside the file; before the file's first day counts as outside)."""
    d0 = day_index(month, day)
    if d0 < year.first_day:
        return 0
    return (year.first_day + year.n_days - d0) * 1440
