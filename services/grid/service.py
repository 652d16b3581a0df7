"""Grid service: the feeder's Newton-Raphson power flow every step (paper sec 2.2), with the
LinDistFlow surrogate beside it.

Subscribes to the house states of every building pool and to the PV, scales the houses of each
bus to the bus's capacity, adds the output of the generation buses (``grid.generation_buses``:
negative standard loads, in ``p_load_kw`` and ``q_load_kvar``), solves, applies the step voltage
regulator when the scenario has one (re-solving the step with the new ratio after a tap move;
its time delay and mechanism in seconds, :func:`pvcosim.grid.svr.svr_step_s`), evaluates the
linear surrogate on the same injections (shadow mode: its voltage error against Newton-Raphson
at every bus) and publishes the voltages, the per-bus powers the solve used, the tap, the
surrogate's error and the sensitivities of the control bus voltage to every bus's injection (for
the controller). With ``grid.svr.coordination = "flexibility_first"`` (Case 3) it also takes the
controller's report of the step before and lets the regulator move only once the controller's
flexibility in the needed direction is exhausted (or the backstop ``grid.svr.wait_max_s`` runs
out).
A power flow that does not converge stops the run with the step and the worst mismatch.

With ``grid.engine = "opendss"`` (an OpenDSS feeder, or a pvcosim feeder solved by OpenDSS)
the houses' and the PV's power go onto the phases of their buses (:mod:`pvcosim.grid.phases`),
OpenDSS solves the unbalanced network and the feeder's own regulators are stepped by the same
rule, each on its phase (:mod:`pvcosim.grid.three_phase`); the message adds the voltage of
every phase, the unbalance of the three-phase buses and every regulator's tap. The surrogate
and the sensitivities are those of the feeder's positive-sequence model on the bus voltages
(the mean of each bus's phases).
"""

from __future__ import annotations

import numpy as np

from pvcosim.bus.entry import service_main
from pvcosim.bus.lockstep import Participant
from pvcosim.grid import placement
from pvcosim.grid.lindistflow import LinDistFlow, surrogate_error
from pvcosim.grid.network import engine_of
from pvcosim.grid.opendss import PHASES, OpenDssError
from pvcosim.grid.powerflow import PowerFlowError, PowerFlowModel
from pvcosim.grid.svr import svr_ratio, svr_step_s
from pvcosim.grid.three_phase import (
    CapacitorRule,
    RegulatorRule,
    ThreePhaseGrid,
    three_phase_setup,
)
from pvcosim.interfaces import inputs_of
from pvcosim.plan import feeder_of

#: The LinDistFlow surrogates of tap positions kept at once on an OpenDSS feeder (built from
#: one tree in 2 ms each, :meth:`LinDistFlow.with_ratio`).
SURROGATES_KEPT = 64


