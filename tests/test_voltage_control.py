"""Voltage regulation from HVAC/DHW flexibility and the Case 5 setpoint reset (paper sec 3, 4.4)."""

import numpy as np
import pytest

from pvcosim.control import flexibility as fx
from pvcosim.control import voltage_control as vc
from pvcosim.grid import placement
from pvcosim.houses.thermostat import COOLING, HEATING, thermostat_step

LO, MC, DN, UP = fx.LOCKOUT, fx.MUST_CHANGE, fx.RAMP_DOWN, fx.RAMP_UP
CASE4 = vc.ControlSettings(target_pu=1.0, deadband_pu=0.05)  # bus 33, 0.95..1.05 p.u.


def units(group, on=None, p=4.0, t=23.0, sp=23.0, db=0.5, mode=COOLING):
    group = np.asarray(group)
    if on is None:  # consistent with the group where it is implied
        on = group == DN
    return vc.Units(group, on, p, t, sp, db, mode)


def idle(n):
    """A DHW fleet that can do nothing (all locked out)."""
    return units([LO] * n, on=False, sp=47.0, mode=HEATING)


# ---------------------------------------------------------------- priority order


def test_priority_cooling_on_nearest_upper_bound_off_nearest_lower_bound():
    # Band 22.75..23.25 C.
    t = np.array([22.8, 23.2, 23.0, 23.2, 22.9, 22.76])
    g = np.array([UP, UP, UP, UP, DN, DN])
    on_order = vc.priority_order(g, t, 23.0, 0.5, COOLING, vc.ON)
    off_order = vc.priority_order(g, t, 23.0, 0.5, COOLING, vc.OFF)
    assert on_order.tolist() == [1, 3, 2, 0]  # tie 23.2 C: house order 1 before 3
    assert off_order.tolist() == [5, 4]


def test_priority_heating_and_dhw_mirrored():
    t = np.array([22.8, 23.2, 22.9, 23.1])
    g = np.array([UP, UP, DN, DN])
    assert vc.priority_order(g, t, 23.0, 0.5, HEATING, vc.ON).tolist() == [0, 1]
    assert vc.priority_order(g, t, 23.0, 0.5, HEATING, vc.OFF).tolist() == [3, 2]
    # Water heaters heat: 47 C +- 0.25 C; the coldest idle tank is switched on first.
    tank = np.array([47.2, 46.8, 47.0, 46.9, 47.1])
    gd = np.array([UP, UP, UP, DN, DN])
    assert vc.priority_order(gd, tank, 47.0, 0.5, HEATING, vc.ON).tolist() == [1, 2, 0]
    assert vc.priority_order(gd, tank, 47.0, 0.5, HEATING, vc.OFF).tolist() == [4, 3]


def test_priority_per_unit_setpoints_and_modes():
    # Distance to the relevant bound, not the temperature itself.
    t = np.array([24.0, 23.2])
    sp = np.array([24.0, 23.0])  # unit 0 is 0.25 C, unit 1 0.05 C from its upper bound
    assert vc.priority_order([UP, UP], t, sp, 0.5, COOLING, vc.ON).tolist() == [1, 0]
    # Mixed modes: cooling unit at 23.2 (0.05 from on-bound), heating unit at 22.9 (0.15).
    mode = np.array([COOLING, HEATING])
    order = vc.priority_order([UP, UP], [23.2, 22.9], 23.0, 0.5, mode, vc.ON)
    assert order.tolist() == [0, 1]


def test_priority_only_the_ramp_group_and_ties_by_house_id():
    g = np.array([LO, MC, UP, DN, UP])
    t = np.full(5, 23.0)
    assert vc.priority_order(g, t, 23.0, 0.5, COOLING, vc.ON).tolist() == [2, 4]
    assert vc.priority_order(g, t, 23.0, 0.5, COOLING, vc.OFF).tolist() == [3]
    house = np.array([10, 11, 9, 12, 3])
    assert vc.priority_order(g, t, 23.0, 0.5, COOLING, vc.ON, house=house).tolist() == [4, 2]
    with pytest.raises(ValueError):
        vc.priority_order(g, t, 23.0, 0.5, COOLING, 0)


