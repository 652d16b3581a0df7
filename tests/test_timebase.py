"""The run's step length: the allowed lengths, the scenario's spans in steps, the plan's clock."""

from __future__ import annotations

import pytest

from pvcosim.timebase import STEP_S_ALLOWED, check_step_s, data_step, step_problems, steps_in


def test_allowed_lengths_are_the_divisors_of_a_minute_and_whole_minutes_to_900_s():
    assert STEP_S_ALLOWED[:12] == (1, 2, 3, 4, 5, 6, 10, 12, 15, 20, 30, 60)
    assert STEP_S_ALLOWED[12:] == tuple(60 * m for m in (2, 3, 4, 5, 6, 8, 9, 10, 12, 15))
    for s in STEP_S_ALLOWED:  # a day is whole steps, a step never straddles a data minute
        assert 86_400 % s == 0 and (60 % s == 0 or s % 60 == 0)
        assert check_step_s(s) == s


@pytest.mark.parametrize("bad", [0, 7, 45, 61, 90, 420, 960, -60, 1.5, 60.0, True, "60", None])
def test_a_bad_length_is_named_with_the_allowed_ones(bad):
    with pytest.raises(ValueError, match=r"run\.step_s must be .* of 1, 2, 3, .*, 720, 900; got"):
        check_step_s(bad, "run.step_s")


def test_spans_must_be_whole_steps_above_a_minute():
    assert step_problems({"step_s": 1, "minutes": 7, "start_minute": 3}) == []
    assert step_problems({"step_s": 300, "minutes": 1440, "warmup_min": 60}) == []
    errs = step_problems({"step_s": 300, "minutes": 62, "start_minute": 1, "warmup_min": 5,
                          "checkpoint_every_min": 7})  # fmt: skip
    assert len(errs) == 3 and all("5 minutes each" in e for e in errs), errs
    assert any("run.minutes: 62" in e for e in errs), errs
    assert step_problems({"step_s": 45})[0].startswith("run.step_s must be")


def test_steps_in_minutes_and_the_warm_up_day_repeated():
    assert steps_in(1440, 1) == 86_400 and steps_in(1440, 60) == 1440 and steps_in(60, 900) == 4
    # a warm-up step before 0 takes the data of the same time of the first day
    assert data_step(-1, 1) == 86_399 and data_step(-1, 60) == 1439 and data_step(5, 10) == 5


def _plan(**run):
    from pvcosim.plan import make_plan
    from pvcosim.scenario import from_dict

    period = run.pop("period_s", 0)
    s = from_dict({"run": {"minutes": 10, "warmup_min": 0, **run}, "houses": {"count": 4},
                   "controller": {"mode": "voltage_support", "period_s": period}})  # fmt: skip
    return make_plan(s, "t")


def test_the_plan_counts_steps_and_tells_the_time_of_each():
    p = _plan(step_s=10, start_minute=1439)
    assert (p.clock.first_step, p.clock.last_step, p.clock.steps) == (8634, 8693, 60)
    assert p.clock.t_s(8634) == 86_340 and p.clock.step_text(8634) == "step 8634 (23:59:00)"
    assert p.clock.step_text(8640) == "step 8640 (day 1, 00:00:00)"
    assert (
        p.schedule.block_steps == 60 and p.schedule.block_end(8634) == 8693
    )  # 10 minutes, cut at the end


def test_the_controller_acts_at_the_last_step_of_each_period():
    p = _plan(step_s=10)
    acts = [k for k in p.clock.step_range() if p.schedule.acts_at("controller", k)]
    assert acts == list(range(5, 60, 6))  # t = 50 s of every minute
    assert all(p.schedule.acts_at("building_pool", k) for k in p.clock.step_range())
    assert p.schedule.produces_at("controller", 5) and not p.schedule.produces_at("controller", 6)
    assert p.schedule.produces_at("orchestrator", 6) and p.schedule.produces_at("pool-1", 6)
    # a controller that acts once a period sends step by step (a batch holds consecutive steps)
    assert "controller" not in p.schedule.batched_kinds
    p5 = _plan(step_s=60, period_s=300)
    assert [k for k in p5.clock.step_range() if p5.schedule.acts_at("controller", k)] == [4, 9]
    p300 = _plan(step_s=300)  # period 0: every step when steps are longer than a minute
    assert p300.schedule.controller_period_s == 300 and all(
        p300.schedule.acts_at("controller", k) for k in p300.clock.step_range()
    )
    p60 = _plan()
    assert all(p60.schedule.acts_at("controller", k) for k in p60.clock.step_range())
