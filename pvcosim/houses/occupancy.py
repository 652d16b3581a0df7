"""Household size, active occupancy and domestic hot-water draw schedules.

Section 2.1.2 of the reproduced paper randomises each dwelling's occupancy "using the model
developed by [23], based on a first order time inhomogeneous Markov chain derived from
self-reported surveys" and links the end uses to the number of occupants. Reference [23] is

    Richardson, I., Thomson, M., Infield, D. (2008). A high-resolution domestic building
    occupancy model for energy demand simulations. Energy and Buildings 40(8), 1560-1566.

Richardson's transition matrices were fitted to the UK 2000 Time Use Survey and are not
available offline. This module builds a chain of the same form (states ``0 .. n_persons``
active occupants, one transition matrix per ten-minute slot of the day) whose marginal
reproduces a documented US weekday profile of the probability that a person is at home and
awake (:data:`HOURLY_AT_HOME`, :data:`HOURLY_ASLEEP`, from the American Time Use Survey).

Hot-water draws are events (showers, baths, sinks, dishwasher and clothes-washer fills)
started by active occupants, with daily volumes calibrated to the Building America House
Simulation Protocols (Wilson, Engebrecht Metzger, Horowitz & Hendron 2014, NREL/TP-5500-60988,
Table 11; the same coefficients as Hendron & Engebrecht 2010, NREL/TP-550-49246).

All randomness comes from :func:`pvcosim.rand.entity_rng` with streams ``"household"``,
``"occupancy"``, ``"dhw_draws"`` and ``"dhw_draws_substep"`` (where a partial minute's draw
sits at sub-minute steps, :func:`dhw_draws_at_step`), so a house's schedule does not depend on
which pool or host computes it nor on which other houses are computed with it. Schedules are
generated from midnight of the scenario's first day (minute 0) and sliced, so a window starting
at ``start_minute`` equals the same minutes of a longer run. See ``docs/occupancy.md``.
"""

from __future__ import annotations

import numpy as np

from pvcosim.rand import entity_rng
from pvcosim.timebase import check_step_s

__all__ = [
    "ACTIVE_PROFILE_SLOT",
    "DHW_FIXTURE_FLOW_L_MIN",
    "DHW_TARGET_GAL_PER_DAY",
    "HOT_FRACTION_MIXED",
    "HOUSEHOLD_SIZE_SHARES",
    "HOURLY_ACTIVE",
    "HOURLY_ASLEEP",
    "HOURLY_AT_HOME",
    "L_PER_GAL",
    "active_occupancy",
    "active_profile",
    "dhw_daily_volume_l",
    "equivalent_bedrooms",
    "dhw_draws",
    "dhw_draws_at_step",
    "household_size",
    "occupancy_schedules",
]

MIN_PER_DAY = 1440
SLOT_MIN = 10
SLOTS_PER_DAY = MIN_PER_DAY // SLOT_MIN
L_PER_GAL = 3.785411784

# --------------------------------------------------------------------------------------------
# Household size
# --------------------------------------------------------------------------------------------
#: Shares of US households by number of persons 1, 2, 3, 4, 5+ (5+ collapsed to 5 persons).
#: US Census Bureau, Current Population Survey ASEC 2019, Table HH-4 "Households by size"
#: (also ACS 2019 1-year), rounded: 28 %, 34.5 %, 15 %, 12.5 %, 10 %.
HOUSEHOLD_SIZE_SHARES = np.array([0.28, 0.345, 0.15, 0.125, 0.10])


def household_size(seed: int, house_id: int) -> int:
    """Number of persons living in a house, 1 to 5.

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_id : int
        House id (1..N).

    Returns
    -------
    int
        Persons in the household, drawn from :data:`HOUSEHOLD_SIZE_SHARES` (US Census CPS/ACS
        2019 household-size shares; households of 5 or more persons counted as 5). Stream
        ``"household"``.
    """
    rng = entity_rng(seed, house_id, "household")
    u = rng.random()
    return int(np.searchsorted(np.cumsum(HOUSEHOLD_SIZE_SHARES), u, side="right") + 1)


