"""A pvcosim controller in one file, with no pvcosim import: only eclipse-zenoh, msgpack, numpy.

This is the language-neutral contract of docs/topics.md, written out: a process in any language
(or a real device's gateway) that does what this script does can stand in for pvcosim's
controller service. It imitates the built-in ``local_droop`` strategy with its default options
(pvcosim/control/strategies/local_droop.py) and gives the same results, value for value
(tests/test_external_controller.py).

Run it against a run started with ``--external controller``; the launcher prints the line to
use, for example::

    .venv/bin/pvcosim run deploy/scenarios/case4.toml --set controller.strategy=local_droop \
        --external controller
    # external controller: join with --plan out/case4/plan.json --name controller
    #   --router tls/127.0.0.1:7447 --credentials KEYS/controller.json
    # (KEYS: the run's private keys folder, made by the launcher and removed at the end)
    python docs/examples/zenoh_controller.py --plan ... --name controller --router ... \
        --credentials ...

What it does, in order (docs/topics.md):

1. open a Zenoh client session to the run's router with what its credentials file holds:
   the certificate and key of its identity (``pvcosim run``: mutual TLS, the run's CA) and,
   for a compose file's run, a user and password (scouting and shared memory off, as
   pvcosim/bus/config.py sets them);
2. subscribe to ``data/houses/*`` (every pool), ``data/grid/*`` and ``ctl/stop``; then declare
   the liveliness token ``alive/<name>/<host>/<pid>`` (the join signal);
3. for every step k of the run (this script counts the steps from the run's minutes: it runs
   at the default ``run.step_s = 60``, where step k is minute k), once it holds the houses of k
   from every pool and the grid's state of k: compute, publish ``data/flex/<name>`` and
   ``data/commands/<name>`` (stamped ``run``, ``step``, ``sender``), then ``ctl/report/<name>``
   with ``status = "ok"``;
4. leave at ``ctl/stop``.
"""

from __future__ import annotations

import argparse
import json
import os
import queue
import socket
import sys
import time

import msgpack
import numpy as np
import zenoh

# ---------------------------------------------------------------------- the codec (topics.md)
EXT_NDARRAY = 1  # numpy arrays: msgpack extension 1 holding [dtype, shape, raw bytes]


def _default(obj):
    if isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        body = msgpack.packb([a.dtype.str, list(a.shape), a.tobytes()], use_bin_type=True)
        return msgpack.ExtType(EXT_NDARRAY, body)
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(type(obj).__name__)


def _ext(code, data):
    if code == EXT_NDARRAY:
        dtype, shape, raw = msgpack.unpackb(data, raw=False)
        return np.frombuffer(raw, dtype=np.dtype(dtype)).reshape(shape)
    return msgpack.ExtType(code, data)


def encode(msg: dict) -> bytes:
    return msgpack.packb(msg, default=_default, use_bin_type=True)


def decode(payload: bytes) -> dict:
    return msgpack.unpackb(payload, ext_hook=_ext, raw=False, strict_map_key=False)


# ---------------------------------------------------------------------- the strategy
# local_droop's defaults (docs/controllers.md)
V_LOW, V_HIGH, GAIN, MAX_SHIFT, MAX_STEP, TAU_MIN = 0.95, 1.05, 50.0, 2.5, 0.1, 5.0
LOCKOUT, MUST_CHANGE, RAMP_DOWN, RAMP_UP, HELD = 0, 1, 2, 3, 4
GROUPS = ("lockout", "must_change", "ramp_down", "ramp_up", "held")


def classify(on, lockout_s, temp_c, setpoint_c, deadband_c, mode):
    """The paper's unit groups (docs/glossary.md): deadband thermostat, lock-out first."""
    half = 0.5 * deadband_c
    hi, lo = temp_c >= setpoint_c + half, temp_c <= setpoint_c - half
    cooling = np.asarray(mode) > 0
    demand = np.where(
        np.where(cooling, hi, lo), True, np.where(np.where(cooling, lo, hi), False, on)
    )
    inside = (temp_c > setpoint_c - half) & (temp_c < setpoint_c + half)
    group = np.where(on, RAMP_DOWN, RAMP_UP)
    group = np.where(inside, group, HELD)
    group = np.where(demand != on, MUST_CHANGE, group)
    return np.where(np.asarray(lockout_s) > 0, LOCKOUT, group).astype(np.int8)


