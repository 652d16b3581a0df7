"""The bus of one participant: its Zenoh session's subscriptions, publishers and liveliness.

Callbacks from Zenoh only put decoded messages on one queue (:attr:`Bus.inbox`), or leave them
in a channel of Zenoh's own until :meth:`Bus.drain` reads them; the service's main thread does
all the work. :class:`Bus` also keeps what it publishes on the keys it serves and answers a
consumer that missed a message (:mod:`pvcosim.bus.resend`), and asks its producers for one
that this participant missed (:meth:`Bus.pull`). The tests' fault injection
(``PVCOSIM_DROP``) and the traces of ``benchmarks/minute_trace.py`` (``PVCOSIM_TRACE_DIR``)
live here, where the messages go out and come in.
"""

from __future__ import annotations

import json
import os
import queue
import socket
import time
from typing import Any

import zenoh

from pvcosim.bus import resend, topics
from pvcosim.bus.codec import decode, encode

#: Time stamps of a traced run (``PVCOSIM_TRACE_DIR`` set; ``benchmarks/minute_trace.py``):
#: ``(monotonic ns, event, topic or step)`` for every message received and every step.
#: CLOCK_MONOTONIC is one clock for all processes of a machine, so the traces of the services
#: line up. None (the default): nothing is kept.
TRACE: list[tuple[int, str, Any]] | None = [] if os.environ.get("PVCOSIM_TRACE_DIR") else None


def _drops(text: str) -> frozenset[tuple[str, int]]:
    """``{(topic/sender, step)}`` from ``"houses/pool-1@3,weather/orchestrator@0"``."""
    out = set()
    for item in filter(None, (x.strip() for x in text.split(","))):
        what, _, step = item.rpartition("@")
        out.add((what, int(step)))
    return frozenset(out)


#: Fault injection for the tests (``PVCOSIM_DROP="houses/pool-1@3,..."``): the messages of
#: these ``data/<topic>/<sender>`` keys and steps are kept but never put, as if lost on the
#: way, so that a test can check the consumers recover them (:mod:`pvcosim.bus.resend`).
DROP = _drops(os.environ.get("PVCOSIM_DROP", ""))


def write_trace(name: str) -> None:
    """Write this process's trace as ``<PVCOSIM_TRACE_DIR>/<name>.json`` (if traced)."""
    if TRACE is not None:
        path = os.path.join(os.environ["PVCOSIM_TRACE_DIR"], f"{name}.json")
        with open(path, "w") as f:
            json.dump(TRACE, f)


def direct(callback) -> zenoh.handlers.Callback:
    """``callback`` run by Zenoh's receiving thread itself. By default zenoh-python hands
    every sample to a Python thread of its own to run the callback, one thread wake-up more
    per message; these callbacks only decode and queue, so they need none."""
    return zenoh.handlers.Callback(callback, indirect=False)


def decoded(sample: zenoh.Sample) -> Any:
    """A sample's message; ``{"_decode_error": ...}`` for a payload that does not decode
    (the receiver's check refuses it, naming key and sender; it must not kill Zenoh's
    thread)."""
    try:
        return decode(sample.payload.to_bytes())
    except Exception as exc:  # noqa: BLE001 - any garbage
        return {"_decode_error": repr(exc)}


