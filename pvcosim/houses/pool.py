"""The houses of one building pool: thermostats, anti-cycling timers and house FMUs.

Pure of any bus: the building pool service wraps it (subscribe, step, publish), and calibration
and benchmarks step it in-process. Each step k of ``run.step_s`` seconds: decide every HVAC and
water-heater status from the deadband thermostats, the anti-cycling timers (in seconds) and the
controller's commands of k-1 (never breaking a lock-out), step every FMU over
``[k, k + 1) * step_s`` s with the step's weather, occupancy and hot-water draws, count the
timers down by the step. The pre-warm-up days before the run step minutes (60 s) whatever the
run's step: they only bring the envelope to its periodic state.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pvcosim.houses.fmu_set import HouseFmuSet
from pvcosim.houses.occupancy import dhw_draws_at_step, occupancy_schedules
from pvcosim.houses.params import COILS, house_parameters
from pvcosim.houses.thermostat import (
    COOLING,
    HEATING,
    changeover,
    count_down,
    initial_mode,
    thermostat_step,
)
from pvcosim.scenario_keys import setting
from pvcosim.timebase import (
    MIN_PER_DAY,
    S_PER_DAY,
    data_minute,
    data_span,
    data_step,
    minute_bounds,
)

# Weather fields the house FMU takes (the names of the weather message and of its inputs): the
# sun position for the per-facade window and wall gains, the ground temperature for the slab.
WEATHER_INPUTS = (
    "t_out_c", "rh_pct", "ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_mains_c",
    "sun_zenith_deg", "sun_azimuth_deg", "t_ground_c",
)  # fmt: skip


#: The per-house arrays that carry the pool from one step to the next (besides the FMUs).
_STATE_ARRAYS = (
    "hvac_on", "dhw_on", "hvac_lock", "dhw_lock", "hvac_mode", "sp_cool", "sp_heat", "dhw_sp",
    "t_zone", "t_tank",
)  # fmt: skip


class HousePool:
    """A set of houses stepped together.

    Parameters
    ----------
    scenario : dict
        A validated scenario (``houses`` and ``run`` tables are used).
    house_ids : numpy.ndarray of int
        The houses of this pool.
    house_bus : numpy.ndarray of int
        Bus of every house of the run (``house_bus[id - 1]``).
    fmu_path : path, optional
        The built house FMU (default: build or reuse the cached one).
    """

    def __init__(self, scenario: dict[str, Any], house_ids, house_bus, fmu_path=None, prewarm=True):
        self.h = scenario["houses"]
        self.ids = np.asarray(house_ids, dtype=np.int64)
        n = len(self.ids)
        seed = scenario["run"]["seed"]
        #: Length of the run's steps [s] (``run.step_s``).
        self.step_s = int(setting(scenario, "run.step_s"))
        #: Anti-cycling minimum on and off times [s] (``houses.min_on_min``/``min_off_min``).
        self.min_on_s = 60 * int(self.h["min_on_min"])
        self.min_off_s = 60 * int(self.h["min_off_min"])
        b = minute_bounds(scenario)
        lo, hi = data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])
        # eq (2)'s realised-to-ideal factor of the pool's engine
        realised = self.h["energyplus"]["nmax_realised"] if self.h["model"] == "energyplus" \
            else self.h["nmax_realised"]  # fmt: skip
        self.params = house_parameters(
            seed,
            self.ids,
            deadband_c=float(self.h["deadband_c"]),
            nmax_realised=float(realised),
            orientation=str(self.h["orientation"]),
            azimuth_deg=float(self.h["azimuth_deg"]),
        )
        # The RC coil's model (houses.coil; the EnergyPlus houses have EnergyPlus's own).
        self.params["coil_model"] = np.full(n, COILS[str(self.h["coil"])])
        # The heat pump's capacity rise after a start (cycling losses), a scenario choice.
        self.params["tau_start_s"] = np.full(n, float(self.h["hvac_start_tau_s"]))
        # The load power factor of every house (its reactive power, q_kvar): the scenario's
        # grid.power_factor, which also scales the houses to their buses (one number).
        self.params["pf"] = np.full(n, float(scenario["grid"]["power_factor"]))
        self.seed = seed
        # The schedules of one day at a time (a year of 100 houses would hold 2 x 52 million
        # values otherwise); each day's are the same as those of a whole-span draw.
        self._sched_day: int | None = None
        # ((day, part), the draws at step_s of an hour (below 60 s) or a day (above))
        self._step_sched: tuple[tuple[int, int], np.ndarray] | None = None
        self._schedules_of_day(lo // MIN_PER_DAY)
        self.n_persons = self._sched["n_persons"]
        #: "rc", "energyplus" or "fmu" (``houses.model``).
        self.model = self.h["model"]
        # The minute the houses' first step simulates: the prewarm's first minute (an
        # EnergyPlus state starts at a midnight, so its pool steps from there).
        self.start_minute = b["prewarm_from"] if prewarm else b["first"]
        if self.model == "energyplus":
            self.start_minute = MIN_PER_DAY * (b["prewarm_from"] // MIN_PER_DAY)
        self.fmus = self._house_models(scenario, fmu_path, b)
        self.bus_of = np.asarray(house_bus)[self.ids - 1]
        #: "cooling", "heating" or "auto" (each house changes over by its own temperatures).
        self.season = self.h["hvac_mode"]
        mode = HEATING if self.season == "heating" else COOLING
        self.hvac_mode = np.full(n, mode, dtype=np.int64)
        self._mode_set = self.season != "auto"  # auto: set from the first minute's weather
        self.dhw_mode = np.full(n, HEATING, dtype=np.int64)
        self.hvac_on = np.zeros(n, dtype=bool)
        self.dhw_on = np.zeros(n, dtype=bool)
        self.hvac_lock = np.zeros(n, dtype=np.int64)  # lock-out left [s]
        self.dhw_lock = np.zeros(n, dtype=np.int64)
        # the setpoint of each mode (hvac_sp: the one of the present mode)
        self.sp_cool = np.full(n, float(self.h["hvac_setpoint_c"]))
        self.sp_heat = np.full(n, float(self.h["hvac_heating_setpoint_c"]))
        self.dhw_sp = np.full(n, self.h["dhw_setpoint_c"])
        self.t_zone = np.asarray(self.params["t_zone_start_c"], dtype=float).copy()
        self.t_tank = np.asarray(self.params["t_tank_start_c"], dtype=float).copy()
        self.p_hvac_nom = np.asarray(self.params["p_hvac_nom_kw"], dtype=float)
        self.p_dhw_nom = np.asarray(self.params["p_dhw_nom_kw"], dtype=float)
        self._cmd_index: np.ndarray | None = None
        if prewarm and self.start_minute < b["first"]:
            self.prewarm(scenario, self.start_minute, b["first"], hi)

    def _house_models(self, scenario: dict[str, Any], fmu_path, b: dict[str, int]):
        """The pool's house models: one instance or state per house (``houses.model``)."""
        from pvcosim.houses.build import build_house_fmu

        if self.model == "rc":
            return HouseFmuSet(fmu_path or build_house_fmu(), self.ids, self.params)
        if self.model == "fmu":
            from pvcosim.houses.generic import MappedFmuSet

            f = self.h["fmu"]
            return MappedFmuSet(f["path"], self.ids, self.params, f["variables"],
                                bool(f["set_parameters"]))  # fmt: skip
        from pvcosim.houses.energyplus.engine import EnergyPlusHouseSet
        from pvcosim.weather.sources import load_weather

        first_day = self.start_minute // MIN_PER_DAY
        last_day = -(-b["end"] // MIN_PER_DAY)  # one past the last day with a run minute
        # the run's own data minutes (the EPW's minutes after the run's end, never simulated,
        # repeat its last one: pvcosim.houses.energyplus.epw.write_epw)
        _lo, hi = data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])
        weather = load_weather(dict(scenario["weather"]), scenario["run"]["seed"], hi)
        ep = self.h["energyplus"]
        return EnergyPlusHouseSet(
            self.ids, self.params, weather, first_day, last_day - first_day,
            elevation_m=float(ep["elevation_m"]), warmup_days=int(ep["warmup_days"]),
            setpoints_c=(self.h["hvac_setpoint_c"], self.h["hvac_heating_setpoint_c"]),
            first_minute=self.start_minute,
        )  # fmt: skip

    def prewarm(self, scenario: dict[str, Any], start: int, stop: int, data_end: int) -> None:
        """Step the houses alone from minute ``start`` to ``stop - 1``: thermostats only, no
        commands, the scenario's own weather and schedules (the first day repeated before
        minute 0), like EnergyPlus's warm-up days before it reports. The envelope's slow nodes
        (slab, furniture, interior mass: hours to days) reach the periodic state of the day
        for the cost of the FMU steps alone; nothing is published."""
        from pvcosim.weather.sources import load_weather

        # Only the data minutes these steps use (the first day, for steps before minute 0):
        # not the whole span of a long run.
        need = max(stop, MIN_PER_DAY if start < 0 else 0)
        weather = load_weather(
            dict(scenario["weather"]), scenario["run"]["seed"], min(data_end, need)
        )
        for minute in range(start, stop):
            self.step(minute, weather.at(data_minute(minute)), None, step_s=60)

    def commands_for_me(self, msg: dict[str, Any] | None):
        """(hvac_cmd, dhw_cmd, setpoint or None) of this pool's houses from a commands message."""
        n = len(self.ids)
        if msg is None or len(msg["house"]) == 0:
            return np.zeros(n, np.int64), np.zeros(n, np.int64), None
        if self._cmd_index is None:
            pos = {int(h): i for i, h in enumerate(msg["house"])}
            self._cmd_index = np.array([pos[int(h)] for h in self.ids], dtype=np.int64)
        i = self._cmd_index
        sp = msg.get("hvac_setpoint_c")  # null: no setpoint sent, every house keeps its own
        if sp is not None:  # only the setpoints the occupants accept, whoever sent them
            sp = np.clip(
                np.asarray(sp)[i], self.h["hvac_setpoint_min_c"], self.h["hvac_setpoint_max_c"]
            )
        return np.asarray(msg["hvac_cmd"])[i], np.asarray(msg["dhw_cmd"])[i], sp

    def step(
        self, k: int, weather: dict[str, float], commands: dict | None, step_s: int | None = None
    ) -> dict:
        """Advance step ``k`` (of ``step_s`` seconds, default the run's); returns the houses'
        state (the ``houses`` payload)."""
        step_s = self.step_s if step_s is None else int(step_s)
        hvac_cmd, dhw_cmd, sp = self.commands_for_me(commands)
        h = self.h
        take = np.ones(len(self.ids), dtype=bool)  # the houses the commands are meant for
        if self.season == "auto":
            take = ~self._changeover(float(weather["t_out_c"]))  # not one that changed over
            hvac_cmd = np.where(take, hvac_cmd, 0)
        if sp is not None:  # the setpoint of each house's present mode
            cooling = self.hvac_mode == COOLING
            self.sp_cool = np.where(take & cooling, sp, self.sp_cool)
            self.sp_heat = np.where(take & ~cooling, sp, self.sp_heat)
        hvac_sp = self.hvac_sp
        self.hvac_on, self.hvac_lock, _ = thermostat_step(
            self.hvac_on, self.hvac_lock, self.t_zone, hvac_sp, h["deadband_c"],
            self.hvac_mode, hvac_cmd, self.min_on_s, self.min_off_s,
        )  # fmt: skip
        self.dhw_on, self.dhw_lock, _ = thermostat_step(
            self.dhw_on, self.dhw_lock, self.t_tank, self.dhw_sp, h["dhw_deadband_c"],
            self.dhw_mode, dhw_cmd, self.min_on_s, self.min_off_s,
        )  # fmt: skip
        occupants, draw = self._schedule_at(k, step_s)
        fmu_in = {name: float(weather[name]) for name in WEATHER_INPUTS}
        fmu_in["hvac_on"] = self.hvac_on.astype(float)
        fmu_in["hvac_mode"] = self.hvac_mode.astype(float)
        fmu_in["dhw_on"] = self.dhw_on.astype(float)
        fmu_in["occupants"] = occupants
        fmu_in["dhw_draw_l_min"] = draw
        out = self.fmus.step(k, fmu_in, float(step_s))
        self.t_zone = out["t_zone_c"]
        self.t_tank = out["t_tank_c"]
        # Lock-out left once this step has passed (what the controller sorts on).
        self.hvac_lock = count_down(self.hvac_lock, step_s)
        self.dhw_lock = count_down(self.dhw_lock, step_s)
        return {
            "house": self.ids,
            "bus": self.bus_of,
            "p_kw": out["p_kw"],
            "q_kvar": out["q_kvar"],
            "p_hvac_kw": out["p_hvac_kw"],
            "p_dhw_kw": out["p_dhw_kw"],
            "t_zone_c": out["t_zone_c"],
            "t_tank_c": out["t_tank_c"],
            "hvac_on": self.hvac_on,
            "dhw_on": self.dhw_on,
            "hvac_lockout_s": self.hvac_lock,
            "dhw_lockout_s": self.dhw_lock,
            "hvac_mode": self.hvac_mode,
            "hvac_setpoint_c": hvac_sp,
            "dhw_setpoint_c": self.dhw_sp,
            "p_hvac_nom_kw": self.p_hvac_nom,
            "p_dhw_nom_kw": self.p_dhw_nom,
            "occupants": fmu_in["occupants"],
        }

    def state(self) -> dict[str, Any]:
        """Everything that carries one step to the next, per house (``house`` ids, FMU
        states, thermostat statuses, timers, modes and setpoints), for a checkpoint."""
        return {
            "house": self.ids.copy(),
            "fmu": self.fmus.get_states(),
            "mode_set": self._mode_set,
            **{k: getattr(self, k).copy() for k in _STATE_ARRAYS},
        }

    def set_state(self, states: list[dict[str, Any]]) -> None:
        """Take up the houses of this pool from the :meth:`state` of one or more pools (any
        split of the same houses)."""
        where: dict[int, tuple[dict[str, Any], int]] = {}
        for st in states:
            for j, h in enumerate(st["house"]):
                where[int(h)] = (st, j)
        missing = [int(h) for h in self.ids if int(h) not in where]
        if missing:
            raise ValueError(f"the checkpoint holds no state of houses {missing[:5]}")
        picks = [where[int(h)] for h in self.ids]
        self.fmus.set_states([st["fmu"][j] for st, j in picks])
        for k in _STATE_ARRAYS:
            setattr(self, k, np.array([st[k][j] for st, j in picks], dtype=states[0][k].dtype))
        self._mode_set = all(st["mode_set"] for st in states)
        self._cmd_index = None

    def _schedule_at(self, k: int, step_s: int) -> tuple[np.ndarray, np.ndarray]:
        """Active occupants and hot-water draw [L/min, mean over the step] of step ``k`` of
        ``step_s`` seconds. At 60 s the minute's values; otherwise the draws at the step
        (:func:`pvcosim.houses.occupancy.dhw_draws_at_step`: a fixture's flow for part of a
        minute below 60 s, the mean of the step's minutes above) and the occupants of the
        minute the step lies in (below 60 s) or their mean over the step's minutes (above).
        The draws at sub-minute steps are made an hour at a time (a day of 1-s steps would hold
        86,400 values a house), above a minute a day at a time (8-minute steps do not divide
        an hour)."""
        if step_s == 60:
            d = data_minute(k)
            sched = self._schedules_of_day(d // MIN_PER_DAY)
            i = d % MIN_PER_DAY
            return sched["occupants"][:, i], sched["dhw_draw_l_min"][:, i]
        d = data_step(k, step_s)
        day, t = divmod(d * step_s, S_PER_DAY)  # the step's start [s into its day]
        sched = self._schedules_of_day(day)
        m0, n = t // 60, max(1, step_s // 60)  # the step's minutes of the day
        occupants = np.asarray(sched["occupants"][:, m0 : m0 + n], dtype=float).mean(axis=1)
        chunk_s = 3600 if step_s < 60 else S_PER_DAY
        part = t // chunk_s
        if self._step_sched is None or self._step_sched[0] != (day, part):
            lo, n_min = part * chunk_s // 60, chunk_s // 60
            draw = dhw_draws_at_step(
                sched["dhw_draw_l_min"][:, lo : lo + n_min], self.seed, self.ids,
                MIN_PER_DAY * day + lo, step_s,
            )  # fmt: skip
            self._step_sched = ((day, part), draw)
        return occupants, self._step_sched[1][:, (t - chunk_s * part) // step_s]

    def _schedules_of_day(self, day: int) -> dict[str, np.ndarray]:
        """Occupancy and hot-water draws of data day ``day`` (minutes ``1440 day ..``)."""
        if day != self._sched_day:
            self._sched = occupancy_schedules(self.seed, self.ids, MIN_PER_DAY, MIN_PER_DAY * day)
            self._sched_day = day
        return self._sched

    @property
    def hvac_sp(self) -> np.ndarray:
        """Every house's HVAC setpoint in its present mode [C]."""
        return np.where(self.hvac_mode == COOLING, self.sp_cool, self.sp_heat)

    def _changeover(self, t_out_c: float) -> np.ndarray:
        """Auto mode: every house's mode for this minute; returns the houses that changed
        over."""
        if not self._mode_set:  # the first minute: from the outdoor air
            m0 = initial_mode(t_out_c, float(self.h["hvac_heating_setpoint_c"]),
                              float(self.h["hvac_setpoint_c"]))  # fmt: skip
            self.hvac_mode[:] = m0
            self._mode_set = True
        new = changeover(
            self.hvac_mode, self.hvac_on, self.t_zone, t_out_c, self.sp_heat, self.sp_cool,
            float(self.h["deadband_c"]),
        )  # fmt: skip
        changed = new != self.hvac_mode
        self.hvac_mode = new
        return changed

    def close(self) -> None:
        self.fmus.close()