# ---------------------------------------------------------------- procurement


def test_fewest_units_hand_calculation():
    # 0.94 p.u. with a 0.95 lower edge: 0.01 p.u. to recover; each 4 kW unit switched off
    # raises the voltage by 0.001 * 4 = 0.004 p.u.: 2 units give 0.008, 3 give 0.012 -> 3.
    n = 6
    t = np.array([22.9, 22.8, 23.1, 22.77, 23.2, 23.0])
    hvac = units([DN] * n, t=t)
    r = vc.procure(0.94, np.full(n, -0.001), hvac, idle(n), CASE4)
    assert r.direction == vc.OFF
    assert (r.hvac_cmd != 0).sum() == 3
    # The three closest to the lower bound 22.75 C: 22.77, 22.8, 22.9.
    assert np.flatnonzero(r.hvac_cmd == -1).tolist() == [0, 1, 3]
    assert r.used_hvac_down_kw == pytest.approx(12.0)
    assert r.used_hvac_up_kw == r.used_dhw_up_kw == r.used_dhw_down_kw == 0.0
    assert r.v_pred_pu == pytest.approx(0.94)
    assert r.v_after_pu == pytest.approx(0.952)
    assert r.satisfied
    assert not r.dhw_cmd.any()


def test_feeder_scale_enters_the_prediction_not_the_used_flexibility():
    # Same units on a bus scaled x2 (sensitivity per kW of house power doubles): 2 units.
    n = 4
    sens = vc.house_sensitivity(
        np.array([0.0, -0.001]), np.zeros(2), np.full(n, 1), np.array([0.0, 2.0]), 0.9
    )
    r = vc.procure(0.94, sens, units([DN] * n), idle(n), CASE4)
    assert (r.hvac_cmd == -1).sum() == 2
    assert r.used_hvac_down_kw == pytest.approx(8.0)  # nominal, unscaled


def test_aim_target_procures_to_the_setpoint():
    n = 20
    s = vc.ControlSettings(target_pu=1.0, deadband_pu=0.05, aim="target")
    r = vc.procure(0.94, np.full(n, -0.001), units([DN] * n), idle(n), s)
    assert (r.hvac_cmd == -1).sum() == 15  # 0.06 / 0.004
    m = vc.ControlSettings(target_pu=1.0, deadband_pu=0.05, margin_pu=0.002)
    r = vc.procure(0.94, np.full(n, -0.001), units([DN] * n), idle(n), m)
    assert (r.hvac_cmd == -1).sum() == 3  # 0.012 p.u. still covers 0.012


def test_inside_band_no_commands():
    n = 5
    hvac = units([DN, UP, DN, UP, DN])
    dhw = units([UP] * n, on=False, sp=47.0, mode=HEATING)
    for v in (0.95, 0.97, 1.0, 1.03, 1.05):
        r = vc.procure(v, np.full(n, -0.001), hvac, dhw, CASE4)
        assert r.direction == vc.NONE and not r.hvac_cmd.any() and not r.dhw_cmd.any()
        assert r.used_kw() == dict.fromkeys(r.used_kw(), 0.0)


def test_must_change_switchings_are_predicted():
    n = 4
    sens = np.full(n, -0.001)
    # 0.951 is inside, but a must-change unit that is off switches on (+4 kW -> -0.004 p.u.):
    # predicted 0.947, 0.003 short -> one ramp-down unit.
    hvac = units([MC, DN, DN, DN], on=[False, True, True, True])
    r = vc.procure(0.951, sens, hvac, idle(n), CASE4)
    assert r.v_pred_pu == pytest.approx(0.947)
    assert r.hvac_cmd.tolist() == [0, -1, 0, 0]
    # 0.948 is below, but a must-change unit that is on switches off (+0.004): predicted
    # 0.952, inside -> nothing to do.
    hvac = units([MC, DN, DN, DN], on=[True, True, True, True])
    r = vc.procure(0.948, sens, hvac, idle(n), CASE4)
    assert r.v_pred_pu == pytest.approx(0.952)
    assert r.direction == vc.NONE and not r.hvac_cmd.any()
    # Must-change water heaters count too.
    dhw = units([MC, LO, LO, LO], on=False, p=4.5, sp=47.0, mode=HEATING)
    assert vc.predict_voltage(1.0, sens, units([LO] * n, on=False), dhw) == pytest.approx(0.9955)


