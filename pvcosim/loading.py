"""The feeder's loading: the houses' power scaled onto the feeder, measured and calibrated.

The grid scales the summed power of the houses on bus :math:`b` by
:math:`k_b = \\text{share}_{bus} S_b \\, \\text{pf} / (n_b H)`
(:func:`pvcosim.grid.placement.house_load_scale`, :math:`H` = ``houses.house_peak_kw``). The
paper scales each bus's houses so that their annual peaks are 80 % of its capacity (sec 2) and
reports its day at "~75 % of the feeder nominal capacity" (sec 4.3). One day cannot give an
annual peak, so pvcosim states the loading as the share of the feeder's capacity that the whole
building load's 15-minute peak reaches in Case 1 (:func:`peak_share`), and a study that
compares model options or weather days holds that share fixed: :func:`calibrated_house_peak_kw`
finds the :math:`H` that gives it.

Case 1's building load does not depend on the grid (the houses are constant-power loads) nor on
:math:`H` (which scales it onto the feeder only), so it is the houses alone under their own
thermostats: :func:`unit_load_kva` steps them in-process (:class:`pvcosim.houses.pool.HousePool`,
the class the building pools run, with their pre-warm-up and the run's warm-up) and the share
scales as :math:`1/H`:

.. math:: \\text{share}(H) = \\frac{\\max_t \\overline{S}_{15}(t)}{H \\sum_b S_b}, \\qquad
          \\overline{S}_{15}(t) = \\frac{1}{15} \\sum_{m=t-14}^{t}
          \\sum_i \\frac{k_{b(i)}(H{=}1)}{\\text{pf}} \\, p_i(m),

with :math:`p_i(m)` house :math:`i`'s electric power of minute :math:`m` [kW] (the mean of the
minute's steps) and the building load's apparent power :math:`P/\\text{pf}` (every house at the
load power factor, ``grid.power_factor``).

References
----------
.. [1] The paper pvcosim rebuilds (docs/paper.md), sections 2 (80 % of each bus's capacity at
   the annual peak) and 4.3 ("aggregate load close to (~75 % of) the feeder nominal capacity").
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The window of the peak [min]: a 15-minute demand interval, as utilities meter peaks.
PEAK_WINDOW_MIN = 15

#: The paper's day: the building load's 15-minute peak at 75 % of the feeder (sec 4.3).
PAPER_PEAK_SHARE = 0.75

#: The scenario tables the houses' Case 1 load depends on (:func:`unit_load_kva` reads no
#: other): the houses, the run's span and step, the weather, and the feeder's buses and power
#: factor for the scaling.
_LOAD_TABLES = ("houses", "run", "weather")


def peak_share(s_kva: np.ndarray, capacity_kva: float, window_min: int = PEAK_WINDOW_MIN) -> float:
    """Largest trailing ``window_min``-minute mean of an apparent power, over a capacity [-].

    Parameters
    ----------
    s_kva : numpy.ndarray, shape (minutes,)
        Apparent power of every minute [kVA].
    capacity_kva : float
        The feeder's nominal apparent power [kVA] (4548.5 for the IEEE 33-bus feeder).
    window_min : int, optional
        Window [min] (default 15). A series shorter than the window has no peak: NaN.

    Returns
    -------
    float
        :math:`\\max_t \\frac{1}{w} \\sum_{m=t-w+1}^{t} S(m) / S_{cap}`, as
        ``pandas.Series.rolling(w).mean().max()`` gives it.
    """
    s = np.asarray(s_kva, dtype=float)
    if len(s) < window_min or not capacity_kva > 0:
        return float("nan")
    return float(_window_means(s, window_min).max() / capacity_kva)


def _window_means(s: np.ndarray, window_min: int) -> np.ndarray:
    """The trailing ``window_min``-minute means of ``s``, one per window's last minute."""
    c = np.concatenate([[0.0], np.cumsum(s)])
    return (c[window_min:] - c[:-window_min]) / window_min


