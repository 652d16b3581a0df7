"""The compose-style launcher: start a service set as processes, watch it, stop it.

``pvcosim run SCENARIO`` starts every service on this machine with an embedded Zenoh router;
``pvcosim up COMPOSE --host NAME`` starts only the services a compose file places on host NAME
(and the router, if that host holds it), so one compose file runs the set across machines.

The launcher owns the processes it starts: it stops all of them however the run ends (success,
a service error, a service that died, Ctrl-C), first politely (SIGTERM) and then for sure
(SIGKILL), and it reports which service stopped the run and why.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import queue
import re
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh
from zenoh.handlers import RingChannel

from pvcosim.bus import schema, security, topics
from pvcosim.bus.codec import decode
from pvcosim.bus.config import DEFAULT_ROUTER, open_session
from pvcosim.bus.mirror import readers_line
from pvcosim.bus.participant import Bus
from pvcosim.bus.security import Identity
from pvcosim.plan import Plan, PlanError
from pvcosim.preflight import check_compose, check_run
from pvcosim.scenario import ScenarioError
from pvcosim.services.recorder.results import read_manifest, write_manifest
from pvcosim.services.registry import MODULES

GRACE_S = 5.0


class LaunchError(RuntimeError):
    """The run failed; the message names the service and the minute."""


class Interrupted(LaunchError):
    """The user stopped the run (Ctrl-C, SIGTERM, SIGHUP); ``signum`` is the signal's number
    (the command exits with 128 + signum, as a shell does)."""

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = signum


#: What a run writes into its results folder (the recorder's tables and the launcher's
#: files); a new run into the same folder removes these of the earlier one, nothing else.
RUN_OUTPUTS = (
    "bus.parquet", "house.parquet", "system.parquet", "days.csv", "metrics.json",
    "manifest.json", "realtime.csv", "plan.json", "monitor.json", "figures", "logs", "parts",
    "checkpoints",
)  # fmt: skip


def clear_earlier_run(out: Path) -> str | None:
    """Remove an earlier run's results from ``out`` (:data:`RUN_OUTPUTS`; other files stay)
    so that a new run's tables and figures never mix with it, and say so on stderr; returns
    what was replaced (None: nothing there).

    Raises
    ------
    ScenarioError
        A run is still writing into ``out`` on this host.
    """
    from pvcosim.recover import recorder_alive

    if not any((out / name).exists() for name in RUN_OUTPUTS):
        return None
    try:
        manifest = read_manifest(out)
    except (OSError, ValueError):
        manifest = {}
    if manifest.get("status") == "running" and recorder_alive(manifest):
        pid = (manifest.get("recorder") or {}).get("pid")
        raise ScenarioError(
            [f"{out}: a run is still writing there (its recorder, pid {pid}); give another --out"],
            "pvcosim run",
        )
    for name in RUN_OUTPUTS:
        path = out / name
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.exists() or path.is_symlink():
            path.unlink()
    what = manifest.get("run_id", "?")
    when = manifest.get("started_utc")
    earlier = f"run {what}" + (f" of {when}" if when else "") + f", {manifest.get('status', '?')}"
    sys.stderr.write(f"pvcosim: {out}: replacing the results of an earlier {earlier}\n")
    return earlier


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
    """The run's progress on stderr: a bar with the simulated date and time, the steps
    taken (minutes at the default 60-s step), the wall time, the rate and an estimate of the
    time left (a line every 10 % when stderr is not a terminal). Written here rather than with
    tqdm: the line leads with the simulated clock, and a log (not a terminal) gets ten whole
    lines instead of a stream of carriage returns."""

    total: int
    enabled: bool = True
    tty: bool = field(default_factory=lambda: sys.stderr.isatty())
    last_pct: int = -1
    #: Local date and time of the first step (None: not shown).
    start: _dt.datetime | None = None
    #: Length of a step [s] (``run.step_s``).
    step_s: int = 60

    def line(self, done: int, wall_s: float) -> str:
        """The text after the bar: ``2019-01-15 13:20  minute 2000/4320  37.5 s, 43 s left``."""
        parts = []
        if self.start is not None:
            t = self.start + _dt.timedelta(seconds=done * self.step_s)
            parts.append(
                t.strftime("%Y-%m-%d %H:%M" if self.step_s % 60 == 0 else "%Y-%m-%d %H:%M:%S")
            )
        parts.append(f"{'minute' if self.step_s == 60 else 'step'} {done}/{self.total}")
        left = rate = ""
        if 0 < done < self.total:
            left = f", {_duration(wall_s / done * (self.total - done))} left"
        if done > 0 and wall_s > 0:
            rate = f" ({done / wall_s:,.0f} {'min' if self.step_s == 60 else 'steps'}/s)"
        parts.append(f"{_duration(wall_s)}{rate}{left}")
        return "  ".join(parts)

    def update(self, done: int, wall_s: float) -> None:
        if not self.enabled or self.total <= 0:
            return
        pct = int(100 * done / self.total)
        if self.tty:
            width = 30
            fill = int(width * done / self.total)
            bar = "#" * fill + "." * (width - fill)
            sys.stderr.write(f"\r  [{bar}] {self.line(done, wall_s)}\x1b[K")
            sys.stderr.flush()
        elif pct // 10 != self.last_pct // 10:
            sys.stderr.write(f"  {pct:3d}% {self.line(done, wall_s)}\n")
        self.last_pct = pct

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def _duration(seconds: float) -> str:
    """``42.1 s``, ``12 min 05 s``, ``2 h 03 min``."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, sec = divmod(int(round(seconds)), 60)
    if m < 60:
        return f"{m} min {sec:02d} s"
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min"


def _progress_start(plan) -> _dt.datetime | None:
    """Local date and time of the plan's first step (None if it cannot be told without
    reading the weather)."""
    from pvcosim.weather.sources import start_date

    day = start_date(dict(plan.scenario["weather"]))
    if day is None:
        return None
    return _dt.datetime.fromisoformat(day) + _dt.timedelta(seconds=plan.t_s(plan.first_step))