def test_hvac_before_dhw():
    n = 6
    sens = np.full(n, -0.001)
    hvac = units([DN, DN, LO, UP, MC, DN], on=[1, 1, 1, 0, 1, 1])
    dhw = units([DN] * n, p=4.5, t=47.0, sp=47.0, mode=HEATING)
    # 0.011 p.u. short of 0.95, minus the must-change unit's own +0.004: 0.007 needed; HVAC
    # ramp-down has 3 units (0.012): 2 of them suffice, no DHW.
    r = vc.procure(0.939, sens, hvac, dhw, CASE4)
    assert (r.hvac_cmd == -1).sum() == 2 and not r.dhw_cmd.any()
    # 0.025 p.u. needed: all 3 HVAC (0.012) then DHW 4.5 kW units (0.0045 each): 3 of them.
    r = vc.procure(0.921, sens, hvac, dhw, CASE4)
    assert np.flatnonzero(r.hvac_cmd).tolist() == [0, 1, 5]
    assert (r.dhw_cmd == -1).sum() == 3
    assert r.used_hvac_down_kw == pytest.approx(12.0)
    assert r.used_dhw_down_kw == pytest.approx(13.5)
    assert r.v_after_pu == pytest.approx(0.925 + 0.012 + 0.0135)


def test_overvoltage_uses_ramp_up():
    n = 6
    sens = np.full(n, -0.001)
    t = np.array([23.0, 23.2, 22.8, 23.0, 23.1, 23.24])
    hvac = units([UP, UP, DN, LO, UP, UP], on=[0, 0, 1, 0, 0, 0], t=t)
    r = vc.procure(1.059, sens, hvac, idle(n), CASE4)  # 0.009 over: 3 units (0.012)
    assert r.direction == vc.ON
    assert set(np.flatnonzero(r.hvac_cmd == 1)) == {5, 1, 4}  # closest to 23.25 C
    assert (r.hvac_cmd >= 0).all()
    assert r.used_hvac_up_kw == pytest.approx(12.0) and r.used_hvac_down_kw == 0.0
    assert r.v_after_pu == pytest.approx(1.047)


def test_lockout_and_must_change_never_commanded():
    rng = np.random.default_rng(7)
    n = 60
    g = rng.choice([LO, MC, DN, UP], size=n)
    on = np.where(g == DN, True, np.where(g == UP, False, rng.random(n) < 0.5))
    t = rng.uniform(22.76, 23.24, n)
    hvac = units(g, on=on, t=t)
    gd = rng.choice([LO, MC, DN, UP], size=n)
    ond = np.where(gd == DN, True, np.where(gd == UP, False, rng.random(n) < 0.5))
    dhw = units(gd, on=ond, p=4.5, t=rng.uniform(46.76, 47.24, n), sp=47.0, mode=HEATING)
    for v in (0.5, 0.7, 1.3, 1.5):  # far out: everything available is used
        r = vc.procure(v, np.full(n, -0.001), hvac, dhw, CASE4)
        assert not r.satisfied
        assert np.all(r.hvac_cmd[np.isin(g, [LO, MC])] == 0)
        assert np.all(r.dhw_cmd[np.isin(gd, [LO, MC])] == 0)
        want = DN if r.direction == vc.OFF else UP
        assert np.array_equal(r.hvac_cmd != 0, g == want)
        assert np.array_equal(r.dhw_cmd != 0, gd == want)


