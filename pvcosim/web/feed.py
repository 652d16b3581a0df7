"""What the dashboard shows, and where it comes from: a live run's bus or a results folder.

:class:`Board` holds the dashboard's state: time series of the run (one row per step, in
hours of the day), the newest voltage profile, the participants' step times, the progress
and, after the end, the metrics. Two feeds fill it:

- :class:`LiveFeed`: a Zenoh client under the run's read-only ``monitor`` identity. Its
  subscriptions keep their samples in Zenoh's ring buffers (:class:`zenoh.handlers.RingChannel`,
  filled on the Rust side), and :meth:`LiveFeed.poll`, called by the web server's event loop a
  few times a second, drains them, so no Python runs per message on Zenoh's threads. It decodes
  the grid, flexibility and status messages (a few per step, tens of values each) and, of the
  house arrays, only the zone temperatures, summarised as median and range of each step. With a
  credentials file it watches the file: a new run writes new credentials (a new CA) there, and
  the feed opens a new session with them; a router that goes and comes back with the same
  credentials is reconnected to by Zenoh itself.
- :func:`load_results`: a finished (or stopped) run's folder, read once.

The board is reset (a new :attr:`Board.generation`) when a new run starts: the orchestrator's
``start`` status, a grid step that goes back, or new credentials.
"""

from __future__ import annotations

import concurrent.futures
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.monitor import drain

# ANSI C84.1 range A at the service entrance [p.u.]: the recorder's, which its metrics use
from pvcosim.results.metrics import ANSI_HIGH_PU, ANSI_LOW_PU
from pvcosim.scenario_keys import setting
from pvcosim.timebase import steps_in

#: Rows kept per series (the oldest go beyond): two days of minutes.
KEEP_ROWS = 2 * 1440
#: Samples Zenoh keeps per subscription between two polls (older ones are dropped).
RING = 4096
#: House messages kept between two polls: each holds up to 10,000 houses' arrays.
RING_HOUSES = 128
#: Steps of house temperatures waiting for their other pools' messages.
PENDING_STEPS = 32

GRID_COLS = ("t_h", "v_ctl_pu", "v_min_pu", "v_max_pu", "tap", "p_load_kw", "p_pv_kw")
FLEX_COLS = ("t_h", "avail_up_kw", "avail_down_kw", "used_up_kw", "used_down_kw")
TEMP_COLS = ("t_h", "t_med_c", "t_min_c", "t_max_c")


class WebError(ValueError):
    """A dashboard that cannot start as asked (one line, no traceback)."""


class Series:
    """Rows of one plot's data source, appended in step order; at most ``keep`` are kept.

    Rows are counted from the first ever appended, so a reader holding a count (its cursor)
    gets what came since with :meth:`since`.
    """

    def __init__(self, cols: tuple[str, ...], keep: int = KEEP_ROWS):
        self.cols = cols
        self.keep = keep
        self.data: dict[str, list] = {c: [] for c in cols}
        self.base = 0  # rows dropped at the front

    def __len__(self) -> int:
        return len(self.data[self.cols[0]])

    @property
    def end(self) -> int:
        """Rows ever appended."""
        return self.base + len(self)

    def add(self, row: dict[str, float]) -> None:
        for c in self.cols:
            self.data[c].append(row[c])
        if len(self) > self.keep + self.keep // 4:
            drop = len(self) - self.keep
            for c in self.cols:
                del self.data[c][:drop]
            self.base += drop

    def since(self, cursor: int) -> dict[str, list] | None:
        """The rows after ``cursor``; None if some of them were dropped already."""
        if cursor < self.base:
            return None
        i = cursor - self.base
        return {c: v[i:] for c, v in self.data.items()}

    def last(self, col: str) -> float | None:
        v = self.data[col]
        return v[-1] if v else None


