"""The weather at simulation steps of any length, made from the minute weather.

Below a minute the minute values are interpolated between the minutes' midpoints, above it the
step's minutes are averaged, and the sun's position is computed at the middle of each step
(:func:`weather_at_steps`; docs/scenario.md, ``run.step_s``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pvcosim.timebase import check_step_s
from pvcosim.weather.series import _ARRAYS, _GROUND, _SUN, Weather
from pvcosim.weather.station import TUCSON_ALTITUDE_M
from pvcosim.weather.sun import _sun_position

__all__ = ["weather_at_steps"]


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
    of :func:`pvcosim.weather.sun.solar_geometry` (``TUCSON_ALTITUDE_M``) and the same single
    code path, so the zenith is never interpolated and the azimuth never across its 0/360
    wrap. At 60 s the weather's own arrays are returned (for a ``solar_geometry`` weather the
    same numbers, :math:`t_j = \tau_j`).

    *Ground temperature*: the value of the day holding :math:`t_j` (the minute
    :math:`\lfloor t_j / 60 \rfloor`; constant within a day).

    The irradiance closure :math:`GHI = DNI \cos z + DHI` of the minute data holds exactly only
    at 60 s: the components are interpolated or averaged one by one, the zenith is exact.
    A day at 1 s (86,400 steps) takes about 0.5 s, nearly all of it pvlib's solar position.

    Examples
    --------
    Steps of 5 minutes are the means of their minutes; at 60 s the minute values themselves:

    >>> import numpy as np
    >>> from pvcosim.weather.steps import weather_at_steps
    >>> from pvcosim.weather.synthetic import synthetic_tucson_day
    >>> w = synthetic_tucson_day(7)
    >>> at = weather_at_steps(w, 300, np.array([144]))  # 12:00-12:05
    >>> bool(np.isclose(at["ghi_w_m2"][0], w.ghi_w_m2[720:725].mean()))
    True
    >>> at = weather_at_steps(w, 60, np.array([720]))
    >>> bool(at["t_out_c"][0] == w.at(720)["t_out_c"])
    True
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
