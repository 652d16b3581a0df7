"""Air temperature and humidity over a day; mains water and ground temperature of a day.

* :func:`diurnal_temperature_c` - two-piece cosine between the daily minimum and maximum;
* :func:`relative_humidity_pct` - from the air temperature and a dew point (Magnus formula);
* :func:`mains_temperature_c` - cold (mains) water temperature of Burch & Christensen (2007);
* :func:`ground_temperature_c` - undisturbed ground temperature from monthly values.

Defaults are Tucson's (:mod:`pvcosim.weather.station`).
"""

from __future__ import annotations

import datetime as _dt
import math

import numpy as np

from pvcosim.weather.climate import mid_month_value
from pvcosim.weather.station import (
    T_ANNUAL_MEAN_C,
    T_DEW_JULY_C,
    T_MAX_HOUR,
    T_MAX_JULY_C,
    T_MIN_JULY_C,
    T_MONTHLY_RANGE_C,
    TUCSON_LATITUDE,
)

__all__ = [
    "TUCSON_GROUND_2M_C",
    "diurnal_temperature_c",
    "relative_humidity_pct",
    "mains_temperature_c",
    "ground_temperature_c",
]


def diurnal_temperature_c(
    hour: np.ndarray,
    t_min_c: float = T_MIN_JULY_C,
    t_max_c: float = T_MAX_JULY_C,
    t_min_hour: float = 5.5,
    t_max_hour: float = T_MAX_HOUR,
) -> np.ndarray:
    r"""Two-piece cosine diurnal air temperature.

    Parameters
    ----------
    hour : numpy.ndarray
        Local standard time [h] (taken modulo 24).
    t_min_c, t_max_c : float
        Daily minimum and maximum [C].
    t_min_hour, t_max_hour : float
        Hours of the minimum (sunrise) and of the maximum [h], ``t_min_hour < t_max_hour``.

    Returns
    -------
    numpy.ndarray
        Air temperature [C].

    Notes
    -----
    A half cosine rises from the minimum at sunrise to the maximum in mid-afternoon, a second
    half cosine falls back to the next sunrise minimum (the "WCALC" two-cosine method of
    De Wit et al. (1978) evaluated by Reicosky et al. (1989)):

    .. math::

        T(h) = T_{min} + \frac{T_{max} - T_{min}}{2}\left[1 - \cos\left(\pi
        \frac{h - h_{min}}{h_{max} - h_{min}}\right)\right], \quad h_{min} \le h \le h_{max}

    and symmetrically for the fall over :math:`h_{max} \le h \le h_{min} + 24`.

    References
    ----------
    .. [1] D. C. Reicosky, L. J. Winkelman, J. M. Baker and D. G. Baker, "Accuracy of hourly
       air temperatures calculated from daily minima and maxima," Agric. For. Meteorol. 46,
       pp. 193-209, 1989.
    .. [2] W. J. Parton and J. A. Logan, "A model for diurnal variation in soil and air
       temperature," Agric. Meteorol. 23, pp. 205-216, 1981.

    Examples
    --------
    Tucson's July normals by default: the minimum at 05:30, the maximum at 15:30:

    >>> import numpy as np
    >>> from pvcosim.weather.temperatures import diurnal_temperature_c
    >>> diurnal_temperature_c(np.array([5.5, 10.5, 15.5, 22.0])).round(2).tolist()
    [23.9, 31.0, 38.1, 31.79]
    """
    h = np.mod(np.asarray(hour, dtype=np.float64), 24.0)
    amp = t_max_c - t_min_c
    rise = (h >= t_min_hour) & (h <= t_max_hour)
    x_rise = (h - t_min_hour) / (t_max_hour - t_min_hour)
    h_fall = np.where(h < t_min_hour, h + 24.0, h)
    x_fall = (h_fall - t_max_hour) / (t_min_hour + 24.0 - t_max_hour)
    t_rise = t_min_c + amp * 0.5 * (1.0 - np.cos(np.pi * x_rise))
    t_fall = t_max_c - amp * 0.5 * (1.0 - np.cos(np.pi * x_fall))
    return np.where(rise, t_rise, t_fall)


def _es_hpa(t_c: np.ndarray) -> np.ndarray:
    """Saturation vapour pressure over water, Magnus form (WMO-No. 8, 2008) [hPa]."""
    return 6.112 * np.exp(17.62 * t_c / (243.12 + t_c))


def relative_humidity_pct(t_c: np.ndarray, t_dew_c: float = T_DEW_JULY_C) -> np.ndarray:
    """Relative humidity at air temperature ``t_c`` [C] for a dew point ``t_dew_c`` [C] [%].

    With a constant dew point the RH is anti-correlated with air temperature: highest at the
    dawn minimum, lowest in mid-afternoon. Magnus formula (WMO Guide No. 8, 2008).

    Examples
    --------
    At the July dew point of 12 C: saturated at 12 C, 47 % at the July minimum, 21 % at the
    maximum:

    >>> import numpy as np
    >>> from pvcosim.weather.temperatures import relative_humidity_pct
    >>> relative_humidity_pct(np.array([12.0, 23.9, 38.1])).round(1).tolist()
    [100.0, 47.3, 21.0]
    """
    t = np.asarray(t_c, dtype=np.float64)
    return np.clip(100.0 * _es_hpa(np.float64(t_dew_c)) / _es_hpa(t), 1.0, 100.0)


