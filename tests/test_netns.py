"""Across hosts: one compose file on four emulated hosts (Linux network namespaces).

The test builds its own hosts: four network namespaces, a bridge in the first, a veth pair from
the bridge to each of the others, a private subnet, loopback up everywhere; Zenoh's shared
memory is off (pvcosim's default), so nothing crosses outside the network. The router and the
orchestrator and recorder run on ``main``, one building pool each on ``a`` and ``b``, the grid,
PV and controller on ``c``, every host's share started by ``pvcosim up COMPOSE --host NAME``.
The results must equal a single-host run of the same scenario with another pool split (one
run for both tests: the second test's scenario differs only in its pacing, which changes no
result, tests/test_realtime.py). The namespaces and processes are removed whatever happens.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from pandas.testing import assert_frame_equal
from procs import free_port, make_keys, variant
from test_readers import HANDSHAKE_TIMEOUT_S

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"
ADVERSARY = Path(__file__).with_name("adversary.py")
READER = Path(__file__).with_name("reader.py")
FLOOD = Path(__file__).with_name("flood.py")
SUBNET = "10.231.7"  # private subnet that exists only inside this test's namespaces

pytestmark = pytest.mark.skipif(
    os.geteuid() != 0 or shutil.which("ip") is None,
    reason="network namespaces need root and iproute2 (CI runs as root)",
)

SERVICES = [
    ("orchestrator", "orchestrator", "main", None),
    ("recorder", "recorder", "main", None),
    ("pool-a", "building_pool", "a", "1-9"),
    ("pool-b", "building_pool", "b", "10-20"),
    ("grid", "grid", "c", None),
    ("pv", "pv", "c", None),
    ("controller", "controller", "c", None),
]


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


@pytest.fixture
def hosts():
    """Four namespaces on one bridge: {host: (namespace, address)}."""
    tag = f"pv{os.getpid() % 100000}"
    names = {h: f"{tag}{h}" for h in ("main", "a", "b", "c")}
    made = []
    try:
        for ns in names.values():
            ip("netns", "add", ns)
            made.append(ns)
            ip("-n", ns, "link", "set", "lo", "up")
        main = names["main"]
        ip("-n", main, "link", "add", "br0", "type", "bridge")
        ip("-n", main, "addr", "add", f"{SUBNET}.1/24", "dev", "br0")
        ip("-n", main, "link", "set", "br0", "up")
        addr = {"main": f"{SUBNET}.1"}
        for j, h in enumerate(("a", "b", "c"), start=1):
            ns = names[h]
            ip("-n", main, "link", "add", f"vh{j}", "type", "veth", "peer", "name", f"vp{j}",
               "netns", ns)  # fmt: skip
            ip("-n", main, "link", "set", f"vh{j}", "master", "br0", "up")
            addr[h] = f"{SUBNET}.{10 + j}"
            ip("-n", ns, "addr", "add", f"{addr[h]}/24", "dev", f"vp{j}")
            ip("-n", ns, "link", "set", f"vp{j}", "up")
        yield {h: (names[h], addr[h]) for h in names}
    finally:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


def compose_on_hosts(tmp_path: Path, hosts, scenario: Path, out: Path) -> tuple[Path, str]:
    """The compose file of :data:`SERVICES` on ``hosts`` and its keys: (file, router)."""
    router = f"tls/{hosts['main'][1]}:7447"  # across hosts: TLS, mutual, and passwords
    lines = [f'scenario = "{scenario}"', 'run_id = "netns"', f'router = "{router}"',
             'router_host = "main"', f'out = "{out}"', 'security = "keys"']  # fmt: skip
    for name, kind, host, houses in SERVICES:
        lines += ["[[service]]", f'name = "{name}"', f'kind = "{kind}"', f'host = "{host}"']
        if houses:
            lines.append(f'houses = "{houses}"')
    compose = tmp_path / "compose.toml"
    compose.write_text("\n".join(lines) + "\n")
    make_keys(tmp_path / "keys", compose)
    return compose, router


def up_on_hosts(tmp_path: Path, hosts, compose: Path, *extra: str) -> dict[str, subprocess.Popen]:
    """``pvcosim up COMPOSE --host H`` in each host's namespace."""
    procs = {}
    for host, (ns, _addr) in hosts.items():
        cmd = ["ip", "netns", "exec", ns, sys.executable, "-m", "pvcosim", "up",
               str(compose), "--host", host, "--quiet", *extra]  # fmt: skip
        procs[host] = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True)  # fmt: skip
    return procs


