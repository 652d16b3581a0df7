"""``pvcosim report`` and ``pvcosim recover`` on aborted runs (issue 29).

Every run here is real (Case 3, 3 houses, real processes on a real Zenoh bus) and aborted the
hard way: its recorder is SIGKILLed together with the launcher, at a chosen minute, so that
nobody merges its tables and its manifest still says "running", as after a crash of the
machine. ``report`` (which recovers such a folder first) or ``recover`` then ``report`` must
draw what there is and say in one line what is partial: a run stopped just after midnight
(its last day has no row in days.csv, while bus.parquet has its day file), one stopped in its
first minutes, and one stopped before its first recorded minute (nothing to draw: one line,
exit 2). On a full disk (a 16 MB tmpfs, as root), ``recover`` and ``report`` say so in one
line and keep the streams, and work once there is room.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from procs import free_port, kill_quietly, pid_alive
from test_e2e import children_of

from pvcosim.results.tables import stream_max_t_s

ROOT = Path(__file__).resolve().parents[1]
CASE3 = ROOT / "deploy" / "scenarios" / "case3.toml"
YEAR = {"year01_daily", "year02_monthly_energy", "year03_voltage_heatmap"}


def cli(*args, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pvcosim", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)  # fmt: skip


def roster(out: Path) -> dict[str, int]:
    """{service: pid} of the run's manifest ({} before the services joined)."""
    try:
        services = json.loads((out / "manifest.json").read_text()).get("services") or []
    except (OSError, ValueError):
        return {}
    return {s["name"]: s["pid"] for s in services}


def recorded_minute(out: Path, day: int) -> int:
    """The last minute in the recorder's stream of ``day`` (-1: none yet)."""
    f = out / "parts" / f"system-d{day:04d}.arrows"
    t_s = stream_max_t_s(f) if f.exists() else None
    return -1 if t_s is None else t_s // 60


