"""Per-house parameters of the house FMU (fmus/house/house.c), derived from the DOE/PNNL
single-family prototype and the IECC 2006-2018 climate zone 2 prescriptive requirements.

Vintage assignment: house id ``i`` (1-based) gets construction variant ``(i - 1) % 5`` of
``VINTAGES = (2006, 2009, 2012, 2015, 2018)``, so ids 1..100 hold 20 houses of each edition and
neighbouring ids (which share a bus) mix editions.

Randomness comes only from ``entity_rng(seed, house_id, "house_params")``: a house's draws do
not depend on the other houses of the run. Per house we draw, in this order,

1. the peak cycling rate ``Nmax ~ U(2.4, 3.5)`` cycles/h (Henderson et al., paper ref [22]) and
   set the zone capacitance from paper eq (2), ``Nmax = Cap / (8 TDB C)`` with TDB the half
   deadband (``deadband_c / 2``, 0.25 C for the paper's 0.5 C band) and Cap the net sensible
   capacity at rating (the heat that moves the thermostat temperature: SHR x rated total
   capacity - indoor fan heat), scaled by the measured realised-to-ideal factor
   ``NMAX_REALISED``: ``C = NMAX_REALISED * Cap / (8 * TDB * Nmax / 3600)`` J/K;
2. the initial zone temperature ``~ U(sp - TDB, sp + TDB)`` around the 23 C setpoint (every
   envelope node starts at the same temperature);
3. the initial tank temperature ``~ U(46.75, 47.25)`` C (47 C +- 0.25 C).

The orientation comes from its own stream, ``entity_rng(seed, house_id, "house_orientation")``
(so adding it left the draws above unchanged): ``house_azimuth_deg``, the outward normal of the
"n" facade, is one of the eight compass points 0, 45, ..., 315 deg, equally likely (scenario
``houses.orientation = "random"``, the default), or one azimuth for every house
(``"fixed"`` with ``houses.azimuth_deg``). The eight equally likely points are an assumption
(ResStock's orientation options are these eight points; a subdivision's streets run every way),
listed in docs/calibration.md.

The envelope is the multi-node RC network of ``docs/house_model.md``: a zone node (air,
light furniture, thermostat enclosure: the capacitance of eq (2)), a massless surface ("star")
node in the manner of ISO 13790's 5R1C model, interior mass (partition walls, the floor between
the storeys), heavy furniture, the slab on grade (ground coupling), the exterior walls (an
interior and an exterior leaf, sol-air outside), the top-floor ceiling, the top of the ceiling
insulation, the vented attic air and the roof deck (sol-air outside). Layer properties are the
BEopt / OpenStudio-HPXML values that NREL OCHRE ships (``ochre/defaults/Envelope/Envelope
Materials.csv``, OCHRE 0.9.2), the reference this model is checked against.

Figures whose source is marked "(recalled)" are quoted from memory of the cited document and
should be checked against the printed text; "assumption" marks a value with no source (listed
in docs/calibration.md).
"""

from __future__ import annotations

import math

import numpy as np

from pvcosim.rand import entity_rng

VINTAGES: tuple[int, ...] = (2006, 2009, 2012, 2015, 2018)

# Keys of house_parameters() that are not FMU parameters (HouseFmuSet skips them).
NON_FMU_KEYS: tuple[str, ...] = ("iecc_vintage", "p_hvac_nom_kw", "p_dhw_nom_kw", "nmax_cyc_h")

# ---------------------------------------------------------------------------------- constants
FT = 0.3048  # m
FT2 = FT * FT  # m2
BTUH_F = 0.52752793  # W/K per Btu/(h F)
U_IP = 5.678263  # W/(m2 K) per Btu/(h ft2 F)
R_IP = 1.0 / U_IP  # m2 K/W per h ft2 F/Btu
RHO_CP_AIR = 1.2 * 1006.0  # J/(m3 K), sea-level air (Tucson's 0.92 density ratio is ignored)
SIGMA = 5.670374e-8  # W/(m2 K4), Stefan-Boltzmann
DEADBAND_C = 0.5  # paper sec 2.1: full thermostat deadband (scenario houses.deadband_c)
SETPOINT_C = 23.0  # paper sec 2.1
#: The house orientations of ``houses.orientation = "random"`` [deg east of north]: the eight
#: compass points, equally likely (assumption; ResStock's "Orientation" options).
COMPASS_POINTS_DEG: tuple[float, ...] = tuple(45.0 * k for k in range(8))
#: ``houses.orientation`` values.
ORIENTATIONS: tuple[str, ...] = ("random", "fixed")
NMAX_RANGE = (2.4, 3.5)  # cycles/h, Henderson et al. field data (paper sec 2.1.1, ref [22])
# Eq (2) idealises the thermostat as one node driven by a constant capacity against a constant
# load. In the multi-node model, with 1-minute thermostat sampling and 4-minute minimum on/off
# times, the peak rate fitted with eq (1) to the simulated hourly cycles of the 100 houses on
# the default day (0.5 C band) differs from eq (2)'s: the surface and mass nodes add inertia at
# the cycle time scale, and eq (2)'s Cap is the rated SHR's while the running coil's sensible
# share is its own (0.97 at the median in Tucson's dry air with houses.coil = "adp"). The
# capacitance is set from eq (2) times this factor, the value at which the median
# fitted/drawn Nmax is 1 with the default coil and full capacity from a start
# (houses.hvac_start_tau_s = 0):
# 0.999-1.004 over seeds 2019-2021 at 0.90 (0.79 with the 60-s capacity rise and 0.84 with
# 30 s, whose slower starts cycle the units more slowly; 0.78 with the fixed-SHR coil,
# houses.coil = "fixed_shr"; tests/test_cycling.py re-measures it; validation/house_lag.py
# baseline prints the fit).
NMAX_REALISED = 0.90

