"""The compose-style launcher: start a service set as processes, watch it, stop it.

``pvcosim run SCENARIO`` starts every service on this machine with an embedded Zenoh router;
``pvcosim up COMPOSE --host NAME`` starts only the services a compose file places on host NAME
(and the router, if that host holds it), so one compose file runs the set across machines.

The launcher owns the processes it starts: it stops all of them however the run ends (success,
a service error, a service that died, Ctrl-C), first politely (SIGTERM) and then for sure
(SIGKILL), and it reports which service stopped the run and why.
"""

from __future__ import annotations

import queue
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from pvcosim.bus import topics
from pvcosim.bus.config import DEFAULT_ROUTER, open_session, zenoh_config
from pvcosim.bus.participant import Bus
from pvcosim.plan import Plan, PlanError, make_plan, parse_ids
from pvcosim.scenario import ScenarioError, load
from pvcosim.services.recorder.results import finalize_tables
from pvcosim.services.registry import MODULES

GRACE_S = 5.0


class LaunchError(RuntimeError):
    """The run failed; the message names the service and the minute."""


@dataclass
class Child:
    name: str
    kind: str
    proc: subprocess.Popen
    log_path: Path

    def tail(self, lines: int = 12) -> str:
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join("    | " + line for line in text[-lines:])


