"""The run plan: who takes part in a run, where, and with which houses.

The launcher resolves a scenario (and a compose file, when the run spans hosts) into a plan and
hands the same plan to every service, so every process agrees on the participants, the stage
schedule and the house-to-bus placement. A plan is plain JSON.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.grid.placement import assign_houses
from pvcosim.interfaces import MODULES, inputs_of
from pvcosim.scenario_keys import setting
from pvcosim.timebase import check_step_s

ALWAYS = ("orchestrator", "recorder", "pv", "grid", "controller")

MIN_PER_DAY = 1440
S_PER_DAY = 86_400

#: How many minutes the recorder may lag behind the simulation besides two blocks
#: (:attr:`Plan.recorder_window`; the orchestrator holds the release back beyond that).
RECORDER_WINDOW_MIN = 30

#: A simulator reports its progress at the end of every block and, within a long block, at
#: least this often [s] (the orchestrator's timeout counts from the last report it heard).
REPORT_EVERY_S = 1.0

#: A simulator that has waited this long for its inputs reports the minutes it stepped since
#: its last report [s]: so the orchestrator, should the run stall, knows where everyone is and
#: names the one the others wait on. The recorder, idle as long, writes what it holds.
IDLE_REPORT_S = 0.2


#: The orchestrator waits this long for every participant to join [s], and more for the
#: building pools' set-up (:attr:`Plan.join_timeout_s`).
JOIN_TIMEOUT_S = 120.0

#: The set-up time a building pool is allowed per house and pre-warm-up minute [s]: 5 us, about
#: 2.5 times what the eleven-node house takes here (a pool of 10,000 houses pre-warms its three
#: days, 43 million house-minutes, in about 90 s on this machine).
JOIN_S_PER_HOUSE_MINUTE = 5e-6
#: The same for EnergyPlus houses (``houses.model = "energyplus"``) [s]: 0.5 ms a house-minute
#: and 3 s a house for its input processing and warm-up days, about 1.5-3 times what they
#: take here (0.16-0.34 ms and 0.4-1.1 s; docs/performance.md).
JOIN_S_PER_HOUSE_MINUTE_ENERGYPLUS = 5e-4
JOIN_S_PER_HOUSE_ENERGYPLUS = 3.0


def steps_in(minutes: int, step_s: int) -> int:
    """The steps of ``step_s`` seconds in ``minutes`` minutes (the scenario's check makes every
    span of the run a whole number of steps: :func:`step_problems`)."""
    return int(minutes) * 60 // int(step_s)


def step_problems(run: dict[str, Any]) -> list[str]:
    """Every problem of ``run.step_s`` and of the spans that must be whole steps of it."""
    step_s = run["step_s"]
    try:
        check_step_s(step_s, "run.step_s")
    except ValueError as exc:
        return [str(exc)]
    errors = []
    if step_s > 60:
        every = step_s // 60
        for key in ("start_minute", "warmup_min", "minutes", "checkpoint_every_min"):
            v = run.get(key, 0)
            if type(v) is int and v % every:
                errors.append(f"run.{key}: {v} minutes is not a whole number of "
                              f"run.step_s = {step_s} s steps ({every} minutes each)")  # fmt: skip
    return errors


def data_step(step: int, step_s: int) -> int:
    """Step of the scenario's data (weather at the run's step) that drives step ``step``: as
    :func:`data_minute`, a warm-up before step 0 repeats the first day."""
    return step if step >= 0 else step % (S_PER_DAY // int(step_s))


def data_minute(minute: int) -> int:
    """Minute of the scenario's data (weather, occupancy, draws) that drives step ``minute``.

    Minutes ``>= 0`` are their own. A warm-up before minute 0 repeats the first day: minute
    ``-m`` takes the data of minute ``1440 - m`` (``minute mod 1440``), as EnergyPlus repeats
    the first simulated day during its warm-up days before it reports anything.
    """
    return minute if minute >= 0 else minute % MIN_PER_DAY


class PlanError(ValueError):
    """A plan or compose file that cannot run; lists every problem."""

    def __init__(self, errors: list[str], source: str = "plan"):
        self.errors = list(errors)
        lines = "\n".join(f"  - {e}" for e in errors)
        super().__init__(f"{source}: {len(errors)} problem(s):\n{lines}")


class Plan:
    """A resolved run: scenario, participants, schedule and placement."""

    def __init__(self, data: dict[str, Any]):
        self.data = data
        self.run_id: str = data["run_id"]
        self.scenario: dict[str, Any] = data["scenario"]
        self.participants: list[dict[str, Any]] = data["participants"]
        self.stages: list[list[str]] = data["scenario"]["schedule"]["stages"]
        self.house_bus = np.asarray(data["house_bus"], dtype=np.int64)  # bus of house i+1
        run = self.scenario["run"]
        #: Length of every step [s] (``run.step_s``); step k covers ``[k, k + 1) * step_s``
        #: seconds from the scenario's minute 0. Everything the lockstep counts is steps.
        self.step_s: int = int(setting(self.scenario, "run.step_s"))
        #: Simulated seconds per wall-clock second (``run.realtime``; 0: as fast as it can).
        self.realtime: float = float(setting(self.scenario, "run.realtime"))
        #: How far a step may end after its wall-clock slot before the run stops [s].
        self.realtime_tolerance_s: float = float(setting(self.scenario, "run.realtime_tolerance_s"))
        warmup = self.steps_in(int(run.get("warmup_min", 0)))
        #: First step that is recorded (the scenario's ``run.start_minute``).
        self.record_from: int = self.steps_in(int(run["start_minute"]))
        #: First step that is stepped: ``record_from`` less the warm-up (may be negative).
        self.first_step: int = self.record_from - warmup
        #: Steps stepped: the warm-up and the recorded ``run.minutes``.
        self.steps: int = warmup + self.steps_in(int(run["minutes"]))
        self._by_name = {p["name"]: p for p in self.participants}

    def steps_in(self, minutes: int) -> int:
        """The steps of this run in ``minutes`` minutes."""
        return steps_in(minutes, self.step_s)

    def steps_at_least_one(self, minutes: int) -> int:
        """The steps in ``minutes`` minutes, at least one (a block or a lookahead shorter than
        a step of more than a minute is one step)."""
        return max(1, self.steps_in(minutes))

    def t_s(self, step: int) -> int:
        """Start of ``step`` [s from the scenario's minute 0]."""
        return int(step) * self.step_s

    @functools.cached_property
    def controller_period_s(self) -> int:
        """How often the controller acts [s] (``controller.period_s``; 0: every minute, or
        every step where steps are longer)."""
        p = int(setting(self.scenario, "controller.period_s") or 0)
        return p if p > 0 else max(60, self.step_s)

    def period_s_of(self, kind: str) -> int:
        """How often a simulator ``kind`` steps [s]: the controller every
        :attr:`controller_period_s`, every other one every step."""
        return self.controller_period_s if kind == "controller" else self.step_s

    def acts_at(self, kind: str, step: int) -> bool:
        """Whether a simulator ``kind`` steps (and publishes) at ``step``: at the end of each
        of its periods, counted from the scenario's minute 0 (a controller of 60 s at 1-s steps
        acts at steps 59, 119, ...; its commands take effect from the next step on). Every
        simulator acts at every step when its period is the step."""
        p = self.period_s_of(kind)
        return p == self.step_s or (int(step) + 1) * self.step_s % p == 0

    def produces_at(self, sender: str, step: int) -> bool:
        """Whether participant ``sender`` publishes its outputs of ``step`` (the orchestrator
        its weather of every step)."""
        p = self._by_name.get(sender)
        return p is None or p["kind"] == "orchestrator" or self.acts_at(p["kind"], step)

    def step_text(self, step: int) -> str:
        """``step`` for a message: ``"step 59 (00:59:00)"``, with the day from the scenario's
        first local midnight where it is not the first (``"step 1500 (day 1, 01:00:00)"``)."""
        day, t = divmod(self.t_s(step), S_PER_DAY)
        clock = f"{t // 3600:02d}:{t // 60 % 60:02d}:{t % 60:02d}"
        return f"step {int(step)} ({clock if day == 0 else f'day {day}, {clock}'})"

    def clock_text(self, step: int) -> str:
        """The local time of day at the start of ``step``: ``"06:40"`` (``"06:40:30"`` at
        sub-minute steps), ``"d2 06:40"`` on the scenario's second day (day 1 is the first)."""
        day, t = divmod(self.t_s(step), S_PER_DAY)
        clock = f"{t // 3600:02d}:{t // 60 % 60:02d}"
        if self.step_s % 60:
            clock += f":{t % 60:02d}"
        return clock if day <= 0 else f"d{day + 1} {clock}"

    @property
    def n_houses(self) -> int:
        return len(self.house_bus)

    def participant(self, name: str) -> dict[str, Any]:
        try:
            return self._by_name[name]
        except KeyError:
            raise PlanError([f"no participant named {name!r} in the plan"]) from None

    def names_of(self, kind: str) -> list[str]:
        return [p["name"] for p in self.participants if p["kind"] == kind]

    def stage_of(self, kind: str) -> int | None:
        """Stage index of a simulator kind; -1 for the orchestrator; None for observers."""
        if kind == "orchestrator":
            return -1
        for i, stage in enumerate(self.stages):
            if kind in stage:
                return i
        return None

    @property
    def checkpoint_every(self) -> int:
        """Steps between checkpoints (``run.checkpoint_every_min``; 0: none)."""
        return self.steps_in(int(setting(self.scenario, "run.checkpoint_every_min")))

    @property
    def checkpoint_dir(self) -> Path | None:
        """Where the services write their checkpoints (set by the launcher)."""
        d = self.data.get("checkpoint_dir")
        return Path(d) if d else None

    @property
    def resume_step(self) -> int | None:
        """The checkpoint a resumed run starts after (it steps from this step + 1)."""
        r = self.data.get("resume")
        return None if r is None else int(r["step"])

    @property
    def resume_wall_s(self) -> float | None:
        """The lockstep wall time a resumed run's earlier parts took up to the checkpoint it
        resumes from (its ``COMPLETE.json``'s ``wall_s``) [s]; None if not a resume."""
        r = self.data.get("resume")
        return None if r is None or r.get("wall_s") is None else float(r["wall_s"])

    @property
    def start_stepping(self) -> int:
        """The first step this run steps: ``first_step``, or the one after the checkpoint
        it resumes from."""
        r = self.resume_step
        return self.first_step if r is None else r + 1

    def saves_checkpoint(self, step: int) -> bool:
        """Whether the services save a checkpoint at the boundary after ``step`` (one of
        this run's, not the one it resumed from, and not after the last step)."""
        from pvcosim.checkpoint import is_checkpoint

        last = self.last_step
        r = self.resume_step
        return (
            self.checkpoint_dir is not None
            and is_checkpoint(self.checkpoint_every, step)
            and self.first_step <= step < last
            and (r is None or step > r)
        )

    @property
    def last_step(self) -> int:
        """The last step of the run."""
        return self.first_step + self.steps - 1

    @property
    def slot_s(self) -> float:
        """The wall-clock time of one step in a paced run, ``step_s / realtime`` [s]; 0 when
        the run is not paced."""
        return self.step_s / self.realtime if self.realtime > 0 else 0.0

    @property
    def block_steps(self) -> int:
        """Steps of one release block (``schedule.block_min`` minutes, at least one step): the
        orchestrator sends the weather of a block in one message and the simulators report
        once a block. One step in a paced run (:attr:`realtime`): each step is released at its
        own slot."""
        if self.realtime > 0:
            return 1
        return self.steps_at_least_one(int(self.scenario["schedule"].get("block_min", 1)))

    def block_end(self, step: int) -> int:
        """The last step of the block that holds ``step``: blocks of :attr:`block_steps`
        steps counted from :attr:`first_step`, the last one cut at the run's end (a resumed
        run keeps the same blocks; its first one starts at the step it resumes with)."""
        b = self.block_steps
        end = self.first_step + ((step - self.first_step) // b + 1) * b - 1
        return min(end, self.last_step)

    def _data_edges(self) -> set[tuple[str, str]]:
        """``(producer kind, consumer kind)`` of every input between two simulators."""
        kinds = {p["kind"] for p in self.participants} - {"orchestrator", "recorder"}
        return {(p, c) for c in kinds for _, p in inputs_of(self.scenario, c) if p in kinds}

    @functools.cached_property
    def batched_kinds(self) -> frozenset[str]:
        """The simulator kinds that publish their outputs a block at a time.

        Those with no chain of inputs from their outputs back to themselves (no feedback:
        in Cases 1 and 2 every simulator, with voltage support the PV only), when a block is
        longer than a step. Nothing of theirs is waited for within the block by anyone it
        depends on, so one message a block instead of one a step changes no step (the
        pools -> grid -> controller chain then runs a block apart, see
        :attr:`pipeline_blocks`).
        """
        if self.block_steps == 1:
            return frozenset()
        edges = self._data_edges()

        def reaches(a: str, b: str) -> bool:
            seen, todo = set(), [a]
            while todo:
                x = todo.pop()
                for c in {c for p, c in edges if p == x} - seen:
                    if c == b:
                        return True
                    seen.add(c)
                    todo.append(c)
            return False

        kinds = {p["kind"] for p in self.participants} - {"orchestrator", "recorder"}
        # A batch holds consecutive steps: one that acts once a period sends step by step.
        return frozenset(
            k for k in kinds if not reaches(k, k) and self.period_s_of(k) == self.step_s
        )

    @functools.cached_property
    def pipeline_blocks(self) -> int:
        """The longest chain of inputs between batched simulators, in hops (pools -> grid ->
        controller: 2). Each of them starts a block when the one before it has sent the block
        whole, so the last is that many blocks behind the first; the orchestrator releases as
        many blocks more, to keep every one of them busy."""
        batched = self.batched_kinds
        edges = {(p, c) for p, c in self._data_edges() if p in batched and c in batched}

        def longest(k: str) -> int:  # the graph of batched kinds has no cycle
            return max((1 + longest(c) for p, c in edges if p == k), default=0)

        return max((longest(k) for k in batched), default=0)

    @property
    def release_ahead_steps(self) -> int:
        """How far beyond the last step every simulator reported the orchestrator releases
        [steps]: ``schedule.lookahead_min`` plus one block and :attr:`pipeline_blocks` blocks
        more (rounded up to a block's end)."""
        lookahead = self.steps_in(int(self.scenario["schedule"]["lookahead_min"]))
        return lookahead + (1 + self.pipeline_blocks) * self.block_steps

    @property
    def ahead_steps(self) -> int:
        """How many steps beyond a simulator's next step a producer can be at most.

        The orchestrator releases whole blocks up to :attr:`release_ahead_steps` beyond the
        last step every simulator reported, and the slowest simulator may have reported a block
        before the one it is in: so a producer is at most one block more ahead of anyone (one
        step more than the release is never needed)."""
        return self.release_ahead_steps + self.block_steps

    @property
    def recorder_window(self) -> int:
        """How many steps the recorder may lag behind the simulators' reports: it reports
        once a block too."""
        return self.steps_at_least_one(RECORDER_WINDOW_MIN) + 2 * self.block_steps

    def reports_at(self, step: int, since_report_s: float) -> bool:
        """Whether a simulator (or the recorder) that has just stepped (recorded) ``step``
        reports it: at the end of a block (the run's last step is one), or when
        :data:`REPORT_EVERY_S` passed since its last report."""
        return step == self.block_end(step) or since_report_s >= REPORT_EVERY_S

    @property
    def join_timeout_s(self) -> float:
        """How long the orchestrator waits for every participant to join [s], and everyone who
        joined for the start: :data:`JOIN_TIMEOUT_S`, and the largest pool's set-up (its
        pre-warm-up days and one more for its FMU instances) at
        :data:`JOIN_S_PER_HOUSE_MINUTE` (EnergyPlus houses: :data:`JOIN_S_PER_HOUSE_ENERGYPLUS`
        and :data:`JOIN_S_PER_HOUSE_MINUTE_ENERGYPLUS`), so that a big pool's set-up is not
        taken for a hang."""
        b = minute_bounds(self.scenario)
        minutes = b["first"] - b["prewarm_from"] + MIN_PER_DAY
        pools = [len(p["houses"]) for p in self.participants if p["kind"] == "building_pool"]
        n = max(pools, default=0)
        if self.scenario["houses"]["model"] == "energyplus":
            return JOIN_TIMEOUT_S + n * (
                JOIN_S_PER_HOUSE_ENERGYPLUS + JOIN_S_PER_HOUSE_MINUTE_ENERGYPLUS * minutes
            )
        return JOIN_TIMEOUT_S + JOIN_S_PER_HOUSE_MINUTE * n * minutes

    def start_wait_s(self, timeout_s: float) -> float:
        """How long a service that joined waits for the run's first message [s]: as long as
        the orchestrator waits for the joins (:attr:`join_timeout_s`) and its ``timeout_s``
        more, at least the ``max(3 timeout_s, 30)`` it waits for anything once the run goes."""
        return max(3 * timeout_s, 30.0, self.join_timeout_s + timeout_s) + self.slot_s

    @property
    def warmup_steps(self) -> int:
        """Steps stepped before the first recorded one."""
        return self.record_from - self.first_step

    def step_range(self) -> range:
        """Every step of the run, the warm-up included."""
        return range(self.first_step, self.first_step + self.steps)

    def data_span(self) -> tuple[int, int]:
        """``(lo, hi)``: the stepped minutes (the pools' pre-warm-up included) take their data
        from minutes ``lo .. hi-1``; every service loads its data for exactly this span, so
        they all hold the same values."""
        b = minute_bounds(self.scenario)
        return data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.data, indent=1))

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        return cls(json.loads(Path(path).read_text()))


