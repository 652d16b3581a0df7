"""Tucson's climate by month: what the synthetic generator needs to make any day of the year.

The synthetic day was built for July (NOAA 1991-2020 July normals, a monsoon-afternoon cloud
model). To make any date, every climate quantity it uses gets a value for each month:

* **air temperature** (mean daily maximum and minimum) and **dew point**: the NOAA July normals
  of :mod:`pvcosim.weather.station` carried to the other months by the month-to-month
  differences of the shipped Tucson TMY3 (the measured months of the typical year, 1991-2005):
  ``T_m = T_July,NOAA + (T_m,TMY - T_July,TMY)``. July is the NOAA normal exactly; the other
  months have the TMY's seasonal shape. (The full NOAA monthly table is not in the repository:
  an assumption, listed in docs/calibration.md.)
* **Linke turbidity** of the clear sky: pvlib's monthly climatology at the UAT station (Remund
  et al. 2003), read once and fixed here (July: 3.3, the value the July day always used).
* **cloudiness**: the month's clear-sky-index deficit ``1 - sum(GHI) / sum(GHI_clear)`` of the
  shipped TMY3 against the Ineichen clear sky; the cloud model's formation rate is scaled by
  the month's deficit over July's (:func:`cloud_activity`), so that June is mostly clear, July
  and August have the monsoon cumulus, and the winter months their storms.

Daily values interpolate the monthly temperatures between mid-month days (the 15th, periodic,
as the ground temperature does); the turbidity and the cloud activity are the month's own
(so every July day has July's).
:func:`pvcosim.weather.tmy_day.monthly_climate_from_typical_year` recomputes the TMY columns
from the shipped file; tests/test_weather_seasons.py checks the tables against it. This module
imports no other weather module: the ground temperature and the synthetic day build on it.

References
----------
.. [1] S. Wilcox and W. Marion, *Users Manual for TMY3 Data Sets*, NREL/TP-581-43156, 2008.
.. [2] NOAA NCEI, U.S. Climate Normals 1991-2020, Tucson International Airport (USW00023160).
.. [3] J. Remund, L. Wald, M. Lefevre, T. Ranchin and J. Page, "Worldwide Linke turbidity
   information", Proc. ISES Solar World Congress, Goteborg, 2003.
"""

from __future__ import annotations

import datetime as _dt
from dataclasses import dataclass

import numpy as np

__all__ = [
    "TMY_T_MAX_C",
    "TMY_T_MIN_C",
    "TMY_T_DEW_C",
    "TMY_KC_DEFICIT",
    "LINKE_TURBIDITY_UAT_MONTHLY",
    "DayClimate",
    "mid_month_value",
    "day_climate",
    "cloud_activity",
]

#: Mean daily maximum dry-bulb of each month (January .. December) of the shipped Tucson TMY3
#: [C] (``monthly_climate_from_typical_year``).
TMY_T_MAX_C = (
    18.24, 21.04, 20.05, 25.52, 32.45, 37.83, 38.21, 36.50, 34.03, 27.75, 22.26, 18.05,
)  # fmt: skip
#: Mean daily minimum dry-bulb of each month of the shipped Tucson TMY3 [C].
TMY_T_MIN_C = (
    3.68, 6.54, 8.39, 11.53, 15.25, 21.52, 23.48, 22.04, 19.96, 14.24, 7.49, 5.12,
)  # fmt: skip
#: Mean dew point of each month of the shipped Tucson TMY3 [C].
TMY_T_DEW_C = (
    -5.37, 1.90, -1.64, -1.02, -1.77, 4.25, 13.92, 14.23, 11.35, 4.80, -0.24, -1.03,
)  # fmt: skip
#: Clear-sky-index deficit ``1 - sum(GHI) / sum(GHI_clear)`` of each month of the shipped
#: Tucson TMY3 against pvlib's Ineichen clear sky with the monthly Linke turbidity [-].
TMY_KC_DEFICIT = (
    0.158, 0.161, 0.162, 0.087, 0.073, 0.053, 0.156, 0.127, 0.096, 0.081, 0.066, 0.112,
)  # fmt: skip
#: Linke turbidity at the UAT station (32.2297 N, 110.9553 W) of each month [-]:
#: ``pvlib.clearsky.lookup_linke_turbidity(..., interp_turbidity=False)`` (Remund et al. 2003).
LINKE_TURBIDITY_UAT_MONTHLY = (2.25, 2.4, 2.45, 2.65, 2.9, 3.0, 3.3, 3.6, 3.1, 2.5, 2.5, 2.5)

