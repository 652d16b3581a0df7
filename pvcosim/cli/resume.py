"""``pvcosim resume``: a stopped or crashed run continued from a checkpoint."""

from __future__ import annotations

import argparse

from pvcosim.cli.options import service_options
from pvcosim.cli.results import print_metrics

NAME = "resume"
HELP = "continue a stopped or crashed run from its newest complete checkpoint"


def add_arguments(rs: argparse.ArgumentParser) -> None:
    """The results folder, the pools and the checkpoint to resume from."""
    rs.add_argument("results", help="the results folder of a run made with --checkpoint-every")
    rs.add_argument(
        "--pools", type=int, default=None, help="number of building pools (default: as before)"
    )
    rs.add_argument(
        "--step",
        type=int,
        default=None,
        metavar="K",
        help="resume from the complete checkpoint of step K (checkpoints/stepK; the newest two "
        "are kept) instead of the newest",
    )
    service_options(rs)


def handle(args: argparse.Namespace) -> int:
    """Resume the run, then print its headline metrics."""
    from pvcosim.launch.run import resume_run

    out = resume_run(
        args.results,
        pools=args.pools,
        step=args.step,
        router=args.router,
        log_level=args.log_level,
        timeout_s=args.timeout,
        progress=not args.quiet,
    )
    return print_metrics(out)
