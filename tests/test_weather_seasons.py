"""Weather for any day of the year: the synthetic generator's seasons, the monthly climate it
is built on, multi-day spans, and the NSRDB PSM3 reader."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import numpy as np
import pytest

from pvcosim.weather import climate, tmy, tmy_day
from pvcosim.weather.sources import load_weather, validate_weather_spec
from pvcosim.weather.station import T_DEW_JULY_C, T_MAX_JULY_C, T_MIN_JULY_C
from pvcosim.weather.synthetic import synthetic_tucson_day

YEAR_MIN = 365 * 1440


@pytest.fixture(scope="module")
def year_epw():
    return tmy.read_typical_year(tmy.default_path(), "epw")


@pytest.fixture(scope="module")
def synthetic_year():
    return synthetic_tucson_day(7, "2019-01-01", YEAR_MIN)


def _monthly(values: np.ndarray, how: str) -> np.ndarray:
    """Monthly means of the daily max/min/mean of a 365-day minute series."""
    daily = getattr(values.reshape(365, 1440), how)(axis=1)
    month = np.array([(dt.date(2019, 1, 1) + dt.timedelta(days=d)).month for d in range(365)])
    return np.array([daily[month == m].mean() for m in range(1, 13)])


def test_climate_tables_are_those_of_the_shipped_typical_year(year_epw):
    """The TMY columns of pvcosim.weather.climate are recomputed from the shipped file
    (pvcosim.weather.tmy_day.monthly_climate_from_typical_year)."""
    got = tmy_day.monthly_climate_from_typical_year(year_epw)
    assert got["t_max_c"] == climate.TMY_T_MAX_C
    assert got["t_min_c"] == climate.TMY_T_MIN_C
    assert got["t_dew_c"] == climate.TMY_T_DEW_C
    assert got["kc_deficit"] == climate.TMY_KC_DEFICIT


def test_july_15_keeps_the_july_normals_and_the_july_day_is_unchanged():
    c = climate.day_climate("2019-07-15", T_MAX_JULY_C, T_MIN_JULY_C, T_DEW_JULY_C)
    assert (c.t_max_c, c.t_min_c, c.t_dew_c) == (T_MAX_JULY_C, T_MIN_JULY_C, T_DEW_JULY_C)
    assert c.cloud_activity == 1.0 and c.linke_turbidity == 3.3
    # The July day every case runs on is the one generated before the generator learnt the
    # seasons: tests/data/july_day/july_day.npz, made by commit f5c42f5's generator (see its
    # make_reference.py). Tolerance 1e-9 relative: numpy's vectorised sin/exp may differ in
    # the last bits between CPUs (a digest of the bytes did: it held on the machine that made
    # it only); a changed model moves values by far more.
    ref = np.load(Path(__file__).parent / "data" / "july_day" / "july_day.npz")
    for seed in (7, 2019):
        w = synthetic_tucson_day(seed)
        for n in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c"):
            np.testing.assert_allclose(getattr(w, n), ref[f"{n}_{seed}"], rtol=1e-9, atol=1e-9,
                                       err_msg=f"{n}, seed {seed}")  # fmt: skip


def test_synthetic_year_follows_the_monthly_normals(synthetic_year):
    """Monthly mean daily max and min of a synthetic year against the normals it is built
    from (cloud cooling and the AR noise move them by well under 1.5 C)."""
    w = synthetic_year
    t_max = _monthly(w.t_out_c, "max")
    t_min = _monthly(w.t_out_c, "min")
    july = 6
    want_max = T_MAX_JULY_C + np.asarray(climate.TMY_T_MAX_C) - climate.TMY_T_MAX_C[july]
    want_min = T_MIN_JULY_C + np.asarray(climate.TMY_T_MIN_C) - climate.TMY_T_MIN_C[july]
    np.testing.assert_allclose(t_max, want_max, atol=1.5)
    np.testing.assert_allclose(t_min, want_min, atol=1.5)
    # winter is cold, summer hot: January's mean is 15-25 C below July's
    assert 15.0 < _monthly(w.t_out_c, "mean")[july] - _monthly(w.t_out_c, "mean")[0] < 25.0


def test_synthetic_year_irradiance_against_the_typical_year(synthetic_year, year_epw):
    """Annual mean GHI within 10 % of the measured typical year's (235 W/m2, the shipped
    file's README), and the seasons of the sun: June's mean GHI > 2x December's."""
    w = synthetic_year
    assert w.ghi_w_m2.mean() == pytest.approx(float(year_epw.ghi_w_m2.mean()), rel=0.10)
    assert year_epw.ghi_w_m2.mean() == pytest.approx(235.0, abs=1.0)
    monthly = _monthly(w.ghi_w_m2, "mean")
    assert monthly[5] > 2.0 * monthly[11]
    # the clear-sky closure holds at every minute of the year
    cosz = np.clip(np.cos(np.radians(w.sun_zenith_deg)), 0.0, None)
    np.testing.assert_allclose(w.ghi_w_m2, w.dni_w_m2 * cosz + w.dhi_w_m2, atol=1e-9)


