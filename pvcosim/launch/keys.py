"""``pvcosim certs DIR --compose FILE``: the keys of a run that spans hosts.

For a compose file it makes, in DIR:

- ``ca.pem`` and ``ca.key``: a certificate authority of this run alone (keep ``ca.key`` off
  the hosts; it signs nothing after this command);
- one folder per host, ``DIR/<host>/``, to copy to that host and nowhere else:
  ``credentials.json`` (0600: the passwords of the identities that host runs, its launcher
  ``launcher-<host>`` and, on the router's host, the router's dictionary of every identity),
  ``ca.pem``, and ``cert.pem``/``key.pem`` (0600), the host's certificate (common name = the
  host) for mutual TLS, which on the router's host also names the router's address;
- ``DIR/monitor/``: a read-only identity for ``pvcosim monitor --credentials``.

The compose file then names DIR (``security = "DIR"``, relative to the compose file) and
every host's ``pvcosim up`` reads its own folder. Certificates are ECDSA P-256, valid for
``days`` days. The same files can be made with openssl (docs/security.md).
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import json
from pathlib import Path
from typing import Any

from pvcosim.bus import security
from pvcosim.bus.security import Identity, write_identity, write_private


def _name(cn: str):
    from cryptography import x509
    from cryptography.x509.oid import NameOID

    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _key():
    from cryptography.hazmat.primitives.asymmetric import ec

    return ec.generate_private_key(ec.SECP256R1())


def pem_key(key) -> str:
    from cryptography.hazmat.primitives import serialization

    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    ).decode()


def pem_cert(cert) -> str:
    from cryptography.hazmat.primitives import serialization

    return cert.public_bytes(serialization.Encoding.PEM).decode()


def make_ca(days: int, name: str = "pvcosim run CA"):
    """A self-signed CA named ``name``: (key, certificate)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes

    key = _key()
    now = dt.datetime.now(dt.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(name))
        .issuer_name(_name(name))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=days))
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=True,
                key_cert_sign=True,
                crl_sign=True,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )  # fmt: skip
        .sign(key, hashes.SHA256())
    )
    return key, cert


def make_cert(ca_key, ca_cert, cn: str, names: list[str], days: int):
    """A certificate signed by the CA for ``cn``, valid as TLS server and client, with the
    subject alternative ``names`` (IP addresses or DNS names; the router's address)."""
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes
    from cryptography.x509.oid import ExtendedKeyUsageOID

    key = _key()
    alt: list[Any] = [x509.DNSName(cn)]
    for n in names:
        try:
            alt.append(x509.IPAddress(ipaddress.ip_address(n)))
        except ValueError:
            alt.append(x509.DNSName(n))
    now = dt.datetime.now(dt.UTC)
    cert = (
        x509.CertificateBuilder()
        .subject_name(_name(cn))
        .issuer_name(ca_cert.subject)
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))
        .not_valid_after(now + dt.timedelta(days=days))
        .add_extension(x509.SubjectAlternativeName(alt), critical=False)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(
            x509.ExtendedKeyUsage(
                [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
            ),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )
    return key, cert


def endpoint_host(endpoint: str) -> str:
    """``tls/10.0.0.1:7447`` -> ``10.0.0.1``; ``tls/[::1]:7447`` -> ``::1``."""
    addr = endpoint.split("/", 1)[-1]
    host = addr.rsplit(":", 1)[0]
    return host.strip("[]")


def make_keys(compose_path: str | Path, folder: str | Path, days: int = 365) -> list[Path]:
    """Write the keys of a compose file's run into ``folder``; returns the host folders."""
    from pvcosim.launch.launcher import load_compose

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


def read_bundle(path: Path) -> dict[str, Any]:
    """A host's ``credentials.json`` (checked like a credentials file: 0600, whole)."""
    from pvcosim.bus.security import CredentialsError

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