def test_commands_obeyed_by_the_thermostat_and_lockouts_kept():
    # From raw states through classify, procure and the building pool's thermostat step.
    on = np.array([True, True, True, False, True])
    lock = np.array([0, 0, 3, 0, 0])
    t = np.array([22.8, 22.9, 22.8, 23.1, 22.7])  # the last must switch off (<= 22.75)
    hvac = vc.Units.from_state(on, lock, t, 23.0, 0.5, COOLING, 4.0)
    assert hvac.group.tolist() == [DN, DN, LO, UP, MC]
    r = vc.procure(0.93, np.full(5, -0.001), hvac, idle(5), CASE4)
    # Predicted 0.934 (the must-change unit): 0.016 short, only 2 units free: both, unsatisfied.
    assert r.hvac_cmd.tolist() == [-1, -1, 0, 0, 0] and not r.satisfied
    new_on, new_lock, _ = thermostat_step(on, lock, t, 23.0, 0.5, COOLING, r.hvac_cmd, 4, 4)
    assert new_on.tolist() == [False, False, True, False, False]
    assert new_lock[2] == 3


def test_zero_sensitivity_units_skipped():
    n = 3
    sens = np.array([0.0, -0.001, -0.001])  # house 1 at the substation bus
    r = vc.procure(0.945, sens, units([DN] * n, t=[22.76, 22.9, 23.0]), idle(n), CASE4)
    assert r.hvac_cmd.tolist() == [0, -1, -1]


def test_determinism():
    rng = np.random.default_rng(3)
    n = 100
    g = rng.choice([LO, MC, DN, UP], size=n)
    t = np.round(rng.uniform(22.76, 23.24, n), 1)  # many exact ties
    hvac = units(g, on=np.where(g == DN, True, g == MC), t=t)
    dhw = units(rng.choice([DN, UP], size=n), p=4.5, t=47.0, sp=47.0, mode=HEATING)
    sens = -rng.uniform(1e-4, 1e-3, n)
    first = vc.procure(0.9, sens, hvac, dhw, CASE4)
    for _ in range(3):
        again = vc.procure(0.9, sens.copy(), hvac, dhw, CASE4)
        assert np.array_equal(first.hvac_cmd, again.hvac_cmd)
        assert np.array_equal(first.dhw_cmd, again.dhw_cmd)
        assert first.v_after_pu == again.v_after_pu


def test_house_sensitivity_matches_bus_loads():
    # s . dp_house == dv_dp . dP_bus + dv_dq . dQ_bus for the scaled bus loads.
    rng = np.random.default_rng(1)
    n_bus, n = 5, 12
    dv_dp = -rng.uniform(0, 1e-3, n_bus)
    dv_dq = -rng.uniform(0, 1e-3, n_bus)
    bidx = rng.integers(1, n_bus, n)
    scale = rng.uniform(1, 10, n_bus)
    dp = rng.uniform(0, 5, n)
    s = vc.house_sensitivity(dv_dp, dv_dq, bidx, scale, 0.9)
    p, q = placement.bus_loads(dp, bidx, scale, 0.9)
    assert np.dot(s, dp) == pytest.approx(np.dot(dv_dp, p) + np.dot(dv_dq, q))


def test_settings_validated():
    with pytest.raises(ValueError):
        vc.ControlSettings(deadband_pu=0.0)
    with pytest.raises(ValueError):
        vc.ControlSettings(aim="middle")
    with pytest.raises(ValueError):
        vc.ResetSettings(min_c=24.0)


# ---------------------------------------------------------------- setpoint reset (Case 5)

# The integrating rule with 1.0 +- 0.05 p.u., 50 C/p.u., 20.5..25.5 C, 0.5 C/step, back by
# 0.1 C once 0.01 p.u. inside.
RESET = vc.ResetSettings(
    rule="integrating", max_step_c=0.5, return_step_c=0.1, return_margin_pu=0.01
)


