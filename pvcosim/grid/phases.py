"""Houses and PV on the phases of a three-phase feeder, and the voltage unbalance.

On an OpenDSS feeder every house sits on one phase of a load bus (:func:`assign_phases`), and
its PV on the same phase; the houses of a bus are scaled to the bus's capacity as on the
paper's feeder (:func:`pvcosim.grid.placement.house_load_scale`), and that capacity is shared
among the phases that carry houses in proportion to the feeder's own spot loads on them
(:class:`NodeLoading`). With ``grid.house_phases = "balanced"`` a bus's load is instead spread
over its phases in those proportions (a balanced feeder stays balanced: the check of the
OpenDSS engine against pvcosim's Newton-Raphson).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pvcosim.rand import entity_rng

__all__ = ["HOUSE_PHASES", "NodeLoading", "assign_phases", "node_loading", "voltage_unbalance_pct"]

#: The values of ``grid.house_phases``.
HOUSE_PHASES = ("auto", "single", "balanced")


def assign_phases(
    house_bus: np.ndarray, bus: np.ndarray, shares: np.ndarray, seed: int
) -> np.ndarray:
    """The phase (0, 1, 2 for a, b, c) of every house.

    Parameters
    ----------
    house_bus : numpy.ndarray of int, shape (n_houses,)
        Bus of every house.
    bus : numpy.ndarray of int, shape (n_bus,)
        The feeder's bus ids.
    shares : numpy.ndarray, shape (n_bus, 3)
        Each phase's share of a bus's spot load (rows of load buses sum to 1).
    seed : int
        The scenario seed.

    Returns
    -------
    numpy.ndarray of int, shape (n_houses,)

    Notes
    -----
    A bus's :math:`n` houses are shared among its phases by the largest-remainder rule on
    :math:`n\\,w_p` (ties to the earlier phase), and which house gets which phase is a
    permutation drawn from the stream ``"house_phase"`` of the scenario seed and the bus id:
    the same houses on the same phases whatever the pools or hosts.
    """
    house_bus = np.asarray(house_bus, dtype=np.int64)
    index = {int(b): i for i, b in enumerate(bus)}
    phase = np.zeros(len(house_bus), dtype=np.int64)
    for b in np.unique(house_bus):
        rows = np.flatnonzero(house_bus == b)
        w = np.asarray(shares[index[int(b)]], dtype=float)
        exact = len(rows) * w
        counts = np.floor(exact).astype(int)
        rest = len(rows) - counts.sum()
        order = np.lexsort((np.arange(3), -(exact - counts)))
        counts[order[:rest]] += 1
        draw = np.repeat(np.arange(3), counts)
        phase[rows] = entity_rng(seed, int(b), "house_phase").permutation(draw)
    return phase


@dataclass(frozen=True)
class NodeLoading:
    """How the per-bus loads and PV of a step go onto the phases.

    Attributes
    ----------
    house_node : numpy.ndarray of int, shape (n_houses,) or None
        ``3 * bus_index + phase`` of every house; None where each bus's load is spread.
    node_scale : numpy.ndarray, shape (n_bus, 3)
        With ``house_node``: the scale of the summed power of the houses on each node (the
        bus's scale times the bus's houses over the node's, times the node's weight).
    weight : numpy.ndarray, shape (n_bus, 3)
        The share of each phase in its bus's load and PV (rows sum to 1 where a bus has
        houses).
    """

    house_node: np.ndarray | None
    node_scale: np.ndarray
    weight: np.ndarray

    def node_loads(
        self,
        p_house_kw: np.ndarray,
        q_house_kvar: np.ndarray,
        p_bus_kw: np.ndarray,
        q_bus_kvar: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The houses' load per bus and phase [kW], [kvar], shape (n_bus, 3).

        ``p_bus_kw``/``q_bus_kvar`` are the bus sums of the same step (spread by
        :attr:`weight` where houses sit on no single phase)."""
        if self.house_node is None:
            return p_bus_kw[:, None] * self.weight, q_bus_kvar[:, None] * self.weight
        n = self.node_scale.size
        p = np.bincount(self.house_node, weights=p_house_kw, minlength=n)
        q = np.bincount(self.house_node, weights=q_house_kvar, minlength=n)
        shape = self.node_scale.shape
        return p.reshape(shape) * self.node_scale, q.reshape(shape) * self.node_scale

    def node_pv(self, p_pv_bus_kw: np.ndarray) -> np.ndarray:
        """A bus's PV on the phases of its houses [kW], shape (n_bus, 3)."""
        return p_pv_bus_kw[:, None] * self.weight


