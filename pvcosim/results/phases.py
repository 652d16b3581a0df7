"""The metrics of the phases: the ANSI excursion per phase, the voltage unbalance and every
regulator's tap operations (docs/results.md, "Metrics"), accumulated step by step.

On the balanced engine every phase has the bus voltage and the unbalance is 0; on OpenDSS
each phase is its own (``v_a_pu``, ``v_b_pu``, ``v_c_pu`` of the grid's message, NaN where a
bus has no such phase).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["PHASE_FIELDS", "UNBALANCE_LIMIT_PCT", "PhaseMetrics"]

#: The grid's fields of the phases' voltages, phases a, b, c.
PHASE_FIELDS = ("v_a_pu", "v_b_pu", "v_c_pu")

#: The largest voltage unbalance ANSI C84.1-2020 Annex D recommends at the meter (no load) [%].
UNBALANCE_LIMIT_PCT = 3.0


class PhaseMetrics:
    """The phases' metrics of a run.

    Parameters
    ----------
    monitored_bus : int
        The bus whose per-phase excursion is named with it.
    step_s : int
        Length of a step [s] (the excursion is in p.u.-minutes).
    low_pu, high_pu : float
        The ANSI C84.1 range A band [p.u.].
    """

    def __init__(self, monitored_bus: int, step_s: int, low_pu: float, high_pu: float):
        self.monitored_bus = int(monitored_bus)
        self.minutes_per_step = step_s / 60.0
        self.low_pu, self.high_pu = low_pu, high_pu
        self.row: int | None = None
        self.feeder = np.zeros(3)  # excursion summed over the buses, per phase
        self.monitored = np.zeros(3)
        self.present = np.zeros(3, dtype=bool)
        self.present_monitored = np.zeros(3, dtype=bool)
        self.v_min = np.full(3, np.inf)
        self.v_max = np.full(3, -np.inf)
        self.unbalance_max, self.unbalance_bus = -np.inf, None
        self.unbalance_over = 0.0  # bus-minutes above the limit
        self.changes = {"taps": _Changes(), "capacitors": _Changes()}

    def add(self, grid: dict[str, Any]) -> None:
        """Take one recorded step of the grid's message."""
        if PHASE_FIELDS[0] not in grid:  # a results folder of before
            return
        bus = np.asarray(grid["bus"])
        if self.row is None:
            hit = np.flatnonzero(bus == self.monitored_bus)
            self.row = int(hit[0]) if hit.size else -1
        v = np.stack([np.asarray(grid[f], dtype=float) for f in PHASE_FIELDS], axis=1)
        v = v[bus != bus[0]]  # every bus but the substation
        row = self.row - 1 if self.row > 0 else None
        present = np.isfinite(v)
        dist = np.maximum(0.0, self.low_pu - v) + np.maximum(0.0, v - self.high_pu)
        dist = np.where(present, dist, 0.0) * self.minutes_per_step
        self.feeder += dist.sum(axis=0)
        self.present |= present.any(axis=0)
        if row is not None:
            self.monitored += dist[row]
            self.present_monitored |= present[row]
        self.v_min = np.fmin(self.v_min, np.nanmin(np.where(present, v, np.inf), axis=0))
        self.v_max = np.fmax(self.v_max, np.nanmax(np.where(present, v, -np.inf), axis=0))
        self._add_unbalance(bus, np.asarray(grid["unbalance_pct"], dtype=float))
        for field, changes in self.changes.items():
            changes.add(grid.get(field) or {})

    def _add_unbalance(self, bus: np.ndarray, u: np.ndarray) -> None:
        if not np.isfinite(u).any():
            return
        i = int(np.nanargmax(u))
        if u[i] > self.unbalance_max:
            self.unbalance_max, self.unbalance_bus = float(u[i]), int(bus[i])
        self.unbalance_over += float(np.sum(u > UNBALANCE_LIMIT_PCT)) * self.minutes_per_step

    def as_dict(self) -> dict[str, Any]:
        """The metrics (nothing where the grid's messages had no phases)."""
        if self.row is None:
            return {}
        out: dict[str, Any] = {}
        b = self.monitored_bus
        for i, ph in enumerate("abc"):
            here = bool(self.present[i])
            out[f"ansi_excursion_{ph}_pu_min"] = float(self.feeder[i]) if here else None
            out[f"ansi_excursion_bus{b}_{ph}_pu_min"] = (
                float(self.monitored[i]) if self.present_monitored[i] else None
            )
            out[f"v_min_{ph}_pu"] = float(self.v_min[i]) if here else None
            out[f"v_max_{ph}_pu"] = float(self.v_max[i]) if here else None
        seen = self.unbalance_bus is not None
        out["unbalance_max_pct"] = self.unbalance_max if seen else None
        out["unbalance_max_bus"] = self.unbalance_bus
        out["unbalance_over_limit_bus_min"] = self.unbalance_over
        out["tap_operations_by_regulator"] = dict(self.changes["taps"].count)
        out["capacitor_switchings_by_bank"] = dict(self.changes["capacitors"].count)
        return out


class _Changes:
    """How far each named value moved between recorded steps, summed (a regulator's tap
    steps, a capacitor's switchings); the first recorded step is the reference."""

    def __init__(self):
        self.last: dict[str, int] | None = None
        self.count: dict[str, int] = {}

    def add(self, values: dict[str, Any]) -> None:
        if self.last is None:
            self.count = dict.fromkeys(values, 0)
        else:
            for name, x in values.items():
                self.count[name] = self.count.get(name, 0) + abs(
                    int(x) - self.last.get(name, int(x))
                )
        self.last = {n: int(x) for n, x in values.items()}
