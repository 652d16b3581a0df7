"""Weather: seeded synthetic Tucson day, MIDC reader, scenario [weather] validation."""

from pathlib import Path

import numpy as np
import pytest

from pvcosim.weather.midc import read_midc
from pvcosim.weather.series import CloudParams, Weather
from pvcosim.weather.sources import load_weather, validate_weather_spec
from pvcosim.weather.sun import clearsky_tucson
from pvcosim.weather.synthetic import synthetic_tucson_day
from pvcosim.weather.temperatures import ground_temperature_c, mains_temperature_c

DATA = Path(__file__).parent / "data"
MIDC_FILE = DATA / "UAT_Tucson_MIDC_1min_20181018.txt"
HOUR = (np.arange(1440) + 0.5) / 60.0


@pytest.fixture(scope="module")
def day7():
    return synthetic_tucson_day(7)


@pytest.fixture(scope="module")
def clear_july():
    return clearsky_tucson("2019-07-15", 1440)


@pytest.fixture(scope="module")
def midc():
    return read_midc(MIDC_FILE)


# --- synthetic day -------------------------------------------------------------------------------
def test_shape_and_metadata(day7):
    assert len(day7) == 1440
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c"):
        a = getattr(day7, name)
        assert a.dtype == np.float64 and a.shape == (1440,)
        assert np.all(np.isfinite(a))
    assert day7.source == "synthetic:seed=7"
    assert day7.date == "2019-07-15"
    assert set(day7.at(720)) == {
        "ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c",
        "sun_zenith_deg", "sun_azimuth_deg", "t_ground_c",
    }  # fmt: skip
    with pytest.raises(IndexError):
        day7.at(1440)


def test_reproducible_from_seed(day7):
    again = synthetic_tucson_day(7)
    other = synthetic_tucson_day(8)
    for name in ("ghi_w_m2", "t_out_c", "rh_pct"):
        np.testing.assert_array_equal(getattr(day7, name), getattr(again, name))
    assert not np.array_equal(day7.ghi_w_m2, other.ghi_w_m2)
    assert not np.array_equal(day7.t_out_c, other.t_out_c)


@pytest.mark.parametrize("seed", [0, 7, 123])
def test_temperature_matches_july_normals(seed):
    # NOAA 1991-2020 normals, Tucson Intl AP, July: mean max 100.6 F = 38.1 C, mean min
    # 75.0 F = 23.9 C. Tolerance 1.5 C covers the cloud cooling and the 0.15 C noise.
    w = synthetic_tucson_day(seed)
    assert abs(w.t_out_c.max() - 38.1) < 1.5
    assert abs(w.t_out_c.min() - 23.9) < 1.5
    # minimum around sunrise (05:30 MST), maximum mid-afternoon (15:00-16:00 target).
    assert 3.0 <= HOUR[np.argmin(w.t_out_c)] <= 7.5
    assert 13.5 <= HOUR[np.argmax(w.t_out_c)] <= 17.0


def test_rh_anticorrelated_with_temperature(day7):
    # Tucson July: roughly 40-50 % at dawn, 20-25 % mid-afternoon.
    dawn = day7.rh_pct[(HOUR > 5) & (HOUR < 6)].mean()
    afternoon = day7.rh_pct[(HOUR > 15) & (HOUR < 16)].mean()
    assert 38.0 <= dawn <= 55.0
    assert 17.0 <= afternoon <= 27.0
    assert np.corrcoef(day7.rh_pct, day7.t_out_c)[0, 1] < -0.9


def test_mains_temperature(day7):
    # Burch & Christensen with Tucson Tavg = 70.9 F, dT = 34.9 F on day 196:
    # ratio = 0.669, lag = 8.1 d, sin(0.986*(196-15-8.1)-90) = sin(80.5 deg) = 0.986
    # T = 76.9 + 0.669*17.46*0.986 = 88.4 F = 31.3 C; hand rounding -> 0.1 C tolerance.
    assert np.all(day7.t_mains_c == day7.t_mains_c[0])
    assert day7.t_mains_c[0] == pytest.approx(31.3, abs=0.1)
    # coldest mains in late winter, below the summer value
    assert mains_temperature_c("2019-02-20") < mains_temperature_c("2019-07-15") - 10


