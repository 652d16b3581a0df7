"""The house FMU's cooling coil with coil_model 1 (``houses.coil = "adp"``): EnergyPlus's
single-speed DX coil (apparatus dew point and bypass factor) and the zone's moisture balance,
against an independent Python transcription of EnergyPlus's algorithm on ASHRAE psychrometrics
(psychrolib), against the rating, and against hand calculations."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

fmpy = pytest.importorskip("fmpy")
psy = pytest.importorskip("psychrolib")
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmu_slave import Slave  # noqa: E402

from pvcosim.houses import build  # noqa: E402
from pvcosim.houses import params as P  # noqa: E402

psy.SetUnitSystem(psy.SI)
COOL_CAP_FT = P.COOL_CAP_FT
P_SEA = 101325.0
T_RATED, WB_RATED = (80.0 - 32) / 1.8, (67.0 - 32) / 1.8  # AHRI 80 F / 67 F


# ------------------------------------------------------------ EnergyPlus's coil, in Python
# EnergyPlus 25.2 Psychrometrics.hh: PsyHFnTdbW, PsyWFnTdbH, PsyTdbFnHW; the saturation
# pressure and the wet-bulb from psychrolib (ASHRAE Handbook of Fundamentals 2017, ch. 1).
def h_tw(t, w):
    return 1.00484e3 * t + max(w, 1e-5) * (2.50094e6 + 1.85895e3 * t)


def w_th(t, h):
    return (h - 1.00484e3 * t) / (2.50094e6 + 1.85895e3 * t)


def w_sat(t, p):
    return psy.GetSatHumRatio(t, p)


def t_sat(h, p):
    return brentq(lambda t: h_tw(t, w_sat(t, p)) - h, -50.0, 90.0, xtol=1e-10)


def t_wb(t, w, p):
    return psy.GetTWetBulbFromHumRatio(t, w, p)


def rated_bf(cap_w, shr, flow_m3_s):
    """EnergyPlus CalcCBF: the bypass factor at rating (sea level, 26.67 C / 19.44 C)."""
    p, tin = P_SEA, T_RATED
    win = psy.GetHumRatioFromTWetBulb(tin, WB_RATED, p)
    hin = h_tw(tin, win)
    m = flow_m3_s * p / (287.042 * (tin + 273.15) * (1.0 + 1.607858 * win))  # PsyRhoAirFnPbTdbW
    dh = cap_w / m
    wout = w_th(tin, hin - (1 - shr) * dh)
    hout = hin - dh
    tout = (hout - 2.50094e6 * wout) / (1.00484e3 + 1.85895e3 * wout)
    slope = (win - wout) / (tin - tout)
    tadp = brentq(lambda t: w_sat(t, p) - (wout - slope * (tout - t)), -40.0, tout, xtol=1e-10)
    hadp = h_tw(tadp, w_sat(tadp, p))
    return (hout - hadp) / (hin - hadp)


def energyplus_coil(tin, win, tout_c, cap_rated_w, shr_rated, flow_m3_s, p):
    """EnergyPlus CalcDoe2DXCoil at full load: (total capacity [W], SHR), with its dry-coil
    iteration (inlet humidity relaxed towards the ADP's, RF 0.4, to a 1 % change, 30 tries)."""
    win_r = psy.GetHumRatioFromTWetBulb(T_RATED, WB_RATED, P_SEA)
    m_rated = flow_m3_s * p / (287.042 * (T_RATED + 273.15) * (1 + 1.607858 * win_r))
    a0 = -math.log(rated_bf(cap_rated_w, shr_rated, flow_m3_s)) * m_rated
    m = flow_m3_s * p / (287.042 * 293.15)  # StdRhoAir: 20 C dry air at the site pressure
    bf = math.exp(-a0 / m)
    hin = h_tw(tin, win)
    w, counter = win, 0
    y = min(max(tout_c, 18.0), 46.11111)
    while True:
        x = min(max(t_wb(tin, w, p), 12.77778), 23.88889)
        cap = cap_rated_w * (
            COOL_CAP_FT[0] + COOL_CAP_FT[1] * x + COOL_CAP_FT[2] * x * x
            + COOL_CAP_FT[3] * y + COOL_CAP_FT[4] * y * y + COOL_CAP_FT[5] * x * y
        )  # fmt: skip
        hadp = hin - cap / m / (1 - bf)
        tadp = t_sat(hadp, p)
        wadp = w_th(tadp, hadp)
        shr = min((h_tw(tin, wadp) - hadp) / (hin - hadp), 1.0)
        if wadp > w or 1 <= counter < 30:
            werror = (w - wadp) / w
            w = 0.4 * wadp + 0.6 * w
            counter += 1
            if abs(werror) > 0.01 and counter < 30:
                continue
        break
    return cap, (1.0 if counter > 0 else shr)


# ------------------------------------------------------------------------------ the FMU
@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PVCOSIM_CACHE", str(cache))
        path = build.build_house_fmu()
    md = fmpy.read_model_description(str(path))
    unz = fmpy.extract(str(path), unzipdir=str(tmp_path_factory.mktemp("unz")))
    return md, unz


class House(Slave):
    """A house FMU instance with EnergyPlus's coil (coil_model 1) unless told otherwise."""

    def __init__(self, fmu, **start):
        md, unz = fmu
        super().__init__(None, md, unz, {"coil_model": 1.0, **start})


@pytest.fixture
def house(fmu):
    made = []

    def make(**start):
        h = House(fmu, **start)
        made.append(h)
        return h

    yield make
    for h in made:
        h.close()


FROZEN = dict(c_zone_j_k=1e18, tau_start_s=0.0)  # the zone cannot move in a step


def _coil_at(house, tin, win, t_out, p, cap_kw=10.55, shr=0.85, flow=None):
    flow = flow if flow is not None else cap_kw / P.TON_KW * P.CFM_PER_TON * P.CFM_M3_S
    h = house(t_zone_start_c=tin, w_zone_start=win, p_atm_pa=p, cap_cool_rated_kw=cap_kw,
              shr_rated=shr, coil_flow_m3_s=flow, ua_vent_w_k=0.0, q_occ_latent_w=0.0,
              **FROZEN)  # fmt: skip
    h.set(t_out_c=t_out, hvac_on=1, hvac_mode=1)
    h.step(h=1.0)  # one sub-step: the coil at the start state
    return h, flow


def test_at_its_rating_the_coil_gives_its_rated_capacity_and_shr(house):
    """At 26.67 C / 19.44 C indoors, 35 C outdoors and sea-level pressure, CapFT is 1 (the
    published curve's normalisation, 1e-4) and the SHR near the rated one: EnergyPlus rates the
    bypass factor at the rated inlet's density (1.157 kg/m3) and runs the fan's volume at its
    standard density (20 C dry air, 1.204 kg/m3), 4 % more air: the running bypass factor is
    BF_rated^(1/1.04), and the SHR 0.868 for the rated 0.85 (0.02; EnergyPlus's algorithm 1e-4)."""
    win = psy.GetHumRatioFromTWetBulb(T_RATED, WB_RATED, P_SEA)
    assert psy.GetRelHumFromHumRatio(T_RATED, win, P_SEA) == pytest.approx(0.511, abs=1e-3)
    h, flow = _coil_at(house, T_RATED, win, 35.0, P_SEA)
    # the wet-bulb of the zone at the step's end: 1 s of drying moves it by under 1e-3 K
    assert h.get("t_wb_zone_c") == pytest.approx(WB_RATED, abs=1e-3)
    assert h.get("cap_ft") == pytest.approx(1.0, abs=2e-4)
    assert h.get("shr_coil") == pytest.approx(0.85, abs=0.02)
    cap, shr = energyplus_coil(T_RATED, win, 35.0, 10550.0, 0.85, flow, P_SEA)
    assert h.get("shr_coil") == pytest.approx(shr, abs=1e-4)
    # net sensible to the zone: SHR x capacity - fan heat; latent: the rest
    q_sens = h.get("q_cool_kw")
    fan = h.get("p_fan_kw")
    assert q_sens == pytest.approx(shr * cap / 1000 - fan, rel=1e-3)
    assert h.get("q_latent_w") == pytest.approx((1 - shr) * cap, rel=1e-3)


def test_the_coil_is_energyplus_s_over_random_inlet_states(house):
    """Over 40 random zone states (20-30 C, 15-75 % RH), outdoor 20-45 C and the site
    pressure of Tucson and of sea level: the FMU's total capacity within 1 % and SHR within
    0.01 of EnergyPlus's algorithm (its dry-coil loop stops at a 1 % change in the inlet
    humidity, where the FMU converges to the dry-out point; wet coils agree to 1e-3)."""
    rng = np.random.default_rng(28)
    wet = dry = 0
    for _ in range(40):
        tin, rh = rng.uniform(20.0, 30.0), rng.uniform(0.15, 0.75)
        t_out, p = rng.uniform(20.0, 45.0), rng.choice([P_SEA, P.pressure_pa(777.0)])
        cap_kw = rng.choice([7.03, 10.55, 14.07])
        win = psy.GetHumRatioFromRelHum(tin, rh, p)
        h, flow = _coil_at(house, tin, win, t_out, p, cap_kw=cap_kw)
        cap, shr = energyplus_coil(tin, win, t_out, 1000 * cap_kw, 0.85, flow, p)
        fmu_cap = h.get("q_cool_kw") + h.get("p_fan_kw") + h.get("q_latent_w") / 1000
        assert h.get("t_wb_zone_c") == pytest.approx(t_wb(tin, win, p), abs=5e-3)
        if shr < 1.0:
            wet += 1
            assert h.get("shr_coil") == pytest.approx(shr, abs=1e-3), (tin, rh, t_out, p)
            assert fmu_cap == pytest.approx(cap / 1000, rel=1e-3)
        else:
            dry += 1
            assert h.get("shr_coil") == 1.0 and h.get("q_latent_w") == 0.0
            assert fmu_cap == pytest.approx(cap / 1000, rel=0.01), (tin, rh, t_out, p)
    assert wet >= 5 and dry >= 5  # both regimes were checked


def test_a_dry_coil_takes_its_capacity_at_the_dry_out_point(house):
    """Tucson's June air (w 0.004 at 24 C): no water condenses (SHR 1), and the capacity is
    CapFT at the dry-out point's wet-bulb, where the ADP's humidity is the inlet's: higher
    than at the air's own, drier wet-bulb (EnergyPlus's rule: the curve "doesn't work properly
    with dry-coil conditions"); EnergyPlus's algorithm within 1 %."""
    p = P.pressure_pa(777.0)
    tin, win, t_out = 24.0, 0.004, 38.0
    h, flow = _coil_at(house, tin, win, t_out, p)
    assert h.get("shr_coil") == 1.0 and h.get("q_latent_w") == 0.0
    x = max(t_wb(tin, win, p), 12.77778)
    k = COOL_CAP_FT
    own = k[0] + k[1] * x + k[2] * x * x + k[3] * t_out + k[4] * t_out**2 + k[5] * x * t_out
    assert h.get("cap_ft") > own + 0.02
    cap, shr = energyplus_coil(tin, win, t_out, 10550.0, 0.85, flow, p)
    assert shr == 1.0 and h.get("cap_ft") * 10550.0 == pytest.approx(cap, rel=0.01)


def test_the_zone_humidity_relaxes_to_the_outdoor_air_at_the_air_change_rate(house):
    """Coil off, no occupants: M dw/dt = m_inf (w_out - w), so after one time constant
    M / m_inf the gap is e^-1 of its start (hand calc; 1 % for the backward-Euler sub-steps)."""
    p = P.pressure_pa(777.0)
    ua = 56.9
    h = house(w_zone_start=0.010, p_atm_pa=p, ua_vent_w_k=ua, c_zone_j_k=1e18,
              t_zone_start_c=23.0, t_mass_start_c=23.0)  # fmt: skip
    h.set(t_out_c=23.0, rh_pct=30.0, occupants=0.0, hvac_on=0)
    w_out = psy.GetHumRatioFromRelHum(23.0, 0.30, p)
    m_air = 572.0 * p / (287.042 * (23.0 + 273.15) * (1 + 1.607858 * 0.010))
    tau_s = m_air / (ua / 1006.0)
    n = int(round(tau_s / 60.0))
    h.step(n=n)
    gap = (h.get("w_zone") - w_out) / (0.010 - w_out)
    assert gap == pytest.approx(math.exp(-n * 60.0 / tau_s), rel=0.01)
    assert h.get("rh_zone_air_pct") == pytest.approx(
        100 * psy.GetRelHumFromHumRatio(23.0, h.get("w_zone"), p), rel=1e-3
    )


def test_occupants_raise_the_zone_humidity_by_their_latent_heat(house):
    """Steady state with the coil off: w = w_out + n q_lat / (h_g m_inf) (hand calc, 1 %)."""
    p = P.pressure_pa(777.0)
    ua = 56.9
    w_out = psy.GetHumRatioFromRelHum(23.0, 0.30, p)
    h = house(w_zone_start=w_out, p_atm_pa=p, ua_vent_w_k=ua, c_zone_j_k=1e18,
              t_zone_start_c=23.0, t_mass_start_c=23.0, q_occ_latent_w=20.0)  # fmt: skip
    h.set(t_out_c=23.0, rh_pct=30.0, occupants=3.0, hvac_on=0)
    h.step(n=60 * 30)  # 30 h, about 9 time constants
    rise = 3 * 20.0 / (2.50094e6 + 1.85895e3 * 23.0) / (ua / 1006.0)
    assert h.get("w_zone") - w_out == pytest.approx(rise, rel=0.01)


def test_the_moisture_budget_of_a_running_coil_closes(house):
    """Over an hour of a running coil in a zone that moves: the water the coil removed
    (q_latent_w / h_g, summed) plus the change of the zone's water equals the water the
    outdoor air and the occupants brought (0.5 % of the removed)."""
    p = P.pressure_pa(777.0)
    ua, n_occ, q_lat = 56.9, 2.0, 20.0
    h = house(w_zone_start=0.0095, p_atm_pa=p, ua_vent_w_k=ua, t_zone_start_c=25.0,
              t_mass_start_c=25.0, q_occ_latent_w=q_lat)  # fmt: skip
    h.set(t_out_c=35.0, rh_pct=35.0, occupants=n_occ, hvac_on=1, hvac_mode=1)
    w_out = psy.GetHumRatioFromRelHum(35.0, 0.35, p)
    removed = brought = 0.0
    w0 = h.get("w_zone")
    for _ in range(60):
        tz = h.get("t_zone_c")
        h.step(h=10.0)  # one sub-step a step: the budget is exact per sub-step
        wb = h.get("w_zone")
        hg = 2.50094e6 + 1.85895e3 * tz
        removed += h.get("q_latent_w") / hg * 10.0
        brought += (ua / 1006.0 * (w_out - wb) + n_occ * q_lat / hg) * 10.0
    m_air = 572.0 * p / (287.042 * 298.15 * (1 + 1.607858 * 0.0095))
    assert removed > 0.2  # kg of water in the hour: a wet coil
    assert m_air * (h.get("w_zone") - w0) == pytest.approx(brought - removed, abs=0.005 * removed)


def test_a_coil_rating_without_an_apparatus_dew_point_is_refused(fmu):
    """A rated SHR so high for its flow that the rated outlet lies beyond saturation
    (EnergyPlus reports a severe error): the FMU refuses to initialise with coil_model 1, and
    takes it with 0."""
    md, unz = fmu
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for model, ok in ((1.0, False), (0.0, True)):
        s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unz,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="bad",
        )
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        names = ("coil_model", "shr_rated", "coil_flow_m3_s")
        s.setReal([vr[k] for k in names], [model, 0.95, 0.2])
        s.enterInitializationMode()
        if ok:
            s.exitInitializationMode()
            s.terminate()
        else:
            with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
                s.exitInitializationMode()
        s.freeInstance()


