"""Hourly typical-year irradiance turned into minutes, every hour's energy kept.

The irradiance of a typical-year row is the energy of the hour ending at its stamp. DNI and DHI
are interpolated to the minutes by their clear-sky index: the hourly index against the hour
mean of the minute clear sky, interpolated by a mean-preserving linear spline, times the
minute clear sky (:func:`_smooth`); GHI is their closure sum ``DNI cos(z) + DHI``, the file's
closure residual given to the diffuse, so GHI and DNI keep every hour's mean
(:func:`smooth_components`). See ``docs/weather_pv.md`` ("Typical-year days").
"""

from __future__ import annotations

import numpy as np

__all__ = ["CLEAR_NODE_MIN_W_M2", "smooth_components"]

#: Hours whose mean clear-sky GHI (DNI) is below this do not set an interpolation node of the
#: clear-sky index; they take the index of the nearest hour that does [W/m2].
CLEAR_NODE_MIN_W_M2 = 20.0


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
    from scipy.linalg import solve_banded  # here: slow to import, needed for a TMY day only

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


def smooth_components(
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
