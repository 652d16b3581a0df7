"""``pvcosim up``: one host's services of a compose file."""

from __future__ import annotations

import argparse
from pathlib import Path

from pvcosim.cli.options import service_options
from pvcosim.cli.results import print_metrics

NAME = "up"
HELP = "start one host's services of a compose file"


def add_arguments(u: argparse.ArgumentParser) -> None:
    """The compose file and which of its hosts this is."""
    u.add_argument("compose", help="the compose file (TOML), e.g. deploy/compose/two-hosts.toml")
    u.add_argument("--host", required=True, help="which of the compose file's hosts this is")
    service_options(u, router_default=None)


def handle(args: argparse.Namespace) -> int:
    """Run the host's services; on the host of the recorder, print the run's metrics."""
    from pvcosim.launch.compose import up

    stop = up(
        args.compose,
        args.host,
        router=args.router,
        log_level=args.log_level,
        timeout_s=args.timeout,
        progress=not args.quiet,
    )
    print(f"host {args.host}: run {stop.get('reason')}")
    out = Path(stop.get("out_dir") or "")
    if stop.get("out_dir") and (out / "metrics.json").exists():
        return print_metrics(out)  # this host holds the recorder: the run's results
    return 0