#: Undisturbed ground temperature at 2 m depth, Tucson, by month (Jan .. Dec) [C]: the
#: GROUND TEMPERATURES header of the Tucson Intl AP TMY3 EPW (WMO 722740, US DOE / NREL TMY3),
#: computed by the EnergyPlus weather converter from the station's monthly air temperatures.
TUCSON_GROUND_2M_C = (
    15.12, 13.67, 13.97, 15.16, 19.11, 22.68, 25.53, 27.06, 26.73, 24.73, 21.48, 18.03,
)  # fmt: skip


def ground_temperature_c(
    date: str | _dt.date, monthly_c: tuple[float, ...] = TUCSON_GROUND_2M_C
) -> float:
    """Undisturbed ground temperature on a day, interpolated from monthly values [C].

    Parameters
    ----------
    date : str or datetime.date
        Day to evaluate.
    monthly_c : tuple of 12 float
        Ground temperature of each month, taken at mid-month [C]; default Tucson at 2 m
        (:data:`TUCSON_GROUND_2M_C`).

    Returns
    -------
    float
        Ground temperature [C], constant over the day: linear, periodic interpolation between
        the mid-month values (day 15 of each month).

    References
    ----------
    .. [1] U.S. DOE, *EnergyPlus Auxiliary Programs*, "Weather Converter Program": ground
       temperatures of the EPW header (0.5, 2 and 4 m).

    Examples
    --------
    Mid-July is July's value of the EPW header; New Year's Day lies between December's and
    January's:

    >>> from pvcosim.weather.temperatures import ground_temperature_c
    >>> round(ground_temperature_c("2019-07-15"), 2), round(ground_temperature_c("2019-01-01"), 2)
    (25.53, 16.43)
    """
    return mid_month_value(_dt.date.fromisoformat(date) if isinstance(date, str) else date,
                           monthly_c)  # fmt: skip


def mains_temperature_c(
    date: str | _dt.date,
    latitude: float = TUCSON_LATITUDE,
    t_annual_mean_c: float = T_ANNUAL_MEAN_C,
    t_monthly_range_c: float = T_MONTHLY_RANGE_C,
) -> float:
    r"""Mains (cold) water temperature of Burch & Christensen (2007) [C].

    Parameters
    ----------
    date : str or datetime.date
        Day of the year to evaluate.
    latitude : float
        Site latitude [deg N]; the phase flips in the southern hemisphere.
    t_annual_mean_c : float
        Annual mean outdoor air temperature [C] (Tucson: 21.6 C).
    t_monthly_range_c : float
        Maximum difference between monthly mean air temperatures [C] (Tucson: 19.4 C).

    Returns
    -------
    float
        Mains water temperature [C], constant over the day.

    Notes
    -----
    The correlation works in Fahrenheit, with :math:`\bar T` the annual mean and
    :math:`\Delta T` the monthly-mean range, both [F], and :math:`d` the day of year:

    .. math::

        T_{mains} = \bar T + 6 + r \frac{\Delta T}{2}
        \sin\left(0.986\,(d - 15 - \ell) - 90\right) \quad [\mathrm{F}, \deg],

        r = 0.4 + 0.01 (\bar T - 44), \qquad \ell = 35 - (\bar T - 44)\ \mathrm{days}

    (``+ 90`` in the southern hemisphere). This is the EnergyPlus ``Site:WaterMainsTemperature``
    CORRELATION method, also used by BEopt / OpenStudio-HPXML.

    References
    ----------
    .. [1] J. Burch and C. Christensen, "Towards development of an algorithm for mains water
       temperature," Proc. ASES Annual Conference (Solar 2007), Cleveland, OH, 2007.
    .. [2] U.S. DOE, *EnergyPlus Engineering Reference*, "Water Mains Temperatures".

    Examples
    --------
    Tucson's mains in July and January, and July at the same climate south of the equator:

    >>> from pvcosim.weather.temperatures import mains_temperature_c
    >>> round(mains_temperature_c("2019-07-15"), 2), round(mains_temperature_c("2019-01-15"), 2)
    (31.33, 18.51)
    >>> round(mains_temperature_c("2019-07-15", latitude=-33.9), 2)
    18.54
    """
    d = _dt.date.fromisoformat(date) if isinstance(date, str) else date
    doy = d.timetuple().tm_yday
    t_avg_f = t_annual_mean_c * 9.0 / 5.0 + 32.0
    dt_f = t_monthly_range_c * 9.0 / 5.0
    ratio = 0.4 + 0.01 * (t_avg_f - 44.0)
    lag = 35.0 - (t_avg_f - 44.0)
    phase = -90.0 if latitude >= 0 else 90.0
    t_f = (
        t_avg_f
        + 6.0
        + ratio * dt_f / 2.0 * math.sin(math.radians(0.986 * (doy - 15 - lag) + phase))
    )
    return (t_f - 32.0) * 5.0 / 9.0
