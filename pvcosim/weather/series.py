"""What every weather source returns, and the parameters of the cloud model they take.

:class:`Weather` holds one value per minute of every field a run publishes (irradiance, air
temperature, humidity, mains water, the sun's position, the ground temperature);
:class:`CloudParams` the parameters of the passing-cloud model of the synthetic day
(:mod:`pvcosim.weather.synthetic`), whose sub-hourly ones the typical-year days use too
(:mod:`pvcosim.weather.tmy_clouds`). The sources, the cache and the resampling to steps import
this module; it imports none of them.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pvcosim.weather.station import TUCSON_LATITUDE, TUCSON_LONGITUDE, TUCSON_TZ
from pvcosim.weather.sun import solar_geometry
from pvcosim.weather.temperatures import ground_temperature_c

__all__ = ["CloudParams", "Weather"]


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


#: The measured fields: what a weather file gives for every minute.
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
        minute (pvlib's NREL SPA, :func:`pvcosim.weather.sun.solar_geometry`); computed from
        ``latitude``, ``longitude`` and ``date`` when not given.
    t_ground_c : numpy.ndarray, optional
        Undisturbed ground temperature at 2 m [C]
        (:func:`pvcosim.weather.temperatures.ground_temperature_c`, Tucson); computed from
        ``date`` when not given.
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
        import pandas as pd  # here: a process whose weather the cache keeps never imports it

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
