"""A run's bus is closed to strangers: tried as an adversary would, on loopback.

The adversary (tests/adversary.py, its own process) attacks a running ``pvcosim run`` under
three identities: none (no credentials, no certificate, or a certificate of its name from
another CA), the run's read-only monitor,
and a participant of the run (the PV service's own credentials, as a compromised service
would hold them). It forges what the review forged (a stop, commands, weather, house powers,
a stranger's grid message, garbage, an error report, liveliness tokens). The run must end
"completed" with tables identical to an unattacked run, and say what the router refused.
The same attack across hosts, over TLS, is in tests/test_netns.py.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zenoh
from test_e2e import assert_same_tables, children_of, launch, monitor_credentials, run_ok, wait_for

from pvcosim.bus import schema, security
from pvcosim.bus.codec import decode, encode

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"
ADVERSARY = Path(__file__).with_name("adversary.py")
SHORT = ("--houses", "20", "--minutes", "1440", "--warmup", "0", "--set", "houses.prewarm_days=0")


def credentials_of(launcher_pid: int, name: str) -> Path:
    """The credentials file a service of the launcher got (from its command line)."""
    for pid in children_of(launcher_pid):
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")
        if "--name" in argv and argv[argv.index("--name") + 1] == name:
            return Path(argv[argv.index("--credentials") + 1])
    raise AssertionError(f"no service {name} under pid {launcher_pid}")


def adversary(router: str, run: str, cred: Path | None = None, *extra: str) -> subprocess.Popen:
    args = [sys.executable, str(ADVERSARY), router, run] + ([str(cred)] if cred else [])
    args += [*extra, "--stay-until", "800"]  # past the minutes LOST loses
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


#: Messages the attacked run loses (tests/test_resend.py), so that its consumers ask for them
#: while the adversaries' forged answers are there: late enough in the day that four
#: adversaries started after the run have declared theirs on a loaded machine (at 200 one
#: came at minute 230 once).
LOST = "houses/pool-1@600,grid/grid@630,weather/orchestrator@650"


def test_strangers_cannot_read_or_change_a_run(tmp_path, router_endpoint, monkeypatch):
    reference = run_ok(CASE1, tmp_path / "reference", router_endpoint, *SHORT)
    out = tmp_path / "attacked"
    monkeypatch.setenv("PVCOSIM_DROP", LOST)
    proc = launch(out, router_endpoint, *SHORT)
    try:
        mon_cred = monitor_credentials(out)
        assert mon_cred.stat().st_mode & 0o777 == 0o600
        # The secrets: every identity's private key (certificates prove the identities).
        mon_key = Path(security.read_identity(mon_cred).tls["key"]).read_text()
        wait_for(lambda: len(children_of(proc.pid)) >= 7, 30, "the router and 6 services")
        pv_cred = credentials_of(proc.pid, "pv")
        # Nothing secret on a command line: only the path of a 0600 file.
        pv_ident = security.read_identity(pv_cred)
        assert pv_ident.by_certificate and pv_ident.mode == "peer", pv_ident
        pv_key = Path(pv_ident.tls["key"]).read_text()
        assert Path(pv_ident.tls["key"]).stat().st_mode & 0o777 == 0o600
        for pid in children_of(proc.pid):
            cmdline = Path(f"/proc/{pid}/cmdline").read_text()
            assert pv_key not in cmdline and "BEGIN PRIVATE KEY" not in cmdline
        attacks = {
            "stranger": adversary(router_endpoint, "case1"),
            "monitor": adversary(router_endpoint, "case1", mon_cred),
            "pv": adversary(router_endpoint, "case1", pv_cred),
            # PV's own process gone bad: its forgeries go over direct links to the services,
            # which refuse them by the same access control as the router (not counted).
            "pv-peer": adversary(router_endpoint, "case1", pv_cred, "--peer"),
        }
        seen = {}
        for who, a in attacks.items():
            stdout, stderr = a.communicate(timeout=120)
            assert a.returncode == 0, stderr
            seen[who] = json.loads(stdout)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err

    for who, s in seen.items():
        assert s["anonymous"].startswith("refused"), (who, s)
    assert seen["pv-peer"]["peer_links"] >= 1, seen["pv-peer"]  # it did link up directly
    assert seen["pv-peer"]["minute"] < 1400 and seen["pv-peer"]["forged"], seen["pv-peer"]
    assert set(seen["pv-peer"]["received"]) == {"data/weather"}, seen["pv-peer"]
    for who in ("monitor", "pv"):
        assert seen[who]["wrong_key"].startswith("refused"), seen[who]
        assert seen[who]["no_certificate"].startswith("refused"), seen[who]
        assert seen[who]["minute"] < 1400, "the attack came too late to prove anything"
        assert seen[who]["still_connected"], "the router had gone: its refusals prove nothing"
    # The monitor reads the whole run, as the readers' copy alone (pvcosim.bus.mirror); the
    # PV identity only what PV consumes.
    assert seen["monitor"]["received"].get("mirror/data/houses", 0) >= 1
    assert seen["monitor"]["received"].get("mirror/ctl/status", 0) >= 1
    assert all(t.startswith("mirror/") for t in seen["monitor"]["received"]), seen["monitor"]
    assert set(seen["pv"]["received"]) == {"data/weather"}
    # Nobody asked a forged answer, nobody answered what it may not read, and PV's identity
    # got the weather it consumes when it asked (the asking works; it is the rights that
    # stop the rest).
    for who in ("monitor", "pv", "pv-peer"):
        assert seen[who]["answering_from"] < 600, "declared after the losses: proves nothing"
        assert seen[who]["asked"] == {}, (who, seen[who])
        assert seen[who]["pulled"]["data/houses/pool-1"] == 0, (who, seen[who])
        assert seen[who]["pulled"]["data/grid/grid"] == 0, (who, seen[who])
    assert seen["pv"]["pulled"]["data/weather/orchestrator"] == 1, seen["pv"]
    assert seen["monitor"]["pulled"]["data/weather/orchestrator"] == 0, seen["monitor"]
    logs = "\n".join(f.read_text() for f in (out / "logs").glob("*.log"))
    for lost in LOST.split(","):
        data, step = lost.split("@")
        assert f"for {data} of step {step}: asked" in logs, lost

    # Nothing forged reached a service: same tables as the unattacked run, completed.
    assert_same_tables(reference, out)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed"
    assert "fakehost" not in json.dumps(manifest["services"])
    # The run says what was refused, by whom.
    refused = manifest["bus_refused"]
    assert "the router refused" in err
    for who in ("monitor", "pv"):
        for key in ("ctl/stop", "data/commands/controller", "data/weather/orchestrator",
                    "data/houses/pool-1", "data/grid/evil", "ctl/report/grid"):  # fmt: skip
            assert any(r.startswith(f"put on pvcosim/case1/{key} by {who}") for r in refused), (
                who, key, refused)  # fmt: skip
        assert any(f"liveliness token on pvcosim/case1/alive/pool-1/fakehost/4242 by {who}" in r
                   for r in refused), refused  # fmt: skip
    assert any("without credentials" in r for r in refused), refused
    assert any("not of this run" in r for r in refused), refused
    # The run's keys are gone with the run, and no private key is in what stays.
    assert not (out / "monitor.json").exists()
    assert not pv_cred.exists() and not Path(pv_ident.tls["key"]).exists()
    for f in [out / "manifest.json", out / "plan.json", *(out / "logs").glob("*.log")]:
        text = f.read_text(errors="replace")
        assert pv_key not in text and mon_key not in text, f


def owner_session(proc, name: str):
    """A Zenoh session under the credentials of the run's participant ``name``."""
    wait_for(lambda: len(children_of(proc.pid)) >= 7, 30, "the router and 6 services")
    ident = security.read_identity(credentials_of(proc.pid, name))
    return zenoh.open(security.client_config(ident, connect_timeout_s=10))


