"""The run's schedule: who acts, publishes, reports and is released when.

The simulators step in the stages of ``schedule.stages``, each at its own period
(:meth:`Schedule.acts_at`); the orchestrator releases the steps in blocks of
``schedule.block_min`` minutes ahead of the slowest report (:attr:`Schedule.release_ahead_steps`),
and the simulators with no feedback loop send a block's outputs in one message
(:attr:`Schedule.batched_kinds`). Made by :class:`pvcosim.plan.Plan` from its scenario, its
participants and its :class:`~pvcosim.timebase.Clock`.
"""

from __future__ import annotations

import functools
from typing import Any

from pvcosim.interfaces import inputs_of
from pvcosim.scenario_keys import setting
from pvcosim.timebase import MIN_PER_DAY, Clock, minute_bounds

#: How many minutes the recorder may lag behind the simulation besides two blocks
#: (:attr:`Schedule.recorder_window`; the orchestrator holds the release back beyond that).
RECORDER_WINDOW_MIN = 30

#: A simulator reports its progress at the end of every block and, within a long block, at
#: least this often [s] (the orchestrator's timeout counts from the last report it heard).
REPORT_EVERY_S = 1.0

#: A simulator that has waited this long for its inputs reports the minutes it stepped since
#: its last report [s]: so the orchestrator, should the run stall, knows where everyone is and
#: names the one the others wait on. The recorder, idle as long, writes what it holds.
IDLE_REPORT_S = 0.2


#: The orchestrator waits this long for every participant to join [s], and more for the
#: building pools' set-up (:attr:`Schedule.join_timeout_s`).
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


class Schedule:
    """Who acts, publishes, reports and is released when.

    Parameters
    ----------
    scenario : dict
        A validated scenario; its ``schedule`` table (``stages``, ``block_min``,
        ``lookahead_min``), ``controller.period_s``, the inputs of every simulator
        (:func:`pvcosim.interfaces.inputs_of`) and ``houses`` (model, pre-warm-up days).
    participants : list of dict
        The run's participants (``name``, ``kind``, and ``houses`` for building pools).
    clock : Clock
        The run's time.
    """

    def __init__(self, scenario: dict[str, Any], participants: list[dict[str, Any]], clock: Clock):
        self.scenario = scenario
        self.participants = participants
        self.clock = clock
        #: The simulator kinds of every stage, in order (``schedule.stages``).
        self.stages: list[list[str]] = scenario["schedule"]["stages"]
        self._kind_of = {p["name"]: p["kind"] for p in participants}

    def stage_of(self, kind: str) -> int | None:
        """Stage index of a simulator kind; -1 for the orchestrator; None for observers."""
        if kind == "orchestrator":
            return -1
        for i, stage in enumerate(self.stages):
            if kind in stage:
                return i
        return None

    @functools.cached_property
    def controller_period_s(self) -> int:
        """How often the controller acts [s] (``controller.period_s``; 0: every minute, or
        every step where steps are longer)."""
        p = int(setting(self.scenario, "controller.period_s") or 0)
        return p if p > 0 else max(60, self.clock.step_s)

    def period_s_of(self, kind: str) -> int:
        """How often a simulator ``kind`` steps [s]: the controller every
        :attr:`controller_period_s`, every other one every step."""
        return self.controller_period_s if kind == "controller" else self.clock.step_s

    def acts_at(self, kind: str, step: int) -> bool:
        """Whether a simulator ``kind`` steps (and publishes) at ``step``: at the end of each
        of its periods, counted from the scenario's minute 0 (a controller of 60 s at 1-s steps
        acts at steps 59, 119, ...; its commands take effect from the next step on). Every
        simulator acts at every step when its period is the step."""
        p = self.period_s_of(kind)
        step_s = self.clock.step_s
        return p == step_s or (int(step) + 1) * step_s % p == 0

    def produces_at(self, sender: str, step: int) -> bool:
        """Whether participant ``sender`` publishes its outputs of ``step`` (the orchestrator
        its weather of every step)."""
        kind = self._kind_of.get(sender)
        return kind is None or kind == "orchestrator" or self.acts_at(kind, step)

    @property
    def block_steps(self) -> int:
        """Steps of one release block (``schedule.block_min`` minutes, at least one step): the
        orchestrator sends the weather of a block in one message and the simulators report
        once a block. One step in a paced run (``run.realtime``): each step is released at its
        own slot."""
        if self.clock.realtime > 0:
            return 1
        return self.clock.steps_at_least_one(int(self.scenario["schedule"].get("block_min", 1)))

    def block_end(self, step: int) -> int:
        """The last step of the block that holds ``step``: blocks of :attr:`block_steps`
        steps counted from the clock's ``first_step``, the last one cut at the run's end (a
        resumed run keeps the same blocks; its first one starts at the step it resumes with)."""
        b = self.block_steps
        first = self.clock.first_step
        end = first + ((step - first) // b + 1) * b - 1
        return min(end, self.clock.last_step)

    def _simulator_kinds(self) -> set[str]:
        """The kinds of the participants that simulate (neither orchestrator nor recorder)."""
        return {p["kind"] for p in self.participants} - {"orchestrator", "recorder"}

    def _data_edges(self) -> set[tuple[str, str]]:
        """``(producer kind, consumer kind)`` of every input between two simulators."""
        kinds = self._simulator_kinds()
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

        # A batch holds consecutive steps: one that acts once a period sends step by step.
        return frozenset(
            k
            for k in self._simulator_kinds()
            if not reaches(k, k) and self.period_s_of(k) == self.clock.step_s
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
        lookahead = self.clock.steps_in(int(self.scenario["schedule"]["lookahead_min"]))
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
        return self.clock.steps_at_least_one(RECORDER_WINDOW_MIN) + 2 * self.block_steps

    def reports_at(self, step: int, since_report_s: float) -> bool:
        """Whether a simulator (or the recorder) that has just stepped (recorded) ``step``
        reports it: at the end of a block (the run's last step is one), or when
        :data:`REPORT_EVERY_S` passed since its last report (``since_report_s`` [s])."""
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
        [s] more, at least the ``max(3 timeout_s, 30)`` it waits for anything once the run
        goes, and a paced run's slot more."""
        return max(3 * timeout_s, 30.0, self.join_timeout_s + timeout_s) + self.clock.slot_s
