"""Every received message is checked against its topic's schema before use (pvcosim/bus/schema).

A valid message of each topic is made from the schema and a real plan (two pools on the
33-bus feeder); every mutation a faulty or hostile sender could make is then refused with an
error that names the key, the sender and the problem. The services' own messages pass the
same check in every end-to-end run (a run whose messages failed it would stop).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pvcosim import interfaces
from pvcosim.bus import schema
from pvcosim.bus.codec import decode, encode
from pvcosim.plan import make_plan
from pvcosim.scenario import from_dict

# Voltage support: the pools take commands, and pools, grid and controller (a feedback loop)
# send a step at a time; the PV may batch (test_batches_...).
PLAN = make_plan(
    from_dict(
        {"houses": {"count": 20}, "deploy": {"pools": 2}, "controller": {"mode": "voltage_support"}}
    ),
    "r1",
)
# The strategy commands the inverters too: the PV takes the controller's data/inverters.
PLAN_INVERTERS = make_plan(
    from_dict({"houses": {"count": 20}, "deploy": {"pools": 2},
               "controller": {"mode": "voltage_support", "inverter_commands": True}}),
    "r1",
)  # fmt: skip
CONSUMER = {"weather": "building_pool", "houses": "grid", "pv": "grid", "grid": "controller",
            "flex": "recorder", "commands": "building_pool", "inverters": "pv"}  # fmt: skip
SENDER = {"weather": "orchestrator", "houses": "pool-2", "pv": "pv", "grid": "grid",
          "flex": "controller", "commands": "controller", "inverters": "controller"}  # fmt: skip
NEXT = 100  # the consumer's next step in these tests


def valid(topic: str, step: int = NEXT) -> dict:
    """A message of ``topic`` that passes every check."""
    sender = SENDER[topic]
    pool = np.asarray(PLAN.participant("pool-2")["houses"]) if topic == "houses" else None
    n = {"pool": None if pool is None else len(pool), "houses": PLAN.n_houses, "buses": 33,
         "block": PLAN.schedule.block_end(step) - step + 1}  # fmt: skip
    msg = {"run": "r1", "step": step, "sender": sender}
    for name, f in schema.DATA[topic].items():
        if f.length is None and f.values is not None:
            msg[name] = f.values[0]
        elif f.length is None:
            msg[name] = {"float": 1.0, "int": 3, "bool": True, "str": "x",
                         "counts": {"a": 1}, "values": {"a": 0.5},
                         "list": [1.0]}[f.kind]  # fmt: skip
        else:
            k = n[f.length]
            msg[name] = {"float": np.ones(k), "int": np.ones(k, np.int64),
                         "bool": np.zeros(k, bool)}[f.kind]  # fmt: skip
    if topic == "houses":
        msg["house"] = pool
        msg["bus"] = PLAN.house_bus[pool - 1]
    if topic == "commands":
        msg["house"] = np.arange(1, 21)
    if topic in ("pv", "grid", "inverters"):
        msg["bus"] = np.arange(1, 34)
    if topic == "weather":
        msg["steps"] = n["block"]
    return decode(encode(msg))  # as a receiver gets it


def check(topic: str, msg, sender: str | None = None):
    plan = PLAN_INVERTERS if topic == "inverters" else PLAN
    c = schema.InboundCheck(plan, CONSUMER[topic], ahead_steps=2)
    return c.data(f"pvcosim/r1/data/{topic}/{sender or SENDER[topic]}", msg, NEXT)


@pytest.mark.parametrize("topic", list(schema.DATA))
def test_a_valid_message_of_every_topic_passes(topic):
    assert check(topic, valid(topic)) == NEXT


def refused(topic, msg, *needles, sender=None):
    with pytest.raises(schema.MessageError) as e:
        check(topic, msg, sender)
    text = str(e.value)
    key = f"pvcosim/r1/data/{topic}/{sender or SENDER[topic]}"
    assert key in text and "sender" in text, text
    for n in needles:
        assert n in text, text
    return text


@pytest.mark.parametrize("topic", list(schema.DATA))
def test_every_field_mutation_is_refused_naming_the_field(topic):
    for name, f in schema.DATA[topic].items():
        m = valid(topic)
        del m[name]
        refused(topic, m, f"missing {name}")
        m = valid(topic)
        m[name] = "text" if f.kind != "str" else 1
        refused(topic, m, name)
        if not f.nullable:
            m = valid(topic)
            m[name] = None
            refused(topic, m, f"{name} is null")
        if f.length is not None:
            m = valid(topic)
            m[name] = m[name][:-1]
            refused(topic, m, name, "values, got shape")
            m = valid(topic)
            m[name] = np.stack([m[name], m[name]])
            refused(topic, m, name)
            if f.kind == "float":
                # a field that may miss values (an absent phase) takes NaN, never infinity
                for bad in (np.inf, -np.inf) if f.missing else (np.nan, np.inf, -np.inf):
                    m = valid(topic)
                    arr = m[name].copy()
                    arr[-1] = bad
                    m[name] = arr
                    refused(topic, m, name, "not finite")
                if f.missing:
                    m = valid(topic)
                    m[name] = np.full_like(m[name], np.nan)
                    assert check(topic, m) == NEXT, name
        elif f.kind == "float":
            for bad in (np.nan, np.inf):
                m = valid(topic)
                m[name] = bad
                refused(topic, m, name, "not finite")
    m = valid(topic)
    m["evil"] = 1
    refused(topic, m, "unknown field(s) evil")


@pytest.mark.parametrize("topic", list(schema.DATA))
def test_the_envelope_is_checked(topic):
    for field, bad, needle in (
        ("run", "r2", "run is 'r2'"),
        ("sender", "someone", "sender field 'someone'"),
        ("step", 1.5, "step must be an integer"),
        ("step", True, "step must be an integer"),
        ("step", 10**6, "outside the run"),
        ("step", NEXT - 2, "already used"),
        ("step", NEXT + 3, "not released yet"),
    ):
        m = valid(topic)
        m[field] = bad
        refused(topic, m, needle)
    # Garbage that did not decode, and a non-map payload.
    refused(topic, {"_decode_error": "ExtraData"}, "not a pvcosim message")
    refused(topic, [1, 2, 3], "not a pvcosim message")


def test_senders_and_plan_fixed_values():
    # A stranger's key, and one pool sending as another.
    m = valid("grid")
    m["sender"] = "evil"
    refused("grid", m, "sender 'evil' is not a producer of grid", sender="evil")
    m = valid("houses")
    m["sender"] = "pool-1"
    refused("houses", m, "house ids are not pool-1's houses", sender="pool-1")
    m = valid("houses")
    m["bus"] = m["bus"] + 1
    refused("houses", m, "bus of a house is not the plan's")
    m = valid("commands")
    m["house"] = np.full(20, 1)
    refused("commands", m, "every house 1..20 once")
    m = valid("commands")
    m["hvac_cmd"] = np.full(20, 5, np.int8)
    refused("commands", m, "hvac_cmd holds values outside [-1, 0, 1] (houses 1, 2, 3 and 17 more)")
    # a per-house problem names the houses (a controller's NaN setpoint for houses 4 and 9)
    m = valid("commands")
    m["hvac_setpoint_c"] = np.full(20, 23.0)
    m["hvac_setpoint_c"][[3, 8]] = np.nan
    refused("commands", m, "hvac_setpoint_c holds 2 value(s) that are not finite (NaN or inf) "
            "(houses 4, 9)")  # fmt: skip
    m = valid("grid")
    m["bus"] = np.arange(2, 35)
    refused("grid", m, "bus numbers are not the feeder's")
    m = valid("houses")
    m["hvac_mode"] = np.zeros(10, np.int64)
    refused("houses", m, "hvac_mode holds values outside [-1, 1]")
    # A topic this consumer does not take.
    c = schema.InboundCheck(PLAN, "pv", ahead_steps=2)
    with pytest.raises(schema.MessageError, match="not an input"):
        c.data("pvcosim/r1/data/houses/pool-2", valid("houses"), NEXT)


def test_control_messages_are_checked():
    c = schema.InboundCheck(PLAN, "grid", ahead_steps=2)
    stop = {"run": "r1", "step": 5, "sender": "orchestrator", "ok": True, "reason": "completed",
            "wall_s": 1.0, "roster": []}  # fmt: skip
    c.control("pvcosim/r1/ctl/stop", stop, schema.STOP)
    for field, bad in (("ok", "yes"), ("reason", None), ("step", "5"), ("sender", "pv")):
        with pytest.raises(schema.MessageError, match=r"refused pvcosim/r1/ctl/stop"):
            c.control("pvcosim/r1/ctl/stop", {**stop, field: bad}, schema.STOP)
    report = {"run": "r1", "step": 5, "sender": "grid", "status": "ok", "compute_s": 0.1}
    c.control("pvcosim/r1/ctl/report/grid", report, schema.REPORT, schema.REPORT_OPTIONAL)
    with pytest.raises(schema.MessageError, match="'evil' is no participant"):
        c.control("pvcosim/r1/ctl/report/evil", {**report, "sender": "evil"}, schema.REPORT,
                  schema.REPORT_OPTIONAL)  # fmt: skip
    with pytest.raises(schema.MessageError, match="status is 'fine'"):
        c.control("pvcosim/r1/ctl/report/grid", {**report, "status": "fine"}, schema.REPORT,
                  schema.REPORT_OPTIONAL)  # fmt: skip


def test_a_weather_block_is_checked_whole_and_taken_step_by_step():
    """The orchestrator's weather of a block is one message; a receiver checks its length
    against the plan's block and takes one message of floats per step."""
    assert PLAN.schedule.block_steps == 10 and PLAN.schedule.block_end(NEXT) - NEXT + 1 == 10
    m = valid("weather")
    m["t_out_c"] = np.arange(10.0) + 20.0
    c = schema.InboundCheck(PLAN, "building_pool", ahead_steps=30)
    got = c.messages("pvcosim/r1/data/weather/orchestrator", m, NEXT)
    assert [k for k, _ in got] == list(range(NEXT, NEXT + 10))
    for i, (k, w) in enumerate(got):
        assert w["t_out_c"] == 20.0 + i and type(w["t_out_c"]) is float
        assert set(w) == {"run", "step", "sender", *interfaces.WEATHER_FIELDS} and w["step"] == k
    short = valid("weather")
    short["steps"] = 9
    refused("weather", short, "steps is 9, not 10 (the plan's block from step 100)")
    late = valid("weather", step=NEXT + 1)  # a block starts where the plan's blocks do
    assert late["steps"] == 9
    assert len(c.messages("pvcosim/r1/data/weather/orchestrator", late, NEXT)) == 9


