"""A step of the grid on the OpenDSS engine: the network solved per phase, its regulators
stepped by pvcosim's rule (:func:`pvcosim.grid.svr.svr_step_s`, per regulator and phase).

The grid service builds the load of every bus and phase (:mod:`pvcosim.grid.phases`) and
calls :meth:`ThreePhaseGrid.step`; this module holds the state that lasts between steps
(taps, delay timers, mechanism times) so that a checkpoint can carry it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pvcosim.grid.capacitors import capacitor_step
from pvcosim.grid.feeders import Feeder
from pvcosim.grid.network import dss_network, house_phases_of
from pvcosim.grid.opendss import TAP_STEP, DssNetwork, DssRegulator, OpenDssEngine
from pvcosim.grid.phases import NodeLoading, assign_phases, node_loading, voltage_unbalance_pct
from pvcosim.grid.placement import HouseLoading
from pvcosim.grid.svr import svr_step_s

__all__ = [
    "CapacitorRule",
    "RegulatorRule",
    "ThreePhaseGrid",
    "ThreePhaseResult",
    "ThreePhaseSetup",
    "three_phase_setup",
]


@dataclass(frozen=True, eq=False)
class ThreePhaseSetup:
    """The OpenDSS engine of a run and how its loads go onto the phases."""

    engine: OpenDssEngine
    nodes: NodeLoading
    network: DssNetwork | None


def three_phase_setup(
    scenario: dict[str, Any], feeder: Feeder, house_bus: np.ndarray, loading: HouseLoading
) -> ThreePhaseSetup:
    """The :class:`ThreePhaseSetup` of a validated scenario on the OpenDSS engine.

    On an OpenDSS feeder the houses go on the phases of the nodes the script loads, in the
    proportions of those spot loads' apparent power (:func:`~pvcosim.grid.phases.assign_phases`)
    and ``grid.spot_load_share`` of the spot loads stays; a pvcosim feeder is solved as
    :func:`~pvcosim.grid.opendss.feeder_script` with every load bus's three phases equal.
    """
    grid = scenario["grid"]
    tolerance = max(float(grid["tolerance_kva"]) / (feeder.base_mva * 1e3), 1e-12)
    network = dss_network(grid["feeder"], grid.get("base_dir", "."))
    if network is None:
        shares = np.where(feeder.s_kva[:, None] > 0, 1.0 / 3.0, 0.0) * np.ones(3)
        engine = OpenDssEngine(feeder, tolerance=tolerance)
    else:
        p, q = network.node_loads()
        s_node = np.hypot(p, q)
        total = s_node.sum(axis=1, keepdims=True)
        shares = np.divide(s_node, total, out=np.zeros_like(s_node), where=total > 0)
        engine = OpenDssEngine(network, load_nodes=shares > 0, tolerance=tolerance,
                               spot_load_scale=float(grid["spot_load_share"]))  # fmt: skip
    phase = assign_phases(house_bus, feeder.bus, shares, scenario["run"]["seed"])
    nodes = node_loading(house_phases_of(grid), loading.bus_index, loading.scale, shares, phase)
    return ThreePhaseSetup(engine, nodes, network)


@dataclass(frozen=True)
class RegulatorRule:
    """The settings of ``grid.svr`` that pvcosim's rule applies to every regulator of an
    OpenDSS feeder (each keeps its own set point and band from the script)."""

    enabled: bool
    delay_s: float
    mechanism_s: float
    max_steps: int
    wait_max_s: float

    @classmethod
    def of(cls, svr: dict[str, Any]) -> RegulatorRule:
        return cls(bool(svr["enabled"]), float(svr["delay_s"]), float(svr["mechanism_s"]),
                   int(svr["max_steps_per_move"]), float(svr["wait_max_s"]))  # fmt: skip


@dataclass(frozen=True)
class CapacitorRule:
    """``grid.capacitors``: None (``"fixed"``) or the voltage rule's settings
    (:func:`pvcosim.grid.capacitors.capacitor_step`)."""

    on_below_pu: float
    off_above_pu: float
    delay_s: float

    @classmethod
    def of(cls, caps: dict[str, Any]) -> CapacitorRule | None:
        if caps["control"] == "fixed":
            return None
        return cls(float(caps["on_below_pu"]), float(caps["off_above_pu"]),
                   float(caps["delay_s"]))  # fmt: skip


@dataclass(frozen=True)
class ThreePhaseResult:
    """One step's solution: phase voltages [p.u.], shape (n_bus, 3), NaN where absent;
    the bus voltage (mean of the bus's phases) [p.u.]; the unbalance of three-phase buses
    [%]; the taps and the tap steps of this step, one a regulator; losses [kW]."""

    v_phase_pu: np.ndarray
    v_pu: np.ndarray
    unbalance_pct: np.ndarray
    taps: dict[str, int]
    moves: dict[str, int]
    capacitors: dict[str, int]
    backstop: int
    iterations: int
    p_loss_kw: float


class ThreePhaseGrid:
    """The network of a run on OpenDSS and the state of its regulators.

    Parameters
    ----------
    engine : OpenDssEngine
    rule : RegulatorRule
    """

    def __init__(
        self, engine: OpenDssEngine, rule: RegulatorRule, caps: CapacitorRule | None = None
    ):
        self.engine = engine
        self.rule = rule
        self.cap_rule = caps
        self.cap_on = np.array([c.on for c in engine.capacitors], dtype=bool)  # as the script
        self.cap_timer_s = np.zeros(len(engine.capacitors))
        self.regulators: tuple[DssRegulator, ...] = engine.regulators if rule.enabled else ()
        n = len(self.regulators)
        self.tap = np.zeros(n, dtype=np.int64)
        self.out_of_band_s = np.zeros(n)
        self.busy_s = np.zeros(n)
        for reg in engine.regulators:  # taps start at 0 (neutral), controlled or not
            engine.set_tap(reg, 0)

    def step(
        self, p_node_kw: np.ndarray, q_node_kvar: np.ndarray, dt_s: float, exhausted: int | None
    ) -> ThreePhaseResult:
        """Solve a step, step the regulators and solve again after a move.

        Parameters
        ----------
        p_node_kw, q_node_kvar : numpy.ndarray, shape (n_bus, 3)
            Net load of every bus and phase, load positive.
        dt_s : float
            The step [s].
        exhausted : {-1, 0, 1} or None
            The controller's report (``flexibility_first``), None to leave the regulators to
            their timers.
        """
        engine = self.engine
        engine.solve(p_node_kw, q_node_kvar)
        iterations = engine.iterations
        moves: dict[str, int] = {}
        backstop = 0
        for k, reg in enumerate(self.regulators):
            v_reg = engine.regulator_voltage_pu(reg)
            new, self.out_of_band_s[k], self.busy_s[k] = svr_step_s(
                v_reg, int(self.tap[k]), float(self.out_of_band_s[k]), float(self.busy_s[k]),
                dt_s, setpoint_pu=reg.setpoint_pu, deadband_pu=reg.deadband_pu,
                max_steps=self.rule.max_steps, delay_s=self.rule.delay_s,
                mechanism_s=self.rule.mechanism_s, exhausted=exhausted,
                wait_max_s=self.rule.wait_max_s,
            )  # fmt: skip
            moves[reg.name] = abs(new - int(self.tap[k]))
            if new != self.tap[k]:
                side = 1 if v_reg > reg.setpoint_pu else -1
                backstop += int(exhausted is not None and exhausted != side)
                self.tap[k] = new
                engine.set_tap(reg, new)
        switched = self._step_capacitors(dt_s) if self.cap_rule is not None else False
        if any(moves.values()) or switched:
            engine.solve(p_node_kw, q_node_kvar)
            iterations += engine.iterations
        phasor = engine.phasors()
        v = np.abs(phasor)
        return ThreePhaseResult(
            v_phase_pu=v,
            v_pu=np.nanmean(v, axis=1),
            unbalance_pct=voltage_unbalance_pct(phasor),
            taps={r.name: int(t) for r, t in zip(self.regulators, self.tap, strict=True)},
            moves=moves,
            capacitors={
                c.name: int(on) for c, on in zip(engine.capacitors, self.cap_on, strict=True)
            },  # fmt: skip
            backstop=backstop,
            iterations=iterations,
            p_loss_kw=engine.losses_kw(),
        )

    def _step_capacitors(self, dt_s: float) -> bool:
        """The capacitor rule on the step's solution; whether a bank switched."""
        caps = self.engine.capacitors
        v = self.engine.voltages()
        v_cap = np.array([np.nanmean(v[c.bus_index, [n - 1 for n in c.nodes]]) for c in caps])
        rule = self.cap_rule
        on, self.cap_timer_s = capacitor_step(
            v_cap, self.cap_on, self.cap_timer_s, dt_s, on_below_pu=rule.on_below_pu,
            off_above_pu=rule.off_above_pu, delay_s=rule.delay_s,
        )  # fmt: skip
        changed = on != self.cap_on
        for i in np.flatnonzero(changed):
            self.engine.set_capacitor(caps[i], bool(on[i]))
        self.cap_on = on
        return bool(changed.any())

    def branch_ratios(self, bus: np.ndarray) -> dict[tuple[int, int], float]:
        """The ratio of every regulator's branch of the positive-sequence feeder (the mean
        of a bank's phases), for its LinDistFlow surrogate."""
        taps: dict[tuple[int, int], list[int]] = {}
        for reg, tap in zip(self.regulators, self.tap, strict=True):
            key = (int(bus[reg.from_index]), int(bus[reg.bus_index]))
            taps.setdefault(key, []).append(int(tap))
        return {key: 1.0 + TAP_STEP * float(np.mean(t)) for key, t in taps.items()}

    def state(self) -> dict[str, Any]:
        """What a checkpoint keeps: taps, timers, mechanism times."""
        return {"tap": self.tap.tolist(), "out_of_band_s": self.out_of_band_s.tolist(),
                "busy_s": self.busy_s.tolist(), "cap_on": self.cap_on.tolist(),
                "cap_timer_s": self.cap_timer_s.tolist()}  # fmt: skip

    def restore(self, state: dict[str, Any]) -> None:
        self.tap = np.asarray(state["tap"], dtype=np.int64)
        self.out_of_band_s = np.asarray(state["out_of_band_s"], dtype=float)
        self.busy_s = np.asarray(state["busy_s"], dtype=float)
        for reg, tap in zip(self.regulators, self.tap, strict=True):
            self.engine.set_tap(reg, int(tap))
        self.cap_on = np.asarray(state["cap_on"], dtype=bool)
        self.cap_timer_s = np.asarray(state["cap_timer_s"], dtype=float)
        for cap, on in zip(self.engine.capacitors, self.cap_on, strict=True):
            self.engine.set_capacitor(cap, bool(on))
