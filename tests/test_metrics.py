"""Every run metric's definition (docs/results.md, "Metrics") against a hand calculation on a
small hand-made table: comfort against the base and the own band, the ANSI excursion at every
bus, starts, commanded switches, energy shifted, control events and their rebound."""

from __future__ import annotations

import numpy as np
import pytest

from pvcosim.results.comfort import Comfort, base_band_c
from pvcosim.results.metrics import Metrics
from pvcosim.results.shifting import Shifting

#: Sums of a few products of decimals: exact to float rounding.
TOL = 1e-12


def _houses(t_zone, sp, on=None, p=None):
    n = len(t_zone)
    return {"house": np.arange(1, n + 1), "t_zone_c": np.array(t_zone, dtype=float),
            "hvac_setpoint_c": np.array(sp, dtype=float), "hvac_mode": np.ones(n, dtype=np.int8),
            "hvac_on": np.array(on if on is not None else [False] * n),
            "p_hvac_kw": np.array(p if p is not None else [0.0] * n, dtype=float),
            "dhw_on": np.zeros(n, dtype=bool), "p_dhw_kw": np.zeros(n),
            "t_tank_c": np.full(n, 47.0), "dhw_setpoint_c": np.full(n, 47.0)}  # fmt: skip


def test_comfort_against_the_base_band_and_the_own_band_by_hand():
    """Two houses, band 23 +- 0.25 C, 1-minute steps; house 2's setpoint shifted to 23.5 C.

    By hand (excess = distance outside the band):
    step 0: t = 23.5, 23.1: base 0.25, 0 | own 0.25, |23.1 - 23.5| - 0.25 = 0.15
    step 1: t = 23.2, 23.9: base 0, 0.65 | own 0, 0.15
    base: discomfort (0.25 + 0.65) C x 1 min / 60 / 2 houses = 0.0075 C-h per house, worst
    0.65 C, 2 house-minutes outside; own: 0.55 / 120 C-h, worst 0.25 C, 3 house-minutes.
    """
    c = Comfort(2, 0.5, base_band_c({"houses": {"hvac_setpoint_c": 23.0}}), step_s=60)
    c.add(_houses([23.5, 23.1], [23.0, 23.5]))
    c.add(_houses([23.2, 23.9], [23.0, 23.5]))
    got = c.as_dict()
    assert got["discomfort_base_band_c_h"] == pytest.approx(0.0075, abs=TOL)
    assert got["zone_excess_max_base_band_c"] == pytest.approx(0.65, abs=TOL)
    assert got["comfort_violations_base_band_house_min"] == 2
    assert got["discomfort_own_band_c_h"] == pytest.approx(0.55 / 120, abs=TOL)
    assert got["zone_excess_max_own_band_c"] == pytest.approx(0.25, abs=TOL)
    assert got["comfort_violations_own_band_house_min"] == 3


def test_comfort_in_auto_mode_counts_nothing_between_the_two_bands():
    """Auto, heating 21 C and cooling 23 C, half band 0.25: the base band is 20.75-23.25 C.
    A zone at 22 C is inside it (0), one at 20.5 C 0.25 C below, one at 23.5 C 0.25 C above;
    30-s steps: 2 house-steps outside = 1 house-minute."""
    sc = {"houses": {"hvac_setpoint_c": 23.0, "hvac_heating_setpoint_c": 21.0,
                     "hvac_mode": "auto"}}  # fmt: skip
    c = Comfort(3, 0.5, base_band_c(sc), auto_range_c=(21.0, 23.0), step_s=30)
    c.add(_houses([22.0, 20.5, 23.5], [23.0, 21.0, 23.0]))
    got = c.as_dict()
    assert got["zone_excess_max_base_band_c"] == pytest.approx(0.25, abs=TOL)
    assert got["comfort_violations_base_band_house_min"] == 1.0
    assert got["discomfort_base_band_c_h"] == pytest.approx(0.5 * 30 / 3600 / 3, abs=TOL)


