"""A message lost on the way is asked for again and the run goes on (pvcosim.bus.resend).

The start race this heals: a participant that joins last may see its first inputs go out before
its subscriptions reach their producers, and wait for them until the run times out. The
end-to-end test loses messages on purpose (``PVCOSIM_DROP``: the producer keeps them but
never puts them) and checks that the run completes with the tables of a run that lost
nothing.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal
from procs import variant
from test_e2e import ROOT, run_ok

from pvcosim.bus import resend, schema
from pvcosim.bus.transport import _drops

# -- the producer's store ----------------------------------------------------------------------


def test_kept_holds_the_last_steps_and_finds_the_message_of_a_step():
    kept = resend.Kept(keep_steps=5)
    for k in range(0, 20, 2):  # messages of two steps each: (0, 1), (2, 3), ...
        kept.add(k, k + 1, bytes([k]))
    # the last five steps published are 15..19: the messages holding them are (14, 15)...
    assert [first for first, _, _ in kept.items] == [14, 16, 18]
    assert kept.holding(19) == bytes([18]) and kept.holding(15) == bytes([14])
    assert kept.holding(13) is None and kept.holding(20) is None


def test_kept_is_bounded_in_bytes_and_always_keeps_the_newest(monkeypatch):
    monkeypatch.setattr(resend, "KEEP_BYTES", 100)
    kept = resend.Kept(keep_steps=1000)
    for k in range(10):
        kept.add(k, k, b"x" * 40)
    assert [f for f, _, _ in kept.items] == [8, 9] and kept.nbytes == 80
    kept.add(10, 10, b"y" * 500)  # bigger than the budget alone
    assert [f for f, _, _ in kept.items] == [10]


def test_steps_covered_counts_a_batch_and_a_weather_block():
    assert resend.steps_covered(3, {schema.BATCH: [{}, {}, {}]}) == 3
    assert resend.steps_covered(3, {"steps": 10, "ghi_w_m2": np.zeros(10)}) == 10
    assert resend.steps_covered(3, {"p_kw": np.zeros(4)}) == 1


def test_the_fault_injection_reads_topic_sender_and_step():
    assert _drops("houses/pool-1@3, weather/orchestrator@-60,") == {
        ("houses/pool-1", 3),
        ("weather/orchestrator", -60),
    }


# -- the consumer's screening ------------------------------------------------------------------

KEY = "pvcosim/r/data/grid/grid"


def message(step: int, v: float = 1.0) -> dict:
    return {"run": "r", "step": step, "sender": "grid", "v_pu": np.full(3, v)}


def test_the_asks_back_off_and_start_again_after_progress():
    asked = []
    p = resend.Puller(lambda key, step: asked.append((key, step)))
    t0 = p.wait_began
    assert not p.due(t0 + resend.PULL_AFTER_S - 0.01) and p.due(t0 + resend.PULL_AFTER_S)
    now, gaps = t0 + resend.PULL_AFTER_S, []
    for _ in range(6):
        p.pull([(KEY, 5)], now)
        gaps.append(p.next_at - now)
        now = p.next_at
    assert gaps == [4.0, 8.0, 8.0, 8.0, 8.0, 8.0]  # doubling up to PULL_EVERY_S
    assert asked == [(KEY, 5)] * 6
    p.progress(now)
    assert p.seconds_left(now) == resend.PULL_AFTER_S


def test_a_late_answer_is_dropped_and_a_late_original_compared():
    p = resend.Puller(lambda key, step: None)
    # the answer of step 5 is taken while the consumer is at step 5
    assert p.screen("pulled", KEY, message(5), next_step=5)
    # an answer for a step already used is dropped (the original came first)
    assert not p.screen("pulled", KEY, message(3), next_step=6)
    # the original of 5 arriving late: dropped when it is the same message ...
    assert not p.screen("data", KEY, message(5), next_step=8)
    # ... refused when it is not (a producer that said two things of one step)
    with pytest.raises(schema.MessageError, match="second, different message for step 5"):
        p.screen("data", KEY, message(5, v=1.1), next_step=8)
    # an original not pulled, or not used yet, goes to the ordinary check
    assert p.screen("data", KEY, message(2), next_step=8)
    assert p.screen("data", KEY, message(8), next_step=8)


# -- end to end ----------------------------------------------------------------------------

#: Steps of the evening run below: a warm-up of 10 minutes from 17:50, 20 minutes recorded.
FIRST, LAST = 1070, 1099
#: One message of every producer the lockstep waits for, the weather of the first block
#: (everybody's first input: the start race), a batch of the PV (blocks of 10 steps from
#: FIRST) and the controller's commands.
DROPS = [
    "weather/orchestrator@1070",
    "houses/pool-1@1072",
    "pv/pv@1080",
    "commands/controller@1085",
    "grid/grid@1090",
    "houses/pool-2@1095",
]


def test_lost_messages_are_asked_for_and_the_run_is_the_same(tmp_path, router_endpoint,
                                                             monkeypatch):  # fmt: skip
    scenario = variant(tmp_path / "evening.toml", ROOT / "deploy" / "scenarios" / "case3.toml",
                       ("minutes = 1440", "minutes = 1440\nstart_minute = 1080"))  # fmt: skip
    args = ("--houses", "30", "--pools", "2", "--minutes", "20", "--warmup", "10")
    ref = run_ok(scenario, tmp_path / "ref", router_endpoint, *args, timeout=180)
    monkeypatch.setenv("PVCOSIM_DROP", ",".join(DROPS))
    lossy = run_ok(scenario, tmp_path / "lossy", router_endpoint, *args, timeout=180)

    # Every lost message was asked for by someone who needed it, and the answer used.
    logs = "\n".join(f.read_text() for f in (lossy / "logs").glob("*.log"))
    for drop in DROPS:
        data, step = drop.split("@")
        assert f"for {data} of step {step}: asked" in logs, (drop, logs[-3000:])
    ref_wall = json.loads((ref / "metrics.json").read_text())["wall_s"]
    lossy_wall = json.loads((lossy / "metrics.json").read_text())["wall_s"]
    # each loss held the lockstep for a first wait: the messages were really lost
    assert lossy_wall > ref_wall + 4 * resend.PULL_AFTER_S, (ref_wall, lossy_wall)
    # The same run: every table equal, value for value, and the controller acted.
    for t in ("bus", "house", "system"):
        a, b = pd.read_parquet(ref / f"{t}.parquet"), pd.read_parquet(lossy / f"{t}.parquet")
        assert_frame_equal(a, b, check_exact=True)
    system = pd.read_parquet(lossy / "system.parquet")
    assert system[["used_hvac_up_kw", "used_hvac_down_kw"]].to_numpy().sum() > 0
    assert json.loads((lossy / "manifest.json").read_text())["status"] == "completed"