@dataclass
class BusAccess:
    """One launcher's keys to a run's bus, kept in a private folder (0700) removed at the end.

    ``passwords`` holds the identities this launcher needs: its own, those of the services it
    starts and, on the router's host, every identity of the run (the router's dictionary).
    With ``certs`` (``pvcosim run``) the identities are proved by certificates of a CA made
    for the run instead (every identity's own, common name = the identity; ``passwords`` then
    only lists the names) and the services in ``peers`` join as Zenoh peers, exchanging data
    over direct links (:func:`pvcosim.bus.security.peer_config`). Each service gets a
    credentials file of its own there (0600); the monitor's goes where the user can find it
    (``monitor_file``, also 0600, removed when the run ends).
    """

    plan: Any
    router: str
    launcher: str
    passwords: dict[str, str]
    tls: dict[str, str] = field(default_factory=dict)  # ca, cert, key of this host
    router_tls: dict[str, str] = field(default_factory=dict)  # ca, cert, key of the router
    monitor_file: Path | None = None
    dir: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="pvcosim-keys-")))
    certs: dict[str, dict[str, str]] = field(default_factory=dict)  # name -> ca, cert, key
    peers: frozenset[str] = frozenset()
    given_router: str | None = None  # the --router asked for, where TLS changed its scheme

    @classmethod
    def for_host(cls, plan, host: str, keys: Path, router: str, is_router: bool) -> BusAccess:
        """The keys of one host of a compose file, from ``keys/<host>/credentials.json``
        (:func:`pvcosim.launch.keys.make_keys`)."""
        from pvcosim.launch.keys import read_bundle

        path = keys / host / "credentials.json"
        bundle = read_bundle(path)
        problems = []
        if bundle.get("run_id") != plan.run_id:
            problems.append(f"keys of run {bundle.get('run_id')!r}, not {plan.run_id!r}")
        pw = dict(bundle["passwords"])
        if is_router:
            pw = dict(bundle.get("router_users") or {})
            if not pw:
                problems.append("the router's host needs the router's dictionary (router_users)")
        launcher = f"{security.LAUNCHER}-{host}"
        need = [p["name"] for p in plan.participants if p["host"] == host] + [launcher]
        if is_router:
            need = security.identities(plan, [n for n in pw if n.startswith(security.LAUNCHER)])
        missing = [n for n in need if n not in pw]
        if missing:
            problems.append(f"no password for {', '.join(missing)} (keys of another compose file?)")
        if router.startswith("tls/") and not bundle["tls"]:
            problems.append(f"the router is {router} but the keys hold no certificate")
        if problems:
            raise security.CredentialsError(f"{path}: " + "; ".join(problems))
        tls = bundle["tls"] if router.startswith("tls/") else {}
        return cls(plan, router, launcher, pw, tls=tls, router_tls=tls if is_router else {})

    @classmethod
    def for_run(
        cls, plan, router: str, monitor_file: Path, external: list[str] | tuple[str, ...] = ()
    ) -> BusAccess:
        """Fresh keys for every identity of a ``pvcosim run``: a CA of this run alone and a
        certificate for each identity and the router; the router listens with TLS where
        ``router`` names its address (``tcp/H:P`` becomes ``tls/H:P``). The services this
        launcher starts join as peers; ``external`` ones, the launcher and the monitor as
        clients of the router."""
        from pvcosim.launch import keys

        names = security.identities(plan, [security.LAUNCHER])
        endpoint = "tls/" + router.split("/", 1)[1] if router.startswith("tcp/") else router
        peers = frozenset(p["name"] for p in plan.participants) - set(external)
        access = cls(plan, endpoint, security.LAUNCHER, dict.fromkeys(names, ""),
                     monitor_file=monitor_file, peers=peers, given_router=router)  # fmt: skip
        ca_key, ca_cert = keys.make_ca(days=7)
        ca = access.dir / "ca.pem"
        ca.write_text(keys.pem_cert(ca_cert))
        # The monitor's certificate is of a CA of its own, which the router trusts and the
        # peers do not: a reader links to the router alone, never to a service's peer port
        # (where its congestion would hold up the service; pvcosim.bus.mirror).
        readers_key, readers_cert = keys.make_ca(days=7, name="pvcosim run readers CA")
        both = access.dir / "ca-router.pem"
        both.write_text(keys.pem_cert(ca_cert) + keys.pem_cert(readers_cert))
        local = ["127.0.0.1", "localhost"]
        for name in [*names, security.ROUTER]:
            alt = local + ([keys.endpoint_host(endpoint)] if name == security.ROUTER else [])
            signer = (readers_key, readers_cert) if name == security.MONITOR else (ca_key, ca_cert)
            key, cert = keys.make_cert(*signer, name, alt, days=7)
            cert_file, key_file = access.dir / f"{name}.pem", access.dir / f"{name}.key"
            cert_file.write_text(keys.pem_cert(cert))
            security.write_private(key_file, keys.pem_key(key))
            access.certs[name] = {"ca": str(ca), "cert": str(cert_file), "key": str(key_file)}
        access.router_tls = access.certs.pop(security.ROUTER) | {"ca": str(both)}
        return access

    def identity(self, name: str) -> Identity:
        if self.certs:
            mode = "peer" if name in self.peers else "client"
            return Identity(self.plan.run_id, name, "", self.router, self.certs[name], mode)
        return Identity(self.plan.run_id, name, self.passwords[name], self.router, self.tls)

    def credentials_file(self, name: str) -> Path:
        return security.write_identity(self.dir / f"{name}.json", self.identity(name))

    def router_config(self, log_file: Path, refused_file: Path) -> Path:
        """The router's configuration file (and its ``user:password`` dictionary, where
        passwords prove the identities)."""
        dictionary = None
        if not self.certs:
            text = security.dictionary_text(self.passwords)
            dictionary = str(security.write_private(self.dir / "users.txt", text))
        launchers = [n for n in self.passwords if n.startswith(security.LAUNCHER)]
        by = "cert_common_names" if self.certs else "usernames"
        cfg = {
            "run_id": self.plan.run_id,
            "listen": self.router,
            "dictionary_file": dictionary,
            "peers": bool(self.peers),
            "access_control": security.access_control(self.plan, launchers, by=by),
            "mirror": security.mirrored(self.plan),
            "tls": self.router_tls,
            "log_file": str(log_file),
            "refused_file": str(refused_file),
            "parent": os.getpid(),
            "remove_when_orphaned": [str(self.dir)]
            + ([str(self.monitor_file)] if self.monitor_file else []),
        }
        return security.write_private(self.dir / "router.json", json.dumps(cfg, indent=1))

    def write_monitor(self) -> None:
        """The monitor's credentials file; one that cannot be written (a full disk) is said
        on stderr and the run goes on without it."""
        if self.monitor_file is not None and security.MONITOR in self.passwords:
            try:
                security.write_identity(self.monitor_file, self.identity(security.MONITOR))
            except OSError as exc:
                self.monitor_file.with_name(self.monitor_file.name + ".tmp").unlink(missing_ok=True)
                sys.stderr.write(
                    f"pvcosim: cannot write {self.monitor_file} ({exc}): no monitor can "
                    "follow this run\n"
                )

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
        if self.monitor_file is not None:
            self.monitor_file.unlink(missing_ok=True)


