"""House FMU: build, FMI conformance, fmpy stepping, HouseFmuSet, physics vs hand calculations."""

from __future__ import annotations

import math
import os
import pathlib
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from scipy.optimize import brentq

fmpy = pytest.importorskip("fmpy")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from pvcosim.fmus import build  # noqa: E402
from pvcosim.houses.fmu_pool import HouseFmuError, HouseFmuSet, shared_unzip  # noqa: E402
from pvcosim.houses.params import house_parameters, wet_bulb_c  # noqa: E402

RHO_CP_WATER = 990.0 * 4180.0  # J/(m3 K), the constant of house.c
# Published EnergyPlus single-speed DX curves (house.c cites them)
COOL_CAP_FT = (0.942587793, 0.009543347, 0.000683770, -0.011042676, 0.000005249, -0.000009720)
COOL_EIR_FT = (0.342414409, 0.034885008, -0.000623700, 0.004977216, 0.000437951, -0.000728028)
HEAT_CAP_FT = (0.758746, 0.027626, 0.000148716, 0.0000034992)
HEAT_EIR_FT = (1.19248, -0.0300438, 0.00103745, -0.000023328)


def biquad(k, x, y):
    return k[0] + k[1] * x + k[2] * x * x + k[3] * y + k[4] * y * y + k[5] * x * y


def cubic(k, y):
    return k[0] + k[1] * y + k[2] * y * y + k[3] * y**3


def stull_wb(t, rh):
    """Stull (2011) wet-bulb, the formula house.c uses."""
    return wet_bulb_c(t, rh)


@pytest.fixture(scope="module")
def fmu_path(tmp_path_factory) -> pathlib.Path:
    cache = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PVCOSIM_CACHE", str(cache))
        return build.build_house_fmu()


@pytest.fixture(scope="module")
def md(fmu_path):
    return fmpy.read_model_description(str(fmu_path))


class Slave:
    """A plain fmpy FMU2Slave loop (reference for HouseFmuSet and the hand calculations)."""

    def __init__(self, fmu_path, md, unzipdir, start: dict[str, float]):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="ref",
        )
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        if start:
            self.s.setReal([self.vr[k] for k in start], list(start.values()))
        self.s.enterInitializationMode()
        self.s.exitInitializationMode()
        self.t = 0.0

    def set(self, **kw):
        self.s.setReal([self.vr[k] for k in kw], [float(v) for v in kw.values()])

    def get(self, *names):
        vals = self.s.getReal([self.vr[k] for k in names])
        return vals[0] if len(names) == 1 else vals

    def step(self, h=60.0, n=1):
        for _ in range(n):
            self.s.doStep(self.t, h)
            self.t += h

    def close(self):
        self.s.terminate()
        self.s.freeInstance()


@pytest.fixture
def slave_factory(fmu_path, md, tmp_path):
    unzipdir = fmpy.extract(str(fmu_path), unzipdir=str(tmp_path / "unz"))
    made = []

    def make(**start):
        s = Slave(fmu_path, md, unzipdir, start)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


# ------------------------------------------------------------------ build and conformance
def test_validate_fmu_reports_no_problems(fmu_path):
    assert validate_fmu(str(fmu_path)) == []


def test_fmu_contents_and_cache(fmu_path, monkeypatch):
    names = set(zipfile.ZipFile(fmu_path).namelist())
    assert {"modelDescription.xml", "binaries/linux64/house.so", "sources/house.c"} <= names
    assert fmu_path.name == f"house-{build.source_hash()}.fmu"
    monkeypatch.setenv("PVCOSIM_CACHE", str(fmu_path.parent.parent))
    mtime = fmu_path.stat().st_mtime_ns
    assert build.build_house_fmu() == fmu_path  # reused
    assert fmu_path.stat().st_mtime_ns == mtime


def test_compiler_failure_names_command_and_stderr(tmp_path, monkeypatch):
    monkeypatch.setenv("PVCOSIM_CACHE", str(tmp_path))
    monkeypatch.setattr(build, "CFLAGS", (*build.CFLAGS, "-include", "/nonexistent/missing.h"))
    with pytest.raises(build.FmuBuildError) as err:
        build.build_house_fmu(force=True)
    msg = str(err.value)
    assert "command:" in msg and "missing.h" in msg and "stderr" in msg
    assert not list((tmp_path / "fmus").glob("*.fmu"))


