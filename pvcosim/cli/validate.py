"""``pvcosim validate``: a scenario or a compose file checked as run or up would, nothing
started."""

from __future__ import annotations

import argparse
from pathlib import Path

from pvcosim.bus.config import DEFAULT_ROUTER
from pvcosim.cli.options import overrides, set_option

NAME = "validate"
HELP = "check a scenario or a compose file as run/up would, report every problem, start nothing"


def add_arguments(v: argparse.ArgumentParser) -> None:
    """The file and the options of ``run`` (or ``up``) that change what is checked."""
    v.add_argument("file", help="a scenario or a compose file")
    set_option(v, "as for run")
    for flag, kind, metavar in (
        ("--houses", int, "N"), ("--minutes", int, "M"), ("--days", int, "D"),
        ("--checkpoint-every", int, "MINUTES"), ("--pools", int, "K"),
        ("--warmup", int, "MINUTES"), ("--seed", int, "SEED"), ("--step-s", int, "SECONDS"),
        ("--realtime", float, "FACTOR"),
    ):  # fmt: skip
        v.add_argument(flag, type=kind, default=None, metavar=metavar, help="as for run")
    v.add_argument("--out", default=None, help="results folder, as for run")
    v.add_argument("--run-id", default=None, help="as for run")
    v.add_argument("--router", default=DEFAULT_ROUTER, metavar="ENDPOINT", help="as for run")
    v.add_argument("--timeout", type=float, default=30.0, metavar="SECONDS", help="as for run")
    v.add_argument("--host", default=None, help="compose file: check as `up --host HOST` would")


def handle(args: argparse.Namespace) -> int:
    """The same checks as ``run`` (a scenario) or ``up`` (a compose file), nothing started."""
    from pvcosim.preflight import check_compose, check_run
    from pvcosim.scenario import ScenarioError, read_toml

    path = Path(args.file)
    doc = read_toml(path, ScenarioError)
    if "service" in doc or "router_host" in doc:
        comp, plan = check_compose(path, overrides(args), host=args.host, timeout_s=args.timeout)
        hosts = sorted({p["host"] for p in plan.participants})
        print(f"{path}: valid compose file (run {plan.run_id}, hosts {', '.join(hosts)})")
        return 0
    s, plan, out = check_run(
        path, overrides(args), run_id=args.run_id, router=args.router, out_dir=args.out,
        timeout_s=args.timeout,
    )  # fmt: skip
    n, m = s["houses"]["count"], s["run"]["minutes"]
    print(f"{path}: valid ({n} houses, {m} minutes, results in {out})")
    return 0
