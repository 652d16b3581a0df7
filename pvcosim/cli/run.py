"""``pvcosim run``: a scenario with every service on this machine."""

from __future__ import annotations

import argparse

from pvcosim.cli.options import overrides, service_options, set_option, size_options, web_address
from pvcosim.cli.results import print_metrics

NAME = "run"
HELP = "run a scenario with every service on this machine"


def add_arguments(r: argparse.ArgumentParser) -> None:
    """The scenario file and the options that change it or where its results go."""
    r.add_argument("scenario", help="the scenario file (TOML), e.g. deploy/scenarios/case1.toml")
    r.add_argument(
        "--seed", type=int, default=None, help="the scenario's seed (run.seed): every random draw"
    )
    r.add_argument("--out", default=None, help="results folder (default out/<run id>)")
    size_options(r, "")
    _run_keys(r)
    r.add_argument(
        "--device",
        type=int,
        action="append",
        metavar="HOUSE",
        help="house HOUSE's thermostat is a device in the loop (deploy.devices): it joins as "
        "the one-house pool device-HOUSE, for which the line to join with is printed "
        "(docs/realtime.md; repeatable)",
    )
    r.add_argument("--run-id", default=None, help="run id (default: the scenario's name)")
    r.add_argument(
        "--web",
        default=None,
        metavar="[HOST:]PORT",
        help="serve the run's live dashboard there while it runs, e.g. 5006 (docs/dashboard.md)",
    )
    set_option(
        r,
        "set a scenario key, e.g. --set grid.svr.delay_s=120 --set run.seed=7 (repeatable; "
        "the value is read as TOML, checked like the file's keys)",
    )
    r.add_argument(
        "--external",
        action="append",
        metavar="NAME",
        help="a participant this command does not start (e.g. controller): its credentials are "
        "made and the line to join with is printed; the run waits for it (repeatable)",
    )
    service_options(r)


def _run_keys(r: argparse.ArgumentParser) -> None:
    """``--days``, ``--pools``, ``--checkpoint-every``, ``--warmup``, ``--step-s`` and
    ``--realtime``: how long and how the run steps (keys of ``[run]``, and ``deploy.pools``)."""
    r.add_argument(
        "--days", type=int, default=None, help="number of whole days to simulate (run.days)"
    )
    r.add_argument(
        "--pools",
        type=int,
        default=None,
        help="building pool processes (deploy.pools; default: the scenario's)",
    )
    r.add_argument(
        "--checkpoint-every",
        type=int,
        default=None,
        metavar="MINUTES",
        help="every service saves its state every MINUTES (run.checkpoint_every_min), so that "
        "`pvcosim resume` can continue the run should it stop",
    )
    r.add_argument(
        "--warmup",
        type=int,
        default=None,
        metavar="MINUTES",
        help="minutes simulated before the first recorded one (run.warmup_min)",
    )
    r.add_argument(
        "--step-s",
        type=int,
        default=None,
        metavar="SECONDS",
        help="length of every step (run.step_s; default 60): a divisor of 60 or whole minutes "
        "up to 900 that divide a day",
    )
    r.add_argument(
        "--realtime",
        type=float,
        default=None,
        metavar="FACTOR",
        help="hold every recorded step to its wall-clock slot (run.realtime): FACTOR simulated "
        "seconds per second, 1 = the wall clock; the lag of every step goes to realtime.csv and "
        "the run stops once a step ends run.realtime_tolerance_s (0.5) after its slot; a slot "
        "(step_s / FACTOR) must be 0.001-3600 s and FACTOR at most 10000",
    )


def handle(args: argparse.Namespace) -> int:
    """Run the scenario, then print its headline metrics."""
    from pvcosim.launch.run import run_scenario

    if args.web is not None:
        web_address(args.web)
    out = run_scenario(
        args.scenario,
        args.out,
        router=args.router,
        overrides=overrides(args),
        run_id=args.run_id,
        log_level=args.log_level,
        timeout_s=args.timeout,
        progress=not args.quiet,
        external=args.external,
        web=args.web,
    )
    return print_metrics(out)
