"""``pvcosim monitor``: watch a running co-simulation from anywhere on the network.

A Zenoh client on the run's router under the run's read-only ``monitor`` identity (its
credentials file: ``monitor.json`` in the results folder of a ``pvcosim run`` while it runs,
``KEYS/monitor/credentials.json`` of ``pvcosim certs`` for a compose file). The router lets
that identity subscribe to the run's keys and publish nothing, so attaching or detaching never
changes a run. It shows one line per block of simulated minutes (the orchestrator's status
comes once a block, ``schedule.block_min``) for the block's last minute, with the feeder's
lowest and highest voltage, the monitored bus, the SVR tap, the available and procured HVAC
flexibility and the participant that held up the lockstep the longest, refreshed ten times a
second. By default it subscribes only to what that line needs (the run's grid, flexibility,
status and stop topics), so the router does not forward it the house arrays, and the samples
wait in Zenoh's ring buffers between refreshes, so the monitor does no Python work per message.
A key expression
(``pvcosim/case1/data/houses/**``) adds a line per message on it: its scalars, and each
array's mean and range.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

import numpy as np
import zenoh
from zenoh.handlers import RingChannel

from pvcosim.bus.codec import decode
from pvcosim.bus.config import open_session
from pvcosim.bus.schema import unbatch
from pvcosim.bus.security import Identity, client_config


def format_minute(run: str, minute: int, parts: dict[str, dict[str, Any]]) -> str:
    """One monitor line from the messages of one minute (any of them may be missing)."""
    out = [f"{run} minute {minute:5d}"]
    g = parts.get("grid")
    if g is not None:
        v = np.asarray(g["v_pu"])
        out.append(f"v {v[1:].min():.4f}-{v[1:].max():.4f} p.u.")
        out.append(f"bus{g['monitored_bus']} {g['v_control_pu']:.4f}")
        if g.get("tap") is not None:
            out.append(f"tap {g['tap']:+d}")
    f = parts.get("flex")
    if f is not None:
        out.append(
            f"HVAC flex +{f['flex_hvac_up_kw']:.0f}/-{f['flex_hvac_down_kw']:.0f} kW"
            f" used +{f['used_hvac_up_kw']:.0f}/-{f['used_hvac_down_kw']:.0f}"
        )
    s = parts.get("status")
    if s is not None and s.get("event") == "step":
        timing = s.get("timing_s", {})
        slow = s.get("slowest", "")
        out.append(f"slowest {slow} {1000 * timing.get(slow, 0.0):.2f} ms")
    return "  ".join(out)


def minute_keys(run: str) -> dict[str, str]:
    """What the minute line needs, of one run."""
    return {
        "grid": f"pvcosim/{run}/data/grid/*",
        "flex": f"pvcosim/{run}/data/flex/*",
        "status": f"pvcosim/{run}/ctl/status",
    }


class MonitorError(ValueError):
    """A monitor that cannot attach as asked."""


RING = 4096  # samples kept per subscription between two refreshes (older ones are dropped)
KEEP = 64  # undecoded samples of each minute topic kept to find the shown minute's


def format_message(key: str, msg: dict[str, Any]) -> str:
    """One line for any bus message: scalars as they are, arrays as mean [min..max] (n)."""
    out = [f"{key} step {msg.get('step', '?')}"]
    for name, value in msg.items():
        if name in ("run", "step", "sender"):
            continue
        if isinstance(value, np.ndarray) and value.size and value.dtype.kind in "biuf":
            v = value.astype(float)
            out.append(f"{name} {v.mean():.4g} [{v.min():.4g}..{v.max():.4g}] ({v.size})")
        elif isinstance(value, bool | int | float | str) or value is None:
            out.append(f"{name} {value}")
    return "  ".join(out)


def monitor(
    ident: Identity,
    key_expr: str | None = None,
    *,
    minutes: int | None = None,
    seconds: float | None = None,
    every_s: float = 0.1,
    stream: TextIO = sys.stdout,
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
    with open_session(client_config(ident, connect_timeout_s=10)) as session:
        subs = {w: session.declare_subscriber(k, RingChannel(RING)) for w, k in keys.items()}
        stop = session.declare_subscriber(f"pvcosim/{run}/ctl/stop", RingChannel(16))
        extra = None
        if key_expr is not None:
            extra = session.declare_subscriber(key_expr, RingChannel(RING))
        try:
            stopped = None
            while (minutes is None or printed < minutes) and stopped is None:
                if deadline is not None and time.monotonic() > deadline:
                    break
                time.sleep(every_s)  # the display's refresh period, not a synchronisation
                for key, msg in _decoded(_drain(extra)):
                    stream.write(format_message(key, msg) + "\n")
                for key, msg in _decoded(_drain(stop)):
                    stopped = f"{key.split('/')[1]} stopped: {msg.get('reason')}\n"
                # Only the samples of the minute shown are decoded (newest first).
                for what, sub in subs.items():
                    raw[what] = (raw[what] + _drain(sub))[-KEEP:]
                shown = _newest_minute(raw)
                if shown is not None:
                    run, k, parts = shown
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
                    _drain(sub)
                    sub.undeclare()
    return printed


def _newest_minute(raw: dict[str, list]) -> tuple[str, int, dict[str, dict]] | None:
    """(run, minute, parts) of the newest minute the orchestrator's status closed, with the
    grid and flexibility messages of that minute if they are among the kept samples."""
    for key, msg in _decoded(reversed(raw["status"])):
        if msg.get("event") == "step":
            run, k = key.split("/")[1], int(msg["step"])
            break
    else:
        return None
    parts = {"status": msg}
    for what in ("grid", "flex"):
        for key, m in _decoded(reversed(raw[what])):
            if key.split("/")[1] == run and int(m["step"]) == k:
                parts[what] = m
                break
    return run, k, parts


def _drain(sub) -> list[tuple[str, bytes]]:
    """Every queued sample of ``sub`` as ``(key, payload)``, undecoded."""
    out = []
    while sub is not None and (sample := sub.try_recv()) is not None:
        out.append((str(sample.key_expr), sample.payload.to_bytes()))
    return out


def _decoded(samples):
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
