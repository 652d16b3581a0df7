"""The strategy interface: what a voltage-control strategy is given and what it returns.

A strategy is a class named in the scenario (``controller.strategy``): a built-in name
(:data:`pvcosim.control.strategies.BUILT_IN`) or ``"package.module:ClassName"``, importable
from the run's environment. The controller service makes one instance per run and calls

1. ``setup(setup: ControlSetup)`` once, before minute 0: the houses, their buses, units and
   bands, the voltage band, the feeder (``setup.feeder``: topology, impedances, electrical
   distances, voltage sensitivities), the run's seed and the strategy's options;
2. ``step(obs: Observation) -> Commands`` once a period (``controller.period_s``: every minute
   by default, down to every step; warm-up included), at the run's last step k of the period
   (steps of ``run.step_s`` seconds, 60 by default): the house states after step k as the
   controller sees them, the grid's voltages, tap and sensitivities of k, the weather of k, the
   step itself (``obs.step``, ``obs.t_s``, ``obs.step_time``) and the minute that holds its end
   (``obs.minute``: k itself at 60-s steps) with its local time. The commands take effect from
   step k+1.

The service around the strategy (:mod:`pvcosim.control.enforce`) checks the commands (shape,
values; a malformed command stops the run naming the strategy, the step and its clock time and
every problem, with the houses of a per-house one)
and enforces what no strategy may break: a unit in its anti-cycling lock-out is not switched, a
unit is switched only from its ramp group (never against its thermostat band, never
countermanding its thermostat), setpoints stay within the houses' limits. The building pools
enforce the same rules again on whatever arrives
(:func:`pvcosim.houses.thermostat.thermostat_step`).
Every random draw of a strategy comes from :meth:`ControlSetup.rng` (the scenario seed and a
stream name), so a run is reproducible.

The interface is deliberately small (after mosaik-api-v3's simulator API); docs/controllers.md
has a complete example. The arrays are numpy arrays aligned to ``setup.house`` (house ids in
increasing order); units are in the names (``_c``, ``_kw``, ``_pu``, ``_min``).
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from pvcosim.control.feeder_view import FeederView
from pvcosim.control.voltage_control import Units
from pvcosim.rand import entity_rng

__all__ = [
    "Commands",
    "ControlSetup",
    "FeederView",
    "GridState",
    "HouseState",
    "ModeTracker",
    "Observation",
    "Strategy",
    "StrategyLike",
]


@dataclass(frozen=True, eq=False)
class ControlSetup:
    """What a strategy knows before minute 0 (from the run's plan).

    Attributes
    ----------
    strategy : str
        The name the scenario gave (``controller.strategy``).
    house : numpy.ndarray of int, shape (n,)
        House ids, increasing: the order of every per-house array.
    house_bus : numpy.ndarray of int, shape (n,)
        Feeder bus of every house.
    bus : numpy.ndarray of int, shape (n_bus,)
        The feeder's buses (the order of the grid's per-bus arrays).
    control_bus : int
        The bus whose voltage the controller regulates (``controller.control_bus``).
    v_target_pu, v_lower_pu, v_upper_pu : float
        Voltage setpoint and band edges at the control bus [p.u.] (``controller.setpoint_pu``
        +- ``controller.deadband_pu``).
    hvac_setpoint_c : float
        The houses' own HVAC setpoint [C] (``houses.hvac_setpoint_c``).
    hvac_setpoint_min_c, hvac_setpoint_max_c : float
        The setpoints a strategy may send [C] (``houses.hvac_setpoint_min_c``/``max_c``); the
        service clips every setpoint to them.
    hvac_deadband_c, dhw_deadband_c : float
        Full thermostat deadbands [C].
    min_on_min, min_off_min : int
        Anti-cycling minimum on and off times [min]: the lock-out after every switch.
    cooling : bool
        False only with ``houses.hvac_mode = "heating"``. With ``"auto"`` every house picks
        its own mode: read it from ``obs.houses.hvac_mode`` (+1 cooling, -1 heating), with
        :meth:`base_setpoint_c` and :meth:`mode_sign`.
    hvac_mode : str
        ``houses.hvac_mode``: ``"cooling"``, ``"heating"`` or ``"auto"``.
    hvac_heating_setpoint_c : float
        The houses' own heating setpoint [C] (``houses.hvac_heating_setpoint_c``).
    house_scale : numpy.ndarray, shape (n,)
        Load scale factor of every house's bus: a house's power enters the power flow times
        this (:func:`pvcosim.grid.placement.house_load_scale`).
    power_factor : float
        Load power factor of the houses.
    seed : int
        The scenario seed (``run.seed``).
    first_minute, last_minute, record_from : int
        The minutes the strategy is stepped (warm-up included, ``last_minute`` exclusive) and
        the first recorded one.
    period_s : int
        How often the strategy is stepped [s] (``controller.period_s``; 60 by default, down to
        ``step_s``): every call sees the state after the last step of a period, and its
        commands take effect from the next step of the run on. A rate given per minute is
        ``rate * period_s / 60`` per call (:meth:`per_call`).
    step_s : int
        The run's step [s] (``run.step_s``): the houses, grid and regulator step this often,
        the strategy once a period.
    start : datetime.datetime
        Local time of minute 0 (time-zone aware).
    options : Mapping
        The strategy's options: its class's ``options`` defaults updated by the scenario's
        ``[controller.options]``.
    scenario : Mapping
        The whole (validated) scenario, for a strategy that needs more.
    forecast : callable
        ``forecast(minute, horizon_min)``: the weather of minutes ``minute+1 ..
        minute+horizon_min`` as a dict of arrays (the fields of the weather message, truncated
        at the end of the run) - the run's own weather, that is a perfect forecast. A strategy
        that models forecast error adds its own (seeded) error.
    feeder : FeederView
        The feeder in the strategy's hands (:class:`pvcosim.control.feeder_view.FeederView`):
        every bus's parent, children and path from the source, the branch impedances [ohm]
        and [p.u.] on the feeder's base, every house's electrical distance (the resistance and
        reactance of its path from the source, ``house_path_r_ohm``, ``house_path_x_ohm``),
        the regulator, and the LinDistFlow surrogate's sensitivity of every bus voltage to
        every bus's load at the flat start, tap 0 (``dv_dp_pu_per_kw``, ``dv_dq_pu_per_kvar``,
        ``house_sensitivity_pu_per_kw(bus)``). Made once per run.
    """

    strategy: str
    house: np.ndarray
    house_bus: np.ndarray
    bus: np.ndarray
    control_bus: int
    v_target_pu: float
    v_lower_pu: float
    v_upper_pu: float
    hvac_setpoint_c: float
    hvac_setpoint_min_c: float
    hvac_setpoint_max_c: float
    hvac_deadband_c: float
    dhw_deadband_c: float
    min_on_min: int
    min_off_min: int
    cooling: bool
    hvac_mode: str
    hvac_heating_setpoint_c: float
    house_scale: np.ndarray
    power_factor: float
    seed: int
    first_minute: int
    last_minute: int
    record_from: int
    start: _dt.datetime
    options: Mapping[str, Any]
    scenario: Mapping[str, Any]
    forecast: Callable[[int, int], dict[str, np.ndarray]] = field(repr=False)
    feeder: FeederView = field(repr=False)
    period_s: int = 60
    step_s: int = 60

    @property
    def period_min(self) -> int | float:
        """How often the strategy is stepped [min]: ``period_s // 60`` (an int) for a period
        of whole minutes, otherwise the fraction ``period_s / 60`` (a float: 1/6 at a 10-s
        period), so that ``min_on_min / period_min`` is the lock-out in calls either way.

        >>> import dataclasses
        >>> f = {x.name: None for x in dataclasses.fields(ControlSetup)}
        >>> ControlSetup(**{**f, "period_s": 120}).period_min
        2
        >>> ControlSetup(**{**f, "period_s": 30}).period_min
        0.5
        """
        whole, part = divmod(int(self.period_s), 60)
        return whole if part == 0 else self.period_s / 60

    def per_call(self, per_min: float) -> float:
        """A rate per minute as the most one call may use: ``per_min * period_s / 60`` (the
        rate itself at a 60-s period, a sixth of it at 10 s), so a rate limit keeps its
        meaning per minute of simulated time whatever ``controller.period_s``.

        >>> import dataclasses
        >>> f = {x.name: None for x in dataclasses.fields(ControlSetup)}
        >>> ControlSetup(**{**f, "period_s": 30}).per_call(0.1)
        0.05
        """
        return per_min * (self.period_s / 60)

    @property
    def season_setpoint_c(self) -> float:
        """The houses' own setpoint of a one-season run [C]: the heating one with
        ``hvac_mode = "heating"``, the cooling one otherwise."""
        return float(self.hvac_setpoint_c if self.cooling else self.hvac_heating_setpoint_c)

    def base_setpoint_c(self, hvac_mode: np.ndarray) -> np.ndarray:
        """Every house's own setpoint in its present mode [C]: ``hvac_setpoint_c`` cooling
        (+1), ``hvac_heating_setpoint_c`` heating (-1)."""
        cooling = np.asarray(hvac_mode) > 0
        return np.where(cooling, self.hvac_setpoint_c, self.hvac_heating_setpoint_c)

    @staticmethod
    def mode_sign(hvac_mode: np.ndarray) -> np.ndarray:
        """+1 for cooling, -1 for heating: a setpoint moved by ``+sign * d`` sheds load."""
        return np.where(np.asarray(hvac_mode) > 0, 1.0, -1.0)

    @property
    def n_houses(self) -> int:
        """Number of houses."""
        return len(self.house)

    def rng(self, stream: str, entity_id: int = 0) -> np.random.Generator:
        """A generator for the strategy's draws: from the scenario seed, the strategy's name
        and ``stream`` (and ``entity_id``, e.g. a house id), so runs are reproducible.

        Parameters
        ----------
        stream : str
            What the draws are for (distinct names give independent streams).
        entity_id : int, optional
            Non-negative id of the entity the draws belong to (0: the whole community).
        """
        return entity_rng(self.seed, entity_id, f"controller/{self.strategy}/{stream}")

    def time_of(self, minute: int) -> _dt.datetime:
        """Local time of the start of ``minute``."""
        return self.start + _dt.timedelta(minutes=int(minute))


@dataclass(frozen=True, eq=False)
class HouseState:
    """The houses as the controller sees them after step k (``data/houses``, docs/topics.md).

    Attributes
    ----------
    house, bus : numpy.ndarray of int
        House ids (as ``ControlSetup.house``) and their buses.
    t_zone_c, t_tank_c : numpy.ndarray
        Zone air and tank temperature at the end of step k [C].
    hvac_on, dhw_on : numpy.ndarray of bool
        Status during step k.
    hvac_lockout_s, dhw_lockout_s : numpy.ndarray of int
        Lock-out left after k [s] (a unit with more than 0 cannot switch at k+1).
    hvac_setpoint_c, dhw_setpoint_c : numpy.ndarray
        Setpoints in use [C].
    hvac_mode : numpy.ndarray of int
        +1 cooling, -1 heating.
    p_kw, p_hvac_kw, p_dhw_kw : numpy.ndarray
        House, HVAC and water-heater power during k [kW].
    p_hvac_nom_kw, p_dhw_nom_kw : numpy.ndarray
        Nominal power of the units [kW].
    occupants : numpy.ndarray
        Active occupants during k.
    """

    house: np.ndarray
    bus: np.ndarray
    t_zone_c: np.ndarray
    t_tank_c: np.ndarray
    hvac_on: np.ndarray
    dhw_on: np.ndarray
    hvac_lockout_s: np.ndarray
    dhw_lockout_s: np.ndarray
    hvac_setpoint_c: np.ndarray
    dhw_setpoint_c: np.ndarray
    hvac_mode: np.ndarray
    p_kw: np.ndarray
    p_hvac_kw: np.ndarray
    p_dhw_kw: np.ndarray
    p_hvac_nom_kw: np.ndarray
    p_dhw_nom_kw: np.ndarray
    occupants: np.ndarray

    FIELDS: ClassVar[tuple[str, ...]] = (
        "house", "bus", "t_zone_c", "t_tank_c", "hvac_on", "dhw_on", "hvac_lockout_s",
        "dhw_lockout_s", "hvac_setpoint_c", "dhw_setpoint_c", "hvac_mode", "p_kw",
        "p_hvac_kw", "p_dhw_kw", "p_hvac_nom_kw", "p_dhw_nom_kw", "occupants",
    )  # fmt: skip

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> HouseState:
        """From the gathered ``data/houses`` arrays (read-only views)."""
        values = {}
        for f in cls.FIELDS:
            a = np.asarray(arrays[f])
            a = a.view()
            a.setflags(write=False)
            values[f] = a
        return cls(**values)


@dataclass(frozen=True, eq=False)
class GridState:
    """The feeder after the power flow of step k (``data/grid``, docs/topics.md).

    Attributes
    ----------
    bus : numpy.ndarray of int
        The feeder's buses.
    v_pu : numpy.ndarray
        Voltage magnitude of every bus [p.u.].
    v_control_pu : float
        Voltage at the control bus [p.u.].
    v_house_pu : numpy.ndarray, shape (n,)
        Voltage at every house's bus [p.u.] (what a meter or a grid-interactive thermostat
        in the house would read).
    tap : int or None
        The step voltage regulator's position (-16..16; None without one).
    sens_pu_per_kw : numpy.ndarray, shape (n,)
        Change of the control-bus voltage per kW more demand in each house [p.u./kW], feeder
        scaling and reactive power included (<= 0;
        :func:`pvcosim.control.voltage_control.house_sensitivity`).
    dv_dp_pu_per_kw, dv_dq_pu_per_kvar : numpy.ndarray, shape (n_bus,)
        The control bus's sensitivities to each bus's load (LinDistFlow at the present point).
    p_pv_kw, p_load_kw : numpy.ndarray, shape (n_bus,)
        PV generation and house load per bus as the power flow used them [kW].
    """

    bus: np.ndarray
    v_pu: np.ndarray
    v_control_pu: float
    v_house_pu: np.ndarray
    tap: int | None
    sens_pu_per_kw: np.ndarray
    dv_dp_pu_per_kw: np.ndarray
    dv_dq_pu_per_kvar: np.ndarray
    p_pv_kw: np.ndarray
    p_load_kw: np.ndarray


@dataclass(frozen=True, eq=False)
class Observation:
    """Everything a strategy sees after step k (the last step of its period).

    Attributes
    ----------
    minute : int
        The minute that holds the end of step k (integer minutes from minute 0; negative
        during the warm-up): k itself at 60-s steps, the same minute for the six calls of a
        minute at a 10-s period.
    time : datetime.datetime
        Local time of the start of that minute.
    minute_of_day : int
        Minutes since local midnight, 0..1439.
    step : int
        k, the run's step (``run.step_s`` seconds each; negative during the warm-up).
    t_s : int
        Start of step k [s from minute 0] (``k * step_s``).
    step_time : datetime.datetime
        Local time of the start of step k.
    houses : HouseState
        The houses after minute k.
    hvac, dhw : Units
        The paper's unit groups (:mod:`pvcosim.control.flexibility`) at the houses' own
        setpoints: ``group``, ``on``, ``temp_c``, ``setpoint_c``, ``p_nom_kw``.
    grid : GridState or None
        The feeder after minute k (None only when the schedule gives the controller no grid
        state yet).
    weather : Mapping[str, float]
        The weather of minute k (``data/weather``: ``ghi_w_m2``, ``t_out_c`` ...).
    """

    minute: int
    time: _dt.datetime
    minute_of_day: int
    houses: HouseState
    hvac: Units
    dhw: Units
    grid: GridState | None
    weather: Mapping[str, float]
    step: int = 0
    t_s: int = 0
    step_time: _dt.datetime | None = None


@dataclass
class Commands:
    """What a strategy asks for after step k (applied from step k+1 on).

    Parameters
    ----------
    hvac, dhw : array_like of int, shape (n,), or None
        Per house (aligned to ``ControlSetup.house``): +1 switch on, -1 switch off, 0 none.
        None: no command. A command the unit cannot take (locked out, already in that status,
        or against its thermostat band) is dropped by the service and counted.
    hvac_setpoint_c : float, array_like of shape (n,), or None
        New HVAC setpoint [C], one for all houses or one per house; None: every house keeps
        its own. Clipped to ``[hvac_setpoint_min_c, hvac_setpoint_max_c]`` (counted).
    v_pred_pu : float or None
        The control voltage the strategy predicts for the coming step [p.u.], if it makes
        a prediction (published in ``data/flex``).
    record : Mapping[str, float]
        Values to record in the system table as ``ctl_<name>``, one per name of the class's
        ``records`` (a missing one is recorded as NaN).
    exhausted : {-1, 0, +1} or None
        The direction in which the strategy has used all the flexibility it can and still
        expects the control voltage outside its band: -1 ramp-down (it switches off every
        unit it may and the voltage stays low), +1 ramp-up, 0 neither. A regulator that lets
        the load flexibility go first (``grid.svr.coordination = "flexibility_first"``, the
        paper's Case 3) moves its tap only after such a report in the direction the voltage
        needs. None (default): the strategy does not say, and that regulator runs on its own
        timer.
    pv_curtailment : float, array_like of shape (n_bus,), or None
        A cap on the PV's active power as a share of its rating (0-1), one for every bus or
        one per bus of ``ControlSetup.bus`` (NaN: that bus unchanged); kept from step k+1
        until a later command changes it. None: no change. Needs
        ``controller.inverter_commands = true``.
    volt_var : (sequence of float, sequence of float) or None
        A new volt-var curve for every inverter, ``(v_pu, q)``: voltages [p.u.] and reactive
        powers [fraction of the kVA rating, injection positive], the rules of
        ``pv.inverter.volt_var_v_pu`` / ``volt_var_q``; it acts where ``pv.inverter.mode``
        has volt-var, from step k+1 until a later curve. None: no change. Needs
        ``controller.inverter_commands = true``.
    """

    hvac: Any = None
    dhw: Any = None
    hvac_setpoint_c: Any = None
    v_pred_pu: float | None = None
    record: Mapping[str, float] = field(default_factory=dict)
    exhausted: int | None = None
    pv_curtailment: Any = None
    volt_var: Any = None


@runtime_checkable
class StrategyLike(Protocol):
    """Any class with these two methods is a strategy (subclassing :class:`Strategy` is
    optional)."""

    def setup(self, setup: ControlSetup) -> None: ...

    def step(self, obs: Observation) -> Commands: ...


class ModeTracker:
    """The own setpoint and the shedding sign of every house's present mode, for a strategy
    that moves every house's setpoint.

    In one season (``hvac_mode`` ``"cooling"`` or ``"heating"``) these are two numbers. With
    ``"auto"`` they are per-house arrays from the observed modes, and :meth:`update` sets the
    strategy's setpoint of a house that changed over (and of every house at the first minute)
    to the setpoint its thermostat now uses, so that no cooling setpoint is sent to a house
    that heats.
    """

    def __init__(self, setup: ControlSetup):
        self.setup = setup
        self.mode: np.ndarray | None = None
        self._base = setup.season_setpoint_c
        self._sign = 1.0 if setup.cooling else -1.0

    def initial_setpoint_c(self) -> np.ndarray:
        """Every house's setpoint before the first minute (its season's own) [C]."""
        return np.full(self.setup.n_houses, self._base)

    def update(self, obs: Observation, setpoint_c: np.ndarray) -> tuple[Any, Any]:
        """``(base_c, sign)`` of this minute; resets ``setpoint_c`` (in place) where a house
        changed mode."""
        if self.setup.hvac_mode != "auto":
            return self._base, self._sign
        mode = np.asarray(obs.houses.hvac_mode)
        changed = np.ones(mode.shape, bool) if self.mode is None else mode != self.mode
        if changed.any():
            setpoint_c[changed] = np.asarray(obs.houses.hvac_setpoint_c, float)[changed]
        self.mode = mode.copy()
        return self.setup.base_setpoint_c(mode), self.setup.mode_sign(mode)


class Strategy:
    """Base class of strategies: override :meth:`setup` and :meth:`step`.

    Class attributes
    ----------------
    options : dict
        Option names and their defaults; the scenario's ``[controller.options]`` may set
        these (and no others), with values of the default's type (ints accepted for floats).
    records : tuple of str
        Names of the values :meth:`step` returns in ``Commands.record`` (system table columns
        ``ctl_<name>``).
    reference : str
        Where the strategy comes from (paper, standard, product), shown in comparisons.
    seasons : tuple of str
        The ``houses.hvac_mode`` values the strategy handles; a scenario with another is
        refused before minute 0.
    """

    options: ClassVar[dict[str, Any]] = {}
    records: ClassVar[tuple[str, ...]] = ()
    reference: ClassVar[str] = ""
    seasons: ClassVar[tuple[str, ...]] = ("cooling", "heating", "auto")

    def setup(self, setup: ControlSetup) -> None:
        """Called once before minute 0."""
        self.control_setup = setup

    def step(self, obs: Observation) -> Commands:
        """Called once a period (at its last step); returns the commands for the steps after."""
        return Commands()
