"""Independent reference for pvcosim's daily HVAC and water-heating electricity: NREL OCHRE.

OCHRE (NREL's residential end-use model, PyPI ``ochre-nrel``) is run on the *same* synthetic
Tucson weather day as pvcosim (``synthetic_tucson_day(seed=2019, date="2019-07-15")``) with the
sample HPXML houses that ship inside the OCHRE package, modified towards pvcosim's house
(air-source heat pump, 50-gal electric-resistance tank, 23 C / 73.4 F cooling setpoint,
47 C / 116.6 F tank setpoint, 3 occupants). The pvcosim side is read from a case-1 run.
See ``docs/calibration_reference.md`` for the results and their discussion.

How to run, from the checkout (two interpreters; nothing is downloaded except OCHRE from PyPI)::

    # once: OCHRE in its OWN venv (never in the project's .venv, never in pyproject)
    python3 -m venv out/ochre-venv && out/ochre-venv/bin/pip install ochre-nrel "pyarrow<21"
    # (ochre-nrel 0.9.2 pins numpy 1.26; pyarrow >= 21 needs numpy 2 and breaks `import ochre`)

    # everything (the pvcosim Case 1 run with the default warm-up: three pre-warm-up days of
    # the houses alone and one co-simulated day; weather files, pvcosim statistics, OCHRE
    # variants, JSON), ~3 min:
    out/ochre-venv/bin/python validation/ochre_reference.py all --port 7740

``all`` runs the ``case1``, ``weather`` and ``pvcosim`` steps with the pvcosim interpreter
(``$PVCOSIM_PYTHON``, default ``.venv/bin/python`` of the checkout) in a subprocess, and the
``ochre`` step in the current (OCHRE) interpreter. Steps can be run alone::

    .venv/bin/python validation/ochre_reference.py case1    # pvcosim run -> WORK/case1
    .venv/bin/python validation/ochre_reference.py weather
    .venv/bin/python validation/ochre_reference.py pvcosim  [--parquet RUN/house.parquet]
    out/ochre-venv/bin/python validation/ochre_reference.py ochre

Paths: ``--work`` (or ``$OCHRE_REF_WORK``; default ``out/ochre_ref`` in the checkout) holds the
weather files, the Case 1 run (``case1/``: deploy/scenarios/case1.toml as it is, with the
default ``houses.prewarm_days`` and ``run.warmup_min``, run with ``pvcosim run`` on ``--port``),
OCHRE's per-variant 1-minute results (CSV) and the modified HPXML files; ``--parquet`` (or
``$OCHRE_REF_PARQUET``) overrides the pvcosim run read by the ``pvcosim`` step. Outputs:
``validation/ochre_reference.json`` (numbers). Run time: ~10-20 s per OCHRE variant (4 days
at 1 min).

Weather file (``tucson_synthetic_2019.epw``): OCHRE reads EPW through pvlib and needs a full
8760-h year. Every day of July is the synthetic day (hourly means of the 1-minute series written
to EPW row h = hour [h-1, h), which OCHRE centres at h-0.5). The other months carry the clear-sky
irradiance of their own date (pvcosim's ``clearsky_tucson``) and the synthetic day's temperature
profile shifted to the Tucson monthly normal mean (NOAA 1991-2020 normals, recalled), so that
OCHRE's Burch-Christensen mains and its ground temperature see Tucson's annual mean (~21.7 C)
and monthly range (~19.4 C) as pvcosim does. Wind 3 m/s (not in the synthetic day; pvcosim has
no wind dependence). Sky infrared from the EnergyPlus (Clark-Allen) sky emissivity with the
opaque cover estimated from the hourly clear-sky index. A second weather file in OCHRE's own
CSV format holds the exact 1-minute series of the simulated window (variant ``*_1min``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DEFAULT_WORK = Path(os.environ.get("OCHRE_REF_WORK", str(REPO / "out" / "ochre_ref")))
JSON_OUT = HERE / "ochre_reference.json"

SEED = 2019
DATE = "2019-07-15"
LAT, LON, TZ, ELEV = 32.2297, -110.9553, -7.0, 786.0
YEAR = 2019
WIND_M_S = 3.0

# Tucson Intl AP (USW00023160) monthly mean temperature, NOAA 1991-2020 normals [F] (recalled;
# annual ~71.1 F, range 35.0 F: pvcosim's T_ANNUAL_MEAN_C = 21.6 C, T_MONTHLY_RANGE_C = 19.4 C).
TUCSON_MONTHLY_MEAN_F = [54.2, 57.4, 62.4, 68.9, 77.4, 86.8, 88.6, 87.4, 83.0, 72.4, 61.3, 53.6]

# simulated window: 3 warm-up days, then the target day (every July day carries the same weather)
SIM_START = "2019-07-12 00:00"
SIM_DAYS = 4
TARGET_DAY = "2019-07-15"

# pvcosim's house, for the table (docs/house_model.md)
PVCOSIM_FLOOR_FT2 = 2376.0

# ------------------------------------------------------------------------------------------------
# weather (pvcosim interpreter)
# ------------------------------------------------------------------------------------------------


def _sky_ir_w_m2(t_db_c, t_dp_c, opaque_tenths):
    """EnergyPlus horizontal infrared: Clark & Allen sky emissivity x sigma T_db^4."""
    import numpy as np

    n = np.asarray(opaque_tenths, dtype=float)
    eps = (0.787 + 0.764 * np.log((np.asarray(t_dp_c) + 273.15) / 273.0)) * (
        1.0 + 0.0224 * n - 0.0035 * n**2 + 0.00028 * n**3
    )
    return eps * 5.6697e-8 * (np.asarray(t_db_c) + 273.15) ** 4


def _dew_point_c(t_c, rh_pct):
    import numpy as np

    a, b = 17.62, 243.12  # Magnus (WMO No. 8)
    g = np.log(np.clip(rh_pct, 1e-3, 100.0) / 100.0) + a * t_c / (b + t_c)
    return b * g / (a - g)


def make_weather(work: Path) -> dict:
    """Write the EPW year and the 1-minute OCHRE CSV; return a summary dict."""
    import datetime as dt

    import numpy as np
    import pandas as pd

    from pvcosim.weather.sun import clearsky_tucson
    from pvcosim.weather.synthetic import synthetic_tucson_day
    from pvcosim.weather.temperatures import relative_humidity_pct

    work.mkdir(parents=True, exist_ok=True)
    w = synthetic_tucson_day(seed=SEED, date=DATE)
    m = len(w.t_out_c)
    assert m == 1440
    p_kpa = 101.325 * (1.0 - 2.25577e-5 * ELEV) ** 5.25588  # standard atmosphere at 786 m
    t_dp = _dew_point_c(w.t_out_c, w.rh_pct)

    # hourly means of the synthetic day [h-1, h)
    def hourly(a):
        return np.asarray(a).reshape(24, 60).mean(axis=1)

    day = {
        "t": hourly(w.t_out_c),
        "rh": hourly(w.rh_pct),
        "ghi": hourly(w.ghi_w_m2),
        "dni": hourly(w.dni_w_m2),
        "dhi": hourly(w.dhi_w_m2),
    }
    cs_day = clearsky_tucson(DATE, 1440)
    kc_h = np.where(
        hourly(cs_day["ghi_w_m2"]) > 50.0,
        day["ghi"] / np.maximum(hourly(cs_day["ghi_w_m2"]), 1.0),
        1.0,
    )
    opaque_day = np.clip(10.0 * (1.0 - kc_h) / 0.6, 0.0, 10.0)  # kc 0.4 under cumulus -> 10/10
    day["tdp"] = _dew_point_c(day["t"], day["rh"])
    t_day_mean_f = float(np.mean(w.t_out_c)) * 9 / 5 + 32

    # clear sky for the whole year at 1 min, hourly means
    cs = clearsky_tucson(f"{YEAR}-01-01", 525600)
    ghi_cs = cs["ghi_w_m2"].reshape(8760, 60).mean(axis=1)
    dni_cs = cs["dni_w_m2"].reshape(8760, 60).mean(axis=1)
    dhi_cs = cs["dhi_w_m2"].reshape(8760, 60).mean(axis=1)

    rows = []
    start = dt.date(YEAR, 1, 1)
    for d in range(365):
        date = start + dt.timedelta(days=d)
        sl = slice(24 * d, 24 * d + 24)
        if date.month == 7:
            t, rh, ghi, dni, dhi = day["t"], day["rh"], day["ghi"], day["dni"], day["dhi"]
            tdp, opaque = day["tdp"], opaque_day
        else:
            off_c = (TUCSON_MONTHLY_MEAN_F[date.month - 1] - t_day_mean_f) * 5 / 9
            t = day["t"] + off_c
            tdp_const = min(12.0, float(t.min()) - 2.0)
            rh = relative_humidity_pct(t, tdp_const)
            tdp = np.full(24, tdp_const)
            ghi, dni, dhi = ghi_cs[sl], dni_cs[sl], dhi_cs[sl]
            opaque = np.zeros(24)
        ir = _sky_ir_w_m2(t, tdp, opaque)
        for h in range(24):
            rows.append(
                (
                    YEAR,
                    date.month,
                    date.day,
                    h + 1,
                    60,
                    t[h],
                    tdp[h],
                    rh[h],
                    ir[h],
                    ghi[h],
                    dni[h],
                    dhi[h],
                    opaque[h],
                )
            )

    epw = work / "tucson_synthetic_2019.epw"
    with open(epw, "w", newline="\n") as f:
        f.write(
            f"LOCATION,Tucson synthetic (pvcosim seed {SEED}),AZ,USA,pvcosim-synthetic,"
            f"722740,{LAT},{LON},{TZ},{ELEV}\n"
        )
        f.write("DESIGN CONDITIONS,0\n")
        f.write("TYPICAL/EXTREME PERIODS,0\n")
        f.write("GROUND TEMPERATURES,0\n")
        f.write("HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0\n")
        f.write(
            f"COMMENTS 1,July = pvcosim synthetic_tucson_day(seed={SEED}, date={DATE}) hourly "
            "means; other months clear sky + shifted temperature profile\n"
        )
        f.write("COMMENTS 2,written by validation/ochre_reference.py\n")
        f.write("DATA PERIODS,1,1,Data,Tuesday,1/1,12/31\n")
        for yr, mo, dd, hh, mi, t, tdp, rh, ir, ghi, dni, dhi, opq in rows:
            fields = [
                yr,
                mo,
                dd,
                hh,
                mi,
                "?9?9?9?9E0?9?9?9?9?9?9?9?9?9?9?9?9?9?9?9*9*9?9?9?9",
                f"{t:.1f}",
                f"{tdp:.1f}",
                f"{rh:.0f}",
                f"{p_kpa * 1000:.0f}",
                9999,
                9999,
                f"{ir:.0f}",
                f"{ghi:.0f}",
                f"{dni:.0f}",
                f"{dhi:.0f}",
                999999,
                999999,
                999999,
                9999,
                180,
                f"{WIND_M_S:.1f}",
                f"{opq:.0f}",
                f"{opq:.0f}",
                9999,
                99999,
                9,
                999999999,
                999,
                0.999,
                999,
                99,
                0.2,
                0,
                0,
            ]
            f.write(",".join(str(x) for x in fields) + "\n")

    # exact 1-minute window for OCHRE's own CSV weather format (weather_metadata path)
    t0 = pd.Timestamp(SIM_START) - pd.Timedelta(days=1)  # one spare day before the start
    n_days = SIM_DAYS + 2
    idx = pd.date_range(t0, periods=1440 * n_days, freq="1min")
    # sky IR at 1 min with the hourly opaque-cover estimate
    opq_min = np.repeat(opaque_day, 60)
    ir_min = _sky_ir_w_m2(w.t_out_c, t_dp, opq_min)
    sky_t = (ir_min / 5.6697e-8) ** 0.25 - 273.15
    one = pd.DataFrame(
        {
            "temp_air": w.t_out_c,
            "relative_humidity": w.rh_pct / 100.0,
            "pressure": p_kpa,
            "ghi": w.ghi_w_m2,
            "dni": w.dni_w_m2,
            "dhi": w.dhi_w_m2,
            "wind_speed": WIND_M_S,
            "sky_temperature": sky_t,
        }
    )
    csv = pd.concat([one] * n_days, ignore_index=True)
    csv.index = idx
    csv.index.name = "Time"
    csv_path = work / "tucson_synthetic_1min.csv"
    csv.to_csv(csv_path)

    summary = {
        "epw": str(epw),
        "csv_1min": str(csv_path),
        "source": w.source,
        "t_out_c_min": float(w.t_out_c.min()),
        "t_out_c_max": float(w.t_out_c.max()),
        "t_out_c_mean": float(w.t_out_c.mean()),
        "ghi_kwh_m2_day": float(w.ghi_w_m2.sum() / 60000.0),
        "t_mains_c_pvcosim": float(w.t_mains_c[0]),
        "pressure_kpa": p_kpa,
        "wind_m_s": WIND_M_S,
    }
    (work / "weather_summary.json").write_text(json.dumps(summary, indent=2))
    return summary


# ------------------------------------------------------------------------------------------------
# pvcosim side (pvcosim interpreter)
# ------------------------------------------------------------------------------------------------


def pvcosim_stats(parquet: Path, work: Path) -> dict:
    import numpy as np
    import pandas as pd

    from pvcosim.houses.params import house_parameters, vintage_of

    df = pd.read_parquet(
        parquet,
        columns=["minute", "house", "p_kw", "p_hvac_kw", "p_dhw_kw", "t_zone_c", "t_tank_c"],
    )
    n_min = int(df["minute"].nunique())
    e = df.groupby("house")[["p_hvac_kw", "p_dhw_kw", "p_kw"]].sum() / 60.0
    e.columns = ["hvac_kwh", "dhw_kwh", "total_kwh"]
    ids = e.index.to_numpy()
    e["vintage"] = vintage_of(ids)
    try:
        prm = house_parameters(SEED, ids)
        e["cap_cool_tons"] = np.asarray(prm["cap_cool_rated_kw"]) / 3.517
    except Exception:  # noqa: BLE001 - only for the table
        pass

    def stats(s):
        return {
            "mean": float(s.mean()),
            "min": float(s.min()),
            "max": float(s.max()),
            "sd": float(s.std()),
        }

    manifest = Path(parquet).parent / "manifest.json"
    run_info = {}
    if manifest.exists():
        m = json.loads(manifest.read_text())
        h = m.get("scenario", {}).get("houses", {})
        run_info = {
            "warmup_min": m.get("scenario", {}).get("run", {}).get("warmup_min"),
            "prewarm_days": h.get("prewarm_days"),
            "started_utc": m.get("started_utc"),
            "weather_source": m.get("weather_source"),
            **{
                k: h.get(k)
                for k in (
                    "hvac_setpoint_c",
                    "dhw_setpoint_c",
                    "deadband_c",
                    "dhw_deadband_c",
                    "min_on_min",
                    "min_off_min",
                )
            },
        }
    try:
        run_info["git_head_when_summarised"] = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        ).stdout.strip()
    except OSError:
        pass
    out = {
        "source": str(parquet),
        "run": run_info,
        "minutes": n_min,
        "n_houses": int(len(e)),
        "floor_area_ft2": PVCOSIM_FLOOR_FT2,
        "hvac_kwh_day": stats(e["hvac_kwh"]),
        "dhw_kwh_day": stats(e["dhw_kwh"]),
        "total_kwh_day": stats(e["total_kwh"]),
        "by_vintage": {},
    }
    for v, g in e.groupby("vintage"):
        row = {
            "n": int(len(g)),
            "hvac_kwh_day": stats(g["hvac_kwh"]),
            "dhw_kwh_day": stats(g["dhw_kwh"]),
        }
        if "cap_cool_tons" in g:
            row["cap_cool_tons"] = float(g["cap_cool_tons"].mean())
        out["by_vintage"][str(v)] = row
    # community-mean hourly profile [kW per house]
    df["hour"] = df["minute"] // 60
    prof = df.groupby("hour")[["p_hvac_kw", "p_dhw_kw"]].mean() * 1.0  # mean over houses, min
    prof = prof / 1.0
    out["hourly_mean_kw_per_house"] = {
        "hvac": [round(float(x), 3) for x in prof["p_hvac_kw"]],
        "dhw": [round(float(x), 3) for x in prof["p_dhw_kw"]],
    }
    out["zone_temp_c_mean"] = float(df["t_zone_c"].mean())
    out["tank_temp_c_start_end_mean"] = [
        float(df.loc[df["minute"] == df["minute"].min(), "t_tank_c"].mean()),
        float(df.loc[df["minute"] == df["minute"].max(), "t_tank_c"].mean()),
    ]
    # households of 3 persons (the OCHRE runs use 3 occupants)
    from pvcosim.houses.occupancy import household_size

    e["n_persons"] = [household_size(SEED, int(i)) for i in ids]
    out["by_household_size"] = {
        str(n): {
            "n": int(len(g)),
            "hvac_kwh_day": stats(g["hvac_kwh"]),
            "dhw_kwh_day": stats(g["dhw_kwh"]),
        }
        for n, g in e.groupby("n_persons")
    }

    # sensible heat budget of the conditioned space per path and the sensible cooling the heat
    # pumps removed, from the same houses stepped in-process (validation/house_lag.py budget;
    # Case 1 has no controller, so these are the run's houses)
    sys.path.insert(0, str(HERE))
    from house_lag import budget

    # the run's own warm-up (default scenario values when the run's manifest is missing)
    kw = {
        k: int(run_info[k]) for k in ("warmup_min", "prewarm_days") if run_info.get(k) is not None
    }
    b = budget(SEED, **kw)
    out["sensible_budget_kwh_th_day"] = b["kwh_th_per_house_day"]
    out["sensible_budget_note"] = (
        "heat into the conditioned nodes per path and sensible heat removed by the heat pumps, "
        "kWh_th per house and day (validation/house_lag.py budget, in-process, same houses)"
    )
    (work / "pvcosim_stats.json").write_text(json.dumps(out, indent=2))
    return out


# ------------------------------------------------------------------------------------------------
# OCHRE side (OCHRE interpreter)
# ------------------------------------------------------------------------------------------------

F = lambda c: c * 9.0 / 5.0 + 32.0  # noqa: E731
COOL_SP_F = F(23.0)  # 73.4 F
HEAT_SP_F = 60.0  # heating never needed in July; keeps OCHRE's >=1 C separation
WH_SP_F = F(47.0)  # 116.6 F
N_OCC = 3.0
# electric-resistance 50-gal tank as in OCHRE's BEopt sample (UEF 0.92, FHR 60), 4.5 kW element
ERWH = {
    "FuelType": "electricity",
    "WaterHeaterType": "storage water heater",
    "TankVolume": 50.0,
    "HeatingCapacity": 4500.0 * 3.412142,  # Btu/h
    "UniformEnergyFactor": 0.92,
    "FirstHourRating": 60.0,
    "RecoveryEfficiency": 0.98,
    "HotWaterTemperature": WH_SP_F,
}


def _ochre_pkg_inputs() -> Path:
    import ochre

    return Path(ochre.__file__).resolve().parent / "defaults" / "Input Files"


def _edit_hpxml(src: Path, dst: Path, variant: dict) -> dict:
    """Copy a sample HPXML with edits (setpoints, occupants, water heater, envelope, HP)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(src)
    root = tree.getroot()
    ns = {"h": root.tag[1:].split("}")[0]}  # the sample's HPXML namespace (2023/09 in 0.9.2)
    ET.register_namespace("", ns["h"])
    q = lambda path: root.findall(path, ns)  # noqa: E731
    edits = {}
    for path in (".//h:BuildingOccupancy", ".//h:HVACControl", ".//h:WaterHeatingSystem"):
        if not q(path):
            raise RuntimeError(f"{src.name}: no {path} (HPXML namespace {ns['h']})")

    def sub(parent, tag):
        el = parent.find(f"h:{tag}", ns)
        if el is None:
            el = ET.SubElement(parent, f"{{{ns['h']}}}{tag}")
        return el

    # occupants
    for occ in q(".//h:BuildingOccupancy"):
        sub(occ, "NumberofResidents").text = f"{N_OCC:.1f}"
    edits["NumberofResidents"] = N_OCC

    # thermostat: constant setpoints
    for ctl in q(".//h:HVACControl"):
        ext = ctl.find("h:extension", ns)
        for tag in ("SetpointTempHeatingSeason", "SetpointTempCoolingSeason"):
            el = ctl.find(f"h:{tag}", ns)
            if el is not None:
                ctl.remove(el)
        if ext is not None:
            for kind, val in (("Heating", HEAT_SP_F), ("Cooling", COOL_SP_F)):
                for day in ("Weekday", "Weekend"):
                    el = ext.find(f"h:{day}SetpointTemps{kind}Season", ns)
                    if el is None:
                        el = ET.SubElement(ext, f"{{{ns['h']}}}{day}SetpointTemps{kind}Season")
                    el.text = ", ".join([f"{val:.1f}"] * 24)
    edits["cooling_setpoint_F"] = COOL_SP_F
    edits["heating_setpoint_F"] = HEAT_SP_F

    # water heater -> electric resistance storage tank
    for wh in q(".//h:WaterHeatingSystem"):
        for tag in (
            "UniformEnergyFactor",
            "EnergyFactor",
            "HPWHOperatingMode",
            "HeatingCapacity",
            "FirstHourRating",
            "RecoveryEfficiency",
        ):
            el = wh.find(f"h:{tag}", ns)
            if el is not None:
                wh.remove(el)
        order = [
            "FuelType",
            "WaterHeaterType",
            "TankVolume",
            "HeatingCapacity",
            "UniformEnergyFactor",
            "FirstHourRating",
            "RecoveryEfficiency",
            "HotWaterTemperature",
        ]
        for tag in order:
            sub(wh, tag).text = str(ERWH[tag])
        if variant.get("wh_location"):
            sub(wh, "Location").text = variant["wh_location"]
    edits["water_heater"] = dict(ERWH)
    if variant.get("wh_location"):
        edits["water_heater"]["Location"] = variant["wh_location"]

    # envelope edits (windows, airtightness)
    if "window_u" in variant or "window_shgc" in variant:
        for win in q(".//h:Enclosure/h:Windows/h:Window"):
            if "window_u" in variant:
                sub(win, "UFactor").text = str(variant["window_u"])
            if "window_shgc" in variant:
                sub(win, "SHGC").text = str(variant["window_shgc"])
        edits["window_u"] = variant.get("window_u")
        edits["window_shgc"] = variant.get("window_shgc")
    if "window_area_factor" in variant:
        for win in q(".//h:Enclosure/h:Windows/h:Window"):
            a = win.find("h:Area", ns)
            a.text = f"{float(a.text) * variant['window_area_factor']:.2f}"
        edits["window_area_factor"] = variant["window_area_factor"]
    if "ach50" in variant:
        for al in q(".//h:AirInfiltrationMeasurement/h:BuildingAirLeakage/h:AirLeakage"):
            al.text = str(variant["ach50"])
        edits["ach50"] = variant["ach50"]
    # heat pump size / efficiency
    for hp in q(".//h:HeatPump"):
        if "cap_tons" in variant:
            cap = variant["cap_tons"] * 12000.0
            old = float(hp.find("h:CoolingCapacity", ns).text)
            for tag in ("CoolingCapacity", "HeatingCapacity"):
                hp.find(f"h:{tag}", ns).text = f"{cap:.0f}"
            ext = hp.find("h:extension", ns)
            for tag in ("CoolingAirflowCFM", "HeatingAirflowCFM"):
                el = ext.find(f"h:{tag}", ns) if ext is not None else None
                if el is not None:
                    el.text = f"{float(el.text) * cap / old:.0f}"
            edits["cap_tons"] = variant["cap_tons"]
        if "seer" in variant:
            hp.find("h:AnnualCoolingEfficiency/h:Value", ns).text = str(variant["seer"])
            edits["seer"] = variant["seer"]
    tree.write(dst, xml_declaration=True, encoding="utf-8")
    return edits


