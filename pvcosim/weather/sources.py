"""Minute-resolution weather for the community: a seeded synthetic Tucson day or a measured file.

The paper (section 2.1.3) drives both the buildings and the PV model with 1-minute measurements
from the NREL MIDC / University of Arizona OASIS station in Tucson, AZ, for 2019. Three kinds of
source are provided:

* :func:`synthetic_tucson_day` - pvlib clear sky (Ineichen, fixed Linke turbidity), a seeded
  two-state Markov cloud model with minute-scale passing cumulus and cloud enhancement, a
  two-piece-cosine diurnal air temperature fitted to the NOAA July normals, relative humidity
  from a constant dew point, and the Burch & Christensen mains water temperature.
* :func:`read_midc` - MIDC raw 1-minute files (such as the UAT station's) through pvlib's
  reader, with the gaps filled.
* a day (or days) of a measured typical meteorological year, EPW or TMY3 (the Tucson airport
  EPW is shipped), turned into minutes with the seeded clouds: :mod:`pvcosim.weather.tmy`.

:func:`load_weather` builds any of them from the scenario's ``[weather]`` table, after
:func:`validate_weather_spec` has checked it. Minute ``k`` (``0 .. M-1``) starts at local
standard-time midnight (MST, UTC-7, no daylight saving in Arizona); values are the mean over
``[k, k+1)`` minutes. See ``docs/weather_pv.md`` for the models and their sources.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import logging
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.rand import entity_rng
from pvcosim.timebase import check_step_s

log = logging.getLogger(__name__)

__all__ = [
    "CloudParams",
    "Weather",
    "TUCSON_LATITUDE",
    "TUCSON_LONGITUDE",
    "TUCSON_ALTITUDE_M",
    "TUCSON_TZ",
    "LINKE_TURBIDITY_JULY",
    "clearsky_site",
    "clearsky_tucson",
    "solar_geometry",
    "weather_at_steps",
    "diurnal_temperature_c",
    "relative_humidity_pct",
    "mains_temperature_c",
    "ground_temperature_c",
    "synthetic_tucson_day",
    "read_midc",
    "load_weather",
    "validate_weather_spec",
]

# --- site: NREL MIDC station UAT (University of Arizona OASIS), Tucson AZ -----------------------
TUCSON_LATITUDE = 32.2297  #: [deg N]
TUCSON_LONGITUDE = -110.9553  #: [deg E] (110.9553 W)
TUCSON_ALTITUDE_M = 786.0  #: [m]
TUCSON_TZ = "Etc/GMT+7"  #: MST, UTC-7 all year (Arizona keeps no daylight saving time)

#: Linke turbidity used for the clear sky [-]: pvlib's monthly climatology (Remund et al. 2003,
#: SoDa) gives 3.30 at the UAT site for July; fixed here so nothing depends on the lookup file.
LINKE_TURBIDITY_JULY = 3.3

# --- climate of Tucson (NOAA NCEI U.S. Climate Normals 1991-2020, Tucson Intl AP, USW00023160) --
#: July mean daily maximum air temperature [C] (100.6 F).
T_MAX_JULY_C = 38.1
#: July mean daily minimum air temperature [C] (75.0 F).
T_MIN_JULY_C = 23.9
#: Hour (local standard time) of the daily maximum [h]; the climatological maximum in the
#: desert Southwest falls mid-afternoon, 15:00-16:00 LST.
T_MAX_HOUR = 15.5
#: July mean dew point [C] (about 54 F; monsoon-season moisture). With it the dawn RH is ~47 %
#: and the mid-afternoon RH ~21 %, close to the station's July climatology (roughly 40-50 % at
#: dawn, 20-25 % in the afternoon).
T_DEW_JULY_C = 12.0
#: Annual mean air temperature [C] (about 70.9 F).
T_ANNUAL_MEAN_C = 21.6
#: Difference between the warmest (July) and coldest (December/January) monthly means [C]
#: (about 35 F).
T_MONTHLY_RANGE_C = 19.4
#: Standard deviation [C] and correlation time [min] of the small AR(1) air temperature noise.
T_NOISE_SD_C = 0.15
T_NOISE_TAU_MIN = 30.0


@dataclass(frozen=True)
class CloudParams:
    """Parameters of the stochastic passing-cloud model (defaults: a July monsoon afternoon).

    Two-state (clear / cloudy) Markov chain at the minute scale, after the two-state model
    of Morf (2011): the sun is either unobscured (clear-sky index ~1) or behind a cumulus
    (clear-sky index drawn from a Beta distribution), the low-kc mode of the bimodal 1-minute
    clear-sky-index distribution (Skartveit & Olseth 1992). Convective cumulus form in the late
    morning (monsoon diurnal cycle), so the clear -> cloudy rate ramps up from ``onset_hour``.
    Clear minutes next to a cloud get cloud-enhancement overshoot (Gueymard 2017).

    Attributes
    ----------
    enabled : bool
        False gives a clear-sky day (no draws are skipped: the stream stays the same).
    onset_hour : float
        Local standard time at which cumulus start to form [h].
    ramp_hours : float
        Time for the cloud activity to ramp from 0 to full [h].
    end_hour : float
        Local standard time after which no new cloud forms [h].
    mean_clear_min : float
        Mean dwell time in the clear state at full activity [min] (exponential/geometric).
    mean_cloudy_min : float
        Mean dwell time in the cloudy state [min]: a cumulus of ~1-2 km moving at 5-10 m/s
        shades a point for a few minutes.
    kc_cloudy_mean : float
        Mean clear-sky index (GHI / clear-sky GHI) of a cloudy episode [-].
    kc_cloudy_sd : float
        Standard deviation of the episode clear-sky index [-] (Beta distribution).
    kc_noise_sd : float
        Minute-to-minute fluctuation of the clear-sky index within an episode [-].
    kc_min : float
        Floor of the clear-sky index under cloud [-].
    beam_transmittance : float
        Fraction of the clear-sky DNI that passes a cumulus [-] (optically thick: ~0).
    enhancement_prob : float
        Probability that a clear minute next to a cloudy one shows cloud enhancement [-].
    enhancement_max : float
        Largest enhancement, as a fraction of clear-sky GHI added to the diffuse [-]; drawn
        uniformly in ``[0, enhancement_max]``. Measured 1-minute enhancements rarely exceed
        1.4-1.5 times clear sky.
    kc_max : float
        Hard cap on the clear-sky index [-].
    cooling_c : float
        Air-temperature drop for a sustained full shading of the clear-sky noon GHI [C].
    cooling_tau_min : float
        Time constant of that cloud cooling [min].
    """

    enabled: bool = True
    onset_hour: float = 11.0
    ramp_hours: float = 2.0
    end_hour: float = 19.0
    mean_clear_min: float = 10.0
    mean_cloudy_min: float = 4.0
    kc_cloudy_mean: float = 0.40
    kc_cloudy_sd: float = 0.15
    kc_noise_sd: float = 0.05
    kc_min: float = 0.10
    beam_transmittance: float = 0.03
    enhancement_prob: float = 0.6
    enhancement_max: float = 0.35
    kc_max: float = 1.5
    cooling_c: float = 2.0
    cooling_tau_min: float = 20.0


_CLOUD_FIELDS = {f.name: f for f in fields(CloudParams)}
_PROBABILITIES = ("enhancement_prob",)
_FRACTIONS = ("kc_cloudy_mean", "kc_min", "beam_transmittance")

_ARRAYS = ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c")
#: Solar geometry carried beside the measured fields (the houses' window gains need the sun's
#: position, as EnergyPlus computes it for its own weather file).
_SUN = ("sun_zenith_deg", "sun_azimuth_deg")
#: Undisturbed ground temperature (for the houses' slab), like EnergyPlus's site ground
#: temperatures; constant over a day.
_GROUND = ("t_ground_c",)


@dataclass
class Weather:
    """One value per minute ``k = 0 .. M-1`` from local standard midnight (float64 arrays).

    Attributes
    ----------
    ghi_w_m2, dni_w_m2, dhi_w_m2 : numpy.ndarray
        Global horizontal, direct normal and diffuse horizontal irradiance [W/m2], >= 0.
    t_out_c : numpy.ndarray
        Outdoor dry-bulb air temperature [C].
    rh_pct : numpy.ndarray
        Outdoor relative humidity [%].
    t_mains_c : numpy.ndarray
        Cold (mains) water temperature [C].
    sun_zenith_deg, sun_azimuth_deg : numpy.ndarray, optional
        Apparent solar zenith [deg] and azimuth [deg east of north] at the middle of each
        minute (pvlib's NREL SPA, :func:`solar_geometry`); computed from ``latitude``,
        ``longitude`` and ``date`` when not given.
    t_ground_c : numpy.ndarray, optional
        Undisturbed ground temperature at 2 m [C] (:func:`ground_temperature_c`, Tucson);
        computed from ``date`` when not given.
    source : str
        Where the data came from, e.g. ``"synthetic:seed=7"`` or ``"midc:/path/file.txt"``.
    latitude, longitude : float
        Site [deg N, deg E].
    date : str
        ISO date of minute 0.
    n_filled : int
        Number of values filled by interpolation (measured data; 0 for synthetic).
    tz : str or datetime.tzinfo
        Time zone of the local standard time minute 0 starts at (Tucson: ``Etc/GMT+7``).
    """

    ghi_w_m2: np.ndarray
    dni_w_m2: np.ndarray
    dhi_w_m2: np.ndarray
    t_out_c: np.ndarray
    rh_pct: np.ndarray
    t_mains_c: np.ndarray
    source: str = ""
    latitude: float = TUCSON_LATITUDE
    longitude: float = TUCSON_LONGITUDE
    date: str = ""
    n_filled: int = field(default=0)
    sun_zenith_deg: np.ndarray | None = None
    sun_azimuth_deg: np.ndarray | None = None
    t_ground_c: np.ndarray | None = None
    tz: Any = TUCSON_TZ

    def __post_init__(self) -> None:
        if self.sun_zenith_deg is None or self.sun_azimuth_deg is None:
            if not self.date:
                raise ValueError("Weather needs a date (or sun_zenith_deg and sun_azimuth_deg)")
            sun = solar_geometry(
                self.date, len(self.ghi_w_m2), self.latitude, self.longitude, self.tz
            )
            self.sun_zenith_deg = sun["sun_zenith_deg"]
            self.sun_azimuth_deg = sun["sun_azimuth_deg"]
        if self.t_ground_c is None:
            if not self.date:
                raise ValueError("Weather needs a date (or t_ground_c)")
            n_min = len(self.ghi_w_m2)
            day0 = _dt.date.fromisoformat(self.date)
            days = [day0 + _dt.timedelta(days=d) for d in range((n_min + 1439) // 1440)]
            per_day = np.array([ground_temperature_c(d) for d in days])
            self.t_ground_c = np.repeat(per_day, 1440)[:n_min]
        n = None
        for name in _ARRAYS + _SUN + _GROUND:
            a = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if a.ndim != 1:
                raise ValueError(f"Weather.{name} must be 1-D, got shape {a.shape}")
            if n is None:
                n = a.shape[0]
            elif a.shape[0] != n:
                raise ValueError(f"Weather.{name} has {a.shape[0]} values, expected {n}")
            setattr(self, name, a)

    def __len__(self) -> int:
        return int(self.ghi_w_m2.shape[0])

    def start(self) -> _dt.datetime:
        """Local time of minute 0 (time-zone aware)."""
        import pandas as pd

        return pd.Timestamp(self.date).tz_localize(self.tz).to_pydatetime()

    def at(self, k: int) -> dict[str, float]:
        """Values of minute ``k`` keyed by the glossary names."""
        if not 0 <= k < len(self):
            raise IndexError(f"minute {k} outside 0..{len(self) - 1}")
        return {name: float(getattr(self, name)[k]) for name in _ARRAYS + _SUN + _GROUND}

    def head(self, minutes: int) -> Weather:
        """The first ``minutes`` minutes as a new :class:`Weather`."""
        if minutes > len(self):
            raise ValueError(f"weather holds {len(self)} minutes, {minutes} requested")
        arrays = {name: getattr(self, name)[:minutes].copy() for name in _ARRAYS + _SUN + _GROUND}
        return dataclasses.replace(self, **arrays)


# --- clear sky ----------------------------------------------------------------------------------
def _minute_midpoints(date: str, minutes: int, tz: str):
    import pandas as pd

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
    :func:`weather_at_steps`."""
    import pandas as pd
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
    """
    midpoints_ns = (60 * np.arange(minutes, dtype=np.int64) + 30) * 1_000_000_000
    return _sun_position(date, midpoints_ns, latitude, longitude, tz, altitude_m)


# --- weather at simulation steps of any length ----------------------------------------------------


def weather_at_steps(weather: Weather, step_s: int, data_steps: Any) -> dict[str, np.ndarray]:
    r"""The weather of simulation steps of ``step_s`` seconds, as :meth:`Weather.at` per minute.

    Parameters
    ----------
    weather : Weather
        The run's minute weather; minute ``m`` covers ``[60 m, 60 m + 60)`` s from minute 0
        (local standard midnight of ``weather.date`` in ``weather.tz``).
    step_s : int
        Step length [s], one of :data:`pvcosim.timebase.STEP_S_ALLOWED` (a divisor of 60,
        or a multiple of 60 up to 900).
    data_steps : array_like of int
        Step indices ``j`` into the weather's data; step ``j`` covers
        ``[j step_s, (j + 1) step_s)`` s from minute 0 and must lie inside the weather's span,
        ``0 <= j < 60 M // step_s`` for ``M`` minutes.

    Returns
    -------
    dict of numpy.ndarray
        The fields of :meth:`Weather.at` (``ghi_w_m2``, ``dni_w_m2``, ``dhi_w_m2`` [W/m2],
        ``t_out_c`` [C], ``rh_pct`` [%], ``t_mains_c`` [C], ``sun_zenith_deg``,
        ``sun_azimuth_deg`` [deg], ``t_ground_c`` [C]), float64 arrays of
        ``len(data_steps)``. At ``step_s = 60`` they are the minute arrays indexed by
        ``data_steps``, bit for bit what :meth:`Weather.at` gives.

    Raises
    ------
    ValueError
        If ``step_s`` is not allowed (the message lists the allowed values), if ``data_steps``
        is not 1-D, or if a step other than 60 s is asked of a weather without a ``date``.
    TypeError
        If ``data_steps`` does not hold integers.
    IndexError
        If a step lies outside the weather's span (the message names it and the span).

    Notes
    -----
    Let :math:`\Delta` = ``step_s``, :math:`x_m` a minute value of a measured field
    (irradiance, air, mains and nothing else), and :math:`t_j = (j + \tfrac12)\Delta` the
    midpoint of step :math:`j` [s].

    *Sub-minute steps* (:math:`\Delta < 60`). The minute value is taken as the value at the
    minute's midpoint :math:`\tau_m = 60 m + 30` and interpolated linearly in time,

    .. math::

        x(t_j) = x_m + (x_{m+1} - x_m)\,\frac{t_j - \tau_m}{60},
        \qquad \tau_m \le t_j \le \tau_{m+1},

    held at :math:`x_0` before :math:`\tau_0` and at :math:`x_{M-1}` after
    :math:`\tau_{M-1}`. The steps of minute :math:`m` then average to
    :math:`x_m + c\,(x_{m-1} - 2 x_m + x_{m+1})` with :math:`c = 1/8` for an even number of
    steps per minute (30, 15, 10, ... s; 1/9 at 20 s, 0.12 at 12 s): the minute mean is kept
    up to the curvature of the series.

    *Steps of n minutes* (:math:`\Delta = 60 n`, :math:`n \ge 2`). The mean of the step's
    minutes,

    .. math::

        \bar x_j = \frac1n \sum_{i=0}^{n-1} x_{jn + i}.

    The house FMU holds its inputs constant over a step, so the mean is the held value that
    delivers the step's energy exactly: :math:`\Delta\,\bar x_j = \sum_i 60\,x_{jn+i}`
    (the solar gains of the irradiance, the heat exchanged with the air and the mains water
    over the step); a sample of one minute would instead alias the minute-scale cloud
    transients into the whole step.

    *Sun position*, every :math:`\Delta \ne 60`: apparent zenith and azimuth computed at
    :math:`t_j` with pvlib's NREL SPA at the weather's latitude and longitude, the altitude
    of :func:`solar_geometry` (``TUCSON_ALTITUDE_M``) and the same single code path, so the
    zenith is never interpolated and the azimuth never across its 0/360 wrap. At 60 s the
    weather's own arrays are returned (for a :func:`solar_geometry` weather the same
    numbers, :math:`t_j = \tau_j`).

    *Ground temperature*: the value of the day holding :math:`t_j` (the minute
    :math:`\lfloor t_j / 60 \rfloor`; constant within a day).

    The irradiance closure :math:`GHI = DNI \cos z + DHI` of the minute data holds exactly only
    at 60 s: the components are interpolated or averaged one by one, the zenith is exact.
    A day at 1 s (86,400 steps) takes about 0.5 s, nearly all of it pvlib's solar position.
    """
    step_s = check_step_s(step_s)
    steps = np.asarray(data_steps)
    if steps.ndim != 1:
        raise ValueError(f"data_steps must be 1-D, got shape {steps.shape}")
    if steps.size == 0:
        steps = steps.astype(np.int64)
    elif steps.dtype.kind not in "iu":
        raise TypeError(f"data_steps must hold integers, got dtype {steps.dtype}")
    steps = steps.astype(np.int64, copy=False)
    n_min = len(weather)
    n_steps = 60 * n_min // step_s
    outside = (steps < 0) | (steps >= n_steps)
    if outside.any():
        bad = int(steps[np.argmax(outside)])
        raise IndexError(
            f"data step {bad} outside 0..{n_steps - 1}: the weather's {n_min} minutes hold "
            f"{n_steps} steps of {step_s} s"
        )

    measured = _ARRAYS
    if step_s == 60:
        return {name: getattr(weather, name)[steps] for name in measured + _SUN + _GROUND}
    if not weather.date:
        raise ValueError(f"weather_at_steps at {step_s} s needs the weather's date (for the sun)")

    out: dict[str, np.ndarray] = {}
    # step midpoints t_j = (2 j + 1) step_s / 2, exact in integer nanoseconds
    mid_ns = (2 * steps + 1) * (step_s * 500_000_000)
    if step_s < 60:
        t_mid = (2 * steps + 1) * (0.5 * step_s)
        tau = 60.0 * np.arange(n_min) + 30.0
        for name in measured:
            out[name] = np.interp(t_mid, tau, getattr(weather, name))
    else:
        n = step_s // 60
        minutes = steps[:, None] * n + np.arange(n)
        for name in measured:
            out[name] = getattr(weather, name)[minutes].mean(axis=1)
    out.update(
        _sun_position(
            weather.date,
            mid_ns,
            weather.latitude,
            weather.longitude,
            weather.tz,
            TUCSON_ALTITUDE_M,
        )
    )
    out["t_ground_c"] = weather.t_ground_c[mid_ns // 60_000_000_000]
    return out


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
    """
    import pandas as pd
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


