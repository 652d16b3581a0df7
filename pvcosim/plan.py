"""The run plan: who takes part in a run, where, and with which houses.

The launcher resolves a scenario (and a compose file, when the run spans hosts) into a plan and
hands the same plan to every service, so every process agrees on the participants, the stage
schedule and the house-to-bus placement. A plan is plain JSON. Its time is a
:class:`~pvcosim.timebase.Clock` (``plan.clock``), who acts and reports when a
:class:`~pvcosim.schedule.Schedule` (``plan.schedule``), its checkpoint policy a
:class:`~pvcosim.checkpoint.Checkpoints` (``plan.checkpoints``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.checkpoint import Checkpoints
from pvcosim.grid.placement import assign_houses
from pvcosim.interfaces import MODULES
from pvcosim.scenario_keys import setting
from pvcosim.schedule import Schedule
from pvcosim.timebase import Clock

ALWAYS = ("orchestrator", "recorder", "pv", "grid", "controller")


class PlanError(ValueError):
    """A plan or compose file that cannot run; lists every problem."""

    def __init__(self, errors: list[str], source: str = "plan"):
        self.errors = list(errors)
        lines = "\n".join(f"  - {e}" for e in errors)
        super().__init__(f"{source}: {len(errors)} problem(s):\n{lines}")


class Plan:
    """A resolved run: who takes part (scenario, participants, placement), its clock, its
    schedule and its checkpoint policy.

    Parameters
    ----------
    data : dict
        The plan's content (``plan.json``): ``run_id``, ``scenario``, ``participants``,
        ``house_bus``, and, set by the launcher, ``checkpoint_dir`` and ``resume``.
    """

    def __init__(self, data: dict[str, Any]):
        self.data = data
        self.run_id: str = data["run_id"]
        self.scenario: dict[str, Any] = data["scenario"]
        self.participants: list[dict[str, Any]] = data["participants"]
        self.house_bus = np.asarray(data["house_bus"], dtype=np.int64)  # bus of house i+1
        #: The run's time: its steps and their length (:class:`~pvcosim.timebase.Clock`).
        self.clock = Clock(self.scenario)
        #: Who acts, reports and is released when (:class:`~pvcosim.schedule.Schedule`).
        self.schedule = Schedule(self.scenario, self.participants, self.clock)
        #: Every how many steps, where, and from which checkpoint
        #: (:class:`~pvcosim.checkpoint.Checkpoints`).
        self.checkpoints = Checkpoints(data, self.clock)
        self._by_name = {p["name"]: p for p in self.participants}

    @property
    def n_houses(self) -> int:
        """The number of houses of the run."""
        return len(self.house_bus)

    def participant(self, name: str) -> dict[str, Any]:
        """The participant called ``name``; PlanError if there is none."""
        try:
            return self._by_name[name]
        except KeyError:
            raise PlanError([f"no participant named {name!r} in the plan"]) from None

    def names_of(self, kind: str) -> list[str]:
        """The names of the participants of ``kind``, in the plan's order."""
        return [p["name"] for p in self.participants if p["kind"] == kind]

    def save(self, path: str | Path) -> None:
        """Write the plan's data to ``path`` as JSON (``plan.json``)."""
        Path(path).write_text(json.dumps(self.data, indent=1))

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """The plan written to ``path`` by :meth:`save`."""
        return cls(json.loads(Path(path).read_text()))


