"""Step voltage regulator (SVR) of the paper, section 2.2.2: pure functions.

The SVR sits between buses 5 and 6 of the IEEE 33-bus feeder and regulates the bus-6 voltage.
It has 33 positions, ``tap = -16 .. 16`` (0 neutral), and a primary-to-secondary ratio of
``1 + 0.00625 * tap`` (0.9 .. 1.1, 0.625 % per step). The power flow models it as an ideal
autotransformer at the bus-5 end of branch 5-6: ``newton_raphson(..., ratio={(5, 6):
svr_ratio(tap)})`` (see ``docs/grid.md``).

References
----------
.. [1] The paper pvcosim rebuilds (docs/paper.md), section 2.2.2 (setpoint 1.0 p.u., deadband
   +-0.0125 p.u.).
.. [2] W. H. Kersting, *Distribution System Modeling and Analysis*, 4th ed., CRC Press, 2017,
   ch. 7 (step-voltage regulators: 32 steps of 5/8 %, band center, bandwidth, time delay).
.. [3] IEC 61970-301, Common Information Model: ``TapChanger.initialDelay`` (delay before the
   first tap change) and ``subsequentDelay`` (delay before each further one) [s].
"""

from __future__ import annotations

import math

__all__ = [
    "COORDINATIONS",
    "SVR_BRANCH",
    "TAP_MAX",
    "TAP_MIN",
    "TAP_STEP_PU",
    "svr_control",
    "svr_ratio",
    "svr_step_s",
]

TAP_MIN: int = -16
"""Lowest tap position (ratio 0.9)."""
TAP_MAX: int = 16
"""Highest tap position (ratio 1.1)."""
TAP_STEP_PU: float = 0.00625
"""Ratio change per tap step [p.u.] (0.625 %)."""
SVR_BRANCH: tuple[int, int] = (5, 6)
"""(primary bus, regulated secondary bus) of the paper's SVR."""
COORDINATIONS: tuple[str, ...] = ("independent", "flexibility_first")
"""How the regulator and the load controller share the work (``grid.svr.coordination``):
the regulator on its own timer, or the load flexibility first (the paper's Case 3)."""


def _check_tap(tap) -> int:
    if isinstance(tap, bool) or int(tap) != tap:
        raise ValueError(f"tap must be an integer, got {tap!r}")
    tap = int(tap)
    if not TAP_MIN <= tap <= TAP_MAX:
        raise ValueError(f"tap {tap} outside {TAP_MIN}..{TAP_MAX}")
    return tap


def svr_ratio(tap: int) -> float:
    """Secondary-to-primary voltage ratio of the SVR at a tap position.

    Parameters
    ----------
    tap : int
        Tap position, -16 .. 16 (0 neutral).

    Returns
    -------
    float
        ``1 + 0.00625 * tap`` [-]: 0.9 at -16, 1.0 at 0, 1.1 at +16.

    Raises
    ------
    ValueError
        If ``tap`` is not an integer in -16 .. 16.

    Examples
    --------
    >>> from pvcosim.grid.svr import svr_ratio
    >>> svr_ratio(0), svr_ratio(4), svr_ratio(-16)
    (1.0, 1.025, 0.9)
    """
    return 1.0 + TAP_STEP_PU * _check_tap(tap)