def weather_minute(session, run: str, at_least: int) -> int:
    """The newest minute of the weather (what a pool's identity may read), once >= at_least."""
    seen = []
    sub = session.declare_subscriber(
        f"pvcosim/{run}/data/weather/*", lambda s: seen.append(decode(s.payload.to_bytes()))
    )
    wait_for(lambda: seen and seen[-1]["step"] >= at_least, 60, f"minute {at_least}")
    sub.undeclare()
    return seen[-1]["step"]


@pytest.mark.parametrize("fault", ["garbage", "nan", "different duplicate"])
def test_a_faulty_owner_stops_the_run_naming_key_sender_and_problem(
    tmp_path, router_endpoint, fault
):
    """What the access control lets through (the owner of a key) is still checked: garbage,
    a NaN power or a second, different message for a minute stop the run with an error that
    names the key, the sender and the problem; no bystander dies of a KeyError.

    The run is paced (a minute in 0.25 s, one step released at a time): the forged message
    for the step after the newest weather the test saw then reaches the grid before that step
    is used; unpaced, a day of 20 houses can run past it between the test's read and its put
    (the grid was at step 50 when one for step 41 came: "already used")."""
    out = tmp_path / "run"
    proc = launch(out, router_endpoint, *SHORT, "--realtime", "240")
    try:
        with owner_session(proc, "pool-1") as s:
            m = weather_minute(s, "case1", 5)
            key = "pvcosim/case1/data/houses/pool-1"
            plan = json.loads((out / "plan.json").read_text())
            pool = next(p for p in plan["participants"] if p["name"] == "pool-1")
            ids = np.asarray(pool["houses"])
            msg = {"run": "case1", "step": m + 1, "sender": "pool-1", "house": ids,
                   "bus": np.asarray(plan["house_bus"])[ids - 1]}  # fmt: skip
            # a message of a later step, as the real pool-1 sends it: without the constant
            # fields of its first (interfaces.CONSTANT_FIELDS)
            for name, f in schema.HOUSES.items():
                if name not in msg and not f.constant:
                    dtype = {"float": float, "int": np.int64, "bool": bool}[f.kind]
                    msg[name] = np.ones(len(ids), dtype)
            if fault == "garbage":
                s.put(key, os.urandom(64))
            elif fault == "nan":
                msg["p_kw"] = np.full(len(ids), np.nan)
                s.put(key, encode(msg))
            else:  # valid, but not what the real pool-1 sends for that minute
                s.put(key, encode(msg))
            _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 1, err
    assert f"refused {key} (sender pool-1)" in err, err
    needles = {
        "garbage": ["not a pvcosim message"],
        "nan": ["p_kw holds 20 value(s) that are not finite"],
        # before or after the real one: a second message, unless the minute was already used
        "different duplicate": ["a second, different message", "already used"],
    }[fault]
    assert any(n in err for n in needles), err
    assert "KeyError" not in err and "left the run" not in err, err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "aborted" and "refused" in manifest["abort_reason"]