def test_irradiance_night_and_noon(day7, clear_july):
    ghi_cs = clear_july["ghi_w_m2"]
    night = clear_july["zenith_deg"] > 90.0
    assert np.all(day7.ghi_w_m2[night] == 0.0)
    assert np.all(day7.dni_w_m2[night] == 0.0) and np.all(day7.dhi_w_m2[night] == 0.0)
    assert np.all(day7.ghi_w_m2 >= 0) and np.all(day7.dni_w_m2 >= 0)
    assert np.all(day7.dhi_w_m2 >= 0)
    # solar noon at 110.96 W in mid-July: 12:00 + 23.8 min (longitude) + ~6 min (equation of
    # time) ~ 12:30 MST; clear-sky peak within 10 min of that.
    assert abs(HOUR[np.argmax(ghi_cs)] - 12.5) < 10 / 60
    # clear-sky peak GHI for July at 786 m, TL = 3.3: plausible band 1000-1100 W/m2.
    assert 1000.0 <= ghi_cs.max() <= 1100.0
    # morning (before cloud onset) is clear: synthetic equals clear sky.
    morning = HOUR < 11.0
    np.testing.assert_allclose(day7.ghi_w_m2[morning], ghi_cs[morning], atol=1e-9)


def test_cloud_transients(day7, clear_july):
    ghi_cs = clear_july["ghi_w_m2"]
    sun = ghi_cs > 50.0
    kc = day7.ghi_w_m2[sun] / ghi_cs[sun]
    # Cloud enhancement bounded: 1-min kc stays <= ~1.5 (Gueymard 2017).
    assert kc.max() <= 1.5 + 1e-12
    assert kc.max() > 1.05  # some enhancement happens
    assert kc.min() < 0.6  # some minutes under thick cumulus
    ramps = np.abs(np.diff(day7.ghi_w_m2))
    afternoon = (HOUR[1:] > 11.0) & (HOUR[1:] < 18.0)
    assert (ramps[afternoon] > 200.0).sum() >= 5
    assert (ramps[HOUR[1:] < 10.5] > 200.0).sum() == 0  # clear morning: smooth


def test_closure_ghi_equals_beam_plus_diffuse(day7, clear_july):
    # Synthetic DHI is built as GHI - DNI cos(z) with the same apparent zenith, so closure is
    # exact up to rounding (1e-9 W/m2).
    cosz = np.clip(np.cos(np.radians(clear_july["zenith_deg"])), 0.0, None)
    np.testing.assert_allclose(
        day7.dni_w_m2 * cosz + day7.dhi_w_m2, day7.ghi_w_m2, atol=1e-9, rtol=1e-9
    )


def test_clear_sky_option():
    w = synthetic_tucson_day(3, cloud=CloudParams(enabled=False))
    cs = clearsky_tucson("2019-07-15", 1440)
    np.testing.assert_allclose(w.ghi_w_m2, cs["ghi_w_m2"], atol=1e-9)


def test_minutes_argument():
    w = synthetic_tucson_day(1, minutes=90)
    assert len(w) == 90
    assert np.all(w.ghi_w_m2 == 0.0)  # 00:00-01:30 MST: night


def test_weather_rejects_unequal_lengths():
    z = np.zeros(3)
    with pytest.raises(ValueError, match="dhi_w_m2"):
        Weather(z, z, np.zeros(2), z, z, z, date="2019-07-15")


def test_solar_geometry_against_a_hand_calculation():
    # Tucson (32.2297 N, 110.9553 W, MST), 2019-07-15. Solar noon = 12:00 + 4 min/deg x
    # (110.9553 - 105) deg - EoT, EoT(Jul 15) = -6.0 min (Spencer 1971 / NOAA solar calculator)
    # -> 12:29.8 MST; noon zenith = latitude - declination(+21.5 deg) = 10.7 deg.
    w = synthetic_tucson_day(1)
    k = int(np.argmin(w.sun_zenith_deg))
    assert abs(k - (12 * 60 + 29.8)) <= 1.5
    assert w.sun_zenith_deg[k] == pytest.approx(32.2297 - 21.5, abs=0.3)
    assert w.sun_azimuth_deg[k] == pytest.approx(180.0, abs=3.0)
    # Sunrise: zenith crosses 90 deg near 05:30 MST in mid July (NOAA: 05:32).
    rise = int(np.flatnonzero(w.sun_zenith_deg < 90.0)[0])
    assert abs(rise - (5 * 60 + 32)) <= 3
    assert np.all(w.at(k)["sun_zenith_deg"] == w.sun_zenith_deg[k])


