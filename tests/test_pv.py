"""PV model, eqs (3)-(5) of the paper: hand calculations.

Tolerances: the model is closed-form, so values computed by hand agree to floating-point
rounding; ``rel=1e-12`` unless a rounded literature value is compared.
"""

import math

import numpy as np
import pytest

from pvcosim.weather.pv import (
    cell_temperature_noct,
    pv_aperture_m2,
    pv_efficiency,
    pv_power_kw,
)

# Baran & Wu (1989) IEEE 33-bus loads, buses 2..33 (P [kW], Q [kvar]); local copy so this test
# does not depend on the feeder module.
BARAN_WU_LOADS = [
    (100, 60), (90, 40), (120, 80), (60, 30), (60, 20), (200, 100), (200, 100), (60, 20),
    (60, 20), (45, 30), (60, 35), (60, 35), (120, 80), (60, 10), (60, 20), (60, 20),
    (90, 40), (90, 40), (90, 40), (90, 40), (90, 40), (90, 50), (420, 200), (420, 200),
    (60, 25), (60, 25), (60, 20), (120, 70), (200, 600), (150, 70), (210, 100), (60, 40),
]  # fmt: skip

# Ambient temperature that puts the cell at 25 C under 1000 W/m2 by eq (5):
# Tc = Ta + 1000/800 * (45 - 20) = Ta + 31.25  ->  Ta = -6.25 C.
T_AIR_FOR_STC_C = 25.0 - 1000.0 / 800.0 * 25.0


def test_efficiency_at_reference_temperature_is_eta_tref():
    # eq (4) at Tc = Tref: eta = eta_tref exactly.
    assert pv_efficiency(25.0) == pytest.approx(0.125, rel=1e-12)


def test_stc_output_equals_nameplate():
    # Aperture A = 5 kW * 1000 / (0.125 * 1000 W/m2) = 40 m2; at G = 1000, Tc = 25 C:
    # P = 0.125 * 40 m2 * 1000 W/m2 = 5000 W = nameplate.
    assert pv_aperture_m2(5.0) == pytest.approx(40.0, rel=1e-12)
    assert cell_temperature_noct(T_AIR_FOR_STC_C, 1000.0) == pytest.approx(25.0, rel=1e-12)
    assert pv_power_kw(1000.0, T_AIR_FOR_STC_C, 5.0) == pytest.approx(5.0, rel=1e-12)


def test_noct_point_and_standard_form():
    # NOCT definition (Ross 1976; Duffie & Beckman): G = 800 W/m2, Ta = 20 C -> Tc = NOCT.
    assert cell_temperature_noct(20.0, 800.0) == pytest.approx(45.0, rel=1e-12)
    # Standard form: the rise above ambient at 800 W/m2 is always NOCT - 20 = 25 C.
    # Ta = 35 C -> Tc = 60 C (the paper's printed form would give 45 C, colder than at Ta=20 C).
    assert cell_temperature_noct(35.0, 800.0) == pytest.approx(60.0, rel=1e-12)
    # No sun: cell at ambient.
    assert cell_temperature_noct(30.0, 0.0) == pytest.approx(30.0, rel=1e-12)


def test_hot_summer_case():
    # Ta = 38 C (Tucson July mean max), G = 1000 W/m2:
    # Tc = 38 + 1000/800 * 25 = 69.25 C
    # eta = 0.125 * (1 - 0.0044 * (69.25 - 25)) = 0.125 * 0.8053 = 0.1006625
    # P(10 kW nameplate) = 10 * 0.8053 * 1000/1000 = 8.053 kW
    t_c = cell_temperature_noct(38.0, 1000.0)
    assert t_c == pytest.approx(69.25, rel=1e-12)
    assert pv_efficiency(t_c) == pytest.approx(0.1006625, rel=1e-12)
    assert pv_power_kw(1000.0, 38.0, 10.0) == pytest.approx(8.053, rel=1e-12)


def test_half_sun_mild_day():
    # G = 500, Ta = 20: Tc = 20 + 500/800*25 = 35.625; eta/eta_tref = 1 - 0.0044*10.625
    # = 0.95325; P(4 kW) = 4 * 0.95325 * 0.5 = 1.9065 kW.
    assert pv_power_kw(500.0, 20.0, 4.0) == pytest.approx(1.9065, rel=1e-12)


