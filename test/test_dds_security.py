"""DDS security (SROS2) with the PyPI ROS 2 wheels: what the Fast DDS build does when security is asked for
(docs/reliability.md, "DDS security").

The finding, recorded by these tests against a real node process (the safety trip's executable):

* the Fast DDS library of the PyPI wheels is built without DDS-Security (no PKI-DH authentication, no access
  control, no AES-GCM crypto plugins). With ``ROS_SECURITY_ENABLE=true`` and a complete SROS2-layout keystore
  (identity and permissions CAs, the enclave's certificate and key, signed governance and permissions,
  generated here with openssl), the middleware *refuses to create the participant*: "This Fast DDS version
  doesn't have the security libraries". It does so under ``Enforce`` and under ``Permissive`` alike, so a
  node never runs silently unsecured while a keystore for it exists;
* under ``Enforce`` without the node's enclave in the keystore, rcl refuses first ("SECURITY ERROR");
* under ``Permissive`` without a keystore the node runs *unsecured* (rcl's documented fallback): Permissive
  must never be used where security matters.

Each refusal is one line from the node (``<node>: cannot start: ...``, the security settings named) with exit
status 2, before any topic exists; nothing is published. An unauthenticated participant cannot be shown to be
refused, because no participant here can be authenticated: that test needs a ROS 2 install with a Fast DDS built
with ``-DSECURITY=ON`` (docs/reliability.md says what to do).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from node_harness import ros2_run

pytestmark = pytest.mark.ros

ENCLAVE = "/tifs_vss/safety_trip"
REFUSED = "This Fast DDS version doesn't have the security libraries"

GOVERNANCE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"""

PERMISSIONS = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>CN={enclave}</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"""


def make_keystore(root: Path, enclave: str = ENCLAVE) -> Path:
    """An SROS2-layout keystore made with openssl, as ``ros2 security create_keystore`` and ``create_enclave``
    lay it out: one self-signed CA (prime256v1) as identity and permissions CA, the enclave's key and
    certificate (CN = enclave path) signed by it, governance and permissions as S/MIME signed by it."""
    ssl = shutil.which("openssl")

    def run(*args: str, cwd: Path) -> None:
        subprocess.run([ssl, *args], cwd=cwd, check=True, capture_output=True)

    public, private = root / "public", root / "private"
    enc = root / "enclaves" / enclave.strip("/")
    for d in (public, private, enc):
        d.mkdir(parents=True, exist_ok=True)
    run("ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", "ca.key.pem", cwd=private)
    run("req", "-new", "-x509", "-key", str(private / "ca.key.pem"), "-out", str(public / "ca.cert.pem"),
        "-days", "3650", "-subj", "/CN=tifs_vss_test_ca", cwd=root)  # fmt: skip
    ca, ca_key = public / "ca.cert.pem", private / "ca.key.pem"
    for name in ("identity_ca.cert.pem", "permissions_ca.cert.pem"):
        shutil.copy(ca, public / name)
        shutil.copy(ca, enc / name)
    run("ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", "key.pem", cwd=enc)
    subject = "/CN=" + enclave.replace("/", "\\/")  # CN = the enclave path (slashes escaped for -subj)
    run("req", "-new", "-key", "key.pem", "-out", "req.csr", "-subj", subject, cwd=enc)
    run("x509", "-req", "-in", "req.csr", "-CA", str(ca), "-CAkey", str(ca_key), "-CAcreateserial",
        "-out", "cert.pem", "-days", "3650", cwd=enc)  # fmt: skip
    (enc / "governance.xml").write_text(GOVERNANCE)
    (enc / "permissions.xml").write_text(PERMISSIONS.format(enclave=enclave))
    for doc in ("governance", "permissions"):
        run("smime", "-sign", "-text", "-in", f"{doc}.xml", "-out", f"{doc}.p7s", "-signer", str(ca),
            "-inkey", str(ca_key), cwd=enc)  # fmt: skip
    return root


def _start(env: dict, *extra: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    cmd = [ros2_run("safety_trip"), "--ros-args", "--enclave", ENCLAVE, *extra]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


def _secure_env(ros_env: dict, keystore: Path, strategy: str) -> dict:
    return {
        **ros_env,
        "ROS_SECURITY_ENABLE": "true",
        "ROS_SECURITY_STRATEGY": strategy,
        "ROS_SECURITY_KEYSTORE": str(keystore),
    }


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is needed to make the keystore")
@pytest.mark.parametrize("strategy", ["Enforce", "Permissive"])
def test_a_complete_keystore_is_refused_by_this_fast_dds_build(tmp_path, ros_env, strategy):
    ks = make_keystore(tmp_path / "keystore")
    enc = ks / "enclaves" / ENCLAVE.strip("/")
    verify = subprocess.run(
        ["openssl", "verify", "-CAfile", str(ks / "public" / "ca.cert.pem"), str(enc / "cert.pem")],
        capture_output=True,
        text=True,
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr  # the keystore itself is sound
    files = {p.name for p in enc.iterdir()}
    assert {"cert.pem", "key.pem", "identity_ca.cert.pem", "permissions_ca.cert.pem"} <= files
    assert {"governance.p7s", "permissions.p7s"} <= files
    proc = _start(_secure_env(ros_env, ks, strategy))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert REFUSED in proc.stderr and "safety_trip: cannot start:" in proc.stderr
    assert f"ROS_SECURITY_STRATEGY={strategy}" in proc.stderr


def test_enforce_without_the_enclave_is_refused_by_rcl(tmp_path, ros_env):
    proc = _start(_secure_env(ros_env, tmp_path / "missing", "Enforce"))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "SECURITY ERROR" in proc.stderr and "safety_trip: cannot start:" in proc.stderr


def test_permissive_without_a_keystore_runs_unsecured(tmp_path, ros_env):
    """rcl's documented Permissive fallback: no keystore, no security, the node comes up (--help would not
    create a participant, so the node is started and stopped by its lifecycle as a real one)."""
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    env = _secure_env(ros_env, tmp_path / "no_keystore", "Permissive")
    proc = subprocess.Popen(
        [ros2_run("safety_trip"), "--ros-args", "--enclave", ENCLAVE],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    client = GraphClient("test_dds_security")
    try:
        assert wait_for(lambda: proc.poll() is not None or client.get_state("safety_trip", 0.5), 30.0)
        assert proc.poll() is None, proc.stdout.read()
        assert client.get_state("safety_trip", 2.0) == "unconfigured", "an unsecured participant, seen by any peer"
    finally:
        client.close()
        proc.send_signal(2)
        rc = proc.wait(timeout=15)
    assert rc == 0