_JULY = 6  # index of July


@dataclass(frozen=True)
class DayClimate:
    """Climate of one day for the synthetic generator.

    Attributes
    ----------
    t_max_c, t_min_c : float
        Mean daily maximum and minimum air temperature [C].
    t_dew_c : float
        Dew point [C] (constant over the day).
    linke_turbidity : float
        Linke turbidity of the clear sky [-].
    cloud_activity : float
        Factor on the cloud formation rate relative to July [-] (1 in July).
    """

    t_max_c: float
    t_min_c: float
    t_dew_c: float
    linke_turbidity: float
    cloud_activity: float


def mid_month_value(date: _dt.date, monthly: tuple[float, ...] | np.ndarray) -> float:
    """A day's value of a monthly quantity: linear, periodic interpolation between the
    months' values taken at mid-month (the 15th).

    Examples
    --------
    >>> import datetime as dt
    >>> from pvcosim.weather.climate import mid_month_value
    >>> months = tuple(float(m) for m in range(1, 13))
    >>> mid_month_value(dt.date(2019, 7, 15), months)
    7.0
    >>> round(mid_month_value(dt.date(2019, 1, 1), months), 3)  # between December and January
    5.968
    """
    doy = date.timetuple().tm_yday
    mids = np.array([_dt.date(2019, m, 15).timetuple().tm_yday for m in range(1, 13)], float)
    return float(np.interp(doy, mids, np.asarray(monthly, float), period=365.0))


def cloud_activity(month: int) -> float:
    """Cloud formation rate of ``month`` (1-12) relative to July's [-]: the ratio of the
    TMY's clear-sky-index deficits (:data:`TMY_KC_DEFICIT`).

    Examples
    --------
    >>> from pvcosim.weather.climate import cloud_activity
    >>> cloud_activity(7), round(cloud_activity(6), 2), round(cloud_activity(1), 2)
    (1.0, 0.34, 1.01)
    """
    return TMY_KC_DEFICIT[month - 1] / TMY_KC_DEFICIT[_JULY]


def day_climate(
    date: str | _dt.date, t_max_july_c: float, t_min_july_c: float, t_dew_july_c: float
) -> DayClimate:
    """The climate of one day of the year at Tucson.

    Parameters
    ----------
    date : str or datetime.date
        The day (its year only sets the day of the year).
    t_max_july_c, t_min_july_c, t_dew_july_c : float
        July's normals [C], carried to the other months by the TMY's monthly differences.

    Returns
    -------
    DayClimate
        On 15 July exactly the July values.

    Notes
    -----
    With :math:`X^{TMY}_m` the TMY's monthly value, the monthly normal is
    :math:`X_m = X_{Jul} + (X^{TMY}_m - X^{TMY}_{Jul})`, interpolated linearly and periodically
    between the 15th of consecutive months.

    Examples
    --------
    >>> from pvcosim.weather.climate import day_climate
    >>> day_climate("2019-07-15", 38.1, 23.9, 12.0)
    DayClimate(t_max_c=38.1, t_min_c=23.9, t_dew_c=12.0, linke_turbidity=3.3, cloud_activity=1.0)
    >>> c = day_climate("2019-01-15", 38.1, 23.9, 12.0)
    >>> round(c.t_max_c, 2), round(c.t_min_c, 2), round(c.t_dew_c, 2), c.linke_turbidity
    (18.13, 4.1, -7.29, 2.25)
    """
    d = _dt.date.fromisoformat(date) if isinstance(date, str) else date
    shifted = {}
    for name, july, tmy in (
        ("t_max_c", t_max_july_c, TMY_T_MAX_C),
        ("t_min_c", t_min_july_c, TMY_T_MIN_C),
        ("t_dew_c", t_dew_july_c, TMY_T_DEW_C),
    ):
        monthly = july + (np.asarray(tmy, float) - tmy[_JULY])
        monthly[_JULY] = july  # exactly, not july + 0.0 rounding
        shifted[name] = mid_month_value(d, monthly)
    return DayClimate(
        linke_turbidity=LINKE_TURBIDITY_UAT_MONTHLY[d.month - 1],
        cloud_activity=cloud_activity(d.month),
        **shifted,
    )