# ---------------------------------------------------------------------------------- geometry
# DOE/PNNL IECC single-family prototype (two storeys, 2,376 ft2 conditioned, 40 ft x 29.7 ft
# footprint, 8.5 ft ceilings, window area 15 % of the conditioned floor area equally on the four
# facades, slab on grade, vented attic) - PNNL residential prototype building models
# documentation (Mendon et al., PNNL-22068 / energycodes.gov prototypes) (recalled).
FLOOR_AREA_M2 = 2376.0 * FT2  # 220.7 m2 (paper sec 2.1)
STORIES = 2
FOOTPRINT_M2 = FLOOR_AREA_M2 / STORIES  # 110.4 m2
LONG_FT, SHORT_FT = 40.0, 29.7
PERIMETER_M = 2.0 * (LONG_FT + SHORT_FT) * FT  # 42.5 m
CEILING_HEIGHT_M = 8.5 * FT
VOLUME_M3 = FLOOR_AREA_M2 * CEILING_HEIGHT_M  # 572 m3
GROSS_WALL_M2 = PERIMETER_M * STORIES * CEILING_HEIGHT_M  # 220 m2
WINDOW_M2 = 0.15 * FLOOR_AREA_M2  # 33.1 m2, a quarter on each facade
NET_WALL_M2 = GROSS_WALL_M2 - WINDOW_M2
CEILING_M2 = FOOTPRINT_M2  # attic floor
# Facades: the long (40 ft) facades face north and south (front to the south) - assumption
# (the prototype's windows are equal on the four facades, so only the wall areas depend on it).
WALL_HEIGHT_M = STORIES * CEILING_HEIGHT_M
FACADE_GROSS_M2 = {  # N, E, S, W
    "n": LONG_FT * FT * WALL_HEIGHT_M,
    "e": SHORT_FT * FT * WALL_HEIGHT_M,
    "s": LONG_FT * FT * WALL_HEIGHT_M,
    "w": SHORT_FT * FT * WALL_HEIGHT_M,
}
# Gable roof over the footprint, ridge along the long axis (slopes face N and S), pitch 4:12 -
# assumption (a common residential pitch; the prototype's pitch is not in this repository).
ROOF_TILT_DEG = math.degrees(math.atan(4.0 / 12.0))  # 18.4 deg
ROOF_M2 = FOOTPRINT_M2 / math.cos(math.radians(ROOF_TILT_DEG))  # 116.4 m2 (no overhangs)
ATTIC_HEIGHT_M = 0.5 * SHORT_FT * FT * math.tan(math.radians(ROOF_TILT_DEG))  # 1.51 m at ridge
ATTIC_VOLUME_M3 = 0.5 * FOOTPRINT_M2 * ATTIC_HEIGHT_M  # 83 m3

# ------------------------------------------------------------------ construction (IECC CZ 2)
# IECC climate zone 2 prescriptive requirements, Table 402.1.1 (2006, 2009) / R402.1.1 (2012,
# 2015) / R402.1.2 (2018), with the assembly U-factor tables 402.1.3 / R402.1.3 / R402.1.4:
# ceiling R-30 (2006, 2009) -> R-38 (2012+), i.e. U 0.035 -> 0.030 Btu/(h ft2 F); wood-frame
# wall R-13, U 0.082 in all editions; fenestration U 0.75 (2006), 0.65 (2009), 0.40 (2012+);
# glazed SHGC 0.40 (2006), 0.30 (2009), 0.25 (2012+); slab R-0 in zone 2 (recalled).
# Air leakage: 7 ACH50 (2009 blower-door option, also used for 2006 as in PNNL's cost-
# effectiveness analyses) and 5 ACH50 (2012+ mandatory test in zones 1-2, sec R402.4.1.2).
# Mechanical ventilation (2012+, sec R403.5/R403.6, sized to ASHRAE 62.2-2010:
# Q = 0.01 CFA + 7.5 (Nbr + 1) cfm = 53.8 cfm for 3 bedrooms) only in 2012+.
# Minimum federal equipment efficiency (10 CFR 430.32): split heat pumps SEER 13 / HSPF 7.7 from
# 2006, SEER 14 / HSPF 8.2 from 2015 (vintages 2015 and 2018 here).
# Water heater standby UA: 2.5 W/K for the pre-2015 EF ~0.90 50-gal electric tank, 1.8 W/K for
# the April-2015 standard (EF 0.945); estimates in the 2-3 W/K range used by Building America.
_VINTAGE_TABLE = {
    #       U_ceil U_wall U_win  SHGC  ACH50 vent  SEER  HSPF  UA_tank
    2006: (0.035, 0.082, 0.75, 0.40, 7.0, False, 13.0, 7.7, 2.5),
    2009: (0.035, 0.082, 0.65, 0.30, 7.0, False, 13.0, 7.7, 2.5),
    2012: (0.030, 0.082, 0.40, 0.25, 5.0, True, 13.0, 7.7, 2.5),
    2015: (0.030, 0.082, 0.40, 0.25, 5.0, True, 14.0, 8.2, 1.8),
    2018: (0.030, 0.082, 0.40, 0.25, 5.0, True, 14.0, 8.2, 1.8),
}

N_FACTOR = 20.0  # ACH50 -> natural ACH, LBL "rule of 20" (Sherman 1987)
VENT_CFM = 0.01 * 2376.0 + 7.5 * (3 + 1)  # ASHRAE 62.2-2010 whole-house rate, 3 bedrooms
CFM = 0.3048**3 / 60.0  # m3/s per cfm