class Board:
    """The state of one dashboard: what every panel shows.

    Parameters
    ----------
    run_id : str
        The run shown.
    plan : dict, optional
        The run's ``plan.json``; without it the steps are taken as minutes, the warm-up is
        shown like the recorded steps and the progress has no end.
    """

    def __init__(self, run_id: str, plan: dict[str, Any] | None = None):
        self.run_id = run_id
        self.generation = 0
        self.version = 0  # changes whenever anything but the series changes
        self.note = ""  # connection state, shown in the header
        self.live = True  # False: a results folder (no step times there)
        self.set_plan(plan)
        self._clear()

    def set_plan(self, plan: dict[str, Any] | None) -> None:
        self.plan = plan
        scenario = (plan or {}).get("scenario", {})
        run = scenario.get("run", {})
        self.step_s = int(setting(scenario, "run.step_s"))
        if plan is not None:
            self.record_from = steps_in(setting(scenario, "run.start_minute"), self.step_s)
            self.last_step = self.record_from + steps_in(run["minutes"], self.step_s) - 1
            grid = plan["scenario"].get("grid", {})
            self.svr = bool(setting(scenario, "grid.svr.enabled"))
            self.monitored_bus = grid.get("monitored_bus")
            self.n_houses = len(plan.get("house_bus", [])) or None
        else:
            self.record_from = self.last_step = None
            self.svr = self.monitored_bus = self.n_houses = None

    def _clear(self) -> None:
        self.grid = Series(GRID_COLS)
        self.flex = Series(FLEX_COLS)
        self.temp = Series(TEMP_COLS)
        self.profile: dict[str, list] = {"bus": [], "v_pu": []}
        self.profile_step: int | None = None
        self.timing_ms: dict[str, float] = {}
        self.slowest = ""
        self.wall_s_per_step: float | None = None
        self.step: int | None = None  # newest step closed by the orchestrator's status
        self.last_grid_step: int | None = None
        self.stopped: dict[str, Any] | None = None
        self.run_last_step: int | None = None  # from the orchestrator's status, without a plan
        self.metrics: dict[str, Any] | None = None
        self.metrics_source = ""
        self.started_wall = time.time()
        self._houses: dict[int, dict[str, np.ndarray]] = {}  # step -> sender -> t_zone_c
        self._house_senders: set[str] = set()

    def reset(self, why: str = "") -> None:
        """A new run: every panel starts again."""
        self._clear()
        self.generation += 1
        self.version += 1
        if why:
            self.note = why

    # -- time -------------------------------------------------------------------------------
    def hours(self, step: int) -> float:
        """Start of ``step`` [h from the scenario's minute 0: time of day on the first day]."""
        return step * self.step_s / 3600.0

    def clock(self, step: int) -> str:
        """``step`` as time of day, with the day where it is not the first."""
        day, t = divmod(int(step) * self.step_s, 86400)
        text = f"{t // 3600:02d}:{t // 60 % 60:02d}"
        if self.step_s < 60:
            text += f":{t % 60:02d}"
        return text if day == 0 else f"day {day}, {text}"

    def shown(self, step: int) -> bool:
        """Whether ``step`` goes into the plots (recorded steps only, where the plan says)."""
        return self.record_from is None or self.record_from <= step <= self.last_step

    # -- messages ---------------------------------------------------------------------------
    def on_grid(self, msg: dict[str, Any]) -> None:
        k = int(msg["step"])
        if self.last_grid_step is not None and k <= self.last_grid_step:
            self.reset(f"step went back from {self.last_grid_step} to {k}: a new run")
        self.last_grid_step = k
        v = np.asarray(msg["v_pu"], dtype=float)
        bus = np.asarray(msg["bus"])
        self.profile = {"bus": bus.tolist(), "v_pu": v.tolist()}
        self.profile_step = k
        if self.monitored_bus is None:
            self.monitored_bus = int(msg["monitored_bus"])
        if self.svr is None and msg.get("tap") is not None:
            self.svr = True
        self.version += 1
        if not self.shown(k):
            return
        tap = msg.get("tap")
        rest = v[1:] if v.size > 1 else v  # every bus but the substation
        self.grid.add(
            {
                "t_h": self.hours(k),
                "v_ctl_pu": float(msg["v_control_pu"]),
                "v_min_pu": float(rest.min()),
                "v_max_pu": float(rest.max()),
                "tap": float("nan") if tap is None else float(tap),
                "p_load_kw": float(np.sum(msg["p_load_kw"])),
                "p_pv_kw": float(np.sum(msg["p_pv_kw"])),
            }
        )

    def on_flex(self, msg: dict[str, Any]) -> None:
        k = int(msg["step"])
        if not self.shown(k):
            return
        self.flex.add(
            {
                "t_h": self.hours(k),
                "avail_up_kw": float(msg["flex_hvac_up_kw"]) + float(msg["flex_dhw_up_kw"]),
                "avail_down_kw": float(msg["flex_hvac_down_kw"]) + float(msg["flex_dhw_down_kw"]),
                "used_up_kw": float(msg["used_hvac_up_kw"]) + float(msg["used_dhw_up_kw"]),
                "used_down_kw": float(msg["used_hvac_down_kw"]) + float(msg["used_dhw_down_kw"]),
            }
        )

    def on_houses(self, sender: str, step: int, t_zone_c: np.ndarray) -> None:
        """One pool's zone temperatures of one step; a step goes into the band once every
        pool's are in (all the plan's houses, or, without a plan, every pool seen so far
        once a later step of one of them came)."""
        if not self.shown(step) or (self.temp.end and step <= self._temp_step):
            return
        self._house_senders.add(sender)
        self._houses.setdefault(step, {})[sender] = np.asarray(t_zone_c, dtype=float)
        newest = max(self._houses)
        for k in sorted(self._houses):
            parts = self._houses[k]
            n = sum(a.size for a in parts.values())
            whole = (
                n == self.n_houses
                if self.n_houses
                else (set(parts) == self._house_senders and k < newest)
            )
            if whole:
                t = np.concatenate(list(parts.values()))
                self.temp.add(
                    {
                        "t_h": self.hours(k),
                        "t_med_c": float(np.median(t)),
                        "t_min_c": float(t.min()),
                        "t_max_c": float(t.max()),
                    }
                )
                self._temp_step = k
                for j in [j for j in self._houses if j <= k]:
                    del self._houses[j]
            elif k < newest - PENDING_STEPS:
                del self._houses[k]  # a pool's message of it was lost: no band there

    _temp_step = -(10**12)

    def on_status(self, msg: dict[str, Any]) -> None:
        if msg.get("event") == "start":
            if self.step is not None or self.last_grid_step is not None:
                self.reset("the run started again")
            self.version += 1
            return
        if msg.get("event") != "step":
            return
        self.step = int(msg["step"])
        if self.last_step is None and isinstance(msg.get("last_step"), int):
            self.run_last_step = int(msg["last_step"])  # the run's last step (no plan)
        timing = msg.get("timing_s") or {}
        self.timing_ms = {str(n): 1000.0 * float(s) for n, s in timing.items()}
        self.slowest = str(msg.get("slowest", ""))
        self.wall_s_per_step = msg.get("wall_s_per_step")
        self.version += 1

    def on_stop(self, msg: dict[str, Any]) -> None:
        self.stopped = {
            "ok": bool(msg.get("ok")),
            "reason": str(msg.get("reason", "")),
            "wall_s": msg.get("wall_s"),
        }
        self.version += 1

    def set_metrics(self, metrics: dict[str, Any], source: str) -> None:
        self.metrics = metrics
        self.metrics_source = source
        self.version += 1

    # -- text -------------------------------------------------------------------------------
    def progress(self) -> dict[str, Any]:
        """Where the run is: step, its time of day, of how many, finished or not."""
        k = self.step if self.step is not None else self.last_grid_step
        out: dict[str, Any] = {"step": k, "of": None, "clock": None, "phase": "waiting"}
        if k is None:
            return out
        out["clock"] = self.clock(k)
        out["phase"] = "running"
        if self.record_from is not None:
            total = self.last_step - self.record_from + 1
            out["of"] = total
            out["done"] = max(0, min(total, k - self.record_from + 1))
            if k < self.record_from:
                out["phase"] = "warm-up"
                out["warmup_left"] = self.record_from - k - 1
        elif self.run_last_step is not None:
            out["of_last"] = self.run_last_step
        if self.stopped is not None:
            out["phase"] = "completed" if self.stopped["ok"] else "stopped"
        return out

    def seen_metrics(self) -> dict[str, Any]:
        """Metrics from what the dashboard saw (when the run's metrics.json is not readable)."""
        g = self.grid.data
        if not g["t_h"]:
            return {}
        v = np.asarray(g["v_ctl_pu"])
        below = np.clip(ANSI_LOW_PU - v, 0, None) + np.clip(v - ANSI_HIGH_PU, 0, None)
        taps = np.asarray(g["tap"], dtype=float)
        out = {
            "min_voltage_pu": float(np.min(g["v_min_pu"])),
            "max_voltage_pu": float(np.max(g["v_max_pu"])),
            "monitored_bus": self.monitored_bus,
            "voltage_excursion_pu_min": float(below.sum() * self.step_s / 60.0),
            "steps_seen": len(v),
        }
        if np.isfinite(taps).any():
            t = taps[np.isfinite(taps)]
            out["svr_tap_operations_seen"] = int(np.abs(np.diff(t)).sum())
        return out


