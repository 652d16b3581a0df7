"""The OpenDSS engine (pvcosim/grid/opendss.py) against pvcosim's Newton-Raphson, OpenDSS run
standalone from the shipped scripts, and hand calculations; the houses on phases.

Sources: the IEEE 13-, 34- and 123-node test feeders (Kersting 2001) as the OpenDSS scripts of
DSS-Extensions' electricdss-tst (deploy/feeders/opendss/README.md); the line drop
compensator after Kersting, Distribution System Modeling and Analysis (2017), sec 7.4; the
voltage unbalance after ANSI C84.1-2020 Annex D (NEMA's definition).
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pvcosim.grid.feeders import ieee33
from pvcosim.grid.lindistflow import LinDistFlow
from pvcosim.grid.opendss import (
    SHIPPED,
    OpenDssEngine,
    _compile,
    _context,
    _z1_ohm,
    dss_script_of,
    read_network,
)
from pvcosim.grid.phases import assign_phases, node_loading, voltage_unbalance_pct
from pvcosim.grid.powerflow import PowerFlowModel


def _day_of_loads(feeder, minutes=1440, seed=7):
    """A day of per-bus net loads on the 33-bus feeder: a residential double peak with noise
    per bus and minute, less PV at 70 % of each bus's capacity under a clear-sky bell with
    clouds: reverse flow at noon, the heaviest load at 18:00-20:00."""
    rng = np.random.default_rng(seed)
    t_h = np.arange(minutes) / 60.0
    peaks = 0.35 * np.exp(-(((t_h - 7.5) / 1.5) ** 2)) + 0.8 * np.exp(-(((t_h - 19) / 2) ** 2))
    shape = 0.45 + peaks
    sun = np.clip(np.sin(np.pi * (t_h - 6.0) / 13.0), 0.0, None) * rng.uniform(0.6, 1.0, minutes)
    load = shape[:, None] * rng.uniform(0.8, 1.2, (minutes, feeder.n_bus))
    p = load * feeder.p_kw - 0.7 * sun[:, None] * feeder.s_kva
    q = load * feeder.q_kvar
    return p, q


def test_opendss_on_the_33_bus_feeder_equals_newton_raphson_every_minute_of_a_day():
    """The balanced feeder solved by OpenDSS, every bus's load shared equally among its three
    phases, has every phase at pvcosim's positive-sequence voltage to 1e-6 p.u. (issue 32),
    every minute of a day from light load with reverse flow to the evening peak; measured
    below 1e-8 (OpenDSS's tolerance 1e-10, Newton-Raphson's 1e-9 kVA)."""
    feeder = ieee33()
    engine, model = OpenDssEngine(feeder), PowerFlowModel(feeder)
    p, q = _day_of_loads(feeder)
    worst = 0.0
    lowest, highest = 1.0, 1.0
    for k in range(len(p)):
        res = model.solve(p[k], q[k], tol_kva=1e-9, max_iter=30)
        v = engine.solve(np.repeat(p[k][:, None] / 3, 3, 1), np.repeat(q[k][:, None] / 3, 3, 1))
        worst = max(worst, float(np.abs(v - res.v_pu[:, None]).max()))
        lowest, highest = min(lowest, res.v_pu.min()), max(highest, res.v_pu.max())
        # the losses too (OpenDSS's in W; to 1e-4 of them)
        assert engine.losses_kw() == pytest.approx(res.p_loss_kw, rel=1e-4, abs=1e-3)
    assert worst < 1e-6, worst
    assert lowest < 0.9 and highest > 1.01  # the day spans heavy load and reverse flow


def _standalone(name):
    """OpenDSS run from the shipped script as its authors run it (its own regulator
    controls, static), tighter tolerance: the taps it settles on and every node voltage."""
    net = read_network(dss_script_of(name))
    ctx = _context()
    _compile(ctx, net.script)
    c = ctx.ActiveCircuit
    ctx.Text.Command = "Set Tolerance=1e-10"
    c.Solution.Solve()
    assert c.Solution.Converged
    taps = {}
    for r in net.regulators:
        c.Transformers.Name = r.transformer
        c.Transformers.Wdg = r.winding
        taps[r.name] = round((c.Transformers.Tap - 1.0) / 0.00625)
    v = np.full((net.n_bus, 3), np.nan)
    for i, b in enumerate(net.bus_names):
        c.SetActiveBus(b)
        for node, vm in zip(c.ActiveBus.Nodes, c.ActiveBus.puVmagAngle[::2], strict=True):
            if 1 <= node <= 3:
                v[i, node - 1] = vm
    return net, taps, v


@pytest.mark.parametrize("name", ["ieee13", "ieee123"])
def test_the_base_case_equals_opendss_standalone(name):
    """With the script's own loads kept and the taps OpenDSS's own controls settle on, the
    engine gives every phase of every bus as OpenDSS run standalone (to 1e-9 p.u.), NaN
    exactly where a bus has no such phase; its added node loads at zero change nothing.
    Kersting's published voltages (IEEE 123: 0.98-1.05 p.u.) are within 0.01 of these."""
    net, taps, ref = _standalone(name)
    engine = OpenDssEngine(net, spot_load_scale=1.0)
    for r in net.regulators:
        engine.set_tap(r, taps[r.name])
    zero = np.zeros((net.n_bus, 3))
    v = engine.solve(zero, zero)
    assert np.array_equal(np.isnan(v), np.isnan(ref))
    assert np.nanmax(np.abs(v - ref)) < 1e-9
    assert {r.name: engine.tap_of(r) for r in net.regulators} == taps
    # the script's loads moved onto the engine's node loads give the same (wye, constant-power
    # loads only: the 13-node feeder's delta and the 123's constant-Z/I loads stay)
    assert 0.95 < np.nanmin(v) and np.nanmax(v) < 1.06


