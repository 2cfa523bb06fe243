"""Link security: the rules of ``zenoh_link.check_security`` and, with real Zenoh sessions in separate processes
and a generated certificate set, mutual TLS and the access rules of config/zenoh/*.json5.

Attackers do not use our tools, so the refused peers are bare Zenoh sessions with hand-written configurations
(``ATTACKER`` below), each trying for a few seconds to command the servo box and to hear its servo states.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import pytest
from conftest import ROOT
from test_zenoh_link import free_port, link_cmd, read_event, spawn, stop

from tifs_vss.io import zenoh_link as zl
from tifs_vss.stations import certs

# ---------------------------------------------------------------------------------------------------------
# The rules, without sessions
# ---------------------------------------------------------------------------------------------------------
BASE = {
    "mode": "peer",
    "listen": {"endpoints": ["tcp/127.0.0.1:7447"]},
    "connect": {"endpoints": []},
    "scouting": {"multicast": {"enabled": False}, "gossip": {"enabled": False}},
    "transport": {"link": {"protocols": ["tcp"]}},
    "access_control": {"enabled": True, "default_permission": "deny"},
}


def cfg(**changes) -> dict:
    c = copy.deepcopy(BASE)
    for path, value in changes.items():
        node = c
        keys = path.split("__")
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return c


@pytest.mark.parametrize("host", ["127.0.0.1", "127.8.9.10", "[::1]", "localhost"])
def test_plain_tcp_on_loopback_is_allowed_with_a_warning(host):
    warnings = zl.check_security(cfg(listen__endpoints=[f"tcp/{host}:7447"]))
    assert len(warnings) == 1 and "plain TCP on loopback" in warnings[0]


@pytest.mark.parametrize("host", ["0.0.0.0", "[::]", "10.0.0.2", "192.168.1.20", "servobox.lab", "127.0.0.1.nip.io"])
@pytest.mark.parametrize("side", ["listen", "connect"])
def test_plain_tcp_off_loopback_is_refused(host, side):
    with pytest.raises(zl.LinkSecurityError, match="only on loopback"):
        zl.check_security(cfg(**{f"{side}__endpoints": [f"tcp/{host}:7447"]}))


def test_zenoh_default_listener_is_refused():
    """Zenoh's own default for a peer listens on every interface; a profile that does not say is refused."""
    import zenoh

    default = json.loads(str(zenoh.Config()))["listen"]["endpoints"]
    with pytest.raises(zl.LinkSecurityError, match="only on loopback"):
        zl.check_security(cfg(listen__endpoints=default))


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"scouting__multicast__enabled": True}, "multicast"),
        ({"scouting__multicast": {}}, "multicast"),  # unset means Zenoh's default: on
        ({"scouting__gossip__enabled": True}, "gossip"),
        ({"listen__endpoints": ["udp/127.0.0.1:7447"]}, "not allowed"),
        ({"listen__endpoints": ["quic/127.0.0.1:7447"]}, "not allowed"),
        ({"listen__endpoints": []}, "no endpoints"),
        ({"transport__link__protocols": None}, "protocols"),
        ({"transport__link__protocols": ["tcp", "udp"]}, "only tcp"),
        ({"access_control__enabled": False}, "access_control"),
        ({"access_control__default_permission": "allow"}, "access_control"),
        ({"adminspace": {"permissions": {"write": True}}}, "adminspace"),
        ({"mode": "router"}, "mode"),
    ],
)
def test_configurations_that_break_a_rule_are_refused(changes, match):
    with pytest.raises(zl.LinkSecurityError, match=match):
        zl.check_security(cfg(**changes))


@pytest.fixture(scope="module")
def cert_set(tmp_path_factory):
    out = tmp_path_factory.mktemp("certs")
    certs.generate(out)
    rogue = tmp_path_factory.mktemp("rogue")
    certs.generate(rogue)
    return out, rogue


def _tls(out, role, **extra) -> dict:
    f = certs.station_files(out, role)
    tls = {
        "root_ca_certificate": str(f.ca),
        "listen_certificate": str(f.cert),
        "listen_private_key": str(f.key),
        "connect_certificate": str(f.cert),
        "connect_private_key": str(f.key),
        "enable_mtls": True,
    }
    tls.update(extra)
    return tls


