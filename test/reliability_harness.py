"""Fault injection into the running VSS graph: one rig kept up, trials cycled (test_reliability_faults.py).

Every node of ``config/rig.yaml`` runs as its own process (started by :class:`tifs_vss.rig.bringup.Rig`, as ``tifs rig``
starts them) over real DDS on loopback. A trial is one short engaged flight in lockstep:

1. **New flight** without new processes: every node is deactivated (the airframe first, so no frame is in
   flight) and activated again in the rig's order (the airframe last, held at frame 0). Activation resets
   every block and frame synchronizer, so each trial flies the same first seconds of the scenario.
2. **Engage** at ``ENGAGE_FRAME`` and release the frame master.
3. **Fault** at a random engaged frame, on one node: ``kill`` (SIGKILL), ``stop`` (SIGSTOP, SIGCONT after
   ``FREEZE`` s), ``flood`` (a babbling idiot: every input topic of the node replayed at the highest rate one
   process can publish, the latest genuine sample of each, for ``FLOOD`` s) or ``clock_step`` (the node's
   system clock stepped back by ``CLOCK_STEP`` s, as an NTP step does; through ``clock_step_shim.c``).
4. **Measure** the wall time from the fault to the disengage: the first ``/vss/servo_states`` with
   ``vss_engaged`` false (the servos back on the safety pilot), the first tripped ``/vss/status`` and its cause.
   When the servo emulator itself is the faulty node, the disengage is the trip and the airframe's fall-back
   to the safety pilot's controls (its servo input lost).
5. **No automatic re-engagement**: the fault is removed (SIGCONT; a killed node restarted, configured and
   activated mid-flight; the flood stopped) and the node's outputs are watched until they are fresh again
   (advancing with the frame master's frames) -- the VSS must stay tripped and the servos on the safety pilot
   through ``PROOF_FRAMES`` fresh frames. Then ``/vss/reset_trip`` and a new ``/vss/engage`` must engage
   again: a latched trip, not a broken graph.

Detection is the project's own (frame ages, the engage-enable heartbeat, the safety trip's frame watchdog):
a killed process stays in the DDS graph for its lease (about 20 s), far longer than any time measured here.

Usable outside pytest: ``python test/reliability_harness.py --trials 2 --nodes gust_estimator --faults stop``.
"""

from __future__ import annotations

import argparse
import io
import json
import math
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tifs_vss.core.contract import patch_panel
from tifs_vss.core.contract.config import Section
from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.rig import bringup as rig_mod
from tifs_vss.rig import description as rig_description
from tifs_vss.rig import processes as rig_processes

HERE = Path(__file__).resolve().parent
SHIM_SOURCE = HERE / "clock_step_shim.c"
NODES = (
    "feel_system",
    "model_computer",
    "model_following",
    "gust_estimator",
    "servo_emulator",
    "safety_trip",
    "airframe",
    "pilot_source",
)
FAULTS = ("kill", "stop", "flood", "clock_step")
ENGAGE_FRAME = 20
FREEZE = 5.0  # [s] SIGSTOP to SIGCONT: longer than every bound (3.4 s), so a detection never races the thaw
FLOOD = 2.0  # [s]
CLOCK_STEP = -600.0  # [s] the system clock stepped back ten minutes
PROOF_FRAMES = 50  # fresh frames of the faulty node's outputs with the VSS still tripped
# long mode: clean flights with a false disengage under load accepted, at most this fraction of the flights flown
# (each one recorded, printed and counted; CI accepts none)
REFLY_BOUND = 0.02
HOLD = 10**6  # frame the master is released to (the trial ends long before)


def build_shim(out_dir: Path) -> Path | None:
    """Compile clock_step_shim.c with the system C compiler; None if there is none."""
    import shutil

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    lib = out_dir / "clock_step_shim.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", str(lib), str(SHIM_SOURCE), "-ldl", "-lpthread"], check=True)
    return lib


@dataclass
class Bounds:
    """Fault-to-disengage bounds in lockstep [s], from the configured staleness limits (docs/reliability.md)."""

    stall_timeout: float  # config/nodes.yaml: a started frame waits this long for a missing input
    poll_period: float  # the stall timer's period: max(0.02, min(0.25, stall_timeout / 4)) (nodes/framework/)
    stale_after_frames: int  # config/safety.yaml: an input this many frames old trips
    heartbeat_timeout_frames: int  # config/servos.yaml: the servos revert after this many frames
    frame_watchdog: float  # the safety trip's frame watchdog (nodes/safety_trip.py)
    frame_time: float = 0.1  # [s] allowance per frame while degraded (10 ms nominal; the chain is 20-60 ms here)

    @classmethod
    def from_config(cls) -> Bounds:
        nodes = Section.open("nodes.yaml").raw("/**")["ros__parameters"]
        stall = float(nodes["stall_timeout"])
        safety = Section.open("safety.yaml").raw("inputs")
        stale = min(int(v["stale_after_frames"]["value"]) for v in safety.values())
        servos = Section.open("servos.yaml").raw("heartbeat_timeout_frames")["value"]
        from tifs_vss.nodes.safety_trip import SafetyTripNode

        watchdog = next(s.default for s in SafetyTripNode.PARAMETERS if s.name == "frame_watchdog")
        return cls(stall, max(0.02, min(0.25, stall / 4)), stale, int(servos), float(watchdog))

    def stall(self) -> float:
        """One lockstep stall: a started frame waits stall_timeout for the missing input, noticed by the next
        tick of the stall timer."""
        return self.stall_timeout + self.poll_period

    def data_age(self) -> float:
        """A node's data stops. Its consumers wait one stall; a node downstream of a consumer may wait a second
        stall in series (its frame starts only when the consumer's delayed output arrives: the airframe's stall
        on the servo states, then the safety trip's on the same input). Then the age grows, one frame per
        ``frame_time`` at most, to the stale limit (or the heartbeat timeout of the servos)."""
        frames = max(self.stale_after_frames, self.heartbeat_timeout_frames) + 1
        return 2 * self.stall() + frames * self.frame_time

    def heartbeat(self) -> float:
        """The safety trip stops: the servos wait (at most two stalls, as above) and revert on the missing
        heartbeat after heartbeat_timeout_frames."""
        return 2 * self.stall() + (self.heartbeat_timeout_frames + 1) * self.frame_time

    def master(self) -> float:
        """The frame master stops: no frame anywhere; the safety trip's frame watchdog trips after
        frame_watchdog (its timer ticks at most every 50 ms) and sends engage = false at once; the servos
        revert when their own stall on the missing frame ends."""
        return self.frame_watchdog + 0.05 + self.stall() + self.frame_time

    def flood(self, duration: float = FLOOD) -> float:
        """A flood on a node's inputs overflows the readers' queues (keep-last 100): genuine samples are lost
        while it lasts, and each loss trips by data age. The trip comes within the data-age bound of the last
        lost sample, so at most the flood's duration plus that bound after its start -- provided the frames still
        advance at the 10 frames/s the data-age bound allows: a flood that starves the CPU (the babbler and every
        subscriber of the flooded topics on two cores) slows them below that, and no configuration bounds it."""
        return duration + self.data_age()

    def for_fault(self, node: str, fault: str) -> float:
        """The bound of one trial [s]; a clock step must not disengage at all (inf: no bound to meet)."""
        if fault == "clock_step":
            return math.inf
        return self.flood() - self.data_age() + self.for_node(node) if fault == "flood" else self.for_node(node)

    def for_node(self, node: str) -> float:
        if node == "airframe":
            return self.master()
        if node == "safety_trip":
            return self.heartbeat()
        return self.data_age()


