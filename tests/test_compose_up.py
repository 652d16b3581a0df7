"""``pvcosim up``: one compose file, each host's share started by its own launcher.

Two launchers on this machine stand in for two hosts: ``main`` opens the router and runs the
orchestrator, recorder, grid, PV, controller and one building pool; ``b`` connects to that
router and runs the other pool. The results must equal those of a single ``pvcosim run`` with
the houses split differently, since every house's randomness depends only on (seed, house id).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
from pandas.testing import assert_frame_equal
from procs import make_keys, variant

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"

SERVICES = """
[[service]]
name = "orchestrator"
kind = "orchestrator"
host = "main"
[[service]]
name = "recorder"
kind = "recorder"
host = "main"
[[service]]
name = "grid"
kind = "grid"
host = "main"
[[service]]
name = "pv"
kind = "pv"
host = "main"
[[service]]
name = "controller"
kind = "controller"
host = "main"
[[service]]
name = "pool-a"
kind = "building_pool"
host = "main"
houses = "1-7,15-20"
[[service]]
name = "pool-b"
kind = "building_pool"
host = "b"
houses = "8-14"
"""

#: Messages lost on the way: pool-b's (on host b) houses and the grid's voltages.
LOST = ("houses/pool-b@710", "grid/grid@720")


def test_two_hosts_from_one_compose_file_equal_a_single_run(tmp_path, router_endpoint):
    scenario = variant(
        tmp_path / "short.toml",
        CASE1,
        # an hour of warm-up, not the default day: the recorded minutes start from its
        # state, so a warm-up step that differed across the hosts would show in them too
        ("minutes = 1440", "minutes = 45\nstart_minute = 700\nwarmup_min = 60"),
        ("count = 100", "count = 20"),
    )
    out = tmp_path / "compose-out"
    compose = tmp_path / "compose.toml"
    compose.write_text(
        f'scenario = "{scenario}"\nrun_id = "t-compose"\nrouter = "{router_endpoint}"\n'
        f'router_host = "main"\nout = "{out}"\nsecurity = "keys"\n' + SERVICES
    )
    make_keys(tmp_path / "keys", compose)
    # Each host gets its own folder; only the router's holds every identity's password.
    main_keys = json.loads((tmp_path / "keys" / "main" / "credentials.json").read_text())
    b_keys = json.loads((tmp_path / "keys" / "b" / "credentials.json").read_text())
    assert set(b_keys["passwords"]) == {"pool-b", "launcher-b"} and "router_users" not in b_keys
    assert "pool-b" in main_keys["router_users"] and "pool-b" not in main_keys["passwords"]
    for f in (tmp_path / "keys").rglob("credentials.json"):
        assert f.stat().st_mode & 0o777 == 0o600, f
    cmd = [sys.executable, "-m", "pvcosim", "up", str(compose), "--quiet", "--timeout", "20"]
    # Two messages lost on the way (tests/test_resend.py), one of them across the hosts:
    # the consumers ask for them through the router, under its password access control.
    env = dict(os.environ, PVCOSIM_DROP=",".join(LOST))
    main = subprocess.Popen(
        [*cmd, "--host", "main"], cwd=tmp_path, stderr=subprocess.PIPE, text=True, env=env
    )
    b = subprocess.Popen(
        [*cmd, "--host", "b"], cwd=tmp_path, stderr=subprocess.PIPE, text=True, env=env
    )
    try:
        _, err_main = main.communicate(timeout=180)
        _, err_b = b.communicate(timeout=60)
    finally:
        for p in (main, b):
            if p.poll() is None:
                p.kill()
    assert main.returncode == 0, err_main
    assert b.returncode == 0, err_b
    logs = "\n".join(f.read_text() for f in tmp_path.rglob("*.log"))
    for lost in LOST:
        data, step = lost.split("@")
        assert f"for {data} of step {step}: asked" in logs, lost

    single = tmp_path / "single-out"
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "pvcosim",
            "run",
            str(scenario),
            "--out",
            str(single),
            "--pools",
            "3",
            "--router",
            router_endpoint,
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert res.returncode == 0, res.stderr
    for table in ("bus", "house", "system"):
        a = pd.read_parquet(out / f"{table}.parquet")
        c = pd.read_parquet(single / f"{table}.parquet")
        keys = (
            ["minute", "bus"]
            if table == "bus"
            else ["minute", "house"]
            if table == "house"
            else ["minute"]
        )
        a = a.sort_values(keys).reset_index(drop=True)
        c = c.sort_values(keys).reset_index(drop=True)
        assert_frame_equal(a, c, check_exact=True)
    assert pd.read_parquet(out / "system.parquet").minute.tolist() == list(range(700, 745))
