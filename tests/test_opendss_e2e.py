"""Runs on the OpenDSS engine through the bus: the grid service, topics and tables the same as
on pvcosim's Newton-Raphson, with the phases added (docs/grid.md, "Three-phase feeders")."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "deploy" / "scenarios"


def _run(scenario: Path, out: Path, router: str, *extra: str) -> Path:
    cmd = [sys.executable, "-m", "pvcosim", "run", str(scenario), "--out", str(out),
           "--router", router, "--quiet", *extra]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return out


def test_case1_on_opendss_gives_the_tables_of_newton_raphson(tmp_path, router_endpoint):
    """Case 1, 100 houses, 10:00-10:40 without warm-up, on both engines: every bus voltage
    and every phase's to 1e-7 p.u. (measured 1.5e-9), the same loads and PV, the phases equal
    on the balanced feeder, no unbalance, and the same control voltage."""
    short = ("--minutes", "40", "--set", "run.start_minute=600", "--set", "run.warmup_min=0")
    nr = _run(SCENARIOS / "case1.toml", tmp_path / "nr", router_endpoint, *short)
    dss = _run(SCENARIOS / "case1.toml", tmp_path / "dss", router_endpoint, *short,
               "--set", 'grid.engine="opendss"')  # fmt: skip
    a, b = pd.read_parquet(nr / "bus.parquet"), pd.read_parquet(dss / "bus.parquet")
    assert len(a) == len(b) == 40 * 33
    for col in ("v_pu", "v_a_pu", "v_b_pu", "v_c_pu"):
        assert np.abs(a[col] - b[col]).max() < 1e-7, col
    for col in ("p_load_kw", "q_load_kvar", "p_pv_kw"):
        assert np.abs(a[col] - b[col]).max() < 1e-9, col
    assert np.abs(b.v_a_pu - b.v_b_pu).max() < 1e-9 and np.abs(b.v_a_pu - b.v_c_pu).max() < 1e-9
    assert np.abs(b.unbalance_pct).max() < 1e-6
    sa, sb = pd.read_parquet(nr / "system.parquet"), pd.read_parquet(dss / "system.parquet")
    assert np.abs(sa.v_control_pu - sb.v_control_pu).max() < 1e-7


def test_the_123_node_feeder_runs_with_phases_taps_banks_and_the_controller(
    tmp_path, router_endpoint, monkeypatch
):
    """The shipped IEEE 123-node scenario, 200 houses for an hour, with Case 3's controller
    (flexibility first) and the capacitor rule: every bus's phase columns are NaN exactly
    where OpenDSS has no such phase, the unbalance is given on the three-phase buses only, the
    control voltage is the monitored phase (c) of the monitored bus (85), every regulator has
    its tap column and their moves sum to tap_moves, metrics.json has the phases' metrics,
    and the report's Fig. 8 draws the monitored bus's phase and every regulator."""
    import json

    from pvcosim.grid.opendss import dss_script_of, read_network

    out = _run(SCENARIOS / "ieee123.toml", tmp_path / "r", router_endpoint, "--houses", "200",
               "--minutes", "60", "--set", "run.start_minute=660", "--set", "run.warmup_min=0",
               "--set", 'controller.mode="voltage_support"',
               "--set", 'grid.svr.coordination="flexibility_first"',
               "--set", 'grid.capacitors.control="voltage"', "--pools", "1")  # fmt: skip
    net = read_network(dss_script_of("ieee123"))
    bus = pd.read_parquet(out / "bus.parquet")
    first = bus[bus.minute == bus.minute.min()].set_index("bus").loc[net.bus]
    for i, col in enumerate(("v_a_pu", "v_b_pu", "v_c_pu")):
        assert np.array_equal(np.isfinite(first[col].to_numpy()), net.phases[:, i]), col
    assert np.array_equal(np.isfinite(first.unbalance_pct.to_numpy()), net.phases.all(axis=1))
    assert np.allclose(first.v_pu, np.nanmean(first[["v_a_pu", "v_b_pu", "v_c_pu"]], axis=1))
    system = pd.read_parquet(out / "system.parquet")
    v85c = bus[bus.bus == 85].set_index("minute").v_c_pu
    assert np.allclose(system.set_index("minute").v_control_pu, v85c, atol=0, rtol=0)
    taps = system[[f"tap_{r.name}" for r in net.regulators]]
    moved = taps.diff().abs().sum(axis=1).iloc[1:]
    assert np.array_equal(moved.to_numpy(), system.tap_moves.iloc[1:].to_numpy())
    assert {f"cap_{c.name}" for c in net.capacitors} <= set(system.columns)
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["tap_operations_by_regulator"]) == {r.name for r in net.regulators}
    assert metrics["ansi_excursion_bus85_c_pu_min"] is not None
    assert metrics["ansi_excursion_bus85_a_pu_min"] is None  # bus 85 has phase c only
    assert metrics["unbalance_max_pct"] == pytest.approx(bus.unbalance_pct.max())
    # the report draws the feeder's phases and its regulators, not the paper's buses 6 and 33
    import pvcosim.report.day as day

    labels: dict[str, list[str]] = {}
    real = day.save_figure

    def spy(fig, path, formats=("png",), note=None):
        legends = list(fig.legends) + [a.get_legend() for a in fig.axes if a.get_legend()]
        labels[Path(path).stem] = [t.get_text() for lg in legends for t in lg.get_texts()]
        return real(fig, path, formats, note)

    monkeypatch.setattr(day, "save_figure", spy)
    day.make_report(out)
    drawn = labels["fig08_voltage"]
    assert "bus 85, phase c" in drawn and "bus 85, phase a" not in drawn
    assert {r.name for r in net.regulators} <= set(drawn) and "bus 33" not in drawn