def _hpxml_summary(path: Path) -> dict:
    import xml.etree.ElementTree as ET

    r = ET.parse(path).getroot()
    ns = {"h": r.tag[1:].split("}")[0]}

    def txt(p):
        el = r.find(p, ns)
        return None if el is None else el.text

    wins = r.findall(".//h:Enclosure/h:Windows/h:Window", ns)
    return {
        "conditioned_floor_area_ft2": float(txt(".//h:ConditionedFloorArea")),
        "floors_above_grade": float(txt(".//h:NumberofConditionedFloorsAboveGrade")),
        "bedrooms": int(float(txt(".//h:NumberofBedrooms"))),
        "window_area_ft2": sum(float(w.find("h:Area", ns).text) for w in wins),
        "window_u": sorted({float(w.find("h:UFactor", ns).text) for w in wins}),
        "window_shgc": sorted({float(w.find("h:SHGC", ns).text) for w in wins}),
        "ach50": float(txt(".//h:AirInfiltrationMeasurement/h:BuildingAirLeakage/h:AirLeakage")),
        "hp_cooling_capacity_btuh": float(txt(".//h:HeatPump/h:CoolingCapacity")),
        "hp_seer": float(txt(".//h:HeatPump/h:AnnualCoolingEfficiency/h:Value")),
        "hp_shr": float(txt(".//h:HeatPump/h:CoolingSensibleHeatFraction") or "nan"),
        "duct_locations": sorted({d.text for d in r.findall(".//h:Ducts/h:DuctLocation", ns)}),
        "foundation_adjacent": sorted(
            {e.text for e in r.findall(".//h:Slab/h:InteriorAdjacentTo", ns)}
        ),
        "water_heater_location": txt(".//h:WaterHeatingSystem/h:Location"),
    }