def batch_of(topic: str, step: int, n: int) -> dict:
    """A batch of ``n`` valid payloads of ``topic`` from ``step`` on, as sent."""
    payloads = []
    for i in range(n):
        p = valid(topic, step + i)
        for envelope in ("run", "step", "sender"):
            del p[envelope]
        if topic == "pv":
            p["p_pv_kw"] = np.full(33, float(i))  # tell the steps apart
        payloads.append(p)
    head = {"run": "r1", "step": step, "sender": SENDER[topic]}
    return decode(encode({**head, schema.BATCH: payloads}))


def test_batches_are_checked_step_by_step_and_taken_as_their_steps():
    """A simulator with no feedback to itself sends a block's outputs in one message (the PV
    here; in Cases 1 and 2 every simulator): every payload is checked as a message of its
    step would be, and is taken as one."""
    assert PLAN.schedule.batched_kinds == {"pv"}
    c = schema.InboundCheck(PLAN, "grid", ahead_steps=PLAN.schedule.ahead_steps)
    key = "pvcosim/r1/data/pv/pv"
    got = c.messages(key, batch_of("pv", NEXT, 10), NEXT)
    assert [k for k, _ in got] == list(range(NEXT, NEXT + 10))
    for i, (k, m) in enumerate(got):
        one = valid("pv", k)
        one["p_pv_kw"] = np.full(33, float(i))
        assert schema.same_message(m, one), k
    # a step at a time is taken from a batching sender too (an external one need not batch)
    assert c.messages(key, valid("pv"), NEXT)[0][1]["step"] == NEXT
    # the rest of a block (a sender that waited mid-block sends what it held)
    assert len(c.messages(key, batch_of("pv", NEXT + 4, 6), NEXT)) == 6

    def no(msg, *needles, sender="pv", topic="pv", consumer=c, next_step=NEXT):
        k = f"pvcosim/r1/data/{topic}/{sender}"
        with pytest.raises(schema.MessageError) as e:
            consumer.messages(k, msg, next_step)
        for n in needles:
            assert n in str(e.value), str(e.value)

    no(batch_of("pv", NEXT, 11), "a list of 1 to 10 steps", "got 11")
    no(batch_of("pv", NEXT + 4, 7), "a list of 1 to 6 steps")  # past the block's end
    no(batch_of("pv", NEXT, 0), "got 0")
    assert (
        PLAN.schedule.ahead_steps == 21
    )  # the block from 120 starts inside the window, ends beyond
    no(batch_of("pv", 120, 3), "step 122 was not released yet", "nobody can be more than 21")
    bad = batch_of("pv", NEXT, 10)
    bad[schema.BATCH][3]["p_pv_kw"] = np.where(np.arange(33) == 7, np.nan, 1.0)
    bad[schema.BATCH][6]["bus"] = np.arange(33)
    no(bad, "step 103: p_pv_kw holds 1 value(s) that are not finite",
       "step 106: bus numbers are not the feeder's")  # fmt: skip
    stamped = batch_of("pv", NEXT, 2)
    stamped[schema.BATCH][1]["step"] = 7
    no(stamped, "step 101: step belong to the batch")
    extra = batch_of("pv", NEXT, 2)
    extra["p_pv_kw"] = np.zeros(33)
    no(extra, "unknown field(s) p_pv_kw")
    junk = batch_of("pv", NEXT, 2)
    junk[schema.BATCH] = "x"
    no(junk, "got str")
    # the grid feeds back through the controller here: its messages go a step at a time
    grid = batch_of("grid", NEXT, 2)
    ctl = schema.InboundCheck(PLAN, "controller", ahead_steps=PLAN.schedule.ahead_steps)
    no(grid, "a batch from grid, which feeds back", sender="grid", topic="grid", consumer=ctl)


