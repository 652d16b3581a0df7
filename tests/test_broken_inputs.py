"""Every broken input of the corpus (tests/broken_inputs.py) gets its clear error before
minute 0: exit code 2, the message naming what and where, no traceback, no service started,
no hang (each command under 10 s), and ``pvcosim validate`` says the same as ``pvcosim run``
(or ``up``) on every one."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from broken_inputs import BASE, COMPOSE, CORPUS, FEEDER, FEEDER_BASE, materialize

from pvcosim.cli import main


def problems(text: str) -> list[str]:
    """The problem lines of an error (``  - ...``), the part both commands must agree on."""
    return sorted(ln.strip() for ln in text.splitlines() if ln.strip().startswith("- "))


#: The longest a refusal may take [s]: none waits on its input.
REFUSED_WITHIN_S = 10.0


def cli(capsys, *argv: str) -> tuple[int, str]:
    try:
        code = main(list(argv))
    except SystemExit as exc:  # argparse
        code = exc.code
    return code, capsys.readouterr().err


def timed_cli(capsys, *argv: str) -> tuple[int, str, float]:
    """:func:`cli` and its wall time [s]."""
    t0 = time.monotonic()
    code, err = cli(capsys, *argv)
    return code, err, time.monotonic() - t0


def test_the_corpus_is_large_and_its_ids_unique():
    assert len(CORPUS) >= 150
    assert len({b.id for b in CORPUS}) == len(CORPUS)


def test_the_bases_are_valid(tmp_path, capsys):
    """Each entry changes one thing of these: the message can only come from that change."""
    (tmp_path / "s.toml").write_text(BASE)
    assert cli(capsys, "validate", str(tmp_path / "s.toml"))[0] == 0
    f = tmp_path / "f"
    f.mkdir()
    (f / "s.toml").write_text(FEEDER_BASE)
    (f / "f.toml").write_text(FEEDER)
    assert cli(capsys, "validate", str(f / "s.toml"))[0] == 0
    c = tmp_path / "c"
    c.mkdir()
    (c / "s.toml").write_text(BASE)
    (c / "c.toml").write_text(COMPOSE)
    assert main(["certs", str(c / "keys"), "--compose", str(c / "c.toml")]) == 0
    capsys.readouterr()
    code, err = cli(capsys, "validate", str(c / "c.toml"), "--host", "main")
    assert code == 0, err


@pytest.mark.parametrize("b", CORPUS, ids=[b.id for b in CORPUS])
def test_a_broken_input_is_refused_before_minute_0(
    b, tmp_path, capsys, router_endpoint, monkeypatch
):
    entry, args = materialize(b, tmp_path / "in")
    if b.pythonpath:  # the run's environment: the child that imports a strategy, and this one
        path = os.pathsep.join([str(tmp_path / "in"), os.environ.get("PYTHONPATH", "")])
        monkeypatch.setenv("PYTHONPATH", path)
        monkeypatch.syspath_prepend(str(tmp_path / "in"))
    out = tmp_path / "out"
    code_v, err_v, wall_v = timed_cli(capsys, "validate", str(entry), *args)
    if b.compose:
        code_r, err_r, wall_r = timed_cli(capsys, "up", str(entry), "--quiet", *args)
    else:
        if "--out" not in args:
            args = [*args, "--out", str(out)]
        if "--router" not in args:
            args = [*args, "--router", router_endpoint]
        code_r, err_r, wall_r = timed_cli(capsys, "run", str(entry), "--quiet", *args)
    for what, code, err, wall_s in (("validate", code_v, err_v, wall_v),
                                    ("run/up", code_r, err_r, wall_r)):  # fmt: skip
        assert code == 2, f"{what}: exit {code}\n{err}"
        assert "Traceback" not in err, err
        assert wall_s < REFUSED_WITHIN_S, f"{what} took {wall_s:.1f} s\n{err}"
        for fragment in b.expect:
            assert fragment in err, f"{what}: {fragment!r} not in\n{err}"
    assert problems(err_v) == problems(err_r), (err_v, err_r)
    assert not (out / "logs").exists() and not (tmp_path / "in" / "out").exists()


@pytest.mark.parametrize(
    "b", [b for b in CORPUS if b.id in {"scenario-binary", "scenario-is-a-folder",
          "extra-buses-table", "compose-houses-text", "compose-service-table",
          "weather-epw-binary", "feeder-binary", "cli-router-garbage", "scenario-dev-zero",
          "scenario-named-pipe", "weather-epw-sparse-2gb", "strategy-import-exits",
          "strategy-import-ctrl-c", "strategy-import-hangs", "cli-realtime-tiny",
          "feeder-no-convergence"}],
    ids=lambda b: b.id,
)  # fmt: skip
def test_the_command_line_itself_prints_no_traceback(b, tmp_path):
    """The same through the installed command (a real process), for a sample."""
    entry, args = materialize(b, tmp_path / "in")
    env = dict(os.environ)
    if b.pythonpath:
        env["PYTHONPATH"] = os.pathsep.join([str(tmp_path / "in"), env.get("PYTHONPATH", "")])
    t0 = time.monotonic()
    res = subprocess.run([sys.executable, "-m", "pvcosim", "validate", str(entry), *args],
                         capture_output=True, text=True, timeout=120, env=env)  # fmt: skip
    assert time.monotonic() - t0 < REFUSED_WITHIN_S, res.stderr
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert all(f in res.stderr for f in b.expect), res.stderr
