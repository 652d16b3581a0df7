"""The command line a new user meets (issue 15): each mistake gets one clear line and an exit
status of 2 (nothing created, no traceback), Ctrl-C is an interruption (exit 130, the
manifest says so, whenever it comes), a second run into a folder replaces the first, and every
option and argument has a help text with its default.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from procs import free_port

from pvcosim.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"


def pvcosim(*args, env=None, timeout=120, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pvcosim", *map(str, args)], capture_output=True, text=True,
        timeout=timeout, env={**os.environ, **(env or {})}, cwd=cwd,
    )  # fmt: skip


def one_clear_line(proc: subprocess.CompletedProcess, *words: str) -> str:
    """The command failed with exit 2 and one line on stderr naming ``words``."""
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def _walk(parser: argparse.ArgumentParser, path: list[str]):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _walk(sub, [*path, name])
        elif action.dest != "help":
            yield " ".join(path), action


def test_every_argument_and_option_has_help():
    missing = [
        f"{cmd} {a.option_strings or a.dest}"
        for cmd, a in _walk(build_parser(), ["pvcosim"])
        if not (a.help or "").strip()
    ]
    assert not missing, missing


def test_help_shows_defaults_version_and_the_description():
    top = pvcosim("--help")
    assert top.returncode == 0
    assert "``" not in top.stdout  # a description for users, not a docstring
    assert "examples:" in top.stdout and "pvcosim run deploy/scenarios/case1.toml" in top.stdout
    run = pvcosim("run", "--help").stdout
    assert "(default: 30.0)" in run  # --timeout
    assert "--seed SEED" in run
    from importlib.metadata import version

    v = pvcosim("--version")
    assert v.returncode == 0 and v.stdout.strip() == f"pvcosim {version('pvcosim')}"


def test_no_c_compiler_is_one_line(tmp_path):
    # An empty cache: the FMU must be compiled, with a compiler that is not there.
    proc = pvcosim("build-fmus", env={"CC": "no-such-cc", "PVCOSIM_CACHE": str(tmp_path)})
    one_clear_line(proc, "no C compiler 'no-such-cc'", "CC", "apt-get install gcc")


def test_report_of_a_folder_that_is_not_a_run(tmp_path):
    typo = tmp_path / "out" / "csae1"
    one_clear_line(pvcosim("report", typo), str(typo), "no such folder")
    assert not typo.exists()  # nothing made (it used to create typo/figures first)
    (tmp_path / "notes").mkdir()
    one_clear_line(pvcosim("report", tmp_path / "notes"), "no manifest.json")
    one_clear_line(pvcosim("compare", tmp_path / "notes", "--out", tmp_path / "c"), "compare")


def test_monitor_with_no_router_says_so(tmp_path):
    cred = tmp_path / "monitor.json"
    port = free_port()  # nobody listens there
    cred.write_text(json.dumps({"run_id": "case1", "user": "monitor", "password": "x",
                                "router": f"tcp/127.0.0.1:{port}"}))  # fmt: skip
    cred.chmod(0o600)
    t0 = time.monotonic()
    proc = pvcosim("monitor", "--credentials", cred, "--seconds", "1")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    # first where it connects (at once), then why it cannot
    assert lines[0].startswith("pvcosim monitor: run case1 at tcp/127.0.0.1:")
    assert len(lines) == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert "no router of run 'case1'" in lines[1] and f":{port}" in lines[1]
    assert time.monotonic() - t0 < 30


def _run_cmd(out: Path, router: str, minutes: int = 10) -> list[str]:
    return [sys.executable, "-m", "pvcosim", "run", str(CASE1), "--houses", "3", "--minutes",
            str(minutes), "--warmup", "0", "--set", "houses.prewarm_days=0", "--out", str(out),
            "--router", router]  # fmt: skip


def test_a_second_run_into_the_same_folder_replaces_the_first(tmp_path, router_endpoint):
    out = tmp_path / "out"
    first = subprocess.run(_run_cmd(out, router_endpoint), capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    (out / "figures").mkdir()
    (out / "figures" / "fig08_voltage.png").write_bytes(b"stale")
    (out / "my-notes.txt").write_text("mine")
    second = subprocess.run(_run_cmd(out, router_endpoint, minutes=5), capture_output=True,
                            text=True)  # fmt: skip
    assert second.returncode == 0, second.stderr
    assert "replacing the results of an earlier run case1" in second.stderr
    assert not (out / "figures").exists()  # the earlier run's figures are gone
    assert (out / "my-notes.txt").read_text() == "mine"  # what is not a run's stays
    assert json.loads((out / "metrics.json").read_text())["minutes"] == 5
    assert "lowest voltage" in second.stdout and " p.u." in second.stdout
    # rounded for reading (metrics.json keeps every digit)
    assert not any(len(w) > 10 and w[0].isdigit() for w in second.stdout.split())

    # its figures in the formats asked for; fig03 (cycles per hour) cannot be drawn from five
    # minutes, and the report says so instead of leaving it out silently
    rep = pvcosim("report", out, "--format", "png,svg")
    assert rep.returncode == 0, rep.stderr
    drawn = {Path(p).name for p in rep.stdout.split()}
    assert {"fig08_voltage.png", "fig08_voltage.svg", "fig07_pv_load.svg"} <= drawn, drawn
    assert "fig03_cycling.png" not in drawn
    assert "no fig03_cycling" in rep.stderr and "whole hour" in rep.stderr, rep.stderr
    one_clear_line(pvcosim("report", out, "--format", "gif"), "--format", "'gif'", "png, svg")

    # the dashboard of the finished run's folder, served until --seconds
    web = subprocess.Popen(
        [sys.executable, "-m", "pvcosim", "monitor", "--web", "127.0.0.1:0", "--results",
         str(out), "--seconds", "60"], stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        line = web.stderr.readline()
        assert f"dashboard of {out} at http://127.0.0.1:" in line, line
        url = line.split(" at ")[-1].split()[0]
        import urllib.request

        page = urllib.request.urlopen(url, timeout=30).read().decode()
        assert "Bokeh" in page and "cdn.bokeh.org" not in page  # BokehJS from the wheel
    finally:
        web.terminate()
        web.wait(30)
        web.stderr.close()


def test_bad_web_and_monitor_input_is_one_line(tmp_path):
    one_clear_line(pvcosim("monitor"), "--credentials")
    one_clear_line(pvcosim("monitor", "--web", "5006"), "one of --credentials", "--results")
    one_clear_line(
        pvcosim("monitor", "--web", "nope", "--results", tmp_path), "--web", "[HOST:]PORT"
    )
    one_clear_line(
        pvcosim("monitor", "--web", "0", "--results", tmp_path / "nowhere"), "no such folder"
    )
    out = tmp_path / "out"
    proc = pvcosim("run", CASE1, "--web", "127.0.0.1:99999", "--out", out)
    one_clear_line(proc, "--web", "'127.0.0.1:99999'")
    assert not out.exists()  # refused before anything started


def _interrupt(out: Path, router: str, ready) -> tuple[int, str, dict]:
    """Start a run, send SIGINT (Ctrl-C) once ``ready(out, stderr so far)``; returns the exit
    status, stderr and the manifest."""
    proc = subprocess.Popen(
        # five days of 3 houses: long enough that the run is still going when the signal
        # comes (600 minutes ran out first on a fast machine: a race in the test)
        _run_cmd(out, router, minutes=7200), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not ready(out):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "never ready to interrupt"
            time.sleep(0.02)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return proc.returncode, err, json.loads((out / "manifest.json").read_text())


def test_ctrl_c_is_an_interruption_before_and_during_a_run(tmp_path, router_endpoint):
    # before minute 1: as soon as the plan is written (no service has started)
    code, err, manifest = _interrupt(tmp_path / "early", router_endpoint,
                                     lambda out: (out / "plan.json").exists())  # fmt: skip
    assert code == 130, err
    assert manifest["status"] == "aborted", manifest
    assert manifest["abort_reason"].startswith("interrupted by Ctrl-C"), manifest
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith(
        "pvcosim: interrupted by Ctrl-C"
    )

    # during the run: once the recorder has written rows
    def recording(out: Path) -> bool:
        return any((out / "bus.parquet").glob("*")) or any((out / "parts").glob("bus*"))

    code, err, manifest = _interrupt(tmp_path / "mid", router_endpoint, recording)
    assert code == 130, err
    assert manifest["status"] == "aborted"
    reason = manifest["abort_reason"]
    # the user's interruption, not a service that "left" because it was stopped
    assert reason.startswith("interrupted by Ctrl-C"), reason
    assert "left" not in reason and "pv" not in reason.split(), reason


def test_weather_days_of_the_studies_are_not_run_days():
    """``--days`` of cases, sensitivity and strategies are weather days (SOURCE:DATE): they
    must not become ``run.days`` (an int) of every run, as they once did; run's is."""
    from pvcosim.cli.options import overrides

    days = "synthetic:2019-07-15,epw:07-17"
    for cmd in ("cases", "sensitivity", "strategies"):
        args = build_parser().parse_args([cmd, "--days", days])
        assert args.weather_days == days
        assert "run.days" not in overrides(args), cmd
    run = build_parser().parse_args(["run", str(CASE1), "--days", "2"])
    assert overrides(run)["run.days"] == 2