# --------------------------------------------------------------------------------------------
# Target profile of active occupancy (weekday, per person)
# --------------------------------------------------------------------------------------------
# Hour-of-day (local time, hour h = h:00-h:59) probability that a person aged 15+ is at home
# (any activity, including sleep) and is asleep, on a weekday. Approximate values, rounded to
# whole percent, read from the American Time Use Survey (US Bureau of Labor Statistics, ATUS
# 2003-2019 "time of day" charts: percent of the population sleeping by hour on weekdays, and
# ATUS activity location "respondent's home"). They are a modelling estimate consistent with
# ATUS (weekday sleep about 8.5 h; awake at home about 9 h), not an official BLS tabulation.
# Sleep is assumed to happen at home, so P(active) = P(at home) - P(asleep).
#
#  hour | at home | asleep | active      hour | at home | asleep | active
#   0   |  0.96   |  0.84  |  0.12        12  |  0.43   |  0.04  |  0.39
#   1   |  0.97   |  0.90  |  0.07        13  |  0.43   |  0.04  |  0.39
#   2   |  0.97   |  0.93  |  0.04        14  |  0.45   |  0.05  |  0.40
#   3   |  0.97   |  0.94  |  0.03        15  |  0.51   |  0.05  |  0.46
#   4   |  0.97   |  0.92  |  0.05        16  |  0.58   |  0.04  |  0.54
#   5   |  0.95   |  0.85  |  0.10        17  |  0.65   |  0.03  |  0.62
#   6   |  0.88   |  0.64  |  0.24        18  |  0.72   |  0.03  |  0.69
#   7   |  0.72   |  0.40  |  0.32        19  |  0.78   |  0.04  |  0.74
#   8   |  0.56   |  0.22  |  0.34        20  |  0.83   |  0.06  |  0.77
#   9   |  0.48   |  0.12  |  0.36        21  |  0.88   |  0.15  |  0.73
#  10   |  0.44   |  0.08  |  0.36        22  |  0.92   |  0.38  |  0.54
#  11   |  0.43   |  0.05  |  0.38        23  |  0.95   |  0.65  |  0.30
#: P(person at home), weekday, per hour 0..23 (ATUS-based estimate, see table above).
HOURLY_AT_HOME = np.array(
    [0.96, 0.97, 0.97, 0.97, 0.97, 0.95, 0.88, 0.72, 0.56, 0.48, 0.44, 0.43,
     0.43, 0.43, 0.45, 0.51, 0.58, 0.65, 0.72, 0.78, 0.83, 0.88, 0.92, 0.95]
)  # fmt: skip
#: P(person asleep), weekday, per hour 0..23 (ATUS-based estimate, see table above).
HOURLY_ASLEEP = np.array(
    [0.84, 0.90, 0.93, 0.94, 0.92, 0.85, 0.64, 0.40, 0.22, 0.12, 0.08, 0.05,
     0.04, 0.04, 0.05, 0.05, 0.04, 0.03, 0.03, 0.04, 0.06, 0.15, 0.38, 0.65]
)  # fmt: skip
#: P(person at home and awake) per hour 0..23.
HOURLY_ACTIVE = HOURLY_AT_HOME - HOURLY_ASLEEP


def active_profile() -> np.ndarray:
    """Per-person probability of being active (at home and awake) per ten-minute slot.

    The hourly values :data:`HOURLY_ACTIVE` are placed at the hour midpoints and linearly
    interpolated (periodic over the day) to the midpoints of the 144 ten-minute slots.

    Returns
    -------
    numpy.ndarray
        Shape (144,), probability (-) for slot ``s`` covering minutes ``10 s .. 10 s + 9`` of
        the day. This is the exact marginal of :func:`active_occupancy` divided by
        ``n_persons``.
    """
    hour_mid = np.arange(24) * 60.0 + 30.0
    slot_mid = np.arange(SLOTS_PER_DAY) * SLOT_MIN + SLOT_MIN / 2.0
    return np.interp(slot_mid, hour_mid, HOURLY_ACTIVE, period=MIN_PER_DAY)


#: Per-slot target profile (see :func:`active_profile`).
ACTIVE_PROFILE_SLOT = active_profile()

#: Persistence of the per-person chain: probability per ten minutes that a person's state is
#: redrawn from the slot's target probability (otherwise it is kept). With 0.12 a midday
#: active spell lasts on average 10 / (0.12 * (1 - 0.39)) ~ 140 min and an absence ~ 210 min;
#: the night inactive spell lasts many hours. Modelling assumption (not fitted to diaries).
REFRESH_PER_SLOT = 0.12
#: Probability that, at a step, a person follows the household's shared draw instead of their
#: own (models synchronised household members: getting up, going to bed, leaving together).
#: It leaves every person's marginal chain unchanged.
HOUSEHOLD_COUPLING = 0.5


def _uniform_rows(rng: np.random.Generator, row0: int, nrows: int, ncols: int) -> np.ndarray:
    """Rows ``row0 .. row0 + nrows - 1`` of the stream's uniform matrix with ``ncols`` columns.

    Row ``r`` is the same whatever ``row0`` and ``nrows`` are: the PCG64 state is advanced by
    ``row0 * ncols`` doubles (one 64-bit output each) before drawing.
    """
    rng.bit_generator.advance(row0 * ncols)
    return rng.random((nrows, ncols))