def node_loading(
    mode: str,
    bus_index: np.ndarray,
    bus_scale: np.ndarray,
    shares: np.ndarray,
    house_phase: np.ndarray,
) -> NodeLoading:
    """The :class:`NodeLoading` of a run.

    Parameters
    ----------
    mode : {"single", "balanced"}
        ``grid.house_phases`` as resolved ("auto" is "single" on an OpenDSS script,
        "balanced" on a pvcosim feeder).
    bus_index : numpy.ndarray of int, shape (n_houses,)
        Every house's bus index.
    bus_scale : numpy.ndarray, shape (n_bus,)
        The per-bus scale of the houses' power (:func:`pvcosim.grid.placement.house_load_scale`).
    shares : numpy.ndarray, shape (n_bus, 3)
        Each phase's share of its bus's spot load.
    house_phase : numpy.ndarray of int, shape (n_houses,)
        Every house's phase (:func:`assign_phases`).

    Notes
    -----
    With houses on single phases, node :math:`(b, p)` with :math:`n_{bp}` of the bus's
    :math:`n_b` houses gets the weight :math:`w_{bp} = s_{bp} / \\sum_{p': n_{bp'} > 0}
    s_{bp'}` and the scale :math:`k_{bp} = k_b\\, n_b\\, w_{bp} / n_{bp}`: at their reference
    peak the bus's houses draw the bus's capacity, as on a balanced feeder, shared among the
    phases they sit on in the proportions of the feeder's spot loads.
    """
    n_bus = len(bus_scale)
    if mode == "balanced":
        return NodeLoading(None, np.zeros((n_bus, 3)), np.asarray(shares, dtype=float))
    node = 3 * np.asarray(bus_index, dtype=np.int64) + np.asarray(house_phase, dtype=np.int64)
    n_node = np.bincount(node, minlength=3 * n_bus).reshape(n_bus, 3).astype(float)
    n_bus_h = n_node.sum(axis=1)
    s = np.where(n_node > 0, shares, 0.0)
    total = s.sum(axis=1, keepdims=True)
    weight = np.divide(s, total, out=np.zeros_like(s), where=total > 0)
    scale = np.divide(
        (bus_scale * n_bus_h)[:, None] * weight, n_node, out=np.zeros_like(s), where=n_node > 0
    )
    return NodeLoading(node, scale, weight)


def voltage_unbalance_pct(v_phasor_pu: np.ndarray) -> np.ndarray:
    """Voltage unbalance of every three-phase bus [%], NEMA's definition (ANSI C84.1).

    Parameters
    ----------
    v_phasor_pu : numpy.ndarray of complex, shape (n_bus, 3)
        Phase-to-neutral voltage phasors (any common base), NaN where a phase is absent.

    Returns
    -------
    numpy.ndarray, shape (n_bus,)
        NaN where a bus has fewer than three phases.

    Notes
    -----
    .. math:: \\mathrm{LVUR} = 100\\,\\frac{\\max_i |V_i - \\bar V|}{\\bar V}, \\quad
              V_i \\in \\{|V_a - V_b|, |V_b - V_c|, |V_c - V_a|\\}

    the largest deviation of a line-to-line voltage magnitude from their mean, over the mean.

    References
    ----------
    .. [1] ANSI C84.1-2020, Electric Power Systems and Equipment - Voltage Ratings (60 Hz),
       Annex D (voltage unbalance); NEMA MG 1, Part 14.36.
    """
    v = np.asarray(v_phasor_pu, dtype=complex)
    ll = np.abs(v - v[:, [1, 2, 0]])  # |Va-Vb|, |Vb-Vc|, |Vc-Va|
    mean = ll.mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return 100.0 * np.max(np.abs(ll - mean[:, None]), axis=1) / mean
