"""Zenoh links of the rig: sessions from ``config/zenoh/*.json5``, CDR payloads, key expressions, heartbeats.

Two paths of the rig leave the DDS graph (docs/zenoh.md): the servo box (the servo electronics, or their
emulation, on another host, where the servo amplifiers would be) and the ground station (the quick look of
Section VIII: "any 8 of the 58 channels ... on the strip chart"). Both run over Eclipse Zenoh; DDS stays on
the VSS host. Keys are ``tifs/<rig>/servo/*``, ``tifs/<rig>/heartbeat/*`` and ``tifs/<rig>/telemetry``;
payloads are the bytes DDS carries (XCDR1), encoded and decoded by the project's one codec
(:mod:`tifs_vss.io.cdr`), strictly, because a link's input is untrusted. ``open_session`` refuses an insecure
configuration with :class:`LinkSecurityError` before any socket is opened.

Design notes (the key expressions, heartbeats, payloads, security rules): docs/zenoh.md.
"""

from __future__ import annotations

import ipaddress
import json
import logging
import math
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from ..core.contract import signals
from ..core.contract.config import ConfigError, Section, config_dir
from . import cdr

log = logging.getLogger("tifs_vss.io.zenoh_link")

# ---------------------------------------------------------------------------------------------------------
# Key expressions
# ---------------------------------------------------------------------------------------------------------

ROOT = "tifs"
_RIG_NAME = re.compile(r"[A-Za-z0-9_-]{1,64}")

# key suffix -> (tifs_msgs type, direction, description); the table of docs/zenoh.md
KEYS: dict[str, tuple[str, str, str]] = {
    "servo/cmd": ("SurfaceCommands", "vss->box", "surface commands cmd[k]"),
    "servo/enable": ("EngageEnable", "vss->box", "engage-enable heartbeat enable[k] of the safety trip"),
    "servo/safety_pilot": ("SurfaceCommands", "vss->box", "safety-pilot positions the servos revert to"),
    "servo/flight_condition": ("AircraftState", "vss->box", "TIFS state tifs[k] for the hinge moments"),
    "servo/state": ("ServoStates", "box->vss", "servo states servo[k]"),
    "heartbeat/vss": ("EngageEnable", "vss->box", "link heartbeat of the VSS side"),
    "heartbeat/box": ("EngageEnable", "box->vss", "link heartbeat of the servo box"),
    "telemetry": ("SignalSample", "vss->ground", "telemetry downlink (quick-look channels)"),
}


def check_rig_name(rig: str) -> str:
    """A rig name is one key-expression chunk without wildcards: ``[A-Za-z0-9_-]{1,64}``."""
    if not isinstance(rig, str) or not _RIG_NAME.fullmatch(rig):
        raise ValueError(f"rig name {rig!r}: expected 1 to 64 of [A-Za-z0-9_-] (one key-expression chunk)")
    return rig


def key_expr(rig: str, suffix: str) -> str:
    """``key_expr("tifs", "servo/cmd") == "tifs/tifs/servo/cmd"``."""
    if suffix not in KEYS:
        raise KeyError(f"no link key {suffix!r}: expected one of {sorted(KEYS)}")
    return f"{ROOT}/{check_rig_name(rig)}/{suffix}"


def key_type(suffix: str) -> str:
    """The tifs_msgs type carried under a key suffix."""
    return KEYS[suffix][0]


# ---------------------------------------------------------------------------------------------------------
# Link settings (config/zenoh_link.yaml)
# ---------------------------------------------------------------------------------------------------------

LINK_CONFIG = "zenoh_link.yaml"


@dataclass(frozen=True)
class LinkSettings:
    """Application settings of the links; the Zenoh session settings are in ``config/zenoh/*.json5``."""

    rig: str
    heartbeat_period: float  # [s]
    heartbeat_timeout: float  # [s]
    frame_rate: float  # servo-box frame rate [Hz]
    lockstep_silence: float  # [s] no frame for this long from a live lockstep VSS: the box steps by itself
    max_state_lag: int  # [frame] servo states further behind the newest command are stale
    downlink_channels: tuple[str, ...]
    downlink_decimation: int  # [frame] one telemetry sample every this many frames
    downlink_queue: int  # [sample]
    ground_history: float  # [s]
    ground_http_port: int
    file: str = ""

    @property
    def detection_bound(self) -> float:
        """Worst-case time from a peer's last heartbeat to the watchdog reporting the link lost [s].

        The watchdog checks once per heartbeat period, so a loss is seen at most one period after the
        timeout expires (plus the operating system's scheduling delay, which the watchdog measures).
        """
        return self.heartbeat_timeout + self.heartbeat_period


