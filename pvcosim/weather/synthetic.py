"""The seeded synthetic Tucson day: clear sky, passing clouds and a diurnal air temperature.

:func:`synthetic_tucson_day` makes any day(s) of the year at the UAT station: pvlib clear sky
(Ineichen, the month's Linke turbidity), a seeded two-state Markov cloud model with
minute-scale passing cumulus and cloud enhancement, a two-piece-cosine diurnal air temperature
at the month's normals (:mod:`pvcosim.weather.climate`), relative humidity from the day's dew
point, and the Burch & Christensen mains water temperature. See ``docs/weather_pv.md``
("Synthetic Tucson days").
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import math
from typing import Any

import numpy as np

from pvcosim.rand import entity_rng
from pvcosim.weather.climate import day_climate
from pvcosim.weather.series import CloudParams, Weather
from pvcosim.weather.station import (
    T_DEW_JULY_C,
    T_MAX_JULY_C,
    T_MIN_JULY_C,
    TUCSON_LATITUDE,
    TUCSON_LONGITUDE,
)
from pvcosim.weather.sun import clearsky_tucson
from pvcosim.weather.temperatures import (
    diurnal_temperature_c,
    mains_temperature_c,
    relative_humidity_pct,
)

__all__ = ["synthetic_tucson_day"]

#: Standard deviation [C] and correlation time [min] of the small AR(1) air temperature noise.
T_NOISE_SD_C = 0.15
T_NOISE_TAU_MIN = 30.0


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
        Cloud model parameters, those of a July day (default
        :class:`pvcosim.weather.series.CloudParams()`: the monsoon afternoon); every other
        month scales the cloud formation rate by its cloudiness relative to July
        (:func:`pvcosim.weather.climate.cloud_activity`).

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

    Examples
    --------
    A day's minutes; the irradiance closure ``GHI = DNI cos(z) + DHI`` holds at every minute:

    >>> import numpy as np
    >>> from pvcosim.weather.synthetic import synthetic_tucson_day
    >>> w = synthetic_tucson_day(7, date="2019-07-15")
    >>> len(w), w.source, w.date
    (1440, 'synthetic:seed=7', '2019-07-15')
    >>> cos_z = np.cos(np.radians(w.sun_zenith_deg))
    >>> bool(np.allclose(w.dni_w_m2 * cos_z + w.dhi_w_m2, w.ghi_w_m2, atol=1e-9))
    True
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
