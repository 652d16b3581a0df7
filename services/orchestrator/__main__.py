"""``python -m pvcosim.services.orchestrator --plan PLAN --name orchestrator ...``"""

from __future__ import annotations

import argparse
import logging
import sys

from pvcosim.bus.entry import exit_code, service_bus, start_service
from pvcosim.errors import BusError
from pvcosim.plan import Plan
from pvcosim.services.orchestrator.orchestrator import Orchestrator
from pvcosim.weather.sources import Weather, load_weather

log = logging.getLogger("pvcosim.orchestrator")


def _options(parser: argparse.ArgumentParser) -> None:
    """The orchestrator's own options, besides every service's."""
    parser.add_argument(
        "--join-timeout",
        type=float,
        default=None,
        help="seconds to wait for every participant (default: the plan's join_timeout_s)",
    )


def orchestrate(args: argparse.Namespace, plan: Plan, weather: Weather) -> int:
    """Run the plan on the bus and stop the run however it ends; the exit code."""
    with service_bus(args, plan) as bus:
        join_s = plan.schedule.join_timeout_s if args.join_timeout is None else args.join_timeout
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
        log.info("run completed: %d steps in %.2f s", plan.clock.steps, wall)
    return 0


def main(argv: list[str] | None = None) -> int:
    args, plan = start_service("pvcosim-orchestrator", argv, _options)
    s = plan.scenario
    weather = load_weather(dict(s["weather"]), s["run"]["seed"], plan.clock.data_span()[1])
    return exit_code(args, lambda: orchestrate(args, plan, weather))


if __name__ == "__main__":
    sys.exit(main())