def test_tls_rules(cert_set, tmp_path):
    out, _ = cert_set
    remote = {"listen__endpoints": ["tls/0.0.0.0:7447"], "transport__link__protocols": ["tls"]}
    assert zl.check_security(cfg(**remote, transport__link__tls=_tls(out, "servo_box"))) == []
    with pytest.raises(zl.LinkSecurityError, match="enable_mtls"):
        zl.check_security(cfg(**remote, transport__link__tls=_tls(out, "servo_box", enable_mtls=False)))
    with pytest.raises(zl.LinkSecurityError, match="verify_name_on_connect"):
        zl.check_security(cfg(**remote, transport__link__tls=_tls(out, "servo_box", verify_name_on_connect=False)))
    missing = _tls(out, "servo_box", listen_private_key=str(tmp_path / "nope.key"))
    with pytest.raises(zl.LinkSecurityError, match="does not exist"):
        zl.check_security(cfg(**remote, transport__link__tls=missing))
    with pytest.raises(zl.LinkSecurityError, match="allow only tls"):
        zl.check_security(
            cfg(**{**remote, "transport__link__protocols": ["tcp", "tls"]}, transport__link__tls=_tls(out, "vss"))
        )


def test_shipped_profiles_pass_and_need_endpoints_and_certificates(cert_set, monkeypatch):
    out, _ = cert_set
    monkeypatch.delenv(zl.CERTS_ENV, raising=False)
    with pytest.raises(zl.LinkSecurityError, match="no endpoints"):
        zl.build_config("loopback")
    _, warnings = zl.build_config("loopback", listen=["tcp/127.0.0.1:7447"])
    assert warnings
    for station in zl.STATIONS:
        with pytest.raises(zl.LinkSecurityError, match="certificate directory"):
            zl.build_config(station, listen=["tls/0.0.0.0:7447"])
        zc, warnings = zl.build_config(station, listen=["tls/0.0.0.0:7447"], certs=out)
        assert warnings == []
        tls = json.loads(str(zc))["transport"]["link"]["tls"]
        assert tls["listen_certificate"] == str((out / f"{station}.pem").resolve())
    with pytest.raises(zl.LinkSecurityError, match="only on loopback"):
        zl.build_config("loopback", connect=["tcp/10.0.0.2:7447"])
    monkeypatch.setenv(zl.CERTS_ENV, str(out))
    zl.build_config("vss", connect=["tls/servobox.lab:7447"])


def test_open_session_refuses_before_any_socket_opens():
    port = free_port()
    with pytest.raises(zl.LinkSecurityError):
        zl.open_session("loopback", listen=[f"tcp/0.0.0.0:{port}"])
    import socket

    with socket.socket() as s:  # nothing was bound: the port is still free
        s.bind(("0.0.0.0", port))


