"""Deadband thermostats with anti-cycling lock-outs, vectorised over units.

As in the paper (section 2.1), the thermostat and water-heater control lives outside the house
model: each step the building pool decides every unit's on/off status from its temperature,
its deadband, its anti-cycling timer and the controller's command, then steps the FMUs.
"""

from __future__ import annotations

import numpy as np

COOLING = 1
HEATING = -1


def thermostat_demand(
    on: np.ndarray, temp_c: np.ndarray, setpoint_c: np.ndarray, deadband_c: float, mode: np.ndarray
) -> np.ndarray:
    """Status a plain deadband thermostat asks for.

    Parameters
    ----------
    on : numpy.ndarray of bool
        Current status.
    temp_c : numpy.ndarray
        Controlled temperature (zone air or tank) [C].
    setpoint_c : numpy.ndarray or float
        Setpoint [C].
    deadband_c : float
        Full width of the deadband [C]; the unit switches at setpoint +- deadband/2.
    mode : numpy.ndarray of int or int
        +1 cooling (on above the band), -1 heating (on below the band).

    Returns
    -------
    numpy.ndarray of bool
        Demanded status: unchanged inside the band.

    Notes
    -----
    Cooling: on when :math:`T \\ge T_{sp} + \\Delta/2`, off when :math:`T \\le T_{sp} - \\Delta/2`.
    Heating mirrors it.

    Examples
    --------
    Air conditioners (cooling) at a 23 C setpoint with a 2 C deadband switch on at 24 C and off at
    22 C; in between they keep their status:

    >>> import numpy as np
    >>> from pvcosim.houses.thermostat import COOLING, thermostat_demand
    >>> on = np.array([False, False, True, True])
    >>> temp_c = np.array([24.0, 23.0, 22.0, 23.0])
    >>> thermostat_demand(on, temp_c, 23.0, 2.0, COOLING).tolist()
    [True, False, False, True]
    """
    half = 0.5 * deadband_c
    hi = temp_c >= setpoint_c + half
    lo = temp_c <= setpoint_c - half
    cooling = np.asarray(mode) > 0
    want_on = np.where(cooling, hi, lo)
    want_off = np.where(cooling, lo, hi)
    return np.where(want_on, True, np.where(want_off, False, on))


def inside_band(temp_c: np.ndarray, setpoint_c: np.ndarray, deadband_c: float) -> np.ndarray:
    """Units whose temperature lies strictly inside their band, ``|T - T_sp| < deadband/2``.

    Only such a unit may be switched by a command either way without going against its band:
    at or past a bound its thermostat has decided (switch, or hold the status it asks for).
    """
    half = 0.5 * deadband_c
    t = np.asarray(temp_c)
    sp = np.asarray(setpoint_c)
    return (t > sp - half) & (t < sp + half)


def against_band(
    on_before: np.ndarray,
    on_after: np.ndarray,
    temp_c: np.ndarray,
    setpoint_c: np.ndarray,
    deadband_c: float,
    mode: np.ndarray,
) -> np.ndarray:
    """Switchings that go against the unit's own band (what no command may cause).

    Parameters
    ----------
    on_before, on_after : numpy.ndarray of bool
        Status during the past minute and during the coming one.
    temp_c : numpy.ndarray
        Thermostat temperature the decision saw (end of the past minute) [C].
    setpoint_c, deadband_c, mode
        As in :func:`thermostat_demand` (the setpoint in force for the coming minute).

    Returns
    -------
    numpy.ndarray of bool
        True where a unit was switched on at or beyond the bound where its thermostat switches
        it off (cooling: ``T <= T_sp - deadband/2``; heating: ``T >= T_sp + deadband/2``), or
        switched off at or beyond the bound where its thermostat switches it on.

    Notes
    -----
    A thermostat alone never does this; only a command obeyed outside the band could.
    """
    half = 0.5 * deadband_c
    t = np.asarray(temp_c)
    sp = np.asarray(setpoint_c)
    cooling = np.asarray(mode) > 0
    at_off_bound = np.where(cooling, t <= sp - half, t >= sp + half)
    at_on_bound = np.where(cooling, t >= sp + half, t <= sp - half)
    before = np.asarray(on_before, dtype=bool)
    after = np.asarray(on_after, dtype=bool)
    return (after & ~before & at_off_bound) | (~after & before & at_on_bound)


def must_change(
    on: np.ndarray, temp_c: np.ndarray, setpoint_c: np.ndarray, deadband_c: float, mode: np.ndarray
) -> np.ndarray:
    """Units whose thermostat asks for a change of status (temperature at or past a bound)."""
    return thermostat_demand(on, temp_c, setpoint_c, deadband_c, mode) != on


