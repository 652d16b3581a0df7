"""A map of a feeder by phase: its branches as lines, its buses coloured by a value of each
phase (the day's highest voltage, say), one panel per phase.

The buses sit where the feeder's coordinate file puts them (OpenDSS's ``BusCoords``: the
``BusCoords.dat`` or ``*_BusXY.csv`` beside the script, ``bus, x, y`` a line), or, without
one, at their depth from the source (x) and their order in a depth-first walk (y).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from pvcosim.grid.feeders import Feeder

__all__ = ["bus_coordinates", "phase_map"]


def bus_coordinates(feeder: Feeder, names: tuple[str, ...], folder: Path | None) -> np.ndarray:
    """``(n_bus, 2)`` coordinates of every bus (see the module).

    Parameters
    ----------
    feeder : Feeder
        The feeder (its branches place the buses a file does not).
    names : tuple of str
        The buses' names (OpenDSS's, lower case), in ``feeder.bus`` order.
    folder : Path, optional
        Where to look for the coordinate file (the script's folder).
    """
    xy = np.full((feeder.n_bus, 2), np.nan)
    index = {n: i for i, n in enumerate(names)}
    files = (
        sorted(folder.glob("*[Cc]oords*")) + sorted(folder.glob("*_BusXY.csv")) if folder else []
    )
    for path in files[:1]:
        for line in path.read_text(errors="replace").splitlines():
            parts = [p for p in re.split(r"[\s,]+", line.strip()) if p]
            if len(parts) >= 3 and parts[0].lower() in index:
                try:
                    xy[index[parts[0].lower()]] = float(parts[1]), float(parts[2])
                except ValueError:
                    continue
    missing = np.isnan(xy[:, 0])
    if missing.any():
        tree = _tree_layout(feeder)
        if missing.all():
            return tree
        # a bus the file leaves out (a regulator's far side): beside its neighbour
        xy = _fill_from_neighbours(feeder, xy)
    return xy


def _tree_layout(feeder: Feeder) -> np.ndarray:
    children: dict[int, list[int]] = {}
    for f, t in zip(feeder.from_bus.tolist(), feeder.to_bus.tolist(), strict=True):
        children.setdefault(f, []).append(t)
        children.setdefault(t, []).append(f)
    index = {int(b): i for i, b in enumerate(feeder.bus)}
    xy = np.zeros((feeder.n_bus, 2))
    seen, order = set(), 0
    stack = [(feeder.slack_bus, 0)]
    while stack:
        b, depth = stack.pop()
        if b in seen:
            continue
        seen.add(b)
        xy[index[b]] = depth, -order
        order += 1
        stack.extend((c, depth + 1) for c in reversed(children.get(b, [])) if c not in seen)
    return xy


def _fill_from_neighbours(feeder: Feeder, xy: np.ndarray) -> np.ndarray:
    index = {int(b): i for i, b in enumerate(feeder.bus)}
    for _ in range(feeder.n_bus):
        gaps = np.isnan(xy[:, 0])
        if not gaps.any():
            break
        for f, t in zip(feeder.from_bus.tolist(), feeder.to_bus.tolist(), strict=True):
            a, b = index[f], index[t]
            if gaps[b] and not np.isnan(xy[a, 0]):
                xy[b] = xy[a] + 10.0
            elif gaps[a] and not np.isnan(xy[b, 0]):
                xy[a] = xy[b] - 10.0
    return np.nan_to_num(xy)


def phase_map(axes, feeder: Feeder, xy: np.ndarray, values: np.ndarray, *, norm, cmap, title):
    """Draw one panel per phase on ``axes`` (three of them).

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        One per phase a, b, c.
    feeder : Feeder
    xy : numpy.ndarray, shape (n_bus, 2)
        :func:`bus_coordinates`.
    values : numpy.ndarray, shape (n_bus, 3)
        The value of every bus and phase, NaN where a bus has no such phase (drawn as a
        small grey dot).
    norm, cmap
        matplotlib's colour normalisation and map, shared by the panels.
    title : str
        Put before each panel's phase.

    Returns
    -------
    The last panel's scatter (for a colour bar).
    """
    from matplotlib.collections import LineCollection

    index = {int(b): i for i, b in enumerate(feeder.bus)}
    ends = zip(feeder.from_bus.tolist(), feeder.to_bus.tolist(), strict=True)
    segs = [(xy[index[f]], xy[index[t]]) for f, t in ends]
    sc = None
    for ph, ax in enumerate(axes):
        ax.add_collection(LineCollection(segs, colors="#bbbbbb", linewidths=0.8, zorder=1))
        v = values[:, ph]
        here = np.isfinite(v)
        ax.scatter(xy[~here, 0], xy[~here, 1], s=3, c="#dddddd", zorder=2)
        sc = ax.scatter(xy[here, 0], xy[here, 1], s=16, c=v[here], norm=norm, cmap=cmap,
                        zorder=3, edgecolors="none")  # fmt: skip
        ax.set_title(f"{title}: phase {'abc'[ph]}")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_aspect("equal", adjustable="datalim")
    return sc