# -- live --------------------------------------------------------------------------------------
def _messages(samples):
    """``(key, message)`` for each pvcosim message of the samples, a batch step by step
    (:func:`pvcosim.monitor.decoded`), those stamped with an integer step."""
    from pvcosim.monitor import decoded

    for key, m in decoded(samples):
        if isinstance(m.get("step"), int):
            yield key, m


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON object from ``path``, or None if it is not there (yet) or not whole."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


class LiveFeed:
    """A running co-simulation's bus, read under its ``monitor`` identity.

    Parameters
    ----------
    board : Board
        Filled by :meth:`poll`.
    identity : pvcosim.bus.security.Identity, optional
        The identity to attach with (when no ``credentials`` file is watched).
    credentials : pathlib.Path, optional
        The monitor's credentials file (``RESULTS/monitor.json``): read at the start and again
        whenever it changes (a new run of the same folder writes new ones).
    connect : str, optional
        Router endpoint to use instead of the credentials' one.
    results : pathlib.Path, optional
        The run's results folder: its ``plan.json`` gives the run's length and steps, its
        ``metrics.json`` the metrics after the end.
    """

    def __init__(
        self,
        board: Board,
        *,
        identity=None,
        credentials: Path | None = None,
        connect: str | None = None,
        results: Path | None = None,
    ):
        self.board = board
        self.identity = identity
        self.credentials = credentials
        self.connect = connect
        self.results = results
        self.session = None
        self.subs: dict[str, Any] = {}
        self._pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="pvcosim-web")
        self._opening: concurrent.futures.Future | None = None
        self._cred_stamp: tuple | None = None
        self._retry_at = 0.0
        self._plan_stamp: tuple | None = None
        self.errors: list[str] = []  # connection problems, newest last (also on the page)

    # -- the session ------------------------------------------------------------------------
    def _stamp(self, path: Path) -> tuple | None:
        try:
            st = path.stat()
        except OSError:
            return None
        return (st.st_ino, st.st_mtime_ns, st.st_size)

    def _want_identity(self):
        """The identity to attach with now, and whether it is new (None: none yet)."""
        from pvcosim.bus.security import CredentialsError, read_identity

        if self.credentials is None:
            return self.identity, self.session is None and self._opening is None
        stamp = self._stamp(self.credentials)
        if stamp is None:
            if self.session is None and self._opening is None:
                self.board.note = f"waiting for {self.credentials.name} (the run's credentials)"
            return None, False
        if stamp == self._cred_stamp:
            return self.identity, False
        try:
            ident = read_identity(self.credentials)
        except CredentialsError as exc:  # half written, or not for us: try again later
            self.board.note = str(exc)
            return None, False
        if self.connect:
            ident = replace(ident, router=self.connect)
        self._cred_stamp = stamp
        return ident, True

    def _open(self, ident):
        """Open a client session and declare the subscriptions (in the worker thread)."""
        import zenoh
        from zenoh.handlers import RingChannel

        from pvcosim.bus import topics
        from pvcosim.bus.config import open_session
        from pvcosim.bus.security import client_config

        session = open_session(client_config(ident, connect_timeout_s=10))
        try:
            run = ident.run_id
            # The readers' copy of the run (pvcosim.bus.mirror): a dashboard never holds it up.
            keys = {
                "grid": (topics.data_all(run, "grid"), RING),
                "flex": (topics.data_all(run, "flex"), RING),
                "houses": (topics.data_all(run, "houses"), RING_HOUSES),
                "status": (topics.status(run), 256),
                "stop": (topics.stop(run), 16),
            }
            subs = {
                what: session.declare_subscriber(topics.mirror(key), RingChannel(n))
                for what, (key, n) in keys.items()
            }
        except zenoh.ZError:
            session.close()
            raise
        return session, subs

    def _close_session(self) -> None:
        for sub in self.subs.values():  # drained: the close never waits on them
            drain(sub)
            sub.undeclare()
        self.subs = {}
        if self.session is not None:
            self.session.close()
            self.session = None

    def _connection(self) -> None:
        """Follow the credentials: open a session with new ones, swap it in once open."""
        import zenoh

        if self._opening is not None:
            if not self._opening.done():
                return
            fut, self._opening = self._opening, None
            try:
                session, subs = fut.result()
            except zenoh.ZError as exc:
                msg = f"cannot reach the run's router at {self._opening_router}: {exc}"
                self.errors.append(msg)
                self.board.note = msg + " (trying again)"
                self.board.version += 1
                self._retry_at = time.monotonic() + 2.0
                self._cred_stamp = None  # read the file again next time
                return
            self._close_session()
            self.session, self.subs = session, subs
            self.board.note = f"attached to run {self.board.run_id} at {self._opening_router}"
            self.board.version += 1
            return
        if time.monotonic() < self._retry_at:
            return
        ident, new = self._want_identity()
        if ident is None or not new:
            return
        if ident.run_id != self.board.run_id or self.session is not None:
            self.board.run_id = ident.run_id
            self.board.reset("new credentials: a new run")
        self.identity = ident
        self._opening_router = ident.router
        self.board.note = f"connecting to {ident.router}"
        self.board.version += 1
        self._opening = self._pool.submit(self._open, ident)

    _opening_router = ""

    def _follow_plan(self) -> None:
        if self.results is None:
            return
        path = self.results / "plan.json"
        stamp = self._stamp(path)
        if stamp is None or stamp == self._plan_stamp:
            return
        plan = read_json(path)
        if plan is not None and plan.get("run_id") == self.board.run_id:
            self._plan_stamp = stamp
            self.board.set_plan(plan)
            self.board.version += 1

    def _follow_metrics(self) -> None:
        b = self.board
        if b.stopped is None or b.metrics is not None and b.metrics_source == "metrics.json":
            return
        if self.results is not None:
            path = self.results / "metrics.json"
            try:
                fresh = path.stat().st_mtime >= b.started_wall - 1.0
            except OSError:
                fresh = False
            m = read_json(path) if fresh else None
            if m is not None:
                b.set_metrics(m, "metrics.json")
                return
        if b.metrics is None:
            b.set_metrics(b.seen_metrics(), "seen")

    # -- each poll --------------------------------------------------------------------------
    def poll(self) -> None:
        """Follow the credentials and drain the subscriptions into the board (on the web
        server's event loop)."""
        self._connection()
        self._follow_plan()
        if self.subs:
            b = self.board
            for what, take in (
                ("status", lambda _k, m: b.on_status(m)),
                ("grid", lambda _k, m: b.on_grid(m)),
                ("flex", lambda _k, m: b.on_flex(m)),
                ("houses", self._houses),
                ("stop", lambda _k, m: b.on_stop(m)),
            ):
                for key, msg in _messages(drain(self.subs[what])):
                    try:
                        take(key, msg)
                    except (KeyError, TypeError, ValueError, IndexError) as exc:
                        # not what docs/topics.md says (the run's own checks stop such a
                        # run): the message is not shown
                        self.board.note = f"a message on {key} not shown: {exc!r}"
                        self.board.version += 1
        self._follow_metrics()

    def _houses(self, key: str, msg: dict[str, Any]) -> None:
        t = msg.get("t_zone_c")
        if isinstance(t, np.ndarray) and t.size:
            self.board.on_houses(key.rsplit("/", 1)[-1], int(msg["step"]), t)

    def close(self) -> None:
        if self._opening is not None:
            try:
                session, subs = self._opening.result(timeout=15)
            except Exception:  # noqa: BLE001 - it failed to open: nothing to close
                pass
            else:
                self.session, self.subs = session, subs
        self._close_session()
        self._pool.shutdown(wait=False)