# Layer properties (thickness, R [m2 K/W], C [J/(m2 K)]) from OCHRE 0.9.2
# ochre/defaults/Envelope/Envelope Materials.csv (BEopt / OpenStudio-HPXML layer library):
R_GYPSUM, C_GYPSUM = 0.07923, 8518.6  # GYPSUM BOARD 1/2 in (0.0127 m, k 0.16, 801 kg/m3)
C_STUCCO = 28622.6  # STUCCO 1 in (0.0254 m, k 0.649, 1281.6 kg/m3, 879 J/kg K), R 0.0391
C_OSB_HALF_IN = 7905.3  # OSB SHEATHING 0.5 IN. (R 0.11)
C_WALL_STUD_CAVITY = 22732.9  # WALL STUD AND CAVITY, 2x6-equivalent wood frame (0.1397 m)
C_INT_WALL = 2 * C_GYPSUM + 8944.2  # Interior Wall: gypsum + 2x4 stud and cavity + gypsum
R_INT_WALL_HALF = R_GYPSUM / 2.0  # surface to the middle of the gypsum facing the room
C_CEIL_STUD_CAVITY = 10804.2  # Attic Floor: CEILING STUD AND CAVITY (0.1397 m)
C_LOOSEFILL = {0.035: 2839.0, 0.030: 4259.3}  # Attic Floor CEILING LOOSEFILL INS, R-30 / R-38
C_SHINGLES = 10353.1  # Attic Roof: ASPHALT OR FIBERGLASS SHINGLES (0.0063 m), R 0.039
C_ROOF_RIGID = 108.9  # Attic Roof: ROOF RIGID INS (0.0028 m)
C_SLAB, R_SLAB = 190840.8, 0.077399  # Floor, Uninsulated: Slab 4 in (0.1016 m, 2242.8 kg/m3)
R_CARPET = 0.29303  # Floor: Carpet (0.0254 m)
C_FURNITURE, R_FURNITURE = 118579.2, 1.32  # Indoor Furniture (0.1524 m, k 0.115, 640.8 kg/m3)
FURNITURE_AREA_FRAC = 0.4  # OCHRE utils/hpxml.py ZONE_FURNITURE_AREA_FRACTIONS['Indoor']
# OCHRE utils/hpxml.py add_interior_boundaries: "interior wall area is equal to floor area".
INT_WALL_M2 = FLOOR_AREA_M2
# Floor between the storeys (OCHRE Raised Floor layers without insulation): floor covering
# (R 0.293 as the carpet), OSB 3/4 in (C 11889 J/m2K, R 0.165), FLOOR STUD AND CAVITY (C 14705)
# and the gypsum ceiling below.
C_INT_FLOOR = 926.8 + 11889.0 + 14704.6 + C_GYPSUM
R_INT_FLOOR_TOP = R_CARPET + 0.165 / 2.0
R_INT_FLOOR_BOTTOM = R_GYPSUM / 2.0

# Surface heat transfer. ISO 13790:2008 sec 7.2.2: air node to surface ("star") node
# h_is = 3.45 W/(m2 K) over all interior surfaces, surface to mass h_ms = 9.1 W/(m2 K).
H_IS = 3.45
H_MS = 9.1
# ASHRAE Fundamentals (ch. 26, surface resistances) standard films behind the IECC assembly
# U-factors: inside still air R-0.68 (walls) / R-0.61 (ceiling, heat up), outside 15 mph.
R_SI_WALL, R_SI_CEIL, R_SE = 0.68 * R_IP, 0.61 * R_IP, 0.17 * R_IP
# Exterior surfaces: convection h_c = 4 + 4 v (ISO 6946:2017 Annex C) at v = 3 m/s (the wind
# assumed for the OCHRE comparison, validation/ochre_reference.py); long-wave radiation
# linearised at 300 K, h_r = 4 eps sigma T^3 (ISO 13790 sec 11.3.5 does the same at 10 C).
WIND_M_S = 3.0
H_OUT_CONV = 4.0 + 4.0 * WIND_M_S
EMIS_EXT = 0.90  # ANSI/RESNET/ICC 301 reference home walls and roof, emittance (recalled)
ABS_WALL = 0.75  # ANSI/RESNET/ICC 301 reference home walls, solar absorptance (recalled)
ABS_ROOF = 0.75  # ANSI/RESNET/ICC 301 reference home roof, solar absorptance (recalled)
# Attic interior: EnergyPlus "Simple" natural convection (Engineering Reference, inside
# surface convection): horizontal reduced 0.948 (warm air over the insulation), tilted reduced
# 2.281 (hot roof deck above the air); roof deck to insulation top by radiation between
# parallel grey surfaces, eps 0.90 both (OCHRE default), linearised at 320 K.
H_ATTIC_FLOOR_CONV = 0.948
H_ROOF_UNDER_CONV = 2.281
EMIS_ATTIC = 0.90
H_ATTIC_RAD = 4.0 * SIGMA * 320.0**3 / (2.0 / EMIS_ATTIC - 1.0)  # 6.1 W/(m2 K)


def attic_vent_w_k(delta_t_k: float = 20.0, wind_m_s: float = WIND_M_S) -> float:
    r"""Vented-attic air exchange conductance [W/K] (Sherman-Grimsrud effective leakage area).

    Notes
    -----
    .. math::

        Q = \frac{ELA}{1000}\sqrt{C_s\,\Delta T + C_w v^2}, \qquad UA = \rho c_p Q

    with ELA = SLA x attic floor area, SLA = 1/300, and the stack and wind coefficients of
    ResStock's ``airflow.rb`` as OCHRE 0.9.2 computes them (ridge height 1.51 m, top 6.7 m above
    ground): C_s = 1.049e-4 L2/(s2 cm4 K), C_w = 7.357e-5 L2/(s2 cm4 (m/s)2). Evaluated for a
    sunny afternoon (attic 20 K above outdoors, 3 m/s): 0.193 m3/s, 8.4 ACH, 233 W/K (4.1 ACH
    with no stack effect at night).

    Parameters
    ----------
    delta_t_k : float
        Attic-to-outdoor temperature difference driving the stack flow [K].
    wind_m_s : float
        Wind speed [m/s].

    References
    ----------
    .. [1] ANSI/RESNET/ICC 301, reference home: vented attic, 1 ft2 of vent per 300 ft2 of
       ceiling (recalled).
    .. [2] OCHRE 0.9.2, ``ochre.utils.envelope.calculate_ela_coefficients`` (from ResStock).
    """
    ela_cm2 = CEILING_M2 / 300.0 * 1e4
    c_s, c_w = 1.048675568e-4, 7.357214153e-5
    q_m3_s = ela_cm2 / 1000.0 * math.sqrt(c_s * delta_t_k + c_w * wind_m_s**2)
    return RHO_CP_AIR * q_m3_s


