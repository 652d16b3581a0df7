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

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401 - used as pa.compute
import pyarrow.ipc  # noqa: F401 - imported here, not lazily at the first minute
import pyarrow.parquet as pq

from pvcosim.houses.thermostat import HEATING, against_band
from pvcosim.plan import MIN_PER_DAY

TABLES = ("bus", "house", "system")

# ANSI C84.1 range A service voltage limits (paper sec 1 and 4.3) [p.u.]
ANSI_LOW_PU = 0.95
ANSI_HIGH_PU = 1.05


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


class Metrics:
    """Run metrics accumulated step by step (never needs the whole run in memory).

    Parameters
    ----------
    n_houses : int
    deadband_c, dhw_deadband_c : float
        Full thermostat deadbands of the HVAC and the water heaters [C].
    svr : bool
        Whether the feeder has a regulator (tap operations are then counted).
    monitored_bus : int
        The bus whose ANSI excursion is accumulated.
    auto_range_c : (float, float), optional
        With ``houses.hvac_mode = "auto"``: the heating setpoint and the cooling setpoint [C].
        A zone between the two bands (the changeover deadband) is then not outside its band:
        the zone excursion counts below the heating band and above the cooling band only.
    step_s : int
        Length of a step [s]: the voltage excursion is a time integral in p.u.-minutes,
        each step's distance outside the band times ``step_s / 60``.
    """

    def __init__(
        self,
        n_houses: int,
        deadband_c: float,
        svr: bool,
        monitored_bus: int,
        dhw_deadband_c: float = 0.5,
        auto_range_c: tuple[float, float] | None = None,
        step_s: int = 60,
    ):
        self.n_houses = n_houses
        self.step_s = int(step_s)
        self.steps = 0  # recorded steps
        self.auto_range_c = auto_range_c
        self.deadband_c = deadband_c
        self.dhw_deadband_c = dhw_deadband_c
        self.half_band = 0.5 * deadband_c
        self.svr = svr
        self.monitored_bus = monitored_bus
        self.prev_hvac_on = np.zeros(n_houses, dtype=bool)
        # The state the last decision saw (NaN: no minute before, nothing to check).
        self.prev_dhw_on = np.zeros(n_houses, dtype=bool)
        self.prev_t_zone = np.full(n_houses, np.nan)
        self.prev_t_tank = np.full(n_houses, np.nan)
        self.hvac_against = 0
        self.dhw_against = 0
        self.prev_hvac_lock = np.zeros(n_houses, dtype=np.int64)
        self.prev_dhw_lock = np.zeros(n_houses, dtype=np.int64)
        self.hvac_lock_broken = 0
        self.dhw_lock_broken = 0
        self.refused = 0
        self.hvac_cycles = 0
        self.tap_ops = 0
        self.v_min, self.v_min_bus, self.v_min_minute = np.inf, None, None
        self.v_max = -np.inf
        self.excursion = 0.0
        self.zone_exc = 0.0
        self.lin_err_max = 0.0

    @property
    def minutes(self) -> int | float:
        """Recorded time [min] (a whole number unless steps shorter than a minute end
        inside one)."""
        t = self.steps * self.step_s
        return t // 60 if t % 60 == 0 else t / 60

    def prime(self, houses: dict[str, np.ndarray]) -> None:
        """Take a minute that is not recorded (warm-up) as the state before the next one."""
        idx = np.asarray(houses["house"]) - 1
        self.prev_hvac_on[idx] = np.asarray(houses["hvac_on"], dtype=bool)
        self.prev_dhw_on[idx] = np.asarray(houses["dhw_on"], dtype=bool)
        self.prev_t_zone[idx] = np.asarray(houses["t_zone_c"], dtype=float)
        self.prev_t_tank[idx] = np.asarray(houses["t_tank_c"], dtype=float)
        if "hvac_lockout_s" in houses:
            self.prev_hvac_lock[idx] = np.asarray(houses["hvac_lockout_s"], dtype=np.int64)
            self.prev_dhw_lock[idx] = np.asarray(houses["dhw_lockout_s"], dtype=np.int64)

    def _count_against_band(self, idx: np.ndarray, houses: dict[str, np.ndarray]) -> None:
        """Switchings of this minute against the band, judged on the previous minute's
        temperatures (what the thermostat and the command acted on) and this minute's
        setpoints (:func:`pvcosim.houses.thermostat.against_band`)."""
        seen = np.isfinite(self.prev_t_zone[idx])
        if not seen.any():
            return
        hvac = against_band(
            self.prev_hvac_on[idx], houses["hvac_on"], self.prev_t_zone[idx],
            houses["hvac_setpoint_c"], self.deadband_c, houses["hvac_mode"],
        )  # fmt: skip
        dhw = against_band(
            self.prev_dhw_on[idx], houses["dhw_on"], self.prev_t_tank[idx],
            houses["dhw_setpoint_c"], self.dhw_deadband_c, HEATING,
        )  # fmt: skip
        self.hvac_against += int((hvac & seen).sum())
        self.dhw_against += int((dhw & seen).sum())

    def add(
        self,
        minute: int,
        grid: dict[str, Any],
        houses: dict[str, np.ndarray],
        flex: dict[str, Any] | None = None,
    ) -> None:
        """Take one recorded step; ``minute`` is the minute it starts in (for the time of
        the lowest voltage), ``flex`` None where the controller did not act."""
        self.steps += 1
        if flex is not None:
            self.refused += int(sum((flex.get("refused") or {}).values()))
        bus = np.asarray(grid["bus"])
        v = np.asarray(grid["v_pu"])
        load = bus != bus[0]  # every bus but the substation (slack)
        i = int(np.argmin(np.where(load, v, np.inf)))
        if v[i] < self.v_min:
            self.v_min, self.v_min_bus, self.v_min_minute = float(v[i]), int(bus[i]), minute
        self.v_max = max(self.v_max, float(v[load].max()))
        vc = float(grid["v_control_pu"])
        dist = max(0.0, ANSI_LOW_PU - vc) + max(0.0, vc - ANSI_HIGH_PU)
        self.excursion += dist if self.step_s == 60 else dist * (self.step_s / 60.0)
        self.tap_ops += int(grid.get("tap_moves", 0) or 0)
        self.lin_err_max = max(self.lin_err_max, float(grid.get("lin_err_max_pu", 0.0)))
        on = np.asarray(houses["hvac_on"], dtype=bool)
        idx = np.asarray(houses["house"]) - 1
        prev = self.prev_hvac_on[idx]
        self.hvac_cycles += int((on & ~prev).sum())
        if "hvac_mode" in houses:
            self._count_against_band(idx, houses)
        if "hvac_lockout_s" in houses:
            # a switch while the lock-out left after the previous minute was not over
            dhw_on = np.asarray(houses["dhw_on"], dtype=bool)
            self.hvac_lock_broken += int(((on != prev) & (self.prev_hvac_lock[idx] > 0)).sum())
            self.dhw_lock_broken += int(
                ((dhw_on != self.prev_dhw_on[idx]) & (self.prev_dhw_lock[idx] > 0)).sum()
            )
        self.prime(houses)
        t = np.asarray(houses["t_zone_c"])
        sp = np.asarray(houses["hvac_setpoint_c"])
        if self.auto_range_c is None:
            exc = np.abs(t - sp) - self.half_band
        else:  # the active mode's band on its side, the other mode's own band on the other
            heat_c, cool_c = self.auto_range_c
            cooling = np.asarray(houses["hvac_mode"]) > 0
            lo = np.where(cooling, heat_c, sp) - self.half_band
            hi = np.where(cooling, sp, cool_c) + self.half_band
            exc = np.maximum(lo - t, t - hi)
        self.zone_exc = max(self.zone_exc, float(np.max(exc, initial=0.0)))

    def as_dict(self, wall_s: float | None, wall_s_before: float | None = None) -> dict[str, Any]:
        """The metrics; ``wall_s``: this run's lockstep wall time [s], ``wall_s_before``: a
        resumed run's earlier parts' up to its checkpoint (then ``wall_s`` is the whole run's,
        their sum, and ``wall_s_resumed`` this part's)."""
        resumed = {} if wall_s_before is None else {"wall_s_resumed": wall_s}
        if wall_s_before is not None and wall_s is not None:
            wall_s = wall_s_before + wall_s
        return {
            "n_houses": self.n_houses,
            "minutes": self.minutes,
            "svr_tap_operations": self.tap_ops if self.svr else None,
            "hvac_cycles_total": self.hvac_cycles,
            "hvac_cycles_per_unit": self.hvac_cycles / self.n_houses if self.n_houses else None,
            "min_voltage_pu": None if self.v_min_bus is None else self.v_min,
            "min_voltage_bus": self.v_min_bus,
            "min_voltage_minute": self.v_min_minute,
            "max_voltage_pu": None if self.v_min_bus is None else self.v_max,
            "monitored_bus": self.monitored_bus,
            "voltage_excursion_pu_min": self.excursion,
            "zone_temp_excursion_max_c": self.zone_exc,
            "hvac_switches_against_band": self.hvac_against,
            "dhw_switches_against_band": self.dhw_against,
            "hvac_lockouts_broken": self.hvac_lock_broken,
            "dhw_lockouts_broken": self.dhw_lock_broken,
            "commands_refused": self.refused,
            "surrogate_error_max_pu": self.lin_err_max,
            "wall_s": wall_s,
            **resumed,
        }