def test_ansi_excursion_and_extremes_at_every_bus_by_hand():
    """30-s steps, buses 1-3. ANSI C84.1 range A is 0.95-1.05 p.u. (paper sec 1).
    step 0: v = 1.00, 0.94, 1.06 -> outside 0, 0.01, 0.01 p.u.
    step 1: v = 1.00, 0.96, 0.93 -> outside 0, 0, 0.02 p.u.
    each for 0.5 min: bus 2 0.005, bus 3 0.015 p.u.-min; bus 3 between 0.93 and 1.06 p.u."""
    m = Metrics(1, 0.5, svr=False, monitored_bus=3, step_s=30, base_band_c=(23.0, 23.0))
    h = _houses([23.0], [23.0])
    for v in ([1.0, 0.94, 1.06], [1.0, 0.96, 0.93]):
        grid = {"bus": np.array([1, 2, 3]), "v_pu": np.array(v), "v_control_pu": v[2],
                "lin_err_max_pu": 0.0}  # fmt: skip
        m.add(0, grid, h)
    got = m.as_dict(None)
    assert got["ansi_excursion_pu_min_by_bus"]["2"] == pytest.approx(0.005, abs=TOL)
    assert got["ansi_excursion_bus3_pu_min"] == pytest.approx(0.015, abs=TOL)
    assert got["voltage_excursion_pu_min"] == got["ansi_excursion_bus3_pu_min"]  # the old key
    assert got["v_min_bus3_pu"] == 0.93 and got["v_max_bus3_pu"] == 1.06


#: One house, band 23 +- 0.5 C (deadband 1 C), 1-minute steps: (status, zone C, HVAC kW).
#: Commanded (the zone of the minute before strictly inside 22.5-23.5 C): 2 off, 9 on, 11 off;
#: the thermostat's (at or past a bound): 5 on (23.55), 8 off (22.5).
TABLE = [
    (True, 23.0, 3.0), (True, 23.2, 3.0),
    (False, 23.3, 0.0), (False, 23.45, 0.0), (False, 23.55, 0.0),  # 2: held off, 3.0 kW
    (True, 23.4, 3.2), (True, 23.0, 3.6), (True, 22.5, 3.1),  # 5: the thermostat's start
    (False, 22.7, 0.0),
    (True, 22.7, 2.5), (True, 22.6, 2.5),  # 9: held on, 2.5 kW
    (False, 22.8, 0.0), (False, 22.9, 0.0),  # 11: held off, 2.5 kW, to the end
]  # fmt: skip


def _shifting(before_min=2, after_min=3) -> Shifting:
    s = Shifting(1, 1.0, 0.5, step_s=60, before_min=before_min, after_min=after_min)
    s.prime(_houses([23.0], [23.0], [True], [3.0]))  # the warm-up: on
    for minute, (on, t, p) in enumerate(TABLE):
        s.add(minute, _houses([t], [23.0], [on], [p]))
    return s


def test_starts_and_commanded_switches_by_hand():
    got = _shifting().as_dict()
    assert got["hvac_starts_total"] == 2  # off -> on at minutes 5 and 9 (on in the warm-up)
    assert got["hvac_starts_per_unit"] == 2.0
    assert got["hvac_commanded_switches"] == 3  # minutes 2, 9, 11
    assert got["dhw_starts_total"] == 0 and got["dhw_commanded_switches"] == 0


def test_energy_shifted_by_hand():
    """Held off at 2-4 (3.0 kW, the last minute on): 3 x 3.0 kW-min = 0.15 kWh, down; held on at
    9-10 (2.5 kW, its first minute on): 2 x 2.5 = 5 kW-min, up, ended by the command of 11;
    held off at 11-12 (2.5 kW) when the recording ends: 5 kW-min, down."""
    got = _shifting().as_dict()
    assert got["energy_shifted_down_kwh"] == pytest.approx(0.15 + 5 / 60, abs=TOL)
    assert got["energy_shifted_up_kwh"] == pytest.approx(5 / 60, abs=TOL)
    assert got["energy_shifted_kwh"] == pytest.approx(0.15 + 10 / 60, abs=TOL)
    assert got["energy_shifted_hvac_kwh"] == got["energy_shifted_kwh"]
    assert got["energy_shifted_dhw_kwh"] == 0.0


