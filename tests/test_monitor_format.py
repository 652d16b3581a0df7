"""The terminal monitor's lines fit 80 columns and summarise arrays (issue 15, item 8)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from pvcosim.monitor import COLUMNS, format_message, format_minute, header

kw = st.floats(0, 1e9, allow_nan=False)
volts = st.floats(0.0, 9.9999, allow_nan=False)


def test_columns_fit_80():
    assert sum(w for _, w in COLUMNS) + len(COLUMNS) - 1 <= 80


@settings(max_examples=200, deadline=None)
@given(
    step=st.integers(0, 99_999_999),
    day=st.integers(0, 999),
    seconds=st.booleans(),
    v=st.lists(volts, min_size=2, max_size=40),
    tap=st.one_of(st.none(), st.integers(-16, 16)),
    flex=st.lists(kw, min_size=4, max_size=4),
    slow=st.text(min_size=0, max_size=30),
    ms=st.floats(0, 1e6),
    parts=st.sets(st.sampled_from(["grid", "flex", "status"])),
)
def test_a_minute_line_fits_80_columns(step, day, seconds, v, tap, flex, slow, ms, parts):
    clock = ("06:40" if day == 0 else f"d{day + 1} 06:40") + (":30" if seconds else "")
    msgs = {
        "grid": {"v_pu": np.array(v), "v_control_pu": v[-1], "tap": tap, "monitored_bus": 33},
        "flex": dict(
            zip(
                ["flex_hvac_up_kw", "flex_hvac_down_kw", "used_hvac_up_kw", "used_hvac_down_kw"],
                flex,
                strict=True,
            )
        ),  # fmt: skip
        "status": {"event": "step", "clock": clock, "slowest": slow, "timing_s": {slow: ms}},
    }
    line = format_minute("case1", step, {k: msgs[k] for k in parts})
    assert len(line) <= 80
    if "grid" in parts:
        assert f"{min(v[1:]):.4f}" in line
    if "status" in parts:
        assert line.lstrip().startswith(clock if len(clock) <= 11 else clock[:-3])
    if "flex" in parts and max(flex) < 9999.5:
        assert f"{flex[0]:.0f}/{flex[1]:.0f}" in line


def test_the_header_names_every_column_within_80():
    lines = header("a-run-id-of-some-length", 33).splitlines()
    assert all(len(ln) <= 80 for ln in lines)
    for name, _ in COLUMNS:
        assert name in lines[1]
    assert "bus 33" in lines[0]


def test_a_message_is_summarised_by_count_and_median():
    rng = np.random.default_rng(1)
    t = rng.uniform(20, 26, 10_000)
    msg = {
        "run": "case1", "step": 7, "sender": "pool-1",
        "house_id": np.arange(500, 10_500), "t_zone_c": t, "on": t > 23,
        "p_kw": 1.23456789, "label": "x",
    }  # fmt: skip
    text = format_message("pvcosim/case1/data/houses/pool-1", msg)
    lines = text.splitlines()
    assert lines[0] == "houses/pool-1 step 7"
    assert all(len(ln) <= 80 for ln in lines)
    flat = " ".join(lines)
    # ids by their range, never a mean of ids
    assert "house_id n=10000 500..10499" in flat
    assert f"t_zone_c n=10000 {t.min():.4g}/{np.median(t):.4g}/{t.max():.4g}" in flat
    assert f"on {(t > 23).sum()}/10000 true" in flat
    assert "p_kw 1.235" in flat