# ResStock sample: 1,698 ft2 two-storey, 2000 vintage (Denver), single-stage air-to-air HP SEER 16
# / 2.6 t, vented crawlspace with ducts in it, U-0.76/SHGC-0.67 windows, 10.5 ACH50; its HPWH
# replaced by a 50-gal electric-resistance tank.
_RESSTOCK = {"hpxml": "bldg0112631-up11.xml", "schedule": "bldg0112631_schedule.csv"}
# ... with the windows, airtightness and HP of pvcosim's 2012-2018 houses (IECC CZ2)
_IECC2012 = {**_RESSTOCK, "window_u": 0.40, "window_shgc": 0.25, "ach50": 5.0, "seer": 13.0}

# sample HPXML + schedule; variants = edits on top of the common ones above
VARIANTS = {
    "resstock_default": _RESSTOCK,
    "resstock_iecc2012": _IECC2012,
    # ... with pvcosim's per-area HP size (4 t / 2376 ft2 -> 2.86 t for 1698 ft2; rounded 3 t)
    "resstock_iecc2012_3t": {**_IECC2012, "cap_tons": 3.0},
    # ... and pvcosim's window-to-floor ratio, 15 % (166.4 ft2 -> 254.7 ft2)
    "resstock_iecc2012_3t_wfa15": {
        **_IECC2012,
        "cap_tons": 3.0,
        "window_area_factor": 0.15 * 1698.0 / 166.4,
    },
    # same house as resstock_default, on the exact 1-minute weather (OCHRE CSV format)
    "resstock_default_1min": {**_RESSTOCK, "weather": "1min"},
    # BEopt sample: 1,200 ft2 one-storey on slab, R-13 walls, R-30 ceiling, U-0.37/SHGC-0.30
    # windows, 5 ACH50, attic ducts, HP SEER 15.05 (5.9 t, BEopt autosized), ERWH 50 gal in the
    # living space (already electric resistance, UEF 0.92)
    "beopt_default": {"hpxml": "BEopt_example.xml", "schedule": "BEopt_example_schedule.csv"},
}


