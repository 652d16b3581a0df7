"""Run metrics, accumulated step by step as the recorder takes each step's rows (never the
whole run in memory): the ANSI C84.1 excursion and the voltage extremes at every bus, HVAC
cycles, comfort (:mod:`pvcosim.results.comfort`), starts, energy shifted and rebound
(:mod:`pvcosim.results.shifting`), tap operations (:class:`Metrics`), and a row of them per day
for ``days.csv`` (:class:`DailyMetrics`). The one place these metrics are computed: the run
summary, ``metrics.json``, ``pvcosim compare`` and the studies read them from here
(:mod:`pvcosim.results.summary`); docs/results.md lists their definitions."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.compute  # noqa: F401 - used as pa.compute
import pyarrow.ipc  # noqa: F401 - imported here, not lazily at the first minute

from pvcosim.houses.thermostat import HEATING, against_band
from pvcosim.results.comfort import Comfort
from pvcosim.results.phases import PhaseMetrics
from pvcosim.results.shifting import Shifting

# ANSI C84.1 range A service voltage limits (paper sec 1 and 4.3) [p.u.]
ANSI_LOW_PU = 0.95
ANSI_HIGH_PU = 1.05


class Metrics:
    """Run metrics accumulated step by step (never needs the whole run in memory).

    Parameters
    ----------
    n_houses : int
    deadband_c, dhw_deadband_c : float
        Full thermostat deadbands of the HVAC and the water heaters [C].
    svr : bool
        Whether the feeder has a regulator (tap operations are then counted).
    monitored_bus : int
        The bus whose ANSI excursion is accumulated.
    auto_range_c : (float, float), optional
        With ``houses.hvac_mode = "auto"``: the heating setpoint and the cooling setpoint [C].
        A zone between the two bands (the changeover deadband) is then not outside its band:
        the zone excursion counts below the heating band and above the cooling band only.
    step_s : int
        Length of a step [s]: the voltage excursion is a time integral in p.u.-minutes,
        each step's distance outside the band times ``step_s / 60``.
    base_band_c : (float, float), optional
        The base band's setpoints (:func:`pvcosim.results.comfort.base_band_c`; None: the
        comfort metrics against it are absent).
    """

    def __init__(
        self,
        n_houses: int,
        deadband_c: float,
        svr: bool,
        monitored_bus: int,
        dhw_deadband_c: float = 0.5,
        auto_range_c: tuple[float, float] | None = None,
        step_s: int = 60,
        base_band_c: tuple[float, float] | None = None,
    ):
        self.n_houses = n_houses
        self.step_s = int(step_s)
        self.steps = 0  # recorded steps
        self.auto_range_c = auto_range_c
        self.deadband_c = deadband_c
        self.dhw_deadband_c = dhw_deadband_c
        self.half_band = 0.5 * deadband_c
        self.svr = svr
        self.monitored_bus = monitored_bus
        self.prev_hvac_on = np.zeros(n_houses, dtype=bool)
        # The state the last decision saw (NaN: no minute before, nothing to check).
        self.prev_dhw_on = np.zeros(n_houses, dtype=bool)
        self.prev_t_zone = np.full(n_houses, np.nan)
        self.prev_t_tank = np.full(n_houses, np.nan)
        self.hvac_against = 0
        self.dhw_against = 0
        self.prev_hvac_lock = np.zeros(n_houses, dtype=np.int64)
        self.prev_dhw_lock = np.zeros(n_houses, dtype=np.int64)
        self.hvac_lock_broken = 0
        self.dhw_lock_broken = 0
        self.refused = 0
        self.hvac_cycles = 0
        self.tap_ops = 0
        self.v_min, self.v_min_bus, self.v_min_minute = np.inf, None, None
        self.v_max = -np.inf
        self.excursion = 0.0
        self.lin_err_max = 0.0
        self.comfort = Comfort(n_houses, deadband_c, base_band_c, auto_range_c, step_s)
        self.shifting = Shifting(n_houses, deadband_c, dhw_deadband_c, step_s)
        self.phases = PhaseMetrics(monitored_bus, self.step_s, ANSI_LOW_PU, ANSI_HIGH_PU)
        # every bus's ANSI excursion [p.u.-min] and extremes [p.u.] (buses of the first step)
        self.buses: np.ndarray | None = None
        self.bus_excursion = self.bus_v_min = self.bus_v_max = np.zeros(0)

    @property
    def zone_exc(self) -> float:
        """The largest excess of a zone beyond its own band [C] (``zone_temp_excursion_max_c``)."""
        return self.comfort.max_c["own_band"]

    @property
    def minutes(self) -> int | float:
        """Recorded time [min] (a whole number unless steps shorter than a minute end
        inside one)."""
        t = self.steps * self.step_s
        return t // 60 if t % 60 == 0 else t / 60

    def prime(self, houses: dict[str, np.ndarray]) -> None:
        """Take a minute that is not recorded (warm-up) as the state before the next one."""
        idx = np.asarray(houses["house"]) - 1
        self.prev_hvac_on[idx] = np.asarray(houses["hvac_on"], dtype=bool)
        self.prev_dhw_on[idx] = np.asarray(houses["dhw_on"], dtype=bool)
        self.prev_t_zone[idx] = np.asarray(houses["t_zone_c"], dtype=float)
        self.prev_t_tank[idx] = np.asarray(houses["t_tank_c"], dtype=float)
        if "hvac_lockout_s" in houses:
            self.prev_hvac_lock[idx] = np.asarray(houses["hvac_lockout_s"], dtype=np.int64)
            self.prev_dhw_lock[idx] = np.asarray(houses["dhw_lockout_s"], dtype=np.int64)

    def warm_up(self, houses: dict[str, np.ndarray]) -> None:
        """Take a step of the warm-up (not recorded) as the state before the next one."""
        self.prime(houses)
        self.shifting.warm_up(houses)

    def _add_voltages(self, bus: np.ndarray, v: np.ndarray) -> None:
        """Every bus's ANSI C84.1 excursion and voltage extremes of the step."""
        if self.buses is None or len(self.buses) != len(bus):
            self.buses = bus.astype(np.int64)
            self.bus_excursion = np.zeros(len(bus))
            self.bus_v_min = np.full(len(bus), np.inf)
            self.bus_v_max = np.full(len(bus), -np.inf)
        dist = np.maximum(0.0, ANSI_LOW_PU - v) + np.maximum(0.0, v - ANSI_HIGH_PU)
        self.bus_excursion += dist if self.step_s == 60 else dist * (self.step_s / 60.0)
        self.bus_v_min = np.minimum(self.bus_v_min, v)
        self.bus_v_max = np.maximum(self.bus_v_max, v)

    def _count_against_band(self, idx: np.ndarray, houses: dict[str, np.ndarray]) -> None:
        """Switchings of this minute against the band, judged on the previous minute's
        temperatures (what the thermostat and the command acted on) and this minute's
        setpoints (:func:`pvcosim.houses.thermostat.against_band`)."""
        seen = np.isfinite(self.prev_t_zone[idx])
        if not seen.any():
            return
        hvac = against_band(
            self.prev_hvac_on[idx], houses["hvac_on"], self.prev_t_zone[idx],
            houses["hvac_setpoint_c"], self.deadband_c, houses["hvac_mode"],
        )  # fmt: skip
        dhw = against_band(
            self.prev_dhw_on[idx], houses["dhw_on"], self.prev_t_tank[idx],
            houses["dhw_setpoint_c"], self.dhw_deadband_c, HEATING,
        )  # fmt: skip
        self.hvac_against += int((hvac & seen).sum())
        self.dhw_against += int((dhw & seen).sum())

    def add(
        self,
        minute: int,
        grid: dict[str, Any],
        houses: dict[str, np.ndarray],
        flex: dict[str, Any] | None = None,
    ) -> None:
        """Take one recorded step; ``minute`` is the minute it starts in (for the time of
        the lowest voltage), ``flex`` None where the controller did not act."""
        self.steps += 1
        if flex is not None:
            self.refused += int(sum((flex.get("refused") or {}).values()))
        bus = np.asarray(grid["bus"])
        v = np.asarray(grid["v_pu"])
        load = bus != bus[0]  # every bus but the substation (slack)
        i = int(np.argmin(np.where(load, v, np.inf)))
        if v[i] < self.v_min:
            self.v_min, self.v_min_bus, self.v_min_minute = float(v[i]), int(bus[i]), minute
        self.v_max = max(self.v_max, float(v[load].max()))
        self._add_voltages(bus, v.astype(float))
        vc = float(grid["v_control_pu"])
        dist = max(0.0, ANSI_LOW_PU - vc) + max(0.0, vc - ANSI_HIGH_PU)
        self.excursion += dist if self.step_s == 60 else dist * (self.step_s / 60.0)
        self.tap_ops += int(grid.get("tap_moves", 0) or 0)
        self.phases.add(grid)
        self.lin_err_max = max(self.lin_err_max, float(grid.get("lin_err_max_pu", 0.0)))
        on = np.asarray(houses["hvac_on"], dtype=bool)
        idx = np.asarray(houses["house"]) - 1
        prev = self.prev_hvac_on[idx]
        self.hvac_cycles += int((on & ~prev).sum())
        if "hvac_mode" in houses:
            self._count_against_band(idx, houses)
        if "hvac_lockout_s" in houses:
            # a switch while the lock-out left after the previous minute was not over
            dhw_on = np.asarray(houses["dhw_on"], dtype=bool)
            self.hvac_lock_broken += int(((on != prev) & (self.prev_hvac_lock[idx] > 0)).sum())
            self.dhw_lock_broken += int(
                ((dhw_on != self.prev_dhw_on[idx]) & (self.prev_dhw_lock[idx] > 0)).sum()
            )
        self.prime(houses)
        self.comfort.add(houses)
        self.shifting.add(minute, houses)

    def as_dict(self, wall_s: float | None, wall_s_before: float | None = None) -> dict[str, Any]:
        """The metrics; ``wall_s``: this run's lockstep wall time [s], ``wall_s_before``: a
        resumed run's earlier parts' up to its checkpoint (then ``wall_s`` is the whole run's,
        their sum, and ``wall_s_resumed`` this part's)."""
        resumed = {} if wall_s_before is None else {"wall_s_resumed": wall_s}
        if wall_s_before is not None and wall_s is not None:
            wall_s = wall_s_before + wall_s
        return {
            "n_houses": self.n_houses,
            "minutes": self.minutes,
            "svr_tap_operations": self.tap_ops if self.svr else None,
            "hvac_cycles_total": self.hvac_cycles,
            "hvac_cycles_per_unit": self.hvac_cycles / self.n_houses if self.n_houses else None,
            "min_voltage_pu": None if self.v_min_bus is None else self.v_min,
            "min_voltage_bus": self.v_min_bus,
            "min_voltage_minute": self.v_min_minute,
            "max_voltage_pu": None if self.v_min_bus is None else self.v_max,
            "monitored_bus": self.monitored_bus,
            "voltage_excursion_pu_min": self.excursion,
            "zone_temp_excursion_max_c": self.zone_exc,
            "hvac_switches_against_band": self.hvac_against,
            "dhw_switches_against_band": self.dhw_against,
            "hvac_lockouts_broken": self.hvac_lock_broken,
            "dhw_lockouts_broken": self.dhw_lock_broken,
            "commands_refused": self.refused,
            "surrogate_error_max_pu": self.lin_err_max,
            "wall_s": wall_s,
            **resumed,
            **self.bus_metrics(),
            **self.phases.as_dict(),
            **self.comfort.as_dict(),
            **self.shifting.as_dict(),
        }

    def bus_metrics(self) -> dict[str, Any]:
        """The ANSI excursion and the extremes at the monitored bus, named with it
        (``ansi_excursion_bus33_pu_min``, ``v_min_bus33_pu``, ``v_max_bus33_pu``), and at every
        bus (``..._by_bus``: bus number as a string -> value)."""
        if self.buses is None:
            return {}
        keys = [str(int(b)) for b in self.buses]
        out: dict[str, Any] = {
            "ansi_excursion_pu_min_by_bus": dict(
                zip(keys, self.bus_excursion.tolist(), strict=True)
            ),
            "v_min_pu_by_bus": dict(zip(keys, self.bus_v_min.tolist(), strict=True)),
            "v_max_pu_by_bus": dict(zip(keys, self.bus_v_max.tolist(), strict=True)),
        }
        out.update(bus_keys(out, self.monitored_bus))
        return out