# --- MIDC reader ---------------------------------------------------------------------------------
def test_midc_fixture(midc, clear_july):
    assert len(midc) == 1440
    assert midc.n_filled == 0
    assert midc.date == "2018-10-18"
    assert midc.source.startswith("midc:")
    # Data README: a clear autumn day, air 13.8-28.1 C.
    assert midc.t_out_c.min() == pytest.approx(13.8, abs=0.05)
    assert midc.t_out_c.max() == pytest.approx(28.1, abs=0.05)
    # Night offsets clipped.
    assert midc.ghi_w_m2.min() == 0.0 and midc.dni_w_m2.min() == 0.0
    # Oct 18 in Tucson: solar zenith at noon ~ 42 deg; clear-sky GHI ~ 800 W/m2.
    assert 700.0 <= midc.ghi_w_m2.max() <= 900.0
    assert 11.5 <= HOUR[np.argmax(midc.ghi_w_m2)] <= 12.6
    assert 0.0 <= midc.rh_pct.min() and midc.rh_pct.max() <= 100.0


def test_midc_closure(midc):
    # Measured components close within 8 % for solar zenith < 75 deg (BSRN comparison limit,
    # Long & Shi 2008); this day closes within ~4 %.
    cs = clearsky_tucson(midc.date, len(midc))
    z = cs["zenith_deg"]
    m = (z < 75.0) & (midc.ghi_w_m2 > 50.0)
    ratio = midc.ghi_w_m2[m] / (midc.dni_w_m2[m] * np.cos(np.radians(z[m])) + midc.dhi_w_m2[m])
    assert m.sum() > 300
    assert np.all(np.abs(ratio - 1.0) < 0.08)


def _write_midc(path, rows, header=None):
    """A MIDC raw-data file as the service returns it (and as tests/data holds one): a station
    column first, then Year, DOY, MST (HHMM) and the measurements."""
    header = header or (
        "Year,DOY,MST,Direct Normal [W/m^2],Diffuse Horiz [W/m^2],"
        "Global Horiz (platform) [W/m^2],Air Temperature [deg C],Rel Humidity [%]"
    )
    body = "\n".join(",".join(map(str, (0, *r))) for r in rows)
    path.write_text("," + header + "\n" + body + "\n")


def test_midc_gaps_and_flags(tmp_path):
    rows = []
    for k in range(1440):
        if k in (61, 62, 63):  # three missing minutes (01:01-01:03)
            continue
        hh, mm = divmod(k, 60)
        t = -7999.0 if k == 600 else 10.0 + k / 100.0
        rows.append((2019, 196, hh * 100 + mm, -0.4, 0.0, -2.5, t, 40.0))
    f = tmp_path / "gappy.txt"
    _write_midc(f, rows)
    w = read_midc(f)
    assert len(w) == 1440
    # 3 missing minutes x 5 fields + 1 flagged value
    assert w.n_filled == 3 * 5 + 1
    assert w.t_out_c[62] == pytest.approx(10.62, abs=1e-9)  # linear interpolation
    assert w.t_out_c[600] == pytest.approx(16.0, abs=1e-9)
    assert np.all(w.ghi_w_m2 == 0.0) and np.all(w.dni_w_m2 == 0.0)


def test_midc_missing_column_named(tmp_path):
    f = tmp_path / "nohum.txt"
    _write_midc(
        f,
        [(2019, 196, 0, 0, 0, 0, 20.0)],
        header="Year,DOY,MST,Direct Normal [W/m^2],Diffuse Horiz [W/m^2],"
        "Global Horiz (platform) [W/m^2],Air Temperature [deg C]",
    )
    with pytest.raises(ValueError, match=r"nohum\.txt.*Rel Humidity \[%\]"):
        read_midc(f)


# --- scenario [weather] table --------------------------------------------------------------------
def test_validate_ok():
    assert validate_weather_spec({"source": "synthetic", "date": "2019-07-15"}) == []
    assert validate_weather_spec({"source": "synthetic", "cloud": {"mean_cloudy_min": 5}}) == []
    spec = {"source": "midc", "path": MIDC_FILE.name, "base_dir": str(DATA)}
    assert validate_weather_spec(spec) == []


def test_validate_reports_every_problem():
    problems = validate_weather_spec(
        {
            "source": "synthetic",
            "date": "2019-13-45",
            "colour": "grey",
            "cloud": {"mean_cloudy_min": -2, "kc_max": -1, "fog": 1},
        }
    )
    text = "\n".join(problems)
    assert len(problems) == 5, text
    assert "weather.date" in text
    assert "weather.colour: unknown key" in text
    assert "weather.cloud.mean_cloudy_min: must be >= 0" in text
    assert "weather.cloud.kc_max" in text
    assert "weather.cloud.fog: unknown" in text


def test_validate_midc_problems(tmp_path):
    missing = tmp_path / "y.txt"
    problems = validate_weather_spec({"source": "midc", "path": str(missing), "date": "x"})
    assert f"weather.path: file not found: {missing}" in problems
    assert any(p.startswith("weather.date: unknown key") for p in problems)
    assert validate_weather_spec({"source": "midc"}) == [
        "weather.path: missing (the MIDC file to read)"
    ]
    assert validate_weather_spec({"source": "era5"})[0].startswith("weather.source: unknown")
    assert validate_weather_spec({})[0].startswith("weather.source: missing")


