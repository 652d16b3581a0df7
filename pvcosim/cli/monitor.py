"""``pvcosim monitor``: a running co-simulation watched, a line per refresh or in the
browser (``--web``)."""

from __future__ import annotations

import argparse
import sys

from pvcosim.cli.options import UsageError, web_address
from pvcosim.cli.results import results_folder

NAME = "monitor"
HELP = "watch a running co-simulation (a line per refresh)"


def add_arguments(mo: argparse.ArgumentParser) -> None:
    """What to watch (credentials or a results folder), how and for how long."""
    mo.add_argument(
        "keyexpr",
        nargs="?",
        default=None,
        help="also print every message on this key expression, e.g. "
        "'pvcosim/case1/data/houses/*' (default: the minute lines only)",
    )
    mo.add_argument(
        "--credentials",
        default=None,
        help="the run's monitor credentials: RESULTS/monitor.json of a running `pvcosim run`, "
        "or KEYS/monitor/credentials.json of `pvcosim certs`",
    )
    mo.add_argument(
        "--web",
        default=None,
        metavar="[HOST:]PORT",
        help="serve a live dashboard of the run in the browser instead of the lines, e.g. 5006 "
        "(http://127.0.0.1:5006/?token=..., the URL printed) or 0.0.0.0:5006 for other "
        "machines (docs/dashboard.md)",
    )
    mo.add_argument(
        "--results",
        default=None,
        metavar="FOLDER",
        help="with --web: the dashboard of a finished run's results folder instead of a live run",
    )
    mo.add_argument(
        "--connect", default=None, help="router endpoint (default: the one in the credentials)"
    )
    mo.add_argument("--minutes", type=int, default=None, help="stop after this many minute lines")
    mo.add_argument("--seconds", type=float, default=None, help="stop after this many seconds")
    mo.add_argument(
        "--every",
        type=float,
        default=1.0,
        metavar="SECONDS",
        help="refresh period [s]: the newest complete minute is shown at each refresh",
    )


def handle(args: argparse.Namespace) -> int:
    """Print the run's minute lines until it ends or a limit is reached."""
    from dataclasses import replace

    from pvcosim.bus.security import read_identity
    from pvcosim.monitor import monitor

    if args.web is not None:
        return _monitor_web(args)
    if args.credentials is None:
        raise UsageError(
            "monitor: give --credentials RESULTS/monitor.json (--results FOLDER only with --web)"
        )
    ident = read_identity(args.credentials)
    if args.connect:
        ident = replace(ident, router=args.connect)
    print(f"pvcosim monitor: run {ident.run_id} at {ident.router} (Ctrl-C leaves)", file=sys.stderr)
    monitor(ident, args.keyexpr, minutes=args.minutes, seconds=args.seconds, every_s=args.every)
    return 0


def _monitor_web(args: argparse.Namespace) -> int:
    """``monitor --web``: the live dashboard of a run (or of a finished run's folder)."""
    from pvcosim.web import serve

    host, port = web_address(args.web)
    if (args.credentials is None) == (args.results is None):
        raise UsageError("monitor --web: give one of --credentials (a live run) or --results")
    if args.results is not None:
        results_folder(args.results, "monitor --web --results")
    if args.credentials is not None:
        from pvcosim.bus.security import read_identity

        read_identity(args.credentials)  # a clear error for a bad file, before serving

    def ready(url: str) -> None:
        what = args.results or f"the run of {args.credentials}"
        print(f"pvcosim monitor: dashboard of {what} at {url} (Ctrl-C stops)", file=sys.stderr)

    try:
        serve(
            args.credentials or args.results,
            host,
            port,
            connect=args.connect,
            seconds=args.seconds,
            ready=ready,
        )
    except ValueError as exc:  # WebError: a folder that is not a run's, an address in use
        raise UsageError(f"monitor --web: {exc}") from None
    return 0
