"""End to end: the real services as separate processes over a real Zenoh router.

Each test starts ``pvcosim run`` (the launcher, which opens the router and spawns one process per
service) and checks what a user would check: the result files, the traffic a plain Zenoh client
sees, and that a dead or silent service ends the run with an error naming it, leaving no
process behind.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import zenoh
from pandas.testing import assert_frame_equal
from procs import free_port, kill_quietly, pid_alive, variant

from pvcosim.bus import topics
from pvcosim.bus.codec import decode
from pvcosim.bus.schema import unbatch
from pvcosim.bus.security import client_config, read_identity
from pvcosim.scenario import DEFAULTS

#: A minute line of `pvcosim monitor`: the time of day first ("06:40", "d2 06:40").
MINUTE_LINE = re.compile(r"^ *(d\d+ )?\d\d:\d\d(:\d\d)? +-?\d+ ")

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"


def cli(*args, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run the ``pvcosim`` command line to the end; returns the completed process."""
    cmd = [sys.executable, "-m", "pvcosim", *map(str, args)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def run_ok(scenario: Path, out: Path, router: str, *extra: str, timeout: float = 300) -> Path:
    """``pvcosim run SCENARIO --out OUT --router ROUTER --quiet EXTRA...`` to a successful end
    (fails the test with the run's stderr otherwise); returns ``out``."""
    res = cli("run", scenario, "--out", out, "--router", router, "--quiet", *extra, timeout=timeout)
    assert res.returncode == 0, res.stderr
    return out


def launch(out: Path, router: str, *extra: str, timeout: float = 10.0) -> subprocess.Popen:
    cmd = [
        sys.executable,
        "-m",
        "pvcosim",
        "run",
        str(CASE1),
        "--out",
        str(out),
        "--router",
        router,
        "--timeout",
        str(timeout),
        "--quiet",
        *extra,
    ]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def monitor_credentials(out: Path, timeout: float = 60.0) -> Path:
    """The run's read-only monitor identity, once the launcher has written it."""
    path = out / "monitor.json"
    wait_for(path.exists, timeout, f"{path}")
    return path


class Watcher:
    """A Zenoh client under the run's monitor identity that records every sample of the run."""

    def __init__(self, out: Path):
        ident = read_identity(monitor_credentials(out))
        conf = client_config(ident, connect_timeout_s=20)
        self.session = None
        deadline = time.monotonic() + 20
        while self.session is None:
            try:
                self.session = zenoh.open(conf)
            except zenoh.ZError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        self.samples: list[tuple[str, dict]] = []
        self.lock = threading.Lock()
        # The monitor identity reads the readers' copy of the run (pvcosim.bus.mirror).
        self.sub = self.session.declare_subscriber(topics.mirror_all(ident.run_id), self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        msg = decode(sample.payload.to_bytes())
        key = topics.unmirror(str(sample.key_expr))
        with self.lock:  # a batch (Case 1's simulators send a block at once) minute by minute
            self.samples.extend((key, m) for m in unbatch(msg))

    def minute_seen(self) -> int:
        with self.lock:
            mins = [m["step"] for k, m in self.samples if k.endswith("/ctl/status")]
        return max(mins, default=-1)

    def recorded(self) -> int:
        """The last minute the recorder reported written."""
        with self.lock:
            mins = [m["step"] for k, m in self.samples if k.endswith("/ctl/report/recorder")]
        return max(mins, default=-(10**9))

    def close(self) -> None:
        self.session.close()


def assert_same_tables(a: Path, b: Path) -> None:
    """The bus, house and system tables of results folders ``a`` and ``b`` are equal, value
    for value."""
    for table in ("bus", "house", "system"):
        assert_frame_equal(
            pd.read_parquet(a / f"{table}.parquet"),
            pd.read_parquet(b / f"{table}.parquet"),
            check_exact=True,
        )


def children_of(pid: int) -> list[int]:
    """Pids of the live child processes of ``pid`` (from /proc)."""
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            kids.append(int(stat.parent.name))
    return kids


def roster_pids(out: Path) -> dict[str, int]:
    manifest = json.loads((out / "manifest.json").read_text())
    return {s["name"]: s["pid"] for s in manifest["services"] or []}


def wait_for(cond, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


def start_and_reach(cleanup, out: Path, router: str, houses: int, minute: int, timeout=10.0,
                    args=("--minutes", "1440", "--warmup", "360", "--set",
                          "houses.prewarm_days=0")):  # fmt: skip
    """Start a run (a full day recorded after 6 hours of warm-up, not the default day and
    pre-warm-up: what these tests do to a run needs no warm community, only a launcher that
    has heard the orchestrator's statuses of the warm-up, a second or more, to name the last
    step done; or ``args``) and return (launcher, {service: pid}, the router included) once
    ``minute`` is done."""
    procs, pids = cleanup
    proc = launch(out, router, "--houses", str(houses), *args, timeout=timeout)
    procs.append(proc)
    watcher = Watcher(out)
    try:
        wait_for(lambda: watcher.minute_seen() >= minute, 120, f"minute {minute}")
        roster = roster_pids(out)
        pids.extend(roster.values())
        # The run's router is the launcher's child but no participant (not in the roster).
        roster["router"] = next(p for p in children_of(proc.pid) if p not in roster.values())
        pids.append(roster["router"])
    finally:
        watcher.close()
    return proc, roster


@pytest.fixture
def cleanup():
    procs: list[subprocess.Popen] = []
    pids: list[int] = []
    yield procs, pids
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait()
    for pid in pids:
        kill_quietly(pid)


def test_short_case1_run_over_zenoh(tmp_path, router_endpoint, cleanup):
    procs, pids = cleanup
    out = tmp_path / "run"
    proc = launch(out, router_endpoint, "--minutes", "20", "--pools", "2")
    procs.append(proc)
    watcher = Watcher(out)
    try:
        stdout, stderr = proc.communicate(timeout=180)
    finally:
        watcher.close()
    assert proc.returncode == 0, stderr
    roster = roster_pids(out)
    pids.extend(roster.values())
    # Every service is its own process: 7 names, 7 distinct pids, none the launcher.
    assert set(roster) == {
        "orchestrator",
        "recorder",
        "pv",
        "grid",
        "controller",
        "pool-1",
        "pool-2",
    }
    assert len(set(roster.values())) == 7 and proc.pid not in roster.values()
    for pid in roster.values():
        assert not pid_alive(pid), f"process {pid} left behind"

    # The monitor identity saw minute-stamped traffic from every simulator.
    keys = {k for k, _ in watcher.samples}
    for sender in ("weather/orchestrator", "houses/pool-1", "houses/pool-2", "pv/pv", "grid/grid"):
        assert f"pvcosim/case1/data/{sender}" in keys
    # It attached while the run started, so it may have missed the first minutes, but from
    # the first minute it saw on, every minute arrived once, in order, up to the last.
    grid_minutes = [m["step"] for k, m in watcher.samples if k.endswith("data/grid/grid")]
    assert grid_minutes == list(range(grid_minutes[0], 20)) and grid_minutes[0] < 10
    assert all(m["run"] == "case1" and "sender" in m for _, m in watcher.samples)

    bus = pd.read_parquet(out / "bus.parquet")
    house = pd.read_parquet(out / "house.parquet")
    system = pd.read_parquet(out / "system.parquet")
    assert len(bus) == 20 * 33 and len(house) == 20 * 100 and len(system) == 20
    assert list(bus.columns) == ["minute", "t_s", "bus", "v_pu", "v_a_pu", "v_b_pu", "v_c_pu",
                                 "unbalance_pct", "p_load_kw", "q_load_kvar", "p_pv_kw",
                                 "q_pv_kvar"]  # fmt: skip
    assert (bus.q_pv_kvar == 0.0).all()  # pv.inverter.mode "unity" (the default): no vars
    # the balanced engine: every phase at the bus voltage, no unbalance
    assert (bus.v_a_pu == bus.v_pu).all() and (bus.v_c_pu == bus.v_pu).all()
    assert (bus.unbalance_pct == 0.0).all()
    assert (bus["t_s"] == 60 * bus["minute"]).all()  # 60-s steps: a step is its minute
    for col in (
        "minute",
        "house",
        "bus",
        "p_kw",
        "q_kvar",
        "p_hvac_kw",
        "p_dhw_kw",
        "t_zone_c",
        "t_tank_c",
        "hvac_on",
        "dhw_on",
        "hvac_setpoint_c",
    ):
        assert col in house.columns
    assert system["tap"].isna().all()  # Case 1 has no SVR
    # Substation at 1.0 p.u.; at night with load, every other bus is below it.
    v = bus.pivot(index="minute", columns="bus", values="v_pu")
    assert np.allclose(v[1], 1.0)
    assert (v.drop(columns=1) < 1.0).all().all()
    # The grid used the houses' power: per-bus load equals the scaled house sum (pf 0.9).
    q_over_p = bus.q_load_kvar.sum() / bus.p_load_kw.sum()
    assert q_over_p == pytest.approx(np.tan(np.arccos(0.9)), rel=1e-9)
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "n_houses",
        "minutes",
        "svr_tap_operations",
        "hvac_cycles_total",
        "hvac_cycles_per_unit",
        "min_voltage_pu",
        "min_voltage_bus",
        "max_voltage_pu",
        "voltage_excursion_pu_min",
        "zone_temp_excursion_max_c",
        "wall_s",
    ):
        assert key in metrics
    assert metrics["n_houses"] == 100 and metrics["minutes"] == 20
    assert metrics["svr_tap_operations"] is None
    # LinDistFlow in shadow mode: loss-free, so it errs high; on the 33-bus feeder at these
    # loads by under 0.004 p.u. (docs/grid.md: 0.0028 p.u. at the heavier standard load)
    assert 0.0 < system.lin_err_max_pu.max() < 0.004
    assert metrics["surrogate_error_max_pu"] == pytest.approx(system.lin_err_max_pu.max())
    # sensitivities of the control bus (33) voltage: more load anywhere lowers it
    grid_msgs = [m for k, m in watcher.samples if k.endswith("data/grid/grid")]
    assert grid_msgs[-1]["sens_bus"] == 33 and np.all(grid_msgs[-1]["dv_dp_pu_per_kw"][1:] < 0)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["weather_source"].startswith("synthetic")


@pytest.mark.parametrize(
    "victim", ["pool-1", "grid", "pv", "controller", "recorder", "orchestrator", "router"]
)
def test_killing_a_service_stops_the_run_naming_it(tmp_path, router_endpoint, cleanup, victim):
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=20, minute=5)
    t_kill = time.monotonic()
    os.kill(roster[victim], signal.SIGKILL)
    stdout, stderr = proc.communicate(timeout=30)
    elapsed = time.monotonic() - t_kill
    assert proc.returncode == 1, stderr
    assert elapsed < 10, f"run took {elapsed:.1f} s to stop"
    assert victim in stderr, stderr
    assert re.search(r"step -?\d+ \((day -?\d+, )?\d\d:\d\d:\d\d\)", stderr), stderr
    for name, pid in roster.items():
        assert not pid_alive(pid), f"{name} (pid {pid}) left behind"
    # What was computed before the failure is on disk, and the manifest says the run was
    # aborted, and why (a killed recorder may not have reached a recorded minute yet: it may
    # lag 30 minutes; test_a_recorder_killed_with_its_launcher_is_found_out_later has one).
    if victim != "recorder":
        assert len(pd.read_parquet(out / "system.parquet")) >= 1
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted" and manifest["abort_reason"], manifest
    assert not (out / "parts").exists()


def test_a_stopped_orchestrator_is_named_as_such(tmp_path, router_endpoint, cleanup):
    """SIGSTOP of the orchestrator: the services wait for its weather and would give up
    after their backstop; the launcher names the orchestrator first, with the last minute it
    saw completed (also with --quiet)."""
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=10, minute=3, timeout=3.0)
    os.kill(roster["orchestrator"], signal.SIGSTOP)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert "the orchestrator sent nothing for" in stderr and "stopped: SIGSTOP" in stderr, stderr
    done = r"after step \d+ \(\d\d:\d\d:\d\d\) \(the last one completed\)"
    assert re.search(done, stderr), stderr
    assert "service pv" not in stderr and "no input within" not in stderr, stderr
    for name, pid in roster.items():
        assert not pid_alive(pid), f"{name} (pid {pid}) left behind"
    # The recorder was still running: its whole minutes are kept, the manifest says why.
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted" and manifest["abort_reason"], manifest
    system = pd.read_parquet(out / "system.parquet")
    house = pd.read_parquet(out / "house.parquet")
    assert len(system) >= 1 and set(house.minute) == set(system.minute)


