"""What the controller service does around any strategy: the observation in, checked and
enforced commands out.

:class:`StrategyRunner` builds the strategy's
:class:`~pvcosim.control.strategy_api.ControlSetup` from the plan, turns each period's messages
into an :class:`~pvcosim.control.strategy_api.Observation`, calls the strategy and then

1. checks the :class:`~pvcosim.control.strategy_api.Commands` it returned (:func:`check_commands`):
   arrays of one value per house, commands in -1/0/+1, finite setpoints, finite recorded values
   of the declared names. Any problem stops the run: :class:`StrategyFailure` names the
   strategy, the step and its clock time (:meth:`pvcosim.timebase.Clock.step_text`), every
   problem and the houses of a per-house one (:func:`pvcosim.errors.houses_text`); so does an
   exception raised by the strategy, with ``logs/controller.log`` (where its traceback is);
2. enforces what no strategy may break (:func:`enforce`): setpoints are clipped to the houses'
   limits, and a command is kept only for a unit of the matching ramp group - free (not locked
   out) and strictly inside its band at the setpoint it will use, in the other status
   (:func:`pvcosim.control.flexibility.classify`). So no lock-out is broken, no thermostat is
   countermanded and no unit is switched against its band, whatever the strategy asks; what
   was dropped is counted and recorded (``cmd_refused`` in the system table).

The building pool applies the same rule again on whatever it receives
(:func:`pvcosim.houses.thermostat.thermostat_step`), so a controller that is not this service
(a standalone process on the bus) cannot break a band either.
"""

from __future__ import annotations

import datetime as _dt
import math
from typing import Any

import numpy as np

from pvcosim.control import flexibility as fx
from pvcosim.control import voltage_control as vc
from pvcosim.control.feeder_view import feeder_view
from pvcosim.control.strategies import (
    StrategyError,
    declared_records,
    options_of,
    resolve,
)
from pvcosim.control.strategy_api import Commands, ControlSetup, GridState, HouseState, Observation
from pvcosim.errors import StepError, houses_text
from pvcosim.grid import placement
from pvcosim.houses.thermostat import HEATING
from pvcosim.interfaces import inputs_of, strategy_of
from pvcosim.plan import Plan, feeder_of
from pvcosim.timebase import MIN_PER_DAY
from pvcosim.weather.inverter import curve_problems

#: Where the controller service's log, and a failing strategy's traceback, is in a run's
#: results folder (the launcher's ``logs/<service name>.log``).
CONTROLLER_LOG = "logs/controller.log"


class StrategyFailure(StepError):  # noqa: N818 - reads as "the strategy's failure"
    """A strategy raised, or returned commands that are not well formed."""


#: What the house states alone give of an observation (:meth:`StrategyRunner.houses_view`):
#: the houses, their HVAC units and their water heaters.
HousesView = tuple[HouseState, vc.Units, vc.Units]


def check_commands(
    cmd: Any, n: int, records: tuple[str, ...], house: np.ndarray | None = None
) -> tuple[dict[str, Any], list[str]]:
    """The commands as arrays, and every problem of their form (empty when well formed).

    Parameters
    ----------
    cmd : Commands
        What the strategy returned.
    n : int
        Number of houses.
    records : tuple of str
        The strategy's declared record names.
    house : numpy.ndarray of int, shape (n,), optional
        The house ids, named in a per-house problem (default ``1 .. n``).

    Returns
    -------
    (dict, list of str)
        ``hvac``, ``dhw`` (int8, shape (n,)), ``hvac_setpoint_c`` (float array of shape (n,) or
        None), ``v_pred_pu`` (float or None), ``exhausted`` (-1, 0, +1 or None), ``record``
        ({name: float}); and the problems.
    """
    problems: list[str] = []
    out: dict[str, Any] = {
        "hvac": np.zeros(n, np.int8),
        "dhw": np.zeros(n, np.int8),
        "hvac_setpoint_c": None,
        "v_pred_pu": None,
        "exhausted": None,
        "record": {r: math.nan for r in records},
    }
    if not isinstance(cmd, Commands):
        return out, [f"step() must return a Commands, got {type(cmd).__name__}"]
    ids = np.arange(1, n + 1) if house is None else np.asarray(house)
    for unit in ("hvac", "dhw"):
        value = getattr(cmd, unit)
        if value is not None and (a := _unit_commands(unit, value, ids, problems)) is not None:
            out[unit] = a
    if cmd.hvac_setpoint_c is not None:
        out["hvac_setpoint_c"] = _setpoints(cmd.hvac_setpoint_c, ids, problems)
    v = cmd.v_pred_pu
    if v is not None:
        if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
            problems.append(f"v_pred_pu: must be a number or None, got {type(v).__name__}")
        elif not math.isfinite(float(v)):
            problems.append(f"v_pred_pu: must be finite, got {v}")
        else:
            out["v_pred_pu"] = float(v)
    ex = cmd.exhausted
    if ex is not None:
        if isinstance(ex, bool) or not isinstance(ex, int | np.integer) or ex not in (-1, 0, 1):
            problems.append(f"exhausted: must be -1, 0, +1 or None, got {ex!r}")
        else:
            out["exhausted"] = int(ex)
    _check_record(cmd.record, records, out["record"], problems)
    return out, problems


