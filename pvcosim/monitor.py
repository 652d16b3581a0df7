"""``pvcosim monitor``: watch a running co-simulation from anywhere on the network.

A Zenoh client on the run's router under the run's read-only ``monitor`` identity (its
credentials file: ``monitor.json`` in the results folder of a ``pvcosim run`` while it runs,
``KEYS/monitor/credentials.json`` of ``pvcosim certs`` for a compose file). The router lets
that identity read the readers' copy of the run's keys and publish nothing, so attaching,
detaching or stopping to read never changes nor slows a run (:mod:`pvcosim.bus.mirror`).
It shows a heading, then a line of at most 80 columns for the newest minute
the orchestrator's status closed (its status comes once a block, ``schedule.block_min``) at
each refresh (once a second by default): the local time of day, the step, the feeder's lowest
and highest voltage, the monitored bus, the SVR tap, the available and procured HVAC
flexibility and the participant that held up the lockstep the longest. By default it
subscribes only to what that line needs (the run's grid, flexibility, status and stop topics),
so the router does not forward it the house arrays, and the samples wait in Zenoh's ring
buffers between refreshes, so the monitor does no Python work per message. A key expression
(``pvcosim/case1/data/houses/*``) adds a few lines per message on it: its key and step, its
scalars, and each array as its count and min/median/max (integer arrays such as ids by their
range).
"""

from __future__ import annotations

import sys
import textwrap
import time
from typing import Any, TextIO

import numpy as np
import zenoh
from zenoh.handlers import RingChannel

from pvcosim.bus import topics
from pvcosim.bus.codec import decode
from pvcosim.bus.config import open_session
from pvcosim.bus.schema import unbatch
from pvcosim.bus.security import Identity, client_config

#: The minute line's columns: (heading, width). With the one-space gaps the line is 80
#: characters at most, so it fits an 80-column terminal.
COLUMNS = (
    ("time", 11), ("step", 8), ("v min", 6), ("v max", 6), ("v bus", 6), ("tap", 3),
    ("flex kW", 9), ("used kW", 9), ("slowest [ms]", 14),
)  # fmt: skip


def _kw(x: float) -> str:
    """A power for a narrow column: ``840``, ``9999``, ``52k`` (10 MW and more: ``10M``)."""
    if abs(x) >= 9_999_500:
        return f"{x / 1e6:.0f}M"
    if abs(x) >= 9_999.5:
        return f"{x / 1e3:.0f}k"
    return f"{x:.0f}"


def _ms(x: float) -> str:
    """Milliseconds in 6 characters at most."""
    return f"{x:.2f}" if x < 99.995 else f"{x:.1f}" if x < 999.95 else f"{x:.0f}"[:6]


def header(run: str, bus: int | None = None) -> str:
    """The two heading lines above the minute lines (``bus``: the monitored bus, if known)."""
    where = f"; v bus: bus {bus}" if bus is not None else ""
    title = f"run {run}: voltages in p.u.{where}; HVAC flexibility up/down"
    names = " ".join(f"{name:>{width}}" for name, width in COLUMNS)
    return f"{title[:80]}\n{names}"


def format_minute(run: str, minute: int, parts: dict[str, dict[str, Any]]) -> str:
    """One monitor line (at most 80 characters, the columns of :data:`COLUMNS`) from the
    messages of one minute; a missing message leaves its columns blank."""
    cells = {name: "" for name, _ in COLUMNS}
    s = parts.get("status") or {}
    clock = str(s.get("clock", ""))
    cells["time"] = clock if len(clock) <= 11 else clock[:-3]  # "d365 06:40:30": no seconds
    cells["step"] = str(minute)
    g = parts.get("grid")
    if g is not None:
        v = np.asarray(g["v_pu"])
        cells["v min"], cells["v max"] = f"{v[1:].min():.4f}", f"{v[1:].max():.4f}"
        cells["v bus"] = f"{g['v_control_pu']:.4f}"
        if g.get("tap") is not None:
            cells["tap"] = f"{g['tap']:+d}"
    f = parts.get("flex")
    if f is not None:
        cells["flex kW"] = f"{_kw(f['flex_hvac_up_kw'])}/{_kw(f['flex_hvac_down_kw'])}"
        cells["used kW"] = f"{_kw(f['used_hvac_up_kw'])}/{_kw(f['used_hvac_down_kw'])}"
    if s.get("event") == "step":
        slow = str(s.get("slowest", ""))
        ms = 1000 * s.get("timing_s", {}).get(slow, 0.0)
        cells["slowest [ms]"] = f"{slow[:7]} {_ms(ms):>6}"
    return " ".join(f"{cells[name][:width]:>{width}}" for name, width in COLUMNS).rstrip()


