"""A device in the loop: one house's thermostat, standing in for a real one. Only eclipse-zenoh
and msgpack (and the standard library): what a device's own gateway would run.

It joins a run as the one-house building pool ``device-<house>`` (``pvcosim run --device
<house>``, best with ``--realtime 1``) and, every step, answers with the house's state as a
building pool would (docs/topics.md, ``data/houses/<pool>``): it keeps the house's zone
temperature with its own thermostat (a deadband around the setpoint, minimum on and off
times), obeys the controller's command or setpoint only where a pool would (a unit free of its
lock-out and strictly inside its band), and reports. The house behind the thermostat is a
first-order model of its own (below); a real device would read its sensor and relay instead.
The launcher prints the line to use::

    .venv/bin/pvcosim run deploy/scenarios/case3.toml --step-s 1 --realtime 1 --device 1 \
        --minutes 10 --warmup 0
    # external device-1: join with --plan out/case3/plan.json --name device-1
    #   --router tls/127.0.0.1:7447 --credentials KEYS/device-1.json
    python docs/examples/device_thermostat.py --plan ... --name device-1 --router ... \
        --credentials ...

In order (docs/topics.md):

1. a Zenoh client session to the run's router with its credentials (mutual TLS with the
   run's CA, or a compose file's user and password);
2. subscribe to ``data/weather/*``, ``data/commands/*`` and ``ctl/stop``, keep its own
   recent messages behind a queryable on ``data/houses/<name>`` (a consumer that missed one
   asks for it: ``?step=<k>``), then declare the liveliness token ``alive/<name>/<host>/<pid>``;
3. for every step k of each weather block: once it holds the controller's commands of k-1
   (where the controller acted at k-1), step the house, publish ``data/houses/<name>``
   stamped ``run``, ``step``, ``sender``, and report ``ctl/report/<name>``;
4. leave at ``ctl/stop``.

Arrays travel as msgpack extension 1 holding ``[dtype, shape, raw bytes]``
(pvcosim/bus/codec.py); this file packs them with :mod:`struct`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import queue
import socket
import struct
import sys
import time

import msgpack
import zenoh

# ---------------------------------------------------------------------- the codec (topics.md)
EXT_NDARRAY = 1
DTYPE = {"<f8": "d", "<i8": "q", "|b1": "?", "|i1": "b", "<i4": "i", "<u1": "B", "<u8": "Q"}


class Array:
    """A one-dimensional array for the bus: values and the numpy type string they go as (not
    a list: msgpack would pack a list as a plain array)."""

    def __init__(self, dtype: str, values):
        self.dtype, self.values = dtype, list(values)


def _default(obj):
    if isinstance(obj, Array):
        n = len(obj.values)
        raw = struct.pack(f"<{n}{DTYPE[obj.dtype]}", *obj.values)
        body = msgpack.packb([obj.dtype, [n], raw], use_bin_type=True)
        return msgpack.ExtType(EXT_NDARRAY, body)
    raise TypeError(type(obj).__name__)


def _ext(code, data):
    if code == EXT_NDARRAY:
        dtype, shape, raw = msgpack.unpackb(data, raw=False)
        n = 1
        for d in shape:
            n *= d
        if dtype not in DTYPE:
            raise ValueError(f"array of {dtype}")
        return list(struct.unpack(f"<{n}{DTYPE[dtype]}", raw))
    return msgpack.ExtType(code, data)


def encode(msg: dict) -> bytes:
    return msgpack.packb(msg, default=_default, use_bin_type=True)


def decode(payload: bytes) -> dict:
    return msgpack.unpackb(payload, ext_hook=_ext, raw=False, strict_map_key=False)


# ---------------------------------------------------------------------- the house
class Thermostat:
    """One house's heat pump under a deadband thermostat, with the house as one thermal mass.

    The house: C dT/dt = UA (T_out - T) + gains - mode * Q_hp * on, integrated exactly over a
    step for constant inputs. Parameters of a 150 m2 single-storey house (assumptions, listed
    in docs/realtime.md): UA = 200 W/K, C = 3 MJ/K (air and furnishings: the thermal mass
    that sets the cycle), 7 kW of heat pumped at a COP of 3 (2.33 kW electric), 300 W internal
    gains and 3 m2 of effective window for the sun.
    """

    UA_W_K, C_J_K, Q_HP_W, COP, GAIN_W, WINDOW_M2, PF = 200.0, 3.0e6, 7000.0, 3.0, 300.0, 3.0, 0.95

    def __init__(self, scenario: dict):
        h = scenario["houses"]
        self.mode = -1 if h["hvac_mode"] == "heating" else 1  # +1 cooling
        own = "hvac_heating_setpoint_c" if self.mode < 0 else "hvac_setpoint_c"
        self.setpoint_c = float(h[own])
        self.sp_min, self.sp_max = float(h["hvac_setpoint_min_c"]), float(h["hvac_setpoint_max_c"])
        self.band_c = float(h["deadband_c"])
        self.min_on_s, self.min_off_s = 60 * int(h["min_on_min"]), 60 * int(h["min_off_min"])
        self.t_zone_c = self.setpoint_c
        self.on = False
        self.lockout_s = 0

    def step(self, dt_s: int, t_out_c: float, ghi_w_m2: float, cmd: int, setpoint_c):
        """Advance ``dt_s`` seconds; ``cmd`` +1 on, -1 off, 0 none; ``setpoint_c`` or None."""
        if setpoint_c is not None and math.isfinite(setpoint_c):
            self.setpoint_c = min(max(float(setpoint_c), self.sp_min), self.sp_max)
        lo, hi = self.setpoint_c - self.band_c / 2, self.setpoint_c + self.band_c / 2
        want = self.on
        if self.mode > 0:
            want = True if self.t_zone_c >= hi else False if self.t_zone_c <= lo else self.on
        else:
            want = True if self.t_zone_c <= lo else False if self.t_zone_c >= hi else self.on
        if self.lockout_s <= 0 and lo < self.t_zone_c < hi and cmd:
            want = cmd > 0  # a command inside the band, for a unit free of its lock-out
        if want != self.on and self.lockout_s <= 0:
            self.on = want
            self.lockout_s = self.min_on_s if want else self.min_off_s
        q_w = self.GAIN_W + self.WINDOW_M2 * ghi_w_m2 - self.mode * self.Q_HP_W * self.on
        t_eq = t_out_c + q_w / self.UA_W_K
        decay = math.exp(-self.UA_W_K * dt_s / self.C_J_K)
        self.t_zone_c = t_eq + (self.t_zone_c - t_eq) * decay
        self.lockout_s = max(0, self.lockout_s - dt_s)
        p_kw = self.Q_HP_W / self.COP / 1000 * self.on
        return p_kw, p_kw * math.tan(math.acos(self.PF))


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
    ap.add_argument("--name", required=True)
    ap.add_argument("--router", required=True)
    ap.add_argument("--credentials", required=True)
    ap.add_argument("--timeout", type=float, default=30.0)
    args = ap.parse_args(argv)
    with open(args.plan) as f:
        plan = json.load(f)
    with open(args.credentials) as f:
        cred = json.load(f)
    run, name, s = plan["run_id"], args.name, plan["scenario"]
    me = next(p for p in plan["participants"] if p["name"] == name)
    (house,) = me["houses"]
    bus = plan["house_bus"][house - 1]
    step_s = int(s["run"]["step_s"])
    # the controller's commands: none where its strategy is "none", else once a period
    commanded = s["controller"]["strategy"] != "none"
    period_s = int(s["controller"].get("period_s", 0) or 0) or max(60, step_s)

    def commands_of(k: int) -> bool:
        return commanded and (period_s == step_s or (k + 1) * step_s % period_s == 0)

    base = f"pvcosim/{run}"
    key = f"{base}/data/houses/{name}"
    model = Thermostat(s)
    weather: dict[int, dict] = {}
    commands: dict[int, dict] = {}
    kept: dict[int, bytes] = {}  # own recent messages, for a consumer that missed one
    inbox: queue.Queue = queue.Queue()  # Zenoh's callbacks only queue; this thread works

    def answer(query: zenoh.Query) -> None:
        try:
            data = kept.get(int(query.parameters.get("step")))
        except (TypeError, ValueError):
            return
        if data is not None:
            query.reply(key, data)

    with zenoh.open(session_config(args.router, cred)) as session:
        held = [  # declared before the token: the join signal
            session.declare_subscriber(f"{base}/data/{topic}/*",
                                       lambda smp, t=topic: inbox.put((t, smp.payload)))
            for topic in ("weather", "commands")
        ]  # fmt: skip
        stop = session.declare_subscriber(
            f"{base}/ctl/stop", lambda smp: inbox.put(("stop", smp.payload))
        )
        held.append(stop)
        held.append(session.declare_queryable(key, answer))
        pub = session.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
        token = session.liveliness().declare_token(
            f"{base}/alive/{name}/{socket.gethostname()}/{os.getpid()}"
        )
        first = None  # the first step it steps (no commands before it)
        k = None
        while True:
            try:
                topic, payload = inbox.get(timeout=args.timeout + 2 * step_s)
            except queue.Empty:
                print(f"{name}: nothing from the run for {args.timeout:g} s", file=sys.stderr)
                return 1
            msg = decode(payload.to_bytes())
            if topic == "stop":
                break
            if msg.get("run") != run:
                continue
            if topic == "weather":
                arrays = {f: v for f, v in msg.items() if isinstance(v, list)}
                for i in range(msg["steps"]):
                    weather[msg["step"] + i] = {f: v[i] for f, v in arrays.items()}
            else:
                idx = msg["house"].index(house)
                sp = msg.get("hvac_setpoint_c")
                commands[msg["step"]] = {"cmd": msg["hvac_cmd"][idx],
                                         "sp": None if sp is None else sp[idx]}  # fmt: skip
            if k is None and weather:
                k = first = min(weather)
            # every step whose inputs are in: its weather, the commands of k-1 where sent
            while k in weather and (k == first or not commands_of(k - 1) or k - 1 in commands):
                t0 = time.perf_counter()
                w = weather.pop(k)
                c = commands.pop(k - 1, {"cmd": 0, "sp": None})
                p_kw, q_kvar = model.step(step_s, w["t_out_c"], w["ghi_w_m2"], c["cmd"], c["sp"])
                data = encode({
                    "run": run, "step": k, "sender": name,
                    "house": Array("<i8", [house]), "bus": Array("<i8", [bus]),
                    "p_kw": Array("<f8", [p_kw]), "q_kvar": Array("<f8", [q_kvar]),
                    "p_hvac_kw": Array("<f8", [p_kw]), "p_dhw_kw": Array("<f8", [0.0]),
                    "t_zone_c": Array("<f8", [model.t_zone_c]),
                    "t_tank_c": Array("<f8", [50.0]),  # no water heater behind this device
                    "hvac_on": Array("|b1", [model.on]), "dhw_on": Array("|b1", [False]),
                    "hvac_lockout_s": Array("<i8", [model.lockout_s]),
                    "dhw_lockout_s": Array("<i8", [0]),
                    "hvac_mode": Array("<i8", [model.mode]),
                    "hvac_setpoint_c": Array("<f8", [model.setpoint_c]),
                    "dhw_setpoint_c": Array("<f8", [50.0]),
                    "p_hvac_nom_kw": Array("<f8", [model.Q_HP_W / model.COP / 1000]),
                    "p_dhw_nom_kw": Array("<f8", [0.0]),
                    "occupants": Array("<f8", [0.0]),
                })  # fmt: skip
                kept[k] = data
                kept.pop(k - 4096, None)
                pub.put(data)
                session.put(f"{base}/ctl/report/{name}", encode({
                    "run": run, "step": k, "sender": name, "status": "ok",
                    "compute_s": time.perf_counter() - t0,
                }))  # fmt: skip
                k += 1
        token.undeclare()
    return 0


if __name__ == "__main__":
    sys.exit(main())
