"""The schema of every bus message, and the check each receiver runs before it uses one.

docs/topics.md describes the topics for people; this module is the same table for the code.
A receiver checks a message against its topic's schema before it stores it: that it decoded,
that it is of this run, that its ``sender`` is the key's and one of the plan's producers of
that topic, that its ``step`` is an integer inside the run and inside the window the
lockstep allows, that it has exactly the topic's fields, each of the right type, arrays one
dimensional, of the plan's length (a pool's houses, every house, the feeder's buses) and
finite, and, where the plan fixes them, the right values (a pool's house ids and their buses,
the feeder's bus numbers, commands of -1, 0 or +1). A message that fails stops the run with
an error naming the key, the sender and every problem found (:class:`MessageError`). A second
message for a step already held is ignored when identical and an error otherwise.

The router's access control already keeps strangers off the keys (pvcosim/bus/security.py);
this check guards against a faulty participant (a broken plug-in, a mismatched version) and
is the second line should the first ever be misconfigured.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from pvcosim import interfaces
from pvcosim.errors import houses_text
from pvcosim.interfaces import CONSTANT_FIELDS, TOPICS, WEATHER_FIELDS, Field


def gather_houses(messages: dict) -> dict[str, np.ndarray]:
    """Concatenate the ``data/houses`` arrays of every pool, ordered by house id."""
    first = next(iter(messages.values()))
    fields = [k for k, v in first.items() if isinstance(v, np.ndarray)]
    out = {f: np.concatenate([np.asarray(m[f]) for m in messages.values()]) for f in fields}
    order = np.argsort(out["house"], kind="stable")
    return {f: v[order] for f, v in out.items()}


class MessageError(RuntimeError):
    """A received message that cannot be used; names key, sender and problems."""


#: The fields of every topic's messages, from the simulators' declaration
#: (:data:`pvcosim.interfaces.TOPICS`): the weather of one release block on the bus
#: (``step`` is the block's first step, ``steps`` its length, each field an array of that
#: length: :meth:`pvcosim.schedule.Schedule.block_end`; a receiver checks the block whole, then
#: takes it as one message of :data:`WEATHER` per step, :meth:`InboundCheck.messages`), then
#: the houses of a pool, the PV, the grid, the controller's flexibility report and its commands.
WEATHER_BLOCK = TOPICS["weather"].fields
HOUSES = TOPICS["houses"].fields
PV = TOPICS["pv"].fields
GRID = TOPICS["grid"].fields
FLEX = TOPICS["flex"].fields
COMMANDS = TOPICS["commands"].fields

#: The field of a batched message: the per-step payloads (without ``run``, ``step`` and
#: ``sender``) of the steps ``step``, ``step + 1``, ... of one block, in order. The
#: simulators of :attr:`pvcosim.schedule.Schedule.batched_kinds` send their outputs so (a message of
#: one step from them is taken too: an external one need not batch), the others never; a
#: receiver checks every payload, then takes each as the message of its step.
BATCH = "batch"

#: Interface variables: ``data/<topic>/<sender>``.
DATA = {name: t.fields for name, t in TOPICS.items()}

REPORT = {
    "status": Field("str", values=("ok", "error")),
    "error": Field("str"),
    "compute_s": Field("float"),
}
REPORT_OPTIONAL = ("error", "compute_s")

STOP = {
    "ok": Field("bool"),
    "reason": Field("str"),
    "wall_s": Field("float", nullable=True),
    "roster": Field("list"),
}

STATUS_STEP = {
    "event": Field("str", values=("step",)),
    "last_step": Field("int"),
    "wall_s": Field("float"),
    "wall_s_per_step": Field("float"),
    "timing_s": Field("counts"),
    "slowest": Field("str"),
    # the step's local time of day, "06:40" ("06:40:30" at sub-minute steps; "d2 06:40" from
    # the second day on): Clock.clock_text
    "clock": Field("str"),
}
STATUS_START = {
    "event": Field("str", values=("start",)),
    "roster": Field("list"),
    "weather_source": Field("str"),
}

_ARRAY_KINDS = {"float": "f", "int": "iu", "bool": "b"}


def field_problems(
    msg: dict[str, Any], schema: dict[str, Field], lengths: dict[str, int], optional=()
) -> list[str]:
    """Every problem of ``msg``'s fields against ``schema`` (``run``, ``step`` and ``sender``
    are checked by the caller). ``lengths`` maps a field's ``length`` to the plan's number."""
    problems = []
    missing = [f for f in schema if f not in msg and f not in optional]
    if missing:
        problems.append(f"missing {', '.join(missing)}")
    unknown = [str(f) for f in msg if f not in schema and f not in ("run", "step", "sender")]
    if unknown:
        problems.append(f"unknown field(s) {', '.join(unknown)}")
    for name, spec in schema.items():
        if name not in msg:
            continue
        v = msg[name]
        if v is None:
            if not spec.nullable:
                problems.append(f"{name} is null")
            continue
        if spec.length is not None:
            house = msg.get("house") if spec.length in ("houses", "pool") else None
            problems.extend(_array_problems(name, v, spec, lengths[spec.length], house))
        else:
            problems.extend(_scalar_problems(name, v, spec))
    return problems


def _all_finite(v: np.ndarray) -> bool:
    """Whether every value of a float vector is finite.

    The sum of squares is finite when every value is and is NaN or infinite once one is not
    (NaN and infinities raise no floating-point warning there); only values beyond about
    1e154 make it overflow, and then the exact ``isfinite`` decides. A third of the time of
    ``isfinite().all()`` for a valid message.
    """
    if math.isfinite(float(np.dot(v, v))):
        return True
    return bool(np.isfinite(v).all())


def _array_problems(name: str, v: Any, spec: Field, n: int, house: Any = None) -> list[str]:
    """The problems of one array field; those of some values name their houses where the
    message's ``house`` ids (``house``) are given and well formed."""
    if not isinstance(v, np.ndarray):
        return [f"{name} must be an array of {n}, got {type(v).__name__}"]
    if v.ndim != 1 or v.shape[0] != n:
        return [f"{name} must have {n} values, got shape {v.shape}"]
    if v.dtype.kind not in _ARRAY_KINDS[spec.kind]:
        return [f"{name} must be {spec.kind} values, got dtype {v.dtype.str}"]
    if spec.kind == "float" and not _all_finite(v):
        bad = np.isinf(v) if spec.missing else ~np.isfinite(v)
        if not bad.any():  # NaN: a value that does not exist (an absent phase)
            return []
        text = f"{name} holds {int(bad.sum())} value(s) that are not finite (NaN or inf)"
        return [text + _of_houses(house, bad)]
    if spec.values is not None:
        ok = v == spec.values[0]
        for x in spec.values[1:]:
            ok |= v == x
        if not ok.all():
            return [f"{name} holds values outside {list(spec.values)}" + _of_houses(house, ~ok)]
    return []


