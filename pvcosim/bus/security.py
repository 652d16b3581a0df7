"""Who may speak on a run's bus: identities, credentials and the router's access control.

Every process of a run connects to the router under its own identity (Zenoh's user-password
authentication): each participant under its plan name, each launcher as ``launcher`` (or
``launcher-<host>`` with a compose file), and a read-only ``monitor``. The router admits no
one else (a client without credentials, or with a wrong password, is refused at the
handshake), and its access-control policy is deny-by-default with one allow list per identity
built from the plan: a participant may publish only its own keys (the orchestrator alone
``ctl/tick``, ``ctl/stop``, ``ctl/status`` and the weather, the controller alone its commands,
each pool only ``data/houses/<its name>``, everyone only its own ``ctl/report/<name>`` and its
own liveliness token) and may subscribe only to what its kind consumes; the launchers and the
monitor may publish nothing. Everything lives under ``pvcosim/<run_id>/``, so an identity of
one run has no rights on another's keys.

A credentials file (JSON, written 0600) holds one identity: run id, router endpoint, user,
password and, for TLS, the paths of the CA certificate and of this host's certificate and key.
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

from pvcosim.bus import topics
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

    def to_json(self) -> dict[str, Any]:
        d = {"run_id": self.run_id, "router": self.router, "user": self.user}
        d["password"] = self.password
        if self.tls:
            d["tls"] = dict(self.tls)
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
    missing = [k for k in ("run_id", "router", "user", "password") if not data.get(k)]
    if missing:
        raise CredentialsError(f"{path}: missing {', '.join(missing)}")
    bad = [k for k in ("run_id", "router", "user", "password") if not isinstance(data[k], str)]
    tls = data.get("tls") or {}
    if not isinstance(tls, dict) or not all(isinstance(v, str) for v in tls.values()):
        bad.append("tls")
    if bad:
        raise CredentialsError(f"{path}: {', '.join(bad)} must be text")
    tls = {k: str((path.parent / v).resolve()) for k, v in tls.items()}  # relative to the file
    return Identity(data["run_id"], data["user"], data["password"], data["router"], tls)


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
    conf.insert_json5("transport/auth/usrpwd/user", json.dumps(ident.user))
    conf.insert_json5("transport/auth/usrpwd/password", json.dumps(ident.password))
    _tls_link(conf, ident.tls, listen=False)
    return conf


def router_config(
    listen: str, dictionary_file: str | Path, acl: dict[str, Any], tls: dict[str, str]
) -> zenoh.Config:
    """The run's router: user-password authentication against ``dictionary_file``
    (``user:password`` lines), the access-control policy ``acl``, TLS when ``tls`` is set."""
    conf = zenoh_config("router", listen=[listen])
    conf.insert_json5(
        "transport/auth/usrpwd/dictionary_file", json.dumps(str(Path(dictionary_file).resolve()))
    )
    conf.insert_json5("access_control", json.dumps(acl))
    _tls_link(conf, tls, listen=True)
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
        be delivered); ``token``: its liveliness token; ``watch``: liveliness it may watch.
    """
    from pvcosim.services import registry

    run = plan.run_id
    b = topics.base(run)
    if name == MONITOR or name == LAUNCHER or name.startswith(LAUNCHER + "-"):
        subs = [f"{b}/**"] if name == MONITOR else [
            topics.status(run), topics.stop(run), topics.report_all(run)
        ]  # fmt: skip
        return {"publish": [], "subscribe": subs, "token": [], "watch": [f"{b}/alive/**"]}
    kind = plan.participant(name)["kind"]
    publish = [topics.data(run, t, name) for t in registry.OUTPUTS[kind]]
    if kind == "orchestrator":
        publish += [topics.tick(run), topics.stop(run), topics.status(run)]
        subs = [topics.report_all(run)]
        watch = [f"{b}/alive/**"]
    else:
        publish.append(topics.report(run, name))
        subs = [topics.data_all(run, t) for t, _ in registry.INPUTS.get(kind, ())]
        subs += [topics.tick(run), topics.stop(run)]
        if kind == "recorder":
            subs.append(topics.status(run))
        watch = [f"{b}/alive/orchestrator/**"]
    return {
        "publish": publish,
        "subscribe": subs,
        "token": [f"{b}/alive/{name}/**"],
        "watch": watch,
    }


def identities(plan, launchers: list[str]) -> list[str]:
    """Every identity of a run: its participants, its launchers and the monitor."""
    return [p["name"] for p in plan.participants] + list(launchers) + [MONITOR]


def access_control(plan, launchers: list[str]) -> dict[str, Any]:
    """The router's access-control policy for ``plan``: deny by default, then per identity
    exactly :func:`rights`. Everyone may be told of the run's subscriptions and liveliness
    tokens (so a publisher knows where to send); only the owner of a key may put on it."""
    b = topics.base(plan.run_id)
    rules = [
        _rule("learn", ["egress"], ["declare_subscriber", "liveliness_token"], [f"{b}/**"]),
    ]
    subjects, policies = [], []
    for name in identities(plan, launchers):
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
        rules.append(_rule(f"{name}:watch", ["ingress"], WATCH, r["watch"]))
        rules.append(_rule(f"{name}:watch-replies", ["egress"], ["reply"], r["watch"]))
        mine += [f"{name}:watch", f"{name}:watch-replies"]
        subjects.append({"id": f"user:{name}", "usernames": [name]})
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
_USER = re.compile(r"Username\(([^)]*)\)")
_HANDSHAKE = {
    "Expected extension": "a client without credentials",
    "Invalid password": "a client with a wrong password",
    "Invalid user": "a client with an unknown user name",
}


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