def test_load_weather():
    w = load_weather({"source": "synthetic", "date": "2019-07-15"}, seed=7, minutes=1440)
    np.testing.assert_array_equal(w.ghi_w_m2, synthetic_tucson_day(7).ghi_w_m2)
    spec = {"source": "midc", "path": MIDC_FILE.name, "base_dir": str(DATA)}
    m = load_weather(spec, seed=0, minutes=600)
    assert len(m) == 600 and m.date == "2018-10-18"
    with pytest.raises(ValueError, match="needs 2880"):
        load_weather(spec, seed=0, minutes=2880)
    with pytest.raises(ValueError, match="weather.path: file not found"):
        load_weather({"source": "midc", "path": "nope.txt", "base_dir": "/"}, 0, 10)


def test_ground_temperature_from_the_tucson_epw_header():
    # The Tucson TMY3 EPW's GROUND TEMPERATURES line, 2 m row [C], taken at mid-month.
    epw_2m = [15.12, 13.67, 13.97, 15.16, 19.11, 22.68, 25.53, 27.06, 26.73, 24.73, 21.48, 18.03]
    for month, ref in enumerate(epw_2m, start=1):
        assert ground_temperature_c(f"2019-{month:02d}-15") == pytest.approx(ref, abs=1e-9)
    # halfway between July 15 (25.53) and August 15 (27.06), 31 days apart
    assert ground_temperature_c("2019-07-31") == pytest.approx(25.53 + 16 / 31 * 1.53)
    # periodic across the new year: Dec 31 lies between Dec 15 and Jan 15
    assert 15.12 < ground_temperature_c("2019-12-31") < 18.03
    w = synthetic_tucson_day(1, minutes=10)
    assert np.all(w.t_ground_c == ground_temperature_c("2019-07-15"))


# --- typical meteorological year (EPW / TMY3) -----------------------------------------------------
# The shipped Tucson EPW (TMY3 year, station 722740) and a four-day TMY3 excerpt of the same
# station (tests/data/README.md). Days used (docs/weather_pv.md, July table): 07-15 clear (daily
# clear-sky index 1.02), 07-17 partly cloudy and volatile (13 cloudy hours), 07-13 the darkest
# (0.59; overcast around noon), 07-04 overcast 12:00-15:00 (beam index <= 0.01).
TMY3_EXCERPT = DATA / "AZ-Tucson_International_Ap_0713-0716.tmy3"
TMY_DAYS = ("07-15", "07-17", "07-13", "07-04", "01-15")


@pytest.fixture(scope="module")
def tmy_year():
    from pvcosim.weather import tmy

    return tmy.read_typical_year(tmy.default_path(), "epw")


def _tmy_day(tmy_year, date, seed=2019, minutes=1440, **cloud):
    from pvcosim.weather import tmy_day

    return tmy_day.typical_year_weather(tmy_year, date, minutes, seed, CloudParams(**cloud))


def _hours(tmy_year, date, n=24):
    from pvcosim.weather import tmy

    h0 = 24 * tmy.day_index(*tmy.parse_tmy_date(date))
    return slice(h0, h0 + n)


def _elevation_h(w):
    return 90.0 - w.sun_zenith_deg.reshape(-1, 60).mean(axis=1)


def test_shipped_epw_is_the_tucson_station(tmy_year):
    from pvcosim.weather import tmy

    assert tmy.default_path().is_file()
    assert tmy.default_path().stat().st_size < 400_000  # gzipped, ~230 kB
    assert tmy_year.full_year and tmy_year.first_hour == 0 and tmy_year.n_filled == 0
    assert (tmy_year.latitude, tmy_year.longitude) == (32.13, -110.95)
    assert tmy_year.altitude_m == 777.0 and tmy_year.utc_offset_h == -7.0
    assert "722740" in tmy_year.station
    # data README: July mean dry-bulb 30.7 C, maximum 41.7 C; annual mean GHI 235 W/m2
    july = tmy_year.t_out_c[_hours(tmy_year, "07-01", 31 * 24)]
    assert july.mean() == pytest.approx(30.7, abs=0.05) and july.max() == 41.7
    assert tmy_year.ghi_w_m2.mean() == pytest.approx(235, abs=0.5)
    assert tmy_year.month_source_years()[7] == 1988