def run_ochre_variant(name: str, spec: dict, work: Path, weather: dict) -> dict:
    import datetime as dt

    import pandas as pd
    from ochre import Dwelling

    inp = _ochre_pkg_inputs()
    vdir = work / name
    vdir.mkdir(parents=True, exist_ok=True)
    hpxml = vdir / f"{name}.xml"
    edits = _edit_hpxml(inp / spec["hpxml"], hpxml, spec)

    start = pd.Timestamp(SIM_START).to_pydatetime()
    args = dict(
        name=name,
        start_time=start,
        time_res=dt.timedelta(minutes=1),
        duration=dt.timedelta(days=SIM_DAYS),
        hpxml_file=str(hpxml),
        hpxml_schedule_file=str(inp / spec["schedule"]),
        output_path=str(vdir),
        verbosity=7,  # 7: envelope gains, mains and ground temperatures in the results
        seed=SEED,
    )
    if spec.get("weather") == "1min":
        # exact 1-minute series; mains and ground from the EPW run (OCHRE computes those only
        # from annual files)
        ref = json.loads((work / "ochre_epw_boundary.json").read_text())
        args.update(
            weather_file=weather["csv_1min"],
            weather_metadata={
                "latitude": LAT,
                "longitude": LON,
                "timezone": int(TZ),
                "altitude": ELEV,
            },
            **{"Mains Temperature (C)": ref["mains_c"], "Ground Temperature (C)": ref["ground_c"]},
        )
    else:
        args.update(weather_file=weather["epw"])

    t0 = time.time()
    dwelling = Dwelling(**args)
    df, metrics, hourly = dwelling.simulate()
    wall = time.time() - t0

    day = df.loc[TARGET_DAY]
    assert len(day) == 1440, len(day)

    def col(c):
        return day[c] if c in day else pd.Series(0.0, index=day.index)

    p_hvac = col("HVAC Cooling Electric Power (kW)") + col("HVAC Heating Electric Power (kW)")
    p_dhw = col("Water Heating Electric Power (kW)")
    p_tot = col("Total Electric Power (kW)")
    t_in = col("Temperature - Indoor (C)")
    res = {
        "hpxml_sample": spec["hpxml"],
        "schedule_sample": spec["schedule"],
        "weather": "1-minute CSV" if spec.get("weather") == "1min" else "hourly EPW",
        "edits": edits,
        "house": _hpxml_summary(hpxml),
        "wall_s": round(wall, 1),
        "hvac_kwh_day": float(p_hvac.sum() / 60.0),
        "hvac_cooling_kwh_day": float(col("HVAC Cooling Electric Power (kW)").sum() / 60.0),
        "hvac_heating_kwh_day": float(col("HVAC Heating Electric Power (kW)").sum() / 60.0),
        "dhw_kwh_day": float(p_dhw.sum() / 60.0),
        "total_kwh_day": float(p_tot.sum() / 60.0),
        "cooling_delivered_kwh_th_day": float(
            col("HVAC Cooling Delivered (W)").abs().sum() / 60000.0
        ),
        "cooling_latent_kwh_th_day": float(
            col("HVAC Cooling Latent Gains (W)").abs().sum() / 60000.0
        ),
        "cooling_duct_losses_kwh_th_day": float(
            col("HVAC Cooling Duct Losses (W)").sum() / 60000.0
        ),
        "cooling_fan_kwh_day": float(col("HVAC Cooling Fan Power (kW)").sum() / 60.0),
        "indoor_gains_kwh_th_day": {
            c.replace(" - Indoor", "").replace(" (W)", ""): round(float(day[c].sum() / 60000.0), 2)
            for c in (
                "Window Transmitted Solar Gain (W)",
                "Internal Heat Gain - Indoor (W)",
                "Occupancy Heat Gain - Indoor (W)",
                "Infiltration Heat Gain - Indoor (W)",
                "Forced Ventilation Heat Gain - Indoor (W)",
                "Wall Heat Gain - Indoor (W)",
                "Roof Heat Gain - Indoor (W)",
                "Floor Heat Gain - Indoor (W)",
                "Window Heat Gain - Indoor (W)",
                "Net Sensible Heat Gain - Indoor (W)",
            )
            if c in day
        },
        "unmet_cooling_c_h": float(col("Unmet HVAC Load (C)").clip(lower=0).sum() / 60.0),
        "hvac_runtime_frac": float((col("HVAC Cooling Electric Power (kW)") > 0.05).mean()),
        "indoor_temp_c": {
            "mean": float(t_in.mean()),
            "min": float(t_in.min()),
            "max": float(t_in.max()),
        },
        "hourly_kw": {
            "hvac": [round(float(x), 3) for x in p_hvac.groupby(p_hvac.index.hour).mean()],
            "dhw": [round(float(x), 3) for x in p_dhw.groupby(p_dhw.index.hour).mean()],
        },
    }
    for c, key in (
        ("Hot Water Delivered (L/min)", "hot_water_delivered_l_day"),
        ("Hot Water Unmet Demand (kW)", "hot_water_unmet_kwh_day"),
    ):
        if c in day:
            res[key] = float(day[c].sum() * (1.0 if "L/min" in c else 1 / 60.0))
    for c, key in (
        ("Hot Water Outlet Temperature (C)", "tank_outlet_temp_c_mean"),
        ("Hot Water Mains Temperature (C)", "mains_temp_c"),
        ("Temperature - Outdoor (C)", "outdoor_temp_c_mean"),
    ):
        if c in day:
            res[key] = float(day[c].mean())
    # daily per-ft2 scaling to pvcosim's 2376 ft2 (HVAC only; DHW does not scale with area)
    res["hvac_kwh_day_scaled_to_2376ft2"] = (
        res["hvac_kwh_day"] * PVCOSIM_FLOOR_FT2 / res["house"]["conditioned_floor_area_ft2"]
    )
    pd.DataFrame(
        {"p_hvac_kw": p_hvac, "p_dhw_kw": p_dhw, "p_total_kw": p_tot, "t_indoor_c": t_in}
    ).to_csv(vdir / f"{name}_target_day_1min.csv")
    # boundary values for the 1-minute variant
    b = {
        "mains_c": float(col("Hot Water Mains Temperature (C)").mean()),
        "ground_c": float(col("Temperature - Ground (C)").mean()),
    }
    res["boundary"] = b
    if spec.get("weather") != "1min":
        if name == "resstock_default":
            (work / "ochre_epw_boundary.json").write_text(json.dumps(b))
    return res