class DailyMetrics:
    """The metrics of every day, one row of ``DIR/days.csv`` written when the day ends (so a
    crash keeps every finished day).

    Counts are the whole run's :class:`Metrics` at the day's end minus at its start (so a
    cycle across midnight is counted once, on the day it starts); extremes and energies are
    the day's own. Columns: :data:`DAILY_COLUMNS`.
    """

    def __init__(self, path: Path, step_s: int = 60):
        self.path = Path(path)
        self.day: int | None = None
        self.steps_per_hour = 3600.0 / int(step_s)  # kW to kWh: the mean over an hour

    def start(self, day: int, whole: Metrics) -> None:
        self.day = day
        self.base = {k: getattr(whole, k) for k in _DAILY_COUNTS}
        self.v_min = np.inf
        self.v_max = -np.inf
        self.kwh = dict.fromkeys(_DAILY_KWH, 0.0)

    def add(self, grid: dict[str, Any], houses: dict[str, np.ndarray]) -> None:
        bus = np.asarray(grid["bus"])
        v = np.asarray(grid["v_pu"])[bus != bus[0]]
        self.v_min = min(self.v_min, float(v.min()))
        self.v_max = max(self.v_max, float(v.max()))
        k = self.kwh
        n = self.steps_per_hour
        k["load_kwh"] += float(np.sum(grid["p_load_kw"])) / n
        k["pv_kwh"] += float(np.sum(grid["p_pv_kw"])) / n
        k["hvac_kwh"] += float(np.sum(houses["p_hvac_kw"])) / n
        k["dhw_kwh"] += float(np.sum(houses["p_dhw_kw"])) / n

    def end(self, whole: Metrics) -> None:
        """Write the day's row (nothing if no day was started)."""
        if self.day is None:
            return
        d = {k: getattr(whole, k) - self.base[k] for k in _DAILY_COUNTS}
        row = {
            "day": self.day,
            "minutes": d["minutes"],
            "svr_tap_operations": d["tap_ops"] if whole.svr else None,
            "hvac_cycles_per_unit": d["hvac_cycles"] / whole.n_houses if whole.n_houses else None,
            "min_voltage_pu": self.v_min,
            "max_voltage_pu": self.v_max,
            "voltage_excursion_pu_min": d["excursion"],
            "hvac_switches_against_band": d["hvac_against"],
            "hvac_lockouts_broken": d["hvac_lock_broken"],
            "commands_refused": d["refused"],
            **self.kwh,
        }
        new = not self.path.exists()
        with open(self.path, "a") as f:
            if new:
                f.write(",".join(DAILY_COLUMNS) + "\n")
            f.write(",".join("" if row[c] is None else repr(row[c]) for c in DAILY_COLUMNS))
            f.write("\n")
        self.day = None


_DAILY_COUNTS = ("minutes", "tap_ops", "hvac_cycles", "excursion", "hvac_against",
                 "hvac_lock_broken", "refused")  # fmt: skip
_DAILY_KWH = ("load_kwh", "pv_kwh", "hvac_kwh", "dhw_kwh")
#: Columns of ``days.csv``: the day (``minute // 1440``), its recorded minutes, the counts and
#: extremes of the run metrics over that day, and the day's energies [kWh]: the feeder's load
#: (houses and the feeder's other load at their buses), the PV, the houses' HVAC and water
#: heaters.
DAILY_COLUMNS = (
    "day", "minutes", "svr_tap_operations", "hvac_cycles_per_unit", "min_voltage_pu",
    "max_voltage_pu", "voltage_excursion_pu_min", "hvac_switches_against_band",
    "hvac_lockouts_broken", "commands_refused", *_DAILY_KWH,
)  # fmt: skip


def write_json(path: Path, data: dict[str, Any], reserve: int = 0) -> None:
    """Write ``data`` as JSON, atomically (a temporary file, then a rename).

    ``reserve`` [bytes]: pad the file with trailing spaces (valid JSON) to at least that size.
    Should the disk fill up later, the atomic write fails, and the file is then rewritten in
    place within the room it already holds, so a manifest can still say why the run stopped.
    """
    text = json.dumps(data, indent=2, default=str) + "\n"
    if len(text) < reserve:
        text += " " * (reserve - len(text))
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        tmp.write_text(text)
        tmp.replace(path)
        return
    except OSError:
        tmp.unlink(missing_ok=True)
        size = path.stat().st_size if path.exists() else 0
        if not reserve or len(text.rstrip()) + 1 > size:
            raise
    body = text.rstrip() + "\n"
    with open(path, "r+") as f:  # in place: no new blocks needed
        f.write(body + " " * (size - len(body)))
        f.flush()


