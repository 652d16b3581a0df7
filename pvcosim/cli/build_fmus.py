"""``pvcosim build-fmus``: the house FMU and the C stepping loop, compiled (cached)."""

from __future__ import annotations

import argparse

NAME = "build-fmus"
HELP = "compile the house FMU and the C stepping loop (cached)"


def add_arguments(b: argparse.ArgumentParser) -> None:
    """``--force``."""
    b.add_argument("--force", action="store_true", help="compile again even if cached")


def handle(args: argparse.Namespace) -> int:
    """Build both and print their paths."""
    from pvcosim.houses.build import build_house_fmu, build_stepper

    print(build_house_fmu(force=args.force))
    print(build_stepper(force=args.force))
    return 0
