"""Everything a run is given is checked here, before any service starts, all problems at once.

``pvcosim run`` and ``pvcosim up`` call :func:`check_run` / :func:`check_compose`, and
``pvcosim validate`` calls the very same functions, so the two always agree. What is checked:

- the scenario (:func:`pvcosim.scenario.load`: every key, its type, finite numbers, physical
  ranges, bus numbers on the feeder, key-safe names), and the file it is in (exists, is a file,
  is UTF-8 TOML, not huge);
- the feeder file (:func:`pvcosim.grid.feeders.load_feeder`, every table whole), its power
  flow solved once at the heaviest and the lightest loading the run can meet
  (:func:`power_flow_problems`), and the weather: the run's whole weather is built from the
  file (every line of a measured file read);
- every file a run reads (scenario, compose, feeder, weather, FMU) only from a regular file
  of at most its kind's size (:mod:`pvcosim.userfiles`), a user strategy imported first in a
  child process with a time limit (:func:`pvcosim.control.strategies.import_problem`);
- ``--timeout`` and ``run.realtime`` in their physical ranges (:data:`TIMEOUT_MIN_S` ..
  :data:`TIMEOUT_MAX_S`; a paced step's wall time :data:`pvcosim.scenario_keys.REALTIME_SLOT_S`);
- the run plan (participants, houses in exactly one pool, names) and the run id;
- the router endpoint (``tcp/HOST:PORT`` or ``tls/HOST:PORT``);
- the results folder (can be made and written, and has room for the tables the run writes);
- for a compose file: its keys and their types, every service with a host, pool house lists,
  the keys folder of ``pvcosim certs``, TLS beyond loopback.

Each problem is one line naming what and where, e.g. ``houses.hvac_setpoint_c: must be in
[10, 35], got 200.0``; they come together in one :class:`~pvcosim.scenario.ScenarioError` or
:class:`~pvcosim.plan.PlanError` (exit code 2), never a traceback.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

from pvcosim.plan import Plan, PlanError, key_safe, make_plan, parse_ids
from pvcosim.scenario import ScenarioError, load, read_toml

_ENDPOINT = re.compile(r"^(tcp|tls)/(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.-]+):(\d{1,5})$")

#: Bytes the recorder's streams take per house and minute, and per bus and minute (measured:
#: a 20-house, 33-bus Case 1 run of 900 minutes; the Parquet merge at the end needs about as
#: much again while both exist).
BYTES_PER_HOUSE_MIN = 170
BYTES_PER_BUS_MIN = 50


def endpoint_problems(endpoint: Any, key: str) -> list[str]:
    """Problems of a Zenoh endpoint the user gave (``--router`` or a compose ``router``)."""
    if not isinstance(endpoint, str):
        return [f"{key}: must be an endpoint text like tcp/127.0.0.1:7447, got {endpoint!r}"]
    m = _ENDPOINT.match(endpoint)
    if m is None:
        return [f"{key}: {endpoint!r} is not an endpoint like tcp/127.0.0.1:7447 or tls/HOST:PORT"]
    if not 1 <= int(m.group(3)) <= 65535:
        return [f"{key}: port {m.group(3)} is not in 1..65535"]
    return []


def weather_problems(s: dict[str, Any], minutes_from_0: int) -> list[str]:
    """Build the run's weather once (a measured file is read whole): what goes wrong is a
    problem of ``weather``, not an orchestrator dying at start-up."""
    from pvcosim.weather.sources import load_weather

    spec = dict(s["weather"])
    try:
        load_weather(spec, s["run"]["seed"], minutes_from_0)
    except Exception as exc:  # noqa: BLE001 - a parser's own error on a broken file, too
        text = str(exc) if isinstance(exc, ValueError | OSError) else f"{type(exc).__name__}: {exc}"
        path = spec.get("path")
        if path and str(Path(str(path)).name) not in text:  # name the file it came from
            text = f"{path}: {text}"
        return [f"weather: {text}"]
    return []


def power_flow_problems(s: dict[str, Any], plan: Plan) -> list[str]:
    """Solve the feeder's power flow once at each end of what the grid service will meet,
    with the scenario's own solver settings (``grid.tolerance_kva``, ``max_iterations``): a
    network that cannot carry its loads is a problem of ``grid.feeder`` before minute 0, not
    a run stopped at step 0.

    The two loadings: (1) the heaviest: every house at ``houses.house_peak_kw`` scaled as the
    grid service scales them (``houses.peak_share_of_bus`` of each bus's capacity), plus the
    feeder's standard loads on top as a margin, no PV; (2) the lightest: no house load and
    the PV at its nameplate (``pv.penetration`` of each bus's capacity). The output of the
    generation buses (``grid.generation_buses``) is in both.
    """
    import numpy as np

    from pvcosim.grid import placement
    from pvcosim.grid.network import engine_of
    from pvcosim.grid.powerflow import PowerFlowError, PowerFlowModel
    from pvcosim.plan import feeder_of

    feeder = feeder_of(s)
    g, h = s["grid"], s["houses"]
    loading = placement.house_loading(s, feeder, plan.house_bus)
    p_peak, q_peak = loading.bus_loads(np.full(plan.n_houses, float(h["house_peak_kw"])))
    p_fixed, q_fixed = feeder.fixed_loads()
    cases = (  # (the standard loads hold the generation buses' output)
        ("its standard loads plus every house at its peak (houses.house_peak_kw)",
         p_peak + feeder.p_kw, q_peak + feeder.q_kvar),
        ("no house load and the PV at its nameplate (pv.penetration)",
         p_fixed - s["pv"]["penetration"] * feeder.s_kva, q_fixed),
    )  # fmt: skip
    if engine_of(g) == "opendss":
        return _opendss_problems(s, plan, loading, cases)
    model = PowerFlowModel(feeder)
    for what, p, q in cases:
        res = model.solve(p, q, tol_kva=g["tolerance_kva"], max_iter=g["max_iterations"])
        try:
            res.raise_if_failed(f"feeder {feeder.name!r} with {what}")
        except PowerFlowError as exc:
            return [f"grid.feeder: {exc}; the grid service would stop at the first step"]
    return []


def _opendss_problems(s, plan: Plan, loading, cases) -> list[str]:
    """:func:`power_flow_problems` on the OpenDSS engine: the same two loadings on the
    phases the grid service puts them on (its regulators at neutral)."""
    import numpy as np

    from pvcosim.grid.opendss import OpenDssError
    from pvcosim.grid.three_phase import three_phase_setup
    from pvcosim.plan import feeder_of

    feeder = feeder_of(s)
    setup = three_phase_setup(s, feeder, plan.house_bus, loading)
    peak = np.full(plan.n_houses, float(s["houses"]["house_peak_kw"]))
    q_peak = peak * np.tan(np.arccos(float(s["grid"]["power_factor"])))
    p_bus, q_bus = loading.bus_loads(peak, q_peak)
    p_house, q_house = setup.nodes.node_loads(peak, q_peak, p_bus, q_bus)
    nodes = setup.nodes
    (heavy, _, _), (light, p_light, q_light) = cases
    # the houses on their phases; the standard loads and the PV on the houses' phases
    loadings = (
        (heavy, p_house + nodes.node_pv(feeder.p_kw), q_house + nodes.node_pv(feeder.q_kvar)),
        (light, nodes.node_pv(p_light), nodes.node_pv(q_light)),
    )
    for what, p_node, q_node in loadings:
        try:
            setup.engine.solve(p_node, q_node)
        except OpenDssError as exc:
            return [f"grid.feeder: {exc} (feeder {feeder.name!r} with {what}); the grid "
                    "service would stop at the first step"]  # fmt: skip
    return []


def out_problems(out: Path, s: dict[str, Any], n_bus: int) -> list[str]:
    """The results folder: a folder (or one that can be made), writable, with room for the
    run's tables. Nothing is created here (``pvcosim validate`` checks the same)."""
    if out.exists() and not out.is_dir():
        return [f"--out: {out} is a file, not a folder"]
    base = out
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        return [f"--out: {base} is a file, so {out} cannot be made"]
    if not os.access(base, os.W_OK | os.X_OK):
        return [f"--out: cannot write in {base} (permission denied)"]
    minutes = int(s["run"]["minutes"])
    need = minutes * (s["houses"]["count"] * BYTES_PER_HOUSE_MIN + n_bus * BYTES_PER_BUS_MIN)
    free = shutil.disk_usage(base).free
    if 2 * need > free:
        return [
            f"--out: the run writes about {_size(need)} of tables (twice that while they are "
            f"merged) but {base} has {_size(free)} free; fewer houses or minutes, or another "
            "folder"
        ]
    return []


def _size(n: float) -> str:
    return f"{n / 1e9:.2f} GB" if n >= 1e9 else f"{n / 1e6:.1f} MB"


#: The range of ``--timeout`` [s]. It is also every service's time to connect to the router
#: and the recorder's to confirm the last step: below 2 s a loaded machine's connection or
#: last write is taken for a dead router or a hung service (a 10-house run on 2 busy cores
#: stopped at 1 s with "recorder did not confirm the last step"); above an hour a hung
#: service holds the run that long.
TIMEOUT_MIN_S = 2.0
TIMEOUT_MAX_S = 3600.0


def timeout_problems(timeout_s: Any) -> list[str]:
    """``--timeout`` must be a number of seconds in [:data:`TIMEOUT_MIN_S`,
    :data:`TIMEOUT_MAX_S`]."""
    import math

    if not isinstance(timeout_s, int | float) or not math.isfinite(timeout_s) or timeout_s <= 0:
        return [f"--timeout: must be a finite number of seconds > 0, got {timeout_s}"]
    if timeout_s < TIMEOUT_MIN_S:
        return [
            f"--timeout: {timeout_s:g} s is below {TIMEOUT_MIN_S:g} s, too short for a service "
            f"to connect to the router and report a step (it must be in [{TIMEOUT_MIN_S:g}, "
            f"{TIMEOUT_MAX_S:g}] s)"
        ]
    if timeout_s > TIMEOUT_MAX_S:
        return [
            f"--timeout: {timeout_s:g} s is over an hour; a hung service would hold the run "
            f"that long (it must be in [{TIMEOUT_MIN_S:g}, {TIMEOUT_MAX_S:g}] s)"
        ]
    return []


def check_run(
    scenario: str | Path | dict[str, Any],
    overrides: dict[str, Any] | None = None,
    *,
    run_id: str | None = None,
    router: Any = None,
    out_dir: str | Path | None = None,
    timeout_s: float = 30.0,
    base_dir: str | Path = ".",
) -> tuple[dict[str, Any], Plan, Path]:
    """Everything ``pvcosim run`` is given; returns (scenario, plan, results folder).
    ``base_dir``: the folder a scenario dict's relative paths are read from.

    Raises
    ------
    ScenarioError
        With every problem found.
    """
    errors: list[str] = timeout_problems(timeout_s)
    if router is not None:
        errors += endpoint_problems(router, "--router")
    try:
        if isinstance(scenario, dict):  # a scenario built in code (pvcosim.run)
            from pvcosim.scenario import from_dict

            s = from_dict(scenario, overrides, source="scenario (dict)", base_dir=base_dir)
            scenario = "scenario (dict)"
        else:
            s = load(scenario, overrides)  # every problem of the scenario itself
    except ScenarioError as exc:  # with those of the options
        raise ScenarioError(exc.errors + errors, exc.source) from None
    rid = run_id or s["run"]["name"]
    if not key_safe(rid):
        errors.append(f"--run-id: {rid!r} must be 1-64 letters, digits, '-' or '_'")
        rid = "run"
    errors += weather_problems(s, s["run"]["start_minute"] + s["run"]["minutes"])
    out = Path(out_dir or Path("out") / rid).resolve()
    plan = None
    try:
        plan = make_plan(s, rid, out_dir=str(out))
    except PlanError as exc:
        errors += exc.errors
    if plan is not None:
        errors += power_flow_problems(s, plan)
    if not errors:
        from pvcosim.plan import feeder_of

        errors += out_problems(out, s, feeder_of(s).n_bus)
    if errors:
        raise ScenarioError(errors, str(scenario))
    return s, plan, out


COMPOSE_KEYS = ("scenario", "run_id", "router", "router_host", "out", "service", "security")
SERVICE_KEYS = ("name", "kind", "host", "houses")


def check_compose(
    path: str | Path,
    overrides: dict[str, Any] | None = None,
    *,
    need_keys: bool = True,
    host: str | None = None,
    router: str | None = None,
    timeout_s: float = 30.0,
) -> tuple[dict[str, Any], Plan]:
    """Everything ``pvcosim up`` is given (the compose file, its scenario, the keys of
    ``host``, or of every host whose folder is there); returns (compose table, plan).

    Raises
    ------
    PlanError
        With every problem found (the scenario's included).
    """
    from pvcosim.launch.access import is_loopback

    path = Path(path)
    comp = read_toml(path, PlanError)
    errors: list[str] = timeout_problems(timeout_s)
    if router is not None:
        errors += endpoint_problems(router, "--router")
    for key in comp:
        if key not in COMPOSE_KEYS:
            errors.append(f"{key}: unknown key (known: {', '.join(COMPOSE_KEYS)})")
    for key in ("scenario", "router_host", "service"):
        if key not in comp:
            errors.append(f"{key}: missing")
    for key in ("scenario", "run_id", "router_host", "out", "security"):
        if key in comp and (not isinstance(comp[key], str) or not comp[key]):
            errors.append(f"{key}: must be a non-empty text, got {comp[key]!r}")
    if isinstance(comp.get("run_id"), str) and comp["run_id"] and not key_safe(comp["run_id"]):
        errors.append(f"run_id: {comp['run_id']!r} must be 1-64 letters, digits, '-' or '_'")
    router = comp.get("router", "tcp/127.0.0.1:7447")
    router_bad = endpoint_problems(router, "router")
    errors += router_bad
    if not router_bad and not router.startswith("tls/") and not is_loopback(router):
        errors.append(
            f"router: {router} is reachable from other hosts without TLS; use tls/HOST:PORT "
            "(pvcosim certs makes the certificates)"
        )
    if need_keys and "security" not in comp:
        errors.append(
            "security: missing: the folder of the run's keys; make it with "
            f'`pvcosim certs KEYS --compose {path}` and add security = "KEYS"'
        )
    services = _services(comp.get("service"), errors)
    s = None
    if isinstance(comp.get("scenario"), str) and comp["scenario"]:
        try:
            s = load((path.parent / comp["scenario"]).resolve(), overrides)
        except ScenarioError as exc:
            errors += [f"scenario {comp['scenario']}: {e}" for e in exc.errors]
    if errors or s is None:
        raise PlanError(errors or ["scenario: cannot be read"], str(path))
    run_id = comp.get("run_id", s["run"]["name"])
    out = comp.get("out", f"out/{run_id}")
    try:
        plan = make_plan(s, run_id, services=services, out_dir=str(Path(out).resolve()))
    except PlanError as exc:
        raise PlanError(exc.errors, str(path)) from None
    errors += power_flow_problems(s, plan)
    hosts = sorted({p["host"] for p in plan.participants})
    if comp["router_host"] not in hosts:
        errors.append(f"router_host: {comp['router_host']!r} runs no service (hosts: {hosts})")
    if host is not None and host not in hosts:
        errors.append(f"--host: {host!r} runs no service (hosts: {', '.join(hosts)})")
    if any(p["kind"] == "orchestrator" and (host is None or p["host"] == host)
           for p in plan.participants):  # fmt: skip
        errors += weather_problems(s, s["run"]["start_minute"] + s["run"]["minutes"])
    if need_keys and isinstance(comp.get("security"), str) and comp["security"]:
        errors += _keys_problems(path.parent / comp["security"], plan, hosts, host, comp)
    if errors:
        raise PlanError(errors, str(path))
    return comp, plan


def _services(raw: Any, errors: list[str]) -> list[dict[str, Any]]:
    """The ``[[service]]`` tables, type-checked; problems go to ``errors``."""
    if raw is None:
        return []
    if not isinstance(raw, list):
        errors.append("service: must be [[service]] tables (an array of tables), got a "
                      f"{type(raw).__name__}")  # fmt: skip
        return []
    services = []
    for i, svc in enumerate(raw):
        where = f"service[{i}]"
        if not isinstance(svc, dict):
            errors.append(f"{where}: must be a table, got {svc!r}")
            continue
        where = f"service[{i}] ({svc.get('name', '?')})"
        for key in svc:
            if key not in SERVICE_KEYS:
                errors.append(f"{where}: unknown key {key!r} (known: {', '.join(SERVICE_KEYS)})")
        if "host" not in svc:
            errors.append(f"{where}: host missing (the host whose `pvcosim up --host` runs it)")
        svc = dict(svc)
        if "houses" in svc:
            try:
                svc["houses"] = parse_ids(svc["houses"])
            except (ValueError, TypeError):
                errors.append(f'{where}: houses {svc["houses"]!r} is not a list like "1-50,60"')
                svc["houses"] = []
        services.append(svc)
    return services


def _keys_problems(keys: Path, plan: Plan, hosts: list[str], host: str | None, comp) -> list[str]:
    """The keys folder of ``pvcosim certs``: each host's folder that should be here reads."""
    from pvcosim.bus.security import CredentialsError
    from pvcosim.launch.access import BusAccess

    if not keys.is_dir():
        return [f"security: no folder {keys} (make it with `pvcosim certs`)"]
    wanted = [host] if host is not None else [h for h in hosts if (keys / h).is_dir()]
    if not wanted:
        return [f"security: {keys} holds no host's folder ({', '.join(hosts)})"]
    problems = []
    router = comp.get("router", "tcp/127.0.0.1:7447")
    for h in wanted:
        try:
            access = BusAccess.for_host(plan, h, keys, router, h == comp["router_host"])
        except CredentialsError as exc:
            problems.append(f"security: {exc}")
            continue
        access.close()
        for what, p in access.tls.items():
            if not Path(p).is_file():
                problems.append(f"security: host {h}: TLS {what} file {p} is missing")
    return problems
