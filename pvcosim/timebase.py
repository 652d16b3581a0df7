"""The step lengths a run may have, checked in one place.

A run advances in steps of ``run.step_s`` seconds; step ``k`` covers the seconds
``[k, k + 1) * step_s`` from the scenario's minute 0 (integer time: ``t = k * step_s``, never an
accumulated float). The allowed lengths are the divisors of a minute and the whole minutes up to
a quarter of an hour that divide a day (not 7, 11, 13 or 14 minutes), so a step never straddles
a minute of the per-minute data (weather, occupancy, draws) nor a midnight, and a day is a whole
number of steps.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: The step lengths a run may have (``run.step_s``) [s].
STEP_S_ALLOWED: tuple[int, ...] = tuple(d for d in range(1, 61) if 60 % d == 0) + tuple(
    s for s in range(120, 901, 60) if 86_400 % s == 0
)


def check_step_s(step_s: Any, what: str = "step_s") -> int:
    """``step_s`` as an int; ValueError naming ``what``, the value and the allowed lengths if it
    is not one of :data:`STEP_S_ALLOWED` (a bool, a float or a string is not a step length)."""
    ok = isinstance(step_s, int | np.integer) and not isinstance(step_s, bool | np.bool_)
    if not ok or int(step_s) not in STEP_S_ALLOWED:
        allowed = ", ".join(map(str, STEP_S_ALLOWED))
        raise ValueError(
            f"{what} must be a divisor of 60 or a whole number of minutes up to 900 that "
            f"divides a day [s], one of {allowed}; got {step_s!r}"
        )
    return int(step_s)
