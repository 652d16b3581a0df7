"""``pvcosim run`` and ``pvcosim resume``: every service of a run on this machine, with the
run's router, its fresh keys and, if asked, its dashboard.
"""

from __future__ import annotations

import json
import re
import signal
import sys
from pathlib import Path
from typing import Any

from pvcosim.bus.config import DEFAULT_ROUTER
from pvcosim.launch import Interrupted, LaunchError
from pvcosim.launch.access import BusAccess
from pvcosim.launch.outputs import (
    clear_earlier_run,
    record_refusals,
    settle_results,
    write_first_manifest,
)
from pvcosim.launch.supervision import supervise
from pvcosim.plan import Plan
from pvcosim.preflight import check_run
from pvcosim.results.files import read_manifest
from pvcosim.scenario import ScenarioError


def external_problems(plan: Plan, external: list[str]) -> list[str]:
    """Problems of ``--external NAME``: a simulator of the plan (not the orchestrator nor the
    recorder, which hold the run together), each named once."""
    problems = []
    names = {p["name"]: p["kind"] for p in plan.participants}
    for name in external:
        if name not in names:
            problems.append(
                f"--external: {name!r} is not a participant of the run "
                f"(participants: {', '.join(names)})"
            )
        elif names[name] in ("orchestrator", "recorder"):
            problems.append(f"--external: {name!r} is the {names[name]}; it cannot be external")
    if len(set(external)) < len(external):
        problems.append("--external: a participant is named twice")
    return problems


def run_scenario(
    scenario_path: str | Path | dict[str, Any],
    out_dir: str | Path | None,
    *,
    router: str = DEFAULT_ROUTER,
    overrides: dict[str, Any] | None = None,
    run_id: str | None = None,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
    external: list[str] | None = None,
    web: str | None = None,
) -> Path:
    """``pvcosim run``: every service on this machine; returns the results folder.

    ``external`` names participants the launcher does not start: it makes their credentials
    and prints how to join (``external NAME: join with --plan ... --credentials ...``), and the
    run waits for them to join like any service (another program, language or machine).
    ``web`` (``[HOST:]PORT``) serves the run's live dashboard there while it runs
    (:func:`pvcosim.web.start_dashboard`, a process of its own under the monitor's identity).
    """
    _s, plan, out = check_run(
        scenario_path, overrides, run_id=run_id, router=router, out_dir=out_dir,
        timeout_s=timeout_s,
    )  # fmt: skip
    external = list(external or [])
    if problems := external_problems(plan, external):
        raise ScenarioError(problems, "--external")
    # the houses of deploy.devices: their devices join from outside
    external += [p["name"] for p in plan.participants if p.get("device")]
    out.mkdir(parents=True, exist_ok=True)
    clear_earlier_run(out)
    if plan.checkpoints.checkpoint_every:
        plan.data["checkpoint_dir"] = str(out / "checkpoints")
    return _launch(plan, out, router, log_level, timeout_s, progress, external, web)


def _launch(plan, out: Path, router: str, log_level: str, timeout_s: float, progress: bool,
            external: list[str], web: str | None = None) -> Path:  # fmt: skip
    """Write the plan into ``out``, start every service of it here and watch them to the end
    (and, with ``web``, the run's dashboard, stopped when the run ends)."""
    from pvcosim.houses.build import build_house_fmu, build_stepper

    plan_path = out / "plan.json"
    access = dashboard = None
    try:
        try:
            plan.save(plan_path)
            if plan.checkpoints.resume_step is None:  # a resumed run's manifest holds its history
                write_first_manifest(out, plan)
        except OSError as exc:
            raise LaunchError(
                f"launcher: cannot write into {out}: {exc} (nothing was started)"
            ) from None
        if progress:  # the first words at once: the services' start and pre-warm-up take seconds
            sc = plan.scenario
            sys.stderr.write(
                f"run {plan.run_id}: {plan.n_houses} houses, {sc['run']['minutes']} minutes "
                f"recorded after {sc['run']['warmup_min']} of warm-up (seed "
                f"{sc['run']['seed']}); {len(plan.participants)} services; results in {out}\n"
            )
        # Compile once here, so a compiler problem shows before any service starts.
        build_house_fmu()
        build_stepper()
        access = BusAccess.for_run(plan, router, out / "monitor.json", external)
        dashboard = _start_dashboard(out, web) if web is not None else None
    except (KeyboardInterrupt, LaunchError) as exc:
        if dashboard is not None:
            dashboard.stop()
        if access is not None:
            access.close()
        if isinstance(exc, LaunchError):
            raise
        reason = "interrupted by Ctrl-C before the services started"
        settle_results(out, reason, plan, interrupted=True)
        raise Interrupted(reason, int(signal.SIGINT)) from None
    try:
        _stop, refused, readers = supervise(
            plan,
            plan_path,
            plan.participants,
            access,
            external=external,
            host_router=True,
            log_dir=out / "logs",
            log_level=log_level,
            timeout_s=timeout_s,
            progress=progress,
        )
    except LaunchError as exc:
        settle_results(out, str(exc), plan, interrupted=isinstance(exc, Interrupted))
        raise
    finally:
        if dashboard is not None:
            dashboard.stop()
    record_refusals(out, refused, readers)
    return out


def _start_dashboard(out: Path, web: str):
    """The run's dashboard (``pvcosim run --web``): it waits for ``monitor.json`` and
    follows the run under that read-only identity; its log is ``logs/web.log``."""
    from pvcosim.web import WebError, start_dashboard

    try:
        dashboard = start_dashboard(out / "monitor.json", web, out / "logs" / "web.log")
    except (WebError, ValueError) as exc:
        raise LaunchError(str(exc)) from None
    sys.stderr.write(f"  dashboard: {dashboard.url}\n")
    return dashboard


