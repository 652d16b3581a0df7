"""A researcher's own strategy in the studies: a strategy file written in a temporary folder
outside the repository runs in ``pvcosim strategies`` and ``pvcosim cases`` over 3 seeds x 2
weather days beside the shipped ones, from the command line and from Python, with no
environment variable set (issue 31). Each study is run once and then asked for again the other
way: the second finds every run done with the same scenario (so the two routes give the same
runs) and only tabulates them."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from user_strategy import STRATEGY

import pvcosim
from pvcosim.control.strategies import StrategyError
from pvcosim.control.strategies.variants import as_variants, class_spec, parse_variants

DAYS = ["synthetic:2019-07-15", "synthetic:2019-07-16"]
# 5 minutes of 4 houses, no warm-up nor pre-warm-up: the studies' runs need only run
SHORT = ["--houses", "4", "--minutes", "5", "--set", "run.warmup_min=0", "--set",
         "houses.prewarm_days=0", "--peak-share", "0", "--no-figures"]  # fmt: skip
#: The same in Python.
SHORT_OVERRIDES = {"run.warmup_min": 0, "houses.prewarm_days": 0}


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """The user's folder with volt_prop.py; no PYTHONPATH in the environment."""
    monkeypatch.delenv("PYTHONPATH", raising=False)
    d = tmp_path / "my_strategies"
    d.mkdir()
    (d / "volt_prop.py").write_text(STRATEGY)
    return d


