"""PV service: per-bus PV output from the weather of the step (paper sec 2.3, eqs 3-5), through
the inverters' functions (``pv.inverter``: IEEE 1547-2018 volt-var, volt-watt, constant power
factor, curtailment, the kVA rating; :mod:`pvcosim.weather.inverter`).

Where the inverters act on the voltage, the service takes the grid's voltages of the step
before (the grid publishes in a later stage; 1.0 p.u. at the first step, before any) and
carries the state of their open-loop response from step to step (in a checkpoint too). With
``controller.inverter_commands`` it takes the strategy's settings of the step before (a cap on
each bus's active power, a volt-var curve for all) and keeps them until changed.
"""

from __future__ import annotations

import numpy as np

from pvcosim.bus.entry import service_main
from pvcosim.bus.lockstep import Participant
from pvcosim.interfaces import inputs_of
from pvcosim.plan import feeder_of
from pvcosim.weather.inverter import (
    InverterSettings,
    InverterState,
    commanded_settings,
    inverter_step,
)
from pvcosim.weather.pv import pv_power_kw


class PvService(Participant):
    kind = "pv"

    def setup(self) -> None:
        cfg = self.plan.scenario["pv"]
        feeder = feeder_of(self.plan.scenario)
        self.bus = feeder.bus
        # Nameplate = penetration x the bus's apparent capacity (paper sec 2: 70 %, 3.19 MW).
        self.nameplate_kw = cfg["penetration"] * np.asarray(feeder.s_kva, dtype=float)
        self.params = {
            "eta_tref": cfg["eta_tref"],
            "beta_ref_per_c": cfg["beta_ref_per_c"],
            "t_ref_c": cfg["t_ref_c"],
            "t_noct_c": cfg["t_noct_c"],
            "cell_temperature": cfg["cell_temperature"],
        }
        self.inverter = InverterSettings.from_scenario(cfg["inverter"])
        self.reads_voltage = ("grid", "grid") in inputs_of(self.plan.scenario, "pv")
        self.dt_s = float(self.plan.clock.step_s)
        self.state: InverterState | None = None  # the open-loop response after the last step
        self.commanded = ("inverters", "controller") in inputs_of(self.plan.scenario, "pv")

    def step(self, k, inputs):
        w = inputs["weather"]["orchestrator"]
        p_avail = pv_power_kw(w["ghi_w_m2"], w["t_out_c"], self.nameplate_kw, **self.params)
        v_pu = np.ones(len(self.bus))
        if self.reads_voltage:
            grid = next(iter(inputs["grid"].values()))  # of step k-1; None at the first step
            if grid is not None:
                v_pu = np.asarray(grid["v_pu"], dtype=float)
        if self.commanded:  # the strategy's settings of step k-1 (None: none sent then)
            msg = next(iter(inputs["inverters"].values()))
            if msg is not None:
                self.inverter = commanded_settings(self.inverter, msg)
        p, q, self.state = inverter_step(
            p_avail, v_pu, self.nameplate_kw, self.inverter, self.dt_s, self.state
        )
        return {
            "pv": {
                "bus": self.bus,
                "p_pv_kw": np.asarray(p, dtype=float),
                "q_pv_kvar": np.asarray(q, dtype=float),
            }
        }

    def checkpoint_state(self):
        # the response, and the settings a strategy's commands made (None: nothing to keep)
        if not self.commanded:
            return self.state
        return {"response": self.state, "settings": self.inverter}

    def restore_state(self, states) -> None:
        (st,) = states
        if self.commanded:
            self.state, self.inverter = st["response"], st["settings"]
        else:
            self.state = st


def main(argv=None) -> int:
    return service_main(PvService, argv)
