"""The minutes of a typical-year day (or days): a measured typical year as 1-minute weather.

:func:`typical_year_weather` builds the minutes ``0 .. M-1`` from local standard midnight of a
chosen day of a :class:`pvcosim.weather.tmy.TypicalYear`:

* air temperature and dew point (instantaneous at the hour stamps) linearly interpolated in
  time, relative humidity from the two (Magnus formula);
* DNI and DHI (energy of the hour ending at the stamp) by clear-sky-index interpolation
  against pvlib's 1-minute Ineichen clear sky at the file's site (:func:`clear_sky`), GHI
  their closure sum, so GHI and DNI keep every hour's mean
  (:mod:`pvcosim.weather.tmy_interpolation`);
* sub-hourly cloud passages in the hours whose beam index says the sky was partly cloudy
  (:mod:`pvcosim.weather.tmy_clouds`);
* DHI from the closure ``GHI = DNI cos(z) + DHI`` at every minute;
* mains water temperature from Burch & Christensen (2007) with the file's own climate.

:func:`monthly_climate_from_typical_year` recomputes the typical-year columns of
:mod:`pvcosim.weather.climate` from a full year. See ``docs/weather_pv.md`` ("Typical-year
days") for the method, its sources and its accuracy.
"""

from __future__ import annotations

import datetime as _dt
import logging
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.weather.series import CloudParams, Weather
from pvcosim.weather.station import T_ANNUAL_MEAN_C, T_MONTHLY_RANGE_C
from pvcosim.weather.sun import clearsky_site
from pvcosim.weather.temperatures import mains_temperature_c, relative_humidity_pct
from pvcosim.weather.tmy import (
    TMY_YEAR,
    TUCSON_EPW,
    TypicalYear,
    _calendar,
    day_index,
    default_path,
    parse_tmy_date,
    span_minutes_left,
)
from pvcosim.weather.tmy_clouds import cloud_draws, cloud_pattern
from pvcosim.weather.tmy_interpolation import smooth_components

log = logging.getLogger(__name__)

__all__ = [
    "LINKE_TURBIDITY_TUCSON_MONTHLY",
    "linke_turbidity_monthly",
    "typical_year_weather",
    "clear_sky",
    "monthly_climate_from_typical_year",
]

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


