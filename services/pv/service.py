"""PV service: per-bus PV output from the weather of the step (paper sec 2.3, eqs 3-5)."""

from __future__ import annotations

import numpy as np

from pvcosim.bus.entry import service_main
from pvcosim.bus.lockstep import Participant
from pvcosim.plan import feeder_of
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

    def step(self, k, inputs):
        w = inputs["weather"]["orchestrator"]
        p = pv_power_kw(w["ghi_w_m2"], w["t_out_c"], self.nameplate_kw, **self.params)
        return {"pv": {"bus": self.bus, "p_pv_kw": np.asarray(p, dtype=float)}}


def main(argv=None) -> int:
    return service_main(PvService, argv)
