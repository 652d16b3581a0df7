"""The paper's dwelling in EnergyPlus 25.2: one epJSON input per house, generated from its draws.

:func:`template` is the EnergyPlus test house brought to 25.2 and trimmed
(:mod:`pvcosim.houses.energyplus.idf`), plus the objects pvcosim couples through, converted to
epJSON by EnergyPlus itself (``--convert-only``) and cached. :func:`house_epjson` fills it for
one house from the same per-house parameters as the RC model
(:func:`pvcosim.houses.params.house_parameters`, so the same seed gives both engines the same
population): the IECC edition's envelope (opaque assemblies brought to the code's U-factors,
the windows' U and SHGC, the air leakage, the 2012+ exhaust ventilation combined in
quadrature), the heat pump's capacities, COPs and fan at the house's rating, the
supplemental heater and its outdoor lock-out, the 50-gal resistive tank, the orientation, and
the zone's temperature capacitance multiplier from paper eq (2). Nothing is edited by hand per
house.

What pvcosim drives each minute (:mod:`pvcosim.houses.energyplus.engine`) are the schedules
named in :data:`ACTUATED` (occupants, plug power, the hot-water draw and the mains temperature)
and the living zone's thermostat setpoints (the unit forced on at full capacity or off, never
EnergyPlus's part-load control); the thermostat deadband, the anti-cycling timers and the
commands stay in pvcosim.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import pathlib
import tempfile

from pvcosim.houses import params as P

ZONE = "living_unit1"
ATTIC = "attic_unit1"

#: The Schedule:Constant objects pvcosim sets every minute (name: initial value, type limits).
ACTUATED = {
    "pvcosim_occupants": (0.0, "Any Number"),  # active occupants [persons]
    "pvcosim_plug_w": (0.0, "Any Number"),  # plug, lighting and appliance power [W]
    "pvcosim_dhw_frac": (0.0, "Any Number"),  # hot-water draw / peak use flow [-]
    "pvcosim_mains_c": (20.0, "Any Number"),  # cold-water temperature [C]
    "pvcosim_tank_sp_c": (47.0, "Any Number"),  # tank setpoint: on 80 C, off 10 C [C]
    "pvcosim_tank_amb_c": (22.0, "Any Number"),  # tank surroundings [C]
    "pvcosim_activity_w": (120.0, "Any Number"),  # metabolic rate per person [W]
    "pvcosim_sp_cool_c": (23.0, "Any Number"),  # the warm-up's cooling setpoint [C]
    "pvcosim_sp_heat_c": (20.0, "Any Number"),  # the warm-up's heating setpoint [C]
}
#: Peak hot-water use flow [m3/s] (60 L/min); the draw of a minute is a fraction of it.
DHW_PEAK_M3_S = 60.0 / 1000.0 / 60.0
#: People: total metabolic heat per person [W] and its sensible fraction, so that a person
#: releases the RC model's ``q_occ_w`` = 100 W sensible (ASHRAE Fundamentals ch. 18, seated
#: light work ~ 120 W total).
ACTIVITY_W = 120.0
#: Tank setpoints that force the element on (80 C) or off (10 C) every minute; measured on 25.2:
#: 4,500 W in every on-minute including the first (``../shared/data/energyplus/README.md``).
TANK_ON_C, TANK_OFF_C = 80.0, 10.0
#: Zone setpoints that force the heat pump on at full capacity or off (the same measurement:
#: part-load ratio 1.000 in every on-minute).
COOL_ON_C, COOL_OFF_C = 10.0, 45.0
HEAT_ON_C, HEAT_OFF_C = 40.0, 5.0

_TEMPLATE_HEAD = """
Version, 25.2;
SimulationControl, No, No, No, No, Yes, No, 1;
Timestep, 60;
ConvergenceLimits, 1, 20;
"""


def _pvcosim_objects() -> dict[str, dict]:
    """The epJSON objects pvcosim adds to the test house (filled per house)."""
    sched = {
        name: {"schedule_type_limits_name": "pvcosim_any", "hourly_value": value}
        for name, (value, _limits) in ACTUATED.items()
    }
    return {
        "ScheduleTypeLimits": {"pvcosim_any": {}},
        "Schedule:Constant": sched,
        "ZoneCapacitanceMultiplier:ResearchSpecial": {
            "pvcosim_zone_capacitance": {
                "zone_or_zonelist_name": ZONE,
                "temperature_capacity_multiplier": 1.0,
                "humidity_capacity_multiplier": 1.0,
                "carbon_dioxide_capacity_multiplier": 1.0,
            }
        },
        "ZoneInfiltration:DesignFlowRate": {
            "pvcosim_infiltration": {
                "zone_or_zonelist_or_space_or_spacelist_name": ZONE,
                "schedule_name": "always_avail",
                "design_flow_rate_calculation_method": "AirChanges/Hour",
                "air_changes_per_hour": 0.35,
                "constant_term_coefficient": 1.0,
                "temperature_term_coefficient": 0.0,
                "velocity_term_coefficient": 0.0,
                "velocity_squared_term_coefficient": 0.0,
            },
            "pvcosim_attic_vent": {
                "zone_or_zonelist_or_space_or_spacelist_name": ATTIC,
                "schedule_name": "always_avail",
                "design_flow_rate_calculation_method": "Flow/Zone",
                "design_flow_rate": 0.1,
                "constant_term_coefficient": 1.0,
                "temperature_term_coefficient": 0.0,
                "velocity_term_coefficient": 0.0,
                "velocity_squared_term_coefficient": 0.0,
            },
        },
        "ElectricEquipment": {
            "pvcosim_plug": {
                "zone_or_zonelist_or_space_or_spacelist_name": ZONE,
                "schedule_name": "pvcosim_plug_w",
                "design_level_calculation_method": "EquipmentLevel",
                "design_level": 1.0,
                "fraction_latent": 0.0,
                "fraction_radiant": 0.35,
                "fraction_lost": 0.3,
                "end_use_subcategory": "plug",
            }
        },
        "Site:GroundTemperature:FCfactorMethod": {},
        "Construction:FfactorGroundFloor": {
            # uninsulated slab, F = 0.73 Btu/(h ft F) (ASHRAE 90.1 App. A, as the RC model)
            "pvcosim_slab": {
                "f_factor": P.F_FACTOR_W_MK,
                "area": P.FOOTPRINT_M2,
                "perimeterexposed": P.PERIMETER_M,
            }
        },
        "WaterHeater:Mixed": {"pvcosim_tank": _tank_object()},
    }


def _tank_object() -> dict:
    """The 50-gal resistive tank pvcosim adds (:func:`house_epjson` sets its size, element and
    losses per house); its setpoint, surroundings, draw and mains temperature are schedules
    pvcosim sets every minute (:data:`ACTUATED`)."""
    return {
        "tank_volume": 0.1893,
        "setpoint_temperature_schedule_name": "pvcosim_tank_sp_c",
        "deadband_temperature_difference": 0.0,
        "maximum_temperature_limit": 82.0,
        "heater_control_type": "Cycle",
        "heater_maximum_capacity": 4500.0,
        "heater_fuel_type": "Electricity",
        "heater_thermal_efficiency": 1.0,
        "off_cycle_parasitic_fuel_consumption_rate": 0.0,
        "off_cycle_parasitic_fuel_type": "Electricity",
        "on_cycle_parasitic_fuel_consumption_rate": 0.0,
        "on_cycle_parasitic_fuel_type": "Electricity",
        "ambient_temperature_indicator": "Schedule",
        "ambient_temperature_schedule_name": "pvcosim_tank_amb_c",
        "off_cycle_loss_coefficient_to_ambient_temperature": 2.5,
        "on_cycle_loss_coefficient_to_ambient_temperature": 2.5,
        "peak_use_flow_rate": DHW_PEAK_M3_S,
        "use_flow_rate_fraction_schedule_name": "pvcosim_dhw_frac",
        "cold_water_supply_temperature_schedule_name": "pvcosim_mains_c",
        "use_side_effectiveness": 1.0,
        "source_side_effectiveness": 1.0,
        "end_use_subcategory": "dhw",
    }


def _cache_dir() -> pathlib.Path:
    root = os.environ.get("PVCOSIM_CACHE") or str(pathlib.Path.home() / ".cache" / "pvcosim")
    return pathlib.Path(root).expanduser() / "energyplus"


def template_idf() -> str:
    """The 25.2 IDF text of the trimmed test house and pvcosim's objects."""
    from pvcosim.houses.energyplus.idf import derive_idf, write_idf

    objs = derive_idf()
    for o in objs:
        if o[0] == "People":
            # the occupants pvcosim feeds, 100 W sensible each, half radiant (RC: int_rad_frac)
            o[3], o[4], o[5], o[8] = "pvcosim_occupants", "People", "1", "0.5"
            o[9], o[10] = str(100.0 / ACTIVITY_W), "pvcosim_activity_w"
    # the test house's own lights and appliance schedules go: pvcosim feeds one plug load
    objs = [o for o in objs if o[0] not in ("Lights", "ElectricEquipment")]
    return _TEMPLATE_HEAD + write_idf(objs)