def _load_key(scenario: dict[str, Any]) -> str:
    g = scenario["grid"]
    key = {t: scenario[t] for t in _LOAD_TABLES}
    # a run's name and description change no house
    key["run"] = {k: v for k, v in key["run"].items() if k not in ("name", "description")}
    key["grid"] = {"feeder": g["feeder"], "base_dir": g.get("base_dir", "."),
                   "power_factor": g["power_factor"]}  # fmt: skip
    return json.dumps(key, sort_keys=True, default=str)


@functools.lru_cache(maxsize=64)
def _unit_load_cached(key: str) -> np.ndarray:
    part = json.loads(key)
    if part["houses"]["model"] == "energyplus":
        return _unit_load_in_child(key)
    return _unit_load(part)


def _unit_load_in_child(key: str) -> np.ndarray:
    """:func:`_unit_load` in a child Python (``python -m pvcosim.loading``, the key on its
    standard input, the array on its output): EnergyPlus states hold about 150 MB a house and
    the allocator keeps it after they are freed, so a study's 100-house pass left 11.7 GB in its
    process beside the run it started next; a child's memory goes back when it ends."""
    import io
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-P", "-m", "pvcosim.loading"], input=key.encode(),
                          capture_output=True, check=False)  # fmt: skip
    if proc.returncode != 0:
        err = proc.stderr.decode(errors="replace").strip().splitlines()
        raise ValueError(
            f"the loading pass of the EnergyPlus houses failed: {err[-1] if err else ''}"
        )
    return np.load(io.BytesIO(proc.stdout), allow_pickle=False)


def unit_load_kva(scenario: dict[str, Any]) -> np.ndarray:
    """Case 1's building load on the feeder at ``house_peak_kw = 1`` [kVA], minute by minute.

    Parameters
    ----------
    scenario : dict
        A validated scenario. Its houses are stepped as in Case 1 (their own thermostats, no
        command) over its pre-warm-up, warm-up and recorded minutes, whatever its controller;
        only its ``houses``, ``run`` and ``weather`` tables and the grid's feeder and power
        factor are read (the result is kept per process for those).

    Returns
    -------
    numpy.ndarray, shape (run.minutes,)
        :math:`\\sum_i k_{b(i)}(H{=}1) \\, p_i(m) / \\text{pf}` of every recorded minute: divide
        by ``houses.house_peak_kw`` for the apparent power the grid sees.
    """
    return _unit_load_cached(_load_key(scenario)).copy()