def _of_houses(house: Any, bad: np.ndarray) -> str:
    """``" (houses 2, 5)"``: the houses of the values ``bad`` when ``house`` holds one integer
    id per value, else nothing."""
    ok = isinstance(house, np.ndarray) and house.shape == bad.shape and house.dtype.kind in "iu"
    return f" ({houses_text(house, bad)})" if ok else ""


def _is_counts(v: Any) -> bool:
    return (
        isinstance(v, dict)
        and all(isinstance(k, str) for k in v)
        and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v.values())
    )


def _is_values(v: Any) -> bool:
    return (
        isinstance(v, dict)
        and len(v) <= 64
        and all(isinstance(k, str) and 0 < len(k) <= 40 for k in v)
        and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v.values())
        and not any(isinstance(x, float) and math.isinf(x) for x in v.values())
    )


_SCALAR_OK = {
    "float": lambda v: type(v) is float or (type(v) is int),
    "int": lambda v: type(v) is int,
    "bool": lambda v: type(v) is bool,
    "str": lambda v: type(v) is str,
    "list": lambda v: type(v) is list,
    "counts": _is_counts,
    "values": _is_values,
}


def _scalar_problems(name: str, v: Any, spec: Field) -> list[str]:
    if not _SCALAR_OK[spec.kind](v):
        return [f"{name} must be {spec.kind}, got {type(v).__name__}"]
    if spec.kind == "float" and not math.isfinite(v):
        return [f"{name} is not finite ({v})"]
    if spec.values is not None and v not in spec.values:
        return [f"{name} is {v!r}, not one of {list(spec.values)}"]
    return []


def keep_once(held: dict, slot: Any, msg: dict[str, Any], key: str, step: int) -> None:
    """Keep ``msg`` in ``held[slot]`` unless one is there already: the same message again is
    ignored, a different one for the same step refused (:class:`MessageError`)."""
    old = held.get(slot)
    if old is None:
        held[slot] = msg
    elif not same_message(old, msg):
        raise MessageError(
            f"refused {key} (sender {msg.get('sender')}): a second, different message for "
            f"step {step}"
        )


