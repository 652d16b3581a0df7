r"""Linearised DistFlow (Baran & Wu) for radial feeders: the paper's "linear surrogate".

Section 2.2.1 of the paper: the grid simulator also provides "a linear approximate of the power
flow model based on the linearization approach proposed by Baran and Wu for radial networks",
which "neglects the line loss terms but captures the reactive power contribution to voltage
drops"; the controllers use it, the reported voltages come from the nonlinear Newton-Raphson
power flow (:mod:`pvcosim.grid.powerflow`).

Model
-----
Baran & Wu's DistFlow branch equations for a branch ``k`` from bus ``i`` (toward the
substation) to bus ``j``, with the flow ``P_k + j Q_k`` entering the branch at ``i`` and the
squared voltage magnitudes ``U = |V|^2`` [p.u.^2], are

.. math::
    P_k &= \sum_{m \in \mathcal{D}(j)} p_m + \text{losses downstream of } i, \\
    U_j &= U_i - 2 (r_k P_k + x_k Q_k) + (r_k^2 + x_k^2) \frac{P_k^2 + Q_k^2}{U_i}.

Dropping the loss terms (the quadratic ones) gives LinDistFlow: the branch flow is the sum of
the loads downstream, and ``U`` is *linear* in the bus loads (load positive, kW and kvar):

.. math:: U = U_0 \mathbf{1} - 2 (R\, p + X\, q) / (1000\, V_{base}^2),\qquad
          R_{ij} = \sum_{k \in \mathcal{P}(i) \cap \mathcal{P}(j)} r_k,

where ``P(i)`` is the set of branches on the path from the substation to bus ``i``, ``r`` and
``x`` are in ohm, ``V_base`` in kV and ``p``, ``q`` in kW, kvar (the factor ``1000 V_base^2``
is ``Z_base * S_base`` in ohm kVA, so the result does not depend on ``base_mva``). With the
path incidence matrix ``T`` (``T[j, k] = 1`` if branch ``k`` is on the path to bus ``j``),
``R = T diag(r) T^T`` and ``T^T p`` are the branch flows.

Off-nominal ratio (SVR)
-----------------------
A branch with ratio ``a`` (ideal autotransformer at its from-bus end, exactly the model of
:func:`pvcosim.grid.powerflow.build_ybus`) gives ``U_j = a^2 U_i - 2 (r P + x Q)`` (the
transformer is lossless, so it carries the same flow). If the branch is oriented against the
flow direction (the from bus is the downstream one) it is ``U_j = (U_i - 2 (r P + x Q)) / a^2``.
Written ``U_j = c_k U_i - 2 e_k D_k``, the coefficient of branch ``k``'s drop ``D_k`` in
``U_j`` is ``e_k g_j / g_{d(k)}`` with the path gain ``g_j = prod c`` over ``P(j)`` and
``d(k)`` the downstream bus of ``k``; the effective ``R`` is then not symmetric. This is the
same loss-free approximation as without a ratio (no additional one) for a *fixed* ratio; a
tap change builds a new :class:`LinDistFlow` (cheap). The voltage's dependence on the tap
itself is not linearised.

Accuracy: without losses the surrogate underestimates every branch flow under forward flow,
so it overestimates voltages; on the IEEE 33-bus standard case the error is largest at the
feeder end (bus 18: +0.0028 p.u.; 69-bus: +0.0039 p.u. at bus 65, see
``tests/test_lindistflow.py``).

Memory: :meth:`LinDistFlow.voltages` uses the sparse path incidence matrix (``nnz = sum of
bus depths``, at most ``n^2 / 2``; ``O(nnz)`` time per evaluation), so 1000+ bus feeders are
cheap; feeders of up to ``LinDistFlow.DENSE_MAX_BUS`` (400) buses keep dense ``R``, ``X``
instead (faster matrix-vector products, 2.6 MB at 400 buses).
:meth:`LinDistFlow.common_path_matrices` and :meth:`LinDistFlow.sensitivities` return dense
``n x n`` float64 arrays, ``8 n^2`` bytes each (8 MB for 1000 buses, 800 MB for 10000).

References
----------
.. [1] M. E. Baran and F. F. Wu, "Network reconfiguration in distribution systems for loss
   reduction and load balancing," IEEE Trans. Power Delivery, vol. 4, no. 2, pp. 1401-1407,
   1989 (DistFlow equations and the simplified, loss-free "DistFlow" approximation).
.. [2] M. E. Baran and F. F. Wu, "Optimal sizing of capacitors placed on a radial
   distribution system," IEEE Trans. Power Delivery, vol. 4, no. 1, pp. 735-743, 1989.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from pvcosim.grid.feeders import Feeder
from pvcosim.grid.powerflow import branch_ratio_array

__all__ = ["LinDistFlow", "surrogate_error"]


@dataclass(frozen=True, eq=False)
class LinDistFlow:
    r"""Baran & Wu's linearised DistFlow of a radial feeder (loss-free, reactive power kept).

    Parameters
    ----------
    feeder : Feeder
        A valid radial feeder (:meth:`Feeder.validate` empty); branch orientation is free.
    ratio : None, mapping or array_like, optional
        Off-nominal ratios of chosen branches, as for
        :func:`pvcosim.grid.powerflow.newton_raphson` (e.g. ``{(5, 6): svr_ratio(tap)}``).

    Attributes
    ----------
    path : scipy.sparse.csr_matrix, shape ``(n_bus, n_branch)``
        Path incidence matrix: ``path[j, k] = 1`` if branch ``k`` lies on the path from the
        substation to bus ``j`` (rows in ``feeder.bus`` order, columns in branch order).
    gain : ndarray, shape ``(n_bus,)``
        No-load squared-voltage gain ``g_j`` (product of ``a^2`` along the path; 1 without
        ratios): ``U_j = g_j U_0`` at no load.
    parent : ndarray of int, shape ``(n_bus,)``
        Position of each bus's upstream neighbour (-1 at the slack).
    depth : ndarray of int, shape ``(n_bus,)``
        Number of branches between the substation and each bus.

    Raises
    ------
    ValueError
        If the feeder is not valid (every problem listed) or a ratio is bad.

    Notes
    -----
    Construction is vectorised (one numpy step per tree level) and costs ``O(sum of
    depths)``. Instances are immutable; build a new one for a new tap position.

    Examples
    --------
    The three-bus line of :func:`~pvcosim.grid.powerflow.newton_raphson`'s example (500 kW +
    200 kvar at buses 2 and 3): loss-free, the surrogate is within 2e-5 p.u. of the AC power flow
    (0.9961 and 0.9942 p.u.):

    >>> from pvcosim.grid.feeders import Feeder
    >>> from pvcosim.grid.lindistflow import LinDistFlow
    >>> line = Feeder(name="line", bus=[1, 2, 3], slack_bus=1, base_kv=12.66, base_mva=10.0,
    ...               from_bus=[1, 2], to_bus=[2, 3], r_ohm=[0.5, 0.5], x_ohm=[0.3, 0.3],
    ...               p_kw=[0.0, 500.0, 500.0], q_kvar=[0.0, 200.0, 200.0])
    >>> lin = LinDistFlow(line)
    >>> [round(v, 4) for v in lin.voltages(line.p_kw, line.q_kvar).tolist()]
    [1.0, 0.9961, 0.9942]
    >>> p_kw, q_kvar = lin.branch_flows(line.p_kw, line.q_kvar)
    >>> p_kw.tolist(), q_kvar.tolist()
    ([1000.0, 500.0], [400.0, 200.0])

    The sensitivity of the far end's voltage to a load at each bus [p.u. per MW]:

    >>> dv_dp, dv_dq = lin.sensitivities()
    >>> [round(1e3 * d, 5) + 0.0 for d in dv_dp[2].tolist()]
    [0.0, -0.00312, -0.00624]
    """

    feeder: Feeder
    ratio: object = None
    path: sp.csr_matrix = field(init=False, repr=False)
    gain: np.ndarray = field(init=False, repr=False)
    parent: np.ndarray = field(init=False, repr=False)
    depth: np.ndarray = field(init=False, repr=False)
    _ratio: np.ndarray = field(init=False, repr=False)
    _w: np.ndarray = field(init=False, repr=False)  # e_k / g_d(k)
    _kappa: float = field(init=False, repr=False)  # 2 / (1000 base_kv^2) [p.u.^2 / (ohm kW)]
    _dense: tuple | None = field(init=False, repr=False)  # (kappa R, kappa X) for small feeders
    _tree: tuple = field(init=False, repr=False)  # (down, forward, branch of each non-slack bus)

    DENSE_MAX_BUS = 400
    """Feeders up to this size evaluate with dense ``R``, ``X`` (``16 n^2`` bytes, 2.6 MB at
    400 buses): a matrix-vector product is faster than the sparse path product there."""

    def __post_init__(self) -> None:
        f = self.feeder
        problems = f.validate()
        if problems:
            raise ValueError(
                f"LinDistFlow needs a valid radial feeder; {f.name!r} has: " + "; ".join(problems)
            )
        n, nb = f.n_bus, f.n_branch
        fi = np.asarray(f.index_of(f.from_bus), dtype=np.int64).reshape(-1)
        ti = np.asarray(f.index_of(f.to_bus), dtype=np.int64).reshape(-1)
        slack = f.slack_index
        # branch number + 1 at (f, t) and (t, f); 0 = no branch
        adj = sp.csr_matrix(
            (np.concatenate([np.arange(1, nb + 1)] * 2), (np.r_[fi, ti], np.r_[ti, fi])),
            shape=(n, n),
        )
        _, pred = breadth_first_order(adj, slack, directed=False, return_predecessors=True)
        parent = np.where(pred < 0, -1, pred).astype(np.int64)
        nonslack = np.flatnonzero(np.arange(n) != slack)
        br_of = np.full(n, -1, dtype=np.int64)  # branch feeding each bus
        br_of[nonslack] = np.asarray(adj[parent[nonslack], nonslack]).reshape(-1) - 1
        down = np.empty(nb, dtype=np.int64)
        down[br_of[nonslack]] = nonslack
        forward = fi[br_of[nonslack]] == parent[nonslack]  # from-bus upstream?
        # path incidence by walking every bus up one level per step (vectorised per level)
        rows, cols = [], []
        act, node = nonslack.copy(), nonslack.copy()
        depth = np.zeros(n, dtype=np.int64)
        while act.size:
            rows.append(act)
            cols.append(br_of[node])
            depth[act] += 1
            node = parent[node]
            keep = node != slack
            act, node = act[keep], node[keep]
        rows = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        cols = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        path = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(n, nb))
        for name, val in (
            ("path", path),
            ("parent", parent),
            ("depth", depth),
            ("_kappa", 2.0 / (1000.0 * f.base_kv**2)),
            ("_tree", (down, forward, br_of[nonslack])),
        ):
            if isinstance(val, np.ndarray):
                val.setflags(write=False)
            object.__setattr__(self, name, val)
        self._set_ratio(branch_ratio_array(f, self.ratio))

    def _set_ratio(self, a: np.ndarray) -> None:
        """The parts that depend on the branch ratios: the gains, the weights and, on a small
        feeder, the dense matrices."""
        down, forward, kb = self._tree
        nb = self.feeder.n_branch
        c = np.empty(nb)
        e = np.empty(nb)
        c[kb] = np.where(forward, a[kb] ** 2, 1.0 / a[kb] ** 2)
        e[kb] = np.where(forward, 1.0, 1.0 / a[kb] ** 2)
        gain = np.exp(self.path @ np.log(c)) if nb else np.ones(self.feeder.n_bus)
        w = e / gain[down]
        for name, val in (("gain", gain), ("_ratio", a), ("_w", w)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)
        dense = None
        if self.feeder.n_bus <= self.DENSE_MAX_BUS:
            r, x = self.common_path_matrices()
            dense = (self._kappa * r, self._kappa * x)
            for m in dense:
                m.setflags(write=False)
        object.__setattr__(self, "_dense", dense)

    def with_ratio(self, ratio) -> LinDistFlow:
        """The same feeder at other branch ratios (a new tap position), reusing the tree: the
        result equals ``LinDistFlow(self.feeder, ratio)`` at a few times less cost."""
        new = object.__new__(LinDistFlow)
        for name in ("feeder", "path", "parent", "depth", "_kappa", "_tree"):
            object.__setattr__(new, name, getattr(self, name))
        object.__setattr__(new, "ratio", ratio)
        new._set_ratio(branch_ratio_array(self.feeder, ratio))
        return new

    # ------------------------------------------------------------------ evaluation
    def _loads(self, p_kw, q_kvar):
        n = self.feeder.n_bus
        p = np.asarray(p_kw, dtype=float)
        q = np.asarray(q_kvar, dtype=float)
        if p.shape != q.shape or p.shape[-1:] != (n,) or p.ndim > 2:
            raise ValueError(
                f"p_kw and q_kvar must both have shape ({n},) or (m, {n}); got {p.shape}, {q.shape}"
            )
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
            raise ValueError("p_kw and q_kvar must be finite")
        return p, q

    def branch_flows(self, p_kw, q_kvar) -> tuple[np.ndarray, np.ndarray]:
        """Loss-free branch flows: the sum of the loads downstream of each branch.

        Parameters
        ----------
        p_kw, q_kvar : array_like, shape ``(n_bus,)`` or ``(m, n_bus)``
            Net bus loads [kW], [kvar], load positive, aligned to ``feeder.bus``.

        Returns
        -------
        p_flow_kw, q_flow_kvar : ndarray, shape ``(n_branch,)`` or ``(m, n_branch)``
            Flow away from the substation [kW], [kvar] (negative under reverse flow).
        """
        p, q = self._loads(p_kw, q_kvar)
        pt = self.path.T
        return (pt @ p.T).T, (pt @ q.T).T

    def squared_voltages(self, p_kw, q_kvar, v0_pu: float = 1.0) -> np.ndarray:
        """Squared voltage magnitudes ``U = |V|^2`` [p.u.^2], linear in the loads.

        Parameters
        ----------
        p_kw, q_kvar : array_like, shape ``(n_bus,)`` or ``(m, n_bus)``
            Net bus loads [kW], [kvar], load positive (PV subtracted), aligned to
            ``feeder.bus``; several cases at once as rows of a 2-D array. The slack entry
            does not matter.
        v0_pu : float, optional
            Substation voltage magnitude [p.u.].

        Returns
        -------
        ndarray, same leading shape as ``p_kw``
            ``U = g U0 - 2 diag(g) T diag(e / g_d) (r * T^T p + x * T^T q) / (1000 V_base^2)``
            (module docstring); with no ratio simply ``U0 - 2 (R p + X q) / (1000 V_base^2)``.
        """
        p, q = self._loads(p_kw, q_kvar)
        if self._dense is not None:
            kr, kx = self._dense
            return self.gain * (v0_pu**2) - (p @ kr.T + q @ kx.T)
        f = self.feeder
        pt = self.path.T
        drop = f.r_ohm * (pt @ p.T).T + f.x_ohm * (pt @ q.T).T  # ohm kW per branch
        acc = (self.path @ (self._w * drop).T).T
        return self.gain * (v0_pu**2) - self._kappa * self.gain * acc

    def voltages(self, p_kw, q_kvar, v0_pu: float = 1.0) -> np.ndarray:
        """Bus voltage magnitudes [p.u.] of the surrogate: ``sqrt(U)``.

        Parameters
        ----------
        p_kw, q_kvar, v0_pu
            As :meth:`squared_voltages`.

        Returns
        -------
        ndarray
            ``v_pu`` aligned to ``feeder.bus`` (rows per case for 2-D input). ``nan`` where the
            linear model gives ``U <= 0`` (a load far beyond the feeder's capacity; the
            nonlinear power flow would not converge there either).
        """
        u = self.squared_voltages(p_kw, q_kvar, v0_pu)
        with np.errstate(invalid="ignore"):
            return np.where(u > 0, np.sqrt(np.maximum(u, 0.0)), np.nan)

    # ------------------------------------------------------------------ matrices
    def common_path_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense ``R`` and ``X`` [ohm], shape ``(n_bus, n_bus)``, in ``feeder.bus`` order.

        Without ratios ``R[i, j]`` is the sum of ``r`` over the branches common to the paths
        of buses ``i`` and ``j`` from the substation (symmetric, zero row and column at the
        slack); with ratios the entries carry the gains ``g_i e_k / g_d(k)`` (not symmetric).
        Then ``U = gain U0 - 2 (R p + X q) / (1000 base_kv^2)``. Memory ``16 n^2`` bytes.
        """
        f = self.feeder
        t = self.path
        tw = t.T.multiply(self.gain[None, :])  # (n_branch, n_bus): g_j for bus j
        r = (t.multiply((self._w * f.r_ohm)[None, :]) @ tw).T
        x = (t.multiply((self._w * f.x_ohm)[None, :]) @ tw).T
        return np.asarray(r.toarray()), np.asarray(x.toarray())

    def common_path_rows(self, rows) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``R[rows, :]`` and ``X[rows, :]`` [ohm] without forming the dense matrices.

        A sparse product over the paths of the chosen buses only: what the controller needs
        each minute (the control bus) at a cost independent of ``n_bus**2``.
        """
        idx = np.atleast_1d(np.asarray(rows, dtype=np.int64))
        key = tuple(idx.tolist())
        hit = self._rows_cache.get(key)
        if hit is None:  # constant for the instance: computed once per set of rows
            tw_rows = self._path_csc[:, idx].multiply(self.gain[idx][None, :])  # (n_branch, k)
            a_r, a_x = self._weighted_paths
            hit = ((a_r @ tw_rows).T.toarray(), (a_x @ tw_rows).T.toarray())
            for arr in hit:
                arr.setflags(write=False)
            self._rows_cache[key] = hit
        return hit

    @functools.cached_property
    def _rows_cache(self) -> dict:
        return {}

    @functools.cached_property
    def _weighted_paths(self):
        """``path * (w r)`` and ``path * (w x)`` (sparse, constant for the instance)."""
        f = self.feeder
        a_r = sp.csr_matrix(self.path.multiply((self._w * f.r_ohm)[None, :]))
        a_x = sp.csr_matrix(self.path.multiply((self._w * f.x_ohm)[None, :]))
        return a_r, a_x

    @functools.cached_property
    def _path_csc(self):
        """The transposed path matrix in column-sliceable form, ``(n_branch, n_bus)``."""
        return sp.csc_matrix(self.path.T)

    def sensitivities(
        self, v_pu=None, *, v0_pu: float = 1.0, rows=None
    ) -> tuple[np.ndarray, np.ndarray]:
        r"""Voltage-magnitude sensitivities ``dV/dP`` [p.u./kW] and ``dV/dQ`` [p.u./kvar].

        Parameters
        ----------
        v_pu : array_like, shape ``(n_bus,)``, optional
            Operating point: the bus voltage magnitudes [p.u.] the derivative of ``V =
            sqrt(U)`` is taken at (for example the last Newton-Raphson solution, or
            ``self.voltages(p, q)`` for the exact derivative of the surrogate at ``(p, q)``).
            Default: the no-load point ``V_j = v0_pu sqrt(gain_j)`` (a flat ``v0_pu`` profile
            without ratios).
        v0_pu : float, optional
            Substation voltage for the default operating point [p.u.].
        rows : array_like of int, optional
            Positions (in ``feeder.bus`` order) of the buses whose voltage sensitivities are
            wanted; default all. With rows only those rows are computed (sparse, cheap).

        Returns
        -------
        dv_dp, dv_dq : ndarray, shape ``(n_bus, n_bus)`` (or ``(len(rows), n_bus)``)
            ``dv_dp[j, i] = dV_j / dp_i = -R[j, i] / (1000 base_kv^2 V_j)`` for a *load*
            increase at bus ``i`` (an injection has the opposite sign); likewise ``dv_dq`` with
            ``X``. Dense (``8 n^2`` bytes each).

        Notes
        -----
        From ``U_j = ... - 2 (R p + X q)_j / (1000 V_base^2)`` and ``dV = dU / (2 V)``. At the
        no-load point the loss terms of the full DistFlow equations have zero derivative, so
        these are then the exact sensitivities of the nonlinear power flow; at a loaded point
        they miss the marginal losses' contribution (they underestimate |dV/dP| by up to 17 %
        and |dV/dQ| by up to 21 % on the 33-bus feeder under its standard load, see the tests).
        """
        n = self.feeder.n_bus
        if v_pu is None:
            v = v0_pu * np.sqrt(self.gain)
        else:
            v = np.asarray(v_pu, dtype=float).reshape(-1)
            if v.shape != (n,) or not np.all(np.isfinite(v) & (v > 0)):
                raise ValueError(f"v_pu must be {n} positive finite voltages")
        if rows is None:
            r, x = self.common_path_matrices()
        else:
            rows = np.atleast_1d(np.asarray(rows, dtype=np.int64))
            r, x = self.common_path_rows(rows)
            v = v[rows]
        scale = -1.0 / (1000.0 * self.feeder.base_kv**2 * v)[:, None]
        return r * scale, x * scale


def surrogate_error(v_nr, v_lin, bus=None) -> dict:
    """Error of the linear surrogate against the nonlinear power flow.

    Parameters
    ----------
    v_nr : array_like
        Newton-Raphson voltage magnitudes [p.u.], shape ``(n_bus,)`` (or ``(m, n_bus)`` for
        several cases).
    v_lin : array_like
        Surrogate voltages [p.u.], same shape.
    bus : array_like of int, optional
        Bus numbers aligned to the last axis (``feeder.bus``). Default ``1 .. n`` (Baran & Wu
        numbering when the buses are in order).

    Returns
    -------
    dict
        ``max_abs_pu`` (largest ``|v_lin - v_nr|``), ``mean_abs_pu``, ``worst_bus`` (bus
        number of the largest error), ``max_signed_pu`` (``v_lin - v_nr`` there: positive =
        the surrogate overestimates), ``v_min_nr_pu``, ``v_min_lin_pu`` (the surrogate's
        error on the minimum voltage is ``v_min_lin_pu - v_min_nr_pu``).

    Raises
    ------
    ValueError
        On a shape mismatch or non-finite voltages.
    """
    a = np.asarray(v_nr, dtype=float)
    b = np.asarray(v_lin, dtype=float)
    if a.shape != b.shape or a.size == 0:
        raise ValueError(f"v_nr and v_lin must have the same non-empty shape: {a.shape}, {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("voltages must be finite (a failed power flow gives nan)")
    n = a.shape[-1]
    bus = np.arange(1, n + 1) if bus is None else np.asarray(bus).reshape(-1)
    if bus.shape != (n,):
        raise ValueError(f"bus has {bus.size} entries, voltages have {n}")
    d = b - a
    k = int(np.argmax(np.abs(d)))
    return {
        "max_abs_pu": float(np.abs(d).max()),
        "mean_abs_pu": float(np.abs(d).mean()),
        "worst_bus": int(bus[k % n]),
        "max_signed_pu": float(d.reshape(-1)[k]),
        "v_min_nr_pu": float(a.min()),
        "v_min_lin_pu": float(b.min()),
    }
