"""Smart inverter functions (pvcosim/weather/inverter.py) against hand calculations and
IEEE 1547-2018's printed defaults, properties over random states, the scenario keys and the
PV service's use of them.

Tolerances: the functions are closed-form, so hand values agree to floating-point rounding;
``abs=1e-12`` on fractions and kvar of order 1-100 unless said otherwise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pvcosim import interfaces
from pvcosim.plan import make_plan
from pvcosim.scenario import DEFAULTS, ScenarioError, from_dict
from pvcosim.weather import inverter as inv
from pvcosim.weather.inverter import (
    InverterSettings,
    apparent_power_limit,
    constant_pf_q_kvar,
    curtail_p_kw,
    inverter_step,
    lag_factor,
    response_lag,
    volt_var_q_frac,
    volt_watt_p_frac,
)

TOL = 1e-12


def test_the_default_curves_are_ieee_1547_2018s():
    """Table 8 (volt-var) and Table 10 (volt-watt) of IEEE 1547-2018 as printed (and as
    Characteristic 1 of IEEE 1547.1-2020 Tables 25 and 31): Cat A V1..V4 = 0.90, 1.00, 1.00,
    1.10 V_N with Q = +25 %, 0, 0, -25 % of the nameplate apparent power, 10 s; Cat B 0.92,
    0.98, 1.02, 1.08 with +44 %, 0, 0, -44 %, 5 s; volt-watt 1.06 V_N at P_rated, 1.10 V_N at
    P2 (0 with P_min = 0), 10 s, the same for both categories."""
    assert inv.VOLT_VAR_POINTS["A"] == ((0.90, 1.00, 1.00, 1.10), (0.25, 0.0, 0.0, -0.25))
    assert inv.VOLT_VAR_POINTS["B"] == ((0.92, 0.98, 1.02, 1.08), (0.44, 0.0, 0.0, -0.44))
    assert inv.VOLT_VAR_RESPONSE_S == {"A": 10.0, "B": 5.0}
    assert inv.VOLT_WATT_POINTS == ((1.06, 1.10), (1.0, 0.0))
    assert inv.VOLT_WATT_RESPONSE_S == 10.0
    assert inv.VOLTAGE_MODES == ("volt_var", "volt_watt", "volt_var_volt_watt")


@pytest.mark.parametrize(
    "category, v, q",
    [
        # Category B: the breakpoints, half-way along each slope (0.44 / 2), beyond the ends
        ("B", 0.92, 0.44), ("B", 0.98, 0.0), ("B", 1.00, 0.0), ("B", 1.02, 0.0),
        ("B", 1.08, -0.44), ("B", 0.95, 0.22), ("B", 1.05, -0.22), ("B", 1.035, -0.11),
        ("B", 0.80, 0.44), ("B", 1.20, -0.44),
        # Category A: no dead band; 0.25 per 0.1 p.u., so 0.025 per 0.01 p.u.
        ("A", 0.90, 0.25), ("A", 1.00, 0.0), ("A", 1.10, -0.25), ("A", 0.95, 0.125),
        ("A", 1.01, -0.025), ("A", 0.99, 0.025), ("A", 0.70, 0.25), ("A", 1.30, -0.25),
    ],
)  # fmt: skip
def test_volt_var_is_the_curve_by_hand(category, v, q):
    vs, qs = inv.VOLT_VAR_POINTS[category]
    assert float(volt_var_q_frac(v, vs, qs)) == pytest.approx(q, abs=TOL)


def test_volt_var_takes_arrays_and_custom_points():
    v = np.array([[0.9, 1.0], [1.04, 1.2]])
    got = volt_var_q_frac(v, [0.95, 1.0, 1.05], [0.3, 0.0, -0.6])
    # 0.9 below the first point: 0.3; 1.04: 0.8 of the way from 0 to -0.6
    np.testing.assert_allclose(got, [[0.3, 0.0], [-0.48, -0.6]], atol=TOL)
    assert got.shape == (2, 2)


@pytest.mark.parametrize(
    "v, p",
    [(0.95, 1.0), (1.06, 1.0), (1.07, 0.75), (1.08, 0.5), (1.09, 0.25), (1.10, 0.0), (1.2, 0.0)],
)
def test_volt_watt_is_the_curve_by_hand(v, p):
    # Table 10: 1.0 at 1.06, falling by 0.25 per 0.01 p.u. to 0 at 1.10
    assert float(volt_watt_p_frac(v)) == pytest.approx(p, abs=TOL)


def test_constant_power_factor_by_hand():
    # pf 0.9: tan(phi) = sqrt(1 - 0.81) / 0.9 = 0.484322...; 9 kW -> 4.358899 kvar
    q = constant_pf_q_kvar([0.0, 9.0], 0.9)
    assert q.tolist()[0] == 0.0 and math.copysign(1.0, q[0]) == 1.0  # no -0.0
    assert q[1] == pytest.approx(-9.0 * math.sqrt(0.19) / 0.9, abs=TOL)
    assert float(constant_pf_q_kvar(9.0, 0.9, absorbing=False)) == pytest.approx(4.358899, abs=1e-6)
    assert float(constant_pf_q_kvar(5.0, 1.0)) == 0.0
    with pytest.raises(ValueError):
        constant_pf_q_kvar(1.0, 0.0)


def test_curtailment_caps_at_a_share_of_the_rating():
    np.testing.assert_array_equal(curtail_p_kw([0.0, 3.0, 6.0, 12.0], 10.0, 0.5), [0, 3, 5, 5])
    assert float(curtail_p_kw(7.0, 10.0, 0.0)) == 0.0


@pytest.mark.parametrize(
    "p, q, priority, want",
    [
        (9.0, -6.0, "reactive", (8.0, -6.0)),  # 10.8 kVA: P cut to sqrt(100 - 36)
        (9.0, -6.0, "active", (9.0, -math.sqrt(19.0))),  # Q cut to sqrt(100 - 81)
        (9.0, 6.0, "active", (9.0, math.sqrt(19.0))),
        (3.0, -12.0, "reactive", (0.0, -10.0)),  # Q alone above the rating
        (11.0, -2.0, "active", (10.0, 0.0)),  # P alone above it
        (6.0, -8.0, "reactive", (6.0, -8.0)),  # exactly at the rating: unchanged
        (5.0, 3.0, "active", (5.0, 3.0)),
    ],
)
def test_the_kva_limit_in_both_priorities_by_hand(p, q, priority, want):
    got = apparent_power_limit(p, q, 10.0, priority)
    assert [float(x) for x in got] == pytest.approx(list(want), abs=TOL)


def test_an_unknown_priority_or_mode_is_refused():
    with pytest.raises(ValueError, match="priority"):
        apparent_power_limit(1.0, 1.0, 2.0, "watts")
    with pytest.raises(ValueError, match="mode"):
        inverter_step([1.0], [1.0], [1.0], InverterSettings(mode="droop"), 60.0)


@pytest.mark.parametrize("dt_s, response_s", [(1.0, 5.0), (5.0, 5.0), (2.5, 10.0), (0.5, 10.0)])
def test_the_response_is_90_percent_done_at_the_response_time(dt_s, response_s):
    """A step dividing the response time: after T_ol / dt steps 0.9 of a step change is done,
    to rounding (1 - 10^(-n dt / T) = 1 - 10^-1)."""
    n = round(response_s / dt_s)
    for y0, target in ((0.0, 1.0), (0.2, -0.44)):
        y = y0
        for i in range(n):
            y = response_lag(y, target, dt_s, response_s)
            if i < n - 1:  # not yet there
                assert abs(y - y0) < 0.9 * abs(target - y0)
        assert float(y) == pytest.approx(y0 + 0.9 * (target - y0), abs=TOL)


@pytest.mark.parametrize("dt_s, response_s", [(3.0, 5.0), (60.0, 90.0), (4.0, 10.0)])
def test_the_response_follows_the_continuous_lag_at_a_step_not_dividing_it(dt_s, response_s):
    """At every sample t = n dt the response is the continuous one, 1 - 10^(-t / T_ol): the
    last sample before T_ol is short of 90 %, the first after it beyond."""
    y, t = 0.0, 0.0
    below = above = None
    while t < 3 * response_s:
        y, t = float(response_lag(y, 1.0, dt_s, response_s)), t + dt_s
        assert y == pytest.approx(1.0 - 10.0 ** (-t / response_s), abs=TOL)
        if t < response_s:
            below = y
        elif above is None:
            above = y
    assert below < 0.9 < above


def test_no_response_time_is_the_target_at_once():
    assert lag_factor(60.0, 0.0) == 1.0
    assert float(response_lag(0.3, -0.2, 1.0, 0.0)) == -0.2
    # the default Cat B volt-var at 60-s steps: 1 - 10^-12 of a change in one step
    assert lag_factor(60.0, 5.0) == pytest.approx(1.0 - 1e-12, abs=1e-15)
    with pytest.raises(ValueError):
        lag_factor(0.0, 5.0)


def _settings(**kw) -> InverterSettings:
    return InverterSettings(**kw)


def test_volt_var_in_a_step_carries_its_state():
    """Cat B at 1-s steps (5 s): the voltage steps from 1.0 to 1.08 p.u. after the first
    step; Q reaches 90 % of -0.44 S five steps later. A 10 kW PV, kVA ratio 1.1: S = 11 kVA."""
    s = _settings(mode="volt_var", kva_ratio=1.1)
    p, q, st_ = inverter_step([6.0], [1.0], [10.0], s, 1.0, None)
    assert p.tolist() == [6.0] and q.tolist() == [0.0]
    for _ in range(5):
        p, q, st_ = inverter_step([6.0], [1.08], [10.0], s, 1.0, st_)
    assert float(q[0]) == pytest.approx(0.9 * -0.44 * 11.0, abs=1e-11)
    assert float(st_.q_frac[0]) == pytest.approx(0.9 * -0.44, abs=TOL)
    assert p.tolist() == [6.0]  # 6^2 + 4.36^2 < 11^2: P untouched
    # the first step without a state starts where the curve is (no lag from zero)
    _, q0, _ = inverter_step([6.0], [1.08], [10.0], s, 1.0, None)
    assert float(q0[0]) == pytest.approx(-0.44 * 11.0, abs=TOL)


def test_volt_var_at_the_kva_rating_in_both_priorities():
    # Cat B at 1.10 p.u. (beyond V4): Q = -0.44 x 10 kVA = -4.4 kvar; 9.8 kW available
    p, q, _ = inverter_step([9.8], [1.10], [10.0], _settings(mode="volt_var"), 60.0)
    assert [float(p[0]), float(q[0])] == pytest.approx([math.sqrt(100 - 4.4**2), -4.4], abs=TOL)
    p, q, _ = inverter_step([9.8], [1.10], [10.0], _settings(mode="volt_var", priority="active"),
                            60.0)  # fmt: skip
    assert [float(p[0]), float(q[0])] == pytest.approx([9.8, -math.sqrt(100 - 9.8**2)], abs=TOL)


def test_volt_watt_and_the_combined_mode_by_hand():
    # 1.08 p.u.: cap 0.5 x 10 kW; 9 kW available -> 5 kW; with volt-var (Cat B) also -4.4 kvar
    p, q, st_ = inverter_step([9.0], [1.08], [10.0], _settings(mode="volt_watt"), 60.0)
    assert [float(p[0]), float(q[0])] == pytest.approx([5.0, 0.0], abs=TOL)
    assert st_.q_frac is None and float(st_.p_frac[0]) == pytest.approx(0.5, abs=TOL)
    p, q, _ = inverter_step([9.0], [1.08], [10.0], _settings(mode="volt_var_volt_watt"), 60.0)
    assert [float(p[0]), float(q[0])] == pytest.approx([5.0, -4.4], abs=TOL)
    # below V1 the cap is the rating: what is available goes out
    p, _, _ = inverter_step([9.0], [1.03], [10.0], _settings(mode="volt_watt"), 60.0)
    assert float(p[0]) == 9.0


def test_constant_pf_and_curtailment_in_a_step():
    # pf 0.9 absorbing on 10 kW of a 10 kVA inverter: 11.1 kVA asked, Q kept, P cut
    s = _settings(mode="constant_pf", power_factor=0.9)
    p, q, st_ = inverter_step([10.0], [1.0], [10.0], s, 60.0)
    q_want = -10.0 * math.sqrt(0.19) / 0.9
    assert st_ is None
    assert [float(p[0]), float(q[0])] == pytest.approx(
        [math.sqrt(100 - q_want**2), q_want], abs=TOL
    )
    # curtailed to 60 % first (6 kW), then pf 0.9: 6 + 2.906 kvar, within the rating
    s = _settings(mode="constant_pf", power_factor=0.9, curtailment=0.6)
    p, q, _ = inverter_step([10.0], [1.0], [10.0], s, 60.0)
    assert [float(p[0]), float(q[0])] == pytest.approx([6.0, 0.6 * q_want], abs=TOL)
    # curtailment in unity mode too
    p, q, _ = inverter_step([2.0, 9.0], [1.0, 1.0], [10.0, 10.0], _settings(curtailment=0.5), 60.0)
    assert p.tolist() == [2.0, 5.0] and q.tolist() == [0.0, 0.0]


def test_unity_is_todays_pv():
    """The default: the PV's output unchanged (above the nameplate too, as the paper's model
    allows under cloud enhancement), no reactive power, no state, whatever the voltage."""
    p_avail = np.array([0.0, 4.2, 10.3])
    p, q, st_ = inverter_step(p_avail, [0.8, 1.0, 1.2], [0.0, 10.0, 10.0], InverterSettings(), 60.0)
    assert p.tolist() == p_avail.tolist() and q.tolist() == [0.0, 0.0, 0.0] and st_ is None


MODES_WITH_LIMIT = [m for m in inv.INVERTER_MODES if m != "unity"]


@settings(max_examples=400, deadline=None)
@given(
    mode=st.sampled_from(MODES_WITH_LIMIT),
    category=st.sampled_from(inv.CATEGORIES),
    priority=st.sampled_from(inv.PRIORITIES),
    kva_ratio=st.floats(0.5, 2.0),
    curtailment=st.floats(0.0, 1.0),
    pf=st.floats(0.5, 1.0),
    absorbing=st.booleans(),
    response_s=st.sampled_from([0.0, 1.0, 5.0, 90.0]),
    steps=st.lists(st.tuples(st.floats(0.0, 1.3), st.floats(0.8, 1.2)), min_size=1, max_size=8),
    rated=st.lists(st.floats(0.0, 500.0), min_size=3, max_size=3),
)
def test_random_states_stay_within_the_rating_and_the_curve(
    mode, category, priority, kva_ratio, curtailment, pf, absorbing, response_s, steps, rated
):
    """Over random runs of steps: |S| never above the kVA rating, P never above what is
    available nor below 0, Q of volt-var within the curve's bounds (the lag only mixes
    values of the curve), the volt-watt cap's state within [0, 1], a curtailment below 1
    kept."""
    vv_v, vv_q = inv.VOLT_VAR_POINTS[category]
    s = InverterSettings(mode=mode, volt_var_v_pu=vv_v, volt_var_q=vv_q, kva_ratio=kva_ratio,
                         priority=priority, power_factor=pf, absorbing=absorbing,
                         curtailment=curtailment, volt_var_response_s=response_s,
                         volt_watt_response_s=response_s)  # fmt: skip
    rated_kw = np.array(rated)
    s_kva = kva_ratio * rated_kw
    state = None
    for share, v in steps:
        p_avail = share * rated_kw
        p, q, state = inverter_step(p_avail, np.full(3, v), rated_kw, s, 1.0, state)
        assert np.all(np.hypot(p, q) <= s_kva * (1 + 1e-12) + 1e-12)
        assert np.all(p >= 0.0) and np.all(p <= p_avail + 1e-12)
        if curtailment < 1.0:  # 1.0: no cap (the output may exceed the rated power)
            assert np.all(p <= curtailment * rated_kw + 1e-12)
        if "volt_var" in mode:
            assert np.all(q <= max(vv_q) * s_kva + 1e-12)
            assert np.all(q >= min(vv_q) * s_kva - 1e-12)
            assert np.all((state.q_frac >= min(vv_q) - TOL) & (state.q_frac <= max(vv_q) + TOL))
        if "volt_watt" in mode:
            assert np.all((state.p_frac >= -TOL) & (state.p_frac <= 1.0 + TOL))
        if mode == "constant_pf":  # the sign of the side asked for (or none)
            assert np.all(q <= 0.0) if absorbing else np.all(q >= 0.0)


@settings(max_examples=200, deadline=None)
@given(
    p_avail=st.lists(st.floats(0.0, 600.0), min_size=1, max_size=5),
    v=st.floats(0.5, 1.5),
    category=st.sampled_from(inv.CATEGORIES),
)
def test_unity_returns_todays_p_and_no_q_over_random_states(p_avail, v, category):
    vv_v, vv_q = inv.VOLT_VAR_POINTS[category]
    s = InverterSettings(volt_var_v_pu=vv_v, volt_var_q=vv_q)
    rated = np.full(len(p_avail), 100.0)
    p, q, st_ = inverter_step(np.array(p_avail), np.full(len(p_avail), v), rated, s, 60.0)
    assert p.tolist() == p_avail and not q.any() and st_ is None


# --- the scenario keys ---------------------------------------------------------------------


def test_the_default_keys_are_unity_and_resolve_to_category_b():
    assert DEFAULTS["pv"]["inverter"]["mode"] == "unity"
    s = InverterSettings.from_scenario(from_dict({})["pv"]["inverter"])
    assert s.mode == "unity" and s.volt_var_v_pu == inv.VOLT_VAR_POINTS["B"][0]
    assert s.volt_var_response_s == 5.0 and s.volt_watt_response_s == 10.0
    assert s.kva_ratio == 1.0 and s.priority == "reactive" and s.curtailment == 1.0
    a = from_dict({"pv": {"inverter": {"category": "A", "volt_watt_response_s": 0.0}}})
    s = InverterSettings.from_scenario(a["pv"]["inverter"])
    assert (s.volt_var_v_pu, s.volt_var_q) == inv.VOLT_VAR_POINTS["A"]
    assert s.volt_var_response_s == 10.0 and s.volt_watt_response_s == 0.0
    own = from_dict({"pv": {"inverter": {"volt_var_v_pu": [0.95, 1.05], "volt_var_q": [0.3, -0.3],
                                         "volt_watt_v_pu": [1.05, 1.1], "volt_watt_p": [1, 0.2],
                                         "power_factor_sense": "injecting"}}})  # fmt: skip
    s = InverterSettings.from_scenario(own["pv"]["inverter"])
    assert s.volt_var_q == (0.3, -0.3) and s.volt_watt_p == (1.0, 0.2) and not s.absorbing


def test_every_problem_of_the_inverter_keys_is_reported_at_once_by_key():
    bad = {
        "mode": "droop", "category": "C", "priority": "watts", "power_factor_sense": "lagging",
        "kva_ratio": 5.0, "power_factor": 0.2, "curtailment": 1.5, "volt_var_response_s": 1e5,
        "volt_var_v_pu": [1.1, 1.0, 0.9], "volt_var_q": [0.4, 0.0],
        "volt_watt_v_pu": [1.06, 1.1], "volt_watt_p": [0.2, 1.0],
    }  # fmt: skip
    with pytest.raises(ScenarioError) as e:
        from_dict({"pv": {"inverter": bad}})
    errors = e.value.errors
    for key in ("mode", "category", "priority", "power_factor_sense", "kva_ratio",
                "power_factor", "curtailment", "volt_var_response_s"):  # fmt: skip
        assert any(x.startswith(f"pv.inverter.{key}:") for x in errors), (key, errors)
    assert "pv.inverter.volt_var_v_pu / volt_var_q: 3 voltages but 2 values" in "\n".join(errors)
    assert any("volt_watt_p: the values must not rise" in x for x in errors), errors
    assert len(errors) == 10, errors


@pytest.mark.parametrize(
    "v, y, needle",
    [
        ([1.0], [0.0], "at least 2 points"),
        ([1.0, 0.9], [0.1, 0.0], "must not decrease"),
        ([0.9, 1.0, 1.0], [0.3, 0.1, 0.0], "two values (0.1, 0) at one voltage 1"),
        ([0.9, 1.1], [1.5, -0.2], "every value must be in [-1, 1], got 1.5"),
        ([0.2, 1.1], [0.5, -0.2], "every voltage must be in [0.5, 1.5], got 0.2"),
        ([0.9, "1.1"], [0.5, -0.2], "every voltage must be a finite number, got '1.1'"),
        ([0.9, 1.1], [0.5, math.nan], "every value must be a finite number, got nan"),
        ([0.9, 1.1], [-0.2, 0.5], "must not rise with the voltage"),
        ([], [0.1], "0 voltages but 1 values"),
    ],
)
def test_a_broken_volt_var_curve_is_named(v, y, needle):
    with pytest.raises(ScenarioError) as e:
        from_dict({"pv": {"inverter": {"volt_var_v_pu": v, "volt_var_q": y}}})
    assert any(x.startswith("pv.inverter.volt_var_v_pu / volt_var_q: ") and needle in x
               for x in e.value.errors), e.value.errors  # fmt: skip


# --- the wiring and the service --------------------------------------------------------------


@pytest.mark.parametrize("mode", inv.INVERTER_MODES)
def test_the_pv_reads_the_grid_only_where_its_mode_acts_on_the_voltage(mode):
    s = from_dict({"pv": {"inverter": {"mode": mode}}})
    reads = ("grid", "grid") in interfaces.inputs_of(s, "pv")
    assert reads == (mode in inv.VOLTAGE_MODES)
    # a feedback loop PV -> grid -> PV: neither sends a block at a time any more
    batched = make_plan(s, "r").schedule.batched_kinds
    assert ({"pv", "grid"} <= batched) == (not reads), batched


def _pv_service(scenario):
    from pvcosim.services.pv.service import PvService

    svc = PvService(make_plan(scenario, "r"), "pv")
    svc.setup()
    return svc


WEATHER = {"orchestrator": {"ghi_w_m2": 950.0, "t_out_c": 30.0}}


def test_the_service_acts_on_the_grids_voltage_of_the_step_before_and_resumes_its_state():
    """volt_var, Cat A, 90 s at 60-s steps: the first step sees 1.0 p.u. (no grid message
    yet: Q = 0), the next the grid's voltages; a service restored from the checkpoint state
    gives the next step as the one that ran on does."""
    from pvcosim.weather.pv import pv_power_kw

    s = from_dict({"pv": {"inverter": {"mode": "volt_var", "category": "A",
                                       "volt_var_response_s": 90.0}}})  # fmt: skip
    svc = _pv_service(s)
    n = len(svc.bus)
    out = svc.step(0, {"weather": WEATHER, "grid": {"grid": None}})["pv"]
    p_avail = pv_power_kw(950.0, 30.0, svc.nameplate_kw, **svc.params)
    np.testing.assert_array_equal(out["p_pv_kw"], p_avail)
    assert not out["q_pv_kvar"].any() and out["q_pv_kvar"].shape == (n,)
    v = np.full(n, 1.04)  # Cat A: -0.1 of the kVA rating
    out = svc.step(1, {"weather": WEATHER, "grid": {"grid": {"v_pu": v}}})["pv"]
    alpha = 1.0 - 10.0 ** (-60.0 / 90.0)
    np.testing.assert_allclose(out["q_pv_kvar"], alpha * -0.1 * svc.nameplate_kw, atol=TOL)
    saved = svc.checkpoint_state()
    again = _pv_service(s)
    again.restore_state([saved])
    a = svc.step(2, {"weather": WEATHER, "grid": {"grid": {"v_pu": v}}})["pv"]
    b = again.step(2, {"weather": WEATHER, "grid": {"grid": {"v_pu": v}}})["pv"]
    np.testing.assert_array_equal(a["q_pv_kvar"], b["q_pv_kvar"])
    want = (1.0 - (1.0 - alpha) ** 2) * -0.1 * svc.nameplate_kw  # two steps of the lag
    np.testing.assert_allclose(a["q_pv_kvar"], want, atol=TOL)


def test_the_service_in_unity_mode_is_todays():
    from pvcosim.weather.pv import pv_power_kw

    svc = _pv_service(from_dict({}))
    assert not svc.reads_voltage
    out = svc.step(0, {"weather": WEATHER})["pv"]
    np.testing.assert_array_equal(out["p_pv_kw"], pv_power_kw(950.0, 30.0, svc.nameplate_kw,
                                                               **svc.params))  # fmt: skip
    assert not out["q_pv_kvar"].any() and svc.checkpoint_state() is None
