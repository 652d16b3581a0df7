"""The step voltage regulator's time delay (paper sec 2.2.2), minute by minute and in seconds."""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pvcosim.grid.svr import svr_step_s


def run_s(voltages, dt_s, delay_s, mechanism_s=0.0):
    """Taps after each step, and the time of each move [s from the start of the first step]."""
    tap, timer, busy, taps, moves = 0, 0.0, 0.0, [], []
    for k, v in enumerate(voltages):
        new, timer, busy = svr_step_s(v, tap, timer, busy, dt_s, delay_s=delay_s,
                                      mechanism_s=mechanism_s)  # fmt: skip
        if new != tap:
            moves.append((k + 1) * dt_s)
        tap = new
        taps.append(tap)
    return taps, moves


def run(voltages, delay_min):
    """Taps of the regulator stepped once a minute with a delay of ``delay_min`` minutes."""
    return run_s(voltages, 60.0, 60.0 * delay_min)[0]


def test_no_delay_moves_in_the_first_minute_out_of_band():
    # band 1.0 +- 0.0125: 0.985 is out (low) -> raise one step per minute while out
    assert run([1.0, 0.985, 0.985, 0.99, 1.0], delay_min=0) == [0, 1, 2, 2, 2]


def test_a_one_minute_delay_ignores_single_minute_dips():
    # a one-minute dip (a passing cloud) does not move the tap; a sustained one does, late,
    # and each further step waits the delay again (restarted after the move)
    assert run([1.0, 0.985, 1.0, 0.985, 0.985, 0.985, 0.985], delay_min=1) == [0, 0, 0, 0, 1, 1, 2]


def test_high_voltage_lowers_the_tap():
    assert run([1.02, 1.02], delay_min=0) == [-1, -2]


def test_the_delay_restarts_after_a_move_and_when_the_side_changes():
    # The review's case (Case 3, minutes 753-754): with delay_min = 1, minute 1 at 0.985 p.u.
    # moved 0 -> 1 after a minute below, then minute 2 at 1.014 p.u. moved straight back (the
    # counter had kept counting). Now the minute above the band is a first minute on that side.
    assert run([0.985, 0.985, 1.014], delay_min=1) == [0, 1, 1]
    assert run([0.985, 0.985, 1.014, 1.014], delay_min=1) == [0, 1, 1, 0]
    # side change without a move: below, then above - the delay starts again on the new side
    assert run([0.985, 1.014, 1.014, 1.014], delay_min=2) == [0, 0, 0, -1]


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.sampled_from([0.97, 0.985, 0.99, 1.0, 1.01, 1.014, 1.03]), min_size=1, max_size=60),
    st.integers(0, 4),
)
def test_every_move_follows_more_than_delay_minutes_out_of_band_on_its_side(voltages, delay):
    tap, timer, busy = 0, 0.0, 0.0
    side_run = 0  # consecutive minutes out of band on the present side since the last move
    last_side = 0
    for v in voltages:
        err = v - 1.0
        side = 0 if abs(err) <= 0.0125 else int(np.sign(err))
        side_run = side_run + 1 if side != 0 and side == last_side else (1 if side else 0)
        last_side = side
        new, timer, busy = svr_step_s(v, tap, timer, busy, 60.0, delay_s=60.0 * delay)
        if new != tap:
            assert side_run > delay  # the voltage stayed out on this side long enough
            assert np.sign(tap - new) == side  # toward the band
            side_run = 0  # the delay restarts after a move
            assert timer == 0.0
        tap = new


# -- the regulator in seconds against the minute rule ------------------------------------------
def minute_rule(voltages, delay_min):
    """The minute regulator written out on its own (the rule of pvcosim before the seconds
    version): a signed count of minutes out of band on one
    side, restarted in band, on a side change and after a move; one step when it exceeds the
    delay."""
    tap, count, taps = 0, 0, []
    for v in voltages:
        side = 0 if abs(v - 1.0) <= 0.0125 else (1 if v > 1.0 else -1)
        count = 0 if side == 0 else (count + side if count * side > 0 else side)
        if side and abs(count) > delay_min and -16 <= tap - side <= 16:
            tap, count = tap - side, 0
        taps.append(tap)
    return taps


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.sampled_from([0.98, 0.985, 0.99, 1.0, 1.01, 1.014, 1.02]), max_size=40),
    st.integers(0, 4),
)
def test_in_seconds_equals_the_minute_rule_at_60_s_steps(voltages, delay_min):
    """svr_step_s at dt = 60 s, delay = 60 * delay_min, no mechanism time, is the minute
    rule (these voltages are at most 0.0075 p.u. out of band: one step a move)."""
    assert run(voltages, delay_min) == minute_rule(voltages, delay_min)


def test_a_30_s_delay_at_1_s_steps_moves_after_30_s_out_of_band_then_waits_again():
    # out of band (low) from t = 0: the timer passes 30 s in the 31st step (t = 31 s), the
    # move restarts it, so a sustained excursion gives a step every 31 s
    taps, moves = run_s([0.985] * 100, 1.0, 30.0)
    assert moves == [31.0, 62.0, 93.0]
    # a 20 s dip moves nothing, however often it comes
    assert run_s(([0.985] * 20 + [1.0] * 5) * 4, 1.0, 30.0)[1] == []


