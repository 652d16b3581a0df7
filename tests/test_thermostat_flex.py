"""Thermostat deadband, anti-cycling lock-outs and the paper's four unit groups (sec 2.1, 3)."""

import numpy as np

from pvcosim.control import flexibility as fx
from pvcosim.houses.thermostat import COOLING, HEATING, count_down, thermostat_step


def step(on, lock, t, cmd=0, mode=COOLING, sp=23.0, db=0.5, min_s=240):
    n = len(on)
    return thermostat_step(
        np.array(on),
        np.array(lock),
        np.array(t, float),
        np.full(n, sp),
        db,
        np.full(n, mode),
        np.full(n, cmd),
        min_s,
        min_s,
    )


def test_cooling_deadband_switches_at_band_edges():
    # 23 C +- 0.25 C: on at >= 23.25, off at <= 22.75, unchanged inside.
    on, lock, sw = step([False, False, True, True], [0, 0, 0, 0], [23.25, 23.1, 22.75, 22.9])
    assert on.tolist() == [True, False, False, True]
    assert sw.tolist() == [True, False, True, False]
    assert lock.tolist() == [240, 0, 240, 0]


def test_heating_mirrors_cooling():
    on, _, _ = step([False, True], [0, 0], [46.75, 47.25], mode=HEATING, sp=47.0)
    assert on.tolist() == [True, False]


def test_lockout_blocks_thermostat_and_command():
    # Too hot but locked off: stays off (why zone temperatures leave the band, paper 4.2).
    on, lock, sw = step([False, True], [120, 180], [24.0, 22.0], cmd=0)
    assert on.tolist() == [False, True] and not sw.any() and lock.tolist() == [120, 180]
    on, _, _ = step([True], [1], [23.0], cmd=-1)
    assert on.tolist() == [True]


def test_command_obeyed_inside_band_but_never_against_thermostat():
    on, lock, _ = step([True, False], [0, 0], [23.0, 23.0], cmd=np.array([-1, 1]))
    assert on.tolist() == [False, True] and lock.tolist() == [240, 240]
    # A unit that must turn on (too warm) ignores an off command.
    on, _, _ = step([False], [0], [23.3], cmd=-1)
    assert on.tolist() == [True]


def test_minimum_on_time_is_four_minutes():
    # Hand count: switched on at minute 0, locked through minutes 1-3, free at minute 4.
    on, lock = np.array([False]), np.array([0])
    history = []
    for temp in [23.3, 22.0, 22.0, 22.0, 22.0]:
        on, lock, _ = step(on, lock, [temp])
        history.append(bool(on[0]))
        lock = count_down(lock, 60)
    assert history == [True, True, True, True, False]


def test_the_lock_out_is_held_in_seconds_at_any_step():
    """Hand count at 1-s, 10-s and 7-minute-style uneven steps: a unit switched on at t = 0
    with a 240-s minimum is free at the first step boundary at or after t = 240 s."""
    for dt_s, free_at in ((1, 240), (10, 240), (15, 240), (300, 300), (900, 900)):
        on, lock, t = np.array([False]), np.array([0]), 0
        on, lock, _ = step(on, lock, [23.3])  # switched on at t = 0
        assert on[0] and lock[0] == 240
        while True:
            lock = count_down(lock, dt_s)
            t += dt_s
            on, lock, sw = step(on, lock, [22.0])  # too cold: the thermostat wants it off
            if sw[0]:
                break
            assert t < free_at, (dt_s, t)
        assert t == free_at and not on[0] and lock[0] == 240, (dt_s, t)


def test_groups_and_flexibility():
    on = np.array([True, True, False, False, True])
    lock = np.array([120, 0, 0, 0, 0])
    t = np.array([23.0, 23.0, 23.0, 23.3, 22.7])
    g = fx.classify(on, lock, t, np.full(5, 23.0), 0.5, np.full(5, COOLING))
    assert g.tolist() == [fx.LOCKOUT, fx.RAMP_DOWN, fx.RAMP_UP, fx.MUST_CHANGE, fx.MUST_CHANGE]
    up, down = fx.available_flexibility(g, np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    assert (up, down) == (3.0, 2.0)