def test_reset_linear_in_excursion_and_rate_limited():
    assert vc.setpoint_reset(23.0, 0.948, RESET) == pytest.approx(23.1)  # 0.002 p.u. below
    assert vc.setpoint_reset(23.0, 1.054, RESET) == pytest.approx(22.8)  # 0.004 p.u. above
    assert vc.setpoint_reset(23.0, 0.90, RESET) == pytest.approx(23.5)  # capped at 0.5 C
    assert vc.setpoint_reset(23.0, 1.20, RESET) == pytest.approx(22.5)


def test_reset_limits():
    sp = 23.0
    trace = []
    for _ in range(20):
        sp = vc.setpoint_reset(sp, 0.90, RESET)
        trace.append(sp)
    assert max(trace) == 25.5 and trace[-1] == 25.5
    assert np.all(np.abs(np.diff([23.0, *trace])) <= 0.5 + 1e-12)
    for _ in range(20):
        sp = vc.setpoint_reset(sp, 1.10, RESET)
    assert sp == 20.5
    assert vc.setpoint_reset(26.0, 1.0, RESET) == 25.5  # an out-of-limit input is clipped


def test_reset_returns_to_base_when_comfortably_inside_and_holds_near_the_edge():
    assert vc.setpoint_reset(25.0, 1.0, RESET) == pytest.approx(24.9)
    assert vc.setpoint_reset(23.05, 1.0, RESET) == pytest.approx(23.0)
    assert vc.setpoint_reset(21.0, 1.03, RESET) == pytest.approx(21.1)
    assert vc.setpoint_reset(25.0, 0.955, RESET) == 25.0  # inside but within 0.01 of the edge
    assert vc.setpoint_reset(25.0, 0.95, RESET) == 25.0
    assert vc.setpoint_reset(23.0, 1.0, RESET) == 23.0


def test_reset_heating_mirrored():
    heat = vc.ResetSettings(rule="integrating", max_step_c=0.5, cooling=False)
    assert vc.setpoint_reset(23.0, 0.948, heat) == pytest.approx(22.9)
    assert vc.setpoint_reset(23.0, 1.052, heat) == pytest.approx(23.1)


# ---------------------------------------------------------------- the paper's reset rule

PAPER = vc.ResetSettings(max_step_c=0.45)  # rule "paper": 50 C/p.u., 0.45 C per reset at most


def test_resetting_settings_defaults_are_the_scenario_defaults():
    from pvcosim.scenario import DEFAULTS

    c = DEFAULTS["controller"]
    d = vc.ResetSettings()
    assert d.rule == c["reset_rule"]
    assert d.gain_c_per_pu == c["reset_gain_c_per_pu"]
    assert d.max_step_c == c["reset_max_step_c"] < 0.5  # paper: "less than 0.5 C"
    assert (d.min_c, d.max_c) == (c["reset_min_c"], c["reset_max_c"])
    assert d.return_step_c == c["reset_return_c"]
    assert d.return_margin_pu == c["reset_return_margin_pu"]


def test_paper_reset_raises_linearly_with_the_predicted_excursion():
    flat = lambda v: lambda sp: v  # noqa: E731 - a prediction that ignores the setpoint
    assert vc.setpoint_reset_paper(23.0, flat(0.948), PAPER) == pytest.approx(23.1)
    assert vc.setpoint_reset_paper(23.0, flat(0.946), PAPER) == pytest.approx(23.2)
    assert vc.setpoint_reset_paper(23.0, flat(0.90), PAPER) == pytest.approx(23.45)  # capped
    assert vc.setpoint_reset_paper(23.0, flat(1.054), PAPER) == pytest.approx(22.8)
    sp = 23.0
    for _ in range(20):
        sp = vc.setpoint_reset_paper(sp, flat(0.9), PAPER)
    assert sp == 25.5  # the reset limit