@dataclass
class RouterChild(Child):
    """The router process; it says on its standard output when it listens, and writes what it
    refused into ``refused_file`` when it stops (pvcosim/bus/router.py)."""

    refused_file: Path | None = None

    def _summary(self) -> dict[str, Any]:
        try:
            data = json.loads(self.refused_file.read_text())
        except (OSError, ValueError, TypeError, AttributeError):
            return {}
        return data if isinstance(data, dict) else {}

    def refused(self) -> list[str]:
        return [str(r) for r in self._summary().get("refused") or []]

    def readers(self) -> dict[str, int]:
        """The readers' copy (pvcosim.bus.mirror): copies sent to readers, dropped for them."""
        got = self._summary().get("readers") or {}
        return {k: int(v) for k, v in got.items() if isinstance(v, int)}


def start_router(access: BusAccess, log_dir: Path, timeout_s: float) -> RouterChild:
    """Start the run's router as a process and wait until it listens (its first line).

    Raises :class:`LaunchError` naming the endpoint if it cannot listen."""
    log_dir.mkdir(parents=True, exist_ok=True)
    log_path = log_dir / "router.log"
    refused_file = access.dir / "refused.json"
    cfg = access.router_config(log_file=log_path, refused_file=refused_file)
    cmd = [sys.executable, "-P", "-m", "pvcosim.bus.router", str(cfg)]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,  # until the router takes its stderr over (start-up errors)
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    router = RouterChild("router", "router", proc, log_path, refused_file)
    deadline = time.monotonic() + max(timeout_s, 10.0)
    said: list[str] = []
    while True:
        left = deadline - time.monotonic()
        ready, _, _ = select.select([proc.stdout], [], [], max(0.0, min(left, 0.5)))
        line = proc.stdout.readline().decode(errors="replace").strip() if ready else ""
        if line:
            said.append(line)
        if "router: listening on" in line:
            return router
        if (ready and not line) or proc.poll() is not None or left <= 0:
            stop_children([router])
            why = said[-1] if said else f"exited with code {proc.returncode}"
            why = why.split(": ", 2)[-1] if why.startswith("router: cannot listen") else why
            why = re.sub(r" at /\S+\.rs:\d+\.?", "", why)  # Zenoh's source locations
            given = access.given_router or access.router
            served = f" (served with TLS as {access.router})" if given != access.router else ""
            raise LaunchError(
                f"launcher: cannot listen on {given}{served}: {why} "
                "(another run on that port? see --router)"
            )


