"""`tifs certs --out <dir>`: a development certificate set for the Zenoh links (mutual TLS).

One certificate authority and one ECDSA P-256 certificate per station (``vss``, ``servo_box``, ``ground``), keys
created with mode 0600, made with the ``cryptography`` package. The common names, files, extended key usages
and subject alternative names, and why the names are fixed: docs/zenoh.md, Security model.
"""

from __future__ import annotations

import datetime as _dt
import ipaddress
import json
import os
from dataclasses import dataclass
from pathlib import Path

import cryptography
from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

# role -> common name; the ACL subjects in config/zenoh/*.json5 name these
ROLES: dict[str, str] = {"vss": "tifs-vss", "servo_box": "tifs-servo-box", "ground": "tifs-ground"}
ORGANIZATION = "TIFS VSS development"
CA_COMMON_NAME = "TIFS VSS development CA"
DEFAULT_DAYS = 365
MANIFEST = "manifest.json"


class CertError(RuntimeError):
    """A certificate set cannot be made or is not usable."""


@dataclass(frozen=True)
class TlsFiles:
    """The three files one station needs: the CA certificate, its own certificate and its key."""

    ca: Path
    cert: Path
    key: Path


def station_files(directory: str | os.PathLike, role: str) -> TlsFiles:
    """Paths of a role's files in a certificate directory made by :func:`generate` (not checked)."""
    if role not in ROLES:
        raise CertError(f"unknown station role {role!r}: expected one of {sorted(ROLES)}")
    d = Path(directory)
    return TlsFiles(d / "ca.pem", d / f"{role}.pem", d / f"{role}.key")


def _san(name: str) -> x509.GeneralName:
    try:
        return x509.IPAddress(ipaddress.ip_address(name))
    except ValueError:
        if not name or any(c.isspace() or c in ",/:" for c in name):
            raise CertError(f"not a host name or IP address: {name!r}") from None
        return x509.DNSName(name)


def _san_text(name: x509.GeneralName) -> str:
    """As openssl prints it in a config (``DNS:localhost``, ``IP:127.0.0.1``): the manifest's form."""
    return f"IP:{name.value}" if isinstance(name, x509.IPAddress) else f"DNS:{name.value}"


def _write_private(path: Path, key: ec.EllipticCurvePrivateKey) -> None:
    """PKCS#8 PEM, the file created 0600 (O_EXCL: an existing key is replaced, never written through)."""
    path.unlink(missing_ok=True)
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    pem = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    with os.fdopen(fd, "wb") as fh:
        fh.write(pem)


def _write_cert(path: Path, cert: x509.Certificate) -> None:
    path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))


def _name(common_name: str) -> x509.Name:
    o = x509.NameAttribute(NameOID.ORGANIZATION_NAME, ORGANIZATION)
    return x509.Name([o, x509.NameAttribute(NameOID.COMMON_NAME, common_name)])


def _builder(subject: x509.Name, issuer: x509.Name, public_key, days: int) -> x509.CertificateBuilder:
    now = _dt.datetime.now(_dt.UTC)
    return (
        x509.CertificateBuilder()
        .subject_name(subject)
        .issuer_name(issuer)
        .public_key(public_key)
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - _dt.timedelta(minutes=5))  # a peer's clock a little behind still accepts it
        .not_valid_after(now + _dt.timedelta(days=days))
        .add_extension(x509.SubjectKeyIdentifier.from_public_key(public_key), critical=False)
    )


def _make_ca(ca_dir: Path, ca_cert: Path, days: int) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
    ca_dir.mkdir(parents=True, exist_ok=True)
    os.chmod(ca_dir, 0o700)
    key = ec.generate_private_key(ec.SECP256R1())
    _write_private(ca_dir / "ca.key", key)
    name = _name(CA_COMMON_NAME)
    usage = x509.KeyUsage(
        digital_signature=False,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=True,
        crl_sign=True,
        encipher_only=False,
        decipher_only=False,
    )
    cert = (
        _builder(name, name, key.public_key(), days)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(usage, critical=True)
        .sign(key, hashes.SHA256())
    )
    _write_cert(ca_cert, cert)
    return key, cert