@pytest.mark.parametrize("date", TMY_DAYS)
def test_tmy_hourly_means_reproduce_the_file(tmy_year, date):
    # docs/weather_pv.md: GHI keeps every hour's mean (to rounding); DNI too in every hour with
    # a mean solar elevation above 5 deg (the beam is cut only in sunrise/sunset hours whose
    # file values hold less global than beam); DHI = GHI - DNI cos z differs from the file's by
    # the file's own closure residual, <= 15 W/m2.
    w = _tmy_day(tmy_year, date)
    rows = _hours(tmy_year, date)
    mean = {n: getattr(w, n).reshape(24, 60).mean(axis=1) for n in ("ghi_w_m2", "dni_w_m2")}
    mean["dhi_w_m2"] = w.dhi_w_m2.reshape(24, 60).mean(axis=1)
    up = _elevation_h(w) > 5.0
    np.testing.assert_allclose(mean["ghi_w_m2"], tmy_year.ghi_w_m2[rows], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(
        mean["dni_w_m2"][up], tmy_year.dni_w_m2[rows][up], rtol=1e-6, atol=1e-6
    )
    assert np.all(np.abs(mean["dhi_w_m2"] - tmy_year.dhi_w_m2[rows]) <= 15.0)
    # daily energies: GHI exact, DNI and DHI within 2 %
    for name in ("dni_w_m2", "dhi_w_m2"):
        day = tmy_year.__getattribute__(name)[rows].sum()
        assert mean[name].sum() == pytest.approx(day, rel=0.02), name


def test_tmy_temperature_passes_through_the_hourly_values(tmy_year):
    from pvcosim.weather.temperatures import relative_humidity_pct

    w = _tmy_day(tmy_year, "07-17", minutes=2 * 1440)
    rows = _hours(tmy_year, "07-17", 48)
    # stamp of row i is the END of hour i: minute 60 (i + 1); linear in time between stamps,
    # evaluated at minute midpoints, so the two minutes around a stamp average to its value.
    stamp = 60 * np.arange(1, 48)
    at_stamp = 0.5 * (w.t_out_c[stamp - 1] + w.t_out_c[stamp])
    np.testing.assert_allclose(at_stamp, tmy_year.t_out_c[rows][:-1], atol=0.1)
    t_abs_h = 24 * 197 + (np.arange(2 * 1440) + 0.5) / 60.0  # 07-17 is day 197 (0-based)
    expect = np.interp(t_abs_h, np.arange(1, 8761), tmy_year.t_out_c)
    np.testing.assert_allclose(w.t_out_c, expect, atol=1e-12)
    dew = np.minimum(np.interp(t_abs_h, np.arange(1, 8761), tmy_year.t_dew_c), expect)
    np.testing.assert_allclose(w.rh_pct, relative_humidity_pct(expect, dew), atol=1e-12)
    assert w.t_out_c.max() <= tmy_year.t_out_c[rows].max() + 1e-9


@pytest.mark.parametrize("date", ("07-15", "07-17", "01-15"))
def test_tmy_closure_and_bounds(tmy_year, date):
    w = _tmy_day(tmy_year, date)
    cosz = np.clip(np.cos(np.radians(w.sun_zenith_deg)), 0.0, None)
    np.testing.assert_allclose(w.dni_w_m2 * cosz + w.dhi_w_m2, w.ghi_w_m2, atol=1e-9)
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2"):
        assert np.all(getattr(w, name) >= 0.0) and np.all(np.isfinite(getattr(w, name)))
    assert np.all(w.ghi_w_m2[cosz == 0] == 0.0)
    assert 1.0 <= w.rh_pct.min() and w.rh_pct.max() <= 100.0


def test_tmy_same_seed_same_series_other_seed_same_hours(tmy_year):
    a, b = _tmy_day(tmy_year, "07-17", seed=7), _tmy_day(tmy_year, "07-17", seed=7)
    c = _tmy_day(tmy_year, "07-17", seed=8)
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.ghi_w_m2, c.ghi_w_m2)  # other sub-hourly detail
    assert np.abs(a.ghi_w_m2 - c.ghi_w_m2).max() > 200.0
    for name in ("ghi_w_m2", "dni_w_m2"):
        np.testing.assert_allclose(
            getattr(a, name).reshape(24, 60).mean(axis=1),
            getattr(c, name).reshape(24, 60).mean(axis=1),
            rtol=1e-6,
            atol=1e-6,
        )
    np.testing.assert_array_equal(a.t_out_c, c.t_out_c)  # temperature is not random