def load_settings(path: str | os.PathLike = LINK_CONFIG) -> LinkSettings:
    """Load and check ``config/zenoh_link.yaml`` (ConfigError on a bad value)."""
    sec = Section.open(path)
    rig = sec.text("rig")
    try:
        check_rig_name(rig)
    except ValueError as exc:
        raise sec.error("rig", rig, "one key-expression chunk of [A-Za-z0-9_-]") from exc
    hb = sec.section("heartbeat")
    period = hb.si("period", "time", bounds=(1e-3, 1.0), bounds_unit="s")
    timeout = hb.si("timeout", "time", bounds=(0.0, 30.0), bounds_unit="s")
    if timeout < 3 * period:
        raise hb.error(
            "timeout", timeout, f"at least 3 heartbeat periods ({3 * period:g} s), so one late beat never trips"
        )
    box = sec.section("servo_box")
    frame_rate = box.si("frame_rate", "frequency", bounds=(1.0, 1000.0), bounds_unit="Hz")
    lockstep_silence = box.si("lockstep_silence", "time", bounds=(0.0, 600.0), bounds_unit="s")
    if lockstep_silence < timeout:
        raise box.error("lockstep_silence", lockstep_silence, f"at least the heartbeat timeout ({timeout:g} s)")
    lag = box.integer("max_state_lag", bounds=(1, 1000))
    dl = sec.section("downlink")
    channels = dl.raw("channels")
    if not isinstance(channels, list) or not 1 <= len(channels) <= 8 or not all(isinstance(c, str) for c in channels):
        raise dl.error("channels", channels, "a list of 1 to 8 patch-panel signal names (the 8-channel quick look)")
    decimation = dl.integer("decimation", bounds=(1, 1000))
    queue = dl.integer("queue", bounds=(1, 100_000))
    gr = sec.section("ground")
    history = gr.si("history", "time", bounds=(1.0, 3600.0), bounds_unit="s")
    port = gr.integer("http_port", bounds=(1024, 65535))
    sec.finish()
    return LinkSettings(
        rig,
        period,
        timeout,
        frame_rate,
        lockstep_silence,
        lag,
        tuple(channels),
        decimation,
        queue,
        history,
        port,
        str(sec.file),
    )


# ---------------------------------------------------------------------------------------------------------
# Sessions and the security rules
# ---------------------------------------------------------------------------------------------------------

PROFILES = ("loopback", "vss", "servo_box", "ground")
CERTS_ENV = "TIFS_ZENOH_CERTS"
_TLS_FILES = (
    "root_ca_certificate",
    "listen_certificate",
    "listen_private_key",
    "connect_certificate",
    "connect_private_key",
)


class LinkSecurityError(RuntimeError):
    """A Zenoh configuration that breaks the project's link rules (refused before any socket opens)."""


def profile_path(profile: str | os.PathLike) -> Path:
    """A profile name (``loopback``, ``vss``, ``servo_box``, ``ground``) or a path to a ``.json5`` file."""
    p = Path(profile)
    if p.suffix == ".json5" or p.exists():
        return p
    if str(profile) not in PROFILES:
        raise ConfigError(None, "profile", str(profile), f"one of {list(PROFILES)} or a path to a .json5 file")
    return config_dir() / "zenoh" / f"{profile}.json5"


def _host_of(endpoint: str) -> tuple[str, str]:
    """(protocol, host) of a Zenoh endpoint ``<proto>/<host>:<port>[?metadata][#config]``."""
    proto, _, rest = endpoint.partition("/")
    address = re.split(r"[?#]", rest, maxsplit=1)[0]
    host = address.rsplit(":", 1)[0] if ":" in address else address
    return proto, host.strip("[]")


