"""Sub-hourly cloud passages in the partly cloudy hours of a typical-year day.

An hour whose beam index (DNI over the hour mean of the clear-sky DNI) says the sky was partly
cloudy gets a seeded two-state (sun / shade) pattern with exactly the hour's shaded fraction
(:func:`cover_fraction`), its shaded minutes where a smooth latent Gaussian field is highest;
the shade and sun levels are fitted so that the hour's GHI and DNI means are kept
(:func:`cloud_pattern`). See ``docs/weather_pv.md`` ("Typical-year days").
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from pvcosim.rand import entity_rng
from pvcosim.weather.series import CloudParams

__all__ = [
    "KB_CLEAR",
    "KB_OVERCAST",
    "GHI_CLEAR_CLOUDS_MIN_W_M2",
    "KB_SUN_MAX",
    "CLOUD_KEYS_NOT_APPLICABLE",
    "cover_fraction",
    "cloud_draws",
    "cloud_pattern",
]

#: An hour whose beam index (DNI over the hour mean of clear-sky DNI) is at least this is taken
#: as cloudless: it stays smooth [-].
KB_CLEAR = 0.90
#: An hour whose beam index is at most this is taken as overcast: it stays smooth [-].
KB_OVERCAST = 0.05
#: Hours whose mean clear-sky GHI is below this get no cloud passages (low sun: the hour's
#: index says little about the sky) [W/m2].
GHI_CLEAR_CLOUDS_MIN_W_M2 = 50.0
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


def cover_fraction(kb: np.ndarray, beam_transmittance: float) -> np.ndarray:
    """Fraction of an hour the sun is behind a cloud, from the hour's beam index ``kb`` [-].

    Sunny minutes carry the clear-sky beam, shaded ones ``beam_transmittance`` of it, so an
    hour of beam index ``kb`` is shaded for ``(1 - kb) / (1 - beam_transmittance)`` of it.
    ``kb >= KB_CLEAR`` gives 0 (cloudless), ``kb <= KB_OVERCAST`` gives 1 (overcast).

    Examples
    --------
    A clear hour, a half-beam hour, an overcast hour (beam transmittance 0.03):

    >>> import numpy as np
    >>> from pvcosim.weather.tmy_clouds import cover_fraction
    >>> cover_fraction(np.array([0.95, 0.5, 0.02]), 0.03).round(3).tolist()
    [0.0, 0.515, 1.0]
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


#: The draws of one day, in the order they are taken from the stream (1440 each).
_DRAWS = ("white", "episode", "noise", "u_enh", "e_enh")


def _draw_day(rng: np.random.Generator) -> dict[str, np.ndarray]:
    """One day of draws: latent-field white noise, episode levels and minute noise (standard
    normal), enhancement coin and size (uniform)."""
    out = {}
    for name in _DRAWS:
        out[name] = rng.standard_normal(1440) if name in _DRAWS[:3] else rng.random(1440)
    return out


