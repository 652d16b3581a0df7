"""The process entry of every pvcosim service: its options, logging, signals, session and exit.

A simulator service is ``service_main(ItsParticipant)``; the orchestrator and the recorder,
which run loops of their own, take the same pieces: :func:`start_service` (the options of
:func:`common_arguments`, the logging, the signal handlers, the plan), :func:`service_bus` (a
session of :func:`session_config` and the :class:`~pvcosim.bus.transport.Bus` on it) and
:func:`exit_code` (a run that cannot go on exits 1 with its message, no traceback).

Sessions are always closed (``with`` block, SIGTERM turned into SystemExit), so a stopped
service never hangs on Zenoh's callback threads.
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import replace
from typing import Any

import zenoh

from pvcosim.bus.config import DEFAULT_ROUTER, open_session, zenoh_config
from pvcosim.bus.lockstep import Participant, ParticipantLoop
from pvcosim.bus.security import (
    LAUNCHER,
    PEER_LOG_FILTER,
    CredentialsError,
    access_control,
    client_config,
    peer_config,
    read_identity,
)
from pvcosim.bus.transport import Bus, write_trace
from pvcosim.checkpoint import CheckpointError
from pvcosim.errors import BusError, SetupError
from pvcosim.plan import Plan

log = logging.getLogger("pvcosim")

#: The errors a service exits with, their message logged and no traceback (:func:`exit_code`).
SERVICE_ERRORS = (BusError, CredentialsError, SetupError, CheckpointError)


def common_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The options every pvcosim service takes."""
    parser.add_argument("--plan", required=True, help="run plan (JSON) written by the launcher")
    parser.add_argument("--name", required=True, help="this participant's name in the plan")
    parser.add_argument(
        "--router", default=DEFAULT_ROUTER, help=f"Zenoh router endpoint (default {DEFAULT_ROUTER})"
    )
    parser.add_argument(
        "--credentials",
        default=None,
        help="this participant's credentials file (0600 JSON, written by the launcher); "
        "without it the service connects unauthenticated, which a pvcosim router refuses",
    )
    parser.add_argument("--log-level", default="INFO", help="logging level (default INFO)")
    parser.add_argument(
        "--timeout",
        type=float,
        default=30.0,
        help="seconds to wait for a peer before stopping the run with an error (default 30)",
    )
    return parser


def session_config(args: argparse.Namespace, plan: Plan) -> zenoh.Config:
    """The session configuration of a service: its identity from ``--credentials`` (which
    must be of this run and this participant), a client of the router or, where the
    credentials say so, a peer with direct links to the others (under the access control of
    :func:`pvcosim.bus.security.access_control`, built from the plan); an unauthenticated
    client without credentials."""
    if args.credentials is None:
        return zenoh_config("client", connect=[args.router], connect_timeout_s=args.timeout)
    ident = read_identity(args.credentials)
    if ident.run_id != plan.run_id or ident.user != args.name:
        raise CredentialsError(
            f"{args.credentials}: credentials of {ident.user!r} in run {ident.run_id!r}, "
            f"not of {args.name!r} in run {plan.run_id!r}"
        )
    ident = replace(ident, router=args.router)
    if ident.mode == "peer":
        # Its listener's refusals go to its log, where the launcher counts them.
        zenoh.init_log_from_env_or(PEER_LOG_FILTER)
        acl = access_control(plan, [LAUNCHER], by="cert_common_names", peer=True)
        return peer_config(ident, acl, connect_timeout_s=args.timeout)
    return client_config(ident, connect_timeout_s=args.timeout)


def setup_logging(level: str, name: str) -> None:
    logging.basicConfig(
        level=getattr(logging, level.upper(), logging.INFO),
        format=f"%(asctime)s {name} %(levelname)s %(message)s",
        stream=sys.stderr,
    )


def exit_on_signal(signum: int, _frame: Any) -> None:
    """A signal handler: SystemExit with the shell's code of death by ``signum``."""
    raise SystemExit(128 + signum)


def install_signal_handlers() -> None:
    """SIGTERM and SIGINT unwind the stack so ``with`` blocks close the Zenoh session."""
    signal.signal(signal.SIGTERM, exit_on_signal)
    signal.signal(signal.SIGINT, exit_on_signal)


def ignore_signals() -> None:
    """SIGTERM and SIGINT ignored from now on: the clean-up (FMU instances, temp folders, the
    recorder's files) must not be cut short by a second SIGTERM. (Ignored, not blocked: Zenoh's
    threads would take a blocked process-wide signal.)"""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def start_service(
    prog: str,
    argv: list[str] | None,
    add_options: Callable[[argparse.ArgumentParser], Any] | None = None,
) -> tuple[argparse.Namespace, Plan]:
    """Parse a service's options (:func:`common_arguments`, and those ``add_options`` adds),
    set up its logging and signal handlers, and load its plan."""
    parser = common_arguments(argparse.ArgumentParser(prog=prog))
    if add_options is not None:
        add_options(parser)
    args = parser.parse_args(argv)
    setup_logging(args.log_level, args.name)
    install_signal_handlers()
    return args, Plan.load(args.plan)


@contextmanager
def service_bus(args: argparse.Namespace, plan: Plan) -> Iterator[Bus]:
    """The service's :class:`Bus`, on a session of :func:`session_config` closed on leaving."""
    conf = session_config(args, plan)
    with open_session(conf) as session:
        yield Bus(session, plan.run_id, args.name)


def exit_code(args: argparse.Namespace, body: Callable[[], int]) -> int:
    """``body()``'s exit code, or 1 with the message logged (no traceback) when it stops on
    one of :data:`SERVICE_ERRORS` or cannot reach the router."""
    try:
        return body()
    except SERVICE_ERRORS as exc:
        log.error("%s", exc)
        return 1
    except zenoh.ZError as exc:
        log.error("%s: cannot reach the router at %s: %s", args.name, args.router, exc)
        return 1


def service_main(model_cls: type[Participant], argv: list[str] | None = None) -> int:
    """Entry point of a simulator service: ``python -m pvcosim.services.<kind> --plan ...``."""
    args, plan = start_service(f"pvcosim-{model_cls.kind}", argv)
    model = model_cls(plan, args.name)

    def run() -> int:
        model.setup()
        with service_bus(args, plan) as bus:
            stop = ParticipantLoop(bus, plan, model, args.timeout).run()
        write_trace(args.name)
        if not stop.get("ok", False):
            log.info("run aborted: %s", stop.get("reason"))
        return 0

    try:
        return exit_code(args, run)
    finally:
        ignore_signals()
        model.close()
