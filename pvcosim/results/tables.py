"""Result files: tables streamed to disk minute by minute, written as Parquet a day at a time.

Each minute's rows are appended as one record batch to an Arrow IPC stream of the day
(``DIR/parts/<table>-d<day>.arrows``) and the file is flushed, so a crash loses nothing already
recorded: a stream cut short mid-batch still yields every complete batch. When the first
minute of the next day arrives, the day's streams become ``DIR/<table>.parquet/day-<day>.parquet``
(one file per day in a folder that pandas and pyarrow read as one table), so a year of houses
never sits in memory: the recorder holds one minute, a conversion one row group.
:func:`finalize_tables` converts the streams left at the end (or by a crashed recorder). Day
``d`` is the minutes ``1440 d .. 1440 d + 1439``: the ``d``-th local day from minute 0 (local
midnight of ``weather.date``). (Appending a batch costs tens of microseconds; writing a Parquet
part file costs milliseconds, so parts were buffered for several minutes.)
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401 - used as pa.compute
import pyarrow.ipc  # noqa: F401 - imported here, not lazily at the first minute
import pyarrow.parquet as pq

from pvcosim.timebase import MIN_PER_DAY

TABLES = ("bus", "house", "system")

#: Rows per Parquet row group when a day's stream is converted (bounds the memory it takes).
ROW_GROUP_ROWS = 1 << 20


def day_file(out_dir: Path, table: str, day: int) -> Path:
    """The Parquet file of ``table`` for day ``day`` (minutes ``1440 day ..``)."""
    return Path(out_dir) / f"{table}.parquet" / f"day-{day:04d}.parquet"


def day_of_stream(path: Path) -> int:
    """The day of a stream file ``<table>-d<day>.arrows``."""
    return int(path.stem.rsplit("-d", 1)[1])


def day_of_file(path: Path) -> int:
    """The day of a table's day file ``day-<day>.parquet``."""
    return int(Path(path).stem.split("-")[1])


class TableWriter:
    """Appends the rows of one table to the day's Arrow IPC stream, one record batch for the
    minutes appended since the last :meth:`flush` (the recorder flushes once a block, before a
    checkpoint and at least every second); :meth:`roll` writes a finished day as Parquet and
    starts the next one."""

    def __init__(self, out_dir: Path, table: str, day: int = 0):
        self.out = Path(out_dir)
        self.table = table
        self.dir = self.out / "parts"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.day = day
        self.sink = None
        self.writer = None
        self.schema: pa.Schema | None = None
        self.pending: list[dict[str, np.ndarray]] = []  # appended, not yet written

    @property
    def path(self) -> Path:
        """The stream of the present day."""
        return self.dir / f"{self.table}-d{self.day:04d}.arrows"

    def append(self, columns: dict[str, np.ndarray]) -> None:
        """Keep one minute's rows until the next :meth:`flush`."""
        self.pending.append(columns)

    def flush(self) -> None:
        """Write the rows kept as one record batch (none kept: nothing). The rows are let go
        before the write: a failed write is not tried again (a torn batch stays the stream's
        last, which readers skip)."""
        if not self.pending:
            return
        rows, self.pending = self.pending, []
        columns = {n: np.concatenate([np.atleast_1d(r[n]) for r in rows]) for n in rows[0]}
        if self.schema is None:  # the first minute fixes the schema
            batch = pa.record_batch({n: np.atleast_1d(v) for n, v in columns.items()})
            self.schema = batch.schema
        else:  # 4x cheaper than inferring the schema again (no pandas-compat path)
            arrays = [pa.array(np.atleast_1d(columns[f.name]), type=f.type) for f in self.schema]
            batch = pa.RecordBatch.from_arrays(arrays, schema=self.schema)
        if self.writer is None:
            self.sink = pa.OSFile(str(self.path), "wb")
            self.writer = pa.ipc.new_stream(self.sink, self.schema)
        self.writer.write_batch(batch)
        self.sink.flush()

    def roll(self, day: int) -> None:
        """The present day is over: write it as Parquet, remove its stream, go on with
        ``day``."""
        self.close()
        if self.path.exists():
            stream_to_parquet(self.path, day_file(self.out, self.table, self.day))
            self.path.unlink()
        self.day = day

    def close(self) -> None:
        self.flush()
        if self.writer is not None:
            self.writer.close()
            self.sink.close()
            self.writer = self.sink = None


def _batches(path: Path):
    """The complete record batches of an IPC stream, one at a time (a crash may have cut the
    last one, or the stream before its schema: then none)."""
    try:
        with pa.OSFile(str(path), "rb") as src:
            reader = pa.ipc.open_stream(src)
            while True:
                try:
                    yield reader.read_next_batch()
                except StopIteration:
                    return
    except (pa.ArrowInvalid, OSError):  # truncated mid-batch (or before the schema)
        return


def read_stream(path: Path) -> pa.Table | None:
    """Every complete record batch of an IPC stream (a crash may have cut the last one)."""
    batches = list(_batches(path))
    return pa.Table.from_batches(batches) if batches else None


def row_t_s(rows) -> pa.Array:
    """The time of every row of a table or record batch [s from minute 0]: its ``t_s``
    column, or ``60 minute`` for tables of before the steps (no ``t_s``)."""
    if "t_s" in rows.schema.names:
        return rows.column("t_s")
    return pa.compute.multiply(rows.column("minute"), 60)


def stream_max_t_s(path: Path) -> int | None:
    """The start of the last step a stream holds whole [s] (None: none)."""
    last = None
    for b in _batches(path):
        if b.num_rows:
            last = int(pa.compute.max(row_t_s(b)).as_py())
    return last