def _make_station(out: Path, role: str, ca_key, ca: x509.Certificate, hosts: list[str], days: int) -> dict:
    cn = ROLES[role]
    sans = [_san(n) for n in dict.fromkeys([cn, "localhost", "127.0.0.1", *hosts])]
    files = station_files(out, role)
    key = ec.generate_private_key(ec.SECP256R1())
    _write_private(files.key, key)
    usage = x509.KeyUsage(
        digital_signature=True,
        content_commitment=False,
        key_encipherment=False,
        data_encipherment=False,
        key_agreement=False,
        key_cert_sign=False,
        crl_sign=False,
        encipher_only=False,
        decipher_only=False,
    )
    ca_ski = ca.extensions.get_extension_for_class(x509.SubjectKeyIdentifier).value
    cert = (
        _builder(_name(cn), ca.subject, key.public_key(), days)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(usage, critical=True)
        .add_extension(x509.ExtendedKeyUsage([ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]), False)
        .add_extension(x509.SubjectAlternativeName(sans), critical=False)
        .add_extension(x509.AuthorityKeyIdentifier.from_issuer_subject_key_identifier(ca_ski), critical=False)
        .sign(ca_key, hashes.SHA256())
    )
    _write_cert(files.cert, cert)
    cert.verify_directly_issued_by(ca)
    return {
        "common_name": cn,
        "subject_alt_names": [_san_text(s) for s in sans],
        "certificate": files.cert.name,
        "key": files.key.name,
        "sha256": _fingerprint(cert),
    }


def _fingerprint(cert: x509.Certificate) -> str:
    """SHA-256 of the DER certificate, as ``openssl x509 -fingerprint -sha256`` prints it (AB:CD:...)."""
    return cert.fingerprint(hashes.SHA256()).hex(":").upper()


def generate(
    out: str | os.PathLike,
    *,
    hosts: dict[str, list[str]] | None = None,
    days: int = DEFAULT_DAYS,
    force: bool = False,
    roles: tuple[str, ...] = tuple(ROLES),
) -> dict:
    """Make a CA and one certificate per role in ``out``; returns the manifest (also written as JSON).

    ``hosts[role]`` are extra host names or IP addresses for that station's certificate, e.g.
    ``{"servo_box": ["servobox.lab", "10.0.0.2"]}``. ``days`` is the validity [day]. An existing set is
    kept unless ``force``.
    """
    if not 1 <= days <= 3650:
        raise CertError(f"days: got {days}, expected 1 to 3650")
    unknown = set(roles) - set(ROLES) | set(hosts or {}) - set(ROLES)
    if unknown:
        raise CertError(f"unknown station roles {sorted(unknown)}: expected {sorted(ROLES)}")
    for names in (hosts or {}).values():
        for n in names:
            _san(n)  # refuse a bad name before anything is written
    out = Path(out)
    ca_cert = out / "ca.pem"
    if ca_cert.exists() and not force:
        raise CertError(f"{out} already holds a certificate set (ca.pem); use --force to replace it")
    out.mkdir(parents=True, exist_ok=True)
    ca_key, ca = _make_ca(out / "ca", ca_cert, days)
    stations = {role: _make_station(out, role, ca_key, ca, list((hosts or {}).get(role, [])), days) for role in roles}
    manifest = {
        "made_by": f"tifs certs (cryptography {cryptography.__version__})",
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "valid_days": days,
        "ca": {"common_name": CA_COMMON_NAME, "certificate": "ca.pem", "key": "ca/ca.key", "sha256": _fingerprint(ca)},
        "stations": stations,
    }
    (out / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest
