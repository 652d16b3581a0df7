"""EnergyPlus houses stepped minute by minute in lockstep with the bus.

Each house is one EnergyPlus state (``pyenergyplus``, EnergyPlus 25.2) running its own input in
a thread of the building pool. The state runs its warm-up days by itself, then stops at the
start of every timestep (``callback_begin_system_timestep_before_predictor``) until the pool
gives it the minute's on/off statuses, occupants, plug power and hot-water draw; it sets them
through actuators, simulates the minute, and at its end
(``callback_end_zone_timestep_after_zone_reporting``) hands back the zone and tank
temperatures and electric powers its sensors read.

Only one state computes at a time (a process-wide baton, :data:`_BATON`): states running
concurrently in threads of one process were measured to differ from a standalone run by up to
8e-5 C (``../shared/data/energyplus/README.md``), states taking turns are bit-identical to it,
so a house's results do not depend on which houses share its pool (tests/test_energyplus.py
checks it). A pool's houses therefore use one core; a run uses more through more pools.
"""

from __future__ import annotations

import json
import pathlib
import queue
import re
import shutil
import tempfile
import threading
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from pvcosim.houses.energyplus import dwelling as D
from pvcosim.houses.energyplus.runtime import EnergyPlusError, energyplus_api
from pvcosim.timebase import MIN_PER_DAY as D_MIN

#: One EnergyPlus state computes at a time in a process (see the module's docstring).
_BATON = threading.Lock()


#: (output variable, key) the houses report every minute.
SENSORS = {
    "t_zone_c": ("Zone Mean Air Temperature", D.ZONE),
    "p_cool_w": ("Cooling Coil Electricity Rate", "DX Cooling Coil_unit1"),
    "p_heat_w": ("Heating Coil Electricity Rate", "Main DX Heating Coil_unit1"),
    "p_defrost_w": ("Heating Coil Defrost Electricity Rate", "Main DX Heating Coil_unit1"),
    "p_supp_w": ("Heating Coil Electricity Rate", "Supp Heating Coil_unit1"),
    "p_fan_w": ("Fan Electricity Rate", "Supply Fan_unit1"),
    "p_tank_w": ("Water Heater Electricity Rate", "pvcosim_tank"),
    "t_tank_c": ("Water Heater Tank Temperature", "pvcosim_tank"),
    "rtf_cool": ("Cooling Coil Runtime Fraction", "DX Cooling Coil_unit1"),
    "rtf_heat": ("Heating Coil Runtime Fraction", "Main DX Heating Coil_unit1"),
    "q_cool_w": ("Cooling Coil Total Cooling Rate", "DX Cooling Coil_unit1"),
}
#: (component type, control type, key) of every actuator, by pvcosim's name.
ACTUATORS = {
    "sp_cool": ("Zone Temperature Control", "Cooling Setpoint", D.ZONE),
    "sp_heat": ("Zone Temperature Control", "Heating Setpoint", D.ZONE),
    **{name: ("Schedule:Constant", "Schedule Value", name) for name in D.ACTUATED},
}


@dataclass
class _Minute:
    """What the pool gives a house for one minute."""

    sp_cool: float
    sp_heat: float
    tank_sp: float
    occupants: float
    plug_w: float
    dhw_frac: float
    mains_c: float


def first_severe(err_text: str) -> str:
    """The first ``** Severe **`` or ``** Fatal **`` message of an eplusout.err, with its
    continuation lines and its line number in the file."""
    lines = err_text.splitlines()
    for i, line in enumerate(lines):
        if re.search(r"\*\*\s+(Severe|Fatal)\s+\*\*", line):
            more = [ln.strip() for ln in lines[i + 1 : i + 4] if "**   ~~~   **" in ln]
            text = " ".join([line.strip()] + [m.replace("**   ~~~   **", "").strip() for m in more])
            return f"eplusout.err line {i + 1}: {text}"
    return "no severe error in eplusout.err"


