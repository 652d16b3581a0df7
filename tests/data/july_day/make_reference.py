"""Write july_day.npz: the synthetic July day of seeds 7 and 2019 as the generator of commit
f5c42f5 (before it learnt the seasons) makes it, the reference of
tests/test_weather_seasons.py::test_july_15_keeps_the_july_normals_and_the_july_day_is_unchanged.

Run with that commit's code first on the path::

    git worktree add ../f5c42f5 f5c42f5
    PYTHONPATH=../f5c42f5 .venv/bin/python tests/data/july_day/make_reference.py
    git worktree remove ../f5c42f5
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pvcosim.weather.synthetic import synthetic_tucson_day

FIELDS = ("ghi_w_m2", "dni_w_m2", "dhi_w_m2", "t_out_c", "rh_pct", "t_mains_c")
SEEDS = (7, 2019)

if __name__ == "__main__":
    out = {}
    for seed in SEEDS:
        w = synthetic_tucson_day(seed)
        for n in FIELDS:
            out[f"{n}_{seed}"] = np.asarray(getattr(w, n), "<f8")
    np.savez_compressed(Path(__file__).with_name("july_day.npz"), **out)
