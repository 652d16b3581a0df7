"""Recorder service: writes the results as they arrive (bus, house and system tables).

An observer on the bus, in no stage: it subscribes to the interface variables of every
simulator, and once it holds everything of step k it appends the rows and moves on. At the
end of each block (or when a second passed since the last write) it writes the block's rows
(one record batch per table) and reports the last step written to the orchestrator, which
lets the recorder lag by a bounded number of steps. On
``ctl/stop`` it writes the last part files, merges them, and writes manifest.json and
metrics.json (also when the run was aborted: what was computed is kept).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata
import logging
import os
import platform
import queue
import signal
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.bus import resend, schema, topics
from pvcosim.bus.entry import exit_code, exit_on_signal, ignore_signals, service_bus, start_service
from pvcosim.bus.schema import gather_houses
from pvcosim.bus.transport import Bus
from pvcosim.errors import BusError
from pvcosim.interfaces import FLEX_KW, INPUTS, TOPICS
from pvcosim.plan import Plan
from pvcosim.results.comfort import base_band_c
from pvcosim.results.files import LagLog, read_manifest, write_json, write_manifest
from pvcosim.results.metrics import DailyMetrics, Metrics
from pvcosim.results.tables import TableWriter, cut_tables_after, finalize_tables
from pvcosim.scenario_keys import setting
from pvcosim.schedule import IDLE_REPORT_S
from pvcosim.timebase import S_PER_DAY

log = logging.getLogger("pvcosim.recorder")

#: How often the recorder reads the data waiting in Zenoh's channels [s].
DRAIN_S = 0.02

#: The house table's columns: the houses' fields the simulators' declaration records.
HOUSE_COLUMNS = tuple(n for n, f in TOPICS["houses"].fields.items() if f.recorded)
FLEX_COLUMNS = FLEX_KW
#: The bus table's columns of the phases: their voltages and the unbalance.
PHASE_COLUMNS = ("v_a_pu", "v_b_pu", "v_c_pu", "unbalance_pct")
PACKAGES = (
    "pvcosim",
    "eclipse-zenoh",
    "fmpy",
    "numpy",
    "scipy",
    "msgpack",
    "pvlib",
    "pyarrow",
    "pandas",
)


def package_versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


def bus_rows(minute: int, t_s: int, grid: dict[str, Any]) -> dict[str, np.ndarray]:
    """The bus table's rows of a step: one a bus of the grid's message."""
    nb = len(grid["bus"])
    return {
        "minute": np.full(nb, minute, dtype=np.int64),
        "t_s": np.full(nb, t_s, dtype=np.int64),
        "bus": np.asarray(grid["bus"], dtype=np.int64),
        "v_pu": np.asarray(grid["v_pu"], dtype=float),
        **{c: np.asarray(grid[c], dtype=float) for c in PHASE_COLUMNS},
        "p_load_kw": np.asarray(grid["p_load_kw"], dtype=float),
        "q_load_kvar": np.asarray(grid["q_load_kvar"], dtype=float),
        "p_pv_kw": np.asarray(grid["p_pv_kw"], dtype=float),
        "q_pv_kvar": np.asarray(grid["q_pv_kvar"], dtype=float),
    }


def house_rows(minute: int, t_s: int, houses: dict[str, Any]) -> dict[str, np.ndarray]:
    """The house table's rows of a step: one a house of the pools' messages gathered
    (:func:`~pvcosim.bus.schema.gather_houses`)."""
    nh = len(houses["house"])
    cols = {"minute": np.full(nh, minute, dtype=np.int64),
            "t_s": np.full(nh, t_s, dtype=np.int64),
            "house": houses["house"].astype(np.int64)}  # fmt: skip
    for c in HOUSE_COLUMNS:
        cols[c] = np.asarray(houses[c])
    cols["hvac_mode"] = np.asarray(houses["hvac_mode"], dtype=np.int8)  # +1 cool, -1 heat
    return cols


def system_row(
    minute: int,
    t_s: int,
    grid: dict[str, Any],
    flex: dict[str, Any] | None,
    weather: dict[str, Any],
    record_names: Iterable[str],
) -> dict[str, np.ndarray]:
    """The system table's row of a step: the grid's regulator taps, control voltage and
    linearisation errors, the controller's message (``flex``, None between its periods) with
    its strategy's ``record_names`` as ``ctl_`` columns, and the step's weather."""
    tap = grid.get("tap")
    sys_cols = {
        "minute": np.array([minute], dtype=np.int64),
        "t_s": np.array([t_s], dtype=np.int64),
        "tap": np.array([tap if tap is not None else np.nan], dtype=float),
        "tap_moves": np.array([int(grid.get("tap_moves") or 0)], dtype=np.int64),
        "tap_backstop": np.array([int(grid.get("tap_backstop") or 0)], dtype=np.int64),
        # an OpenDSS feeder's regulators, one column each (the same names every step)
        **{f"tap_{n}": np.array([t], dtype=float) for n, t in (grid.get("taps") or {}).items()},
        **{
            f"cap_{n}": np.array([x], dtype=float)
            for n, x in (grid.get("capacitors") or {}).items()
        },
        "v_control_pu": np.array([grid["v_control_pu"]], dtype=float),
        "lin_err_max_pu": np.array([grid["lin_err_max_pu"]], dtype=float),
        "lin_err_mean_pu": np.array([grid["lin_err_mean_pu"]], dtype=float),
    }
    # Between the controller's periods its columns are NaN (it did not act) and its
    # counts 0; the strategy's own columns are known from its first message
    # (Recorder._learn_record_names).
    for c in FLEX_COLUMNS:
        sys_cols[c] = np.array([np.nan if flex is None else flex[c]], dtype=float)
    exhausted = None if flex is None else flex.get("exhausted")
    sys_cols["flex_exhausted"] = np.array([np.nan if exhausted is None else exhausted], dtype=float)
    refused = {} if flex is None else flex["refused"]
    sys_cols["cmd_refused"] = np.array(
        [int(refused.get("hvac", 0)) + int(refused.get("dhw", 0))], dtype=np.int64
    )
    sys_cols["sp_clipped"] = np.array([int(refused.get("setpoint", 0))], dtype=np.int64)
    record = {} if flex is None else flex["record"]
    for name in record_names:
        sys_cols[f"ctl_{name}"] = np.array([record.get(name, np.nan)], dtype=float)
    sys_cols["ghi_w_m2"] = np.array([weather["ghi_w_m2"]], dtype=float)
    sys_cols["t_out_c"] = np.array([weather["t_out_c"]], dtype=float)
    return sys_cols


class DeferredExit:
    """A ``with`` block that a SIGTERM/SIGINT does not cut short: the signal's SystemExit is
    raised when the block ends. ``install()`` replaces the service's handlers (which raise
    SystemExit at any bytecode) once; entering and leaving the block only flips a flag."""

    def __init__(self):
        self.inside = False
        self.signum: int | None = None

    def install(self) -> None:
        for s in (signal.SIGTERM, signal.SIGINT):
            signal.signal(s, self._handler)

    def _handler(self, signum: int, frame: Any) -> None:
        if self.inside:
            self.signum = signum
        else:
            exit_on_signal(signum, frame)

    def __enter__(self) -> DeferredExit:
        self.inside = True
        return self

    def __exit__(self, *exc: object) -> None:
        self.inside = False
        if self.signum is not None and exc[0] is None:
            signum, self.signum = self.signum, None
            raise SystemExit(128 + signum)


class Recorder:
    def __init__(self, bus: Bus, plan: Plan, out_dir: Path):
        self.bus = bus
        self.plan = plan
        self.out = out_dir
        self.out.mkdir(parents=True, exist_ok=True)
        self.expected = {(t, s) for t, kind in INPUTS["recorder"] for s in plan.names_of(kind)}
        #: record.every_s: a row every so many seconds (0: every step)
        self.every_s = int(setting(plan.scenario, "record.every_s"))
        self.pending: dict[int, dict[tuple[str, str], dict]] = {}
        self.next_step = plan.clock.first_step
        self.stop_seen: dict[str, Any] | None = None  # a stop that came after an own error
        self.write_error: str | None = None
        self.check = schema.InboundCheck(
            plan, "recorder", plan.schedule.recorder_window + plan.schedule.ahead_steps
        )
        self.reported_at = time.monotonic()
        self.written = plan.clock.first_step - 1  # the last step in the files (and reported)
        self.whole_step = DeferredExit()
        self.whole_step.install()
        self.status_sub = None
        self.record_names: list[str] | None = None
        self.writers = {t: TableWriter(self.out, t) for t in ("bus", "house", "system")}
        self.daily = DailyMetrics(self.out / "days.csv", plan.clock.step_s)
        #: a paced run's lag per step (realtime.csv; results.LagLog)
        self.lags = (
            LagLog(self.out / "realtime.csv", plan.clock.step_s) if plan.clock.realtime else None
        )
        self.day: int | None = None  # the day being recorded (t_s // 86400)
        #: A resumed recorder's cut, ``(t_s, day)``, not made yet (:meth:`_take_up_tables`).
        self.cut_after: tuple[int, int | None] | None = None
        sc = plan.scenario
        self.metrics = Metrics(
            plan.n_houses,
            sc["houses"]["deadband_c"],
            sc["grid"]["svr"]["enabled"],
            sc["grid"]["monitored_bus"],
            sc["houses"]["dhw_deadband_c"],
            auto_range_c=(
                (sc["houses"]["hvac_heating_setpoint_c"], sc["houses"]["hvac_setpoint_c"])
                if sc["houses"]["hvac_mode"] == "auto"
                else None
            ),
            step_s=plan.clock.step_s,
            base_band_c=base_band_c(sc),
        )
        if plan.checkpoints.resume_step is not None:
            self._resume(
                plan.checkpoints.resume_step
            )  # may replace the writers, metrics and the day
            return
        (self.out / "realtime.csv").unlink(missing_ok=True)  # of an earlier run
        self.manifest: dict[str, Any] = {
            "run_id": plan.run_id,
            "scenario": sc,
            "seed": sc["run"]["seed"],
            "packages": package_versions(),
            "participants": plan.participants,
            "services": None,
            "weather_source": None,
            "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "status": "running",
            # who writes this folder: `pvcosim recover` tells a dead recorder from a live one
            "recorder": {"host": platform.node(), "pid": os.getpid()},
        }
        write_manifest(self.out, self.manifest)

    def _checkpoint(self, k: int) -> None:
        """Before recording ``k + 1``: the metrics, the day and the strategy's columns (the
        tables hold every step up to ``k``: a resume cuts them there, their schema with
        them)."""
        from pvcosim import checkpoint

        state = {"metrics": self.metrics, "daily": self.daily, "day": self.day,
                 "record_names": self.record_names}  # fmt: skip
        checkpoint.save_state(
            self.plan.checkpoints.checkpoint_dir, k, self.bus.name, "recorder", state
        )

    def _resume(self, k: int) -> None:
        """Take up the checkpoint of step ``k``: the metrics of then, the manifest kept (with
        this resume added), the tables to be cut after ``k`` when the first step after it is
        recorded (:meth:`_take_up_tables`): a resume that fails before (a service that cannot
        take up its state) leaves every recorded minute. The launcher verified every file of
        the checkpoint before any service started; the recorder's own is checked again here,
        before it is unpickled."""
        from pvcosim import checkpoint

        try:
            info = checkpoint.read_complete(self.plan.checkpoints.checkpoint_dir, k)
            saved = checkpoint.load(self.plan.checkpoints.checkpoint_dir, k, self.bus.name, info)[
                "state"
            ]
        except checkpoint.CheckpointError as exc:  # before the tables are touched
            raise BusError(f"{self.bus.name}: cannot resume: {exc}") from None
        self.metrics, self.daily, self.day = saved["metrics"], saved["daily"], saved["day"]
        self.daily.path = self.out / "days.csv"
        self.record_names = saved["record_names"]
        try:
            self.manifest = read_manifest(self.out)
        except (OSError, ValueError) as exc:
            raise BusError(f"{self.bus.name}: cannot resume in {self.out}: {exc}") from None
        self.cut_after = (self.plan.clock.t_s(k), self.day)
        self.next_step = k + 1
        self.written = k
        self.manifest.setdefault("resumed", []).append(
            {
                "after_minute": k,
                "run_id": self.plan.run_id,
                "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "participants": self.plan.participants,
            }  # fmt: skip
        )
        self.manifest.update(status="running", participants=self.plan.participants,
                             recorder={"host": platform.node(), "pid": os.getpid()})  # fmt: skip
        for key in ("abort_reason", "finished_utc"):
            self.manifest.pop(key, None)
        write_manifest(self.out, self.manifest)

    def _take_up_tables(self) -> None:
        """A resumed recorder about to record its first step: cut the tables after the
        checkpoint's step (:func:`cut_tables_after`) now. The orchestrator released the step
        only once every participant had joined, each after taking up its checkpoint."""
        if self.cut_after is None:
            return
        t_s, day = self.cut_after
        self.writers = cut_tables_after(self.out, t_s, day)
        self.cut_after = None
        for key in ("rows", "tables"):  # of the stopped run's tables
            self.manifest.pop(key, None)

    def wire(self) -> None:
        run = self.plan.run_id
        # The data wait in Zenoh's channels and are read every DRAIN_S (the recorder is on no
        # one's critical path: no Python wakes per message while the simulators step). Their
        # number is bounded: the orchestrator releases at most the window and the lookahead
        # beyond the recorder's last report, one message a step (or a block) per sender.
        span = (
            self.plan.schedule.recorder_window
            + self.plan.schedule.ahead_steps
            + self.plan.schedule.block_steps
        )
        for topic, kind in sorted(set(INPUTS["recorder"])):
            capacity = 2 * span * max(1, len(self.plan.names_of(kind)))
            self.bus.subscribe_fifo(topics.data_all(run, topic), "data", capacity)
        # Only for the start event (the roster); dropped once it came, so the per-step status
        # is not delivered here for nothing.
        self.status_sub = self.bus.subscribe(topics.status(run), "status")
        self.bus.subscribe(topics.stop(run), "stop")
        # With history: a participant that joins after the orchestrator declared its token
        # still learns of it, so it also sees it vanish when the router dies (without, only
        # those that subscribed first did, and a late one waited for its backstop timeout).
        self.bus.watch_liveliness(f"{topics.base(run)}/alive/orchestrator/**", "orch", history=True)
        self.bus.watch_liveliness(topics.router_alive(run), "router", history=True)
        self.bus.announce()

    def _record(self, k: int, got: dict[tuple[str, str], dict]) -> None:
        """Step ``k``'s messages (``got[(topic, sender)]``) into the metrics and, at a step
        whose rows are written, into the tables."""
        by_topic: dict[str, dict[str, dict]] = {}
        for (t, s), msg in got.items():
            by_topic.setdefault(t, {})[s] = self.check.complete(t, s, msg)
        grid = next(iter(by_topic["grid"].values()))
        # the controller's of this step; None between its periods (it acts once a period)
        flex = next(iter(by_topic.get("flex", {}).values()), None)
        weather = by_topic["weather"]["orchestrator"]
        houses = gather_houses(by_topic["houses"])
        if k < self.plan.clock.record_from:  # warm-up: not recorded, only the state carried on
            self.metrics.warm_up(houses)
            return
        t_s = self.plan.clock.t_s(k)
        minute = t_s // 60  # the minute the step starts in
        day = t_s // S_PER_DAY
        if day != self.day:  # a new day: the last one's streams become its Parquet files
            for w in self.writers.values():
                w.roll(day)
            self.daily.end(self.metrics)
            self.daily.start(day, self.metrics)
            self.day = day
        self.metrics.add(minute, grid, houses, flex)  # every step, written or not
        self.daily.add(grid, houses)
        if self.every_s and t_s % self.every_s:
            return  # record.every_s: not a step whose rows are written
        self.writers["bus"].append(bus_rows(minute, t_s, grid))
        self.writers["house"].append(house_rows(minute, t_s, houses))
        self.writers["system"].append(
            system_row(minute, t_s, grid, flex, weather, self.record_names or ())
        )

    def _learn_record_names(self) -> bool:
        """The strategy's record names (the system table's ``ctl_`` columns, fixed by its
        first row) from the first ``flex`` message held; False while none came yet (a
        controller that acts once a period may first act some steps after the first
        recorded one: the recorder then holds those steps back, at most a period)."""
        held = [(k, g) for k, g in self.pending.items() if any(t == "flex" for t, _ in g)]
        if not held:
            return False
        _, got = min(held, key=lambda kg: kg[0])
        flex = next(m for (t, _s), m in got.items() if t == "flex")
        self.record_names = sorted(flex["record"])
        return True

    def _expected_at(self, k: int) -> set[tuple[str, str]]:
        """What the recorder holds of step ``k`` before it writes it: every input, less the
        outputs of a simulator that does not act at ``k`` (the controller between its
        periods)."""
        return {(t, s) for t, s in self.expected if self.plan.schedule.produces_at(s, k)}

    def _drain(self, report: bool = True) -> None:
        """Record every complete step in order. A SIGTERM waits until the step in hand is
        written whole (a step half in the tables would be worse than one missing)."""
        while True:
            got = self.pending.get(self.next_step)
            if got is None or not self._expected_at(self.next_step) <= set(got):
                return
            if self.record_names is None and not self._learn_record_names():
                return  # the strategy's columns come with the controller's first message
            k = self.next_step
            with self.whole_step:
                self._take_up_tables()
                if self.plan.checkpoints.saves_checkpoint(k - 1):
                    self._flush()  # the tables hold every step up to the checkpoint's
                    self._checkpoint(k - 1)
                self._record(k, got)
                del self.pending[k]
                self.next_step += 1
                if self.plan.schedule.reports_at(k, time.monotonic() - self.reported_at):
                    self._write(report)

    def _write(self, report: bool = True) -> None:
        """Write the steps recorded since the last write (one record batch per table) and
        report the last of them: it and every one before it is in the files."""
        self._flush()
        self.reported_at = time.monotonic()
        k = self.next_step - 1
        if report and k > self.written:
            self.bus.publish(topics.report(self.plan.run_id, self.bus.name), k, {"status": "ok"})
        self.written = k

    def _flush(self) -> None:
        """Write the steps recorded since the last flush (one record batch per table)."""
        for w in self.writers.values():
            w.flush()

    def _pull(self, puller: resend.Puller, now: float) -> None:
        """Ask for what the step in hand still lacks (:mod:`pvcosim.bus.resend`)."""
        run, k = self.plan.run_id, self.next_step
        have = self.pending.get(k, {})
        wanted = sorted((topics.data(run, t, s), k) for t, s in self._expected_at(k) - set(have))
        if self.pending or k > self.plan.clock.first_step:
            resend.log_asks(log, self.bus.name, wanted, now - puller.wait_began)
        puller.pull(wanted, now)

    def _take(self, key: str, msg: dict[str, Any]) -> None:
        topic, sender = topics.topic_and_sender(key)
        for step, m in self.check.messages(key, msg, self.next_step):
            schema.keep_once(self.pending.setdefault(step, {}), (topic, sender), m, key, step)

    def run(self, idle_s: float, before_s: float) -> dict[str, Any]:
        """Record until the stop; ``idle_s``: how long nothing may come once the run started,
        ``before_s`` before (``Schedule.start_wait_s``). Control messages wake the recorder at
        once; the data are read every :data:`DRAIN_S` (and before a control message is
        handled, so a stop finds every step sent before it)."""
        self.wire()
        since = time.monotonic()
        puller = resend.Puller(self.bus.pull, after_s=resend.PULL_AFTER_S + self.plan.clock.slot_s)
        while True:
            started = self.next_step > self.plan.clock.first_step or self.pending
            limit = idle_s if started else before_s
            left = max(0.0, since + limit - time.monotonic())
            try:
                item = self.bus.get(timeout=min(left, DRAIN_S))
            except queue.Empty:
                item = None
            data = self.bus.drain()
            if item is not None and item[0] == "pulled":
                data.append(item)
                item = None
            if data or item is not None:
                since = time.monotonic()
            try:
                before = self.next_step
                for tag, key, msg in data:
                    if puller.screen(tag, key, msg, self.next_step):
                        self._take(key, msg)
                self._drain()
                now = time.monotonic()
                if self.next_step > before:
                    puller.progress(now)
                elif puller.due(now):
                    self._pull(puller, now)
                held = self.next_step - 1 > self.written  # recorded, not yet written
                if held and since + IDLE_REPORT_S < time.monotonic():
                    with self.whole_step:
                        self._write()  # nothing came for a while: write what is held
                if item is None:
                    if time.monotonic() - since >= limit:
                        raise BusError(f"{self.bus.name}: nothing on the bus for {limit:g} s")
                    continue
                tag, key, msg = item
                if tag in ("status", "stop"):
                    sch = schema.status_schema(msg) if tag == "status" else schema.STOP
                    self.check.control(key, msg, sch)
            except (schema.MessageError, OSError) as exc:
                raise self._fail(exc) from None
            if tag == "status":
                self._on_status(msg)
            elif tag == "stop":
                return msg
            elif tag in ("orch", "router") and msg == "leave":
                who = "orchestrator" if tag == "orch" else "router"
                raise BusError(f"{self.bus.name}: the {who} left the run")

    def _fail(self, exc: schema.MessageError | OSError) -> BusError:
        """Report ``exc`` (a message refused, or the results not written) to the orchestrator
        and wait for its stop (kept as :attr:`stop_seen`); the error to raise."""
        if isinstance(exc, OSError):
            self.write_error = f"cannot write the results in {self.out}: {exc}"
            detail = (
                f"{self.bus.name}: {self.write_error} ({self.plan.clock.step_text(self.next_step)})"
            )
        else:
            detail = f"{self.bus.name}: {exc}"
        self.bus.publish(
            topics.report(self.plan.run_id, self.bus.name),
            self.next_step,
            {"status": "error", "error": detail},
        )
        self.stop_seen = self._await_stop(10.0)
        return BusError(detail)

    def _on_status(self, msg: dict[str, Any]) -> None:
        """The orchestrator's ``ctl/status``: the start's roster and weather source into the
        manifest; in a paced run, each step's lag into realtime.csv."""
        if msg.get("event") == "start":
            self.manifest["services"] = msg.get("roster")
            self.manifest["weather_source"] = msg.get("weather_source")
            write_manifest(self.out, self.manifest)
            if self.status_sub is not None and self.lags is None:
                self.status_sub.undeclare()  # the step statuses matter only when paced
                self.status_sub = None
        elif self.lags is not None and "lag_s" in msg:
            try:
                self.lags.add(msg["step"], msg["release_late_s"], msg["lag_s"])
            except OSError as exc:
                log.error("%s: cannot write realtime.csv: %s", self.bus.name, exc)

    def _await_stop(self, seconds: float) -> dict[str, Any] | None:
        """The orchestrator's stop, if it comes within ``seconds`` (after an error report:
        leaving at once could let the orchestrator see this recorder leave before it reads
        the report, and name the wrong cause)."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            try:
                tag, _key, msg = self.bus.get(timeout=left)
            except queue.Empty:
                return None
            if tag == "stop" and isinstance(msg, dict):
                return msg
            if tag in ("orch", "router") and msg == "leave":
                return None
        return None

    def finish(self, stop: dict[str, Any] | None, error: str | None = None) -> None:
        """Write what is left and the manifest; ``error``: why the recorder itself stopped."""
        # Writing the files must not be cut short by the launcher's SIGTERM (it arrives while
        # every service shuts down); a recorder stuck here is still SIGKILLed after the grace.
        ignore_signals()
        # Whatever has arrived is recorded: complete steps still queued or pending (unless
        # writing is what failed).
        if self.write_error is None:
            try:
                for _tag, key, msg in self.bus.drain():
                    self._take(key, msg)
                self._drain(report=False)
            except schema.MessageError as exc:
                log.error("%s: not recorded: %s", self.bus.name, exc)
            except OSError as exc:
                self.write_error = f"cannot write the results in {self.out}: {exc}"
        # a resume that recorded no step leaves the tables, days.csv and metrics.json as the
        # stopped run left them
        untouched = self.cut_after is not None
        rows = self.manifest.get("rows") if untouched else self._close_tables()
        if untouched:
            with contextlib.suppress(OSError):  # made by the writers of __init__, if empty
                (self.out / "parts").rmdir()
        ok = bool(stop and stop.get("ok")) and self.write_error is None
        self.manifest["status"] = "completed" if ok else "aborted"
        if not ok:
            reason = stop.get("reason") if stop else None
            self.manifest["abort_reason"] = (
                self.write_error
                or reason
                or error
                or "the recorder was stopped before the run ended (no stop from the orchestrator)"
            )
        if stop and stop.get("roster"):
            self.manifest["services"] = stop["roster"]
        self.manifest["rows"] = rows
        paced = None if self.lags is None else self.lags.summary()
        if self.lags is not None:
            self.lags.close()
            self.manifest["realtime"] = {
                "factor": self.plan.clock.realtime,
                "slot_s": self.plan.clock.slot_s,
                "tolerance_s": self.plan.clock.realtime_tolerance_s,
                **(paced or {"steps": 0}),
            }
        self.manifest["finished_utc"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        try:
            write_manifest(self.out, self.manifest)
            metrics = self.metrics.as_dict(stop.get("wall_s") if stop else None,
                                           self.plan.checkpoints.resume_wall_s)  # fmt: skip
            if paced is not None:  # how far behind the wall clock the run fell, and when
                for key in ("lag_max_s", "lag_max_step", "lag_max_t_s"):
                    metrics[f"realtime_{key}"] = paced[key]
            if not untouched:
                write_json(self.out / "metrics.json", metrics)
        except OSError as exc:
            log.error("%s: cannot write manifest.json or metrics.json: %s", self.bus.name, exc)

    def _close_tables(self) -> dict[str, int] | None:
        """Write the last part files and the last day's row, merge the tables; returns their
        rows (None: not merged, the manifest then says what to do)."""
        for w in self.writers.values():
            try:
                w.close()
            except OSError as exc:
                log.error("%s: %s", self.bus.name, exc)
        try:
            self.daily.end(self.metrics)  # the last day, however far it got
        except OSError as exc:
            log.error("%s: cannot write days.csv: %s", self.bus.name, exc)
        try:
            return finalize_tables(self.out)
        except OSError as exc:
            self.manifest["tables"] = (
                f"not merged ({exc}): the complete steps are in parts/; "
                f"`pvcosim recover {self.out}` merges them once there is room"
            )
            return None


def record(args: argparse.Namespace, plan: Plan) -> int:
    """Record the run into the participant's ``out_dir`` and write what it holds however the
    run ends; the exit code (a resume it cannot take up raises :class:`BusError`: nothing was
    written)."""
    out = Path(plan.participant(args.name)["out_dir"])
    stop = error = None
    with service_bus(args, plan) as bus:
        rec = Recorder(bus, plan, out)
        try:
            stop = rec.run(idle_s=max(3 * args.timeout, 30.0) + plan.clock.slot_s,
                           before_s=plan.schedule.start_wait_s(args.timeout))  # fmt: skip
        except BusError as exc:
            log.error("%s", exc)  # before finish() writes the files (exit_code would after)
            error = str(exc)
            return 1
        finally:
            rec.finish(stop or rec.stop_seen, error)
    return 0


def main(argv: list[str] | None = None) -> int:
    args, plan = start_service("pvcosim-recorder", argv)
    return exit_code(args, lambda: record(args, plan))


if __name__ == "__main__":
    sys.exit(main())
