"""Checkpoint and resume: a run stopped by a SIGKILL of any service and resumed from its
newest checkpoint ends with the tables of an uninterrupted run, value for value, also on
another split of the houses into pools. A checkpoint proves itself: a file flipped, truncated
or missing, or a garbled ``COMPLETE.json``, is refused by name before any service starts,
leaving the recorded minutes untouched, and the older complete checkpoint it offers resumes
to the same tables."""

from __future__ import annotations

import hashlib
import json
import pickle
import shutil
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
#: Every kind of participant that writes a checkpoint file.
KINDS = {"building_pool", "grid", "pv", "controller", "recorder"}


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
    wall = ("wall_s", "wall_s_resumed")
    assert {k: v for k, v in ma.items() if k not in wall} == {
        k: v for k, v in mb.items() if k not in wall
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
    # the newest two complete checkpoints are kept, with every participant's state and the
    # SHA-256 and size of every file
    ck = uninterrupted / "checkpoints"
    assert sorted(d.name for d in ck.iterdir()) == ["step1199", "step959"]
    k, info = checkpoint.latest_complete(ck)
    assert k == 1199 and info["pools"] == {"pool-1": list(range(1, 11))}
    assert {f.stem for f in (ck / "step1199").glob("*.pkl")} == set(info["kinds"])
    assert set(info["kinds"].values()) == KINDS  # the orchestrator keeps no state of its own
    for name, rec in info["files"].items():
        data = (ck / "step1199" / f"{name}.pkl").read_bytes()
        assert rec == {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    assert checkpoint.verify(ck, 1199)[1] == checkpoint.verify(ck, 959)[1] == []
    assert 0 < checkpoint.read_complete(ck, 959)["wall_s"] < info["wall_s"]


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
    before = checkpoint.read_complete(out / "checkpoints", 479)["wall_s"]  # up to the checkpoint

    args = ["resume", out, "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet"]
    res = subprocess.run(_cmd(*args, *(["--pools", pools] if pools else [])),
                         capture_output=True, text=True, timeout=300)  # fmt: skip
    assert res.returncode == 0, res.stderr
    _assert_same_results(uninterrupted, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert [r["after_minute"] for r in manifest["resumed"]] == [479]
    # the lockstep time of the whole run (up to the checkpoint, then resumed) beside the
    # resumed part's, also in the summary
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["wall_s"] == pytest.approx(before + metrics["wall_s_resumed"])
    assert metrics["wall_s_resumed"] > 0 and before > 0
    assert f"{metrics['wall_s_resumed']:.1f} s of it since the last resume" in res.stdout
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


@pytest.fixture(scope="module")
def stopped(tmp_path_factory) -> tuple[Path, int, int]:
    """A run killed (pool-1) mid-day after its third checkpoint: ``(folder, newest, older)``,
    the two complete checkpoints it keeps."""
    out = tmp_path_factory.mktemp("ckpt") / "stopped"
    router = f"tcp/127.0.0.1:{free_port()}"
    cmd = _cmd("run", WINTER, "--out", out, "--router", router, "--quiet", *SHORT, *EVERY)
    returncode, err = run_killed_after_checkpoint(cmd, out, 719, "pool-1")
    assert returncode == 1, err
    steps = checkpoint.complete_steps(out / "checkpoints")
    assert len(steps) == 2 and steps[0] >= 719, steps  # the newest two are kept
    return out, steps[0], steps[1]


def _snapshot(d: Path) -> dict[str, str]:
    """The SHA-256 of every file under ``d`` (the recorded minutes and everything else)."""
    return {
        str(f.relative_to(d)): hashlib.sha256(f.read_bytes()).hexdigest()
        for f in sorted(d.rglob("*"))
        if f.is_file()
    }


def _resume(out: Path, *extra) -> subprocess.CompletedProcess:
    args = ["resume", out, "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet", *extra]
    return subprocess.run(_cmd(*args), capture_output=True, text=True, timeout=300)


def _flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def _of_kind(step_dir: Path, kind: str) -> str:
    kinds = json.loads((step_dir / checkpoint.COMPLETE).read_text())["kinds"]
    return next(n for n, k in sorted(kinds.items()) if k == kind)


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


# (what is done to the newest checkpoint, the file it names, what the message says)
DAMAGE = [
    *[(f"flip-{kind}", kind, _flip, "its SHA-256 is not the one COMPLETE.json records")
      for kind in sorted(KINDS)],
    ("truncated-pool", "building_pool", _truncate, "COMPLETE.json records"),
    ("missing-grid", "grid", Path.unlink, "missing (listed in COMPLETE.json)"),
    ("garbled-index", None, lambda p: p.write_text('{"step": 7, "kinds": {'), "garbled (not JSON"),
    ("index-not-text", None, lambda p: p.write_bytes(b"\xff\xfe\x00"), "garbled (not text)"),
    ("index-without-digests", None,
     lambda p: p.write_text(json.dumps({k: v for k, v in json.loads(p.read_text()).items()
                                        if k != "files"})),
     "records no digests of its files"),
]  # fmt: skip


@pytest.mark.parametrize(("damage", "kind", "do", "says"), DAMAGE, ids=[d[0] for d in DAMAGE])
def test_a_damaged_checkpoint_is_refused_by_name_and_nothing_is_touched(
    stopped, tmp_path, damage, kind, do, says
):
    """Before any service starts: exit 2, one line naming the file and what is wrong, the
    older complete checkpoint offered; every file of the folder (the recorded minutes, the
    manifest, the checkpoints) as it was."""
    src, newest, older = stopped
    out = tmp_path / "run"
    shutil.copytree(src, out)
    d = checkpoint.step_dir(out / "checkpoints", newest)
    target = d / (checkpoint.COMPLETE if kind is None else f"{_of_kind(d, kind)}.pkl")
    do(target)
    if damage.startswith("truncated"):
        says = f"bytes, {says}"
    before = _snapshot(out)
    res = _resume(out)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    line = next(ln for ln in res.stderr.splitlines() if str(target) in ln)
    assert says in line, res.stderr
    assert f"pvcosim resume {out} --step {older}" in res.stderr, res.stderr
    assert _snapshot(out) == before


def test_resume_refuses_a_step_that_is_not_there_or_does_not_verify(stopped, tmp_path):
    src, newest, older = stopped
    out = tmp_path / "run"
    shutil.copytree(src, out)
    res = _resume(out, "--step", "5")
    assert (
        res.returncode == 2
        and f"--step 5: {out / 'checkpoints'} holds no complete "
        f"checkpoint of step 5 (complete: {newest}, {older})"
        in res.stderr
    ), res.stderr
    # both kept checkpoints damaged: nothing to offer
    for k in (newest, older):
        _flip(checkpoint.step_dir(out / "checkpoints", k) / "pv.pkl")
    before = _snapshot(out)
    for extra in ((), ("--step", str(older))):
        res = _resume(out, *extra)
        assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
        k = older if extra else newest
        assert f"step{k}/pv.pkl: its SHA-256" in res.stderr, res.stderr
        assert "no older complete checkpoint verifies" in res.stderr, res.stderr
    assert _snapshot(out) == before


def test_a_run_resumes_from_the_older_checkpoint_to_the_same_tables(
    uninterrupted, stopped, tmp_path
):
    """The newest checkpoint damaged: ``--step`` the older one resumes to the uninterrupted
    run's tables; the run passes the damaged one again and writes it anew, verified."""
    src, newest, older = stopped
    out = tmp_path / "run"
    shutil.copytree(src, out)
    d = checkpoint.step_dir(out / "checkpoints", newest)
    _flip(d / f"{_of_kind(d, 'building_pool')}.pkl")
    res = _resume(out, "--step", older)
    assert res.returncode == 0, res.stderr
    _assert_same_results(uninterrupted, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert [r["after_minute"] for r in manifest["resumed"]] == [older]
    assert checkpoint.complete_steps(out / "checkpoints") == [1199, 959]
    assert checkpoint.verify(out / "checkpoints", 1199)[1] == []


def test_a_resume_that_fails_after_the_check_keeps_every_recorded_minute(stopped, tmp_path):
    """A checkpoint that verifies but that a pool cannot take up (a state of another pvcosim,
    its digests recorded anew): the resume fails before its first step, and the tables,
    ``days.csv`` and ``metrics.json`` are as the stopped run left them (the recorder cuts the
    tables only when it records the first step after the checkpoint)."""
    src, newest, _older = stopped
    out = tmp_path / "run"
    shutil.copytree(src, out)
    ck = out / "checkpoints"
    d = checkpoint.step_dir(ck, newest)
    info = checkpoint.read_complete(ck, newest)
    pool = _of_kind(d, "building_pool")
    record = checkpoint.load(ck, newest, pool, info)
    checkpoint.save_state(ck, newest, pool, "building_pool", {"not": "a pool's state"},
                          record["inputs"])  # fmt: skip
    checkpoint.mark_complete(ck, newest, {k: v for k, v in info.items() if k != "files"})
    kept = {"days.csv", "metrics.json"}
    recorded = {
        k: v for k, v in _snapshot(out).items() if k.split("/")[0].endswith(".parquet") or k in kept
    }
    res = _resume(out)
    assert res.returncode == 1, res.stderr
    assert pool in res.stderr and "before the first step" in res.stderr, res.stderr
    after = _snapshot(out)
    assert {k: after.get(k) for k in recorded} == recorded
    assert not (out / "parts").exists()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted" and pool in manifest["abort_reason"], manifest
    assert [r["after_minute"] for r in manifest["resumed"]] == [newest]


def test_a_file_is_checked_before_a_byte_of_it_is_unpickled(tmp_path):
    """``load`` refuses a file whose bytes are not those recorded, without unpickling it:
    a pickle that would create a file when loaded creates none."""
    ck = tmp_path / "checkpoints"
    checkpoint.save_state(ck, 9, "pv", "pv", {"x": 1.0})
    checkpoint.mark_complete(ck, 9, {"kinds": {"pv": "pv"}})
    info = checkpoint.read_complete(ck, 9)
    assert checkpoint.load(ck, 9, "pv", info)["state"] == {"x": 1.0}
    marker = tmp_path / "unpickled"

    class Touch:
        def __reduce__(self):
            return (Path.touch, (marker,))

    (checkpoint.step_dir(ck, 9) / "pv.pkl").write_bytes(pickle.dumps(Touch()))
    with pytest.raises(checkpoint.CheckpointError, match=r"pv\.pkl: .*COMPLETE\.json records"):
        checkpoint.load(ck, 9, "pv", info)
    assert not marker.exists()


def test_marking_checks_every_file_against_its_writer_and_keeps_the_newest_two(tmp_path):
    ck = tmp_path / "checkpoints"
    for k in (239, 479, 719):
        checkpoint.save_state(ck, k, "grid", "grid", k)
        checkpoint.mark_complete(ck, k, {"kinds": {"grid": "grid"}})
    assert sorted(p.name for p in ck.iterdir()) == ["step479", "step719"]
    # a file changed between its writing and the mark: the checkpoint stays incomplete
    checkpoint.save_state(ck, 959, "grid", "grid", 959)
    _flip(checkpoint.step_dir(ck, 959) / "grid.pkl")
    with pytest.raises(checkpoint.CheckpointError, match="its SHA-256 is not the one its writer"):
        checkpoint.mark_complete(ck, 959, {"kinds": {"grid": "grid"}})
    assert checkpoint.complete_steps(ck) == [719, 479]
    # a resume from 479 writing 719 again: its old COMPLETE.json goes with the first file
    checkpoint.save_state(ck, 719, "grid", "grid", "again")
    assert checkpoint.complete_steps(ck) == [479]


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