def inverter_commands(cmd: Commands, n_bus: int, allowed: bool) -> tuple[dict | None, list[str]]:
    """A strategy's commands to the PV inverters (``pv_curtailment``, ``volt_var``) as the
    ``data/inverters`` payload's fields, None where it sent neither; and every problem.

    Parameters
    ----------
    cmd : Commands
    n_bus : int
        The feeder's buses (``ControlSetup.bus``).
    allowed : bool
        ``controller.inverter_commands``: without it the PV does not listen, and a command is
        a problem that says so.
    """
    cap, vv = cmd.pv_curtailment, cmd.volt_var
    if cap is None and vv is None:
        return None, []
    if not allowed:
        return None, [
            "pv_curtailment / volt_var: the PV inverters take commands only with "
            "controller.inverter_commands = true in the scenario"
        ]
    problems: list[str] = []
    out: dict[str, Any] = {"p_cap_pu": np.full(n_bus, np.nan), "volt_var_v_pu": None,
                           "volt_var_q": None}  # fmt: skip
    if cap is not None:
        try:
            a = np.broadcast_to(np.asarray(cap, dtype=float), (n_bus,)).copy()
        except (TypeError, ValueError):
            problems.append(f"pv_curtailment: one share or one per bus ({n_bus}), got {cap!r}")
        else:
            given = ~np.isnan(a)
            if np.any(~((a[given] >= 0.0) & (a[given] <= 1.0))):
                problems.append("pv_curtailment: every share must be in [0, 1] (NaN: unchanged)")
            else:
                out["p_cap_pu"] = a
    if vv is not None:
        try:
            v_pts, q_pts = (list(x) for x in vv)
        except (TypeError, ValueError):
            problems.append(f"volt_var: a pair (voltages, reactive powers), got {vv!r}")
        else:
            v_pts = [float(x) if isinstance(x, np.floating | np.integer) else x for x in v_pts]
            q_pts = [float(x) if isinstance(x, np.floating | np.integer) else x for x in q_pts]
            found = curve_problems("volt_var", v_pts, q_pts, (-1.0, 1.0))
            problems += found
            if not found:
                out["volt_var_v_pu"], out["volt_var_q"] = v_pts, q_pts
    return out, problems


def _unit_commands(
    unit: str, value: Any, ids: np.ndarray, problems: list[str]
) -> np.ndarray | None:
    """``hvac`` or ``dhw`` as int8 commands -1/0/+1 of shape (n,); None (and the problem,
    naming the houses, appended) when they are not."""
    n = len(ids)
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as exc:
        problems.append(f"{unit}: not an array ({exc})")
        return None
    if a.shape != (n,):
        problems.append(f"{unit}: must have one command per house, shape ({n},), got {a.shape}")
        return None
    if a.dtype.kind not in "biuf":
        problems.append(f"{unit}: commands must be numbers -1, 0 or +1, got dtype {a.dtype}")
        return None
    bad = ~((a == -1) | (a == 0) | (a == 1))
    if bad.any():
        problems.append(
            f"{unit}: commands must be -1, 0 or +1; {int(bad.sum())} are not "
            f"({houses_text(ids, bad)}: {', '.join(map(str, a[bad][:3].tolist()))})"
        )
        return None
    return a.astype(np.int8)


