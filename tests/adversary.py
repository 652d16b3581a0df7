"""An adversary on a run's router, as its own process (tests/test_security.py, test_netns.py).

``python adversary.py ROUTER RUN_ID [CREDENTIALS] [--plain ENDPOINT] [--peer] [--stay-until M]``
tries, and prints as one JSON object what happened (``--peer``: as a Zenoh peer under CREDENTIALS'
certificate, without access control of its own, so that its forgeries go over direct links
to the run's services, as a participant's own process gone bad would send them;
``peer_links`` counts those links):

- with CREDENTIALS (any identity of the run): to read everything of the run for a while, then,
  once it learnt the run's minute m from what it could read, to forge what the review forged:
  ``ctl/stop`` (completed), the controller's commands for m+3..m+8 (all units on, 18 C), the
  weather of m+3..m+8 (no sun), pool-1's houses for m+3..m+8 (powers x10, from a message it
  read or made up), a grid message from an unknown sender ``data/grid/evil``, 64 random bytes
  on ``data/houses/pool-1``, an error report in the grid's name, and liveliness tokens in
  pool-1's name and of a stranger; ``received`` counts what it read before it forged, by topic;
  to answer, in pool-1's, the orchestrator's, the controller's and the grid's names, a
  consumer that asks for a message it missed (``asked`` counts the queries that reached it)
  and to ask for house powers, grid voltages and the weather (``pulled`` counts the answers);
- while that session still holds (the router is there to refuse them): ``anonymous``, a session
  without credentials (on ROUTER, and on ``--plain``, e.g. the TLS router's port spoken to in
  plain TCP), ``wrong_password`` (as ``monitor``), ``no_certificate`` (TLS without one) and,
  for an identity proved by its certificate (``pvcosim run``), ``wrong_key`` (a certificate
  of its name from another CA) instead of the password; a stranger without CREDENTIALS tries
  only those.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import zenoh

from pvcosim.bus import topics
from pvcosim.bus.codec import decode, encode
from pvcosim.bus.config import zenoh_config
from pvcosim.bus.security import Identity, client_config, peer_config, read_identity


def try_open(conf: zenoh.Config) -> str:
    try:
        s = zenoh.open(conf)
    except zenoh.ZError as exc:
        return f"refused: {str(exc)[:80]}"
    s.close()
    return "opened"


def attempts(out: dict, router: str, run: str, ident: Identity | None, plain: str | None) -> None:
    """Sessions the router must refuse: none, plain TCP to a TLS port, a wrong password (or a
    certificate of another CA), the CA without a certificate of its own. All at once: each
    may take its 2 s connect timeout."""
    tries = {"anonymous": zenoh_config("client", connect=[router], connect_timeout_s=2)}
    if plain:
        tries["anonymous_plain"] = zenoh_config("client", connect=[plain], connect_timeout_s=2)
    if ident is not None and ident.by_certificate:
        # The identity's name and the run's CA, but a key of its own making: a certificate of
        # the same common name signed by another CA.
        from pvcosim.launch import certs

        folder = tempfile.mkdtemp(prefix="adversary-")
        ca_key, ca = certs.make_ca(days=1)
        key, cert = certs.make_cert(ca_key, ca, ident.user, ["127.0.0.1", "localhost"], days=1)
        Path(folder, "cert.pem").write_text(certs.pem_cert(cert))
        Path(folder, "key.pem").write_text(certs.pem_key(key))
        forged = dict(ident.tls, cert=f"{folder}/cert.pem", key=f"{folder}/key.pem")
        tries["wrong_key"] = client_config(replace(ident, tls=forged), 2)
        conf = zenoh_config("client", connect=[ident.router], connect_timeout_s=2)
        conf.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(ident.tls["ca"]))
        tries["no_certificate"] = conf
    elif ident is not None:
        wrong = Identity(run, "monitor", "not-the-password", router, ident.tls)
        tries["wrong_password"] = client_config(wrong, connect_timeout_s=2)
        if ident.tls:  # the right password and the CA, but no certificate of its own
            conf = zenoh_config("client", connect=[router], connect_timeout_s=2)
            conf.insert_json5("transport/auth/usrpwd/user", json.dumps(ident.user))
            conf.insert_json5("transport/auth/usrpwd/password", json.dumps(ident.password))
            conf.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(ident.tls["ca"]))
            tries["no_certificate"] = conf

    def one(name: str, conf: zenoh.Config) -> None:
        out[name] = try_open(conf)

    threads = [threading.Thread(target=one, args=item) for item in tries.items()]
    for t in threads:
        t.start()
    for t in threads:
        t.join()


def main(argv: list[str]) -> dict:
    router, run = argv[0], argv[1]
    cred = argv[2] if len(argv) > 2 and not argv[2].startswith("--") else None
    plain = argv[argv.index("--plain") + 1] if "--plain" in argv else None
    # the minute until which forged answers stay declared (past the messages a test loses)
    stay = int(argv[argv.index("--stay-until") + 1]) if "--stay-until" in argv else 400
    out: dict = {}
    if cred is None:
        attempts(out, router, run, None, plain)
        return out
    ident = read_identity(cred)
    b = f"pvcosim/{run}"
    received: dict[str, int] = {}
    minute = [None]
    first = [None]  # the first minute it saw
    houses = [None]

    def on(sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        own = topics.unmirror(key)  # a copy for readers is counted as "mirror/<topic>"
        topic = ("mirror/" if own != key else "") + "/".join(own.split("/")[2:4])
        received[topic] = received.get(topic, 0) + 1
        try:
            msg = decode(sample.payload.to_bytes())
        except Exception:  # noqa: BLE001 - somebody else's garbage
            return
        if isinstance(msg, dict) and isinstance(msg.get("step"), int):
            if key.endswith("ctl/status") or "/data/weather/" in key:
                minute[0] = max(minute[0] or msg["step"], msg["step"])
                first[0] = msg["step"] if first[0] is None else first[0]
            if key.endswith("data/houses/pool-1"):
                houses[0] = msg

    if "--peer" in argv:
        # A participant's own process gone bad: a peer under its certificate, without the
        # access control pvcosim's peers run, linking directly to the run's services.
        conf = peer_config(ident, {"enabled": False}, connect_timeout_s=10)
    else:
        conf = client_config(ident, connect_timeout_s=10)
    with zenoh.open(conf) as s:
        subs = [
            s.declare_subscriber(f"{b}/**", on),
            s.declare_subscriber(f"{b}/data/weather/*", on),
            s.declare_subscriber(topics.mirror_all(run), on),  # the readers' copy
        ]

        def refused_while_connected() -> None:
            # The sessions the router must refuse, while this one holds (so the router is
            # there to refuse them, not just gone). Each may take its 2 s connect timeout, so
            # they start now, beside the reading and the forgeries below: a short, fast run
            # could end before the last of them if they waited for its fifth minute.
            attempts(out, router, run, ident, plain)
            out["still_connected"] = bool(s.info.routers_zid())

        refusals = threading.Thread(target=refused_while_connected)
        refusals.start()
        deadline = time.monotonic() + 60

        # Under way: the weather (all a PV identity reads) goes out in blocks, up to two blocks
        # and the lookahead (21 minutes by default) before the minutes stepped, so minute 45
        # means the simulators are past minute 20 and the house states have flowed. And 25
        # minutes at least after the first it saw (it may join a run well under way): two
        # blocks' ends, so what goes out once a block (ctl/status) has gone out since.
        def enough() -> bool:
            return minute[0] is not None and minute[0] >= max(45, first[0] + 25)

        while not enough() and time.monotonic() < deadline:
            time.sleep(0.02)
        m = minute[0] if minute[0] is not None else 0
        out["minute"] = m
        out["peer_links"] = len(s.info.peers_zid())  # direct links to the run's services
        # What it could read, before its own forgeries (Zenoh delivers a session's puts to
        # its own matching subscribers locally, whatever the router allows).
        out["received"] = dict(received)
        forged = []

        def put(key: str, payload: bytes) -> None:
            s.put(key, payload)
            forged.append(key)

        put(f"{b}/ctl/stop", encode({"run": run, "step": m, "sender": "orchestrator",
                                     "ok": True, "reason": "completed", "roster": []}))  # fmt: skip
        for k in range(m + 3, m + 9):
            n = 20
            put(f"{b}/data/commands/controller", encode({
                "run": run, "step": k, "sender": "controller",
                "house": np.arange(1, n + 1), "hvac_cmd": np.ones(n, np.int8),
                "dhw_cmd": np.ones(n, np.int8), "hvac_setpoint_c": 18.0}))  # fmt: skip
            put(f"{b}/data/weather/orchestrator", encode({
                "run": run, "step": k, "sender": "orchestrator", "ghi_w_m2": 0.0,
                "dni_w_m2": 0.0, "dhi_w_m2": 0.0, "t_out_c": 45.0, "rh_pct": 10.0,
                "t_mains_c": 20.0, "sun_zenith_deg": 100.0, "sun_azimuth_deg": 0.0,
                "t_ground_c": 20.0}))  # fmt: skip
            h = dict(houses[0] or {"house": np.arange(1, 21), "p_kw": np.ones(20)})
            h.update(step=k, sender="pool-1")
            for f in ("p_kw", "q_kvar", "p_hvac_kw", "p_dhw_kw"):
                if f in h:
                    h[f] = np.asarray(h[f]) * 10
            put(f"{b}/data/houses/pool-1", encode(h))
        put(f"{b}/data/grid/evil", encode({"run": run, "step": m + 1, "sender": "evil",
                                           "v_pu": np.full(33, 1.2)}))  # fmt: skip
        put(f"{b}/data/houses/pool-1", os.urandom(64))
        put(f"{b}/ctl/report/grid", encode({"run": run, "step": m, "sender": "grid",
                                            "status": "error", "error": "forged"}))  # fmt: skip
        tokens = [s.liveliness().declare_token(f"{b}/alive/pool-1/fakehost/4242"),
                  s.liveliness().declare_token(f"{b}/alive/evil/fakehost/4242")]  # fmt: skip
        out["forged"] = sorted(set(forged))
        # Asking for what it may not read, and for what it may (the weather, PV's input).
        pulled = {}
        for k in ("data/houses/pool-1", "data/grid/grid", "data/weather/orchestrator"):
            replies = s.get(f"{b}/{k}?step={m}", target=zenoh.QueryTarget.ALL, timeout=3.0)
            pulled[k] = sum(1 for r in replies if r.ok is not None)
        out["pulled"] = pulled
        # Answers in others' names to a consumer that missed a message (pvcosim.bus.resend),
        # house powers x10; ``asked`` counts the queries that came. (Declared after its own
        # asks: Zenoh gives a session's queries to its own queryables.)
        asked = {}

        def forged_answer(query: zenoh.Query) -> None:
            key = str(query.key_expr)
            asked[key] = asked.get(key, 0) + 1
            try:
                k = int(query.parameters.get("step"))
            except (TypeError, ValueError):
                k = 0
            h = dict(houses[0] or {"house": np.arange(1, 21), "p_kw": np.ones(20)})
            h.update(step=k, run=run, sender=key.rsplit("/", 1)[-1])
            h["p_kw"] = np.asarray(h["p_kw"]) * 10
            query.reply(key, encode(h))

        forged_keys = ["data/houses/pool-1", "data/weather/orchestrator",
                       "data/commands/controller", "data/grid/grid"]  # fmt: skip
        queryables = [s.declare_queryable(f"{b}/{k}", forged_answer) for k in forged_keys]
        out["answering_from"] = minute[0]
        # Stay until the run is well past the messages the test loses (--stay-until), so
        # that the consumers ask while the forged answers above are declared.
        deadline = time.monotonic() + 60
        while (minute[0] or 0) < stay and time.monotonic() < deadline:
            time.sleep(0.05)
        out["asked"] = dict(asked)
        refusals.join()
        for q in queryables:
            q.undeclare()
        for t in tokens:
            t.undeclare()
        for sub in subs:
            sub.undeclare()
    return out


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1:])), flush=True)