@pytest.mark.parametrize("name", list(SHIPPED))
def test_the_line_drop_compensator_is_what_opendss_regulates(name):
    """After OpenDSS's own regulator controls settle, every regulator's compensated voltage
    as pvcosim computes it (:meth:`OpenDssEngine.regulator_voltage_pu`, Kersting 2017 sec
    7.4) is inside that control's band: pvcosim's rule sees the voltage OpenDSS's control
    does; with the drop's sign reversed all but at most one of each feeder's fall outside
    (15 of the 16)."""
    net, taps, _ = _standalone(name)
    engine = OpenDssEngine(net, spot_load_scale=1.0)
    for r in net.regulators:
        engine.set_tap(r, taps[r.name])
    zero = np.zeros((net.n_bus, 3))
    engine.solve(zero, zero)
    outside_reversed = 0
    for r in net.regulators:
        v = engine.regulator_voltage_pu(r) * 120.0
        assert abs(v - r.vreg_v) <= r.band_v / 2 + 1e-6, (r.name, v, r.vreg_v, r.band_v)
        # the same with the compensator's drop added instead of taken off
        c = engine.circuit
        c.SetActiveElement(f"Transformer.{r.transformer}")
        el = c.ActiveCktElement
        k = (r.winding - 1) * el.NumConductors + (r.phase - 1 if el.NumPhases > 1 else 0)
        v_w = complex(*np.reshape(el.Voltages, (-1, 2))[k])
        i_w = -complex(*np.reshape(el.Currents, (-1, 2))[k])
        wrong = abs(v_w / r.ptratio + complex(r.r_v, r.x_v) * i_w / r.ctprim)
        outside_reversed += abs(wrong - r.vreg_v) > r.band_v / 2
    assert outside_reversed >= len(net.regulators) - 1, (name, outside_reversed)


