"""The README's two-host set-up flown between the network namespaces of :mod:`helpers.netns`: the servo box on
host B, the rig and the telemetry downlink on host A, the ground station on host C, over mutual TLS with a
certificate set of ``tifs certs`` naming the hosts' addresses, each station holding only its own pair.

:class:`TwoHostFlight` starts the stations with the README's commands (endpoints given as addresses), flies
one rig run, lets a test put faults on the links meanwhile, stops everything and collects what each station
said: the rig's summary and bag, the box's events, the downlink's counters, the ground station's report and
its bag. Nothing here asserts; the tests and the long trials do.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from helpers.netns import Lab

ROOT = Path(__file__).resolve().parents[2]
TIFS = str(Path(sys.executable).parent / "tifs")  # the `tifs` command of this venv, as a user types it
SERVO_PORT, DOWNLINK_PORT, RELAY_PORT = 7447, 7448, 7449
# the README's downlink channels (docs/zenoh.md, step 6)
CHANNELS = (
    "tifs.q,model_tcg.q,tifs.n_z,model_tcg.n_z,tifs.alpha,tifs.airspeed,"
    "servo.elevator.position,servo.direct_lift_flap.position"
)
STATION_FILES = {
    "vss": ("vss.pem", "vss.key"),
    "box": ("servo_box.pem", "servo_box.key"),
    "ground": ("ground.pem", "ground.key"),
}


def make_certificates(out: Path) -> dict[str, Path]:
    """``tifs certs`` with the hosts' addresses, then one directory per station holding ``ca.pem`` and that
    station's own pair only (README, step 1); returns role -> directory."""
    issued = out / "issued"
    hosts = ["--vss-host", Lab.address("vss", "s0"), "--vss-host", Lab.address("vss", "g0"),
             "--servo-box-host", Lab.address("box"), "--ground-host", Lab.address("ground")]  # fmt: skip
    subprocess.run([TIFS, "certs", "--out", str(issued), *hosts], cwd=ROOT, check=True, capture_output=True, text=True)
    dirs = {}
    for role, files in STATION_FILES.items():
        d = out / role
        d.mkdir(parents=True)
        for name in ("ca.pem", *files):
            shutil.copy2(issued / name, d / name)
        dirs[role] = d
    return dirs