def is_loopback(host: str) -> bool:
    """A literal loopback address or ``localhost`` (names are not resolved: a DNS answer is no guarantee)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def check_endpoint(endpoint: str, side: str = "connect") -> str | None:
    """One endpoint against the rules: ``tls/`` passes (None), ``tcp/`` on loopback passes with a warning
    (returned), anything else raises :class:`LinkSecurityError`."""
    proto, host = _host_of(endpoint)
    if proto == "tls":
        return None
    if proto == "tcp":
        if not is_loopback(host):
            raise LinkSecurityError(
                f"{side} endpoint {endpoint}: plain TCP is allowed only on loopback; use tls/ with mTLS"
            )
        return f"{side} endpoint {endpoint}: plain TCP on loopback, unencrypted and unauthenticated (one machine only)"
    raise LinkSecurityError(f"{side} endpoint {endpoint}: protocol {proto!r} not allowed (tcp on loopback, or tls)")


def _endpoints(value: Any, mode: str) -> list[str]:
    if value is None:
        return []
    if isinstance(value, dict):  # per-mode lists, as in Zenoh's defaults
        value = value.get(mode, [])
    return [str(e) for e in value]


def check_security(cfg: dict, *, where: str = "<config>") -> list[str]:
    """Check a Zenoh configuration (as a dict) against the link rules; returns warnings, raises on a breach.

    Rules: mode peer or client; multicast and gossip scouting explicitly off; explicit endpoints, each
    ``tcp/`` on a loopback address (warned) or ``tls/``; TLS with mutual authentication, name verification
    on connect and every certificate file present; access control enabled with ``default_permission: deny``;
    admin space not writable.
    """
    warn: list[str] = []

    def refuse(msg: str) -> None:
        raise LinkSecurityError(f"{where}: {msg}")

    mode = cfg.get("mode") or "peer"
    if mode not in ("peer", "client"):
        refuse(f"mode {mode!r}: expected peer or client (the rig runs no routers)")
    scouting = cfg.get("scouting") or {}
    if (scouting.get("multicast") or {}).get("enabled") is not False:
        refuse("scouting.multicast.enabled must be false (nothing may multicast)")
    if (scouting.get("gossip") or {}).get("enabled") is not False:
        refuse("scouting.gossip.enabled must be false (explicit endpoints only)")
    listen = _endpoints((cfg.get("listen") or {}).get("endpoints"), mode)
    connect = _endpoints((cfg.get("connect") or {}).get("endpoints"), mode)
    if not listen and not connect:
        refuse("no endpoints: set listen.endpoints or connect.endpoints explicitly")
    tls_needed = {"listen": False, "connect": False}
    for side, eps in (("listen", listen), ("connect", connect)):
        for ep in eps:
            try:
                w = check_endpoint(ep, side)
            except LinkSecurityError as exc:
                refuse(str(exc))
            if w:
                warn.append(w)
            else:
                tls_needed[side] = True
    link = (cfg.get("transport") or {}).get("link") or {}
    protocols = link.get("protocols")
    if not protocols:
        refuse("transport.link.protocols must list the protocols allowed (['tcp'] on loopback, ['tls'] otherwise)")
    if set(protocols) - {"tcp", "tls"}:
        refuse(f"transport.link.protocols {protocols}: only tcp (loopback) and tls are allowed")
    if "tcp" in protocols and any(not is_loopback(_host_of(e)[1]) for e in listen + connect):
        refuse("transport.link.protocols includes tcp while an endpoint leaves loopback: allow only tls")
    if any(tls_needed.values()):
        tls = link.get("tls") or {}
        if tls.get("enable_mtls") is not True:
            refuse("transport.link.tls.enable_mtls must be true (mutual authentication)")
        if tls.get("verify_name_on_connect") is False:
            refuse("transport.link.tls.verify_name_on_connect must not be false")
        needed = ["root_ca_certificate"]
        if tls_needed["listen"]:
            needed += ["listen_certificate", "listen_private_key"]
        if tls_needed["connect"]:
            needed += ["connect_certificate", "connect_private_key"]
        for name in needed:
            path = tls.get(name)
            if not path:
                refuse(f"transport.link.tls.{name} is not set")
            if not Path(path).is_file():
                refuse(f"transport.link.tls.{name}: {path} does not exist (make a set with `tifs certs --out DIR`)")
    acl = cfg.get("access_control") or {}
    if acl.get("enabled") is not True or acl.get("default_permission") != "deny":
        refuse("access_control must be enabled with default_permission 'deny'")
    if ((cfg.get("adminspace") or {}).get("permissions") or {}).get("write"):
        refuse("adminspace.permissions.write must be false")
    return warn


def build_config(
    profile: str | os.PathLike,
    *,
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    certs: str | os.PathLike | None = None,
):
    """A checked ``zenoh.Config`` from a profile, with endpoint overrides; returns (config, warnings).

    Relative certificate paths of the profile are resolved in ``certs`` (or ``$TIFS_ZENOH_CERTS``).
    """
    path = profile_path(profile)
    if not path.is_file():
        raise ConfigError(path, "", None, "an existing Zenoh profile (.json5)")
    try:
        zc = zenoh.Config.from_file(str(path))
    except Exception as exc:  # zenoh raises ZError with the parser's message
        raise ConfigError(path, "", str(exc).splitlines()[0], "a valid Zenoh 1.x configuration") from None
    if listen is not None:
        zc.insert_json5("listen/endpoints", json.dumps(list(listen)))
    if connect is not None:
        zc.insert_json5("connect/endpoints", json.dumps(list(connect)))
    cert_dir = certs or os.environ.get(CERTS_ENV) or None
    tls = json.loads(str(zc)).get("transport", {}).get("link", {}).get("tls") or {}
    for name in _TLS_FILES:
        value = tls.get(name)
        if value and not Path(value).is_absolute():
            if cert_dir is None:
                raise LinkSecurityError(
                    f"{path}: transport.link.tls.{name} is relative ({value}): give the certificate directory "
                    f"(--certs DIR or ${CERTS_ENV})"
                )
            zc.insert_json5(f"transport/link/tls/{name}", json.dumps(str((Path(cert_dir) / value).resolve())))
    warnings = check_security(json.loads(str(zc)), where=str(path))
    return zc, warnings


@dataclass
class Link:
    """An open Zenoh session with the profile it came from and the warnings its checks gave."""

    session: Any
    profile: Path
    warnings: list[str]
    listen: list[str]
    connect: list[str]

    def close(self) -> None:
        try:
            self.session.close()
        except Exception as exc:  # closing twice or after the runtime went down is harmless
            log.debug("closing the Zenoh session: %s", exc)


def open_session(
    profile: str | os.PathLike,
    *,
    listen: list[str] | None = None,
    connect: list[str] | None = None,
    certs: str | os.PathLike | None = None,
    warn: Callable[[str], None] | None = None,
) -> Link:
    """Open a Zenoh session from a checked profile; each warning goes to ``warn`` (default: the logger)."""
    zc, warnings = build_config(profile, listen=listen, connect=connect, certs=certs)
    for w in warnings:
        (warn or log.warning)(w)
    cfg = json.loads(str(zc))
    mode = cfg.get("mode") or "peer"
    session = zenoh.open(zc)
    return Link(
        session,
        profile_path(profile),
        warnings,
        _endpoints(cfg["listen"]["endpoints"], mode),
        _endpoints(cfg["connect"]["endpoints"], mode),
    )


# ---------------------------------------------------------------------------------------------------------
# Publishing and subscribing records
# ---------------------------------------------------------------------------------------------------------


def declare_publisher(session, key: str, *, realtime: bool = True):
    """A publisher of CDR payloads. ``realtime``: priority real-time, no batching; otherwise data-low.

    Congestion drops, never blocks: a late servo command is worth less than the next one, and a slow
    ground link must never hold up its sender.
    """
    return session.declare_publisher(
        key,
        encoding=zenoh.Encoding.APPLICATION_CDR,
        congestion_control=zenoh.CongestionControl.DROP,
        priority=zenoh.Priority.REAL_TIME if realtime else zenoh.Priority.DATA_LOW,
        express=realtime,
    )


@dataclass
class DecodeCounters:
    """Payloads received and refused by a subscriber (bad input never passes silently).

    Zenoh runs subscriber callbacks on several threads, so the counts are kept under a lock.
    """

    received: int = 0
    refused: int = 0
    last_error: str = ""

    def __post_init__(self) -> None:
        self._lock = threading.Lock()

    def count(self, error: str | None = None) -> None:
        with self._lock:
            self.received += 1
            if error is not None:
                self.refused += 1
                self.last_error = error


def subscribe_records(
    session,
    key: str,
    type_name: str,
    on_record: Callable[..., None],
    *,
    counters: DecodeCounters | None = None,
    on_error: Callable[[str], None] | None = None,
    attachment: bool = False,
):
    """Subscribe to ``key``; each payload is decoded as ``type_name`` and given to ``on_record(record, raw)``
    (``on_record(record, raw, attachment)`` with ``attachment=True``; the attachment is bytes or None).

    A payload that does not decode is counted and reported to ``on_error`` (default: the logger), never
    passed on. Callbacks run on Zenoh's threads, several of them: samples of one key arrive in order, but
    samples of different keys may overtake each other (see :func:`frames_attachment`).
    """
    c = counters if counters is not None else DecodeCounters()

    def callback(sample) -> None:
        raw = sample.payload.to_bytes()
        try:
            record = cdr.decode_record(type_name, raw)
        except cdr.CdrError as exc:
            c.count(str(exc))
            (on_error or log.error)(f"{key}: refused payload: {exc}")
            return
        c.count()
        if attachment:
            att = sample.attachment
            on_record(record, raw, None if att is None else att.to_bytes())
        else:
            on_record(record, raw)

    return session.declare_subscriber(key, callback)


def frames_attachment(frames: dict[str, int | None]) -> bytes:
    """The attachment of ``servo/enable[k]``: the frame of each input the VSS used for frame k, as JSON.

    Zenoh keeps the order of one key's samples but not across keys (the subscriber callbacks of a session
    run on several threads), so the box cannot assume that ``servo/cmd[k]`` arrived before ``servo/enable[k]``.
    The attachment tells it which frames to wait for: ``{"cmd": k, "safety_pilot": k, "flight_condition": k}``
    (an older frame where the VSS itself had only an older sample; null where it had none).
    """
    return json.dumps(frames, separators=(",", ":")).encode()


def parse_frames_attachment(data: bytes | None, names: tuple[str, ...]) -> dict[str, int | None] | None:
    """The frames of :func:`frames_attachment`, or None if absent or malformed (then the box pairs by k)."""
    if not data or len(data) > 512:
        return None
    try:
        value = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(value, dict) or set(value) != set(names):
        return None
    if not all(v is None or (isinstance(v, int) and not isinstance(v, bool) and v >= 0) for v in value.values()):
        return None
    return value


# ---------------------------------------------------------------------------------------------------------
# Heartbeats: each side watches the other
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Detection:
    """One link-loss detection: when the last good heartbeat arrived and when the loss was seen [s, monotonic]."""

    last_heartbeat: float
    detected: float
    own_delay: float  # the watchdog's own scheduling delay since that heartbeat [s] (operating-system delay)

    @property
    def detection_time(self) -> float:
        """Last heartbeat to detection [s]."""
        return self.detected - self.last_heartbeat


class HeartbeatMonitor:
    """Freshness of a peer's heartbeat: fresh while its sequence advanced within ``timeout`` [s].

    Pure logic with the clock passed in, so it is tested without sessions. A repeated sequence is a frozen
    sender and does not refresh; a sequence that goes back is a restarted peer and does.
    Order of effects in :meth:`check`: age = now - last fresh beat; up -> lost when age > timeout.
    """

    def __init__(self, timeout: float):
        if not timeout > 0:
            raise ValueError(f"heartbeat timeout {timeout} s: expected > 0")
        self.timeout = timeout
        self.up = False
        self.ever_up = False
        self.last_sequence: int | None = None
        self.last_fresh = math.nan
        self.restarts = 0
        self.frozen = 0
        self.losses = 0

    def receive(self, sequence: int, now: float) -> bool:
        """A heartbeat arrived; returns whether it counts as fresh. ``check`` decides up and down."""
        last = self.last_sequence
        self.last_sequence = sequence
        if last is not None and sequence == last:
            self.frozen += 1
            return False
        if last is not None and sequence < last:
            self.restarts += 1
        self.last_fresh = now
        return True

    def age(self, now: float) -> float:
        """Time since the last fresh heartbeat [s] (inf before the first)."""
        return math.inf if math.isnan(self.last_fresh) else now - self.last_fresh

    def check(self, now: float) -> str | None:
        """``"up"`` or ``"lost"`` when the state changes at ``now``, else None."""
        fresh = self.age(now) <= self.timeout
        if fresh and not self.up:
            self.up = self.ever_up = True
            return "up"
        if not fresh and self.up:
            self.up = False
            self.losses += 1
            return "lost"
        return None


class LinkWatchdog:
    """Two-sided heartbeat of a link: publishes ``heartbeat/<own>`` every period and watches ``heartbeat/<peer>``.

    The thread wakes once per ``period`` [s] on an absolute schedule; each wake sends a beat and checks the
    peer, so a loss is reported at most ``timeout + period`` after the peer's last fresh beat (the detection
    bound), plus the watchdog's own scheduling delays since that beat, which are measured and kept with each
    detection (:attr:`detections`). A wake more than a period late (this process itself was stalled) sends
    but does not judge: the peer's beats of the stall are still queued, and a stalled station must not
    declare its healthy peer lost.
    ``on_change(state, detection)`` is called from the thread with ``"up"`` or ``"lost"``.
    ``frame()`` gives the newest VSS frame the station handled (sent in the beat). ``info`` (a small dict)
    goes with every beat as a JSON attachment (the VSS says its clock mode: ``{"clock": "lockstep"}``); the
    peer's arrives in :attr:`peer_info` and, when it changes, in ``on_peer_info(info)``.
    """

    def __init__(
        self,
        session,
        rig: str,
        own: str,
        peer: str,
        *,
        period: float,
        timeout: float,
        on_change: Callable[[str, Detection | None], None] | None = None,
        frame: Callable[[], int] = lambda: 0,
        info: dict | None = None,
        on_peer_info: Callable[[dict], None] | None = None,
    ):
        if not 0 < period < timeout:
            raise ValueError(f"heartbeat period {period} s and timeout {timeout} s: expected 0 < period < timeout")
        self.rig, self.own, self.peer = rig, own, peer
        self.period = period
        self.monitor = HeartbeatMonitor(timeout)
        self.detections: list[Detection] = []
        self.sent = 0
        self.peer_hears_us = False
        self._on_change = on_change
        self._frame = frame
        self._own_delay = 0.0
        self._info = json.dumps(info, separators=(",", ":")).encode() if info else None
        self._on_peer_info = on_peer_info
        self._peer_info_raw: bytes | None = None
        self.peer_info: dict = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._pub = declare_publisher(session, key_expr(rig, f"heartbeat/{own}"))
        self.counters = DecodeCounters()
        self._sub = subscribe_records(
            session,
            key_expr(rig, f"heartbeat/{peer}"),
            "EngageEnable",
            self._beat,
            counters=self.counters,
            attachment=True,
        )
        self._thread = threading.Thread(target=self._run, name=f"heartbeat-{own}", daemon=True)

    @property
    def timeout(self) -> float:
        return self.monitor.timeout

    @property
    def detection_bound(self) -> float:
        return self.monitor.timeout + self.period

    @property
    def up(self) -> bool:
        return self.monitor.up

    def start(self) -> LinkWatchdog:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        for entity in (self._sub, self._pub):
            try:
                entity.undeclare()
            except Exception as exc:  # the session may already be closed
                log.debug("undeclare: %s", exc)

    def _beat(self, record, _raw: bytes, attachment: bytes | None) -> None:
        now = time.monotonic()
        with self._lock:
            if self.monitor.receive(int(record.sequence), now):
                self._own_delay = 0.0
            self.peer_hears_us = bool(record.engage)
            changed = attachment != self._peer_info_raw
            self._peer_info_raw = attachment
        if changed:
            try:
                info = json.loads(attachment) if attachment and len(attachment) <= 512 else {}
            except (ValueError, UnicodeDecodeError):
                info = {}
            self.peer_info = info if isinstance(info, dict) else {}
            if self._on_peer_info:
                self._on_peer_info(self.peer_info)

    def _run(self) -> None:
        beat = signals.EngageEnable(frame_id=self.own)
        next_wake = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            lateness = max(0.0, now - next_wake)
            # A wake more than a period late means this process was stalled (SIGSTOP, swap, a long pause): the
            # peer's beats of that time are still queued, so judge one period later, not now.
            stalled = lateness > self.period
            with self._lock:
                # every delay of ours since the last fresh beat may postpone the detection (docs/zenoh.md)
                self._own_delay += lateness + (self.period if stalled else 0.0)
                last, own_delay = self.monitor.last_fresh, self._own_delay
                change = None if stalled else self.monitor.check(now)
                up = self.monitor.up
            detection = None
            if change == "lost":
                detection = Detection(last, now, own_delay)
                self.detections.append(detection)
            if change and self._on_change:
                try:
                    self._on_change(change, detection)
                except Exception:  # a failing observer must not stop the heartbeat
                    log.exception("heartbeat observer failed")
            self.sent += 1
            beat.sequence = self.sent
            beat.engage = up
            beat.frame = int(self._frame())
            beat.stamp = time.time()
            try:
                self._pub.put(cdr.encode_record(beat), attachment=self._info)
            except Exception as exc:  # a closed session ends the watchdog
                if self._stop.is_set():
                    break
                log.error("heartbeat %s: %s", self.own, exc)
            next_wake = (now if stalled else next_wake) + self.period
            self._stop.wait(max(0.0, next_wake - time.monotonic()))


# ---------------------------------------------------------------------------------------------------------
# Command-line plumbing shared by the stations, and the link check tool
# ---------------------------------------------------------------------------------------------------------

STATIONS = ("vss", "servo_box", "ground")


def auto_profile(station: str, endpoints: list[str]) -> str:
    """``loopback`` when every endpoint is plain TCP, else the station's TLS profile."""
    if station not in STATIONS:
        raise ValueError(f"station {station!r}: expected one of {STATIONS}")
    if endpoints and all(_host_of(e)[0] == "tcp" for e in endpoints):
        return "loopback"
    return station