def cli(*args, timeout=900):
    cmd = [sys.executable, "-m", "pvcosim", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _user_class(folder: Path, monkeypatch):
    """The class as a notebook has it: its folder put on this Python's sys.path by hand."""
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.delitem(sys.modules, "volt_prop", raising=False)
    from volt_prop import VoltProp

    return VoltProp


def test_a_users_strategy_runs_in_the_strategies_study_from_the_cli_and_python(
    folder, tmp_path, router_endpoint, monkeypatch, capsys
):
    out = tmp_path / "study"
    res = cli("strategies", "--out", out, *SHORT, "--seeds", "3", "--days", ",".join(DAYS),
              "--cases", "case4",
              "--strategies", "priority,vp=volt_prop:VoltProp", "--option", "vp.gain_c_per_pu=80",
              "--pythonpath", folder, "--jobs", "2", "--router", router_endpoint)  # fmt: skip
    assert res.returncode == 0, res.stderr + res.stdout[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    runs = summary["runs"]
    assert len(runs) == 2 * 3 * 2 and all("quantities" in r for r in runs), runs
    assert {(r["case"], r["strategy"], r["seed"], r["day"]) for r in runs} == {
        ("case4", s, seed, d.replace(":", "-"))
        for s in ("priority", "vp") for seed in (2019, 2020, 2021) for d in DAYS
    }  # fmt: skip
    for r in runs:
        plan = json.loads((out / r["dir"] / "plan.json").read_text())["scenario"]["controller"]
        if r["strategy"] == "vp":
            assert plan["strategy"] == "volt_prop:VoltProp"
            assert plan["options"] == {"gain_c_per_pu": 80}
            assert plan["pythonpath"] == [str(folder.resolve())]
            kept = json.loads((out / r["dir"] / "strategy" / "source.json").read_text())
            assert kept["sha256"] == hashlib.sha256(STRATEGY.encode()).hexdigest(), kept
            assert (out / r["dir"] / "strategy" / "volt_prop.py").read_text() == STRATEGY
            sp = pd.read_parquet(out / r["dir"] / "house.parquet")["hvac_setpoint_c"]
            assert (sp != 23.0).any(), "the user's strategy never acted: the test proves little"
    text = (out / "strategies.md").read_text()
    assert "## Case 3's grid" not in text  # --cases case4: that grid alone
    table = text.split("## Case 4's grid", 1)[1].split("\n\n", 2)[1]
    assert "| `priority` |" in table and "| `vp` |" in table, table
    assert "- `vp`: `volt_prop:VoltProp` (gain_c_per_pu = 80), a user's strategy" in text
    assert "--pythonpath" in text and "Regenerate: `pvcosim strategies" in text

    # From Python, the class object as a notebook imports it: the same runs, found done.
    vp = _user_class(folder, monkeypatch)
    capsys.readouterr()
    study = pvcosim.run_strategies(
        out, strategies=["priority", ("vp", vp, {"gain_c_per_pu": 80})], cases=["case4"],
        seeds=3, days=DAYS,
        houses=4, minutes=5, overrides=SHORT_OVERRIDES, peak_share=None, jobs=2,
        router=router_endpoint, figures=False,
    )  # fmt: skip
    assert "12 runs (12 already done)" in capsys.readouterr().out
    assert set(study.runs["strategy"]) == {"priority", "vp"} and len(study.runs) == 12
    regenerate = next(line for line in text.splitlines() if line.startswith("Regenerate:"))
    assert study.markdown.read_text() == text.replace(regenerate + "\n\n", "")


def test_a_users_strategy_runs_in_the_cases_from_python_and_the_cli(
    folder, tmp_path, router_endpoint, monkeypatch, capsys
):
    """Cases 1 and 4 on Case 4's evening, the user's class in Case 4's controller; the
    comparison counts the paper's effects for it over the 6 (day, seed) pairs."""
    vp = _user_class(folder, monkeypatch)
    out = tmp_path / "cases"
    study = pvcosim.run_cases(
        out, cases=["case1", "case4"], seeds=3, days=DAYS, strategies=[vp], houses=4,
        minutes=5, overrides={**SHORT_OVERRIDES, "run.start_minute": 1080}, peak_share=None,
        jobs=2, router=router_endpoint, figures=False,
    )  # fmt: skip
    runs = study.runs
    assert len(runs) == 12 and runs["error"].isna().all(), runs
    assert sorted(runs.loc[runs["case"] == "case4", "strategy"].unique()) == ["VoltProp"]
    assert all(
        Path(out / d).name == "case4-VoltProp" for d in runs.loc[runs.case == "case4", "dir"]
    )
    text = study.markdown.read_text()
    assert "- `VoltProp`: `volt_prop:VoltProp`" in text
    assert "| Case 4 raises the lowest bus-33 voltage above Case 1's" in text
    assert " of 6 |" in text  # the effect counted over 3 seeds x 2 days

    # The command line, the class by name through --pythonpath: every run found done.
    monkeypatch.delitem(sys.modules, "volt_prop")
    res = cli("cases", "--out", out, "--cases", "case1,case4", "--houses", "4", "--minutes", "5",
              "--set", "run.warmup_min=0", "--set", "houses.prewarm_days=0", "--set",
              "run.start_minute=1080", "--peak-share", "0",
              "--seeds", "3", "--days", ",".join(DAYS), "--strategies", "volt_prop:VoltProp",
              "--pythonpath", folder, "--jobs", "2", "--router", router_endpoint,
              "--no-figures")  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert "12 runs (12 already done)" in res.stdout
    assert not (out / "figures").exists() and not (out / "compare").exists()


def test_strategies_of_a_study_are_checked_all_at_once(folder, monkeypatch):
    with pytest.raises(ValueError) as exc:
        parse_variants("priority,priority,bad label=x:Y", ["nope.gain=1", "priority"])
    text = str(exc.value)
    assert "strategy label 'priority' is given twice" in text
    assert "strategy label 'bad label': letters, digits" in text
    assert "--option 'nope.gain=1': expected LABEL.KEY=VALUE" in text
    assert "--option 'priority': expected LABEL.KEY=VALUE" in text
    with pytest.raises(StrategyError) as exc:
        as_variants(["priority", "priority", 3])
    assert "3: a strategy is a name" in str(exc.value) and "given twice" in str(exc.value)

    class InAFunction:
        pass

    with pytest.raises(StrategyError, match="defined inside a function"):
        class_spec(InAFunction)
    vp = _user_class(folder, monkeypatch)
    assert class_spec(vp) == ("volt_prop:VoltProp", (str(folder.resolve()),))
    from pvcosim.control.strategies import BUILT_IN

    assert class_spec(BUILT_IN["local_droop"]) == ("local_droop", ())


def test_the_import_check_names_the_folder_this_python_finds_a_module_in(folder, monkeypatch):
    """A module found only through this process's own sys.path: the message says which folder
    to give as pythonpath; given it, the check passes."""
    from pvcosim.control.strategies import check

    _user_class(folder, monkeypatch)
    problems = check("volt_prop:VoltProp", {})
    assert len(problems) == 1 and f"this Python finds it in {folder}" in problems[0], problems
    assert check("volt_prop:VoltProp", {"gain_c_per_pu": 2}, pythonpath=[str(folder)]) == []