# Slab on grade, uninsulated. Ground: the EnergyPlus F-factor method (Construction:
# FfactorGroundFloor, Winkelmann 2002), which couples the slab with F x P to the ground
# temperature, with F = 0.73 Btu/(h ft F) for an uninsulated slab (ASHRAE 90.1 App. A, Table
# A6.3) - the slab construction of the PNNL prototypes (recalled). Here the ground is the
# undisturbed temperature at 2 m of the weather (t_ground_c, EPW header). Edge: the part of the
# outdoor air's daily swing that reaches the slab through its edge, ISO 13370:2017 Annex A
# periodic external coefficient H_pe = 0.37 P lambda ln(delta / d_t + 1) at the daily period
# (clay/silt lambda = 1.5 W/(m K), rho c = 3.0 MJ/(m3 K), ISO 13370 Table 7; d_t = w + lambda
# (R_si + R_f + R_se), w = 0.2 m wall): the annual part is carried by t_ground_c itself. The
# ground path is F x P - H_pe so that the steady total stays the prototype's F x P.
F_FACTOR_W_MK = 0.73 * BTUH_F / FT  # 1.263 W/(m K)
UA_SLAB_W_K = F_FACTOR_W_MK * PERIMETER_M  # 53.7 W/K


def slab_edge_w_k(period_s: float = 86400.0) -> float:
    r"""External periodic heat transfer coefficient of the slab edge at ``period_s`` [W/K].

    Parameters
    ----------
    period_s : float
        Period of the outdoor temperature swing [s] (default one day).

    Notes
    -----
    .. math::

        H_{pe} = 0.37\,P\,\lambda\,\ln(\delta / d_t + 1), \qquad
        \delta = \sqrt{\lambda t_p / (\pi \rho c)}, \qquad
        d_t = w + \lambda (R_{si} + R_f + R_{se})

    with P = 42.5 m, clay/silt ground (lambda = 1.5 W/(m K), rho c = 3.0 MJ/(m3 K)), wall
    w = 0.2 m, R_f = carpet + slab. One day: delta = 0.117 m, d_t = 1.07 m, 2.45 W/K.

    References
    ----------
    .. [1] ISO 13370:2017, Thermal performance of buildings - Heat transfer via the ground,
       Annex A (periodic heat flow), Table 7 (ground properties).
    """
    lam, rho_c = 1.5, 3.0e6
    delta = math.sqrt(lam * period_s / (math.pi * rho_c))  # periodic penetration depth [m]
    d_t = 0.2 + lam * (0.17 + R_CARPET + R_SLAB + 0.04)
    return 0.37 * PERIMETER_M * lam * math.log(delta / d_t + 1.0)


# Interior surfaces (star node, ISO 13790 style): area of each mass node's surfaces [m2]
A_MASS_M2 = 2.0 * INT_WALL_M2 + 2.0 * FOOTPRINT_M2  # partitions (both faces) + floor between
A_FURN_M2 = FURNITURE_AREA_FRAC * FLOOR_AREA_M2
A_SLAB_M2 = FOOTPRINT_M2
A_WALL_M2 = NET_WALL_M2
A_CEIL_M2 = CEILING_M2
A_TOTAL_M2 = A_MASS_M2 + A_FURN_M2 + A_SLAB_M2 + A_WALL_M2 + A_CEIL_M2 + WINDOW_M2
RAD_FRAC_INTERNAL = 0.5  # ISO 13790 sec 10.4 / Annex C: half of the internal gains to the air

# Heat pump: the gross total cooling capacity of each vintage is sized from a design-day load
# (see design_cooling_capacity_kw); 10.55 kW (3 tons) is the reference size for the fan and COP
# relations. AHRI 210/240 default indoor fan power 365 W per 1000 cfm at 400 cfm/ton = 0.146 kW
# per ton; EER from SEER by Cutler et al. (2013, NREL/TP-5500-56354): EER = -0.02 SEER^2 + 1.12
# SEER; COP47 from HSPF by the same report: COP47 = 0.0353 HSPF^2 + 0.0331 HSPF + 0.9447
# (recalled). AHRI ratings are net of the indoor fan: the gross COPs below exclude it.
TON_KW = 3.5168525  # kW per ton of refrigeration (12,000 Btu/h)
CAP_COOL_KW = 3.0 * TON_KW
CAP_HEAT_KW = CAP_COOL_KW
FAN_KW_PER_TON = 0.365 * 0.4
P_FAN_KW = FAN_KW_PER_TON * 3.0
# Sensible heat ratio of a residential DX coil in a dry climate: 0.85 (ACCA Manual S sizes dry
# climates by sensible load; coil SHR 0.8-0.9 at 40 % indoor RH and Tucson's summer dew points
# of 10-15 C) (recalled); indoor RH 40 % for the wet-bulb of the cooling curves.
SHR = 0.85
RH_ZONE_PCT = 40.0
# The coil's air flow [cfm/ton]: the top of EnergyPlus's 300-450 cfm/ton range for DX coils,
# the EnergyPlus dwelling's (pvcosim.houses.energyplus.dwelling): at 400 cfm/ton a rated SHR of
# 0.85 puts the rated outlet air below its dew point (EnergyPlus 25.2 reports a severe error);
# at 450 the outlet is 15.0 C over a 14.4 C dew point. The fan keeps its 0.146 kW/ton.
CFM_PER_TON = 450.0
CFM_M3_S = FT**3 / 60.0  # m3/s per cfm
# Latent heat per active occupant [W]: ASHRAE Fundamentals ch. 18, seated light work, about
# 120 W total, of which the RC model's q_occ_w = 100 W is sensible (the EnergyPlus dwelling's
# People: 120 W activity, sensible fraction 100/120).
Q_OCC_LATENT_W = 20.0
# The site's elevation [m]: Tucson International Airport, the header of deploy/weather's TMY3
# file (the EnergyPlus houses' houses.energyplus.elevation_m, 777 m by default).
SITE_ELEVATION_M = 777.0
#: ``houses.coil`` values: "adp", EnergyPlus's apparatus dew point / bypass factor coil with the
#: zone's moisture balance (FMU coil_model 1); "fixed_shr", the constant SHR at a fixed indoor
#: RH of the earlier RC model (coil_model 0).
COILS: dict[str, float] = {"adp": 1.0, "fixed_shr": 0.0}