def stream_to_parquet(path: Path, dest: Path, last_t_s: int | None = None) -> int:
    """Write the complete batches of a stream (up to the step starting at ``last_t_s``) as one
    Parquet file, atomically, one row group at a time; returns the rows written (a file is
    written even with none, so the table exists)."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmp = dest.with_name(f".{dest.name}.tmp")
    writer = None
    rows = 0
    group: list[pa.RecordBatch] = []
    n_group = 0
    try:
        for b in _batches(path):
            if last_t_s is not None:
                b = b.filter(pa.compute.less_equal(row_t_s(b), last_t_s))
            if writer is None:
                writer = pq.ParquetWriter(str(tmp), b.schema)
            group.append(b)
            n_group += b.num_rows
            if n_group >= ROW_GROUP_ROWS:
                writer.write_table(pa.Table.from_batches(group))
                rows += n_group
                group, n_group = [], 0
        if writer is None:
            return 0  # no batch at all: nothing to write (no schema known)
        if group:
            writer.write_table(pa.Table.from_batches(group))
            rows += n_group
        writer.close()
        writer = None
        tmp.replace(dest)
        return rows
    except OSError:
        if writer is not None:
            writer.close()
        tmp.unlink(missing_ok=True)
        raise


def table_rows(out_dir: Path, table: str) -> int:
    """Rows of a finished table (all its day files)."""
    d = Path(out_dir) / f"{table}.parquet"
    if d.is_file():  # a results folder of before the day files
        return pq.ParquetFile(d).metadata.num_rows
    return sum(pq.ParquetFile(f).metadata.num_rows for f in sorted(d.glob("day-*.parquet")))


def finalize_tables(out_dir: str | Path) -> dict[str, int]:
    """Write the streams left in ``parts/`` as the tables' day files; returns rows per table
    (all its days).

    Only whole minutes are kept: a minute is appended to the bus, house and system streams in
    turn, so a crash (or a full disk) between two of them leaves a minute in some tables only;
    the last day is cut to the last minute that is complete in all of them, and a torn last
    batch is dropped. Earlier days are whole (every table starts a day only after each wrote
    the one before). The streams are removed only once every table is written, so a merge that
    fails (no space left) can be run again (``pvcosim recover``).
    """
    out_dir = Path(out_dir)
    parts_root = out_dir / "parts"
    streams = {t: {day_of_stream(f): f for f in parts_root.glob(f"{t}-d*.arrows")} for t in TABLES}
    for t in TABLES:  # a recorder of before the day files left one stream for the whole run
        legacy = parts_root / f"{t}.arrows"
        first = next(_batches(legacy), None) if legacy.exists() else None
        if first is not None and first.num_rows:
            day = int(pa.compute.min(row_t_s(first)).as_py()) // (60 * MIN_PER_DAY)
            streams[t].setdefault(day, legacy)
    days = sorted(set().union(*(set(v) for v in streams.values())))
    if days:
        last_day = days[-1]
        ends = [stream_max_t_s(streams[t][last_day]) if last_day in streams[t] else None
                for t in TABLES]  # fmt: skip
        last = -(2**62) if any(e is None for e in ends) else min(ends)  # a table lacks it
        for t in TABLES:
            for day, f in sorted(streams[t].items()):
                cut = last if day == last_day else None
                stream_to_parquet(f, day_file(out_dir, t, day), cut)
    rows = {t: table_rows(out_dir, t) for t in TABLES if (out_dir / f"{t}.parquet").exists()}
    if parts_root.exists():
        shutil.rmtree(parts_root)
    return rows


def cut_tables_after(out_dir: Path, t_s: int, day: int | None) -> dict[str, TableWriter]:
    """Cut the tables of a results folder after the step that starts at ``t_s`` [s] (a resume
    from its checkpoint) and return writers that go on from there.

    Every day file and stream of a later day goes; the rows of ``day`` (the day of the last
    recorded step, None: none yet) up to that step are taken from its stream or its day file
    (whichever the stopped recorder left) into a new stream of that day, which the returned
    writer appends to. ``days.csv`` keeps the days before ``day``.
    """
    out_dir = Path(out_dir)
    parts = out_dir / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    writers = {}
    for t in TABLES:
        rows = None
        if day is not None:
            f = day_file(out_dir, t, day)
            stream = parts / f"{t}-d{day:04d}.arrows"
            if f.is_file():
                rows = pq.read_table(f)
            elif stream.is_file():
                rows = read_stream(stream)
        for f in list((out_dir / f"{t}.parquet").glob("day-*.parquet")):
            if day is None or day_of_file(f) >= day:
                f.unlink()
        for f in list(parts.glob(f"{t}-d*.arrows")):
            if day is None or day_of_stream(f) >= day:
                f.unlink()
        w = TableWriter(out_dir, t, 0 if day is None else day)
        if rows is not None:  # the stopped run's schema goes on
            w.schema = rows.schema
            rows = rows.filter(pa.compute.less_equal(row_t_s(rows), t_s))
            for batch in rows.to_batches():
                w.append({name: batch.column(name).to_numpy(zero_copy_only=False)
                          for name in batch.schema.names})  # fmt: skip
            w.flush()
        writers[t] = w
    days_csv = out_dir / "days.csv"
    if days_csv.exists():
        head, *rows = days_csv.read_text().splitlines(keepends=True)
        rows = [r for r in rows if day is not None and int(r.split(",")[0]) < day]
        if rows:
            days_csv.write_text(head + "".join(rows))
        else:
            days_csv.unlink()
    return writers