def test_control_events_and_their_rebound_by_hand():
    """Level before: the mean of the 2 minutes before the event; the rebound window: 3 minutes
    from its end.
    down 2-4: level (3.0 + 3.0) / 2 = 3.0 kW; window 5-7 (3.2, 3.6, 3.1): peak 3.6 at 6,
    rebound 0.6 kW.
    up 9-10: level (3.1 + 0) / 2 = 1.55 kW; window 11-12 (the run ends): peak 0, -1.55 kW.
    down from 11: level (2.5 + 2.5) / 2 = 2.5 kW, not over when the recording ends."""
    got = _shifting().as_dict()
    ev = got["control_events"]
    assert [(e["direction"], e["start_minute"], e["end_minute"]) for e in ev] == [
        ("down", 2, 5), ("up", 9, 11), ("down", 11, None)]  # fmt: skip
    assert ev[0]["level_before_kw"] == pytest.approx(3.0, abs=TOL)
    assert ev[0]["peak_kw"] == 3.6 and ev[0]["peak_minute"] == 6
    assert ev[0]["rebound_kw"] == pytest.approx(0.6, abs=TOL) and ev[0]["window_min"] == 3
    assert ev[1]["rebound_kw"] == pytest.approx(-1.55, abs=TOL) and ev[1]["window_min"] == 2
    assert ev[2]["level_before_kw"] == pytest.approx(2.5, abs=TOL)
    assert ev[2]["rebound_kw"] is None
    assert got["control_events_down"] == 2 and got["control_events_up"] == 1
    assert got["rebound_peak_max_kw"] == pytest.approx(0.6, abs=TOL)


def test_an_event_that_begins_with_the_recording_takes_its_level_from_the_warm_up():
    """Warm-up: 2 houses on at 3.0 and 2.0 kW (5.0 kW); minute 0: house 1 commanded off (its
    zone 23.0 C inside 22.5-23.5 C) -> a down event from minute 0, its level 5.0 kW."""
    s = Shifting(2, 1.0, 0.5, step_s=60)
    s.warm_up(_houses([23.0, 23.0], [23.0, 23.0], [True, True], [3.0, 2.0]))
    s.add(0, _houses([23.1, 23.0], [23.0, 23.0], [False, True], [0.0, 2.0]))
    ev = s.as_dict()["control_events"]
    assert [(e["direction"], e["start_minute"]) for e in ev] == [("down", 0)]
    assert ev[0]["level_before_kw"] == pytest.approx(5.0, abs=TOL)


def test_the_strategies_study_refuses_a_bus_its_feeder_does_not_have(tmp_path):
    """``pvcosim strategies --bus 99``: one line naming the option and the feeder's buses,
    before any run starts."""
    from pvcosim.scenario import ScenarioError
    from pvcosim.study import run_strategies

    with pytest.raises(ScenarioError, match=r"--bus 99: no such bus in the feeder \(buses 1-33\)"):
        run_strategies(tmp_path, seeds="1", strategies="none", bus=99, progress=False)
    assert not (tmp_path / "runs").exists()


def test_a_summary_of_metrics_it_lacks_shows_them_absent():
    """A metrics.json of an older pvcosim with none of the shared metrics: the run summary
    prints every one of them as n/a (no SVR for the taps), without a traceback."""
    from pvcosim.cli.results import metrics_lines
    from pvcosim.results.summary import shared

    lines = metrics_lines({"n_houses": 3, "minutes": 10, "monitored_bus": 6})
    for _key, title in shared(6):
        line = next(ln for ln in lines if ln.strip().startswith(title))
        assert line.split()[-1] in ("n/a", "SVR"), line


def test_the_strategies_table_names_the_bus_it_was_asked_for():
    from pvcosim.study import COLUMNS, columns

    titles = [t for _, t in columns(18)]
    assert "ANSI excursion at bus 18 [p.u.-min]" in titles and "V min at bus 18 [p.u.]" in titles
    assert ("ansi_excursion_bus33_pu_min", "ANSI excursion at bus 33 [p.u.-min]") in COLUMNS