def pressure_pa(elevation_m: float) -> float:
    """Standard atmospheric pressure at an elevation [Pa].

    Notes
    -----
    .. math:: p = 101325\\,(1 - 2.25577\\times10^{-5} z)^{5.2559}

    References
    ----------
    .. [1] ASHRAE Handbook of Fundamentals (2017), ch. 1, eq. (3).
    """
    return 101325.0 * (1.0 - 2.25577e-5 * float(elevation_m)) ** 5.2559


# Design-day sizing, in the manner of EnergyPlus autosizing of the prototype's heat pump (design
# sensible load times a sizing factor, rounded up to a nominal half-ton size): outdoor at the
# ASHRAE 1 % cooling design dry-bulb of Tucson International Airport, about 40 C (104 F)
# (ASHRAE Handbook of Fundamentals 2017, ch. 14 climatic design data) (recalled); indoor 23 C
# (paper sec 2.1); clear-sky mid-afternoon irradiance on the four-facade mean vertical window,
# 300 W/m2 (DNI 850 W/m2 at 50 deg altitude / pi + half of DHI 100 + half of albedo 0.2 x GHI
# 750); internal gains of three active occupants (300 W) and their sensible plug loads
# (~630 W). Sizing factor 1.15: ACCA Manual S allows cooling equipment up to 115 % of the design
# sensible load. The rule (and so the unit sizes) is the one used before the multi-node envelope:
# the design load is the steady conduction + infiltration load of the IECC assembly U-factors
# against outdoor air, not a simulation of the network.
T_DESIGN_OUT_C = 40.0
T_DESIGN_IN_C = 23.0
I_VERT_DESIGN_W_M2 = 300.0
Q_INT_DESIGN_W = 930.0
SIZING_FACTOR = 1.15
COOL_CAP_FT = (0.942587793, 0.009543347, 0.000683770, -0.011042676, 0.000005249, -0.000009720)
BTUH = 0.29307107  # W per Btu/h
P_DHW_ELEM_KW = 4.5


def wet_bulb_c(t_c: float, rh_pct: float) -> float:
    """Stull (2011) wet-bulb temperature [C], the formula the FMU uses."""
    return (
        t_c * math.atan(0.151977 * math.sqrt(rh_pct + 8.313659))
        + math.atan(t_c + rh_pct)
        - math.atan(rh_pct - 1.676331)
        + 0.00391838 * rh_pct**1.5 * math.atan(0.023101 * rh_pct)
        - 4.686035
    )


def cool_cap_ft(t_wb_in_c: float, t_out_c: float) -> float:
    """Cooling capacity multiplier of the FMU's DX curve (EnergyPlus CoolCapFT biquadratic)."""
    k = COOL_CAP_FT
    x, y = t_wb_in_c, t_out_c
    return k[0] + k[1] * x + k[2] * x * x + k[3] * y + k[4] * y * y + k[5] * x * y


def design_cooling_capacity_kw(ua_design_w_k: float, shgc: float) -> float:
    r"""Rated gross total cooling capacity from the design-day sensible load [kW].

    Parameters
    ----------
    ua_design_w_k : float
        Conduction (IECC assembly U-factors x areas) + infiltration/ventilation conductance
        to outdoor air [W/K] (:func:`design_ua_w_k`).
    shgc : float
        Window SHGC [-].

    Notes
    -----
    .. math::

        Q_d = (UA_d + UA_{slab})(T_{d,out} - T_{d,in}) + SHGC\,f_{shade}A_{win}I_{v,d}
              + Q_{int,d}

        Cap_{ton} = \frac{1.15\,Q_d}{SHR \cdot CapFT(T_{wb,in}, T_{d,out}) \cdot 3.517 - 0.146}

    rounded up to the next half ton; the fan power scales with the capacity (0.146 kW/ton).
    """
    q_d = (
        (ua_design_w_k + UA_SLAB_W_K) * (T_DESIGN_OUT_C - T_DESIGN_IN_C)
        + shgc * 0.70 * WINDOW_M2 * I_VERT_DESIGN_W_M2
        + Q_INT_DESIGN_W
    ) / 1000.0
    capft = cool_cap_ft(wet_bulb_c(T_DESIGN_IN_C, RH_ZONE_PCT), T_DESIGN_OUT_C)
    tons = (SIZING_FACTOR * q_d) / (SHR * capft * TON_KW - FAN_KW_PER_TON)
    return math.ceil(tons * 2.0 - 1e-9) / 2.0 * TON_KW


def cop_cool_gross(seer: float, cap_kw: float = CAP_COOL_KW, fan_kw: float = P_FAN_KW) -> float:
    """Gross cooling COP (compressor + outdoor fan on gross capacity) for a SEER rating."""
    eer = -0.02 * seer**2 + 1.12 * seer  # Btu/Wh, net
    p_total_kw = (cap_kw - fan_kw) * 1000.0 / BTUH / eer / 1000.0  # net cap (Btu/h) / EER
    return cap_kw / (p_total_kw - fan_kw)


def cop_heat_gross(hspf: float, cap_kw: float = CAP_HEAT_KW, fan_kw: float = P_FAN_KW) -> float:
    """Gross heating COP at 8.33 C (47 F) for an HSPF rating (fan heat counted in net capacity)."""
    cop47 = 0.0353 * hspf**2 + 0.0331 * hspf + 0.9447
    p_total_kw = (cap_kw + fan_kw) / cop47
    return cap_kw / (p_total_kw - fan_kw)


def vintage_of(house_ids: np.ndarray) -> np.ndarray:
    """IECC edition of each house: ``VINTAGES[(id - 1) % 5]``."""
    ids = np.asarray(house_ids, dtype=np.int64)
    return np.asarray(VINTAGES, dtype=np.int64)[(ids - 1) % len(VINTAGES)]