def spawn(
    plan_path: Path,
    spec: dict[str, Any],
    router: str,
    log_dir: Path,
    log_level: str,
    timeout_s: float,
    credentials: Path | None = None,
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
    if credentials is not None:
        cmd += ["--credentials", str(credentials)]  # a path: no secret in the process list
    return start_process(spec["name"], spec["kind"], cmd, log_path)


#: Zenoh's runtime in every service (not the router, whose transmission keeps a thread of its
#: own: with ``tx`` handed over too, a router deadlocked on 80 kB messages,
#: docs/stack_notes.md): one worker thread, and the receiving, the accepting and the
#: network tasks run on it instead of waking threads of their own. A Case 3 day of 100 houses
#: took 5.64 s instead of 6.30 (medians of 5 alternating runs, docs/performance.md). An
#: environment that sets ``ZENOH_RUNTIME`` itself keeps its own.
SERVICE_ZENOH_RUNTIME = (
    "(app: (worker_threads: 1), rx: (handover: app), acc: (handover: app), net: (handover: app))"
)


def service_env() -> dict[str, str]:
    """The environment of a service: this one, with :data:`SERVICE_ZENOH_RUNTIME`."""
    env = dict(os.environ)
    env.setdefault("ZENOH_RUNTIME", SERVICE_ZENOH_RUNTIME)
    return env


def start_process(name: str, kind: str, cmd: list[str], log_path: Path) -> Child:
    """Start ``cmd`` in a session of its own, its output into ``log_path``."""
    with open(log_path, "wb") as log_file:
        proc = subprocess.Popen(
            cmd,
            env=service_env(),
            stdout=log_file,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
        )
    return Child(name, kind, proc, log_path)


def stop_children(children: list[Child], grace_s: float = GRACE_S) -> None:
    """SIGTERM every live child, wait up to ``grace_s``, then SIGKILL what is left."""
    for c in children:
        if c.proc.poll() is None:
            c.proc.send_signal(signal.SIGTERM)
            if process_state(c) == "T":  # stopped (SIGSTOP): let it take the SIGTERM
                c.proc.send_signal(signal.SIGCONT)
    deadline = time.monotonic() + grace_s
    for c in children:
        left = max(0.0, deadline - time.monotonic())
        try:
            c.proc.wait(timeout=left)
        except subprocess.TimeoutExpired:
            c.proc.kill()
            c.proc.wait()


class Watch:
    """The launcher's watch over a running share of the run (one per :func:`supervise`).

    It follows the orchestrator's minute lines (newest only, from Zenoh's ring buffer) and
    waits for ``ctl/stop``; the first cause of a failure wins: a stop that is not ok, the
    router gone, a service that exited non-zero (or 0 but no stop came within 5 s), or an
    orchestrator silent past 1.5x the timeout (named as stopped if its process is).

    The router stopped (SIGSTOP) silences the orchestrator for the launcher, not for the
    services, which exchange their data over direct links: the launcher then waits for the
    services (their own timeouts end a run that cannot go on) and names the router in a
    failure. An orchestrator that exited 0 ended a completed run (it exits 0 for nothing
    else): whose stop did not reach the launcher is reported completed, with ``note`` saying
    why the launcher did not hear it.
    """

    def __init__(self, plan: Plan, bus: Bus, status, children: list[Child], timeout_s: float):
        self.plan = plan
        self.bus = bus
        self.status = status
        self.children = children
        self.timeout_s = timeout_s
        self.check = schema.InboundCheck(plan, "launcher", ahead_steps=0)
        self.failure: str | None = None
        self.stop_msg: dict[str, Any] | None = None
        self.steps_done = 0
        self.heard = time.monotonic()  # the orchestrator's last status
        self.started = False
        self.orch = next((c for c in children if c.kind == "orchestrator"), None)
        self.router: Child | None = None  # the router's process, on its host
        #: Why the launcher did not hear the stop of a run that completed (None: it did).
        self.note: str | None = None
        #: Peak resident memory of every service [MiB] (``VmHWM``, sampled while it runs).
        self.peak_rss_mib: dict[str, float] = {}

    def sample_rss(self) -> None:
        """Read every live service's peak resident memory (the kernel's high-water mark)."""
        for c in self.children:
            if c.proc.poll() is None and (hwm := peak_rss_mib(c.proc.pid)) is not None:
                self.peak_rss_mib[c.name] = max(hwm, self.peak_rss_mib.get(c.name, 0.0))

    def _status(self, bar: Progress) -> None:
        newest = None
        while (sample := self.status.try_recv()) is not None:
            newest = sample
        if newest is None:
            return
        key = str(newest.key_expr)
        try:
            msg = decode(newest.payload.to_bytes())
        except Exception as exc:  # noqa: BLE001 - garbage: refused just below
            msg = {"_decode_error": repr(exc)}
        self.check.control(key, msg, schema.status_schema(msg))
        self.heard = time.monotonic()
        self.started = True
        if msg.get("event") == "step":
            self.steps_done = int(msg["step"]) - self.plan.first_step + 1
            bar.update(self.steps_done, float(msg["wall_s"]))

    def _exited(self) -> str | None:
        """The failure of a service that ended, if it is one."""
        exited = [c for c in self.children if c.proc.poll() is not None]
        if not exited:
            return None
        bad = [c for c in exited if c.proc.returncode != 0]
        if not bad and self.exited_ok_since is None:
            # A service that exits 0 has seen the stop; ours may still be on its way.
            self.exited_ok_since = time.monotonic()
        late = self.exited_ok_since is not None and time.monotonic() - self.exited_ok_since > 5
        if late and not bad and self.orch in self.children and self.orch.proc.poll() is None:
            # its stop may be on the way, or the orchestrator still waits (its grace) for the
            # others to leave, which a stopped router does not tell it
            late = self._router_stopped() is None
        first = (bad or exited)[0]
        if (bad or late) and self.orch is not None and process_state(self.orch) == "T":
            # the services gave up waiting: the stopped orchestrator is the cause
            return silent_orchestrator(
                self.orch, time.monotonic() - self.heard, self.plan, self.steps_done
            )
        if bad or (late and first.kind != "recorder"):
            code = first.proc.returncode
            how = f"killed by signal {-code}" if code < 0 else f"exited with code {code}"
            text = (
                f"service {first.name} ({first.kind}, pid {first.proc.pid}) {how} "
                f"{where(self.plan, self.steps_done)}\n{first.tail()}"
            )
            return f"{stopped}; then {text}" if (stopped := self._router_stopped()) else text
        return None

    def _router_stopped(self) -> str | None:
        """The failure text of this host's router if its process is stopped, else None."""
        if self.router is None or process_state(self.router) != "T":
            return None
        return (
            f"the router (pid {self.router.proc.pid}) is stopped (SIGSTOP?) "
            f"{where(self.plan, self.steps_done)}: nothing reaches the launcher or the "
            "services' new links through it"
        )

    def _completed_unheard(self) -> bool:
        """Whether the orchestrator exited 0 (a completed run) and its stop cannot come any
        more: the router is stopped, or 5 s passed; then ``note`` says so."""
        if self.orch is None or self.orch.proc.poll() != 0:
            return False
        if self.exited_ok_since is None:
            self.exited_ok_since = time.monotonic()
        stopped = self._router_stopped()
        if stopped is None and time.monotonic() - self.exited_ok_since <= 5:
            return False
        why = (
            f"the router (pid {self.router.proc.pid}) is stopped (SIGSTOP?); the services, "
            "linked directly, finished without it"
            if stopped
            else "it did not come through the router within 5 s"
        )
        self.note = (
            f"the run completed (the orchestrator, pid {self.orch.proc.pid}, exited 0), but "
            f"its stop did not reach the launcher: {why}"
        )
        return True

    def run(self, bar: Progress, router_child: Child | None) -> None:
        """Watch until the run stops or fails (``failure``, ``stop_msg``)."""
        self.exited_ok_since: float | None = None
        self.router = router_child
        dead_since: float | None = None
        while True:
            # The orchestrator names a silent participant after timeout_s and stops the
            # run; silent itself for longer (and before the services' own backstop, 2x
            # the timeout), it is the cause. Before minute 0 it waits for the joins.
            limit = 1.5 * self.timeout_s + (0.0 if self.started else self.plan.join_timeout_s)
            limit += self.plan.slot_s  # a paced run's orchestrator waits a slot a step
            silent = time.monotonic() - self.heard
            # (a stopped router explains the silence: the services go on without it)
            if self.failure is None and silent > limit and self._router_stopped() is None:
                self.failure = silent_orchestrator(self.orch, silent, self.plan, self.steps_done)
                return
            try:
                self._status(bar)
                self.sample_rss()
                _tag, key, msg = self.bus.get(timeout=0.2)
                self.check.control(key, msg, schema.STOP)
                self.stop_msg = msg
                if not msg.get("ok"):
                    self.failure = str(msg.get("reason", "run aborted"))
                break
            except queue.Empty:
                pass
            except schema.MessageError as exc:
                self.failure = f"launcher: {exc} {where(self.plan, self.steps_done)}"
                return
            if router_child is not None and router_child.proc.poll() is not None:
                code = router_child.proc.returncode
                self.failure = self.failure or (
                    f"the router (pid {router_child.proc.pid}) stopped with code {code} "
                    f"{where(self.plan, self.steps_done)}\n{router_child.tail()}"
                )
                return
            if self.failure is None and self._completed_unheard():
                self.stop_msg = {"ok": True, "reason": "completed", "wall_s": None, "roster": []}
                break
            if self.failure is None and (why := self._exited()) is not None:
                self.failure = why
                dead_since = time.monotonic()
            if self.failure is not None and dead_since is not None:
                # Give the orchestrator a moment to name the failure itself, then stop.
                if time.monotonic() - dead_since > 2.0 or all(
                    c.proc.poll() is not None for c in self.children
                ):
                    return
        # The run stopped: the services leave by themselves.
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline and any(c.proc.poll() is None for c in self.children):
            self.sample_rss()
            time.sleep(0.05)


def supervise(
    plan: Plan,
    plan_path: Path,
    specs: list[dict[str, Any]],
    access: BusAccess,
    *,
    host_router: bool,
    log_dir: Path,
    log_level: str,
    timeout_s: float,
    progress: bool,
    external: list[str] | None = None,
) -> tuple[dict[str, Any], list[str], dict[str, int]]:
    """Start ``specs`` as processes (and the router, on its host) and watch them until the run
    stops (:class:`Watch`).

    Returns the orchestrator's stop message, what the router refused and what it copied to
    readers (:meth:`RouterChild.readers`; both only known on the
    router's host; see :class:`pvcosim.bus.security.RefusalLog`); raises :class:`LaunchError`
    on failure, naming the first cause and the minute the launcher last saw completed.
    """
    children: list[Child] = []
    router_child: RouterChild | None = None
    bar = Progress(plan.steps, enabled=progress, start=_progress_start(plan), step_s=plan.step_s)
    watch: Watch | None = None
    failure: str | None = None
    interrupted: signal.Signals | None = None
    access.write_monitor()

    def on_signal(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt(signal.Signals(signum).name)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        if host_router:
            router_child = start_router(access, log_dir, timeout_s)
        conf = security.client_config(access.identity(access.launcher), timeout_s)
        try:
            session_cm = open_session(conf)
        except zenoh.ZError as exc:
            raise LaunchError(
                f"launcher: cannot reach the router at {access.router}: {exc}"
            ) from None
        with session_cm as session:
            bus = Bus(session, plan.run_id, access.launcher)
            # The minute lines tell the launcher where the run is (for its own messages too).
            # They wait in Zenoh's ring buffer and only the newest is read, 5 times a second:
            # no Python work per minute (the stop comes through the queue, at once).
            status = session.declare_subscriber(topics.status(plan.run_id), RingChannel(8))
            bus.subscribe(topics.stop(plan.run_id), "stop")
            try:
                for spec in specs:
                    cred = access.credentials_file(spec["name"])
                    if spec["name"] in (external or ()):
                        print(
                            f"external {spec['name']}: join with --plan {plan_path} --name "
                            f"{spec['name']} --router {access.router} --credentials {cred}",
                            flush=True,
                        )
                        continue
                    children.append(
                        spawn(plan_path, spec, access.router, log_dir, log_level, timeout_s, cred)
                    )
                watch = Watch(plan, bus, status, children, timeout_s)
                bar.update(0, 0.0)  # at once: the houses' pre-warm-up comes first
                try:
                    watch.run(bar, router_child)
                finally:
                    write_peak_rss(log_dir, watch.peak_rss_mib)
                failure = watch.failure
            finally:
                while status.try_recv() is not None:  # drained: the close never waits on it
                    pass
                status.undeclare()
    except KeyboardInterrupt as exc:
        name = exc.args[0] if exc.args else "SIGINT"
        interrupted = getattr(signal, name, signal.SIGINT)
        seen = where(plan, watch.steps_done) if watch is not None else "before the first step"
        failure = f"interrupted by {'Ctrl-C' if name == 'SIGINT' else name}, {seen}"
    finally:
        bar.close()
        stop_children(children)
        if router_child is not None:
            stop_children([router_child])  # last: the services leave the bus first
        for s, handler in previous.items():
            signal.signal(s, handler)
        refused = router_child.refused() if router_child is not None else []
        refused += security.peer_port_refusals(
            {c.name: c.log_path for c in children if c.name in access.peers}
        )
        readers = router_child.readers() if router_child is not None else {}
        access.close()
    if failure is not None:
        if refused:
            failure += "\nthe router refused: " + "; ".join(refused)
        if (line := readers_line(readers)) is not None:
            failure += f"\n{line}"
        if interrupted is not None:
            raise Interrupted(failure, int(interrupted))
        raise LaunchError(failure)
    assert watch is not None and watch.stop_msg is not None
    if watch.note is not None:
        sys.stderr.write(f"pvcosim: {watch.note}\n")
    return watch.stop_msg, refused, readers


def write_first_manifest(out: Path, plan: Plan) -> None:
    """``manifest.json`` before any service starts (status ``starting``, the launcher's host
    and pid): a run stopped before its recorder wrote its own (a disk full from the start)
    still leaves a folder ``recover`` and ``report`` recognise, and :func:`settle_results`
    writes why it stopped into it, within the room it reserves
    (:func:`pvcosim.services.recorder.results.write_manifest`). The recorder replaces it."""
    import platform

    sc = plan.scenario
    write_manifest(out, {
        "run_id": plan.run_id, "scenario": sc, "seed": sc["run"]["seed"],
        "participants": plan.participants, "services": None,
        "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "status": "starting", "launcher": {"host": platform.node(), "pid": os.getpid()},
    })  # fmt: skip


def settle_results(out: Path, failure: str, plan: Plan | None = None,
                   interrupted: bool = False) -> None:  # fmt: skip
    """After a failed run: keep what a dead recorder left and make its manifest say so (a
    recorder that finished has already written both; a full disk may refuse even this).

    A run stopped before its recorder wrote a manifest gets one (``aborted``, with the
    reason); one the user ``interrupted`` is marked so, whatever the recorder, stopped by the
    launcher, wrote as its reason."""
    from pvcosim.recover import RecoverError, needs_recovery, recover

    reason = failure.splitlines()[0]
    try:
        if (out / "manifest.json").exists() and read_manifest(out).get("status") == "starting":
            data = read_manifest(out)  # no recorder wrote its own: this launcher's
            data.update(
                status="aborted",
                abort_reason=reason,
                finished_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            )
            write_manifest(out, data)
        if needs_recovery(out) or _stopped_without_reason(out):
            recover(out, reason=reason)  # (which also names the cause the recorder did not know)
        if not (out / "manifest.json").exists() and plan is not None:
            sc = plan.scenario
            write_manifest(out, {
                "run_id": plan.run_id, "scenario": sc, "seed": sc["run"]["seed"],
                "participants": plan.participants, "status": "aborted", "abort_reason": reason,
                "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            })  # fmt: skip
        elif interrupted:
            data = read_manifest(out)
            if data.get("status") != "completed":
                data.update(status="aborted", abort_reason=reason)
                write_manifest(out, data)
    except (RecoverError, OSError, ValueError) as exc:
        sys.stderr.write(f"pvcosim: the results in {out} could not be settled: {exc}\n")


def _stopped_without_reason(out: Path) -> bool:
    """Whether the recorder finished the folder knowing only that it was stopped (no stop
    from the orchestrator came: the launcher knows why)."""
    try:
        m = read_manifest(out)
    except (OSError, ValueError):
        return False
    return m.get("status") == "aborted" and "no stop from the orchestrator" in str(
        m.get("abort_reason")
    )


def peak_rss_mib(pid: int) -> float | None:
    """A live process's peak resident memory [MiB] (``VmHWM`` of /proc/PID/status)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        return None
    return None


def write_peak_rss(log_dir: Path, peaks: dict[str, float]) -> None:
    """``LOG_DIR/peak_rss.json``: every service's peak resident memory [MiB], this host's."""
    try:
        data = {k: round(v, 1) for k, v in sorted(peaks.items())}
        (Path(log_dir) / "peak_rss.json").write_text(json.dumps(data, indent=1) + "\n")
    except OSError as exc:
        sys.stderr.write(f"pvcosim: cannot write {log_dir}/peak_rss.json: {exc}\n")


def process_state(child: Child) -> str | None:
    """The state letter of a child process (``R``, ``S``, ``T`` stopped, ``Z``...), or None."""
    try:
        stat = Path(f"/proc/{child.proc.pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[0]


def silent_orchestrator(orch: Child | None, silent_s: float, plan: Plan, steps_done: int) -> str:
    """The failure text of an orchestrator that stopped talking."""
    text = f"the orchestrator sent nothing for {silent_s:.0f} s {where(plan, steps_done)}"
    if orch is not None:
        state = process_state(orch)
        text += f" (pid {orch.proc.pid}"
        text += ", stopped: SIGSTOP?)" if state == "T" else f", process state {state})"
        text += f"\n{orch.tail()}"
    return text


def where(plan: Plan, steps_done: int) -> str:
    """Where the run was, as the launcher saw it (the orchestrator's step lines)."""
    if steps_done <= 0:
        return "before the first step was completed"
    return f"after {plan.step_text(plan.first_step + steps_done - 1)} (the last one completed)"


def record_refusals(out: Path, refused: list[str], readers: dict[str, int] | None = None) -> None:
    """Tell the user what the router refused and whether a reader fell behind, and write
    both into the run's manifest (``bus_refused``, ``bus_readers``)."""
    line = readers_line(readers or {})
    if refused:
        sys.stderr.write(
            "pvcosim: the router refused (nothing of it reached a service):\n"
            + "".join(f"  - {r}\n" for r in refused)
        )
    if line is not None:
        sys.stderr.write(f"pvcosim: {line}\n")
    if not refused and not readers:
        return
    try:
        data = read_manifest(out)
        if refused:
            data["bus_refused"] = refused
        if readers:
            data["bus_readers"] = {**readers, **({"note": line} if line else {})}
        write_manifest(out, data)
    except (OSError, ValueError) as exc:
        sys.stderr.write(f"pvcosim: could not add this to {out}/manifest.json: {exc}\n")


def external_problems(plan: Plan, external: list[str]) -> list[str]:
    """Problems of ``--external NAME``: a simulator of the plan (not the orchestrator nor the
    recorder, which hold the run together), each named once."""
    problems = []
    names = {p["name"]: p["kind"] for p in plan.participants}
    for name in external:
        if name not in names:
            problems.append(
                f"--external: {name!r} is not a participant of the run "
                f"(participants: {', '.join(names)})"
            )
        elif names[name] in ("orchestrator", "recorder"):
            problems.append(f"--external: {name!r} is the {names[name]}; it cannot be external")
    if len(set(external)) < len(external):
        problems.append("--external: a participant is named twice")
    return problems


def run_scenario(
    scenario_path: str | Path | dict[str, Any],
    out_dir: str | Path | None,
    *,
    router: str = DEFAULT_ROUTER,
    overrides: dict[str, Any] | None = None,
    run_id: str | None = None,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
    external: list[str] | None = None,
    web: str | None = None,
) -> Path:
    """``pvcosim run``: every service on this machine; returns the results folder.

    ``external`` names participants the launcher does not start: it makes their credentials
    and prints how to join (``external NAME: join with --plan ... --credentials ...``), and the
    run waits for them to join like any service (another program, language or machine).
    ``web`` (``[HOST:]PORT``) serves the run's live dashboard there while it runs
    (:func:`pvcosim.web.start_dashboard`, a process of its own under the monitor's identity).
    """
    _s, plan, out = check_run(
        scenario_path, overrides, run_id=run_id, router=router, out_dir=out_dir,
        timeout_s=timeout_s,
    )  # fmt: skip
    external = list(external or [])
    if problems := external_problems(plan, external):
        raise ScenarioError(problems, "--external")
    # the houses of deploy.devices: their devices join from outside
    external += [p["name"] for p in plan.participants if p.get("device")]
    out.mkdir(parents=True, exist_ok=True)
    clear_earlier_run(out)
    if plan.checkpoint_every:
        plan.data["checkpoint_dir"] = str(out / "checkpoints")
    return _launch(plan, out, router, log_level, timeout_s, progress, external, web)


def _launch(plan, out: Path, router: str, log_level: str, timeout_s: float, progress: bool,
            external: list[str], web: str | None = None) -> Path:  # fmt: skip
    """Write the plan into ``out``, start every service of it here and watch them to the end
    (and, with ``web``, the run's dashboard, stopped when the run ends)."""
    from pvcosim.fmus.build import build_house_fmu, build_stepper

    plan_path = out / "plan.json"
    access = dashboard = None
    try:
        try:
            plan.save(plan_path)
            if plan.resume_step is None:  # a resumed run's manifest holds its history
                write_first_manifest(out, plan)
        except OSError as exc:
            raise LaunchError(
                f"launcher: cannot write into {out}: {exc} (nothing was started)"
            ) from None
        if progress:  # the first words at once: the services' start and pre-warm-up take seconds
            sc = plan.scenario
            sys.stderr.write(
                f"run {plan.run_id}: {plan.n_houses} houses, {sc['run']['minutes']} minutes "
                f"recorded after {sc['run']['warmup_min']} of warm-up (seed "
                f"{sc['run']['seed']}); {len(plan.participants)} services; results in {out}\n"
            )
        # Compile once here, so a compiler problem shows before any service starts.
        build_house_fmu()
        build_stepper()
        access = BusAccess.for_run(plan, router, out / "monitor.json", external)
        dashboard = _start_dashboard(out, web) if web is not None else None
    except (KeyboardInterrupt, LaunchError) as exc:
        if dashboard is not None:
            dashboard.stop()
        if access is not None:
            access.close()
        if isinstance(exc, LaunchError):
            raise
        reason = "interrupted by Ctrl-C before the services started"
        settle_results(out, reason, plan, interrupted=True)
        raise Interrupted(reason, int(signal.SIGINT)) from None
    try:
        _stop, refused, readers = supervise(
            plan,
            plan_path,
            plan.participants,
            access,
            external=external,
            host_router=True,
            log_dir=out / "logs",
            log_level=log_level,
            timeout_s=timeout_s,
            progress=progress,
        )
    except LaunchError as exc:
        settle_results(out, str(exc), plan, interrupted=isinstance(exc, Interrupted))
        raise
    finally:
        if dashboard is not None:
            dashboard.stop()
    record_refusals(out, refused, readers)
    return out


def _start_dashboard(out: Path, web: str):
    """The run's dashboard (``pvcosim run --web``): it waits for ``monitor.json`` and
    follows the run under that read-only identity; its log is ``logs/web.log``."""
    from pvcosim.web import WebError, start_dashboard

    try:
        dashboard = start_dashboard(out / "monitor.json", web, out / "logs" / "web.log")
    except (WebError, ValueError) as exc:
        raise LaunchError(str(exc)) from None
    sys.stderr.write(f"  dashboard: {dashboard.url}\n")
    return dashboard


def resume_run(
    results_dir: str | Path,
    *,
    pools: int | None = None,
    step: int | None = None,
    router: str = DEFAULT_ROUTER,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
) -> Path:
    """``pvcosim resume DIR``: go on with a stopped or crashed run from its newest complete
    checkpoint (``step``: from the complete checkpoint of that step), on this machine, with
    ``pools`` building pools (default: as before); returns the results folder.

    Before any service starts, the checkpoint's ``COMPLETE.json`` is read and every file it
    lists is checked against its recorded size and SHA-256
    (:func:`pvcosim.checkpoint.verify`); the tables are cut after the checkpoint's minute
    only after that, by the recorder, and continued, so they end as an uninterrupted run's
    would. A refused resume changes nothing in the folder.

    Raises
    ------
    ScenarioError
        No such run, a run still going, no complete checkpoint (of ``step``), or one that does
        not verify: every bad file named with what is wrong, and the older complete
        checkpoint that verifies offered (``--step K``).
    """
    from pvcosim.recover import recorder_alive

    out = Path(results_dir).resolve()
    where = f"pvcosim resume {out}"
    try:
        old = Plan.load(out / "plan.json")
    except (OSError, ValueError, KeyError) as exc:
        raise ScenarioError([f"{out}: no readable plan.json ({exc}): not a results folder"],
                            where) from None  # fmt: skip
    try:
        manifest = read_manifest(out)
    except (OSError, ValueError):
        manifest = {}
    if manifest.get("status") == "running" and recorder_alive(manifest):
        raise ScenarioError([f"{out}: its run is still going (recorder alive)"], where)
    if manifest.get("status") == "completed":
        raise ScenarioError([f"{out}: its run completed; nothing to resume"], where)
    ckpt = out / "checkpoints"
    k, info = _verified_checkpoint(ckpt, step, where)
    scenario = json.loads(json.dumps(old.scenario))  # a copy, read again as given
    base_dir = scenario["weather"].pop("base_dir", ".")
    scenario["grid"].pop("base_dir", None)
    overrides = {} if pools is None else {"deploy.pools": int(pools)}
    n_resumes = len(manifest.get("resumed", []))
    rid = f"{re.sub(r'-r[0-9]+$', '', old.run_id)[:60]}-r{n_resumes + 1}"
    _s, plan, _out = check_run(scenario, overrides, run_id=rid, router=router, out_dir=out,
                               timeout_s=timeout_s, base_dir=base_dir)  # fmt: skip
    old_pools = {p["name"]: p["houses"] for p in old.participants if "houses" in p}
    new_pools = {p["name"]: p["houses"] for p in plan.participants if "houses" in p}
    if old_pools != new_pools and _pools_lagged(plan):
        raise ScenarioError(
            ["--pools: this schedule passes the pools' states a minute late (schedule.stages), "
             "so the checkpoint holds them by pool: resume with the pools of the run "
             f"({len(old_pools)})"], where)  # fmt: skip
    plan.data["checkpoint_dir"] = str(ckpt)
    plan.data["resume"] = {"step": k, "wall_s": info.get("wall_s")}
    old.save(out / f"plan-{old.run_id}.json")
    if progress:
        sys.stderr.write(
            f"  resuming after step {k} (checkpoint {ckpt / f'step{k}'}, "
            f"{len(info['files'])} files verified)\n"
        )
    return _launch(plan, out, router, log_level, timeout_s, progress, [])


def _verified_checkpoint(ckpt: Path, step: int | None, where: str) -> tuple[int, dict]:
    """The checkpoint a resume starts from: of ``step`` or the newest complete one, its every
    file verified (:func:`pvcosim.checkpoint.verify`); returns ``(step, COMPLETE.json)``.

    Raises
    ------
    ScenarioError
        None there, or one that does not verify (every problem, and the older complete
        checkpoint that verifies, if any).
    """
    from pvcosim import checkpoint

    out = ckpt.parent
    steps = checkpoint.complete_steps(ckpt) if ckpt.is_dir() else []
    if not steps:
        raise ScenarioError(
            [f"{out}: no complete checkpoint in {ckpt} (run with --checkpoint-every MINUTES, "
             "and let it pass a checkpoint)"], where)  # fmt: skip
    if step is not None and step not in steps:
        raise ScenarioError(
            [f"--step {step}: {ckpt} holds no complete checkpoint of step {step} (complete: "
             f"{', '.join(map(str, steps))})"], where)  # fmt: skip
    k = steps[0] if step is None else step
    info, problems = checkpoint.verify(ckpt, k)
    if not problems:
        return k, info
    older = next((o for o in steps if o < k and not checkpoint.verify(ckpt, o)[1]), None)
    problems.append(
        f"the checkpoint of step {k} is refused; nothing was started or changed"
        + (f"; the older complete checkpoint of step {older} verifies: resume from it with "
           f"`pvcosim resume {out} --step {older}`" if older is not None
           else "; no older complete checkpoint verifies")
    )  # fmt: skip
    raise ScenarioError(problems, where)


def _pools_lagged(plan) -> bool:
    """Whether any participant takes the pools' outputs a minute late (its checkpoint then
    holds the messages of each pool)."""
    from pvcosim.bus.participant import input_lags

    pools = set(plan.names_of("building_pool"))
    return any(
        lag == 1 and sender in pools
        for kind in {p["kind"] for p in plan.participants if p["kind"] != "orchestrator"}
        for _t, sender, lag in input_lags(plan, kind)
    )


def load_compose(
    path: str | Path, overrides: dict[str, Any] | None = None, *, need_keys: bool = True
) -> tuple[dict, Plan]:
    """Read and check a compose file (:func:`pvcosim.preflight.check_compose`)."""
    return check_compose(path, overrides, need_keys=need_keys)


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
    """``pvcosim up``: start this host's share of a compose file and watch it to the end.

    Returns the orchestrator's stop message with ``out_dir``: the results folder where this
    host holds the recorder, else None. This host's plan and logs go to
    ``OUT/hosts/HOST/`` (``work_dir`` to put them elsewhere), ``OUT`` the compose file's
    ``out``."""
    comp, plan = check_compose(compose_path, host=host, router=router, timeout_s=timeout_s)
    specs = [p for p in plan.participants if p["host"] == host]
    router = router or comp.get("router", DEFAULT_ROUTER)
    keys = (Path(compose_path).parent / comp["security"]).resolve()
    is_router = host == comp["router_host"]
    access = BusAccess.for_host(plan, host, keys, router, is_router)
    out = Path(plan.participant(plan.names_of("recorder")[0])["out_dir"])
    records = any(p["kind"] == "recorder" for p in specs)
    if records:
        out.mkdir(parents=True, exist_ok=True)
        clear_earlier_run(out)
        write_first_manifest(out, plan)
    # this host's plan and logs: beside the results (on a host without the recorder, the same
    # folder holds only these)
    work = Path(work_dir or out / "hosts" / host).resolve()
    work.mkdir(parents=True, exist_ok=True)
    names = ", ".join(p["name"] for p in specs)
    joins = (
        f"opens the router on {router}" if is_router
        else f"joins the router on {router} (opened by host {comp['router_host']}; waiting up to "
        f"{timeout_s:g} s for it)"
    )  # fmt: skip
    sys.stderr.write(
        f"host {host}: {names}; {joins}\n  "
        + (f"results in {out}, " if records else "results on the recorder's host, ")
        + f"this host's logs in {work / 'logs'}\n"
    )
    plan_path = work / "plan.json"
    plan.save(plan_path)
    if any(p["kind"] == "building_pool" for p in specs):
        from pvcosim.fmus.build import build_house_fmu, build_stepper

        build_house_fmu()
        build_stepper()
    stop, refused, readers = supervise(
        plan,
        plan_path,
        specs,
        access,
        host_router=is_router,
        log_dir=work / "logs",
        log_level=log_level,
        timeout_s=timeout_s,
        progress=progress,
    )
    if records:
        record_refusals(out, refused, readers)
    elif refused or readers:
        record_refusals(work, refused, readers)
    return {**stop, "out_dir": str(out) if records else None}


def is_loopback(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (``tcp/127.0.0.1:7447``) listens on loopback only."""
    import ipaddress

    from pvcosim.launch.keys import endpoint_host

    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


__all__ = ["LaunchError", "PlanError", "ScenarioError", "run_scenario", "up", "load_compose"]
