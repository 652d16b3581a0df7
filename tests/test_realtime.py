"""Wall-clock pacing (``run.realtime``, ``--realtime``) and a device in the loop (``--device``).

A paced run releases each recorded step at its wall-clock slot, records every step's lag in
realtime.csv and stops once a step ends more than ``run.realtime_tolerance_s`` after its slot.
Pacing changes no result. docs/examples/device_thermostat.py, with only zenoh and msgpack,
joins as one house's thermostat and steps in time. The 10-minute run at 1-s steps of the
issue is benchmarks/realtime.py (docs/performance.md).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal
from procs import free_port, run_with_external
from test_e2e import ROOT, cli, run_ok

from pvcosim.plan import PlanError, make_plan
from pvcosim.results.files import LagLog
from pvcosim.scenario import ScenarioError, from_dict

CASE3 = ROOT / "deploy" / "scenarios" / "case3.toml"
DEVICE = ROOT / "docs" / "examples" / "device_thermostat.py"
# An evening of Case 3 (the controller commands), 30 houses, five recorded minutes at 10-s
# steps after a warm-up of 30 (unpaced); paced at 20 simulated seconds a second, slots of
# 0.5 s. (The 1-s steps at the wall clock: benchmarks/realtime.py.)
ARGS = ("--houses", "30", "--minutes", "5", "--warmup", "30", "--step-s", "10",
        "--set", "run.start_minute=1080")  # fmt: skip
FACTOR, SLOT_S, PACED = "20", 0.5, 30
FIRST = 1080 * 6  # the first recorded step, 18:00


# -- the plan and the scenario ---------------------------------------------------------------


def test_a_paced_plan_releases_a_step_a_slot():
    s = from_dict({"houses": {"count": 4}, "run": {"step_s": 10, "realtime": 2.5}})
    plan = make_plan(s, "t")
    assert (
        plan.clock.slot_s == 4.0
        and plan.schedule.block_steps == 1
        and plan.schedule.batched_kinds == frozenset()
    )
    plain = make_plan(from_dict({"houses": {"count": 4}, "run": {"step_s": 10}}), "t")
    assert plain.clock.slot_s == 0.0 and plain.schedule.block_steps == 60  # block_min = 10 minutes


def test_pacing_and_devices_are_checked_with_every_other_problem():
    with pytest.raises(ScenarioError) as err:
        from_dict({"houses": {"count": 3}, "deploy": {"devices": [2, 2, 9], "pools": 3},
                   "run": {"realtime": -1.0, "realtime_tolerance_s": 0.0}})  # fmt: skip
    text = str(err.value)
    for part in ("run.realtime: must be >= 0", "run.realtime_tolerance_s: must be > 0",
                 "deploy.devices: house 9 is not in 1..3", "deploy.devices: a house is named twice",
                 "deploy.pools: 3 pools for 1 houses"):  # fmt: skip
        assert part in text, text


def test_a_device_is_a_pool_of_its_own_house_and_the_pools_share_the_rest():
    s = from_dict({"houses": {"count": 10}, "deploy": {"pools": 2, "devices": [7, 1]}})
    pools = {p["name"]: p for p in make_plan(s, "t").participants if "houses" in p}
    assert pools["pool-1"]["houses"] == [2, 3, 4, 5] and pools["pool-2"]["houses"] == [6, 8, 9, 10]
    assert pools["device-1"]["houses"] == [1] and pools["device-7"]["houses"] == [7]
    assert pools["device-1"]["device"] and "device" not in pools["pool-1"]
    only = from_dict({"houses": {"count": 1}, "deploy": {"devices": [1]}})
    assert [p["name"] for p in make_plan(only, "t").participants if "houses" in p] == ["device-1"]


def test_devices_are_refused_with_a_compose_files_services():
    s = from_dict({"houses": {"count": 2}, "deploy": {"devices": [1]}})
    services = [{"name": k, "kind": k} for k in ("orchestrator", "recorder", "grid", "pv",
                                                  "controller")]  # fmt: skip
    services.append({"name": "pool-a", "kind": "building_pool", "houses": [1, 2]})
    with pytest.raises(PlanError, match="deploy.devices is for `pvcosim run`"):
        make_plan(s, "t", services=services)


def test_the_lag_log_writes_each_row_as_it_comes(tmp_path):
    log = LagLog(tmp_path / "realtime.csv", step_s=10)
    log.add(5, 0.001, -0.9)
    # written and flushed before the next row or the end: a crash keeps it
    assert (tmp_path / "realtime.csv").read_text().splitlines()[-1] == "5,50,0.001000,-0.900000"
    log.add(6, 0.002, 0.05)
    log.close()
    table = pd.read_csv(tmp_path / "realtime.csv")
    assert table.step.tolist() == [5, 6] and table.t_s.tolist() == [50, 60]
    assert log.summary()["lag_max_s"] == 0.05 and log.summary()["steps"] == 2
    assert (log.summary()["lag_max_step"], log.summary()["lag_max_t_s"]) == (6, 60)


# -- end to end -------------------------------------------------------------------------------


def paced_rows(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "realtime.csv")


def cli_summary(out: Path) -> str:
    """The run summary ``pvcosim run`` prints, of a finished run's metrics.json."""
    from pvcosim.cli.results import metrics_lines

    return "\n".join(metrics_lines(json.loads((out / "metrics.json").read_text())))