def thermostat_step(
    on: np.ndarray,
    lockout_s: np.ndarray,
    temp_c: np.ndarray,
    setpoint_c: np.ndarray,
    deadband_c: float,
    mode: np.ndarray,
    command: np.ndarray,
    min_on_s: int,
    min_off_s: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decide every unit's status for the coming step.

    Parameters
    ----------
    on : numpy.ndarray of bool
        Status during the past step.
    lockout_s : numpy.ndarray of int
        Anti-cycling time left [s]; a unit with ``lockout_s > 0`` cannot change status.
    temp_c, setpoint_c, deadband_c, mode
        As in :func:`thermostat_demand`.
    command : numpy.ndarray of int
        Controller command per unit: +1 turn on, -1 turn off, 0 none. A command is obeyed only
        by a unit that is not locked out and whose temperature lies strictly inside its band
        (:func:`inside_band`); at or past a bound the thermostat decides. So a command never
        breaks a lock-out and never switches a unit against its band (:func:`against_band` is
        all False for the result), whatever the controller sends.
    min_on_s, min_off_s : int
        Anti-cycling minimum on and off times [s] (4 min and 4 min in the paper: 240, 240).

    Returns
    -------
    new_on : numpy.ndarray of bool
        Status for the coming step.
    new_lockout_s : numpy.ndarray of int
        Lock-out left at the start of the coming step [s], before it is counted down.
    switched : numpy.ndarray of bool
        Units that changed status.

    Notes
    -----
    A unit switched on at the start of step k (at time t) stays on at least until
    t + min_on_s: call :func:`count_down` with the step's length after stepping it; the unit is
    free again at the first step boundary where the lock-out has run down to 0 (with 60-s steps
    and 240 s, through step k + 3).

    Examples
    --------
    Four air conditioners at a 23 C setpoint, 2 C deadband, 4-min lock-outs: the first is past its
    upper bound (its thermostat switches it on, no command needed), the second is commanded off
    inside its band (obeyed), the third too but is locked out for 120 s more (it stays on), the
    fourth is commanded on inside its band (obeyed):

    >>> import numpy as np
    >>> from pvcosim.houses.thermostat import COOLING, count_down, thermostat_step
    >>> on = np.array([False, True, True, False])
    >>> lockout_s = np.array([0, 0, 120, 0])
    >>> temp_c = np.array([24.2, 23.0, 23.0, 23.5])
    >>> command = np.array([0, -1, -1, +1])
    >>> new_on, new_lockout_s, switched = thermostat_step(
    ...     on, lockout_s, temp_c, 23.0, 2.0, COOLING, command, 240, 240)
    >>> new_on.tolist(), switched.tolist()
    ([True, False, True, True], [True, True, False, True])
    >>> new_lockout_s.tolist(), count_down(new_lockout_s, 60).tolist()  # after a 60-s step
    ([240, 240, 120, 240], [180, 180, 60, 180])
    """
    demand = thermostat_demand(on, temp_c, setpoint_c, deadband_c, mode)
    command = np.asarray(command)
    inside = inside_band(temp_c, setpoint_c, deadband_c)
    commanded = np.where(command > 0, True, np.where(command < 0, False, on))
    want = np.where(inside, commanded, demand)
    free = np.asarray(lockout_s) <= 0
    new_on = np.where(free, want, on)
    switched = new_on != on
    new_lockout = np.where(
        switched, np.where(new_on, min_on_s, min_off_s), np.asarray(lockout_s)
    ).astype(np.int64)
    return new_on.astype(bool), new_lockout, switched


def count_down(lockout_s: np.ndarray, dt_s: int) -> np.ndarray:
    """Lock-out left [s] after a step of ``dt_s`` seconds has passed (never below 0)."""
    return np.maximum(np.asarray(lockout_s) - int(dt_s), 0)


def changeover(
    mode: np.ndarray,
    on: np.ndarray,
    t_zone_c: np.ndarray,
    t_out_c: float,
    heating_setpoint_c: np.ndarray,
    cooling_setpoint_c: np.ndarray,
    deadband_c: float,
) -> np.ndarray:
    r"""The mode of an auto-changeover thermostat (``houses.hvac_mode = "auto"``).

    Parameters
    ----------
    mode : numpy.ndarray of int
        Present mode of every unit, :data:`COOLING` (+1) or :data:`HEATING` (-1).
    on : numpy.ndarray of bool
        Present status (a running unit keeps its mode).
    t_zone_c : numpy.ndarray
        Zone air temperature [C].
    t_out_c : float
        Outdoor air temperature [C].
    heating_setpoint_c, cooling_setpoint_c : numpy.ndarray or float
        The two setpoints [C], at least one deadband apart.
    deadband_c : float
        Full width of the thermostat deadband [C].

    Returns
    -------
    numpy.ndarray of int
        The mode for this minute.

    Notes
    -----
    As GridLAB-D's house thermostat in its auto mode: a unit that is off changes to heating
    when the zone reaches the heating band's lower edge, :math:`T \le T_{heat} - \Delta/2`,
    and the outdoor air is colder than the heating setpoint (warmer air warms the house by
    itself); it changes to cooling when the zone reaches the cooling band's upper edge,
    :math:`T \ge T_{cool} + \Delta/2`. Between the two bands (the changeover deadband,
    :math:`T_{cool} - T_{heat} - \Delta`) the mode is kept, so it cannot chatter.

    References
    ----------
    .. [1] Pacific Northwest National Laboratory, GridLAB-D residential module, ``house_e``
       (``heating_setpoint``, ``cooling_setpoint``, ``thermostat_deadband``, ``system_mode``)
       and its thermostat example ``tstat_commit.py``.
    """
    half = 0.5 * deadband_c
    m = np.asarray(mode)
    idle = ~np.asarray(on, bool)
    to_heat = idle & (m == COOLING) & (t_zone_c <= heating_setpoint_c - half)
    to_heat &= t_out_c < heating_setpoint_c
    to_cool = idle & (m == HEATING) & (t_zone_c >= cooling_setpoint_c + half)
    return np.where(to_heat, HEATING, np.where(to_cool, COOLING, m)).astype(m.dtype)


def initial_mode(t_out_c: float, heating_setpoint_c: float, cooling_setpoint_c: float) -> int:
    """The mode an auto-changeover thermostat starts in: heating when the outdoor air is
    colder than the middle of the two setpoints, cooling otherwise."""
    return HEATING if t_out_c < 0.5 * (heating_setpoint_c + cooling_setpoint_c) else COOLING