def test_the_house_parameters_give_the_energyplus_dwelling_s_coil():
    """The RC houses' coil is the EnergyPlus dwelling's: its rated flow (450 cfm/ton), the
    rated SHR, the site pressure at Tucson's 777 m (92.3 kPa, ASHRAE eq 3) and 20 W latent per
    occupant (120 W activity, 100 W sensible)."""
    p = P.house_parameters(2019, np.arange(1, 6))
    np.testing.assert_allclose(
        p["coil_flow_m3_s"], p["cap_cool_rated_kw"] / P.TON_KW * 450 * 0.3048**3 / 60, rtol=1e-12
    )
    assert np.all(p["coil_model"] == 1.0)
    assert p["p_atm_pa"][0] == pytest.approx(92_330, rel=1e-3)
    from pvcosim.houses.energyplus.dwelling import ACTIVITY_W

    assert p["q_occ_latent_w"][0] + p["q_occ_w"][0] == ACTIVITY_W == 120.0
    for cap, shr, flow in zip(
        p["cap_cool_rated_kw"], p["shr_rated"], p["coil_flow_m3_s"], strict=True
    ):
        assert 0.0 < rated_bf(1000 * cap, shr, flow) < 0.2  # a valid rating, a typical BF


def test_the_pool_gives_its_fmus_the_scenario_s_coil():
    """houses.coil reaches every FMU of a building pool ("adp" 1, "fixed_shr" 0), and an
    unknown coil is a scenario error naming the key."""
    from pvcosim.houses.pool import HousePool
    from pvcosim.plan import house_bus_of
    from pvcosim.scenario import ScenarioError, from_dict

    for coil, model in (("adp", 1.0), ("fixed_shr", 0.0)):
        sc = from_dict({"houses": {"count": 3, "prewarm_days": 0, "coil": coil}})
        pool = HousePool(sc, np.array([1, 2, 3]), house_bus_of(sc), prewarm=False)
        try:
            np.testing.assert_array_equal(pool.fmus.get(["coil_model"])["coil_model"], model)
        finally:
            pool.close()
    with pytest.raises(ScenarioError, match="houses.coil"):
        from_dict({"houses": {"coil": "wet"}})


