"""``pvcosim recover DIR``: make a results folder honest after its recorder stopped.

A recorder that finishes writes the tables as Parquet and a manifest that says "completed" or
"aborted" with the reason. One that was killed, or lost its host, leaves its tables as Arrow
streams in ``parts/`` and a manifest that still says "running". :func:`recover` merges the
streams (every whole minute; a torn last batch is dropped, see
:func:`pvcosim.results.tables.finalize_tables`) and marks the manifest "aborted"
with what happened. It refuses while the recorder still runs on this host. ``pvcosim report``
runs it on such a folder before it draws anything.
"""

from __future__ import annotations

import errno
import os
import platform
import time
from pathlib import Path
from typing import Any

from pvcosim.results.files import read_manifest, write_manifest
from pvcosim.results.tables import finalize_tables


class RecoverError(RuntimeError):
    """A folder that cannot be recovered (now); the message says why."""


def recorder_alive(manifest: dict[str, Any]) -> bool | None:
    """True/False if the folder's recorder runs on this host or not; None if it ran
    elsewhere (this host cannot tell)."""
    rec = manifest.get("recorder") or {}
    if rec.get("host") != platform.node():
        return None
    pid = rec.get("pid")
    try:
        cmdline = Path(f"/proc/{int(pid)}/cmdline").read_bytes()
    except (OSError, TypeError, ValueError):
        return False
    return b"pvcosim.services.recorder" in cmdline


def launcher_alive(manifest: dict[str, Any]) -> bool | None:
    """For a manifest the launcher wrote before any service started (status ``starting``):
    True/False if that launcher (another process than this one) runs on this host or not;
    None if it ran elsewhere."""
    rec = manifest.get("launcher") or {}
    if rec.get("host") != platform.node():
        return None
    pid = rec.get("pid")
    try:
        if int(pid) == os.getpid():
            return False
        cmdline = Path(f"/proc/{int(pid)}/cmdline").read_bytes()
    except (OSError, TypeError, ValueError):
        return False
    return b"pvcosim" in cmdline


def needs_recovery(out_dir: str | Path) -> bool:
    d = Path(out_dir)
    if (d / "parts").exists():
        return True
    try:
        return read_manifest(d).get("status") in ("running", "starting")
    except (OSError, ValueError):
        return False


def recover(out_dir: str | Path, reason: str | None = None, force: bool = False) -> dict:
    """Merge what a stopped recorder left and mark the manifest; returns the manifest.

    Parameters
    ----------
    out_dir : path
        The results folder.
    reason : str, optional
        Why the run stopped, if known (the launcher passes its failure).
    force : bool
        Recover a folder whose recorder ran on another host (that host cannot be asked).
    """
    d = Path(out_dir)
    try:
        manifest = read_manifest(d)
    except (OSError, ValueError) as exc:
        raise RecoverError(
            f"{d}: no readable manifest.json ({exc}): not a results folder"
        ) from None
    if manifest.get("status") == "starting":  # no recorder wrote into it: the launcher's
        alive = launcher_alive(manifest)
        pid = (manifest.get("launcher") or {}).get("pid")
        if alive:
            raise RecoverError(f"{d}: its launcher (pid {pid}) is still starting the run")
        if alive is None and not force:
            raise RecoverError(
                f"{d}: its launcher ran on host {(manifest.get('launcher') or {}).get('host')!r}; "
                "make sure it stopped, then run again with --force"
            )
        manifest["status"] = "aborted"
        manifest["abort_reason"] = reason or (
            f"the run stopped before its recorder started (its launcher, pid {pid}, is gone)"
        )
    running = manifest.get("status") == "running"
    if running:
        alive = recorder_alive(manifest)
        rec = manifest.get("recorder") or {}
        if alive:
            raise RecoverError(
                f"{d}: its recorder (pid {rec.get('pid')}) is still running: the run is not over"
            )
        if alive is None and not force:
            raise RecoverError(
                f"{d}: its recorder ran on host {rec.get('host')!r}; make sure it stopped, "
                "then run again with --force"
            )
    try:
        _settle(d, manifest, running, reason)
    except OSError as exc:
        raise RecoverError(_cannot_write(d, exc)) from None
    return manifest


def _cannot_write(d: Path, exc: OSError) -> str:
    """One line for a merge or manifest that could not be written (a full disk above all)."""
    where = f" ({exc.filename})" if exc.filename else ""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        what = f"no space left on the device{where}"
    else:
        what = f"{exc.strerror or exc}{where}"
    kept = " (its streams in parts/ are kept)" if (d / "parts").exists() else ""
    return (f"{d}: cannot write the recovered tables and manifest: {what}; make room and "
            f"run pvcosim recover {d} again{kept}")  # fmt: skip


def _settle(d: Path, manifest: dict, running: bool, reason: str | None) -> None:
    """Merge the streams (if any) and write the manifest marked as :func:`recover` says."""
    if (d / "parts").exists():
        manifest["rows"] = finalize_tables(d)
        manifest.pop("tables", None)
    if not running and manifest.get("status") != "completed" and reason:
        # The recorder knew only that it was stopped; the launcher knows why.
        if "no stop from the orchestrator" in str(manifest.get("abort_reason")):
            manifest["abort_reason"] = reason
    if running:
        manifest["status"] = "aborted"
        found = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        manifest["abort_reason"] = reason or (
            f"the recorder (pid {(manifest.get('recorder') or {}).get('pid')}) stopped before "
            f"it finished (found by pvcosim recover at {found}); the tables hold every minute "
            "it had recorded whole"
        )
    write_manifest(d, manifest)