def minute_keys(run: str) -> dict[str, str]:
    """What the minute line needs, of one run."""
    return {
        "grid": topics.mirror(topics.data_all(run, "grid")),
        "flex": topics.mirror(topics.data_all(run, "flex")),
        "status": topics.mirror(topics.status(run)),
    }


class MonitorError(ValueError):
    """A monitor that cannot attach as asked."""


RING = 4096  # samples kept per subscription between two refreshes (older ones are dropped)
HEADER_EVERY = 40  # minute lines between two headers
KEEP = 64  # undecoded samples of each minute topic kept to find the shown minute's


def _summary(name: str, value: Any) -> str | None:
    """``name value`` for a scalar, ``name n=100 min/median/max`` for an array of numbers
    (ids, counts and flags by their range: a mean of house ids means nothing)."""
    if isinstance(value, np.ndarray) and value.size and value.dtype.kind in "biuf":
        if value.dtype.kind == "b":
            return f"{name} {int(value.sum())}/{value.size} true"
        if value.dtype.kind == "f":
            lo, mid, hi = np.nanmin(value), np.nanmedian(value), np.nanmax(value)
            return f"{name} n={value.size} {lo:.4g}/{mid:.4g}/{hi:.4g}"
        return f"{name} n={value.size} {value.min()}..{value.max()}"
    if isinstance(value, float):
        return f"{name} {value:.4g}"
    if isinstance(value, bool | int | str) or value is None:
        return f"{name} {value}"
    return None


def format_message(key: str, msg: dict[str, Any], width: int = 80) -> str:
    """Lines of at most ``width`` characters for any bus message: its key (less the
    ``pvcosim/<run>/data/`` part) and step, then its fields, arrays as their count and
    min/median/max."""
    short = key.split("/data/", 1)[-1]
    fields = [
        text
        for name, value in msg.items()
        if name not in ("run", "step", "sender") and (text := _summary(name, value)) is not None
    ]
    body = textwrap.wrap(
        "; ".join(fields), width=width, initial_indent="  ", subsequent_indent="  "
    )
    return "\n".join([f"{short} step {msg.get('step', '?')}"[:width], *body])


