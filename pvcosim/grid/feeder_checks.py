"""What makes a feeder's data usable: every problem of a :class:`~pvcosim.grid.feeders.Feeder`.

:func:`feeder_problems` is what :meth:`Feeder.validate` returns: array shapes, unique bus
numbers, the slack, unknown buses and self-loops in branches, duplicate (parallel) branches,
finite non-negative impedances that are not both zero and at most :data:`R_X_MAX_OHM`, finite
loads of at most :data:`LOAD_MAX_KVA` (kW and kvar), zero load at the slack, positive bases,
and that the branches form a tree spanning every bus. The checks read only the feeder's
fields, so this module imports nothing of the feeder's.
"""

from __future__ import annotations

from collections import deque

import numpy as np

#: Largest standard load of a bus, in kW and in kvar (1 GW): beyond any distribution bus, so
#: a larger one is a typo or a unit error (W for kW).
LOAD_MAX_KVA = 1e6
#: Largest series resistance or reactance of a branch [ohm]: 100 km of the thinnest overhead
#: conductor is about 100 ohm.
R_X_MAX_OHM = 1000.0


def feeder_problems(feeder) -> list[str]:
    """Every problem found in a feeder's data (:meth:`pvcosim.grid.feeders.Feeder.validate`).

    Parameters
    ----------
    feeder : pvcosim.grid.feeders.Feeder
        The feeder to check.

    Returns
    -------
    list of str
        One message per problem; empty when the feeder is usable.
    """
    if feeder.bus.size == 0:
        return ["feeder has no buses"]
    problems = _bus_problems(feeder)
    if problems and any("shape" in p for p in problems):
        return problems  # branch-wise checks below need consistent shapes
    problems += _branch_problems(feeder)
    problems += _tree_problems(feeder)
    return problems


def _bus_problems(feeder) -> list[str]:
    """The bases, the per-bus and per-branch array shapes, the loads and the slack."""
    problems: list[str] = []
    n = feeder.bus.size
    if not (np.isfinite(feeder.base_kv) and feeder.base_kv > 0):
        problems.append(f"base_kv must be positive, got {feeder.base_kv}")
    if not (np.isfinite(feeder.base_mva) and feeder.base_mva > 0):
        problems.append(f"base_mva must be positive, got {feeder.base_mva}")
    for f in ("p_kw", "q_kvar"):
        a = getattr(feeder, f)
        if a.shape != (n,):
            problems.append(f"{f} has shape {a.shape}, expected ({n},) like bus")
        elif not np.all(np.isfinite(a)):
            problems.append(f"{f} is not finite at bus(es) {feeder.bus[~np.isfinite(a)].tolist()}")
        elif np.any(big := np.abs(a) > LOAD_MAX_KVA):
            i = int(np.flatnonzero(big)[0])
            unit = {"p_kw": "kW", "q_kvar": "kvar"}[f]
            problems.append(
                f"bus {feeder.bus[i]}: {f} = {a[i]:g} {unit} is larger than {LOAD_MAX_KVA:g} "
                f"{unit} in magnitude (1 GW: no distribution bus carries that; "
                f"{int(big.sum())} bus(es) in all)"
            )
    nb = feeder.from_bus.size
    for f in ("to_bus", "r_ohm", "x_ohm"):
        a = getattr(feeder, f)
        if a.shape != (nb,):
            problems.append(f"{f} has shape {a.shape}, expected ({nb},) like from_bus")
    uniq, counts = np.unique(feeder.bus, return_counts=True)
    if np.any(counts > 1):
        problems.append(f"duplicate bus numbers: {uniq[counts > 1].tolist()}")
    if feeder.slack_bus not in set(feeder.bus.tolist()):
        problems.append(f"slack bus {feeder.slack_bus} is not in bus")
    elif feeder.p_kw.shape == (n,) and feeder.q_kvar.shape == (n,):
        i = int(np.flatnonzero(feeder.bus == feeder.slack_bus)[0])
        if feeder.p_kw[i] != 0 or feeder.q_kvar[i] != 0:
            problems.append(f"slack bus {feeder.slack_bus} carries a load; it must be 0")
    return problems


def _branch_problems(feeder) -> list[str]:
    """Each branch's ends and impedance, then parallel branches."""
    problems: list[str] = []
    known = set(feeder.bus.tolist())
    nb = feeder.from_bus.size
    for k in range(nb):
        f, t = int(feeder.from_bus[k]), int(feeder.to_bus[k])
        label = f"branch {k} ({f}-{t})"
        for end in (f, t):
            if end not in known:
                problems.append(f"{label}: unknown bus {end}")
        if f == t:
            problems.append(f"{label}: connects a bus to itself")
        r, x = feeder.r_ohm[k], feeder.x_ohm[k]
        if not (np.isfinite(r) and np.isfinite(x)):
            problems.append(f"{label}: impedance not finite (r={r}, x={x})")
        elif r < 0 or x < 0:
            problems.append(f"{label}: negative impedance (r={r} ohm, x={x} ohm)")
        elif r == 0 and x == 0:
            problems.append(f"{label}: zero impedance (r = x = 0)")
        elif max(r, x) > R_X_MAX_OHM:
            problems.append(
                f"{label}: impedance r={r:g} ohm, x={x:g} ohm beyond {R_X_MAX_OHM:g} ohm "
                "(no line or cable of a distribution feeder has that much)"
            )
    pairs = {}
    for k in range(nb):
        key = tuple(sorted((int(feeder.from_bus[k]), int(feeder.to_bus[k]))))
        pairs.setdefault(key, []).append(k)
    for key, ks in pairs.items():
        if len(ks) > 1:
            problems.append(f"parallel branches between buses {key[0]} and {key[1]}: {ks}")
    return problems


def _tree_problems(feeder) -> list[str]:
    """Radial (``n_branch == n_bus - 1``) and connected: every bus reachable from the slack."""
    problems: list[str] = []
    n, nb = feeder.bus.size, feeder.from_bus.size
    known = set(feeder.bus.tolist())
    if nb != n - 1:
        problems.append(
            f"not radial: {nb} branches for {n} buses (a tree has {n - 1}); open the tie switches"
        )
    # connectivity from the slack (breadth-first over known buses)
    adj: dict[int, list[int]] = {b: [] for b in known}
    for f, t in zip(feeder.from_bus.tolist(), feeder.to_bus.tolist(), strict=True):
        if f in known and t in known and f != t:
            adj[f].append(t)
            adj[t].append(f)
    if feeder.slack_bus in known:
        seen = {feeder.slack_bus}
        queue = deque([feeder.slack_bus])
        while queue:
            b = queue.popleft()
            for nbh in adj[b]:
                if nbh not in seen:
                    seen.add(nbh)
                    queue.append(nbh)
        missing = sorted(known - seen)
        if missing:  # a loop with every bus reached is already reported as not radial
            problems.append(f"not connected: buses unreachable from the slack: {missing}")
    return problems