def run_ochre(work: Path, only: list[str] | None = None) -> dict:
    import ochre

    weather = json.loads((work / "weather_summary.json").read_text())
    out = {
        "ochre_version": getattr(ochre, "__version__", "?"),
        "sim_start": SIM_START,
        "sim_days": SIM_DAYS,
        "target_day": TARGET_DAY,
        "time_res_min": 1,
        "variants": {},
    }
    names = only or list(VARIANTS)
    # the EPW default must run first (its mains/ground feed the 1-minute variant)
    names = sorted(names, key=lambda n: 0 if n == "resstock_default" else 1)
    for name in names:
        print(f"--- OCHRE variant {name}", flush=True)
        out["variants"][name] = run_ochre_variant(name, VARIANTS[name], work, weather)
        v = out["variants"][name]
        print(
            f"    HVAC {v['hvac_kwh_day']:.2f} kWh/day, DHW {v['dhw_kwh_day']:.2f} kWh/day, "
            f"indoor {v['indoor_temp_c']}",
            flush=True,
        )
    (work / "ochre_results.json").write_text(json.dumps(out, indent=2))
    return out


# ------------------------------------------------------------------------------------------------
# published figures (recalled, not downloaded)
# ------------------------------------------------------------------------------------------------

PUBLISHED = {
    "note": "recalled from memory, NOT re-checked against the source documents in this session; "
    "orders of magnitude only",
    "eia_861_arizona_residential": {
        "what": "EIA-861 / Electric Power Monthly, Arizona residential: ~1,000-1,100 kWh per "
        "customer-month on the annual average, ~1,400-1,700 kWh in July-August",
        "july_kwh_per_day_whole_house": [45, 55],
    },
    "eia_recs_2020_arizona_cooling": {
        "what": "RECS 2020 (state estimates), Arizona: space cooling ~25-30 % of household "
        "electricity, ~3,000-4,000 kWh/yr; spread over a May-September season that is "
        "~20-30 kWh on a July day for the average (smaller, mixed-vintage) AZ home",
        "july_kwh_per_day_cooling": [20, 30],
    },
    "eia_recs_2020_electric_water_heating": {
        "what": "RECS 2020, electric storage water heating in hot climates: ~2,000-2,700 kWh/yr "
        "(5.5-7.5 kWh/day annual mean; lower in July with ~31 C mains)",
        "kwh_per_day_annual_mean": [5.5, 7.5],
    },
}


