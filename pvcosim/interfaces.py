"""What every simulator consumes and produces, declared once (mosaik's ``META``).

Each kind of participant (:data:`SIMULATORS`) names the module that runs it as a process, the
topics it consumes (each with its producer kind and the scenarios in which it does) and the
topics it publishes; each topic of interface variables (:data:`TOPICS`) lists its fields
with their type, array length, unit and meaning. From this one table come the receivers'
message checks (:mod:`pvcosim.bus.schema`), the wiring of a run (:func:`inputs_of`, the
router's access rules in :mod:`pvcosim.bus.security`, the services the launcher starts) and
the table of docs/topics.md (:func:`topics_markdown`; ``python -m pvcosim.interfaces``
prints it, tests/test_interfaces.py keeps the committed page equal to it).

This module imports nothing of pvcosim: the bus, the plan and the services build on it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Field:
    """One field of a message.

    ``kind``: ``"float"``, ``"int"``, ``"bool"``, ``"str"``, ``"counts"`` (a map of names to
    integers), ``"values"`` (a map of at most 64 names of at most 40 characters to numbers, NaN
    allowed) or ``"list"``. ``length``: None for a scalar, else the array length the plan
    gives: ``"pool"`` (the sender's houses), ``"houses"`` (every house), ``"buses"`` (the
    feeder's) or ``"block"`` (the steps of a release block). ``nullable``: may be null.
    ``values``: the allowed values. ``unit`` and ``doc``: for people (docs/topics.md).
    ``recorded``: the recorder keeps it (a column of its table, in the order of the fields).
    ``constant``: the same at every step of a run; a sender sends it in its first message
    only (of the run, or after a resume), and its receivers keep it for the later ones
    (:meth:`pvcosim.bus.schema.InboundCheck.complete`). ``missing``: a float array may hold
    NaN for a value that does not exist (a phase a bus does not have); never infinity.
    """

    kind: str
    length: str | None = None
    nullable: bool = False
    values: tuple | None = None
    unit: str = ""
    doc: str = ""
    recorded: bool = True
    constant: bool = False
    missing: bool = False


def _fields(kind: str, length: str | None, unit: str, doc: str, *names: str) -> dict[str, Field]:
    return {n: Field(kind, length, unit=unit, doc=doc) for n in names}


@dataclass(frozen=True)
class Topic:
    """A topic of interface variables, ``data/<name>/<sender>``: its fields and, for
    people, when it is published (``published``) and a note on its receivers."""

    name: str
    fields: dict[str, Field]
    published: str
    note: str = ""


@dataclass(frozen=True)
class Input:
    """A topic a simulator consumes from the participants of a producer kind.

    ``when``: the scenarios in which it does (None: always), a function of the validated
    scenario; ``when_doc`` says the same for people.
    """

    topic: str
    producer: str
    when: Callable[[dict[str, Any]], bool] | None = None
    when_doc: str = ""


@dataclass(frozen=True)
class Simulator:
    """A kind of participant: the module that runs it, what it consumes and publishes."""

    kind: str
    module: str
    consumes: tuple[Input, ...] = ()
    produces: tuple[str, ...] = ()
    doc: str = ""
    subscribers_doc: dict[str, str] = field(default_factory=dict)


def strategy_of(scenario: dict[str, Any]) -> str:
    """The strategy a scenario runs: ``controller.strategy``, where ``"auto"`` (the default)
    is ``"priority"`` with ``controller.mode = "voltage_support"`` and ``"none"`` otherwise."""
    c = scenario["controller"]
    if c["mode"] == "none":
        return "none"
    return "priority" if c["strategy"] == "auto" else c["strategy"]


def _commands(scenario: dict[str, Any]) -> bool:
    # The strategy "none" never commands (every unit left to its thermostat, every house on
    # its own setpoint), which a pool takes the same as no commands message at all. Without
    # the input the pools do not wait for the controller of the step before: the chain
    # pools -> grid -> controller becomes a pipeline, with the same results.
    return strategy_of(scenario) != "none"


def _inverter_commands(scenario: dict[str, Any]) -> bool:
    # the strategy commands the PV inverters (controller.inverter_commands)
    return bool(scenario["controller"].get("inverter_commands")) and _commands(scenario)


def _flexibility_first(scenario: dict[str, Any]) -> bool:
    # the controller's report of the step before: whether its flexibility is exhausted (the
    # regulator lets it go first)
    svr = scenario["grid"]["svr"]
    return bool(svr["enabled"] and svr.get("coordination") == "flexibility_first")


def _pv_reads_voltage(scenario: dict[str, Any]) -> bool:
    # the inverter's mode acts on the local voltage: the modes named volt_* do
    # (pvcosim.weather.inverter.VOLTAGE_MODES), on the grid's voltages of the step before
    mode = scenario["pv"].get("inverter", {}).get("mode", "unity")
    return str(mode).startswith("volt_")


WEATHER_FIELDS = (
    "ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c",
    "sun_zenith_deg", "sun_azimuth_deg", "t_ground_c",
)  # fmt: skip

_WEATHER_DOC = {
    "ghi_w_m2": ("W/m2", "global horizontal irradiance"),
    "dni_w_m2": ("W/m2", "direct normal irradiance"),
    "dhi_w_m2": ("W/m2", "diffuse horizontal irradiance"),
    "t_out_c": ("C", "outdoor dry-bulb temperature"),
    "rh_pct": ("%", "outdoor relative humidity"),
    "t_mains_c": ("C", "water mains temperature"),
    "sun_zenith_deg": ("deg", "solar zenith angle (pvlib SPA at the middle of the step)"),
    "sun_azimuth_deg": ("deg", "solar azimuth, east of north"),
    "t_ground_c": ("C", "undisturbed ground at 2 m, from the EPW header by month"),
}

#: The weather of one step, as a receiver's model gets it.
WEATHER = {n: Field("float", unit=u, doc=d) for n, (u, d) in _WEATHER_DOC.items()}

#: The flexibility available and procured [kW, nominal powers] (also the recorder's columns).
FLEX_KW = (
    "flex_hvac_up_kw", "flex_hvac_down_kw", "flex_dhw_up_kw", "flex_dhw_down_kw",
    "used_hvac_up_kw", "used_hvac_down_kw", "used_dhw_up_kw", "used_dhw_down_kw",
)  # fmt: skip

_DURING = "during step k"

TOPICS: dict[str, Topic] = {
    "weather": Topic(
        "weather",
        {
            "steps": Field("int", doc="the block's length [steps]"),
            **{
                n: Field("float", "block", unit=u, doc=d + ", one value per step")
                for n, (u, d) in _WEATHER_DOC.items()
            },
        },
        published="once a release block (`schedule.block_min` minutes, default 10): `step` "
        "is the block's first step, `steps` its length",
        note="each receiver takes it as one message of floats per step",
    ),
    "houses": Topic(
        "houses",
        {
            "house": Field("int", "pool", recorded=False, doc="house id (1..N)"),
            "bus": Field("int", "pool", doc="the house's feeder bus"),
            "p_kw": Field("float", "pool", unit="kW", doc="house load " + _DURING),
            "q_kvar": Field("float", "pool", unit="kvar", doc="reactive house load " + _DURING),
            "p_hvac_kw": Field("float", "pool", unit="kW", doc="heat pump power " + _DURING),
            "p_dhw_kw": Field("float", "pool", unit="kW", doc="water heater power " + _DURING),
            "t_zone_c": Field("float", "pool", unit="C", doc="zone air at the end of step k"),
            "t_tank_c": Field("float", "pool", unit="C", doc="tank water at the end of step k"),
            "hvac_on": Field("bool", "pool", doc="heat pump status " + _DURING),
            "dhw_on": Field("bool", "pool", doc="water heater status " + _DURING),
            "hvac_setpoint_c": Field("float", "pool", unit="C", doc="thermostat setpoint"),
            "occupants": Field("float", "pool", doc="active occupants " + _DURING),
            "hvac_lockout_s": Field(
                "int",
                "pool",
                recorded=False,
                unit="s",
                doc="anti-cycling lock-out left after step k",
            ),
            "dhw_lockout_s": Field(
                "int",
                "pool",
                recorded=False,
                unit="s",
                doc="anti-cycling lock-out left after step k",
            ),
            "dhw_setpoint_c": Field(
                "float", "pool", recorded=False, unit="C", doc="water heater setpoint"
            ),
            "p_hvac_nom_kw": Field(
                "float", "pool", recorded=False, constant=True, unit="kW", doc="heat pump, nominal"
            ),
            "p_dhw_nom_kw": Field(
                "float",
                "pool",
                recorded=False,
                constant=True,
                unit="kW",
                doc="water heater, nominal",
            ),
            "hvac_mode": Field(
                "int", "pool", values=(-1, 1), recorded=False, doc="+1 cooling, -1 heating"
            ),
        },
        published="every step, stage 1",
    ),
    "pv": Topic(
        "pv",
        {
            "bus": Field("int", "buses", doc="feeder bus"),
            "p_pv_kw": Field(
                "float", "buses", unit="kW", doc="PV output (AC), generation positive"
            ),
            "q_pv_kvar": Field(
                "float",
                "buses",
                unit="kvar",
                doc="reactive power the PV inverters inject (negative: absorb; 0 at unity "
                "power factor, `pv.inverter.mode`)",
            ),
        },
        published="every step, stage 1",
    ),
    "grid": Topic(
        "grid",
        {
            "bus": Field("int", "buses", doc="feeder bus"),
            "v_pu": Field(
                "float",
                "buses",
                unit="p.u.",
                doc="voltage magnitude (three-phase feeders: the mean of the bus's phases)",
            ),
            **{
                f"v_{ph}_pu": Field(
                    "float",
                    "buses",
                    unit="p.u.",
                    missing=True,
                    doc=f"phase {ph} to neutral (NaN: no phase {ph}; balanced: v_pu)",
                )
                for ph in "abc"
            },  # fmt: skip
            "unbalance_pct": Field(
                "float",
                "buses",
                unit="%",
                missing=True,
                doc="voltage unbalance of a three-phase bus, NEMA (ANSI C84.1 Annex D); NaN "
                "where a bus has fewer phases, 0 on the balanced engine",
            ),  # fmt: skip
            "p_load_kw": Field("float", "buses", unit="kW", doc="scaled house load per bus"),
            "q_load_kvar": Field("float", "buses", unit="kvar", doc="scaled reactive load"),
            "p_pv_kw": Field("float", "buses", unit="kW", doc="PV as the power flow used it"),
            "q_pv_kvar": Field(
                "float", "buses", unit="kvar", doc="PV reactive power (injected) as it used it"
            ),
            "dv_dp_pu_per_kw": Field(
                "float",
                "buses",
                unit="p.u./kW",
                doc="change of the control bus voltage per kW of bus load, at the present "
                "operating point",
            ),
            "dv_dq_pu_per_kvar": Field("float", "buses", unit="p.u./kvar", doc="the same per kvar"),
            "tap": Field(
                "int",
                nullable=True,
                doc="SVR position -16..16, null without SVR (OpenDSS "
                "feeders: the first regulator's)",
            ),
            "taps": Field(
                "values",
                doc="an OpenDSS feeder's regulators: name to position (system "
                "table `tap_<name>`); empty on the pvcosim engine",
            ),
            "capacitors": Field(
                "values",
                doc="an OpenDSS feeder's capacitor banks: name to 1 (on) or 0 "
                "(system table `cap_<name>`); empty on the pvcosim engine",
            ),
            "tap_moves": Field("int", doc="tap steps this step (all regulators)"),
            "tap_backstop": Field(
                "int",
                doc="1: the tap moved although the controller still reported flexibility "
                "toward the voltage's side (`grid.svr.wait_max_s`)",
            ),
            "monitored_bus": Field("int", doc="the scenario's monitored bus"),
            "iterations": Field("int", doc="power flow iterations"),
            "lin_err_worst_bus": Field(
                "int", doc="LinDistFlow shadow mode: the bus of the largest error"
            ),
            "sens_bus": Field("int", doc="the controller's control bus"),
            "v_control_pu": Field("float", unit="p.u.", doc="voltage of the control bus"),
            "p_loss_kw": Field("float", unit="kW", doc="feeder losses"),
            "lin_err_max_pu": Field(
                "float", unit="p.u.", doc="LinDistFlow shadow mode: largest error over the buses"
            ),
            "lin_err_mean_pu": Field("float", unit="p.u.", doc="the same, mean"),
        },
        published="every step, stage 2",
    ),
    "flex": Topic(
        "flex",
        {
            **_fields("float", None, "kW", "available, nominal powers", *FLEX_KW[:4]),
            **_fields("float", None, "kW", "procured, nominal powers", *FLEX_KW[4:]),
            "hvac_setpoint_c": Field(
                "float",
                unit="C",
                doc="mean of the setpoints sent, or of the houses' own when none is sent",
            ),
            "groups": Field("counts", doc="unit counts per group"),
            "v_pred_pu": Field(
                "float",
                nullable=True,
                unit="p.u.",
                doc="the control voltage the strategy predicts (null: no prediction)",
            ),
            # what a regulator that lets the load flexibility go first waits for
            "exhausted": Field(
                "int",
                nullable=True,
                values=(-1, 0, 1),
                doc="-1: the strategy switches off every unit it may and still expects the "
                "voltage below its band, +1: the same for switching on above it, 0: neither; "
                "null: the strategy does not say",
            ),
            "refused": Field(
                "counts",
                doc="`hvac`, `dhw` commands dropped, `setpoint` setpoints clipped "
                "(pvcosim.control.enforce)",
            ),
            "record": Field(
                "values",
                doc="the strategy's recorded values, name to number, NaN allowed (system "
                "table `ctl_<name>`)",
            ),
        },
        published="every step, stage 3",
    ),
    "commands": Topic(
        "commands",
        {
            "house": Field("int", "houses", doc="every house once"),
            "hvac_cmd": Field("int", "houses", values=(-1, 0, 1), doc="+1 on, -1 off, 0 none"),
            "dhw_cmd": Field("int", "houses", values=(-1, 0, 1), doc="+1 on, -1 off, 0 none"),
            "hvac_setpoint_c": Field(
                "float",
                "houses",
                nullable=True,
                unit="C",
                doc="per house; null: no setpoint sent (the houses keep their own)",
            ),
        },
        published="stage 3, at the last step of each of the controller's periods only "
        "(`controller.period_s`: every step at 60-s steps); not sent where the strategy is "
        '`"none"`',
        note="applied at step k+1; a pool obeys a command only for a unit free of its "
        "lock-out and strictly inside its band, and clips setpoints to "
        "`houses.hvac_setpoint_min_c .. max_c`, whoever sent them",
    ),
    "inverters": Topic(
        "inverters",
        {
            "bus": Field("int", "buses", doc="feeder bus"),
            "p_cap_pu": Field(
                "float",
                "buses",
                unit="of rated P",
                missing=True,
                doc="cap on each bus's PV active power, a share of its rating (NaN: unchanged)",
            ),
            "volt_var_v_pu": Field(
                "list",
                nullable=True,
                unit="p.u.",
                doc="a new volt-var curve for every inverter: its voltages (null: unchanged)",
            ),
            "volt_var_q": Field(
                "list",
                nullable=True,
                unit="of the kVA rating",
                doc="its reactive powers, injection positive (null: unchanged)",
            ),
        },  # fmt: skip
        published="stage 3, with `commands`, where `controller.inverter_commands` is true",
        note="applied at step k+1 and kept until the next command that changes it",
    ),
}

SIMULATORS: dict[str, Simulator] = {
    "orchestrator": Simulator(
        "orchestrator",
        "pvcosim.services.orchestrator",
        produces=("weather",),
        doc="releases the steps and publishes the weather",
    ),
    "building_pool": Simulator(
        "building_pool",
        "pvcosim.services.building_pool",
        consumes=(
            Input("weather", "orchestrator"),
            Input("commands", "controller", _commands, 'not where the strategy is `"none"`'),
        ),
        produces=("houses",),
        doc="a set of houses",
    ),
    "pv": Simulator(
        "pv",
        "pvcosim.services.pv",
        consumes=(
            Input("weather", "orchestrator"),
            Input(
                "grid",
                "grid",
                _pv_reads_voltage,
                "where `pv.inverter.mode` is a volt-var or volt-watt mode: the voltages of "
                "step k-1 at step k",
            ),
            Input(
                "inverters",
                "controller",
                _inverter_commands,
                "where `controller.inverter_commands` is true: the settings the strategy "
                "sent at step k-1",
            ),
        ),
        produces=("pv",),
    ),
    "grid": Simulator(
        "grid",
        "pvcosim.services.grid",
        consumes=(
            Input("houses", "building_pool"),
            Input("pv", "pv"),
            Input(
                "flex",
                "controller",
                _flexibility_first,
                'where `grid.svr.coordination = "flexibility_first"` (Case 3: the report of '
                "step k-1 at step k)",
            ),
        ),
        produces=("grid",),
    ),
    "controller": Simulator(
        "controller",
        "pvcosim.services.controller",
        consumes=(
            Input("houses", "building_pool"),
            Input("grid", "grid"),
            Input("weather", "orchestrator"),
        ),
        produces=("flex", "commands", "inverters"),
    ),
    "recorder": Simulator(
        "recorder",
        "pvcosim.services.recorder",
        consumes=(
            Input("weather", "orchestrator"),
            Input("houses", "building_pool"),
            Input("pv", "pv"),
            Input("grid", "grid"),
            Input("flex", "controller"),
        ),
    ),
}

#: The constant fields of each topic (:attr:`Field.constant`): in a sender's first message only.
CONSTANT_FIELDS: dict[str, tuple[str, ...]] = {
    name: c
    for name, t in TOPICS.items()
    if (c := tuple(n for n, f in t.fields.items() if f.constant))
}

#: Python module that runs each kind as a process.
MODULES: dict[str, str] = {k: s.module for k, s in SIMULATORS.items()}

#: What every kind consumes in any scenario: ``(topic, producer kind)`` pairs.
INPUTS: dict[str, tuple[tuple[str, str], ...]] = {
    k: tuple((i.topic, i.producer) for i in s.consumes) for k, s in SIMULATORS.items() if s.consumes
}

#: What every kind publishes: ``data/<topic>/<its name>`` (besides ``ctl/report/<its name>``;
#: the orchestrator also ``ctl/tick``, ``ctl/stop`` and ``ctl/status``). The router's access
#: control lets each participant put on these keys only (pvcosim/bus/security.py).
OUTPUTS: dict[str, tuple[str, ...]] = {k: s.produces for k, s in SIMULATORS.items()}


def inputs_of(scenario: dict[str, Any], kind: str) -> tuple[tuple[str, str], ...]:
    """What a participant of ``kind`` consumes in ``scenario``: ``(topic, producer kind)``
    pairs, none for a kind that consumes nothing (the orchestrator) or is not declared.

    The inputs of :data:`SIMULATORS` whose condition holds: the controller's commands only
    where the strategy is not ``"none"`` (Cases 1 and 2: then the pools do not wait for the
    controller of the step before, and the chain pools -> grid -> controller becomes a
    pipeline with the same results), the controller's ``flex`` report for the grid only
    where the regulator lets the load flexibility go first
    (``grid.svr.coordination = "flexibility_first"``, Case 3), the grid's voltages for the PV
    only where its inverters act on them (``pv.inverter.mode`` volt-var or volt-watt).
    """
    sim = SIMULATORS.get(kind)
    if sim is None:
        return ()
    return tuple((i.topic, i.producer) for i in sim.consumes if i.when is None or i.when(scenario))


_LENGTHS = {
    "pool": "the pool's houses",
    "houses": "every house",
    "buses": "the feeder's buses",
    "block": "the block's steps",
}


def _type_text(f: Field) -> str:
    text = f.kind + (f" array ({_LENGTHS[f.length]})" if f.length else "")
    if f.values is not None:
        text += " of " + ", ".join(f"{v:+d}" if v else "0" for v in f.values)
    text += ", or null" if f.nullable else ""
    return text + (", in the sender's first message only" if f.constant else "")


def _consumers(topic: str) -> list[str]:
    out = []
    for s in SIMULATORS.values():
        for i in s.consumes:
            if i.topic == topic:
                out.append(f"{s.kind} ({i.when_doc})" if i.when_doc else s.kind)
    return out


def topics_markdown() -> str:
    """The interface variables of docs/topics.md, made from :data:`SIMULATORS` and
    :data:`TOPICS`: a section per topic with its publisher, its consumers and a table of its
    fields."""
    parts = []
    for topic in TOPICS.values():
        (producer,) = [s.kind for s in SIMULATORS.values() if topic.name in s.produces]
        sender = {"orchestrator": "orchestrator", "building_pool": "<pool>"}.get(
            producer, f"<{producer}>"
        )
        lines = [
            f"### `data/{topic.name}/{sender}`",
            "",
            f"Published by the {producer}, {topic.published}. Consumed by "
            f"{', '.join(_consumers(topic.name))}" + (f"; {topic.note}." if topic.note else "."),
            "",
            "| field | type | unit | meaning |",
            "| --- | --- | --- | --- |",
        ]
        for name, f in topic.fields.items():
            lines.append(f"| `{name}` | {_type_text(f)} | {f.unit or '-'} | {f.doc} |")
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)


if __name__ == "__main__":
    print(topics_markdown(), end="")