class LocalDroop:
    """Each house's setpoint from the filtered voltage at its own bus."""

    def __init__(self, scenario: dict, n: int):
        h = scenario["houses"]
        self.base = float(h["hvac_setpoint_c"])
        self.sign = 1.0 if h["hvac_mode"] == "cooling" else -1.0
        self.db, self.dhw_db = float(h["deadband_c"]), float(h["dhw_deadband_c"])
        self.sp_min, self.sp_max = float(h["hvac_setpoint_min_c"]), float(h["hvac_setpoint_max_c"])
        self.setpoint = np.full(n, self.base)
        self.v_filt = None
        self.alpha = 1.0 - np.exp(-1.0 / TAU_MIN)
        self.bus_index = None

    def step(self, houses: dict, grid: dict) -> tuple[dict, dict]:
        if self.bus_index is None:
            pos = {int(b): i for i, b in enumerate(grid["bus"])}
            self.bus_index = np.array([pos[int(b)] for b in houses["bus"]])
        v = np.asarray(grid["v_pu"], float)[self.bus_index]
        self.v_filt = (
            v.copy() if self.v_filt is None else self.v_filt + self.alpha * (v - self.v_filt)
        )
        e = np.maximum(0.0, V_LOW - self.v_filt) - np.maximum(0.0, self.v_filt - V_HIGH)
        target = self.base + self.sign * np.clip(GAIN * e, -MAX_SHIFT, MAX_SHIFT)
        self.setpoint = self.setpoint + np.clip(target - self.setpoint, -MAX_STEP, MAX_STEP)
        sp = np.clip(self.setpoint, self.sp_min, self.sp_max)
        n = len(sp)
        hvac_g = classify(houses["hvac_on"], houses["hvac_lockout_s"], houses["t_zone_c"], sp,
                          self.db, houses["hvac_mode"])  # fmt: skip
        dhw_g = classify(houses["dhw_on"], houses["dhw_lockout_s"], houses["t_tank_c"],
                         houses["dhw_setpoint_c"], self.dhw_db, np.full(n, -1))  # fmt: skip
        flex = {}
        for unit, g, p in (("hvac", hvac_g, houses["p_hvac_nom_kw"]),
                           ("dhw", dhw_g, houses["p_dhw_nom_kw"])):  # fmt: skip
            p = np.asarray(p, float)
            flex[f"flex_{unit}_up_kw"] = float(p[g == RAMP_UP].sum())
            flex[f"flex_{unit}_down_kw"] = float(p[g == RAMP_DOWN].sum())
            flex[f"used_{unit}_up_kw"] = flex[f"used_{unit}_down_kw"] = 0.0
        flex["groups"] = {f"{u}_{name}": int((g == i).sum()) for u, g in (("hvac", hvac_g),
                          ("dhw", dhw_g)) for i, name in enumerate(GROUPS)}  # fmt: skip
        flex["v_pred_pu"] = None
        flex["exhausted"] = None  # it does not say (a regulator waiting for it keeps its timer)
        flex["hvac_setpoint_c"] = float(np.mean(sp))
        flex["refused"] = {"hvac": 0, "dhw": 0, "setpoint": int((sp != self.setpoint).sum())}
        shift = self.setpoint - self.base
        flex["record"] = {"houses_shifted": float((np.abs(shift) > 1e-9).sum()),
                          "mean_shift_c": float(shift.mean())}  # fmt: skip
        none = np.zeros(n, dtype=np.int8)
        commands = {"house": np.asarray(houses["house"], np.int64), "hvac_cmd": none,
                    "dhw_cmd": none, "hvac_setpoint_c": sp}  # fmt: skip
        return flex, commands


# ---------------------------------------------------------------------- the bus
#: The houses' constant fields: a pool sends them in its first message only (docs/topics.md).
CONSTANT = ("p_hvac_nom_kw", "p_dhw_nom_kw")


def gather(msgs: dict) -> dict:
    """Every pool's houses in one set of arrays, ordered by house id."""
    fields = [k for k, v in next(iter(msgs.values())).items() if isinstance(v, np.ndarray)]
    out = {f: np.concatenate([m[f] for m in msgs.values()]) for f in fields}
    order = np.argsort(out["house"], kind="stable")
    return {f: v[order] for f, v in out.items()}