def test_synthetic_cloudiness_follows_the_month(synthetic_year):
    """June (the driest month of the TMY) loses less of its clear sky to clouds than July
    (the monsoon): the deficits order as the TMY's."""
    w = synthetic_year
    from pvcosim.weather.sun import clearsky_tucson

    deficit = {}
    for month, day in ((6, "2019-06-01"), (7, "2019-07-01")):
        d0 = dt.date.fromisoformat(day).timetuple().tm_yday - 1
        sl = slice(d0 * 1440, (d0 + 30) * 1440)
        lt = climate.LINKE_TURBIDITY_UAT_MONTHLY[month - 1]
        cs = clearsky_tucson(day, 30 * 1440, lt)["ghi_w_m2"]
        deficit[month] = 1.0 - w.ghi_w_m2[sl].sum() / cs.sum()
    assert deficit[6] < 0.6 * deficit[7]


def test_synthetic_mains_and_ground_by_day_of_year(synthetic_year):
    w = synthetic_year
    daily_mains = w.t_mains_c.reshape(365, 1440)[:, 0]
    assert np.all(np.ptp(w.t_mains_c.reshape(365, 1440), axis=1) == 0)  # constant over a day
    assert daily_mains.argmin() < 90 or daily_mains.argmin() > 330  # coldest in winter
    assert 180 < daily_mains.argmax() < 280  # warmest in late summer (lagged)
    assert daily_mains.max() - daily_mains.min() > 8.0


def test_midnight_steps_are_bounded_by_the_change_of_the_normals(synthetic_year):
    """Each day's diurnal cosine is its own: at midnight the temperature steps by at most the
    day-to-day change of the normals (0.23 C) plus the noise and cloud cooling of a minute."""
    t = synthetic_year.t_out_c
    steps = np.abs(t[1440::1440] - t[1439:-1:1440])
    inner = np.abs(np.diff(t.reshape(365, 1440), axis=1))
    assert steps.max() < 0.23 + 6 * np.percentile(inner, 99)


def test_synthetic_longer_span_repeats_the_shorter_one():
    one = synthetic_tucson_day(3, "2019-04-10", 1440)
    week = synthetic_tucson_day(3, "2019-04-10", 7 * 1440)
    part = synthetic_tucson_day(3, "2019-04-10", 90)
    np.testing.assert_array_equal(week.t_out_c[:1440], one.t_out_c)
    np.testing.assert_array_equal(week.ghi_w_m2[:1440], one.ghi_w_m2)
    np.testing.assert_array_equal(part.ghi_w_m2, one.ghi_w_m2[:90])
    # days differ from one another (their own draws), and the seed matters
    assert not np.array_equal(week.ghi_w_m2[:1440], week.ghi_w_m2[1440:2880])
    other = synthetic_tucson_day(4, "2019-04-10", 1440)
    assert not np.array_equal(other.ghi_w_m2, one.ghi_w_m2)


def test_january_is_cold_and_april_mild():
    jan = load_weather({"source": "synthetic", "date": "2019-01-14"}, 1, 3 * 1440)
    apr = load_weather({"source": "synthetic", "date": "2019-04-10"}, 1, 7 * 1440)
    assert jan.t_out_c.min() < 7.0 and jan.t_out_c.max() < 23.0
    assert 8.0 < apr.t_out_c.min() and apr.t_out_c.max() < 33.0
    assert jan.date == "2019-01-14" and len(apr) == 7 * 1440


