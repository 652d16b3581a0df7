"""Key expressions of the pvcosim bus. Everything lives under ``pvcosim/<run_id>/``.

See docs/topics.md for the payload of each topic, who publishes and who subscribes.
"""

from __future__ import annotations

ROOT = "pvcosim"


def base(run_id: str) -> str:
    return f"{ROOT}/{run_id}"


def data(run_id: str, topic: str, sender: str) -> str:
    """Interface variables of one sender: ``pvcosim/<run>/data/<topic>/<sender>``."""
    return f"{ROOT}/{run_id}/data/{topic}/{sender}"


def data_all(run_id: str, topic: str) -> str:
    return f"{ROOT}/{run_id}/data/{topic}/*"


def topic_and_sender(key: str) -> tuple[str, str]:
    """(topic, sender) from ``pvcosim/<run>/data/<topic>/<sender>``."""
    parts = key.split("/")
    return parts[3], parts[4]


def tick(run_id: str) -> str:
    """The orchestrator's release of every step up to the message's ``step`` (sent with each
    release, only where a simulator waits for it: :func:`pvcosim.bus.lockstep.needs_release`)."""
    return f"{ROOT}/{run_id}/ctl/tick"


def stop(run_id: str) -> str:
    """End of run (success or abort) from the orchestrator."""
    return f"{ROOT}/{run_id}/ctl/stop"


def report(run_id: str, sender: str) -> str:
    """A participant's report that it stepped (the recorder: wrote) every step up to the
    message's ``step``, or that it failed."""
    return f"{ROOT}/{run_id}/ctl/report/{sender}"


def report_all(run_id: str) -> str:
    return f"{ROOT}/{run_id}/ctl/report/*"


def status(run_id: str) -> str:
    """Progress and timing from the orchestrator: the start, then a block's last step (in a
    paced run every recorded step)."""
    return f"{ROOT}/{run_id}/ctl/status"


def alive(run_id: str, name: str, host: str, pid: int) -> str:
    """Liveliness token of a participant; host and pid ride in the key."""
    host = "".join(c if c.isalnum() or c in "-_." else "_" for c in host) or "unknown"
    return f"{ROOT}/{run_id}/alive/{name}/{host}/{pid}"


def router_alive(run_id: str) -> str:
    """The liveliness tokens of a run's router (``alive/router/<host>/<pid>``)."""
    return f"{ROOT}/{run_id}/alive/router/**"


def alive_all(run_id: str) -> str:
    return f"{ROOT}/{run_id}/alive/**"


def parse_alive(key: str) -> tuple[str, str, int]:
    """(name, host, pid) from a liveliness key; ValueError if it is not one of pvcosim's."""
    parts = key.split("/")
    if len(parts) != 6 or parts[0] != ROOT or parts[2] != "alive":
        raise ValueError(f"not a pvcosim liveliness key: {key}")
    return parts[3], parts[4], int(parts[5])


#: The readers' copy of a run's keys (:mod:`pvcosim.bus.mirror`): ``pvcosim/<run>/mirror/...``.
MIRROR = "mirror"


def mirror(key: str) -> str:
    """The readers' copy of a run's key: ``pvcosim/<run>/data/grid/grid`` ->
    ``pvcosim/<run>/mirror/data/grid/grid`` (key expressions too)."""
    root, run, rest = key.split("/", 2)
    return f"{root}/{run}/{MIRROR}/{rest}"


def unmirror(key: str) -> str:
    """The run's key of a readers' copy (:func:`mirror` undone); other keys unchanged."""
    parts = key.split("/", 3)
    if len(parts) == 4 and parts[2] == MIRROR:
        return f"{parts[0]}/{parts[1]}/{parts[3]}"
    return key


def mirror_all(run_id: str) -> str:
    return f"{ROOT}/{run_id}/{MIRROR}/**"
