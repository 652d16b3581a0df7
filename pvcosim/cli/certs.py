"""``pvcosim certs``: the keys (passwords, TLS certificates) of a compose file's run."""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "certs"
HELP = "make the keys (passwords, TLS certificates) of a compose file's run"


def add_arguments(ce: argparse.ArgumentParser) -> None:
    """The folder to write, the compose file and the certificates' validity."""
    ce.add_argument("folder", help="folder to write (one sub-folder per host)")
    ce.add_argument("--compose", required=True, help="the compose file")
    ce.add_argument("--days", type=int, default=365, help="certificate validity [days]")


def handle(args: argparse.Namespace) -> int:
    """Write the keys and print where each sub-folder goes."""
    import os

    from pvcosim.launch.compose import make_keys

    for d in make_keys(args.compose, args.folder, days=args.days):
        if d.name == "monitor":
            print(f"{d}: for `pvcosim monitor --credentials {d / 'credentials.json'}`")
        else:
            print(f"{d}: copy to host {d.name} only")
    rel = os.path.relpath(Path(args.folder).resolve(), Path(args.compose).resolve().parent)
    print(f'the compose file needs: security = "{rel}" (relative to the compose file)')
    return 0