def test_station_command_refuses_plain_tcp_off_loopback():
    r = subprocess.run(
        link_cmd("echo", "--listen", "tcp/0.0.0.0:7447"), cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2 and "only on loopback" in r.stderr


# ---------------------------------------------------------------------------------------------------------
# Real sessions: mutual TLS and access control
# ---------------------------------------------------------------------------------------------------------
ATTACKER = r"""
import json, sys, time, zenoh
sys.path.insert(0, sys.argv[2])
from tifs_vss.io import cdr
from tifs_vss.core.contract import signals
s = zenoh.open(zenoh.Config.from_json5(sys.argv[1]))
got = []
sub = s.declare_subscriber("tifs/tifs/servo/state", lambda x: got.append(1))
t0 = time.monotonic()
k = 0
while time.monotonic() - t0 < float(sys.argv[3]) and not got:
    k += 1
    s.put("tifs/tifs/servo/cmd", cdr.encode_record(signals.SurfaceCommands(frame=k, elevator=0.3)))
    time.sleep(0.02)
print(json.dumps({"replies": len(got), "peers": len(s.info.peers_zid()), "sent": k}), flush=True)
sub.undeclare()
s.close()
"""


def attack(config: dict, seconds: float = 2.0) -> dict:
    r = subprocess.run(
        [sys.executable, "-c", ATTACKER, json.dumps(config), str(ROOT), str(seconds)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def peer(endpoint: str, tls: dict | None, protocols=("tls",)) -> dict:
    c = {
        "mode": "peer",
        "listen": {"endpoints": []},
        "connect": {"endpoints": [endpoint], "retry": {"period_init_ms": 100, "period_max_ms": 500}},
        "scouting": {"delay": 0, "multicast": {"enabled": False}, "gossip": {"enabled": False}},
        "transport": {"link": {"protocols": list(protocols)}},
    }
    if tls is not None:
        c["transport"]["link"]["tls"] = tls
    return c


@pytest.fixture()
def servo_box_listener(cert_set):
    """An echo station with the servo box's TLS profile, on a free loopback port."""
    out, _ = cert_set
    port = free_port()
    endpoint = f"tls/127.0.0.1:{port}"
    proc = spawn(link_cmd("echo", "--listen", endpoint, "--certs", str(out)))
    read_event(proc, "ready")
    yield endpoint, port
    stop(proc)


def test_mutual_tls_between_stations_works(cert_set, servo_box_listener):
    """The VSS station (its own profile and certificate) commands the box and hears it."""
    out, _ = cert_set
    endpoint, _ = servo_box_listener
    r = subprocess.run(
        link_cmd("ping", "--connect", endpoint, "--certs", str(out), "--count", "20", "--rate", "100"),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 0, r.stderr
    stats = json.loads(r.stdout.strip().splitlines()[-1])
    assert stats["received"] == 20


def test_peers_without_a_valid_certificate_are_refused(cert_set, servo_box_listener):
    out, rogue = cert_set
    endpoint, port = servo_box_listener
    cases = {
        # a complete certificate set, but of another CA
        "rogue CA": peer(endpoint, _tls(rogue, "vss")),
        # trusts our CA, presents no client certificate (server authentication only)
        "no client certificate": peer(endpoint, {"root_ca_certificate": str(out / "ca.pem"), "enable_mtls": False}),
        # our CA's VSS certificate, but its key does not match (stolen certificate, no key)
        "certificate without its key": peer(
            endpoint,
            _tls(out, "vss", connect_private_key=str(out / "ground.key"), listen_private_key=str(out / "ground.key")),
        ),
        # no TLS at all, to the TLS port
        "plain TCP": peer(f"tcp/127.0.0.1:{port}", None, protocols=("tcp",)),
    }
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(len(cases)) as pool:  # the attackers try at the same time
        results = dict(zip(cases, pool.map(attack, cases.values()), strict=True))
    for what, result in results.items():
        assert result["peers"] == 0 and result["replies"] == 0, (what, result)
    # the box is still there for its VSS
    good = attack(peer(endpoint, _tls(out, "vss")), seconds=10)
    assert good["peers"] == 1 and good["replies"] > 0


def test_a_valid_certificate_of_the_wrong_station_gets_nothing_through(cert_set, servo_box_listener):
    """The ground station's certificate is valid (TLS succeeds) but the box's access control allows only
    tifs-vss: its commands are dropped and it hears no servo states."""
    out, _ = cert_set
    endpoint, _ = servo_box_listener
    result = attack(peer(endpoint, _tls(out, "ground")))
    assert result["peers"] == 1, "TLS with a certificate of our CA succeeds"
    assert result["replies"] == 0 and result["sent"] > 50


def test_the_listener_name_is_verified(cert_set):
    """The connecting side checks the box's certificate names the address it dialled (verify_name_on_connect):
    127.0.0.2 is loopback too, but not in the certificate."""
    out, _ = cert_set
    port = free_port()
    proc = spawn(link_cmd("echo", "--listen", f"tls/127.0.0.2:{port}", "--certs", str(out)))
    try:
        read_event(proc, "ready")
        tls = _tls(out, "vss", verify_name_on_connect=True)
        assert attack(peer(f"tls/127.0.0.2:{port}", tls))["peers"] == 0
        unchecked = attack(peer(f"tls/127.0.0.2:{port}", {**tls, "verify_name_on_connect": False}), seconds=10)
        assert unchecked["peers"] == 1, "the same peer without name verification connects: the name was the reason"
    finally:
        stop(proc)