def test_paper_reset_returns_to_23_whenever_the_voltage_is_within_range():
    flat = lambda v: lambda sp: v  # noqa: E731
    assert vc.setpoint_reset_paper(25.0, flat(1.0), PAPER) == pytest.approx(24.55)
    assert vc.setpoint_reset_paper(23.3, flat(0.951), PAPER) == pytest.approx(23.0)
    assert vc.setpoint_reset_paper(21.0, flat(1.04), PAPER) == pytest.approx(21.45)
    assert vc.setpoint_reset_paper(23.0, flat(1.0), PAPER) == 23.0


def test_paper_reset_returns_only_as_far_as_the_predicted_rebound_allows():
    # A rebound model: every 0.1 C back from 25 C brings units on, -0.004 p.u. each, from a
    # present 0.962 p.u.: back to 24.7 C still gives 0.950 (in range), further would not.
    def predict(sp):
        return 0.962 - 0.04 * max(0.0, 25.0 - sp)

    assert vc.setpoint_reset_paper(25.0, predict, PAPER) == pytest.approx(25.0 - 0.6 * 0.45)
    # nothing fits: held
    assert vc.setpoint_reset_paper(25.0, lambda sp: 0.951 - (25.0 - sp), PAPER) == 25.0


def test_the_controller_sorts_units_at_the_setpoint_it_sends():
    # Raising the setpoint by 0.45 C puts an ON unit at 23.1 C below its new band (23.2..23.7):
    # its thermostat switches it off (must change), so it is no ramp-down flexibility and its
    # switching is part of the prediction at the new setpoint.
    on, lock, t = np.array([True, True]), np.zeros(2), np.array([23.1, 23.6])
    at = lambda sp: vc.Units.from_state(on, lock, t, sp, 0.5, COOLING, 4.0)  # noqa: E731
    assert at(23.0).group.tolist() == [DN, fx.HELD]
    assert at(23.45).group.tolist() == [MC, DN]
    sens = np.full(2, -0.001)
    assert vc.predict_voltage(0.94, sens, at(23.45), idle(2)) == pytest.approx(0.944)


# ---------------------------------------------------------------- comfort guard


def test_zone_rates_learn_each_units_rates_and_skip_the_minutes_after_a_switch():
    # Two units on a linear model: running -0.1 C/min (unit 0) and -0.05 (unit 1), idle
    # +0.03 C/min; each switches status every 5 minutes; the first minute after a switch runs
    # at half rate (capacity rise) and must not enter the estimate.
    rates = vc.ZoneRates(alpha=0.3)
    t = np.array([23.0, 23.0])
    run_rate = np.array([-0.1, -0.05])
    on = np.array([True, True])
    for k in range(40):
        if k % 5 == 0 and k:
            on = ~on
            step = np.where(on, 0.5 * run_rate, 0.03)
        else:
            step = np.where(on, run_rate, 0.03)
        t = t + step
        rates.update(on, t)
    np.testing.assert_allclose(rates.rate(True), run_rate, atol=1e-12)
    np.testing.assert_allclose(rates.rate(False), [0.03, 0.03], atol=1e-12)


def test_zone_rates_fall_back_to_the_others_median():
    rates = vc.ZoneRates()
    for k in range(4):
        rates.update(np.array([True, True, False]), np.array([23.0 - 0.1 * k, 23.0 - 0.2 * k,
                                                               23.0]))  # fmt: skip
    r = rates.rate(True)
    assert r[0] == pytest.approx(-0.1) and r[1] == pytest.approx(-0.2)
    assert r[2] == pytest.approx(-0.15)  # never seen running: the median of the others


