"""Checkpoint and resume: a run stopped by a SIGKILL of any service and resumed from its
newest checkpoint ends with the tables of an uninterrupted run, value for value, also on
another split of the houses into pools."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal
from procs import free_port, run_killed_after_checkpoint

from pvcosim import checkpoint

ROOT = Path(__file__).resolve().parents[1]
WINTER = ROOT / "deploy" / "scenarios" / "winter.toml"
# One January day of 10 houses on the measured file (the heating season: modes change over),
# an hour of warm-up, checkpoints every 4 hours (after minutes -1, 239, ..., 1199).
SHORT = ["--days", "1", "--warmup", "60", "--set", "houses.prewarm_days=0"]
EVERY = ["--checkpoint-every", "240"]


def _cmd(*args) -> list[str]:
    return [sys.executable, "-m", "pvcosim", *map(str, args)]


def _run(out: Path, *extra) -> subprocess.CompletedProcess:
    router = f"tcp/127.0.0.1:{free_port()}"
    cmd = _cmd("run", WINTER, "--out", out, "--router", router, "--quiet", *SHORT, *extra)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300)


def _tables(out: Path) -> dict[str, pd.DataFrame]:
    t = {name: pd.read_parquet(out / f"{name}.parquet") for name in ("bus", "house", "system")}
    t["house"] = t["house"].sort_values(["minute", "house"], kind="stable")  # any pool order
    return {k: v.reset_index(drop=True) for k, v in t.items()}


def _assert_same_results(a: Path, b: Path) -> None:
    ta, tb = _tables(a), _tables(b)
    for name in ta:
        assert_frame_equal(ta[name], tb[name], check_exact=True, obj=name)
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    assert {k: v for k, v in ma.items() if k != "wall_s"} == {
        k: v for k, v in mb.items() if k != "wall_s"
    }
    assert (a / "days.csv").read_text() == (b / "days.csv").read_text()


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ckpt") / "whole"
    res = _run(out, *EVERY)
    assert res.returncode == 0, res.stderr
    return out


def test_checkpoints_leave_the_results_unchanged(uninterrupted, tmp_path):
    plain = tmp_path / "plain"
    res = _run(plain)
    assert res.returncode == 0, res.stderr
    _assert_same_results(uninterrupted, plain)
    assert not (plain / "checkpoints").exists()
    # only the newest complete checkpoint is kept, with every participant's state
    ck = uninterrupted / "checkpoints"
    assert [d.name for d in ck.iterdir()] == ["step1199"]
    k, info = checkpoint.latest_complete(ck)
    assert k == 1199 and info["pools"] == {"pool-1": list(range(1, 11))}
    assert {f.stem for f in (ck / "step1199").glob("*.pkl")} == set(info["kinds"])


@pytest.mark.parametrize(
    ("victim", "pools"),
    [("pool-1", None), ("recorder", 2), ("grid", 3), ("controller", None), ("pv", 2),
     ("orchestrator", None)],
)  # fmt: skip
def test_a_run_killed_mid_day_resumes_to_the_same_tables(uninterrupted, tmp_path, victim, pools):
    """SIGKILL of one service between two checkpoints; ``pvcosim resume`` (with ``pools``
    building pools: another split of the houses) ends with the uninterrupted run's tables."""
    out = tmp_path / "killed"
    router = f"tcp/127.0.0.1:{free_port()}"
    cmd = _cmd("run", WINTER, "--out", out, "--router", router, "--quiet", *SHORT, *EVERY)
    # at once after the checkpoint of minute 479: the run is already on into the next four
    # hours (it passes them in well under a second)
    returncode, err = run_killed_after_checkpoint(cmd, out, 479, victim)
    assert returncode == 1 and victim in err, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted"
    stopped_at = len(pd.read_parquet(out / "system.parquet"))
    assert 60 + 480 < stopped_at + 60 < 60 + 1440, "killed between two checkpoints"

    args = ["resume", out, "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet"]
    res = subprocess.run(_cmd(*args, *(["--pools", pools] if pools else [])),
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr
    _assert_same_results(uninterrupted, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert [r["after_minute"] for r in manifest["resumed"]] == [479]
    pools_now = [p for p in manifest["participants"] if p["kind"] == "building_pool"]
    assert len(pools_now) == (pools or 1)


def test_resume_refuses_what_it_cannot_continue(uninterrupted, tmp_path):
    res = subprocess.run(_cmd("resume", uninterrupted, "--quiet"), capture_output=True,
                         text=True, timeout=60)  # fmt: skip
    assert res.returncode == 2 and "its run completed; nothing to resume" in res.stderr
    res = subprocess.run(_cmd("resume", tmp_path, "--quiet"), capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert res.returncode == 2 and "no readable plan.json" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr
    # a stopped run that never reached a checkpoint
    fake = tmp_path / "early"
    fake.mkdir()
    (fake / "plan.json").write_text((uninterrupted / "plan.json").read_text())
    m = json.loads((uninterrupted / "manifest.json").read_text())
    (fake / "manifest.json").write_text(json.dumps({**m, "status": "aborted"}))
    res = subprocess.run(_cmd("resume", fake, "--quiet"), capture_output=True, text=True,
                         timeout=60)  # fmt: skip
    assert res.returncode == 2 and "no complete checkpoint" in res.stderr, res.stderr


def test_a_pool_state_moves_to_another_split_of_the_houses():
    """In one process, real FMUs: six houses stepped 90 minutes in one pool, their state
    taken up by two pools of three, the next 30 minutes equal the first pool's."""
    from pvcosim import scenario as sc
    from pvcosim.houses.pool import HousePool
    from pvcosim.plan import house_bus_of
    from pvcosim.weather.sources import load_weather

    s = sc.from_dict({"houses": {"count": 6, "hvac_mode": "auto", "prewarm_days": 0},
                      "run": {"warmup_min": 0}, "weather": {"date": "2019-04-08"}})  # fmt: skip
    hb = house_bus_of(s)
    w = load_weather(dict(s["weather"]), s["run"]["seed"], 1440)
    whole = HousePool(s, np.arange(1, 7), hb)
    try:
        for k in range(360, 450):
            whole.step(k, w.at(k), None)
        state = whole.state()
        halves = [HousePool(s, ids, hb, prewarm=False) for ids in (np.arange(1, 4), [4, 5, 6])]
        try:
            for p in halves:
                p.set_state([state])
            for k in range(450, 480):
                a = whole.step(k, w.at(k), None)
                b = [p.step(k, w.at(k), None) for p in halves]
                for key in ("t_zone_c", "t_tank_c", "p_kw", "hvac_on", "hvac_mode"):
                    np.testing.assert_array_equal(
                        a[key], np.concatenate([x[key] for x in b]), err_msg=f"{key} at {k}"
                    )
        finally:
            for p in halves:
                p.close()
    finally:
        whole.close()
