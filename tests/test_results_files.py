"""The recorder's result streams: every complete minute survives a crash, and only whole
minutes are kept (a minute is appended to the bus, house and system streams in turn)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from pvcosim.results.files import MANIFEST_ROOM, read_manifest, write_manifest
from pvcosim.results.tables import TABLES, TableWriter, finalize_tables


def _columns(table, k):
    n = {"bus": 3, "house": 2, "system": 1}[table]
    return {"minute": np.full(n, k), "x": np.full(n, 1 - k / 1e3)}


def _put(writer, columns):
    """One minute written as its own batch (the recorder writes a block's minutes at once)."""
    writer.append(columns)
    writer.flush()


def _write_minutes(out, minutes, tables=TABLES):
    writers = {t: TableWriter(out, t) for t in tables}
    for k in minutes:
        for t in tables:
            _put(writers[t], _columns(t, k))
    return writers


def test_rows_are_written_at_a_flush_as_one_batch(tmp_path):
    """Appended minutes wait for the flush (the recorder's block end), then go as one record
    batch; a close writes what is left."""
    from pvcosim.results.tables import read_stream

    w = TableWriter(tmp_path, "bus")
    for k in range(3):
        w.append(_columns("bus", k))
    assert not w.path.exists() or read_stream(w.path) is None
    w.flush()
    w.flush()  # nothing new: no empty batch
    table = read_stream(w.path)
    assert table.num_rows == 9 and len(table.to_batches()) == 1
    assert table["minute"].to_pylist() == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    w.append(_columns("bus", 3))
    w.close()
    assert read_stream(w.path)["minute"].to_pylist()[-3:] == [3, 3, 3]


def test_streams_are_merged_into_parquet(tmp_path):
    for w in _write_minutes(tmp_path, range(5)).values():
        w.close()
    assert finalize_tables(tmp_path) == {"bus": 15, "house": 10, "system": 5}
    df = pd.read_parquet(tmp_path / "bus.parquet")
    assert df["minute"].tolist() == [k for k in range(5) for _ in range(3)]
    assert np.allclose(df["x"], np.repeat(1 - np.arange(5) / 1e3, 3))
    assert not (tmp_path / "parts").exists()


def test_a_crash_keeps_every_complete_minute(tmp_path):
    # A recorder killed mid-run: the streams are never closed, and the last batch of the
    # house stream is cut short: minute 3 is whole in bus only, so it is dropped everywhere.
    w = _write_minutes(tmp_path, range(4))
    size = w["house"].path.stat().st_size
    with open(w["house"].path, "r+b") as fh:
        fh.truncate(size - 40)
    w["system"].path.write_bytes(w["system"].path.read_bytes())  # as it was, unclosed
    rows = finalize_tables(tmp_path)
    assert rows == {"bus": 9, "house": 6, "system": 3}, rows  # minutes 0-2 whole
    for t in TABLES:
        assert sorted(set(pd.read_parquet(tmp_path / f"{t}.parquet")["minute"])) == [0, 1, 2]


def test_a_minute_in_some_tables_only_is_dropped(tmp_path):
    # Killed (or out of disk) between two tables of minute 4: bus has it, house and system not.
    w = _write_minutes(tmp_path, range(4))
    _put(w["bus"], _columns("bus", 4))
    assert finalize_tables(tmp_path) == {"bus": 12, "house": 8, "system": 4}


def test_an_unclosed_stream_still_reads_whole(tmp_path):
    # Killed between two minutes: no end-of-stream marker, but nothing is lost.
    _write_minutes(tmp_path, range(3))
    assert finalize_tables(tmp_path) == {"bus": 9, "house": 6, "system": 3}


def test_no_whole_minute_when_a_table_never_started(tmp_path):
    _write_minutes(tmp_path, range(2), tables=("bus",))
    assert finalize_tables(tmp_path) == {"bus": 0}


def test_the_manifest_keeps_room_for_its_last_word(tmp_path, monkeypatch):
    """manifest.json is padded (trailing spaces, still JSON); when the disk is full the
    atomic rewrite fails and the manifest is rewritten in place within that room."""
    write_manifest(tmp_path, {"status": "running"})
    size = (tmp_path / "manifest.json").stat().st_size
    assert size >= MANIFEST_ROOM and read_manifest(tmp_path) == {"status": "running"}

    import pathlib

    real = pathlib.Path.write_text

    def full(self, *a, **k):
        if self.name.endswith(".tmp"):
            raise OSError(28, "No space left on device")
        return real(self, *a, **k)

    monkeypatch.setattr(pathlib.Path, "write_text", full)
    write_manifest(tmp_path, {"status": "aborted", "abort_reason": "disk full"})
    assert read_manifest(tmp_path) == {"status": "aborted", "abort_reason": "disk full"}
    assert (tmp_path / "manifest.json").stat().st_size == size  # no new room was needed
    with pytest.raises(OSError):  # more than the room: the error is not hidden
        write_manifest(tmp_path, {"status": "aborted", "x": "y" * (2 * size)})
    json.loads((tmp_path / "manifest.json").read_text())  # still the last good content


def test_each_day_becomes_its_own_parquet_file_as_it_ends(tmp_path):
    """A run over midnight: day 0 is written as Parquet when the first minute of day 1
    arrives (its stream removed); the rest at the end; the folder reads as one table."""
    from pvcosim.results.tables import day_file

    writers = {t: TableWriter(tmp_path, t) for t in TABLES}
    for k in range(1438, 1443):
        for t in TABLES:
            if k == 1440:
                writers[t].roll(1)
            _put(writers[t], _columns(t, k))
        if k == 1440:
            assert day_file(tmp_path, "house", 0).is_file()
            assert not (tmp_path / "parts" / "house-d0000.arrows").exists()
    for w in writers.values():
        w.close()
    assert finalize_tables(tmp_path) == {"bus": 15, "house": 10, "system": 5}
    files = sorted(p.name for p in (tmp_path / "house.parquet").iterdir())
    assert files == ["day-0000.parquet", "day-0001.parquet"]
    df = pd.read_parquet(tmp_path / "bus.parquet")
    assert df["minute"].tolist() == [k for k in range(1438, 1443) for _ in range(3)]
    assert list(df.columns) == ["minute", "x"]


def test_a_crash_on_the_second_day_keeps_the_first_whole(tmp_path):
    """Killed mid-minute on day 1: day 0 is whole already; day 1 keeps its whole minutes."""
    writers = {t: TableWriter(tmp_path, t) for t in TABLES}
    for k in range(1438, 1443):
        for t in TABLES:
            if k == 1440:
                writers[t].roll(1)
            if k == 1442 and t != "bus":
                continue  # minute 1442 reached the bus table only
            _put(writers[t], _columns(t, k))
    assert finalize_tables(tmp_path) == {"bus": 12, "house": 8, "system": 4}
    assert sorted(set(pd.read_parquet(tmp_path / "system.parquet")["minute"])) == [
        1438, 1439, 1440, 1441,
    ]  # fmt: skip


def test_daily_metrics_are_a_row_per_day(tmp_path):
    from pvcosim.results.metrics import DAILY_COLUMNS, DailyMetrics, Metrics

    whole = Metrics(2, 0.5, svr=True, monitored_bus=3)
    daily = DailyMetrics(tmp_path / "days.csv")
    grid = {"bus": np.array([1, 2, 3]), "v_pu": np.array([1.0, 0.99, 0.97]),
            "p_load_kw": np.array([0.0, 60.0, 60.0]), "p_pv_kw": np.array([0.0, 30.0, 0.0]),
            "v_control_pu": 0.97, "lin_err_max_pu": 0.0, "tap_moves": 1}  # fmt: skip
    houses = {"house": np.array([1, 2]), "hvac_on": np.array([True, False]),
              "dhw_on": np.array([False, False]), "t_zone_c": np.array([23.0, 23.0]),
              "t_tank_c": np.array([47.0, 47.0]), "hvac_setpoint_c": np.array([23.0, 23.0]),
              "p_hvac_kw": np.array([3.0, 0.0]), "p_dhw_kw": np.array([0.0, 4.5])}  # fmt: skip
    for k in range(3):  # day 0: three minutes; day 1: one
        if k in (0, 2):
            daily.end(whole)
            daily.start(k // 2, whole)
        whole.add(k, grid, houses)
        daily.add(grid, houses)
    daily.end(whole)
    days = pd.read_csv(tmp_path / "days.csv")
    assert list(days.columns) == list(DAILY_COLUMNS)
    assert days["minutes"].tolist() == [2, 1]
    assert days["svr_tap_operations"].tolist() == [2, 1]
    assert days["load_kwh"].tolist() == [4.0, 2.0]  # 120 kW for 2 minutes, then 1
    assert days["pv_kwh"].tolist() == [1.0, 0.5]
    assert days["hvac_kwh"].tolist() == [0.1, 0.05]
    assert days["min_voltage_pu"].tolist() == [0.97, 0.97]
    assert days["hvac_cycles_per_unit"].tolist() == [0.5, 0.0]  # the one start, on day 0


def test_a_stream_left_by_a_recorder_of_before_the_day_files_is_kept(tmp_path):
    """``pvcosim recover`` of a folder whose older recorder wrote one stream per table
    (``parts/<table>.arrows``): its minutes become the tables, none is lost."""
    import pyarrow as pa

    parts = tmp_path / "parts"
    parts.mkdir()
    for t in TABLES:
        with pa.OSFile(str(parts / f"{t}.arrows"), "wb") as sink:
            writer = None
            for k in range(3):
                batch = pa.record_batch({n: np.atleast_1d(v) for n, v in _columns(t, k).items()})
                writer = writer or pa.ipc.new_stream(sink, batch.schema)
                writer.write_batch(batch)
            writer.close()
    assert finalize_tables(tmp_path) == {"bus": 9, "house": 6, "system": 3}
    assert pd.read_parquet(tmp_path / "house.parquet")["minute"].tolist() == [0, 0, 1, 1, 2, 2]
    assert not (tmp_path / "parts").exists()


def test_a_folder_its_launcher_left_before_any_service_is_recovered(tmp_path):
    """A manifest the launcher wrote before any service started (``starting``): `recover`
    refuses while that launcher runs, and once it is gone marks the folder aborted, saying
    the run stopped before its recorder started."""
    import platform
    import subprocess
    import sys

    from pvcosim.results.recover import RecoverError, needs_recovery, recover

    # a live process with "pvcosim" on its command line, as a launcher has
    code = "import sys; print('up', flush=True); sys.stdin.read()"
    live = subprocess.Popen([sys.executable, "-c", code, "pvcosim"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE)  # fmt: skip
    try:
        assert live.stdout.readline() == b"up\n"  # running its own command line
        launcher = {"host": platform.node(), "pid": live.pid}
        write_manifest(tmp_path, {"run_id": "t", "status": "starting", "launcher": launcher})
        assert needs_recovery(tmp_path)
        with pytest.raises(RecoverError, match=rf"its launcher \(pid {live.pid}\) is still"):
            recover(tmp_path)
    finally:
        live.communicate(b"")
    m = recover(tmp_path)
    assert m["status"] == "aborted"
    assert m["abort_reason"] == (
        f"the run stopped before its recorder started (its launcher, pid {live.pid}, is gone)"
    )
    assert json.loads((tmp_path / "manifest.json").read_text())["status"] == "aborted"