def minute_bounds(scenario: dict[str, Any]) -> dict[str, int]:
    """The minutes of a run, from the scenario's ``run`` and ``houses`` tables.

    Returns
    -------
    dict
        ``prewarm_from``: first minute the building pools step their houses alone
        (``houses.prewarm_days`` whole days before ``first``); ``first``: first co-simulated
        minute (``start_minute - warmup_min``); ``record_from``: first recorded minute
        (``start_minute``); ``end``: one past the last minute.
    """
    run = scenario["run"]
    start = int(run["start_minute"])
    first = start - int(run.get("warmup_min", 0))
    prewarm = int(scenario.get("houses", {}).get("prewarm_days", 0))
    return {
        "prewarm_from": first - MIN_PER_DAY * prewarm,
        "first": first,
        "record_from": start,
        "end": start + int(run["minutes"]),
    }


def data_span(first_minute: int, minutes: int) -> tuple[int, int]:
    """Data minutes ``lo .. hi-1`` that the minutes ``first_minute ..`` (``minutes`` of them) use
    (:func:`data_minute`)."""
    m = np.arange(first_minute, first_minute + minutes, dtype=np.int64)
    d = np.where(m >= 0, m, m % MIN_PER_DAY)
    return int(d.min()), int(d.max()) + 1


