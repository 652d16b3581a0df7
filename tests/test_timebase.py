"""The run's step length: the allowed lengths, the scenario's spans in steps, the plan's clock."""

from __future__ import annotations

import pytest

from pvcosim.plan import data_step, step_problems, steps_in
from pvcosim.timebase import STEP_S_ALLOWED, check_step_s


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
    assert "run.minutes: 62" in errs[1] or any("run.minutes: 62" in e for e in errs)
    assert step_problems({"step_s": 45})[0].startswith("run.step_s must be")


def test_steps_in_minutes_and_the_warm_up_day_repeated():
    assert steps_in(1440, 1) == 86_400 and steps_in(1440, 60) == 1440 and steps_in(60, 900) == 4
    # a warm-up step before 0 takes the data of the same time of the first day
    assert data_step(-1, 1) == 86_399 and data_step(-1, 60) == 1439 and data_step(5, 10) == 5
