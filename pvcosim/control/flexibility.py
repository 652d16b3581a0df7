"""The paper's four groups of controllable units and the community's flexibility (section 3).

Each step every HVAC and DHW unit falls in exactly one group:

1. ``LOCKOUT`` - anti-cycling timer not expired; cannot change status;
2. ``MUST_CHANGE`` - its thermostat demands a change (temperature at or past a bound);
3. ``RAMP_DOWN`` - energised, free and strictly inside its band: may be switched off;
4. ``RAMP_UP`` - idle, free and strictly inside its band: may be switched on;

and a fifth that the paper's text implies ("a unit outside its band must change status and is
not available"): ``HELD`` - free, at or past a bound, already in the status its thermostat
demands there (cooling on above the band, off below it; a water heater on below its band).
Switching it would go against its band, so it is in no ramp group: the thermostat keeps it.
Without this group a unit that overshot its band during a lock-out (cooled to 22.6 C under a
22.75-23.25 C band) would count as ramp-up flexibility and could be commanded on below the band.

Available flexibility is the nominal power of the units in the ramp groups: the paper's
controller counts units by their nominal power (section 4.2), so the same figure is reported.
"""

from __future__ import annotations

import numpy as np

from pvcosim.houses.thermostat import inside_band, must_change

LOCKOUT, MUST_CHANGE, RAMP_DOWN, RAMP_UP, HELD = 0, 1, 2, 3, 4
GROUP_NAMES = ("lockout", "must_change", "ramp_down", "ramp_up", "held")


def classify(
    on: np.ndarray,
    lockout_s: np.ndarray,
    temp_c: np.ndarray,
    setpoint_c: np.ndarray,
    deadband_c: float,
    mode: np.ndarray,
) -> np.ndarray:
    """Group of every unit (``LOCKOUT``, ``MUST_CHANGE``, ``RAMP_DOWN``, ``RAMP_UP``, ``HELD``).

    Parameters
    ----------
    on : numpy.ndarray of bool
        Status during the step just simulated.
    lockout_s : numpy.ndarray of int
        Anti-cycling time left before the unit may change status [s].
    temp_c, setpoint_c, deadband_c, mode
        Thermostat temperature [C], setpoint [C], full deadband [C], +1 cooling / -1 heating.

    Returns
    -------
    numpy.ndarray of int8

    Examples
    --------
    Five air conditioners under a 22.75-23.25 C band (setpoint 23 C, deadband 0.5 C): one locked
    out, one above its band while off, one on and one off inside it, one off below it (the module's
    example of a unit that overshot during its lock-out):

    >>> import numpy as np
    >>> from pvcosim.control.flexibility import GROUP_NAMES, classify
    >>> on = np.array([True, False, True, False, False])
    >>> lockout_s = np.array([120, 0, 0, 0, 0])
    >>> temp_c = np.array([23.0, 23.4, 23.0, 23.0, 22.6])
    >>> group = classify(on, lockout_s, temp_c, 23.0, 0.5, 1)
    >>> [GROUP_NAMES[g] for g in group]
    ['lockout', 'must_change', 'ramp_down', 'ramp_up', 'held']
    """
    on = np.asarray(on, dtype=bool)
    locked = np.asarray(lockout_s) > 0
    change = must_change(on, temp_c, setpoint_c, deadband_c, mode)
    group = np.where(on, RAMP_DOWN, RAMP_UP)
    group = np.where(inside_band(temp_c, setpoint_c, deadband_c), group, HELD)
    group = np.where(change, MUST_CHANGE, group)
    group = np.where(locked, LOCKOUT, group)
    return group.astype(np.int8)


def available_flexibility(group: np.ndarray, p_nom_kw: np.ndarray) -> tuple[float, float]:
    """Community ramp-up and ramp-down flexibility [kW] from the groups and nominal powers.

    Parameters
    ----------
    group : numpy.ndarray of int
        Every unit's group (:func:`classify`).
    p_nom_kw : numpy.ndarray
        Every unit's nominal electric power [kW].

    Returns
    -------
    up_kw, down_kw : float
        Nominal power of the ``RAMP_UP`` units (may be switched on) and of the ``RAMP_DOWN``
        units (may be switched off) [kW].

    Examples
    --------
    The five units of :func:`classify`'s example, of 3, 3, 4, 5 and 3 kW:

    >>> import numpy as np
    >>> from pvcosim.control.flexibility import available_flexibility
    >>> group = np.array([0, 1, 2, 3, 4])  # lockout, must_change, ramp_down, ramp_up, held
    >>> available_flexibility(group, np.array([3.0, 3.0, 4.0, 5.0, 3.0]))
    (5.0, 4.0)
    """
    p_nom_kw = np.asarray(p_nom_kw, dtype=float)
    up = float(p_nom_kw[group == RAMP_UP].sum())
    down = float(p_nom_kw[group == RAMP_DOWN].sum())
    return up, down