class GridService(Participant):
    kind = "grid"

    def setup(self) -> None:
        s = self.plan.scenario
        self.cfg = s["grid"]
        self.feeder = feeder_of(s)
        self.index = {int(b): i for i, b in enumerate(self.feeder.bus)}
        self.loading = placement.house_loading(s, self.feeder, self.plan.house_bus)
        # the output of the generation buses (grid.generation_buses), every step
        self.p_fixed, self.q_fixed = self.feeder.fixed_loads()
        self.has_generation = bool(np.any(self.p_fixed) or np.any(self.q_fixed))
        svr = self.cfg["svr"]
        self.svr = svr if svr["enabled"] else None
        self.tap = 0 if self.svr else None
        self.branch = None
        if self.svr:
            self.feeder.branch_index(svr["from_bus"], svr["to_bus"])  # raises if there is none
            self.branch = (int(svr["from_bus"]), int(svr["to_bus"]))
        # The regulator's delay timer [s, signed by side] and the time its mechanism still
        # needs for the last move [s] (pvcosim.grid.svr.svr_step_s).
        self.out_of_band_s = 0.0
        self.busy_s = 0.0
        # With the load flexibility first (grid.svr.coordination): the controller's latest
        # report of where its flexibility is exhausted (-1, 0, +1; None: it does not say, or
        # has not reported yet, and the regulator runs on its timer alone).
        self.flexibility_first = ("flex", "controller") in inputs_of(s, "grid")
        self.exhausted: int | None = None
        self.v0 = None
        self.theta0 = None
        self.monitored = self.index[int(self.cfg["monitored_bus"])]
        self.control_bus = int(s["controller"]["control_bus"])
        self.control = self.index[self.control_bus]
        # Newton-Raphson model and LinDistFlow surrogate of each tap position met so far
        # (the network is fixed but for the SVR's ratio; 33 positions at most).
        self.models: dict[int | None, tuple[PowerFlowModel, LinDistFlow]] = {}
        self.surrogates: dict[tuple[int, ...], LinDistFlow] = {}
        self._lin_tree = LinDistFlow(self.feeder)  # its tree, for every tap position's model
        self.q_cap_kvar = 0.0
        self.three = self._three_phase(s) if engine_of(self.cfg) == "opendss" else None

    def _three_phase(self, s) -> ThreePhaseGrid:
        """The OpenDSS engine of the run, its houses on phases; the regulators of an OpenDSS
        feeder replace ``grid.svr``'s one (stepped by the same rule)."""
        setup = three_phase_setup(s, self.feeder, self.plan.house_bus, self.loading)
        if setup.network is not None:
            self.svr, self.tap, self.branch = None, None, None
            self.q_cap_kvar = setup.network.capacitor_kvar()
        self.nodes = setup.nodes
        self.monitored_phase = PHASES.index(self.cfg["monitored_phase"])
        caps = CapacitorRule.of(self.cfg["capacitors"])
        return ThreePhaseGrid(setup.engine, RegulatorRule.of(self.cfg["svr"]), caps)

    def _models(self) -> tuple[PowerFlowModel, LinDistFlow]:
        got = self.models.get(self.tap)
        if got is None:
            ratio = {self.branch: svr_ratio(self.tap)} if self.svr else None
            got = (PowerFlowModel(self.feeder, ratio), LinDistFlow(self.feeder, ratio=ratio))
            self.models[self.tap] = got
        return got

    def _surrogate(self) -> LinDistFlow:
        """The LinDistFlow surrogate at the present taps (on OpenDSS: of the feeder's
        positive-sequence model, each regulator's branch at its bank's mean ratio)."""
        if self.three is None:
            return self._models()[1]
        key = tuple(self.three.tap.tolist())
        got = self.surrogates.get(key)
        if got is None:
            if len(self.surrogates) >= SURROGATES_KEPT:  # seven regulators meet many positions
                self.surrogates.clear()
            ratio = self.three.branch_ratios(self.feeder.bus)
            got = self.surrogates[key] = self._lin_tree.with_ratio(ratio or None)
        return got

    def _solve(self, p_net, q_net, k):
        res = self._models()[0].solve(
            p_net,
            q_net,
            v0=self.v0,
            theta0=self.theta0,
            tol_kva=self.cfg["tolerance_kva"],
            max_iter=self.cfg["max_iterations"],
        )
        res.raise_if_failed(f"grid power flow at {self.plan.clock.step_text(k)}")
        return res

    def step(self, k, inputs):
        # A lagged input (fully parallel schedule) is None at the first minute: no load yet.
        p_house = np.zeros(self.plan.n_houses)
        q_house = np.zeros(self.plan.n_houses)
        for msg in inputs["houses"].values():
            if msg is not None:
                rows = np.asarray(msg["house"]) - 1
                p_house[rows], q_house[rows] = msg["p_kw"], msg["q_kvar"]
        # each house's reactive power as the house reports it (its FMU's power factor)
        p_load, q_load = self.loading.bus_loads(p_house, q_house)
        if self.has_generation:  # nothing to add on a feeder without generation buses
            p_load, q_load = p_load + self.p_fixed, q_load + self.q_fixed
        pv = next(iter(inputs["pv"].values()))
        p_pv = np.zeros(self.feeder.n_bus) if pv is None else np.asarray(pv["p_pv_kw"], float)
        q_pv = np.zeros(self.feeder.n_bus) if pv is None else np.asarray(pv["q_pv_kvar"], float)
        p_net, q_net = p_load - p_pv, q_load - q_pv  # q_pv: what the PV inverters inject
        if self.flexibility_first:
            # the controller's report of k-1 (None between its periods: the last one holds)
            flex = next(iter(inputs.get("flex", {}).values()), None)
            if flex is not None:
                self.exhausted = flex["exhausted"]
        if self.three is not None:
            return self._step_three_phase(k, (p_house, q_house), (p_load, q_load), (p_pv, q_pv))
        res = self._solve(p_net, q_net, k)
        taps_moved = backstop = 0
        if self.svr:
            v_reg = res.v_pu[self.index[int(self.svr["to_bus"])]]
            exhausted = self.exhausted if self.flexibility_first else None
            new_tap, self.out_of_band_s, self.busy_s = svr_step_s(
                v_reg,
                self.tap,
                self.out_of_band_s,
                self.busy_s,
                float(self.plan.clock.step_s),
                setpoint_pu=self.svr["setpoint_pu"],
                deadband_pu=self.svr["deadband_pu"],
                max_steps=self.svr["max_steps_per_move"],
                delay_s=float(self.svr["delay_s"]),
                mechanism_s=float(self.svr["mechanism_s"]),
                exhausted=exhausted,
                wait_max_s=float(self.svr["wait_max_s"]),
            )
            if new_tap != self.tap:
                taps_moved = abs(new_tap - self.tap)
                # moved although the controller had flexibility left toward the voltage's side
                side = 1 if v_reg > self.svr["setpoint_pu"] else -1
                backstop = int(exhausted is not None and exhausted != side)
                self.tap = new_tap
                res = self._solve(p_net, q_net, k)
        self.v0, self.theta0 = res.v_pu, res.theta_rad
        v = res.v_pu
        balanced = {"v_phase_pu": np.repeat(v[:, None], 3, axis=1), "taps": {},
                    "unbalance_pct": np.zeros(self.feeder.n_bus), "capacitors": {}}  # fmt: skip
        msg = self._message(v, (p_load, q_load, p_pv, q_pv), balanced, float(v[self.monitored]))
        msg.update(tap=self.tap, tap_moves=taps_moved, tap_backstop=backstop,
                   iterations=int(res.iterations), p_loss_kw=float(res.p_loss_kw))  # fmt: skip
        return {"grid": msg}

    def _step_three_phase(self, k, houses, bus_loads, pv):
        """A step on OpenDSS: the loads and the PV on their phases, the regulators by rule."""
        p_pv, q_pv = pv
        p_node, q_node = self.nodes.node_loads(*houses, *bus_loads)
        p_net_node = p_node - self.nodes.node_pv(p_pv)
        q_net_node = q_node - self.nodes.node_pv(q_pv)
        try:
            res = self.three.step(p_net_node, q_net_node, float(self.plan.clock.step_s),
                                  self.exhausted if self.flexibility_first else None)  # fmt: skip
        except OpenDssError as exc:
            raise PowerFlowError(f"grid power flow at {self.plan.clock.step_text(k)}",
                                 0, -1, float("nan"), float("nan"), str(exc)) from None  # fmt: skip
        p_load, q_load = p_node.sum(axis=1), q_node.sum(axis=1)
        three = {"v_phase_pu": res.v_phase_pu, "taps": res.taps, "unbalance_pct": res.unbalance_pct,
                 "capacitors": res.capacitors}  # fmt: skip
        v_control = float(res.v_phase_pu[self.monitored, self.monitored_phase])
        msg = self._message(res.v_pu, (p_load, q_load, p_pv, q_pv), three, v_control)
        first = next(iter(res.taps.values()), None)
        msg.update(tap=first, tap_moves=int(sum(res.moves.values())),
                   tap_backstop=res.backstop, iterations=res.iterations,
                   p_loss_kw=res.p_loss_kw)  # fmt: skip
        return {"grid": msg}

    def _message(self, v_pu, powers, phases, v_control_pu) -> dict:
        """The fields of the grid's message every engine fills alike: the voltages, the
        powers the solve used, the surrogate's error and the control bus's sensitivities."""
        p_load, q_load, p_pv, q_pv = powers
        lin = self._surrogate()
        # the PV's reactive power, and an OpenDSS feeder's capacitors at nominal voltage
        q_lin = q_load - q_pv - self.q_cap_kvar
        err = surrogate_error(v_pu, lin.voltages(p_load - p_pv, q_lin), bus=self.feeder.bus)
        dv_dp, dv_dq = lin.sensitivities(v_pu=v_pu, rows=[self.control])
        v_phase = phases["v_phase_pu"]
        return {
            "bus": self.feeder.bus,
            "v_pu": v_pu,
            **{f"v_{ph}_pu": np.ascontiguousarray(v_phase[:, i]) for i, ph in enumerate(PHASES)},
            "unbalance_pct": phases["unbalance_pct"],
            "taps": phases["taps"],
            "capacitors": phases["capacitors"],
            "p_load_kw": p_load,
            "q_load_kvar": q_load,
            "p_pv_kw": p_pv,
            "q_pv_kvar": q_pv,
            "v_control_pu": v_control_pu,
            "monitored_bus": int(self.cfg["monitored_bus"]),
            "lin_err_max_pu": float(err["max_abs_pu"]),
            "lin_err_mean_pu": float(err["mean_abs_pu"]),
            "lin_err_worst_bus": int(err["worst_bus"]),
            "sens_bus": self.control_bus,
            "dv_dp_pu_per_kw": np.ascontiguousarray(dv_dp[0]),
            "dv_dq_pu_per_kvar": np.ascontiguousarray(dv_dq[0]),
        }

    def checkpoint_state(self):
        # the regulator(s), and the last solution (the next solve starts from it)
        three = None if self.three is None else self.three.state()
        return {"tap": self.tap, "out_of_band_s": self.out_of_band_s, "busy_s": self.busy_s,
                "exhausted": self.exhausted, "v0": self.v0, "theta0": self.theta0,
                "three_phase": three}  # fmt: skip

    def restore_state(self, states) -> None:
        (st,) = states
        self.tap, self.out_of_band_s, self.busy_s = st["tap"], st["out_of_band_s"], st["busy_s"]
        self.exhausted = st["exhausted"]
        self.v0, self.theta0 = st["v0"], st["theta0"]
        if self.three is not None:
            self.three.restore(st["three_phase"])


def main(argv=None) -> int:
    return service_main(GridService, argv)