def template() -> dict:
    """The epJSON of :func:`template_idf`, converted by EnergyPlus and cached (a copy)."""
    text = template_idf()
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = _cache_dir() / f"template-{digest}.epJSON"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(prefix="pvcosim-ep-") as tmp:
            idf = pathlib.Path(tmp) / "template.idf"
            idf.write_text(text)
            from pvcosim.houses.energyplus.runtime import energyplus_api

            api = energyplus_api()
            state = api.state_manager.new_state()
            api.runtime.set_console_output_status(state, False)
            rc = api.runtime.run_energyplus(state, ["--convert-only", "-d", tmp, str(idf)])
            api.state_manager.delete_state(state)
            out = pathlib.Path(tmp) / "template.epJSON"
            if rc != 0 or not out.is_file():
                err = (pathlib.Path(tmp) / "eplusout.err").read_text(errors="replace")
                raise RuntimeError(f"EnergyPlus could not convert the dwelling template:\n{err}")
            fd, part = tempfile.mkstemp(dir=path.parent, prefix=".template-")
            with os.fdopen(fd, "w") as f:
                f.write(out.read_text())
            os.replace(part, path)
    doc = json.loads(path.read_text())
    for cls, objs in _pvcosim_objects().items():
        doc.setdefault(cls, {}).update(objs)
    return doc


