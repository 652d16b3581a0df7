"""HVAC cycling rate against run-time fraction: the thermostat model of the paper's eq (1).

Henderson et al. (paper ref [22]) describe the cycling rate of a single-stage unit as

    N = 4 Nmax X (1 - X)                                         (1)

with N the duty cycles per hour, X the run-time fraction and Nmax the peak rate at X = 0.5,
which follows from the unit's capacity, the thermostat deadband and the thermal capacitance,
Nmax = Cap / (8 TDB C) (eq 2). These functions measure N and X from simulated on/off series
and fit Nmax, as the paper's Figure 3 does.
"""

from __future__ import annotations

import numpy as np


def hourly_cycles_and_runtime(on: np.ndarray, minutes_per_hour: int = 60):
    """Cycles started and run-time fraction per unit and hour.

    Parameters
    ----------
    on : numpy.ndarray of bool, shape (units, minutes)
        Status every minute; ``minutes`` a multiple of ``minutes_per_hour``. The unit is taken
        as off before the first minute.

    Returns
    -------
    n_cycles : numpy.ndarray, shape (units, hours)
        Off-to-on switchings in each hour [1/h].
    x : numpy.ndarray, shape (units, hours)
        Run-time fraction of each hour [-].

    Examples
    --------
    A unit on 5 min of every 10 for an hour, then 3 of every 15:

    >>> import numpy as np
    >>> from pvcosim.houses.cycling import hourly_cycles_and_runtime
    >>> on = np.r_[np.tile([1] * 5 + [0] * 5, 6), np.tile([1] * 3 + [0] * 12, 4)].astype(bool)
    >>> n_cycles, x = hourly_cycles_and_runtime(on[np.newaxis, :])
    >>> n_cycles.tolist(), x.tolist()
    ([[6.0, 4.0]], [[0.5, 0.2]])
    """
    on = np.asarray(on, dtype=bool)
    units, minutes = on.shape
    hours = minutes // minutes_per_hour
    on = on[:, : hours * minutes_per_hour]
    prev = np.concatenate([np.zeros((units, 1), dtype=bool), on[:, :-1]], axis=1)
    starts = (on & ~prev).reshape(units, hours, minutes_per_hour).sum(axis=2)
    x = on.reshape(units, hours, minutes_per_hour).mean(axis=2)
    return starts.astype(float), x


def fit_nmax(n_cycles: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Least-squares Nmax of eq (1) per unit (rows) over its hours (columns) [1/h].

    Notes
    -----
    With :math:`g = 4X(1-X)`, minimising :math:`\\sum (N - N_{max} g)^2` gives
    :math:`N_{max} = \\sum N g / \\sum g^2`.

    Examples
    --------
    The two hours of :func:`hourly_cycles_and_runtime`'s example: 6 cycles at X = 0.5, 4 at
    X = 0.2 (eq 1 with Nmax = 6 would give 3.84):

    >>> import numpy as np
    >>> from pvcosim.houses.cycling import fit_nmax
    >>> [round(v, 3) for v in fit_nmax(np.array([[6.0, 4.0]]), np.array([[0.5, 0.2]])).tolist()]
    [6.073]
    """
    g = 4.0 * np.asarray(x) * (1.0 - np.asarray(x))
    den = (g * g).sum(axis=-1)
    return np.where(
        den > 0, (np.asarray(n_cycles) * g).sum(axis=-1) / np.where(den > 0, den, 1), np.nan
    )