def test_in_tucson_s_july_air_the_coil_runs_nearly_dry():
    """The default day (synthetic Tucson 2019-07-15, seed 2019), 15 houses in a building
    pool with the defaults' warm-up: the coil's SHR in the on-minutes is 0.97 at the median
    (0.93-1.0 asserted; the fixed-SHR coil's 0.85 is below every tenth), and the zone air
    stays at 40-50 % RH: Tucson's dry outdoor air, the occupants' latent heat and the coil
    balance there (docs/house_model.md, "Heat pump"). The moisture is the coil's, not a
    parameter: another day's air gives another humidity (the same houses on a humid day,
    outdoor RH raised to 70 %, run a wetter coil)."""
    from pvcosim.houses.pool import HousePool
    from pvcosim.plan import house_bus_of
    from pvcosim.scenario import from_dict
    from pvcosim.timebase import data_minute
    from pvcosim.weather.sources import load_weather

    def day(humid: bool):
        sc = from_dict({"run": {"warmup_min": 60}, "houses": {"prewarm_days": 1}})
        weather = load_weather(dict(sc["weather"]), sc["run"]["seed"], 1440)
        pool = HousePool(sc, np.arange(1, 16), house_bus_of(sc))
        shr, rh = [], []
        try:
            for k in range(-60, 1440):
                w = weather.at(data_minute(k))
                if humid:
                    w = {**w, "rh_pct": 70.0}
                out = pool.step(k, w, None)
                if k >= 0:
                    g = pool.fmus.get(["shr_coil", "rh_zone_air_pct"])
                    on = np.asarray(out["hvac_on"], bool)
                    shr.extend(g["shr_coil"][on])
                    rh.extend(g["rh_zone_air_pct"])
        finally:
            pool.close()
        return np.asarray(shr), np.asarray(rh)

    shr, rh = day(False)
    assert 0.93 < np.median(shr) <= 1.0 and np.percentile(shr, 10) > 0.85
    assert 40.0 < rh.min() and rh.max() < 50.0
    shr_humid, rh_humid = day(True)
    assert np.median(shr_humid) < np.median(shr) - 0.05 and rh_humid.max() > rh.max()