@pytest.fixture(scope="module")
def single(tmp_path_factory) -> Path:
    """A one-pool, unpaced run of :func:`short_scenario` on loopback (both tests' reference:
    their scenarios differ only in ``run.realtime``, and ``--realtime 0`` unpaces it)."""
    folder = tmp_path_factory.mktemp("single")
    single = folder / "single"
    res = subprocess.run(
        [sys.executable, "-m", "pvcosim", "run", str(short_scenario(folder)), "--out",
         str(single), "--pools", "1", "--router", f"tcp/127.0.0.1:{free_port()}", "--quiet",
         "--realtime", "0"],
        capture_output=True, text=True, timeout=240,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    return single


def assert_equals_a_single_host_run(out: Path, single: Path):
    """The tables of ``out`` equal those of the one-pool run ``single`` (:func:`single`)."""
    for table, keys in (("bus", ["minute", "bus"]), ("house", ["minute", "house"]),
                        ("system", ["minute"])):  # fmt: skip
        a = pd.read_parquet(out / f"{table}.parquet").sort_values(keys).reset_index(drop=True)
        b = pd.read_parquet(single / f"{table}.parquet").sort_values(keys).reset_index(drop=True)
        assert_frame_equal(a, b, check_exact=True)


def short_scenario(tmp_path: Path, *edits: tuple[str, str]) -> Path:
    return variant(
        tmp_path / "short.toml",
        CASE1,
        ("minutes = 1440", "minutes = 400\nstart_minute = 720"),
        ("count = 100", "count = 20"),
        *edits,
    )


def test_compose_file_on_four_emulated_hosts_equals_a_single_host_run(tmp_path, hosts, single):
    scenario = short_scenario(tmp_path)
    out = tmp_path / "multi"
    compose, router = compose_on_hosts(tmp_path, hosts, scenario, out)
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs = up_on_hosts(tmp_path, hosts, compose, "--timeout", "30")
        # An adversary on host a, with the run's monitor keys (certificate and password):
        # it reads, and nothing it forges reaches a service (the results equal the single run).
        adv = subprocess.run(
            ["ip", "netns", "exec", hosts["a"][0], sys.executable, str(ADVERSARY), router,
             "netns", str(tmp_path / "keys" / "monitor" / "credentials.json"),
             "--plain", router.replace("tls/", "tcp/")],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert adv.returncode == 0, adv.stderr
        seen = json.loads(adv.stdout)
        errors = {h: p.communicate(timeout=240)[1] for h, p in procs.items()}
        for host, p in procs.items():
            assert p.returncode == 0, f"host {host}: {errors[host]}"
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()

    # No certificate, no password, a wrong password, plain TCP: each refused; the monitor reads.
    for attempt in ("anonymous", "anonymous_plain", "no_certificate", "wrong_password"):
        assert seen[attempt].startswith("refused"), (attempt, seen)
    assert seen["minute"] < 390 and seen["received"].get("mirror/data/houses", 0) >= 3, seen
    assert all(t.startswith("mirror/") for t in seen["received"]), seen  # the readers' copy only
    assert seen["still_connected"], seen  # the refusals came from the router, not its absence
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    for key in ("ctl/stop", "data/commands/controller", "data/weather/orchestrator"):
        assert any(f"put on pvcosim/netns/{key} by monitor" in r for r in manifest["bus_refused"])
    planned = {p["name"]: p["host"] for p in manifest["participants"]}
    assert planned == {name: host for name, _, host, _ in SERVICES}
    assert len({s["pid"] for s in manifest["services"]}) == len(SERVICES)
    assert_equals_a_single_host_run(out, single)


def netns_python(ns: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen(["ip", "netns", "exec", ns, sys.executable, *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip


def first_line(proc: subprocess.Popen, timeout: float) -> str:
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    return proc.stdout.readline().strip() if ready else ""


def test_across_hosts_a_stopped_reader_and_a_handshake_flood_change_nothing(
    tmp_path, hosts, single
):
    """The reader-stall and handshake-flood tests of tests/test_readers.py across hosts: a
    reader on host a under the monitor keys, stopped (SIGSTOP) for longer than the timeout;
    1,000 half-open connections and garbage from host b on the router; then, past Zenoh's
    handshake timeout, a monitor on host c attaches at once. The run completes and equals a
    single-host run."""
    # Paced (400 minutes in 20 s, after the unpaced warm-up day of some 15 s) so that the
    # flood and the late monitor (some 20 s after the services joined) fall inside the run.
    scenario = short_scenario(
        tmp_path, ("[run]", "[run]\nrealtime = 1200\nrealtime_tolerance_s = 60")
    )
    out = tmp_path / "multi"
    compose, router = compose_on_hosts(tmp_path, hosts, scenario, out)
    monitor_keys = str(tmp_path / "keys" / "monitor" / "credentials.json")
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs = up_on_hosts(tmp_path, hosts, compose, "--timeout", "5")
        reader = procs["reader"] = netns_python(hosts["a"][0], str(READER), monitor_keys)
        assert first_line(reader, 60).startswith("reading"), reader.stderr.read()
        os.kill(reader.pid, signal.SIGSTOP)  # `ip netns exec` execs: this is the reader
        t0 = time.monotonic()
        flood = procs["flood"] = netns_python(
            hosts["b"][0], str(FLOOD), hosts["main"][1], "7447", "1000", "10"
        )
        assert first_line(flood, 60) == "flooded", flood.stderr.read()
        time.sleep(HANDSHAKE_TIMEOUT_S + 1)  # past Zenoh's handshake timeout (test_readers.py)
        late = netns_python(hosts["c"][0], str(READER), monitor_keys, "--once")
        said = first_line(late, 60)
        assert said.startswith("reading") and float(said.split()[1]) < 3.0, said
        late.wait(timeout=30)
        runs = {h: procs[h] for h in hosts}
        errors = {h: p.communicate(timeout=240)[1] for h, p in runs.items()}
        stopped_s = time.monotonic() - t0
        for host, p in runs.items():
            assert p.returncode == 0, f"host {host}: {errors[host]}"
    finally:
        if "reader" in procs:
            os.kill(procs["reader"].pid, signal.SIGCONT)
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    assert stopped_s > 5.0, stopped_s
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert "did not keep up" in manifest["bus_readers"]["note"], manifest["bus_readers"]
    assert any(r.startswith("connection attempt") for r in manifest["bus_refused"])
    assert_equals_a_single_host_run(out, single)
