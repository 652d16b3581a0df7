"""The feeder's loading (pvcosim.loading): the Case 1 peak share, measured in-process and in a
real co-simulation, and its calibration."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_e2e import run_ok

from pvcosim.cases import case_summary
from pvcosim.loading import PEAK_WINDOW_MIN, calibrated_house_peak_kw, peak_share, unit_load_kva
from pvcosim.scenario import load

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 1e4), min_size=PEAK_WINDOW_MIN, max_size=300),
       st.floats(1.0, 1e5))  # fmt: skip
def test_the_peak_share_is_the_largest_trailing_15_minute_mean(values, capacity):
    # the definition the comparison table used: pandas' trailing rolling mean, its maximum
    want = pd.Series(values).rolling(PEAK_WINDOW_MIN).mean().max() / capacity
    assert peak_share(np.array(values), capacity) == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_a_series_shorter_than_the_window_has_no_peak():
    assert np.isnan(peak_share(np.ones(PEAK_WINDOW_MIN - 1), 100.0))


@pytest.mark.parametrize("step_s", [60, 30, 300])
def test_the_in_process_case1_load_is_the_co_simulated_one(tmp_path, router_endpoint, step_s):
    """The houses stepped alone (pvcosim.loading) give, minute by minute, the building load the
    grid of a real Case 1 run saw (bus.parquet) at the scenario's scaling, and the calibrated
    scaling puts that run's recorded peak share where it was asked (tolerance 1e-9)."""
    ov = {"houses.count": 12, "run.minutes": 60, "run.start_minute": 1020,
          "run.warmup_min": 60 if step_s < 300 else 300, "run.step_s": step_s}  # fmt: skip
    scenario = load(CASE1, ov)
    unit = unit_load_kva(scenario)
    assert unit.shape == (60,) and (unit > 0).all()
    loading = calibrated_house_peak_kw(scenario, 0.6)
    args = [f"--set={k}={v}" for k, v in ov.items()]
    args.append(f"--set=houses.house_peak_kw={loading.calibrated_kw!r}")
    out = run_ok(CASE1, tmp_path / "run", router_endpoint, *args)
    bus = pd.read_parquet(out / "bus.parquet")
    per_step = bus.groupby("t_s").agg({"minute": "first", "p_load_kw": "sum", "q_load_kvar": "sum"})
    s_kva = np.hypot(per_step.p_load_kw, per_step.q_load_kvar).groupby(per_step.minute).mean()
    want = unit[:: max(1, step_s // 60)] / loading.calibrated_kw
    np.testing.assert_allclose(s_kva.to_numpy(), want, rtol=1e-9)
    assert case_summary(out)["load_peak_share"] == pytest.approx(0.6, rel=1e-9)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["scenario"]["houses"]["house_peak_kw"] == loading.calibrated_kw


def test_the_calibration_is_exact_and_names_the_scaling_it_started_from():
    # share(H) scales as 1/H: the calibrated H gives the target, whatever H the scenario had
    ov = {"houses.count": 8, "run.minutes": 120, "run.start_minute": 1020, "run.warmup_min": 0,
          "houses.prewarm_days": 0}  # fmt: skip
    a = calibrated_house_peak_kw(load(CASE1, ov), 0.75)
    b = calibrated_house_peak_kw(load(CASE1, {**ov, "houses.house_peak_kw": 2.0}), 0.75)
    assert a.calibrated_kw == pytest.approx(b.calibrated_kw, rel=1e-12)
    assert a.peak_share * a.house_peak_kw == pytest.approx(b.peak_share * 2.0, rel=1e-12)
    assert a.peak_share * a.house_peak_kw / a.calibrated_kw == pytest.approx(0.75, rel=1e-12)
    # a model option that changes the houses' load (the start-up lag) moves the scaling
    c = calibrated_house_peak_kw(load(CASE1, {**ov, "houses.hvac_start_tau_s": 60.0}), 0.75)
    assert c.calibrated_kw != a.calibrated_kw
    with pytest.raises(ValueError, match="shorter"):
        calibrated_house_peak_kw(load(CASE1, {**ov, "run.minutes": 10}))
    with pytest.raises(ValueError, match="target_share"):
        calibrated_house_peak_kw(load(CASE1, ov), 1.5)


def test_a_study_scales_every_run_of_a_day_seed_and_options_alike(tmp_path):
    """pvcosim.cases.calibrate_loading on planned runs of 12 houses: every case of a (day,
    seed) pair gets the same calibrated houses.house_peak_kw (the cases' controllers change no
    house), another seed its own, an option that changes the houses (the start-up lag) its own;
    runs of less than a day keep the scenario's; a run that sets the scaling itself is refused
    while the loading is calibrated."""
    from pvcosim.cases import Day, calibrate_loading, plan_runs
    from pvcosim.scenario import ScenarioError

    base = {"houses.count": 12}
    runs = plan_runs(tmp_path, ("case1", "case4"), [2019, 2020], [Day("scenario")], base)
    lag = plan_runs(tmp_path / "lag", ("case1",), [2019], [Day("scenario")],
                    {**base, "houses.hvac_start_tau_s": 60.0})  # fmt: skip
    lines = []
    got = calibrate_loading(runs + lag, 0.75, lines.append)
    by_seed = {seed: {s.overrides["houses.house_peak_kw"] for s in runs if s.seed == seed}
               for seed in (2019, 2020)}  # fmt: skip
    assert all(len(v) == 1 for v in by_seed.values()) and by_seed[2019] != by_seed[2020]
    assert lag[0].overrides["houses.house_peak_kw"] not in by_seed[2019]
    assert all(g.target_share == 0.75 for g in got.values()) and len(got) == 5
    assert any("houses.house_peak_kw" in line for line in lines)
    short = plan_runs(tmp_path / "s", ("case1",), [2019], [Day("scenario")],
                      {**base, "run.minutes": 600})  # fmt: skip
    lines.clear()
    assert calibrate_loading(short, 0.75, lines.append) == {}
    assert "houses.house_peak_kw" not in short[0].overrides and "less than a day" in lines[0]
    mine = plan_runs(tmp_path / "m", ("case1",), [2019], [Day("scenario")],
                     {**base, "houses.house_peak_kw": 4.0})  # fmt: skip
    with pytest.raises(ScenarioError, match="--peak-share 0"):
        calibrate_loading(mine, 0.75, lines.append)
    assert calibrate_loading(mine, None, lines.append) == {}
