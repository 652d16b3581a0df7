"""``pvcosim report``: the paper's figures drawn from a results folder."""

from __future__ import annotations

import argparse
import sys

from pvcosim.cli.options import FORMAT_HELP, UsageError, formats
from pvcosim.cli.results import results_folder

NAME = "report"
HELP = "draw the paper's figures from a results folder"


def add_arguments(rp: argparse.ArgumentParser) -> None:
    """The results folder, where the figures go and their formats."""
    rp.add_argument("results", help="the results folder of a run (its --out)")
    rp.add_argument("--figures", default=None, help="output folder (default RESULTS/figures)")
    rp.add_argument("--format", default="png", help=FORMAT_HELP)


def handle(args: argparse.Namespace) -> int:
    """Draw the figures (recovering a folder a recorder left unfinished first) and print
    their paths."""
    from pvcosim.report import NothingRecorded, make_report
    from pvcosim.results.recover import needs_recovery, recover

    results_folder(args.results, "report")
    figure_formats = formats(args.format)
    if needs_recovery(args.results):  # a recorder that never finished: say so first
        m = recover(args.results)
        print(f"{args.results}: {m['status']}: {m.get('abort_reason')}", file=sys.stderr)
        results_folder(args.results, "report")  # its streams may have held no whole minute
    try:
        for path in make_report(args.results, args.figures, figure_formats, log=_note):
            print(path)
    except NothingRecorded as exc:
        raise UsageError(f"report: {exc}") from None
    return 0


def _note(text: str) -> None:
    print(f"pvcosim: {text}", file=sys.stderr)