def test_tmy_partly_cloudy_hours_are_volatile_clear_and_overcast_smooth(tmy_year):
    from pvcosim.weather import tmy_clouds, tmy_day

    clear = _tmy_day(tmy_year, "07-15")
    ramps = np.abs(np.diff(clear.ghi_w_m2))
    sun_up = (90.0 - clear.sun_zenith_deg[1:]) > 10.0
    # the clear day follows the clear-sky curve (< 15 W/m2/min) once the sun is 10 deg up; the
    # file's sunrise and sunset hours hold ~5x the clear-sky energy of their sunlit minutes,
    # which leaves one step at 06:00 and one at 19:00 (docs/weather_pv.md)
    assert ramps[sun_up].max() < 15.0
    assert np.sort(ramps)[-3] < 15.0 and ramps.max() < 100.0
    cloudy = _tmy_day(tmy_year, "07-17")
    assert (np.abs(np.diff(cloudy.ghi_w_m2)) > 200.0).sum() >= 40
    # 13:00-14:00 on 07-17: GHI index 0.65, beam index 0.31: shaded ~70 % of the hour
    hour = cloudy.ghi_w_m2[13 * 60 : 14 * 60]
    assert hour.max() - hour.min() > 500.0
    # 12:00-15:00 on 07-04 is overcast (beam index <= 0.01): smooth, no passing cloud
    over = _tmy_day(tmy_year, "07-04")
    rows = _hours(tmy_year, "07-04")
    cs = tmy_day.clear_sky(tmy_year, "07-04", 1440)
    kb = tmy_year.dni_w_m2[rows][12:15] / cs["dni_w_m2"].reshape(24, 60).mean(axis=1)[12:15]
    assert np.all(kb <= tmy_clouds.KB_OVERCAST)
    assert np.abs(np.diff(over.ghi_w_m2[12 * 60 : 15 * 60])).max() < 15.0
    # cloud model off: everything smooth, the hourly means kept
    smooth = _tmy_day(tmy_year, "07-17", enabled=False)
    assert np.abs(np.diff(smooth.ghi_w_m2)).max() < 120.0
    np.testing.assert_allclose(
        smooth.ghi_w_m2.reshape(24, 60).mean(axis=1),
        tmy_year.ghi_w_m2[_hours(tmy_year, "07-17")],
        atol=1e-6,
    )


def test_tmy_a_longer_run_repeats_the_shorter_one(tmy_year):
    one = _tmy_day(tmy_year, "07-16", minutes=1440)
    three = _tmy_day(tmy_year, "07-16", minutes=3 * 1440)
    part = _tmy_day(tmy_year, "07-16", minutes=800)
    for name in ("ghi_w_m2", "dni_w_m2", "t_out_c", "t_mains_c", "sun_zenith_deg"):
        np.testing.assert_array_equal(getattr(three, name)[:1440], getattr(one, name))
        np.testing.assert_array_equal(getattr(part, name), getattr(one, name)[:800])
    assert len(three) == 3 * 1440 and len(part) == 800


def test_tmy_weather_metadata_and_mains(tmy_year):
    w = _tmy_day(tmy_year, "1988-07-15", seed=3, minutes=2 * 1440)
    assert w.date == "2019-07-15"  # the nominal year: the given year is ignored
    assert w.source == (
        "epw:pvcosim.deploy/weather/USA_AZ_Tucson.Intl.AP.722740_TMY3.epw.gz@07-15:seed=3"
    )
    assert (w.latitude, w.longitude) == (32.13, -110.95)
    # Burch & Christensen with the file's own annual mean (20.4 C) and monthly range (20.1 C),
    # one value per day
    t_mean, t_range = tmy_year.annual_mean_c(), tmy_year.monthly_range_c()
    assert t_mean == pytest.approx(20.41, abs=0.01) and t_range == pytest.approx(20.09, abs=0.01)
    assert w.t_mains_c[0] == mains_temperature_c("2019-07-15", 32.13, t_mean, t_range)
    assert w.t_mains_c[1440] == mains_temperature_c("2019-07-16", 32.13, t_mean, t_range)
    # the sun of the file's site: solar noon 12:29-12:31 MST at 110.95 W in mid July
    assert 12 * 60 + 27 <= int(np.argmin(w.sun_zenith_deg[:1440])) <= 12 * 60 + 32


def test_tmy3_excerpt_reads_like_the_epw(tmy_year):
    from pvcosim.weather import tmy

    ex = tmy.read_typical_year(TMY3_EXCERPT, "tmy3")
    assert ex.kind == "tmy3" and not ex.full_year and ex.days_label() == "07-13 .. 07-16"
    rows = slice(ex.first_hour, ex.first_hour + 96)
    for name in ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "t_dew_c"):
        np.testing.assert_array_equal(getattr(ex, name), getattr(tmy_year, name)[rows])
    assert ex.month_source_years() == {7: 1988}
    spec = {"source": "tmy3", "path": TMY3_EXCERPT.name, "base_dir": str(DATA)}
    w = load_weather({**spec, "date": "07-15"}, seed=5, minutes=2 * 1440)
    e = load_weather({"source": "epw", "date": "07-15"}, seed=5, minutes=2 * 1440)
    # same hours; the header's site differs by 0.003 deg (32.133 vs 32.13 N)
    np.testing.assert_allclose(w.ghi_w_m2, e.ghi_w_m2, atol=1.0)
    np.testing.assert_array_equal(w.t_out_c, e.t_out_c)
    assert w.source.startswith("tmy3:") and w.date == "2019-07-15"