def _only(doc: dict, cls: str) -> dict:
    objs = doc[cls]
    if len(objs) != 1:
        raise KeyError(f"{cls}: {len(objs)} objects, expected one")
    return next(iter(objs.values()))


def _film_r(construction: str) -> float:
    """Inside + outside air films of the IECC assembly U-factor [m2 K/W] (ASHRAE
    Fundamentals ch. 26, as in :mod:`pvcosim.houses.params`)."""
    if construction == "wall":
        return P.R_SI_WALL + P.R_SE
    return 2.0 * P.R_SI_CEIL


def _layers_r(doc: dict, construction: str, skip: str) -> float:
    """Thermal resistance of a construction's layers other than ``skip`` [m2 K/W]."""
    c = doc["Construction"][construction]
    r = 0.0
    for key in ["outside_layer"] + [f"layer_{i}" for i in range(2, 11)]:
        name = c.get(key)
        if name is None or name == skip:
            continue
        if name in doc.get("Material", {}):
            m = doc["Material"][name]
            r += m["thickness"] / m["conductivity"]
        elif name in doc.get("Material:NoMass", {}):
            r += doc["Material:NoMass"][name]["thermal_resistance"]
    return r


def _fit_layer(doc: dict, construction: str, layer: str, u_ip: float, kind: str) -> None:
    """Set ``layer``'s conductivity so that the construction's assembly U-factor (with the
    standard films) is the code's ``u_ip`` [Btu/(h ft2 F)]."""
    r_total = 1.0 / (u_ip * P.U_IP)
    r_layer = r_total - _film_r(kind) - _layers_r(doc, construction, layer)
    if r_layer <= 0:
        raise ValueError(f"{construction}: U {u_ip} is not reachable with its other layers")
    m = doc["Material"][layer]
    m["conductivity"] = m["thickness"] / r_layer


