"""Resending of a message that did not arrive: producers keep their recent outputs, consumers ask.

Zenoh delivers every message published once the publisher knows of the subscriber, but a
subscription declared just before the run starts can still be on its way when the first
steps are published (a peer may see another's liveliness token before its subscriber
declarations; eclipse-zenoh/zenoh#1044). A consumer then waits for a message that went to
no one. So every producer keeps its outputs of the last steps (:class:`Kept`) behind a
queryable on its own data key, and a consumer that has waited :data:`PULL_AFTER_S` for an
input of the step in hand asks the input's producer for it (:class:`Puller`; then again
after twice as long, up to :data:`PULL_EVERY_S`). The answer goes through the consumer's
ordinary check: a pulled message is the message the producer published, byte for byte.

Nothing of this is on the hot path: a producer stores a reference to the bytes it sent, and
no query is made while inputs keep arriving. The access control lets a participant query
only the keys it may subscribe to and answer only on its own keys
(:func:`pvcosim.bus.security.access_control`).

A pulled message and the original may both arrive. Before its step is used, the second is
the same message again (:func:`pvcosim.bus.schema.keep_once` ignores it); after, it would be
a step already used, which the ordinary check refuses: :meth:`Puller.screen` drops a late
answer, and drops a late original only if it is identical to what the pull gave.
"""

from __future__ import annotations

import time
from collections import OrderedDict, deque
from typing import Any

import zenoh

from pvcosim.bus import schema

#: A consumer asks for an input after waiting this long for it [s] (measured from the last
#: progress), then after twice as long, and so on up to :data:`PULL_EVERY_S`.
PULL_AFTER_S = 2.0
#: The longest time between two asks for the same step's inputs [s].
PULL_EVERY_S = 8.0
#: How long a consumer waits for the answers to one ask [s].
PULL_TIMEOUT_S = 5.0
#: At most this many bytes of recent messages are kept per key (the newest is always kept).
KEEP_BYTES = 16 * 2**20
#: How many pulled messages a consumer remembers, to tell a late original from a forgery.
REMEMBER_PULLED = 256


def steps_covered(step: int, payload: dict[str, Any]) -> int:
    """How many steps a message starting at ``step`` holds: a batch's payloads, a weather
    block's ``steps``, otherwise one."""
    if schema.BATCH in payload:
        return max(1, len(payload[schema.BATCH]))
    n = payload.get("steps")
    return n if type(n) is int and n > 0 else 1


class Kept:
    """A producer's recent messages of one key: ``(first step, last step, bytes)``.

    Parameters
    ----------
    keep_steps : int
        Keep the messages that hold any of the last ``keep_steps`` steps published
        (at most :data:`KEEP_BYTES` of them; the newest always).
    """

    def __init__(self, keep_steps: int):
        self.keep_steps = max(1, int(keep_steps))
        self.items: deque[tuple[int, int, bytes]] = deque()
        self.nbytes = 0

    def add(self, first: int, last: int, data: bytes) -> None:
        self.items.append((first, last, data))
        self.nbytes += len(data)
        items = self.items
        while len(items) > 1 and (
            items[0][1] <= last - self.keep_steps or self.nbytes > KEEP_BYTES
        ):
            self.nbytes -= len(items.popleft()[2])

    def holding(self, step: int) -> bytes | None:
        """The bytes of the message that holds ``step``, if still kept."""
        # A copy first: Zenoh's thread answers while the main thread may append (list() of a
        # deque runs under the GIL in one go).
        for first, last, data in reversed(list(self.items)):
            if first <= step <= last:
                return data
        return None


def answer(kept: dict[str, Kept], query: zenoh.Query) -> None:
    """Answer ``<key>?step=<k>`` with the kept message of ``key`` holding step k (nothing if
    none is kept or the query is not of that form)."""
    key = str(query.key_expr)
    k = kept.get(key)
    try:
        step = int(query.parameters.get("step"))
    except (TypeError, ValueError):
        return
    data = None if k is None else k.holding(step)
    if data is not None:
        query.reply(key, data)


class Puller:
    """A consumer's asks for missing inputs, with back-off, and the screening of what the
    asks brought (see the module notes).

    Parameters
    ----------
    get : callable
        ``get(key, step)`` sends one ask (:meth:`pvcosim.bus.transport.Bus.pull`).
    after_s : float
        The first ask after this long a wait [s] (:data:`PULL_AFTER_S`; more in a paced run,
        where a release comes once a slot).
    """

    def __init__(self, get, after_s: float = PULL_AFTER_S):
        self.get = get
        self.after_s = after_s
        self.wait_began = time.monotonic()
        self.next_at = self.wait_began + after_s
        self.every = after_s
        #: The answers taken, by key and first step (to compare a late original with).
        self.taken: OrderedDict[tuple[str, int], dict[str, Any]] = OrderedDict()

    def progress(self, now: float) -> None:
        """Something arrived or was stepped: the wait starts again."""
        self.wait_began = now
        self.every = self.after_s
        self.next_at = now + self.after_s

    def seconds_left(self, now: float) -> float:
        return max(0.0, self.next_at - now)

    def due(self, now: float) -> bool:
        return now >= self.next_at

    def pull(self, keys_steps: list[tuple[str, int]], now: float) -> None:
        """Ask for every ``(key, step)``; the next ask after twice the interval."""
        for key, step in keys_steps:
            self.get(key, step)
        self.every = min(2 * self.every, max(PULL_EVERY_S, self.after_s))
        self.next_at = now + self.every

    def screen(self, tag: str, key: str, msg: Any, next_step: int) -> bool:
        """Whether to take a message of ``key`` (tag ``"pulled"`` for an answer), given the
        consumer's next step: False for an answer of a step already used, and for an original
        identical to the answer taken before it; a different one raises
        :class:`~pvcosim.bus.schema.MessageError`."""
        if not isinstance(msg, dict) or type(msg.get("step")) is not int:
            return True  # the ordinary check names what is wrong
        step = msg["step"]
        if tag == "pulled":
            if step < next_step - 1:
                return False  # an answer that came after the original was used
            self.taken[(key, step)] = msg
            while len(self.taken) > REMEMBER_PULLED:
                self.taken.popitem(last=False)
            return True
        taken = self.taken.get((key, step))
        if taken is None or step >= next_step - 1:
            return True  # not pulled, or not used yet (keep_once compares)
        if schema.same_message(taken, msg):
            return False
        raise schema.MessageError(
            f"refused {key} (sender {msg.get('sender')}): a second, different message for "
            f"step {step}"
        )


def log_asks(log, name: str, wanted: list[tuple[str, int]], waited_s: float) -> None:
    """Log, once the run is under way, what ``name`` asks for (a message lost, or one that
    is late: a lockstep held up elsewhere also makes everyone wait)."""
    for key, step in wanted:
        data = key.split("/data/", 1)[-1]
        log.info("%s: waited %.1f s for %s of step %d: asked its producer", name, waited_s,
                 data, step)  # fmt: skip


def keep_steps(plan) -> int:
    """How many steps back a producer keeps its messages: as far as the slowest consumer,
    the recorder, can be behind (:attr:`~pvcosim.schedule.Schedule.recorder_window`) plus the
    release ahead and a block."""
    return plan.schedule.recorder_window + plan.schedule.ahead_steps + plan.schedule.block_steps
