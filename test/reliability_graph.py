"""Fault injection into the running VSS graph: one rig kept up (:class:`FaultGraph`), trials cycled through it
(test_reliability_faults.py; the campaign runner is reliability_harness.py).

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

A flood's babbling idiot is this module's own process (:func:`babble`, ``python test/reliability_graph.py --babble``).
"""

from __future__ import annotations

import argparse
import io
import os
import signal
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from reliability_bounds import CLOCK_STEP, ENGAGE_FRAME, FLOOD, FREEZE, HOLD, PROOF_FRAMES, Bounds, Trial
from reliability_probe import Observer

from tifs_vss.core.contract import patch_panel
from tifs_vss.core.contract.config import Section
from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.rig import bringup as rig_mod
from tifs_vss.rig import description as rig_description
from tifs_vss.rig import processes as rig_processes

HERE = Path(__file__).resolve().parent
SHIM_SOURCE = HERE / "clock_step_shim.c"


def build_shim(out_dir: Path) -> Path | None:
    """Compile clock_step_shim.c with the system C compiler; None if there is none."""
    import shutil

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    lib = out_dir / "clock_step_shim.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", str(lib), str(SHIM_SOURCE), "-ldl", "-lpthread"], check=True)
    return lib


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


def main(argv=None) -> int:
    """The babbler process of :class:`Flood`: ``--babble PREFIX ... --duration S``."""
    p = argparse.ArgumentParser(description="the babbling idiot of a flood trial")
    p.add_argument("--babble", nargs="+", required=True)
    p.add_argument("--duration", type=float, default=FLOOD)
    args = p.parse_args(argv)
    return babble(args.babble, args.duration)


if __name__ == "__main__":
    sys.exit(main())