def linke_turbidity_monthly(
    doy: np.ndarray, table: tuple[float, ...] = LINKE_TURBIDITY_TUCSON_MONTHLY
) -> np.ndarray:
    """Linke turbidity [-] at fractional day of year ``doy`` (0 = 1 January 00:00).

    The monthly values are placed at the middle of their months and interpolated linearly,
    cyclically over the year (as pvlib's ``lookup_linke_turbidity(interp_turbidity=True)``).

    Examples
    --------
    Mid-January and mid-July take their months' values:

    >>> import numpy as np
    >>> from pvcosim.weather.tmy_day import linke_turbidity_monthly
    >>> linke_turbidity_monthly(np.array([15.5, 196.5])).round(3).tolist()
    [2.35, 3.5]
    """
    lengths = np.array([31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31], np.float64)
    mids = np.cumsum(lengths) - lengths / 2.0
    vals = np.asarray(table, np.float64)
    return np.interp(np.mod(doy, 365.0), mids, vals, period=365.0)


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
        The hourly file (:func:`pvcosim.weather.tmy.read_typical_year`).
    date : str or datetime.date
        The first day: ``"MM-DD"`` or an ISO date whose year is ignored
        (:func:`pvcosim.weather.tmy.parse_tmy_date`).
    minutes : int
        Number of minutes ``M``; the span may cover several days but must end by 31 December
        24:00 of the typical year (by the end of an excerpt's last day).
    seed : int
        Scenario seed; every draw comes from ``entity_rng(seed, 0, "clouds")``.
    cloud : CloudParams, optional
        Cloud-pattern parameters (``enabled``, dwell times, spreads, beam transmittance,
        enhancement, ``kc_min``/``kc_max``); the fields in
        :data:`pvcosim.weather.tmy_clouds.CLOUD_KEYS_NOT_APPLICABLE` are ignored.

    Returns
    -------
    Weather
        Minute ``k`` is the mean over ``[k, k+1)`` min from local standard midnight of the
        day; ``date`` is that day in the nominal year :data:`pvcosim.weather.tmy.TMY_YEAR`;
        ``source`` reads ``"<kind>:<file>@MM-DD:seed=<seed>"``.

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

    Examples
    --------
    A day of the shipped Tucson year; every hour keeps the file's mean GHI (13:00-14:00 on 17 July,
    a monsoon afternoon: 643 W/m2), however its minutes are clouded:

    >>> from pvcosim.weather.tmy import default_path, read_typical_year
    >>> from pvcosim.weather.tmy_day import typical_year_weather
    >>> year = read_typical_year(default_path())
    >>> w = typical_year_weather(year, "07-17", 1440, seed=2019)
    >>> len(w), w.date, w.tz
    (1440, '2019-07-17', 'Etc/GMT+7')
    >>> round(float(w.ghi_w_m2[13 * 60 : 14 * 60].mean()), 6)
    643.0
    """
    if minutes <= 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    p = cloud if cloud is not None else CloudParams()
    month, day = parse_tmy_date(date)
    _check_span(year, month, day, minutes)
    d0 = day_index(month, day)
    n_days = -(-minutes // 1440)
    tz = _tz(year.utc_offset_h)
    date_iso = f"{TMY_YEAR}-{month:02d}-{day:02d}"
    sky = _irradiance(year, d0, n_days, date_iso, tz, seed, p)
    t_out, rh = _air(year, d0, n_days)
    mains = _mains_water(year, d0, n_days)

    cut = slice(0, minutes)
    return Weather(
        ghi_w_m2=sky["ghi_w_m2"][cut],
        dni_w_m2=sky["dni_w_m2"][cut],
        dhi_w_m2=sky["dhi_w_m2"][cut],
        t_out_c=t_out[cut],
        rh_pct=rh[cut],
        t_mains_c=mains[cut],
        source=f"{year.kind}:{_display_path(year.path)}@{month:02d}-{day:02d}:seed={seed}",
        latitude=year.latitude,
        longitude=year.longitude,
        date=date_iso,
        n_filled=year.n_filled,
        sun_zenith_deg=sky["sun_zenith_deg"][cut],
        sun_azimuth_deg=sky["sun_azimuth_deg"][cut],
        tz=tz,
    )


def _check_span(year: TypicalYear, month: int, day: int, minutes: int) -> None:
    """Raise if the ``minutes`` from ``month``-``day`` run past the file's days; warn if the
    file's site is far from Tucson (whose Linke turbidity shapes its hours)."""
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


def _irradiance(
    year: TypicalYear, d0: int, n_days: int, date_iso: str, tz: Any, seed: int, p: CloudParams
) -> dict[str, np.ndarray]:
    """GHI, DNI, DHI [W/m2] and the sun's zenith and azimuth [deg] of the ``n_days`` days from
    day ``d0``: the file's hours made minutes, the cloud passages, the closure."""
    m_span = n_days * 1440
    h0 = d0 * 24  # hour of the year of minute 0
    n_h = n_days * 24
    r0 = h0 - year.first_hour  # its row in the file
    n_file = year.ghi_w_m2.shape[0]
    # a pad hour either side where the file has one: the interpolation at the span's ends
    # leans on the neighbouring hours
    pad_lo = 1 if r0 > 0 else 0
    pad_hi = 1 if r0 + n_h < n_file else 0
    rows = slice(r0 - pad_lo, r0 + n_h + pad_hi)
    n_rows = n_h + pad_lo + pad_hi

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
    ghi_s, dni_s, lost = smooth_components(ghi_h, dni_h, dhi_h, cs, cosz_all)
    keep = slice(60 * pad_lo, 60 * pad_lo + m_span)
    ghi_cs, dni_cs = cs["ghi_w_m2"][keep], cs["dni_w_m2"][keep]
    cosz = cosz_all[keep]
    ghi, dni = ghi_s[keep], dni_s[keep]
    ghi_h, dni_h = ghi_h[pad_lo : pad_lo + n_h], dni_h[pad_lo : pad_lo + n_h]
    if lost:
        log.warning(
            "%s: %d hours hold irradiance while the computed sun is below the horizon; set to 0",
            year.path,
            lost,
        )

    pre, draws = cloud_draws(seed, n_days)
    if p.enabled:
        ghi, dni, stats = cloud_pattern(ghi, dni, ghi_cs, dni_cs, cosz, ghi_h, dni_h, p, pre, draws)
        log.debug("%s: cloud pattern %s", year.path, stats)
    # closure: the beam on the horizontal never exceeds the global; DHI is the rest
    beam_h = np.minimum(dni * cosz, ghi)
    dni = np.divide(beam_h, cosz, out=np.zeros_like(dni), where=cosz > 0)
    dhi = np.clip(ghi - dni * cosz, 0.0, None)
    ghi = dni * cosz + dhi
    return {
        "ghi_w_m2": ghi,
        "dni_w_m2": dni,
        "dhi_w_m2": dhi,
        "sun_zenith_deg": cs["zenith_deg"][keep],
        "sun_azimuth_deg": cs["azimuth_deg"][keep],
    }


