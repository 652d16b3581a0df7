"""Where the houses sit on the feeder and how their loads and the PV are scaled per bus.

The paper (section 2) connects 100 houses to the 33-bus feeder and scales, per bus, the power
of the connected houses so that their peak is 80 % of the bus's nominal apparent power, and the
PV so that its nameplate is 70 % of that apparent power (3.19 MW in all). A bus's nominal
apparent power is the apparent power of its standard Baran & Wu load (they sum to 4548.5 kVA,
the paper's 4.55 MVA).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


def assign_houses(load_buses: np.ndarray, n_houses: int, extra_buses: list[int]) -> np.ndarray:
    """Bus of every house, houses numbered 1..n_houses in bus order.

    Parameters
    ----------
    load_buses : numpy.ndarray of int
        The feeder's load buses in order (2..33 for the 33-bus feeder).
    n_houses : int
        Number of houses.
    extra_buses : list of int
        Buses that take one house more than the others, in order of preference, when
        ``n_houses`` is not a multiple of the number of load buses. Buses not listed follow
        in descending bus number.

    Returns
    -------
    numpy.ndarray of int, shape (n_houses,)
        ``bus[i]`` is the bus of house ``i + 1``.

    Notes
    -----
    Every load bus gets ``n_houses // n_load`` houses and the first ``n_houses % n_load`` buses of
    the preference order one more. For 100 houses on the 33-bus feeder: 3 on each load bus and
    4 on buses 33, 30, 24 and 25 (bus 33 as in the paper; 30, 24 and 25 carry the largest
    standard loads).
    """
    load_buses = np.asarray(load_buses, dtype=np.int64)
    n_load = len(load_buses)
    base, rest = divmod(int(n_houses), n_load)
    order = [b for b in extra_buses if b in set(load_buses.tolist())]
    order += [int(b) for b in sorted(load_buses.tolist(), reverse=True) if b not in order]
    counts = {int(b): base for b in load_buses}
    for b in order[:rest]:
        counts[b] += 1
    return np.repeat(load_buses, [counts[int(b)] for b in load_buses])


def house_load_scale(
    bus_of_house: np.ndarray,
    bus: np.ndarray,
    s_kva: np.ndarray,
    peak_share: float,
    house_peak_kw: float,
    power_factor: float,
) -> np.ndarray:
    """Per-bus factor that scales the summed house power to the bus's capacity.

    Parameters
    ----------
    bus_of_house : numpy.ndarray of int
        Bus of every house.
    bus : numpy.ndarray of int
        The feeder's bus numbers.
    s_kva : numpy.ndarray
        Nominal apparent power of every bus [kVA].
    peak_share : float
        Share of the bus apparent power that the bus's houses reach at their peak (0.8).
    house_peak_kw : float
        Reference peak real power of one house [kW].
    power_factor : float
        Load power factor (0.9).

    Returns
    -------
    numpy.ndarray, shape (n_bus,)
        ``scale[b]`` multiplies the summed real power of the houses on bus ``b``; 0 where a bus
        has no houses.

    Notes
    -----
    .. math:: k_b = \\frac{\\text{share} \\cdot S_b \\cdot \\text{pf}}{n_b \\, P_{peak}}

    so that :math:`n_b` houses at their reference peak :math:`P_{peak}` draw
    :math:`\\text{share} \\cdot S_b` of apparent power at power factor pf.
    """
    bus = np.asarray(bus)
    index = {int(b): i for i, b in enumerate(bus)}
    n_b = np.zeros(len(bus))
    for b in np.asarray(bus_of_house):
        n_b[index[int(b)]] += 1
    scale = np.zeros(len(bus))
    has = n_b > 0
    scale[has] = peak_share * np.asarray(s_kva)[has] * power_factor / (n_b[has] * house_peak_kw)
    return scale


def bus_loads(
    p_house_kw: np.ndarray,
    bus_index_of_house: np.ndarray,
    scale: np.ndarray,
    power_factor: float,
    q_house_kvar: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Scaled per-bus real and reactive house load.

    Parameters
    ----------
    p_house_kw : numpy.ndarray
        Real power of every house [kW].
    bus_index_of_house : numpy.ndarray of int
        Index (into the feeder's bus array) of every house's bus.
    scale : numpy.ndarray
        Per-bus scale from :func:`house_load_scale`.
    power_factor : float
        Load power factor; Q = P tan(arccos pf) where the houses' reactive power is not given.
    q_house_kvar : numpy.ndarray, optional
        Reactive power of every house [kvar], as each house reports it; scaled as its real
        power is.

    Returns
    -------
    p_load_kw, q_load_kvar : numpy.ndarray, shape (n_bus,)
    """
    p = np.bincount(bus_index_of_house, weights=p_house_kw, minlength=len(scale)) * scale
    if q_house_kvar is None:
        return p, p * np.tan(np.arccos(power_factor))
    return p, np.bincount(bus_index_of_house, weights=q_house_kvar, minlength=len(scale)) * scale


@dataclass(frozen=True)
class HouseLoading:
    """The houses' place on the feeder and the scaling of their load: what the grid, the
    controller, the pre-run check and the study's loading all take from one call
    (:func:`house_loading`).

    Attributes
    ----------
    bus_index : numpy.ndarray of int, shape (n_houses,)
        Index into the feeder's bus array of every house's bus.
    scale : numpy.ndarray, shape (n_bus,)
        Per-bus scale (:func:`house_load_scale`).
    power_factor : float
        Load power factor (``grid.power_factor``).
    """

    bus_index: np.ndarray
    scale: np.ndarray
    power_factor: float

    @property
    def house_scale(self) -> np.ndarray:
        """The scale of every house's bus, shape (n_houses,)."""
        return self.scale[self.bus_index]

    def bus_loads(
        self, p_house_kw: np.ndarray, q_house_kvar: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Scaled per-bus real and reactive house load [kW, kvar] (:func:`bus_loads`)."""
        return bus_loads(p_house_kw, self.bus_index, self.scale, self.power_factor, q_house_kvar)


def house_loading(
    scenario: dict[str, Any], feeder: Any, house_bus: np.ndarray, house_peak_kw: float | None = None
) -> HouseLoading:
    """The houses' loading of a scenario's feeder (:class:`HouseLoading`).

    Parameters
    ----------
    scenario : dict
        A validated scenario (``houses.peak_share_of_bus``, ``houses.house_peak_kw``,
        ``grid.power_factor``).
    feeder : pvcosim.grid.feeders.Feeder
        Its feeder (``bus``, ``s_kva``).
    house_bus : numpy.ndarray of int
        The bus of every house (:attr:`pvcosim.plan.Plan.house_bus`).
    house_peak_kw : float, optional
        The reference peak of one house [kW]; ``houses.house_peak_kw`` by default (1 gives
        the scale per kW of peak, as the study's calibration takes it).
    """
    h = scenario["houses"]
    pf = float(scenario["grid"]["power_factor"])
    peak = h["house_peak_kw"] if house_peak_kw is None else house_peak_kw
    index = {int(b): i for i, b in enumerate(feeder.bus)}
    bus_index = np.array([index[int(b)] for b in house_bus], dtype=np.int64)
    scale = house_load_scale(house_bus, feeder.bus, feeder.s_kva, h["peak_share_of_bus"], peak, pf)
    return HouseLoading(bus_index, scale, pf)
