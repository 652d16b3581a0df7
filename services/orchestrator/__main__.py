"""``python -m pvcosim.services.orchestrator --plan PLAN --name orchestrator ...``"""

from __future__ import annotations

import argparse
import logging
import sys

from pvcosim.bus.config import open_session
from pvcosim.bus.participant import (
    Bus,
    BusError,
    common_arguments,
    install_signal_handlers,
    session_config,
    setup_logging,
)
from pvcosim.plan import Plan
from pvcosim.services.orchestrator.orchestrator import Orchestrator
from pvcosim.weather.sources import load_weather

log = logging.getLogger("pvcosim.orchestrator")


def main(argv: list[str] | None = None) -> int:
    parser = common_arguments(argparse.ArgumentParser(prog="pvcosim-orchestrator"))
    parser.add_argument(
        "--join-timeout",
        type=float,
        default=None,
        help="seconds to wait for every participant (default: the plan's join_timeout_s)",
    )
    args = parser.parse_args(argv)
    setup_logging(args.log_level, args.name)
    install_signal_handlers()
    plan = Plan.load(args.plan)
    s = plan.scenario
    weather = load_weather(dict(s["weather"]), s["run"]["seed"], plan.data_span()[1])
    conf = session_config(args, plan)
    with open_session(conf) as session:
        bus = Bus(session, plan.run_id, args.name)
        join_s = plan.join_timeout_s if args.join_timeout is None else args.join_timeout
        orch = Orchestrator(bus, plan, weather, args.timeout, join_s)
        try:
            wall = orch.run()
        except BusError as exc:
            log.error("run stopped: %s", exc)
            orch.stop(False, str(exc))
            return 1
        except BaseException as exc:
            orch.stop(False, f"orchestrator stopped: {type(exc).__name__} {exc}", grace_s=1.0)
            raise
        orch.stop(True, "completed", wall)
        log.info("run completed: %d steps in %.2f s", plan.steps, wall)
    return 0


if __name__ == "__main__":
    sys.exit(main())
