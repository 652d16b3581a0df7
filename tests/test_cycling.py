"""The houses' cycling against the paper's eq (1) and (2), and the baseline calibration (sec
2.1.1, 4.1): every house of the default day is stepped in-process (the same HousePool the
building pool service runs) and its hourly cycles are fitted with N = 4 Nmax X (1 - X)."""

from __future__ import annotations

import numpy as np
import pytest

from pvcosim.control import flexibility as fx
from pvcosim.houses.cycling import fit_nmax, hourly_cycles_and_runtime
from pvcosim.houses.pool import HousePool
from pvcosim.houses.thermostat import HEATING
from pvcosim.plan import house_bus_of
from pvcosim.scenario import from_dict
from pvcosim.timebase import data_minute
from pvcosim.weather.sources import load_weather


def test_cycles_and_runtime_of_a_square_wave():
    # Hand-made: on 10 min, off 20 min -> 2 cycles per hour at X = 1/3; always on -> 1 start, X 1.
    wave = np.tile(np.r_[np.ones(10), np.zeros(20)].astype(bool), 4)
    n, x = hourly_cycles_and_runtime(np.vstack([wave, np.ones(120, bool)]))
    np.testing.assert_array_equal(n, [[2, 2], [1, 0]])
    np.testing.assert_allclose(x, [[1 / 3, 1 / 3], [1, 1]])
    # eq (1) through these points: 2 = 4 Nmax (1/3)(2/3) -> Nmax = 2.25 exactly
    assert fit_nmax(n[:1], x[:1])[0] == pytest.approx(2.25, rel=1e-12)


WARMUP_MIN = 4320  # three days: the envelope's slowest mode (slab, furniture) is ~2.5 days


@pytest.fixture(scope="module")
def baseline_day():
    s = from_dict({"run": {"warmup_min": WARMUP_MIN}})
    weather = load_weather(dict(s["weather"]), s["run"]["seed"], 1440)
    pool = HousePool(s, np.arange(1, 101), house_bus_of(s))
    keys = ("hvac_on", "dhw_on", "t_zone_c", "t_tank_c", "p_hvac_kw", "p_dhw_kw",
            "hvac_lockout_s", "dhw_lockout_s")  # fmt: skip
    rec = {k: np.zeros((100, 1440)) for k in keys}
    flex = np.zeros((1440, 4))
    try:
        for k in range(-WARMUP_MIN, 1440):
            out = pool.step(k, weather.at(data_minute(k)), None)
            if k < 0:
                continue
            for key in keys:
                rec[key][:, k] = out[key]
            g_h = fx.classify(out["hvac_on"], out["hvac_lockout_s"], out["t_zone_c"],
                              out["hvac_setpoint_c"], 0.5, out["hvac_mode"])  # fmt: skip
            g_d = fx.classify(out["dhw_on"], out["dhw_lockout_s"], out["t_tank_c"],
                              out["dhw_setpoint_c"], 0.5, np.full(100, HEATING))  # fmt: skip
            flex[k, :2] = fx.available_flexibility(g_h, out["p_hvac_nom_kw"])
            flex[k, 2:] = fx.available_flexibility(g_d, out["p_dhw_nom_kw"])
        params = pool.params
    finally:
        pool.close()
    return rec, flex, params


def test_eq1_fits_each_house_with_nmax_in_the_field_range(baseline_day):
    rec, _, params = baseline_day
    n, x = hourly_cycles_and_runtime(rec["hvac_on"].astype(bool))
    fitted = fit_nmax(n, x)
    drawn = params["nmax_cyc_h"]
    # Henderson et al. (paper ref [22]): 2.4-3.5 cycles/h; 0.05 allows for the hourly counting.
    assert fitted.min() > 2.35 and fitted.max() < 3.55, (fitted.min(), fitted.max())
    # The resultant rate is the drawn one (the capacitance calibration in params.py): median
    # ratio within 5 %, every house within 10 %, and the ranking kept.
    ratio = fitted / drawn
    assert abs(np.median(ratio) - 1.0) < 0.05 and np.all(np.abs(ratio - 1.0) < 0.10)
    assert np.corrcoef(fitted, drawn)[0, 1] > 0.95
    # eq (1) explains the hourly counts: pooled over houses, the bell curve leaves far less
    # squared error than a constant rate would (coefficient of determination > 0.6).
    pred = 4.0 * fitted[:, None] * x * (1.0 - x)
    r2 = 1.0 - ((n - pred) ** 2).sum() / ((n - n.mean()) ** 2).sum()
    assert r2 > 0.6, r2


def test_baseline_matches_the_papers_figures(baseline_day):
    rec, flex, _ = baseline_day
    on = rec["hvac_on"].astype(bool)
    # Paper sec 4.1: the community's HVAC run-time fraction spans 10 %-68 % over the day. The
    # units are sized as the paper's (115 % of a design sensible load at the rated SHR 0.85),
    # and with EnergyPlus's coil (houses.coil = "adp") Tucson's dry air leaves them about 0.97
    # sensible: they run less than the paper's. The peak hour sits between the EnergyPlus
    # houses' (0.45 on the same draws, validation/rc_vs_energyplus.py) and the paper's 0.68
    # (docs/house_model.md; the fixed-SHR coil of earlier versions gave 0.61).
    hourly_x = on.mean(axis=0).reshape(24, 60).mean(axis=1)
    assert hourly_x.min() < 0.15 and 0.45 < hourly_x.max() < 0.80, hourly_x
    # Paper sec 5: about 44 cycles per unit per day in the baseline; within 25 %.
    prev = np.concatenate([np.zeros((100, 1), bool), on[:, :-1]], axis=1)
    per_unit = (on & ~prev).sum() / 100
    assert 33 <= per_unit <= 55, per_unit
    # Paper sec 4.2: zone temperatures leave the deadband by less than 0.3 C.
    assert (np.abs(rec["t_zone_c"] - 23.0) - 0.25).max() < 0.3
    # Paper Fig. 9: DHW ramp-up flexibility far exceeds its ramp-down flexibility (heaters idle
    # most of the day); HVAC has both, ramp-down dominant at midday, ramp-up at night.
    up_h, down_h, up_d, down_d = flex.T
    assert up_d.mean() > 10 * down_d.mean()
    assert rec["dhw_on"].mean() < 0.15
    # The paper's midday has more ramp-down than ramp-up (its units run 68 % of the hour);
    # ours run about half of it (above), so the two are of a size at midday: ramp-down
    # flexibility peaks in the afternoon, ramp-up at night.
    midday, night = slice(12 * 60, 17 * 60), slice(0, 6 * 60)
    assert down_h[midday].mean() > 2.0 * down_h[night].mean()
    assert up_h[night].mean() > up_h[midday].mean()
    assert down_h[midday].mean() > 0.5 * up_h[midday].mean()
    assert up_h[night].mean() > down_h[night].mean()


def test_the_pool_passes_the_scenario_deadband_to_eq2():
    """TDB of eq (2) is half of houses.deadband_c: a 1 C band gives half the capacitance."""
    caps = {}
    for band in (0.5, 1.0):
        s = from_dict({"houses": {"deadband_c": band}})
        pool = HousePool(s, np.array([1, 2, 3]), house_bus_of(s))
        try:
            caps[band] = pool.params["c_zone_j_k"].copy()
            np.testing.assert_array_equal(pool.fmus.get(["c_zone_j_k"])["c_zone_j_k"], caps[band])
        finally:
            pool.close()
    np.testing.assert_allclose(caps[1.0], 0.5 * caps[0.5], rtol=1e-12)
