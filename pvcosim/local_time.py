"""The local time of a run's steps, as the API's tables and every figure show it.

A run's minute 0 is midnight of its weather's date in the weather's time zone (the ``start()``
of the weather :func:`pvcosim.weather.sources.load_weather` gives); a step's time is minute 0
plus its ``t_s`` (or its ``minute``). Read here for :class:`pvcosim.api.Results` and the
figures of :mod:`pvcosim.report` and :mod:`pvcosim.cases` alike.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd


@functools.cache
def start_time(weather_spec_json: str, seed: int) -> pd.Timestamp:
    """Local time (time-zone aware) of minute 0 of a run of this weather and seed.

    Parameters
    ----------
    weather_spec_json : str
        The scenario's ``weather`` table as JSON with sorted keys (hashable, so that the time
        is computed once per weather).
    seed : int
        The run's seed (``run.seed``).
    """
    from pvcosim.weather.sources import load_weather

    w = load_weather(json.loads(weather_spec_json), seed, 1440)
    return pd.Timestamp(w.start())


def scenario_start(scenario: Mapping[str, Any]) -> pd.Timestamp:
    """Local time (time-zone aware) of a scenario's minute 0."""
    spec = json.dumps(scenario["weather"], sort_keys=True)
    return start_time(spec, int(scenario["run"]["seed"]))


def run_start(d: str | Path) -> pd.Timestamp:
    """Local time (time-zone aware) of a results folder's minute 0."""
    scenario = json.loads((Path(d) / "manifest.json").read_text())["scenario"]
    return scenario_start(scenario)


def times(start: pd.Timestamp, minutes) -> pd.DatetimeIndex:
    """Local times of minutes from the scenario's minute 0 (``minute`` or ``t_s / 60``)."""
    return pd.DatetimeIndex(start + pd.to_timedelta(np.asarray(minutes, float) * 60.0, unit="s"))


def days_table(d: str | Path, start: pd.Timestamp) -> pd.DataFrame:
    """A results folder's ``days.csv`` (the metrics of every day: counts, extremes and energies
    [kWh]), indexed by the local date of each day (``start``: the run's minute 0)."""
    df = pd.read_csv(Path(d) / "days.csv")
    df.index = pd.DatetimeIndex(start + pd.to_timedelta(df["day"] * 1440, unit="min"), name="date")
    return df