def house_epjson(base: dict, p: dict[str, float], run: dict) -> dict:
    """The epJSON input of one house.

    Parameters
    ----------
    base : dict
        :func:`template` (not modified).
    p : dict[str, float]
        The house's row of :func:`pvcosim.houses.params.house_parameters` (``iecc_vintage``,
        ``cap_cool_rated_kw``, ``cop_cool_rated``, ``cap_heat_rated_kw``, ``cop_heat_rated``,
        ``p_fan_kw``, ``shr_rated``, ``p_aux_kw``, ``t_aux_on_c``, ``ua_tank_w_k``,
        ``v_tank_l``, ``p_dhw_elem_kw``, ``t_tank_amb_c``, ``t_tank_eco_c``,
        ``house_azimuth_deg``, ``c_zone_j_k``, ``ua_attic_vent_w_k``, ``plug_sensible_frac``,
        ``int_rad_frac``, ``t_tank_start_c``).
    run : dict
        ``location`` (name, latitude [deg], longitude [deg], time_zone [h], elevation [m]),
        ``begin`` and ``end`` ((month, day) of the run period, inclusive), ``t_ground_c``
        (12 monthly ground temperatures [C]), ``warmup_days`` (minimum), ``sp_cool_c`` and
        ``sp_heat_c`` (EnergyPlus's own thermostat during its warm-up days [C]).

    Returns
    -------
    dict
        A new epJSON document.

    Notes
    -----
    The zone's temperature capacitance multiplier (``ZoneCapacitanceMultiplier:ResearchSpecial``)
    is the RC model's eq (2) zone capacitance over the zone air's:

    .. math:: m = \\frac{C_{eq2}}{\\rho c_p V_{zone}}, \\qquad
              C_{eq2} = f\\,\\frac{SHR\\,Cap - P_{fan}}{8\\,TDB\\,N_{max}}

    References
    ----------
    .. [1] Paper sec 2.1.1, eq (2) (the capacitance multiplier randomised for Nmax 2.4-3.5).
    .. [2] EnergyPlus 25.2 Input Output Reference: ZoneCapacitanceMultiplier:ResearchSpecial,
       WaterHeater:Mixed, Construction:FfactorGroundFloor, ZoneAirBalance:OutdoorAir.
    """
    doc = copy.deepcopy(base)
    _set_site_and_period(doc, p, run)
    _set_envelope(doc, p)
    _set_heat_pump(doc, p)
    _set_gains(doc, p)
    _set_tank_and_thermostat(doc, p, run)
    # paper eq (2) capacitance as the zone air's temperature capacity multiplier
    doc["ZoneCapacitanceMultiplier:ResearchSpecial"]["pvcosim_zone_capacitance"][
        "temperature_capacity_multiplier"
    ] = capacity_multiplier(float(p["c_zone_j_k"]), doc)
    return doc


def _set_site_and_period(doc: dict, p: dict[str, float], run: dict) -> None:
    """The location, the run period, the orientation, the warm-up and the ground."""
    loc = run["location"]
    doc["Site:Location"] = {
        loc["name"]: {
            "latitude": loc["latitude"], "longitude": loc["longitude"],
            "time_zone": loc["time_zone"], "elevation": loc["elevation"],
        }
    }  # fmt: skip
    (bm, bd), (em, ed) = run["begin"], run["end"]
    doc["RunPeriod"] = {
        "pvcosim": {
            "begin_month": bm, "begin_day_of_month": bd, "end_month": em,
            "end_day_of_month": ed, "use_weather_file_daylight_saving_period": "No",
            "use_weather_file_holidays_and_special_days": "No",
            "use_weather_file_rain_indicators": "No", "use_weather_file_snow_indicators": "No",
        }
    }  # fmt: skip
    b = _only(doc, "Building")
    b["north_axis"] = float(p["house_azimuth_deg"])
    b["minimum_number_of_warmup_days"] = int(run["warmup_days"])
    doc["Site:GroundTemperature:FCfactorMethod"] = {
        "Site:GroundTemperature:FCfactorMethod 1": {
            f"{m}_ground_temperature": float(t)
            for m, t in zip(_MONTHS, run["t_ground_c"], strict=True)
        }
    }


