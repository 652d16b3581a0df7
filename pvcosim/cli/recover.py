"""``pvcosim recover``: what a stopped recorder left, merged, and its manifest marked aborted."""

from __future__ import annotations

import argparse

NAME = "recover"
HELP = "merge what a stopped recorder left and mark its manifest aborted"


def add_arguments(rc: argparse.ArgumentParser) -> None:
    """The results folder and ``--force``."""
    rc.add_argument("results", help="the results folder of the stopped run")
    rc.add_argument(
        "--force", action="store_true", help="the recorder ran on another host and has stopped"
    )


def handle(args: argparse.Namespace) -> int:
    """Recover the folder and print its status and rows."""
    from pvcosim.results.recover import recover

    m = recover(args.results, force=args.force)
    print(
        f"{args.results}: {m['status']}"
        + (f": {m['abort_reason']}" if m.get("abort_reason") else "")
    )
    print(f"  rows: {m.get('rows')}")
    return 0