def resume_run(
    results_dir: str | Path,
    *,
    pools: int | None = None,
    step: int | None = None,
    router: str = DEFAULT_ROUTER,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
) -> Path:
    """``pvcosim resume DIR``: go on with a stopped or crashed run from its newest complete
    checkpoint (``step``: from the complete checkpoint of that step), on this machine, with
    ``pools`` building pools (default: as before); returns the results folder.

    Before any service starts, the checkpoint's ``COMPLETE.json`` is read and every file it
    lists is checked against its recorded size and SHA-256
    (:func:`pvcosim.checkpoint.verify`); the tables are cut after the checkpoint's minute
    only after that, by the recorder, and continued, so they end as an uninterrupted run's
    would. A refused resume changes nothing in the folder.

    Raises
    ------
    ScenarioError
        No such run, a run still going, no complete checkpoint (of ``step``), or one that does
        not verify: every bad file named with what is wrong, and the older complete
        checkpoint that verifies offered (``--step K``).
    """
    from pvcosim.results.recover import recorder_alive

    out = Path(results_dir).resolve()
    where = f"pvcosim resume {out}"
    try:
        old = Plan.load(out / "plan.json")
    except (OSError, ValueError, KeyError) as exc:
        raise ScenarioError([f"{out}: no readable plan.json ({exc}): not a results folder"],
                            where) from None  # fmt: skip
    try:
        manifest = read_manifest(out)
    except (OSError, ValueError):
        manifest = {}
    if manifest.get("status") == "running" and recorder_alive(manifest):
        raise ScenarioError([f"{out}: its run is still going (recorder alive)"], where)
    if manifest.get("status") == "completed":
        raise ScenarioError([f"{out}: its run completed; nothing to resume"], where)
    ckpt = out / "checkpoints"
    k, info = _verified_checkpoint(ckpt, step, where)
    scenario = json.loads(json.dumps(old.scenario))  # a copy, read again as given
    base_dir = scenario["weather"].pop("base_dir", ".")
    scenario["grid"].pop("base_dir", None)
    overrides = {} if pools is None else {"deploy.pools": int(pools)}
    n_resumes = len(manifest.get("resumed", []))
    rid = f"{re.sub(r'-r[0-9]+$', '', old.run_id)[:60]}-r{n_resumes + 1}"
    _s, plan, _out = check_run(scenario, overrides, run_id=rid, router=router, out_dir=out,
                               timeout_s=timeout_s, base_dir=base_dir)  # fmt: skip
    old_pools = {p["name"]: p["houses"] for p in old.participants if "houses" in p}
    new_pools = {p["name"]: p["houses"] for p in plan.participants if "houses" in p}
    if old_pools != new_pools and _pools_lagged(plan):
        raise ScenarioError(
            ["--pools: this schedule passes the pools' states a minute late (schedule.stages), "
             "so the checkpoint holds them by pool: resume with the pools of the run "
             f"({len(old_pools)})"], where)  # fmt: skip
    plan.data["checkpoint_dir"] = str(ckpt)
    plan.data["resume"] = {"step": k, "wall_s": info.get("wall_s")}
    old.save(out / f"plan-{old.run_id}.json")
    if progress:
        sys.stderr.write(
            f"  resuming after step {k} (checkpoint {ckpt / f'step{k}'}, "
            f"{len(info['files'])} files verified)\n"
        )
    return _launch(plan, out, router, log_level, timeout_s, progress, [])


def _verified_checkpoint(ckpt: Path, step: int | None, where: str) -> tuple[int, dict]:
    """The checkpoint a resume starts from: of ``step`` or the newest complete one, its every
    file verified (:func:`pvcosim.checkpoint.verify`); returns ``(step, COMPLETE.json)``.

    Raises
    ------
    ScenarioError
        None there, or one that does not verify (every problem, and the older complete
        checkpoint that verifies, if any).
    """
    from pvcosim import checkpoint

    out = ckpt.parent
    steps = checkpoint.complete_steps(ckpt) if ckpt.is_dir() else []
    if not steps:
        raise ScenarioError(
            [f"{out}: no complete checkpoint in {ckpt} (run with --checkpoint-every MINUTES, "
             "and let it pass a checkpoint)"], where)  # fmt: skip
    if step is not None and step not in steps:
        raise ScenarioError(
            [f"--step {step}: {ckpt} holds no complete checkpoint of step {step} (complete: "
             f"{', '.join(map(str, steps))})"], where)  # fmt: skip
    k = steps[0] if step is None else step
    info, problems = checkpoint.verify(ckpt, k)
    if not problems:
        return k, info
    older = next((o for o in steps if o < k and not checkpoint.verify(ckpt, o)[1]), None)
    problems.append(
        f"the checkpoint of step {k} is refused; nothing was started or changed"
        + (f"; the older complete checkpoint of step {older} verifies: resume from it with "
           f"`pvcosim resume {out} --step {older}`" if older is not None
           else "; no older complete checkpoint verifies")
    )  # fmt: skip
    raise ScenarioError(problems, where)


def _pools_lagged(plan) -> bool:
    """Whether any participant takes the pools' outputs a minute late (its checkpoint then
    holds the messages of each pool)."""
    from pvcosim.bus.lockstep import input_lags

    pools = set(plan.names_of("building_pool"))
    return any(
        lag == 1 and sender in pools
        for kind in {p["kind"] for p in plan.participants if p["kind"] != "orchestrator"}
        for _t, sender, lag in input_lags(plan, kind)
    )