# --- air temperature, humidity, mains water -------------------------------------------------------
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
    """
    from pvcosim.weather.climate import mid_month_value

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


# --- stochastic clouds ----------------------------------------------------------------------------
def _beta_params(mean: float, sd: float) -> tuple[float, float]:
    var = sd * sd
    common = mean * (1.0 - mean) / var - 1.0
    if common <= 0:
        raise ValueError(f"kc_cloudy_sd={sd} too large for kc_cloudy_mean={mean}")
    return mean * common, (1.0 - mean) * common


def _cloud_series(
    rng: np.random.Generator, hour: np.ndarray, p: CloudParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cloudy state, clear-sky index and enhancement per minute.

    Every draw is taken up front, in a fixed order and a fixed number (``M`` of each kind),
    so the stream does not depend on the state sequence or on ``enabled``.
    """
    m = hour.shape[0]
    a, b = _beta_params(p.kc_cloudy_mean, p.kc_cloudy_sd)
    u_trans = rng.random(m)
    kc_episode = rng.beta(a, b, m)
    kc_noise = rng.standard_normal(m)
    u_enh = rng.random(m)
    e_enh = rng.random(m)

    h = np.mod(hour, 24.0)
    if p.ramp_hours > 0:
        activity = np.clip((h - p.onset_hour) / p.ramp_hours, 0.0, 1.0)
    else:
        activity = (h >= p.onset_hour).astype(np.float64)
    activity = np.where(h > p.end_hour, 0.0, activity)
    p_form = activity / max(p.mean_clear_min, 1.0)
    p_clear = 1.0 / max(p.mean_cloudy_min, 1.0)

    cloudy = np.zeros(m, dtype=bool)
    kc = np.ones(m)
    if p.enabled:
        state = False
        base = 1.0
        for k in range(m):
            if state:
                state = u_trans[k] >= p_clear
            else:
                state = u_trans[k] < p_form[k]
                if state:
                    base = kc_episode[k]
            cloudy[k] = state
            if state:
                kc[k] = base + p.kc_noise_sd * kc_noise[k]
        kc = np.where(cloudy, np.clip(kc, p.kc_min, 1.0), 1.0)

    # clear minutes bordering a cloudy one: cloud-edge enhancement of the diffuse
    edge = np.zeros(m, dtype=bool)
    edge[1:] |= cloudy[:-1]
    edge[:-1] |= cloudy[1:]
    edge &= ~cloudy
    enh = np.where(edge & (u_enh < p.enhancement_prob), p.enhancement_max * e_enh, 0.0)
    return cloudy, kc, enh