def add_link_arguments(p, *, listen: str | None = None, connect: str | None = None) -> None:
    """The options every station has: endpoints, profile, certificates, rig name, link settings."""
    if listen is not None:
        p.add_argument("--listen", action="append", metavar="ENDPOINT", help=f"listen endpoint (default {listen})")
    if connect is not None:
        p.add_argument("--connect", action="append", metavar="ENDPOINT", help=f"peer endpoint (default {connect})")
    p.add_argument(
        "--profile",
        default="auto",
        help="Zenoh profile: auto (loopback for tcp/ endpoints, else the station's TLS profile), "
        f"one of {', '.join(PROFILES)}, or a .json5 path",
    )
    p.add_argument("--certs", default=None, help=f"certificate directory (tifs certs; default ${CERTS_ENV})")
    p.add_argument("--rig", default=None, help="rig name in the key expressions (default from zenoh_link.yaml)")
    p.add_argument("--link-config", default=LINK_CONFIG, help="link settings file (default %(default)s)")
    p.set_defaults(link_defaults={"listen": listen, "connect": connect})


def open_from_args(args, station: str, warn: Callable[[str], None] | None = None):
    """(link, settings, rig) from the options of :func:`add_link_arguments`."""
    defaults = getattr(args, "link_defaults", None) or {}
    settings = load_settings(args.link_config)
    rig = check_rig_name(args.rig or settings.rig)
    listen = getattr(args, "listen", None) or ([defaults["listen"]] if defaults.get("listen") else [])
    connect = getattr(args, "connect", None) or ([defaults["connect"]] if defaults.get("connect") else [])
    profile = auto_profile(station, listen + connect) if args.profile == "auto" else args.profile
    link = open_session(profile, listen=listen, connect=connect, certs=args.certs, warn=warn)
    return link, settings, rig


def run_station(args, station: str, prog: str, body: Callable[..., int], warn: Callable[[str], None]) -> int:
    """Open the station's session from its options, run ``body(link, settings, rig)``, always close it.

    A configuration the link rules refuse ends here with one line on stderr and status 2.
    """
    try:
        link, settings, rig = open_from_args(args, station, warn=warn)
    except LinkSecurityError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    try:
        return body(link, settings, rig)
    finally:
        link.close()


class StopFlag:
    """Set by SIGINT or SIGTERM, so a station leaves through its ``finally`` and closes its session."""

    def __init__(self):
        self.event = threading.Event()
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, lambda *_: self.event.set())

    def wait(self, timeout: float | None = None) -> bool:
        return self.event.wait(timeout)

    def is_set(self) -> bool:
        return self.event.is_set()