def split_houses(n_houses: int, pools: int) -> list[list[int]]:
    """House ids 1..n split into ``pools`` contiguous blocks as even as possible."""
    bounds = np.linspace(0, n_houses, pools + 1).round().astype(int)
    return [list(range(a + 1, b + 1)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def feeder_of(scenario: dict[str, Any]):
    """The scenario's feeder (built-in or from its file)."""
    from pvcosim.grid.feeders import get_feeder

    return get_feeder(scenario["grid"]["feeder"], scenario["grid"].get("base_dir", "."))


def house_bus_of(scenario: dict[str, Any]) -> np.ndarray:
    feeder = feeder_of(scenario)
    return assign_houses(
        feeder.load_buses, scenario["houses"]["count"], scenario["houses"]["extra_house_buses"]
    )


def make_plan(
    scenario: dict[str, Any],
    run_id: str,
    services: list[dict[str, Any]] | None = None,
    out_dir: str | None = None,
) -> Plan:
    """Resolve a scenario into a plan.

    Parameters
    ----------
    scenario : dict
        A validated scenario (:func:`pvcosim.scenario.load`).
    run_id : str
        The run id (key expressions live under ``pvcosim/<run_id>``).
    services : list of dict, optional
        Explicit participants from a compose file (``name``, ``kind``, ``host``, and ``houses``
        for building pools). Default: every service on host ``local`` and
        ``scenario.deploy.pools`` building pools holding contiguous blocks of houses.
    out_dir : str, optional
        Results folder of the recorder.
    """
    n = scenario["houses"]["count"]
    if not key_safe(run_id):
        raise PlanError(
            [f"run id {run_id!r}: letters, digits, '-' and '_' only, at most 64 characters"],
            "run",
        )
    if services is not None and scenario["deploy"].get("devices"):
        raise PlanError(
            ["deploy.devices is for `pvcosim run`: with a compose file, give each device a "
             "building_pool service of one house and start it yourself"],
            "services",
        )  # fmt: skip
    if services is None:
        services = [{"name": k, "kind": k, "host": "local"} for k in ALWAYS]
        devices = sorted(setting(scenario, "deploy.devices"))
        rest = np.asarray([h for h in range(1, n + 1) if h not in set(devices)], dtype=int)
        pools = scenario["deploy"]["pools"] if len(rest) else 0
        for i, idx in enumerate(split_houses(len(rest), pools), start=1):
            ids = [int(h) for h in rest[np.asarray(idx, dtype=int) - 1]]
            services.append(
                {"name": f"pool-{i}", "kind": "building_pool", "host": "local", "houses": ids}
            )
        for h in devices:  # a device in the loop: a pool of its one house, started by no one
            services.append({"name": f"device-{h}", "kind": "building_pool", "host": "local",
                             "houses": [h], "device": True})  # fmt: skip
    errors = check_services(services, n)
    if errors:
        raise PlanError(errors, "services")
    participants = []
    for svc in services:
        p = {"name": svc["name"], "kind": svc["kind"], "host": svc.get("host", "local")}
        if svc["kind"] == "building_pool":
            p["houses"] = [int(h) for h in svc["houses"]]
            if svc.get("device"):
                p["device"] = True
        if svc["kind"] == "recorder":
            p["out_dir"] = str(svc.get("out_dir") or out_dir or "out")
        participants.append(p)
    data = {
        "run_id": run_id,
        "scenario": scenario,
        "participants": participants,
        "house_bus": house_bus_of(scenario).tolist(),
    }
    return Plan(data)


def check_services(services: list[dict[str, Any]], n_houses: int) -> list[str]:
    """Every problem of a participant list (names, kinds, house coverage)."""
    errors: list[str] = []
    names = [s.get("name") for s in services]
    for name in sorted({x for x in names if names.count(x) > 1 and x}):
        errors.append(f"service {name!r} is declared twice")
    for i, s in enumerate(services):
        where = f"services[{i}] ({s.get('name', '?')})"
        if not s.get("name") or not isinstance(s.get("name"), str):
            errors.append(f"{where}: needs a name")
        elif not key_safe(s["name"]):
            errors.append(f"{where}: name may hold letters, digits, '-' and '_' only")
        elif s["name"] in RESERVED or s["name"].startswith("launcher-"):
            errors.append(f"{where}: name {s['name']!r} is reserved (an identity of its own)")
        host = s.get("host", "local")
        if not isinstance(host, str) or not key_safe(host):
            errors.append(f"{where}: host {host!r} may hold letters, digits, '-' and '_' only")
        if s.get("kind") not in MODULES:
            errors.append(f"{where}: unknown kind {s.get('kind')!r} (known: {', '.join(MODULES)})")
    for kind in ALWAYS:
        count = sum(1 for s in services if s.get("kind") == kind)
        if count != 1:
            errors.append(f"exactly one {kind} is needed, found {count}")
    owner: dict[int, str] = {}
    pools = [s for s in services if s.get("kind") == "building_pool"]
    if not pools:
        errors.append("no building_pool service")
    for s in pools:
        for h in s.get("houses", []):
            if not isinstance(h, int) or not 1 <= h <= n_houses:
                errors.append(f"{s.get('name')}: house {h!r} is not in 1..{n_houses}")
            elif h in owner:
                errors.append(f"house {h} is in both {owner[h]} and {s.get('name')}")
            else:
                owner[h] = s.get("name")
    unowned = [h for h in range(1, n_houses + 1) if h not in owner]
    if unowned and pools:
        errors.append(f"houses {compress_ids(unowned)} are in no building pool")
    return errors


#: Identities of the bus that are not participants (pvcosim/bus/security.py).
RESERVED = ("launcher", "monitor", "router")


def key_safe(name: Any) -> bool:
    """Whether ``name`` can be a part of a key expression and a user name: letters, digits,
    '-' and '_' only (no '/', no wildcard '*' or '$', no ':')."""
    return (
        isinstance(name, str)
        and 0 < len(name) <= 64
        and name.isascii()
        and all(c.isalnum() or c in "-_" for c in name)
    )


def compress_ids(ids: list[int]) -> str:
    """``[1,2,3,7]`` -> ``"1-3,7"``."""
    out, start, prev = [], None, None
    for h in sorted(ids):
        if start is None:
            start = prev = h
        elif h == prev + 1:
            prev = h
        else:
            out.append(f"{start}-{prev}" if prev != start else f"{start}")
            start = prev = h
    if start is not None:
        out.append(f"{start}-{prev}" if prev != start else f"{start}")
    return ",".join(out)


def parse_ids(text: str | list[int]) -> list[int]:
    """``"1-3,7"`` -> ``[1, 2, 3, 7]``; lists pass through."""
    if isinstance(text, list):
        return text
    ids: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            a, b = part.split("-", 1)
            ids.extend(range(int(a), int(b) + 1))
        else:
            ids.append(int(part))
    return ids
