"""Three hosts on one machine: network namespaces for the VSS, the servo box and the ground station, joined by
veth pairs, each with its own addresses, and the link faults flown between them (docs/zenoh.md).

::

    box (B) 10.231.1.2 --s0-- 10.231.1.1 vss (A) 10.231.2.1 --g0-- 10.231.2.2 ground (C)
            servo link (TCP 7447)                  downlink (TCP 7448)

The namespaces are linked only to each other: no interface reaches the machine's own network stack, so no
packet of the flight can leave them. Each namespace has its own loopback (DDS stays on A's, with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) and its own port space, so the README's ports serve as they are.
Names carry this process's id and a random tag: parallel test sessions never share a namespace, and a
namespace left by a session that was killed is removed by the next one (only when no process is in it).

Faults, on one host's end of a link (its interface ``s0`` or ``g0``):

* **partition**: nftables rules drop every packet in and out (a cable pulled, silently: no reset);
* **loss**: nftables ``numgen random mod 100 < p`` drops a share of the packets, each direction;
* **rate limit**: a ``tc tbf`` queue on the egress of both ends of the link;
* **delay**: this kernel has no netem qdisc, so a relay process forwards the bytes after a delay
  (``helpers/delay_relay.py``), listening on the box's address.

The nftables rules count what they drop, and a counting rule of every namespace sees any packet on its links
that is not one of the Zenoh links (:meth:`Lab.stray_packets`).
"""

from __future__ import annotations

import atexit
import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field

ROLES = ("vss", "box", "ground")
# role -> {interface: (own address, peer role)}
LINKS = {
    "vss": {"s0": ("10.231.1.1", "box"), "g0": ("10.231.2.1", "ground")},
    "box": {"s0": ("10.231.1.2", "vss")},
    "ground": {"g0": ("10.231.2.2", "vss")},
}
PREFIX = 24
ZENOH_PORTS = (7447, 7448, 7449)  # servo link, downlink, the delay relay in front of the box
TABLE = "tifs_lab"
_NAME = re.compile(r"tifs(\d+)x[0-9a-f]+-(vss|box|ground)$")


