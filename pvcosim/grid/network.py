"""The feeder of a scenario, whichever engine solves it.

``grid.feeder`` names a built-in pvcosim feeder (``ieee33``, ``ieee69``), a pvcosim feeder
file, a shipped OpenDSS feeder (``ieee13``, ``ieee34``, ``ieee123``) or a user's OpenDSS script
(a path ending in ``.dss``). Everything that takes the feeder as buses and branches (the
placement of the houses, the PV nameplates, the controller's feeder view, the LinDistFlow
surrogate) gets a :class:`~pvcosim.grid.feeders.Feeder`: for an OpenDSS script, its
positive-sequence feeder (:func:`pvcosim.grid.opendss.read_network`).
"""

from __future__ import annotations

from pathlib import Path

from pvcosim.grid.feeders import Feeder, get_feeder
from pvcosim.grid.opendss import DssNetwork, dss_script_of, read_network

__all__ = ["dss_network", "engine_of", "feeder", "house_phases_of", "is_dss"]


def is_dss(spec: str) -> bool:
    """Whether a ``grid.feeder`` value is an OpenDSS feeder (shipped or a script)."""
    return dss_script_of(spec) is not None


def dss_network(spec: str, base_dir: str | Path = ".") -> DssNetwork | None:
    """The compiled OpenDSS feeder of a ``grid.feeder`` value, None for a pvcosim feeder."""
    script = dss_script_of(spec, base_dir)
    return None if script is None else read_network(script)


def feeder(spec: str, base_dir: str | Path = ".") -> Feeder:
    """The feeder of a ``grid.feeder`` value as buses and branches (see the module)."""
    network = dss_network(spec, base_dir)
    return get_feeder(spec, base_dir) if network is None else network.feeder


def engine_of(grid: dict) -> str:
    """The engine a scenario's ``grid`` table resolves to: ``"opendss"`` or ``"pvcosim"``."""
    if grid["engine"] != "auto":
        return grid["engine"]
    return "opendss" if is_dss(grid["feeder"]) else "pvcosim"


def house_phases_of(grid: dict) -> str:
    """``grid.house_phases`` resolved: ``"single"`` or ``"balanced"``."""
    if grid["house_phases"] != "auto":
        return grid["house_phases"]
    return "single" if is_dss(grid["feeder"]) else "balanced"