# -- a results folder --------------------------------------------------------------------------
def _read_table(folder: Path, name: str, columns: list[str], last_files: int):
    """Columns of a results table's last ``last_files`` day files (``t_s`` from ``minute``
    for tables without it)."""
    import pyarrow.parquet as pq

    files = sorted((folder / f"{name}.parquet").glob("*.parquet"))[-last_files:]
    have = set(pq.read_schema(files[0]).names)
    cols = [c for c in columns if c in have]
    if "t_s" not in have:
        cols = ["minute", *[c for c in cols if c != "t_s"]]
    df = pq.read_table(files, columns=cols).to_pandas()
    if "t_s" not in df:
        df["t_s"] = df["minute"].astype("int64") * 60
    return df


def load_results(folder: str | Path) -> Board:
    """The board of a finished (or stopped) run's results folder (docs/results.md).

    Raises
    ------
    WebError
        Not a results folder, or its tables cannot be read.
    """
    folder = Path(folder)
    plan = read_json(folder / "plan.json")
    if plan is None:
        raise WebError(f"{folder}: not a pvcosim results folder (no readable plan.json)")
    missing = [
        t
        for t in ("bus", "system", "house")
        if not any((folder / f"{t}.parquet").glob("*.parquet"))
    ]
    if missing:
        raise WebError(
            f"{folder}: no {', '.join(missing)} table yet (a run still going, or one whose "
            f"recorder stopped: pvcosim recover {folder})"
        )
    board = Board(plan["run_id"], plan)
    try:
        _fill(board, folder)
    except (OSError, ValueError, KeyError) as exc:
        raise WebError(f"{folder}: cannot read its tables: {exc}") from None
    manifest = read_json(folder / "manifest.json") or {}
    status = manifest.get("status", "")
    board.stopped = {
        "ok": status == "completed",
        "reason": manifest.get("abort_reason") or status or "finished",
        "wall_s": None,
    }
    metrics = read_json(folder / "metrics.json")
    if metrics is not None:
        board.set_metrics(metrics, "metrics.json")
        board.stopped["wall_s"] = metrics.get("wall_s")
    else:
        board.set_metrics(board.seen_metrics(), "seen")
    board.note = f"results folder {folder.name}"
    board.live = False
    return board


