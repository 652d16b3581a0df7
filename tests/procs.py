"""Helpers for tests that start processes: free loopback ports, liveness checks."""

from __future__ import annotations

import os
import signal
import socket


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    # A zombie still answers kill(0); treat it as gone (its parent reaps it).
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


def kill_quietly(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def variant(path, src, *edits: tuple[str, str]):
    """Write a variant of scenario file ``src`` to ``path`` with ``(old, new)`` text edits.

    Every ``old`` must occur in the file: an edit that silently matched nothing would make a
    test run something other than what it says.
    """
    from pathlib import Path

    text = Path(src).read_text()
    for old, new in edits:
        assert old in text, f"{src}: {old!r} not found"
        text = text.replace(old, new)
    Path(path).write_text(text)
    return Path(path)


def make_keys(folder, compose):
    """``pvcosim certs FOLDER --compose COMPOSE`` (the keys a compose file's run needs)."""
    import subprocess
    import sys

    res = subprocess.run(
        [sys.executable, "-m", "pvcosim", "certs", str(folder), "--compose", str(compose)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 0, res.stderr