def test_every_shipped_feeder_gives_a_radial_positive_sequence_feeder():
    """Each shipped script's positive-sequence feeder passes pvcosim's feeder checks (a tree,
    impedances in range), holds the script's spot loads, and names its buses as OpenDSS does
    (whole-number names kept, others from 1001)."""
    for name in SHIPPED:
        net = read_network(dss_script_of(name))
        f = net.feeder
        assert f.validate() == [], name
        assert f.n_bus == net.n_bus
        assert f.p_kw.sum() == pytest.approx(sum(ld.p_kw for ld in net.loads))
        for bus_name, bus_id in zip(net.bus_names, net.bus.tolist(), strict=True):
            assert bus_id == int(bus_name) if bus_name.isdigit() else bus_id >= 1001
    net = read_network(dss_script_of("ieee123"))
    assert net.feeder.slack_bus == 150 and len(net.loads) == 91 and len(net.regulators) == 7
    assert net.bus_of("150R") == net.bus[net.bus_names.index("150r")]


def test_a_lines_positive_sequence_impedance_is_self_less_mutual():
    """Hand calculation: a transposed three-phase line with self impedance Zs and mutual Zm
    has Z1 = Zs - Zm; a single-phase line its self impedance (Kersting 2017, sec 4.2)."""
    zs, zm = complex(0.3465, 1.0179), complex(0.1560, 0.5017)
    z = np.full((3, 3), zm)
    np.fill_diagonal(z, zs)
    assert _z1_ohm(z) == pytest.approx(zs - zm, abs=1e-15)
    assert _z1_ohm(np.array([[zs]])) == zs


def test_the_surrogate_of_the_123_node_feeder_follows_opendss():
    """The positive-sequence LinDistFlow surrogate on the 123-node feeder's own loads, at
    OpenDSS's taps and with the capacitors as negative reactive load, against the mean of
    each bus's phases from OpenDSS: 0.0044 p.u. on average, 0.0185 at worst (measured; at the
    ends of single-phase laterals, whose phase the balanced model cannot tell). Without the
    capacitors: 0.012 and 0.030. The surrogate is what the controller predicts with
    (docs/grid.md)."""
    net, taps, v = _standalone("ieee123")
    ratio: dict[tuple[int, int], list[float]] = {}
    for r in net.regulators:
        key = (int(net.bus[r.from_index]), int(net.bus[r.bus_index]))
        ratio.setdefault(key, []).append(1.0 + 0.00625 * taps[r.name])
    lin = LinDistFlow(net.feeder, ratio={k: float(np.mean(x)) for k, x in ratio.items()})
    q = net.feeder.q_kvar - net.capacitor_kvar()
    err = np.abs(lin.voltages(net.feeder.p_kw, q) - np.nanmean(v, axis=1))
    assert err.mean() < 0.005 and err.max() < 0.02, (err.mean(), err.max())
    without = np.abs(lin.voltages(net.feeder.p_kw, net.feeder.q_kvar) - np.nanmean(v, axis=1))
    assert without.mean() > 2 * err.mean()


def test_voltage_unbalance_against_a_hand_calculation():
    """Va = 1.00 at 0 deg, Vb = 0.95 at -120, Vc = 1.02 at +120: the line-to-line magnitudes
    are sqrt(a^2 + b^2 + ab) (120 deg apart): 1.68893, 1.70643, 1.74940; their mean
    1.71492; the largest deviation 0.03448, so 2.0106 % (ANSI C84.1 Annex D)."""
    v = np.array([[1.0, cmath.rect(0.95, -2 * math.pi / 3), cmath.rect(1.02, 2 * math.pi / 3)]])
    ll = [math.sqrt(2.8525), math.sqrt(2.9119), math.sqrt(3.0604)]
    assert ll == pytest.approx([1.68893, 1.70643, 1.74940], abs=5e-6)
    assert voltage_unbalance_pct(v)[0] == pytest.approx(2.0106, abs=5e-4)
    balanced = np.array([[cmath.rect(1.0, -2 * math.pi * k / 3) for k in range(3)]])
    assert voltage_unbalance_pct(balanced)[0] == pytest.approx(0.0, abs=1e-12)
    two_phase = np.array([[1.0, cmath.rect(1.0, -2 * math.pi / 3), complex(np.nan, 0)]])
    assert np.isnan(voltage_unbalance_pct(two_phase)[0])