def svr_control(
    v_reg_pu: float,
    tap: int,
    setpoint_pu: float = 1.0,
    deadband_pu: float = 0.0125,
    max_steps: int = 1,
    *,
    delay_expired: bool = True,
) -> int:
    r"""New tap position from the regulated (bus-6) voltage: deadband control.

    If ``|v_reg_pu - setpoint_pu| > deadband_pu`` the tap moves toward the setpoint by the
    number of steps needed to bring the voltage back inside the band, assuming each step
    changes the regulated voltage by ``TAP_STEP_PU`` (0.00625 p.u.), but by at most
    ``max_steps``; the result is clamped to -16 .. 16. Inside the band (boundary included)
    the tap does not move.

    Parameters
    ----------
    v_reg_pu : float
        Regulated voltage magnitude, bus 6 in the paper [p.u.].
    tap : int
        Present tap position, -16 .. 16.
    setpoint_pu : float, optional
        Band centre [p.u.]; 1.0 in the paper.
    deadband_pu : float, optional
        Half-width of the band [p.u.]; 0.0125 in the paper (+-1.5 V on 120 V).
    max_steps : int, optional
        Most steps per call. The default 1 with one call per simulated minute gives one tap
        change per minute.
    delay_expired : bool, optional
        Time-delay hook: pass False while the caller's time-delay counter is still running
        and the tap will not move. Default True (no delay).

    Returns
    -------
    int
        The new tap position.

    Raises
    ------
    ValueError
        If the voltage is not finite, the tap is out of range, the deadband is negative or
        ``max_steps < 1``.

    Notes
    -----
    With ``e = v_reg_pu - setpoint_pu`` and ``|e| > deadband_pu``:

    .. math:: n = \lceil (|e| - \mathrm{deadband}) / 0.00625 \rceil,\quad
              \mathrm{tap}' = \mathrm{clip}(\mathrm{tap} - \mathrm{sign}(e)
              \min(n, \mathrm{max\_steps}), -16, 16).

    A band of +-0.0125 p.u. is four steps wide, so one step can never jump across it (no
    hunting). The time delay is counted by the caller (:func:`svr_step_s`), which passes
    ``delay_expired``.

    Examples
    --------
    >>> from pvcosim.grid.svr import svr_control
    >>> svr_control(1.03, 0)  # above the band 0.9875-1.0125: one step down
    -1
    >>> svr_control(0.97, 0), svr_control(1.01, 0)  # below it: up; inside it: stays
    (1, 0)
    >>> svr_control(1.05, 0, max_steps=8)  # ceil((0.05 - 0.0125) / 0.00625) = 6 steps
    -6
    """
    tap = _check_tap(tap)
    if not math.isfinite(v_reg_pu):
        raise ValueError(f"regulated voltage must be finite, got {v_reg_pu}")
    if not (math.isfinite(deadband_pu) and deadband_pu >= 0):
        raise ValueError(f"deadband_pu must be >= 0, got {deadband_pu}")
    if int(max_steps) != max_steps or max_steps < 1:
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps}")
    err = v_reg_pu - setpoint_pu
    if abs(err) <= deadband_pu or not delay_expired:
        return tap
    # steps to get inside the band; the 1e-9 guards against 2.0000000001 -> 3
    n = max(1, math.ceil((abs(err) - deadband_pu) / TAP_STEP_PU - 1e-9))
    n = min(n, int(max_steps))
    new = tap - n if err > 0 else tap + n
    return max(TAP_MIN, min(TAP_MAX, new))