def test_comfort_guard_keeps_commanded_units_in_their_band_through_the_lockout():
    # Band 22.75..23.25; running -0.1 C/min, idle +0.05 C/min, lock-outs 4 min.
    rates = vc.ZoneRates()
    n = 6
    t = np.array([22.8, 23.0, 23.2, 22.8, 23.0, 23.2])
    for k in range(3):
        rates.update(np.ones(n, bool), t + 0.1 * (2 - k))
    for k in range(3):
        rates.update(np.zeros(n, bool), t + 0.05 * k)
    units = vc.Units([UP] * 3 + [DN] * 3, [False] * 3 + [True] * 3, 4.0, t, 23.0, 0.5, COOLING)
    on_ok = vc.comfort_guard(units, rates, vc.ON, 4, 4, 0.0)
    off_ok = vc.comfort_guard(units, rates, vc.OFF, 4, 4, 0.0)
    # switched on: 4 min at -0.1 -> -0.4 C: only the unit at 23.2 stays >= 22.75 (22.8)
    assert on_ok[:3].tolist() == [False, False, True]
    # switched off: 4 min at +0.05 -> +0.2 C: 22.8 and 23.0 stay <= 23.25, 23.2 would not
    assert off_ok[3:].tolist() == [True, True, False]
    # procure never addresses a unit the guard excludes, and the tolerance widens the band
    r = vc.procure(0.9, np.full(n, -0.001), units, idle(n), CASE4, {vc.OFF: off_ok})
    assert r.hvac_cmd.tolist() == [0, 0, 0, -1, -1, 0]
    assert vc.comfort_guard(units, rates, vc.ON, 4, 4, 0.25)[:3].tolist() == [False, True, True]


# ------------------------------------------------ HVAC first, exhaustion reported (sec 3)
def _random_fleet(rng, n):
    """HVAC and DHW units in random groups, states and powers, with random sensitivities."""
    groups = rng.choice([LO, MC, DN, UP, fx.HELD], size=n)
    hvac = units(groups, on=rng.random(n) < 0.5, p=rng.uniform(2.0, 6.0, n),
                 t=rng.uniform(22.7, 23.3, n))  # fmt: skip
    dgroups = rng.choice([LO, MC, DN, UP], size=n)
    dhw = units(dgroups, on=dgroups == DN, p=4.5, t=rng.uniform(46.7, 47.3, n), sp=47.0,
                mode=HEATING)  # fmt: skip
    sens = -rng.uniform(0.0, 0.002, n) * (rng.random(n) < 0.95)  # a few at the substation
    return hvac, dhw, sens


@pytest.mark.parametrize("seed", range(300))
def test_no_water_heater_is_commanded_while_usable_hvac_flexibility_is_left(seed):
    # The paper (sec 3): "The strategy always uses the HVAC regulation flexibility first and
    # only when the HVAC flexibility is exhausted, the DHW flexibility is procured." Over
    # random fleets and voltages: whenever a water heater is commanded in direction d, every
    # usable HVAC unit of that direction (its ramp group, a helpful sensitivity, allowed by a
    # mask where one is given) is commanded too; and the procurement reports its flexibility
    # exhausted exactly when its aim is not reached, in the direction it needed.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 40))
    hvac, dhw, sens = _random_fleet(rng, n)
    allowed = None
    if seed % 3 == 0:  # a mask (the optional comfort guard)
        allowed = {d: rng.random(n) < 0.6 for d in (vc.ON, vc.OFF)}
    v = float(rng.uniform(0.9, 1.1))
    r = vc.procure(v, sens, hvac, dhw, CASE4, allowed)
    for d, group in ((vc.OFF, DN), (vc.ON, UP)):
        if not (r.dhw_cmd == d).any():
            continue
        usable = (hvac.group == group) & (sens < 0)
        if allowed is not None:
            usable &= allowed[d]
        assert (r.hvac_cmd[usable] == d).all(), (seed, d)
    if r.direction == vc.NONE:
        assert r.satisfied and not r.hvac_cmd.any() and not r.dhw_cmd.any()
    elif not r.satisfied:  # exhausted: nothing helpful of that direction left unused
        group = DN if r.direction == vc.OFF else UP
        left_hvac = (hvac.group == group) & (sens < 0) & (r.hvac_cmd == 0)
        if allowed is not None:
            left_hvac &= allowed[r.direction]
        left_dhw = (dhw.group == group) & (sens < 0) & (r.dhw_cmd == 0)
        assert not left_hvac.any() and not left_dhw.any(), seed