def _setpoints(sp: Any, ids: np.ndarray, problems: list[str]) -> np.ndarray | None:
    """``hvac_setpoint_c`` as finite floats of shape (n,) (one number broadcast); None (and
    the problem, naming the houses, appended) when it is not."""
    n = len(ids)
    try:
        a = np.asarray(sp, dtype=float)
    except (TypeError, ValueError) as exc:
        problems.append(f"hvac_setpoint_c: not a number or array of numbers ({exc})")
        return None
    if a.ndim == 0:
        if not np.isfinite(a):
            problems.append(f"hvac_setpoint_c: must be a finite number, got {float(a)} (the one "
                            "setpoint of every house)")  # fmt: skip
            return None
        a = np.full(n, float(a))
    if a.shape != (n,):
        problems.append(
            f"hvac_setpoint_c: must be one number or one per house, shape ({n},), got {a.shape}"
        )
        return None
    if not np.isfinite(a).all():
        bad = ~np.isfinite(a)
        problems.append(
            f"hvac_setpoint_c: every setpoint must be a finite number; {int(bad.sum())} are "
            f"not ({houses_text(ids, bad)}: {', '.join(map(str, a[bad][:3].tolist()))})"
        )
        return None
    return a


def _check_record(rec: Any, records: tuple[str, ...], out: dict, problems: list[str]) -> None:
    """Copy the recorded values of the declared names into ``out`` as floats; every other
    name or value is a problem."""
    if not hasattr(rec, "items"):
        problems.append(f"record: must be a mapping of name to number, got {type(rec).__name__}")
        return
    for name, value in rec.items():
        if name not in records:
            problems.append(
                f"record: {name!r} is not one of the strategy's records "
                f"({', '.join(records) or 'none declared'})"
            )
        elif isinstance(value, bool) or not isinstance(
            value, int | float | np.floating | np.integer
        ):
            problems.append(f"record: {name!r} must be a number, got {type(value).__name__}")
        else:
            out[name] = float(value)


def enforce(
    hvac_cmd: np.ndarray,
    dhw_cmd: np.ndarray,
    setpoint_c: np.ndarray | None,
    houses: HouseState,
    setup: ControlSetup,
    groups: tuple[np.ndarray, np.ndarray] | None = None,
) -> dict[str, Any]:
    """Keep only the commands no rule forbids; clip setpoints to the houses' limits.

    Parameters
    ----------
    hvac_cmd, dhw_cmd : numpy.ndarray of int8, shape (n,)
        Well-formed commands (:func:`check_commands`).
    setpoint_c : numpy.ndarray or None
        Requested HVAC setpoints [C] (None: the houses keep theirs).
    houses : HouseState
        The houses after minute k.
    setup : ControlSetup
        Deadbands and setpoint limits.
    groups : (numpy.ndarray, numpy.ndarray), optional
        The HVAC and DHW groups at the houses' own setpoints (the observation's), reused when
        the setpoints do not change.

    Returns
    -------
    dict
        ``hvac``, ``dhw`` (the commands kept), ``hvac_setpoint_c`` (clipped, or None),
        ``hvac_group``, ``dhw_group`` (the groups the commands were judged on: at the new
        setpoints) and ``refused`` (counts: ``hvac``, ``dhw`` commands dropped,
        ``setpoint`` setpoints clipped).

    Notes
    -----
    A command ``c`` of a unit in group ``g`` is kept when ``c = -1`` and ``g = RAMP_DOWN`` or
    ``c = +1`` and ``g = RAMP_UP``: the unit is free (no lock-out left), strictly inside its
    band and in the other status. Everything else - a locked-out unit, a unit at or past a
    bound (its thermostat's), a unit already in the commanded status - is dropped.
    """
    refused = {"hvac": 0, "dhw": 0, "setpoint": 0}
    sp_hvac = houses.hvac_setpoint_c
    if setpoint_c is not None:
        clipped = np.clip(setpoint_c, setup.hvac_setpoint_min_c, setup.hvac_setpoint_max_c)
        refused["setpoint"] = int((clipped != setpoint_c).sum())
        setpoint_c = sp_hvac = clipped
    h = houses
    same = setpoint_c is None or np.array_equal(setpoint_c, h.hvac_setpoint_c)
    if groups is not None and same:
        hvac_group, dhw_group = groups
    else:
        hvac_group = fx.classify(
            h.hvac_on, h.hvac_lockout_s, h.t_zone_c, sp_hvac, setup.hvac_deadband_c, h.hvac_mode
        )
        dhw_group = groups[1] if groups is not None else fx.classify(
            h.dhw_on, h.dhw_lockout_s, h.t_tank_c, h.dhw_setpoint_c, setup.dhw_deadband_c,
            np.full(len(h.house), HEATING),
        )  # fmt: skip
    kept = {}
    for unit, cmd, group in (("hvac", hvac_cmd, hvac_group), ("dhw", dhw_cmd, dhw_group)):
        ok = ((cmd == vc.OFF) & (group == fx.RAMP_DOWN)) | ((cmd == vc.ON) & (group == fx.RAMP_UP))
        refused[unit] = int(((cmd != 0) & ~ok).sum())
        kept[unit] = np.where(ok, cmd, 0).astype(np.int8)
    return {
        "hvac": kept["hvac"],
        "dhw": kept["dhw"],
        "hvac_setpoint_c": setpoint_c,
        "hvac_group": hvac_group,
        "dhw_group": dhw_group,
        "refused": refused,
    }