@dataclass
class Trial:
    node: str
    fault: str
    bound_s: float = math.nan  # the stated bound for this node and fault (Bounds.for_fault)
    fault_frame: int = -1
    disengage_s: float = math.nan  # fault to the servos on the safety pilot (or the trip, see above)
    disengage_frame: int = -1  # the first disengaged servo state's frame (the frame master's, see above)
    trip_s: float = math.nan  # fault to the first tripped /vss/status
    trip_frame: int = -1
    cause: int = -1
    message: str = ""
    tripped: bool = False
    stayed_tripped_frames: int = 0  # fresh frames of the node's outputs watched with the VSS still tripped
    reengaged_without_reset: bool = False
    fresh_again: bool = False
    reset_and_engage: bool = False
    flight_unaffected: bool | None = None  # flood / clock step without a trip: err equal to a clean flight
    published: int = 0  # flood: messages published
    timers_alive: bool | None = None  # clock step: the node's /diagnostics kept their period after the step
    wall_s: float = math.nan  # the whole trial, new flight to re-engagement
    attempts: int = 1  # flights needed to be engaged at the fault frame (engaged_flight)
    reflown: list[str] = field(default_factory=list)  # why each clean flight before the fault failed (a problem)
    max_input_age: int = -1  # flood / clock step without a disengage: the oldest input any node used [frames]
    notes: list[str] = field(default_factory=list)
    commit: str = ""  # the code flown (git HEAD, "+" if the tree had changes); empty in trials flown before it
    freeze_s: float = math.nan  # stop: SIGSTOP to SIGCONT [s] (FREEZE; nan in trials flown before it was kept)


class Observer:
    """This process's view of the graph: the last frame of every topic; the status, servo and frame-master
    histories with their receive times come from a :class:`Probe` process.

    Why a probe: this process subscribes to every topic (about 1500 messages/s) in one Python executor; on a
    loaded machine it falls behind by up to a queue depth (100 frames, seconds), and its receive times would
    measure its own lag. The probe takes three topics, with the EventsExecutor, and stamps each message with
    CLOCK_MONOTONIC, which is one clock for every process of the host."""

    def __init__(self, client: Any, env: dict[str, str] | None = None):
        from tifs_vss.io import convert
        from tifs_vss.nodes.framework import message_type, topic_qos

        self.convert = convert
        self.lock = threading.Lock()
        self.panel = patch_panel.default()
        self.last: dict[str, tuple[int, float]] = {}  # prefix -> (frame, monotonic receive time)
        self.latest_msg: dict[str, Any] = {}
        self.status: list[tuple[float, Any]] = []  # (receive time, VssStatus record)
        self.servo: list[tuple[float, int, bool]] = []
        self.err: dict[int, tuple] = {}
        self.keep: set[str] = set()  # prefixes whose messages are kept by frame (first of each frame)
        self.kept_tifs: dict[int, float] = {}  # frame -> receive time of the frame master's tifs
        self.kept: dict[str, dict[int, Any]] = {}
        self.probed: dict[str, dict[int, dict]] = {}  # the probe's tifs and servo lines by frame (first of each)
        self.begun: set[str] = set()  # topics whose samples of the present flight have begun (_begun)
        self.cleared_at = -math.inf  # CLOCK_MONOTONIC of the last clear(): every node inactive
        for prefix, t in self.panel.topics.items():
            if t.source == "patch":
                continue
            client.subscribe(t.topic, message_type(prefix), lambda m, p=prefix: self._on(p, m), topic_qos(prefix))
        self.probe = Probe(self, env if env is not None else dict(os.environ))

    def _begun(self, key: str, k: int, received: float | None = None) -> bool:
        """After :meth:`clear` (a new flight) a topic counts again only from a sample of one of the new flight's
        first frames (before ENGAGE_FRAME). Samples of the last flight still queued in this process (which lags
        on a loaded machine) are later frames of that flight: frame 620 read after the clear passed for the new
        flight's, and a fault meant for frame 80 was injected at frame 21. A probe line also counts if the probe
        received it after the clear (``received``, CLOCK_MONOTONIC): every node was inactive then, so it is of the
        new flight. The new publishers of a flight may match the probe only after its first frames (an idle
        machine flies 20 lockstep frames in a fraction of a second): by frame alone the probe never began, and a
        whole flight's servo and TIFS lines were dropped."""
        if key not in self.begun and (k < ENGAGE_FRAME or (received is not None and received > self.cleared_at)):
            self.begun.add(key)
        return key in self.begun

    def _on(self, prefix: str, msg: Any) -> None:
        now = time.monotonic()
        k = int(msg.frame)
        with self.lock:
            if not self._begun(prefix, k):
                return
            self.latest_msg[prefix] = msg
            if prefix in self.keep:
                self.kept.setdefault(prefix, {}).setdefault(k, msg)
            old = self.last.get(prefix)
            if old is None or k > old[0] or k < old[0] - 50:  # a new flight starts again at frame 0
                self.last[prefix] = (k, now)
            if prefix == "err":
                self.err.setdefault(k, (msg.e_q, msg.e_alpha, msg.e_theta, msg.e_n_z, msg.e_p, msg.e_beta))

    def on_probe(self, d: dict[str, Any]) -> None:
        """One line of the probe: a status, servo-state or frame-master message and its receive time."""
        from tifs_vss.core.contract import signals

        t, k, p = float(d["t"]), int(d["k"]), d["p"]
        with self.lock:
            if not self._begun(f"probe {p}", k, t):
                return
            if p == "tifs":
                self.kept_tifs.setdefault(k, t)
                self.probed.setdefault("tifs", {}).setdefault(k, d)
            elif p == "servo":
                self.probed.setdefault("servo", {}).setdefault(k, d)
                if not self.servo or k != self.servo[-1][1]:  # re-sends once
                    self.servo.append((t, k, bool(d["engaged"])))
            elif p == "vss" and (not self.status or k != self.status[-1][1].frame):
                fields = {f: d[f] for f in ("state", "cause", "trip_frame", "message", "signal")}
                self.status.append((t, signals.VssStatus(frame=k, **fields)))

    def close(self) -> None:
        self.probe.close()

    def frame(self, prefix: str = "tifs") -> int:
        with self.lock:
            return self.last.get(prefix, (-1, 0.0))[0]

    def clear(self) -> None:
        """Forget the last flight; called with every node inactive (FaultGraph.new_flight)."""
        with self.lock:
            self.cleared_at = time.monotonic()
            self.begun.clear()
            self.last.clear()
            self.status.clear()
            self.servo.clear()
            self.err.clear()
            self.kept.clear()
            self.kept_tifs.clear()
            self.probed.clear()

    def story(self) -> str:
        """The status changes seen so far, one line each (for error messages)."""
        lines, last = [], None
        with self.lock:
            for _t, s in self.status:
                if (s.state, s.message) != last:
                    lines.append(f"  frame {s.frame}: state {s.state}: {s.message}")
                    last = (s.state, s.message)
        return "\n".join(lines[-12:])

    def engaged_now(self) -> bool:
        with self.lock:
            return bool(self.status) and self.status[-1][1].state == 1

    def first_status_after(self, t0: float, state: int) -> tuple[float, Any] | None:
        with self.lock:
            return next(((t, s) for t, s in self.status if t >= t0 and s.state == state), None)

    def first_frame_without_servo(self, t0: float, frame_after: int, settle: float = 0.5) -> tuple[float, int] | None:
        """The first frame master's frame k > frame_after received after t0 whose servo[k-1] never came: the
        airframe integrated without the servo states, on the safety pilot's controls (nodes/airframe.py).
        Only frames received ``settle`` s ago or earlier count: servo[k-1] reached the airframe before tifs[k]
        left it, but may reach this observer after tifs[k] (two topics, no order between them)."""
        now = time.monotonic()
        with self.lock:
            servo_frames = {k for _t, k, _e in self.servo}
            tifs = sorted(self.kept_tifs.items())
        for k, t in tifs:
            if k > frame_after and t0 <= t <= now - settle and k - 1 not in servo_frames:
                return t, k
        return None

    def first_servo_disengaged_after(self, t0: float, frame_after: int) -> tuple[float, int] | None:
        with self.lock:
            return next(((t, k) for t, k, e in self.servo if t >= t0 and k > frame_after and not e), None)