def test_concurrent_builds_publish_one_valid_file(tmp_path):
    env = {**os.environ, "PVCOSIM_CACHE": str(tmp_path)}
    cmd = [sys.executable, "-m", "pvcosim.fmus.build", "--force"]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    paths = [p.communicate(timeout=60)[0].split() for p in procs]
    assert [p.returncode for p in procs] == [0, 0]
    assert paths[0] == paths[1]
    fmu, stepper = paths[0]
    assert zipfile.ZipFile(fmu).testzip() is None
    # only the published FMU and stepper are left (temporary build folders are gone)
    left = sorted(p.name for p in (tmp_path / "fmus").iterdir())
    assert left == sorted(pathlib.Path(p).name for p in (fmu, stepper))


def test_module_main_prints_path(fmu_path, monkeypatch, capsys):
    monkeypatch.setenv("PVCOSIM_CACHE", str(fmu_path.parent.parent))
    assert build.main([]) == 0
    assert capsys.readouterr().out.split() == [str(fmu_path), str(build.build_stepper())]


def test_interface_names_units_and_start_values(md, slave_factory):
    names = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert inputs == [
        "hvac_on", "hvac_mode", "dhw_on", "t_out_c", "rh_pct", "ghi_w_m2", "dni_w_m2",
        "dhi_w_m2", "occupants", "dhw_draw_l_min", "t_mains_c",
    ]  # fmt: skip
    assert outputs == [
        "t_zone_c", "t_mass_c", "t_tank_c", "p_hvac_kw", "p_dhw_kw", "p_plug_kw", "p_kw",
        "q_kvar", "q_cool_kw",
    ]  # fmt: skip
    units = {u.name for u in md.unitDefinitions}
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    for v in params:
        assert v.unit in units and v.start is not None, v.name
    # the C defaults equal the XML start values (C table and XML kept in step)
    s = slave_factory()
    for v in params + [names[k] for k in inputs]:
        assert s.get(v.name) == pytest.approx(float(v.start), rel=1e-12, abs=1e-12), v.name
    # initial outputs: the start temperatures
    assert s.get("t_zone_c", "t_mass_c", "t_tank_c") == [23.0, 23.0, 47.0]


def test_fmu_state_roundtrip(slave_factory):
    s = slave_factory()
    s.set(t_out_c=38.0, hvac_on=1, hvac_mode=1, occupants=2)
    state = s.s.getFMUstate()
    blob = s.s.serializeFMUstate(state)
    t0 = s.t
    s.step(n=5)
    first = s.get("t_zone_c", "t_tank_c", "p_kw")
    s.s.setFMUstate(state)
    s.t = t0
    s.step(n=5)
    assert s.get("t_zone_c", "t_tank_c", "p_kw") == first
    s.s.setFMUstate(s.s.deSerializeFMUstate(blob))
    s.t = t0
    s.step(n=5)
    assert s.get("t_zone_c", "t_tank_c", "p_kw") == first
    s.s.freeFMUstate(state)


def test_simulate_fmu_runs(fmu_path):
    res = fmpy.simulate_fmu(
        str(fmu_path),
        stop_time=3600.0,
        output_interval=60.0,
        start_values={"t_out_c": 38.0, "hvac_on": 1.0, "hvac_mode": 1.0, "occupants": 2.0},
        output=["t_zone_c", "p_kw", "q_kvar"],
    )
    assert len(res) == 61
    assert res["t_zone_c"][-1] < 23.0  # cooling on for an hour pulls the zone down
    # q_kvar = p_kw * tan(acos(0.9)) (paper sec 2.2.1); tolerance: float rounding
    np.testing.assert_allclose(res["q_kvar"], res["p_kw"] * math.tan(math.acos(0.9)), rtol=1e-12)