class NetnsUnavailableError(RuntimeError):
    """Network namespaces cannot be made here (not root, no iproute2, or the kernel refuses)."""


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, check=check, timeout=30)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def unavailable_reason() -> str | None:
    """One line saying why this machine cannot run the lab, or None."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add is not permitted here)"
    for tool in ("ip", "nft", "tc"):
        if shutil.which(tool) is None:
            package = {"ip": "iproute2", "nft": "nftables", "tc": "iproute2"}[tool]
            return f"`{tool}` is not installed (Debian package {package})"
    return None


def sweep_stale() -> list[str]:
    """Remove the lab namespaces of sessions that are gone (their process dead, no process left inside)."""
    removed = []
    listing = _ip("netns", "list", check=False).stdout.split()
    for name in listing:
        m = _NAME.match(name)
        if not m or _alive(int(m.group(1))):
            continue
        if _ip("netns", "pids", name, check=False).stdout.strip():
            continue
        if _ip("netns", "del", name, check=False).returncode == 0:
            removed.append(name)
    return removed


@dataclass
class Lab:
    """The three namespaces; :meth:`up` makes them, :meth:`down` removes them and every process in them."""

    tag: str = field(default_factory=lambda: f"tifs{os.getpid()}x{secrets.token_hex(3)}")
    names: dict[str, str] = field(init=False)
    faults: dict[str, list[str]] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        self.names = {role: f"{self.tag}-{role}" for role in ROLES}

    # -- addresses ---------------------------------------------------------------------------------------
    @staticmethod
    def address(role: str, iface: str | None = None) -> str:
        """The address of ``role`` on ``iface`` (default: its only link; the VSS's servo-link address)."""
        links = LINKS[role]
        return links[iface or next(iter(links))][0]

    @staticmethod
    def iface_to(role: str, peer: str) -> str:
        return next(i for i, (_, p) in LINKS[role].items() if p == peer)

    # -- life --------------------------------------------------------------------------------------------
    def up(self) -> Lab:
        why = unavailable_reason()
        if why:
            raise NetnsUnavailableError(why)
        sweep_stale()
        first = _ip("netns", "add", self.names["vss"], check=False)
        if first.returncode != 0:
            raise NetnsUnavailableError(f"ip netns add is not permitted here: {first.stderr.strip()}")
        atexit.register(self.down)  # also when the session is interrupted before its fixtures tear down
        try:
            for role in ROLES[1:]:
                _ip("netns", "add", self.names[role])
            for role in ROLES:
                self.sh(role, "ip", "link", "set", "lo", "up")
            for iface, (_, peer) in LINKS["vss"].items():
                # made inside the VSS namespace, its peer end straight into the other: never in the host's
                _ip(
                    "-n",
                    self.names["vss"],
                    "link",
                    "add",
                    iface,
                    "type",
                    "veth",
                    "peer",
                    "name",
                    iface,
                    "netns",
                    self.names[peer],
                )
            for role in ROLES:
                for iface, (addr, _) in LINKS[role].items():
                    self.sh(role, "sysctl", "-q", "-w", f"net.ipv6.conf.{iface}.disable_ipv6=1")
                    self.sh(role, "ip", "addr", "add", f"{addr}/{PREFIX}", "dev", iface)
                    self.sh(role, "ip", "link", "set", iface, "up")
                self._base_rules(role)
        except BaseException:
            self.down()
            raise
        return self

    def down(self) -> list[str]:
        """Stop every process still in the namespaces (they are this lab's), then delete the namespaces;
        returns what was left behind (empty on success)."""
        self.stop_all()
        for name in self.names.values():
            _ip("netns", "del", name, check=False)
        listing = _ip("netns", "list", check=False).stdout.split()
        return [n for n in self.names.values() if n in listing]

    def stop_all(self) -> None:
        """SIGTERM, then SIGKILL, every process in the lab's namespaces: all of them were started here (a
        child a station left behind, like a killed rig's recorder, included)."""
        for sig, grace in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            pids = self.pids()
            for pid in pids:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + grace
            while pids and time.monotonic() < end:
                pids = [p for p in pids if _alive(p)]
                time.sleep(0.05)

    def pids(self) -> list[int]:
        out: list[int] = []
        for name in self.names.values():
            res = _ip("netns", "pids", name, check=False)
            out += [int(p) for p in res.stdout.split()]
        return out

    def __enter__(self) -> Lab:
        return self.up()

    def __exit__(self, *exc) -> None:
        self.down()

    # -- running things ----------------------------------------------------------------------------------
    def cmd(self, role: str, argv: list[str]) -> list[str]:
        """``argv`` run in ``role``'s namespace (``ip netns exec`` execs it: the pid is the command's)."""
        return ["ip", "netns", "exec", self.names[role], *argv]

    def sh(self, role: str, *argv: str, check: bool = True) -> subprocess.CompletedProcess:
        res = subprocess.run(self.cmd(role, list(argv)), capture_output=True, text=True, timeout=30)
        if check and res.returncode != 0:
            raise RuntimeError(f"{role}: {' '.join(argv)}: {res.stderr.strip() or res.stdout.strip()}")
        return res

    def popen(self, role: str, argv: list[str], **kwargs) -> subprocess.Popen:
        return subprocess.Popen(self.cmd(role, argv), **kwargs)

    def nft(self, role: str, script: str) -> None:
        res = subprocess.run(self.cmd(role, ["nft", "-f", "-"]), input=script, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"{role}: nft: {res.stderr.strip()}")

    # -- the always-on rules: count what is not a Zenoh link -------------------------------------------
    def _base_rules(self, role: str) -> None:
        ifaces = ", ".join(f'"{i}"' for i in LINKS[role])
        ports = ", ".join(str(p) for p in ZENOH_PORTS)
        self.nft(
            role,
            f"""table inet {TABLE} {{
  chain stray_out {{
    type filter hook output priority 10; policy accept;
    oifname {{ {ifaces} }} tcp dport {{ {ports} }} accept
    oifname {{ {ifaces} }} tcp sport {{ {ports} }} accept
    oifname {{ {ifaces} }} counter name stray
  }}
  counter stray {{ }}
}}
""",
        )

    def stray_packets(self) -> dict[str, int]:
        """Packets each namespace sent on its links that were not the Zenoh links' TCP (DDS, multicast, ...)."""
        out = {}
        for role in ROLES:
            data = json.loads(self.sh(role, "nft", "-j", "list", "counter", "inet", TABLE, "stray").stdout)
            out[role] = next(c["counter"]["packets"] for c in data["nftables"] if "counter" in c)
        return out

    # -- faults ------------------------------------------------------------------------------------------
    def _fault_chains(self, role: str, iface: str, verdict: str, name: str) -> None:
        self.nft(
            role,
            f"""table inet {TABLE} {{
  counter {name} {{ }}
  chain fault_in {{ type filter hook input priority 0; policy accept; }}
  chain fault_out {{ type filter hook output priority 0; policy accept; }}
}}
add rule inet {TABLE} fault_in iifname "{iface}" {verdict} counter name {name} drop
add rule inet {TABLE} fault_out oifname "{iface}" {verdict} counter name {name} drop
""",
        )
        self.faults.setdefault(role, []).append(name)

    def partition(self, role: str, iface: str) -> None:
        """Drop every packet in and out of ``iface`` (a pulled cable: no reset, no error to either side)."""
        self._fault_chains(role, iface, "", "partition")

    def loss(self, role: str, iface: str, percent: int) -> None:
        """Drop ``percent`` % of the packets at random, in each direction of ``iface``."""
        if not 0 < percent < 100:
            raise ValueError(f"loss {percent} %: expected 1 to 99")
        self._fault_chains(role, iface, f"numgen random mod 100 < {int(percent)}", "loss")

    def dropped(self, role: str, name: str) -> int:
        """Packets dropped so far by fault ``name`` (``partition`` or ``loss``) in ``role``'s namespace."""
        data = json.loads(self.sh(role, "nft", "-j", "list", "counter", "inet", TABLE, name).stdout)
        return next(c["counter"]["packets"] for c in data["nftables"] if "counter" in c)

    def heal(self, role: str) -> None:
        """Remove the drop rules of ``role`` and zero their counters (read them before: :meth:`dropped`)."""
        self.sh(role, "nft", "flush", "chain", "inet", TABLE, "fault_in", check=False)
        self.sh(role, "nft", "flush", "chain", "inet", TABLE, "fault_out", check=False)
        for name in self.faults.pop(role, []):
            self.sh(role, "nft", "reset", "counter", "inet", TABLE, name, check=False)

    def rate_limit(self, iface_of: dict[str, str], rate: str, burst: str = "4kb", latency: str = "200ms") -> None:
        """A token-bucket queue (``tc tbf``) on the egress of each ``role: iface`` given: both ends of a link."""
        for role, iface in iface_of.items():
            self.sh(
                role,
                "tc",
                "qdisc",
                "replace",
                "dev",
                iface,
                "root",
                "tbf",
                "rate",
                rate,
                "burst",
                burst,
                "latency",
                latency,
            )

    def unlimit(self, iface_of: dict[str, str]) -> None:
        for role, iface in iface_of.items():
            self.sh(role, "tc", "qdisc", "del", "dev", iface, "root", check=False)

    def tbf_stats(self, role: str, iface: str) -> dict:
        """The tbf queue's counters: bytes and packets sent, dropped, overlimits."""
        data = json.loads(self.sh(role, "tc", "-s", "-j", "qdisc", "show", "dev", iface).stdout)
        q = next((q for q in data if q.get("kind") == "tbf"), {})
        return {k: q.get(k) for k in ("bytes", "packets", "drops", "overlimits", "backlog")}

    def link_bytes(self, role: str, iface: str) -> dict[str, int]:
        """Bytes and packets through ``iface`` so far, each way."""
        data = json.loads(self.sh(role, "ip", "-s", "-j", "link", "show", "dev", iface).stdout)[0]["stats64"]
        return {
            "rx_bytes": data["rx"]["bytes"],
            "tx_bytes": data["tx"]["bytes"],
            "rx_packets": data["rx"]["packets"],
            "tx_packets": data["tx"]["packets"],
        }
