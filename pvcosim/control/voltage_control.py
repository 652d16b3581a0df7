"""Voltage regulation from HVAC and DHW flexibility and the thermostat setpoint reset (sec 3, 4.4).

Each minute the controller

1. sorts every HVAC and DHW unit into the paper's four groups (:mod:`pvcosim.control.flexibility`)
   and orders the two ramp groups by priority (:func:`priority_order`);
2. predicts the control-bus voltage of the coming minute from the present voltage and the linear
   surrogate's sensitivities: the units that *must* change status (their thermostat asks for it)
   will switch anyway, so their effect is added first (:func:`predict_voltage`);
3. if the predicted voltage leaves the band ``target +- deadband``, procures the fewest units, in
   priority order, HVAC first and DHW only when the HVAC ramp group is exhausted, that bring the
   predicted voltage back to the band (:func:`procure`): under-voltage calls for ramp-down
   (switch units off), over-voltage for ramp-up (switch units on); inside the band nothing is
   commanded;
4. in Case 5 also moves the community's common thermostat setpoint with a rate-limited droop on
   the predicted excursion (:func:`setpoint_reset_paper`; the earlier integrating rule is
   :func:`setpoint_reset`). The controller decides the setpoint first and then sorts and
   procures the units at the setpoint the houses will use in the coming minute.

Conventions
-----------
- ``deadband_pu`` is the *half* width of the voltage band (Table 1: 1.0 +- 0.0125 p.u. at bus 6,
  1.0 +- 0.05 p.u. at bus 33), whereas a thermostat's ``deadband_c`` is the *full* width
  (23 C, 0.5 C: switching at 22.75 and 23.25 C), as in the glossary.
- Sensitivities are per kW of *house* power: ``sens_pu_per_kw_house[i]`` is the change of the
  control-bus voltage [p.u.] for 1 kW more demand in house ``i``, i.e. the bus sensitivity times
  the bus's load scale factor, with the reactive power that follows at the load power factor
  (:func:`house_sensitivity`). A load increase lowers the voltage: the values are <= 0.
- Powers are nominal (rated): the paper's controller counts units by their nominal power (as the
  flexibility figures do). Procured flexibility is reported unscaled, per house, like
  ``flex_*_kw``; only the voltage prediction uses the feeder-scaled effect.
- Commands: +1 switch on, -1 switch off, 0 none; they take effect at minute k+1 and only ever
  address units of the ramp groups: free units strictly inside their band. So a lock-out is
  never broken, a must-change unit is never countermanded, and no unit is switched against its
  band (a unit at or past a bound is the thermostat's; the building pool enforces the same
  rule on whatever it receives, :func:`pvcosim.houses.thermostat.thermostat_step`).

References
----------
.. [1] The paper pvcosim rebuilds (docs/paper.md): section 3 "Voltage regulation strategies
   from building thermal loads" and its Figure 6 (HVAC and DHW flexibility procurement
   logics); section 4, Table 1 (Cases 3-5) and section 4.4 (Case 5, droop reset of the
   thermostat setpoint, 20.5-25.5 C, less than 0.5 C per reset).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pvcosim.control import flexibility as fx

OFF, NONE, ON = -1, 0, 1
"""Command values (and the ``direction`` of :func:`priority_order` and :class:`Procurement`)."""

_EPS_PU = 1e-12  # float slack when comparing a predicted voltage with a band edge


class _VoltageBand:
    """The band ``target_pu +- deadband_pu`` of a settings class [p.u.]."""

    target_pu: float
    deadband_pu: float

    @property
    def lower_pu(self) -> float:
        """Lower band edge [p.u.]."""
        return self.target_pu - self.deadband_pu

    @property
    def upper_pu(self) -> float:
        """Upper band edge [p.u.]."""
        return self.target_pu + self.deadband_pu


@dataclass(frozen=True)
class ControlSettings(_VoltageBand):
    """Settings of the voltage-support controller (Table 1 of the paper).

    Parameters
    ----------
    target_pu : float
        Voltage setpoint of the control bus [p.u.] (1.0 in Cases 3-5).
    deadband_pu : float
        Half width of the voltage band [p.u.]: no action while
        ``target_pu - deadband_pu <= v <= target_pu + deadband_pu`` (0.0125 at bus 6 in Case 3,
        0.05 at bus 33 in Cases 4 and 5).
    aim : {"edge", "target"}
        Where the procurement brings the predicted voltage. ``"edge"`` (default): back to the
        violated band edge moved ``margin_pu`` into the band - the fewest units, which is what
        the paper's "pull the voltage back into the deadband" asks for and keeps the remaining
        flexibility, the occupants' comfort and the number of cycles. ``"target"``: all the way
        to ``target_pu`` (far more units: with a 0.05 p.u. band, ten times an 0.005 p.u.
        excursion).
    margin_pu : float
        With ``aim="edge"``, how far inside the band the aim lies [p.u.] (default 0: the edge).
        A small margin absorbs what the prediction leaves out: the surrogate's error
        (LinDistFlow underestimates ``|dV/dP|`` at a loaded point, which alone errs toward
        procuring more than needed), the units counted at their nominal power while they draw
        more or less (paper sec 4.2), and the minute's change of load and PV.
    """

    target_pu: float = 1.0
    deadband_pu: float = 0.05
    aim: str = "edge"
    margin_pu: float = 0.0

    def __post_init__(self) -> None:
        if not self.deadband_pu > 0:
            raise ValueError(f"deadband_pu must be > 0, got {self.deadband_pu}")
        if self.aim not in ("edge", "target"):
            raise ValueError(f"aim must be 'edge' or 'target', got {self.aim!r}")
        if not 0 <= self.margin_pu <= self.deadband_pu:
            raise ValueError(f"margin_pu must be in [0, deadband_pu], got {self.margin_pu}")


@dataclass(frozen=True, eq=False)
class Units:
    """State of one kind of controllable unit (all HVAC or all DHW) of the community.

    Arrays are aligned to the houses (ordered by house id, as the controller gathers them).

    Parameters
    ----------
    group : numpy.ndarray of int, shape (n,)
        ``LOCKOUT``, ``MUST_CHANGE``, ``RAMP_DOWN`` or ``RAMP_UP``
        (:func:`pvcosim.control.flexibility.classify`).
    on : numpy.ndarray of bool, shape (n,)
        Status during the minute just simulated.
    p_nom_kw : numpy.ndarray, shape (n,)
        Nominal electric power [kW], unscaled (per house).
    temp_c : numpy.ndarray, shape (n,)
        Thermostat temperature (zone air or tank) [C].
    setpoint_c : numpy.ndarray or float
        Thermostat setpoint [C].
    deadband_c : float
        Full thermostat deadband [C].
    mode : numpy.ndarray of int or int
        +1 cooling, otherwise heating (water heaters heat), as in
        :func:`pvcosim.houses.thermostat.thermostat_demand`.
    """

    group: np.ndarray
    on: np.ndarray
    p_nom_kw: np.ndarray
    temp_c: np.ndarray
    setpoint_c: np.ndarray
    deadband_c: float
    mode: np.ndarray

    def __post_init__(self) -> None:
        group = np.asarray(self.group, dtype=np.int8).reshape(-1)
        n = len(group)

        def vec(x, dtype):
            return np.broadcast_to(np.asarray(x, dtype=dtype), (n,)).copy()

        object.__setattr__(self, "group", group)
        object.__setattr__(self, "on", vec(self.on, bool))
        object.__setattr__(self, "p_nom_kw", vec(self.p_nom_kw, float))
        object.__setattr__(self, "temp_c", vec(self.temp_c, float))
        object.__setattr__(self, "setpoint_c", vec(self.setpoint_c, float))
        object.__setattr__(self, "deadband_c", float(self.deadband_c))
        object.__setattr__(self, "mode", vec(self.mode, np.int8))

    @classmethod
    def from_state(cls, on, lockout_s, temp_c, setpoint_c, deadband_c, mode, p_nom_kw) -> Units:
        """Units from their raw state, grouped by :func:`pvcosim.control.flexibility.classify`."""
        group = fx.classify(on, lockout_s, temp_c, setpoint_c, deadband_c, mode)
        return cls(group, on, p_nom_kw, temp_c, setpoint_c, deadband_c, mode)

    def __len__(self) -> int:
        return len(self.group)

    def must_change_delta_kw(self) -> np.ndarray:
        """Nominal power change [kW per house] of the units that must change status.

        ``-p_nom`` for a must-change unit that is on (it will switch off), ``+p_nom`` for one that
        is off, 0 for every other unit.
        """
        sign = np.where(self.on, -1.0, 1.0)
        return np.where(self.group == fx.MUST_CHANGE, sign * self.p_nom_kw, 0.0)

    def order(self, direction: int) -> np.ndarray:
        """:func:`priority_order` of these units for ``direction``."""
        return priority_order(
            self.group, self.temp_c, self.setpoint_c, self.deadband_c, self.mode, direction
        )


@dataclass(frozen=True, eq=False)
class Procurement:
    """Result of :func:`procure`.

    Attributes
    ----------
    hvac_cmd, dhw_cmd : numpy.ndarray of int8, shape (n,)
        +1 on, -1 off, 0 none, per house.
    direction : int
        -1 ramp-down called (under-voltage), +1 ramp-up (over-voltage), 0 inside the band.
    v_pred_pu : float
        Predicted control voltage of the coming minute without commands [p.u.]: present voltage
        plus the effect of the must-change units.
    v_after_pu : float
        Predicted control voltage with the commands as well [p.u.].
    satisfied : bool
        Whether ``v_after_pu`` reaches the aim (False: the ramp groups were exhausted; every
        helpful unit of them was commanded).
    used_hvac_up_kw, used_hvac_down_kw, used_dhw_up_kw, used_dhw_down_kw : float
        Procured flexibility [kW], nominal and unscaled (comparable with ``flex_*_kw``).
    """

    hvac_cmd: np.ndarray
    dhw_cmd: np.ndarray
    direction: int
    v_pred_pu: float
    v_after_pu: float
    satisfied: bool
    used_hvac_up_kw: float
    used_hvac_down_kw: float
    used_dhw_up_kw: float
    used_dhw_down_kw: float

    def used_kw(self) -> dict[str, float]:
        """The ``used_*_kw`` fields of the ``data/flex`` payload."""
        return {
            "used_hvac_up_kw": self.used_hvac_up_kw,
            "used_hvac_down_kw": self.used_hvac_down_kw,
            "used_dhw_up_kw": self.used_dhw_up_kw,
            "used_dhw_down_kw": self.used_dhw_down_kw,
        }


def house_sensitivity(
    dv_dp_pu_per_kw: np.ndarray,
    dv_dq_pu_per_kvar: np.ndarray,
    bus_index_of_house: np.ndarray,
    scale: np.ndarray,
    power_factor: float,
) -> np.ndarray:
    r"""Control-bus voltage change per kW of each house's demand [p.u./kW].

    Parameters
    ----------
    dv_dp_pu_per_kw, dv_dq_pu_per_kvar : numpy.ndarray, shape (n_bus,)
        Control-bus sensitivities to each bus's load (the grid's ``data/grid`` fields, from
        :meth:`pvcosim.grid.lindistflow.LinDistFlow.sensitivities`) [p.u./kW], [p.u./kvar].
    bus_index_of_house : numpy.ndarray of int, shape (n,)
        Index (into the feeder's bus array) of every house's bus.
    scale : numpy.ndarray, shape (n_bus,)
        Per-bus house load scale (:func:`pvcosim.grid.placement.house_load_scale`).
    power_factor : float
        Load power factor (0.9); the bus load's reactive power is ``Q = P tan(arccos pf)``.

    Returns
    -------
    numpy.ndarray, shape (n,)

    Notes
    -----
    A house's power enters the power flow as ``k_b p`` and ``k_b p tan(arccos pf)`` at its bus
    :math:`b` (:func:`pvcosim.grid.placement.bus_loads`), so

    .. math:: s_i = k_b \left(\frac{\partial V}{\partial P_b}
              + \tan(\arccos \mathrm{pf}) \frac{\partial V}{\partial Q_b}\right).
    """
    b = np.asarray(bus_index_of_house, dtype=np.int64)
    tan_phi = np.tan(np.arccos(power_factor))
    dv = np.asarray(dv_dp_pu_per_kw, float) + tan_phi * np.asarray(dv_dq_pu_per_kvar, float)
    return np.asarray(scale, float)[b] * dv[b]


def priority_order(
    group: np.ndarray,
    temp_c: np.ndarray,
    setpoint_c: np.ndarray,
    deadband_c: float,
    mode: np.ndarray,
    direction: int,
    house: np.ndarray | None = None,
) -> np.ndarray:
    r"""Indices of the units of a ramp group, highest priority first.

    Parameters
    ----------
    group : numpy.ndarray of int, shape (n,)
        Groups from :func:`pvcosim.control.flexibility.classify`.
    temp_c : numpy.ndarray, shape (n,)
        Thermostat temperature [C].
    setpoint_c : numpy.ndarray or float
        Setpoint [C].
    deadband_c : float
        Full thermostat deadband [C].
    mode : numpy.ndarray of int or int
        +1 cooling, otherwise heating (water heaters: heating).
    direction : {-1, +1}
        -1: the ``RAMP_DOWN`` group, units to switch off; +1: the ``RAMP_UP`` group, units to
        switch on.
    house : numpy.ndarray of int, shape (n,), optional
        House ids breaking ties (default: the array position, which is the house order when
        the arrays are ordered by house id, as the controller gathers them).

    Returns
    -------
    numpy.ndarray of int
        Positions of the group's units, highest priority first. Ties are broken by house id,
        so the order is deterministic.

    Notes
    -----
    The paper: "if a HVAC unit has the thermostat temperature closer to the upper/lower bound of
    the deadband, it has a higher priority to be turned on/off". A unit is ranked by its distance
    to the bound at which its own thermostat would make the same switch,

    .. math:: d = m \, s \, (T_{sp} - T) + \Delta/2 \quad [C],

    with :math:`m = +1` cooling / :math:`-1` heating and :math:`s` = ``direction``: cooling, to
    switch on, nearest the upper bound first; to switch off, nearest the lower bound first;
    heating (and water heaters) mirrored. Smallest :math:`d` first: the unit that would switch
    soonest by itself, so the command costs the least comfort and brings a switching forward.
    """
    if direction not in (OFF, ON):
        raise ValueError(f"direction must be -1 (ramp down) or +1 (ramp up), got {direction}")
    group = np.asarray(group).reshape(-1)
    n = len(group)
    idx = np.flatnonzero(group == (fx.RAMP_UP if direction == ON else fx.RAMP_DOWN))
    m = np.where(np.broadcast_to(np.asarray(mode), (n,)) > 0, 1.0, -1.0)  # as the thermostat
    t = np.broadcast_to(np.asarray(temp_c, float), (n,))
    sp = np.broadcast_to(np.asarray(setpoint_c, float), (n,))
    dist = m * direction * (sp - t) + 0.5 * float(deadband_c)
    tie = np.arange(n) if house is None else np.broadcast_to(np.asarray(house), (n,))
    return idx[np.lexsort((tie[idx], dist[idx]))]


def predict_voltage(
    v_control_pu: float, sens_pu_per_kw_house: np.ndarray, hvac: Units, dhw: Units
) -> float:
    r"""Control voltage expected for the coming minute without commands [p.u.].

    .. math:: \hat V = V + \sum_{i \in \text{must change}} s_i \, \Delta p_i

    with :math:`\Delta p_i = \mp p_{nom,i}` for a unit switching off / on and :math:`s_i` the
    house sensitivity (:func:`house_sensitivity`). This is what the paper's "tends to drop below
    the lower limit" looks at: the excursion the thermostats are about to cause.
    """
    s = np.asarray(sens_pu_per_kw_house, float)
    dp = hvac.must_change_delta_kw() + dhw.must_change_delta_kw()
    return float(v_control_pu + np.dot(s, dp))


class ZoneRates:
    """Each unit's rate of change of its thermostat temperature while running and while idle,
    learned from the states the controller sees (no model of the house needed).

    Every minute a unit spent in the same status as the minute before gives one sample
    ``T(k) - T(k-1)`` [C/min] of that status's rate (the first minute after a switch is
    skipped: the heat pump's capacity is still rising). The estimate is an exponential
    average with weight ``alpha`` on the newest sample.

    Parameters
    ----------
    alpha : float
        Weight of the newest sample (0.3: about the last three minutes in that status).
    """

    def __init__(self, alpha: float = 0.3):
        self.alpha = float(alpha)
        self.prev_on: np.ndarray | None = None
        self.prev_t: np.ndarray | None = None
        self.prev2_on: np.ndarray | None = None
        self.on_c_min: np.ndarray | None = None
        self.off_c_min: np.ndarray | None = None

    def update(self, on: np.ndarray, temp_c: np.ndarray) -> None:
        """Take the state of the minute just simulated (status during it, temperature at its
        end)."""
        on = np.asarray(on, dtype=bool)
        t = np.asarray(temp_c, dtype=float)
        if self.prev_t is None or len(self.prev_t) != len(t):
            self.on_c_min = np.full(len(t), np.nan)
            self.off_c_min = np.full(len(t), np.nan)
        elif self.prev2_on is not None and len(self.prev2_on) == len(t):
            steady = (on == self.prev_on) & (self.prev_on == self.prev2_on)
            dt = t - self.prev_t
            for status, est in ((True, self.on_c_min), (False, self.off_c_min)):
                sample = steady & (on == status)
                fresh = sample & np.isnan(est)
                est[fresh] = dt[fresh]
                old = sample & ~fresh
                est[old] += self.alpha * (dt[old] - est[old])
        self.prev2_on = self.prev_on
        self.prev_on = on.copy()
        self.prev_t = t.copy()

    def rate(self, running: bool) -> np.ndarray:
        """Estimated rate [C/min] of every unit in that status; a unit not yet seen in it takes
        the median of the others (NaN while no unit has been)."""
        est = self.on_c_min if running else self.off_c_min
        if est is None:
            return np.zeros(0)
        known = ~np.isnan(est)
        if known.all() or not known.any():
            return est.copy()
        return np.where(known, est, np.median(est[known]))


def comfort_guard(
    units: Units,
    rates: ZoneRates,
    direction: int,
    lock_on: float,
    lock_off: float,
    tolerance_c: float,
) -> np.ndarray:
    r"""Units a command may switch without driving them out of their band during the lock-out.

    A commanded unit is held in its new status for the anti-cycling minimum (``lock_on``
    after a switch on, ``lock_off`` after a switch off, counted in the controller's periods,
    the time between two samples of :class:`ZoneRates`: minutes by default). With its learned
    rate in that
    status :math:`r` (:class:`ZoneRates`), its temperature at the end of the lock-out is about
    :math:`T + r\,t_{lock}`; the unit may be commanded only if that stays within the band
    widened by ``tolerance_c``:

    .. math:: T_{sp} - \Delta/2 - 	au \le T + r\,t_{lock} \le T_{sp} + \Delta/2 + 	au

    So a switch-on never over-cools a zone by more than :math:`	au` below its band (and a
    switch-off never lets it drift above it) before the thermostat may act again, and a shed
    unit stays off for at least its minimum off time inside its band instead of coming back
    the minute its lock-out ends. Units with no rate estimate yet are allowed.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        True for units the command of ``direction`` (+1 on, -1 off) may address.
    """
    running = direction == ON
    r = rates.rate(running)
    if len(r) != len(units):
        return np.ones(len(units), dtype=bool)
    lock = lock_on if running else lock_off
    t_end = units.temp_c + lock * r
    half = 0.5 * units.deadband_c
    inside = (t_end >= units.setpoint_c - half - tolerance_c) & (
        t_end <= units.setpoint_c + half + tolerance_c
    )
    return np.where(np.isnan(r), True, inside)


def procure(
    v_control_pu: float,
    sens_pu_per_kw_house: np.ndarray,
    hvac: Units,
    dhw: Units,
    settings: ControlSettings,
    hvac_allowed: dict[int, np.ndarray] | None = None,
) -> Procurement:
    r"""HVAC and DHW commands for voltage regulation (the paper's Figure 6).

    Parameters
    ----------
    v_control_pu : float
        Control-bus voltage of the minute just solved [p.u.].
    sens_pu_per_kw_house : numpy.ndarray, shape (n,)
        Control-bus voltage change per kW of each house's demand [p.u./kW], feeder scaling and
        reactive power included (:func:`house_sensitivity`).
    hvac, dhw : Units
        HVAC and water-heater states, aligned to the same houses.
    settings : ControlSettings
        Target, band and aim.
    hvac_allowed : dict, optional
        ``{direction: mask}``: only the HVAC units of the mask may be commanded in that
        direction (:func:`comfort_guard`); default all.

    Returns
    -------
    Procurement
        Commands, predicted voltages and procured flexibility.

    Notes
    -----
    1. :math:`\hat V` from :func:`predict_voltage`. Inside the band
       (:math:`V_{lo} \le \hat V \le V_{hi}`) no unit is commanded.
    2. Under-voltage (:math:`\hat V < V_{lo}`): ramp-down, direction :math:`s = -1`;
       over-voltage: ramp-up, :math:`s = +1`. The candidates are the HVAC ramp group in
       :func:`priority_order`, then the DHW ramp group in its order (the paper: HVAC first, DHW
       only when the HVAC flexibility is exhausted). A unit whose predicted effect would not move
       the voltage toward the band (zero sensitivity, e.g. a house at the substation bus) is
       skipped.
    3. Iterative use of the linear surrogate: units are added one at a time in that order,
       accumulating the predicted change :math:`\sum s_i \, (s \, p_{nom,i})`, until the predicted
       voltage reaches the aim (``settings.aim``). The one-at-a-time iteration is evaluated as a
       cumulative sum - the first prefix that reaches the aim is the fewest units in priority
       order. If the groups are exhausted first, every helpful unit is commanded and
       ``satisfied`` is False.

    The surrogate's sensitivities are taken at the present operating point; the paper iterates
    its simulation, the real controller would use voltage feedback (sec 3). Commands address
    only ramp-group units, so no lock-out is broken and no must-change unit is countermanded.
    """
    s = np.asarray(sens_pu_per_kw_house, float).reshape(-1)
    n = len(s)
    if len(hvac) != n or len(dhw) != n:
        raise ValueError(f"hvac ({len(hvac)}), dhw ({len(dhw)}) and sensitivities ({n}) differ")
    hvac_cmd = np.zeros(n, dtype=np.int8)
    dhw_cmd = np.zeros(n, dtype=np.int8)
    v_pred = predict_voltage(v_control_pu, s, hvac, dhw)
    lo, hi = settings.lower_pu, settings.upper_pu
    if lo - _EPS_PU <= v_pred <= hi + _EPS_PU:
        return Procurement(hvac_cmd, dhw_cmd, NONE, v_pred, v_pred, True, 0.0, 0.0, 0.0, 0.0)

    direction = OFF if v_pred < lo else ON
    if settings.aim == "target":
        aim = settings.target_pu
    else:
        aim = lo + settings.margin_pu if direction == OFF else hi - settings.margin_pu
    need = -direction * (aim - v_pred)  # > 0: voltage change toward the band still needed [p.u.]

    # Candidates in procurement order: HVAC ramp group by priority, then DHW.
    kinds, units, gains = [], [], []
    for kind, u in ((0, hvac), (1, dhw)):
        order = u.order(direction)
        dv = s[order] * direction * u.p_nom_kw[order]  # predicted voltage change [p.u.]
        gain = -direction * dv  # change toward the band [p.u.]
        keep = gain > 0
        if kind == 0 and hvac_allowed is not None and direction in hvac_allowed:
            keep &= np.asarray(hvac_allowed[direction], dtype=bool)[order]
        kinds.append(np.full(int(keep.sum()), kind))
        units.append(order[keep])
        gains.append(gain[keep])
    kind = np.concatenate(kinds)
    unit = np.concatenate(units)
    cum = np.cumsum(np.concatenate(gains))
    reached = np.flatnonzero(cum >= need - _EPS_PU)
    satisfied = len(reached) > 0
    k = int(reached[0]) + 1 if satisfied else len(cum)
    chosen_hvac = unit[:k][kind[:k] == 0]
    chosen_dhw = unit[:k][kind[:k] == 1]
    hvac_cmd[chosen_hvac] = direction
    dhw_cmd[chosen_dhw] = direction
    moved = float(cum[k - 1]) if k else 0.0
    v_after = v_pred - direction * moved

    used_hvac = float(hvac.p_nom_kw[chosen_hvac].sum())
    used_dhw = float(dhw.p_nom_kw[chosen_dhw].sum())
    up = direction == ON
    return Procurement(
        hvac_cmd,
        dhw_cmd,
        direction,
        v_pred,
        v_after,
        satisfied,
        used_hvac_up_kw=used_hvac if up else 0.0,
        used_hvac_down_kw=0.0 if up else used_hvac,
        used_dhw_up_kw=used_dhw if up else 0.0,
        used_dhw_down_kw=0.0 if up else used_dhw,
    )


RESET_RULES = ("paper", "integrating")
"""Setpoint-reset rules: :func:`setpoint_reset_paper` (default) and :func:`setpoint_reset`."""


@dataclass(frozen=True)
class ResetSettings(_VoltageBand):
    """Settings of the Case 5 droop reset of the common thermostat setpoint (paper sec 4.4).

    Defaults are those of the scenario keys ``controller.reset_*`` (docs/scenario.md).

    Parameters
    ----------
    target_pu, deadband_pu : float
        Voltage band, as in :class:`ControlSettings` (half width) [p.u.].
    rule : {"paper", "integrating"}
        ``"paper"`` (default, :func:`setpoint_reset_paper`): raised in proportion to the
        predicted excursion while the voltage tends to leave the range, back toward
        ``base_c`` whenever the voltage is predicted within the range at the returned
        setpoint. ``"integrating"`` (:func:`setpoint_reset`): the earlier rule, which returns
        only once the voltage is ``return_margin_pu`` inside the band, by ``return_step_c``.
    gain_c_per_pu : float
        Droop gain [C per p.u. of predicted excursion beyond the band]: the setpoint moves by
        ``gain * excursion`` per reset, at most ``max_step_c``. Default 50 C/p.u.: the whole
        reset range above 23 C (2.5 C) for an excursion of the band's half width (0.05 p.u.);
        0.002 p.u. gives 0.1 C.
    base_c : float
        Setpoint while the voltage stays in range (23 C).
    min_c, max_c : float
        Reset limits (20.5 and 25.5 C in Case 5).
    max_step_c : float
        Largest change per reset [C]. Default 0.1 C, under the paper's bound ("a reset by less
        than 0.5 C each time, which prevents sudden changes in the aggregate power"): a step
        moves every house's band at once, so it should be small against the 0.5 C deadband.
    return_margin_pu : float
        ``"integrating"`` only: the setpoint returns toward ``base_c`` once the voltage lies at
        least this far inside both edges [p.u.]; between the edge and the margin it is held.
        Default 0.02 p.u.
    return_step_c : float
        ``"integrating"`` only: change per reset toward ``base_c`` [C] (default 0.01 C).
    cooling : bool
        True (the paper's summer day): raising the setpoint sheds load, so under-voltage raises
        it. False (heating season): the droop is mirrored, under-voltage lowers the setpoint.
    """

    target_pu: float = 1.0
    deadband_pu: float = 0.05
    rule: str = "paper"
    gain_c_per_pu: float = 50.0
    base_c: float = 23.0
    min_c: float = 20.5
    max_c: float = 25.5
    max_step_c: float = 0.1
    return_margin_pu: float = 0.02
    return_step_c: float = 0.01
    cooling: bool = True

    def __post_init__(self) -> None:
        if not self.deadband_pu > 0:
            raise ValueError(f"deadband_pu must be > 0, got {self.deadband_pu}")
        if self.rule not in RESET_RULES:
            raise ValueError(f"rule must be one of {RESET_RULES}, got {self.rule!r}")
        if not self.min_c <= self.base_c <= self.max_c:
            raise ValueError(f"need min_c <= base_c <= max_c, got {self.min_c, self.base_c}")
        if self.gain_c_per_pu < 0 or self.max_step_c < 0 or self.return_step_c < 0:
            raise ValueError("gain_c_per_pu, max_step_c and return_step_c must be >= 0")
        if not 0 <= self.return_margin_pu <= self.deadband_pu:
            raise ValueError(f"return_margin_pu must be in [0, deadband_pu], got {self}")


#: Candidate returns toward the base setpoint tried by :func:`setpoint_reset_paper`, as
#: fractions of the allowed step (largest first).
RETURN_FRACTIONS = (1.0, 0.8, 0.6, 0.4, 0.2, 0.1)


def setpoint_reset_paper(
    setpoint_c: float, predict: Callable[[float], float], settings: ResetSettings
) -> float:
    r"""Common thermostat setpoint for the coming minute: the paper's droop reset (sec 4.4).

    Parameters
    ----------
    setpoint_c : float
        Present common HVAC setpoint [C].
    predict : callable
        ``predict(sp)`` -> the control voltage predicted for the coming minute [p.u.] if the
        common setpoint were ``sp``: the present voltage plus the effect of the switchings the
        thermostats make at that setpoint (:func:`predict_voltage` on the units classified at
        ``sp``), before any procurement.
    settings : ResetSettings

    Returns
    -------
    float
        New setpoint [C], within ``[min_c, max_c]``; the deadband is unchanged.

    Notes
    -----
    The paper: "when the feeder voltage tends to drop below the lower bound, the thermostat
    setpoint is raised linearly with the potential voltage excursion"; "if the voltage of bus
    #33 tends to drift above/below the upper/lower bound, the setpoint will be
    decreased/increased until the voltage falls in the range or the indoor temperature
    setpoint reaches the reset limits"; "when the feeder voltage stays within the range, the
    thermostat assumes the same setpoint of 23 C"; "a reset by less than 0.5 C each time".
    With :math:`\hat V(s)` = ``predict(s)``, :math:`e` its excursion beyond the band and
    :math:`\sigma = +1` cooling / :math:`-1` heating:

    - :math:`\hat V(T_{sp}) < V_{lo}`: :math:`T_{sp} \leftarrow T_{sp} + \sigma \min(K e,
      \Delta_{max})` (the raise is linear in the predicted excursion);
    - :math:`\hat V(T_{sp}) > V_{hi}`: :math:`T_{sp} \leftarrow T_{sp} - \sigma \min(K e,
      \Delta_{max})`;
    - within the range: back toward ``base_c`` by the largest step of at most
      :math:`\Delta_{max}` (tried at :data:`RETURN_FRACTIONS` of it) whose predicted voltage
      :math:`\hat V` stays within the range; held if none does.

    The return is checked with the same one-minute prediction: stepping back moves every
    house's band at once, and the units it leaves above their new band switch on together
    (the rebound). A return that would itself push the voltage out of range is not "the
    voltage within the range".
    """
    sp = float(setpoint_c)
    lo, hi = settings.lower_pu, settings.upper_pu
    sign = 1.0 if settings.cooling else -1.0
    v = float(predict(sp))
    if v < lo:
        sp += sign * min(settings.gain_c_per_pu * (lo - v), settings.max_step_c)
    elif v > hi:
        sp -= sign * min(settings.gain_c_per_pu * (v - hi), settings.max_step_c)
    elif sp != settings.base_c:
        step = float(np.clip(settings.base_c - sp, -settings.max_step_c, settings.max_step_c))
        for frac in RETURN_FRACTIONS:
            candidate = sp + frac * step
            if lo - _EPS_PU <= float(predict(candidate)) <= hi + _EPS_PU:
                sp = candidate
                break
    return float(np.clip(sp, settings.min_c, settings.max_c))


def setpoint_reset(setpoint_c: float, v_pred_pu: float, settings: ResetSettings) -> float:
    r"""Common thermostat setpoint for the coming minute: the ``"integrating"`` reset rule.

    Parameters
    ----------
    setpoint_c : float
        Present common HVAC setpoint [C].
    v_pred_pu : float
        Predicted control voltage [p.u.] at the present setpoint; pass
        :attr:`Procurement.v_pred_pu`, the excursion the thermostats are about to cause before
        any procurement.
    settings : ResetSettings

    Returns
    -------
    float
        New setpoint [C], within ``[min_c, max_c]``. The thermostat deadband is unchanged.

    Notes
    -----
    With the excursion :math:`e = V_{lo} - \hat V` below the band or :math:`\hat V - V_{hi}`
    above it (cooling):

    - below: :math:`T_{sp} \leftarrow T_{sp} + \min(K e, \Delta_{max})` (sheds cooling load);
    - above: :math:`T_{sp} \leftarrow T_{sp} - \min(K e, \Delta_{max})`;
    - comfortably inside (at least ``return_margin_pu`` from both edges): one step of at most
      ``min(return_step_c, max_step_c)`` toward ``base_c``;
    - otherwise (inside, near an edge): held.

    Then clipped to ``[min_c, max_c]``. Unlike :func:`setpoint_reset_paper` it returns only
    with a margin and slowly, whatever the return would do to the voltage (hysteresis instead
    of a prediction). Kept as the option ``controller.reset_rule = "integrating"``.
    """
    sp = float(setpoint_c)
    v = float(v_pred_pu)
    lo, hi = settings.lower_pu, settings.upper_pu
    sign = 1.0 if settings.cooling else -1.0
    if v < lo:
        sp += sign * min(settings.gain_c_per_pu * (lo - v), settings.max_step_c)
    elif v > hi:
        sp -= sign * min(settings.gain_c_per_pu * (v - hi), settings.max_step_c)
    elif lo + settings.return_margin_pu <= v <= hi - settings.return_margin_pu:
        step = min(settings.return_step_c, settings.max_step_c)
        sp += float(np.clip(settings.base_c - sp, -step, step))
    return float(np.clip(sp, settings.min_c, settings.max_c))