def test_the_mechanism_time_comes_before_the_next_delay():
    # 5 s of mechanism after each move: the next delay counts from its end
    assert run_s([0.985] * 100, 1.0, 30.0, mechanism_s=5.0)[1] == [31.0, 67.0]
    # at 10 s steps the delay is resolved to a step: moves at 40 s (timer 40 > 30), then the
    # mechanism takes 5 s of the next step and the timer passes 30 s at 80 s
    assert run_s([0.985] * 10, 10.0, 30.0, mechanism_s=5.0)[1] == [40.0, 80.0]


def test_the_delay_in_seconds_restarts_when_the_side_changes():
    # 20 s below, then above: the 30 s count starts again on the new side
    taps, moves = run_s([0.985] * 20 + [1.014] * 40, 1.0, 30.0)
    assert moves == [51.0] and taps[-1] == -1


@pytest.mark.parametrize("bad", [{"dt_s": 0.0}, {"delay_s": -1.0}, {"mechanism_s": float("nan")}])
def test_bad_times_are_refused(bad):
    args = {"dt_s": 1.0, "delay_s": 30.0, "mechanism_s": 0.0, **bad}
    dt = args.pop("dt_s")
    with pytest.raises(ValueError):
        svr_step_s(1.0, 0, 0.0, 0.0, dt, **args)


def test_the_old_minute_keys_are_refused_naming_their_replacements():
    from pvcosim.scenario import ScenarioError, from_dict

    with pytest.raises(ScenarioError) as e:
        from_dict({"grid": {"svr": {"enabled": True, "delay_min": 1, "max_steps_per_minute": 2}}})
    text = str(e.value)
    assert "2 problem(s)" in text, text
    assert "grid.svr.delay_min: renamed: use grid.svr.delay_s, in seconds" in text, text
    assert "grid.svr.max_steps_per_minute: renamed: use grid.svr.max_steps_per_move" in text


def test_the_shipped_cases_keep_their_one_minute_delay_in_seconds():
    from pvcosim.scenario import load

    for case in ("case2", "case3"):
        path = Path(__file__).resolve().parents[1] / f"deploy/scenarios/{case}.toml"
        svr = load(path)["grid"]["svr"]
        assert svr["delay_s"] == 60 and svr["mechanism_s"] == 0.0 and svr["max_steps_per_move"] == 1


# ------------------------------------------------ the load flexibility first (Case 3)
def test_flexibility_first_waits_for_an_exhausted_report():
    # bus 6 low for 5 minutes (one-minute delay): the regulator alone moves at minutes 2 and 4;
    # with flexibility left (report 0) it waits; once the controller reports its ramp-down
    # exhausted (-1) it moves at the first minute its own delay allows.
    v = [0.985] * 5
    tap = timer = busy = 0
    moves = []
    for k, (volt, report) in enumerate(zip(v, [0, 0, -1, -1, -1], strict=True)):
        new, timer, busy = svr_step_s(volt, tap, timer, busy, 60.0, delay_s=60.0, exhausted=report)
        moves += [k] if new != tap else []
        tap = new
    assert moves == [2, 4]
    # an exhausted ramp-up (+1) is no reason to raise the tap for a low voltage
    new, _, _ = svr_step_s(0.985, 0, 600.0, 0.0, 60.0, delay_s=60.0, exhausted=1)
    assert new == 0


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(0.95, 1.05), st.sampled_from([None, -1, 0, 1])),
        min_size=1,
        max_size=60,
    ),  # fmt: skip
    st.sampled_from([0.0, 60.0, 120.0]),
    st.sampled_from([0.0, 180.0, 600.0]),
)
def test_the_tap_never_moves_while_the_controller_reports_flexibility_toward_the_need(
    steps, delay_s, wait_max_s
):
    # Over random voltages and reports: a move toward raising the voltage (tap up) needs the
    # ramp-down flexibility exhausted (report -1), toward lowering it (tap down) the ramp-up
    # (+1), unless the voltage has been out of band on that side for more than wait_max_s;
    # with no report (None) the step is the regulator's alone.
    tap, timer, busy = 0, 0.0, 0.0
    for v, report in steps:
        prev_timer = timer
        new, timer, busy = svr_step_s(v, tap, timer, busy, 60.0, delay_s=delay_s,
                                      exhausted=report, wait_max_s=wait_max_s)  # fmt: skip
        alone = svr_step_s(v, tap, prev_timer, 0.0, 60.0, delay_s=delay_s)
        if report is None:
            assert (new, timer, busy) == alone
        if new != tap:
            side = 1 if v > 1.0 else -1
            waited = abs(prev_timer) + 60.0 if prev_timer * side > 0 else 60.0
            assert report in (None, side) or waited > wait_max_s, (v, report, waited)
            assert new - tap == -side  # toward the band
            assert alone[0] == new  # and only where the regulator alone would move too
        tap = new
