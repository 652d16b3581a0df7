"""pvcosim's simulators as mosaik 3 simulators (for ``benchmarks/mosaik_compare.py``).

One generic mosaik simulator wraps one pvcosim service class (the same classes the Zenoh
processes run: ``BuildingPool``, ``PvService``, ``GridService``, ``ControllerService``) plus a
``weather`` simulator that plays the orchestrator's part (the weather of minute k). Its ``init``
takes ``kind``, ``name`` (the participant name in the plan) and ``plan`` (a plan JSON path);
one entity per simulator, named after the participant; attributes are the bus topics
(``weather``, ``houses``, ``pv``, ``grid``, ``commands``, ``flex``). ``step`` builds the same
input dicts the bus delivers (``inputs[topic][sender] -> message``) and calls the service's
``step``. In process mode (``json=True``) numpy arrays travel as ``{"__nd__": dtype, "v": list}``
through mosaik's JSON channel (Python's float repr round-trips exactly).

Run by mosaik's ``cmd`` starter: ``python benchmarks/mosaik_sims.py HOST:PORT``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mosaik_api_v3
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

TOPICS = ["weather", "houses", "pv", "grid", "commands", "flex"]
META = {
    "api_version": "3.0",
    "type": "time-based",
    "models": {"Model": {"public": True, "params": [], "attrs": TOPICS}},
}


def to_json(obj):
    if isinstance(obj, np.ndarray):
        return {"__nd__": obj.dtype.str, "v": obj.tolist()}
    if isinstance(obj, dict):
        return {k: to_json(v) for k, v in obj.items()}
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def from_json(obj):
    if isinstance(obj, dict):
        if "__nd__" in obj:
            return np.asarray(obj["v"], dtype=np.dtype(obj["__nd__"]))
        return {k: from_json(v) for k, v in obj.items()}
    return obj


class PvcosimSim(mosaik_api_v3.Simulator):
    def __init__(self):
        super().__init__(META)
        self.out: dict = {}

    def init(self, sid, time_resolution=1.0, kind="", name="", plan="", json=False,
             record="", record_minutes=0):  # fmt: skip
        from pvcosim.plan import Plan

        self.kind, self.name, self.json = kind, name, json
        self.plan = Plan.load(plan)
        self.first = self.plan.clock.first_step
        self.record, self.record_minutes = record, record_minutes
        self.v_pu: list = []
        self.p_house: list = []
        if kind == "weather":
            from in_process import weather_of

            self.weather = weather_of(self.plan)
            self.model = None
        else:
            from in_process import make_models

            self.model = make_models(self.plan, [name])[name]
        return self.meta

    def create(self, num, model, **model_params):
        return [{"eid": self.name, "type": model}]

    def step(self, time, inputs, max_advance):
        k = self.first + int(time)
        if self.kind == "weather":
            self.out = {"weather": self.weather(k)}
            return time + 1
        got = inputs.get(self.name, {})
        bus_inputs: dict[str, dict] = {}
        for topic, by_src in got.items():
            for src, value in by_src.items():
                if self.json and value is not None:
                    value = from_json(value)
                bus_inputs.setdefault(topic, {})[src.split(".")[-1]] = value
        out = self.model.step(k, bus_inputs)
        self.out = {t: {"step": k, "sender": self.name, **p} for t, p in out.items()}
        if self.record and self.kind == "grid" and int(time) < self.record_minutes:
            self.v_pu.append(np.array(out["grid"]["v_pu"], dtype=float))
            p = np.zeros(self.plan.n_houses)
            for msg in bus_inputs["houses"].values():
                p[np.asarray(msg["house"]) - 1] = msg["p_kw"]
            self.p_house.append(p)
        return time + 1

    def get_data(self, outputs):
        data = {}
        for eid, attrs in outputs.items():
            d = {}
            for a in attrs:
                v = self.out.get(a)
                d[a] = to_json(v) if self.json else v
            data[eid] = d
        return data

    def finalize(self):
        if self.record and self.kind == "grid":
            np.savez(self.record, v_pu=np.array(self.v_pu), p_house=np.array(self.p_house))
        if self.model is not None:
            self.model.close()


def main():
    return mosaik_api_v3.start_simulation(PvcosimSim(), "pvcosim simulator for mosaik")


if __name__ == "__main__":
    main()
