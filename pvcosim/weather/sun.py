"""The sun at the middle of every minute: its position, and the clear sky under it (pvlib).

* :func:`solar_geometry` - apparent solar zenith and azimuth (NREL SPA);
* :func:`clearsky_site`, :func:`clearsky_tucson` - Ineichen-Perez clear-sky irradiance with an
  explicit Linke turbidity, and the sun's position with it.

pandas and pvlib are imported inside the functions that call them, not at module level:
importing them costs about 2 s of CPU, which a process whose weather the cache keeps
(:mod:`pvcosim.weather.cache`) never pays.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pvcosim.weather.station import (
    LINKE_TURBIDITY_JULY,
    TUCSON_ALTITUDE_M,
    TUCSON_LATITUDE,
    TUCSON_LONGITUDE,
    TUCSON_TZ,
)

__all__ = ["solar_geometry", "clearsky_site", "clearsky_tucson"]


def _minute_midpoints(date: str, minutes: int, tz: str):
    import pandas as pd  # here, not at module level: see the module docstring

    start = pd.Timestamp(date).tz_localize(tz) + pd.Timedelta(seconds=30)
    return pd.date_range(start, periods=minutes, freq="1min")


def _sun_position(
    date: str,
    offset_ns: np.ndarray,
    latitude: float,
    longitude: float,
    tz: Any,
    altitude_m: float,
) -> dict[str, np.ndarray]:
    """Apparent solar zenith and azimuth [deg] at ``offset_ns`` [ns] (int64) after local
    standard midnight of ``date``: the one pvlib call of :func:`solar_geometry` and
    :func:`pvcosim.weather.steps.weather_at_steps`."""
    import pandas as pd  # here, not at module level: see the module docstring
    import pvlib

    start = pd.Timestamp(date).tz_localize(tz)
    times = start + pd.to_timedelta(np.asarray(offset_ns, dtype=np.int64), unit="ns")
    sp = pvlib.solarposition.get_solarposition(times, latitude, longitude, altitude=altitude_m)
    return {
        "sun_zenith_deg": sp["apparent_zenith"].to_numpy(np.float64),
        "sun_azimuth_deg": sp["azimuth"].to_numpy(np.float64),
    }


def solar_geometry(
    date: str,
    minutes: int,
    latitude: float = TUCSON_LATITUDE,
    longitude: float = TUCSON_LONGITUDE,
    tz: Any = TUCSON_TZ,
    altitude_m: float = TUCSON_ALTITUDE_M,
) -> dict[str, np.ndarray]:
    """Apparent solar zenith and azimuth at the middle of each minute from local midnight.

    Parameters
    ----------
    date : str
        ISO date of minute 0 (local standard midnight).
    minutes : int
        Number of minutes.
    latitude, longitude : float
        Site [deg N, deg E].
    tz : str or datetime.tzinfo
        Time zone of the minute stamps (default MST, UTC-7).
    altitude_m : float
        Site altitude [m] (refraction correction).

    Returns
    -------
    dict of numpy.ndarray
        ``sun_zenith_deg`` (apparent, with refraction) and ``sun_azimuth_deg`` (east of north).

    References
    ----------
    .. [1] I. Reda and A. Andreas, "Solar position algorithm for solar radiation applications",
       Solar Energy 76(5), 577-589, 2004 (pvlib.solarposition.get_solarposition, method
       ``nrel_numpy``).

    Examples
    --------
    On the June solstice at the UAT station the sun passes 8.8 deg from the zenith at 12:25 MST
    (minute 745), due south:

    >>> from pvcosim.weather.sun import solar_geometry
    >>> sun = solar_geometry("2019-06-21", 1440)
    >>> k = int(sun["sun_zenith_deg"].argmin())
    >>> k, round(float(sun["sun_zenith_deg"][k]), 1), round(float(sun["sun_azimuth_deg"][k]))
    (745, 8.8, 180)
    """
    midpoints_ns = (60 * np.arange(minutes, dtype=np.int64) + 30) * 1_000_000_000
    return _sun_position(date, midpoints_ns, latitude, longitude, tz, altitude_m)


def clearsky_site(
    date: str,
    minutes: int,
    latitude: float = TUCSON_LATITUDE,
    longitude: float = TUCSON_LONGITUDE,
    altitude_m: float = TUCSON_ALTITUDE_M,
    tz: Any = TUCSON_TZ,
    linke_turbidity: float | np.ndarray = LINKE_TURBIDITY_JULY,
    start_min: int = 0,
    name: str = "site",
) -> dict[str, np.ndarray]:
    """Clear-sky irradiance and solar geometry at a site, one value per minute.

    Parameters
    ----------
    date : str
        ISO date whose local standard midnight is minute 0.
    minutes : int
        Number of minutes.
    latitude, longitude : float
        Site [deg N, deg E].
    altitude_m : float
        Site altitude [m].
    tz : str or datetime.tzinfo
        Time zone of local standard time (e.g. ``"Etc/GMT+7"`` for UTC-7).
    linke_turbidity : float or numpy.ndarray
        Linke turbidity factor [-] passed to pvlib's Ineichen-Perez model, one value or one per
        minute (explicit, so pvlib's monthly climatology file is not read).
    start_min : int
        Offset of the first minute from midnight [min] (negative: before midnight).
    name : str
        Site name (for pvlib's ``Location``).

    Returns
    -------
    dict of numpy.ndarray
        ``ghi_w_m2``, ``dni_w_m2``, ``dhi_w_m2`` [W/m2], ``zenith_deg`` (apparent solar
        zenith [deg]) and ``azimuth_deg`` [deg east of north] at the middle of each minute
        ``start_min + k``. ``ghi = dni * cos(zenith) + dhi`` holds.

    References
    ----------
    .. [1] P. Ineichen and R. Perez, "A new airmass independent formulation for the Linke
       turbidity coefficient", Solar Energy 73(3), 151-157, 2002 (pvlib.clearsky.ineichen).
    .. [2] I. Reda and A. Andreas, "Solar position algorithm for solar radiation applications",
       Solar Energy 76(5), 577-589, 2004.

    Examples
    --------
    Boulder, CO (40 N, 105 W, 1600 m, MST) at the December solstice:

    >>> from pvcosim.weather.sun import clearsky_site
    >>> cs = clearsky_site("2019-12-21", 1440, 40.0, -105.0, 1600.0, "Etc/GMT+7", 3.0)
    >>> round(float(cs["zenith_deg"].min()), 1), round(float(cs["ghi_w_m2"].max()))
    (63.4, 465)
    """
    import pandas as pd  # here, not at module level: see the module docstring
    import pvlib

    times = _minute_midpoints(date, minutes, tz)
    if start_min:
        times = times + pd.Timedelta(minutes=start_min)
    loc = pvlib.location.Location(latitude, longitude, tz, altitude_m, name)
    sp = loc.get_solarposition(times)
    if np.ndim(linke_turbidity):
        linke_turbidity = pd.Series(np.asarray(linke_turbidity, np.float64), index=times)
    cs = loc.get_clearsky(
        times, model="ineichen", solar_position=sp, linke_turbidity=linke_turbidity
    )
    return {
        "ghi_w_m2": np.clip(cs["ghi"].to_numpy(np.float64), 0.0, None),
        "dni_w_m2": np.clip(cs["dni"].to_numpy(np.float64), 0.0, None),
        "dhi_w_m2": np.clip(cs["dhi"].to_numpy(np.float64), 0.0, None),
        "zenith_deg": sp["apparent_zenith"].to_numpy(np.float64),
        "azimuth_deg": sp["azimuth"].to_numpy(np.float64),
    }


def clearsky_tucson(
    date: str = "2019-07-15",
    minutes: int = 1440,
    linke_turbidity: float = LINKE_TURBIDITY_JULY,
) -> dict[str, np.ndarray]:
    """Clear-sky irradiance and solar geometry at the UAT station, one value per minute.

    Parameters
    ----------
    date : str
        ISO date of minute 0 (local standard midnight, MST).
    minutes : int
        Number of minutes.
    linke_turbidity : float
        Linke turbidity factor [-] passed to pvlib's Ineichen-Perez model (explicit, so the
        monthly climatology file is not read).

    Returns
    -------
    dict of numpy.ndarray
        As :func:`clearsky_site` at the UAT station (32.2297 N, 110.9553 W, 786 m, MST).

    Examples
    --------
    The clear-sky July day at Tucson: about 8.4 kWh/m2, 1027 W/m2 at 12:29 MST:

    >>> from pvcosim.weather.sun import clearsky_tucson
    >>> cs = clearsky_tucson("2019-07-15")
    >>> round(float(cs["ghi_w_m2"].sum()) / 60_000, 2), round(float(cs["ghi_w_m2"].max()))
    (8.38, 1027)
    >>> int(cs["ghi_w_m2"].argmax())
    749
    """
    return clearsky_site(
        date,
        minutes,
        TUCSON_LATITUDE,
        TUCSON_LONGITUDE,
        TUCSON_ALTITUDE_M,
        TUCSON_TZ,
        linke_turbidity,
        name="Tucson UAT",
    )
