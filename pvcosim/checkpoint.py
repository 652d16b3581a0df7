"""Checkpoints of a run: every service's state at an agreed step boundary, and resuming.

With ``run.checkpoint_every_min = M`` (``pvcosim run --checkpoint-every M``) the boundary after
every step ``k`` with ``(k + 1) % M == 0`` is a checkpoint. Each service writes its state
there when it is about to take step ``k + 1`` (its model's state after ``k``, and the inputs
of step ``k`` that it uses at ``k + 1``, such as the controller's commands a pool acts on)
to ``CKPT/step<k>/<name>.pkl``, and beside it ``<name>.sha256``: the SHA-256 and the size of
the bytes it wrote, taken from those bytes in memory. The recorder writes its position and
metrics before it records ``k + 1``. Once every participant has reported step ``k + 1``, every
file of ``k`` is written, and the orchestrator marks the checkpoint complete: it hashes every
file on disk, compares it with its writer's digest, and writes ``COMPLETE.json`` (the
participants, the pools' houses, and every file's digest and size). It keeps the previous
complete checkpoint and removes every older one (the newest two are kept).

``pvcosim resume DIR`` starts the services again from the newest complete checkpoint
(``--step K``: from the one of step ``K``), on the same or another split of the houses into
pools (a pool's state is kept per house). Before any service starts, every file that
``COMPLETE.json`` lists is read and checked against its recorded size and SHA-256
(:func:`verify`); a garbled index, a missing, truncated or altered file refuses the resume,
naming the file and what is wrong, and names the older complete checkpoint that verifies.
Each service checks its own files again before it unpickles a byte (:func:`load`).

The digests guard against a file damaged or changed after it was written (a disk error, a
truncated copy, a stray edit); they are no signature: whoever can write the folder can also
rewrite ``COMPLETE.json`` (its permissions protect it). The files are Python pickles of this
pvcosim version, for resuming on the same installation; they are not an exchange format.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import re
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pvcosim.scenario_keys import setting

if TYPE_CHECKING:
    from pvcosim.timebase import Clock

COMPLETE = "COMPLETE.json"
#: A checkpoint file's digest, beside it: ``{"sha256": HEX, "bytes": N}`` of what its writer wrote.
DIGEST = ".sha256"


class CheckpointError(RuntimeError):
    """No usable checkpoint; the message says why and what to do."""


def step_dir(ckpt_dir: Path, step: int) -> Path:
    return Path(ckpt_dir) / f"step{int(step)}"


def digest_of(data: bytes) -> dict[str, Any]:
    """``{"sha256": HEX, "bytes": N}`` of ``data``."""
    return {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def save(ckpt_dir: Path, step: int, name: str, state: Any) -> Path:
    """Write one participant's checkpoint file atomically, and its digest beside it
    (:data:`DIGEST`); returns its path.

    A ``COMPLETE.json`` already in the step's folder is removed first: a run resumed from an
    older checkpoint passes this one again, and the files being replaced are no longer those
    it records."""
    d = step_dir(ckpt_dir, step)
    d.mkdir(parents=True, exist_ok=True)
    (d / COMPLETE).unlink(missing_ok=True)
    data = pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)
    path = d / f"{name}.pkl"
    _write_atomic(path, data)
    _write_atomic(d / f"{name}{DIGEST}", json.dumps(digest_of(data)).encode() + b"\n")
    return path


def save_state(
    ckpt_dir: Path, step: int, name: str, kind: str, state: Any, inputs: dict | None = None
) -> Path:
    """Write a participant's checkpoint: its ``state`` after ``step`` and the ``inputs`` of
    that step it uses at the next one (``{(topic, sender): message}``)."""
    record = {"name": name, "kind": kind, "step": int(step), "state": state,
              "inputs": dict(inputs or {})}  # fmt: skip
    return save(ckpt_dir, step, name, record)


def _bytes_problem(
    path: Path, data: bytes, recorded: dict[str, Any], source: str = f"{COMPLETE} records"
) -> str | None:
    """What is wrong with ``data`` (the bytes of ``path``) against its ``recorded`` digest
    (``source``: who recorded it, for the message)."""
    if len(data) != recorded["bytes"]:
        how = "truncated" if len(data) < recorded["bytes"] else "longer than written"
        return f"{path}: {len(data)} bytes, {source} {recorded['bytes']}: {how}"
    if hashlib.sha256(data).hexdigest() != recorded["sha256"]:
        return (
            f"{path}: its SHA-256 is not the one {source}: altered or corrupted after it was "
            "written"
        )
    return None


def _read_file(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise CheckpointError(f"{path}: missing (listed in {COMPLETE})") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: unreadable ({exc.strerror or exc})") from None


def load(ckpt_dir: Path, step: int, name: str, info: dict[str, Any]) -> Any:
    """The state ``name`` saved at ``step``, once its bytes match the digest ``info``
    (:func:`read_complete`) records for it: nothing is unpickled before."""
    path = step_dir(ckpt_dir, step) / f"{name}.pkl"
    recorded = info["files"].get(name)
    if recorded is None:
        raise CheckpointError(f"{path}: not listed in {step_dir(ckpt_dir, step) / COMPLETE}")
    data = _read_file(path)
    if (problem := _bytes_problem(path, data, recorded)) is not None:
        raise CheckpointError(problem)
    return pickle.loads(data)


def _written_digest(d: Path, name: str) -> dict[str, Any]:
    """The digest of ``d/name.pkl`` on disk, checked against its writer's; raises
    :class:`CheckpointError` if the two differ or either is missing."""
    path = d / f"{name}.pkl"
    try:
        written = json.loads((d / f"{name}{DIGEST}").read_text())
        recorded = {"sha256": str(written["sha256"]), "bytes": int(written["bytes"])}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise CheckpointError(f"{d / (name + DIGEST)}: no digest of {path.name} ({exc})") from None
    data = _read_file(path)
    if (problem := _bytes_problem(path, data, recorded, "its writer wrote")) is not None:
        raise CheckpointError(problem)
    return recorded


def mark_complete(ckpt_dir: Path, step: int, info: dict[str, Any]) -> None:
    """Mark step ``step``'s checkpoint complete: every file of ``info["kinds"]`` hashed on
    disk and found as its writer wrote it, the digests recorded in ``COMPLETE.json``; then
    every older checkpoint but the newest complete one is removed.

    Raises
    ------
    CheckpointError
        A file is missing or not as its writer wrote it (the checkpoint stays incomplete).
    """
    d = step_dir(ckpt_dir, step)
    files = {name: _written_digest(d, name) for name in sorted(info["kinds"])}
    _write_atomic(d / COMPLETE, (json.dumps({"step": int(step), **info, "files": files},
                                            indent=1) + "\n").encode())  # fmt: skip
    older = [k for k in complete_steps(ckpt_dir) if k < step][:1]  # the one kept
    for other in Path(ckpt_dir).glob("step*"):
        k = _step_of(other)
        if k is not None and k < step and k not in older:
            shutil.rmtree(other, ignore_errors=True)


def _step_of(path: Path) -> int | None:
    try:
        return int(path.name[len("step") :])
    except ValueError:
        return None


def complete_steps(ckpt_dir: Path) -> list[int]:
    """The steps whose checkpoint has a ``COMPLETE.json``, newest first (not yet verified)."""
    steps = [_step_of(d) for d in Path(ckpt_dir).glob("step*") if (d / COMPLETE).is_file()]
    return sorted((k for k in steps if k is not None), reverse=True)


_HEX64 = re.compile(r"[0-9a-f]{64}")


def read_complete(ckpt_dir: Path, step: int) -> dict[str, Any]:
    """The ``COMPLETE.json`` of step ``step``, checked for what a resume uses.

    Raises
    ------
    CheckpointError
        It is unreadable, not JSON, or lacks (or garbles) the participants or the digests,
        naming the file and what is wrong.
    """
    path = step_dir(ckpt_dir, step) / COMPLETE
    try:
        info = json.loads(path.read_text())
    except UnicodeDecodeError:
        raise CheckpointError(f"{path}: garbled (not text)") from None
    except json.JSONDecodeError as exc:
        raise CheckpointError(
            f"{path}: garbled (not JSON: {exc.msg} at line {exc.lineno} column {exc.colno})"
        ) from None
    except OSError as exc:
        raise CheckpointError(f"{path}: unreadable ({exc.strerror or exc})") from None
    problem = None
    if not isinstance(info, dict):
        problem = f"garbled (a JSON {type(info).__name__}, not an object)"
    elif info.get("step") != step:
        problem = f"garbled (its step is {info.get('step')!r}, its folder's {step})"
    elif not isinstance(info.get("kinds"), dict) or not info["kinds"]:
        problem = "garbled (no participants: 'kinds')"
    elif "files" not in info:
        problem = "records no digests of its files (a checkpoint of an older pvcosim)"
    elif not isinstance(info["files"], dict) or set(info["files"]) != set(info["kinds"]):
        problem = "garbled ('files' does not list every participant of 'kinds' once)"
    else:
        bad = [n for n, r in info["files"].items() if not _is_digest(r)]
        if bad:
            problem = f"garbled (no valid digest of {', '.join(sorted(bad))})"
    if problem is not None:
        raise CheckpointError(f"{path}: {problem}")
    return info


def _is_digest(record: Any) -> bool:
    return (
        isinstance(record, dict)
        and isinstance(record.get("sha256"), str)
        and _HEX64.fullmatch(record["sha256"]) is not None
        and type(record.get("bytes")) is int
        and record["bytes"] >= 0
    )


def verify(ckpt_dir: Path, step: int) -> tuple[dict[str, Any] | None, list[str]]:
    """``(COMPLETE.json, problems)`` of step ``step``'s checkpoint: its index read
    (:func:`read_complete`) and every file it lists read whole and checked against its
    recorded size and SHA-256. ``problems`` names every bad file and what is wrong (empty:
    the checkpoint verifies); the index is None if it is itself the problem."""
    try:
        info = read_complete(ckpt_dir, step)
    except CheckpointError as exc:
        return None, [str(exc)]
    d = step_dir(ckpt_dir, step)
    problems = []
    for name, recorded in sorted(info["files"].items()):
        path = d / f"{name}.pkl"
        try:
            problem = _bytes_problem(path, _read_file(path), recorded)
        except CheckpointError as exc:
            problem = str(exc)
        if problem is not None:
            problems.append(problem)
    return info, problems


def latest_complete(ckpt_dir: Path) -> tuple[int, dict[str, Any]] | None:
    """``(step, COMPLETE.json)`` of the newest complete checkpoint, or None (raises
    :class:`CheckpointError` if its index is garbled; its files are not read)."""
    steps = complete_steps(ckpt_dir)
    return (steps[0], read_complete(ckpt_dir, steps[0])) if steps else None


def is_checkpoint(every: int, step: int) -> bool:
    """Whether the boundary after ``step`` is a checkpoint (every ``every`` steps)."""
    return every > 0 and (step + 1) % every == 0


class Checkpoints:
    """A run's checkpoint policy: every how many steps, where, and the checkpoint it resumes
    from.

    Parameters
    ----------
    data : dict
        The plan's data (:attr:`pvcosim.plan.Plan.data`, the content of ``plan.json``): its
        scenario's ``run.checkpoint_every_min``, and ``checkpoint_dir`` and ``resume``, which
        the launcher sets after the plan is made (so they are read when asked).
    clock : Clock
        The run's time.
    """

    def __init__(self, data: dict[str, Any], clock: Clock):
        self.data = data
        self.clock = clock

    @property
    def checkpoint_every(self) -> int:
        """Steps between checkpoints (``run.checkpoint_every_min``; 0: none)."""
        every_min = setting(self.data["scenario"], "run.checkpoint_every_min")
        return self.clock.steps_in(int(every_min))

    @property
    def checkpoint_dir(self) -> Path | None:
        """Where the services write their checkpoints (set by the launcher)."""
        d = self.data.get("checkpoint_dir")
        return Path(d) if d else None

    @property
    def resume_step(self) -> int | None:
        """The checkpoint a resumed run starts after (it steps from this step + 1)."""
        r = self.data.get("resume")
        return None if r is None else int(r["step"])

    @property
    def resume_wall_s(self) -> float | None:
        """The lockstep wall time a resumed run's earlier parts took up to the checkpoint it
        resumes from (its ``COMPLETE.json``'s ``wall_s``) [s]; None if not a resume."""
        r = self.data.get("resume")
        return None if r is None or r.get("wall_s") is None else float(r["wall_s"])

    @property
    def start_stepping(self) -> int:
        """The first step this run steps: the clock's ``first_step``, or the one after the
        checkpoint it resumes from."""
        r = self.resume_step
        return self.clock.first_step if r is None else r + 1

    def saves_checkpoint(self, step: int) -> bool:
        """Whether the services save a checkpoint at the boundary after ``step`` (one of
        this run's, not the one it resumed from, and not after the last step)."""
        last = self.clock.last_step
        r = self.resume_step
        return (
            self.checkpoint_dir is not None
            and is_checkpoint(self.checkpoint_every, step)
            and self.clock.first_step <= step < last
            and (r is None or step > r)
        )