def _regulator(scenario: dict) -> tuple[int, int] | None:
    """``(from_bus, to_bus)`` of the scenario's step voltage regulator, None without one."""
    svr = scenario["grid"]["svr"]
    return (int(svr["from_bus"]), int(svr["to_bus"])) if svr["enabled"] else None


class StrategyRunner:
    """The strategy of a run, wrapped: setup from the plan, one call per controller period
    (``controller.period_s``), at the last step k of each.

    Parameters
    ----------
    plan : Plan
        The run's plan (``controller.strategy``, ``controller.options``).
    strategy : object, optional
        An instance to run instead of the scenario's (tests).

    Raises
    ------
    StrategyError
        The strategy cannot be found or its setup raised.
    """

    def __init__(self, plan: Plan, strategy: Any = None):
        s = plan.scenario
        c, h = s["controller"], s["houses"]
        self.plan = plan
        self.name = strategy_of(s)
        path = c.get("pythonpath", ())
        cls = type(strategy) if strategy is not None else resolve(self.name, pythonpath=path)
        self.strategy = strategy if strategy is not None else cls()
        self.records = declared_records(cls)
        self.commands_inverters = ("inverters", "controller") in inputs_of(s, "pv")
        feeder = feeder_of(s)
        hb = np.asarray(plan.house_bus, dtype=np.int64)
        loading = placement.house_loading(s, feeder, hb)
        self.bus_index_of_house = loading.bus_index
        self.control = feeder.index_of(int(c["control_bus"]))
        self.pf = loading.power_factor
        self.scale = loading.scale
        self._weather = None
        self._weather_start = None
        n = len(hb)
        self.setup = ControlSetup(
            strategy=self.name,
            house=np.arange(1, n + 1, dtype=np.int64),
            house_bus=hb,
            bus=np.asarray(feeder.bus, dtype=np.int64),
            control_bus=int(c["control_bus"]),
            v_target_pu=float(c["setpoint_pu"]),
            v_lower_pu=float(c["setpoint_pu"] - c["deadband_pu"]),
            v_upper_pu=float(c["setpoint_pu"] + c["deadband_pu"]),
            hvac_setpoint_c=float(h["hvac_setpoint_c"]),
            hvac_setpoint_min_c=float(h["hvac_setpoint_min_c"]),
            hvac_setpoint_max_c=float(h["hvac_setpoint_max_c"]),
            hvac_deadband_c=float(h["deadband_c"]),
            dhw_deadband_c=float(h["dhw_deadband_c"]),
            min_on_min=int(h["min_on_min"]),
            min_off_min=int(h["min_off_min"]),
            cooling=h["hvac_mode"] != "heating",
            hvac_mode=str(h["hvac_mode"]),
            hvac_heating_setpoint_c=float(h["hvac_heating_setpoint_c"]),
            house_scale=loading.house_scale,
            power_factor=self.pf,
            seed=int(s["run"]["seed"]),
            first_minute=plan.clock.t_s(plan.clock.first_step) // 60,
            last_minute=plan.clock.t_s(plan.clock.first_step + plan.clock.steps) // 60,
            record_from=plan.clock.t_s(plan.clock.record_from) // 60,
            start=self.weather().start(),
            options=options_of(self.name, dict(c["options"]), path) if strategy is None else {},
            scenario=s,
            forecast=self.forecast,
            feeder=feeder_view(
                feeder, hb, loading.house_scale, self.pf, int(c["control_bus"]), _regulator(s)
            ),
            period_s=plan.schedule.controller_period_s,
            step_s=plan.clock.step_s,
        )
        try:
            self.strategy.setup(self.setup)
        except Exception as exc:  # noqa: BLE001 - the user's code: report, never a traceback
            raise StrategyError(
                f"strategy {self.name!r}: setup() failed: {type(exc).__name__}: {exc}"
            ) from exc

    def strategy_state(self) -> bytes:
        """The strategy object, pickled (its references to the run's :class:`ControlSetup`
        and its feeder view are kept as references, so a resumed controller hands its own)."""
        import io
        import pickle

        setup = self.setup

        class _Pickler(pickle.Pickler):
            def persistent_id(self, obj):
                return "setup" if obj is setup else "feeder" if obj is setup.feeder else None

        buf = io.BytesIO()
        try:
            _Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(self.strategy)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            raise StrategyFailure(
                f"strategy {self.name!r}: cannot be saved in a checkpoint (pickle: {exc})"
            ) from exc
        return buf.getvalue()

    def restore_strategy(self, blob: bytes) -> None:
        """Take up the strategy of :meth:`strategy_state`."""
        import io
        import pickle

        setup = self.setup

        class _Unpickler(pickle.Unpickler):
            def persistent_load(self, pid):
                if pid in ("setup", "feeder"):
                    return setup if pid == "setup" else setup.feeder
                raise pickle.UnpicklingError(f"unknown persistent id {pid!r}")

        self.strategy = _Unpickler(io.BytesIO(blob)).load()

    def weather(self):
        """The run's weather, as the orchestrator publishes it (loaded once, when needed)."""
        if self._weather is None:
            from pvcosim.weather.sources import load_weather

            s = self.plan.scenario
            self._weather = load_weather(
                dict(s["weather"]), s["run"]["seed"], self.plan.clock.data_span()[1]
            )
        return self._weather

    def forecast(self, minute: int, horizon_min: int) -> dict[str, np.ndarray]:
        """The weather of minutes ``minute+1 .. minute+horizon_min`` (within the run)."""
        from pvcosim.interfaces import WEATHER_FIELDS

        end = self.setup.last_minute
        ms = np.arange(minute + 1, min(minute + 1 + int(horizon_min), end), dtype=np.int64)
        idx = np.mod(ms, MIN_PER_DAY, where=ms < 0, out=ms.copy())  # data_minute, vectorised
        w = self.weather()
        return {f: np.asarray(getattr(w, f), float)[idx] for f in WEATHER_FIELDS}

    def houses_view(self, h: dict[str, np.ndarray]) -> HousesView:
        """The part of an observation that the house states alone give: the houses and
        their HVAC and water-heater unit groups. The controller computes it as soon as the
        pools' messages are in, while the grid still solves (``ControllerService.prepare``)."""
        houses = HouseState.from_arrays(h)
        st = self.setup
        hvac = vc.Units.from_state(
            houses.hvac_on, houses.hvac_lockout_s, houses.t_zone_c, houses.hvac_setpoint_c,
            st.hvac_deadband_c, houses.hvac_mode, houses.p_hvac_nom_kw,
        )  # fmt: skip
        dhw = vc.Units.from_state(
            houses.dhw_on, houses.dhw_lockout_s, houses.t_tank_c, houses.dhw_setpoint_c,
            st.dhw_deadband_c, np.full(len(houses.house), HEATING), houses.p_dhw_nom_kw,
        )  # fmt: skip
        return houses, hvac, dhw

    def minute_of(self, step: int) -> int:
        """The minute that holds the end of ``step`` (the strategy's ``obs.minute``): the step
        itself at 60-s steps, the minute it lies in at shorter ones, its last minute at longer
        ones."""
        return (self.plan.clock.t_s(step + 1) - 1) // 60

    def observe(
        self,
        step: int,
        h: dict[str, np.ndarray] | None,
        grid: dict | None,
        weather: dict | None,
        view: HousesView | None = None,
    ) -> Observation:
        """The observation after step ``step`` from the gathered messages (``view``: the
        :meth:`houses_view` of ``h``, if already made; ``h`` is then not read)."""
        houses, hvac, dhw = self.houses_view(h) if view is None else view
        gs = None
        if grid is not None:
            b = self.bus_index_of_house[houses.house - 1]
            v = np.asarray(grid["v_pu"], float)
            gs = GridState(
                bus=np.asarray(grid["bus"]),
                v_pu=v,
                v_control_pu=float(v[self.control]),
                v_house_pu=v[b],
                tap=grid.get("tap"),
                sens_pu_per_kw=vc.house_sensitivity(
                    grid["dv_dp_pu_per_kw"], grid["dv_dq_pu_per_kvar"], b, self.scale, self.pf
                ),
                dv_dp_pu_per_kw=np.asarray(grid["dv_dp_pu_per_kw"], float),
                dv_dq_pu_per_kvar=np.asarray(grid["dv_dq_pu_per_kvar"], float),
                p_pv_kw=np.asarray(grid["p_pv_kw"], float),
                p_load_kw=np.asarray(grid["p_load_kw"], float),
            )
        minute = self.minute_of(step)
        t_s = self.plan.clock.t_s(step)
        return Observation(
            minute=minute,
            time=self.setup.time_of(minute),
            minute_of_day=int(minute % MIN_PER_DAY),
            houses=houses,
            hvac=hvac,
            dhw=dhw,
            grid=gs,
            weather=dict(weather or {}),
            step=int(step),
            t_s=t_s,
            step_time=self.setup.start + _dt.timedelta(seconds=t_s),
        )

    def step(
        self,
        step: int,
        h: dict[str, np.ndarray] | None,
        grid: dict | None,
        weather: dict | None,
        view: HousesView | None = None,
    ) -> dict[str, dict]:
        """The ``flex`` and ``commands`` payloads after step ``step`` (``view``: see
        :meth:`observe`).

        Raises
        ------
        StrategyFailure
            The strategy raised (the message names ``logs/controller.log``, where the service
            logs its traceback), or its commands are malformed (every problem named, with the
            houses of a per-house one); either names the step and its clock time.
        """
        obs = self.observe(step, h, grid, weather, view)
        where = f"strategy {self.name!r} at {self.plan.clock.step_text(step)}"
        try:
            cmd = self.strategy.step(obs)
        except Exception as exc:  # noqa: BLE001 - the user's code: report, never a traceback
            raise StrategyFailure(
                f"{where}: step() raised {type(exc).__name__}: {exc} (its traceback: "
                f"{CONTROLLER_LOG} in the results folder)"
            ) from exc
        n = len(obs.houses.house)
        clean, problems = check_commands(cmd, n, self.records, obs.houses.house)
        inverters, more = inverter_commands(cmd, len(self.setup.bus), self.commands_inverters)
        problems += more
        if problems:
            raise StrategyFailure(f"{where}: malformed commands: " + "; ".join(problems))
        kept = enforce(
            clean["hvac"], clean["dhw"], clean["hvac_setpoint_c"], obs.houses, self.setup,
            groups=(obs.hvac.group, obs.dhw.group),
        )  # fmt: skip
        houses = obs.houses
        flex = flexibility_payload(
            kept["hvac_group"], kept["dhw_group"], houses, kept["hvac"], kept["dhw"]
        )
        sp = kept["hvac_setpoint_c"]
        flex["v_pred_pu"] = clean["v_pred_pu"]
        flex["exhausted"] = clean["exhausted"]
        flex["hvac_setpoint_c"] = float(np.mean(houses.hvac_setpoint_c if sp is None else sp))
        flex["refused"] = kept["refused"]
        flex["record"] = clean["record"]
        commands = {
            "house": houses.house,
            "hvac_cmd": kept["hvac"],
            "dhw_cmd": kept["dhw"],
            "hvac_setpoint_c": sp,
        }
        if self.commands_inverters:  # what the strategy sent now, NaN / null: unchanged
            none = {"p_cap_pu": np.full(len(self.setup.bus), np.nan), "volt_var_v_pu": None,
                    "volt_var_q": None}  # fmt: skip
            return {"flex": flex, "commands": commands,
                    "inverters": {"bus": self.setup.bus, **(inverters or none)}}  # fmt: skip
        return {"flex": flex, "commands": commands}

    def idle(self) -> dict[str, dict]:
        """Nothing to sort yet (no house state): no flexibility, no command, no setpoint."""
        flex = {f"{kind}_{u}_{d}_kw": 0.0 for kind in ("flex", "used")
                for u in ("hvac", "dhw") for d in ("up", "down")}  # fmt: skip
        flex["groups"] = {}
        flex["v_pred_pu"] = None
        flex["exhausted"] = None
        flex["hvac_setpoint_c"] = self.setup.hvac_setpoint_c
        flex["refused"] = {"hvac": 0, "dhw": 0, "setpoint": 0}
        flex["record"] = {r: math.nan for r in self.records}
        n = self.setup.n_houses
        none = np.zeros(n, dtype=np.int8)
        commands = {"house": self.setup.house, "hvac_cmd": none, "dhw_cmd": none,
                    "hvac_setpoint_c": None}  # fmt: skip
        if self.commands_inverters:
            unchanged = {"bus": self.setup.bus, "p_cap_pu": np.full(len(self.setup.bus), np.nan),
                         "volt_var_v_pu": None, "volt_var_q": None}  # fmt: skip
            return {"flex": flex, "commands": commands, "inverters": unchanged}
        return {"flex": flex, "commands": commands}