def synthetic_tucson_day(
    seed: int,
    date: str = "2019-07-15",
    minutes: int = 1440,
    cloud: CloudParams | None = None,
) -> Weather:
    """Seeded synthetic 1-minute weather for Tucson, AZ (UA OASIS / MIDC UAT site), any day(s).

    Parameters
    ----------
    seed : int
        Scenario seed; day ``d`` of the span (0, 1, ...) draws from
        ``entity_rng(seed, d, "clouds")``.
    date : str
        ISO date of minute 0 (local standard midnight, MST).
    minutes : int
        Number of minutes ``M``; whole days are made and the span cut to ``M``, so a longer
        run from the same date repeats a shorter one's minutes exactly.
    cloud : CloudParams, optional
        Cloud model parameters, those of a July day (default :class:`CloudParams()`: the
        monsoon afternoon); every other month scales the cloud formation rate by its
        cloudiness relative to July (:func:`pvcosim.weather.climate.cloud_activity`).

    Returns
    -------
    Weather
        ``source = "synthetic:seed=<seed>"``.

    Notes
    -----
    Each day ``d`` takes its climate from :func:`pvcosim.weather.climate.day_climate`: the mean
    daily maximum and minimum air temperature, the dew point, the Linke turbidity of the clear
    sky and the cloud activity of its day of the year (on 15 July exactly the July normals that
    the July day always used). Irradiance: GHI = kc * GHI_clear. Under cloud the beam is cut
    to ``beam_transmittance * DNI_clear`` and the rest of the GHI is diffuse; at a cloud edge
    the beam is unobstructed and the diffuse is raised by ``enh * GHI_clear`` (cloud
    enhancement), capped so that kc <= ``kc_max``. DHI is always GHI - DNI cos(z), so the
    closure holds exactly. Air temperature: two-piece cosine between the day's minimum (at
    sunrise) and maximum (15:30 LST), minus a cloud cooling (first-order filter of the shaded
    fraction of the clear-sky noon GHI), plus AR(1) noise; the filter and the noise carry over
    midnight, the cosine is each day's own (a step at midnight of at most the change of the
    normals from one day to the next, at most 0.23 C in May-June). RH from the day's dew
    point; mains water temperature by day of the year. There is no day-to-day (synoptic)
    variability of the temperature beyond the seasonal normals: a measured file gives that.
    """
    if minutes <= 0:
        raise ValueError(f"minutes must be positive, got {minutes}")
    day0 = _dt.date.fromisoformat(date)
    p = cloud if cloud is not None else CloudParams()
    n_days = -(-minutes // 1440)
    parts: list[dict[str, np.ndarray]] = []
    state = {"cool": 0.0, "ar": None}
    for d in range(n_days):
        parts.append(_synthetic_day(seed, d, day0 + _dt.timedelta(days=d), p, state))
    cut = slice(0, minutes)
    arrays = {k: np.concatenate([part[k] for part in parts])[cut] for k in parts[0]}
    return Weather(
        ghi_w_m2=arrays["ghi_w_m2"],
        dni_w_m2=arrays["dni_w_m2"],
        dhi_w_m2=arrays["dhi_w_m2"],
        t_out_c=arrays["t_out_c"],
        rh_pct=arrays["rh_pct"],
        t_mains_c=arrays["t_mains_c"],
        source=f"synthetic:seed={seed}",
        latitude=TUCSON_LATITUDE,
        longitude=TUCSON_LONGITUDE,
        date=day0.isoformat(),
        sun_zenith_deg=arrays["sun_zenith_deg"],
        sun_azimuth_deg=arrays["sun_azimuth_deg"],
    )


def _synthetic_day(
    seed: int, d: int, date: _dt.date, p: CloudParams, state: dict[str, Any]
) -> dict[str, np.ndarray]:
    """The 1440 minutes of day ``d`` of a synthetic span (``state`` carries the cloud cooling
    and the temperature noise over midnight)."""
    from pvcosim.weather.climate import day_climate

    minutes = 1440
    cl = day_climate(date, T_MAX_JULY_C, T_MIN_JULY_C, T_DEW_JULY_C)
    if cl.cloud_activity != 1.0:
        p = dataclasses.replace(p, mean_clear_min=p.mean_clear_min / cl.cloud_activity)
    rng = entity_rng(seed, d, "clouds")

    cs = clearsky_tucson(date.isoformat(), minutes, cl.linke_turbidity)
    ghi_cs, dni_cs, dhi_cs = cs["ghi_w_m2"], cs["dni_w_m2"], cs["dhi_w_m2"]
    beam_cs = np.clip(ghi_cs - dhi_cs, 0.0, None)  # = dni_cs * cosz

    hour = (np.arange(minutes) + 0.5) / 60.0
    cloudy, kc, enh = _cloud_series(rng, hour, p)
    noise = rng.standard_normal(minutes)

    # irradiance
    dni = np.where(cloudy, p.beam_transmittance * dni_cs, dni_cs)
    beam_h = np.where(cloudy, p.beam_transmittance * beam_cs, beam_cs)
    ghi_target = np.where(cloudy, kc * ghi_cs, np.minimum((1.0 + enh), p.kc_max) * ghi_cs)
    dhi = np.clip(ghi_target - beam_h, 0.0, None)
    ghi = beam_h + dhi

    # air temperature
    day_sunup = np.flatnonzero((ghi_cs > 0) & (hour < 12.0))
    t_min_hour = hour[day_sunup[0]] if day_sunup.size else 5.5
    t_out = diurnal_temperature_c(hour, cl.t_min_c, cl.t_max_c, t_min_hour=t_min_hour)
    shade = np.clip(ghi_cs - ghi, 0.0, None) / max(float(ghi_cs.max()), 1.0)
    alpha = 1.0 - math.exp(-1.0 / max(p.cooling_tau_min, 1e-9))
    phi = math.exp(-1.0 / T_NOISE_TAU_MIN)
    cool = np.empty(minutes)
    ar = np.empty(minutes)
    c_state = state["cool"]
    innov = T_NOISE_SD_C * math.sqrt(1.0 - phi * phi)
    for k in range(minutes):
        c_state += alpha * (shade[k] - c_state)
        cool[k] = c_state
        if state["ar"] is None:  # the span's first minute: the stationary distribution
            a_state = noise[0] * T_NOISE_SD_C
        else:
            a_state = phi * state["ar"] + innov * noise[k]
        state["ar"] = a_state
        ar[k] = a_state
    state["cool"] = c_state
    t_out = t_out - p.cooling_c * cool + ar

    return {
        "ghi_w_m2": ghi,
        "dni_w_m2": dni,
        "dhi_w_m2": dhi,
        "t_out_c": t_out,
        "rh_pct": relative_humidity_pct(t_out, cl.t_dew_c),
        "t_mains_c": np.full(minutes, mains_temperature_c(date)),
        "sun_zenith_deg": cs["zenith_deg"],
        "sun_azimuth_deg": cs["azimuth_deg"],
    }


# --- MIDC reader ----------------------------------------------------------------------------------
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
    import pandas as pd
    import pvlib

    from pvcosim.userfiles import WEATHER_LIMIT_BYTES, check_regular

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"MIDC file not found: {path}")
    check_regular(path, WEATHER_LIMIT_BYTES, "a weather file")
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
    try:
        df = pvlib.iotools.read_midc(path, raw_data=True)
    except (ValueError, KeyError, TypeError, OverflowError) as exc:
        raise ValueError(f"{path}: cannot read as a MIDC raw-data file: {exc}") from exc
    if df.empty:
        raise ValueError(f"{path}: no data rows")
    df.columns = [str(c).strip() for c in df.columns]
    hhmm = df["MST"].to_numpy(np.int64)
    hh, mm = hhmm // 100, hhmm % 100
    if np.any(mm >= 60) or np.any(hh >= 24) or np.any(hhmm < 0):
        bad = hhmm[(mm >= 60) | (hh >= 24) | (hhmm < 0)][0]
        raise ValueError(f"{path}: column 'MST' has an invalid HHMM time {bad}")
    # pvlib stamps every row in local standard time from Year, DOY and the HHMM column
    stamps = df.index
    midnight0 = stamps.min().normalize()
    k = ((stamps - midnight0) // pd.Timedelta(minutes=1)).to_numpy(np.int64)
    n_min = int(k.max()) + 1
    if np.unique(k).size != k.size:
        raise ValueError(f"{path}: duplicate time stamps")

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


# --- scenario [weather] table ---------------------------------------------------------------------
_SOURCES = ("synthetic", "midc", "epw", "tmy3", "psm3")
#: Sources read from a typical-meteorological-year file (pvcosim.weather.tmy).
_TMY_SOURCES = ("epw", "tmy3", "psm3")
_KEYS = {
    "synthetic": {"source", "date", "cloud", "base_dir"},
    "midc": {"source", "path", "base_dir"},
    "epw": {"source", "path", "date", "cloud", "base_dir"},
    "tmy3": {"source", "path", "date", "cloud", "base_dir"},
    "psm3": {"source", "path", "date", "cloud", "base_dir"},
}
#: Day of the typical year used when a typical-year source gives no ``weather.date``.
TMY_DEFAULT_DATE = "07-15"


def _resolve(spec: dict[str, Any]) -> Path:
    p = Path(str(spec["path"])).expanduser()
    if not p.is_absolute() and spec.get("base_dir") is not None:
        p = Path(str(spec["base_dir"])) / p
    return p


def _tmy_path(spec: dict[str, Any]) -> Path:
    """The typical-year file of a spec: ``path`` resolved, or the shipped Tucson EPW."""
    from pvcosim.weather import tmy

    if "path" not in spec:
        return tmy.default_path()
    return _resolve(spec)


def validate_weather_spec(spec: dict, minutes: int | None = None) -> list[str]:
    """Every problem of a scenario ``[weather]`` table, each message naming its key.

    Parameters
    ----------
    spec : dict
        ``{"source": "synthetic", "date": "2019-07-15", "cloud": {...}}``,
        ``{"source": "midc", "path": "data/x.txt"}`` or
        ``{"source": "epw", "date": "07-15", "path": "x.epw", "cloud": {...}}`` (``"tmy3"``
        likewise); the caller may add ``base_dir`` against which a relative ``path`` is
        resolved.
    minutes : int, optional
        Minutes the run needs from minute 0 (``run.start_minute + run.minutes``). Given, a
        typical-year day is checked to leave that many minutes before 31 December 24:00.

    Returns
    -------
    list of str
        Empty when the table is valid, e.g. ``["weather.path: file not found: /x/y.txt"]``.
        A typical-year file is read (and cached) to check it.
    """
    if not isinstance(spec, dict):
        return [f"weather: must be a table, got {type(spec).__name__}"]
    problems: list[str] = []
    source = spec.get("source")
    if source is None:
        problems.append(f"weather.source: missing (one of {list(_SOURCES)})")
        allowed = set().union(*_KEYS.values())
    elif not isinstance(source, str) or source not in _SOURCES:
        problems.append(f"weather.source: unknown source {source!r} (one of {list(_SOURCES)})")
        allowed = set().union(*_KEYS.values())
    else:
        allowed = _KEYS[source]
    for key in sorted(set(spec) - allowed, key=str):
        why = f" for source {source!r}" if source in _SOURCES else ""
        problems.append(f"weather.{key}: unknown key{why}")

    tmy_source = source in _TMY_SOURCES
    tmy_day = None
    if "date" in spec and tmy_source:
        from pvcosim.weather import tmy

        try:
            tmy_day = tmy.parse_tmy_date(spec["date"])
        except ValueError as exc:
            problems.append(f"weather.date: {exc}")
    elif "date" in spec:
        d = spec["date"]
        if isinstance(d, _dt.datetime) or not isinstance(d, (str, _dt.date)):
            problems.append(f"weather.date: must be an ISO date YYYY-MM-DD, got {d!r}")
        elif isinstance(d, str):
            try:
                _dt.date.fromisoformat(d)
            except ValueError:
                problems.append(f"weather.date: bad date {d!r} (expected YYYY-MM-DD)")
    elif tmy_source:
        from pvcosim.weather import tmy

        tmy_day = tmy.parse_tmy_date(TMY_DEFAULT_DATE)

    if "cloud" in spec:
        problems.extend(_validate_cloud(spec["cloud"], source))

    if source == "midc":
        if "path" not in spec:
            problems.append("weather.path: missing (the MIDC file to read)")
        elif not isinstance(spec["path"], (str, Path)) or str(spec["path"]) == "":
            problems.append(f"weather.path: must be a file path string, got {spec['path']!r}")
        else:
            problems.extend(_file_problems(_resolve(spec)))
    elif tmy_source:
        file_problems, year = _validate_tmy_file(spec, source)
        problems.extend(file_problems)
        if tmy_day is not None and year is not None:
            problems.extend(_validate_tmy_span(year, tmy_day, minutes))
    if "base_dir" in spec and not isinstance(spec["base_dir"], (str, Path)):
        problems.append(f"weather.base_dir: must be a directory path, got {spec['base_dir']!r}")

    return problems


def _file_problems(p: Path) -> list[str]:
    """``weather.path`` must be a regular file of at most a year of minutes
    (:data:`pvcosim.userfiles.WEATHER_LIMIT_BYTES`), checked before it is read."""
    from pvcosim.userfiles import WEATHER_LIMIT_BYTES, UserFileError, check_regular

    try:
        check_regular(p, WEATHER_LIMIT_BYTES, "a weather file")
    except FileNotFoundError:
        return [f"weather.path: file not found: {p}"]
    except UserFileError as exc:
        return [f"weather.path: {exc}"]
    except OSError as exc:
        return [f"weather.path: {p}: cannot read: {exc.strerror or exc}"]
    return []


def _validate_tmy_span(year: Any, tmy_day: tuple[int, int], minutes: int | None) -> list[str]:
    """The run's minutes from ``weather.date`` must lie in the file's days (all 365, or the
    days of an excerpt)."""
    from pvcosim.weather import tmy

    day = f"{tmy_day[0]:02d}-{tmy_day[1]:02d}"
    left = tmy.span_minutes_left(year, *tmy_day)
    if left <= 0:
        return [f"weather.date: {day} is not in {year.path} (it holds {year.days_label()})"]
    if isinstance(minutes, int) and not isinstance(minutes, bool) and minutes > left:
        if year.full_year:
            end = "31 December 24:00 of the typical year"
        else:
            end = f"{year.days_label()[-5:]} 24:00, the end of the excerpt {year.path}"
        return [
            f"weather.date: {day} leaves {left} minutes (to {end}), the run needs {minutes} "
            "(run.start_minute + run.minutes); choose an earlier weather.date or fewer "
            "run.minutes"
        ]
    return []


def _validate_tmy_file(spec: dict[str, Any], source: str) -> tuple[list[str], Any]:
    """Problems of a typical-year source's file, and the file read (None if it cannot be)."""
    from pvcosim.weather import tmy

    if "path" not in spec:
        if source in ("tmy3", "psm3"):
            return [
                f"weather.path: missing (the {source.upper()} file to read; none is shipped: "
                'the shipped Tucson typical year is the EPW file, source = "epw")'
            ], None
    elif not isinstance(spec["path"], (str, Path)) or str(spec["path"]) == "":
        return [f"weather.path: must be a file path string, got {spec['path']!r}"], None
    if "base_dir" in spec and not isinstance(spec["base_dir"], (str, Path)):
        return [], None  # reported on its own key
    p = _tmy_path(spec)
    bad = _file_problems(p)
    if bad:
        return bad, None
    try:
        return [], tmy.read_typical_year(p, source)
    except tmy.TypicalYearError as exc:
        return [f"weather.path: {exc}"], None


def _validate_cloud(cloud: Any, source: Any = "synthetic") -> list[str]:
    if not isinstance(cloud, dict):
        return [f"weather.cloud: must be a table, got {type(cloud).__name__}"]
    problems = []
    tmy_source = source in _TMY_SOURCES
    not_applicable: tuple[str, ...] = ()
    if tmy_source:
        from pvcosim.weather.tmy import CLOUD_KEYS_NOT_APPLICABLE as not_applicable
    for key, val in cloud.items():
        where = f"weather.cloud.{key}"
        f = _CLOUD_FIELDS.get(key)
        if f is None:
            problems.append(f"{where}: unknown cloud parameter (known: {sorted(_CLOUD_FIELDS)})")
            continue
        if key in not_applicable:
            problems.append(
                f"{where}: does not apply to source {source!r} (the file's hours say when and "
                "how cloudy it is, and its temperature already carries the clouds)"
            )
            continue
        if key == "enabled":
            if not isinstance(val, bool):
                problems.append(f"{where}: must be true or false, got {val!r}")
            continue
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            problems.append(f"{where}: must be a number, got {val!r}")
            continue
        if val < 0:
            problems.append(f"{where}: must be >= 0, got {val}")
        elif key in _PROBABILITIES and val > 1:
            problems.append(f"{where}: is a probability, must be <= 1, got {val}")
        elif key in _FRACTIONS and val > 1:
            problems.append(f"{where}: must be <= 1, got {val}")
        elif key == "kc_max" and val < 1:
            problems.append(f"{where}: must be >= 1, got {val}")
        elif key in ("mean_clear_min", "mean_cloudy_min") and val < 1:
            problems.append(f"{where}: mean dwell time must be >= 1 minute, got {val}")
    if not problems and not tmy_source:
        merged = dataclasses.replace(CloudParams(), **cloud)
        m, s = merged.kc_cloudy_mean, merged.kc_cloudy_sd
        if not (0 < m < 1) or s <= 0 or s * s >= m * (1 - m):
            problems.append(
                f"weather.cloud.kc_cloudy_sd: needs 0 < kc_cloudy_mean < 1 and "
                f"0 < kc_cloudy_sd < sqrt(mean*(1-mean)), got mean={m}, sd={s}"
            )
    return problems


def start_date(spec: dict) -> str | None:
    """ISO date of minute 0 of a valid ``[weather]`` table, without building the weather
    (None for a measured MIDC file: its first stamp tells)."""
    source = spec.get("source")
    if source == "synthetic":
        d = spec.get("date", "2019-07-15")
        return d.isoformat() if isinstance(d, _dt.date) else str(d)
    if source in _TMY_SOURCES:
        from pvcosim.weather import tmy

        month, day = tmy.parse_tmy_date(spec.get("date", TMY_DEFAULT_DATE))
        return f"{tmy.TMY_YEAR}-{month:02d}-{day:02d}"
    return None


def load_weather(spec: dict, seed: int, minutes: int) -> Weather:
    """Build the run's weather from the scenario's ``[weather]`` table.

    Parameters
    ----------
    spec : dict
        The ``[weather]`` table (see :func:`validate_weather_spec`), plus ``base_dir``.
    seed : int
        Scenario seed (synthetic clouds; sub-hourly clouds of a typical-year day).
    minutes : int
        Number of minutes ``M`` of the run; a measured file must hold at least that many and
        is cut to ``M``; a typical-year day must leave that many before 31 December 24:00.

    Raises
    ------
    ValueError
        Listing every problem of the table, or if a file is too short.

    Notes
    -----
    Built once and kept: a later call with the same table, seed, minutes, file contents and
    code reads what the first one built (:mod:`pvcosim.weather.cache`).
    """
    problems = validate_weather_spec(spec, minutes)
    if problems:
        raise ValueError("invalid [weather] table:\n  " + "\n  ".join(problems))
    from pvcosim.weather import cache

    source = spec["source"]
    files = [] if source == "synthetic" else \
        [_tmy_path(spec) if source in _TMY_SOURCES else _resolve(spec)]  # fmt: skip
    return cache.cached(lambda: _build_weather(spec, seed, minutes), spec, seed, minutes, files)


def _build_weather(spec: dict, seed: int, minutes: int) -> Weather:
    """:func:`load_weather` of a checked ``spec``, built (no cache)."""
    if spec["source"] == "synthetic":
        date = spec.get("date", "2019-07-15")
        if isinstance(date, _dt.date):
            date = date.isoformat()
        cloud = dataclasses.replace(CloudParams(), **spec.get("cloud", {}))
        return synthetic_tucson_day(seed, date=date, minutes=minutes, cloud=cloud)
    if spec["source"] in _TMY_SOURCES:
        from pvcosim.weather import tmy

        year = tmy.read_typical_year(_tmy_path(spec), spec["source"])
        cloud = dataclasses.replace(CloudParams(), **spec.get("cloud", {}))
        date = spec.get("date", TMY_DEFAULT_DATE)
        return tmy.typical_year_weather(year, date, minutes, seed, cloud)
    w = read_midc(_resolve(spec))
    if len(w) < minutes:
        raise ValueError(
            f"weather.path: {w.source[5:]} holds {len(w)} minutes, the run needs {minutes}"
        )
    return w.head(minutes) if len(w) > minutes else w