def test_negative_irradiance_gives_zero_power():
    # Night-time pyranometer offsets (-2..-3 W/m2 in MIDC data) are clipped to 0.
    p = pv_power_kw(np.array([-3.0, -0.1, 0.0]), 15.0, 7.0)
    assert np.all(p == 0.0)
    assert cell_temperature_noct(15.0, -3.0) == pytest.approx(15.0, rel=1e-12)


def test_broadcast_buses_by_minutes():
    rng = np.random.default_rng(0)
    ghi = rng.uniform(-5, 1100, 1440)
    t_air = rng.uniform(20, 40, 1440)
    nameplate = rng.uniform(10, 300, 32)
    p = pv_power_kw(ghi[None, :], t_air[None, :], nameplate[:, None])
    assert p.shape == (32, 1440)
    i, k = 7, 811
    assert p[i, k] == pytest.approx(pv_power_kw(ghi[k], t_air[k], nameplate[i]), rel=1e-12)
    # linear in the nameplate
    np.testing.assert_allclose(
        p / nameplate[:, None], (p[0] / nameplate[0])[None, :].repeat(32, 0), rtol=1e-12
    )


def test_feeder_total_at_70pct_penetration_matches_paper():
    # Paper: PV sized at 70 % of each bus's apparent-power capacity, 3.19 MW in total.
    s_kva = np.array([math.hypot(p, q) for p, q in BARAN_WU_LOADS])
    assert s_kva.sum() == pytest.approx(4548.5, abs=0.1)  # sum of |S| of Baran & Wu loads
    nameplate_kw = 0.7 * s_kva
    p_stc = pv_power_kw(1000.0, T_AIR_FOR_STC_C, nameplate_kw)
    # 0.7 * 4548.5 = 3183.95 kW; the paper's "3.19 MW" is that figure rounded (within 0.5 %).
    assert p_stc.sum() == pytest.approx(0.7 * 4548.5, abs=0.1)
    assert p_stc.sum() == pytest.approx(3190.0, rel=5e-3)


def test_the_printed_eq5_as_an_option():
    from pvcosim.weather.pv import cell_temperature_printed

    # Hand calculation: 38 C, 1000 W/m2, NOCT 45 C: printed 38 + 1.25 (45 - 38) = 46.75 C;
    # the NOCT method 38 + 1.25 (45 - 20) = 69.25 C (docs/weather_pv.md).
    assert float(cell_temperature_printed(38.0, 1000.0)) == pytest.approx(46.75)
    # both agree at 20 C ambient
    assert float(cell_temperature_printed(20.0, 640.0)) == pytest.approx(20.0 + 0.8 * 25.0)
    p_noct = pv_power_kw(1000.0, 38.0, 100.0)
    p_printed = pv_power_kw(1000.0, 38.0, 100.0, cell_temperature="printed")
    # eq (4): 100 kW x (1 - 0.0044 (Tc - 25)): 80.53 vs 90.43 kW
    assert float(p_noct) == pytest.approx(100 * (1 - 0.0044 * 44.25))
    assert float(p_printed) == pytest.approx(100 * (1 - 0.0044 * 21.75))
    with pytest.raises(ValueError, match="cell_temperature"):
        pv_power_kw(1000.0, 38.0, 100.0, cell_temperature="hot")


def test_noct_form_equals_pvlib_ross():
    # pvlib.temperature.ross(poa_global, temp_air, noct) is the same NOCT correlation
    # (Ross 1976): Tc = Ta + G * (NOCT - 20) / 800. pvcosim keeps its own two-line form
    # because `import pvlib` costs ~2-3 s of CPU in every process that computes PV (the weather
    # cache exists so that the services import neither pvlib nor pandas); this pins the two
    # together over random states. Tolerance: floating-point rounding of the same expression.
    from pvlib.temperature import ross

    rng = np.random.default_rng(20261224)
    t_air_c = rng.uniform(-30.0, 50.0, 500)
    g_w_m2 = rng.uniform(0.0, 1200.0, 500)
    for noct_c in (40.0, 45.0, 48.0):
        ours = cell_temperature_noct(t_air_c, g_w_m2, t_noct_c=noct_c)
        np.testing.assert_allclose(ours, ross(g_w_m2, t_air_c, noct=noct_c), rtol=1e-13)