def _step_targets(n_steps: int, step_min: int, step0: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Refresh probability and redraw probability of the chain steps ``step0 ..
    step0 + n_steps - 1``."""
    minute = (np.arange(step0 - 1, step0 + n_steps) * step_min) % MIN_PER_DAY
    p_all = ACTIVE_PROFILE_SLOT[minute // SLOT_MIN]
    p, p_prev = p_all[1:], p_all[:-1]
    lam0 = 1.0 - (1.0 - REFRESH_PER_SLOT) ** (step_min / SLOT_MIN)
    # The refresh probability is raised where the profile falls or rises faster than lam0
    # allows, so the redraw probability q stays in [0, 1] and the marginal is exact.
    need = np.maximum(1.0 - p / p_prev, 1.0 - (1.0 - p) / (1.0 - p_prev))
    lam = np.maximum(lam0, need)
    q = np.clip((p - (1.0 - lam) * p_prev) / lam, 0.0, 1.0)
    if step0 == 0:
        lam[0], q[0] = 1.0, p[0]  # initial state drawn from the slot-0 marginal
    return lam, q


def active_occupancy(
    seed: int,
    house_id: int,
    n_persons: int,
    minutes: int,
    start_minute: int = 0,
    step_min: int = 10,
) -> np.ndarray:
    """Number of active occupants (at home and awake) per minute.

    Each person is a two-state (inactive / active) time-inhomogeneous Markov chain advanced
    every ``step_min`` minutes and held constant in between. At step ``k`` the person's state
    is redrawn with probability ``lam_k`` (else kept); a redraw gives "active" with
    probability ``q_k = (p_k - (1 - lam_k) p_{k-1}) / lam_k``, so that
    ``P(active at k) = p_k``, the target :func:`active_profile` of the slot containing step
    ``k``. With probability :data:`HOUSEHOLD_COUPLING` a person uses the household's shared
    draw for the step rather than their own, which correlates household members without
    changing anyone's marginal. Persons are exchangeable, so the count of active occupants is
    itself a first-order time-inhomogeneous Markov chain on ``0 .. n_persons`` with one
    transition matrix per ten-minute slot, as in Richardson et al. (2008). The initial state
    (minute 0 of the scenario, local midnight) is drawn from the slot-0 marginal. Weekday
    profile on every day.

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_id : int
        House id.
    n_persons : int
        Household size (persons, >= 0).
    minutes : int
        Length of the returned window (min).
    start_minute : int, optional
        First minute of the window, counted from scenario minute 0 (local midnight). The result
        equals minutes ``start_minute .. start_minute + minutes - 1`` of the chain generated
        from minute 0 (only the steps since every person's last redraw before the window are
        generated, so a day of a year costs no more than the first day).
    step_min : int, optional
        Chain update interval (min); 10 = one update per time-use slot.

    Returns
    -------
    numpy.ndarray
        int64, shape (minutes,), active occupants per minute, in ``0 .. n_persons``.
        Stream ``"occupancy"``.
    """
    if minutes < 0 or start_minute < 0 or n_persons < 0 or step_min < 1:
        raise ValueError("minutes, start_minute and n_persons must be >= 0, step_min >= 1")
    end = start_minute + minutes
    if minutes == 0 or n_persons == 0:
        return np.zeros(minutes, dtype=np.int64)
    n_steps = -(-end // step_min)
    first = start_minute // step_min  # the window's first step
    # Only the steps from the last refresh of every person before the window matter: start a
    # look-back before it and widen it until each person has one (step 0 always refreshes), so
    # a window costs its own length, not its distance from minute 0, and equals the slice of
    # the chain generated from minute 0.
    back = 64
    while True:
        a = max(0, first - back)
        refresh, value = _chain_steps(seed, house_id, n_persons, a, n_steps - a, step_min)
        if a == 0 or refresh[: first - a + 1].any(axis=0).all():
            break
        back *= 4
    steps = np.arange(n_steps - a)[:, None]
    last = np.maximum.accumulate(np.where(refresh, steps, 0), axis=0)
    state = np.take_along_axis(value, last, axis=0)
    count = state.sum(axis=1).astype(np.int64)
    return np.repeat(count, step_min)[start_minute - a * step_min : end - a * step_min]


def _chain_steps(
    seed: int, house_id: int, n_persons: int, step0: int, n_steps: int, step_min: int
) -> tuple[np.ndarray, np.ndarray]:
    """Refresh and redrawn value of every person at the steps ``step0 ..`` (bool arrays of
    shape (n_steps, n_persons)); step 0 always refreshes."""
    lam, q = _step_targets(n_steps, step_min, step0)
    # Columns: household refresh, household value, then per person: follow, refresh, value.
    u = _uniform_rows(entity_rng(seed, house_id, "occupancy"), step0, n_steps, 2 + 3 * n_persons)
    per = u[:, 2:].reshape(n_steps, n_persons, 3)
    follow = per[:, :, 0] < HOUSEHOLD_COUPLING
    r = np.where(follow, u[:, [0]], per[:, :, 1])
    v = np.where(follow, u[:, [1]], per[:, :, 2])
    refresh = r < lam[:, None]
    if step0 == 0:
        refresh[0] = True
    return refresh, v < q[:, None]


# --------------------------------------------------------------------------------------------
# Domestic hot water
# --------------------------------------------------------------------------------------------
#: Daily hot/mixed water use per end use, gal/day = a + b * N_br, Building America House
#: Simulation Protocols (Wilson et al. 2014, Table 11; Hendron & Engebrecht 2010), N_br the
#: number of bedrooms. The paper ties end uses to the occupants, so a household of N persons
#: uses the protocol's volume at the bedroom count that the protocol's own occupancy relation
#: (persons = 0.59 bedrooms + 0.87) gives for it: :func:`equivalent_bedrooms`.
#: Showers, baths and sinks are mixed water at 110 F (43.3 C); washers are hot water.
DHW_TARGET_GAL_PER_DAY = {
    "shower": (14.0, 4.67),
    "bath": (3.5, 1.17),
    "sink": (12.5, 4.16),
    "dishwasher": (2.26, 0.75),
    "clothes_washer": (2.35, 0.78),
}
_MIXED = ("shower", "bath", "sink")
#: Share of a mixed (43.3 C, HSP) draw that comes from the tank: (43.3 - 15) / (47 - 15), with
#: the paper's 47 C tank setpoint and a nominal 15 C mains temperature.
HOT_FRACTION_MIXED = (43.3 - 15.0) / (47.0 - 15.0)

# Event shapes. Per event: duration (min) = d0 + floor(u1 * nd); flow (L/min, mixed for
# showers/baths/sinks, hot for washers) = f * (1 - s + 2 s u2); draws at the listed offsets
# (min after the start; duration applies to the first segment, later segments last 1 min).
# Shower 8 L/min (2.1 gpm) for 5-10 min, ~60 L; bath 13 L/min for 5-8 min, ~85 L (22 gal);
# sink 3.5 L/min for 1-2 min; dishwasher three 1-min hot fills at 0, 12, 30 min (~15 L);
# clothes-washer hot wash fill 6 L/min for 2-4 min (~18 L). Shapes after the event
# characteristics of Hendron & Burch (2008), "Development of standardized domestic hot water
# event schedules for residential buildings", NREL/CP-550-40874; daily volume is set by the
# calibration, not by the shapes.
_EVENTS = {
    #                 d0, nd, flow, spread, offsets
    "shower": (5, 6, 8.0, 0.2, (0,)),
    "bath": (5, 4, 13.0, 0.2, (0,)),
    "sink": (1, 2, 3.5, 0.4, (0,)),
    "dishwasher": (1, 1, 5.0, 0.2, (0, 12, 30)),
    "clothes_washer": (2, 3, 6.0, 0.2, (0,)),
}
_USES = tuple(_EVENTS)
_SPAN = max(d0 + nd - 1 + max(off) for d0, nd, _, _, off in _EVENTS.values())

# Relative propensity per active occupant to start an event, per hour 0..23 (dimensionless,
# scaled by the calibration). Shapes follow the HSP hourly DHW profiles qualitatively
# (morning shower peak, meal-time sinks, evening baths and dishwasher, daytime laundry); the
# occupancy profile multiplies them, which yields the morning and evening draw peaks.
_PROPENSITY = {
    "shower": [0.3, 0.2, 0.2, 0.3, 1.0, 4.0, 7.0, 6.5, 4.0, 2.0, 1.2, 0.8,
               0.5, 0.4, 0.4, 0.4, 0.5, 0.5, 0.5, 0.6, 0.7, 0.8, 0.8, 0.5],
    "bath": [0.2, 0.1, 0.1, 0.1, 0.1, 0.3, 0.6, 0.6, 0.5, 0.5, 0.5, 0.5,
             0.5, 0.5, 0.5, 0.6, 0.8, 1.0, 1.4, 2.0, 2.2, 1.8, 1.0, 0.4],
    "sink": [0.3, 0.2, 0.2, 0.3, 0.8, 1.8, 2.4, 2.2, 1.6, 1.2, 1.0, 1.0,
             1.1, 0.9, 0.8, 0.8, 0.9, 1.0, 1.1, 0.9, 0.7, 0.6, 0.5, 0.4],
    "dishwasher": [0.2, 0.1, 0.1, 0.1, 0.1, 0.2, 0.5, 0.8, 0.9, 0.7, 0.6, 0.6,
                   0.8, 0.8, 0.6, 0.5, 0.6, 0.8, 1.2, 2.0, 2.2, 1.6, 0.8, 0.3],
    "clothes_washer": [0.1, 0.05, 0.05, 0.05, 0.1, 0.2, 0.5, 0.9, 1.3, 1.5, 1.5, 1.4,
                       1.3, 1.2, 1.1, 1.0, 1.0, 1.0, 1.0, 0.9, 0.8, 0.6, 0.3, 0.2],
}  # fmt: skip


#: The HSP's occupancy relation, persons = OCC_PER_BEDROOM * bedrooms + OCC_OFFSET.
OCC_PER_BEDROOM = 0.59
OCC_OFFSET = 0.87


def equivalent_bedrooms(n_persons: float) -> float:
    """Bedrooms of a house whose protocol occupancy is ``n_persons`` [-].

    Notes
    -----
    The Building America House Simulation Protocols (Hendron & Engebrecht 2010; Wilson et al.
    2014) relate occupants to bedrooms as :math:`N_{occ} = 0.59 N_{br} + 0.87`; inverted,
    :math:`N_{br} = (N_{occ} - 0.87) / 0.59` (1 person: 0.22, 3 persons: 3.61 bedrooms). The
    protocol's volumes are linear in :math:`N_{br}`, so a fractional value is as valid as its
    own formula.
    """
    return (float(n_persons) - OCC_OFFSET) / OCC_PER_BEDROOM


def dhw_daily_volume_l(n_persons: int) -> dict[str, float]:
    """Target mean daily volume drawn from the tank per end use.

    Parameters
    ----------
    n_persons : int
        Household size (persons).

    Returns
    -------
    dict of str to float
        L/day of hot water per end use (HSP gal/day at :func:`equivalent_bedrooms`, mixed uses
        times :data:`HOT_FRACTION_MIXED`), keys ``shower``, ``bath``, ``sink``,
        ``dishwasher``, ``clothes_washer``.
    """
    n_br = equivalent_bedrooms(n_persons)
    out = {}
    for use, (a, b) in DHW_TARGET_GAL_PER_DAY.items():
        frac = HOT_FRACTION_MIXED if use in _MIXED else 1.0
        out[use] = (a + b * n_br) * L_PER_GAL * frac
    return out


def _mean_event_volume_l(use: str) -> float:
    d0, nd, flow, _, off = _EVENTS[use]
    frac = HOT_FRACTION_MIXED if use in _MIXED else 1.0
    mean_minutes = (d0 + (nd - 1) / 2.0) + (len(off) - 1)
    return flow * frac * mean_minutes


def _start_rate_per_occupant(use: str, n_persons: int) -> np.ndarray:
    """Event-start probability per minute per active occupant, by minute of day, shape (1440,).

    Calibrated so that the expected number of starts per day, with the expected occupancy
    ``n_persons * active_profile()``, gives the :func:`dhw_daily_volume_l` target.
    """
    w = np.repeat(np.asarray(_PROPENSITY[use], dtype=float), 60)
    p = np.repeat(ACTIVE_PROFILE_SLOT, SLOT_MIN)
    events_per_day = dhw_daily_volume_l(n_persons)[use] / _mean_event_volume_l(use)
    return w * events_per_day / (n_persons * np.sum(p * w))


def dhw_draws(
    seed: int,
    house_id: int,
    occupancy: np.ndarray,
    n_persons: int,
    start_minute: int = 0,
) -> np.ndarray:
    """Hot-water draw per minute, from events started by active occupants.

    At each minute, each end use starts an event with probability
    ``rate_u(minute of day) * occupancy``, where ``rate_u`` is calibrated so the expected daily
    volume matches the Building America HSP target for ``n_persons``
    (:func:`dhw_daily_volume_l`) and shaped by a time-of-day propensity. An event draws its
    flow for its duration (showers, baths, sinks, clothes-washer fill) or at fixed offsets
    (dishwasher fills); draws are cut when nobody is active, so no water is drawn while the
    occupancy is 0 (the realised volume is therefore ~1-2 % below the target). Showers,
    baths and sinks are converted from mixed to tank water with :data:`HOT_FRACTION_MIXED`.

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_id : int
        House id.
    occupancy : numpy.ndarray
        Active occupants per minute for minutes ``start_minute ..`` (as returned by
        :func:`active_occupancy` for the same window).
    n_persons : int
        Household size (persons).
    start_minute : int, optional
        Scenario minute of ``occupancy[0]`` (0 = local midnight of the first day). Events that
        start up to 30 minutes before the window and run into it are reconstructed from
        ``active_occupancy(seed, house_id, n_persons, ...)`` for those minutes, so the result
        equals the same minutes of a run started at 0 when ``occupancy`` is the house's own
        chain.

    Returns
    -------
    numpy.ndarray
        float64, shape ``occupancy.shape``, hot water drawn from the tank (L/min, mean over the
        minute). Stream ``"dhw_draws"``.
    """
    occ = np.asarray(occupancy)
    minutes = occ.shape[0]
    if start_minute < 0:
        raise ValueError("start_minute must be >= 0")
    if minutes == 0 or n_persons <= 0:
        return np.zeros(minutes, dtype=np.float64)
    back = min(_SPAN, start_minute)
    occ_full = occ.astype(np.float64)
    if back:
        prev = active_occupancy(seed, house_id, n_persons, back, start_minute - back)
        occ_full = np.concatenate([prev.astype(np.float64), occ_full])
    m0 = start_minute - back
    n = occ_full.shape[0]
    tod = (m0 + np.arange(n)) % MIN_PER_DAY
    # Three uniforms per end use and minute: start, duration, flow.
    u = _uniform_rows(entity_rng(seed, house_id, "dhw_draws"), m0, n, 3 * len(_USES))
    draw = np.zeros(n + _SPAN + 1)
    for i, use in enumerate(_USES):
        d0, nd, flow, spread, offsets = _EVENTS[use]
        frac = HOT_FRACTION_MIXED if use in _MIXED else 1.0
        prob = np.minimum(_start_rate_per_occupant(use, n_persons)[tod] * occ_full, 1.0)
        start = u[:, 3 * i] < prob
        if not start.any():
            continue
        idx = np.flatnonzero(start)
        dur = d0 + np.floor(u[idx, 3 * i + 1] * nd).astype(np.int64)
        f = flow * frac * (1.0 - spread + 2.0 * spread * u[idx, 3 * i + 2])
        for j in range(d0 + nd - 1):
            on = dur > j
            np.add.at(draw, idx[on] + j, f[on])
        for off in offsets[1:]:
            np.add.at(draw, idx + off, f)
    draw = draw[:n] * (occ_full > 0)
    return draw[back:]


# --------------------------------------------------------------------------------------------
# Convenience for the building pool
# --------------------------------------------------------------------------------------------
def occupancy_schedules(
    seed: int, house_ids: np.ndarray, minutes: int, start_minute: int = 0
) -> dict[str, np.ndarray]:
    """Household sizes, active occupancy and hot-water draws of a set of houses.

    Parameters
    ----------
    seed : int
        Scenario seed.
    house_ids : numpy.ndarray
        House ids (any order; each house's schedule depends only on ``seed`` and its id).
    minutes : int
        Window length (min).
    start_minute : int, optional
        Scenario minute of the first column (0 = local midnight of the first day).

    Returns
    -------
    dict of str to numpy.ndarray
        ``n_persons`` (int64, shape (houses,), persons), ``occupants`` (float64,
        shape (houses, minutes), active occupants) and ``dhw_draw_l_min`` (float64,
        shape (houses, minutes), L/min), rows in the order of ``house_ids``.
    """
    ids = np.asarray(house_ids, dtype=np.int64).reshape(-1)
    n_persons = np.zeros(ids.size, dtype=np.int64)
    occupants = np.zeros((ids.size, minutes), dtype=np.float64)
    dhw = np.zeros((ids.size, minutes), dtype=np.float64)
    for row, house in enumerate(ids):
        h = int(house)
        n = household_size(seed, h)
        occ = active_occupancy(seed, h, n, minutes, start_minute)
        n_persons[row] = n
        occupants[row] = occ
        dhw[row] = dhw_draws(seed, h, occ, n, start_minute)
    return {"n_persons": n_persons, "occupants": occupants, "dhw_draw_l_min": dhw}


# --------------------------------------------------------------------------------------------
# Draws at the simulation step
# --------------------------------------------------------------------------------------------
#: End uses whose event flows through whole minutes for several minutes (see :data:`_EVENTS`).
_SUSTAINED = ("shower", "bath", "clothes_washer")
#: Fixture flow (L/min of tank water) at which a minute's draw smaller than it is drawn, for
#: part of the minute, at sub-minute steps: the lowest flow any sustained event (shower, bath,
#: clothes-washer fill) can have, ``min flow * (1 - spread) * hot share`` = 4.8 L/min (the
#: clothes-washer fill). See :func:`dhw_draws_at_step`.
DHW_FIXTURE_FLOW_L_MIN = min(
    _EVENTS[u][2] * (1.0 - _EVENTS[u][3]) * (HOT_FRACTION_MIXED if u in _MIXED else 1.0)
    for u in _SUSTAINED
)
_SUBSTEP_STREAM = "dhw_draws_substep"


def dhw_draws_at_step(
    draw_l_min: np.ndarray,
    seed: int,
    house_ids: np.ndarray,
    start_minute: int,
    step_s: int,
) -> np.ndarray:
    r"""Hot-water draws at the simulation step, from the per-minute draws.

    At a sub-minute step the water flows as a fixture does, at a fixture flow for part of the
    minute, instead of the minute's mean repeated at every step; at steps of a minute or more
    the steps carry the mean of their minutes. Step ``k`` of the result covers the seconds
    ``[k step_s, (k + 1) step_s)`` after the window's first minute ``start_minute``.

    Parameters
    ----------
    draw_l_min : numpy.ndarray
        float, shape (houses, minutes), hot water drawn from the tank per minute [L/min, mean
        over the minute], >= 0: the ``dhw_draw_l_min`` of :func:`occupancy_schedules` for
        ``seed``, ``house_ids`` and the window starting at ``start_minute``.
    seed : int
        Scenario seed.
    house_ids : numpy.ndarray
        House ids [-], one per row of ``draw_l_min`` (any order).
    start_minute : int
        Scenario minute [min] of ``draw_l_min[:, 0]`` (0 = local midnight of the first day).
    step_s : int
        Simulation step [s], one of :data:`pvcosim.timebase.STEP_S_ALLOWED` (a divisor of
        60, or a multiple of 60 up to 900).

    Returns
    -------
    numpy.ndarray
        float64, shape (houses, minutes * 60 // step_s), mean flow over each step [L/min] (the
        FMU input ``dhw_draw_l_min`` is a mean flow over its step). At ``step_s == 60`` a copy
        of ``draw_l_min``, bit for bit.

    Raises
    ------
    ValueError
        If ``step_s`` is not allowed; if ``step_s > 60`` and the window's length or start is
        not a whole number of steps; if ``draw_l_min`` is not 2-D with one row per house, or
        holds a negative or non-finite value; if ``start_minute < 0``.

    Notes
    -----
    Let :math:`V_m` [L] be minute :math:`m`'s volume (its mean flow times 1 min),
    :math:`F` = :data:`DHW_FIXTURE_FLOW_L_MIN` [L/min] and :math:`n = 60 / \Delta t` the steps
    per minute for a step :math:`\Delta t` [s] < 60 s. The minute flows for the fraction

    .. math:: \varphi_m = \min(V_m / F, 1)

    of its length, at :math:`V_m / \varphi_m` [L/min] (:math:`F` if :math:`V_m < F`, else
    :math:`V_m` over the whole minute: the minute is *full*), on the interval
    :math:`[a_m, a_m + \varphi_m)` of the minute (in minutes after its start) with

    .. math::

        a_m = \begin{cases}
            0 & \text{if minute } m - 1 \text{ is full (the event goes on)} \\
            1 - \varphi_m & \text{else, if minute } m + 1 \text{ is full (the event starts)} \\
            u_m (1 - \varphi_m) & \text{otherwise,}
        \end{cases}

    :math:`u_m \sim U[0, 1)` the row :math:`m` (scenario minute) of the house's stream
    ``entity_rng(seed, house_id, "dhw_draws_substep")``, drawn by random access (the PCG64
    state advanced by :math:`m` doubles). Step :math:`j = 0 .. n - 1` of the minute then
    carries the mean flow

    .. math::

        q_{m,j} = F \, \mathrm{clip}\big(\min(n (a_m + \varphi_m), j + 1)
                  - \max(n a_m, j), 0, 1\big)

    (:math:`q_{m,j} = V_m` for a full minute), so
    :math:`\frac{1}{n} \sum_j q_{m,j} = F \varphi_m = V_m`: each minute's volume is kept
    (to round-off), and :math:`0 \le q_{m,j} \le \max(F, V_m)`. For a step
    :math:`\Delta t = k \cdot 60` s the step carries :math:`\frac{1}{k} \sum V_m` over its
    :math:`k` minutes.

    Choice of :math:`F`. The per-minute draws are sums of events whose flow is constant over
    whole minutes (:data:`_EVENTS`). The showers, baths and clothes-washer fills run for
    several minutes at their flow, so their minutes must stay full: a shower does not stop
    every minute. :math:`F` is the lowest flow any of them can have at the tank, the clothes
    washer's ``6 * (1 - 0.2)`` = 4.8 L/min (shower ``8 * 0.8 * 0.884`` = 5.7, bath 9.2), so
    every minute with one of them is full and keeps its flow over the whole minute. The sink
    draws (hot share 1.9 to 4.3 L/min, below :math:`F`) and the lower dishwasher fills
    (4 to 6 L/min) are minute means of short draws, which the scheme concentrates at
    :math:`F`: a 3.1 L/min sink minute runs 39 s. As a faucet flow, :math:`F` = 4.8 L/min of
    tank water is 4.8 / :data:`HOT_FRACTION_MIXED` = 5.4 L/min (1.4 gpm) of mixed water,
    within the US limits for faucets: at most 2.2 gpm (8.3 L/min) at 60 psi for lavatory and
    kitchen faucets under EPAct 1992 / 10 CFR 430.32 and 1.5 gpm (5.7 L/min) for a WaterSense
    lavatory faucet (recalled). A faucet open wider would draw for a shorter time; the
    draw's volume, what the tank sees over a minute, does not change.

    Assumptions: one fixture flow :math:`F` for all draws (the per-minute draws do not say
    which end use a minute holds; a minute with overlapping short draws whose sum reaches
    :math:`F` is taken as full); a partial minute holds one contiguous draw, placed by the
    rule above (two partial minutes in a row, e.g. a 2-minute sink event, are placed
    independently and may leave a gap between them).

    The result depends only on ``seed``, the house and the scenario minute, not on the other
    houses in ``house_ids`` (the pool split) nor on the window: the neighbours of the
    window's first and last minutes (minutes ``start_minute - 1`` and ``start_minute +
    minutes``, none before minute 0) are recomputed with :func:`occupancy_schedules` for the
    houses that need them, so ``draw_l_min`` must be the houses' own schedule for a window to
    equal the same minutes of a longer run. The per-minute draws (stream ``"dhw_draws"``)
    are not changed by this function.
    """
    step = check_step_s(step_s)
    d = np.asarray(draw_l_min, dtype=np.float64)
    ids = np.asarray(house_ids, dtype=np.int64).reshape(-1)
    if d.ndim != 2 or d.shape[0] != ids.size:
        raise ValueError(
            f"draw_l_min must have shape (houses, minutes) with {ids.size} rows (one per house "
            f"id), got shape {d.shape}"
        )
    start = int(start_minute)
    if start < 0:
        raise ValueError(f"start_minute must be >= 0, got {start_minute}")
    if not np.isfinite(d).all() or (d < 0.0).any():
        raise ValueError("draw_l_min must be finite and >= 0 (L/min)")
    houses, minutes = d.shape
    if step == 60:
        return d.copy()
    if step > 60:
        k = step // 60
        if (minutes * 60) % step or (start * 60) % step:
            raise ValueError(
                f"at step_s = {step} s the window must cover whole steps: {minutes} min "
                f"({minutes * 60} s) from minute {start} ({start * 60} s) is not a whole number "
                f"of {step} s steps from minute 0"
            )
        return d.reshape(houses, minutes // k, k).mean(axis=2)

    n = 60 // step
    f = DHW_FIXTURE_FLOW_L_MIN
    out = np.zeros((houses, minutes, n))
    if minutes == 0:
        return out.reshape(houses, 0)
    full = d >= f
    partial = (d > 0.0) & ~full
    # Whether the minutes just outside the window are full (recomputed where they matter).
    full_before = np.zeros(houses, dtype=bool)
    full_after = np.zeros(houses, dtype=bool)
    need = partial[:, 0]
    if start > 0 and need.any():
        prev = occupancy_schedules(seed, ids[need], 1, start - 1)["dhw_draw_l_min"][:, 0]
        full_before[need] = prev >= f
    need = partial[:, -1]
    if need.any():
        nxt = occupancy_schedules(seed, ids[need], 1, start + minutes)["dhw_draw_l_min"][:, 0]
        full_after[need] = nxt >= f
    prev_full = np.concatenate([full_before[:, None], full[:, :-1]], axis=1)
    next_full = np.concatenate([full[:, 1:], full_after[:, None]], axis=1)
    # Seeded offsets: row m of the house's stream is scenario minute m.
    u = np.empty((houses, minutes))
    for row, house in enumerate(ids):
        rng = entity_rng(seed, int(house), _SUBSTEP_STREAM)
        u[row] = _uniform_rows(rng, start, minutes, 1)[:, 0]

    out[full] = d[full][:, None]
    length = d[partial] * (n / f)  # n * phi, the draw's length in steps
    pf, nf = prev_full[partial], next_full[partial]
    lo = np.where(pf, 0.0, np.where(nf, n - length, u[partial] * (n - length)))
    hi = np.where(pf, length, np.where(nf, float(n), lo + length))
    j = np.arange(n)
    overlap = np.minimum(hi[:, None], j + 1) - np.maximum(lo[:, None], j)
    out[partial] = f * np.clip(overlap, 0.0, 1.0)
    return out.reshape(houses, minutes * n)
