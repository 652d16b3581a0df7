"""Who may speak on a run's bus: identities, credentials and the access control.

Every process of a run joins the bus under its own identity: each participant under its plan
name, each launcher as ``launcher`` (or ``launcher-<host>`` with a compose file), and a
read-only ``monitor``. An identity is proved in one of two ways:

- **by certificate** (``pvcosim run``, one host): every identity has a certificate of the
  run's own CA whose common name is the identity, and every link is mutual TLS. The services
  the launcher starts are Zenoh *peers*: they reach the router, learn each other's addresses
  from it (gossip) and exchange data over direct links, each enforcing the same access control
  on what it receives as the router does (:func:`peer_config`), so a minute's data takes one
  hop instead of two. Clients (the launcher, the monitor, an ``--external`` participant) go
  through the router.
- **by password** (``pvcosim up``, across hosts): Zenoh's user-password authentication over
  per-host mutual TLS; every process is a client of the router.

The router admits no one else (a client without credentials, with a certificate of another
CA or with a wrong password is refused at the handshake), and the access-control policy is
deny-by-default with one allow list per identity built from the plan: a participant may
publish only its own keys (the orchestrator alone
``ctl/tick``, ``ctl/stop``, ``ctl/status`` and the weather, the controller alone its commands,
each pool only ``data/houses/<its name>``, everyone only its own ``ctl/report/<name>`` and its
own liveliness token) and may subscribe only to what its kind consumes; the launchers and the
monitor may publish nothing. Everything lives under ``pvcosim/<run_id>/``, so an identity of
one run has no rights on another's keys.

A credentials file (JSON, written 0600) holds one identity: run id, router endpoint, user,
password (none with certificates), the paths of the CA certificate and of this identity's (or
host's) certificate and key, and whether it joins as a ``peer``.
Services get its path on their command line (never the password itself), so nothing secret is
in the process list, the plan, the manifest or a log.

See docs/security.md for the threat model.
"""

from __future__ import annotations

import json
import os
import re
import secrets
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from pvcosim.bus import mirror, topics
from pvcosim.bus.config import zenoh_config

LAUNCHER = "launcher"
MONITOR = "monitor"
#: Names no participant may take: they are identities of their own.
RESERVED = (LAUNCHER, MONITOR, "router")

#: Zenoh's log filter for the router process: the handshake's refusals (debug) and the access
#: control's decisions (trace: per key when a face first uses it, then only the denials).
ROUTER_LOG_FILTER = (
    "warn,zenoh_transport::unicast::establishment::accept=debug,"
    "zenoh::net::routing::interceptor::access_control=trace"
)


class CredentialsError(ValueError):
    """A credentials file that cannot be used; names the file and the problem."""


@dataclass(frozen=True)
class Identity:
    """One identity on a run's bus (the content of a credentials file)."""

    run_id: str
    user: str
    password: str
    router: str
    tls: dict[str, str] = field(default_factory=dict)  # ca, cert, key (paths)
    #: "client" (through the router) or "peer" (direct links to the other peers; needs a
    #: certificate of its own, :func:`peer_config`).
    mode: str = "client"

    @property
    def by_certificate(self) -> bool:
        """Proved by its certificate alone (no password)."""
        return not self.password

    def to_json(self) -> dict[str, Any]:
        d = {"run_id": self.run_id, "router": self.router, "user": self.user}
        if self.password:
            d["password"] = self.password
        if self.tls:
            d["tls"] = dict(self.tls)
        if self.mode != "client":
            d["mode"] = self.mode
        return d


def new_password() -> str:
    """A fresh random password (192 bits, URL-safe text)."""
    return secrets.token_urlsafe(24)