def aborted_run(out: Path, start: int, minutes: int, kill: tuple[int, int] | None) -> None:
    """Run ``minutes`` from ``start`` (paced at 600 simulated seconds a second, no warm-up)
    and SIGKILL the recorder and the launcher once the recorder's stream of day ``kill[0]``
    holds minute ``kill[1]``; with ``kill`` None, unpaced with the day of warm-up, as soon as
    the services joined (during the warm-up, before any recorded minute). Returns once every
    process of the run has exited."""
    cmd = [sys.executable, "-m", "pvcosim", "run", str(CASE3), "--out", str(out), "--houses",
           "3", "--minutes", str(minutes), "--set", "houses.prewarm_days=0", "--set",
           f"run.start_minute={start}", "--router", f"tcp/127.0.0.1:{free_port()}",
           "--quiet"]  # fmt: skip
    if kill is not None:
        cmd += ["--warmup", "0", "--realtime", "600", "--set", "run.realtime_tolerance_s=60"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    pids: list[int] = []
    try:

        def reached() -> bool:
            if kill is None:
                return "recorder" in roster(out)
            return recorded_minute(out, kill[0]) >= kill[1]

        deadline = time.monotonic() + 120
        while not reached():
            assert proc.poll() is None, proc.communicate()[1]
            assert time.monotonic() < deadline, f"the run did not reach {kill}"
            time.sleep(0.02)
        pids = [*roster(out).values(), *children_of(proc.pid)]  # the services and the router
        os.kill(roster(out)["recorder"], signal.SIGKILL)
        proc.kill()
        proc.wait()
        deadline = time.monotonic() + 30
        while any(pid_alive(p) for p in pids):  # the services see the router go, and exit
            assert time.monotonic() < deadline, "the run's processes did not exit"
            time.sleep(0.05)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
        for pid in pids:
            kill_quietly(pid)
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"


def figures(res: subprocess.CompletedProcess) -> set[str]:
    return {Path(line).stem for line in res.stdout.split()}


def partial_lines(res: subprocess.CompletedProcess) -> list[str]:
    return [line for line in res.stderr.splitlines() if "the last day recorded" in line]


def test_a_run_aborted_after_midnight_is_reported_with_its_partial_day(tmp_path):
    """Day 0 from 23:20 (its row in days.csv), day 1 cut at 00:20 (no row, a day file):
    ``recover``, then ``report`` draws the day and the year figures, the heatmap with both
    days, and says in one line that day 1 is partial and where it is left out."""
    out = tmp_path / "run"
    aborted_run(out, start=1400, minutes=100, kill=(1, 1460))
    res = cli("recover", out)
    assert res.returncode == 0 and "aborted" in res.stdout, res.stderr
    assert pd.read_csv(out / "days.csv")["day"].tolist() == [0]  # what crashed the report
    assert (out / "bus.parquet" / "day-0001.parquet").exists()
    res = cli("report", out)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
    assert YEAR <= figures(res) and "fig08_voltage" in figures(res), res.stdout
    (line,) = partial_lines(res)
    assert line.startswith(f"pvcosim: {out}: run aborted at minute 14")
    assert "of 1400-1500" in line and "day 1, holds 00:00-00:" in line, line
    assert "year01 and year02 leave it out" in line and "year03 shows it" in line, line


def test_a_run_aborted_in_its_first_minutes_is_reported(tmp_path):
    """Killed at minute 2 and reported at once (``report`` recovers the folder first): the
    day figures of the minutes there are, one line saying the day holds 00:00-00:0k."""
    out = tmp_path / "run"
    aborted_run(out, start=0, minutes=100, kill=(0, 2))
    res = cli("report", out)
    assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
    assert "fig08_voltage" in figures(res) and not YEAR & figures(res), res.stdout
    (line,) = partial_lines(res)
    assert "run aborted at minute" in line and " of 100 " in line, line
    assert "day 0, holds 00:00-00:0" in line and "year01" not in line, line
    assert json.loads((out / "manifest.json").read_text())["status"] == "aborted"


def test_a_run_aborted_before_its_first_minute_has_nothing_to_draw(tmp_path):
    out = tmp_path / "run"
    aborted_run(out, start=0, minutes=100, kill=None)
    res = cli("report", out)
    assert res.returncode == 2, res.stderr
    err = res.stderr.splitlines()[-1]
    # Found by the folder's check once recovered (pvcosim.cli.results.results_folder): no day file.
    assert err.startswith(f"pvcosim: report: {out}: the run recorded nothing"), res.stderr
    assert "aborted: the recorder" in err and "Traceback" not in res.stderr, res.stderr
    assert not (out / "figures").exists()


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root (CI runs as root)")
def test_recover_on_a_full_disk_says_so_and_works_once_there_is_room(tmp_path):
    """The folder on a 16 MB tmpfs, its recorder killed at minute 5, then the disk filled:
    ``recover`` and ``report`` exit 2 with one line naming the folder and "no space left",
    the recorder's streams kept; with room again, both succeed."""
    disk = tmp_path / "disk"
    disk.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(disk)], check=True)
    try:
        out = disk / "run"
        aborted_run(out, start=0, minutes=100, kill=(0, 5))
        with open(disk / "filler", "wb", buffering=0) as f:
            try:
                while True:
                    f.write(b"\0" * 65536)
            except OSError:  # full
                pass
        for command in ("recover", "report"):
            res = cli(command, out)
            assert res.returncode == 2, (command, res.stdout, res.stderr)
            assert "Traceback" not in res.stderr and res.stderr.count("\n") == 1, res.stderr
            assert res.stderr.startswith(f"pvcosim: {out}: cannot write the recovered tables")
            assert "no space left on the device" in res.stderr, res.stderr
            assert f"run pvcosim recover {out} again (its streams in parts/ are kept)" in res.stderr
            assert list((out / "parts").glob("system-d*.arrows"))
        (disk / "filler").unlink()
        res = cli("recover", out)
        assert res.returncode == 0 and not (out / "parts").exists(), res.stderr
        res = cli("report", out)
        assert res.returncode == 0 and len(partial_lines(res)) == 1, res.stderr
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)
