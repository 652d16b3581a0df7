"""The test house of EnergyPlus, brought to EnergyPlus 25.2 and trimmed to what pvcosim couples.

Source: ``fmus/energyplus/SingleFamilyHouse_HP_Slab.v9.6.idf``, the EnergyPlus test file
``testfiles/SingleFamilyHouse_HP_Slab.idf`` (input version 9.6, as carried in NREL's Spawn
repository; BSD-style EnergyPlus licence beside it). Building SF_CZ8_HP_SLAB, derived from the
DOE/PNNL residential prototype: a two-storey living zone of 12.13 m x 9.10 m x 5.19 m
(220.8 m2, the prototype's 2,376 ft2) under a vented attic, slab on grade, a unitary air-to-air
heat pump (Coil:Cooling:DX:SingleSpeed, Coil:Heating:DX:SingleSpeed, Coil:Heating:Electric
supplemental heater, Fan:OnOff).

:func:`derive_idf` applies, in code (never by hand), the edits that make it run on
EnergyPlus 25.2 and fit pvcosim's coupling (measured in ``../shared/data/energyplus/README.md``):

- ``Version`` 25.2; the DX coils gain the blank "2023 rated fan power per volume flow" fields
  (and the heating coil the blank crankcase-heater curve field) added since 9.6; ``People``'s
  ``ZoneAveraged`` becomes ``EnclosureAveraged``;
- removed: the AirflowNetwork (80 % of the run time; replaced by the IECC air leakage as
  ``ZoneInfiltration:EffectiveLeakageArea``-free design-flow infiltration, set per house), the
  Slab preprocessor's ``GroundHeatTransfer:*`` objects (not in the engine wheels; the floor's
  boundary becomes ``Ground`` with monthly ground temperatures from the run's weather), the
  energy-recovery ventilator and its fans, the heat-pump water heater and the hot-water plant
  loop (replaced per house by a stand-alone ``WaterHeater:Mixed``, the paper's resistive
  tank), sizing periods, run period, site and output objects (written per house and run);
- the unit's and the fan's ``autosize`` values are set per house (no sizing run).
"""

from __future__ import annotations

import pathlib


def _source_idf() -> pathlib.Path:
    from pvcosim.resources import data_dir

    return data_dir("fmus") / "energyplus" / SOURCE_NAME


SOURCE_NAME = "SingleFamilyHouse_HP_Slab.v9.6.idf"

#: Object classes dropped whole (prefix match).
DROP_CLASSES = (
    "AirflowNetwork:", "GroundHeatTransfer:", "HeatExchanger:AirToAir:SensibleAndLatent",
    "ZoneHVAC:EnergyRecoveryVentilator", "Fan:ZoneExhaust", "WaterHeater:", "Coil:WaterHeating:",
    "PlantLoop", "PlantEquipmentList", "PlantEquipmentOperation", "Pump:", "Pipe:",
    "WaterUse:", "Connector:", "ConnectorList", "SetpointManager:Scheduled", "Sizing:Plant",
    "SizingPeriod:", "RunPeriod", "Site:Location", "Site:WaterMainsTemperature", "Output:",
    "OutputControl:", "Timestep", "SimulationControl", "Version", "OutdoorAir:NodeList",
    "OutdoorAir:Node", "Sizing:Zone", "Sizing:System", "DesignSpecification:OutdoorAir",
    "Exterior:Lights",
)  # fmt: skip
#: Named objects dropped (the hot-water plant's branches, the ERV's and HPWH's fans).
DROP_NAMED = {
    ("Fan:OnOff", "oasupplyfan_unit1"), ("Fan:OnOff", "oaexhaustfan_unit1"),
    ("Fan:OnOff", "heat pump water heater fan_unit1"),
}  # fmt: skip
_DHW_BRANCH_WORDS = ("mains", "dhw", "water")


def read_idf(text: str) -> list[list[str]]:
    """The objects of an IDF text as lists of fields (class first), comments removed."""
    body = "\n".join(line.split("!", 1)[0] for line in text.splitlines())
    return [[f.strip() for f in obj.split(",")] for obj in body.split(";") if obj.strip()]


def write_idf(objects: list[list[str]]) -> str:
    """IDF text of ``objects`` (one field a line)."""
    out = []
    for obj in objects:
        out.append(obj[0] + ",\n" + ",\n".join("    " + f for f in obj[1:]) + ";\n")
    return "\n".join(out)


def _dropped(obj: list[str]) -> bool:
    cls = obj[0]
    if any(cls.startswith(d) for d in DROP_CLASSES):
        return True
    name = obj[1].lower() if len(obj) > 1 else ""
    if (cls, name) in DROP_NAMED:
        return True
    if cls in ("Branch", "BranchList") and any(w in name for w in _DHW_BRANCH_WORDS):
        return True
    return False


def derive_idf(source: pathlib.Path | None = None) -> list[list[str]]:
    """The test house's objects edited for EnergyPlus 25.2 and pvcosim (see the module)."""
    source = _source_idf() if source is None else source
    objs = [o for o in read_idf(source.read_text()) if not _dropped(o)]
    out = []
    for o in objs:
        cls = o[0]
        if cls == "Coil:Cooling:DX:SingleSpeed":
            o = o[:8] + [""] + o[8:]  # 2023 rated evaporator fan power per volume flow rate
        elif cls == "Coil:Heating:DX:SingleSpeed":
            o = o[:7] + [""] + o[7:]  # 2023 rated supply fan power per volume flow rate
            o = o[:20] + [""] + o[20:]  # crankcase heater capacity f(T) curve, after 19
        elif cls == "People":
            o = ["EnclosureAveraged" if f.lower() == "zoneaveraged" else f for f in o]
        elif cls == "ZoneHVAC:EquipmentList":
            o = o[:5] + ["1", "1"]  # only the air distribution unit (HPWH, exhaust, ERV went)
        elif cls == "NodeList" and o[1].lower() == "zone inlet nodes_unit1":
            o = o[:3]
        elif cls == "NodeList" and o[1].lower() == "zone exhaust node_list_unit1":
            o = o[:2]  # filled below: the zone keeps no exhaust node
        elif cls == "BuildingSurface:Detailed" and o[6].lower().startswith("groundslab"):
            o = o[:6] + ["Ground", ""] + o[8:]  # outside boundary condition and its object
        out.append(o)
    # no exhaust node list: the equipment connections field goes blank
    out = [o for o in out if not (o[0] == "NodeList" and len(o) == 2)]
    for o in out:
        if o[0] == "ZoneHVAC:EquipmentConnections":
            o[4] = ""
    return out