def write_private(path: str | Path, text: str) -> Path:
    """Write ``text`` to a new file readable by its owner only (0600), replacing an old one."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    if tmp.exists():
        tmp.unlink()
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def write_identity(path: str | Path, ident: Identity) -> Path:
    return write_private(path, json.dumps(ident.to_json(), indent=1) + "\n")


def read_identity(path: str | Path) -> Identity:
    """Read a credentials file; a clear :class:`CredentialsError` for any problem."""
    path = Path(path)
    try:
        st = path.stat()
        if path.is_dir():
            raise CredentialsError(f"{path}: is a folder, not a credentials file")
        if st.st_mode & 0o077:
            raise CredentialsError(
                f"{path}: readable by others (mode {st.st_mode & 0o777:o}); "
                f"a credentials file must be 0600 (chmod 600 {path})"
            )
        data = json.loads(path.read_text())
    except CredentialsError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CredentialsError(f"{path}: cannot read credentials: {exc}") from None
    if not isinstance(data, dict):
        raise CredentialsError(f"{path}: not a credentials file (a JSON object is expected)")
    tls = data.get("tls") or {}
    # A password, or a certificate of its own: one of the two proves the identity.
    has_cert = isinstance(tls, dict) and bool(tls.get("cert"))
    needed = ("run_id", "router", "user") + (() if has_cert else ("password",))
    missing = [k for k in needed if not data.get(k)]
    if missing:
        raise CredentialsError(f"{path}: missing {', '.join(missing)}")
    texts = [k for k in ("run_id", "router", "user", "password", "mode") if k in data]
    bad = [k for k in texts if not isinstance(data[k], str)]
    if not isinstance(tls, dict) or not all(isinstance(v, str) for v in tls.values()):
        bad.append("tls")
    if bad:
        raise CredentialsError(f"{path}: {', '.join(bad)} must be text")
    mode = data.get("mode", "client")
    if mode not in ("client", "peer"):
        raise CredentialsError(f"{path}: mode must be client or peer, not {mode!r}")
    if mode == "peer" and not tls.get("cert"):
        raise CredentialsError(f"{path}: a peer needs a certificate of its own (tls.cert)")
    tls = {k: str((path.parent / v).resolve()) for k, v in tls.items()}  # relative to the file
    return Identity(data["run_id"], data["user"], data.get("password", ""), data["router"], tls,
                    mode)  # fmt: skip


# -- Zenoh configurations -------------------------------------------------------------------
def _tls_link(conf: zenoh.Config, tls: dict[str, str], *, listen: bool) -> None:
    """TLS settings of a Zenoh link: the CA that signs every party, this party's certificate
    and key, and mutual authentication (the router checks the clients' certificates too)."""
    if not tls:
        return
    conf.insert_json5("transport/link/tls/root_ca_certificate", json.dumps(tls["ca"]))
    side = "listen" if listen else "connect"
    conf.insert_json5(f"transport/link/tls/{side}_certificate", json.dumps(tls["cert"]))
    conf.insert_json5(f"transport/link/tls/{side}_private_key", json.dumps(tls["key"]))
    conf.insert_json5("transport/link/tls/enable_mtls", "true")


def client_config(ident: Identity, connect_timeout_s: float = 30.0) -> zenoh.Config:
    """A client session of ``ident`` on its router."""
    conf = zenoh_config("client", connect=[ident.router], connect_timeout_s=connect_timeout_s)
    if ident.password:
        conf.insert_json5("transport/auth/usrpwd/user", json.dumps(ident.user))
        conf.insert_json5("transport/auth/usrpwd/password", json.dumps(ident.password))
    _tls_link(conf, ident.tls, listen=False)
    return conf


#: Where a peer listens for the other peers' direct links: loopback, a port of the system's
#: choosing (the router tells the others, :func:`_gossip`).
PEER_LISTEN = "tls/127.0.0.1:0"


def _gossip(conf: zenoh.Config, mode: str) -> None:
    """Peers learn each other's addresses from the router they connect to, and link up
    directly (one hop, not multi-hop: only the router's own neighbours)."""
    conf.insert_json5("scouting/gossip/enabled", "true")
    conf.insert_json5("scouting/gossip/multihop", "false")
    peers = ["router", "peer"] if mode == "peer" else []
    conf.insert_json5("scouting/gossip/autoconnect", json.dumps({"router": [], "peer": peers}))


def peer_config(
    ident: Identity, acl: dict[str, Any], connect_timeout_s: float = 30.0
) -> zenoh.Config:
    """A peer session of ``ident``: connected to the router, listening on loopback
    (:data:`PEER_LISTEN`) for the other peers, mutual TLS with its own certificate on every
    link, and the access-control policy ``acl`` (:func:`access_control` with ``peer=True``)
    on what it receives and sends: over a direct link another peer may put only its own keys,
    as through the router."""
    if not ident.tls.get("cert"):
        raise CredentialsError(f"{ident.user}: a peer needs a certificate of its own")
    conf = zenoh_config(
        "peer", listen=[PEER_LISTEN], connect=[ident.router], connect_timeout_s=connect_timeout_s
    )
    _gossip(conf, "peer")
    for side in ("listen", "connect"):
        _tls_link(conf, ident.tls, listen=side == "listen")
    conf.insert_json5("access_control", json.dumps(acl))
    return conf


def router_config(
    listen: str,
    dictionary_file: str | Path | None,
    acl: dict[str, Any],
    tls: dict[str, str],
    peers: bool = False,
) -> zenoh.Config:
    """The run's router: the access-control policy ``acl``; user-password authentication
    against ``dictionary_file`` (``user:password`` lines) if given (else the certificates
    prove who is who); TLS when ``tls`` is set; ``peers``: tell the peers of each other."""
    conf = zenoh_config("router", listen=[listen])
    if dictionary_file is not None:
        path = json.dumps(str(Path(dictionary_file).resolve()))
        conf.insert_json5("transport/auth/usrpwd/dictionary_file", path)
    conf.insert_json5("access_control", json.dumps(acl))
    # The readers' copy (pvcosim.bus.mirror): room for a reader's bursts, then dropped for it.
    conf.insert_json5("transport/link/tx/queue/size/data_low", str(mirror.QUEUE_BATCHES))
    conf.insert_json5(
        "transport/link/tx/queue/congestion_control/drop/wait_before_drop",
        str(mirror.WAIT_BEFORE_DROP_US),
    )
    _tls_link(conf, tls, listen=True)
    if peers:
        _gossip(conf, "router")
    return conf


def dictionary_text(passwords: dict[str, str]) -> str:
    """The router's ``user:password`` dictionary."""
    for user, pw in passwords.items():
        if ":" in user or "\n" in user or "\n" in pw:
            raise ValueError(f"identity {user!r}: ':' and newlines are not allowed")
    return "".join(f"{u}:{p}\n" for u, p in passwords.items())


# -- Access control -------------------------------------------------------------------------
WATCH = ["declare_liveliness_subscriber", "liveliness_query"]


def _rule(rid: str, flows: list[str], messages: list[str], keys: list[str]) -> dict[str, Any]:
    return {
        "id": rid,
        "permission": "allow",
        "flows": flows,
        "messages": messages,
        "key_exprs": sorted(set(keys)),
    }


def rights(plan, name: str) -> dict[str, list[str]]:
    """What identity ``name`` may do on the bus of ``plan``'s run.

    Returns
    -------
    dict
        ``publish``: keys it may put; ``subscribe``: key expressions it may subscribe to (and
        be delivered); ``token``: its liveliness token; ``watch``: liveliness it may watch;
        ``serve``: its data keys, on which it may answer a query for a message a consumer
        missed; ``pull``: the data it may ask for so (a participant's inputs; the launchers
        and the monitor ask for nothing).
    """
    from pvcosim import interfaces

    run = plan.run_id
    b = topics.base(run)
    if name == MONITOR or name == LAUNCHER or name.startswith(LAUNCHER + "-"):
        # The monitor reads the readers' copy alone (pvcosim.bus.mirror): no reader can hold
        # up a producer.
        subs = [topics.mirror_all(run)] if name == MONITOR else [
            topics.status(run), topics.stop(run), topics.report_all(run)
        ]  # fmt: skip
        return {"publish": [], "subscribe": subs, "token": [], "watch": [f"{b}/alive/**"],
                "serve": [], "pull": []}  # fmt: skip
    kind = plan.participant(name)["kind"]
    publish = [topics.data(run, t, name) for t in interfaces.OUTPUTS[kind]]
    if kind == "orchestrator":
        publish += [topics.tick(run), topics.stop(run), topics.status(run)]
        subs = [topics.report_all(run)]
        watch = [f"{b}/alive/**"]
    else:
        publish.append(topics.report(run, name))
        subs = [topics.data_all(run, t) for t, _ in interfaces.inputs_of(plan.scenario, kind)]
        subs += [topics.tick(run), topics.stop(run)]
        if kind == "recorder":
            subs.append(topics.status(run))
        watch = [f"{b}/alive/orchestrator/**", topics.router_alive(run)]
    data = f"{b}/data/"
    return {
        "publish": publish,
        "subscribe": subs,
        "token": [f"{b}/alive/{name}/**"],
        "watch": watch,
        "serve": [k for k in publish if k.startswith(data)],
        "pull": [k for k in subs if k.startswith(data)],
    }


def mirrored(plan) -> list[str]:
    """The run's keys the readers' copy follows (:mod:`pvcosim.bus.mirror`): everything its
    participants publish."""
    return sorted({k for p in plan.participants for k in rights(plan, p["name"])["publish"]})


def identities(plan, launchers: list[str]) -> list[str]:
    """Every identity of a run: its participants, its launchers and the monitor."""
    return [p["name"] for p in plan.participants] + list(launchers) + [MONITOR]


#: The router's identity (the common name of its certificate) for the peers' access control.
ROUTER = "router"


def access_control(
    plan, launchers: list[str], by: str = "usernames", peer: bool = False
) -> dict[str, Any]:
    """The access-control policy for ``plan``: deny by default, then per identity exactly
    :func:`rights`. Everyone may be told of the run's subscriptions and liveliness tokens (so
    a publisher knows where to send); only the owner of a key may put on it.

    Parameters
    ----------
    by : {"usernames", "cert_common_names"}
        What names an identity: its user name (password authentication) or its certificate's
        common name.
    peer : bool
        The policy of a peer rather than of the router: the same rights for every identity on
        the links it accepts from other peers, and the router (which checked its clients
        already) may forward anything of the run and be sent anything.
    """
    b = topics.base(plan.run_id)
    rules = [
        _rule(
            "learn",
            ["egress"],
            ["declare_subscriber", "declare_queryable", "liveliness_token"],
            [f"{b}/**"],
        ),
    ]
    subjects, policies = [], []
    if peer:
        everything = ["put", "declare_subscriber", "liveliness_token", "reply"] + WATCH
        everything += ["query", "declare_queryable"]
        rules.append(_rule("router:all", ["ingress", "egress"], everything, [f"{b}/**"]))
        subjects.append({"id": f"user:{ROUTER}", by: [ROUTER]})
        policies.append({"id": f"policy:{ROUTER}", "rules": ["router:all"],
                         "subjects": [f"user:{ROUTER}"]})  # fmt: skip
    for name in identities(plan, launchers):
        if peer and name == MONITOR:
            continue  # a reader links to the router alone (and reads the readers' copy)
        r = rights(plan, name)
        mine = ["learn"]
        if r["publish"]:
            rules.append(_rule(f"{name}:publish", ["ingress"], ["put"], r["publish"]))
            mine.append(f"{name}:publish")
        rules.append(
            _rule(f"{name}:subscribe", ["ingress"], ["declare_subscriber"], r["subscribe"])
        )
        rules.append(_rule(f"{name}:deliver", ["egress"], ["put"], r["subscribe"]))
        mine += [f"{name}:subscribe", f"{name}:deliver"]
        if r["token"]:
            rules.append(_rule(f"{name}:token", ["ingress"], ["liveliness_token"], r["token"]))
            mine.append(f"{name}:token")
        if r["serve"]:  # answers to a consumer that missed a message (bus.resend)
            rules.append(_rule(f"{name}:serve", ["ingress"], ["declare_queryable", "reply"],
                               r["serve"]))  # fmt: skip
            rules.append(_rule(f"{name}:asked", ["egress"], ["query"], r["serve"]))
            mine += [f"{name}:serve", f"{name}:asked"]
        if r["pull"]:
            rules.append(_rule(f"{name}:pull", ["ingress"], ["query"], r["pull"]))
            rules.append(_rule(f"{name}:pulled", ["egress"], ["reply"], r["pull"]))
            mine += [f"{name}:pull", f"{name}:pulled"]
        rules.append(_rule(f"{name}:watch", ["ingress"], WATCH, r["watch"]))
        rules.append(_rule(f"{name}:watch-replies", ["egress"], ["reply"], r["watch"]))
        mine += [f"{name}:watch", f"{name}:watch-replies"]
        subjects.append({"id": f"user:{name}", by: [name]})
        policies.append({"id": f"policy:{name}", "rules": mine, "subjects": [f"user:{name}"]})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }


# -- What the router refused ------------------------------------------------------------------
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_THREAD = re.compile(r"ThreadId\((\d+)\)")
_CACHE = re.compile(r"caching permissions for `([^`]*)`")
_DECISION = re.compile(
    r"(?:Using cached result: )?(?P<zid>[0-9a-f]+)(?: on (?P<subject>\S+))? is "
    r"(?P<verdict>authorized|unauthorized) to (?P<what>.+?) \((?P<flow>ingress|egress)\) "
    r"on (?P<key>\S+)"
)
_USER = re.compile(r"(?:Username|CertCommonName)\(([^)]*)\)")
_HANDSHAKE = {
    "Expected extension": "a client without credentials",
    "Invalid password": "a client with a wrong password",
    "Invalid user": "a client with an unknown user name",
}
#: What the router's TLS listener says of a refused handshake (zenoh_link_tls, warnings).
_TLS_HANDSHAKE = {
    "peer sent no certificates": "a client without credentials (no certificate)",
    "UnknownIssuer": "a client with a certificate not of this run (wrong key)",
    "BadSignature": "a client with a certificate not of this run (wrong key)",
    "InvalidContentType": "a client speaking plain TCP to the TLS port",
    "Timeout during TLS handshake": "a client that never finished its TLS handshake",
}
#: Any other failed handshake of Zenoh's TLS listener ends with this hint.
_TLS_FAILED = "Hint: increase the system open file limit"
#: Zenoh's log filter of a peer service: its TLS listener's refusals (counted by the launcher
#: from the service's log, :func:`peer_port_refusals`), nothing else.
PEER_LOG_FILTER = "off,zenoh_link_tls=warn"


