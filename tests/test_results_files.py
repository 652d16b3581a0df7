"""The recorder's result streams: every complete minute survives a crash."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pvcosim.services.recorder.results import TableWriter, finalize_tables


def _write_minutes(out, minutes):
    w = TableWriter(out, "bus")
    for k in minutes:
        w.append({"minute": np.full(3, k), "bus": np.arange(1, 4), "v_pu": np.full(3, 1 - k / 1e3)})
    return w


def test_streams_are_merged_into_parquet(tmp_path):
    _write_minutes(tmp_path, range(5)).close()
    assert finalize_tables(tmp_path) == {"bus": 15}
    df = pd.read_parquet(tmp_path / "bus.parquet")
    assert df["minute"].tolist() == [k for k in range(5) for _ in range(3)]
    assert np.allclose(df["v_pu"], np.repeat(1 - np.arange(5) / 1e3, 3))
    assert not (tmp_path / "parts").exists()


def test_a_crash_keeps_every_complete_minute(tmp_path):
    # A recorder killed mid-run: the stream is never closed, and its last batch is cut short.
    w = _write_minutes(tmp_path, range(4))
    size = w.path.stat().st_size
    with open(w.path, "r+b") as fh:
        fh.truncate(size - 40)  # the last minute's batch is incomplete
    rows = finalize_tables(tmp_path)
    assert rows == {"bus": 9}, rows  # minutes 0-2 whole, minute 3 lost
    df = pd.read_parquet(tmp_path / "bus.parquet")
    assert sorted(set(df["minute"])) == [0, 1, 2]


def test_an_unclosed_stream_still_reads_whole(tmp_path):
    # Killed between two minutes: no end-of-stream marker, but nothing is lost.
    _write_minutes(tmp_path, range(3))
    assert finalize_tables(tmp_path) == {"bus": 9}