class Proc:
    """A station's process in its namespace, its output read line by line (JSON lines parsed) with the
    monotonic time each line was read."""

    def __init__(self, lab: Lab, role: str, name: str, argv: list[str], env: dict, log: Path, stdin: bool = False):
        self.name = name
        self.log_path = log
        self.lines: list[tuple[float, Any]] = []
        self._cond = threading.Condition()
        self.popen = lab.popen(
            role,
            argv,
            cwd=ROOT,
            env=env,
            text=True,
            bufsize=1,
            stdin=subprocess.PIPE if stdin else subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        self._reader = threading.Thread(target=self._read, name=f"read-{name}", daemon=True)
        self._reader.start()

    def _read(self) -> None:
        with open(self.log_path, "w") as log:
            for line in self.popen.stdout:
                log.write(line)
                log.flush()
                try:
                    item: Any = json.loads(line)
                except ValueError:
                    item = line.rstrip("\n")
                with self._cond:
                    self.lines.append((time.monotonic(), item))
                    self._cond.notify_all()

    def events(self, name: str | None = None) -> list[dict]:
        with self._cond:
            out = [x for _, x in self.lines if isinstance(x, dict)]
        return [e for e in out if name is None or e.get("event") == name]

    def wait_event(self, name: str, timeout: float, after: int = 0) -> dict:
        """The first event ``name`` after the first ``after`` such events; RuntimeError if it does not come."""
        end = time.monotonic() + timeout
        with self._cond:
            while True:
                found = [x for _, x in self.lines if isinstance(x, dict) and x.get("event") == name]
                if len(found) > after:
                    return found[after]
                if self.popen.poll() is not None and not self._reader.is_alive():
                    raise RuntimeError(f"{self.name} exited ({self.popen.returncode}) before {name}:\n{self.tail()}")
                if time.monotonic() > end:
                    raise RuntimeError(f"{self.name}: no {name} within {timeout:g} s:\n{self.tail()}")
                self._cond.wait(0.2)

    def wait_text(self, fragment: str, timeout: float) -> float:
        """The time the first output line containing ``fragment`` was read."""
        end = time.monotonic() + timeout
        with self._cond:
            while True:
                for t, x in self.lines:
                    if isinstance(x, str) and fragment in x:
                        return t
                if self.popen.poll() is not None and not self._reader.is_alive():
                    raise RuntimeError(f"{self.name} exited before {fragment!r}:\n{self.tail()}")
                if time.monotonic() > end:
                    raise RuntimeError(f"{self.name}: no {fragment!r} within {timeout:g} s:\n{self.tail()}")
                self._cond.wait(0.2)

    def tail(self, n: int = 30) -> str:
        with self._cond:
            return "\n".join(str(x) for _, x in self.lines[-n:])

    def request(self, line: str) -> None:
        self.popen.stdin.write(line + "\n")
        self.popen.stdin.flush()

    def stop(self, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        if self.popen.poll() is None:
            self.popen.send_signal(sig)
        try:
            self.popen.wait(timeout)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.popen.wait(10)
        self._reader.join(10)
        return self.popen.returncode


@dataclass
class FlightResult:
    rig_status: int
    summary: dict
    rig_output: str
    box_events: list[dict]
    ground_stopped: dict
    ground_frames: list[int]
    ground_values: dict[int, list[float]]
    ground_times: dict[int, float]
    downlink: dict
    rig_bag: RigBag
    relay: dict | None = None
    phases: list[dict] = field(default_factory=list)
    bridge_link_lost: list[float] = field(default_factory=list)  # [s] wall clock, from the bridge's log
    wall_minus_monotonic: float = 0.0

    @property
    def servo_link_lost_at(self) -> float:
        """When either end first saw the servo link lost [s, wall clock] (the box's events are on the shared
        monotonic clock; the bridge logs with ROS wall-clock stamps)."""
        box = [e["t"] + self.wall_minus_monotonic for e in self.box("vss_link_lost")]
        return min(box + self.bridge_link_lost, default=math.inf)

    def box(self, name: str) -> list[dict]:
        return [e for e in self.box_events if e.get("event") == name]

    def trips(self) -> list[dict]:
        """The rig's /vss/status history entries in the tripped state."""
        return [s for s in self.summary.get("status_history", []) if s["state"] == 2]

    def bridge(self) -> dict:
        return (self.summary.get("diagnostics") or {}).get("zenoh_servo_bridge") or {}


class TwoHostFlight:
    """One flight of the three stations. ``relay_delay``: the bridge dials a delay relay on host B instead of
    the box itself (50 ms one way: :mod:`helpers.delay_relay`)."""

    def __init__(
        self,
        lab: Lab,
        certs: dict[str, Path],
        out: Path,
        *,
        duration: float = 6.0,
        relay_delay: float | None = None,
        relay_off: bool = False,
        scenario: str = "elevator_step",
    ):
        self.lab, self.certs, self.out = lab, certs, out
        self.duration, self.scenario = duration, scenario
        self.relay_delay, self.relay_off = relay_delay, relay_off
        self.phases: list[dict] = []
        out.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, Proc] = {}

    def env(self, role: str) -> dict:
        env = dict(os.environ)
        env["TIFS_ZENOH_CERTS"] = str(self.certs[role])
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["PYTHONUNBUFFERED"] = "1"
        return env

    def _start(self, role: str, name: str, argv: list[str], stdin: bool = False) -> Proc:
        p = Proc(self.lab, role, name, argv, self.env(role), self.out / f"{name}.log", stdin)
        self.procs[name] = p
        return p

    @property
    def servo_endpoint(self) -> str:
        port = RELAY_PORT if self.relay_delay is not None else SERVO_PORT
        return f"tls/{Lab.address('box')}:{port}"

    def start_stations(self) -> None:
        """Host B's box (and relay), host A's downlink (up through its lifecycle), host C's ground station,
        in the README's order; returns once the ground station is subscribed to the downlink."""
        from node_harness import ros2_run

        py = sys.executable
        box_cmd = [TIFS, "servo-box", "--listen", f"tls/0.0.0.0:{SERVO_PORT}", "--json", "--status-period", "0.2"]
        box = self._start("box", "servo_box", box_cmd)
        box.wait_event("ready", 60)
        if self.relay_delay is not None:
            relay_cmd = [py, str(ROOT / "test" / "helpers" / "delay_relay.py"), "--listen",
                         f"{Lab.address('box')}:{RELAY_PORT}", "--to", f"127.0.0.1:{SERVO_PORT}",
                         "--delay", str(self.relay_delay), *(["--off"] if self.relay_off else [])]  # fmt: skip
            relay = self._start("box", "delay_relay", relay_cmd)
            relay.wait_event("ready", 30)
        # README step 6: `ros2 run tifs_vss telemetry_downlink` runs this executable
        downlink = [ros2_run("telemetry_downlink"), "--ros-args", "-p", f"listen:=tls/0.0.0.0:{DOWNLINK_PORT}",
                    "-p", f"channels:={CHANNELS}"]  # fmt: skip
        self._start("vss", "telemetry_downlink", downlink)
        console = self._start(
            "vss",
            "console",
            [py, str(ROOT / "test" / "helpers" / "lifecycle_console.py"), "telemetry_downlink"],
            stdin=True,
        )
        console.wait_event("active", 120)
        ground_cmd = [TIFS, "ground", "--connect", f"tls/{Lab.address('vss', 'g0')}:{DOWNLINK_PORT}",
                      "--record", str(self.out / "ground_bag"), "--web", "--json"]  # fmt: skip
        ground = self._start("ground", "ground", ground_cmd)
        ground.wait_event("ready", 60)
        console.request("diag downlink.ground_subscribed=True")
        diag = console.wait_event("diag", 90)
        if diag["values"].get("downlink.ground_subscribed") != "True":
            raise RuntimeError(f"the ground station did not subscribe to the downlink: {diag}")

    def start_rig(self) -> Proc:
        rig_cmd = [TIFS, "rig", "--scenario", self.scenario, "--duration", f"{self.duration:g}",
                   "--servos", f"zenoh:{self.servo_endpoint}", "--out", str(self.out / "rig")]  # fmt: skip
        return self._start("vss", "rig", rig_cmd)

    # -- faults while flying ------------------------------------------------------------------------------
    def box_frame(self) -> int:
        """The newest frame the box reported (its status line, every 0.2 s)."""
        status = self.procs["servo_box"].events("status")
        return -1 if not status or status[-1]["frame"] is None else int(status[-1]["frame"])

    def rig_done(self) -> bool:
        return self.procs["rig"].popen.poll() is not None

    def wait_frame(self, k: int, timeout: float = 300.0) -> bool:
        """Until the box has stepped frame ``k`` (False if the rig ended first)."""
        end = time.monotonic() + timeout
        while self.box_frame() < k:
            if self.rig_done() or time.monotonic() > end:
                return False
            time.sleep(0.05)
        return True

    def phase(self, name: str, apply, remove, *, frames: int = 0, seconds: float = 0.0, **counters) -> dict:
        """Fly with a fault: ``apply()``, hold for ``seconds`` of wall time and ``frames`` frames of the box
        (whichever is later; the rig may end first), ``remove()``. Kept with its wall-clock span and the
        servo link's bytes, for :func:`phase_table`."""
        link0 = self.lab.link_bytes("box", "s0")
        k0 = self.box_frame()
        t0, m0 = time.time(), time.monotonic()
        apply()
        end = time.monotonic() + seconds
        while time.monotonic() < end and not self.rig_done():
            time.sleep(0.02)
        if frames:
            self.wait_frame(k0 + frames, timeout=max(60.0, 2.0 * frames))
        extra = {key: f() for key, f in counters.items()}  # before the fault is removed (its counters)
        remove()
        t1, m1 = time.time(), time.monotonic()
        link1 = self.lab.link_bytes("box", "s0")
        ph = {
            "name": name,
            "t0": t0,
            "t1": t1,
            "m0": m0,
            "m1": m1,
            "box_frame0": k0,
            "box_frame1": self.box_frame(),
            "box_rx_bytes": link1["rx_bytes"] - link0["rx_bytes"],
            "box_tx_bytes": link1["tx_bytes"] - link0["tx_bytes"],
            **extra,
        }
        self.phases.append(ph)
        return ph

    def wait_box_event(self, name: str, since: float, timeout: float = 60.0) -> dict | None:
        """The box's first event ``name`` after monotonic time ``since``, while the rig flies (None if not)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end and not self.rig_done():
            found = [e for e in self.procs["servo_box"].events(name) if e["t"] > since]
            if found:
                return found[0]
            time.sleep(0.05)
        return None

    def relay_signal(self, on: bool) -> None:
        self.procs["delay_relay"].popen.send_signal(signal.SIGUSR2 if on else signal.SIGUSR1)

    def finish(self, rig_timeout: float = 400.0) -> FlightResult:
        """Wait for the rig to end, then stop the ground station, the downlink (its counters first), the
        relay and the box, and collect what each said."""
        rig = self.procs["rig"]
        try:
            rig.popen.wait(rig_timeout)
        except subprocess.TimeoutExpired:
            rig.stop(signal.SIGINT, 60)
        rig.stop()
        ground = self.procs["ground"]
        ground.stop(signal.SIGINT)
        console = self.procs["console"]
        asked = len(console.events("diag"))
        console.request("diag")
        downlink = console.wait_event("diag", 30, after=asked)["values"] or {}
        console.popen.stdin.close()
        console.stop(signal.SIGTERM)
        self.procs["telemetry_downlink"].stop(signal.SIGINT)
        relay = None
        if "delay_relay" in self.procs:
            self.procs["delay_relay"].stop(signal.SIGTERM)
            relay = (self.procs["delay_relay"].events("stopped") or [None])[0]
        box = self.procs["servo_box"]
        box.stop(signal.SIGTERM)
        (self.out / "phases.json").write_text(json.dumps(self.phases, indent=1))
        summary_path = self.out / "rig" / "summary.json"
        summary = json.loads(summary_path.read_text()) if summary_path.exists() else {}
        frames, values, times = read_ground_bag(self.out / "ground_bag")
        return FlightResult(
            rig_status=rig.popen.returncode,
            summary=summary,
            rig_output=rig.tail(200),
            box_events=box.events(),
            ground_stopped=(ground.events("stopped") or [{}])[0],
            ground_frames=frames,
            ground_values=values,
            ground_times=times,
            downlink=downlink,
            rig_bag=read_rig_bag(summary.get("bag")),
            relay=relay,
            phases=list(self.phases),
            bridge_link_lost=bridge_link_losses(self.out / "rig" / "logs" / "zenoh_servo_bridge.log"),
            wall_minus_monotonic=time.time() - time.monotonic(),
        )

    def close(self) -> None:
        """Kill what is left of the flight: its stations and anything they left in the namespaces."""
        for p in reversed(list(self.procs.values())):
            if p.popen.poll() is None:
                p.stop(signal.SIGKILL, 10)
        self.lab.stop_all()


def bridge_link_losses(log: Path) -> list[float]:
    """Wall-clock stamps [s] of the bridge's "servo link lost" log lines (``[ERROR] [<stamp>] [node]: ...``)."""
    if not log.exists():
        return []
    out = []
    for line in log.read_text(errors="replace").splitlines():
        if "servo link lost" in line and line.startswith("[ERROR] ["):
            out.append(float(line.split("]", 2)[1].lstrip(" [")))
    return out


def read_ground_bag(path: Path) -> tuple[list[int], dict[int, list[float]], dict[int, float]]:
    """Frames (in the order recorded), values and receive times [s, wall clock] of the ground station's bag,
    read by rosbags."""
    from rosbags.highlevel import AnyReader

    frames, values, times = [], {}, {}
    if not path.exists():
        return frames, values, times
    with AnyReader([path]) as reader:
        for c, t, raw in reader.messages():
            m = reader.deserialize(raw, c.msgtype)
            frames.append(int(m.frame))
            values[int(m.frame)] = [float(v) for v in m.values]
            times[int(m.frame)] = t * 1e-9
    return frames, values, times


@dataclass
class RigBag:
    """What the rig's own bag recorded: frames of each topic with their publish times [s, wall clock], and the
    pitch rate q of /tifs/state (the downlink's first channel) by frame.

    Publish times, not log times: a lockstep rig records in simulated time (``tifs record --use-sim-time``),
    while the faults, the ground station's bag and the stations' logs are on the wall clock. The publish
    time is the DDS source timestamp the recorder keeps beside each message, stamped by the publisher's
    wall clock (one machine: the same clock in every namespace)."""

    times: dict[str, dict[int, float]]
    q: dict[int, float]
    tripped_at: float = math.inf  # [s] when the first tripped /vss/status was published

    def frames(self, topic: str) -> set[int]:
        return set(self.times.get(topic, {}))

    def servo_round_trips(self, t0: float = -1.0, t1: float = 1e300) -> list[float]:
        """Engage-enable[k] published to servo[k] published [s], for the frames whose enable was published in
        [t0, t1]: the servo path, a DDS hop + bridge + link + box (what the airframe waits for)."""
        en, sv = self.times.get("/vss/engage_enable", {}), self.times.get("/vss/servo_states", {})
        return sorted(sv[k] - t for k, t in en.items() if k in sv and t0 <= t <= t1)

    def frames_in(self, t0: float, t1: float, topic: str = "/tifs/state") -> int:
        return sum(1 for t in self.times.get(topic, {}).values() if t0 <= t <= t1)


def read_rig_bag(bag_path: str | None) -> RigBag:
    """The rig's bag read by the mcap library's own reader and ROS 2 decoder (rosbags gives log times only)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from tifs_msgs.msg import VssStatus

    times: dict[str, dict[int, float]] = {}
    q: dict[int, float] = {}
    tripped_at = math.inf
    if not bag_path or not Path(bag_path).exists():
        return RigBag(times, q)
    for path in Path(bag_path).glob("*.mcap"):
        with open(path, "rb") as fh:
            for _, channel, msg, m in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                k, t = int(m.frame), msg.publish_time * 1e-9
                seen = times.setdefault(channel.topic, {})
                seen[k] = min(t, seen.get(k, t))  # a lockstep resend keeps the first
                if channel.topic == "/tifs/state":
                    q.setdefault(k, float(m.q))
                elif channel.topic == "/vss/status" and m.state == VssStatus.STATE_TRIPPED:
                    tripped_at = min(tripped_at, t)
    return RigBag(times, q, tripped_at)
