"""``python -m pvcosim.bus.router CONFIG``: a run's Zenoh router as its own process.

CONFIG is a JSON file the launcher writes (0600, in its private folder): ``listen`` (endpoint),
``run_id`` (the router declares the liveliness token ``alive/router/<host>/<pid>`` of that
run, which the services watch), ``dictionary_file`` (the ``user:password`` lines, or null
where certificates prove the identities), ``peers`` (tell the peers of each other),
``access_control`` (the policy of :func:`pvcosim.bus.security.access_control`), ``tls`` (CA,
certificate and key paths, or empty), ``mirror`` (the run's keys the readers' copy follows,
:mod:`pvcosim.bus.mirror`), ``log_file`` (what the router refused and its warnings),
``refused_file`` (written at the end, JSON: ``refused``, the refusals counted, and
``readers``, the copies sent to readers and dropped for them), ``parent`` (the launcher's pid)
and ``remove_when_orphaned`` (paths).

The router tells the launcher it listens with one line on its original standard output and
writes nothing there afterwards. Zenoh's log (:data:`~pvcosim.bus.security.ROUTER_LOG_FILTER`,
written to standard output) goes to a pipe read by a thread of this process, which counts the
refusals and keeps only the lines that matter in ``log_file``: the router never waits on
anyone else's reading, nor on a disk (a full disk loses log lines, never a message of the
run). It runs until SIGTERM or SIGINT, or until its launcher is gone (killed with SIGKILL, it
could not stop the router): then it removes the run's keys (``remove_when_orphaned``: the
launcher's private folder and the monitor's credentials) and exits, and the services, seeing
it vanish, exit too.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import sys
import threading
from pathlib import Path

import zenoh

from pvcosim.bus import topics
from pvcosim.bus.config import open_session
from pvcosim.bus.mirror import Mirror
from pvcosim.bus.security import (
    ROUTER,
    ROUTER_LOG_FILTER,
    RefusalLog,
    router_config,
    write_private,
)


def pump(fd: int, log_file: str | None, refused: RefusalLog) -> None:
    """Read the log pipe to its end: count refusals, keep the lines that matter."""
    sink = None
    if log_file:
        try:
            sink = open(log_file, "w")  # noqa: SIM115 - written line by line, closed below
        except OSError:
            sink = None
    with os.fdopen(fd, "rb") as src:
        for raw in src:
            line = raw.decode(errors="replace").rstrip("\n")
            if refused.feed(line) and sink is not None:
                try:
                    sink.write(line + "\n")
                    sink.flush()
                except OSError:
                    sink = None  # the disk is full: go on counting, stop writing
    if sink is not None:
        try:
            sink.close()
        except OSError:
            pass


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m pvcosim.bus.router CONFIG", file=sys.stderr)
        return 2
    with open(argv[0]) as f:
        cfg = json.load(f)
    # Zenoh's log (it writes to standard output) and Python's stderr into a pipe this process
    # reads itself; the launcher's pipe (the original stdout) hears only "listening".
    to_launcher = os.fdopen(os.dup(1), "w")
    r, w = os.pipe()
    os.dup2(w, 1)
    os.dup2(w, 2)
    os.close(w)
    sys.stdout = open(1, "w", buffering=1, closefd=False)  # noqa: SIM115 - the process's
    sys.stderr = open(2, "w", buffering=1, closefd=False)  # noqa: SIM115 - standard streams
    refused = RefusalLog()
    reader = threading.Thread(target=pump, args=(r, cfg.get("log_file"), refused), daemon=True)
    reader.start()
    zenoh.init_log_from_env_or(ROUTER_LOG_FILTER)
    conf = router_config(
        cfg["listen"],
        cfg.get("dictionary_file"),
        cfg["access_control"],
        cfg["tls"],
        peers=bool(cfg.get("peers")),
    )
    stop = threading.Event()
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, lambda *_: stop.set())
    try:
        session = open_session(conf)  # half-open connections never reach its listener
    except zenoh.ZError as exc:
        print(f"router: cannot listen on {cfg['listen']}: {exc}", file=to_launcher, flush=True)
        return 3
    parent = int(cfg.get("parent") or os.getppid())
    mirror = None
    try:
        if cfg.get("mirror"):
            mirror = Mirror(session, cfg["mirror"])
        if cfg.get("run_id"):
            # The services watch it: peers with direct links leave when the router does.
            key = topics.alive(cfg["run_id"], ROUTER, socket.gethostname(), os.getpid())
            token = session.liveliness().declare_token(key)  # noqa: F841 - held to the end
        print(f"router: listening on {cfg['listen']}", file=to_launcher, flush=True)
        to_launcher.close()
        while not stop.wait(0.5):
            if os.getppid() != parent:
                print("router: the launcher is gone; removing the run's keys", file=sys.stderr)
                for path in map(Path, cfg.get("remove_when_orphaned", [])):
                    if path.is_dir():
                        shutil.rmtree(path, ignore_errors=True)
                    else:
                        path.unlink(missing_ok=True)
                break
    finally:
        readers = {}
        if mirror is not None:
            mirror.close()
            readers = mirror.summary()
        # Written before the session closes too: closing a link to a reader that stopped
        # reading can outlast the launcher's grace period (Zenoh lingers on a TLS link's
        # unsent data), and the launcher then kills the router.
        write_summary(cfg.get("refused_file"), refused, readers)
        session.close()
        sys.stdout.flush()
        sys.stderr.flush()
        os.close(1)  # the pipe's only writers: the reader sees its end
        os.close(2)
        reader.join(timeout=10)
        write_summary(cfg.get("refused_file"), refused, readers)
    return 0


def write_summary(path: str | None, refused: RefusalLog, readers: dict[str, int]) -> None:
    """The launcher's ``refused_file``: the refusals counted and the readers' copies."""
    if not path:
        return
    try:
        write_private(path, json.dumps({"refused": refused.summary(), "readers": readers}))
    except OSError:
        pass


if __name__ == "__main__":
    sys.exit(main())