# ---------------------------------------------------------------------- the bus
def session_config(router: str, cred: dict) -> zenoh.Config:
    """A Zenoh client's configuration for the run's router, as pvcosim/bus/config.py makes it
    (scouting and shared memory off), with the credentials file's user and password or TLS.
    zenoh_controller.py and device_thermostat.py carry these same lines: each is one file."""
    conf = zenoh.Config()
    settings = [
        ("mode", "client"),
        ("connect/endpoints", [router]),
        ("scouting/multicast/enabled", False),
        ("scouting/gossip/enabled", False),
        # Zenoh 1.10 turns shared memory on by default: a segment in /dev/shm that a killed
        # process leaves behind, and no isolation between emulated hosts. pvcosim keeps it off.
        ("transport/shared_memory/enabled", False),
    ]
    if cred.get("password"):  # a compose file's run: user and password
        settings += [("transport/auth/usrpwd/user", cred["user"]),
                     ("transport/auth/usrpwd/password", cred["password"])]  # fmt: skip
    if tls := cred.get("tls"):  # mutual TLS: the run's CA, this identity's (or host's) key
        settings += [("transport/link/tls/root_ca_certificate", tls["ca"]),
                     ("transport/link/tls/connect_certificate", tls["cert"]),
                     ("transport/link/tls/connect_private_key", tls["key"]),
                     ("transport/link/tls/enable_mtls", True)]  # fmt: skip
    for key, value in settings:
        conf.insert_json5(key, json.dumps(value))
    return conf


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plan", required=True)
    ap.add_argument("--name", default="controller")
    ap.add_argument("--router", required=True)
    ap.add_argument("--credentials", required=True)
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args(argv)
    with open(args.plan) as f:
        plan = json.load(f)
    with open(args.credentials) as f:
        cred = json.load(f)
    run, name, s = plan["run_id"], args.name, plan["scenario"]
    pools = [p["name"] for p in plan["participants"] if p["kind"] == "building_pool"]
    first = s["run"]["start_minute"] - s["run"]["warmup_min"]
    last = s["run"]["start_minute"] + s["run"]["minutes"]  # exclusive
    base = f"pvcosim/{run}"

    strategy = None
    inbox: queue.Queue = queue.Queue()  # Zenoh's callbacks only queue; this thread does the work
    with zenoh.open(session_config(args.router, cred)) as session:
        subs = [  # held until the session closes
            session.declare_subscriber(
                f"{base}/data/{topic}/*", lambda smp: inbox.put((str(smp.key_expr), smp.payload))
            )
            for topic in ("houses", "grid")
        ]
        subs.append(
            session.declare_subscriber(f"{base}/ctl/stop", lambda smp: inbox.put(("stop", None)))
        )
        token = session.liveliness().declare_token(  # noqa: F841 - held: the join signal
            f"{base}/alive/{name}/{socket.gethostname()}/{os.getpid()}"
        )
        pub = {k: session.declare_publisher(f"{base}/{k}/{name}",
                                            congestion_control=zenoh.CongestionControl.BLOCK)
               for k in ("data/flex", "data/commands", "ctl/report")}  # fmt: skip
        held: dict[str, dict[int, dict]] = {"houses": {}, "grid": {}}
        constants: dict[str, dict] = {}  # each pool's, from its first message
        k = first
        while True:
            try:
                key, payload = inbox.get(timeout=3 * args.timeout)
            except queue.Empty:
                print(f"{name}: nothing for minute {k} within {3 * args.timeout:g} s",
                      file=sys.stderr)  # fmt: skip
                return 1
            if key == "stop":
                return 0
            msg, parts = decode(payload.to_bytes()), key.split("/")
            if msg.get("run") != run or not isinstance(msg.get("step"), int):
                continue  # not a message of this run: never used
            held[parts[3]].setdefault(msg["step"], {})[parts[4]] = msg
            if parts[3] == "houses" and CONSTANT[0] in msg:
                constants[parts[4]] = {f: msg[f] for f in CONSTANT}
            while k < last and len(held["houses"].get(k, {})) == len(pools) and held["grid"].get(k):
                t0 = time.perf_counter()
                h = gather({p: {**m, **constants[p]} for p, m in held["houses"].pop(k).items()})
                strategy = strategy or LocalDroop(s, len(h["house"]))
                flex, commands = strategy.step(h, next(iter(held["grid"].pop(k).values())))
                stamp = {"run": run, "step": k, "sender": name}
                pub["data/flex"].put(encode({**stamp, **flex}))
                pub["data/commands"].put(encode({**stamp, **commands}))
                compute_s = time.perf_counter() - t0
                pub["ctl/report"].put(encode({**stamp, "status": "ok", "compute_s": compute_s}))
                k += 1


if __name__ == "__main__":
    sys.exit(main())