def _air(year: TypicalYear, d0: int, n_days: int) -> tuple[np.ndarray, np.ndarray]:
    """Air temperature [C] and relative humidity [%] of the span's minutes: the file's
    temperatures at their stamps (end of hour i = i + 1 h), linear in time."""
    t_abs_h = d0 * 24 + (np.arange(n_days * 1440) + 0.5) / 60.0
    n_file = year.ghi_w_m2.shape[0]
    stamps = year.first_hour + np.arange(n_file, dtype=np.float64) + year.temp_stamp_h
    t_out = np.interp(t_abs_h, stamps, year.t_out_c)
    t_dew = np.minimum(np.interp(t_abs_h, stamps, year.t_dew_c), t_out)
    return t_out, relative_humidity_pct(t_out, t_dew)


def _mains_water(year: TypicalYear, d0: int, n_days: int) -> np.ndarray:
    """Mains water temperature [C] of the span's minutes: Burch & Christensen with the file's
    own climate (an excerpt: Tucson's normals)."""
    t_mean, t_range = year.annual_mean_c(), year.monthly_range_c()
    if t_mean is None or t_range is None:
        t_mean, t_range = T_ANNUAL_MEAN_C, T_MONTHLY_RANGE_C
    jan1 = _dt.date(TMY_YEAR, 1, 1)
    mains_day = [
        mains_temperature_c(jan1 + _dt.timedelta(days=d0 + i), year.latitude, t_mean, t_range)
        for i in range(n_days)
    ]
    return np.repeat(np.asarray(mains_day, np.float64), 1440)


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
        As :func:`pvcosim.weather.sun.clearsky_site`, with the monthly Linke turbidity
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


def monthly_climate_from_typical_year(year: TypicalYear) -> dict[str, tuple[float, ...]]:
    """The TMY columns of :mod:`pvcosim.weather.climate` recomputed from a full typical year.

    Parameters
    ----------
    year : pvcosim.weather.tmy.TypicalYear
        A full year (8760 rows), e.g. the shipped Tucson EPW.

    Returns
    -------
    dict
        ``t_max_c``, ``t_min_c``, ``t_dew_c`` (rounded to 0.01 C) and ``kc_deficit`` (0.001),
        twelve values each, as :data:`pvcosim.weather.climate.TMY_T_MAX_C` ...
        :data:`pvcosim.weather.climate.TMY_KC_DEFICIT`.
    """
    if not year.full_year:
        raise ValueError(f"{year.path}: needs all 365 days, holds {year.days_label()}")
    month = _calendar()[0]
    day_month = month.reshape(365, 24)[:, 0]
    t = np.asarray(year.t_out_c, float).reshape(365, 24)
    cs = clear_sky(year, "01-01", 365 * 1440)
    ghi_cs_h = cs["ghi_w_m2"].reshape(-1, 60).mean(axis=1)
    out: dict[str, list[float]] = {"t_max_c": [], "t_min_c": [], "t_dew_c": [], "kc_deficit": []}
    for m in range(1, 13):
        days = day_month == m
        hours = month == m
        out["t_max_c"].append(round(float(t[days].max(axis=1).mean()), 2))
        out["t_min_c"].append(round(float(t[days].min(axis=1).mean()), 2))
        out["t_dew_c"].append(round(float(np.mean(year.t_dew_c[hours])), 2))
        kc = float(np.sum(year.ghi_w_m2[hours]) / np.sum(ghi_cs_h[hours]))
        out["kc_deficit"].append(round(1.0 - kc, 3))
    return {k: tuple(v) for k, v in out.items()}