@given(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), max_size=300))
def test_finiteness_is_the_same_as_numpys(values):
    v = np.asarray(values, dtype=float)
    with np.errstate(over="ignore"):  # squares beyond 1e308: the exact check decides
        assert schema._all_finite(v) == bool(np.isfinite(v).all())


def test_identical_messages_compare_equal_and_changed_ones_do_not():
    a, b = valid("houses"), valid("houses")
    assert schema.same_message(a, b)
    b["p_kw"] = b["p_kw"] * 10
    assert not schema.same_message(a, b)
    c = valid("houses")
    c["hvac_on"] = c["hvac_on"].astype(np.int64)  # same values, another dtype
    assert not schema.same_message(a, c)


def test_a_participant_keeps_one_message_per_step():
    """ParticipantLoop: an identical second message for a step is ignored, a different one
    is refused (the end-to-end form is in tests/test_security.py)."""
    from pvcosim.bus.lockstep import Participant, ParticipantLoop

    class Grid(Participant):
        kind = "grid"

    loop = ParticipantLoop(bus=None, plan=PLAN, model=Grid(PLAN, "grid"), timeout_s=1.0)
    loop.next_step = NEXT
    key = "pvcosim/r1/data/houses/pool-2"
    loop._handle("data", key, valid("houses"))
    loop._handle("data", key, valid("houses"))  # the same again: ignored
    assert len(loop.store[("houses", "pool-2")]) == 1
    other = valid("houses")
    other["p_kw"] = other["p_kw"] * 10
    with pytest.raises(schema.MessageError, match="a second, different message for step 100"):
        loop._handle("data", key, other)