def same_message(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two decoded messages are identical (arrays compared value by value)."""
    if a.keys() != b.keys():
        return False
    for k, x in a.items():
        y = b[k]
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            if not (
                isinstance(x, np.ndarray)
                and isinstance(y, np.ndarray)
                and x.dtype == y.dtype
                and np.array_equal(x, y)
            ):
                return False
        elif x != y or type(x) is not type(y):
            return False
    return True


def unbatch(msg: Any) -> list[Any]:
    """The messages of one step each that a data message holds: itself, or a
    :data:`BATCH`'s payloads, each with the envelope of its step. No check (the receivers'
    is :meth:`InboundCheck.messages`); what is not a batch of mappings stays as it is."""
    if not isinstance(msg, dict):
        return [msg]
    batch, m0 = msg.get(BATCH), msg.get("step")
    if type(batch) is not list or type(m0) is not int:
        return [msg]
    head = {"run": msg.get("run"), "sender": msg.get("sender")}
    return [{**p, **head, "step": m0 + i} for i, p in enumerate(batch) if type(p) is dict]


class InboundCheck:
    """The checks one participant runs on what it receives (see the module notes).

    Parameters
    ----------
    plan : Plan
        The run plan (participants, houses of each pool, the feeder through the scenario).
    kind : str
        The receiver's kind: which topics and producers it accepts
        (:func:`pvcosim.interfaces.inputs_of`).
    ahead_steps : int
        How many steps beyond the receiver's next step a producer can be at most; a message
        further ahead was not released by the orchestrator.
    """

    def __init__(self, plan, kind: str, ahead_steps: int):
        from pvcosim.plan import feeder_of

        self.plan = plan
        self.run_id = plan.run_id
        self.ahead_steps = int(ahead_steps)
        self.first = plan.clock.first_step
        self.last = plan.clock.last_step
        self.producers: dict[str, set[str]] = {}
        for topic, producer_kind in interfaces.inputs_of(plan.scenario, kind):
            self.producers.setdefault(topic, set()).update(plan.names_of(producer_kind))
        batched = plan.schedule.batched_kinds
        self.batched = {p["name"] for p in plan.participants if p["kind"] in batched}
        feeder = feeder_of(plan.scenario)
        self.bus_ids = np.asarray(feeder.bus, dtype=np.int64)
        self.pool_houses = {}  # pool -> (its house ids, their buses)
        for p in plan.participants:
            if p["kind"] == "building_pool":
                ids = np.asarray(p["houses"], dtype=np.int64)
                self.pool_houses[p["name"]] = (ids, plan.house_bus[ids - 1])
        self._command_houses = np.zeros(0, dtype=np.int64)
        #: the constant fields of each (topic, sender), from its first message
        self.constants: dict[tuple[str, str], dict[str, Any]] = {}

    def data(self, key: str, msg: Any, next_step: int) -> int:
        """Check a ``data/<topic>/<sender>`` message; returns its step or raises
        :class:`MessageError`."""
        parts = key.split("/")
        topic, sender = (parts[3], parts[4]) if len(parts) == 5 else ("?", "?")
        where = f"{key} (sender {sender})"
        if not isinstance(msg, dict) or "_decode_error" in msg:
            why = msg.get("_decode_error") if isinstance(msg, dict) else type(msg).__name__
            raise MessageError(f"refused {where}: not a pvcosim message ({why})")
        problems = []
        if topic not in self.producers:
            problems.append(f"topic {topic!r} is not an input of this participant")
        elif sender not in self.producers[topic]:
            problems.append(
                f"sender {sender!r} is not a producer of {topic} in the plan "
                f"({', '.join(sorted(self.producers[topic]))})"
            )
        problems += self._envelope(msg, sender, next_step)
        if not problems and topic in DATA:
            lengths = {"buses": len(self.bus_ids), "houses": self.plan.n_houses}
            if topic == "houses":
                lengths["pool"] = len(self.pool_houses[sender][0])
            if BATCH in msg or topic == "weather":  # the rest of the plan's block
                block = self.plan.schedule.block_end(msg["step"]) - msg["step"] + 1
            if topic == "weather":
                lengths["block"] = block
                n = msg.get("steps")
                if type(n) is int and n != block:
                    problems.append(f"steps is {n}, not {block} (the plan's block from step "
                                    f"{msg['step']})")  # fmt: skip
                problems += field_problems(msg, DATA[topic], lengths)
            elif BATCH in msg and sender in self.batched:
                problems += self._batch_problems(topic, sender, msg, lengths, block, next_step)
            elif BATCH in msg:
                problems.append(f"a batch from {sender}, which feeds back to itself in this plan: "
                                "its messages go a step at a time")  # fmt: skip
            else:
                problems += field_problems(
                    msg, DATA[topic], lengths, CONSTANT_FIELDS.get(topic, ())
                )
            if not problems and BATCH not in msg:
                problems += self._values(topic, sender, msg)
        if problems:
            raise MessageError(f"refused {where} at {self._step_text(msg)}: " + "; ".join(problems))
        return int(msg["step"])

    def _step_text(self, msg: Any) -> str:
        """The step a message names, with its clock time (:func:`pvcosim.timebase.step_text`),
        or the bad value of a message whose step is not an integer."""
        m = msg.get("step") if isinstance(msg, dict) else None
        if isinstance(m, int) and not isinstance(m, bool) and abs(m) < 10**12:
            return self.plan.clock.step_text(m)
        return f"step {m!r}"

    def _batch_problems(
        self, topic: str, sender: str, msg: dict, lengths: dict, block: int, next_step: int
    ) -> list[str]:
        """Every problem of a :data:`BATCH` message: its form, then each step's payload."""
        unknown = [str(f) for f in msg if f not in (BATCH, "run", "step", "sender")]
        if unknown:
            return [f"unknown field(s) {', '.join(unknown)} (a batch holds only {BATCH})"]
        batch = msg.get(BATCH)
        if type(batch) is not list or not 1 <= len(batch) <= block:
            got = len(batch) if type(batch) is list else type(batch).__name__
            return [f"{sender} sends a batch (a list of 1 to {block} steps, the rest of the "
                    f"plan's block), got {got}"]  # fmt: skip
        last = msg["step"] + len(batch) - 1
        if next_step is not None and last > next_step + self.ahead_steps:
            return [self._not_released(last, next_step)]
        problems = []
        for i, payload in enumerate(batch):
            where = f"step {msg['step'] + i}: "
            if type(payload) is not dict:
                problems.append(where + f"not a mapping of fields ({type(payload).__name__})")
                continue
            if envelope := [f for f in ("run", "step", "sender") if f in payload]:
                problems.append(where + f"{', '.join(envelope)} belong to the batch, not a step")
                continue
            p = field_problems(payload, DATA[topic], lengths, CONSTANT_FIELDS.get(topic, ()))
            problems += [where + x for x in p or self._values(topic, sender, payload)]
        return problems

    def messages(self, key: str, msg: Any, next_step: int) -> list[tuple[int, dict]]:
        """Check a ``data/<topic>/<sender>`` message (:meth:`data`); ``(step, message)`` of
        every step it holds: itself, a batch's payloads with the envelope of their step,
        or a weather block's steps as one :data:`WEATHER` message each (floats)."""
        step = self.data(key, msg, next_step)
        if BATCH in msg:
            return [(m["step"], m) for m in unbatch(msg)]
        if not key.endswith("/weather/orchestrator"):
            return [(step, msg)]
        cols = [(f, msg[f].tolist()) for f in WEATHER_FIELDS]
        out = []
        for i in range(msg["steps"]):
            m = {"run": msg["run"], "step": step + i, "sender": msg["sender"]}
            for f, values in cols:
                m[f] = values[i]
            out.append((step + i, m))
        return out

    def _envelope(self, msg: dict, sender: str, next_step: int | None) -> list[str]:
        """Run, sender and step of a message (the step inside the lockstep's window when
        ``next_step``, the receiver's, is given)."""
        problems = []
        if msg.get("run") != self.run_id:
            problems.append(f"run is {msg.get('run')!r}, not {self.run_id!r}")
        if msg.get("sender") != sender:
            problems.append(f"sender field {msg.get('sender')!r} is not the key's {sender!r}")
        m = msg.get("step")
        if not isinstance(m, int) or isinstance(m, bool):
            problems.append(f"step must be an integer, got {type(m).__name__}")
        elif next_step is None:
            pass
        elif not self.first <= m <= self.last:
            problems.append(f"step {m} is outside the run ({self.first}..{self.last})")
        elif m < next_step - 1:
            problems.append(f"step {m} was already used (this participant is at {next_step})")
        elif m > next_step + self.ahead_steps:
            problems.append(self._not_released(m, next_step))
        return problems

    def _not_released(self, m: int, next_step: int) -> str:
        return (
            f"step {m} was not released yet (this participant is at {next_step}, "
            f"nobody can be more than {self.ahead_steps} ahead)"
        )

    def _values(self, topic: str, sender: str, msg: dict) -> list[str]:
        """What the plan fixes: house ids, their buses, the feeder's buses."""
        problems = []
        if topic == "houses":
            ids, buses = self.pool_houses[sender]
            if not np.array_equal(msg["house"], ids):
                problems.append(f"house ids are not {sender}'s houses")
            elif not np.array_equal(msg["bus"], buses):
                problems.append("bus of a house is not the plan's")
        elif topic == "commands":
            house = msg["house"]
            # the order is the controller's; the same as last step's needs no sort
            if not np.array_equal(house, self._command_houses):
                if not np.array_equal(np.sort(house), np.arange(1, self.plan.n_houses + 1)):
                    problems.append(f"house ids are not every house 1..{self.plan.n_houses} once")
                else:
                    self._command_houses = np.array(house)
        elif topic in ("pv", "grid", "inverters") and not np.array_equal(msg["bus"], self.bus_ids):
            problems.append("bus numbers are not the feeder's")
        names = CONSTANT_FIELDS.get(topic, ())
        if not problems and any(n in msg for n in names):
            problems += self._keep_constants(topic, sender, msg, names)
        return problems

    def _keep_constants(self, topic: str, sender: str, msg: dict, names: tuple) -> list[str]:
        """Keep a sender's constant fields from its first message; a later message may hold
        them again only unchanged."""
        if missing := [n for n in names if n not in msg]:
            return [f"missing {', '.join(missing)} (constant fields come all together)"]
        held = self.constants.get((topic, sender))
        if held is None:
            self.constants[(topic, sender)] = {n: msg[n] for n in names}
            return []
        changed = [n for n in names if not np.array_equal(msg[n], held[n])]
        return [f"{n} differs from {sender}'s first message (a constant field)" for n in changed]

    def complete(self, topic: str, sender: str, msg: dict[str, Any]) -> dict[str, Any]:
        """A checked message with its sender's constant fields (:data:`CONSTANT_FIELDS`):
        itself where it holds them, else with those of the sender's first message.

        Called when the message is used, so a first message that arrived late (asked for
        again) still gives its constants to the later ones. A sender that never sent them
        stops the run (:class:`MessageError`).
        """
        names = CONSTANT_FIELDS.get(topic)
        if not names or names[0] in msg:
            return msg
        held = self.constants.get((topic, sender))
        if held is None:
            raise MessageError(
                f"refused data/{topic}/{sender} (sender {sender}) at {self._step_text(msg)}: "
                f"no {', '.join(names)}, which a sender sends in its first message, came before"
            )
        return {**msg, **held}

    def control(self, key: str, msg: Any, schema: dict[str, Field], optional=()) -> None:
        """Check a ``ctl/...`` message from the orchestrator (or a report from a participant)."""
        parts = key.split("/")
        sender = parts[4] if len(parts) == 5 and parts[3] == "report" else "orchestrator"
        where = f"{key} (sender {sender})"
        if not isinstance(msg, dict) or "_decode_error" in msg:
            why = msg.get("_decode_error") if isinstance(msg, dict) else type(msg).__name__
            raise MessageError(f"refused {where}: not a pvcosim message ({why})")
        problems = []
        if sender != "orchestrator" and sender not in {p["name"] for p in self.plan.participants}:
            problems.append(f"{sender!r} is no participant of the plan")
        problems += self._envelope(msg, sender, None)
        problems += field_problems(msg, schema, {}, optional)
        if problems:
            raise MessageError(f"refused {where}: " + "; ".join(problems))


#: A paced run's (``run.realtime``) step status also has ``release_late_s`` (how late the
#: step was released after its slot began) and ``lag_s`` (when it ended after its slot's
#: end; negative: within it) [s].
STATUS_STEP_PACED = {
    **STATUS_STEP,
    "release_late_s": Field("float"),
    "lag_s": Field("float"),
}


def status_schema(msg: Any) -> dict[str, Field]:
    """The schema of a ``ctl/status`` message, by its event."""
    event = msg.get("event") if isinstance(msg, dict) else None
    if event == "start":
        return STATUS_START
    return STATUS_STEP_PACED if isinstance(msg, dict) and "lag_s" in msg else STATUS_STEP
