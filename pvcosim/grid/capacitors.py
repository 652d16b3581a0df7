"""A voltage rule for a feeder's switched capacitor banks, with its own time delay.

Each bank watches the voltage of its bus (the mean of its phases): it switches on once the
voltage has stayed below ``on_below_pu`` for more than ``delay_s`` seconds while it is off,
and off once it has stayed above ``off_above_pu`` that long while it is on; the timer restarts
whenever the condition lapses and after every switching (the voltage control of a utility's
capacitor controller; OpenDSS's CapControl of ``type=voltage`` does the same with its
``ONsetting``, ``OFFsetting`` and ``Delay``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CAPACITOR_CONTROLS", "capacitor_step"]

#: The values of ``grid.capacitors.control``: "fixed" keeps every bank as the script sets it.
CAPACITOR_CONTROLS = ("fixed", "voltage")


def capacitor_step(
    v_pu: np.ndarray,
    on: np.ndarray,
    timer_s: np.ndarray,
    dt_s: float,
    *,
    on_below_pu: float,
    off_above_pu: float,
    delay_s: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One step of ``dt_s`` seconds of every bank: ``(on, timer_s)`` after it.

    Parameters
    ----------
    v_pu : numpy.ndarray
        Each bank's bus voltage of the step [p.u.].
    on : numpy.ndarray of bool
        Each bank's status before the step.
    timer_s : numpy.ndarray
        How long each bank's switching condition has held before the step [s].
    dt_s : float
        The step [s].
    on_below_pu, off_above_pu : float
        The voltages below which an off bank, and above which an on bank, is switched.
    delay_s : float
        How long the condition must hold [s] (0: in its first step).

    Notes
    -----
    With the condition :math:`c = (\\neg on \\wedge v < v_{on}) \\vee (on \\wedge v > v_{off})`
    the timer is :math:`T' = T + \\mathrm{dt}` where :math:`c` holds and 0 otherwise; the bank
    switches where :math:`c \\wedge T' > \\mathrm{delay}` (or :math:`T' \\ge \\mathrm{dt}` for
    a zero delay) and its timer restarts at 0.
    """
    v = np.asarray(v_pu, dtype=float)
    on = np.asarray(on, dtype=bool)
    cond = np.where(on, v > off_above_pu, v < on_below_pu)
    timer = np.where(cond, np.asarray(timer_s, dtype=float) + dt_s, 0.0)
    switch = cond & (timer > delay_s)
    return on ^ switch, np.where(switch, 0.0, timer)