def test_constant_fields_come_once_and_are_kept_for_the_later_messages():
    """A pool's nominal powers (interfaces.CONSTANT_FIELDS) come in its first message only:
    a later message without them is taken and completed with the first's; one that holds
    them again must hold the same; a sender that never sent them is refused when its message
    is used."""
    key = "pvcosim/r1/data/houses/pool-2"
    names = interfaces.CONSTANT_FIELDS["houses"]
    assert names == ("p_hvac_nom_kw", "p_dhw_nom_kw")
    c = schema.InboundCheck(PLAN, "grid", ahead_steps=2)
    first = valid("houses", NEXT)
    first["p_hvac_nom_kw"] = np.full(len(first["house"]), 3.5)
    later = {k: v for k, v in valid("houses", NEXT + 1).items() if k not in names}
    ((_, m0),) = c.messages(key, first, NEXT)
    ((_, m1),) = c.messages(key, later, NEXT)
    assert set(names) <= set(c.complete("houses", "pool-2", m0))
    done = c.complete("houses", "pool-2", m1)
    assert (
        done["p_hvac_nom_kw"].tolist() == [3.5] * len(first["house"]) and done["step"] == NEXT + 1
    )
    # again, unchanged: taken; changed: refused
    assert c.data(key, valid("houses", NEXT + 1) | {"p_hvac_nom_kw": first["p_hvac_nom_kw"]}, NEXT)
    with pytest.raises(schema.MessageError, match="p_hvac_nom_kw differs from pool-2's first"):
        c.data(key, valid("houses", NEXT + 1), NEXT)
    with pytest.raises(schema.MessageError, match="constant fields come all together"):
        c.data(key, {k: v for k, v in valid("houses").items() if k != "p_dhw_nom_kw"}, NEXT)
    # a receiver that never got them
    fresh = schema.InboundCheck(PLAN, "grid", ahead_steps=2)
    ((_, m),) = fresh.messages(key, later, NEXT)
    with pytest.raises(schema.MessageError, match="no p_hvac_nom_kw, p_dhw_nom_kw, which a sender"):
        fresh.complete("houses", "pool-2", m)
