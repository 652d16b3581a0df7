"""No reader can slow or stop a run (pvcosim.bus.mirror).

Readers (``pvcosim monitor``, the dashboard, anything under the run's read-only identity) get
the readers' copy of the run, which the router publishes with congestion control DROP from a
thread of its own, and cannot link to the services. A reader that stops reading (SIGSTOP, as
Ctrl-Z would) for longer than the run's timeout must not hold up a producer: the run completes
with the tables of an unwatched run, and its manifest says that a reader fell behind.
"""

from __future__ import annotations

import json
import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh
from procs import free_port
from test_e2e import (
    CASE1,
    assert_same_tables,
    children_of,
    launch,
    monitor_credentials,
    run_ok,
    wait_for,
)
from zenoh.handlers import RingChannel

from pvcosim.bus import topics
from pvcosim.bus.config import listening_fds
from pvcosim.bus.security import client_config, read_identity

READER = Path(__file__).with_name("reader.py")
#: A day of 100 houses at --timeout 5: the readers are stopped for longer than the timeout,
#: and the copies of its house messages, five times those of 20 houses, overflow what a stopped
#: reader's socket buffers and the router's queue towards it hold (20 houses' once all fitted).
SHORT = ("--houses", "100", "--minutes", "1440", "--warmup", "0", "--set", "houses.prewarm_days=0")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The unwatched, unflooded day both tests compare with."""
    out = tmp_path_factory.mktemp("reference") / "run"
    return run_ok(CASE1, out, f"tcp/127.0.0.1:{free_port()}", *SHORT)


@pytest.fixture
def started():
    """The processes a test starts, killed (if still there) when it ends, stopped or not."""
    procs: list[subprocess.Popen] = []
    yield procs
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()


def start_readers(out: Path) -> dict[str, subprocess.Popen]:
    """The stallable readers of a run: the monitor command following every house (a ring
    buffer drained once a second) and, as an edited monitor.json would join, a peer reading
    everything with a callback per sample, and a client of the router doing the same, both on
    small socket buffers (so that they are full soon)."""
    cred = monitor_credentials(out)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}

    def start(*args: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=env,
        )  # fmt: skip

    readers = {
        "monitor": start(
            "-m", "pvcosim", "monitor", "--credentials", str(cred), "pvcosim/case1/data/houses/*"
        ),  # fmt: skip
        "peer": start(str(READER), str(cred), "--peer", "--small-buffers"),
        # and a client of the router reading everything the same way
        "client": start(str(READER), str(cred), "--small-buffers"),
    }
    return readers


def test_stopped_readers_cannot_slow_or_stop_the_run(tmp_path, router_endpoint, started, reference):
    procs = started
    out = tmp_path / "watched"
    run = launch(out, router_endpoint, *SHORT, timeout=5.0)
    procs.append(run)
    readers = start_readers(out)
    procs.extend(readers.values())
    for name, r in readers.items():  # each got its first sample: it reads the run
        ready, _, _ = select.select([r.stdout], [], [], 60)
        line = r.stdout.readline() if ready else ""
        assert line.strip() and r.poll() is None, (name, line)
    t0 = time.monotonic()
    for r in readers.values():
        os.kill(r.pid, signal.SIGSTOP)
    try:
        _, err = run.communicate(timeout=240)
        stopped_s = time.monotonic() - t0
    finally:
        for r in readers.values():
            os.kill(r.pid, signal.SIGCONT)
    assert run.returncode == 0, err
    readers["peer"].terminate()
    said, _ = readers["peer"].communicate(timeout=30)
    peer = json.loads(said.strip().splitlines()[-1])
    readers["monitor"].kill()
    readers["monitor"].wait()

    # Stopped for longer than the timeout, and yet nothing waited on them.
    assert stopped_s > 5.0, f"the run ended {stopped_s:.1f} s after the stop: proves nothing"
    assert_same_tables(reference, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    # The readers read the readers' copy alone, over the router: no direct link to a service.
    assert peer["peer_links"] == 0, peer
    assert peer["received"] and all("/mirror/" in k for k in peer["received"]), peer
    # The run says a reader fell behind and what it lost.
    readers_said = manifest["bus_readers"]
    assert readers_said["late"] + readers_said["dropped"] > 0, readers_said
    assert "did not keep up" in readers_said["note"] and "did not keep up" in err


#: Zenoh's TLS listener gives up on a handshake after this long (zenoh-link-tls) [s].
HANDSHAKE_TIMEOUT_S = 10


def listening_ports(pid: int) -> list[int]:
    """The TCP ports process ``pid`` listens on."""
    return sorted(set(listening_fds(pid).values()))


def test_a_handshake_flood_does_not_shut_a_monitor_out(
    tmp_path, router_endpoint, started, reference
):
    """1,000 half-open connections on the router (connected, then silent), garbage on the
    router and on a service's peer port, during a paced run: a monitor attaches at once, the
    run completes with the tables of a quiet run and says what was refused, where."""
    procs = started
    # A day in 24 s, from about when the flood starts: the monitor attaches 11-14 s into it;
    # a busy machine may lag its slots (not what this test is about).
    paced = (*SHORT, "--realtime", "3600", "--set", "run.realtime_tolerance_s=60")
    out = tmp_path / "flooded"
    run = launch(out, router_endpoint, *paced, timeout=5.0)
    procs.append(run)
    cred = monitor_credentials(out)
    host, port = router_endpoint.split("/")[1].rsplit(":", 1)
    wait_for(lambda: len(children_of(run.pid)) >= 7, 30, "the router and 6 services")
    pool = next(p for p in children_of(run.pid) if "--name\0pool-1\0" in
                Path(f"/proc/{p}/cmdline").read_text())  # fmt: skip
    wait_for(lambda: listening_ports(pool), 60, "pool-1's peer port")
    peer_port = listening_ports(pool)[0]
    half_open = [socket.create_connection((host, int(port))) for _ in range(1000)]
    garbage = {"router": int(port), "pool-1": peer_port}
    for p in garbage.values():
        for _ in range(10):
            with socket.create_connection((host, p)) as s:
                s.sendall(os.urandom(64))
    try:
        # Past Zenoh's own 10-s TLS handshake timeout, when every half-open connection that
        # reached its listener has failed and paused its accept loop (100 ms each: 100 s).
        time.sleep(HANDSHAKE_TIMEOUT_S + 1)
        t0 = time.monotonic()
        ident = read_identity(cred)
        with zenoh.open(client_config(ident, connect_timeout_s=30)) as s:
            joined_s = time.monotonic() - t0
            sub = s.declare_subscriber(topics.mirror(topics.status(ident.run_id)), RingChannel(64))
            wait_for(
                lambda: sub.try_recv() is not None, 30, "the run's status, read by the monitor"
            )
            sub.undeclare()
        _, err = run.communicate(timeout=240)
    finally:
        for s in half_open:
            s.close()
    assert run.returncode == 0, err
    # The flood left the run's own and a newcomer alone: the monitor waited only on the
    # garbage's pauses of Zenoh's accept loop (100 ms each, 10 of them), not on the half-open.
    assert joined_s < 3.0, f"the monitor joined {joined_s:.1f} s after it tried"
    assert_same_tables(reference, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    refused = manifest["bus_refused"]
    assert any(r.startswith("connection attempt") and "peer port" not in r for r in refused), (
        refused
    )
    assert any("on pool-1's peer port" in r for r in refused), refused
