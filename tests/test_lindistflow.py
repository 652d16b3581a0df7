"""LinDistFlow (Baran & Wu's loss-free linearised DistFlow) against the Newton-Raphson solver.

The NR solver itself is validated against Baran & Wu and pandapower in test_powerflow.py; here
it is the reference for the surrogate.

Tolerances and their reasoning
------------------------------
- Standard 33-bus case: LinDistFlow drops the branch losses (202.7 kW / 135.1 kvar, 5.5 % /
  5.9 % of the load), so every branch flow is underestimated and every voltage overestimated.
  Measured: +0.00284 p.u. at bus 18 (v_min 0.91593 vs 0.91309), mean 0.0019 p.u. Estimate:
  the losses add about 5.5 % to the flow of the branches, so roughly 5.5 % of the largest drop
  (0.087 p.u.), 0.0048 p.u.; less in fact, since the losses sit mostly on the upstream branches
  and the dropped |z|^2 I^2 term of the voltage equation offsets part. We assert < 0.004 p.u.
  (the measured value with margin; well inside a 0.01 p.u. accuracy target and small against
  the 0.05 p.u. voltage band) and that the error is positive at every bus (known direction).
- 69-bus: +0.00388 p.u. at bus 65; asserted < 0.005 p.u.
- Sensitivities: at no load the loss terms of DistFlow have zero derivative, so the surrogate's
  dV/dP equals the NR one exactly; central differences with +-1 kW have O(h^2) error, so
  rtol 1e-4 (measured 2e-8). At the standard load an extra kW also raises the losses
  upstream (marginal losses ~ twice the average loss fraction, 2 x 5.5 % = 11 %, more for
  loads at the feeder end), which the loss-free model omits: it underestimates |dV/dP| by
  9-17 % and |dV/dQ| by 12-21 % (measured, worst entry of a column); asserted < 25 %.
"""

from __future__ import annotations

import numpy as np
import pytest

from pvcosim.grid.feeders import Feeder, ieee33, ieee69, synthetic_radial
from pvcosim.grid.lindistflow import LinDistFlow, surrogate_error
from pvcosim.grid.powerflow import newton_raphson
from pvcosim.grid.svr import svr_ratio

TOL_KVA = 1e-7


@pytest.fixture(scope="module")
def f33() -> Feeder:
    return ieee33()


@pytest.fixture(scope="module")
def lin33(f33) -> LinDistFlow:
    return LinDistFlow(f33)


def _nr(f, p, q, **kw):
    return newton_raphson(f, p, q, tol_kva=TOL_KVA, **kw).raise_if_failed("test")


# ---------------------------------------------------------------------- structure
def test_common_path_matrix_by_hand(f33, lin33):
    r, x = lin33.common_path_matrices()
    i = f33.index_of
    # buses 18 and 33 share only branches 1-2, 2-3, 3-4, 4-5, 5-6
    common = f33.r_ohm[:5].sum()
    assert r[i(18), i(33)] == pytest.approx(common, abs=1e-12)
    assert r[i(18), i(18)] == pytest.approx(f33.r_ohm[:17].sum(), abs=1e-12)
    # bus 22 (lateral at 2) and bus 25 (lateral at 3) share only branch 1-2
    assert x[i(22), i(25)] == pytest.approx(f33.x_ohm[0], abs=1e-12)
    np.testing.assert_array_equal(r, r.T)
    assert np.all(r[i(1), :] == 0) and np.all(r[:, i(1)] == 0)
    assert lin33.depth[i(18)] == 17 and lin33.path.nnz == lin33.depth.sum()
    np.testing.assert_array_equal(lin33.gain, 1.0)


def test_voltages_equal_the_matrix_form(f33, lin33):
    r, x = lin33.common_path_matrices()
    u = 1.02**2 - 2 * (r @ f33.p_kw + x @ f33.q_kvar) / (1000 * f33.base_kv**2)
    np.testing.assert_allclose(lin33.squared_voltages(f33.p_kw, f33.q_kvar, 1.02), u, atol=1e-14)
    # batch evaluation: rows are cases
    p = np.vstack([f33.p_kw, 0.5 * f33.p_kw, -f33.p_kw])
    q = np.vstack([f33.q_kvar, 0.5 * f33.q_kvar, 0 * f33.q_kvar])
    v = lin33.voltages(p, q)
    assert v.shape == (3, 33)
    for k in range(3):
        np.testing.assert_allclose(v[k], lin33.voltages(p[k], q[k]), atol=1e-15)
    # linear in the loads: U(p1 + p2) - U0 = (U(p1) - U0) + (U(p2) - U0)
    u1 = lin33.squared_voltages(p[1], q[1]) - 1
    np.testing.assert_allclose(lin33.squared_voltages(2 * p[1], 2 * q[1]) - 1, 2 * u1, atol=1e-14)