def vent_ua_w_k(vintage: int) -> float:
    """Infiltration + whole-house ventilation conductance of an edition [W/K].

    Natural ACH = ACH50 / 20; the 2012+ exhaust ventilation combines with it in quadrature
    (ASHRAE Handbook of Fundamentals, ch. 16, superposition of unbalanced flows).
    """
    ach50, vent = _VINTAGE_TABLE[vintage][4], _VINTAGE_TABLE[vintage][5]
    ach_nat = ach50 / N_FACTOR
    ach_vent = VENT_CFM * CFM * 3600.0 / VOLUME_M3 if vent else 0.0
    return RHO_CP_AIR * math.hypot(ach_nat, ach_vent) * VOLUME_M3 / 3600.0


def design_ua_w_k(vintage: int) -> float:
    """Conduction (assembly U-factors, films included) + infiltration UA for sizing [W/K]."""
    u_ceil, u_wall, u_win = _VINTAGE_TABLE[vintage][:3]
    ua_cond = U_IP * (u_ceil * CEILING_M2 + u_wall * NET_WALL_M2 + u_win * WINDOW_M2)
    return ua_cond + vent_ua_w_k(vintage)


def envelope_network(vintage: int) -> dict[str, float]:
    r"""Capacitances [J/K] and conductances [W/K] of the envelope network of one edition.

    Returns
    -------
    dict[str, float]
        FMU parameter names of the envelope (all but ``c_zone_j_k``, which eq (2) sets).

    Notes
    -----
    Each capacitive layer is lumped at its middle; a node's surface conductance to the star
    node is :math:`A / (1/h_{ms} + R_{half})`, the star-to-air conductance
    :math:`h_{is} A_t`. Opaque assembly conduction comes from the IECC assembly U-factor
    without its standard films, :math:`R_{cond} = 1/U - R_{si} - R_{se}`.
    """
    u_ceil, u_wall, u_win = _VINTAGE_TABLE[vintage][:3]
    a_wall, a_ceil = NET_WALL_M2, CEILING_M2
    # exterior wall: interior leaf = gypsum + inner half of the stud/cavity layer, exterior leaf
    # (at the outside surface) = stucco + OSB + outer half of the stud/cavity layer
    r_wall = 1.0 / (u_wall * U_IP) - R_SI_WALL - R_SE  # surface to surface
    # ceiling: gypsum + joists (interior leaf), loose-fill insulation top (ceiling-top node)
    r_ceil = 1.0 / (u_ceil * U_IP) - 2.0 * R_SI_CEIL
    surf = lambda a, r_half: a / (1.0 / H_MS + r_half)  # noqa: E731
    return {
        "c_mass_j_k": INT_WALL_M2 * C_INT_WALL + FOOTPRINT_M2 * C_INT_FLOOR,
        "c_furn_j_k": A_FURN_M2 * C_FURNITURE,
        "c_slab_j_k": A_SLAB_M2 * C_SLAB,
        "c_wall_in_j_k": a_wall * (C_GYPSUM + 0.5 * C_WALL_STUD_CAVITY),
        "c_wall_out_j_k": a_wall * (C_STUCCO + C_OSB_HALF_IN + 0.5 * C_WALL_STUD_CAVITY),
        "c_ceil_j_k": a_ceil * (C_GYPSUM + C_CEIL_STUD_CAVITY),
        "c_ceil_top_j_k": a_ceil * C_LOOSEFILL[u_ceil],
        "c_attic_j_k": ATTIC_VOLUME_M3 * RHO_CP_AIR,
        "c_roof_j_k": ROOF_M2 * (C_SHINGLES + C_ROOF_RIGID + C_OSB_HALF_IN),
        "ua_vent_w_k": vent_ua_w_k(vintage),
        "ua_zone_star_w_k": H_IS * A_TOTAL_M2,
        "ua_win_w_k": u_win * U_IP * WINDOW_M2,
        "ua_star_mass_w_k": surf(2.0 * INT_WALL_M2, R_INT_WALL_HALF)
        + surf(FOOTPRINT_M2, R_INT_FLOOR_TOP)
        + surf(FOOTPRINT_M2, R_INT_FLOOR_BOTTOM),
        "ua_star_furn_w_k": surf(A_FURN_M2, 0.5 * R_FURNITURE),
        "ua_star_slab_w_k": surf(A_SLAB_M2, R_CARPET + 0.5 * R_SLAB),
        "ua_star_wall_w_k": surf(a_wall, 0.5 * R_GYPSUM),
        "ua_star_ceil_w_k": surf(a_ceil, 0.5 * R_GYPSUM),
        "ua_wall_w_k": a_wall / (r_wall - 0.5 * R_GYPSUM),
        "ua_ceil_w_k": a_ceil / (r_ceil - 0.5 * R_GYPSUM),
        "ua_ceil_top_attic_w_k": H_ATTIC_FLOOR_CONV * a_ceil,
        "ua_roof_ceil_top_w_k": H_ATTIC_RAD * a_ceil,
        "ua_roof_attic_w_k": H_ROOF_UNDER_CONV * ROOF_M2,
        "ua_attic_vent_w_k": attic_vent_w_k(),
        "ua_slab_ground_w_k": UA_SLAB_W_K - slab_edge_w_k(),
        "ua_slab_edge_w_k": slab_edge_w_k(),
    }


def _vintage_params(vintage: int) -> dict[str, float]:
    shgc, seer, hspf, ua_tank = (_VINTAGE_TABLE[vintage][k] for k in (3, 6, 7, 8))
    cap = design_cooling_capacity_kw(design_ua_w_k(vintage), shgc)
    fan = FAN_KW_PER_TON * cap / TON_KW
    cop_c = cop_cool_gross(seer, cap, fan)
    return {
        **envelope_network(vintage),
        "win_shgc": shgc,
        "cap_cool_rated_kw": cap,
        "cap_heat_rated_kw": cap,
        "p_fan_kw": fan,
        "cop_cool_rated": cop_c,
        "cop_heat_rated": cop_heat_gross(hspf, cap, fan),
        "ua_tank_w_k": ua_tank,
        "coil_flow_m3_s": cap / TON_KW * CFM_PER_TON * CFM_M3_S,
        "p_hvac_nom_kw": cap / cop_c + fan,
    }