def bus_keys(metrics: dict[str, Any], bus: int) -> dict[str, Any]:
    """The ANSI excursion and the voltage extremes at ``bus`` under names that carry it, from
    the ``..._by_bus`` entries of ``metrics`` (None where the bus is not in them)."""
    b = str(int(bus))
    return {
        f"ansi_excursion_bus{b}_pu_min": (metrics.get("ansi_excursion_pu_min_by_bus") or {}).get(b),
        f"v_min_bus{b}_pu": (metrics.get("v_min_pu_by_bus") or {}).get(b),
        f"v_max_bus{b}_pu": (metrics.get("v_max_pu_by_bus") or {}).get(b),
    }


class DailyMetrics:
    """The metrics of every day, one row of ``DIR/days.csv`` written when the day ends (so a
    crash keeps every finished day).

    Counts are the whole run's :class:`Metrics` at the day's end minus at its start (so a
    cycle across midnight is counted once, on the day it starts); extremes and energies are
    the day's own. Columns: :data:`DAILY_COLUMNS`.
    """

    def __init__(self, path: Path, step_s: int = 60):
        self.path = Path(path)
        self.day: int | None = None
        self.steps_per_hour = 3600.0 / int(step_s)  # kW to kWh: the mean over an hour

    def start(self, day: int, whole: Metrics) -> None:
        self.day = day
        self.base = {k: getattr(whole, k) for k in _DAILY_COUNTS}
        self.v_min = np.inf
        self.v_max = -np.inf
        self.kwh = dict.fromkeys(_DAILY_KWH, 0.0)

    def add(self, grid: dict[str, Any], houses: dict[str, np.ndarray]) -> None:
        bus = np.asarray(grid["bus"])
        v = np.asarray(grid["v_pu"])[bus != bus[0]]
        self.v_min = min(self.v_min, float(v.min()))
        self.v_max = max(self.v_max, float(v.max()))
        k = self.kwh
        n = self.steps_per_hour
        k["load_kwh"] += float(np.sum(grid["p_load_kw"])) / n
        k["pv_kwh"] += float(np.sum(grid["p_pv_kw"])) / n
        k["hvac_kwh"] += float(np.sum(houses["p_hvac_kw"])) / n
        k["dhw_kwh"] += float(np.sum(houses["p_dhw_kw"])) / n

    def end(self, whole: Metrics) -> None:
        """Write the day's row (nothing if no day was started)."""
        if self.day is None:
            return
        d = {k: getattr(whole, k) - self.base[k] for k in _DAILY_COUNTS}
        row = {
            "day": self.day,
            "minutes": d["minutes"],
            "svr_tap_operations": d["tap_ops"] if whole.svr else None,
            "hvac_cycles_per_unit": d["hvac_cycles"] / whole.n_houses if whole.n_houses else None,
            "min_voltage_pu": self.v_min,
            "max_voltage_pu": self.v_max,
            "voltage_excursion_pu_min": d["excursion"],
            "hvac_switches_against_band": d["hvac_against"],
            "hvac_lockouts_broken": d["hvac_lock_broken"],
            "commands_refused": d["refused"],
            **self.kwh,
        }
        new = not self.path.exists()
        with open(self.path, "a") as f:
            if new:
                f.write(",".join(DAILY_COLUMNS) + "\n")
            f.write(",".join("" if row[c] is None else repr(row[c]) for c in DAILY_COLUMNS))
            f.write("\n")
        self.day = None


_DAILY_COUNTS = ("minutes", "tap_ops", "hvac_cycles", "excursion", "hvac_against",
                 "hvac_lock_broken", "refused")  # fmt: skip
_DAILY_KWH = ("load_kwh", "pv_kwh", "hvac_kwh", "dhw_kwh")
#: Columns of ``days.csv``: the day (``minute // 1440``), its recorded minutes, the counts and
#: extremes of the run metrics over that day, and the day's energies [kWh]: the feeder's load
#: (houses and the feeder's other load at their buses), the PV, the houses' HVAC and water
#: heaters.
DAILY_COLUMNS = (
    "day", "minutes", "svr_tap_operations", "hvac_cycles_per_unit", "min_voltage_pu",
    "max_voltage_pu", "voltage_excursion_pu_min", "hvac_switches_against_band",
    "hvac_lockouts_broken", "commands_refused", *_DAILY_KWH,
)  # fmt: skip
