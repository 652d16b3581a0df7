"""A live web dashboard of a run: ``python -m pvcosim.web`` (``pvcosim monitor --web``).

It follows a run as it goes, in the browser: the voltage profile along the feeder now, the
monitored bus's voltage over the day with the ANSI C84.1 band, the SVR tap, the available and
procured flexibility, the houses' zone temperatures (median and range), PV and load, each
participant's step time, the progress and, after the end, the metrics (docs/dashboard.md).

It attaches to a run exactly as the terminal monitor does (:mod:`pvcosim.monitor`): a Zenoh
client under the run's read-only ``monitor`` identity, which may subscribe to the run's keys
and publish nothing, its samples waiting in Zenoh's ring buffers between two refreshes; or it
reads a finished run's results folder. The page is a Bokeh server's (in this process), and
BokehJS comes from the bokeh wheel itself: nothing is loaded from the network, so it works on
a machine that is offline.

Use::

    python -m pvcosim.web --credentials out/case3/monitor.json --web 5006
    python -m pvcosim.web --results out/case3 --web 0.0.0.0:5006

and open the URL it prints, ``http://127.0.0.1:5006/?token=...``: each dashboard makes a
secret token when it starts, prints the URL with it once, writes it (0600) to
``dashboard-PORT.json`` beside ``monitor.json`` (or in the results folder served), and answers
every request without it with 403 (docs/dashboard.md, "Who can read the page").
"""

from __future__ import annotations

import argparse
import json
import os
import re
import select
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from pvcosim.web.feed import WebError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 5006
#: The line the dashboard prints once it listens (``start_dashboard`` waits for it).
READY = "dashboard:"


def parse_address(text: str) -> tuple[str, int]:
    """``"[HOST:]PORT"`` as ``(host, port)``; the host is 127.0.0.1 when not given.

    ``5006``, ``0.0.0.0:5006``, ``localhost:5006``, ``[::1]:5006``; port 0 takes a free one.

    Raises
    ------
    WebError
        Not of that form (a ValueError; the message says what was expected).
    """
    m = re.fullmatch(r"(?:(\[[0-9A-Fa-f:.]+\]|[^:\[\]/\s]*):)?([0-9]{1,5})", str(text).strip())
    if m is None or int(m[2]) > 65535:
        raise WebError(
            f"--web: {text!r} is not [HOST:]PORT (a port 0-65535, e.g. 5006, 0.0.0.0:5006 "
            "or [::1]:5006)"
        )
    host = (m[1] or DEFAULT_HOST).strip("[]")
    port = m[2]
    return host, int(port)


