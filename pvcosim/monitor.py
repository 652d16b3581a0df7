"""``pvcosim monitor``: watch a running co-simulation from anywhere on the network.

A plain Zenoh client on the router (it declares only subscribers, so attaching or detaching
never changes a run): one line per simulated minute with the feeder's lowest and highest
voltage, the monitored bus, the SVR tap, the available and procured HVAC flexibility and the
participant that held up the lockstep the longest. By default it subscribes only to what that
line needs (the grid, flexibility, status and stop topics of every run), so the router does
not forward it the house arrays. A key expression (``pvcosim/case1/data/houses/**``) adds a
line per message on it: its scalars, and each array's mean and range.
"""

from __future__ import annotations

import queue
import sys
import time
from typing import Any, TextIO

import numpy as np
import zenoh

from pvcosim.bus.codec import decode
from pvcosim.bus.config import DEFAULT_ROUTER, open_session, zenoh_config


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
    if s is not None and s.get("event") == "minute":
        timing = s.get("timing_s", {})
        slow = s.get("slowest", "")
        out.append(f"slowest {slow} {1000 * timing.get(slow, 0.0):.2f} ms")
    return "  ".join(out)


# What the minute line needs, in every run: grid, flexibility, status and stop.
MINUTE_KEYS = (
    "pvcosim/*/data/grid/*",
    "pvcosim/*/data/flex/*",
    "pvcosim/*/ctl/status",
    "pvcosim/*/ctl/stop",
)
SHOWN = ("grid", "flex", "status")


def format_message(key: str, msg: dict[str, Any]) -> str:
    """One line for any bus message: scalars as they are, arrays as mean [min..max] (n)."""
    out = [f"{key} minute {msg.get('minute', '?')}"]
    for name, value in msg.items():
        if name in ("run", "minute", "sender"):
            continue
        if isinstance(value, np.ndarray) and value.size and value.dtype.kind in "biuf":
            v = value.astype(float)
            out.append(f"{name} {v.mean():.4g} [{v.min():.4g}..{v.max():.4g}] ({v.size})")
        elif isinstance(value, bool | int | float | str) or value is None:
            out.append(f"{name} {value}")
    return "  ".join(out)


def monitor(
    connect: str = DEFAULT_ROUTER,
    key_expr: str | None = None,
    *,
    minutes: int | None = None,
    seconds: float | None = None,
    stream: TextIO = sys.stdout,
) -> int:
    """Print a line per minute until ``minutes`` lines, ``seconds`` elapsed, the run's stop or
    Ctrl-C; returns the number of minute lines printed. ``key_expr`` adds a line for every
    message on it."""
    inbox: queue.Queue = queue.Queue()

    def on_sample(sample: zenoh.Sample, extra: bool = False) -> None:
        try:
            inbox.put((str(sample.key_expr), decode(sample.payload.to_bytes()), extra))
        except Exception:  # noqa: BLE001 - not a pvcosim payload: ignore it
            pass

    printed = 0
    pending: dict[tuple[str, int], dict[str, dict]] = {}
    deadline = None if seconds is None else time.monotonic() + seconds
    conf = zenoh_config("client", connect=[connect], connect_timeout_s=10)
    with open_session(conf) as session:
        for key in MINUTE_KEYS:
            session.declare_subscriber(key, on_sample)
        if key_expr is not None:
            session.declare_subscriber(key_expr, lambda s: on_sample(s, extra=True))
        try:
            while minutes is None or printed < minutes:
                if deadline is not None and time.monotonic() > deadline:
                    break
                try:
                    key, msg, extra = inbox.get(timeout=0.2)
                except queue.Empty:
                    continue
                parts = key.split("/")
                if len(parts) < 4 or not isinstance(msg, dict) or "minute" not in msg:
                    continue
                run, what = parts[1], parts[3]  # data/<topic>/<sender> or ctl/<what>[/...]
                if extra:  # the user's key expression (it may also match a minute topic)
                    stream.write(format_message(key, msg) + "\n")
                    continue
                if parts[2] == "ctl" and parts[3] == "stop":
                    stream.write(f"{run} stopped: {msg.get('reason')}\n")
                    break
                if what not in SHOWN:
                    continue
                if what == "status" and msg.get("event") != "minute":
                    continue
                slot = pending.setdefault((run, int(msg["minute"])), {})
                slot[what] = msg
                if what == "status":  # the orchestrator's status closes the minute
                    stream.write(format_minute(run, int(msg["minute"]), slot) + "\n")
                    stream.flush()
                    printed += 1
                    for k in [k for k in pending if k[0] == run and k[1] <= int(msg["minute"])]:
                        del pending[k]
        except KeyboardInterrupt:
            pass
    return printed
