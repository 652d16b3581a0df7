"""What the figures of a run that did not finish say about it: where its data end
(:func:`aborted_note`, drawn above every figure), what of its folder is partial
(:func:`partial_note`), and :class:`NothingRecorded` for a folder that holds no step.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from pvcosim.scenario_keys import setting


def aborted_note(d: str | Path) -> str | None:
    """``"run aborted at minute k of n"`` for a folder whose manifest says it was aborted
    (``k``: the first minute its tables do not hold; ``n`` the minutes planned, ``of a-b``
    their span for a run that starts at minute ``a`` > 0), else None."""
    import pyarrow.parquet as pq

    d = Path(d)
    try:
        manifest = json.loads((d / "manifest.json").read_text())
    except (OSError, ValueError):
        return None
    if manifest.get("status") != "aborted":
        return None
    run = manifest.get("scenario", {}).get("run", {})
    planned = int(run.get("days") or 0) * 1440 or int(run.get("minutes") or 0)
    path = d / "system.parquet"
    files = sorted(path.glob("day-*.parquet")) if path.is_dir() else [path]
    k = start = int(run.get("start_minute") or 0)  # nothing recorded: the first one planned
    if files and files[-1].exists():
        cols = [c for c in ("minute", "t_s") if c in pq.read_schema(files[-1]).names]
        t = pq.read_table(files[-1], columns=cols).to_pandas()
        if len(t):
            step_s = int(setting(manifest.get("scenario", {}), "run.step_s"))
            last_s = float(t["t_s"].max()) if "t_s" in t.columns else 60.0 * t["minute"].max()
            k = int((last_s + step_s) // 60)
    of = (f" of {start}-{start + planned}" if start else f" of {planned}") if planned else ""
    return f"run aborted at minute {k}{of} (manifest.json: abort_reason): the data end there"


class NothingRecorded(ValueError):
    """A results folder whose tables hold no step (a run stopped before its first recorded
    minute): there is nothing to draw. The message says so, naming the folder."""


def partial_note(d: str | Path) -> str | None:
    """One line saying what is partial in an aborted run's folder (None: not aborted): where
    the data end (:func:`aborted_note`), the last recorded day, from when to when it holds
    steps, and, for a run of several days, whether the daily figures (``year01``, ``year02``,
    from ``days.csv``) have it: a day the recorder did not end has no row there, so they
    leave it out, while the heatmap (``year03``) shows it as far as it goes."""
    import pyarrow.parquet as pq

    from pvcosim.results.tables import day_of_file

    d = Path(d)
    note = aborted_note(d)
    files = sorted((d / "system.parquet").glob("day-*.parquet"))
    if note is None or not files:
        return None
    names = pq.read_schema(files[-1]).names
    t = pq.read_table(files[-1], columns=[c for c in ("minute", "t_s") if c in names])
    t_s = t.column("t_s").to_numpy() if "t_s" in names else 60 * t.column("minute").to_numpy()
    if not len(t_s):
        return None
    day = day_of_file(files[-1])
    step_s = int(setting(_manifest_scenario(d), "run.step_s"))
    first_min = (float(t_s.min()) / 60.0) - 1440 * day
    end_min = (float(t_s.max()) + step_s) / 60.0 - 1440 * day
    line = (f"{note}; the last day recorded, day {day}, holds {_hhmm(first_min)}-"
            f"{_hhmm(end_min)} ({len(np.unique(t_s)) * step_s / 60.0:g} min)")  # fmt: skip
    if len(files) > 1:
        rows = pd.read_csv(d / "days.csv")["day"] if (d / "days.csv").exists() else []
        if day in set(rows):
            line += ": its row of days.csv (year01, year02) covers only those"
        else:
            line += (": year03 shows it so far; year01 and year02 leave it out (days.csv has a "
                     "row for each day that ended)")  # fmt: skip
    return line


def _manifest_scenario(d: Path) -> dict[str, Any]:
    return json.loads((d / "manifest.json").read_text()).get("scenario", {})


def _hhmm(minute: float) -> str:
    """Minutes from a day's midnight as ``HH:MM`` (``24:00`` the next midnight)."""
    return f"{int(minute // 60):02d}:{int(minute % 60):02d}"
