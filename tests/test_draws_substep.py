"""Tests of pvcosim.houses.occupancy.dhw_draws_at_step (hot-water draws at the run's step)."""

from __future__ import annotations

import numpy as np
import pytest

from pvcosim.houses import occupancy as occ
from pvcosim.timebase import STEP_S_ALLOWED

SEED = 20240611
F = occ.DHW_FIXTURE_FLOW_L_MIN
SUB_MINUTE = [s for s in STEP_S_ALLOWED if s < 60]
# 05:00-09:00, the morning peak: many draws, full and partial minutes.
MORNING = (300, 240)


def _draws(seed: int, ids, minutes: int, start: int = 0) -> np.ndarray:
    return occ.occupancy_schedules(seed, np.asarray(ids), minutes, start)["dhw_draw_l_min"]


def _per_minute(q: np.ndarray, step_s: int) -> np.ndarray:
    """Steps -> (houses, minutes, steps per minute)."""
    return q.reshape(q.shape[0], -1, 60 // step_s)


# ------------------------------------------------------------------ F and step 60
def test_fixture_flow_separates_sustained_events_from_short_draws():
    """F is the lowest flow of a shower, bath or washer fill and above any lone sink draw."""
    lowest = []
    for use in ("shower", "bath", "clothes_washer"):
        _, _, flow, spread, _ = occ._EVENTS[use]
        frac = occ.HOT_FRACTION_MIXED if use in occ._MIXED else 1.0
        lowest.append(flow * (1.0 - spread) * frac)
    assert F == pytest.approx(4.8) and F == min(lowest)
    _, _, flow, spread, _ = occ._EVENTS["sink"]
    assert flow * (1.0 + spread) * occ.HOT_FRACTION_MIXED < F


def test_identity_at_60():
    d = _draws(SEED, [3, 8, 21], MORNING[1], MORNING[0])
    assert d.sum() > 0
    q = occ.dhw_draws_at_step(d, SEED, np.array([3, 8, 21]), MORNING[0], 60)
    assert q.dtype == np.float64 and q.shape == d.shape
    assert np.array_equal(q, d)
    q[0, 0] = -1.0  # a copy: the caller's draws are not changed
    assert d[0, 0] != -1.0


# ------------------------------------------------------------------ sub-minute properties
@pytest.mark.parametrize("seed", [1, 7, 123, 20240611])
def test_volume_preserved_per_minute_and_bounds(seed):
    rng = np.random.default_rng(seed)
    ids = rng.choice(np.arange(1, 400), size=4, replace=False)
    start, minutes = MORNING
    d = _draws(seed, ids, minutes, start)
    full, partial = d >= F, (d > 0) & (d < F)
    assert full.any() and partial.any()
    for step_s in SUB_MINUTE:
        q = occ.dhw_draws_at_step(d, seed, ids, start, step_s)
        assert q.shape == (ids.size, minutes * 60 // step_s)
        pm = _per_minute(q, step_s)
        # volume of every minute kept, to round-off
        np.testing.assert_allclose(pm.mean(axis=2), d, rtol=1e-12, atol=1e-12)
        # flow in [0, max(F, minute mean)]
        assert (q >= 0).all()
        assert (pm <= np.maximum(F, d)[:, :, None] * (1 + 1e-12)).all()
        # a full minute flows its mean through every step; a partial one is drawn at F
        assert np.array_equal(pm[full], np.repeat(d[full][:, None], 60 // step_s, axis=1))
        part = pm[partial]
        long_enough = d[partial] * (60 // step_s) / F >= 2  # >= 2 steps long: one whole step
        assert np.allclose(part[long_enough].max(axis=1), F, rtol=1e-12)


def test_random_input_volume_preserved():
    """Arbitrary draws (zeros, partial and full minutes in any order) keep each minute's volume."""
    rng = np.random.default_rng(5)
    d = rng.choice([0.0, 0.3, 1.0, 2.5, 4.0, F, 7.0, 12.0], size=(3, 600))
    d *= rng.uniform(0.9, 1.1, size=d.shape)
    ids = np.array([2, 9, 31])
    for step_s in SUB_MINUTE:
        pm = _per_minute(occ.dhw_draws_at_step(d, SEED, ids, 1000, step_s), step_s)
        np.testing.assert_allclose(pm.mean(axis=2), d, rtol=1e-12, atol=1e-12)
        assert (pm >= 0).all() and (pm <= np.maximum(F, d)[:, :, None] * (1 + 1e-12)).all()


def test_contiguity_synthetic():
    """Partial minute after a full one starts at its start; before a full one ends at its end."""
    d = np.zeros((1, 12))
    d[0, 2], d[0, 3] = F + 1.0, 0.3 * F  # event goes on into minute 3
    d[0, 7], d[0, 8] = 0.4 * F, F + 2.0  # event starts in minute 7
    d[0, 10] = 0.5 * F  # isolated: seeded offset
    pm = _per_minute(occ.dhw_draws_at_step(d, SEED, np.array([4]), 500, 10), 10)[0]
    np.testing.assert_allclose(pm[3], [F, 0.8 * F, 0, 0, 0, 0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pm[7], [0, 0, 0, 0.4 * F, F, F], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pm[2], F + 1.0)
    np.testing.assert_allclose(pm[10].mean(), 0.5 * F, rtol=1e-12)


def test_contiguity_real_draws_and_seeded_offsets():
    # Partial minutes next to full ones are rare (a short draw at the edge of a shower, bath
    # or washer fill): a whole day of 40 houses holds a few dozen.
    ids = np.arange(1, 41)
    start, minutes = 0, 1440
    d = _draws(SEED, ids, minutes, start)
    q = _per_minute(occ.dhw_draws_at_step(d, SEED, ids, start, 1), 1)
    full, partial = d >= F, (d > 0) & (d < F)
    goes_on = partial[:, 1:] & full[:, :-1]
    starts = partial[:, :-1] & full[:, 1:] & ~np.pad(full, ((0, 0), (1, 0)))[:, :-2]
    starts[:, 0] = False  # its neighbour before lies outside the window
    assert goes_on.any() and starts.any()
    assert (q[:, 1:][goes_on][:, 0] == F).all()  # flows from the minute's first second
    assert (q[:, :-1][starts][:, -1] == F).all()  # flows until the minute's last second
    # isolated partial minutes sit at seeded offsets, not all at the same place
    alone = partial.copy()
    alone[:, 1:] &= ~full[:, :-1]
    alone[:, :-1] &= ~full[:, 1:]
    alone[:, [0, -1]] = False
    first_on = np.argmax(q[alone] > 0, axis=1)  # [s] after the minute's start
    offset = first_on / (60.0 * (1.0 - d[alone] / F))  # ~ u in [0, 1)
    assert alone.sum() >= 100
    assert offset.min() < 0.1 and offset.max() > 0.9 and 0.4 < np.median(offset) < 0.6


# ------------------------------------------------------------------ invariance
@pytest.mark.parametrize("step_s", [1, 15, 30])
def test_chunk_invariance(step_s):
    ids = np.array([3, 17, 40, 66])
    two_days = occ.dhw_draws_at_step(_draws(SEED, ids, 2880), SEED, ids, 0, step_s)
    per_min = 60 // step_s
    day1 = occ.dhw_draws_at_step(_draws(SEED, ids, 1440), SEED, ids, 0, step_s)
    day2 = occ.dhw_draws_at_step(_draws(SEED, ids, 1440, 1440), SEED, ids, 1440, step_s)
    assert np.array_equal(day1, two_days[:, : 1440 * per_min])
    assert np.array_equal(day2, two_days[:, 1440 * per_min :])
    # chunk edges where the neighbour outside the chunk decides the placement
    d = _draws(SEED, ids, 2880)
    full, partial = d >= F, (d > 0) & (d < F)
    edges = {
        "first minute goes on": np.argwhere(partial[:, 1:] & full[:, :-1])[:, 1] + 1,
        "last minute starts": np.argwhere(partial[:, :-1] & full[:, 1:])[:, 1] + 1,
    }
    for kind, bounds in edges.items():
        assert bounds.size, kind
        for b in np.unique(bounds[bounds < 2790])[:6]:
            b = int(b)
            left = occ.dhw_draws_at_step(_draws(SEED, ids, b), SEED, ids, 0, step_s)
            right = occ.dhw_draws_at_step(_draws(SEED, ids, 90, b), SEED, ids, b, step_s)
            assert np.array_equal(left, two_days[:, : b * per_min]), (kind, b)
            assert np.array_equal(right, two_days[:, b * per_min : (b + 90) * per_min]), (kind, b)


def test_pool_split_invariance():
    start, minutes = MORNING
    pools = [np.array([42]), np.array([5, 42, 77]), np.array([77, 1, 2, 42])]
    out = [
        occ.dhw_draws_at_step(_draws(SEED, ids, minutes, start), SEED, ids, start, 5)
        for ids in pools
    ]
    assert out[0][0].sum() > 0
    assert np.array_equal(out[0][0], out[1][1])
    assert np.array_equal(out[0][0], out[2][3])
    assert np.array_equal(out[1][2], out[2][0])
    # another seed moves the offsets
    other = occ.dhw_draws_at_step(
        _draws(SEED, pools[0], minutes, start), SEED + 1, pools[0], start, 5
    )
    assert not np.array_equal(other, out[0])


# ------------------------------------------------------------------ steps of a minute or more
@pytest.mark.parametrize("step_s", [120, 300, 900])
def test_steps_over_a_minute_are_means(step_s):
    ids = np.array([3, 8])
    k = step_s // 60
    d = _draws(SEED, ids, 360, 360)
    q = occ.dhw_draws_at_step(d, SEED, ids, 360, step_s)
    assert q.shape == (2, 360 // k)
    np.testing.assert_allclose(q, d.reshape(2, -1, k).mean(axis=2), rtol=1e-14)
    np.testing.assert_allclose(q.sum() * k, d.sum(), rtol=1e-12)


def test_steps_over_a_minute_need_whole_steps():
    d = np.ones((1, 100))
    with pytest.raises(ValueError, match=r"100 min \(6000 s\).*900 s"):
        occ.dhw_draws_at_step(d, SEED, np.array([1]), 0, 900)
    with pytest.raises(ValueError, match="minute 7"):
        occ.dhw_draws_at_step(np.ones((1, 90)), SEED, np.array([1]), 7, 900)


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize("bad", [0, -5, 7, 45, 61, 90, 960, 1800, 2.5, 10.0, True, "10"])
def test_bad_step_s(bad):
    with pytest.raises(ValueError, match="1, 2, 3, 4, 5, 6, 10, 12, 15, 20, 30, 60, 120.*900"):
        occ.dhw_draws_at_step(np.zeros((1, 60)), SEED, np.array([1]), 0, bad)


def test_bad_inputs():
    with pytest.raises(ValueError, match="one per house"):
        occ.dhw_draws_at_step(np.zeros((2, 60)), SEED, np.array([1]), 0, 10)
    with pytest.raises(ValueError, match=">= 0"):
        occ.dhw_draws_at_step(-np.ones((1, 60)), SEED, np.array([1]), 0, 10)
    with pytest.raises(ValueError, match="start_minute"):
        occ.dhw_draws_at_step(np.zeros((1, 60)), SEED, np.array([1]), -1, 10)
    assert occ.dhw_draws_at_step(np.zeros((2, 0)), SEED, np.array([1, 2]), 0, 5).shape == (2, 0)


@pytest.mark.parametrize("step_s", [1, 10, 300, 480])
def test_the_pool_takes_the_days_draws_at_its_step_an_hour_at_a_time(step_s):
    """HousePool._schedule_at makes the draws an hour (below a minute) or a day (above) at a
    time: every step equals the whole day's dhw_draws_at_step, and the occupants are those of
    the step's minute (their mean over the step's minutes above a minute)."""
    from pvcosim.houses.pool import HousePool

    pool = HousePool.__new__(HousePool)  # the schedule part only: no FMU
    pool.seed, pool.ids = SEED, np.array([3, 8, 21])
    pool._sched_day, pool._step_sched = None, None
    day = occ.occupancy_schedules(SEED, pool.ids, 1440, 1440)  # data day 1
    whole = occ.dhw_draws_at_step(day["dhw_draw_l_min"], SEED, pool.ids, 1440, step_s)
    per_day = 86_400 // step_s
    ks = range(per_day, 2 * per_day, max(1, per_day // 500))  # day 1, ~500 steps through it
    for k in ks:
        occupants, draw = pool._schedule_at(k, step_s)
        i = k - per_day
        np.testing.assert_array_equal(draw, whole[:, i])
        m0 = i * step_s // 60
        want = day["occupants"][:, m0 : m0 + max(1, step_s // 60)].mean(axis=1)
        np.testing.assert_array_equal(occupants, want)
