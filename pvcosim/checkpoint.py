"""Checkpoints of a run: every service's state at an agreed step boundary, and resuming.

With ``run.checkpoint_every_min = M`` (``pvcosim run --checkpoint-every M``) the boundary after
every step ``k`` with ``(k + 1) % M == 0`` is a checkpoint. Each service writes its state
there when it is about to take step ``k + 1`` (its model's state after ``k``, and the inputs
of step ``k`` that it uses at ``k + 1``, such as the controller's commands a pool acts on)
to ``CKPT/step<k>/<name>.pkl``; the recorder writes its position and metrics before it
records ``k + 1``. Once every participant has reported step ``k + 1``, every file of ``k`` is
written, and the orchestrator marks the checkpoint complete (``COMPLETE.json``, with the
participants and the pools' houses) and removes older ones. ``pvcosim resume DIR`` starts the
services again from the newest complete checkpoint, on the same or another split of the
houses into pools (a pool's state is kept per house).

The files are Python pickles of this pvcosim version, for resuming on the same installation;
they are not an exchange format.
"""

from __future__ import annotations

import json
import pickle
import shutil
from pathlib import Path
from typing import Any

COMPLETE = "COMPLETE.json"


class CheckpointError(RuntimeError):
    """No usable checkpoint; the message says why and what to do."""


def step_dir(ckpt_dir: Path, step: int) -> Path:
    return Path(ckpt_dir) / f"step{int(step)}"


def save(ckpt_dir: Path, step: int, name: str, state: Any) -> Path:
    """Write one participant's checkpoint file atomically; returns its path."""
    d = step_dir(ckpt_dir, step)
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{name}.pkl"
    tmp = d / f".{name}.pkl.tmp"
    tmp.write_bytes(pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
    tmp.replace(path)
    return path


def save_state(
    ckpt_dir: Path, step: int, name: str, kind: str, state: Any, inputs: dict | None = None
) -> Path:
    """Write a participant's checkpoint: its ``state`` after ``step`` and the ``inputs`` of
    that step it uses at the next one (``{(topic, sender): message}``)."""
    record = {"name": name, "kind": kind, "step": int(step), "state": state,
              "inputs": dict(inputs or {})}  # fmt: skip
    return save(ckpt_dir, step, name, record)


def load(ckpt_dir: Path, step: int, name: str) -> Any:
    path = step_dir(ckpt_dir, step) / f"{name}.pkl"
    try:
        with open(path, "rb") as f:
            return pickle.load(f)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: missing from the checkpoint of step {step}") from None


def mark_complete(ckpt_dir: Path, step: int, info: dict[str, Any]) -> None:
    """Mark step ``step``'s checkpoint complete and remove every older one."""
    d = step_dir(ckpt_dir, step)
    tmp = d / f".{COMPLETE}.tmp"
    tmp.write_text(json.dumps({"step": int(step), **info}, indent=1) + "\n")
    tmp.replace(d / COMPLETE)
    for other in Path(ckpt_dir).glob("step*"):
        k = _step_of(other)
        if k is not None and k < step:
            shutil.rmtree(other, ignore_errors=True)


def _step_of(path: Path) -> int | None:
    try:
        return int(path.name[len("step") :])
    except ValueError:
        return None


def latest_complete(ckpt_dir: Path) -> tuple[int, dict[str, Any]] | None:
    """``(step, COMPLETE.json)`` of the newest complete checkpoint, or None."""
    best = None
    for d in Path(ckpt_dir).glob("step*"):
        k = _step_of(d)
        if k is not None and (d / COMPLETE).is_file() and (best is None or k > best[0]):
            best = (k, json.loads((d / COMPLETE).read_text()))
    return best


def is_checkpoint(every: int, step: int) -> bool:
    """Whether the boundary after ``step`` is a checkpoint (every ``every`` steps)."""
    return every > 0 and (step + 1) % every == 0