# ------------------------------------------------------------------------------------------------
# driver
# ------------------------------------------------------------------------------------------------


def run_case1(work: Path, port: int) -> Path:
    """Case 1 (deploy/scenarios/case1.toml, seed 2019, the default pre-warm-up and warm-up)
    into ``work/case1``."""
    scen = REPO / "deploy" / "scenarios" / "case1.toml"
    if f"seed = {SEED}" not in scen.read_text():
        raise RuntimeError(f"case1.toml is not seed {SEED}")
    out = work / "case1"
    exe = Path(sys.executable).with_name("pvcosim")
    cmd = [str(exe), "run", str(scen), "--out", str(out), "--quiet",
           "--router", f"tcp/127.0.0.1:{port}"]  # fmt: skip
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=str(REPO))
    return out / "house.parquet"


def _run_pvcosim_python(step: str, work: Path, parquet: Path, port: int) -> None:
    py = os.environ.get("PVCOSIM_PYTHON", str(REPO / ".venv" / "bin" / "python"))
    cmd = [py, str(Path(__file__).resolve()), step, "--work", str(work), "--parquet", str(parquet),
           "--port", str(port)]  # fmt: skip
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, cwd=str(REPO))


def _relative(obj):
    """Paths inside the checkout written relative to it (no machine paths in the JSON)."""
    if isinstance(obj, dict):
        return {k: _relative(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_relative(v) for v in obj]
    if isinstance(obj, str) and obj.startswith(str(REPO) + os.sep):
        return os.path.relpath(obj, REPO)
    return obj


def assemble(work: Path) -> dict:
    weather = json.loads((work / "weather_summary.json").read_text())
    pv = json.loads((work / "pvcosim_stats.json").read_text())
    oc = json.loads((work / "ochre_results.json").read_text())
    out = {
        "description": "Daily HVAC and water-heating electricity per house on the synthetic "
        f"Tucson day (seed {SEED}, {DATE}): pvcosim case 1 vs NREL OCHRE",
        "generated_by": "validation/ochre_reference.py all",
        "weather": weather,
        "pvcosim": pv,
        "ochre": oc,
        "published_reference": PUBLISHED,
    }
    JSON_OUT.write_text(json.dumps(_relative(out), indent=2) + "\n")
    print("wrote", JSON_OUT)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("step", choices=["case1", "weather", "pvcosim", "ochre", "assemble", "all"])
    ap.add_argument("--work", type=Path, default=DEFAULT_WORK,
                    help="work folder (default $OCHRE_REF_WORK or out/ochre_ref)")  # fmt: skip
    ap.add_argument("--parquet", type=Path, default=None,
                    help="house.parquet of the pvcosim run (default $OCHRE_REF_PARQUET or "
                         "WORK/case1/house.parquet)")  # fmt: skip
    ap.add_argument("--port", type=int, default=7740, help="Zenoh router port of the case1 run")
    ap.add_argument("--variants", nargs="*", default=None, help="OCHRE variants (default: all)")
    a = ap.parse_args(argv)
    a.work = a.work.resolve()
    a.work.mkdir(parents=True, exist_ok=True)
    env_parquet = os.environ.get("OCHRE_REF_PARQUET")
    default_parquet = Path(env_parquet) if env_parquet else a.work / "case1" / "house.parquet"
    parquet = a.parquet or default_parquet
    if a.step == "case1":
        run_case1(a.work, a.port)
    elif a.step == "weather":
        print(json.dumps(make_weather(a.work), indent=2))
    elif a.step == "pvcosim":
        s = pvcosim_stats(parquet, a.work)
        print(json.dumps({k: s[k] for k in ("hvac_kwh_day", "dhw_kwh_day")}, indent=2))
    elif a.step == "ochre":
        run_ochre(a.work, a.variants)
    elif a.step == "assemble":
        assemble(a.work)
    else:
        if a.parquet is None and not env_parquet and not parquet.exists():
            _run_pvcosim_python("case1", a.work, parquet, a.port)
        _run_pvcosim_python("weather", a.work, parquet, a.port)
        _run_pvcosim_python("pvcosim", a.work, parquet, a.port)
        run_ochre(a.work, a.variants)
        assemble(a.work)
    return 0


if __name__ == "__main__":
    sys.exit(main())
