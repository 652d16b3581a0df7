"""Balanced (positive-sequence) AC power flow of a radial feeder: sparse polar Newton-Raphson.

The grid simulator runs this once per simulated minute with the net bus loads (load minus PV,
load positive) and warm-starts from the previous minute's solution. See ``docs/grid.md``.

References
----------
.. [1] W. F. Tinney and C. E. Hart, "Power flow solution by Newton's method," IEEE Trans.
   Power Apparatus and Systems, vol. PAS-86, no. 11, pp. 1449-1460, 1967.
.. [2] R. D. Zimmerman, C. E. Murillo-Sanchez and R. J. Thomas, "MATPOWER: Steady-state
   operations, planning and analysis tools for power systems research and education," IEEE
   Trans. Power Systems, vol. 26, no. 1, pp. 12-19, 2011 (complex-matrix Jacobian
   ``dSbus_dV`` used here).
.. [3] M. E. Baran and F. F. Wu, "Network reconfiguration in distribution systems for loss
   reduction and load balancing," IEEE Trans. Power Delivery, vol. 4, no. 2, pp. 1401-1407,
   1989.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order
from scipy.sparse.linalg import splu

from pvcosim.grid.feeders import Feeder

__all__ = [
    "PowerFlowError",
    "PowerFlowModel",
    "PowerFlowResult",
    "branch_ratio_array",
    "build_ybus",
    "newton_raphson",
]


class PowerFlowError(RuntimeError):
    """A power flow did not converge; the message names the context and the worst mismatch.

    Attributes
    ----------
    context : str
        What was being solved (for example ``"grid minute 731"``).
    iterations : int
        Newton iterations performed.
    worst_bus : int
        Bus number with the largest remaining mismatch (-1 if unknown).
    max_mismatch_pu : float
        That mismatch [p.u. on ``feeder.base_mva``]; ``nan``/``inf`` if the iteration diverged.
    """

    def __init__(
        self,
        context: str,
        iterations: int,
        worst_bus: int,
        max_mismatch_pu: float,
        max_mismatch_kva: float,
        reason: str,
    ):
        self.context = context
        self.iterations = iterations
        self.worst_bus = worst_bus
        self.max_mismatch_pu = max_mismatch_pu
        self.max_mismatch_kva = max_mismatch_kva
        self.reason = reason
        super().__init__(
            f"power flow did not converge ({context}): {reason}; after {iterations} "
            f"iteration(s) the worst mismatch is {max_mismatch_pu:.3e} p.u. "
            f"({max_mismatch_kva:.3e} kVA) at bus {worst_bus}"
        )


@dataclass(frozen=True, eq=False)
class PowerFlowResult:
    """Outcome of :func:`newton_raphson`.

    Attributes
    ----------
    bus : ndarray of int
        Bus numbers (``feeder.bus``); every per-bus array follows this order.
    v_pu : ndarray of float
        Bus voltage magnitudes [p.u.]. All ``nan`` if not converged (never a stale or partial
        solution).
    theta_rad : ndarray of float
        Bus voltage angles [rad], slack at 0 (``nan`` if not converged).
    converged : bool
        True if the largest P or Q mismatch is within the tolerance.
    iterations : int
        Newton updates performed (including a flat-start retry, if any).
    max_mismatch_pu : float
        Largest absolute P or Q mismatch at a non-slack bus at the last iterate [p.u. on
        ``base_mva``] (``inf`` if the iteration blew up).
    worst_bus : int
        Bus number where that mismatch occurs (-1 if unknown).
    p_loss_kw, q_loss_kvar : float
        Series losses of all branches [kW], [kvar] (``nan`` if not converged).
    p_slack_kw, q_slack_kvar : float
        Power the substation delivers into the feeder [kW], [kvar]; negative under reverse
        power flow (``nan`` if not converged).
    base_mva : float
        The power base of the p.u. mismatch [MVA].
    reason : str
        ``"converged"`` or why the iteration stopped.
    """

    bus: np.ndarray
    v_pu: np.ndarray
    theta_rad: np.ndarray
    converged: bool
    iterations: int
    max_mismatch_pu: float
    worst_bus: int
    p_loss_kw: float
    q_loss_kvar: float
    p_slack_kw: float
    q_slack_kvar: float
    base_mva: float
    reason: str = "converged"

    @property
    def max_mismatch_kva(self) -> float:
        """Largest P or Q mismatch in physical units [kW or kvar]."""
        return self.max_mismatch_pu * self.base_mva * 1e3

    def raise_if_failed(self, context: str) -> PowerFlowResult:
        """Raise :class:`PowerFlowError` if not converged; otherwise return ``self``.

        Parameters
        ----------
        context : str
            What was being solved, repeated in the message (``"grid minute 731"``).
        """
        if not self.converged:
            raise PowerFlowError(
                context,
                self.iterations,
                self.worst_bus,
                self.max_mismatch_pu,
                self.max_mismatch_kva,
                self.reason,
            )
        return self


# ---------------------------------------------------------------------- admittance matrix
def branch_ratio_array(feeder: Feeder, ratio=None) -> np.ndarray:
    """Off-nominal ratio of every branch (1.0 = plain line).

    Parameters
    ----------
    feeder : Feeder
    ratio : None, mapping or array_like, optional
        ``None``: all 1. A mapping ``{(from_bus, to_bus): a}`` with the branch orientation as
        in the feeder (for the SVR of the paper ``{(5, 6): svr_ratio(tap)}``). Or an array of
        ``n_branch`` ratios aligned to ``feeder.from_bus``.

    Returns
    -------
    ndarray of float, shape ``(n_branch,)``
    """
    a = np.ones(feeder.n_branch)
    if ratio is None:
        return a
    if isinstance(ratio, Mapping):
        for key, val in ratio.items():
            f, t = key
            a[feeder.branch_index(int(f), int(t))] = float(val)
    else:
        arr = np.asarray(ratio, dtype=float).reshape(-1)
        if arr.shape != (feeder.n_branch,):
            raise ValueError(f"ratio array has {arr.size} entries, feeder has {feeder.n_branch}")
        a = arr.copy()
    if not np.all(np.isfinite(a) & (a > 0)):
        raise ValueError(
            f"ratios must be finite and positive, got {a[~(np.isfinite(a) & (a > 0))]}"
        )
    return a


def _branch_admittances(feeder: Feeder, a: np.ndarray):
    """Per-branch stamps ``(yff, yft, ytf, ytt)`` [p.u.] and end indices ``(f, t)``."""
    f = np.asarray(feeder.index_of(feeder.from_bus))
    t = np.asarray(feeder.index_of(feeder.to_bus))
    y = 1.0 / ((feeder.r_ohm + 1j * feeder.x_ohm) / feeder.z_base_ohm)
    return a * a * y, -a * y, -a * y, y.astype(complex), f, t


def build_ybus(feeder: Feeder, ratio=None) -> sp.csr_matrix:
    """Bus admittance matrix [p.u. on ``feeder.base_mva`` and ``feeder.base_kv``].

    Parameters
    ----------
    feeder : Feeder
    ratio : see :func:`branch_ratio_array`

    Returns
    -------
    scipy.sparse.csr_matrix, complex, shape ``(n_bus, n_bus)`` in ``feeder.bus`` order.

    Notes
    -----
    A branch ``k`` from bus ``f`` to bus ``t`` has series admittance
    ``y = 1 / ((r + j x) / Z_base)``, ``Z_base = base_kv**2 / base_mva``, no shunt. A ratio
    ``a`` models an ideal autotransformer at the from side (an SVR): an internal node ``f'``
    with ``V_f' = a V_f``, then the series impedance to ``t``. Lossless ideal transformer:
    ``I_f = a I_f'`` with ``I_f' = y (a V_f - V_t)``, which gives the stamps::

        Y_ff += a**2 y    Y_ft -= a y
        Y_tf -= a y       Y_tt += y

    (MATPOWER's branch model with tap ``tau = 1 / a``.)
    """
    a = branch_ratio_array(feeder, ratio)
    yff, yft, ytf, ytt, f, t = _branch_admittances(feeder, a)
    n = feeder.n_bus
    rows = np.concatenate([f, f, t, t])
    cols = np.concatenate([f, t, f, t])
    vals = np.concatenate([yff, yft, ytf, ytt])
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


# ---------------------------------------------------------------------- Newton-Raphson
def _as_bus_array(x, n: int, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name} has {arr.size} entries, feeder has {n} buses")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} is not finite at positions {np.flatnonzero(~np.isfinite(arr))}")
    return arr


# Largest Jacobian (2 x PQ buses) solved with dense LU: below it numpy's LAPACK call is faster
# than assembling and factorising a sparse matrix (33 buses: 64 x 64, ~20 us).
DENSE_MAX = 200


class _NewtonStructure:
    """Everything of a Newton solve that depends on the network only, built once.

    ``Y``, the PQ index set, the order of the unknowns and the position of every Jacobian
    entry (duplicates summed by ``np.bincount``), so an iteration only computes values.
    """

    def __init__(self, ybus: sp.csr_matrix, slack: int):
        n = ybus.shape[0]
        self.ybus = ybus
        self.slack = slack
        self.pq = np.flatnonzero(np.arange(n) != slack)
        npq = self.pq.size
        self.m = m = 2 * npq
        coo = ybus.tocoo()
        r, c, y = coo.row, coo.col, coo.data
        # Unknown ordering: buses leaves-first (reverse breadth-first order from the slack),
        # theta and |V| of a bus adjacent. For a radial feeder LU then eliminates a tree of 2x2
        # blocks without fill-in, so the natural column order is the best one.
        graph = sp.csr_matrix((np.ones(r.size), (r, c)), shape=(n, n))
        bfs = breadth_first_order(graph, slack, directed=False, return_predecessors=False)
        rest = np.setdiff1d(np.arange(n), bfs, assume_unique=True)  # islanded buses (J singular)
        elim = np.concatenate([bfs[::-1], rest])
        elim = elim[elim != slack]
        rank = np.full(n, -1, dtype=np.int64)
        rank[elim] = np.arange(npq)
        keep = (rank[r] >= 0) & (rank[c] >= 0)
        self.r, self.c, self.y = r[keep], c[keep], y[keep]
        ir, ic = 2 * rank[self.r], 2 * rank[self.c]
        self.d = d = 2 * rank[self.pq]
        jr = np.concatenate([ir, ir, ir + 1, ir + 1, d, d, d + 1, d + 1])
        jc = np.concatenate([ic, ic + 1, ic, ic + 1, d, d + 1, d, d + 1])
        # rows of F: [P mismatch of pq..., Q mismatch of pq...] -> interleaved positions
        self.f_pos = np.concatenate([d, d + 1])
        self.ybus_pq = ybus[self.pq, :].tocsr()
        self.dense = m <= DENSE_MAX
        if self.dense:
            self.slot = jr * m + jc  # row-major position in the dense m x m Jacobian
            self.n_slot = m * m
        else:
            # CSC pattern: one slot per distinct (row, column), column-major.
            uniq, self.slot = np.unique(jc * m + jr, return_inverse=True)
            self.n_slot = uniq.size
            self.indices = (uniq % m).astype(np.int32)
            self.indptr = np.searchsorted(uniq // m, np.arange(m + 1)).astype(np.int32)

    def jacobian_solve(self, vals: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve ``J dx = rhs`` with ``J`` given by its entry values in pattern order."""
        data = np.bincount(self.slot, weights=vals, minlength=self.n_slot)
        if self.dense:
            return np.linalg.solve(data.reshape(self.m, self.m), rhs)
        jac = sp.csc_matrix((data, self.indices, self.indptr), shape=(self.m, self.m))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return splu(jac, permc_spec="NATURAL", diag_pivot_thresh=0.1).solve(rhs)

    def solve(self, s_spec, vm, va, tol_pu, max_iter):
        """Newton iterations; returns ``(V, converged, iterations, mismatch, worst, reason)``.

        The Jacobian is filled entry by entry from the nonzeros of ``Y`` (vectorised): for
        ``Y_ik`` with ``i, k`` both PQ, ``w_ik = V_i conj(Y_ik V_k)`` gives
        ``dS_i/dtheta_k = -j w_ik + [i == k] j V_i conj(I_i)`` and
        ``dS_i/d|V_k| = w_ik / |V_k| + [i == k] conj(I_i) V_i / |V_i|``.
        """
        pq, d, r, c, y, ybus = self.pq, self.d, self.r, self.c, self.y, self.ybus
        npq = pq.size
        s_pq = s_spec[pq]

        def mismatch(v):
            mis = v[pq] * np.conj(self.ybus_pq @ v) - s_pq
            return np.concatenate([mis.real, mis.imag])

        v = vm * np.exp(1j * va)
        f = mismatch(v)
        it = 0
        rhs = np.empty(self.m)
        with np.errstate(all="ignore"):
            while True:
                absf = np.abs(f)
                if not np.all(np.isfinite(absf)):
                    return v, False, it, np.inf, -1, "iteration diverged (non-finite mismatch)"
                k = int(np.argmax(absf)) if absf.size else 0
                worst = float(absf[k]) if absf.size else 0.0
                worst_idx = int(pq[k % npq]) if npq else -1
                if worst <= tol_pu:
                    if np.any(vm <= 0.0):
                        return v, False, it, worst, worst_idx, "non-physical solution (|V| <= 0)"
                    return v, True, it, worst, worst_idx, "converged"
                if it >= max_iter:
                    return v, False, it, worst, worst_idx, f"max_iter={max_iter} reached"
                if worst > 1e8:
                    return v, False, it, worst, worst_idx, "iteration diverged (mismatch > 1e8)"
                # Jacobian (MATPOWER dSbus_dV in polar form), PQ rows and columns only
                ibus = ybus @ v
                w = v[r] * np.conj(y * v[c])
                ds_dva = -1j * w
                ds_dvm = w / np.abs(v[c])
                vp = v[pq]
                dg_va = 1j * vp * np.conj(ibus[pq])
                dg_vm = np.conj(ibus[pq]) * vp / np.abs(vp)
                vals = np.concatenate(
                    [
                        ds_dva.real,
                        ds_dvm.real,
                        ds_dva.imag,
                        ds_dvm.imag,
                        dg_va.real,
                        dg_vm.real,
                        dg_va.imag,
                        dg_vm.imag,
                    ]
                )
                rhs[self.f_pos] = -f
                try:
                    dx = self.jacobian_solve(vals, rhs)
                except (RuntimeError, np.linalg.LinAlgError) as exc:  # singular Jacobian
                    return v, False, it, worst, worst_idx, f"singular Jacobian ({exc})"
                if not np.all(np.isfinite(dx)):
                    return v, False, it, worst, worst_idx, "singular Jacobian (non-finite step)"
                va[pq] += dx[d]
                vm[pq] += dx[d + 1]
                v = vm * np.exp(1j * va)
                it += 1
                f = mismatch(v)


class PowerFlowModel:
    """A feeder with fixed branch ratios, prepared for repeated Newton-Raphson solves.

    Builds ``Y``, the ordering of the unknowns and the Jacobian's sparsity pattern once, so
    that a warm-started solve every minute only computes values (pandapower's ``recycle``
    and power-grid-model's model object do the same). :func:`newton_raphson` is the
    one-shot form; the result is the same for the same inputs.

    Parameters
    ----------
    feeder : Feeder
    ratio : see :func:`branch_ratio_array`
    """

    def __init__(self, feeder: Feeder, ratio=None):
        self.feeder = feeder
        self.a = branch_ratio_array(feeder, ratio)
        self.ybus = build_ybus(feeder, self.a)
        self.structure = _NewtonStructure(self.ybus, feeder.slack_index)
        self.branch = _branch_admittances(feeder, self.a)
        self.ybus_slack = self.ybus[feeder.slack_index, :]

    def solve(
        self,
        p_kw,
        q_kvar,
        *,
        v0=None,
        theta0=None,
        v_slack_pu: float = 1.0,
        tol_kva: float = 1e-6,
        max_iter: int = 20,
        retry_flat_start: bool = True,
    ) -> PowerFlowResult:
        """Solve for the given bus loads; the arguments are those of :func:`newton_raphson`."""
        feeder = self.feeder
        n = feeder.n_bus
        p = _as_bus_array(p_kw, n, "p_kw")
        q = _as_bus_array(q_kvar, n, "q_kvar")
        if not (np.isfinite(v_slack_pu) and v_slack_pu > 0):
            raise ValueError(f"v_slack_pu must be positive, got {v_slack_pu}")
        if not (tol_kva > 0):
            raise ValueError(f"tol_kva must be positive, got {tol_kva}")
        s_base_kva = feeder.base_mva * 1e3
        tol_pu = tol_kva / s_base_kva
        s_spec = -(p + 1j * q) / s_base_kva

        flat = v0 is None and theta0 is None
        vm, va = self._start(v0, theta0, v_slack_pu)
        solve = self.structure.solve
        v, ok, it, worst, worst_idx, reason = solve(s_spec, vm, va, tol_pu, max_iter)
        if not ok and not flat and retry_flat_start:
            vm, va = self._start(None, None, v_slack_pu)
            v, ok, it2, worst, worst_idx, reason = solve(s_spec, vm, va, tol_pu, max_iter)
            it += it2
            reason = f"{reason} (also after a flat-start retry)" if not ok else reason
        worst_bus = int(feeder.bus[worst_idx]) if worst_idx >= 0 else -1
        if not ok:
            return self._failed(it, worst, worst_bus, reason)
        return self._solved(v, p, q, it, worst, worst_bus, reason)

    def _start(self, v0, theta0, v_slack_pu: float) -> tuple[np.ndarray, np.ndarray]:
        """Start magnitudes and angles: ``v0``/``theta0`` (flat where None), the slack's set."""
        n, slack = self.feeder.n_bus, self.feeder.slack_index
        vm = np.ones(n) if v0 is None else _as_bus_array(v0, n, "v0").copy()
        va = np.zeros(n) if theta0 is None else _as_bus_array(theta0, n, "theta0").copy()
        vm[slack] = v_slack_pu
        va[slack] = 0.0
        return vm, va

    def _failed(self, it: int, worst: float, worst_bus: int, reason: str) -> PowerFlowResult:
        """The result of a solve that did not converge: NaN everywhere, the reason."""
        feeder = self.feeder
        nan_v = np.full(feeder.n_bus, np.nan)
        nan_v.setflags(write=False)
        return PowerFlowResult(
            bus=feeder.bus,
            v_pu=nan_v,
            theta_rad=nan_v,
            converged=False,
            iterations=it,
            max_mismatch_pu=float(worst),
            worst_bus=worst_bus,
            p_loss_kw=np.nan,
            q_loss_kvar=np.nan,
            p_slack_kw=np.nan,
            q_slack_kvar=np.nan,
            base_mva=feeder.base_mva,
            reason=reason,
        )

    def _solved(
        self, v, p, q, it: int, worst: float, worst_bus: int, reason: str
    ) -> PowerFlowResult:
        """The result of a converged solve: voltages, losses and the slack's power."""
        feeder = self.feeder
        s_base_kva = feeder.base_mva * 1e3
        slack = feeder.slack_index
        yff, yft, ytf, ytt, f, t = self.branch
        s_from = v[f] * np.conj(yff * v[f] + yft * v[t])
        s_to = v[t] * np.conj(ytf * v[f] + ytt * v[t])
        s_loss = np.sum(s_from + s_to) * s_base_kva
        s_slack = v[slack] * np.conj(self.ybus_slack @ v)[0] * s_base_kva + (
            p[slack] + 1j * q[slack]
        )
        vm_out = np.abs(v)
        va_out = np.angle(v)
        vm_out.setflags(write=False)
        va_out.setflags(write=False)
        return PowerFlowResult(
            bus=feeder.bus,
            v_pu=vm_out,
            theta_rad=va_out,
            converged=True,
            iterations=it,
            max_mismatch_pu=float(worst),
            worst_bus=worst_bus,
            p_loss_kw=float(s_loss.real),
            q_loss_kvar=float(s_loss.imag),
            p_slack_kw=float(s_slack.real),
            q_slack_kvar=float(s_slack.imag),
            base_mva=feeder.base_mva,
            reason=reason,
        )


def newton_raphson(
    feeder: Feeder,
    p_kw,
    q_kvar,
    *,
    v0=None,
    theta0=None,
    ratio=None,
    v_slack_pu: float = 1.0,
    tol_kva: float = 1e-6,
    max_iter: int = 20,
    retry_flat_start: bool = True,
) -> PowerFlowResult:
    r"""Solve the AC power flow of a radial feeder by the polar Newton-Raphson method.

    Parameters
    ----------
    feeder : Feeder
        Network data (:func:`pvcosim.grid.feeders.ieee33`).
    p_kw, q_kvar : array_like, shape ``(n_bus,)``
        Net three-phase load of every bus [kW], [kvar], aligned to ``feeder.bus``; load
        positive, PV already subtracted (``p_net_kw = p_load_kw - p_pv_kw``), so a negative
        value injects power. Constant-power (PQ) model. A value at the slack bus is allowed
        and is supplied by the substation.
    v0 : array_like, optional
        Initial voltage magnitudes [p.u.] (warm start, e.g. the previous minute's
        ``result.v_pu``). Default flat start 1.0. The slack entry is overridden by
        ``v_slack_pu``.
    theta0 : array_like, optional
        Initial voltage angles [rad]. Default 0.
    ratio : None, mapping or array_like, optional
        Off-nominal ratios of chosen branches, e.g. ``{(5, 6): svr_ratio(tap)}``; see
        :func:`branch_ratio_array` and :func:`build_ybus`.
    v_slack_pu : float, optional
        Substation voltage magnitude [p.u.]; angle 0.
    tol_kva : float, optional
        Convergence tolerance: the largest absolute real or reactive power mismatch at any
        non-slack bus [kW or kvar]. Default 1e-6 kVA (= 1e-10 p.u. on a 10 MVA base).
    max_iter : int, optional
        Maximum Newton updates per attempt.
    retry_flat_start : bool, optional
        If a warm start fails, retry once from a flat start (the iteration count adds up).

    Returns
    -------
    PowerFlowResult
        ``converged`` is False if the tolerance was not met; then all voltages and powers are
        ``nan`` and ``max_mismatch_pu``/``worst_bus`` describe the last iterate. Call
        ``result.raise_if_failed("context")`` to turn that into a :class:`PowerFlowError`.

    Raises
    ------
    ValueError
        If an input array has the wrong length or a non-finite entry.

    Notes
    -----
    Per unit on ``S_base = base_mva``, ``V_base = base_kv``. With the bus admittance matrix
    ``Y`` (:func:`build_ybus`) and ``V_i = |V_i| exp(j theta_i)``, the complex power injected
    at bus ``i`` is

    .. math:: S_i(V) = V_i \overline{(Y V)_i},

    and the specified injection is ``S_i^{spec} = -(p_i + j q_i) / (1000 S_base)`` (load
    positive). Every non-slack bus is a PQ bus; Newton's method solves

    .. math:: F(\theta, |V|) = [\Re(S - S^{spec}), \Im(S - S^{spec})]_{PQ} = 0,

    with the update ``J \Delta x = -F``, ``J = [[\Re S_\theta, \Re S_{|V|}],
    [\Im S_\theta, \Im S_{|V|}]]``, where (MATPOWER [2]_, ``I = Y V``)

    .. math::
        S_\theta = j\, \mathrm{diag}(V)\,
                   \overline{(\mathrm{diag}(I) - Y \mathrm{diag}(V))},\quad
        S_{|V|} = \mathrm{diag}(V) \overline{Y \mathrm{diag}(V/|V|)}
                  + \overline{\mathrm{diag}(I)} \mathrm{diag}(V/|V|).

    ``J`` is assembled from a pattern computed once per network (:class:`PowerFlowModel`) and
    factorised with LAPACK when it has at most ``DENSE_MAX`` rows (the 33- and 69-bus
    feeders), otherwise with SuperLU (``scipy.sparse.linalg.splu``); no Python loop runs over
    buses. The unknowns are ordered leaves-first (reverse breadth-first
    order from the slack) with ``theta_i`` and ``|V_i|`` adjacent, so that on a radial feeder
    the factorisation has no fill-in (meshed networks also work, with some fill).
    Branch flows at the solution are
    ``S_f = V_f \overline{(a^2 y V_f - a y V_t)}``, ``S_t = V_t \overline{(y V_t - a y V_f)}``;
    ``S_loss = sum(S_f + S_t)`` and the substation supplies ``S_slack = S_1(V) + s_load,1``.
    Reverse power flow (negative net load) needs nothing special.

    References
    ----------
    .. [1] W. F. Tinney and C. E. Hart, "Power flow solution by Newton's method," IEEE Trans.
       PAS-86(11), 1967, pp. 1449-1460.
    .. [2] R. D. Zimmerman et al., "MATPOWER," IEEE Trans. Power Systems 26(1), 2011.

    Examples
    --------
    A three-bus line, 500 kW + 200 kvar at each of buses 2 and 3:

    >>> from pvcosim.grid.feeders import Feeder
    >>> from pvcosim.grid.powerflow import newton_raphson
    >>> line = Feeder(name="line", bus=[1, 2, 3], slack_bus=1, base_kv=12.66, base_mva=10.0,
    ...               from_bus=[1, 2], to_bus=[2, 3], r_ohm=[0.5, 0.5], x_ohm=[0.3, 0.3],
    ...               p_kw=[0.0, 500.0, 500.0], q_kvar=[0.0, 200.0, 200.0])
    >>> r = newton_raphson(line, line.p_kw, line.q_kvar)
    >>> r.converged, [round(v, 4) for v in r.v_pu.tolist()]
    (True, [1.0, 0.9961, 0.9942])
    >>> round(r.p_loss_kw, 2), round(r.p_slack_kw, 2)
    (4.57, 1004.57)

    The IEEE 33-bus feeder at its standard load (as :func:`~pvcosim.grid.feeders.ieee33` says):

    >>> from pvcosim.grid.feeders import ieee33
    >>> f = ieee33()
    >>> r = newton_raphson(f, f.p_kw, f.q_kvar)
    >>> round(float(r.v_pu.min()), 5), int(f.bus[r.v_pu.argmin()]), round(r.p_loss_kw, 3)
    (0.91309, 18, 202.677)

    An SVR tap between buses 2 and 3 raises the far end:

    >>> from pvcosim.grid.svr import svr_ratio
    >>> r = newton_raphson(line, line.p_kw, line.q_kvar, ratio={(2, 3): svr_ratio(4)})
    >>> round(float(r.v_pu[2]), 4)
    1.0191
    """
    return PowerFlowModel(feeder, ratio).solve(
        p_kw,
        q_kvar,
        v0=v0,
        theta0=theta0,
        v_slack_pu=v_slack_pu,
        tol_kva=tol_kva,
        max_iter=max_iter,
        retry_flat_start=retry_flat_start,
    )