class Probe:
    """The timing observer: a process of its own (``--probe``) subscribed to /vss/status, /vss/servo_states
    and /tifs/state, writing one JSON line per message with its CLOCK_MONOTONIC receive time."""

    def __init__(self, observer: Observer, env: dict[str, str]):
        self.observer = observer
        cmd = [sys.executable, __file__, "--probe"]
        self.proc = subprocess.Popen(cmd, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if not line.startswith("probe ready"):
            raise RuntimeError(f"the probe did not start: {line}")
        self.thread = threading.Thread(target=self._read, name="probe-reader", daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            try:
                self.observer.on_probe(json.loads(line))
            except (ValueError, KeyError):
                pass

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()  # the probe exits when its stdin closes
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def probe() -> int:
    """The probe process (see :class:`Probe`); exits when its stdin closes."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from tifs_vss.nodes.framework import message_type, topic_qos

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("reliability_probe")
    out = sys.stdout
    lock = threading.Lock()

    def emit(d: dict[str, Any]) -> None:
        d["t"] = time.monotonic()
        with lock:
            out.write(json.dumps(d) + "\n")
            out.flush()

    def on_vss(m: Any) -> None:
        emit({"p": "vss", "k": m.frame, "state": m.state, "cause": m.cause, "trip_frame": m.trip_frame,
              "message": m.message, "signal": m.signal})  # fmt: skip

    panel = patch_panel.default()
    from tifs_vss.core.contract import signals

    def on_servo(m: Any) -> None:
        ch = {c: [getattr(m, c).position, getattr(m, c).failure] for c in signals.SERVO_CHANNELS}
        emit({"p": "servo", "k": m.frame, "engaged": bool(m.vss_engaged), "ch": ch})

    def on_tifs(m: Any) -> None:
        emit({"p": "tifs", "k": m.frame, "n_z": m.n_z, "beta": m.beta, "p_": m.p, "r": m.r, "airspeed": m.airspeed,
              "qbar": m.dynamic_pressure})  # fmt: skip

    callbacks = {"vss": on_vss, "servo": on_servo, "tifs": on_tifs}
    for prefix, cb in callbacks.items():
        node.create_subscription(message_type(prefix), panel.topics[prefix].topic, cb, topic_qos(prefix))
    executor = EventsExecutor()
    executor.add_node(node)
    threading.Thread(target=lambda: (sys.stdin.read(), rclpy.try_shutdown()), daemon=True).start()
    print("probe ready", flush=True)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except Exception:  # the context shut down under the spin: stdin closed
        pass
    return 0


class FaultGraph:
    """The rig's graph kept up across trials, with the means to inject each fault."""

    def __init__(
        self,
        env: dict[str, str],
        out_dir: Path,
        scenario: str = "elevator_step",
        extra_params: dict | None = None,
        log: Any = None,
    ):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(env)
        self.shift_dir = self.out_dir / "clock_shift"
        self.shift_dir.mkdir(exist_ok=True)
        self.shim = build_shim(self.out_dir)
        if self.shim is not None:
            self.env["LD_PRELOAD"] = str(self.shim)
            self.env["TIFS_CLOCK_SHIFT_DIR"] = str(self.shift_dir)
        self.desc = rig_description.load()
        self.sc = scenario_mod.load(scenario)
        self.log = log or io.StringIO()
        self.rig = rig_mod.Rig(
            self.desc,
            self.sc,
            clock="lockstep",
            out_dir=self.out_dir / "rig",
            record=False,
            extra_params=extra_params or {},
            env=self.env,
            log=self.log,
            layout=rig_description.SEPARATE,  # every node a process of its own: a fault hits one node
        )
        self.observer: Observer | None = None
        self.bounds = Bounds.from_config()
        self.reference_err: dict[int, tuple] | None = None
        self.reflown: list[str] = []  # every clean flight that failed before its fault, and why (engaged_flight)
        self.attempts = 3  # flights a trial may take to be engaged at its fault frame (each failure recorded)

    # -- bring-up and teardown ------------------------------------------------------------------------
    def up(self) -> None:
        self.rig.start()
        self.rig.bring_up()
        self.client = self.rig.client
        self.observer = Observer(self.client, self.env)
        self.wait_frame0(self.desc.timeouts["healthy"])

    def down(self) -> None:
        for name in self.rig.children:
            self.resume(name)
        if self.observer is not None:
            self.observer.close()
        self.rig.stop()

    def __enter__(self) -> FaultGraph:
        try:
            self.up()
        except BaseException:
            self.down()
            raise
        return self

    def __exit__(self, *exc: Any) -> None:
        self.down()

    # -- processes -------------------------------------------------------------------------------------
    def pid(self, name: str) -> int:
        return self.rig.children[name].popen.pid

    def alive(self, name: str) -> bool:
        return self.rig.children[name].poll() is None

    def resume(self, name: str) -> None:
        c = self.rig.children.get(name)
        if c is not None and c.poll() is None:
            self._cont(c.popen.pid)

    @staticmethod
    def _cont(pid: int) -> None:
        try:
            os.kill(pid, signal.SIGCONT)
        except ProcessLookupError:
            pass

    def restart(self, name: str, activate: bool) -> None:
        """A new process for a killed node (the same command line), configured and, if asked, activated."""
        old = self.rig.children[name]
        old.popen.wait(timeout=10)
        old.close()
        spec = self.desc.node(name)
        cmd = rig_description.node_command(self.desc, spec, scenario=self.sc, clock="lockstep")
        log = self.out_dir / "rig" / "logs" / f"{name}.restarted.log"
        self.rig.children[name] = rig_processes.Child(name, [name], cmd, log, self.env)
        c = self.client
        deadline = time.monotonic() + self.desc.timeouts["start"]
        while c.get_state(name, 0.5) != "unconfigured":
            if time.monotonic() > deadline or self.rig.children[name].poll() is not None:
                raise RuntimeError(f"restarted {name} did not come up: {self.rig.children[name].tail()}")
        self.rig.children[name].started = True
        if name == "airframe":
            self.set_hold(0)
        self.transition(name, "configure", "unconfigured", "inactive")
        if activate:
            self.transition(name, "activate", "inactive", "active")

    def set_hold(self, frame: int, patience: float = 20.0) -> None:
        """The frame master's hold_frame; asked again while unanswered: after a restart of the airframe the
        client's cached service client may still be matched only to the dead server (its DDS endpoints linger for
        the lease) and the first request goes nowhere -- the harness errors of airframe kill trials. Idempotent."""
        end = time.monotonic() + patience
        while True:
            ok, why = self.client.set_parameter("airframe", "hold_frame", frame)
            if ok or why != "no answer" or time.monotonic() > end:
                break
        if not ok:
            raise RuntimeError(f"hold_frame {frame}: {why}")

    def step_clock(self, name: str, seconds: float) -> None:
        """Step the system clock (CLOCK_REALTIME) of one node process by ``seconds``."""
        path = self.shift_dir / str(self.pid(name))
        with open(path, "r+b") as f:
            f.write(struct.pack("q", int(seconds * 1e9)))

    # -- flights ---------------------------------------------------------------------------------------
    def new_flight(self) -> float:
        """Every node deactivated and activated again (same processes; a dead one restarted): the flight
        restarts at frame 0. Returns the wait for frame 0 after the frame master's activation [s]."""
        c = self.client
        names = list(self.rig.children)
        for name in names:
            if not self.alive(name):
                self.restart(name, activate=False)
        for name in ["airframe", *[n for n in names if n != "airframe"]]:
            self.transition(name, "deactivate", "active", "inactive")
        self.set_hold(0)
        self._wait_watched_publishers(0)  # the last flight's publishers gone from the graph
        self.observer.clear()
        with c._lock:  # the last flight's reports (a node's frame 57) must not pass for this one's frame 0
            c.diagnostics.clear()
        for name in names:  # the rig's order: the frame master last
            self.transition(name, "activate", "inactive", "active")
        t0 = time.monotonic()
        self.wait_frame0()
        waited = time.monotonic() - t0
        self._wait_watched_publishers(1)
        return waited

    def _wait_watched_publishers(self, n: int, timeout: float = 25.0) -> None:
        """Until the frame and servo topics have ``n`` publishers in the graph (0: the last flight's gone; 1: this
        flight's made, on activation), for at most ``timeout`` s. The flight is held at frame 0 meanwhile, so that
        the observer's volatile subscriptions match before its first frames fly (an idle machine flies 20
        lockstep frames in a fraction of a second, and a topic begun by none of them was never counted in the
        flight). Only a wait, never a failure: a killed node's publisher stays in the graph until its lease ends,
        and the flight's own checks judge what the observer saw."""
        from tifs_vss.rig.graph_client import wait_for

        topics = [self.observer.panel.topics[p].topic for p in ("tifs", "servo")]
        node = self.client.node
        wait_for(lambda: all((node.count_publishers(t) >= 1) == (n >= 1) for t in topics), timeout)

    def transition(self, name: str, transition: str, source: str, target: str, patience: float = 90.0) -> None:
        """Bring a node from ``source`` to ``target`` by ``transition``, by its lifecycle state: a request or an
        answer lost on a loaded machine (no answer in 20 s at load 66) is asked again while the node says it is
        still in ``source``; a refused transition or another state fails at once."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        from tifs_vss.rig.graph_client import TRANSITIONS

        end = time.monotonic() + patience
        req = ChangeState.Request(transition=Transition(id=TRANSITIONS[transition][0]))
        while time.monotonic() < end:
            state = self.client.get_state(name, 5.0)
            if state == target:
                return
            if state is not None and state != source and not state.endswith("ing"):  # "configuring": in progress
                raise RuntimeError(f"{transition} {name}: it is {state}, expected {source} or {target}")
            if state == source:
                resp = self.client.call(ChangeState, f"/{name}/change_state", req, 20.0)
                if resp is not None and not resp.success:
                    why = (self.client.diagnostic(name) or {}).get("message")
                    raise RuntimeError(f"{transition} {name} failed: {why}")
        raise RuntimeError(f"{transition} {name}: no answer from its lifecycle services for {patience:g} s")

    def wait_frame0(self, timeout: float = 30.0) -> None:
        """Every node active, OK and done with frame 0, by its own /diagnostics (the rig's healthy graph). Not by
        this process's subscriptions: they may match a node's new publisher only after it sent frame 0 (the
        graph's subscribers answered the frame master's re-sends first), and miss it for good -- a healthy graph
        reported as one that "did not compute frame 0" (seen at load 50)."""
        from tifs_vss.rig.graph_client import wait_for

        if not wait_for(self.rig.healthy, timeout):
            raise RuntimeError(f"the graph did not compute frame 0:\n{self.rig.unhealthy_report()}")

    def fresh_diagnostic(self, name: str, timeout: float = 5.0) -> dict[str, str]:
        """The node's next /diagnostics report (not the one cached: a killed process's lingers there)."""
        from tifs_vss.rig.graph_client import wait_for

        with self.client._lock:
            self.client.diagnostics.pop(name, None)
        return wait_for(lambda: self.client.diagnostic(name), timeout) or {}

    def engage(self, at_frame: int) -> str:
        from tifs_msgs.srv import Engage

        resp = self.client.call(Engage, "/vss/engage", Engage.Request(station="rig", at_frame=at_frame), 10.0)
        if resp is None or not resp.accepted:
            raise RuntimeError(f"engage refused: {None if resp is None else resp.reason}")
        return resp.reason

    def reset_trip(self, patience: float = 10.0) -> tuple[bool, str]:
        """The reset service; refused while the trip's cause is still present or its dump not yet processed by a
        frame, so asked again for ``patience`` s (an input the fault made stale is fresh again within a few frames
        of its removal; a watchdog's dump is processed by the next frame)."""
        from tifs_msgs.srv import ResetTrip

        end = time.monotonic() + patience
        while True:
            resp = self.client.call(ResetTrip, "/vss/reset_trip", ResetTrip.Request(station="rig"), 10.0)
            got = (False, "no answer") if resp is None else (bool(resp.accepted), resp.reason)
            retry = ("still present", "not yet processed")  # the cause, or a dump the next frame will process
            if got[0] or not any(w in got[1] for w in retry) or time.monotonic() > end:
                return got
            time.sleep(0.2)

    def fly_engaged_to(self, frame: int, timeout: float = 60.0) -> None:
        from tifs_vss.rig.graph_client import wait_for

        self.engage(ENGAGE_FRAME)
        self.set_hold(HOLD)
        ok = wait_for(lambda: self.observer.frame("tifs") >= frame and self.observer.engaged_now(), timeout)
        if not ok:
            raise RuntimeError(f"not engaged by frame {frame}:\n{self.observer.story()}")

    def engaged_flight(self, frame: int, prepare: Any = None, attempts: int = 1, begun: bool = False) -> list[str]:
        """A new flight engaged at ENGAGE_FRAME and flying at ``frame``; ``prepare()`` runs after the new flight's
        frame 0, before the engage (``begun``: the first flight is the one already at frame 0). A clean flight that
        stalls, is refused or trips is a false disengage: never hidden. Each one is recorded with its reason, every
        node's stalls and the load average (``self.reflown``); with ``attempts`` > 1 the flight is flown again (the
        campaign, so that the trial's fault is still measured), and the trial counts it as a problem. Returns this
        call's failures."""
        failures: list[str] = []
        for attempt in range(1, attempts + 1):
            if attempt > 1 or not begun:
                self.new_flight()
            if prepare is not None:
                prepare()
            try:
                self.fly_engaged_to(frame)
                return failures
            except RuntimeError as exc:
                story, load = self.observer.story().strip(), os.getloadavg()[0]
                why = f"{str(exc).splitlines()[0]} (stalls: {self._stalls() or 'none'}; load {load:.0f}; {story})"
                failures.append(why)
                self.reflown.append(why)
                if attempt == attempts:
                    raise RuntimeError(f"a clean engaged flight failed: {why}") from exc
        return failures

    def reference_flight(self, frames: int) -> dict[int, tuple]:
        """The following errors of a clean flight (no fault), for the flood and clock-step comparisons."""
        from tifs_vss.rig.graph_client import wait_for

        self.engaged_flight(ENGAGE_FRAME + 1, attempts=self.attempts)
        wait_for(lambda: self.observer.frame("err") >= frames, 120.0)
        with self.observer.lock:
            self.reference_err = dict(self.observer.err)
        return self.reference_err

    # -- one trial ---------------------------------------------------------------------------------------
    def trial(self, node: str, fault: str, rng: Any) -> Trial:
        from tifs_vss.rig.graph_client import wait_for

        obs = self.observer
        tr = Trial(node, fault, bound_s=self.bounds.for_fault(node, fault))
        fault_at = ENGAGE_FRAME + int(rng.integers(20, 80))
        tr.reflown = self.engaged_flight(fault_at, attempts=self.attempts)
        tr.attempts = 1 + len(tr.reflown)
        flood = Flood(self, node) if fault == "flood" else None  # its process up before the fault
        tr.fault_frame = obs.frame("tifs")
        t0 = time.monotonic()
        if fault == "kill":
            os.kill(self.pid(node), signal.SIGKILL)
        elif fault == "stop":
            pid = self.pid(node)
            os.kill(pid, signal.SIGSTOP)
            # thawed FREEZE s later whatever is watched meanwhile (the trip of a frozen safety trip comes only
            # after its thaw: waiting for it first froze it for the whole watch, 16.6 s)
            thaw = threading.Timer(FREEZE, lambda: self._cont(pid))
            thaw.start()
            tr.freeze_s = FREEZE
        elif fault == "flood":
            flood.start()
        elif fault == "clock_step":
            if self.shim is None:
                tr.notes.append("no C compiler: clock step not injected")
                return tr
            self.step_clock(node, CLOCK_STEP)
        else:
            raise ValueError(fault)
        bound = self.bounds.for_node(node)
        # the disengage: the servos on the safety pilot, or (servo emulator faulty) the trip
        watch = FLOOD + 2 * bound if fault in ("flood", "clock_step") else 4 * bound + 5.0

        def disengaged():
            if node == "servo_emulator" and fault in ("kill", "stop"):
                # no servo states: the airframe flies on the safety pilot's controls
                return obs.first_frame_without_servo(t0, tr.fault_frame)
            return obs.first_servo_disengaged_after(t0, tr.fault_frame - 1)

        got = wait_for(disengaged, watch)
        if got:
            tr.disengage_s, tr.disengage_frame = got[0] - t0, int(got[1])
        # the trip may follow the servos' own revert (a heartbeat lost before the safety trip's data ages grew)
        trip = wait_for(lambda: obs.first_status_after(t0, 2), watch if got else 0.0)
        if trip:
            tr.tripped = True
            tr.trip_s = trip[0] - t0
            tr.trip_frame, tr.cause, tr.message = int(trip[1].trip_frame), int(trip[1].cause), trip[1].message
        # remove the fault
        if fault == "stop":
            thaw.join()
        elif fault == "kill" and node != "airframe":
            self.restart(node, activate=True)
        elif fault == "flood":
            flood.join()
            tr.published = flood.published
        elif fault == "clock_step":
            tr.timers_alive = self._timers_alive(node, t0)
            self.step_clock(node, 0.0)  # stepped forward again for the next trial
        if fault in ("flood", "clock_step") and not got:
            tr.flight_unaffected = self._same_as_reference(tr)
            tr.max_input_age = self._max_input_age()
            if tr.flight_unaffected is False:  # a stall (a starved node) changes a flight too: say where
                stalls = self._stalls()
                tr.notes.append(f"stalls in this flight: {stalls or 'none'}")
        if node == "airframe" and fault == "kill":
            tr.notes.append("frame master killed: no frames to watch; restarted for the next flight")
            return tr
        if got or tr.tripped:
            self._prove_no_reengagement(node, tr)
        return tr

    def _max_input_age(self) -> int:
        """The oldest sample any node computed a frame with in this flight (frames; /diagnostics age_frames_max)."""
        ages = [-1]
        for name in self.rig.children:
            d = self.client.diagnostic(name) or {}
            ages += [int(v) for k, v in d.items() if k.endswith(".age_frames_max") and str(v).lstrip("-").isdigit()]
        return max(ages)

    def _stalls(self) -> dict[str, int]:
        """Lockstep stalls of every node in this flight (/diagnostics ``stalls``, counted from the activation)."""
        out = {}
        for name in self.rig.children:
            v = str((self.client.diagnostic(name) or {}).get("stalls", "0"))
            if v.isdigit() and int(v):
                out[name] = int(v)
        return out

    def _timers_alive(self, node: str, t0: float) -> bool:
        """After a clock step the node's wall-clock timers (stall watchdog, /diagnostics) must keep running:
        four /diagnostics reports in a row, each within 10 periods of the last (a timer on the system clock stepped
        back 600 s would stop for 600 s; 3 periods failed at load 50, this process's own lag)."""
        from tifs_vss.rig.graph_client import wait_for

        period = float(Section.open("nodes.yaml").raw("/**")["ros__parameters"]["diagnostics_period"])
        seen = []
        with self.client._lock:
            self.client.diagnostics.pop(node, None)
        for _ in range(4):
            got = wait_for(lambda: self.client.diagnostic(node), 10 * period)
            seen.append(bool(got))
            with self.client._lock:
                self.client.diagnostics.pop(node, None)
        return all(seen)

    def _outputs(self, node: str) -> list[str]:
        """The node's topics that flew in this flight (the canned gust only with a canned-gust scenario)."""
        return [p for p, t in self.observer.panel.topics.items() if t.source == node and self.observer.frame(p) >= 0]

    def _prove_no_reengagement(self, node: str, tr: Trial) -> None:
        from tifs_vss.rig.graph_client import wait_for

        obs = self.observer
        outs = self._outputs(node)

        def fresh():
            k = obs.frame("tifs")
            return all(obs.frame(p) >= k - 2 for p in outs)

        tr.fresh_again = bool(wait_for(fresh, 30.0))
        k0 = min(obs.frame(p) for p in outs)
        wait_for(lambda: min(obs.frame(p) for p in outs) >= k0 + PROOF_FRAMES and fresh(), 60.0)
        # every status from the trip on, every servo state after the disengage (by frame: re-sends of
        # earlier frames may arrive later), through the fault's removal and PROOF_FRAMES fresh frames
        first = tr.trip_frame if tr.tripped else tr.disengage_frame
        with obs.lock:
            after = [s for _t, s in obs.status if s.frame >= first]
            servo_after = [e for _t, k, e in obs.servo if k > max(tr.disengage_frame, first)]
        tr.stayed_tripped_frames = min(obs.frame(p) for p in outs) - k0
        tr.reengaged_without_reset = any(s.state == 1 for s in after) or any(servo_after)
        ok, why = self.reset_trip()
        if not ok and not (node == "safety_trip" and tr.fault == "kill" and why == "no trip latched"):
            tr.notes.append(f"reset refused: {why}")
            return
        if not ok:  # a restarted safety trip powers up disengaged (nothing latched): engaging takes a request
            tr.notes.append("restarted safety trip: powered up disengaged")
        try:
            self.engage(obs.frame("vss") + 5)
        except RuntimeError as exc:
            tr.notes.append(str(exc))
            return
        tr.reset_and_engage = bool(wait_for(obs.engaged_now, 20.0))
        if not tr.reset_and_engage:  # say why: the statuses since the engage, the load
            story = " | ".join(obs.story().strip().splitlines()[-4:])
            tr.notes.append(f"not engaged 20 s after the engage (load {os.getloadavg()[0]:.0f}): {story}")

    def _same_as_reference(self, tr: Trial) -> bool | None:
        from tifs_vss.rig.graph_client import wait_for

        if self.reference_err is None:
            return None
        last = max(self.reference_err)
        wait_for(lambda: self.observer.frame("err") >= last, 60.0)
        with self.observer.lock:
            got = dict(self.observer.err)
        diff = [k for k, v in self.reference_err.items() if k in got and got[k] != v]
        if diff:
            tr.notes.append(f"err differs from the clean flight from frame {min(diff)}")
        return not diff


class Flood:
    """A babbling idiot in a process of its own: the latest genuine sample of each input topic of ``node``,
    re-published at the highest rate one rclpy process reaches, for ``duration`` seconds (``babble()``)."""

    def __init__(self, graph: FaultGraph, node: str, duration: float = FLOOD):
        cls = rig_description.node_class(graph.desc.node(node).executable)
        panel = graph.observer.panel
        self.prefixes = [i.prefix for i in cls.INPUTS if panel.topics[i.prefix].source != "patch"]
        cmd = [sys.executable, __file__, "--babble", *self.prefixes, "--duration", str(duration)]
        self.proc = subprocess.Popen(cmd, env=graph.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.published = 0
        line = self.proc.stdout.readline()
        if not line.startswith("babbling"):
            raise RuntimeError(f"babbler did not start: {line}{self.proc.stdout.read()}")

    def start(self) -> None:
        self.proc.stdin = None
        os.kill(self.proc.pid, signal.SIGUSR1)  # go

    def join(self) -> None:
        out, _ = self.proc.communicate(timeout=60)
        for line in out.splitlines():
            if line.startswith("published "):
                self.published = int(line.split()[1])


_shared: FaultGraph | None = None


def shared_graph(env: dict[str, str], out_dir: Path) -> FaultGraph:
    """One graph for the tests of a module (test_reliability_faults, _servo_failures, test_doctor): a bring-up
    costs 15-30 s here. The module releases it when it ends (:func:`release_shared_graph`; and at exit); its
    processes also die with this one (PR_SET_PDEATHSIG). Each user leaves every node alive (new_flight restarts
    a dead one anyway)."""
    import atexit

    global _shared
    if _shared is None:
        g = FaultGraph(env, out_dir)
        try:
            g.up()
        except BaseException:
            g.down()
            raise
        atexit.register(release_shared_graph)
        _shared = g
    return _shared


def release_shared_graph() -> None:
    """Stop the shared graph (if any). Every module that uses it calls this when it ends, and so does every test
    that starts a node of the same name itself: two graphs on one ROS domain would answer for each other."""
    global _shared
    g, _shared = _shared, None
    if g is not None:
        g.down()


def babble(prefixes: list[str], duration: float) -> int:
    """The babbler process: take one sample of each topic, wait for SIGUSR1, then flood for ``duration``."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from tifs_vss.nodes.framework import message_type, topic_qos

    go = threading.Event()
    signal.signal(signal.SIGUSR1, lambda *_: go.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("babbling_idiot")
    panel = patch_panel.default()
    latest: dict[str, Any] = {}
    subs = [
        node.create_subscription(
            message_type(p), panel.topics[p].topic, lambda m, p=p: latest.__setitem__(p, m), topic_qos(p)
        )
        for p in prefixes
    ]
    pubs = {p: node.create_publisher(message_type(p), panel.topics[p].topic, topic_qos(p)) for p in prefixes}
    end = time.monotonic() + 30.0
    while len(latest) < len(prefixes) and time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    print("babbling", flush=True)
    while not go.is_set():
        rclpy.spin_once(node, timeout_sec=0.01)  # keep the latest samples current until the flood starts
    for sub in subs:
        node.destroy_subscription(sub)
    n = 0
    stop = time.monotonic() + duration
    while time.monotonic() < stop:
        for p, pub in pubs.items():
            msg = latest.get(p)
            if msg is not None:
                pub.publish(msg)
                n += 1
    print(f"published {n}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def plan(trials: int, nodes=NODES, faults=FAULTS, done: list[Trial] = ()) -> list[tuple[int, str, str]]:
    """The (round, node, fault) still to fly for ``trials`` flown trials of every node and fault, round by round
    (every pair gets its n-th trial before any gets its n+1-th). A trial the harness could not fly (``harness
    error``) is flown again."""
    flown: dict[tuple[str, str], int] = {}
    for t in done:
        if not any(n.startswith("harness error") for n in t.notes):
            flown[(t.node, t.fault)] = flown.get((t.node, t.fault), 0) + 1
    return [
        (i, node, fault)
        for i in range(trials)
        for node in nodes
        for fault in faults
        if flown.get((node, fault), 0) <= i
    ]


def campaign(
    env: dict[str, str],
    out_dir: Path,
    trials: int,
    nodes=NODES,
    faults=FAULTS,
    seed: int = 11,
    progress=None,
    resume: bool = False,
) -> list[Trial]:
    """``trials`` trials of every node and fault on one graph; results also written to out_dir/faults.json, after
    every trial. ``resume``: the trials already in that file are kept and only the missing ones flown (a new
    seed per resumption: the file's length, so the fault frames differ from those already flown)."""
    import numpy as np

    results: list[Trial] = []
    file = Path(out_dir) / "faults.json"
    if resume and file.exists():
        results = [Trial(**t) for t in json.loads(file.read_text())]
    todo = plan(trials, nodes, faults, results)
    rng = np.random.default_rng([seed, len(results)] if results else seed)
    g: FaultGraph | None = None
    graphs = len(list(Path(out_dir).glob("graph*"))) if resume else 0
    commit = _commit()
    try:
        for i, node, fault in todo:
            if g is None:  # (again, after a harness error: a new graph, as the rig would start it)
                graphs += 1
                g = FaultGraph(env, Path(out_dir) / f"graph{graphs}")
                g.up()
                if "flood" in faults or "clock_step" in faults:
                    g.reference_flight(ENGAGE_FRAME + 100 + int(FLOOD * 100) + 200)
            start = time.monotonic()
            try:
                t = g.trial(node, fault, rng)
            except RuntimeError as exc:  # the harness could not fly the trial: recorded, graph renewed
                t = Trial(node, fault, notes=[f"harness error: {exc}"])
                g.down()
                g = None
            t.wall_s = time.monotonic() - start
            t.commit = commit
            results.append(t)
            if progress:
                progress(i, t)
            file.parent.mkdir(parents=True, exist_ok=True)
            tmp = file.with_suffix(".json.tmp")  # never a half-written file: a campaign takes hours
            tmp.write_text(json.dumps([asdict(r) for r in results], indent=1))
            os.replace(tmp, file)
    finally:
        if g is not None:
            g.down()
    return results


def _commit() -> str:
    root = HERE.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True)  # fmt: skip
    except OSError:
        return ""
    return head.stdout.strip() + ("+" if dirty.stdout.strip() else "")


def problems(t: Trial) -> list[str]:
    """What a trial got wrong (empty: it kept every promise of the fault-injection trials)."""
    out = [f"a clean engaged flight failed before the fault, flown again: {why}" for why in t.reflown]
    if t.fault == "clock_step":
        if math.isfinite(t.disengage_s) or t.tripped:
            out.append(f"a clock step disengaged ({t.message})")
        if t.timers_alive is False:
            out.append("the node's timers stopped after the clock step")
        if t.flight_unaffected is False:
            out.append("the flight differs from the clean one after the clock step: " + "; ".join(t.notes))
        return out
    if not math.isfinite(t.disengage_s):
        if t.fault == "flood" and t.flight_unaffected is not None:
            # the node kept up with the flood (duplicates counted and dropped): nothing changed; or a genuine
            # sample dropped from a full queue was stood in for by the previous one after a stall (age 1 to 3
            # frames, inside config/safety.yaml's stale_after_frames): the flight differs, legitimately untripped
            limit = Bounds.from_config().stale_after_frames
            if t.flight_unaffected is False and t.max_input_age > limit:
                out.append(
                    f"the flight changed without a trip, with an input {t.max_input_age} frames old (limit {limit})"
                )
            return out
        what = "and the flight differs from the clean one" if t.fault == "flood" else "within the watch time"
        return [*out, f"no disengage {what} ({t.notes})"]
    # a flood takes CPU the configuration cannot bound (the babbler and every subscriber of the flooded topics
    # on two cores): its time is reported against the bound (``within``), not required to meet it
    if not t.disengage_s <= t.bound_s and t.fault != "flood":
        out.append(f"disengage after {t.disengage_s:.3f} s, beyond the bound {t.bound_s:.3f} s")
    if t.reengaged_without_reset:
        out.append("the VSS re-engaged without a reset")
    if t.node == "airframe" and t.fault == "kill":
        return out  # no frames without a frame master: nothing to re-engage (restarted for the next flight)
    if not t.fresh_again:
        out.append("the node's outputs did not become fresh again after the fault was removed")
    if t.stayed_tripped_frames < PROOF_FRAMES:
        out.append(f"watched only {t.stayed_tripped_frames} fresh frames with the VSS tripped")
    if not t.reset_and_engage:
        out.append(f"reset + engage did not engage again ({t.notes})")
    return out


def _cause(message: str) -> str:
    """The trip's kind from its status message: 'TRIP frame 52: cmd stale: 3 frames old' -> 'cmd stale'."""
    parts = [p.strip() for p in message.split(":")]
    if parts[0].startswith("TRIP frame") and len(parts) > 1:
        return parts[1]
    return parts[0]


def summarize(results: list[Trial]) -> list[dict[str, Any]]:
    """Per node and fault: trials, disengages, fault-to-disengage (median, max) against the bound, trips, and the
    trials whose VSS re-engaged without reset (must be 0) or could not be reset and engaged again."""
    import numpy as np

    rows = []
    keys = sorted({(t.node, t.fault) for t in results}, key=lambda k: (NODES.index(k[0]), FAULTS.index(k[1])))
    for node, fault in keys:
        every = [t for t in results if (t.node, t.fault) == (node, fault)]
        ts = [t for t in every if not any(n.startswith("harness error") for n in t.notes)]
        if not ts:
            continue
        d = np.array([t.disengage_s for t in ts if math.isfinite(t.disengage_s)])
        causes = sorted({_cause(t.message) for t in ts if t.tripped})
        rows.append(
            {
                "node": node,
                "fault": fault,
                "trials": len(ts),
                "disengaged": int(d.size),
                "tripped": sum(t.tripped for t in ts),
                "median_s": float(np.median(d)) if d.size else math.nan,
                "max_s": float(d.max()) if d.size else math.nan,
                "bound_s": ts[0].bound_s,
                "within_bound": int(np.sum(d <= ts[0].bound_s)) if d.size else 0,
                "reengaged_without_reset": sum(t.reengaged_without_reset for t in ts),
                "reset_and_engage": sum(t.reset_and_engage for t in ts),
                "unaffected": sum(t.flight_unaffected is True for t in ts),
                "changed": sum(t.flight_unaffected is False for t in ts),
                "attempts": sum(t.attempts for t in ts),
                "reflown": sum(len(t.reflown) for t in ts),
                "harness_errors": len(every) - len(ts),
                "kept_every_promise": sum(not problems(t) for t in ts),
                "causes": causes,
            }
        )
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The summary as the table of docs/reliability.md."""
    out = [
        "| node | fault | trials | disengaged | median [s] | max [s] | bound [s] | within | re-engaged w/o reset "
        "| reset + engage | re-flown | every promise kept | causes |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        bound = "none" if math.isinf(r["bound_s"]) else f"{r['bound_s']:.2f}"
        extra = f"; flight unchanged {r['unaffected']}" if r["fault"] in ("clock_step", "flood") else ""
        if r["fault"] == "flood" and r.get("changed"):
            extra += f", changed without a trip {r['changed']}"
        out.append(
            f"| {r['node']} | {r['fault']} | {r['trials']} | {r['disengaged']} | {r['median_s']:.3f} | "
            f"{r['max_s']:.3f} | {bound} | {r['within_bound']} | {r['reengaged_without_reset']} | "
            f"{r['reset_and_engage']} | {r.get('reflown', 0)} | {r['kept_every_promise']} | "
            f"{', '.join(r['causes']) or '-'}{extra} |"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trials", type=int, default=1)
    p.add_argument("--nodes", nargs="*", default=list(NODES))
    p.add_argument("--faults", nargs="*", default=list(FAULTS))
    p.add_argument("--out", default="out/reliability/faults")
    p.add_argument("--resume", action="store_true", help="keep the trials of --out's faults.json, fly the missing")
    p.add_argument("--summarize", metavar="FAULTS_JSON", help="only print the table of a (partial) campaign's file")
    p.add_argument("--babble", nargs="*", help=argparse.SUPPRESS)
    p.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--duration", type=float, default=FLOOD, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.babble:
        return babble(args.babble, args.duration)
    if args.probe:
        return probe()
    if args.summarize:
        trials = [Trial(**t) for t in json.loads(Path(args.summarize).read_text())]
        print(markdown(summarize(trials)))
        return 0

    done = [0]

    def show(i, t):
        done[0] += 1
        print(
            f"[{done[0]}, round {i + 1}] {t.node:16s} {t.fault:10s} disengage {t.disengage_s:7.3f} s "
            f"trip {t.trip_s:7.3f} s "
            f"cause {t.cause} stayed {t.stayed_tripped_frames} reengage {t.reset_and_engage} "
            f"same {t.flight_unaffected} timers {t.timers_alive} re-flown {len(t.reflown)} [{t.wall_s:.0f} s] "
            f"{t.message[:60]} {t.notes} {t.reflown}",
            flush=True,
        )

    results = campaign(
        dict(os.environ), Path(args.out), args.trials, args.nodes, args.faults, progress=show, resume=args.resume
    )
    print(markdown(summarize(results)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
