"""Measured typical-year weather (EPW or TMY3 file) turned into a 1-minute series.

A typical meteorological year (TMY3, Wilcox & Marion 2008) holds 8760 hourly rows, each month
taken from a real year of one station. :func:`read_typical_year` reads one with pvlib
(``pvlib.iotools.read_epw``, ``read_tmy3``, or the NSRDB PSM3 reader ``read_psm3``, named
``read_nsrdb_psm4`` since pvlib 0.13); :func:`typical_year_weather` builds the minutes
``0 .. M-1`` from local standard midnight of a chosen day:

* air temperature and dew point (instantaneous at the hour stamps) linearly interpolated in
  time, relative humidity from the two (Magnus formula);
* DNI and DHI (energy of the hour ending at the stamp) by clear-sky-index interpolation: the
  hourly index against the hour mean of pvlib's 1-minute Ineichen clear sky at the file's site,
  interpolated to the minutes by a mean-preserving linear spline, times the minute clear sky;
  GHI their closure sum ``DNI cos(z) + DHI``, the file's closure residual given to the
  diffuse, so GHI and DNI keep every hour's mean;
* sub-hourly cloud passages in the hours whose beam index says the sky was partly cloudy: a
  seeded two-state (sun / shade) pattern with exactly the hour's shaded fraction, whose shade
  and sun levels are fitted so that the hour's GHI and DNI means are kept;
* DHI from the closure ``GHI = DNI cos(z) + DHI`` at every minute;
* mains water temperature from Burch & Christensen (2007) with the file's own climate.

See ``docs/weather_pv.md`` ("Typical-year days") for the method, its sources and its accuracy.
The shipped file is the Tucson International Airport TMY3 year in EPW form
(:data:`TUCSON_EPW`); nothing is downloaded.
"""

from __future__ import annotations

import datetime as _dt
import functools
import io
import logging
import math
import statistics
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.rand import entity_rng
from pvcosim.resources import data_dir
from pvcosim.weather.sources import (
    T_ANNUAL_MEAN_C,
    T_MONTHLY_RANGE_C,
    CloudParams,
    Weather,
    clearsky_site,
    mains_temperature_c,
    relative_humidity_pct,
)

log = logging.getLogger(__name__)

