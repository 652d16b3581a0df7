"""Weather at simulation steps of any length: weather_at_steps (sub-minute, 60 s, n minutes)."""

import numpy as np
import pandas as pd
import pvlib
import pytest

from pvcosim.timebase import STEP_S_ALLOWED
from pvcosim.weather.series import Weather
from pvcosim.weather.station import (
    TUCSON_ALTITUDE_M,
    TUCSON_LATITUDE,
    TUCSON_LONGITUDE,
    TUCSON_TZ,
)
from pvcosim.weather.steps import weather_at_steps
from pvcosim.weather.sun import solar_geometry
from pvcosim.weather.synthetic import synthetic_tucson_day

MEASURED = ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c")
SUN = ("sun_zenith_deg", "sun_azimuth_deg")
ALL = MEASURED + SUN + ("t_ground_c",)
DATE = "2019-07-15"


@pytest.fixture(scope="module")
def day7():
    return synthetic_tucson_day(7)


def tiny(t_out=(10.0, 20.0, 30.0)):
    """Three explicit minutes of a Weather (15 July, Tucson)."""
    t = np.asarray(t_out, np.float64)
    n = t.size
    return Weather(
        ghi_w_m2=np.array([0.0, 60.0, 120.0])[:n],
        dni_w_m2=np.zeros(n),
        dhi_w_m2=np.array([0.0, 60.0, 120.0])[:n],
        t_out_c=t,
        rh_pct=np.array([50.0, 40.0, 30.0])[:n],
        t_mains_c=np.full(n, 31.0),
        date=DATE,
    )


def pvlib_sun(seconds):
    """pvlib's apparent zenith and azimuth at ``seconds`` after MST midnight of DATE, built
    independently of the module's code path."""
    t0 = pd.Timestamp(f"{DATE} 00:00:00").tz_localize(TUCSON_TZ)
    times = pd.DatetimeIndex([t0 + pd.Timedelta(seconds=s) for s in seconds])
    sp = pvlib.solarposition.get_solarposition(
        times, TUCSON_LATITUDE, TUCSON_LONGITUDE, altitude=TUCSON_ALTITUDE_M
    )
    return sp["apparent_zenith"].to_numpy(), sp["azimuth"].to_numpy()


# --- 60 s: the minute arrays, bit for bit --------------------------------------------------------
def test_identity_at_60_s(day7):
    before = {name: getattr(day7, name).copy() for name in ALL}
    out = weather_at_steps(day7, 60, np.arange(len(day7)))
    assert set(out) == set(day7.at(0))
    for name in ALL:
        assert out[name].dtype == np.float64 and out[name].shape == (1440,)
        got = np.array([day7.at(k)[name] for k in range(1440)])
        np.testing.assert_array_equal(out[name], got)  # exact, no tolerance
    # an arbitrary order and repeats, and the result is a copy (the function is pure)
    some = np.array([720, 3, 3, 1439, 0])
    out2 = weather_at_steps(day7, 60, some)
    for name in ALL:
        np.testing.assert_array_equal(out2[name], [day7.at(int(k))[name] for k in some])
        out2[name][:] = -1.0
        np.testing.assert_array_equal(getattr(day7, name), before[name])


def test_solar_geometry_is_what_the_minutes_hold(day7):
    # the refactored solar_geometry (the shared pvlib path) gives the synthetic day's sun, which
    # clearsky_site computed with pvlib's Location: the same numbers, bit for bit
    sun = solar_geometry(DATE, 1440)
    for name in SUN:
        np.testing.assert_array_equal(sun[name], getattr(day7, name))