def _fill(board: Board, folder: Path) -> None:
    """The series of a results folder's tables, step by step."""
    step_s = board.step_s
    sysc = [
        "t_s",
        "tap",
        "v_control_pu",
        *(
            f"{a}_{u}_{d}_kw"
            for a in ("flex", "used")
            for u in ("hvac", "dhw")
            for d in ("up", "down")
        ),
    ]
    # a day file a simulated day: the last ones that hold the KEEP_ROWS steps shown (a year's
    # house table is never read whole), one more for a first day that is not whole
    days = -(-KEEP_ROWS * step_s // 86400) + 1
    system = _read_table(folder, "system", sysc, days).sort_values("t_s")
    bus = _read_table(folder, "bus", ["t_s", "bus", "v_pu", "p_load_kw", "p_pv_kw"], days)
    house = _read_table(folder, "house", ["t_s", "t_zone_c"], days)
    first_bus = int(bus["bus"].min())
    g = bus.groupby("t_s")
    per = g.agg(p_load_kw=("p_load_kw", "sum"), p_pv_kw=("p_pv_kw", "sum"))
    rest = bus[bus["bus"] != first_bus].groupby("t_s")["v_pu"]
    per["v_min_pu"], per["v_max_pu"] = rest.min(), rest.max()
    per = per.join(system.set_index("t_s"), how="inner").sort_index().iloc[-KEEP_ROWS:]
    t_h = per.index.to_numpy() / 3600.0
    tap = per["tap"].astype(float).to_numpy()
    board.svr = bool(np.isfinite(tap).any())
    for i, t in enumerate(t_h):
        board.grid.add(
            {
                "t_h": t,
                "v_ctl_pu": per["v_control_pu"].iat[i],
                "v_min_pu": per["v_min_pu"].iat[i],
                "v_max_pu": per["v_max_pu"].iat[i],
                "tap": tap[i],
                "p_load_kw": per["p_load_kw"].iat[i],
                "p_pv_kw": per["p_pv_kw"].iat[i],
            }
        )
        board.flex.add(
            {
                "t_h": t,
                "avail_up_kw": per["flex_hvac_up_kw"].iat[i] + per["flex_dhw_up_kw"].iat[i],
                "avail_down_kw": per["flex_hvac_down_kw"].iat[i] + per["flex_dhw_down_kw"].iat[i],
                "used_up_kw": per["used_hvac_up_kw"].iat[i] + per["used_dhw_up_kw"].iat[i],
                "used_down_kw": per["used_hvac_down_kw"].iat[i] + per["used_dhw_down_kw"].iat[i],
            }
        )
    temps = house.groupby("t_s")["t_zone_c"].agg(["median", "min", "max"]).sort_index()
    temps = temps.iloc[-KEEP_ROWS:]
    for t_s, row in temps.iterrows():
        board.temp.add(
            {
                "t_h": t_s / 3600.0,
                "t_med_c": row["median"],
                "t_min_c": row["min"],
                "t_max_c": row["max"],
            }
        )
    if len(per):
        last = per.index.max()
        now = bus[bus["t_s"] == last].sort_values("bus")
        board.profile = {"bus": now["bus"].tolist(), "v_pu": now["v_pu"].tolist()}
        board.profile_step = int(last // step_s)
        board.step = board.last_grid_step = board.profile_step
    board.version += 1
