"""The run's credentials: who the launcher, the router and each service are on the bus,
and the files that prove it (passwords or certificates, 0600 in a private folder).

``pvcosim run`` makes fresh keys for every identity (:meth:`BusAccess.for_run`); ``pvcosim up``
reads its host's keys of ``pvcosim certs`` (:meth:`BusAccess.for_host`, :func:`read_bundle`).
"""

from __future__ import annotations

import ipaddress
import json
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pvcosim.bus import security
from pvcosim.bus.security import CredentialsError, Identity
from pvcosim.launch import certs


@dataclass
class BusAccess:
    """One launcher's keys to a run's bus, kept in a private folder (0700) removed at the end.

    ``passwords`` holds the identities this launcher needs: its own, those of the services it
    starts and, on the router's host, every identity of the run (the router's dictionary).
    With ``certs`` (``pvcosim run``) the identities are proved by certificates of a CA made
    for the run instead (every identity's own, common name = the identity; ``passwords`` then
    only lists the names) and the services in ``peers`` join as Zenoh peers, exchanging data
    over direct links (:func:`pvcosim.bus.security.peer_config`). Each service gets a
    credentials file of its own there (0600); the monitor's goes where the user can find it
    (``monitor_file``, also 0600, removed when the run ends).
    """

    plan: Any
    router: str
    launcher: str
    passwords: dict[str, str]
    tls: dict[str, str] = field(default_factory=dict)  # ca, cert, key of this host
    router_tls: dict[str, str] = field(default_factory=dict)  # ca, cert, key of the router
    monitor_file: Path | None = None
    dir: Path = field(default_factory=lambda: Path(tempfile.mkdtemp(prefix="pvcosim-keys-")))
    certs: dict[str, dict[str, str]] = field(default_factory=dict)  # name -> ca, cert, key
    peers: frozenset[str] = frozenset()
    given_router: str | None = None  # the --router asked for, where TLS changed its scheme

    @classmethod
    def for_host(cls, plan, host: str, keys: Path, router: str, is_router: bool) -> BusAccess:
        """The keys of one host of a compose file, from ``keys/<host>/credentials.json``
        (:func:`pvcosim.launch.compose.make_keys`)."""
        path = keys / host / "credentials.json"
        bundle = read_bundle(path)
        problems = []
        if bundle.get("run_id") != plan.run_id:
            problems.append(f"keys of run {bundle.get('run_id')!r}, not {plan.run_id!r}")
        pw = dict(bundle["passwords"])
        if is_router:
            pw = dict(bundle.get("router_users") or {})
            if not pw:
                problems.append("the router's host needs the router's dictionary (router_users)")
        launcher = f"{security.LAUNCHER}-{host}"
        need = [p["name"] for p in plan.participants if p["host"] == host] + [launcher]
        if is_router:
            need = security.identities(plan, [n for n in pw if n.startswith(security.LAUNCHER)])
        missing = [n for n in need if n not in pw]
        if missing:
            problems.append(f"no password for {', '.join(missing)} (keys of another compose file?)")
        if router.startswith("tls/") and not bundle["tls"]:
            problems.append(f"the router is {router} but the keys hold no certificate")
        if problems:
            raise security.CredentialsError(f"{path}: " + "; ".join(problems))
        tls = bundle["tls"] if router.startswith("tls/") else {}
        return cls(plan, router, launcher, pw, tls=tls, router_tls=tls if is_router else {})

    @classmethod
    def for_run(
        cls, plan, router: str, monitor_file: Path, external: list[str] | tuple[str, ...] = ()
    ) -> BusAccess:
        """Fresh keys for every identity of a ``pvcosim run``: a CA of this run alone and a
        certificate for each identity and the router; the router listens with TLS where
        ``router`` names its address (``tcp/H:P`` becomes ``tls/H:P``). The services this
        launcher starts join as peers; ``external`` ones, the launcher and the monitor as
        clients of the router."""
        names = security.identities(plan, [security.LAUNCHER])
        endpoint = "tls/" + router.split("/", 1)[1] if router.startswith("tcp/") else router
        peers = frozenset(p["name"] for p in plan.participants) - set(external)
        access = cls(plan, endpoint, security.LAUNCHER, dict.fromkeys(names, ""),
                     monitor_file=monitor_file, peers=peers, given_router=router)  # fmt: skip
        ca_key, ca_cert = certs.make_ca(days=7)
        ca = access.dir / "ca.pem"
        ca.write_text(certs.pem_cert(ca_cert))
        # The monitor's certificate is of a CA of its own, which the router trusts and the
        # peers do not: a reader links to the router alone, never to a service's peer port
        # (where its congestion would hold up the service; pvcosim.bus.mirror).
        readers_key, readers_cert = certs.make_ca(days=7, name="pvcosim run readers CA")
        both = access.dir / "ca-router.pem"
        both.write_text(certs.pem_cert(ca_cert) + certs.pem_cert(readers_cert))
        local = ["127.0.0.1", "localhost"]
        for name in [*names, security.ROUTER]:
            alt = local + ([certs.endpoint_host(endpoint)] if name == security.ROUTER else [])
            signer = (readers_key, readers_cert) if name == security.MONITOR else (ca_key, ca_cert)
            key, cert = certs.make_cert(*signer, name, alt, days=7)
            cert_file, key_file = access.dir / f"{name}.pem", access.dir / f"{name}.key"
            cert_file.write_text(certs.pem_cert(cert))
            security.write_private(key_file, certs.pem_key(key))
            access.certs[name] = {"ca": str(ca), "cert": str(cert_file), "key": str(key_file)}
        access.router_tls = access.certs.pop(security.ROUTER) | {"ca": str(both)}
        return access

    def identity(self, name: str) -> Identity:
        if self.certs:
            mode = "peer" if name in self.peers else "client"
            return Identity(self.plan.run_id, name, "", self.router, self.certs[name], mode)
        return Identity(self.plan.run_id, name, self.passwords[name], self.router, self.tls)

    def credentials_file(self, name: str) -> Path:
        return security.write_identity(self.dir / f"{name}.json", self.identity(name))

    def router_config(self, log_file: Path, refused_file: Path) -> Path:
        """The router's configuration file (and its ``user:password`` dictionary, where
        passwords prove the identities)."""
        dictionary = None
        if not self.certs:
            text = security.dictionary_text(self.passwords)
            dictionary = str(security.write_private(self.dir / "users.txt", text))
        launchers = [n for n in self.passwords if n.startswith(security.LAUNCHER)]
        by = "cert_common_names" if self.certs else "usernames"
        cfg = {
            "run_id": self.plan.run_id,
            "listen": self.router,
            "dictionary_file": dictionary,
            "peers": bool(self.peers),
            "access_control": security.access_control(self.plan, launchers, by=by),
            "mirror": security.mirrored(self.plan),
            "tls": self.router_tls,
            "log_file": str(log_file),
            "refused_file": str(refused_file),
            "parent": os.getpid(),
            "remove_when_orphaned": [str(self.dir)]
            + ([str(self.monitor_file)] if self.monitor_file else []),
        }
        return security.write_private(self.dir / "router.json", json.dumps(cfg, indent=1))

    def write_monitor(self) -> None:
        """The monitor's credentials file; one that cannot be written (a full disk) is said
        on stderr and the run goes on without it."""
        if self.monitor_file is not None and security.MONITOR in self.passwords:
            try:
                security.write_identity(self.monitor_file, self.identity(security.MONITOR))
            except OSError as exc:
                self.monitor_file.with_name(self.monitor_file.name + ".tmp").unlink(missing_ok=True)
                sys.stderr.write(
                    f"pvcosim: cannot write {self.monitor_file} ({exc}): no monitor can "
                    "follow this run\n"
                )

    def close(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)
        if self.monitor_file is not None:
            self.monitor_file.unlink(missing_ok=True)


def read_bundle(path: Path) -> dict[str, Any]:
    """A host's ``credentials.json`` of :func:`pvcosim.launch.compose.make_keys` (checked like a
    credentials file: 0600, whole)."""
    try:
        st = path.stat()
    except OSError as exc:
        raise CredentialsError(f"{path}: {exc.strerror} (make it with `pvcosim certs`)") from None
    if st.st_mode & 0o077:
        raise CredentialsError(
            f"{path}: readable by others (mode {st.st_mode & 0o777:o}); chmod 600 {path}"
        )
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CredentialsError(f"{path}: cannot read: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("passwords"), dict):
        raise CredentialsError(f"{path}: not a host's credentials file of `pvcosim certs`")
    tls = data.get("tls") or {}
    data["tls"] = {k: str((path.parent / v).resolve()) for k, v in tls.items()}
    return data


def is_loopback(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (``tcp/127.0.0.1:7447``) listens on loopback only."""
    host = certs.endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