#: Room kept in manifest.json beyond its first content, for its updates (roster, rows, the
#: reason of an abort; see :func:`write_json`) [bytes].
MANIFEST_ROOM = 32 * 1024


def read_manifest(out_dir: Path) -> dict[str, Any]:
    return json.loads((Path(out_dir) / "manifest.json").read_text())


def write_manifest(out_dir: Path, data: dict[str, Any]) -> None:
    """Write manifest.json, keeping at least the room it held (see :func:`write_json`)."""
    path = Path(out_dir) / "manifest.json"
    size = path.stat().st_size if path.exists() else 0
    need = len(json.dumps(data, indent=2, default=str)) + MANIFEST_ROOM
    write_json(path, data, reserve=max(size, need))


class LagLog:
    """``realtime.csv`` of a paced run (``run.realtime``), a row a step as the orchestrator's
    status reports it: ``step``, ``t_s`` (start of the step [s]), ``release_late_s`` (how
    late the orchestrator released it after its wall-clock slot began [s]) and ``lag_s``
    (when every simulator had reported it, after the end of its slot [s]; negative: within
    the slot). Appended and flushed row by row, so a crash keeps every row."""

    HEADER = "step,t_s,release_late_s,lag_s\n"

    def __init__(self, path: Path, step_s: int):
        self.path = Path(path)
        self.step_s = int(step_s)
        self.lags: list[float] = []
        self.release_late: list[float] = []
        self._file = None

    def add(self, step: int, release_late_s: float, lag_s: float) -> None:
        if self._file is None:
            new = not self.path.exists()
            self._file = open(self.path, "a")  # noqa: SIM115 - kept open, closed in close()
            if new:
                self._file.write(self.HEADER)
        self._file.write(f"{step},{step * self.step_s},{release_late_s:.6f},{lag_s:.6f}\n")
        self._file.flush()
        self.lags.append(lag_s)
        self.release_late.append(release_late_s)

    def summary(self) -> dict[str, Any] | None:
        """Steps paced, the largest and the 99th-percentile lag and release delay [s]."""
        if not self.lags:
            return None
        lags, late = np.asarray(self.lags), np.asarray(self.release_late)
        return {
            "steps": len(lags),
            "lag_max_s": float(lags.max()),
            "lag_p99_s": float(np.percentile(lags, 99)),
            "release_late_max_s": float(late.max()),
            "release_late_p99_s": float(np.percentile(late, 99)),
        }

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