class Bus:
    """One participant's connection to the bus.

    Parameters
    ----------
    session : zenoh.Session
        An open session (the caller closes it).
    run_id : str
        The run's id; every key lives under ``pvcosim/<run_id>/``.
    name : str
        This participant's name, the ``sender`` of everything it publishes.
    """

    def __init__(self, session: zenoh.Session, run_id: str, name: str):
        self.session = session
        self.run_id = run_id
        self.name = name
        self.inbox: queue.Queue = queue.Queue()
        self._subscribers: list[Any] = []
        self._fifos: list[tuple[str, zenoh.Subscriber]] = []
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._token = None
        self.kept: dict[str, resend.Kept] = {}

    def subscribe(self, key: str, tag: str) -> zenoh.Subscriber:
        """Queue every sample on ``key`` as ``(tag, key, message)``; returns the subscriber
        (``undeclare()`` it to stop early; the session's close undeclares the rest)."""

        def callback(sample: zenoh.Sample, tag: str = tag) -> None:
            if TRACE is not None:
                TRACE.append((time.monotonic_ns(), "rx", str(sample.key_expr)))
            self.inbox.put((tag, str(sample.key_expr), decoded(sample)))

        sub = self.session.declare_subscriber(key, direct(callback))
        self._subscribers.append(sub)
        return sub

    def subscribe_fifo(self, key: str, tag: str, capacity: int) -> zenoh.Subscriber:
        """Keep every sample on ``key`` in a channel of Zenoh's own (no Python per message
        until :meth:`drain` reads it). ``capacity`` must bound what can arrive between two
        drains: a full channel holds up this session's receiving."""
        sub = self.session.declare_subscriber(key, zenoh.handlers.FifoChannel(capacity))
        self._subscribers.append(sub)
        self._fifos.append((tag, sub))
        return sub

    def drain(self) -> list[tuple[str, str, Any]]:
        """``(tag, key, message)`` of every sample waiting in the channels of
        :meth:`subscribe_fifo`, decoded (a payload that does not decode as in
        :meth:`subscribe`)."""
        out = []
        for tag, sub in self._fifos:
            while (sample := sub.try_recv()) is not None:
                out.append((tag, str(sample.key_expr), decoded(sample)))
        return out

    def watch_liveliness(self, key: str, tag: str, history: bool) -> None:
        """Queue ``(tag, key, "join"|"leave")`` for liveliness tokens matching ``key``."""

        def callback(sample: zenoh.Sample, tag: str = tag) -> None:
            what = "join" if sample.kind == zenoh.SampleKind.PUT else "leave"
            self.inbox.put((tag, str(sample.key_expr), what))

        sub = self.session.liveliness().declare_subscriber(key, direct(callback), history=history)
        self._subscribers.append(sub)

    def announce(self) -> None:
        """Declare this participant's liveliness token: the join signal."""
        key = topics.alive(self.run_id, self.name, socket.gethostname(), os.getpid())
        self._token = self.session.liveliness().declare_token(key)

    def serve(self, keys: list[str], keep_steps: int) -> None:
        """Keep what is published on ``keys`` (of the last ``keep_steps`` steps) and answer a
        consumer that missed a message (:mod:`pvcosim.bus.resend`)."""
        for key in keys:
            self.kept[key] = resend.Kept(keep_steps)
            q = self.session.declare_queryable(
                key, direct(lambda query: resend.answer(self.kept, query))
            )
            self._subscribers.append(q)

    def publish(self, key: str, step: int, payload: dict[str, Any]) -> None:
        """Publish ``payload`` stamped with run id, step and sender (congestion: block)."""
        pub = self._publishers.get(key)
        if pub is None:
            pub = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK
            )
            self._publishers[key] = pub
        message = {"run": self.run_id, "step": int(step), "sender": self.name}
        message.update(payload)
        data = encode(message)
        if not DROP or (key.split("/data/", 1)[-1], int(step)) not in DROP:
            pub.put(data)
        if (kept := self.kept.get(key)) is not None:
            kept.add(step, step + resend.steps_covered(step, payload) - 1, data)

    def pull(self, key: str, step: int) -> None:
        """Ask ``key``'s producer for its message holding ``step``; the answer is queued as
        ``("pulled", key, message)``."""

        def callback(reply: zenoh.Reply) -> None:
            if (sample := reply.ok) is not None:
                self.inbox.put(("pulled", str(sample.key_expr), decoded(sample)))

        self.session.get(
            f"{key}?step={int(step)}",
            direct(callback),
            target=zenoh.QueryTarget.ALL,  # not only the nearest: the key's owner answers
            consolidation=zenoh.ConsolidationMode.NONE,
            timeout=resend.PULL_TIMEOUT_S,
        )

    def get(self, timeout: float | None) -> tuple[str, str, Any]:
        """Next queued item; raises ``queue.Empty`` after ``timeout`` seconds."""
        return self.inbox.get(timeout=timeout)