def _epw_lines():
    import gzip

    from pvcosim.weather import tmy

    return gzip.decompress(tmy.default_path().read_bytes()).decode().splitlines(keepends=True)


def test_tmy_missing_values_are_filled_and_counted(tmp_path):
    from pvcosim.weather import tmy

    lines = _epw_lines()
    row = 8 + 4700  # a data row (July); field 6 is the dry-bulb, 13 the GHI
    fields = lines[row].split(",")
    fields[6], fields[13] = "99.9", "9999"
    lines[row] = ",".join(fields)
    f = tmp_path / "holes.epw"
    f.write_text("".join(lines))
    y = tmy.read_typical_year(f, "epw")
    assert y.n_filled == 2
    assert y.t_out_c[4700] == pytest.approx(0.5 * (y.t_out_c[4699] + y.t_out_c[4701]))


def test_tmy_epw_excerpt_and_bad_rows(tmp_path):
    from pvcosim.weather import tmy

    lines = _epw_lines()
    head, rows = lines[:8], lines[8:]
    ok = tmp_path / "two_days.epw"
    ok.write_text("".join(head + rows[24 * 100 : 24 * 102]))
    y = tmy.read_typical_year(ok, "epw")
    assert y.first_day == 100 and y.n_days == 2
    short = tmp_path / "short.epw"
    short.write_text("".join(head + rows[:-5]))
    with pytest.raises(tmy.TypicalYearError, match=r"short\.epw: holds 8755 hourly rows"):
        tmy.read_typical_year(short, "epw")
    gap = tmp_path / "gap.epw"
    gap.write_text("".join(head + rows[:48] + rows[72:96]))
    with pytest.raises(tmy.TypicalYearError, match=r"gap\.epw: row 49 is 01-04 hour 1"):
        tmy.read_typical_year(gap, "epw")


def test_validate_tmy_ok():
    assert validate_weather_spec({"source": "epw"}) == []  # shipped file, default day 07-15
    spec = {"source": "epw", "date": "07-15", "cloud": {"mean_cloudy_min": 6, "enabled": True}}
    assert validate_weather_spec(spec, minutes=3 * 1440) == []
    assert validate_weather_spec({"source": "epw", "date": "2005-12-31"}, minutes=1440) == []
    import datetime

    assert validate_weather_spec({"source": "epw", "date": datetime.date(1988, 7, 4)}) == []
    spec = {"source": "tmy3", "path": TMY3_EXCERPT.name, "base_dir": str(DATA), "date": "07-13"}
    assert validate_weather_spec(spec, minutes=4 * 1440) == []


def test_validate_tmy_reports_every_problem_at_once(tmp_path):
    problems = validate_weather_spec(
        {
            "source": "epw",
            "date": "07-32",
            "path": str(tmp_path / "nope.epw"),
            "colour": "grey",
            "cloud": {"onset_hour": 9, "kc_min": "low", "fog": 1},
        },
        minutes=60,
    )
    text = "\n".join(problems)
    assert len(problems) == 6, text
    assert "weather.date: bad date '07-32'" in text
    assert f"weather.path: file not found: {tmp_path / 'nope.epw'}" in text
    assert "weather.colour: unknown key for source 'epw'" in text
    assert "weather.cloud.onset_hour: does not apply to source 'epw'" in text
    assert "weather.cloud.kc_min: must be a number" in text
    assert "weather.cloud.fog: unknown cloud parameter" in text


@pytest.mark.parametrize(
    ("date", "message"),
    [
        ("02-29", "weather.date: '02-29': a typical year has no 29 February"),
        ("2020-02-29", "weather.date: '2020-02-29': a typical year has no 29 February"),
        ("7-15", "weather.date: bad date '7-15'"),
        ("July 15", "weather.date: bad date 'July 15'"),
        ("2019-13-01", "weather.date: bad date '2019-13-01' (no such day)"),
        (715, 'weather.date: must be a day "MM-DD" or an ISO date YYYY-MM-DD, got 715'),
    ],
)
def test_validate_tmy_bad_dates(date, message):
    problems = validate_weather_spec({"source": "epw", "date": date})
    assert len(problems) == 1 and problems[0].startswith(message), problems


