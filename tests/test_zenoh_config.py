"""The Zenoh configuration helper: loopback only, no scouting, no shared memory."""

import json
from pathlib import Path

import zenoh

from pvcosim.bus.config import zenoh_config

ROOT = Path(__file__).resolve().parents[1]
KEYS = (
    "mode",
    "listen/endpoints",
    "connect/endpoints",
    "scouting/multicast/enabled",
    "scouting/gossip/enabled",
    "transport/shared_memory/enabled",
)


def values(conf: zenoh.Config) -> dict:
    return {k: json.loads(conf.get_json(k)) for k in KEYS}


def test_helper_matches_the_shipped_json5_files():
    router = zenoh_config("router", listen=["tcp/127.0.0.1:7447"])
    client = zenoh_config("client", connect=["tcp/127.0.0.1:7447"])
    assert values(router) == values(zenoh.Config.from_file(str(ROOT / "deploy/zenoh/router.json5")))
    assert values(client) == values(zenoh.Config.from_file(str(ROOT / "deploy/zenoh/client.json5")))
    v = values(client)
    assert v["scouting/multicast/enabled"] is False and v["scouting/gossip/enabled"] is False
    assert v["transport/shared_memory/enabled"] is False


def test_a_session_opens_on_loopback_and_talks(router_endpoint):
    import queue

    got: queue.Queue = queue.Queue()
    with zenoh.open(zenoh_config("router", listen=[router_endpoint])) as r:
        with zenoh.open(zenoh_config("client", connect=[router_endpoint])) as c:
            sub = r.declare_subscriber("pvcosim/test/**", lambda s: got.put(s.payload.to_bytes()))
            # handshake instead of sleeping: retry the put until the subscription has propagated
            for _ in range(100):
                c.put("pvcosim/test/x", b"hello")
                try:
                    assert got.get(timeout=0.05) == b"hello"
                    break
                except queue.Empty:
                    continue
            else:
                raise AssertionError("no sample through the loopback router")
            sub.undeclare()


def test_services_start_with_the_one_thread_runtime(tmp_path, monkeypatch):
    """The launcher starts a service with SERVICE_ZENOH_RUNTIME; an environment's own
    ZENOH_RUNTIME is kept (docs/performance.md, "Zenoh's runtime handed over")."""
    import sys

    from pvcosim.launch.processes import SERVICE_ZENOH_RUNTIME, start_process

    show = [sys.executable, "-c", "import os; print(os.environ.get('ZENOH_RUNTIME'))"]
    for preset, expected in ((None, SERVICE_ZENOH_RUNTIME), ("()", "()")):
        if preset is None:
            monkeypatch.delenv("ZENOH_RUNTIME", raising=False)
        else:
            monkeypatch.setenv("ZENOH_RUNTIME", preset)
        log = tmp_path / f"{preset}.log"
        child = start_process("probe", "probe", show, log)
        assert child.proc.wait(timeout=30) == 0
        assert log.read_text().strip() == expected
    # and the runtime parses: a session opens with it
    monkeypatch.setenv("ZENOH_RUNTIME", SERVICE_ZENOH_RUNTIME)
    probe = [sys.executable, "-c", "import zenoh, json; c = zenoh.Config(); "
             "c.insert_json5('mode', json.dumps('peer')); "
             "c.insert_json5('scouting/multicast/enabled', 'false'); "
             "zenoh.open(c).close(); print('open')"]  # fmt: skip
    child = start_process("probe", "probe", probe, tmp_path / "open.log")
    assert child.proc.wait(timeout=30) == 0, (tmp_path / "open.log").read_text()
