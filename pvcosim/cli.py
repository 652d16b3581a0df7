"""The ``pvcosim`` command line."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from pvcosim.bus.config import DEFAULT_ROUTER
from pvcosim.loading import PAPER_PEAK_SHARE

DESCRIPTION = """\
pvcosim: a distributed co-simulation of a PV-rich residential community. House FMUs (heat
pump, water heater, occupancy, thermal mass), PV, a radial feeder's power flow with a step
voltage regulator and a voltage controller run as separate processes that exchange
step-stamped values over Eclipse Zenoh, in lockstep, on one machine or several."""

#: When this process started the command (the time a user waits, printed after a run).
STARTED = time.monotonic()

EPILOG = """\
examples:
  pvcosim run deploy/scenarios/case1.toml --out out/case1   the paper's Case 1, a day
  pvcosim monitor --credentials out/case1/monitor.json      watch it while it runs
  pvcosim monitor --web 5006 --credentials out/case1/monitor.json
                                                  the same in the browser (the URL printed)
  pvcosim report out/case1 --format png,pdf                 its figures
  pvcosim cases --out out/cases                             the paper's five cases
  pvcosim COMMAND --help                                    a command's options

docs/ in the source tree: scenario.md (every scenario key), results.md (every column), deploy.md
(several hosts), security.md (the bus's access control), dashboard.md (the web dashboard)."""


def _overrides(args: argparse.Namespace) -> dict:
    """Scenario overrides from ``--set KEY=VALUE`` (applied first) and the shortcut options."""
    from pvcosim.scenario import parse_assignment

    overrides = dict(parse_assignment(a) for a in (getattr(args, "set", None) or []))
    if getattr(args, "houses", None) is not None:
        overrides["houses.count"] = args.houses
    if getattr(args, "minutes", None) is not None:
        overrides["run.minutes"] = args.minutes
    if getattr(args, "days", None) is not None:
        overrides["run.days"] = args.days
    if getattr(args, "checkpoint_every", None) is not None:
        overrides["run.checkpoint_every_min"] = args.checkpoint_every
    if getattr(args, "pools", None) is not None:
        overrides["deploy.pools"] = args.pools
    if getattr(args, "warmup", None) is not None:
        overrides["run.warmup_min"] = args.warmup
    if getattr(args, "seed", None) is not None:
        overrides["run.seed"] = args.seed
    if getattr(args, "step_s", None) is not None:
        overrides["run.step_s"] = args.step_s
    if getattr(args, "realtime", None) is not None:
        overrides["run.realtime"] = args.realtime
    if getattr(args, "device", None):
        overrides["deploy.devices"] = list(args.device)
    return overrides


def _resume(args: argparse.Namespace) -> int:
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
    return _print_metrics(out)


def _web_address(text: str) -> tuple[str, int]:
    """``--web``'s ``[HOST:]PORT`` as (host, port), checked before anything starts
    (UsageError otherwise)."""
    from pvcosim.web import WebError, parse_address

    try:
        return parse_address(text)
    except WebError as exc:
        raise UsageError(str(exc)) from None


def _run(args: argparse.Namespace) -> int:
    from pvcosim.launch.run import run_scenario

    if args.web is not None:
        _web_address(args.web)
    overrides = _overrides(args)
    out = run_scenario(
        args.scenario,
        args.out,
        router=args.router,
        overrides=overrides,
        run_id=args.run_id,
        log_level=args.log_level,
        timeout_s=args.timeout,
        progress=not args.quiet,
        external=args.external,
        web=args.web,
    )
    return _print_metrics(out)


def metrics_lines(metrics: dict, command_s: float | None = None) -> list[str]:
    """The run's headline metrics as the command prints them: rounded, with units (every
    value in full is in ``metrics.json``)."""

    def num(key: str, fmt: str, unit: str = "") -> str:
        v = metrics.get(key)
        return "n/a" if v is None else f"{v:{fmt}}{unit}"

    bus = metrics.get("monitored_bus")
    taps = metrics.get("svr_tap_operations")
    rows = [
        ("houses", num("n_houses", "d")),
        ("minutes recorded", num("minutes", "d")),
        ("lowest voltage", num("min_voltage_pu", ".4f", " p.u.")
         + (f" (bus {metrics['min_voltage_bus']})" if metrics.get("min_voltage_bus") else "")),
        ("highest voltage", num("max_voltage_pu", ".4f", " p.u.")),
        (f"ANSI excursion{f' at bus {bus}' if bus else ''}",
         num("voltage_excursion_pu_min", ".3f", " p.u.-min")),
        ("SVR tap operations", "no SVR" if taps is None else f"{taps}"),
        ("HVAC cycles per unit", num("hvac_cycles_per_unit", ".1f")),
        ("comfort excursion", num("zone_temp_excursion_max_c", ".2f", " °C") + " (largest)"),
        ("lockstep wall time", num("wall_s", ".1f", " s") + " (warm-up included"
         + ("" if "wall_s_resumed" not in metrics
            else f"; {num('wall_s_resumed', '.1f', ' s')} of it since the last resume") + ")"),
    ]  # fmt: skip
    if command_s is not None:
        rows.append(("this command", f"{command_s:.1f} s (set-up, start-up and results too)"))
    return [f"  {name:26s} {value}" for name, value in rows]


def _print_metrics(out) -> int:
    metrics = json.loads((out / "metrics.json").read_text())
    print(f"results in {out} (every metric in full: metrics.json)")
    for line in metrics_lines(metrics, time.monotonic() - STARTED):
        print(line)
    return 0


def _compare(args: argparse.Namespace) -> int:
    from pvcosim.api import compare, load

    for d in args.results:
        results_folder(d, "compare")
    try:
        runs = [load(d) for d in args.results]
    except FileNotFoundError as exc:
        print(f"pvcosim: {exc}", file=sys.stderr)
        return 2
    table = compare(runs, out=args.out)
    print(table.to_string(float_format=lambda v: f"{v:.4g}"))
    print(f"comparison in {args.out}")
    return 0


def _peak_share(args: argparse.Namespace, source: str) -> float | None:
    """``--peak-share`` checked: a share in (0, 1], or None for 0 (no calibration)."""
    from pvcosim.scenario import ScenarioError

    share = args.peak_share
    if not 0 <= share <= 1:
        raise ScenarioError([f"--peak-share: must be in [0, 1] (0: no calibration), got {share}"],
                            source)  # fmt: skip
    return share or None


def _strategies(args: argparse.Namespace) -> int:
    from pvcosim.study import run_strategies

    path = run_strategies(
        args.out,
        houses=args.houses,
        minutes=args.minutes,
        seeds=args.seeds,
        days=args.weather_days,
        jobs=args.jobs,
        strategies=args.strategies,
        overrides=_overrides(args),
        peak_share=_peak_share(args, "pvcosim strategies"),
        router=args.router,
        timeout_s=args.timeout,
        progress=not args.quiet,
    )
    print(f"comparison in {path}")
    return 0


def _up(args: argparse.Namespace) -> int:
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
        return _print_metrics(out)  # this host holds the recorder: the run's results
    return 0


def _build(_args: argparse.Namespace) -> int:
    from pvcosim.houses.build import build_house_fmu, build_stepper

    print(build_house_fmu(force=_args.force))
    print(build_stepper(force=_args.force))
    return 0


#: ``--format`` of report and cases.
FORMAT_HELP = "figure formats, comma-separated: png (200 dpi), svg, pdf (vector), e.g. png,svg,pdf"


class UsageError(ValueError):
    """A command given something it cannot use: one line, exit status 2."""


def results_folder(path: str, command: str) -> str:
    """``path`` if it is a pvcosim results folder (the ``--out`` of a run), else UsageError
    naming what is missing; nothing is created."""
    d = Path(path)
    if not d.is_dir():
        raise UsageError(f"{command}: {path}: no such folder (give the --out folder of a run)")
    if not (d / "manifest.json").is_file():
        raise UsageError(
            f"{command}: {path} is not the results folder of a run (no manifest.json in it)"
        )
    bus = d / "bus.parquet"
    recorded = bus.is_file() or any(bus.glob("day-*.parquet"))
    if not recorded and not (d / "parts").exists():
        try:
            m = json.loads((d / "manifest.json").read_text())
            why = f": {m['status']}: {m['abort_reason']}" if m.get("abort_reason") else ""
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            why = ""
        raise UsageError(f"{command}: {path}: the run recorded nothing (no bus.parquet){why}")
    return path


def _report(args: argparse.Namespace) -> int:
    from pvcosim.report import NothingRecorded, make_report
    from pvcosim.results.recover import needs_recovery, recover

    results_folder(args.results, "report")
    formats = _formats(args.format)
    if needs_recovery(args.results):  # a recorder that never finished: say so first
        m = recover(args.results)
        print(f"{args.results}: {m['status']}: {m.get('abort_reason')}", file=sys.stderr)
        results_folder(args.results, "report")  # its streams may have held no whole minute
    try:
        for path in make_report(args.results, args.figures, formats, log=_note):
            print(path)
    except NothingRecorded as exc:
        raise UsageError(f"report: {exc}") from None
    return 0


def _note(text: str) -> None:
    print(f"pvcosim: {text}", file=sys.stderr)


def _formats(text: str) -> tuple[str, ...]:
    from pvcosim.report import parse_formats

    try:
        return parse_formats(text)
    except ValueError as exc:
        raise UsageError(f"--format: {exc}") from None


def _cases(args: argparse.Namespace) -> int:
    from pvcosim.cases import CASES, parse_day, parse_seeds, run_ensemble
    from pvcosim.scenario import DEFAULTS, ScenarioError

    cases = tuple(args.cases.split(",")) if args.cases else CASES
    formats = _formats(args.format)
    unknown = [c for c in cases if c not in CASES]
    try:
        if unknown:
            raise ValueError(f"--cases: unknown {', '.join(unknown)} (known: {', '.join(CASES)})")
        seeds = parse_seeds(args.seeds, DEFAULTS["run"]["seed"])
        days = [parse_day(d) for d in args.weather_days.split(",")] if args.weather_days else None
        if args.jobs is not None and args.jobs < 1:
            raise ValueError(f"--jobs: need at least 1, got {args.jobs}")
    except ValueError as exc:
        raise ScenarioError([str(exc)], "pvcosim cases") from None
    path = run_ensemble(
        args.out, router=args.router, timeout_s=args.timeout, cases=cases, seeds=seeds,
        days=days, jobs=args.jobs, overrides=_overrides(args),
        peak_share=_peak_share(args, "pvcosim cases"), formats=formats,
        log=(lambda *_: None) if args.quiet else print,
    )  # fmt: skip
    text = path.read_text()
    print(text)
    return 1 if "## Failed runs" in text else 0


def _sensitivity(args: argparse.Namespace) -> int:
    from pvcosim.cases import default_jobs, parse_day, parse_seeds
    from pvcosim.scenario import DEFAULTS, ScenarioError
    from pvcosim.sensitivity import run_sensitivity

    try:
        seeds = parse_seeds(args.seeds, DEFAULTS["run"]["seed"])
        days = ([parse_day(d) for d in args.weather_days.split(",")] if args.weather_days
                else [parse_day("")])  # fmt: skip
    except ValueError as exc:
        raise ScenarioError([str(exc)], "pvcosim sensitivity") from None
    path = run_sensitivity(
        args.out, router=args.router, timeout_s=args.timeout, seeds=seeds, days=days,
        jobs=args.jobs or default_jobs(), overrides=_overrides(args),
        peak_share=_peak_share(args, "pvcosim sensitivity"),
        only=[c.strip() for c in args.only.split(",")] if args.only else None,
        log=(lambda *_: None) if args.quiet else print,
    )  # fmt: skip
    text = path.read_text()
    print(text)
    return 1 if "runs failed]" in text else 0


def _monitor(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from pvcosim.bus.security import read_identity
    from pvcosim.monitor import monitor

    if args.web is not None:
        return _monitor_web(args)
    if args.credentials is None:
        raise UsageError(
            "monitor: give --credentials RESULTS/monitor.json (--results FOLDER only with --web)"
        )
    ident = read_identity(args.credentials)
    if args.connect:
        ident = replace(ident, router=args.connect)
    print(f"pvcosim monitor: run {ident.run_id} at {ident.router} (Ctrl-C leaves)", file=sys.stderr)
    monitor(ident, args.keyexpr, minutes=args.minutes, seconds=args.seconds, every_s=args.every)
    return 0


def _monitor_web(args: argparse.Namespace) -> int:
    """``monitor --web``: the live dashboard of a run (or of a finished run's folder)."""
    from pvcosim.web import serve

    host, port = _web_address(args.web)
    if (args.credentials is None) == (args.results is None):
        raise UsageError("monitor --web: give one of --credentials (a live run) or --results")
    if args.results is not None:
        results_folder(args.results, "monitor --web --results")
    if args.credentials is not None:
        from pvcosim.bus.security import read_identity

        read_identity(args.credentials)  # a clear error for a bad file, before serving

    def ready(url: str) -> None:
        what = args.results or f"the run of {args.credentials}"
        print(f"pvcosim monitor: dashboard of {what} at {url} (Ctrl-C stops)", file=sys.stderr)

    try:
        serve(
            args.credentials or args.results,
            host,
            port,
            connect=args.connect,
            seconds=args.seconds,
            ready=ready,
        )
    except ValueError as exc:  # WebError: a folder that is not a run's, an address in use
        raise UsageError(f"monitor --web: {exc}") from None
    return 0


def _recover(args: argparse.Namespace) -> int:
    from pvcosim.results.recover import recover

    m = recover(args.results, force=args.force)
    print(
        f"{args.results}: {m['status']}"
        + (f": {m['abort_reason']}" if m.get("abort_reason") else "")
    )
    print(f"  rows: {m.get('rows')}")
    return 0


def _certs(args: argparse.Namespace) -> int:
    import os

    from pvcosim.launch.compose import make_keys

    for d in make_keys(args.compose, args.folder, days=args.days):
        if d.name == "monitor":
            print(f"{d}: for `pvcosim monitor --credentials {d / 'credentials.json'}`")
        else:
            print(f"{d}: copy to host {d.name} only")
    rel = os.path.relpath(Path(args.folder).resolve(), Path(args.compose).resolve().parent)
    print(f'the compose file needs: security = "{rel}" (relative to the compose file)')
    return 0


def _validate(args: argparse.Namespace) -> int:
    """The same checks as ``run`` (a scenario) or ``up`` (a compose file), nothing started."""
    from pvcosim.preflight import check_compose, check_run
    from pvcosim.scenario import ScenarioError, read_toml

    path = Path(args.file)
    doc = read_toml(path, ScenarioError)
    if "service" in doc or "router_host" in doc:
        comp, plan = check_compose(path, _overrides(args), host=args.host, timeout_s=args.timeout)
        hosts = sorted({p["host"] for p in plan.participants})
        print(f"{path}: valid compose file (run {plan.run_id}, hosts {', '.join(hosts)})")
        return 0
    s, plan, out = check_run(
        path, _overrides(args), run_id=args.run_id, router=args.router, out_dir=args.out,
        timeout_s=args.timeout,
    )  # fmt: skip
    n, m = s["houses"]["count"], s["run"]["minutes"]
    print(f"{path}: valid ({n} houses, {m} minutes, results in {out})")
    return 0


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Help texts with their defaults: ``(default: X)`` after every option that has one and
    does not say it already; descriptions and epilogs as written."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" not in text
            and default not in (None, False, argparse.SUPPRESS)
            and action.option_strings
        ):
            text += " (default: %(default)s)"
        return text


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pvcosim")
    except PackageNotFoundError:  # a source tree that was not installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pvcosim", description=DESCRIPTION, epilog=EPILOG, formatter_class=HelpFormatter
    )
    p.add_argument("--version", action="version", version=f"pvcosim {_version()}")
    subparsers = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    class _Sub:
        """``add_parser`` with pvcosim's formatter and the help as the description too."""

        @staticmethod
        def add_parser(name: str, help: str) -> argparse.ArgumentParser:  # noqa: A002
            return subparsers.add_parser(
                name, help=help, description=help[0].upper() + help[1:] + ".",
                formatter_class=HelpFormatter,
            )  # fmt: skip

    sub = _Sub()

    def size_options(sp: argparse.ArgumentParser, of: str) -> None:
        """``--houses`` and ``--minutes`` (``of``: whose, e.g. " of every run")."""
        sp.add_argument(
            "--houses",
            type=int,
            default=None,
            help=f"number of houses{of} (houses.count; default: the scenario's)",
        )
        sp.add_argument("--minutes", type=int, default=None,
                        help=f"minutes{of or ' to simulate'} (run.minutes; default: the "
                        "scenario's)")  # fmt: skip

    def peak_option(sp: argparse.ArgumentParser) -> None:
        """``--peak-share``: the loading every (day, seed) pair is calibrated to."""
        sp.add_argument(
            "--peak-share",
            type=float,
            default=PAPER_PEAK_SHARE,
            metavar="SHARE",
            help="scale every run's houses (houses.house_peak_kw) so that its day's Case 1 "
            "peaks, as a 15-minute mean of the whole building load, at this share of the "
            "feeder's capacity, whatever its weather day, seed and options (the paper's day "
            "is at ~75 %%); 0 keeps every scenario's own scaling, as runs of less than a day "
            "do",
        )

    def common(sp: argparse.ArgumentParser, router_default: str | None = DEFAULT_ROUTER) -> None:
        sp.add_argument(
            "--router",
            default=router_default,
            metavar="ENDPOINT",
            help="Zenoh endpoint of the run's router" + ("" if router_default else
                 " (default: the compose file's router_host)"),
        )  # fmt: skip
        sp.add_argument(
            "--log-level",
            default="INFO",
            choices=("DEBUG", "INFO", "WARNING", "ERROR"),
            type=str.upper,
            help="log level of the services (their logs: RESULTS/logs/)",
        )
        sp.add_argument(
            "--timeout",
            type=float,
            default=30.0,
            metavar="SECONDS",
            help="how long a silent service may hold up the run before it stops naming it, "
            "and the time to connect to the router: 2-3600 s",
        )
        sp.add_argument("--quiet", action="store_true", help="no progress bar")

    r = sub.add_parser("run", help="run a scenario with every service on this machine")
    r.add_argument("scenario", help="the scenario file (TOML), e.g. deploy/scenarios/case1.toml")
    r.add_argument(
        "--seed", type=int, default=None, help="the scenario's seed (run.seed): every random draw"
    )
    r.add_argument("--out", default=None, help="results folder (default out/<run id>)")
    size_options(r, "")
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
    r.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="set a scenario key, e.g. --set grid.svr.delay_s=120 --set run.seed=7 (repeatable; "
        "the value is read as TOML, checked like the file's keys)",
    )
    r.add_argument(
        "--external",
        action="append",
        metavar="NAME",
        help="a participant this command does not start (e.g. controller): its credentials are "
        "made and the line to join with is printed; the run waits for it (repeatable)",
    )
    common(r)
    r.set_defaults(func=_run)

    cm = sub.add_parser(
        "compare", help="runs side by side: one table of metrics and overlay figures"
    )
    cm.add_argument("results", nargs="+", help="results folders of finished runs")
    cm.add_argument(
        "--out", required=True, help="folder for comparison.md, comparison.csv and the figures"
    )
    cm.set_defaults(func=_compare)

    st = sub.add_parser(
        "strategies",
        help="every shipped strategy on the grid set-ups of Cases 3 and 4, over seeds; "
        "writes the comparison (docs/cases/strategies.md)",
    )
    st.add_argument("--out", default="out/strategies", help="results folder")
    size_options(st, " of every run")
    st.add_argument("--seeds", default=None, help="as for cases (default 3 seeds)")
    st.add_argument("--days", dest="weather_days", default=None, help="weather days, as for cases")
    st.add_argument("--jobs", type=int, default=None, help="as for cases")
    st.add_argument(
        "--strategies", default=None, help="comma-separated subset (default: every shipped one)"
    )
    st.add_argument("--set", action="append", metavar="KEY=VALUE", help="as for run, every run")
    peak_option(st)
    common(st)
    st.set_defaults(func=_strategies)

    u = sub.add_parser("up", help="start one host's services of a compose file")
    u.add_argument("compose", help="the compose file (TOML), e.g. deploy/compose/two-hosts.toml")
    u.add_argument("--host", required=True, help="which of the compose file's hosts this is")
    common(u, router_default=None)
    u.set_defaults(func=_up)

    b = sub.add_parser("build-fmus", help="compile the house FMU and the C stepping loop (cached)")
    b.add_argument("--force", action="store_true", help="compile again even if cached")
    b.set_defaults(func=_build)

    c = sub.add_parser(
        "cases",
        help="run the paper's five cases (over seeds and weather days) and compare with the paper",
    )
    c.add_argument("--out", default="out/cases", help="results folder (default out/cases)")
    size_options(c, " of every run")
    c.add_argument("--warmup", type=int, default=None, metavar="MINUTES", help="run.warmup_min")
    c.add_argument("--cases", default=None, help="comma-separated subset, e.g. case1,case2")
    c.add_argument(
        "--seeds",
        default=None,
        help="N seeds from the default seed on (2019, 2020, ...), or a list '1,7,9' "
        "(default: the scenarios' seed only)",
    )
    c.add_argument(
        "--days",
        dest="weather_days",
        default=None,
        help="weather days, comma-separated SOURCE:DATE, e.g. "
        "'synthetic:2019-07-15,epw:07-22' (default: the scenarios' own weather)",
    )
    c.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="runs at once (default: one per two cores); each run on its own router port: "
        "--router's port, then the next ones",
    )
    c.add_argument("--set", action="append", metavar="KEY=VALUE", help="as for run, every run")
    c.add_argument("--format", default="png", help=FORMAT_HELP)
    peak_option(c)
    common(c)
    c.set_defaults(func=_cases)

    se = sub.add_parser(
        "sensitivity",
        help="the paper's effects against every unpublished choice (runs the cases per choice)",
    )
    se.add_argument("--out", default="out/sensitivity", help="results folder")
    se.add_argument("--seeds", default=None, help="as for cases")
    se.add_argument("--days", dest="weather_days", default=None, help="as for cases")
    se.add_argument("--jobs", type=int, default=None, help="as for cases")
    size_options(se, " of every run")
    se.add_argument("--set", action="append", metavar="KEY=VALUE", help="as for run, every run")
    se.add_argument(
        "--only",
        default=None,
        help="comma-separated choices to vary (default: all), e.g. 'comfort guard,SVR time delay'",
    )
    peak_option(se)
    common(se)
    se.set_defaults(func=_sensitivity)

    mo = sub.add_parser("monitor", help="watch a running co-simulation (a line per refresh)")
    mo.add_argument(
        "keyexpr",
        nargs="?",
        default=None,
        help="also print every message on this key expression, e.g. "
        "'pvcosim/case1/data/houses/*' (default: the minute lines only)",
    )
    mo.add_argument(
        "--credentials",
        default=None,
        help="the run's monitor credentials: RESULTS/monitor.json of a running `pvcosim run`, "
        "or KEYS/monitor/credentials.json of `pvcosim certs`",
    )
    mo.add_argument(
        "--web",
        default=None,
        metavar="[HOST:]PORT",
        help="serve a live dashboard of the run in the browser instead of the lines, e.g. 5006 "
        "(http://127.0.0.1:5006/?token=..., the URL printed) or 0.0.0.0:5006 for other "
        "machines (docs/dashboard.md)",
    )
    mo.add_argument(
        "--results",
        default=None,
        metavar="FOLDER",
        help="with --web: the dashboard of a finished run's results folder instead of a live run",
    )
    mo.add_argument(
        "--connect", default=None, help="router endpoint (default: the one in the credentials)"
    )
    mo.add_argument("--minutes", type=int, default=None, help="stop after this many minute lines")
    mo.add_argument("--seconds", type=float, default=None, help="stop after this many seconds")
    mo.add_argument(
        "--every",
        type=float,
        default=1.0,
        metavar="SECONDS",
        help="refresh period [s]: the newest complete minute is shown at each refresh",
    )
    mo.set_defaults(func=_monitor)

    ce = sub.add_parser(
        "certs", help="make the keys (passwords, TLS certificates) of a compose file's run"
    )
    ce.add_argument("folder", help="folder to write (one sub-folder per host)")
    ce.add_argument("--compose", required=True, help="the compose file")
    ce.add_argument("--days", type=int, default=365, help="certificate validity [days]")
    ce.set_defaults(func=_certs)

    rc = sub.add_parser(
        "recover", help="merge what a stopped recorder left and mark its manifest aborted"
    )
    rc.add_argument("results", help="the results folder of the stopped run")
    rc.add_argument(
        "--force", action="store_true", help="the recorder ran on another host and has stopped"
    )
    rc.set_defaults(func=_recover)

    rs = sub.add_parser(
        "resume", help="continue a stopped or crashed run from its newest complete checkpoint"
    )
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
    common(rs)
    rs.set_defaults(func=_resume)

    rp = sub.add_parser("report", help="draw the paper's figures from a results folder")
    rp.add_argument("results", help="the results folder of a run (its --out)")
    rp.add_argument("--figures", default=None, help="output folder (default RESULTS/figures)")
    rp.add_argument("--format", default="png", help=FORMAT_HELP)
    rp.set_defaults(func=_report)

    v = sub.add_parser(
        "validate",
        help="check a scenario or a compose file as run/up would, report every problem, start "
        "nothing",
    )
    v.add_argument("file", help="a scenario or a compose file")
    v.add_argument("--set", action="append", metavar="KEY=VALUE", help="as for run")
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
    v.set_defaults(func=_validate)
    return p


