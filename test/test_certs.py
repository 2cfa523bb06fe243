"""`tifs certs`: the development certificate set (CA and one certificate per station), made with the
``cryptography`` package and checked with the openssl command-line tool, an independent implementation."""

from __future__ import annotations

import json
import os
import stat
import subprocess

import pytest

from tifs_vss.stations import certs


def openssl(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["openssl", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def cert_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("certs")
    manifest = certs.generate(out, hosts={"servo_box": ["servobox.lab", "10.0.0.2"]}, days=30)
    return out, manifest


def test_files_and_permissions(cert_set):
    out, manifest = cert_set
    assert (out / "ca.pem").is_file() and (out / "ca" / "ca.key").is_file()
    assert stat.S_IMODE((out / "ca").stat().st_mode) == 0o700
    for role in certs.ROLES:
        f = certs.station_files(out, role)
        assert f.cert.is_file() and f.key.is_file() and f.ca == out / "ca.pem"
        assert stat.S_IMODE(f.key.stat().st_mode) == 0o600, "private keys are readable by their owner only"
        assert "BEGIN PRIVATE KEY" in f.key.read_text()  # PKCS#8, as rustls reads it
    assert json.loads((out / "manifest.json").read_text()) == manifest
    assert manifest["valid_days"] == 30


@pytest.mark.parametrize("role", sorted(certs.ROLES))
def test_station_certificates_verify_for_both_directions(cert_set, role):
    """A Zenoh peer both listens (TLS server) and connects (TLS client): both purposes must verify."""
    out, _ = cert_set
    f = certs.station_files(out, role)
    for purpose in ("sslserver", "sslclient"):
        r = openssl("verify", "-CAfile", str(f.ca), "-purpose", purpose, str(f.cert))
        assert r.returncode == 0 and "OK" in r.stdout, r.stderr
    text = openssl("x509", "-in", str(f.cert), "-noout", "-subject", "-ext", "subjectAltName,basicConstraints").stdout
    assert f"CN = {certs.ROLES[role]}" in text  # the ACL subject of config/zenoh/*.json5
    assert "DNS:localhost" in text and "IP Address:127.0.0.1" in text and "CA:FALSE" in text


def test_extra_host_names_are_in_the_certificate(cert_set):
    out, manifest = cert_set
    text = openssl("x509", "-in", str(out / "servo_box.pem"), "-noout", "-ext", "subjectAltName").stdout
    assert "DNS:servobox.lab" in text and "IP Address:10.0.0.2" in text
    assert "servobox.lab" not in openssl("x509", "-in", str(out / "vss.pem"), "-noout", "-text").stdout
    assert "DNS:servobox.lab" in manifest["stations"]["servo_box"]["subject_alt_names"]


def test_manifest_fingerprints_are_openssls(cert_set):
    out, manifest = cert_set
    for cert, sha in [(out / "ca.pem", manifest["ca"]["sha256"])] + [
        (out / info["certificate"], info["sha256"]) for info in manifest["stations"].values()
    ]:
        text = openssl("x509", "-in", str(cert), "-noout", "-fingerprint", "-sha256").stdout
        assert text.strip().split("=", 1)[1] == sha


def test_keys_are_private_whatever_the_umask(tmp_path):
    """Keys are created 0600 (never group- or world-readable, even for a moment): a umask of 000 changes nothing,
    and a set made again with --force replaces a key file that had been opened up."""
    old = os.umask(0)
    try:
        certs.generate(tmp_path / "set")
        key = certs.station_files(tmp_path / "set", "vss").key
        assert stat.S_IMODE(key.stat().st_mode) == 0o600
        assert stat.S_IMODE((tmp_path / "set" / "ca" / "ca.key").stat().st_mode) == 0o600
        key.chmod(0o644)
        certs.generate(tmp_path / "set", force=True)
        assert stat.S_IMODE(key.stat().st_mode) == 0o600
    finally:
        os.umask(old)


def test_another_ca_does_not_vouch_for_our_stations(cert_set, tmp_path):
    out, _ = cert_set
    certs.generate(tmp_path / "rogue")
    r = openssl("verify", "-CAfile", str(out / "ca.pem"), str(tmp_path / "rogue" / "vss.pem"))
    assert r.returncode != 0


def test_refusals(cert_set, tmp_path):
    out, _ = cert_set
    with pytest.raises(certs.CertError, match="already holds"):
        certs.generate(out)
    with pytest.raises(certs.CertError, match="host name"):
        certs.generate(tmp_path / "a", hosts={"vss": ["bad name"]})
    with pytest.raises(certs.CertError, match="days"):
        certs.generate(tmp_path / "b", days=0)
    with pytest.raises(certs.CertError, match="unknown station"):
        certs.generate(tmp_path / "c", hosts={"router": ["x"]})
    with pytest.raises(certs.CertError, match="unknown station"):
        certs.station_files(out, "router")


def test_cli(tmp_path, capsys):
    from tifs_vss.cli import main as tifs

    run = ["certs", "-o", str(tmp_path / "set"), "--ground-host", "gs1"]
    assert tifs(run) == 0
    out = capsys.readouterr().out
    assert "tifs-ground" in out and "DNS:gs1" in out
    assert tifs(run) == 2 and "--force" in capsys.readouterr().err
    assert tifs([*run, "--force"]) == 0
