"""``python -m pvcosim.bus.router CONFIG``: a run's Zenoh router as its own process.

CONFIG is a JSON file the launcher writes (0600, in its private folder): ``listen`` (endpoint),
``dictionary_file`` (the ``user:password`` lines), ``access_control`` (the policy of
:func:`pvcosim.bus.security.access_control`), ``tls`` (CA, certificate and key paths, or
empty), ``parent`` (the launcher's pid) and ``remove_when_orphaned`` (paths). The router logs
what it refuses (:data:`~pvcosim.bus.security.ROUTER_LOG_FILTER`) on its standard error, which
the launcher sends to ``logs/router.log`` and reads back at the end of the run. It runs until
SIGTERM or SIGINT, or until its launcher is gone (killed with SIGKILL, it could not stop the
router): then it removes the run's keys (``remove_when_orphaned``: the launcher's private
folder and the monitor's credentials) and exits, and the services, seeing the router vanish,
exit too.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sys
import threading
from pathlib import Path

import zenoh

from pvcosim.bus.security import ROUTER_LOG_FILTER, router_config


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print("usage: python -m pvcosim.bus.router CONFIG", file=sys.stderr)
        return 2
    with open(argv[0]) as f:
        cfg = json.load(f)
    zenoh.init_log_from_env_or(ROUTER_LOG_FILTER)
    conf = router_config(cfg["listen"], cfg["dictionary_file"], cfg["access_control"], cfg["tls"])
    stop = threading.Event()
    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, lambda *_: stop.set())
    try:
        session = zenoh.open(conf)
    except zenoh.ZError as exc:
        print(f"router: cannot listen on {cfg['listen']}: {exc}", file=sys.stderr, flush=True)
        return 3
    parent = int(cfg.get("parent") or os.getppid())
    try:
        print(f"router: listening on {cfg['listen']}", file=sys.stderr, flush=True)
        while not stop.wait(0.5):
            if os.getppid() != parent:
                print("router: the launcher is gone; removing the run's keys", file=sys.stderr)
                for path in map(Path, cfg.get("remove_when_orphaned", [])):
                    if path.is_dir():
                        shutil.rmtree(path, ignore_errors=True)
                    else:
                        path.unlink(missing_ok=True)
                break
    finally:
        session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
