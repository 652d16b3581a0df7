"""The router and the services as processes: each started in a session of its own with its
output in a log, stopped politely (SIGTERM) and then for sure (SIGKILL), its state and peak
memory read from /proc.
"""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pvcosim.interfaces import MODULES
from pvcosim.launch import LaunchError
from pvcosim.launch.access import BusAccess

#: How long a process may take to leave after SIGTERM before it is killed [s].
GRACE_S = 5.0


@dataclass
class Child:
    """A process the launcher started (the router or a service), with its log."""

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


def process_state(child: Child) -> str | None:
    """The state letter of a child process (``R``, ``S``, ``T`` stopped, ``Z``...), or None."""
    try:
        stat = Path(f"/proc/{child.proc.pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[0]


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

    Raises :class:`~pvcosim.launch.LaunchError` naming the endpoint if it cannot listen."""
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
