"""A compose file, one run across hosts: its keys (``pvcosim certs``) and each host's share
started and followed by that host's launcher (``pvcosim up``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from pvcosim.bus import security
from pvcosim.bus.config import DEFAULT_ROUTER
from pvcosim.bus.security import Identity, write_identity, write_private
from pvcosim.launch.access import BusAccess
from pvcosim.launch.certs import endpoint_host, make_ca, make_cert, pem_cert, pem_key
from pvcosim.launch.outputs import clear_earlier_run, record_refusals, write_first_manifest
from pvcosim.launch.supervision import supervise
from pvcosim.plan import Plan
from pvcosim.preflight import check_compose


def load_compose(
    path: str | Path, overrides: dict[str, Any] | None = None, *, need_keys: bool = True
) -> tuple[dict, Plan]:
    """Read and check a compose file (:func:`pvcosim.preflight.check_compose`)."""
    return check_compose(path, overrides, need_keys=need_keys)


def up(
    compose_path: str | Path,
    host: str,
    *,
    router: str | None = None,
    log_level: str = "INFO",
    timeout_s: float = 30.0,
    progress: bool = True,
    work_dir: str | Path | None = None,
) -> dict[str, Any]:
    """``pvcosim up``: start this host's share of a compose file and watch it to the end.

    Returns the orchestrator's stop message with ``out_dir``: the results folder where this
    host holds the recorder, else None. This host's plan and logs go to
    ``OUT/hosts/HOST/`` (``work_dir`` to put them elsewhere), ``OUT`` the compose file's
    ``out``."""
    comp, plan = check_compose(compose_path, host=host, router=router, timeout_s=timeout_s)
    specs = [p for p in plan.participants if p["host"] == host]
    router = router or comp.get("router", DEFAULT_ROUTER)
    keys = (Path(compose_path).parent / comp["security"]).resolve()
    is_router = host == comp["router_host"]
    access = BusAccess.for_host(plan, host, keys, router, is_router)
    out = Path(plan.participant(plan.names_of("recorder")[0])["out_dir"])
    records = any(p["kind"] == "recorder" for p in specs)
    if records:
        out.mkdir(parents=True, exist_ok=True)
        clear_earlier_run(out)
        write_first_manifest(out, plan)
    # this host's plan and logs: beside the results (on a host without the recorder, the same
    # folder holds only these)
    work = Path(work_dir or out / "hosts" / host).resolve()
    work.mkdir(parents=True, exist_ok=True)
    names = ", ".join(p["name"] for p in specs)
    joins = (
        f"opens the router on {router}" if is_router
        else f"joins the router on {router} (opened by host {comp['router_host']}; waiting up to "
        f"{timeout_s:g} s for it)"
    )  # fmt: skip
    sys.stderr.write(
        f"host {host}: {names}; {joins}\n  "
        + (f"results in {out}, " if records else "results on the recorder's host, ")
        + f"this host's logs in {work / 'logs'}\n"
    )
    plan_path = work / "plan.json"
    plan.save(plan_path)
    if any(p["kind"] == "building_pool" for p in specs):
        from pvcosim.houses.build import build_house_fmu, build_stepper

        build_house_fmu()
        build_stepper()
    stop, refused, readers = supervise(
        plan,
        plan_path,
        specs,
        access,
        host_router=is_router,
        log_dir=work / "logs",
        log_level=log_level,
        timeout_s=timeout_s,
        progress=progress,
    )
    if records:
        record_refusals(out, refused, readers)
    elif refused or readers:
        record_refusals(work, refused, readers)
    return {**stop, "out_dir": str(out) if records else None}


def make_keys(compose_path: str | Path, folder: str | Path, days: int = 365) -> list[Path]:
    """``pvcosim certs DIR --compose FILE``: write the keys of a compose file's run into
    ``folder``; returns the host folders.

    It makes, in ``folder``:

    - ``ca.pem`` and ``ca.key``: a certificate authority of this run alone (keep ``ca.key`` off
      the hosts; it signs nothing after this command);
    - one folder per host, ``DIR/<host>/``, to copy to that host and nowhere else:
      ``credentials.json`` (0600: the passwords of the identities that host runs, its launcher
      ``launcher-<host>`` and, on the router's host, the router's dictionary of every
      identity), ``ca.pem``, and ``cert.pem``/``key.pem`` (0600), the host's certificate
      (common name = the host) for mutual TLS, which on the router's host also names the
      router's address;
    - ``DIR/monitor/``: a read-only identity for ``pvcosim monitor --credentials``.

    The compose file then names DIR (``security = "DIR"``, relative to the compose file) and
    every host's ``pvcosim up`` reads its own folder
    (:meth:`pvcosim.launch.access.BusAccess.for_host`). Certificates are ECDSA P-256, valid
    for ``days`` days. The same files can be made with openssl (docs/security.md).
    """
    comp, plan = load_compose(compose_path, need_keys=False)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    router = comp.get("router", "")
    hosts = sorted({p["host"] for p in plan.participants})
    launchers = [f"{security.LAUNCHER}-{h}" for h in hosts]
    passwords = {n: security.new_password() for n in security.identities(plan, launchers)}
    tls = router.startswith("tls/")
    if tls:
        ca_key, ca_cert = make_ca(days)
        (folder / "ca.pem").write_text(pem_cert(ca_cert))
        write_private(folder / "ca.key", pem_key(ca_key))
    made = []
    for who in [*hosts, security.MONITOR]:
        d = folder / who
        d.mkdir(exist_ok=True)
        d.chmod(0o700)
        tls_files: dict[str, str] = {}
        if tls:
            names = [endpoint_host(router)] if who == comp["router_host"] else []
            key, cert = make_cert(ca_key, ca_cert, who, names, days)
            (d / "ca.pem").write_text(pem_cert(ca_cert))
            (d / "cert.pem").write_text(pem_cert(cert))
            write_private(d / "key.pem", pem_key(key))
            tls_files = {"ca": "ca.pem", "cert": "cert.pem", "key": "key.pem"}
        if who == security.MONITOR:
            ident = Identity(plan.run_id, who, passwords[who], router, tls_files)
            write_identity(d / "credentials.json", ident)
        else:
            mine = [p["name"] for p in plan.participants if p["host"] == who]
            mine.append(f"{security.LAUNCHER}-{who}")
            bundle = {
                "run_id": plan.run_id,
                "router": router,
                "host": who,
                "passwords": {n: passwords[n] for n in mine},
                "tls": tls_files,
            }
            if who == comp["router_host"]:
                bundle["router_users"] = passwords
            write_private(d / "credentials.json", json.dumps(bundle, indent=1) + "\n")
        made.append(d)
    return made