def svr_step_s(
    v_reg_pu: float,
    tap: int,
    out_of_band_s: float,
    busy_s: float,
    dt_s: float,
    *,
    setpoint_pu: float = 1.0,
    deadband_pu: float = 0.0125,
    max_steps: int = 1,
    delay_s: float = 0.0,
    mechanism_s: float = 0.0,
    exhausted: int | None = None,
    wait_max_s: float = math.inf,
) -> tuple[int, float, float]:
    r"""One step of ``dt_s`` seconds of the regulator with a time delay and a tap mechanism
    time in seconds: ``(new_tap, out_of_band_s, busy_s)``.

    Parameters
    ----------
    v_reg_pu, tap, setpoint_pu, deadband_pu, max_steps
        As in :func:`svr_control` (the voltage is the step's sample).
    out_of_band_s : float
        The delay timer before this step [s], signed by side: ``+t`` after ``t`` seconds above
        the band, ``-t`` below it, 0 in band or right after a tap move.
    busy_s : float
        Seconds the tap mechanism still needs to finish the last move before this step [s]
        (0: idle).
    dt_s : float
        Length of this step [s] (> 0).
    delay_s : float
        The tap moves only once the voltage has been out of band on the same side for more
        than ``delay_s`` seconds, not counting time the mechanism was still moving (typical
        30-120 s; 0 moves in the first step out of band).
    mechanism_s : float
        Time the mechanism takes for one move [s] (a few seconds for a spring-driven
        tap changer); the delay of the next move counts from its end.
    exhausted : {-1, 0, +1} or None
        The load flexibility first (``grid.svr.coordination = "flexibility_first"``, the
        paper's Case 3): the load controller's last report, the direction in which its
        flexibility is exhausted (-1: it switched off every unit it could and still predicts
        the voltage below its band; +1: the same for switching on above it; 0: neither). A
        voltage below the band needs ramp-down (-1), above it ramp-up (+1): the tap moves
        only when ``exhausted`` is that direction, or once the delay timer exceeds
        ``wait_max_s``. None (default): the regulator alone, on its timer.
    wait_max_s : float
        With ``exhausted`` given: how long the voltage may stay out of band on one side while
        the controller still has flexibility before the tap moves anyway [s] (default: no
        limit).

    Returns
    -------
    new_tap : int
    out_of_band_s : float
        The timer after this step [s] (pass it back next step).
    busy_s : float
        The mechanism time still to run after this step [s].

    Notes
    -----
    Of each step, the first ``min(busy_s, dt_s)`` seconds finish the previous move; the rest,
    :math:`\tau = \mathrm{dt} - \min(\mathrm{busy}, \mathrm{dt})`, counts toward the delay
    when the step's sample is out of band. With the side :math:`s \in \{-1, 0, +1\}` of the
    sample and the timer :math:`T`,

    .. math:: T' = \begin{cases} 0 & s = 0 \\ T + s\,\tau & s\,T > 0 \\ s\,\tau &
              \text{otherwise (first step out, or the side changed)} \end{cases}

    and the tap moves (:func:`svr_control`) when :math:`|T'| > \mathrm{delay}` and, with the
    load flexibility first, when also :math:`e = s` (the controller reported its flexibility
    toward the voltage's side exhausted) or :math:`|T'| > \mathrm{wait\_max}`; a move sets
    :math:`T' = 0` and the mechanism time running. The timer restarts when the voltage is back
    in band, when it changes side and after every move; at ``dt_s = 60`` with no mechanism
    time it is the paper-era minute rule with a delay of ``delay_s / 60`` minutes. With a
    sample every ``dt_s`` the regulator acts at the first sample after the delay ran out: the
    delay is resolved to one step.

    References
    ----------
    .. [1] W. H. Kersting, *Distribution System Modeling and Analysis*, 4th ed., CRC Press,
       2017, sec. 7.1 (the time delay before a tap change; the operating time of the
       mechanism).
    .. [2] IEC 61970-301, ``TapChanger.initialDelay``, ``subsequentDelay`` [s].

    Examples
    --------
    A regulator with a 30-s delay, sampled every 15 s at 1.03 p.u.: the timer runs two steps,
    then the tap moves and the timer starts again.

    >>> from pvcosim.grid.svr import svr_step_s
    >>> tap, timer_s, busy_s = 0, 0.0, 0.0
    >>> for _ in range(4):
    ...     tap, timer_s, busy_s = svr_step_s(1.03, tap, timer_s, busy_s, 15.0, delay_s=30.0)
    ...     print(tap, timer_s)
    0 15.0
    0 30.0
    -1 0.0
    -1 15.0
    """
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    for name, value in (("delay_s", delay_s), ("mechanism_s", mechanism_s), ("busy_s", busy_s)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be >= 0, got {value}")
    if exhausted not in (None, -1, 0, 1):
        raise ValueError(f"exhausted must be -1, 0, +1 or None, got {exhausted!r}")
    if not wait_max_s >= 0:
        raise ValueError(f"wait_max_s must be >= 0, got {wait_max_s}")
    finishing = min(float(busy_s), float(dt_s))
    busy = float(busy_s) - finishing
    counted = float(dt_s) - finishing
    err = v_reg_pu - setpoint_pu
    side = 0 if abs(err) <= deadband_pu else (1 if err > 0 else -1)
    prev = float(out_of_band_s)
    if side == 0:
        timer = 0.0
    elif prev * side > 0:  # same side as before: the step's counted time more
        timer = prev + side * counted
    else:  # first step out, or the side changed: the delay starts again
        timer = side * counted + 0.0  # (+ 0.0: no -0.0)
    expired = counted > 0 and abs(timer) > delay_s
    if exhausted is not None and exhausted != side:
        # the controller still has flexibility toward this side: it goes first
        expired = expired and abs(timer) > wait_max_s
    new_tap = svr_control(
        v_reg_pu,
        tap,
        setpoint_pu=setpoint_pu,
        deadband_pu=deadband_pu,
        max_steps=max_steps,
        delay_expired=expired,
    )
    if new_tap != tap:
        timer, busy = 0.0, float(mechanism_s)
    return new_tap, timer, busy