# --- sub-minute: linear interpolation between minute midpoints ------------------------------------
def test_30_s_steps_average_to_the_minute(day7):
    out = weather_at_steps(day7, 30, np.arange(2 * 1440))
    for name in MEASURED:
        v = getattr(day7, name)
        pair = out[name].reshape(1440, 2).mean(axis=1)
        # The steps of minute m sit at 60 m + 15 and 60 m + 45 s, a quarter minute either side
        # of the midpoint: their values are (3 v_m + v_{m-1}) / 4 and (3 v_m + v_{m+1}) / 4, so
        # they average to v_m + (v_{m-1} - 2 v_m + v_{m+1}) / 8 exactly. Tolerance: that
        # curvature term plus float rounding. A misplaced midpoint (e.g. at the step's start)
        # leaves a first-difference error, which this bound does not cover.
        m = np.arange(1, 1439)
        curvature = np.abs(v[m - 1] - 2 * v[m] + v[m + 1]) / 8
        tol = curvature + 1e-12 * np.maximum(1.0, np.abs(v[m]))
        assert np.all(np.abs(pair[m] - v[m]) <= tol), name
        # and where the series is not straight the two steps do differ from the minute value
        if name in ("ghi_w_m2", "t_out_c"):
            assert np.any(out[name][2 * m] != v[m])
    # the sun: computed, not interpolated; the pair's mean misses the midpoint value by the
    # curvature, zenith'' x (15 s)^2 / 2 <= ~2e-8 rad/s2 (at noon, zenith 10.7 deg) x 112.5 s2
    # = 1.3e-4 deg -> tolerance 3e-4 deg. Except at the horizon: SPA's refraction correction
    # switches off below the apparent horizon, a 0.57 deg jump inside the sunset minute.
    pair = out["sun_zenith_deg"].reshape(1440, 2).mean(axis=1)
    z = day7.sun_zenith_deg
    away = np.abs(z - 90.5) > 1.5
    assert (~away).sum() < 40  # some 15 minutes at sunrise and at sunset
    np.testing.assert_allclose(pair[away], z[away], rtol=0, atol=3e-4)


def test_interpolation_by_hand():
    w = tiny()  # t_out 10, 20, 30 at minute midpoints 30, 90, 150 s
    out = weather_at_steps(w, 30, np.arange(6))  # step midpoints 15, 45, ..., 165 s
    np.testing.assert_allclose(out["t_out_c"], [10.0, 12.5, 17.5, 22.5, 27.5, 30.0], atol=1e-12)
    np.testing.assert_allclose(out["ghi_w_m2"], [0.0, 15.0, 45.0, 75.0, 105.0, 120.0], atol=1e-12)
    np.testing.assert_allclose(out["rh_pct"], [50.0, 47.5, 42.5, 37.5, 32.5, 30.0], atol=1e-12)
    np.testing.assert_array_equal(out["t_mains_c"], 31.0)
    np.testing.assert_array_equal(out["t_ground_c"], w.t_ground_c[0])
    # 20 s: midpoints 10, 30, 50 s -> 10 (held), 10 (at the first midpoint), 10 + 10 * 20/60
    out = weather_at_steps(w, 20, np.array([0, 1, 2, 8]))
    np.testing.assert_allclose(out["t_out_c"], [10.0, 10.0, 10.0 + 10.0 / 3, 30.0], atol=1e-12)
    # 1 s: step 30 covers [30, 31) s, midpoint 30.5 s -> 10 + 10 * 0.5 / 60
    out = weather_at_steps(w, 1, np.array([29, 30, 179]))
    np.testing.assert_allclose(
        out["t_out_c"], [10.0, 10.0 + 10.0 * 0.5 / 60, 30.0], rtol=0, atol=1e-12
    )


def test_step_midpoint_of_step_0_at_1_s_is_half_a_second():
    w = tiny()
    out = weather_at_steps(w, 1, np.array([0]))
    z, a = pvlib_sun([0.5])
    assert out["sun_zenith_deg"][0] == pytest.approx(z[0], abs=1e-9)
    assert out["sun_azimuth_deg"][0] == pytest.approx(a[0], abs=1e-9)
    # the sun moves ~1e-3 deg in half a second at midnight: neither end of the step matches
    z_ends, _ = pvlib_sun([0.0, 1.0])
    assert np.all(np.abs(out["sun_zenith_deg"][0] - z_ends) > 1e-5)