class EnergyPlusHouse:
    """One house: an EnergyPlus state in its own thread, stepped a minute at a time.

    Parameters
    ----------
    house_id : int
        The house (named in errors).
    doc : dict
        Its epJSON input (:func:`pvcosim.houses.energyplus.dwelling.house_epjson`).
    epw : path
        The run's weather file (:func:`pvcosim.houses.energyplus.epw.write_epw`).
    workdir : path
        A folder of its own (input and EnergyPlus's outputs).
    """

    def __init__(self, house_id: int, doc: dict, epw: pathlib.Path, workdir: pathlib.Path):
        self.house_id = int(house_id)
        self.workdir = pathlib.Path(workdir)
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.input = self.workdir / f"house{self.house_id}.epJSON"
        self.input.write_text(json.dumps(doc))
        self.epw = pathlib.Path(epw)
        self._in: queue.Queue = queue.Queue(maxsize=1)
        self._out: queue.Queue = queue.Queue(maxsize=1)
        self._have_handles = False
        self._sensor_h: dict[str, int] = {}
        self._actuator_h: dict[str, int] = {}
        self._stopping = False
        self._rc: int | None = None
        self._error: str | None = None
        self.minutes = 0  # minutes stepped after the warm-up
        api = energyplus_api()
        self._api = api
        self._state = api.state_manager.new_state()
        st = self._state
        api.runtime.set_console_output_status(st, False)
        for name, key in SENSORS.values():
            api.exchange.request_variable(st, name, key)
        api.runtime.callback_begin_system_timestep_before_predictor(st, self._begin)
        api.runtime.callback_end_zone_timestep_after_zone_reporting(st, self._end)
        self._thread = threading.Thread(
            target=self._run, name=f"energyplus-house{self.house_id}", daemon=True
        )
        self._ready = threading.Event()
        self._thread.start()

    # ------------------------------------------------------------ in the EnergyPlus thread
    def _run(self) -> None:
        _BATON.acquire()
        try:
            self._rc = self._api.runtime.run_energyplus(
                self._state, ["-w", str(self.epw), "-d", str(self.workdir), str(self.input)]
            )
        finally:
            # a severe error, not a stop the pool asked for; a run period that ended (exit 0)
            # is an error only if the pool asks for another minute (step)
            if self._rc not in (0, None) and not self._stopping:
                self._error = self._error or self._failure_text()
            self._ready.set()
            _BATON.release()
            try:
                self._out.put_nowait(None)  # wake a pool waiting for this minute
            except queue.Full:
                pass

    def _failure_text(self) -> str:
        err = self.workdir / "eplusout.err"
        text = err.read_text(errors="replace") if err.is_file() else ""
        return f"EnergyPlus stopped (exit {self._rc}): {first_severe(text)} ({err})"

    def _get_handles(self) -> bool:
        api, st = self._api.exchange, self._state
        if not api.api_data_fully_ready(st):
            return False
        missing = []
        for k, (name, key) in SENSORS.items():
            h = api.get_variable_handle(st, name, key)
            if h < 0:
                missing.append(f"sensor {name!r} of {key!r}")
            self._sensor_h[k] = h
        for k, (comp, ctrl, key) in ACTUATORS.items():
            h = api.get_actuator_handle(st, comp, ctrl, key)
            if h < 0:
                missing.append(f"actuator {comp}/{ctrl} of {key!r}")
            self._actuator_h[k] = h
        if missing:
            self._error = "EnergyPlus has no " + "; ".join(missing)
            self._stop()
            return False
        self._have_handles = True
        return True

    def _in_run(self) -> bool:
        ex, st = self._api.exchange, self._state
        return not ex.warmup_flag(st) and ex.kind_of_sim(st) == 3  # 3: the weather-file period

    def _begin(self, state) -> None:
        if self._stopping:
            return
        if not self._have_handles and not self._get_handles():
            return
        if not self._in_run():
            return
        if not self._ready.is_set():
            self._ready.set()
        _BATON.release()
        try:
            m = self._in.get()
        finally:
            _BATON.acquire()
        if m is None:
            self._stop()
            return
        ex, st, h = self._api.exchange, self._state, self._actuator_h
        ex.set_actuator_value(st, h["sp_cool"], m.sp_cool)
        ex.set_actuator_value(st, h["sp_heat"], m.sp_heat)
        ex.set_actuator_value(st, h["pvcosim_tank_sp_c"], m.tank_sp)
        ex.set_actuator_value(st, h["pvcosim_occupants"], m.occupants)
        ex.set_actuator_value(st, h["pvcosim_plug_w"], m.plug_w)
        ex.set_actuator_value(st, h["pvcosim_dhw_frac"], m.dhw_frac)
        ex.set_actuator_value(st, h["pvcosim_mains_c"], m.mains_c)

    def _end(self, state) -> None:
        if self._stopping or not self._have_handles or not self._in_run():
            return
        ex, st = self._api.exchange, self._state
        out = {k: ex.get_variable_value(st, h) for k, h in self._sensor_h.items()}
        self.minutes += 1
        self._out.put(out)

    def _stop(self) -> None:
        self._stopping = True
        self._api.runtime.stop_simulation(self._state)

    # ------------------------------------------------------------ in the pool's thread
    def wait_ready(self) -> None:
        """Block until the house has warmed up and waits for its first minute."""
        self._ready.wait()
        if self._error:
            raise EnergyPlusError(f"house {self.house_id}: {self._error}")

    def step(self, minute: _Minute) -> dict[str, float]:
        """Simulate one minute; returns the sensors at its end."""
        if self._error:
            raise EnergyPlusError(f"house {self.house_id}: {self._error}")
        self._in.put(minute)
        out = self._out.get()
        if out is None:
            self._thread.join(timeout=30)
            why = self._error or "EnergyPlus finished its run period before this minute"
            raise EnergyPlusError(f"house {self.house_id}: {why}")
        return out

    def close(self) -> None:
        """Stop the state (mid-run if need be), join its thread, free it."""
        if self._thread.is_alive():
            self._stopping = True
            try:
                self._in.put_nowait(None)
            except queue.Full:
                pass
            self._thread.join(timeout=60)
        if not self._thread.is_alive() and self._state is not None:
            self._api.state_manager.delete_state(self._state)
            self._state = None