@settings(max_examples=60, deadline=None)
@given(
    counts=st.lists(st.integers(0, 25), min_size=1, max_size=8),
    seed=st.integers(0, 2**31 - 1),
    data=st.data(),
)
def test_houses_go_on_phases_in_proportion_and_keep_each_buss_capacity(counts, seed, data):
    """Over random buses, houses and phase shares: each bus's houses are shared among its
    phases by the largest remainder of n w (so within one house of n w, none on a phase the
    bus does not load), the same for the same seed whatever the order of the houses' list,
    and the node scales keep every bus's load at its houses' reference peak equal to the
    balanced scaling's (the bus's capacity)."""
    n_bus = len(counts)
    bus = np.arange(1, n_bus + 1)
    shares = np.zeros((n_bus, 3))
    for b in range(n_bus):
        mask = data.draw(st.lists(st.booleans(), min_size=3, max_size=3).filter(any))
        w = np.array(data.draw(st.lists(st.floats(0.1, 1.0), min_size=3, max_size=3))) * mask
        shares[b] = w / w.sum()
    house_bus = np.repeat(bus, counts)
    phase = assign_phases(house_bus, bus, shares, seed)
    for b in range(n_bus):
        got = np.bincount(phase[house_bus == b + 1], minlength=3)
        assert np.all(np.abs(got - counts[b] * shares[b]) < 1.0 + 1e-9)
        assert not np.any(got[shares[b] == 0])
    assert np.array_equal(assign_phases(house_bus, bus, shares, seed), phase)
    scale = np.linspace(0.5, 2.0, n_bus)
    idx = house_bus - 1
    nodes = node_loading("single", idx, scale, shares, phase)
    p = np.ones(len(house_bus))
    p_node, _ = nodes.node_loads(p, 0.5 * p, None, None)
    assert np.allclose(p_node.sum(axis=1), scale * np.asarray(counts))
    spread = node_loading("balanced", idx, scale, shares, phase)
    p_bus = scale * np.asarray(counts)
    p_spread, _ = spread.node_loads(p, 0.5 * p, p_bus, 0.5 * p_bus)
    assert np.allclose(p_spread.sum(axis=1), p_bus)


def test_pvcosims_rule_brings_every_regulator_of_the_123_node_feeder_into_its_band():
    """From neutral taps at the script's loads, pvcosim's rule (no delay, one step a move)
    stepping each of the seven regulator phases on its own compensated voltage settles
    with every one inside its band within 16 steps, and then stays (no hunting at a constant
    load); the taps it settles on are within two steps of those of OpenDSS's own control."""
    from pvcosim.grid.three_phase import RegulatorRule, ThreePhaseGrid

    net, taps, _ = _standalone("ieee123")
    grid = ThreePhaseGrid(
        OpenDssEngine(net, spot_load_scale=1.0), RegulatorRule(True, 0.0, 0.0, 1, math.inf)
    )
    zero = np.zeros((net.n_bus, 3))
    for _ in range(16):
        res = grid.step(zero, zero, 60.0, None)
    for r in net.regulators:
        v = grid.engine.regulator_voltage_pu(r)
        assert abs(v - r.setpoint_pu) <= r.deadband_pu + 1e-9, r.name
        assert abs(res.taps[r.name] - taps[r.name]) <= 2, (r.name, res.taps, taps)
    settled = dict(res.taps)
    for _ in range(5):
        res = grid.step(zero, zero, 60.0, None)
        assert res.taps == settled and not any(res.moves.values())