_WIN_FACADE_M2 = WINDOW_M2 / 4.0
# Parameters shared by all houses (FMU names). Sources:
_COMMON: dict[str, float] = {
    # facades: net opaque wall and window area of the N, E, S, W facades; house_azimuth_deg is
    # the outward normal of the "n" facade (0: the facades face N, E, S, W exactly)
    **{f"wall_{f}_m2": FACADE_GROSS_M2[f] - _WIN_FACADE_M2 for f in "nesw"},
    **{f"win_{f}_m2": _WIN_FACADE_M2 for f in "nesw"},
    "house_azimuth_deg": 0.0,
    "roof_m2": ROOF_M2,
    "roof_tilt_deg": ROOF_TILT_DEG,
    "abs_wall": ABS_WALL,
    "abs_roof": ABS_ROOF,
    "emis_ext": EMIS_EXT,
    "h_out_conv_w_m2k": H_OUT_CONV,
    # ANSI/RESNET/ICC 301 reference home interior shade coefficient (summer 0.70) (recalled)
    "win_shade_frac": 0.70,
    # double glazing (all IECC 2006+ windows in zone 2 are double-pane): Fresnel refraction
    # index of soda-lime glass 1.526 and K L = 4 /m x 3 mm per pane (pvlib iam.physical's K and
    # n; Duffie & Beckman 2013 sec 5.1-5.3)
    "glass_n": 1.526,
    "glass_kl": 0.012,
    "ground_albedo": 0.20,  # customary default (e.g. pvlib / EnergyPlus 0.2)
    # internal gains: radiant share to the surfaces (ISO 13790: half to the air); radiant and
    # transmitted solar gains split over the interior surfaces by area (OCHRE's window view
    # factors with one absorptance, 0.6, for all surfaces); the windows' share to the star node
    "int_rad_frac": RAD_FRAC_INTERNAL,
    "share_mass": A_MASS_M2 / A_TOTAL_M2,
    "share_furn": A_FURN_M2 / A_TOTAL_M2,
    "share_slab": A_SLAB_M2 / A_TOTAL_M2,
    "share_wall": A_WALL_M2 / A_TOTAL_M2,
    "share_ceil": A_CEIL_M2 / A_TOTAL_M2,
    "q_occ_w": 100.0,  # W sensible per person (brief; ASHRAE Fundamentals ch. 18: 70-75 W seated)
    # Plug loads: paper sec 2.1.2 per-person design densities; they are EnergyPlus peak design
    # levels multiplied by schedules, so a mean use fraction of 0.15 is applied while occupants
    # are active, plus lighting 40 W, other electronics 60 W per active occupant and a 200 W
    # always-on base (refrigerator ~75 W mean, standby, fans). 2 active occupants -> ~0.66 kW.
    "plug_base_w": 200.0,
    "dishwasher_w_per_person": 22.8,
    "fridge_w_per_person": 35.5,
    "washer_w_per_person": 14.2,
    "dryer_w_per_person": 72.5,
    "range_w_per_person": 730.0,
    "appliance_use_frac": 0.15,
    "lighting_w_per_person": 40.0,
    "mels_w_per_person": 60.0,
    # sensible share of plug power released to the zone (dryer/range exhaust, latent, drains);
    # order of the Building America House Simulation Protocols sensible fractions (recalled)
    "plug_sensible_frac": 0.7,
    "shr_rated": SHR,
    # capacity time constant after a start, see fmus/house/house.c start_ramp: 0, full capacity
    # from the first second (the scenario's houses.hvac_start_tau_s, which the pool sets; 60 s
    # is the option for cycling losses)
    "tau_start_s": 0.0,
    "p_aux_kw": 5.0,  # common 5 kW strip heater of a 3-ton air handler
    "t_aux_on_c": 2.0,  # ~35 F outdoor aux-heat lockout, a common thermostat setting
    "rh_zone_pct": RH_ZONE_PCT,  # coil_model 0: the fixed indoor RH of the cooling curves
    # coil_model 1 (houses.coil = "adp"): EnergyPlus's ADP/bypass-factor coil at the zone's own
    # humidity, with the zone's moisture balance (infiltration, occupants' latent heat, coil)
    "coil_model": COILS["adp"],
    "p_atm_pa": pressure_pa(SITE_ELEVATION_M),
    "v_zone_m3": VOLUME_M3,
    "q_occ_latent_w": Q_OCC_LATENT_W,
    "w_zone_start": 0.0,  # 0: the outdoor air's of the inputs at initialisation
    "v_tank_l": 189.3,  # 50 US gal
    "p_dhw_elem_kw": P_DHW_ELEM_KW,
    "t_tank_amb_c": 22.0,
    "t_tank_eco_c": 82.0,  # energy cut-off (high limit) ~180 F
    "pf": 0.9,  # paper sec 2.2.1
}


def zone_capacitance_j_k(
    cap_sens_w: np.ndarray,
    nmax_cyc_h: np.ndarray,
    deadband_c: float = DEADBAND_C,
    nmax_realised: float = NMAX_REALISED,
) -> np.ndarray:
    r"""Zone capacitance from paper eq (2) and the realised-cycling factor [J/K].

    Parameters
    ----------
    cap_sens_w : numpy.ndarray
        Net sensible cooling capacity at rating [W].
    nmax_cyc_h : numpy.ndarray
        Drawn peak cycling rate [1/h].
    deadband_c : float
        Full thermostat deadband [C]; TDB of eq (2) is half of it.
    nmax_realised : float
        The realised-to-ideal factor :math:`f_{real}` (scenario ``houses.nmax_realised``,
        default :data:`NMAX_REALISED`).

    Notes
    -----
    .. math:: C = f_{real}\,\frac{Cap}{8\,TDB\,N_{max}}, \qquad TDB = \Delta/2

    with :math:`N_{max}` in 1/s.

    References
    ----------
    .. [1] Paper sec 2.1.1, eq (2); H. Henderson et al. (paper ref [22]).

    Examples
    --------
    8 kW of sensible capacity, 3 cycles an hour at most, the default 0.5 C deadband (TDB 0.25 C)
    and realised-cycling factor 0.9:

    >>> import numpy as np
    >>> from pvcosim.houses.params import zone_capacitance_j_k
    >>> zone_capacitance_j_k(np.array([8000.0]), np.array([3.0])).tolist()
    [4320000.0]
    """
    tdb = 0.5 * float(deadband_c)
    f = float(nmax_realised)
    return f * np.asarray(cap_sens_w) / (8.0 * tdb * np.asarray(nmax_cyc_h) / 3600.0)