def test_branch_flows_are_downstream_sums(f33, lin33):
    pf, qf = lin33.branch_flows(f33.p_kw, f33.q_kvar)
    assert pf[0] == pytest.approx(3715.0) and qf[0] == pytest.approx(2300.0)  # branch 1-2
    assert pf[f33.branch_index(17, 18)] == pytest.approx(90.0)


# ---------------------------------------------------------------------- against NR
def test_standard_33_bus_surrogate_error(f33, lin33):
    nr = _nr(f33, f33.p_kw, f33.q_kvar)
    v = lin33.voltages(f33.p_kw, f33.q_kvar)
    err = surrogate_error(nr.v_pu, v, f33.bus)
    # measured: max 0.002844 p.u. at bus 18, mean 0.00192 p.u.
    assert err["max_abs_pu"] < 0.004
    assert 0.0025 < err["max_abs_pu"]  # the error is real, not an accident of the test
    assert err["worst_bus"] == 18
    assert err["mean_abs_pu"] < 0.0025
    # known direction: no losses -> smaller flows -> every voltage overestimated
    assert np.all(v[1:] > nr.v_pu[1:])
    assert err["v_min_lin_pu"] - err["v_min_nr_pu"] == pytest.approx(0.00284, abs=5e-5)
    assert int(f33.bus[np.argmin(v)]) == 18  # the weakest bus is still found


def test_standard_69_bus_surrogate_error():
    f = ieee69()
    nr = _nr(f, f.p_kw, f.q_kvar)
    err = surrogate_error(nr.v_pu, LinDistFlow(f).voltages(f.p_kw, f.q_kvar), f.bus)
    # measured: 0.003877 p.u. at bus 65 (v_min 0.91306 vs 0.90919)
    assert err["max_abs_pu"] < 0.005 and err["worst_bus"] == 65
    assert err["max_signed_pu"] > 0


def test_no_load_is_exact(f33, lin33):
    z = np.zeros(33)
    np.testing.assert_allclose(lin33.voltages(z, z, v0_pu=1.03), 1.03, atol=1e-15)


def test_reverse_flow(f33, lin33):
    """PV exceeding the load on most buses: voltage rise, substation exporting."""
    rng = np.random.default_rng(7)
    p = 0.3 * f33.p_kw - rng.uniform(0.5, 2.5, 33) * f33.s_kva
    p[0] = 0.0
    q = 0.3 * f33.q_kvar
    nr = _nr(f33, p, q)
    assert nr.p_slack_kw < -3000 and nr.v_pu.max() > 1.03
    v = lin33.voltages(p, q)
    err = surrogate_error(nr.v_pu, v, f33.bus)
    # losses reduce the export reaching the substation, so the loss-free model overstates
    # the reverse flow and the voltage rise: positive error again; measured 0.00325 p.u. (bus 17)
    assert err["max_abs_pu"] < 0.008
    assert np.all(v[1:] >= nr.v_pu[1:])
    assert int(f33.bus[np.argmax(v)]) == int(f33.bus[np.argmax(nr.v_pu)])


@pytest.mark.parametrize("tap", [-16, 8, 16])
def test_svr_ratio(f33, tap):
    a = svr_ratio(tap)
    lin = LinDistFlow(f33, {(5, 6): a})
    z = np.zeros(33)
    nl = _nr(f33, z, z, ratio={(5, 6): a})
    np.testing.assert_allclose(lin.voltages(z, z), nl.v_pu, atol=1e-12)  # exact at no load
    nr = _nr(f33, f33.p_kw, f33.q_kvar, ratio={(5, 6): a})
    err = surrogate_error(nr.v_pu, lin.voltages(f33.p_kw, f33.q_kvar), f33.bus)
    assert err["max_abs_pu"] < 0.004  # measured 0.0024 .. 0.0035
    r, x = lin.common_path_matrices()
    u = lin.gain - 2 * (r @ f33.p_kw + x @ f33.q_kvar) / (1000 * f33.base_kv**2)
    np.testing.assert_allclose(lin.squared_voltages(f33.p_kw, f33.q_kvar), u, atol=1e-14)