__all__ = [
    "KINDS",
    "TMY_YEAR",
    "TUCSON_EPW",
    "LINKE_TURBIDITY_TUCSON_MONTHLY",
    "TypicalYear",
    "TypicalYearError",
    "default_path",
    "read_typical_year",
    "parse_tmy_date",
    "linke_turbidity_monthly",
    "cover_fraction",
    "typical_year_weather",
    "clear_sky",
    "span_minutes_left",
    "day_index",
    "CLOUD_KEYS_NOT_APPLICABLE",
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

#: Monthly Linke turbidity [-] (January .. December) at Tucson International Airport
#: (32.13 N, 110.95 W): pvlib's climatology (Remund et al. 2003, SoDa), read once with
#: ``pvlib.clearsky.lookup_linke_turbidity(..., interp_turbidity=False)`` and fixed here so
#: nothing reads ``LinkeTurbidities.h5`` at run time. It is used for any file (with a warning
#: when the file's site is more than 2 deg from Tucson); it shapes the clear-sky profile inside
#: an hour, not the hourly energy, which always comes from the file.
LINKE_TURBIDITY_TUCSON_MONTHLY = (
    2.35, 2.50, 2.60, 2.80, 3.00, 3.05, 3.50, 3.70, 3.20, 2.70, 2.55, 2.55,
)  # fmt: skip
_TUCSON_AP = (32.13, -110.95)

#: An hour whose beam index (DNI over the hour mean of clear-sky DNI) is at least this is taken
#: as cloudless: it stays smooth [-].
KB_CLEAR = 0.90
#: An hour whose beam index is at most this is taken as overcast: it stays smooth [-].
KB_OVERCAST = 0.05
#: Hours whose mean clear-sky GHI is below this get no cloud passages (low sun: the hour's
#: index says little about the sky) [W/m2].
GHI_CLEAR_CLOUDS_MIN_W_M2 = 50.0
#: Hours whose mean clear-sky GHI (DNI) is below this do not set an interpolation node of the
#: clear-sky index; they take the index of the nearest hour that does [W/m2].
CLEAR_NODE_MIN_W_M2 = 20.0
#: Largest beam index of a sunny minute in a partly cloudy hour (DNI over clear-sky DNI) [-].
KB_SUN_MAX = 1.25

#: CloudParams fields that have no meaning for a typical-year day: the file says when the sky
#: is cloudy and how dark (onset/ramp/end hours, the mean shaded index), and its hourly air
#: temperature already carries the cloud cooling.
CLOUD_KEYS_NOT_APPLICABLE = (
    "onset_hour",
    "ramp_hours",
    "end_hour",
    "kc_cloudy_mean",
    "cooling_c",
    "cooling_tau_min",
)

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
    from pvcosim.userfiles import WEATHER_LIMIT_BYTES, gunzip_limited, read_bytes

    raw = read_bytes(path, WEATHER_LIMIT_BYTES, "a weather file")
    if raw[:2] == b"\x1f\x8b":
        raw = gunzip_limited(raw, path, WEATHER_LIMIT_BYTES, "a weather file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")  # EPW headers of non-English station names
    return io.StringIO(text)


def _pvlib_read(path: Path, kind: str):
    import pvlib

    buf = _text_buffer(path)
    temp_stamp_h = 1.0  # EPW and TMY3: temperatures at the stamp, the hour's end
    if kind == "epw":
        # pvlib < 0.11 reads buffers with parse_epw; later versions with read_epw itself.
        reader = getattr(pvlib.iotools, "parse_epw", None) or pvlib.iotools.read_epw
        data, meta = reader(buf)
        month, day, hour = (data[c].to_numpy(np.int64) for c in ("month", "day", "hour"))
        year = data["year"].to_numpy(np.int64)
        station = f"{meta.get('city', '?')} (WMO {meta.get('WMO_code', '?')})"
        site = (meta["latitude"], meta["longitude"], meta["altitude"], meta["TZ"])
    elif kind == "tmy3":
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
    else:
        # NSRDB PSM3 (SAM CSV): pvlib's read_psm3, renamed read_nsrdb_psm4 in pvlib 0.13 (the
        # PSM3 and PSM4 files share the layout). A row stamped HH:MM is the hour [HH, HH+1)
        # local standard time (60-minute NSRDB values are instantaneous at HH:30, the hour's
        # middle); its temperatures are at HH:MM. A leap year's 29 February is dropped.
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
    columns = {name: data[col] for name, col in _PVLIB_COLUMNS.items()}
    return month, day, hour, year, columns, station, site, temp_stamp_h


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
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    from pvcosim.userfiles import WEATHER_LIMIT_BYTES, UserFileError, check_regular

    path = Path(path)
    try:
        st = check_regular(path, WEATHER_LIMIT_BYTES, "a weather file")
    except UserFileError as exc:
        raise TypicalYearError(str(exc)) from None
    except OSError as exc:
        raise TypicalYearError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return _read_cached(str(path), kind, st.st_size, st.st_mtime_ns)


@functools.lru_cache(maxsize=8)
def _read_cached(path_str: str, kind: str, size: int, mtime_ns: int) -> TypicalYear:
    from pvcosim.userfiles import UserFileError

    path = Path(path_str)
    label = {"epw": "an EPW", "tmy3": "a TMY3", "psm3": "a PSM3"}[kind]
    try:
        month, day, hour, year, columns, station, site, temp_stamp_h = _pvlib_read(path, kind)
    except TypicalYearError:
        raise
    except UserFileError as exc:  # grown past the limit, or a gzip bomb
        raise TypicalYearError(str(exc)) from None
    except Exception as exc:  # a parser on arbitrary input: any failure means "not this format"
        text = str(exc).strip()
        msg = f"{type(exc).__name__}: {text.splitlines()[0]}" if text else type(exc).__name__
        raise TypicalYearError(f"{path}: cannot read as {label} file ({msg})") from None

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
    try:
        lat, lon, alt, tz = (float(v) for v in site)
    except (TypeError, ValueError):
        raise TypicalYearError(f"{path}: bad site in the header: {site!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and -1000 <= alt <= 9000 and -14 <= tz <= 14):
        raise TypicalYearError(
            f"{path}: bad site in the header (latitude {lat}, longitude {lon}, "
            f"altitude {alt} m, UTC offset {tz} h)"
        )

    import pandas as pd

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
    """Day of the typical year, 0 for 1 January .. 364 for 31 December."""
    return _dt.date(TMY_YEAR, month, day).timetuple().tm_yday - 1


def span_minutes_left(year: TypicalYear, month: int, day: int) -> int:
    """Minutes the file holds from local midnight of ``month``-``day`` to its end (negative
    or 0 if the day is outside the file; before the file's first day counts as outside)."""
    d0 = day_index(month, day)
    if d0 < year.first_day:
        return 0
    return (year.first_day + year.n_days - d0) * 1440


def linke_turbidity_monthly(
    doy: np.ndarray, table: tuple[float, ...] = LINKE_TURBIDITY_TUCSON_MONTHLY
) -> np.ndarray:
    """Linke turbidity [-] at fractional day of year ``doy`` (0 = 1 January 00:00).

    The monthly values are placed at the middle of their months and interpolated linearly,
    cyclically over the year (as pvlib's ``lookup_linke_turbidity(interp_turbidity=True)``).
    """
    lengths = np.array([31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31], np.float64)
    mids = np.cumsum(lengths) - lengths / 2.0
    vals = np.asarray(table, np.float64)
    return np.interp(np.mod(doy, 365.0), mids, vals, period=365.0)


def cover_fraction(kb: np.ndarray, beam_transmittance: float) -> np.ndarray:
    """Fraction of an hour the sun is behind a cloud, from the hour's beam index ``kb`` [-].

    Sunny minutes carry the clear-sky beam, shaded ones ``beam_transmittance`` of it, so an
    hour of beam index ``kb`` is shaded for ``(1 - kb) / (1 - beam_transmittance)`` of it.
    ``kb >= KB_CLEAR`` gives 0 (cloudless), ``kb <= KB_OVERCAST`` gives 1 (overcast).
    """
    kb = np.asarray(kb, np.float64)
    f = np.clip((1.0 - kb) / max(1.0 - beam_transmittance, 1e-9), 0.0, 1.0)
    f = np.where(kb >= KB_CLEAR, 0.0, f)
    return np.where(kb <= KB_OVERCAST, 1.0, f)


def _latent_sigma_min(p: CloudParams) -> float:
    """Width of the Gaussian smoothing kernel of the latent cloud field [min].

    Chosen with Rice's level-crossing rate of a Gaussian process so that, at the cover
    ``f = mean_cloudy / (mean_clear + mean_cloudy)``, a clear + shaded cycle lasts
    ``mean_clear_min + mean_cloudy_min`` on average: for autocorrelation
    ``exp(-tau^2 / (4 sigma^2))`` the up-crossing rate of level ``u`` is
    ``exp(-u^2/2) / (2 pi sqrt(2) sigma)``.
    """
    cycle = p.mean_clear_min + p.mean_cloudy_min
    f = p.mean_cloudy_min / cycle
    u = statistics.NormalDist().inv_cdf(1.0 - f)
    return cycle * math.exp(-u * u / 2.0) / (2.0 * math.pi * math.sqrt(2.0))


def _hour_sums(a: np.ndarray) -> np.ndarray:
    return a.reshape(-1, 60).sum(axis=1)


def _nodes_nearest(valid: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Values of the hours where ``valid``; every other hour takes its nearest valid hour's."""
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return np.ones_like(values)
    pos = np.arange(values.size)
    j = np.clip(np.searchsorted(idx, pos), 1, max(idx.size - 1, 1))
    left = idx[j - 1]
    right = idx[np.minimum(j, idx.size - 1)]
    nearest = np.where(np.abs(pos - left) <= np.abs(right - pos), left, right)
    return np.where(valid, values, values[nearest])


def _smooth(hourly: np.ndarray, cs_minute: np.ndarray) -> tuple[np.ndarray, int]:
    """Clear-sky-index interpolation of hourly means to minutes, every hour's energy kept.

    ``hourly`` holds the file's values of consecutive hours, ``cs_minute`` the minute clear sky
    over the same hours. The index is piecewise linear in time between nodes at the hour
    midpoints; the nodes are solved (one tridiagonal system) so that the clear-sky-weighted
    mean of every hour equals its file value, which keeps the series continuous at the hour
    boundaries (a mean-preserving interpolation in the spirit of Rymes & Myers 2001). Hours of
    very low sun (mean clear sky below ``CLEAR_NODE_MIN_W_M2``) and night hours hold their
    node at the nearest sunlit hour's; a final per-hour factor keeps their energy (and that of
    any hour whose index had to be clipped at 0). Returns the minutes and the number of hours
    with energy in the file but no sun in the clear sky (left at 0).
    """
    from scipy.linalg import solve_banded

    n_h = hourly.shape[0]
    cs = cs_minute.reshape(n_h, 60)
    cs_h = cs.mean(axis=1)
    valid = cs_h >= CLEAR_NODE_MIN_W_M2
    # hat-function weights of nodes h-1, h, h+1 over the minutes of hour h
    u = (np.arange(60) + 0.5) / 60.0  # position of the minute in its hour
    left = np.clip(0.5 - u, 0.0, None)  # weight of node h-1 (first half)
    right = np.clip(u - 0.5, 0.0, None)  # weight of node h+1 (second half)
    own = 1.0 - left - right
    ab = np.zeros(
        (3, n_h)
    )  # banded: ab[0, j] = A[j-1, j], ab[1, j] = A[j, j], ab[2, j] = A[j+1, j]
    rhs = np.zeros(n_h)
    w_l, w_o, w_r = cs @ left, cs @ own, cs @ right
    # first and last node: their outer half-hours lean on themselves
    w_o[0] += w_l[0]
    w_o[-1] += w_r[-1]
    w_l[0] = w_r[-1] = 0.0
    ab[1] = np.where(valid, w_o, 1.0)
    ab[0, 1:] = np.where(valid[:-1], w_r[:-1], 0.0)
    ab[2, :-1] = np.where(valid[1:], w_l[1:], 0.0)
    rhs = np.where(valid, 60.0 * hourly, 0.0)
    # an invalid hour holds the node of its nearest valid hour: x_h - x_nearest = 0
    target = _nodes_nearest(valid, np.arange(n_h, dtype=np.float64)).astype(np.int64)
    for h in np.flatnonzero(~valid):
        j = int(target[h])
        if j == h or abs(j - h) != 1:
            ab[1, h], rhs[h] = 1.0, 0.0  # far from any sunlit hour: filled below
            continue
        if j == h + 1:
            ab[0, h + 1] = -1.0
        else:
            ab[2, h - 1] = -1.0
    x = solve_banded((1, 1), ab, rhs)
    # nodes far from any sunlit hour: copy the nearest valid node (they multiply a zero sky)
    x = np.where(valid, x, x[np.clip(target, 0, n_h - 1)])
    x = np.clip(x, 0.0, None)
    t_node = np.arange(n_h) + 0.5
    t_min = (np.arange(n_h * 60) + 0.5) / 60.0
    out = (np.interp(t_min, t_node, x) * cs_minute).reshape(n_h, 60)
    # an hour whose interpolated index is 0 throughout (nodes clipped) takes the clear-sky shape
    empty = (out.sum(axis=1) <= 0) & (cs_h > 0)
    out[empty] = cs[empty]
    sums = out.sum(axis=1)
    ratio = np.divide(hourly * 60.0, sums, out=np.zeros(n_h), where=sums > 0)
    out = (out * ratio[:, None]).ravel()
    return out, int(np.count_nonzero((sums <= 0) & (hourly > 0)))


def _flatten_low_sun_beam(
    dni: np.ndarray, dni_h: np.ndarray, beam_file_h: np.ndarray, cosz: np.ndarray
) -> np.ndarray:
    """Blend the DNI of an hour toward a flat profile where its beam exceeds the file's.

    Near sunrise and sunset the clear-sky DNI profile rises (falls) steeply, so the index
    interpolation puts the hour's DNI where the sun is highest and the horizontal beam
    ``mean(DNI cos z)`` exceeds the file's ``GHI_h - DHI_h``. The profile is then blended with a
    flat one over the sunlit minutes, ``DNI_h * 60 / n_sunlit`` (same hourly mean), by the
    share that gives the file's beam (or as close as the flat profile gets). Hours within
    2 W/m2 (or 5 %) of the file's beam are left as they are.
    """
    n_h = dni_h.shape[0]
    cz = cosz.reshape(n_h, 60)
    d = dni.reshape(n_h, 60)
    up = cz > 0
    n_up = up.sum(axis=1)
    b_shape = (d * cz).mean(axis=1)
    flat = np.where(up, (dni_h * 60.0 / np.maximum(n_up, 1))[:, None], 0.0)
    b_flat = (flat * cz).mean(axis=1)
    target = np.clip(beam_file_h, 0.0, None)
    excess = b_shape - target
    act = (excess > np.maximum(2.0, 0.05 * target)) & (n_up > 0) & (b_shape > b_flat)
    if not act.any():
        return dni
    share = np.clip(
        np.divide(b_shape - target, b_shape - b_flat, out=np.zeros(n_h), where=act), 0, 1
    )
    out = np.where(act[:, None], (1.0 - share[:, None]) * d + share[:, None] * flat, d)
    return out.ravel()


def _smooth_components(
    ghi_h: np.ndarray,
    dni_h: np.ndarray,
    dhi_h: np.ndarray,
    cs: dict[str, np.ndarray],
    cosz: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Smooth minute GHI and DNI of consecutive hours, both hourly means kept.

    DNI and DHI by clear-sky-index interpolation (:func:`_smooth`); GHI is their closure sum,
    with the file's own hourly closure residual ``GHI_h - mean(DNI cos z) - DHI_h`` (a few
    W/m2) given to the diffuse in proportion, so the GHI keeps its hourly mean. Only where the
    file's hour holds less global than beam (``GHI_h < mean(DNI cos z)``, low sun) is the beam
    cut to the global (DHI 0). Returns GHI, DNI and the number of hours whose energy could not
    be placed (computed sun below the horizon all hour).
    """
    n_h = ghi_h.shape[0]
    dni, lost_b = _smooth(dni_h, cs["dni_w_m2"])
    dhi, lost_d = _smooth(dhi_h, cs["dhi_w_m2"])
    dni = _flatten_low_sun_beam(dni, dni_h, ghi_h - dhi_h, cosz)
    beam = dni * cosz
    beam_sum, dhi_sum = _hour_sums(beam), _hour_sums(dhi)
    target = 60.0 * ghi_h
    # diffuse takes the residual: factor (target - beam) / diffuse, >= 0
    room = target - beam_sum
    fd = np.divide(room, dhi_sum, out=np.zeros(n_h), where=dhi_sum > 0)
    fd = np.clip(fd, 0.0, None)
    dhi = dhi * np.repeat(fd, 60)
    # no diffuse shape to carry a positive residual: spread it over the hour's sunlit minutes
    up = (cs["ghi_w_m2"] > 0).reshape(n_h, 60)
    n_up = up.sum(axis=1)
    flat = (dhi_sum <= 0) & (room > 0) & (n_up > 0)
    add = np.divide(room, n_up, out=np.zeros(n_h), where=flat)
    dhi = dhi + (np.repeat(add, 60) * up.ravel())
    # too little global for the beam (the file's hour is inconsistent, low sun): cut the beam
    short = (room < 0) & (beam_sum > 0)
    fb = np.divide(target, beam_sum, out=np.ones(n_h), where=short)
    beam = beam * np.repeat(fb, 60)
    dni = np.divide(beam, cosz, out=np.zeros_like(beam), where=cosz > 0)
    ghi = beam + dhi
    lost_g = int(np.count_nonzero((_hour_sums(ghi) <= 0) & (ghi_h > 0)))
    return ghi, dni, max(lost_b, lost_d, lost_g)


def typical_year_weather(
    year: TypicalYear,
    date: Any,
    minutes: int,
    seed: int,
    cloud: CloudParams | None = None,
) -> Weather:
    """1-minute weather from a typical year, from local standard midnight of ``date``.

    Parameters
    ----------
    year : TypicalYear
        The hourly file (:func:`read_typical_year`).
    date : str or datetime.date
        The first day: ``"MM-DD"`` or an ISO date whose year is ignored (:func:`parse_tmy_date`).
    minutes : int
        Number of minutes ``M``; the span may cover several days but must end by 31 December
        24:00 of the typical year (by the end of an excerpt's last day).
    seed : int
        Scenario seed; every draw comes from ``entity_rng(seed, 0, "clouds")``.
    cloud : CloudParams, optional
        Cloud-pattern parameters (``enabled``, dwell times, spreads, beam transmittance,
        enhancement, ``kc_min``/``kc_max``); the fields in :data:`CLOUD_KEYS_NOT_APPLICABLE`
        are ignored.

    Returns
    -------
    Weather
        Minute ``k`` is the mean over ``[k, k+1)`` min from local standard midnight of the
        day; ``date`` is that day in the nominal year :data:`TMY_YEAR`; ``source`` reads
        ``"<kind>:<file>@MM-DD:seed=<seed>"``.

    Raises
    ------
    ValueError
        A bad ``date`` or ``minutes``, or a span outside the file's days.

    Notes
    -----
    The draws are taken in blocks of one day (one day of latent-field noise first, then per
    day 1440 each of: latent-field noise, episode levels, minute noise, enhancement coin,
    enhancement size), so a longer run starting on the same day repeats the shorter one's
    minutes exactly.

    References
    ----------
    .. [1] S. Wilcox and W. Marion, *Users Manual for TMY3 Data Sets*, NREL/TP-581-43156,
       2008 (irradiance of the 60 minutes ending at the stamp; temperatures at the stamp).
    .. [2] P. Ineichen and R. Perez, "A new airmass independent formulation for the Linke
       turbidity coefficient", Solar Energy 73(3), 151-157, 2002.
    .. [3] J. Remund, L. Wald, M. Lefevre, T. Ranchin and J. Page, "Worldwide Linke turbidity
       information", Proc. ISES Solar World Congress, Goteborg, 2003.
    .. [4] S. O. Rice, "Mathematical analysis of random noise", Bell System Technical Journal
       23(3), 282-332, 1944 (level-crossing rate).
    .. [5] J. Burch and C. Christensen, "Towards development of an algorithm for mains water
       temperature", Proc. ASES Solar 2007.
    """
    if minutes <= 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    p = cloud if cloud is not None else CloudParams()
    month, day = parse_tmy_date(date)
    d0 = day_index(month, day)
    n_days = -(-minutes // 1440)
    left = span_minutes_left(year, month, day)
    if minutes > left:
        raise ValueError(
            f"{minutes} minutes from {month:02d}-{day:02d} run past the end of {year.path} "
            f"({year.days_label()}; {max(left, 0)} minutes left)"
        )
    if abs(year.latitude - _TUCSON_AP[0]) > 2 or abs(year.longitude - _TUCSON_AP[1]) > 2:
        log.warning(
            "%s: site %.2f N %.2f E is far from Tucson; the clear-sky shape inside each hour "
            "uses Tucson's monthly Linke turbidity",
            year.path,
            year.latitude,
            year.longitude,
        )

    m_span = n_days * 1440
    h0 = d0 * 24  # hour of the year of minute 0
    n_h = n_days * 24
    r0 = h0 - year.first_hour  # its row in the file
    n_file = year.ghi_w_m2.shape[0]
    pad_lo = 1 if r0 > 0 else 0
    pad_hi = 1 if r0 + n_h < n_file else 0
    rows = slice(r0 - pad_lo, r0 + n_h + pad_hi)
    n_rows = n_h + pad_lo + pad_hi
    tz = _tz(year.utc_offset_h)
    date_iso = f"{TMY_YEAR}-{month:02d}-{day:02d}"

    # clear sky over the span's hours and the pad hours
    doy = d0 + (np.arange(n_rows * 60) - 60 * pad_lo + 0.5) / 1440.0
    cs = clearsky_site(
        date_iso,
        n_rows * 60,
        year.latitude,
        year.longitude,
        year.altitude_m,
        tz,
        linke_turbidity_monthly(doy),
        start_min=-60 * pad_lo,
        name=year.station,
    )
    ghi_h = np.asarray(year.ghi_w_m2[rows], np.float64)
    dni_h = np.asarray(year.dni_w_m2[rows], np.float64)
    dhi_h = np.asarray(year.dhi_w_m2[rows], np.float64)
    cosz_all = np.clip(np.cos(np.radians(cs["zenith_deg"])), 0.0, None)
    ghi_s, dni_s, lost = _smooth_components(ghi_h, dni_h, dhi_h, cs, cosz_all)
    keep = slice(60 * pad_lo, 60 * pad_lo + m_span)
    ghi_cs, dni_cs = cs["ghi_w_m2"][keep], cs["dni_w_m2"][keep]
    zen, azi = cs["zenith_deg"][keep], cs["azimuth_deg"][keep]
    cosz = cosz_all[keep]
    ghi, dni = ghi_s[keep], dni_s[keep]
    ghi_h, dni_h = ghi_h[pad_lo : pad_lo + n_h], dni_h[pad_lo : pad_lo + n_h]
    if lost:
        log.warning(
            "%s: %d hours hold irradiance while the computed sun is below the horizon; set to 0",
            year.path,
            lost,
        )

    # seeded draws, in day blocks
    rng = entity_rng(seed, 0, "clouds")
    pre = rng.standard_normal(1440)
    days = [_draw_day(rng) for _ in range(n_days)]
    draws = {name: np.concatenate([d[name] for d in days]) for name in _DRAWS}
    if p.enabled:
        ghi, dni, stats = _cloud_pattern(
            ghi, dni, ghi_cs, dni_cs, cosz, ghi_h, dni_h, p, pre, draws
        )
        log.debug("%s: cloud pattern %s", year.path, stats)
    # closure: the beam on the horizontal never exceeds the global; DHI is the rest
    beam_h = np.minimum(dni * cosz, ghi)
    dni = np.divide(beam_h, cosz, out=np.zeros_like(dni), where=cosz > 0)
    dhi = np.clip(ghi - dni * cosz, 0.0, None)
    ghi = dni * cosz + dhi

    # temperatures at the hour stamps (end of hour i = i + 1 h), linear in time
    t_abs_h = h0 + (np.arange(m_span) + 0.5) / 60.0
    stamps = year.first_hour + np.arange(n_file, dtype=np.float64) + year.temp_stamp_h
    t_out = np.interp(t_abs_h, stamps, year.t_out_c)
    t_dew = np.minimum(np.interp(t_abs_h, stamps, year.t_dew_c), t_out)
    rh = relative_humidity_pct(t_out, t_dew)

    # mains water: Burch & Christensen with the file's own climate (an excerpt: Tucson normals)
    t_mean, t_range = year.annual_mean_c(), year.monthly_range_c()
    if t_mean is None or t_range is None:
        t_mean, t_range = T_ANNUAL_MEAN_C, T_MONTHLY_RANGE_C
    jan1 = _dt.date(TMY_YEAR, 1, 1)
    mains_day = [
        mains_temperature_c(jan1 + _dt.timedelta(days=d0 + i), year.latitude, t_mean, t_range)
        for i in range(n_days)
    ]
    mains = np.repeat(np.asarray(mains_day, np.float64), 1440)

    cut = slice(0, minutes)
    return Weather(
        ghi_w_m2=ghi[cut],
        dni_w_m2=dni[cut],
        dhi_w_m2=dhi[cut],
        t_out_c=t_out[cut],
        rh_pct=rh[cut],
        t_mains_c=mains[cut],
        source=f"{year.kind}:{_display_path(year.path)}@{month:02d}-{day:02d}:seed={seed}",
        latitude=year.latitude,
        longitude=year.longitude,
        date=date_iso,
        n_filled=year.n_filled,
        sun_zenith_deg=zen[cut],
        sun_azimuth_deg=azi[cut],
        tz=tz,
    )


def clear_sky(year: TypicalYear, date: Any, minutes: int) -> dict[str, np.ndarray]:
    """The 1-minute clear sky the typical-year day is built on, from midnight of ``date``.

    Parameters
    ----------
    year : TypicalYear
        Gives the site (latitude, longitude, altitude, UTC offset).
    date : str or datetime.date
        ``"MM-DD"`` or an ISO date whose year is ignored.
    minutes : int
        Number of minutes.

    Returns
    -------
    dict of numpy.ndarray
        As :func:`pvcosim.weather.sources.clearsky_site`, with the monthly Linke turbidity
        :func:`linke_turbidity_monthly`.
    """
    month, day = parse_tmy_date(date)
    d0 = day_index(month, day)
    doy = d0 + (np.arange(minutes) + 0.5) / 1440.0
    return clearsky_site(
        f"{TMY_YEAR}-{month:02d}-{day:02d}",
        minutes,
        year.latitude,
        year.longitude,
        year.altitude_m,
        _tz(year.utc_offset_h),
        linke_turbidity_monthly(doy),
        name=year.station,
    )


def _tz(utc_offset_h: float):
    if float(utc_offset_h).is_integer():
        off = int(utc_offset_h)
        return "UTC" if off == 0 else f"Etc/GMT{-off:+d}"  # POSIX sign: UTC-7 is Etc/GMT+7
    return _dt.timezone(_dt.timedelta(hours=utc_offset_h))


def _display_path(path: str) -> str:
    try:
        if Path(path).resolve() == default_path().resolve():
            return f"pvcosim.deploy/weather/{TUCSON_EPW}"
    except OSError:
        pass
    return path


#: The draws of one day, in the order they are taken from the stream (1440 each).
_DRAWS = ("white", "episode", "noise", "u_enh", "e_enh")


def _draw_day(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """One day of draws: latent-field white noise, episode levels and minute noise (standard
    normal), enhancement coin and size (uniform)."""
    out = {}
    for name in _DRAWS:
        out[name] = rng.standard_normal(1440) if name in _DRAWS[:3] else rng.random(1440)
    return out


def _fill_to(x: np.ndarray, cap: np.ndarray, target_sum: float) -> np.ndarray:
    """Raise (or lower) ``x`` so it sums to ``target_sum``, never above ``cap`` nor below 0.

    A shortfall is shared in proportion to each value's headroom ``cap - x`` (one step, exact
    when the headroom suffices); an excess by scaling down.
    """
    tot = float(np.sum(x))
    if tot > target_sum:
        return x * (target_sum / tot)
    room = np.clip(cap - x, 0.0, None)
    room_sum = float(np.sum(room))
    if room_sum <= 0.0:
        return x
    return x + room * min((target_sum - tot) / room_sum, 1.0)


def _cloud_pattern(
    ghi: np.ndarray,
    dni: np.ndarray,
    ghi_cs: np.ndarray,
    dni_cs: np.ndarray,
    cosz: np.ndarray,
    ghi_h: np.ndarray,
    dni_h: np.ndarray,
    p: CloudParams,
    pre: np.ndarray,
    draws: dict[str, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """Sun / shade minutes in the partly cloudy hours, the hour's GHI and DNI means kept.

    Returns the new GHI and DNI and counts: ``cloudy_hours`` (hours given a pattern),
    ``ghi_scaled`` (hours whose shade level hit a bound, so the hour was scaled down, or
    filled up to ``kc_max`` times the clear sky, to its mean), ``dni_short`` (hours whose DNI
    could not reach the file's mean without a minute's beam exceeding its global).
    """
    m = ghi.shape[0]
    n_h = m // 60
    # latent field: white noise through a causal Gaussian FIR filter (unit variance)
    sigma = _latent_sigma_min(p)
    half = min(int(math.ceil(4.0 * sigma)), 719)
    w = np.exp(-0.5 * ((np.arange(2 * half + 1) - half) / sigma) ** 2)
    w /= math.sqrt(float(np.sum(w * w)))
    noise = np.concatenate([pre[pre.size - 2 * half :], draws["white"]])
    z = np.convolve(noise, w, mode="valid")[:m]

    cs_h = ghi_cs.reshape(n_h, 60).mean(axis=1)
    dcs_h = dni_cs.reshape(n_h, 60).mean(axis=1)
    kb_h = np.divide(dni_h, dcs_h, out=np.zeros(n_h), where=dcs_h > 0)
    f = cover_fraction(kb_h, p.beam_transmittance)
    n_shade = np.rint(60.0 * f).astype(np.int64)
    eligible = (cs_h >= GHI_CLEAR_CLOUDS_MIN_W_M2) & (n_shade > 0) & (n_shade < 60)

    shaded = np.zeros(m, dtype=bool)
    for h in np.flatnonzero(eligible):
        sl = slice(60 * h, 60 * h + 60)
        order = np.argsort(-z[sl], kind="stable")
        mask = np.zeros(60, dtype=bool)
        mask[order[: n_shade[h]]] = True
        shaded[sl] = mask

    # episode level: the draw at the first minute of each shaded run
    start = shaded & ~np.concatenate([[False], shaded[:-1]])
    first = np.maximum.accumulate(np.where(start, np.arange(m), 0))
    dev = p.kc_cloudy_sd * draws["episode"][first] + p.kc_noise_sd * draws["noise"]
    # cloud-edge enhancement of sunny minutes next to a shaded one
    edge = np.zeros(m, dtype=bool)
    edge[1:] |= shaded[:-1]
    edge[:-1] |= shaded[1:]
    edge &= ~shaded
    coin = draws["u_enh"] < p.enhancement_prob
    enh = np.where(edge & coin, p.enhancement_max * draws["e_enh"], 0.0)

    ghi, dni = ghi.copy(), dni.copy()
    stats = {"cloudy_hours": int(eligible.sum()), "ghi_scaled": 0, "dni_short": 0}
    for h in np.flatnonzero(eligible):
        sl = slice(60 * h, 60 * h + 60)
        s = shaded[sl]
        g_cs, b_cs = ghi_cs[sl], dni_cs[sl]
        # GHI: sunny minutes at the clear sky (plus enhancement), shaded ones at kappa + dev
        g_sun = g_cs * np.minimum(1.0 + enh[sl], p.kc_max)
        # shade level kappa: the shaded minutes carry what the sunny ones leave of the hour's
        # energy (a few fixed-point steps for the minutes clipped to [kc_min, 1])
        need = 60.0 * ghi_h[h] - float(np.sum(g_sun[~s]))
        cs_shade = max(float(np.sum(g_cs[s])), 1e-9)
        d = dev[sl][s]
        kappa = need / cs_shade - float(np.sum(g_cs[s] * d)) / cs_shade
        for _ in range(4):
            kc_sh = np.clip(kappa + d, p.kc_min, 1.0)
            miss = need - float(np.sum(g_cs[s] * kc_sh))
            if abs(miss) <= 1e-9 * max(need, 1.0):
                break
            kappa += miss / cs_shade
        g = g_sun.copy()
        g[s] = kc_sh * g_cs[s]
        tot = float(np.sum(g))
        if abs(tot - 60.0 * ghi_h[h]) > 1e-6 * max(tot, 1.0):
            # the shade level hit kc_min or 1: scale down, or fill up to kc_max x clear sky
            stats["ghi_scaled"] += 1
            g = _fill_to(g, p.kc_max * g_cs, 60.0 * ghi_h[h])
            if abs(float(np.sum(g)) - 60.0 * ghi_h[h]) > 1e-6 * max(tot, 1.0):
                g = g * (60.0 * ghi_h[h] / max(float(np.sum(g)), 1e-9))
        # DNI: shaded minutes at beam_transmittance of the clear sky, sunny ones fitted; no
        # minute's beam above its global (DHI >= 0) nor above KB_SUN_MAX x clear sky
        target = 60.0 * dni_h[h]
        b_shade = p.beam_transmittance * b_cs
        sun_sum = float(np.sum(b_cs[~s]))
        kb_sun = max((target - float(np.sum(b_shade[s]))) / max(sun_sum, 1e-9), 0.0)
        cz = cosz[sl]
        cap = np.where(cz > 0, np.divide(g, cz, out=np.zeros(60), where=cz > 0), 0.0)
        cap = np.minimum(cap, KB_SUN_MAX * b_cs)
        b = np.minimum(np.where(s, b_shade, kb_sun * b_cs), cap)
        b = _fill_to(b, cap, target)
        if abs(float(np.sum(b)) - target) > 1e-6 * max(target, 1.0):
            stats["dni_short"] += 1
        ghi[sl], dni[sl] = g, b
    return ghi, dni, stats