# --- NSRDB PSM3 ----------------------------------------------------------------------------------
def write_psm3(year: tmy.TypicalYear, path, minute: int = 30, leap_day: bool = False) -> None:
    """Write a typical year in the NSRDB PSM3 (SAM CSV) layout: two metadata rows, then Year,
    Month, Day, Hour, Minute and the values; row HH:MM holds the EPW's hour ending HH+1.
    ``leap_day``: as a single leap year's file (2020, 8784 rows, 29 February a copy of the
    28th)."""
    month, day, hour = tmy._calendar()
    lines = [
        "Source,Location ID,City,State,Country,Latitude,Longitude,Time Zone,Elevation,"
        "Local Time Zone,Version",
        f"NSRDB,722740,Tucson,AZ,USA,{year.latitude},{year.longitude},{year.utc_offset_h:g},"
        f"{year.altitude_m:g},{year.utc_offset_h:g},3.2.2",
        "Year,Month,Day,Hour,Minute,GHI,DNI,DHI,Temperature,Dew Point",
    ]
    for i in range(tmy.HOURS):
        y = 2020 if leap_day else year.source_year[i]
        row = (
            f"{y},{month[i]},{day[i]},{hour[i] - 1},{minute},"
            f"{year.ghi_w_m2[i]:g},{year.dni_w_m2[i]:g},{year.dhi_w_m2[i]:g},"
            f"{year.t_out_c[i]:g},{year.t_dew_c[i]:g}"
        )
        lines.append(row)
        if leap_day and month[i] == 2 and day[i] == 28:
            lines.append(row.replace(",2,28,", ",2,29,", 1))
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("leap_day", [False, True])
def test_psm3_reads_like_the_epw_it_was_written_from(tmp_path, year_epw, leap_day):
    f = tmp_path / "tucson_psm3.csv"
    write_psm3(year_epw, f, leap_day=leap_day)
    ps = tmy.read_typical_year(f, "psm3")
    assert ps.kind == "psm3" and ps.full_year and ps.temp_stamp_h == 0.5
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "t_dew_c"):
        np.testing.assert_allclose(getattr(ps, name), getattr(year_epw, name), atol=1e-3)
    assert (ps.latitude, ps.longitude, ps.utc_offset_h) == (
        year_epw.latitude,
        year_epw.longitude,
        year_epw.utc_offset_h,
    )
    spec = {"source": "psm3", "path": f.name, "base_dir": str(tmp_path), "date": "2019-01-14"}
    assert validate_weather_spec(spec, 3 * 1440) == []
    w = load_weather(spec, 5, 3 * 1440)
    e = load_weather({"source": "epw", "date": "01-14"}, 5, 3 * 1440)
    # the same hours: the same irradiance; the temperatures half an hour earlier
    np.testing.assert_allclose(w.ghi_w_m2, e.ghi_w_m2, atol=0.05)
    np.testing.assert_allclose(w.t_out_c[:-60], e.t_out_c[30:-30], atol=0.01)
    assert w.source.startswith("psm3:")


def test_psm3_problems_are_named(tmp_path):
    spec = {"source": "psm3", "base_dir": str(tmp_path)}
    assert any("weather.path: missing (the PSM3 file" in p for p in validate_weather_spec(spec))
    bad = tmp_path / "bad.csv"
    bad.write_text("Source,Latitude\nNSRDB,32\nYear,Month\n2019,1\n")
    problems = validate_weather_spec({**spec, "path": "bad.csv"})
    assert problems and "bad.csv: cannot read as a PSM3 file" in problems[0]


# --- run.days -------------------------------------------------------------------------------------
def test_run_days_sets_the_minutes_and_conflicts_are_named():
    from pvcosim import scenario

    s = scenario.from_dict({"run": {"days": 3}, "weather": {"date": "2019-01-14"}})
    assert s["run"]["minutes"] == 3 * 1440
    with pytest.raises(scenario.ScenarioError, match="run.days: 3 days and run.minutes = 60"):
        scenario.from_dict({"run": {"days": 3, "minutes": 60}})
    # a resolved scenario (as a plan holds it) reads again as it was
    again = scenario.from_dict({"run": dict(s["run"])})
    assert again["run"]["minutes"] == 3 * 1440 and again["run"]["days"] == 3
    # an override of one replaces the other given in the file
    s = scenario.from_dict({"run": {"days": 3}}, {"run.minutes": 60})
    assert s["run"]["minutes"] == 60
    s = scenario.from_dict({"run": {"minutes": 60}}, {"run.days": 2})
    assert s["run"]["minutes"] == 2 * 1440
    with pytest.raises(scenario.ScenarioError, match=r"run.days: must be in \[0, 366\]"):
        scenario.from_dict({"run": {"days": 400}})


def test_a_typical_year_span_past_december_is_refused_before_minute_0():
    from pvcosim import scenario

    with pytest.raises(scenario.ScenarioError, match="weather.date: 12-30 leaves 2880 minutes"):
        scenario.from_dict({"run": {"days": 3}, "weather": {"source": "epw", "date": "12-30"}})