def test_validate_tmy_files(tmp_path):
    bad = tmp_path / "garbage.epw"
    bad.write_text("this is not\na weather file\n")
    p = validate_weather_spec({"source": "epw", "path": str(bad)})
    assert len(p) == 1 and p[0].startswith(f"weather.path: {bad}: cannot read as an EPW file")
    p = validate_weather_spec({"source": "tmy3", "path": str(bad)})
    assert len(p) == 1 and p[0].startswith(f"weather.path: {bad}: cannot read as a TMY3 file")
    p = validate_weather_spec({"source": "tmy3", "path": str(MIDC_FILE)})
    assert len(p) == 1 and "cannot read as a TMY3 file" in p[0]
    assert validate_weather_spec({"source": "tmy3"}) == [
        "weather.path: missing (the TMY3 file to read; none is shipped: the shipped Tucson "
        'typical year is the EPW file, source = "epw")'
    ]
    assert validate_weather_spec({"source": "epw", "path": 3}) == [
        "weather.path: must be a file path string, got 3"
    ]
    assert validate_weather_spec({"source": "epw", "path": str(tmp_path)}) == [
        f"weather.path: {tmp_path} is a folder, not a file (a weather file is read from regular "
        "files only)"
    ]
    p = validate_weather_spec({"source": "epw", "cloud": "sunny"})
    assert p == ["weather.cloud: must be a table, got str"]


def test_a_gzipped_weather_file_is_held_to_the_limit_once_decompressed(tmp_path, monkeypatch):
    """A gzip file small on disk but past the limit once decompressed (a gzip bomb) is refused
    naming the limit; here at a limit of 1 MB, for 2 MB of zeros in 2 kB."""
    import gzip

    from pvcosim import userfiles

    monkeypatch.setattr(userfiles, "WEATHER_LIMIT_BYTES", 10**6)
    bomb = tmp_path / "bomb.epw.gz"
    bomb.write_bytes(gzip.compress(b"0" * 2 * 10**6))
    assert bomb.stat().st_size < 10**4
    p = validate_weather_spec({"source": "epw", "path": str(bomb)})
    assert p == [f"weather.path: {bomb}: decompresses to more than 1.0 MB, too large for a "
                 "weather file"]  # fmt: skip


def test_validate_tmy_run_past_the_end_of_the_year():
    p = validate_weather_spec({"source": "epw", "date": "12-31"}, minutes=1441)
    assert len(p) == 1
    assert p[0].startswith("weather.date: 12-31 leaves 1440 minutes (to 31 December 24:00")
    assert "run.minutes" in p[0] and "needs 1441" in p[0]
    assert validate_weather_spec({"source": "epw", "date": "12-30"}, minutes=2880) == []
    spec = {"source": "tmy3", "path": TMY3_EXCERPT.name, "base_dir": str(DATA)}
    p = validate_weather_spec({**spec, "date": "07-16"}, minutes=1500)
    assert len(p) == 1 and "leaves 1440 minutes (to 07-16 24:00, the end of the excerpt" in p[0]
    p = validate_weather_spec({**spec, "date": "07-20"})
    assert len(p) == 1 and p[0].startswith("weather.date: 07-20 is not in")
    assert "07-13 .. 07-16" in p[0]
    with pytest.raises(ValueError, match="weather.date: 12-31 leaves 1440 minutes"):
        load_weather({"source": "epw", "date": "12-31"}, seed=0, minutes=2000)


def test_scenario_with_a_tmy_day_is_checked_before_the_run():
    from pvcosim.scenario import ScenarioError, from_dict

    s = from_dict({"weather": {"source": "epw", "date": "07-17"}, "run": {"minutes": 120}})
    assert s["weather"] == {"source": "epw", "date": "07-17", "base_dir": s["weather"]["base_dir"]}
    w = load_weather(dict(s["weather"]), s["run"]["seed"], 120)
    assert len(w) == 120 and w.source.startswith("epw:")
    late = {"weather": {"source": "epw", "date": "12-31"}, "run": {"minutes": 1000}}
    late["run"]["start_minute"] = 500
    with pytest.raises(ScenarioError) as err:
        from_dict(late)
    assert len(err.value.errors) == 1
    assert err.value.errors[0].startswith("weather.date: 12-31 leaves 1440 minutes")
    assert "needs 1500 (run.start_minute + run.minutes)" in err.value.errors[0]
    late["weather"]["path"] = "missing.epw"
    with pytest.raises(ScenarioError, match="weather.path: file not found"):
        from_dict(late)