def plug_w(p: Mapping[str, np.ndarray], occupants: np.ndarray) -> np.ndarray:
    """Plug, lighting and appliance power [W] as the RC FMU computes it (``plug_w`` of
    fmus/house/house.c): a base load plus per-active-occupant loads."""
    occ = np.maximum(np.asarray(occupants, dtype=float), 0.0)
    appl = (
        p["dishwasher_w_per_person"] + p["fridge_w_per_person"] + p["washer_w_per_person"]
        + p["dryer_w_per_person"] + p["range_w_per_person"]
    )  # fmt: skip
    return p["plug_base_w"] + occ * (
        p["appliance_use_frac"] * appl + p["lighting_w_per_person"] + p["mels_w_per_person"]
    )


class EnergyPlusHouseSet:
    """The houses of a pool in EnergyPlus, with the interface of
    :class:`pvcosim.houses.fmu_set.HouseFmuSet` (``step`` takes the same inputs and returns
    the same outputs).

    Parameters
    ----------
    house_ids : numpy.ndarray
        The houses, in this order.
    params : dict[str, numpy.ndarray]
        :func:`pvcosim.houses.params.house_parameters` of these houses.
    weather : pvcosim.weather.series.Weather
        The run's weather (written as the houses' EPW).
    first_day, days : int
        The run days the states simulate (day 0: the weather's date).
    elevation_m : float
        Site elevation [m].
    warmup_days : int
        EnergyPlus's minimum warm-up days (on the first day's weather, before ``first_day``).
    """

    output_names = ("t_zone_c", "t_tank_c", "p_hvac_kw", "p_dhw_kw", "p_plug_kw", "p_kw",
                    "q_kvar", "q_cool_kw", "rtf_hvac")  # fmt: skip

    def __init__(self, house_ids, params, weather, first_day: int, days: int,
                 elevation_m: float, warmup_days: int = 1, setpoints_c=(23.0, 20.0),
                 first_minute: int | None = None, workdir=None):  # fmt: skip
        from pvcosim.houses.energyplus.epw import write_epw

        self.house_ids = np.asarray(house_ids, dtype=np.int64).reshape(-1)
        self.params = {k: np.asarray(v) for k, v in params.items()}
        self._own_dir = workdir is None
        self.workdir = pathlib.Path(workdir or tempfile.mkdtemp(prefix="pvcosim-ep-"))
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.houses: list[EnergyPlusHouse] = []
        self._closed = False
        #: The run minute of the states' first timestep (midnight of ``first_day``).
        self.first_minute = D_MIN * first_day if first_minute is None else int(first_minute)
        if self.first_minute != D_MIN * first_day:
            raise ValueError(f"EnergyPlus houses start at a midnight: minute {D_MIN * first_day}, "
                             f"not {first_minute}")  # fmt: skip
        self._next = self.first_minute
        # every house's inputs of every minute so far: a checkpoint (EnergyPlus has no state
        # of its own to save) replays them (get_states / set_states)
        self._history: list[np.ndarray] = []
        try:
            epw = self.workdir / "weather.epw"
            d0, d1 = write_epw(epw, weather, first_day, days, elevation_m)
            t_ground = _monthly(weather.t_ground_c)
            run = {
                "location": {
                    "name": "pvcosim site", "latitude": float(weather.latitude),
                    "longitude": float(weather.longitude),
                    "time_zone": float(_tz(weather)), "elevation": float(elevation_m),
                },
                "begin": (d0.month, d0.day), "end": (d1.month, d1.day),
                "t_ground_c": t_ground, "warmup_days": int(warmup_days),
                "sp_cool_c": float(setpoints_c[0]), "sp_heat_c": float(setpoints_c[1]),
            }  # fmt: skip
            base = D.template()
            for j, hid in enumerate(self.house_ids):
                row = {k: float(v[j]) for k, v in self.params.items()}
                doc = D.house_epjson(base, row, run)
                house = EnergyPlusHouse(int(hid), doc, epw, self.workdir / f"house{int(hid)}")
                self.houses.append(house)
                house.wait_ready()  # warm-ups one after another (the baton)
        except BaseException:
            self.close()
            raise
        self._pf = self.params["pf"]

    def __len__(self) -> int:
        return int(self.house_ids.size)

    def step(self, k: int, inputs: Mapping[str, np.ndarray], step_s: float = 60.0):
        """Step every house one minute with the pool's inputs (``hvac_on``, ``hvac_mode``,
        ``dhw_on``, ``occupants``, ``dhw_draw_l_min``, ``t_mains_c``); returns the outputs
        aligned to ``house_ids``."""
        if int(step_s) != 60:
            raise ValueError("EnergyPlus houses step minutes (run.step_s = 60)")
        if int(k) != self._next:
            raise ValueError(f"EnergyPlus houses step their minutes in order: minute "
                             f"{self._next} next, not {k}")  # fmt: skip
        n = len(self)
        on = np.broadcast_to(np.asarray(inputs["hvac_on"], dtype=float), n)
        mode = np.broadcast_to(np.asarray(inputs["hvac_mode"], dtype=float), n)
        dhw = np.broadcast_to(np.asarray(inputs["dhw_on"], dtype=float), n)
        occ = np.broadcast_to(np.asarray(inputs["occupants"], dtype=float), n)
        draw = np.broadcast_to(np.asarray(inputs["dhw_draw_l_min"], dtype=float), n)
        mains = float(inputs["t_mains_c"])
        plug = plug_w(self.params, occ)
        out = {name: np.zeros(n) for name in self.output_names}
        from pvcosim.houses.thermostat import COOLING

        cooling = mode == COOLING
        running = on > 0.5
        rows = np.column_stack([
            np.where(cooling & running, D.COOL_ON_C, D.COOL_OFF_C),
            np.where(~cooling & running, D.HEAT_ON_C, D.HEAT_OFF_C),
            # EnergyPlus sets the tank to its setpoint at its first minute: the drawn start
            # temperature there, the forced on/off afterwards
            np.where(dhw > 0.5, D.TANK_ON_C, D.TANK_OFF_C) if self._history
            else self.params["t_tank_start_c"].astype(float),
            occ, plug, draw / 1000.0 / 60.0 / D.DHW_PEAK_M3_S, np.full(n, mains),
        ])  # fmt: skip
        self._history.append(rows)
        self._next += 1
        for j, house in enumerate(self.houses):
            s = house.step(_Minute(*(float(x) for x in rows[j])))
            p_hvac = s["p_cool_w"] + s["p_heat_w"] + s["p_defrost_w"] + s["p_supp_w"] + s["p_fan_w"]
            out["t_zone_c"][j] = s["t_zone_c"]
            out["t_tank_c"][j] = s["t_tank_c"]
            out["p_hvac_kw"][j] = p_hvac / 1000.0
            out["p_dhw_kw"][j] = s["p_tank_w"] / 1000.0
            out["p_plug_kw"][j] = plug[j] / 1000.0
            out["q_cool_kw"][j] = s["q_cool_w"] / 1000.0
            out["rtf_hvac"][j] = max(s["rtf_cool"], s["rtf_heat"])
        out["p_kw"] = out["p_hvac_kw"] + out["p_dhw_kw"] + out["p_plug_kw"]
        out["q_kvar"] = out["p_kw"] * np.tan(np.arccos(np.clip(self._pf, 1e-6, 1.0)))
        return out

    def get_states(self) -> list[bytes]:
        """Every house's inputs of every minute so far (float64 rows of :class:`_Minute`), in
        the order of ``house_ids``: EnergyPlus saves no state of its own, and a state fed the
        same inputs from the same start is bit-identical (the baton), so they are the state."""
        if not self._history:
            return [b"" for _ in self.houses]
        h = np.stack(self._history)  # minutes x houses x fields
        return [np.ascontiguousarray(h[:, j, :]).tobytes() for j in range(len(self.houses))]

    def set_states(self, states: list[bytes]) -> None:
        """Replay :meth:`get_states` of the same houses (any split) into these fresh states."""
        if len(states) != len(self.houses):
            raise ValueError(f"{len(states)} EnergyPlus states for {len(self.houses)} houses")
        if self._history:
            raise ValueError("EnergyPlus houses take a checkpoint only before their first step")
        fields = len(_Minute.__dataclass_fields__)
        rows = [np.frombuffer(b, dtype=np.float64).reshape(-1, fields) for b in states]
        n_min = {r.shape[0] for r in rows}
        if len(n_min) != 1:
            raise ValueError(f"the checkpoint's EnergyPlus houses hold {sorted(n_min)} minutes")
        for i in range(n_min.pop()):
            self._history.append(np.stack([r[i] for r in rows]))
            for j, house in enumerate(self.houses):
                house.step(_Minute(*(float(x) for x in rows[j][i])))
            self._next += 1

    def close(self) -> None:
        """Stop and free every state; remove the work folder it made (kept when a house failed:
        its error file is named in the error)."""
        if self._closed:
            return
        self._closed = True
        failed = any(h._error for h in self.houses)
        for house in self.houses:
            house.close()
        self.houses = []
        if self._own_dir and not failed:  # a failed house's files stay for its error file
            shutil.rmtree(self.workdir, ignore_errors=True)


def _monthly(t_ground_c: np.ndarray) -> list[float]:
    """Twelve monthly ground temperatures [C]: the run's mean for every month (its ground
    temperature is one value a day, the months outside the run take the run's mean)."""
    mean = float(np.mean(t_ground_c))
    return [mean] * 12


def _tz(weather) -> float:
    import datetime as _dt

    from pvcosim.houses.energyplus.epw import _tz_hours

    return _tz_hours(weather.tz, _dt.date.fromisoformat(weather.date))