def serve(
    source,
    address: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    *,
    connect: str | None = None,
    results: str | Path | None = None,
    wait: bool = False,
    seconds: float | None = None,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve the dashboard of ``source`` at ``http://address:port/`` until ``seconds`` passed
    (forever by default), SIGINT or SIGTERM, behind a new token (every request without it
    gets 403, :func:`pvcosim.web.page.run_server`). The URL with the token goes to ``ready``
    and to :func:`token_file` (0600) in the folder of the credentials file, the results
    folder served, or ``results`` (for an Identity without ``results``: no file), removed
    when the dashboard stops.

    Parameters
    ----------
    source : Identity, str or pathlib.Path
        A live run: the monitor's :class:`pvcosim.bus.security.Identity`, or the path of its
        credentials file (``RESULTS/monitor.json``; the file is followed, so a new run in the
        same folder is followed too). Or a finished run: its results folder.
    address, port : str, int
        Where the page is served (port 0: a free one; ``ready`` gets the URL).
    connect : str, optional
        Router endpoint instead of the credentials' own (``pvcosim monitor --connect``).
    results : str or pathlib.Path, optional
        A live run's results folder, for its ``plan.json`` (the run's length and steps) and,
        after the end, ``metrics.json``. Default: the folder of a credentials file, where it
        holds a ``plan.json``.
    wait : bool
        A credentials file that is not there yet is waited for (``pvcosim run --web``
        starts the dashboard before the run writes it); otherwise it is an error.
    seconds : float, optional
        Stop serving after this long [s].
    ready : callable, optional
        Called with the page's URL, token included (``http://HOST:PORT/?token=...``), once
        the server listens.

    Raises
    ------
    pvcosim.bus.security.CredentialsError
        Unreadable credentials.
    WebError
        Not a results folder; an address that cannot be listened on.
    """
    from pvcosim.bus.security import Identity, read_identity
    from pvcosim.web.feed import Board, LiveFeed, load_results, read_json

    feed = None
    if isinstance(source, Identity):
        ident = source if connect is None else _with_router(source, connect)
        folder = Path(results) if results is not None else None
        board = Board(ident.run_id, read_json(folder / "plan.json") if folder else None)
        feed = LiveFeed(board, identity=ident, results=folder)
        beside = folder
    else:
        path = Path(source)
        if path.is_dir():
            board = load_results(path)
            beside = path
        else:
            if path.exists() or not wait:
                run_id = read_identity(path).run_id  # a clear error for a bad file
            else:
                run_id = "?"
            beside = path.resolve().parent
            folder = Path(results) if results is not None else beside
            if results is None and not (folder / "plan.json").exists() and path.exists():
                folder = None
            plan = read_json(folder / "plan.json") if folder is not None else None
            if plan is not None and (run_id == "?" or plan.get("run_id") == run_id):
                run_id = plan["run_id"]
            else:
                plan = None
            board = Board(run_id, plan)
            feed = LiveFeed(board, credentials=path, connect=connect, results=folder)
    from pvcosim.web.page import run_server

    written: list[Path] = []

    def listening(url: str) -> None:
        if beside is not None:
            written.extend(write_token_file(beside, url))
        if ready is not None:
            ready(url)

    try:
        run_server(board, feed.poll if feed else None, address, port, seconds=seconds,
                   ready=listening)  # fmt: skip
    finally:
        if feed is not None:
            feed.close()
        for f in written:
            f.unlink(missing_ok=True)


def token_file(folder: str | Path, port: int) -> Path:
    """Where the dashboard serving on ``port`` keeps its URL and token: ``dashboard-PORT.json``
    in ``folder`` (beside the run's ``monitor.json``, or in the results folder served)."""
    return Path(folder) / f"dashboard-{int(port)}.json"


def write_token_file(folder: str | Path, url: str) -> list[Path]:
    """Write the dashboard's ``url`` (with its token) to :func:`token_file`, readable by its
    owner only (0600); returns ``[the file]``, or ``[]`` when it cannot be written, said in
    one line on stderr (the printed URL is then the only copy)."""
    from urllib.parse import urlsplit

    from pvcosim.bus.security import write_private
    from pvcosim.web.page import token_of

    path = token_file(folder, urlsplit(url).port)
    text = json.dumps({"url": url, "token": token_of(url), "pid": os.getpid()}, indent=1)
    try:
        return [write_private(path, text + "\n")]
    except OSError as exc:
        print(f"pvcosim web: cannot write {path} ({exc.strerror or exc}): the URL printed is the "
              "only copy of the page's token", file=sys.stderr, flush=True)  # fmt: skip
        return []


def _with_router(ident, router: str):
    from dataclasses import replace

    return replace(ident, router=router)


# -- as its own process (pvcosim run --web) ----------------------------------------------------
class Dashboard:
    """A dashboard process started by :func:`start_dashboard`; :meth:`stop` ends it."""

    def __init__(self, proc: subprocess.Popen, url: str, log):
        self.proc, self.url, self._log = proc, url, log

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGTERM, then SIGKILL after ``timeout_s``."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        self._log.close()


def start_dashboard(
    credentials: str | Path,
    web: str,
    log_file: str | Path,
    *,
    timeout_s: float = 60.0,
) -> Dashboard:
    """Start the dashboard of a run as a process of its own (``pvcosim run --web``).

    It waits for ``credentials`` (the run's ``monitor.json``) to appear and follows it; its
    log goes to ``log_file``. Returns once the page is served (the process says so on its
    standard output, with the URL and its token: :attr:`Dashboard.url`); stop it with
    :meth:`Dashboard.stop` when the run ends.

    Raises
    ------
    WebError
        A bad ``web`` address, or the dashboard stopped before it served (its message).
    """
    host, port = parse_address(web)
    log_path = Path(log_file)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = open(log_path, "ab")  # noqa: SIM115 - closed by Dashboard.stop
    cmd = [
        sys.executable,
        "-P",
        "-m",
        "pvcosim.web",
        "--credentials",
        str(credentials),
        "--wait",
        "--web",
        f"[{host}]:{port}" if ":" in host else f"{host}:{port}",
    ]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=log,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    dash = Dashboard(proc, "", log)
    line = ""
    # the ready handshake: the line the dashboard prints once it listens (or its end)
    if select.select([proc.stdout], [], [], timeout_s)[0]:
        line = proc.stdout.readline().decode(errors="replace")
    if not line.startswith(READY):
        dash.stop()
        tail = log_path.read_text(errors="replace").strip().splitlines()[-1:] or [line.strip()]
        raise WebError(f"the dashboard did not start: {tail[0]}")
    dash.url = line.split()[-1]
    return dash


# -- command line ------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m pvcosim.web",
        description="Serve a live dashboard of a pvcosim run (or of a finished run's folder).",
    )
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--credentials", help="the run's monitor credentials (RESULTS/monitor.json)")
    src.add_argument("--results", dest="folder", help="a finished run's results folder")
    p.add_argument("--connect", default=None, help="router endpoint (default: the credentials')")
    p.add_argument(
        "--web",
        default=f"{DEFAULT_HOST}:{DEFAULT_PORT}",
        metavar="[HOST:]PORT",
        help=f"where to serve the page (default {DEFAULT_HOST}:{DEFAULT_PORT})",
    )
    p.add_argument("--seconds", type=float, default=None, help="stop after this many seconds")
    p.add_argument(
        "--wait", action="store_true", help="wait for a credentials file that is not there yet"
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """``python -m pvcosim.web``; returns the exit code (2 with one line for bad input)."""
    from pvcosim.bus.security import CredentialsError

    args = build_parser().parse_args(argv)
    try:
        host, port = parse_address(args.web)
        if args.credentials is None and not Path(args.folder).is_dir():
            raise WebError(f"--results: {args.folder}: no such folder")

        def ready(url: str) -> None:
            print(f"{READY} {url}", flush=True)

        source = args.credentials or args.folder
        serve(
            source,
            host,
            port,
            connect=args.connect,
            wait=args.wait,
            seconds=args.seconds,
            ready=ready,
        )
    except (ValueError, CredentialsError) as exc:  # WebError is a ValueError
        print(f"pvcosim web: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    return 0


__all__ = ["Dashboard", "WebError", "main", "parse_address", "serve", "start_dashboard"]