class RefusalLog:
    """What the router refused, read line by line from its log (:data:`ROUTER_LOG_FILTER`).

    The access control logs every permission of a key when a client first uses it (a block
    after "caching permissions for `key`"); those lines are what *could* be refused, not what
    was, and are skipped. What was refused is a decision outside such a block, or a "Using
    cached result" denial; its client is named by the user name the block recorded for it.
    :meth:`feed` returns whether a line is worth keeping in the router's log file.
    """

    def __init__(self) -> None:
        self.users: dict[str, str] = {}
        self.cache_key: dict[str, str] = {}  # per thread: the key whose block is running
        self.counts: dict[str, int] = {}

    def _count(self, text: str) -> None:
        self.counts[text] = self.counts.get(text, 0) + 1

    def feed(self, raw: str) -> bool:
        if " is authorized to " in raw:
            # A permission granted: never a refusal, never kept. Most lines are these (one
            # for every message the router takes in and one for every copy it sends out), so
            # they are dropped before any parsing. The user names of the clients come from the
            # caching blocks' refusals, which every client has (no one may query).
            return False
        line = _ANSI.sub("", raw)
        tm = _THREAD.search(line)
        thread = tm.group(1) if tm else ""
        if "access_control" in line:
            if m := _CACHE.search(line):
                self.cache_key[thread] = m.group(1)
                return False
            if m := _DECISION.search(line):
                if (u := _USER.search(m.group("subject") or "")) is not None:
                    self.users[m.group("zid")] = u.group(1)
                cached = "Using cached result" in line
                if not cached and self.cache_key.get(thread) == m.group("key"):
                    return False  # a permission listed while caching, not a message refused
                self.cache_key.pop(thread, None)
                if m.group("verdict") == "unauthorized" and m.group("flow") == "ingress":
                    what = m.group("what").split("/")[0].strip().lower()
                    who = self.users.get(m.group("zid"), f"client {m.group('zid')[:8]}")
                    self._count(f"{what} on {m.group('key')} by {who}")
                    return True
                return False
        self.cache_key.pop(thread, None)
        if "zenoh_link_tls" in line:
            for needle, text in _TLS_HANDSHAKE.items():
                if needle in line:
                    self._count(f"connection attempt of {text}")
                    return True
            if _TLS_FAILED in line:
                self._count("connection attempt that failed its TLS handshake")
                return True
        if "UsrPwd" in line:
            for needle, text in _HANDSHAKE.items():
                if needle in line:
                    self._count(f"connection attempt of {text}")
                    return True
            return False
        return "TRACE" not in line and "DEBUG" not in line

    def summary(self) -> list[str]:
        """One line per kind of refusal, with a count, e.g. ``"put on pvcosim/r/ctl/stop by
        monitor (2 times)"``."""
        return [f"{t} ({n} time{'s' if n != 1 else ''})" for t, n in self.counts.items()]


def peer_port_refusals(logs: dict[str, Path]) -> list[str]:
    """What the peers' own TLS listeners refused (a connection to a service's peer port that
    is not one of the run's: garbage, a stranger, a reader), from their logs
    (:data:`PEER_LOG_FILTER`), e.g. ``"connection attempt of a client speaking plain TCP to
    the TLS port on pool-1's peer port (3 times)"``."""
    out = []
    for name, path in logs.items():
        log = RefusalLog()
        try:
            with open(path, errors="replace") as f:
                for line in f:
                    if "zenoh_link_tls" in line:
                        log.feed(line.rstrip("\n"))
        except OSError:
            continue
        out += [f"{t} on {name}'s peer port ({n} time{'s' if n != 1 else ''})"
                for t, n in log.counts.items()]  # fmt: skip
    return out
