"""The readers' copy of a run: what monitors and dashboards read, so that no reader can slow it.

Every producer of a run publishes with congestion control BLOCK, so that the lockstep loses
nothing; a subscriber that stopped reading (a monitor suspended with Ctrl-Z, a dashboard on a
frozen laptop) would therefore, once the transmission queue towards it is full, hold up the
producer and with it the run. Readers are never sent the run's own messages: the run's
read-only identity (``monitor``) may subscribe only to ``pvcosim/<run>/mirror/**``
(:func:`pvcosim.bus.security.rights`), and the router process republishes there
(:func:`pvcosim.bus.topics.mirror`) what readers ask for.

For every key of the run the mirror holds a publisher of the key's copy (congestion control
DROP, the lowest data priority) and subscribes to the key itself only while some reader's
subscription matches that publisher, so a run nobody watches carries no copy at all. Its Zenoh
callback only appends the payload to a bounded queue; a thread of its own publishes the copies.
The router's routing therefore never waits on a reader: a copy for which a slow reader has no
room is dropped for it, by Zenoh after its ``wait_before_drop`` or at this queue, and counted
(:meth:`Mirror.summary`, the manifest's ``bus_readers``).
"""

from __future__ import annotations

import queue
import threading
import time
from typing import Any

import zenoh

from pvcosim.bus import topics

#: Copies waiting to be published; beyond it a copy is dropped (a reader far behind).
QUEUE_MAX = 4096
#: The router's transmission queue of the lowest data priority, the copies' (batches of 64 kB
#: per link, Zenoh's most; its default is 2): a reader that is only slow for a moment (a burst
#: of the warm-up's fast minutes) loses nothing.
QUEUE_BATCHES = 16
#: How long a copy waits for room in a reader's full transmission queue before Zenoh drops it
#: (``wait_before_drop``; the router sends nothing else with congestion control DROP) [us].
WAIT_BEFORE_DROP_US = 20_000
#: A copy whose publication took this long waited out ``wait_before_drop``: dropped [s].
LATE_S = 0.9 * WAIT_BEFORE_DROP_US * 1e-6


class Mirror:
    """Republish the run's ``keys`` under :func:`~pvcosim.bus.topics.mirror` for readers.

    Parameters
    ----------
    session : zenoh.Session
        The router's own session (it receives what its subscriptions match, from every face).
    keys : list of str
        The run's keys a reader may follow (every participant's data, its reports and the
        orchestrator's tick, status and stop).
    """

    def __init__(self, session: zenoh.Session, keys: list[str]) -> None:
        self.session = session
        self._events: queue.SimpleQueue = queue.SimpleQueue()
        self._closing = threading.Event()
        self._pending = 0
        self._lock = threading.Lock()
        self.counts = {"sent": 0, "dropped": 0, "late": 0}
        self._pubs: dict[str, Any] = {}
        self._subs: dict[str, Any] = {}
        self._listeners = []
        for key in sorted(set(keys)):
            pub = session.declare_publisher(
                topics.mirror(key),
                congestion_control=zenoh.CongestionControl.DROP,
                priority=zenoh.Priority.DATA_LOW,
            )
            self._pubs[key] = pub
            self._listeners.append(
                pub.declare_matching_listener(
                    lambda status, key=key: self._events.put(("match", key, status.matching))
                )
            )
            if pub.matching_status.matching:
                self._events.put(("match", key, True))
        self._thread = threading.Thread(target=self._work, name="mirror", daemon=True)
        self._thread.start()

    def _on_sample(self, key: str, sample: zenoh.Sample) -> None:
        """Zenoh's callback: queue the copy, or count it dropped; never waits."""
        with self._lock:
            if self._pending >= QUEUE_MAX:
                self.counts["dropped"] += 1
                return
            self._pending += 1
        self._events.put(("copy", key, sample.payload.to_bytes()))

    def _work(self) -> None:
        while True:
            what, key, value = self._events.get()
            if what == "stop":
                return
            if what == "match":
                self._follow(key, value)
                continue
            with self._lock:
                self._pending -= 1
                if self._closing.is_set():  # closing: the copies still queued are dropped
                    self.counts["dropped"] += 1
                    continue
            pub = self._pubs[key]
            t0 = time.perf_counter()
            try:
                pub.put(value)
            except zenoh.ZError:
                continue  # the session is closing
            late = time.perf_counter() - t0 >= LATE_S
            with self._lock:
                self.counts["sent"] += 1
                self.counts["late"] += late

    def _follow(self, key: str, matching: bool) -> None:
        """Subscribe to ``key`` while a reader matches its copy, and only then."""
        sub = self._subs.get(key)
        if matching and sub is None:
            self._subs[key] = self.session.declare_subscriber(
                key, lambda sample, key=key: self._on_sample(key, sample)
            )
        elif not matching and sub is not None:
            sub.undeclare()
            del self._subs[key]

    def close(self) -> None:
        """Stop copying; undeclare everything. The copies still queued are dropped (counted),
        not sent: a stopped reader must not hold up the router's exit either."""
        self._closing.set()
        self._events.put(("stop", "", None))
        self._thread.join(timeout=10)
        for sub in self._subs.values():
            sub.undeclare()
        for listener in self._listeners:
            listener.undeclare()
        for pub in self._pubs.values():
            pub.undeclare()
        self._subs.clear()

    def summary(self) -> dict[str, int]:
        """``sent``: copies published to readers; ``dropped``: copies a reader had no room
        for at this queue; ``late``: copies that waited on a full transmission queue towards
        a reader (most likely dropped there)."""
        with self._lock:
            return dict(self.counts)


def readers_line(counts: dict[str, int]) -> str | None:
    """What the run says of its readers when one did not keep up (None if all did)."""
    lost = counts.get("dropped", 0) + counts.get("late", 0)
    if not lost:
        return None
    return (
        f"a reader under the monitor identity did not keep up: {lost} of "
        f"{counts.get('sent', 0) + counts.get('dropped', 0)} copies were dropped for it "
        "(the run did not wait for it)"
    )