def house_azimuths_deg(
    seed: int, house_ids: np.ndarray, orientation: str = "random", azimuth_deg: float = 0.0
) -> np.ndarray:
    """Each house's orientation, the outward normal of its "n" facade [deg east of north].

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_ids : numpy.ndarray
        Integer house ids (>= 1).
    orientation : {"random", "fixed"}
        ``"random"``: one of :data:`COMPASS_POINTS_DEG` per house, equally likely, from
        ``entity_rng(seed, id, "house_orientation")`` (independent of the other houses and of
        every other draw); ``"fixed"``: ``azimuth_deg`` for every house.
    azimuth_deg : float
        The azimuth of ``"fixed"`` [deg].

    Returns
    -------
    numpy.ndarray
        Azimuth per house [deg], in [0, 360).
    """
    ids = np.asarray(house_ids, dtype=np.int64).reshape(-1)
    if orientation == "fixed":
        return np.full(ids.size, float(azimuth_deg) % 360.0)
    points = np.asarray(COMPASS_POINTS_DEG)
    return np.array(
        [points[entity_rng(seed, int(h), "house_orientation").integers(points.size)] for h in ids],
        dtype=float,
    )


def house_parameters(
    seed: int,
    house_ids: np.ndarray,
    deadband_c: float = DEADBAND_C,
    nmax_realised: float = NMAX_REALISED,
    orientation: str = "random",
    azimuth_deg: float = 0.0,
) -> dict[str, np.ndarray]:
    """Every house FMU parameter per house, plus the controller's nominal powers.

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_ids : numpy.ndarray
        Integer house ids (>= 1).
    deadband_c : float
        Full thermostat deadband [C] (scenario ``houses.deadband_c``): TDB of eq (2) is half
        of it, and the start temperatures are drawn inside it.
    nmax_realised : float
        The realised-to-ideal factor of eq (2) (scenario ``houses.nmax_realised``).
    orientation, azimuth_deg : str, float
        Each house's ``house_azimuth_deg`` (scenario ``houses.orientation`` and
        ``houses.azimuth_deg``), as :func:`house_azimuths_deg` draws it.

    Returns
    -------
    dict[str, numpy.ndarray]
        Arrays aligned to ``house_ids``: every FMU parameter name of ``fmus/house`` and
        ``p_hvac_nom_kw`` (rated cooling electric power incl. fan), ``p_dhw_nom_kw``,
        ``iecc_vintage`` (int) and ``nmax_cyc_h`` (the drawn peak cycling rate).

    Examples
    --------
    Houses 1-3 of seed 2019: one per IECC edition in turn, each unit sized to its edition's design
    load, the peak cycling rate and the start temperatures drawn from the seed and the house id
    (so a house's draws do not depend on the other houses):

    >>> import numpy as np
    >>> from pvcosim.houses.params import house_parameters
    >>> p = house_parameters(2019, np.array([1, 2, 3]))
    >>> p["iecc_vintage"].tolist()
    [2006, 2009, 2012]
    >>> [round(v, 2) for v in p["cap_cool_rated_kw"].tolist()]
    [19.34, 17.58, 14.07]
    >>> [round(v, 2) for v in p["p_hvac_nom_kw"].tolist()]
    [5.66, 5.14, 4.12]
    >>> [round(v, 2) for v in p["nmax_cyc_h"].tolist()]
    [2.7, 3.07, 3.31]
    >>> [round(v, 2) for v in p["t_zone_start_c"].tolist()]
    [23.13, 23.08, 23.2]
    >>> [round(v, 2) for v in house_parameters(2019, np.array([3]))["nmax_cyc_h"].tolist()]
    [3.31]
    """
    if not deadband_c > 0:
        raise ValueError("deadband_c must be > 0")
    if orientation not in ORIENTATIONS:
        raise ValueError(f"orientation must be one of {ORIENTATIONS}, got {orientation!r}")
    ids = np.asarray(house_ids, dtype=np.int64).reshape(-1)
    if ids.size and ids.min() < 1:
        raise ValueError("house ids start at 1")
    n = ids.size
    vint = vintage_of(ids)
    out: dict[str, np.ndarray] = {k: np.full(n, v, dtype=float) for k, v in _COMMON.items()}
    per_vintage = {v: _vintage_params(v) for v in VINTAGES}
    for key in per_vintage[VINTAGES[0]]:
        out[key] = np.array([per_vintage[int(v)][key] for v in vint], dtype=float)
    half = 0.5 * float(deadband_c)
    nmax = np.empty(n)
    tz0 = np.empty(n)
    tt0 = np.empty(n)
    for j, hid in enumerate(ids):
        rng = entity_rng(seed, int(hid), "house_params")
        nmax[j] = rng.uniform(*NMAX_RANGE)
        tz0[j] = rng.uniform(SETPOINT_C - half, SETPOINT_C + half)
        tt0[j] = rng.uniform(47.0 - 0.25, 47.0 + 0.25)
    # paper eq (2) with the net sensible capacity, times the realised-to-ideal factor
    cap_sens_w = 1000.0 * (out["shr_rated"] * out["cap_cool_rated_kw"] - out["p_fan_kw"])
    out["c_zone_j_k"] = zone_capacitance_j_k(cap_sens_w, nmax, deadband_c, nmax_realised)
    out["t_zone_start_c"] = tz0
    out["t_mass_start_c"] = tz0.copy()
    out["t_tank_start_c"] = tt0
    out["nmax_cyc_h"] = nmax
    out["house_azimuth_deg"] = house_azimuths_deg(seed, ids, orientation, azimuth_deg)
    out["p_dhw_nom_kw"] = out["p_dhw_elem_kw"].copy()
    out["iecc_vintage"] = vint
    return out