def monitor(
    ident: Identity,
    key_expr: str | None = None,
    *,
    minutes: int | None = None,
    seconds: float | None = None,
    every_s: float = 1.0,
    stream: TextIO = sys.stdout,
    connect_timeout_s: float = 10.0,
) -> int:
    """Print the newest complete minute every ``every_s`` seconds until ``minutes`` lines,
    ``seconds`` elapsed, the run's stop or Ctrl-C; returns the number of minute lines printed.
    ``key_expr`` adds a line for every message on it.

    Samples wait in Zenoh's own ring buffers (Rust side) and are drained at the display rate,
    so the monitor wakes ``1 / every_s`` times a second however fast the run goes, instead of
    once per message: a slow run shows every block's status, a fast one the newest at each
    refresh.
    """
    run = ident.run_id
    if key_expr is not None:
        try:
            inside = zenoh.KeyExpr(f"pvcosim/{run}/**").includes(zenoh.KeyExpr(key_expr))
        except zenoh.ZError as exc:
            raise MonitorError(f"monitor: {key_expr!r} is not a key expression: {exc}") from None
        if not inside:
            raise MonitorError(
                f"monitor: {key_expr!r} is outside run {run!r} (pvcosim/{run}/**): "
                "the monitor's identity may read this run's keys only"
            )
    printed = 0
    keys = minute_keys(run)
    raw: dict[str, list] = {what: [] for what in keys}
    deadline = None if seconds is None else time.monotonic() + seconds
    try:
        session = open_session(client_config(ident, connect_timeout_s=connect_timeout_s))
    except zenoh.ZError:
        raise MonitorError(
            f"monitor: no router of run {run!r} at {ident.router} within {connect_timeout_s:g} s "
            "(has the run ended, or is it on another endpoint? --connect ENDPOINT)"
        ) from None
    with session:
        subs = {w: session.declare_subscriber(k, RingChannel(RING)) for w, k in keys.items()}
        stop = session.declare_subscriber(topics.mirror(topics.stop(run)), RingChannel(16))
        extra = None
        if key_expr is not None:
            extra = session.declare_subscriber(topics.mirror(key_expr), RingChannel(RING))
        try:
            stopped = None
            while (minutes is None or printed < minutes) and stopped is None:
                if deadline is not None and time.monotonic() > deadline:
                    break
                time.sleep(every_s)  # the display's refresh period, not a synchronisation
                for key, msg in decoded(drain(extra)):
                    stream.write(format_message(key, msg) + "\n")
                for key, msg in decoded(drain(stop)):
                    stopped = f"{key.split('/')[1]} stopped: {msg.get('reason')}\n"
                # Only the samples of the minute shown are decoded (newest first).
                for what, sub in subs.items():
                    raw[what] = (raw[what] + drain(sub))[-KEEP:]
                shown = _newest_minute(raw)
                if shown is not None:
                    run, k, parts = shown
                    if printed % HEADER_EVERY == 0:
                        bus = parts.get("grid", {}).get("monitored_bus")
                        stream.write(header(run, bus) + "\n")
                    stream.write(format_minute(run, k, parts) + "\n")
                    printed += 1
                    raw["status"] = []
                if stopped:
                    stream.write(stopped)
                stream.flush()
        except KeyboardInterrupt:
            pass
        finally:
            for sub in [*subs.values(), stop, extra]:  # drained: close() never waits on them
                if sub is not None:
                    drain(sub)
                    sub.undeclare()
    return printed


def _newest_minute(raw: dict[str, list]) -> tuple[str, int, dict[str, dict]] | None:
    """(run, minute, parts) of the newest minute the orchestrator's status closed, with the
    grid and flexibility messages of that minute if they are among the kept samples."""
    for key, msg in decoded(reversed(raw["status"])):
        if msg.get("event") == "step":
            run, k = key.split("/")[1], int(msg["step"])
            break
    else:
        return None
    parts = {"status": msg}
    for what in ("grid", "flex"):
        for key, m in decoded(reversed(raw[what])):
            if key.split("/")[1] == run and int(m["step"]) == k:
                parts[what] = m
                break
    return run, k, parts


def drain(sub) -> list[tuple[str, bytes]]:
    """Every queued sample of ``sub`` as ``(key, payload)``, undecoded; the key is the run's
    own (a reader gets the readers' copy, :mod:`pvcosim.bus.mirror`)."""
    out = []
    while sub is not None and (sample := sub.try_recv()) is not None:
        out.append((topics.unmirror(str(sample.key_expr)), sample.payload.to_bytes()))
    return out


def decoded(samples):
    """``(key, message)`` of each pvcosim message among ``(key, payload)`` pairs, a batch's
    minutes one by one (:func:`pvcosim.bus.schema.unbatch`)."""
    for key, payload in samples:
        try:
            msg = decode(payload)
        except Exception:  # noqa: BLE001 - not a pvcosim payload: ignore it
            continue
        if isinstance(msg, dict) and "step" in msg:
            for m in unbatch(msg):
                yield key, m