def _unit_load(part: dict[str, Any]) -> np.ndarray:
    from pvcosim.grid import placement
    from pvcosim.houses.pool import HousePool
    from pvcosim.interfaces import WEATHER_FIELDS
    from pvcosim.plan import feeder_of, house_bus_of
    from pvcosim.timebase import data_span, data_step, minute_bounds, steps_in
    from pvcosim.weather.sources import load_weather
    from pvcosim.weather.steps import weather_at_steps

    scenario = part  # decoded from its key: the caller's scenario is not shared
    run = scenario["run"]
    step_s = int(run["step_s"])
    feeder = feeder_of(scenario)
    hb = house_bus_of(scenario)
    per_kw = placement.house_loading(scenario, feeder, hb, house_peak_kw=1.0)
    weight = per_kw.house_scale / per_kw.power_factor
    b = minute_bounds(scenario)
    first, record_from = steps_in(b["first"], step_s), steps_in(b["record_from"], step_s)
    end = steps_in(b["end"], step_s)
    _, hi = data_span(b["prewarm_from"], b["end"] - b["prewarm_from"])
    weather = load_weather(dict(scenario["weather"]), run["seed"], hi)
    per_min = max(1, 60 // step_s)
    load = np.zeros(end - record_from)
    pool = HousePool(scenario, np.arange(1, len(hb) + 1), hb)
    try:
        chunk = max(1, 86_400 // step_s)
        for k0 in range(first, end, chunk):
            ks = np.arange(k0, min(k0 + chunk, end), dtype=np.int64)
            d = np.array([data_step(int(k), step_s) for k in ks], dtype=np.int64)
            at = weather_at_steps(weather, step_s, d)
            cols = {f: np.asarray(at[f], dtype=float) for f in WEATHER_FIELDS}
            for i, k in enumerate(ks):
                out = pool.step(int(k), {f: float(cols[f][i]) for f in WEATHER_FIELDS}, None)
                if k >= record_from:
                    load[k - record_from] = float(weight @ np.asarray(out["p_kw"], float))
    finally:
        pool.close()
    if step_s >= 60:  # a step of several minutes holds its power through each of them
        return np.repeat(load, step_s // 60)
    return load.reshape(-1, per_min).mean(axis=1)


@dataclass(frozen=True)
class Loading:
    """The loading of a scenario's Case 1 and the scaling that gives a wanted one.

    Attributes
    ----------
    house_peak_kw : float
        The scenario's ``houses.house_peak_kw`` [kW].
    peak_share : float
        Its Case 1 peak share at that scaling (:func:`peak_share`) [-].
    target_share : float
        The share asked for [-].
    calibrated_kw : float
        The ``houses.house_peak_kw`` that gives ``target_share`` [kW].
    peak_minute : int
        The recorded minute (from ``run.start_minute``) at which the 15-minute window of the
        peak ends.
    """

    house_peak_kw: float
    peak_share: float
    target_share: float
    calibrated_kw: float
    peak_minute: int


def calibrated_house_peak_kw(
    scenario: dict[str, Any], target_share: float = PAPER_PEAK_SHARE
) -> Loading:
    """The ``houses.house_peak_kw`` at which Case 1's 15-minute peak is ``target_share`` of
    the feeder.

    Parameters
    ----------
    scenario : dict
        A validated scenario (its houses as in Case 1, :func:`unit_load_kva`).
    target_share : float
        The wanted share of the feeder's capacity (default 0.75, the paper's day) [-].

    Returns
    -------
    Loading

    Raises
    ------
    ValueError
        ``target_share`` outside (0, 1], or fewer recorded minutes than the peak's window.

    Notes
    -----
    :math:`H^* = H \\, \\text{share}(H) / \\text{target}`: exact, as the share is
    proportional to :math:`1/H` (module docstring).
    """
    from pvcosim.plan import feeder_of

    if not 0 < target_share <= 1:
        raise ValueError(f"target_share must be in (0, 1], got {target_share}")
    minutes = int(scenario["run"]["minutes"])
    if minutes < PEAK_WINDOW_MIN:
        raise ValueError(
            f"the loading is calibrated on the {PEAK_WINDOW_MIN}-minute peak of the recorded "
            f"minutes, and run.minutes = {minutes} is shorter"
        )
    unit = unit_load_kva(scenario)
    capacity = float(np.sum(feeder_of(scenario).s_kva))
    h = float(scenario["houses"]["house_peak_kw"])
    unit_share = peak_share(unit, capacity)
    means = _window_means(unit, PEAK_WINDOW_MIN)
    return Loading(
        house_peak_kw=h,
        peak_share=unit_share / h,
        target_share=float(target_share),
        calibrated_kw=unit_share / float(target_share),
        peak_minute=int(np.argmax(means)) + PEAK_WINDOW_MIN - 1,
    )


__all__ = [
    "PAPER_PEAK_SHARE",
    "PEAK_WINDOW_MIN",
    "Loading",
    "calibrated_house_peak_kw",
    "peak_share",
    "unit_load_kva",
]


def _child_main() -> None:
    """``python -m pvcosim.loading``: :func:`_unit_load` of the key on standard input, as
    ``.npy`` on standard output (:func:`_unit_load_in_child`)."""
    import io
    import os
    import sys

    key = sys.stdin.read()
    out = os.dup(1)
    os.dup2(2, 1)  # whatever EnergyPlus prints goes to standard error, not into the array
    load = _unit_load(json.loads(key))
    buf = io.BytesIO()
    np.save(buf, load, allow_pickle=False)
    with os.fdopen(out, "wb") as f:
        f.write(buf.getvalue())


if __name__ == "__main__":
    _child_main()