# ------------------------------------------------------------------ HouseFmuSet
def _scenario(k: int, n: int) -> dict[str, np.ndarray]:
    idx = np.arange(n)
    sun = max(0.0, math.sin(math.pi * k / 60.0))
    return {
        "hvac_on": ((k // 7 + idx) % 2).astype(float),
        "hvac_mode": np.ones(n),
        "dhw_on": ((k // 5 + idx) % 3 == 0).astype(float),
        "t_out_c": 30.0 + 8.0 * sun + idx,
        "ghi_w_m2": 900.0 * sun * np.ones(n),
        "dni_w_m2": 800.0 * sun * np.ones(n),
        "dhi_w_m2": 120.0 * sun * np.ones(n),
        "occupants": (idx + k // 20) % 4 * 0.5,
        "dhw_draw_l_min": np.where((k + idx) % 9 == 0, 6.0, 0.0),
        "t_mains_c": np.full(n, 24.0),
    }


def test_house_fmu_set_matches_plain_fmu2slave_loop(fmu_path, slave_factory):
    ids = np.array([3, 17, 42])
    params = house_parameters(5, ids)
    before = set(os.listdir(tempfile.gettempdir()))
    with HouseFmuSet(fmu_path, ids, params) as pool:
        # one shared unzip folder beside the cached FMU, no private temporary folder
        assert pool.unzipdir == str(shared_unzip(fmu_path))
        init = pool.get(["t_zone_c"])["t_zone_c"]
        np.testing.assert_array_equal(init, params["t_zone_start_c"])
        got = [pool.step(k, _scenario(k, 3)) for k in range(60)]
    assert set(os.listdir(tempfile.gettempdir())) <= before

    fmu_params = {k: v for k, v in params.items() if k in pool.parameter_names}
    for i in range(3):
        s = slave_factory(**{k: float(v[i]) for k, v in fmu_params.items()})
        for k in range(60):
            s.set(**{name: float(v[i]) for name, v in _scenario(k, 3).items()})
            s.step()
            ref = s.get(*pool.output_names)
            for j, name in enumerate(pool.output_names):
                assert got[k][name][i] == ref[j], (name, k, i)  # identical calls: exact


def test_c_stepping_loop_makes_the_same_fmi_calls_as_python(fmu_path):
    """step (one C loop over the instances) against step_each (the same FMI calls made from
    Python one instance at a time): identical calls, so identical results, bit for bit."""
    ids = np.arange(1, 26)
    params = house_parameters(11, ids)
    with HouseFmuSet(fmu_path, ids, params) as c_loop, HouseFmuSet(fmu_path, ids, params) as py:
        for k in range(120):
            inputs = _scenario(k, ids.size)
            inputs["hvac_on"] = np.asarray((ids + k // 7) % 3 == 0, dtype=float)  # switching
            a, b = c_loop.step(k, inputs), py.step_each(k, inputs)
            for name in c_loop.output_names:
                np.testing.assert_array_equal(a[name], b[name], err_msg=f"{name} minute {k}")


def test_house_fmu_set_errors_name_house_and_minute(fmu_path):
    ids = np.array([5, 6])
    params = house_parameters(1, ids)
    with pytest.raises(ValueError, match="not an input or parameter"):
        HouseFmuSet(fmu_path, ids, {**params, "no_such_param": np.ones(2)})
    bad = {**params, "c_zone_j_k": np.array([1e6, -1.0])}
    with pytest.raises(HouseFmuError, match="house 6"):
        HouseFmuSet(fmu_path, ids, bad)
    with HouseFmuSet(fmu_path, ids, params) as pool:
        with pytest.raises(ValueError, match="3 values for 2 houses"):
            pool.step(0, {"t_out_c": np.ones(3)})
        with pytest.raises(KeyError):
            pool.step(0, {"t_zone_c": np.ones(2)})
        # an absurd outdoor temperature drives the zone out of the physical range -> fmi2Error
        with pytest.raises(HouseFmuError, match=r"house 6: fmi2DoStep failed at minute 7 .*Error"):
            pool.step(7, {"t_out_c": np.array([30.0, 1e7])})


# ------------------------------------------------------------------ envelope energy balance
NO_SOLAR_NO_OCC = dict(ghi_w_m2=0.0, dni_w_m2=0.0, dhi_w_m2=0.0, occupants=0.0, hvac_on=0.0)


def test_zone_settles_to_outdoor(slave_factory):
    s = slave_factory(ua_mass_out_w_k=0.0, plug_sensible_frac=0.0)
    s.set(t_out_c=31.0, **NO_SOLAR_NO_OCC)
    s.step(h=3600.0, n=24 * 30)  # 30 days; slowest time constant < 20 h
    # hand calc: no gains -> T_zone = T_mass = T_out; tolerance 1e-6 K (decay e^-36)
    assert s.get("t_zone_c") == pytest.approx(31.0, abs=1e-6)
    assert s.get("t_mass_c") == pytest.approx(31.0, abs=1e-6)


def test_steady_state_with_internal_gain(slave_factory):
    s = slave_factory(ua_mass_out_w_k=0.0)
    s.set(t_out_c=25.0, ghi_w_m2=0.0, dni_w_m2=0.0, dhi_w_m2=0.0, occupants=3.0, hvac_on=0.0)
    s.step(h=3600.0, n=24 * 30)
    ua, q_occ, frac = s.get("ua_zone_out_w_k", "q_occ_w", "plug_sensible_frac")
    p_plug_w = 1000.0 * s.get("p_plug_kw")
    # hand calc of the plug load: 200 + 3 * (0.15 * 875 + 40 + 60) W
    assert p_plug_w == pytest.approx(200.0 + 3 * (0.15 * 875.0 + 100.0), rel=1e-12)
    q = 3 * q_occ + frac * p_plug_w
    # hand calc: T_zone = T_out + Q / UA (the mass has no other path); tolerance 1e-6 K
    assert s.get("t_zone_c") == pytest.approx(25.0 + q / ua, abs=1e-6)
    # the mass carries its share f_i Q across H_m: T_mass = T_zone + f_i Q / H_m
    hm, fi = s.get("ua_zone_mass_w_k", "int_mass_frac")
    assert s.get("t_mass_c") == pytest.approx(25.0 + q / ua + fi * q / hm, abs=1e-6)


def test_steady_state_two_paths_and_solar(slave_factory):
    s = slave_factory()
    s.set(t_out_c=20.0, ghi_w_m2=600.0, dni_w_m2=0.0, dhi_w_m2=600.0, occupants=0.0, hvac_on=0)
    s.step(h=3600.0, n=24 * 30)
    uzo, hm, umo, area, shgc, shade, alb, fs, fi, base, frac = s.get(
        "ua_zone_out_w_k", "ua_zone_mass_w_k", "ua_mass_out_w_k", "win_area_m2", "win_shgc",
        "win_shade_frac", "ground_albedo", "solar_mass_frac", "int_mass_frac", "plug_base_w",
        "plug_sensible_frac",
    )  # fmt: skip
    # hand calc: overcast sky, vertical irradiance = DHI/2 + albedo*GHI/2
    q_sol = shgc * shade * area * (600.0 / 2 + alb * 600.0 / 2)
    q_int = frac * base
    qz, qm = (1 - fs) * q_sol + (1 - fi) * q_int, fs * q_sol + fi * q_int
    # zone: UAzo (Tz-To) + Hm (Tz-Tm) = Qz ; mass: Hm (Tm-Tz) + UAmo (Tm-To) = Qm
    a = np.array([[uzo + hm, -hm], [-hm, hm + umo]])
    tz, tm = np.linalg.solve(a, [qz + uzo * 20.0, qm + umo * 20.0])
    assert s.get("t_zone_c") == pytest.approx(tz, abs=1e-6)  # tolerance 1e-6 K
    assert s.get("t_mass_c") == pytest.approx(tm, abs=1e-6)


# ------------------------------------------------------------------ heat pump curves
FROZEN_ZONE = dict(c_zone_j_k=1e18, ua_zone_mass_w_k=0.0)  # the zone cannot move in a step


def test_cooling_rating_point(slave_factory):
    # AHRI rating: 35 C (95 F) outdoor, 26.67 C (80 F) dry-bulb / 19.44 C (67 F) wet-bulb indoor;
    # choose the fixed indoor RH that gives that wet-bulb with Stull's formula
    tz, wb = (80.0 - 32) / 1.8, (67.0 - 32) / 1.8
    rh = brentq(lambda r: stull_wb(tz, r) - wb, 20.0, 90.0)
    # steady-state capacity: no start-up ramp (tau_start_s = 0)
    s = slave_factory(t_zone_start_c=tz, rh_zone_pct=rh, tau_start_s=0.0, **FROZEN_ZONE)
    s.set(t_out_c=35.0, hvac_on=1, hvac_mode=1)
    s.step()
    assert s.get("t_wb_zone_c") == pytest.approx(wb, abs=1e-9)
    # published curves are normalised to 1 at the rating point: 1.0000 and 1.0001 by hand
    assert s.get("cap_ft") == pytest.approx(1.0, abs=2e-4)
    assert s.get("eir_ft") == pytest.approx(1.0, abs=2e-4)
    cap, cop, shr, fan = s.get("cap_cool_rated_kw", "cop_cool_rated", "shr_rated", "p_fan_kw")
    capft, eirft = biquad(COOL_CAP_FT, wb, 35.0), biquad(COOL_EIR_FT, wb, 35.0)
    # hand calc: P = Cap*CapFT*EIRFT/COP + fan ; Q_sens = SHR*Cap*CapFT - fan (tolerance 1e-9)
    assert s.get("p_hvac_kw") == pytest.approx(cap * capft * eirft / cop + fan, rel=1e-9)
    assert s.get("q_cool_kw") == pytest.approx(shr * cap * capft - fan, rel=1e-9)


def test_capacity_rise_after_a_start(slave_factory):
    # Cycling losses: delivered capacity rises as 1 - exp(-t/tau) after a start while the
    # electric power is steady from the start. Hand calc with tau = 60 s and the FMU's 10 s
    # sub-steps evaluated at their midpoints (5, 15, ..., 55 s in the first minute).
    tz, rh = 23.0, 40.0
    steady = slave_factory(t_zone_start_c=tz, rh_zone_pct=rh, tau_start_s=0.0, **FROZEN_ZONE)
    ramped = slave_factory(t_zone_start_c=tz, rh_zone_pct=rh, tau_start_s=60.0, **FROZEN_ZONE)
    for s in (steady, ramped):
        s.set(t_out_c=35.0, hvac_on=1, hvac_mode=1)
    shr, cap, fan = steady.get("shr_rated", "cap_cool_rated_kw", "p_fan_kw")
    q_full = shr * cap * biquad(COOL_CAP_FT, stull_wb(tz, rh), 35.0)
    for minute in range(3):
        steady.step()
        ramped.step()
        mids = 60.0 * minute + np.arange(5.0, 60.0, 10.0)
        ramp = np.mean(1.0 - np.exp(-mids / 60.0))  # 0.385, 0.774, 0.917
        assert ramped.get("q_cool_kw") == pytest.approx(q_full * ramp - fan, rel=1e-9)
        assert ramped.get("p_hvac_kw") == pytest.approx(steady.get("p_hvac_kw"), rel=1e-12)
        assert ramped.get("t_run_s") == pytest.approx(60.0 * (minute + 1))
    # switched off, the run time resets: the next start ramps again from zero
    ramped.set(hvac_on=0)
    ramped.step()
    assert ramped.get("t_run_s") == 0.0 and ramped.get("q_cool_kw") == 0.0


def test_cooling_off_rating_point(slave_factory):
    s = slave_factory(t_zone_start_c=23.0, rh_zone_pct=50.0, **FROZEN_ZONE)
    s.set(t_out_c=42.0, hvac_on=1, hvac_mode=1)
    s.step()
    wb = stull_wb(23.0, 50.0)  # 16.28 C
    capft, eirft = biquad(COOL_CAP_FT, wb, 42.0), biquad(COOL_EIR_FT, wb, 42.0)
    # hand calc: capacity falls to 0.818 and EIR rises to 1.229 on a hot afternoon
    assert capft == pytest.approx(0.8180, abs=1e-4) and eirft == pytest.approx(1.2289, abs=1e-4)
    assert s.get("cap_ft") == pytest.approx(capft, rel=1e-12)
    assert s.get("eir_ft") == pytest.approx(eirft, rel=1e-12)
    cap, cop, fan = s.get("cap_cool_rated_kw", "cop_cool_rated", "p_fan_kw")
    assert s.get("p_hvac_kw") == pytest.approx(cap * capft * eirft / cop + fan, rel=1e-9)


def test_heating_curve_and_aux(slave_factory):
    s = slave_factory(tau_start_s=0.0, **FROZEN_ZONE)  # steady-state capacity
    cap, cop, fan, aux = s.get("cap_heat_rated_kw", "cop_heat_rated", "p_fan_kw", "p_aux_kw")
    # rating point 8.33 C (47 F): published cubic gives 1.0012 / 1.0128 (hand calc)
    t47 = (47.0 - 32) / 1.8
    s.set(t_out_c=t47, hvac_on=1, hvac_mode=-1)
    s.step()
    capft, eirft = cubic(HEAT_CAP_FT, t47), cubic(HEAT_EIR_FT, t47)
    assert s.get("cap_ft") == pytest.approx(capft, rel=1e-12)
    assert capft == pytest.approx(1.0, abs=2e-3) and eirft == pytest.approx(1.0, abs=2e-2)
    assert s.get("p_hvac_kw") == pytest.approx(cap * capft * eirft / cop + fan, rel=1e-9)
    assert s.get("q_cool_kw") == pytest.approx(-(cap * capft + fan), rel=1e-9)
    # below the aux threshold (2 C) the 5 kW strip heat adds to power and heat
    s.set(t_out_c=-5.0)
    s.step()
    capft, eirft = cubic(HEAT_CAP_FT, -5.0), cubic(HEAT_EIR_FT, -5.0)
    assert s.get("p_hvac_kw") == pytest.approx(cap * capft * eirft / cop + fan + aux, rel=1e-9)
    assert s.get("q_cool_kw") == pytest.approx(-(cap * capft + fan + aux), rel=1e-9)


def test_hvac_off_and_mode_zero_draw_nothing(slave_factory):
    s = slave_factory()
    s.set(t_out_c=40.0, hvac_on=1, hvac_mode=0)
    s.step()
    assert s.get("p_hvac_kw") == 0.0 and s.get("q_cool_kw") == 0.0
    s.set(hvac_on=0, hvac_mode=1)
    s.step()
    assert s.get("p_hvac_kw") == 0.0


# ------------------------------------------------------------------ water heater
def test_water_heater_draw_and_recovery(slave_factory):
    v_l, t0, t_mains, p_kw = 189.3, 50.0, 15.0, 4.5
    s = slave_factory(ua_tank_w_k=0.0, t_tank_start_c=t0)
    # draw 60 L (20 L/min for 3 min) of 15 C mains water into the fully mixed tank
    s.set(dhw_on=0, dhw_draw_l_min=20.0, t_mains_c=t_mains)
    s.step(n=3)
    t_draw = t_mains + (t0 - t_mains) * math.exp(-60.0 / v_l)  # hand calc: 40.49 C
    assert s.get("t_tank_c") == pytest.approx(t_draw, abs=1e-9)  # exact integration
    # recovery at 4.5 kW: t = rho c V dT / P = 1655 s -> crosses 50 C in minute 28
    t_rec = RHO_CP_WATER * v_l / 1000.0 * (t0 - t_draw) / (p_kw * 1000.0)
    assert t_rec == pytest.approx(1655.0, abs=1.0)
    s.set(dhw_on=1, dhw_draw_l_min=0.0)
    minutes = 0
    while s.get("t_tank_c") < t0:
        s.step()
        minutes += 1
        assert s.get("p_dhw_kw") == p_kw
    assert minutes == math.ceil(t_rec / 60.0)
    # and the temperature then is the linear hand calc (tolerance 1e-9 K)
    expect = t_draw + p_kw * 1000.0 * minutes * 60.0 / (RHO_CP_WATER * v_l / 1000.0)
    assert s.get("t_tank_c") == pytest.approx(expect, abs=1e-9)


def test_water_heater_standby_loss(slave_factory):
    s = slave_factory(t_tank_start_c=47.0)
    ua, amb, v_l = s.get("ua_tank_w_k", "t_tank_amb_c", "v_tank_l")
    s.step(h=3600.0, n=10)
    # hand calc: T = T_amb + (T0 - T_amb) exp(-UA t / (rho c V)), tolerance 1e-9 K
    expect = amb + (47.0 - amb) * math.exp(-ua * 36000.0 / (RHO_CP_WATER * v_l / 1000.0))
    assert s.get("t_tank_c") == pytest.approx(expect, abs=1e-9)


def test_eco_cutout(slave_factory):
    s = slave_factory(t_tank_start_c=83.0)
    s.set(dhw_on=1)
    s.step()
    assert s.get("p_dhw_kw") == 0.0


def test_model_description_source_matches_package(md):
    here = pathlib.Path(build.__file__).parent / "house" / "modelDescription.xml"
    root = ET.parse(here).getroot()
    assert root.get("guid") == md.guid
    assert "house.c" in [f.get("name") for f in root.iter("File")]
