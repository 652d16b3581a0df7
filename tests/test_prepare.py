"""Participant.prepare: a model may start on a step with the inputs that are in.

The loop hands a model its early inputs at a step it acts at (ParticipantLoop._advance); the
controller makes the houses' part of its observation there while the grid solves
(ControllerService.prepare). The promise: what the step returns does not change.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from pvcosim.bus.lockstep import Participant, ParticipantLoop, input_lags
from pvcosim.interfaces import CONSTANT_FIELDS
from pvcosim.plan import make_plan
from pvcosim.scenario import load

ROOT = Path(__file__).resolve().parents[1]


def case3_plan(houses: int, start_minute: int, minutes: int, pools: int = 1):
    s = load(ROOT / "deploy/scenarios/case3.toml",
             {"houses.count": houses, "run.minutes": minutes, "deploy.pools": pools,
              "run.warmup_min": 0, "run.start_minute": start_minute})  # fmt: skip
    return make_plan(s, "prep", out_dir=tempfile.gettempdir())


def test_the_loop_hands_early_inputs_to_prepare_then_steps_with_all():
    plan = case3_plan(10, 12 * 60, 30, pools=2)
    calls = []

    class Controller(Participant):
        kind = "controller"

        def prepare(self, k, inputs):
            calls.append(("prepare", k, {t: sorted(v) for t, v in inputs.items()}))

        def step(self, k, inputs):
            calls.append(("step", k, {t: sorted(v) for t, v in inputs.items()}))
            return {}

    loop = ParticipantLoop(bus=None, plan=plan, model=Controller(plan, "controller"),
                           timeout_s=1.0)  # fmt: skip
    loop.report = lambda step: None  # no bus here
    k = loop.next_step
    loop.released = k
    needed = [(t, s, m) for t, s, lag in input_lags(plan, "controller") for m in [k - lag]]
    assert {t for t, _, _ in needed} == {"houses", "grid", "weather"}

    def arrive(topic, sender):
        msg = {"step": k, "sender": sender}
        if topic == "houses":  # a pool's first message: with its constant fields
            msg.update(dict.fromkeys(CONSTANT_FIELDS["houses"], 1.0))
        loop.store.setdefault((topic, sender), {})[k] = msg
        return loop._advance()

    assert not arrive("weather", "orchestrator")
    assert not arrive("houses", "pool-1")
    assert not arrive("houses", "pool-2")
    assert arrive("grid", "grid")
    assert calls == [
        ("prepare", k, {"weather": ["orchestrator"]}),
        ("prepare", k, {"houses": ["pool-1"], "weather": ["orchestrator"]}),
        ("prepare", k, {"houses": ["pool-1", "pool-2"], "weather": ["orchestrator"]}),
        ("step", k, {"grid": ["grid"], "houses": ["pool-1", "pool-2"],
                     "weather": ["orchestrator"]}),
    ]  # fmt: skip
    assert loop.next_step == k + 1


def test_a_model_without_prepare_is_not_handed_early_inputs():
    plan = case3_plan(10, 12 * 60, 30)

    class Grid(Participant):
        kind = "grid"

    loop = ParticipantLoop(bus=None, plan=plan, model=Grid(plan, "grid"), timeout_s=1.0)
    assert not loop.prepares


def weather_of(plan):
    """The weather of step k as a one-step message (benchmarks/in_process.py does the same;
    the models take a step's weather from it as from the orchestrator's block)."""
    from pvcosim.interfaces import WEATHER_FIELDS
    from pvcosim.timebase import data_step
    from pvcosim.weather.sources import load_weather
    from pvcosim.weather.steps import weather_at_steps

    s = plan.scenario
    w = load_weather(dict(s["weather"]), s["run"]["seed"], plan.clock.data_span()[1])
    ks = list(plan.clock.step_range())
    at = weather_at_steps(
        w, plan.clock.step_s, np.array([data_step(k, plan.clock.step_s) for k in ks])
    )
    row = {k: i for i, k in enumerate(ks)}
    return lambda k: {"step": k, "sender": "orchestrator",
                      **{f: float(at[f][row[k]]) for f in WEATHER_FIELDS}}  # fmt: skip


def _models(plan):
    from pvcosim.services.building_pool.service import BuildingPool
    from pvcosim.services.controller.service import ControllerService
    from pvcosim.services.grid.service import GridService
    from pvcosim.services.pv.service import PvService

    classes = {"building_pool": BuildingPool, "pv": PvService, "grid": GridService}
    models = {}
    for p in plan.participants:
        if p["kind"] in classes:
            models[p["name"]] = classes[p["kind"]](plan, p["name"])
    early, late = ControllerService(plan, "controller"), ControllerService(plan, "controller")
    for m in [*models.values(), early, late]:
        m.setup()
    return models, early, late


def test_the_controller_prepared_early_returns_what_it_returns_unprepared():
    """Two controllers on the same inputs of a Case 3 noon with 2 pools: one prepared with
    the houses before the grid's state is in (as on the bus), one not; their commands and
    flexibility are equal value for value at every step, and the run's commands act (the
    comparison is not of idle steps only)."""
    plan = case3_plan(30, 11 * 60, 120, pools=2)
    weather_message = weather_of(plan)
    models, early, late = _models(plan)
    pools = plan.names_of("building_pool")
    prev_cmd = None
    switched = 0
    try:
        for k in plan.clock.step_range():
            weather = weather_message(k)
            houses = {}
            for name in pools:
                ins = {"weather": {"orchestrator": weather}, "commands": {"controller": prev_cmd}}
                houses[name] = models[name].step(k, ins)["houses"]
            pv = models["pv"].step(k, {"weather": {"orchestrator": weather}})["pv"]
            grid = models["grid"].step(k, {"houses": houses, "pv": {"pv": pv}})["grid"]
            partial = {"houses": dict(houses), "weather": {"orchestrator": weather}}
            early.prepare(k, {"weather": {"orchestrator": weather}})  # nothing yet
            early.prepare(k, partial)
            early.prepare(k, partial)  # again: the same view
            full = {**partial, "grid": {"grid": grid}}
            a, b = early.step(k, full), late.step(k, full)
            assert a.keys() == b.keys() == {"flex", "commands"}
            for topic in a:
                assert a[topic].keys() == b[topic].keys()
                for field, va in a[topic].items():
                    vb = b[topic][field]
                    if isinstance(va, np.ndarray) or isinstance(vb, np.ndarray):
                        np.testing.assert_array_equal(va, vb, err_msg=f"{topic}.{field} at {k}")
                    else:
                        assert va == vb, f"{topic}.{field} at step {k}"
            cmd = a["commands"]
            switched += int(np.sum(np.asarray(cmd["hvac_cmd"]) != 0))
            switched += int(np.sum(np.asarray(cmd["dhw_cmd"]) != 0))
            prev_cmd = {"step": k, "sender": "controller", **cmd}
    finally:
        for m in [*models.values(), early, late]:
            m.close()
    assert switched > 0, "the controller never commanded a unit: nothing was compared"