def test_services_that_exit_0_before_the_launcher_reads_the_stop_do_not_fail_it(
    tmp_path, router_endpoint, cleanup
):
    """The launcher held (SIGSTOP) near the end of a run: the run completes, every service
    exits 0 while the launcher cannot look, and once it runs again it reports "completed"
    (exit 0), not a service that "exited with code 0"."""
    procs, pids = cleanup
    out = tmp_path / "run"
    proc = launch(out, router_endpoint, "--houses", "10", "--minutes", "300", "--warmup", "0",
                  "--set", "houses.prewarm_days=0")  # fmt: skip
    procs.append(proc)
    watcher = Watcher(out)
    try:
        wait_for(lambda: watcher.minute_seen() >= 250, 120, "minute 250")
        roster = roster_pids(out)
        pids.extend(roster.values())
        proc.send_signal(signal.SIGSTOP)
    finally:
        watcher.close()
    try:
        wait_for(lambda: not any(pid_alive(p) for p in roster.values()), 30, "the services")
    finally:
        proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert json.loads((out / "manifest.json").read_text())["status"] == "completed"


def test_a_stopped_router_lets_the_run_complete_and_is_named(tmp_path, router_endpoint, cleanup):
    """SIGSTOP of the router mid-run: the services, linked directly, finish the run; the
    launcher, which hears the orchestrator only through the router, reports it completed
    (exit 0) and says why it did not hear the stop; the tables equal an unstopped run's."""
    out = tmp_path / "run"
    args = ("--minutes", "400", "--warmup", "0", "--set", "houses.prewarm_days=0")
    proc, roster = start_and_reach(cleanup, out, router_endpoint, 10, 30, args=args)
    router = roster["router"]
    os.kill(router, signal.SIGSTOP)
    # The unstopped run meanwhile, on a router of its own: the stopped run spends some 20 s
    # after its last minute waiting out its services' timeouts (Zenoh's close among them).
    plain = tmp_path / "plain"
    unstopped = subprocess.Popen(
        [sys.executable, "-m", "pvcosim", "run", str(CASE1), "--out", str(plain), "--router",
         f"tcp/127.0.0.1:{free_port()}", "--quiet", "--houses", "10", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    cleanup[0].append(unstopped)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert f"the router (pid {router}) is stopped (SIGSTOP?)" in err, err
    assert "the run completed" in err and "exited with code" not in err, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert 30 < len(pd.read_parquet(out / "system.parquet")) == 400
    assert not pid_alive(router)
    _, plain_err = unstopped.communicate(timeout=300)
    assert unstopped.returncode == 0, plain_err
    for t in ("bus", "house", "system"):
        a, b = (pd.read_parquet(d / f"{t}.parquet") for d in (out, plain))
        assert_frame_equal(a, b, check_exact=True, obj=t)


def test_a_run_that_fails_while_the_router_is_stopped_names_the_router(
    tmp_path, router_endpoint, cleanup
):
    """The router stopped, then a service killed: the launcher, which hears nothing through
    the router, names the stopped router first and then the service that died."""
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=10, minute=5, timeout=3.0)
    os.kill(roster["router"], signal.SIGSTOP)
    os.kill(roster["grid"], signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    first = err.splitlines()[0]
    assert f"the router (pid {roster['router']}) is stopped (SIGSTOP?)" in first, err
    assert "; then service grid (grid, pid" in first and "killed by signal 9" in first, err
    for name, pid in roster.items():
        assert not pid_alive(pid), f"{name} (pid {pid}) left behind"


def test_a_recorder_killed_with_its_launcher_is_found_out_later(tmp_path, router_endpoint, cleanup):
    """Recorder and launcher SIGKILLed: the manifest still says "running" until the folder is
    read again: `pvcosim recover` merges every whole minute and marks it aborted, saying why."""
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=10, minute=5)
    watcher = Watcher(out)  # the recorder reports each minute it wrote whole
    try:
        wait_for(lambda: watcher.recorded() >= 5, 60, "the recorder to write minute 5")
    finally:
        watcher.close()
    os.kill(roster["recorder"], signal.SIGKILL)
    proc.kill()
    proc.wait()
    wait_for(lambda: not any(pid_alive(p) for p in roster.values()), 30, "every service to exit")
    assert json.loads((out / "manifest.json").read_text())["status"] == "running"
    res = cli("recover", out, timeout=60)
    assert res.returncode == 0, res.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted"
    assert (
        "the recorder" in manifest["abort_reason"] and "stopped before" in manifest["abort_reason"]
    )
    system = pd.read_parquet(out / "system.parquet")
    house = pd.read_parquet(out / "house.parquet")
    assert len(system) >= 5 and set(house.minute) == set(system.minute)  # whole minutes only
    again = cli("recover", out, timeout=60)  # idempotent
    assert again.returncode == 0 and json.loads((out / "manifest.json").read_text()) == manifest


def test_a_silent_service_is_named_after_the_timeout(tmp_path, router_endpoint, cleanup):
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=10, minute=3, timeout=3.0)
    os.kill(roster["grid"], signal.SIGSTOP)  # hangs without dying
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 1
    assert "no report from grid" in stderr, stderr
    for name, pid in roster.items():
        assert not pid_alive(pid), f"{name} (pid {pid}) left behind"