def _set_envelope(doc: dict, p: dict[str, float]) -> None:
    """The IECC edition's envelope, the slab, the air leakage and the ventilation."""
    u_ceil, u_wall, u_win, shgc, ach50, vent = P._VINTAGE_TABLE[int(p["iecc_vintage"])][:6]
    # envelope: the edition's assembly U-factors through the consolidated layers
    _fit_layer(doc, "Exterior Wall", "wall_consol_layer", u_wall, "wall")
    _fit_layer(doc, "Interior Ceiling", "ceil_consol_layer", u_ceil, "ceiling")
    glass = doc["WindowMaterial:SimpleGlazingSystem"]["Glass"]
    glass["u_factor"] = u_win * P.U_IP
    glass["solar_heat_gain_coefficient"] = shgc
    for s in doc["BuildingSurface:Detailed"].values():
        if (
            s["surface_type"] == "Floor"
            and s.get("zone_name") == ZONE
            and s["outside_boundary_condition"] in ("Ground", "GroundFCfactorMethod")
        ):
            s["outside_boundary_condition"] = "GroundFCfactorMethod"
            s["construction_name"] = "pvcosim_slab"
    # air leakage (ACH50 / 20, LBL's rule) and, 2012+, exhaust ventilation in quadrature
    inf = doc["ZoneInfiltration:DesignFlowRate"]
    inf["pvcosim_infiltration"]["air_changes_per_hour"] = ach50 / P.N_FACTOR
    inf["pvcosim_attic_vent"]["design_flow_rate"] = p["ua_attic_vent_w_k"] / P.RHO_CP_AIR
    ventilation = doc["ZoneVentilation:DesignFlowRate"]["Ventilation_unit1"]
    ventilation["design_flow_rate"] = P.VENT_CFM * P.CFM if vent else 0.0
    doc["ZoneAirBalance:OutdoorAir"] = {
        "pvcosim_air_balance": {
            "zone_name": ZONE, "air_balance_method": "Quadrature",
            "induced_outdoor_air_due_to_unbalanced_duct_leakage": 0.0,
            "induced_outdoor_air_schedule_name": "always_avail",
        }
    }  # fmt: skip


def _set_heat_pump(doc: dict, p: dict[str, float]) -> None:
    """The heat pump, its supplemental heater and fan at the house's rating."""
    # the heat pump at the house's rating (no autosizing)
    cap_c, cap_h = 1000.0 * p["cap_cool_rated_kw"], 1000.0 * p["cap_heat_rated_kw"]
    flow = float(p["coil_flow_m3_s"])  # the RC model's: params.CFM_PER_TON of the rated tons
    cool = _only(doc, "Coil:Cooling:DX:SingleSpeed")
    cool["gross_rated_total_cooling_capacity"] = cap_c
    cool["gross_rated_sensible_heat_ratio"] = float(p["shr_rated"])
    cool["gross_rated_cooling_cop"] = float(p["cop_cool_rated"])
    cool["rated_air_flow_rate"] = flow
    heat = _only(doc, "Coil:Heating:DX:SingleSpeed")
    heat["gross_rated_heating_capacity"] = cap_h
    heat["gross_rated_heating_cop"] = float(p["cop_heat_rated"])
    heat["rated_air_flow_rate"] = flow
    heat["crankcase_heater_capacity"] = 0.0  # the RC model has none
    _only(doc, "Coil:Heating:Electric")["nominal_capacity"] = 1000.0 * p["p_aux_kw"]
    fan = _only(doc, "Fan:OnOff")
    fan["maximum_flow_rate"] = flow
    # pressure rise giving the rated fan power at the rated flow: P = V dp / eta
    fan["pressure_rise"] = 1000.0 * p["p_fan_kw"] * fan["fan_total_efficiency"] / flow
    unit = _only(doc, "AirLoopHVAC:UnitaryHeatPump:AirToAir")
    unit["cooling_supply_air_flow_rate"] = flow
    unit["heating_supply_air_flow_rate"] = flow
    unit["maximum_outdoor_dry_bulb_temperature_for_supplemental_heater_operation"] = float(
        p["t_aux_on_c"]
    )
    _only(doc, "AirLoopHVAC")["design_supply_air_flow_rate"] = flow
    _only(doc, "AirTerminal:SingleDuct:ConstantVolume:NoReheat")["maximum_air_flow_rate"] = flow