def test_a_paced_run_keeps_its_slots_records_the_lag_and_changes_no_result(
    tmp_path, router_endpoint
):
    paced = tmp_path / "paced"
    # The unpaced run while the paced one waits for its slots (15 s, mostly idle).
    proc = subprocess.Popen(
        [sys.executable, "-m", "pvcosim", "run", str(CASE3), "--out", str(paced), "--router",
         router_endpoint, "--quiet", *ARGS, "--realtime", FACTOR],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        fast = run_ok(CASE3, tmp_path / "fast", f"tcp/127.0.0.1:{free_port()}", *ARGS)
        stdout, stderr = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr
    assert not (fast / "realtime.csv").exists()
    rows = paced_rows(paced)
    # one row for every recorded step (the warm-up runs unpaced), each within its slot
    assert rows.step.tolist() == list(range(FIRST, FIRST + PACED)), rows
    assert (rows.lag_s < 0.5).all() and (rows.release_late_s >= 0).all(), rows.describe()
    manifest = json.loads((paced / "manifest.json").read_text())["realtime"]
    assert manifest["steps"] == PACED and manifest["slot_s"] == SLOT_S
    assert manifest["lag_max_s"] == pytest.approx(rows.lag_s.max(), abs=1e-6)
    # the worst lag and its step, in the manifest, metrics.json and the run's summary
    worst = rows.loc[rows.lag_s.idxmax()]
    metrics = json.loads((paced / "metrics.json").read_text())
    assert manifest["lag_max_step"] == metrics["realtime_lag_max_step"] == worst.step
    assert metrics["realtime_lag_max_t_s"] == worst.t_s == 10 * worst.step
    assert metrics["realtime_lag_max_s"] == pytest.approx(worst.lag_s, abs=1e-6)
    t = int(worst.t_s) % 86_400
    at = f"step {int(worst.step)} ({t // 3600:02d}:{t // 60 % 60:02d}:{t % 60:02d})"
    line = next(ln for ln in stdout.splitlines() if "worst lag (paced run)" in ln)
    assert at in line and f"{abs(worst.lag_s):.3f} s" in line, (line, at)
    assert "worst lag" not in cli_summary(fast)  # an unpaced run has no lag
    # held to the wall clock: 30 slots of 0.5 s cannot pass in less than 29 of them
    wall = json.loads((paced / "metrics.json").read_text())["wall_s"]
    assert wall >= (PACED - 1) * SLOT_S, wall
    # Pacing sets only when steps are released: the same tables.
    for t in ("bus", "house", "system"):
        a, b = pd.read_parquet(fast / f"{t}.parquet"), pd.read_parquet(paced / f"{t}.parquet")
        assert_frame_equal(a, b, check_exact=True)
    used = pd.read_parquet(paced / "system.parquet").filter(like="used_hvac").to_numpy()
    assert np.nansum(used) > 0, "the controller never acted: the comparison proves little"


def test_a_run_that_falls_behind_the_wall_clock_stops_naming_the_step(tmp_path, router_endpoint):
    # slots of 2 ms: no lockstep of five processes keeps that
    res = cli("run", CASE3, "--out", tmp_path / "late", "--router", router_endpoint, "--quiet",
              *ARGS, "--realtime", "5000", "--set", "run.realtime_tolerance_s=0.001")  # fmt: skip
    assert res.returncode == 1
    assert f"the run fell behind the wall clock: step {FIRST} (18:00:00) ended" in res.stderr, (
        res.stderr
    )
    assert "run.realtime_tolerance_s = 0.001 s" in res.stderr and "Traceback" not in res.stderr
    # the row of the step that was late is written
    rows = paced_rows(tmp_path / "late")
    assert rows.step.tolist() == [FIRST] and rows.lag_s.iloc[0] > 0.001


def test_the_device_needs_only_zenoh_msgpack_and_the_standard_library():
    names = set()
    for node in ast.walk(ast.parse(DEVICE.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add((node.module or "").split(".")[0])
    third_party = names - set(sys.stdlib_module_names) - {"__future__"}
    assert third_party == {"msgpack", "zenoh"}, third_party


def test_a_stand_in_device_joins_as_a_house_and_steps_in_time(tmp_path, router_endpoint):
    out = tmp_path / "device"
    shm = set(Path("/dev/shm").glob("*.zenoh"))
    pid = run_with_external(
        [sys.executable, "-m", "pvcosim", "run", CASE3, "--out", out, "--router",
         router_endpoint, "--quiet", *ARGS, "--realtime", FACTOR, "--device", "1"],
        "device-1", DEVICE, timeout=300,
    )  # fmt: skip
    # no shared-memory segment left behind (the device keeps Zenoh's shared memory off)
    assert set(Path("/dev/shm").glob("*.zenoh")) <= shm
    services = json.loads((out / "manifest.json").read_text())["services"]
    assert next(r["pid"] for r in services if r["name"] == "device-1") == pid
    rows = paced_rows(out)
    assert len(rows) == PACED and (rows.lag_s < 0.5).all(), rows.describe()
    houses = pd.read_parquet(out / "house.parquet")
    mine = houses[houses.house == 1]
    assert len(mine) == PACED  # the recorded steps, one row each
    # the device's own house: a heat pump of 2.33 kW and nothing else
    assert set(np.round(mine.p_kw.unique(), 3)) <= {0.0, 2.333}
    assert (mine.p_dhw_kw == 0).all() and (mine.occupants == 0).all()
    # its thermostat holds the zone near the setpoint it was given
    assert (mine.t_zone_c - mine.hvac_setpoint_c).abs().max() < 1.0
    # and the feeder saw it: the grid solved with its power at bus 4 (house 1's bus)
    assert mine.bus.unique().tolist() == [4]