def test_bad_scenario_reports_every_problem_before_starting(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[run]\nminutes = -1\n[grid]\nmonitored_bus = 40\n[weather]\nsource = "nope"\n')
    res = cli("run", bad, "--out", tmp_path / "o", timeout=60)
    assert res.returncode == 2
    for needle in ("run.minutes", "grid.monitored_bus", "weather.source"):
        assert needle in res.stderr, res.stderr
    assert not (tmp_path / "o").exists()


def test_case1_full_day_has_the_papers_shape(tmp_path, router_endpoint, cleanup):
    """Paper sec 4.1 / Fig. 8: the lowest voltage comes in the evening "when there is still
    significant load but no solar power available" (minute 1103 in the paper), the highest
    around midday, the voltage stays below 1.0 p.u. most of the day, and passing clouds cause
    high-frequency fluctuation."""
    procs, pids = cleanup
    out = tmp_path / "day"
    proc = launch(out, router_endpoint, timeout=30.0)
    procs.append(proc)
    _, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    pids.extend(roster_pids(out).values())
    bus = pd.read_parquet(out / "bus.parquet")
    system = pd.read_parquet(out / "system.parquet").set_index("minute")
    v33 = bus[bus.bus == 33].set_index("minute").v_pu
    assert len(v33) == 1440
    # Lowest voltage: in the evening (17:00-22:00), with PV below 10 % of its 3184 kW nameplate.
    t_min = v33.idxmin()
    assert 17 * 60 <= t_min <= 22 * 60, t_min
    p_pv = bus.groupby("minute").p_pv_kw.sum()
    assert p_pv[t_min] < 0.1 * 0.7 * 4548.5, p_pv[t_min]
    # Highest voltage (outside the night hours, where the load is least): around midday.
    day = v33.loc[6 * 60 : 20 * 60]
    assert 9 * 60 <= day.idxmax() <= 14 * 60, day.idxmax()
    assert (v33 < 1.0).mean() > 0.8  # "almost always below 1 p.u." (positive net demand)
    # High-frequency fluctuation while clouds pass: minute-to-minute voltage steps in the
    # cloudy hours are at least twice those of the clear morning hours, where only the
    # thermostats' cycling moves the voltage (measured: 0.035 vs 0.012 p.u. at the 99th
    # percentile).
    kc = system.ghi_w_m2.diff().abs()
    cloudy = kc.loc[11 * 60 : 16 * 60].gt(100)
    assert cloudy.sum() > 10  # the synthetic day has passing clouds
    dv = v33.diff().abs()
    assert dv.loc[11 * 60 : 16 * 60].quantile(0.99) > 2 * dv.loc[7 * 60 : 10 * 60].quantile(0.99)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["min_voltage_pu"] < 0.95 < metrics["max_voltage_pu"]
    assert metrics["minutes"] == 1440 and metrics["hvac_cycles_total"] > 0

    res = cli("report", out)
    assert res.returncode == 0, res.stderr
    names = {p.name for p in (out / "figures").glob("*.png") if p.stat().st_size > 10_000}
    assert names == {
        "fig03_cycling.png",
        "fig05_occupancy.png",
        "fig07_pv_load.png",
        "fig08_voltage.png",
        "fig09_flexibility.png",
        "fig13_zone_temperatures.png",
    }


def test_a_busy_router_port_is_a_clear_error(tmp_path):
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        res = cli(
            "run",
            str(CASE1),
            "--minutes",
            "2",
            "--out",
            str(tmp_path / "o"),
            "--router",
            f"tcp/127.0.0.1:{port}",
            "--quiet",
            timeout=120,
        )
    assert res.returncode == 1
    assert f"cannot listen on tcp/127.0.0.1:{port}" in res.stderr, res.stderr
    # no service was started (only the router, which could not listen)
    assert [p.name for p in (tmp_path / "o" / "logs").glob("*.log")] == ["router.log"]


def test_fully_parallel_schedule_is_one_line_away(tmp_path, router_endpoint):
    """schedule.stages as data: one stage, every simulator on the others' minute k-1 values."""
    scenario = variant(
        tmp_path / "parallel.toml",
        CASE1,
        ("[run]", '[schedule]\nstages = [["building_pool", "pv", "grid", "controller"]]\n\n[run]'),
    )
    out = tmp_path / "par"
    run_ok(scenario, out, router_endpoint, "--houses", "10", "--minutes", "12", "--warmup", "0",
           timeout=180)  # fmt: skip
    bus = pd.read_parquet(out / "bus.parquet")
    house = pd.read_parquet(out / "house.parquet")
    # The grid of minute k used the houses of minute k-1: at minute 0 it saw no house load,
    # and from minute 1 on its bus load is the scaled house power of the minute before.
    assert bus.groupby("minute").p_load_kw.sum()[0] == 0.0
    for b in house.bus.unique():
        load = bus[bus.bus == b].set_index("minute").p_load_kw
        p_house = house[house.bus == b].groupby("minute").p_kw.sum()
        ratio = load.loc[1:].to_numpy() / p_house.loc[:10].to_numpy()
        assert np.allclose(ratio, ratio[0], rtol=1e-9), b  # the bus's fixed scale factor


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_stopping_the_launcher_leaves_no_process(tmp_path, router_endpoint, cleanup, sig):
    """SIGTERM: the launcher stops its services. SIGKILL: it cannot, but the services see the
    router and the orchestrator vanish and exit by themselves; the recorder keeps its data."""
    out = tmp_path / "run"
    proc, roster = start_and_reach(cleanup, out, router_endpoint, houses=10, minute=3)
    proc.send_signal(sig)
    proc.communicate(timeout=30)
    wait_for(lambda: not any(pid_alive(p) for p in roster.values()), 15, "every service to exit")
    log = out / "logs" / "recorder.log"
    wait_for(
        lambda: (out / "system.parquet").exists(), 15, f"the recorder's files: {log.read_text()}"
    )
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted"
    assert len(pd.read_parquet(out / "system.parquet")) >= 3


def test_a_measured_midc_day_feeds_the_run(tmp_path, router_endpoint):
    """weather.source = "midc": the MIDC UAT file (the paper's station) drives houses and PV."""
    data = ROOT / "tests" / "data" / "UAT_Tucson_MIDC_1min_20181018.txt"
    scenario = variant(
        tmp_path / "midc.toml",
        CASE1,
        ('source = "synthetic"', f'source = "midc"\npath = "{data}"'),
        ('date = "2019-07-15"\n', ""),
        ("minutes = 1440", "minutes = 15\nstart_minute = 720"),
    )
    out = tmp_path / "midc"
    run_ok(scenario, out, router_endpoint, "--houses", "10", timeout=180)
    system = pd.read_parquet(out / "system.parquet")
    raw = pd.read_csv(data)
    noon = raw[(raw.MST >= 1200) & (raw.MST < 1215)]  # minutes 720..734 = 12:00..12:14 MST
    np.testing.assert_allclose(system.ghi_w_m2, noon["Global Horiz (platform) [W/m^2]"], atol=1e-9)
    np.testing.assert_allclose(system.t_out_c, noon["Air Temperature [deg C]"], atol=1e-9)
    assert json.loads((out / "manifest.json").read_text())["weather_source"].startswith("midc")


def test_an_epw_typical_year_afternoon_feeds_the_run(tmp_path, router_endpoint):
    """weather.source = "epw": an hour of the shipped Tucson typical year (07-17 13:00-14:00
    MST, a volatile monsoon afternoon) drives houses and PV; the PV follows the minute GHI
    built from the file, whose hourly mean is the file's."""
    from pvcosim.weather import tmy
    from pvcosim.weather.sources import load_weather

    scenario = variant(
        tmp_path / "epw.toml",
        CASE1,
        ('source = "synthetic"', 'source = "epw"'),
        ('date = "2019-07-15"', 'date = "07-17"'),
        ("minutes = 1440", "minutes = 60\nstart_minute = 780"),
    )
    out = tmp_path / "epw"
    run_ok(scenario, out, router_endpoint, "--houses", "10", timeout=180)
    system = pd.read_parquet(out / "system.parquet")
    w = load_weather({"source": "epw", "date": "07-17"}, 2019, 840)  # case1's seed
    np.testing.assert_allclose(system.ghi_w_m2, w.ghi_w_m2[780:840], atol=1e-9)
    np.testing.assert_allclose(system.t_out_c, w.t_out_c[780:840], atol=1e-9)
    year = tmy.read_typical_year(tmy.default_path(), "epw")
    row = 24 * tmy.day_index(7, 17) + 13  # the hour 13:00-14:00 (stamp 14:00)
    assert system.ghi_w_m2.mean() == pytest.approx(year.ghi_w_m2[row], rel=1e-6)
    assert system.ghi_w_m2.max() - system.ghi_w_m2.min() > 500.0  # passing clouds
    pv = pd.read_parquet(out / "bus.parquet").groupby("minute").p_pv_kw.sum()
    ghi = system.set_index("minute").ghi_w_m2.loc[pv.index]
    assert np.corrcoef(pv.to_numpy(), ghi.to_numpy())[0, 1] > 0.999
    per_ghi = pv.to_numpy() / ghi.to_numpy()  # varies only with the cell temperature
    assert per_ghi.std() / per_ghi.mean() < 0.05
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["weather_source"].startswith("epw:") and "@07-17" in manifest["weather_source"]


def test_a_short_weather_file_is_a_scenario_error(tmp_path):
    data = ROOT / "tests" / "data" / "UAT_Tucson_MIDC_1min_20181018.txt"
    scenario = variant(
        tmp_path / "midc.toml",
        CASE1,
        ('source = "synthetic"', f'source = "midc"\npath = "{data}"'),
        ('date = "2019-07-15"\n', ""),
        ("minutes = 1440", "minutes = 100\nstart_minute = 1400"),
    )
    res = cli("run", scenario, "--out", tmp_path / "o", timeout=60)
    assert res.returncode == 2
    assert "weather" in res.stderr and "1500" in res.stderr, res.stderr


def test_case2_svr_taps_are_counted_and_recorded(tmp_path, router_endpoint):
    """Case 2 (SVR at bus 6) over the cloudy midday hours: every tap move is in system.parquet
    and metrics.json counts them; the regulator keeps bus 6 nearer its band than Case 1."""
    case2 = ROOT / "deploy" / "scenarios" / "case2.toml"
    runs = {}
    for name, path in (("case1", CASE1), ("case2", case2)):
        scenario = variant(
            tmp_path / f"{name}.toml", path, ("minutes = 1440", "minutes = 180\nstart_minute = 840")
        )
        out = tmp_path / name
        run_ok(scenario, out, router_endpoint)
        runs[name] = out
    system = pd.read_parquet(runs["case2"] / "system.parquet")
    taps = system.tap.to_numpy()
    assert np.all((taps >= -16) & (taps <= 16)) and np.all(taps == np.round(taps))
    # every move between recorded minutes is in tap_moves (the first minute's move starts from
    # the warm-up's last position, which is not recorded)
    assert np.array_equal(np.abs(np.diff(taps)), system.tap_moves.to_numpy()[1:])
    metrics = json.loads((runs["case2"] / "metrics.json").read_text())
    assert metrics["svr_tap_operations"] == int(system.tap_moves.sum()) > 0
    v6 = {n: pd.read_parquet(o / "bus.parquet").query("bus == 6").v_pu.to_numpy()
          for n, o in runs.items()}  # fmt: skip
    dist = {n: np.abs(v - 1.0).mean() for n, v in v6.items()}
    assert dist["case2"] < dist["case1"], dist


def test_another_published_feeder_runs_end_to_end(tmp_path, router_endpoint):
    """grid.feeder = "ieee69": houses placed on its load buses, PV sized from its buses."""
    from pvcosim.grid.feeders import ieee69

    scenario = variant(
        tmp_path / "f69.toml",
        CASE1,
        ('feeder = "ieee33"', 'feeder = "ieee69"'),
        ("monitored_bus = 33", "monitored_bus = 65"),
        ("[controller]", "[controller]\ncontrol_bus = 65"),
        ("count = 100", "count = 100\nextra_house_buses = []"),
        ("minutes = 1440", "minutes = 10\nstart_minute = 720"),
    )
    out = tmp_path / "f69"
    run_ok(scenario, out, router_endpoint, "--warmup", "10", timeout=180)
    bus = pd.read_parquet(out / "bus.parquet")
    house = pd.read_parquet(out / "house.parquet")
    feeder = ieee69()
    assert sorted(bus.bus.unique()) == sorted(feeder.bus.tolist())
    assert set(house.bus.unique()) <= set(feeder.load_buses.tolist())
    # PV nameplate 70 % of each bus's apparent power: at noon PV on every load bus, none where
    # a bus has no load
    assert (bus[~bus.bus.isin(feeder.load_buses)].p_pv_kw == 0).all()
    assert (bus[bus.bus.isin(feeder.load_buses)].p_pv_kw > 0).all()


def test_a_generation_bus_injects_its_output_every_step(tmp_path, router_endpoint):
    """grid.generation_buses: a negative standard load (a generator) is added to every step's
    power flow, in p_load_kw / q_load_kvar (the recorded voltages are those of the recorded
    powers); its bus gets no houses and no PV."""
    import dataclasses

    from pvcosim.grid.feeders import ieee33, write_feeder
    from pvcosim.grid.powerflow import PowerFlowModel

    base = ieee33()
    gen = base.bus == 18
    feeder = dataclasses.replace(base, name="gen18", p_kw=np.where(gen, -300.0, base.p_kw),
                                 q_kvar=np.where(gen, 50.0, base.q_kvar))  # fmt: skip
    write_feeder(feeder, tmp_path / "gen18.toml")
    scenario = variant(
        tmp_path / "gen.toml",
        CASE1,
        ('feeder = "ieee33"', 'feeder = "gen18.toml"\ngeneration_buses = [18]'),
        ("minutes = 1440", "minutes = 10\nstart_minute = 720"),
    )
    out = run_ok(scenario, tmp_path / "o", router_endpoint, "--houses", "40", "--warmup", "10")
    bus = pd.read_parquet(out / "bus.parquet")
    at18 = bus[bus.bus == 18]
    assert len(at18) == 10
    assert (at18.p_load_kw == -300.0).all() and (at18.q_load_kvar == 50.0).all()
    assert (at18.p_pv_kw == 0).all() and (bus[~bus.bus.isin([1, 18])].p_pv_kw > 0).all()
    assert 18 not in set(pd.read_parquet(out / "house.parquet").bus)
    model = PowerFlowModel(feeder)
    for _minute, rows in bus.groupby("minute"):
        rows = rows.set_index("bus").loc[feeder.bus]
        res = model.solve((rows.p_load_kw - rows.p_pv_kw).to_numpy(), rows.q_load_kvar.to_numpy())
        np.testing.assert_allclose(res.v_pu, rows.v_pu.to_numpy(), atol=1e-6)


def test_volt_var_inverters_follow_their_curve_on_the_voltage_of_the_step_before(
    tmp_path, router_endpoint
):
    """pv.inverter.mode = "volt_var" (Category A, no dead band; a 90-s open-loop response at
    60-s steps) on a sunny morning of Case 1: each bus's q_pv_kvar of minute k is one step of
    the lag from its q of k-1 toward the curve at its v_pu of k-1 (the grid's voltage of the
    step before); P is the PV model's (the kVA limit does not bind at 25 % of the rating);
    the recorded voltages are the power flow's of the net loads with q_pv subtracted."""
    from pvcosim.grid.feeders import ieee33
    from pvcosim.grid.powerflow import PowerFlowModel
    from pvcosim.weather.inverter import VOLT_VAR_POINTS, volt_var_q_frac
    from pvcosim.weather.pv import pv_power_kw

    scenario = variant(
        tmp_path / "vv.toml", CASE1, ("minutes = 1440", "minutes = 10\nstart_minute = 600")
    )
    out = run_ok(scenario, tmp_path / "o", router_endpoint, "--houses", "20", "--warmup", "10",
                 "--set", 'pv.inverter.mode="volt_var"', "--set", 'pv.inverter.category="A"',
                 "--set", "pv.inverter.volt_var_response_s=90.0", timeout=180)  # fmt: skip
    bus = pd.read_parquet(out / "bus.parquet")
    system = pd.read_parquet(out / "system.parquet").set_index("minute")
    feeder = ieee33()
    rated_kw = 0.7 * feeder.s_kva  # pv.penetration x each bus's apparent power; kVA ratio 1
    wide = {c: bus.pivot(index="minute", columns="bus", values=c).loc[:, feeder.bus]
            for c in ("v_pu", "q_pv_kvar", "p_pv_kw", "p_load_kw", "q_load_kvar")}  # fmt: skip
    v, q = wide["v_pu"].to_numpy(), wide["q_pv_kvar"].to_numpy()
    assert len(v) == 10 and np.abs(q).max() > 1.0  # the inverters acted (Cat A: ~2 kvar)
    alpha = 1.0 - 10.0 ** (-60.0 / 90.0)  # 90 % of a step in 90 s: tau = 90 s / ln 10
    target = volt_var_q_frac(v[:-1], *VOLT_VAR_POINTS["A"]) * rated_kw
    # (the first recorded minute's step before is the warm-up's, not recorded)
    np.testing.assert_allclose(q[1:], q[:-1] + alpha * (target - q[:-1]), rtol=0, atol=1e-9)
    ghi, t_out = system.ghi_w_m2.to_numpy(), system.t_out_c.to_numpy()
    p_model = pv_power_kw(ghi[:, None], t_out[:, None], rated_kw[None, :])
    np.testing.assert_allclose(wide["p_pv_kw"].to_numpy(), p_model, rtol=1e-12, atol=1e-12)
    model = PowerFlowModel(feeder)
    p_net = (wide["p_load_kw"] - wide["p_pv_kw"]).to_numpy()
    q_net = (wide["q_load_kvar"] - wide["q_pv_kvar"]).to_numpy()
    for i in range(len(v)):
        res = model.solve(p_net[i], q_net[i])
        np.testing.assert_allclose(res.v_pu, v[i], atol=1e-6)


def test_a_power_flow_that_does_not_converge_stops_the_run(tmp_path, router_endpoint):
    """No stale result after non-convergence (pandapower #705): the run stops, naming the grid,
    the minute and the worst mismatch. (The preflight solves the feeder with every house at
    houses.house_peak_kw, so a feeder or solver setting that cannot carry that is refused
    before minute 0: tests/broken_inputs.py. A reference peak of 0.1 kW, some 30 times below
    what a house draws, scales the houses far past the feeder's loadability at the first
    step.)"""
    scenario = variant(
        tmp_path / "tiny_peak.toml", CASE1, ("count = 100", "count = 100\nhouse_peak_kw = 0.1")
    )
    res = cli(
        "run",
        str(scenario),
        "--out",
        str(tmp_path / "o"),
        "--minutes",
        "30",
        "--houses",
        "10",
        "--router",
        router_endpoint,
        "--quiet",
        timeout=180,
    )
    assert res.returncode == 1
    assert "participant grid failed at step" in res.stderr, res.stderr
    assert "did not converge" in res.stderr and "mismatch" in res.stderr, res.stderr


def test_case3_load_support_needs_fewer_tap_operations_than_case2(tmp_path, router_endpoint):
    """Paper sec 4.2: HVAC and DHW cycled by the controller keep bus 6 in its band and spare the
    SVR (15 -> 4 taps over the paper's day). Here over the cloudy hours 11:00-18:00 of three
    seeds (one seed is not evidence; the full-day ensemble is docs/cases/comparison.md):
    never more taps with load support, fewer in all, at a modest cost in cycling and comfort."""
    res = cli("cases", "--out", tmp_path, "--cases", "case2,case3", "--seeds", "3",
              "--minutes", "420", "--warmup", "120", "--set", "run.start_minute=660",
              "--router", router_endpoint, "--no-figures", timeout=900)  # fmt: skip
    assert res.returncode == 0, res.stderr
    runs = json.loads((tmp_path / "summary.json").read_text())["runs"]
    by = {(r["case"], r["seed"]): r for r in runs}
    taps = {c: [by[c, s]["quantities"]["taps"] for s in (2019, 2020, 2021)]
            for c in ("case2", "case3")}  # fmt: skip
    assert all(t3 <= t2 for t2, t3 in zip(taps["case2"], taps["case3"], strict=True)), taps
    assert sum(taps["case3"]) < sum(taps["case2"]), taps
    for seed in (2019, 2020, 2021):
        q2, q3 = by["case2", seed]["quantities"], by["case3", seed]["quantities"]
        s2 = pd.read_parquet(tmp_path / by["case2", seed]["dir"] / "system.parquet")
        # the controller procured flexibility in Case 3 and none in Case 2
        assert q3["used_hvac_kw_min"] > 0 and q2["used_hvac_kw_min"] == q2["used_dhw_kw_min"] == 0
        assert (s2[[c for c in s2.columns if c.startswith("used_")]] == 0).all().all()
        # at a modest cost in cycling and comfort (paper: 44 -> 49 cycles, < 0.3 C both)
        assert q2["cycles_total"] <= q3["cycles_total"] <= 1.25 * q2["cycles_total"]
        assert q3["zone_excess_max_own_band_c"] < 0.3


def test_pvcosim_cases_runs_an_ensemble_and_resumes_it(tmp_path, router_endpoint):
    """`pvcosim cases --seeds 2 --jobs 2` on a short evening window: every case for every seed,
    two runs at once, summary.json with every run's metrics, comparison.md with median
    [min-max] cells beside the paper and the paper's effects counted over the seeds; a second
    call finds every run done and runs nothing (the full ensemble is docs/cases/comparison.md)."""
    # The second job's router port (the given one + 1) is taken, as a run in flight's direct
    # links may take it: that job's runs listen on another port, said so, and complete.
    host = router_endpoint.rpartition("/")[2].rsplit(":", 1)[0]
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as taken:
        while True:  # a free port whose next one is free too: take the next one
            port = free_port()
            try:
                taken.bind((host, port + 1))
                break
            except OSError:
                continue
        taken.listen()
        args = ["cases", "--out", str(tmp_path), "--houses", "12", "--minutes", "20",
                "--warmup", "30", "--seeds", "2", "--jobs", "2", "--set", "run.start_minute=1080",
                "--router", f"tcp/{host}:{port}"]  # fmt: skip
        res = cli(*args, timeout=900)
    assert res.returncode == 0, res.stderr + res.stdout[-3000:]
    assert f"{host}:{port + 1} is in use, this run's router listens on" in res.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seeds"] == [2019, 2020] and len(summary["runs"]) == 10
    for r in summary["runs"]:
        assert not Path(r["dir"]).is_absolute()  # the folder can move
        metrics = json.loads((tmp_path / r["dir"] / "metrics.json").read_text())
        assert r["metrics"] == metrics and metrics["minutes"] == 20
        assert r["quantities"]["against_band"] == 0
        plan = json.loads((tmp_path / r["dir"] / "plan.json").read_text())
        assert plan["scenario"]["run"]["seed"] == r["seed"]
        assert plan["scenario"]["run"]["start_minute"] == 1080
    text = (tmp_path / "comparison.md").read_text()
    # the study's command, free of where it ran (no --out, --router, --jobs)
    assert ("Made by `pvcosim cases --houses 12 --minutes 20 --warmup 30 --seeds 2 --set "
            "run.start_minute=1080`") in text and str(tmp_path) not in text  # fmt: skip
    assert "| quantity | case1 | case2 | case3 | case4 | case5 |" in text
    # 12 houses over 20 minutes: the paper's values (100 houses, a day) are not set beside them
    assert "SVR tap operations" in text and "(15)" not in text and "(0.3971)" not in text
    assert "The paper's values are not shown" in text and "12 houses over 20 minutes" in text
    taps2 = sorted(r["quantities"]["taps"] for r in summary["runs"] if r["case"] == "case2")
    if taps2[0] != taps2[1]:
        assert f"[{taps2[0]}-{taps2[1]}] |" in text
    assert "of 2 |" in text  # effects counted over the two seeds
    assert (tmp_path / "figures" / "fig11_taps_case2_case3.png").exists()
    assert (tmp_path / "figures" / "ensemble.png").exists()
    # and the generic side-by-side view (pvcosim compare) of the first seed's five cases
    cmp = (tmp_path / "compare" / "comparison.md").read_text()
    # short labels of runs of different scenarios: their run names, with the strategy
    for label in ("case1 none", "case2 none", "case3 priority", "case4 priority", "case5 priority"):
        assert f"| {label} |" in cmp, cmp
    assert (tmp_path / "compare" / "compare_voltage.png").exists()
    first = tmp_path / "runs" / "scenario" / "seed-2019"
    for case in ("case1", "case2", "case3", "case4", "case5"):
        assert (first / case / "figures" / "fig08_voltage.png").exists()
    again = cli(*args, "--no-figures", timeout=300)  # the tables again; the figures are drawn
    assert again.returncode == 0, again.stderr
    assert "10 runs (10 already done)" in again.stdout
    assert json.loads((tmp_path / "summary.json").read_text())["runs"] == summary["runs"]


def test_a_monitor_attached_mid_run_sees_minutes_and_changes_nothing(tmp_path, router_endpoint):
    """`pvcosim monitor` attaches to the router of a running co-simulation, prints a line per
    minute (voltages, tap, flexibility, slowest participant); monitors attaching, detaching
    mid-run and following a key expression leave the results unchanged."""
    outs = {}
    for name in ("alone", "watched"):
        out = tmp_path / name
        proc = launch(out, router_endpoint, "--houses", "20", "--minutes", "600")
        mon = houses = None
        if name == "watched":
            cred = str(monitor_credentials(out))
            mon = subprocess.Popen(
                [sys.executable, "-m", "pvcosim", "monitor", "--credentials", cred,
                 "--seconds", "60", "--every", "0.1"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
            leaver = subprocess.Popen(  # detaches mid-run, after 5 minutes
                [sys.executable, "-m", "pvcosim", "monitor", "--credentials", cred,
                 "--minutes", "5", "--every", "0.1"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
            houses = subprocess.Popen(  # a key expression: a line per house-state message
                [sys.executable, "-m", "pvcosim", "monitor", "--credentials", cred,
                 "--seconds", "60", "--every", "0.1", "pvcosim/case1/data/houses/*"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        if mon is not None:
            mon_out, mon_err = mon.communicate(timeout=90)
            assert mon.returncode == 0, mon_err
            lines = [ln for ln in mon_out.splitlines() if MINUTE_LINE.match(ln)]
            assert len(lines) > 10 and "slowest [ms]" in mon_out, mon_out
            assert all(len(ln) <= 80 for ln in mon_out.splitlines()), mon_out
            # the last line has every column: voltages, the flexibility and the slowest one
            assert re.search(r"\d\.\d{4} +\d+/\d+ +\d+/\d+ +\S+ +\d+\.\d\d$", lines[-1])
            assert "stopped: completed" in mon_out
            l_out, l_err = leaver.communicate(timeout=90)
            assert leaver.returncode == 0, l_err
            assert len([ln for ln in l_out.splitlines() if MINUTE_LINE.match(ln)]) == 5, l_out
            assert "stopped" not in l_out  # it left while the run went on
            h_out, h_err = houses.communicate(timeout=90)
            assert houses.returncode == 0, h_err
            h_lines = [ln for ln in h_out.splitlines() if ln.startswith("houses/")]
            assert len(h_lines) > 10 and "t_zone_c n=20 " in h_out
            assert all(len(ln) <= 80 for ln in h_out.splitlines())
        outs[name] = out
    for table in ("bus", "house", "system"):
        assert_frame_equal(
            pd.read_parquet(outs["alone"] / f"{table}.parquet"),
            pd.read_parquet(outs["watched"] / f"{table}.parquet"),
            check_exact=True,
        )


def test_a_feeder_file_with_a_thousand_buses_runs_end_to_end(tmp_path, router_endpoint):
    """deploy/scenarios/community10000.toml's feeder file (1,000 buses), shortened."""
    scenario = ROOT / "deploy" / "scenarios" / "community10000.toml"
    out = tmp_path / "big"
    run_ok(scenario, out, router_endpoint, "--houses", "300", "--minutes", "5", "--pools", "2",
           "--warmup", "10")  # fmt: skip
    bus = pd.read_parquet(out / "bus.parquet")
    assert bus.bus.nunique() == 1000 and len(bus) == 5000
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["n_houses"] == 300 and metrics["monitored_bus"] == 1000


@pytest.mark.parametrize("case", ["case3", "case1"])
def test_how_far_minutes_are_released_ahead_changes_no_result(tmp_path, router_endpoint, case):
    """schedule.lookahead_min and schedule.block_min set only how the orchestrator releases
    minutes, how often the simulators report and how many minutes a batching simulator sends
    at once: the data dependencies (commands of k applied at k+1) order the steps, so strict
    lockstep in blocks of one minute (nothing batched), a release 3 minutes ahead in blocks of
    7 (40 minutes: the last block cut short) and the default give identical tables. Case 3:
    commands and setpoints active, so a step taken on the wrong minute's commands would show
    (the PV batches); Case 1: every simulator batches, the chain pools -> grid -> controller a
    pipeline."""
    scenario_file = ROOT / "deploy" / "scenarios" / f"{case}.toml"
    tables = {}
    for ahead, block in ((0, 1), (3, 7), (1, 10)):
        scenario = variant(
            tmp_path / f"ahead{ahead}.toml",
            scenario_file,
            ("[run]", f"[schedule]\nlookahead_min = {ahead}\nblock_min = {block}\n\n[run]"),
            ("minutes = 1440", "minutes = 1440\nstart_minute = 1080"),  # evening: support on
        )
        out = tmp_path / f"ahead{ahead}"
        # a warm-up of an hour, not the default day: the recorded minutes start from its
        # state, so a step of it taken on the wrong inputs would show in them too
        run_ok(scenario, out, router_endpoint, "--houses", "30", "--pools", "2", "--minutes", "40",
               "--warmup", "60", timeout=180)  # fmt: skip
        tables[ahead] = {
            t: pd.read_parquet(out / f"{t}.parquet") for t in ("bus", "house", "system")
        }
    used = tables[0]["system"][["used_hvac_up_kw", "used_hvac_down_kw"]].to_numpy()
    if case == "case3":
        assert used.sum() > 0, "the controller never acted: the comparison would prove little"
    for t in ("bus", "house", "system"):
        assert_frame_equal(tables[0][t], tables[3][t], check_exact=True)
        assert_frame_equal(tables[0][t], tables[1][t], check_exact=True)


def test_a_warm_up_equals_the_same_minutes_of_an_earlier_start(tmp_path, router_endpoint):
    """run.warmup_min steps the whole scenario (houses, SVR, controller) before start_minute
    and records nothing of it: a run warmed up for 40 minutes before 12:40 records exactly
    what a cold run started at 12:00 records from 12:40 on (Case 3: SVR and commands act)."""
    case3 = ROOT / "deploy" / "scenarios" / "case3.toml"
    warm = variant(
        tmp_path / "warm.toml",
        case3,
        ("minutes = 1440", "minutes = 20\nstart_minute = 760\nwarmup_min = 40"),
    )
    cold = variant(
        tmp_path / "cold.toml",
        case3,
        ("minutes = 1440", "minutes = 60\nstart_minute = 720\nwarmup_min = 0"),
    )
    # fmt: skip
    a = run_ok(warm, tmp_path / "warm", router_endpoint, "--houses", "20", "--pools", "2")
    b = run_ok(cold, tmp_path / "cold", router_endpoint, "--houses", "20")
    for t in ("bus", "house", "system"):
        wt = pd.read_parquet(a / f"{t}.parquet")
        ct = pd.read_parquet(b / f"{t}.parquet")
        assert wt.minute.min() == 760 and wt.minute.max() == 779
        ct = ct[ct.minute >= 760].reset_index(drop=True)
        assert_frame_equal(wt, ct, check_exact=True)
    m = json.loads((a / "metrics.json").read_text())
    assert m["minutes"] == 20
    sys_w = pd.read_parquet(a / "system.parquet")
    assert sys_w.used_hvac_up_kw.sum() + sys_w.used_hvac_down_kw.sum() > 0  # control acted


def test_a_warm_up_before_midnight_starts_from_a_cycling_community(tmp_path, router_endpoint):
    """Cold (no pre-warm-up, no warm-up), every unit starts off inside its band; pre-warmed by
    the pools alone, or warmed up over the end of the (repeated) day, minute 0 already has units
    running."""
    runs = {}
    for name, extra in (
        ("cold", ["--warmup", "0", "--set", "houses.prewarm_days=0"]),
        ("prewarm", ["--warmup", "0"]),
        ("both", ["--warmup", "180"]),
    ):
        out = run_ok(CASE1, tmp_path / name, router_endpoint, "--houses", "40",
                     "--minutes", "30", *extra)  # fmt: skip
        runs[name] = pd.read_parquet(out / "house.parquet")
    on0 = {w: int(h[h.minute == 0].hvac_on.sum()) for w, h in runs.items()}
    assert on0["cold"] == 0 < on0["prewarm"] and on0["both"] > 0, on0
    # the houses' states at minute 0 differ (warm starts, not the cold one relabelled)
    t0 = {w: h[h.minute == 0].t_zone_c.to_numpy() for w, h in runs.items()}
    assert not np.allclose(t0["cold"], t0["prewarm"])
    assert not np.allclose(t0["prewarm"], t0["both"])


def test_pvcosim_sensitivity_varies_one_choice_and_reuses_the_defaults(
    tmp_path, router_endpoint, monkeypatch
):
    """`pvcosim sensitivity --only 'comfort guard'`: the five default cases plus the guard's
    alternative for the controlled cases only (3-5); Cases 1-2 of that row are the defaults'
    own runs, so the tap effect (Case 3 against Case 2) uses the default Case 2. Every run is
    scaled to the defaults' loading (--peak-share 0.75). Cases 3 and 4 of every row run a
    strategy of the user's (a file in a folder outside the repository, found through
    --pythonpath, no PYTHONPATH), Case 5 the paper's controller with its reset."""
    from user_strategy import STRATEGY

    monkeypatch.delenv("PYTHONPATH", raising=False)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "volt_prop.py").write_text(STRATEGY)
    args = ["sensitivity", "--out", str(tmp_path), "--houses", "12", "--minutes", "30",
            "--set", "run.start_minute=1080", "--set", "run.warmup_min=30",
            "--only", "comfort guard", "--jobs", "2", "--router", router_endpoint,
            "--strategies", "vp=volt_prop:VoltProp", "--pythonpath", str(mine)]  # fmt: skip
    res = cli(*args, timeout=900)
    assert res.returncode == 0, res.stderr + res.stdout[-3000:]
    data = json.loads((tmp_path / "sensitivity.json").read_text())
    assert [(r["choice"], r["value"]) for r in data["rows"]] == [
        ("defaults", ""),
        ("comfort guard", "on (0 C)"),
    ]
    assert data["strategy"] == {"label": "vp", "strategy": "volt_prop:VoltProp", "options": {}}
    row = tmp_path / "comfort_guard-on__0_c" / "runs" / "scenario" / "seed-2019"
    assert sorted(p.name for p in row.iterdir()) == ["case3-vp", "case4-vp", "case5"]
    guard_on = json.loads((row / "case4-vp" / "plan.json").read_text())["scenario"]
    assert guard_on["controller"]["comfort_guard_c"] == 0.0
    assert guard_on["controller"]["strategy"] == "volt_prop:VoltProp"
    assert (
        "Cases 3 and 4 run the strategy `volt_prop:VoltProp`"
        in (tmp_path / "sensitivity.md").read_text()
    )
    # 30 minutes are not a day: the loading is not calibrated (the scenario's scaling, said so);
    # a whole day's is (tests/test_loading.py)
    defaults = tmp_path / "defaults" / "runs" / "scenario" / "seed-2019"
    kw = {d: json.loads((d / "plan.json").read_text())["scenario"]["houses"]["house_peak_kw"]
          for d in [*defaults.iterdir(), *row.iterdir()]}  # fmt: skip
    assert set(kw.values()) == {DEFAULTS["houses"]["house_peak_kw"]}, kw
    assert "record less than a day: the loading is not calibrated" in res.stdout
    assert data["rows"][1]["loading"]["recalibrated"] == 0
    text = (tmp_path / "sensitivity.md").read_text()
    assert "| comfort guard | on (0 C) |" in text and "| defaults | (defaults) |" in text
    assert "## What every row recalibrated" in text
    assert "runs failed" not in text
    bad = cli("sensitivity", "--out", str(tmp_path / "x"), "--only", "colour", timeout=60)
    assert bad.returncode == 2 and "unknown choice 'colour'" in bad.stderr


def _against_band_from_tables(out: Path) -> dict[str, int]:
    """Switchings against the band counted from house.parquet alone (independent of the
    recorder's metric): on at or below the lower bound of a cooling band (or at or above the
    upper bound of a water heater's), or off at or past the other bound, judged on the previous
    minute's temperature (what the decision saw) and this minute's setpoint."""
    scenario = json.loads((out / "manifest.json").read_text())["scenario"]["houses"]
    h = pd.read_parquet(out / "house.parquet").sort_values(["house", "minute"])
    counts = {}
    for kind, temp, on, sp, half, heats in (
        ("hvac", "t_zone_c", "hvac_on", h.hvac_setpoint_c, scenario["deadband_c"] / 2, False),
        ("dhw", "t_tank_c", "dhw_on", scenario["dhw_setpoint_c"], scenario["dhw_deadband_c"] / 2,
         True),
    ):  # fmt: skip
        g = h.groupby("house")
        t_prev, on_prev = g[temp].shift(1), g[on].shift(1)
        seen = t_prev.notna()
        switched_on = seen & h[on] & (on_prev == False)  # noqa: E712 - pandas object column
        switched_off = seen & ~h[on] & (on_prev == True)  # noqa: E712
        low, high = t_prev <= sp - half, t_prev >= sp + half
        bad = (switched_on & high) | (switched_off & low) if heats else \
            (switched_on & low) | (switched_off & high)  # fmt: skip
        counts[kind] = int(bad.sum())
    return counts


def _paper_order_from_tables(system: pd.DataFrame) -> dict[str, int]:
    """The paper's order (sec 3, sec 4.2) checked minute by minute from system.parquet.

    ``dhw_before_hvac``: minutes in which a water heater was procured in a direction while
    HVAC flexibility of that direction was left unused (available > procured). ``taps``: tap
    moves; ``taps_with_flexibility_left``: of them, those after a minute whose report was not
    "exhausted" in the direction the voltage needed (a raised tap needed ramp-down, -1);
    ``exhausted_with_flexibility_left``: reports of "exhausted" whose minute left flexibility
    of that direction unprocured (HVAC or DHW); ``backstop``: moves the backstop made.
    """
    s = system.set_index("minute").sort_index()
    out = {"dhw_before_hvac": 0, "exhausted_with_flexibility_left": 0}
    for side in ("up", "down"):
        left_hvac = s[f"flex_hvac_{side}_kw"] - s[f"used_hvac_{side}_kw"] > 1e-9
        out["dhw_before_hvac"] += int((left_hvac & (s[f"used_dhw_{side}_kw"] > 0)).sum())
        left = left_hvac | (s[f"flex_dhw_{side}_kw"] - s[f"used_dhw_{side}_kw"] > 1e-9)
        report = 1 if side == "up" else -1
        out["exhausted_with_flexibility_left"] += int((left & (s.flex_exhausted == report)).sum())
    if s.tap.notna().any():
        moved = [int(k) for k in s.index[s.tap_moves > 0] if k - 1 in s.index]
        delta = {k: s.tap[k] - s.tap[k - 1] for k in moved}
        out["taps"] = len(moved)
        out["taps_with_flexibility_left"] = sum(
            s.flex_exhausted[k - 1] != -np.sign(d) for k, d in delta.items()
        )
        out["backstop"] = int(s.tap_backstop.sum())
    return out


@pytest.mark.parametrize("case", ["case3", "case4", "case5"])
def test_no_unit_is_switched_against_its_band_over_a_full_day(tmp_path, router_endpoint, case):
    """The review found 2,262 HVAC and 1,302 DHW switchings against the units' own bands in the
    full-day Case 4 (the controller's commands won over the thermostats). Over full days of the
    three controlled cases, from the tables and from the metric: none.

    The same days keep the paper's order (sec 3, 4.2): no water heater is procured while HVAC
    flexibility of that direction is left; every "exhausted" report leaves none of it; and in
    Case 3 no tap move follows a minute in which the controller reported flexibility left in
    the direction the voltage needed (the regulator lets the load go first), none by the
    backstop."""
    scenario = ROOT / "deploy" / "scenarios" / f"{case}.toml"
    out = run_ok(scenario, tmp_path / case, router_endpoint, "--warmup", "120", timeout=600)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["minutes"] == 1440
    system = pd.read_parquet(out / "system.parquet")
    assert (system.used_hvac_up_kw + system.used_hvac_down_kw).sum() > 0  # the control acted
    assert _against_band_from_tables(out) == {"hvac": 0, "dhw": 0}
    assert metrics["hvac_switches_against_band"] == metrics["dhw_switches_against_band"] == 0
    order = _paper_order_from_tables(system)
    assert order["dhw_before_hvac"] == order["exhausted_with_flexibility_left"] == 0, order
    if case == "case4":  # the day's evening exhausts the HVAC group: water heaters follow
        assert (system.used_dhw_up_kw + system.used_dhw_down_kw).sum() > 0, order
    if case == "case3":
        assert order["taps"] > 0 and order["taps_with_flexibility_left"] == 0, order
        assert order["backstop"] == 0, order


@pytest.fixture
def small_disk(tmp_path):
    """A 16 MB tmpfs (root only), unmounted at the end."""
    disk = tmp_path / "disk"
    disk.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(disk)], check=True)
    yield disk
    subprocess.run(["umount", "-l", str(disk)], check=False)


def fill(disk: Path) -> None:
    """Fill ``disk`` with ``disk/filler`` as another program would (unbuffered: nothing is left
    to flush at the close, which raised ENOSPC in one fresh-clone CI when the last write had
    filled a buffer)."""
    with open(disk / "filler", "wb", buffering=0) as f:
        try:
            while True:
                f.write(b"\0" * 65536)
        except OSError:
            pass


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root (CI runs as root)")
def test_a_disk_full_before_any_service_starts_leaves_a_manifest_saying_why(
    small_disk, router_endpoint, cleanup
):
    """The disk fills between the launcher's first manifest and the start of the services
    (the launcher held by SIGSTOP while something else fills it): the recorder updates that
    manifest in the room it keeps, the run stops naming the full disk, and `recover` and
    `report` recognise the folder and say why it stopped."""
    disk = small_disk
    procs, _pids = cleanup
    out = disk / "run"
    proc = launch(out, router_endpoint, "--houses", "5", "--minutes", "60", "--warmup", "0",
                  "--set", "houses.prewarm_days=0")  # fmt: skip
    procs.append(proc)
    manifest = out / "manifest.json"
    deadline = time.monotonic() + 60
    while not manifest.exists():
        assert time.monotonic() < deadline and proc.poll() is None, "no first manifest"
        time.sleep(0.001)
    proc.send_signal(signal.SIGSTOP)
    try:
        assert children_of(proc.pid) == [], "a service started before the disk was full"
        assert json.loads(manifest.read_text())["status"] == "starting"
        fill(disk)
    finally:
        proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "No space left on device" in err and "Traceback" not in err, err
    m = json.loads(manifest.read_text())
    assert m["status"] == "aborted", m
    assert "No space left on device" in m["abort_reason"], m
    (disk / "filler").unlink()
    rec = cli("recover", out, timeout=60)
    assert rec.returncode == 0, rec.stderr
    rep = cli("report", out, timeout=120)
    assert "not the results folder" not in rep.stderr, rep.stderr
    assert "Traceback" not in rep.stderr, rep.stderr
    if any((out / "bus.parquet").glob("day-*.parquet")):
        assert rep.returncode == 0, rep.stderr
    else:  # nothing recorded: report says so, and why
        assert rep.returncode == 2 and "the run recorded nothing" in rep.stderr, rep.stderr
        assert "No space left on device" in rep.stderr, rep.stderr


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root (CI runs as root)")
def test_a_full_disk_stops_the_run_and_keeps_every_whole_minute(
    small_disk, router_endpoint, cleanup
):
    """The results folder on a 16 MB file system, enough for the run (the launcher checks that
    before minute 0), which something else then fills mid-run: the recorder cannot write, the
    run stops with that error, the manifest says "aborted" and why, and once there is room
    `pvcosim recover` merges every whole minute (no torn batch)."""
    disk = small_disk
    procs, _pids = cleanup
    out = disk / "run"
    proc = launch(out, router_endpoint, "--houses", "20", "--minutes", "900", "--warmup",
                  "0", "--set", "houses.prewarm_days=0")  # fmt: skip
    procs.append(proc)
    watcher = Watcher(out)
    try:
        wait_for(lambda: watcher.recorded() >= 20, 60, "the recorder to write minute 20")
    finally:
        watcher.close()
    fill(disk)  # another program fills the disk
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "recorder" in err and "No space left on device" in err, err
    assert "Traceback" not in err, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted", manifest["status"]
    assert "No space left on device" in str(manifest.get("abort_reason")), manifest
    # The user makes room; the folder is then settled.
    (disk / "filler").unlink()
    if (out / "parts").exists():
        rec = cli("recover", out, timeout=60)
        assert rec.returncode == 0, rec.stderr
    tables = {t: pd.read_parquet(out / f"{t}.parquet") for t in ("bus", "house", "system")}
    minutes = tables["system"].minute.tolist()
    assert minutes == list(range(minutes[0], minutes[0] + len(minutes))) and len(minutes) > 10
    assert len(tables["house"]) == 20 * len(minutes) and len(tables["bus"]) == 33 * len(minutes)
    assert not (out / "parts").exists()
    assert json.loads((out / "manifest.json").read_text())["status"] == "aborted"