def main(argv: list[str] | None = None) -> int:
    """``pvcosim``: the exit status is 0 (done), 1 (a run failed), 2 (bad input: one line
    naming what and where) or 128 + the signal's number (interrupted, e.g. 130 for Ctrl-C)."""
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before or after a run's own handling (imports, set-up)
        print("pvcosim: interrupted by Ctrl-C", file=sys.stderr)
        return 130


def _main(argv: list[str] | None) -> int:
    from pvcosim.bus.security import CredentialsError
    from pvcosim.houses.build import FmuBuildError
    from pvcosim.launch import Interrupted, LaunchError
    from pvcosim.monitor import MonitorError
    from pvcosim.plan import PlanError
    from pvcosim.results.recover import RecoverError
    from pvcosim.scenario import ScenarioError

    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ScenarioError, PlanError) as exc:
        print(f"pvcosim: {exc}", file=sys.stderr)
        return 2
    except (CredentialsError, MonitorError, RecoverError, UsageError) as exc:
        print(f"pvcosim: {exc}", file=sys.stderr)
        return 2
    except Interrupted as exc:
        print(f"pvcosim: {exc}", file=sys.stderr)
        return 128 + exc.signum
    except LaunchError as exc:
        print(f"pvcosim: run failed: {exc}", file=sys.stderr)
        return 1
    except FmuBuildError as exc:
        print(f"pvcosim: cannot build the house FMU: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