def test_svr_on_a_branch_oriented_upstream(f33):
    """Branch 5-6 stored as 6-5: the ratio then sits at the downstream (bus 6) end."""
    k = f33.branch_index(5, 6)
    fb, tb = f33.from_bus.copy(), f33.to_bus.copy()
    fb[k], tb[k] = 6, 5
    d = {name: getattr(f33, name) for name in Feeder.__dataclass_fields__}
    d.update(from_bus=fb, to_bus=tb)
    flipped = Feeder(**d)
    ratio = {(6, 5): 1.05}
    lin = LinDistFlow(flipped, ratio)
    z = np.zeros(33)
    np.testing.assert_allclose(lin.voltages(z, z), _nr(flipped, z, z, ratio=ratio).v_pu, atol=1e-12)
    nr = _nr(flipped, f33.p_kw, f33.q_kvar, ratio=ratio)
    assert surrogate_error(nr.v_pu, lin.voltages(f33.p_kw, f33.q_kvar))["max_abs_pu"] < 0.004
    assert lin.sensitivities()[0].shape == (33, 33)


# ---------------------------------------------------------------------- sensitivities
def _fd(f, p, q, bus_idx, h=1.0, which="p", **kw):
    dp = np.zeros(f.n_bus)
    dp[bus_idx] = h
    if which == "p":
        hi, lo = _nr(f, p + dp, q, **kw), _nr(f, p - dp, q, **kw)
    else:
        hi, lo = _nr(f, p, q + dp, **kw), _nr(f, p, q - dp, **kw)
    return (hi.v_pu - lo.v_pu) / (2 * h)


@pytest.mark.parametrize("ratio", [None, {(5, 6): svr_ratio(6)}])
def test_sensitivities_exact_at_no_load(f33, ratio):
    lin = LinDistFlow(f33, ratio)
    dv_dp, dv_dq = lin.sensitivities()
    z = np.zeros(33)
    kw = {} if ratio is None else {"ratio": ratio}
    for b in (18, 25, 33):
        i = f33.index_of(b)
        np.testing.assert_allclose(_fd(f33, z, z, i, **kw), dv_dp[:, i], rtol=1e-4, atol=1e-11)
        np.testing.assert_allclose(
            _fd(f33, z, z, i, which="q", **kw), dv_dq[:, i], rtol=1e-4, atol=1e-11
        )
    assert np.all(dv_dp <= 0) and np.all(dv_dq <= 0)  # load lowers every voltage
    assert np.all(dv_dp[0] == 0) and np.all(dv_dp[:, 0] == 0)  # slack


def test_sensitivities_at_the_standard_load(f33, lin33):
    nr = _nr(f33, f33.p_kw, f33.q_kvar)
    dv_dp, dv_dq = lin33.sensitivities(nr.v_pu)
    for b in (6, 18, 33):
        i = f33.index_of(b)
        fd_p = _fd(f33, f33.p_kw, f33.q_kvar, i)
        fd_q = _fd(f33, f33.p_kw, f33.q_kvar, i, which="q")
        # measured worst relative errors over the column (P, Q): bus 6 9.3 %, 12.2 %;
        # bus 18 16.5 %, 18.3 %; bus 33 14.4 %, 21.1 %; the surrogate underestimates
        assert np.max(np.abs(dv_dp[1:, i] / fd_p[1:] - 1)) < 0.25
        assert np.max(np.abs(dv_dq[1:, i] / fd_q[1:] - 1)) < 0.25
        assert np.all(np.abs(dv_dp[1:, i]) < np.abs(fd_p[1:]))
        # the voltage at the load bus itself (diagonal) is the best entry of the column
        assert abs(dv_dp[i, i] / fd_p[i] - 1) < 0.12
    # the no-load (flat) sensitivities: measured 20.3 % / 19.5 % (P / Q) at bus 18
    flat_p, flat_q = lin33.sensitivities()
    i = f33.index_of(18)
    assert np.max(np.abs(flat_p[1:, i] / _fd(f33, f33.p_kw, f33.q_kvar, i)[1:] - 1)) < 0.25


def test_surrogate_error_fields():
    e = surrogate_error([1.0, 0.95, 0.93], [1.0, 0.96, 0.925], bus=[1, 7, 9])
    assert e["max_abs_pu"] == pytest.approx(0.01) and e["worst_bus"] == 7
    assert e["max_signed_pu"] == pytest.approx(0.01)
    assert e["mean_abs_pu"] == pytest.approx(0.005)
    assert e["v_min_nr_pu"] == 0.93 and e["v_min_lin_pu"] == 0.925
    assert surrogate_error([1.0, 0.9], [1.0, 0.8])["worst_bus"] == 2
    with pytest.raises(ValueError):
        surrogate_error([1.0], [1.0, 2.0])
    with pytest.raises(ValueError):
        surrogate_error([np.nan], [1.0])