def flexibility_payload(
    hvac_group: np.ndarray,
    dhw_group: np.ndarray,
    houses: HouseState,
    hvac_cmd: np.ndarray,
    dhw_cmd: np.ndarray,
) -> dict[str, Any]:
    """Available flexibility of the ramp groups and the flexibility the commands use [kW,
    nominal] (the ``flex_*``, ``used_*`` and ``groups`` fields of ``data/flex``)."""
    out: dict[str, Any] = {}
    for unit, group, p_nom, cmd in (
        ("hvac", hvac_group, houses.p_hvac_nom_kw, hvac_cmd),
        ("dhw", dhw_group, houses.p_dhw_nom_kw, dhw_cmd),
    ):
        up, down = fx.available_flexibility(group, p_nom)
        out[f"flex_{unit}_up_kw"] = up
        out[f"flex_{unit}_down_kw"] = down
        p = np.asarray(p_nom, float)
        out[f"used_{unit}_up_kw"] = float(p[cmd == vc.ON].sum())
        out[f"used_{unit}_down_kw"] = float(p[cmd == vc.OFF].sum())
    out["groups"] = {
        **{f"hvac_{g}": int((hvac_group == i).sum()) for i, g in enumerate(fx.GROUP_NAMES)},
        **{f"dhw_{g}": int((dhw_group == i).sum()) for i, g in enumerate(fx.GROUP_NAMES)},
    }
    return out


__all__ = [
    "StrategyFailure",
    "StrategyRunner",
    "check_commands",
    "enforce",
    "flexibility_payload",
    "strategy_of",
]