def test_the_cases_study_refuses_a_bus_its_feeder_does_not_have(tmp_path):
    from pvcosim.cases import run_ensemble
    from pvcosim.scenario import ScenarioError

    with pytest.raises(ScenarioError, match=r"--bus 0: no such bus in the feeder \(buses 1-33\)"):
        run_ensemble(tmp_path, router="tcp/127.0.0.1:7447", timeout_s=5.0, cases=("case1",),
                     seeds=[1], bus=0, log=lambda *_: None)  # fmt: skip
    assert not (tmp_path / "runs").exists() and not (tmp_path / "summary.json").exists()


def test_the_cases_table_adds_the_voltages_at_the_bus_asked_for():
    from pvcosim.cases import comparison_markdown

    q = {
        "n_houses": 3,
        "minutes": 10,
        "taps": None,
        "ansi_excursion_bus33_pu_min": 0.5,
        "ansi_excursion_bus18_pu_min": 0.25,
        "v_min_bus18_pu": 0.94,
        "v_max_bus18_pu": 1.0,
    }
    summary = {"cases": ["case1"], "bus": 18, "seeds": [1], "days": [{"label": "d"}],
               "runs": [{"case": "case1", "seed": 1, "day": "d", "quantities": q}]}  # fmt: skip
    text = comparison_markdown(summary)
    assert "| ANSI excursion at bus 33 [p.u.-min] | 0.5 |" in text
    assert "| ANSI excursion at bus 18 [p.u.-min] | 0.25 |" in text
    assert "| V min at bus 18 [p.u.] | 0.94 |" in text


def test_the_phases_metrics_by_hand():
    """Three buses (1 the substation), monitored bus 3, 1-minute steps; NaN: no such phase.

    step 0: a = 1, 0.94, 1.06 | b = 1, 1.00, - | c = 1, -, 0.96; unbalance 0.2 % at bus 1
    step 1: a = 1, 0.96, 1.04 | b = 1, 0.93, - | c = 1, -, 1.08; unbalance 3.5 % at bus 1
    Excursion outside 0.95-1.05 [p.u.-min], the substation left out: phase a 0.01 + 0.01 (step
    0) = 0.02, b 0.02 (bus 2, step 1), c 0.03 (bus 3, step 1); at bus 3: a 0.01, b none (no
    phase), c 0.03. Extremes: a 0.94-1.06, b 0.93-1.00, c 0.96-1.08. Unbalance: 3.5 % at bus
    1, one bus-minute above ANSI C84.1's 3 %. Taps r1 0 -> -1, r2 2 -> 4: 1 and 2 operations.
    """
    from pvcosim.results.phases import PhaseMetrics

    nan = np.nan
    m = PhaseMetrics(3, 60, 0.95, 1.05)
    steps = [
        ([1, 0.94, 1.06], [1, 1.00, nan], [1, nan, 0.96], [0.2, nan, nan], {"r1": 0, "r2": 2}),
        ([1, 0.96, 1.04], [1, 0.93, nan], [1, nan, 1.08], [3.5, nan, nan], {"r1": -1, "r2": 4}),
    ]
    for a, b, c, u, taps in steps:
        m.add({"bus": np.array([1, 2, 3]), "v_a_pu": np.array(a, float),
               "v_b_pu": np.array(b, float), "v_c_pu": np.array(c, float),
               "unbalance_pct": np.array(u, float), "taps": taps})  # fmt: skip
    got = m.as_dict()
    want = {"ansi_excursion_a_pu_min": 0.02, "ansi_excursion_b_pu_min": 0.02,
            "ansi_excursion_c_pu_min": 0.03, "ansi_excursion_bus3_a_pu_min": 0.01,
            "ansi_excursion_bus3_c_pu_min": 0.03, "v_min_a_pu": 0.94, "v_max_a_pu": 1.06,
            "v_min_b_pu": 0.93, "v_max_b_pu": 1.00, "v_min_c_pu": 0.96, "v_max_c_pu": 1.08,
            "unbalance_max_pct": 3.5, "unbalance_over_limit_bus_min": 1.0}  # fmt: skip
    for key, value in want.items():
        assert got[key] == pytest.approx(value, abs=TOL), key
    assert got["ansi_excursion_bus3_b_pu_min"] is None
    assert got["unbalance_max_bus"] == 1
    assert got["tap_operations_by_regulator"] == {"r1": 1, "r2": 2}