def test_invalid_inputs(f33, lin33):
    with pytest.raises(ValueError, match="shape"):
        lin33.voltages(np.zeros(32), np.zeros(32))
    with pytest.raises(ValueError, match="finite"):
        lin33.voltages(np.full(33, np.nan), np.zeros(33))
    keep = np.arange(32) != 17
    d = {name: getattr(f33, name) for name in Feeder.__dataclass_fields__}
    d.update(
        from_bus=f33.from_bus[keep],
        to_bus=f33.to_bus[keep],
        r_ohm=f33.r_ohm[keep],
        x_ohm=f33.x_ohm[keep],
    )
    with pytest.raises(ValueError, match="unreachable"):
        LinDistFlow(Feeder(**d))


def test_large_feeder_sparse_path():
    f = synthetic_radial(1200, seed=5)
    lin = LinDistFlow(f)
    assert lin.path.nnz == lin.depth.sum()
    nr = newton_raphson(f, f.p_kw, f.q_kvar).raise_if_failed("synthetic")
    err = surrogate_error(nr.v_pu, lin.voltages(f.p_kw, f.q_kvar), f.bus)
    assert err["max_abs_pu"] < 0.01 and err["max_signed_pu"] > 0


@pytest.mark.parametrize("ratio", [None, {(5, 6): svr_ratio(-7)}])
def test_dense_and_sparse_evaluation_agree(f33, ratio):
    class SparseOnly(LinDistFlow):
        DENSE_MAX_BUS = 0

    dense, sparse = LinDistFlow(f33, ratio), SparseOnly(f33, ratio)
    assert dense._dense is not None and sparse._dense is None
    rng = np.random.default_rng(3)
    p = rng.uniform(-300, 300, (5, 33))
    q = rng.uniform(-100, 100, (5, 33))
    np.testing.assert_allclose(dense.voltages(p, q, 1.01), sparse.voltages(p, q, 1.01), atol=1e-14)


def test_sensitivity_rows_equal_the_full_matrices():
    # The grid service asks for the control bus's row only; it must equal that row of the
    # dense matrices, with and without an SVR ratio (tolerance: float rounding).
    import numpy as np

    from pvcosim.grid.feeders import ieee33, synthetic_radial
    from pvcosim.grid.lindistflow import LinDistFlow
    from pvcosim.grid.svr import svr_ratio

    for feeder, ratio in ((ieee33(), None), (ieee33(), {(5, 6): svr_ratio(5)}),
                          (synthetic_radial(300, seed=2), None)):  # fmt: skip
        lin = LinDistFlow(feeder, ratio=ratio)
        v = np.linspace(1.0, 0.93, feeder.n_bus)
        full_p, full_q = lin.sensitivities(v_pu=v)
        rows = [feeder.n_bus - 1, 5]
        part_p, part_q = lin.sensitivities(v_pu=v, rows=rows)
        np.testing.assert_allclose(part_p, full_p[rows], rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(part_q, full_q[rows], rtol=1e-12, atol=1e-18)


def test_a_new_tap_position_from_the_same_tree_equals_a_new_surrogate():
    """``with_ratio`` (what the grid service uses for every tap position of an OpenDSS
    feeder's regulators) gives exactly the surrogate built anew: voltages, gains and
    sensitivities, over random ratios of random branches."""
    from pvcosim.grid.feeders import ieee33, ieee69

    rng = np.random.default_rng(5)
    for feeder in (ieee33(), ieee69()):
        tree = LinDistFlow(feeder)
        for _ in range(5):
            k = rng.choice(feeder.n_branch, size=2, replace=False)
            ratio = {(int(feeder.from_bus[i]), int(feeder.to_bus[i])): float(rng.uniform(0.9, 1.1))
                     for i in k}  # fmt: skip
            new, reused = LinDistFlow(feeder, ratio=ratio), tree.with_ratio(ratio)
            p, q = feeder.p_kw * rng.uniform(0, 2), feeder.q_kvar * rng.uniform(0, 2)
            assert np.array_equal(new.voltages(p, q), reused.voltages(p, q))
            assert np.array_equal(new.gain, reused.gain)
            for a, b in zip(new.sensitivities(rows=[10]), reused.sensitivities(rows=[10]),
                            strict=True):  # fmt: skip
                assert np.array_equal(a, b)
        assert np.array_equal(tree.with_ratio(None).voltages(feeder.p_kw, feeder.q_kvar),
                              tree.voltages(feeder.p_kw, feeder.q_kvar))  # fmt: skip