def split_houses(n_houses: int, pools: int) -> list[list[int]]:
    """House ids 1..n split into ``pools`` contiguous blocks as even as possible."""
    bounds = np.linspace(0, n_houses, pools + 1).round().astype(int)
    return [list(range(a + 1, b + 1)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def feeder_of(scenario: dict[str, Any]):
    """The scenario's feeder (built-in or from its file)."""
    from pvcosim.grid.network import feeder

    return feeder(scenario["grid"]["feeder"], scenario["grid"].get("base_dir", "."))


def house_bus_of(scenario: dict[str, Any]) -> np.ndarray:
    feeder = feeder_of(scenario)
    return assign_houses(
        feeder.load_buses, scenario["houses"]["count"], scenario["houses"]["extra_house_buses"]
    )


def make_plan(
    scenario: dict[str, Any],
    run_id: str,
    services: list[dict[str, Any]] | None = None,
    out_dir: str | None = None,
) -> Plan:
    """Resolve a scenario into a plan.

    Parameters
    ----------
    scenario : dict
        A validated scenario (:func:`pvcosim.scenario.load`).
    run_id : str
        The run id (key expressions live under ``pvcosim/<run_id>``).
    services : list of dict, optional
        Explicit participants from a compose file (``name``, ``kind``, ``host``, and ``houses``
        for building pools). Default: every service on host ``local`` and
        ``scenario.deploy.pools`` building pools holding contiguous blocks of houses.
    out_dir : str, optional
        Results folder of the recorder.
    """
    n = scenario["houses"]["count"]
    if not key_safe(run_id):
        raise PlanError(
            [f"run id {run_id!r}: letters, digits, '-' and '_' only, at most 64 characters"],
            "run",
        )
    if services is not None and scenario["deploy"].get("devices"):
        raise PlanError(
            ["deploy.devices is for `pvcosim run`: with a compose file, give each device a "
             "building_pool service of one house and start it yourself"],
            "services",
        )  # fmt: skip
    if services is None:
        services = [{"name": k, "kind": k, "host": "local"} for k in ALWAYS]
        devices = sorted(setting(scenario, "deploy.devices"))
        rest = np.asarray([h for h in range(1, n + 1) if h not in set(devices)], dtype=int)
        pools = scenario["deploy"]["pools"] if len(rest) else 0
        for i, idx in enumerate(split_houses(len(rest), pools), start=1):
            ids = [int(h) for h in rest[np.asarray(idx, dtype=int) - 1]]
            services.append(
                {"name": f"pool-{i}", "kind": "building_pool", "host": "local", "houses": ids}
            )
        for h in devices:  # a device in the loop: a pool of its one house, started by no one
            services.append({"name": f"device-{h}", "kind": "building_pool", "host": "local",
                             "houses": [h], "device": True})  # fmt: skip
    errors = check_services(services, n)
    if errors:
        raise PlanError(errors, "services")
    participants = []
    for svc in services:
        p = {"name": svc["name"], "kind": svc["kind"], "host": svc.get("host", "local")}
        if svc["kind"] == "building_pool":
            p["houses"] = [int(h) for h in svc["houses"]]
            if svc.get("device"):
                p["device"] = True
        if svc["kind"] == "recorder":
            p["out_dir"] = str(svc.get("out_dir") or out_dir or "out")
        participants.append(p)
    data = {
        "run_id": run_id,
        "scenario": scenario,
        "participants": participants,
        "house_bus": house_bus_of(scenario).tolist(),
    }
    return Plan(data)


def check_services(services: list[dict[str, Any]], n_houses: int) -> list[str]:
    """Every problem of a participant list (names, kinds, house coverage)."""
    errors: list[str] = []
    names = [s.get("name") for s in services]
    for name in sorted({x for x in names if names.count(x) > 1 and x}):
        errors.append(f"service {name!r} is declared twice")
    for i, s in enumerate(services):
        where = f"services[{i}] ({s.get('name', '?')})"
        if not s.get("name") or not isinstance(s.get("name"), str):
            errors.append(f"{where}: needs a name")
        elif not key_safe(s["name"]):
            errors.append(f"{where}: name may hold letters, digits, '-' and '_' only")
        elif s["name"] in RESERVED or s["name"].startswith("launcher-"):
            errors.append(f"{where}: name {s['name']!r} is reserved (an identity of its own)")
        host = s.get("host", "local")
        if not isinstance(host, str) or not key_safe(host):
            errors.append(f"{where}: host {host!r} may hold letters, digits, '-' and '_' only")
        if s.get("kind") not in MODULES:
            errors.append(f"{where}: unknown kind {s.get('kind')!r} (known: {', '.join(MODULES)})")
    for kind in ALWAYS:
        count = sum(1 for s in services if s.get("kind") == kind)
        if count != 1:
            errors.append(f"exactly one {kind} is needed, found {count}")
    owner: dict[int, str] = {}
    pools = [s for s in services if s.get("kind") == "building_pool"]
    if not pools:
        errors.append("no building_pool service")
    for s in pools:
        for h in s.get("houses", []):
            if not isinstance(h, int) or not 1 <= h <= n_houses:
                errors.append(f"{s.get('name')}: house {h!r} is not in 1..{n_houses}")
            elif h in owner:
                errors.append(f"house {h} is in both {owner[h]} and {s.get('name')}")
            else:
                owner[h] = s.get("name")
    unowned = [h for h in range(1, n_houses + 1) if h not in owner]
    if unowned and pools:
        errors.append(f"houses {compress_ids(unowned)} are in no building pool")
    return errors


#: Identities of the bus that are not participants (pvcosim/bus/security.py).
RESERVED = ("launcher", "monitor", "router")


def key_safe(name: Any) -> bool:
    """Whether ``name`` can be a part of a key expression and a user name: letters, digits,
    '-' and '_' only (no '/', no wildcard '*' or '$', no ':')."""
    return (
        isinstance(name, str)
        and 0 < len(name) <= 64
        and name.isascii()
        and all(c.isalnum() or c in "-_" for c in name)
    )


def compress_ids(ids: list[int]) -> str:
    """``[1,2,3,7]`` -> ``"1-3,7"``."""
    out, start, prev = [], None, None
    for h in sorted(ids):
        if start is None:
            start = prev = h
        elif h == prev + 1:
            prev = h
        else:
            out.append(f"{start}-{prev}" if prev != start else f"{start}")
            start = prev = h
    if start is not None:
        out.append(f"{start}-{prev}" if prev != start else f"{start}")
    return ",".join(out)


def parse_ids(text: str | list[int]) -> list[int]:
    """``"1-3,7"`` -> ``[1, 2, 3, 7]``; lists pass through."""
    if isinstance(text, list):
        return text
    ids: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        if "-" in part:
            a, b = part.split("-", 1)
            ids.extend(range(int(a), int(b) + 1))
        else:
            ids.append(int(part))
    return ids