def _set_gains(doc: dict, p: dict[str, float]) -> None:
    """The shares of the plug loads' and the occupants' heat."""
    # plug loads: radiant share and sensible share as the RC model
    plug = doc["ElectricEquipment"]["pvcosim_plug"]
    plug["fraction_radiant"] = float(p["int_rad_frac"]) * float(p["plug_sensible_frac"])
    plug["fraction_latent"] = 0.0
    plug["fraction_lost"] = 1.0 - float(p["plug_sensible_frac"])
    people = _only(doc, "People")
    people["fraction_radiant"] = float(p["int_rad_frac"])


def _set_tank_and_thermostat(doc: dict, p: dict[str, float], run: dict) -> None:
    """The resistive tank and the schedules of EnergyPlus's own thermostat (warm-up days)."""
    # the resistive tank
    tank = doc["WaterHeater:Mixed"]["pvcosim_tank"]
    tank["tank_volume"] = float(p["v_tank_l"]) / 1000.0
    tank["heater_maximum_capacity"] = 1000.0 * float(p["p_dhw_elem_kw"])
    tank["maximum_temperature_limit"] = float(p["t_tank_eco_c"])
    tank["off_cycle_loss_coefficient_to_ambient_temperature"] = float(p["ua_tank_w_k"])
    tank["on_cycle_loss_coefficient_to_ambient_temperature"] = float(p["ua_tank_w_k"])
    tank["peak_use_flow_rate"] = DHW_PEAK_M3_S
    tank["use_flow_rate_fraction_schedule_name"] = "pvcosim_dhw_frac"
    sched = doc["Schedule:Constant"]
    sched["pvcosim_tank_amb_c"]["hourly_value"] = float(p["t_tank_amb_c"])
    # EnergyPlus's own thermostat during its warm-up days: the run's setpoints
    sched["pvcosim_sp_cool_c"]["hourly_value"] = float(run["sp_cool_c"])
    sched["pvcosim_sp_heat_c"]["hourly_value"] = float(run["sp_heat_c"])
    dual = _only(doc, "ThermostatSetpoint:DualSetpoint")
    dual["cooling_setpoint_temperature_schedule_name"] = "pvcosim_sp_cool_c"
    dual["heating_setpoint_temperature_schedule_name"] = "pvcosim_sp_heat_c"
    doc["Schedule:Constant"]["pvcosim_tank_sp_c"]["hourly_value"] = float(p["t_tank_start_c"])


_MONTHS = (
    "january", "february", "march", "april", "may", "june", "july", "august", "september",
    "october", "november", "december",
)  # fmt: skip


def zone_volume_m3(doc: dict) -> float:
    """The living zone's air volume [m3]: floor area x height of its floor and ceiling."""
    floors, zs = [], []
    for s in doc["BuildingSurface:Detailed"].values():
        if s.get("zone_name") != ZONE:
            continue
        v = s["vertices"]
        zs += [q["vertex_z_coordinate"] for q in v]
        if s["surface_type"] == "Floor" and not s["outside_boundary_condition"] == "Adiabatic":
            x = [q["vertex_x_coordinate"] for q in v]
            y = [q["vertex_y_coordinate"] for q in v]
            floors.append(0.5 * abs(sum(x[i] * y[i - 1] - x[i - 1] * y[i] for i in range(len(v)))))
    return max(floors) * (max(zs) - min(zs))


def capacity_multiplier(c_zone_j_k: float, doc: dict) -> float:
    """:math:`m` of :func:`house_epjson`'s Notes for a zone capacitance [J/K]."""
    return c_zone_j_k / (P.RHO_CP_AIR * zone_volume_m3(doc))