def cloud_draws(seed: int, n_days: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The seeded draws of a span of ``n_days`` days, in day blocks.

    Every draw comes from ``entity_rng(seed, 0, "clouds")``: one day of latent-field noise
    first (``pre``, the field's history before minute 0), then per day 1440 of each of
    :data:`_DRAWS`, so a longer span starting on the same day repeats a shorter one's draws.
    Returns ``pre`` and the draws of the span, ``1440 * n_days`` of each name.
    """
    rng = entity_rng(seed, 0, "clouds")
    pre = rng.standard_normal(1440)
    days = [_draw_day(rng) for _ in range(n_days)]
    return pre, {name: np.concatenate([d[name] for d in days]) for name in _DRAWS}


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


def cloud_pattern(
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

    ``ghi``, ``dni``, the clear sky ``ghi_cs``, ``dni_cs`` and ``cosz`` are minute arrays of
    whole hours, ``ghi_h``, ``dni_h`` the file's hourly means [W/m2]; ``pre`` and ``draws``
    come from :func:`cloud_draws`. Returns the new GHI and DNI and counts: ``cloudy_hours``
    (hours given a pattern), ``ghi_scaled`` (hours whose shade level hit a bound, so the hour
    was scaled down, or filled up to ``kc_max`` times the clear sky, to its mean),
    ``dni_short`` (hours whose DNI could not reach the file's mean without a minute's beam
    exceeding its global).
    """
    m = ghi.shape[0]
    z = _latent_field(p, pre, draws["white"], m)
    shaded, eligible = _shaded_minutes(z, ghi_cs, dni_cs, dni_h, p)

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
        g, scaled = _hour_ghi(ghi_cs[sl], s, enh[sl], dev[sl], ghi_h[h], p)
        b, short = _hour_dni(dni_cs[sl], s, g, cosz[sl], dni_h[h], p)
        stats["ghi_scaled"] += scaled
        stats["dni_short"] += short
        ghi[sl], dni[sl] = g, b
    return ghi, dni, stats


def _latent_field(p: CloudParams, pre: np.ndarray, white: np.ndarray, m: int) -> np.ndarray:
    """The latent cloud field of ``m`` minutes: white noise through a causal Gaussian FIR
    filter of width :func:`_latent_sigma_min` (unit variance), ``pre`` its history."""
    sigma = _latent_sigma_min(p)
    half = min(int(math.ceil(4.0 * sigma)), 719)
    w = np.exp(-0.5 * ((np.arange(2 * half + 1) - half) / sigma) ** 2)
    w /= math.sqrt(float(np.sum(w * w)))
    noise = np.concatenate([pre[pre.size - 2 * half :], white])
    return np.convolve(noise, w, mode="valid")[:m]


def _shaded_minutes(
    z: np.ndarray, ghi_cs: np.ndarray, dni_cs: np.ndarray, dni_h: np.ndarray, p: CloudParams
) -> tuple[np.ndarray, np.ndarray]:
    """The shaded minutes (those of each partly cloudy hour where the latent field ``z`` is
    highest, as many as the hour's cover fraction says) and the hours given a pattern."""
    m = z.shape[0]
    n_h = m // 60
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
    return shaded, eligible


def _hour_ghi(
    g_cs: np.ndarray,
    s: np.ndarray,
    enh: np.ndarray,
    dev: np.ndarray,
    ghi_mean: float,
    p: CloudParams,
) -> tuple[np.ndarray, bool]:
    """The GHI of the 60 minutes of a partly cloudy hour (``s``: shaded), its mean
    ``ghi_mean`` kept, and whether the shade level hit a bound (the hour then scaled)."""
    # GHI: sunny minutes at the clear sky (plus enhancement), shaded ones at kappa + dev
    g_sun = g_cs * np.minimum(1.0 + enh, p.kc_max)
    # shade level kappa: the shaded minutes carry what the sunny ones leave of the hour's
    # energy (a few fixed-point steps for the minutes clipped to [kc_min, 1])
    need = 60.0 * ghi_mean - float(np.sum(g_sun[~s]))
    cs_shade = max(float(np.sum(g_cs[s])), 1e-9)
    d = dev[s]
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
    if abs(tot - 60.0 * ghi_mean) > 1e-6 * max(tot, 1.0):
        # the shade level hit kc_min or 1: scale down, or fill up to kc_max x clear sky
        g = _fill_to(g, p.kc_max * g_cs, 60.0 * ghi_mean)
        if abs(float(np.sum(g)) - 60.0 * ghi_mean) > 1e-6 * max(tot, 1.0):
            g = g * (60.0 * ghi_mean / max(float(np.sum(g)), 1e-9))
        return g, True
    return g, False


def _hour_dni(
    b_cs: np.ndarray,
    s: np.ndarray,
    g: np.ndarray,
    cz: np.ndarray,
    dni_mean: float,
    p: CloudParams,
) -> tuple[np.ndarray, bool]:
    """The DNI of the 60 minutes of a partly cloudy hour (``s``: shaded; ``g`` its GHI,
    ``cz`` the cosine of the zenith), its mean ``dni_mean`` kept if it can be, and whether it
    fell short."""
    # DNI: shaded minutes at beam_transmittance of the clear sky, sunny ones fitted; no
    # minute's beam above its global (DHI >= 0) nor above KB_SUN_MAX x clear sky
    target = 60.0 * dni_mean
    b_shade = p.beam_transmittance * b_cs
    sun_sum = float(np.sum(b_cs[~s]))
    kb_sun = max((target - float(np.sum(b_shade[s]))) / max(sun_sum, 1e-9), 0.0)
    cap = np.where(cz > 0, np.divide(g, cz, out=np.zeros(60), where=cz > 0), 0.0)
    cap = np.minimum(cap, KB_SUN_MAX * b_cs)
    b = np.minimum(np.where(s, b_shade, kb_sun * b_cs), cap)
    b = _fill_to(b, cap, target)
    return b, bool(abs(float(np.sum(b)) - target) > 1e-6 * max(target, 1.0))
