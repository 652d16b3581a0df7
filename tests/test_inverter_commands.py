"""A strategy's commands to the PV inverters (Commands.pv_curtailment, Commands.volt_var;
controller.inverter_commands): checked before use, carried on data/inverters, applied by the
PV from the next step and kept until changed (docs/controllers.md)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd

from pvcosim.control.enforce import inverter_commands
from pvcosim.control.strategy_api import Commands
from pvcosim.weather.inverter import InverterSettings, commanded_settings, volt_var_q_frac

ROOT = Path(__file__).resolve().parents[1]

STRATEGY = textwrap.dedent(
    '''
    """From 10:10 on, cap the PV of buses 18-33 at 30 % of its rating and give every inverter
    a steeper volt-var curve; at 10:20 lift the cap of bus 33 alone."""
    from pvcosim.control.strategy_api import Commands, Strategy

    CURVE = ([0.95, 0.99, 1.0, 1.01], [0.3, 0.0, 0.0, -0.3])


    class CapPV(Strategy):
        def step(self, obs):
            minute = obs.minute
            if minute == 609:  # after 10:09: from 10:10
                s = self.control_setup
                cap = [0.3 if b >= 18 else float("nan") for b in s.bus]
                return Commands(pv_curtailment=cap, volt_var=CURVE)
            if minute == 619:
                cap = [1.0 if b == 33 else float("nan") for b in self.control_setup.bus]
                return Commands(pv_curtailment=cap)
            return Commands()
    '''
)


def test_inverter_commands_are_checked_every_problem_named():
    n = 4
    assert inverter_commands(Commands(), n, allowed=False) == (None, [])
    _, problems = inverter_commands(Commands(pv_curtailment=0.5), n, allowed=False)
    assert problems and "controller.inverter_commands = true" in problems[0]
    got, problems = inverter_commands(Commands(pv_curtailment=[0.5, np.nan, 0, 1]), n, True)
    assert problems == [] and np.array_equal(got["p_cap_pu"], [0.5, np.nan, 0, 1], equal_nan=True)
    assert got["volt_var_v_pu"] is None
    _, problems = inverter_commands(Commands(pv_curtailment=[0.5, 1.2, 0, 1]), n, True)
    assert problems == ["pv_curtailment: every share must be in [0, 1] (NaN: unchanged)"]
    _, problems = inverter_commands(Commands(pv_curtailment=[0.5, 0.5]), n, True)
    assert "one per bus (4)" in problems[0]
    bad = Commands(pv_curtailment="x", volt_var=([1.0, 0.9], [0.1, 0.2]))
    _, problems = inverter_commands(bad, n, True)
    assert len(problems) == 2 and "volt_var: the voltages must not decrease" in problems[1]
    got, problems = inverter_commands(
        Commands(volt_var=(np.array([0.9, 1.1]), [0.2, -0.2])), n, True
    )
    assert problems == [] and got["volt_var_v_pu"] == [0.9, 1.1]


def test_a_command_changes_only_what_it_names_and_stays():
    s = InverterSettings(mode="volt_var")
    msg = {"p_cap_pu": np.array([0.3, np.nan, np.nan]), "volt_var_v_pu": None, "volt_var_q": None}
    s1 = commanded_settings(s, msg)
    assert np.array_equal(s1.curtailment, [0.3, 1.0, 1.0]) and s1.volt_var_q == s.volt_var_q
    msg2 = {"p_cap_pu": np.array([np.nan, 0.5, np.nan]), "volt_var_v_pu": [0.9, 1.1],
            "volt_var_q": [0.2, -0.2]}  # fmt: skip
    s2 = commanded_settings(s1, msg2)
    assert np.array_equal(s2.curtailment, [0.3, 0.5, 1.0])
    assert s2.volt_var_v_pu == (0.9, 1.1) and s2.volt_var_q == (0.2, -0.2)


def test_a_strategy_caps_the_pv_and_changes_the_curve_from_the_next_step(tmp_path, router_endpoint):
    """Case 1's morning with volt-var PV and a user strategy that commands the inverters at
    10:09 and 10:19: from 10:10 the PV of buses 18-33 is at most 30 % of its nameplate and
    every bus's reactive power follows the strategy's curve at the step before's voltage;
    buses 2-17 keep their output; from 10:20 bus 33's cap is lifted, the others' kept."""
    folder = tmp_path / "mine"
    folder.mkdir()
    (folder / "cap_pv.py").write_text(STRATEGY)
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "pvcosim", "run", str(ROOT / "deploy/scenarios/case1.toml"),
           "--out", str(out), "--router", router_endpoint, "--quiet", "--minutes", "30",
           "--set", "run.start_minute=600", "--set", "run.warmup_min=0",
           "--set", 'controller.mode="voltage_support"',
           "--set", 'controller.strategy="cap_pv:CapPV"',
           "--set", "controller.inverter_commands=true", "--set", 'pv.inverter.mode="volt_var"',
           "--set", "pv.inverter.volt_var_response_s=0", "--pythonpath", str(folder)]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    bus = pd.read_parquet(out / "bus.parquet")
    plan = json.loads((out / "plan.json").read_text())
    from pvcosim.plan import feeder_of

    feeder = feeder_of(plan["scenario"])
    nameplate = dict(zip(feeder.bus.tolist(), (0.7 * feeder.s_kva).tolist(), strict=True))
    capped = bus[(bus.minute >= 610) & (bus.bus >= 18) & ~((bus.minute >= 620) & (bus.bus == 33))]
    assert (capped.p_pv_kw <= 0.3 * capped.bus.map(nameplate) + 1e-9).all()
    assert (capped.p_pv_kw > 0).all()
    free = bus[(bus.minute >= 620) & (bus.bus == 33)]
    assert (free.p_pv_kw > 0.3 * nameplate[33]).any()
    before = bus[(bus.minute < 610) & (bus.bus >= 18)]
    assert (before.p_pv_kw > 0.3 * before.bus.map(nameplate)).any()
    # the strategy's curve from 10:10, on the voltages of the step before (kVA = nameplate)
    v = bus.pivot(index="minute", columns="bus", values="v_pu")
    q = bus.pivot(index="minute", columns="bus", values="q_pv_kvar")
    p = bus.pivot(index="minute", columns="bus", values="p_pv_kw")
    rated = np.array([nameplate[b] for b in q.columns])
    for m in range(611, 630):
        want = volt_var_q_frac(v.loc[m - 1].to_numpy(), [0.95, 0.99, 1.0, 1.01],
                               [0.3, 0.0, 0.0, -0.3]) * rated  # fmt: skip
        # the kVA limit cuts P (reactive priority), never Q, with a 30 % cap
        s = np.hypot(p.loc[m].to_numpy(), want)
        ok = s <= rated + 1e-6
        assert ok.sum() >= 16, m  # most buses: Q is the curve's
        assert np.allclose(q.loc[m].to_numpy()[ok], want[ok], atol=1e-9), m