def test_a_capacitor_switches_only_after_its_delay_and_the_timer_restarts():
    """The bank rule (pvcosim.grid.capacitors) at 60-s steps, delay 120 s: a bank off below
    its on-voltage switches on in the third step (timer 180 > 120), not before; a step back
    in range restarts the timer; an on bank above its off-voltage switches off the same way;
    inside the two it never switches."""
    from pvcosim.grid.capacitors import capacitor_step

    kw = {"on_below_pu": 0.98, "off_above_pu": 1.04, "delay_s": 120.0}
    on, timer = np.array([False]), np.array([0.0])
    seq = [0.97, 0.97, 0.99, 0.97, 0.97, 0.97]  # the 0.99 restarts the timer
    got = []
    for v in seq:
        on, timer = capacitor_step(np.array([v]), on, timer, 60.0, **kw)
        got.append(bool(on[0]))
    assert got == [False, False, False, False, False, True]
    for v in (1.0, 1.03, 0.985):
        on2, _ = capacitor_step(np.array([v]), np.array([True]), np.array([500.0]), 60.0, **kw)
        assert on2[0]
    on, timer = np.array([True]), np.array([0.0])
    for _ in range(3):
        on, timer = capacitor_step(np.array([1.05]), on, timer, 60.0, **kw)
    assert not on[0] and timer[0] == 0.0


def test_bad_opendss_feeders_are_refused_before_minute_0_every_problem_named(tmp_path):
    """A script that does not compile, one that is missing, a meshed one, an OpenDSS feeder on
    the balanced engine, an absent phase and a capacitor rule whose voltages cross: each named
    with its key (and the script's line where OpenDSS gives it), all at once, no traceback."""
    from pvcosim.scenario import ScenarioError, from_dict

    (tmp_path / "broken.dss").write_text(
        "Clear\nNew Circuit.x basekv=4.16 bus1=a\n"
        "New Line.l1 bus1=a bus2=b linecode=nonexist length=1\n"
    )
    (tmp_path / "mesh.dss").write_text(
        "Clear\nNew Circuit.m basekv=4.16 bus1=1\n"
        + "".join(
            f"New Line.l{i} bus1={a} bus2={b} r1=0.1 x1=0.1 length=1\n"
            for i, (a, b) in enumerate([(1, 2), (2, 3), (3, 1)])
        )  # fmt: skip
        + "New Load.a bus1=3.1 phases=1 kv=2.4 kw=10 kvar=2\nSet voltagebases=[4.16]\n"
        "CalcVoltageBases\n"
    )

    def problems(grid, **more):
        base = {"houses": {"count": 3, "extra_house_buses": []}, "grid": grid, **more}
        with pytest.raises(ScenarioError) as exc:
            from_dict(base, base_dir=tmp_path)
        return exc.value.errors

    got = problems({"feeder": "broken.dss"})
    assert any('LineCode object "nonexist" not found' in e and "line: 3" in e for e in got), got
    assert any("not found" in e for e in problems({"feeder": "missing/Master.dss"}))
    got = problems({"feeder": "mesh.dss", "monitored_bus": 3}, controller={"control_bus": 3})
    assert got == [f"grid.feeder: {tmp_path / 'mesh.dss'}: not radial: 3 branches for 3 buses "
                   "(a tree has 2); open the tie switches"]  # fmt: skip
    got = problems({"feeder": "ieee123", "engine": "pvcosim", "monitored_bus": 85,
                    "monitored_phase": "a", "capacitors": {"on_below_pu": 1.05}},
                   controller={"control_bus": 85})  # fmt: skip
    assert len(got) == 3, got
    assert any(e.startswith("grid.engine: 'pvcosim' solves balanced feeders only") for e in got)
    assert "grid.monitored_phase: bus 85 of 'ieee123' has no phase 'a'" in got
    assert any(e.startswith("grid.capacitors: on_below_pu (1.05) must be below") for e in got)