@dataclass
class Progress:
    total: int
    enabled: bool = True
    tty: bool = field(default_factory=lambda: sys.stderr.isatty())
    last_pct: int = -1

    def update(self, done: int, wall_s: float) -> None:
        if not self.enabled or self.total <= 0:
            return
        pct = int(100 * done / self.total)
        if self.tty:
            width = 30
            fill = int(width * done / self.total)
            bar = "#" * fill + "." * (width - fill)
            sys.stderr.write(f"\r  [{bar}] minute {done}/{self.total}  {wall_s:6.1f} s")
            sys.stderr.flush()
        elif pct // 10 != self.last_pct // 10:
            sys.stderr.write(f"  {pct:3d}% minute {done}/{self.total}  {wall_s:.1f} s\n")
        self.last_pct = pct

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def spawn(
    plan_path: Path,
    spec: dict[str, Any],
    router: str,
    log_dir: Path,
    log_level: str,
    timeout_s: float,
) -> Child:
    log_dir.mkdir(parents=True, exist_ok=True)
    log_path = log_dir / f"{spec['name']}.log"
    cmd = [
        sys.executable,
        "-P",  # never import pvcosim from the working directory (a source checkout)
        "-m",
        MODULES[spec["kind"]],
        "--plan",
        str(plan_path),
        "--name",
        spec["name"],
        "--router",
        router,
        "--log-level",
        log_level,
        "--timeout",
        str(timeout_s),
    ]
    with open(log_path, "wb") as log_file:
        proc = subprocess.Popen(
            cmd,
            stdout=log_file,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    return Child(spec["name"], spec["kind"], proc, log_path)


def stop_children(children: list[Child], grace_s: float = GRACE_S) -> None:
    """SIGTERM every live child, wait up to ``grace_s``, then SIGKILL what is left."""
    for c in children:
        if c.proc.poll() is None:
            c.proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + grace_s
    for c in children:
        left = max(0.0, deadline - time.monotonic())
        try:
            c.proc.wait(timeout=left)
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()


def supervise(
    plan: Plan,
    plan_path: Path,
    specs: list[dict[str, Any]],
    router: str,
    *,
    host_router: bool,
    log_dir: Path,
    log_level: str,
    timeout_s: float,
    progress: bool,
) -> dict[str, Any]:
    """Start ``specs`` as processes and watch them until the run stops.

    Returns the orchestrator's stop message; raises :class:`LaunchError` on failure.
    """
    conf = (
        zenoh_config("router", listen=[router])
        if host_router
        else zenoh_config("client", connect=[router], connect_timeout_s=timeout_s)
    )
    children: list[Child] = []
    bar = Progress(plan.minutes, enabled=progress)
    failure: str | None = None
    stop_msg: dict[str, Any] | None = None
    minute_done = 0
    try:
        session_cm = open_session(conf)
    except zenoh.ZError as exc:
        what = f"listen on {router}" if host_router else f"reach the router at {router}"
        raise LaunchError(
            f"launcher: cannot {what}: {exc} (another run on that port? see --router)"
        ) from None

    def on_signal(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        with session_cm as session:
            bus = Bus(session, plan.run_id, "launcher")
            if progress:  # the per-minute status only feeds the progress bar
                bus.subscribe(topics.status(plan.run_id), "status")
            bus.subscribe(topics.stop(plan.run_id), "stop")
            for spec in specs:
                children.append(spawn(plan_path, spec, router, log_dir, log_level, timeout_s))
            dead_since: float | None = None
            while True:
                try:
                    tag, _key, msg = bus.get(timeout=0.2)
                    if tag == "status" and msg.get("event") == "minute":
                        minute_done = msg["minute"] - plan.first_minute + 1
                        bar.update(minute_done, msg["wall_s"])
                    elif tag == "stop":
                        stop_msg = msg
                        if not msg.get("ok"):
                            failure = msg.get("reason", "run aborted")
                        break
                except queue.Empty:
                    pass
                exited = [c for c in children if c.proc.poll() is not None]
                if exited and failure is None:
                    bad = [c for c in exited if c.proc.returncode != 0]
                    first = (bad or exited)[0]
                    if bad or first.kind != "recorder":
                        code = first.proc.returncode
                        how = (
                            f"killed by signal {-code}" if code < 0 else f"exited with code {code}"
                        )
                        failure = (
                            f"service {first.name} ({first.kind}, pid {first.proc.pid}) {how} "
                            f"near minute {plan.first_minute + minute_done}\n{first.tail()}"
                        )
                        dead_since = time.monotonic()
                if failure is not None and dead_since is not None:
                    # Give the orchestrator a moment to name the failure itself, then stop.
                    if time.monotonic() - dead_since > 2.0 or all(
                        c.proc.poll() is not None for c in children
                    ):
                        break
            if stop_msg is not None:
                deadline = time.monotonic() + timeout_s
                while time.monotonic() < deadline and any(c.proc.poll() is None for c in children):
                    time.sleep(0.05)
    except KeyboardInterrupt as exc:
        failure = f"interrupted ({exc.args[0] if exc.args else 'SIGINT'})"
    finally:
        bar.close()
        stop_children(children)
        for s, handler in previous.items():
            signal.signal(s, handler)
    if failure is not None:
        raise LaunchError(failure)
    assert stop_msg is not None
    return stop_msg


def check_weather(s: dict[str, Any]) -> None:
    """Build the run's weather once before anything starts: a bad or short file is reported
    as a scenario problem, not as an orchestrator that dies at start-up."""
    from pvcosim.physics.weather import load_weather

    minutes = s["run"]["start_minute"] + s["run"]["minutes"]
    try:
        load_weather(dict(s["weather"]), s["run"]["seed"], minutes)
    except (ValueError, OSError) as exc:
        raise ScenarioError([f"weather: {exc}"], "scenario") from None


def run_scenario(
    scenario_path: str | Path,
    out_dir: str | Path | None,
    *,
    router: str = DEFAULT_ROUTER,
    overrides: dict[str, Any] | None = None,
    run_id: str | None = None,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
) -> Path:
    """``pvcosim run``: every service on this machine; returns the results folder."""
    from pvcosim.fmus.build import build_house_fmu, build_stepper

    s = load(scenario_path, overrides)
    check_weather(s)
    run_id = run_id or s["run"]["name"]
    out = Path(out_dir or Path("out") / run_id).resolve()
    out.mkdir(parents=True, exist_ok=True)
    plan = make_plan(s, run_id, out_dir=str(out))
    plan_path = out / "plan.json"
    plan.save(plan_path)
    # Compile once here, so a compiler problem shows before any service starts.
    build_house_fmu()
    build_stepper()
    try:
        supervise(
            plan,
            plan_path,
            plan.participants,
            router,
            host_router=True,
            log_dir=out / "logs",
            log_level=log_level,
            timeout_s=timeout_s,
            progress=progress,
        )
    except LaunchError:
        finalize_tables(out)  # keep what a dead recorder left in part files
        raise
    return out


def load_compose(path: str | Path, overrides: dict[str, Any] | None = None) -> tuple[dict, Plan]:
    """Read a compose file; returns (compose table, plan). Every problem is reported at once."""
    path = Path(path)
    try:
        comp = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise PlanError([str(exc)], str(path)) from None
    errors = []
    for key in comp:
        if key not in ("scenario", "run_id", "router", "router_host", "out", "service"):
            errors.append(f"{key}: unknown key")
    for key in ("scenario", "router_host", "service"):
        if key not in comp:
            errors.append(f"{key}: missing")
    if errors:
        raise PlanError(errors, str(path))
    s = load((path.parent / comp["scenario"]).resolve(), overrides)
    services = []
    for svc in comp["service"]:
        svc = dict(svc)
        if "houses" in svc:
            svc["houses"] = parse_ids(svc["houses"])
        services.append(svc)
    run_id = comp.get("run_id", s["run"]["name"])
    out = comp.get("out", f"out/{run_id}")
    plan = make_plan(s, run_id, services=services, out_dir=str(Path(out).resolve()))
    hosts = {p["host"] for p in plan.participants}
    if comp["router_host"] not in hosts:
        raise PlanError([f"router_host: {comp['router_host']!r} runs no service"], str(path))
    return comp, plan


def up(
    compose_path: str | Path,
    host: str,
    *,
    router: str | None = None,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
    work_dir: str | Path | None = None,
) -> dict[str, Any]:
    """``pvcosim up``: start this host's share of a compose file and watch it to the end."""
    comp, plan = load_compose(compose_path)
    specs = [p for p in plan.participants if p["host"] == host]
    if not specs:
        hosts = sorted({p["host"] for p in plan.participants})
        raise PlanError(
            [f"host {host!r} runs no service (hosts: {', '.join(hosts)})"], str(compose_path)
        )
    if any(p["kind"] == "orchestrator" for p in specs):
        check_weather(plan.scenario)
    router = router or comp.get("router", DEFAULT_ROUTER)
    work = Path(work_dir or Path("out") / plan.run_id / f"host-{host}").resolve()
    work.mkdir(parents=True, exist_ok=True)
    plan_path = work / "plan.json"
    plan.save(plan_path)
    if any(p["kind"] == "building_pool" for p in specs):
        from pvcosim.fmus.build import build_house_fmu, build_stepper

        build_house_fmu()
        build_stepper()
    return supervise(
        plan,
        plan_path,
        specs,
        router,
        host_router=(host == comp["router_host"]),
        log_dir=work / "logs",
        log_level=log_level,
        timeout_s=timeout_s,
        progress=progress,
    )


__all__ = ["LaunchError", "PlanError", "ScenarioError", "run_scenario", "up", "load_compose"]