@pytest.mark.parametrize(
    ("step_s", "j"),
    [(1, 12 * 3600 + 29 * 60 + 7), (1, 5 * 3600 + 31 * 60), (5, 3001), (12, 4321), (30, 1999)],
)
def test_sun_at_a_sub_minute_step_is_pvlib_at_that_instant(day7, step_s, j):
    out = weather_at_steps(day7, step_s, np.array([j]))
    z, a = pvlib_sun([(j + 0.5) * step_s])
    assert out["sun_zenith_deg"][0] == pytest.approx(z[0], abs=1e-9)
    assert out["sun_azimuth_deg"][0] == pytest.approx(a[0], abs=1e-9)
    # not the minute's value (which is 30 s - (j + 0.5) step_s mod 60 away)
    minute = (j * step_s) // 60
    if (j + 0.5) * step_s != 60 * minute + 30:
        assert out["sun_zenith_deg"][0] != day7.sun_zenith_deg[minute]


# --- steps of n minutes: means ------------------------------------------------------------------
def test_300_s_steps_are_five_minute_means(day7):
    out = weather_at_steps(day7, 300, np.arange(288))
    for name in MEASURED:
        v = getattr(day7, name)
        means = np.array([v[5 * j : 5 * j + 5].mean() for j in range(288)])
        np.testing.assert_allclose(out[name], means, rtol=1e-14, atol=1e-12)
    # the energy of the day is conserved: 300 s x step means = 60 s x minutes
    assert 300 * out["ghi_w_m2"].sum() == pytest.approx(60 * day7.ghi_w_m2.sum(), rel=1e-12)
    np.testing.assert_array_equal(out["t_ground_c"], day7.t_ground_c[0])
    # the sun at the step midpoint, 5 j + 2.5 minutes
    j = np.array([0, 100, 150, 287])
    z, a = pvlib_sun(300 * (j + 0.5))
    np.testing.assert_allclose(out["sun_zenith_deg"][j], z, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out["sun_azimuth_deg"][j], a, rtol=0, atol=1e-9)


def test_ground_is_the_value_of_the_day():
    w = synthetic_tucson_day(1, minutes=2 * 1440)
    day0, day1 = w.t_ground_c[0], w.t_ground_c[1440]
    assert day0 != day1
    out = weather_at_steps(w, 1, np.array([0, 86399, 86400, 2 * 86400 - 1]))
    np.testing.assert_array_equal(out["t_ground_c"], [day0, day0, day1, day1])
    # 15-minute steps: the last of day 0 and the first of day 1 (no step straddles midnight)
    out = weather_at_steps(w, 900, np.array([95, 96]))
    np.testing.assert_array_equal(out["t_ground_c"], [day0, day1])
    np.testing.assert_allclose(out["t_out_c"][0], w.t_out_c[1425:1440].mean(), rtol=1e-14)


# --- bad input -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("step_s", "steps", "message"),
    [
        (30, [0, 6], r"data step 6 outside 0\.\.5: the weather's 3 minutes hold 6 steps of 30 s"),
        (30, [-1], r"data step -1 outside 0\.\.5"),
        (1, [180], r"data step 180 outside 0\.\.179"),
        (60, [3], r"data step 3 outside 0\.\.2"),
        (120, [1], r"data step 1 outside 0\.\.0: .* 1 steps of 120 s"),  # only 1.5 steps
    ],
)
def test_step_outside_the_span_raises(step_s, steps, message):
    with pytest.raises(IndexError, match=message):
        weather_at_steps(tiny(), step_s, np.array(steps))


@pytest.mark.parametrize("step_s", [0, 7, 45, 61, 90, 960, -60, 1.5, 60.0, True, "60", None])
def test_bad_step_s_raises(step_s):
    with pytest.raises(ValueError, match=r"step_s must be .* one of 1, 2, 3, 4, 5, 6, 10, 12"):
        weather_at_steps(tiny(), step_s, np.array([0]))


def test_allowed_steps_and_data_step_types():
    w = tiny()
    for step_s in STEP_S_ALLOWED:
        n = 180 // step_s
        out = weather_at_steps(w, step_s, np.arange(n))
        assert all(out[name].shape == (n,) and out[name].dtype == np.float64 for name in ALL)
    assert weather_at_steps(w, 30, [])["t_out_c"].shape == (0,)
    with pytest.raises(TypeError, match="integers"):
        weather_at_steps(w, 30, np.array([0.0, 1.0]))
    with pytest.raises(ValueError, match="1-D"):
        weather_at_steps(w, 30, np.zeros((2, 2), dtype=int))
