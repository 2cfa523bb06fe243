"""``tifs rig``: the hardware-in-the-loop rig against emulated servos, from one rig description (config/rig.yaml).

It starts the nodes in the processes of the description's layout with the recorder beside them, brings each
through its lifecycle (the frame master last, once the recorder hears every topic), runs the pre-flight check,
engages at the scenario's frame, flies it in lockstep or real time, reports the model-following errors
(report Section V) and the stick-to-servo latency, and stops every node disengaged. Exit status: 0 flown,
1 a trip or a dead node, 2 bad configuration, 3 (:data:`DATA_LOST`) flown but the bag lost data, 130 Ctrl-C.
Each step and its rules: docs/nodes_and_rig.md, The rig.

tifs_msgs' services, the monitor (rclpy), the recorder, the pre-flight doctor and the Zenoh servo bridge are
imported where the flight needs them (2 s): ``tifs`` and its ``--help`` run without a ROS runtime, and a bad
configuration's exit 2 comes without them.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..core.contract import patch_panel as pp
from ..core.contract import signals
from ..core.contract.config import ConfigError, repo_root
from ..core.sim import scenario as scenario_mod
from ..nodes import realtime
from .description import NodeSpec, RigDescription, node_class, process_command
from .graph_client import GraphClient
from .processes import Child, Scheduling, describe_exit

DATA_LOST = 3  # exit status: flown, but the bag lost data


# ----------------------------------------------------------------------------------------------------------
# The run
# ----------------------------------------------------------------------------------------------------------
class RigError(Exception):
    """The rig could not go on; ``status`` is the exit status to end with."""

    def __init__(self, message: str, status: int = 1):
        super().__init__(message)
        self.status = status


class Rig:
    """One run of the rig. :meth:`run` returns the exit status."""

    def __init__(
        self,
        desc: RigDescription,
        scenario: scenario_mod.Scenario,
        *,
        clock: str,
        servos: str = "emulated",
        out_dir: Path | None = None,
        record: bool = True,
        extra_params: Mapping[str, Mapping[str, Any]] | None = None,
        env: Mapping[str, str] | None = None,
        log: Any = None,
        layout: str | None = None,
        views: Any = None,
        allow_drops: bool = False,
    ):
        self.desc, self.scenario, self.clock, self.servos = desc, scenario, clock, servos
        self.allow_drops = allow_drops
        self.layout = layout or desc.layout
        desc.processes(self.layout)  # a layout the description does not have: ConfigError now
        stamp = time.strftime("%Y%m%d-%H%M%S")
        self.out_dir = Path(out_dir or (repo_root() / desc.record_directory / f"{scenario.name}_{clock}_{stamp}"))
        self.record = record and desc.record_enabled
        self.extra_params = {k: dict(v) for k, v in (extra_params or {}).items()}
        self.env = dict(env) if env is not None else None
        self.log = log or sys.stdout
        self.children: dict[str, Child] = {}  # process name -> its process (one node, or several composed)
        self.host: dict[str, str] = {}  # node name -> the name of the process hosting it
        self.scheduling = Scheduling({}, False, "")
        self.servo_box: Child | None = None  # --servos zenoh: the rig's own servo box process
        self._servo_plan: Any = None
        self.client: Any = None
        self.monitor: Any = None  # monitor.Monitor, from bring-up
        self.recorder: Any = None
        self.stop_requested = threading.Event()
        self.trip: Any = None
        self.exit_codes: dict[str, int | None] = {}
        self.engage_grace_frames = int(round(1.0 * scenario.frame_rate))  # an engage must happen within 1 s
        self.trip_wait = 5.0  # [s] for the trip to show after a dump (nodes.yaml stall_timeout is 1 s)
        self.views = views  # live_views.LiveViews: --cockpit, --foxglove
        if views is not None:
            pilot = views.pilot_parameters(desc.parameters_file, self.extra_params)
            self.extra_params.setdefault("pilot_source", {}).update(pilot)

    def say(self, text: str) -> None:
        print(f"tifs rig: {text}", file=self.log, flush=True)

    # -- bring-up ----------------------------------------------------------------------------------------
    def nodes(self) -> list[NodeSpec]:
        out = []
        for n in self.desc.nodes:
            if n.role == "servos" and self.servos != "emulated":
                out.append(self._remote_servos(n))
            else:
                out.append(n)
        return out

    def _remote_servos(self, n: NodeSpec) -> NodeSpec:
        """--servos zenoh[:endpoint]: the VSS side of the Zenoh servo link replaces the emulator node.

        ``zenoh``: the rig starts a servo box on this machine (loopback, a free port); ``zenoh:<endpoint>``:
        the box (``tifs servo-box``) runs on the servo host (docs/zenoh.md) and the rig only starts the bridge.
        """
        from ..nodes.zenoh_servo_bridge import servo_link_plan

        if self._servo_plan is None:
            self._servo_plan = servo_link_plan(self.servos, certs=os.environ.get("TIFS_ZENOH_CERTS", ""))
        params = {**dict(n.parameters), **self._servo_plan.bridge_parameters}
        return NodeSpec(
            "zenoh_servo_bridge", "zenoh_servo_bridge", params, n.remappings, n.patches, n.frame_master, n.role
        )

    def node_names(self) -> list[str]:
        """Every node of the run, in bring-up order (the frame master last)."""
        return [n.name for n in self.nodes()]

    def processes(self) -> dict[str, list[NodeSpec]]:
        """Process name -> the nodes it hosts (the layout's; the servo link in place of the emulator)."""
        by_name = {n.name: n for n in self.desc.nodes}
        out: dict[str, list[NodeSpec]] = {}
        for proc, members in self.desc.processes(self.layout).items():
            specs = [self._remote_servos(by_name[m]) if self._is_remote(by_name[m]) else by_name[m] for m in members]
            if len(specs) == 1:
                proc = specs[0].name  # a node alone: its process is named after it
            out[proc] = specs
        return out

    def _is_remote(self, n: NodeSpec) -> bool:
        return n.role == "servos" and self.servos != "emulated"

    def child_of(self, node: str) -> Child | None:
        """The process hosting a node (None before start)."""
        return self.children.get(self.host.get(node, node))

    @staticmethod
    def _kind(n: NodeSpec) -> str:
        """The node's class of config/rig.yaml realtime.priorities."""
        return "servos" if n.role == "servos" else "safety_trip" if n.name == "safety_trip" else "nodes"

    def start(self) -> None:
        logs = self.out_dir / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        self.scheduling = Scheduling.plan(self.desc.realtime, self.clock)
        if self.scheduling.note:
            self.say(self.scheduling.note)
        sched = self.scheduling
        env = sched.env(self.env)
        if self._servo_plan is None and any(self._is_remote(n) for n in self.desc.nodes):
            self.nodes()  # plans the servo link
        if self._servo_plan is not None and self._servo_plan.box_command:
            box = sched.preexec(sched.priority(["servos"]))
            self.servo_box = Child(
                "servo_box", ["servo_box"], self._servo_plan.box_command, logs / "servo_box.log", env, preexec=box
            )
            self.say(f"started a servo box on {self._servo_plan.endpoint} (log {logs / 'servo_box.log'})")
        for proc, specs in self.processes().items():
            cmd = process_command(
                self.desc,
                specs,
                scenario=self.scenario,
                clock=self.clock,
                extra=self.extra_params,
                params_path=logs / f"{proc}.params.yaml",
            )
            terminal = any(self.extra_params.get(n.name, {}).get("pilot_input") == "keyboard" for n in specs)
            pre = sched.preexec(sched.priority([self._kind(n) for n in specs]))
            self.children[proc] = Child(proc, [n.name for n in specs], cmd, logs / f"{proc}.log", env, terminal, pre)
            for n in specs:
                self.host[n.name] = proc
        if sched.active:  # the rig itself (its monitor, client and their DDS threads, created later) below the chain
            realtime.child_setup(sched.priority(["monitor"]), None, sched.nice.get("monitor"))
        n_nodes = sum(len(c.nodes) for c in self.children.values())
        self.say(
            f"started {len(self.children)} processes for {n_nodes} nodes ({self.clock}, layout {self.layout}); "
            f"logs in {logs}"
        )

    def check_children(self) -> None:
        """Raise RigError naming the first node that died, and how (status 2: it refused its configuration)."""
        if self.servo_box is not None and self.servo_box.poll() is not None:
            c = self.servo_box
            raise RigError(f"the servo box died ({describe_exit(c.poll())}); last lines of {c.log_path}:\n{c.tail()}")
        for c in self.children.values():
            rc = c.poll()
            if rc is not None:
                status = 2 if rc == 2 and not c.started else 1
                what = "stopped at start-up" if status == 2 else "died"
                raise RigError(
                    f"{c.what} {what} ({describe_exit(rc)}); last lines of {c.log_path}:\n{c.tail()}", status
                )

    def _wait(self, what: str, predicate, timeout: float, period: float = 0.05) -> Any:
        end = time.monotonic() + timeout
        while True:
            self.check_children()
            if self.stop_requested.is_set():
                raise KeyboardInterrupt
            value = predicate()
            if value:
                return value
            if time.monotonic() > end:
                raise RigError(f"timed out after {timeout:g} s waiting for {what}")
            time.sleep(period)

    def bring_up(self) -> None:
        from .monitor import Monitor

        self.client = GraphClient("tifs_rig")
        self.monitor = Monitor(self.client)
        t = self.desc.timeouts
        for name in self.node_names():
            self._wait(
                f"{name} to answer its lifecycle services", lambda n=name: self.client.get_state(n, 0.5), t["start"]
            )
            self.child_of(name).started = True
        master = self.desc.frame_master.name
        for transition in ("configure", "activate"):
            for name in self.node_names():
                if transition == "activate" and name == master:
                    self.wait_for_recorder([n for n in self.node_names() if n != master])
                ok = self.client.change_state(name, transition, t["transition"])
                self.check_children()
                if not ok:
                    diag = self.client.diagnostic(name) or {}
                    why = diag.get("message") or "(no diagnostics)"
                    raise RigError(f"{transition} of {name} failed: {why}\n{self.child_of(name).tail()}", 2)
            self.say(f"every node {'configured' if transition == 'configure' else 'active'}")
        self.wait_for_recorder(self.node_names())

    def recorded_publishers(self, nodes: list[str]) -> dict[str, int]:
        """How many publishers of these nodes each recorded topic has (their classes' OUTPUTS)."""
        from . import recorder as record

        recorded = {t for t, _, _ in record.select_topics(self.desc.record_topics)}
        panel = pp.default()
        out: dict[str, int] = {}
        specs = {n.name: n for n in self.nodes()}
        for name in nodes:
            for prefix in getattr(node_class(specs[name].executable), "OUTPUTS", ()):
                topic = panel.topics[prefix].topic
                if topic in recorded:
                    out[topic] = out.get(topic, 0) + 1
        return out

    def wait_for_recorder(self, nodes: list[str]) -> None:
        """Until the recorder has matched every publisher of every recorded topic of these (active) nodes and
        sees every node of the graph; a recorder that exits, or does not hear them all in the healthy
        timeout, stops the run before any frame goes unrecorded."""
        rec = self.recorder
        if rec is None:
            return
        publishers = self.recorded_publishers(nodes)
        names = self.node_names()

        def heard() -> bool:
            if rec.poll() is not None:
                raise RigError(f"the recorder exited ({describe_exit(rec.poll())}) before the flight")
            return not rec.unmatched(publishers, names)

        timeout = self.desc.timeouts["healthy"]
        try:
            self._wait("the recorder to hear every publisher", heard, timeout)
        except RigError as exc:
            raise RigError(f"{exc}; it does not hear {', '.join(rec.unmatched(publishers, names))}") from None
        n = sum(publishers.values())
        self.say(f"the recorder hears {n} publishers on {len(publishers)} topics and sees {len(names)} nodes")

    def healthy(self) -> bool:
        for name in self.node_names():
            d = self.client.diagnostic(name)
            if not d or d.get("lifecycle_state") != "active" or int(d.get("level", 2)) != 0:
                return False
            if int(d.get("frame", "-1")) < 0:
                return False
        return True

    def unhealthy_report(self) -> str:
        rows = []
        for name in self.node_names():
            d = self.client.diagnostic(name) or {}
            rows.append(
                f"    {name}: {d.get('lifecycle_state', '?')}, level {d.get('level', '?')}, frame {d.get('frame', '?')}"
                f", {d.get('message', 'no diagnostics')}, waiting for {d.get('waiting_for', '-')}"
            )
        return "\n".join(rows)

    def preflight(self) -> list[Any]:
        """``tifs doctor`` before engage: the configuration checks and those of the running graph.

        Warnings are shown and the run goes on; a failure stops it before engage (status 2 for a
        configuration or parameter error, else 1), each with its fix."""
        from . import doctor

        t0 = time.monotonic()
        findings = doctor.static_checks(self.desc, self.scenario, self.extra_params, self.clock)
        findings += doctor.graph_checks(self.client, self.desc, self.nodes())
        bad = [f for f in findings if f.status != doctor.PASS]
        if bad:
            doctor.report(bad, self.log, summary=False)
        failed = [f for f in bad if f.failed]
        n_warn = len(bad) - len(failed)
        self.say(
            f"pre-flight check (tifs doctor): {len(findings) - len(bad)} passed, {n_warn} warnings, "
            f"{len(failed)} failed ({time.monotonic() - t0:.1f} s)"
        )
        if failed:
            status = 2 if any(f.check in ("config", "parameters") for f in failed) else 1
            raise RigError(f"pre-flight check failed: {failed[0].detail} (fix: {failed[0].fix})", status)
        return findings

    def engage(self) -> None:
        from tifs_msgs.srv import Engage

        states = {name: self.client.get_state(name, 2.0) for name in self.node_names()}
        inactive = {n: s for n, s in states.items() if s != "active"}
        if inactive:
            raise RigError(f"engage refused by the rig: nodes not active: {inactive}")
        req = Engage.Request(station="rig", at_frame=self.scenario.engage_frame)
        resp = self.client.call(Engage, "/vss/engage", req, self.desc.timeouts["transition"])
        if resp is None:
            raise RigError("no answer from /vss/engage")
        if not resp.accepted:
            raise RigError(f"engage refused by the safety trip: {resp.reason}")
        self.say(f"engage accepted for frame {self.scenario.engage_frame} ({resp.reason})")

    def release(self, hold_frame: int) -> None:
        ok, why = self.client.set_parameter(self.desc.frame_master.name, "hold_frame", hold_frame)
        if not ok:
            raise RigError(f"could not release the frame master: {why}")

    # -- flight ------------------------------------------------------------------------------------------
    def fly(self) -> None:
        last = self.scenario.n_frames - 1
        mon = self.monitor
        t_prog = self.desc.timeouts["frame_progress"]
        reported = None
        while True:
            self.check_children()
            if self.views is not None:
                self.views.check(self.say)
            if self.stop_requested.is_set():
                raise KeyboardInterrupt
            with mon.lock:
                frame, since = mon.last_frame, time.monotonic() - mon.last_frame_wall
                status = mon.status
            if status is not None and status.state == signals.VssStatus.STATE_TRIPPED and reported is None:
                reported = status
                self.trip = status
                self.say(f"TRIP at frame {status.trip_frame}: {status.message or status.signal} (cause {status.cause})")
            if frame >= last:
                return
            late = self.scenario.engage_frame + self.engage_grace_frames
            if frame > late and not mon.engaged_frames and self.trip is None:
                why = status.message if status is not None else "no VSS status"
                raise RigError(
                    f"not engaged by frame {late} (engage requested for {self.scenario.engage_frame}): {why}"
                )
            if since > t_prog:
                raise RigError(f"no new frame for {t_prog:g} s at frame {frame}:\n{self.unhealthy_report()}")
            time.sleep(0.05)

    def finish_last_frame(self) -> None:
        """Let every node compute the last frame before the nodes are stopped (on /diagnostics; a node that
        does not within the frame-progress timeout leaves its last frame out of the bag, and the recorder
        counts it)."""
        last = self.scenario.n_frames - 1

        def done() -> bool:
            return all(int((self.client.diagnostic(n) or {}).get("frame", -1)) >= last for n in self.node_names())

        end = time.monotonic() + self.desc.timeouts["frame_progress"]
        while not done() and time.monotonic() < end and not self.stop_requested.is_set():
            self.check_children()
            time.sleep(0.05)

    def wait_for_trip(self) -> None:
        """After a dump, let the graph show the trip on /vss/status before the nodes are stopped (the safety
        trip acts on its next frame; in lockstep that frame may wait up to stall_timeout for a lost input)."""
        mon = self.monitor
        if mon is None or self.client is None:
            return
        end = time.monotonic() + self.trip_wait
        while time.monotonic() < end:
            with mon.lock:
                st = mon.status
            if st is not None and st.state == signals.VssStatus.STATE_TRIPPED:
                self.say(f"VSS tripped at frame {st.trip_frame}: {st.message}")
                return
            if st is not None and st.state == signals.VssStatus.STATE_DISENGAGED and not mon.engaged_frames:
                return  # never engaged: nothing to trip
            time.sleep(0.05)
        self.say(f"no trip on /vss/status within {self.trip_wait:g} s")

    def dump(self, why: str) -> None:
        """Disengage now (the rig's dump button); the safety trip latches the trip."""
        from tifs_msgs.srv import Disengage

        st = self.child_of("safety_trip")
        if self.client is None or st is None or st.poll() is not None or not st.started:
            return
        self.client.call(Disengage, "/vss/disengage", Disengage.Request(station="rig"), 3.0)
        self.say(f"dump: {why}")

    # -- stop --------------------------------------------------------------------------------------------
    def _wait_started(self, timeout: float) -> None:
        """Let nodes that are still starting up reach their spin loop, so that SIGINT finds their handler."""
        if self.client is None:
            self.client = GraphClient("tifs_rig")
        end = time.monotonic() + timeout
        for c in self.children.values():
            while not c.started and c.poll() is None and time.monotonic() < end:
                c.started = all(self.client.get_state(n, 0.5) is not None for n in c.nodes)

    def stop(self) -> None:
        """SIGINT every process (the frame master's first), wait, escalate; record the exit code of every node (a
        process's, for each node it hosted); close the client."""
        self._wait_started(self.desc.timeouts["start"])
        master = self.host.get(self.desc.frame_master.name)
        order = sorted(reversed(list(self.children)), key=lambda name: name != master)
        for name in order:
            c = self.children[name]
            if c.poll() is None:
                c.popen.send_signal(signal.SIGINT)
        end = time.monotonic() + self.desc.timeouts["stop"]
        for name in order:
            c = self.children[name]
            try:
                c.popen.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                c.popen.kill()
                c.popen.wait(timeout=5)
                self.say(f"{c.what} did not exit after SIGINT: killed")
            for node in c.nodes:
                self.exit_codes[node] = c.popen.returncode
            c.close()
        if self.servo_box is not None:
            box = self.servo_box
            if box.poll() is None:
                box.popen.send_signal(signal.SIGTERM)
                try:
                    box.popen.wait(timeout=self.desc.timeouts["stop"])
                except subprocess.TimeoutExpired:
                    box.popen.kill()
                    box.popen.wait(timeout=5)
            self.exit_codes["servo_box"] = box.popen.returncode
            box.close()
            self.servo_box = None
        if self.views is not None:
            self.exit_codes.update({f"view {n}": rc for n, rc in self.views.stop().items()})
        if self.monitor is not None:
            self.monitor.close()
        if self.client is not None:
            self.client.close()
            self.client = None

    def start_recording(self) -> None:
        if not self.record:
            return
        try:
            from . import recorder as record
        except ImportError as exc:
            self.say(f"no recording ({exc})")
            return
        topics = list(self.desc.record_topics) if self.desc.record_topics else None
        sc = self.scenario
        cond = sc.flight_condition()
        custom = {
            "scenario": sc.name,
            "flight_condition": cond.description or cond.name,  # the report's header (tifs reduce)
            "label": f"{sc.name} (tifs rig, {self.clock}, seed {sc.seed})",
            "source": "tifs rig (node graph)",
            "seed": str(sc.seed),
            "frame_rate": f"{sc.frame_rate:g}",
            "clock": self.clock,
            "servos": self.servos,
            "rig": self.desc.file,
        }
        sim_time = ["--use-sim-time"] if self.clock == "lockstep" else []  # as ros2 bag record --use-sim-time
        sched = self.scheduling
        pre = sched.preexec(sched.priority(["recorder"]), sched.nice.get("recorder")) if sched.active else None
        self.recorder = record.start_recorder(
            self.out_dir / "bag",
            topics=topics,
            custom=custom,
            env=sched.env(self.env),
            extra_args=sim_time,
            preexec_fn=pre,
        )

    def stop_recording(self) -> Any:
        if self.recorder is None:
            return None
        result = self.recorder.stop()
        self.recorder = None
        return result

    # -- the whole run -----------------------------------------------------------------------------------
    def run(self) -> int:
        status = 0
        summary: dict[str, Any] = {
            "scenario": self.scenario.name,
            "clock": self.clock,
            "servos": self.servos,
            "layout": self.layout,
        }
        old = signal.signal(signal.SIGINT, lambda *_: self.stop_requested.set())
        old_term = signal.signal(signal.SIGTERM, lambda *_: self.stop_requested.set())
        try:
            status = self._fly_scenario(summary)
        except KeyboardInterrupt:
            self.say("interrupted: stopping")
            status = 130
        except RigError as exc:
            self.say(f"TRIP: {exc}")
            self.dump(str(exc).splitlines()[0])
            self.wait_for_trip()
            self.trip = self.trip or str(exc)
            summary["error"] = str(exc)
            status = exc.status
        except ConfigError as exc:
            self.say(f"config error: {exc}")
            summary["error"] = str(exc)
            status = 2
        finally:
            try:
                self._wind_down(status, summary)
            finally:
                signal.signal(signal.SIGINT, old)
                signal.signal(signal.SIGTERM, old_term)
        return self._conclude(status, summary)

    def _fly_scenario(self, summary: dict[str, Any]) -> int:
        """Start, bring up, check, engage and fly the scenario to its last frame; 1 if the VSS tripped, else 0."""
        self.start()
        self.start_recording()
        if self.views is not None:
            self.views.start(self.say, self.out_dir / "logs", self.env)
        self.bring_up()
        try:
            self._wait(
                "a healthy graph (every node active, OK, done with frame 0)",
                self.healthy,
                self.desc.timeouts["healthy"],
            )
        except RigError as exc:
            raise RigError(f"{exc}:\n{self.unhealthy_report()}", exc.status) from None
        self.say("graph healthy at frame 0")
        self.preflight()
        if self.views is not None:
            self.views.before_engage(self)
        self.engage()
        self.release(self.scenario.n_frames - 1)
        self.say(f"flying {self.scenario.name}: {self.scenario.n_frames} frames at {self.scenario.frame_rate:g} Hz")
        t0 = time.monotonic()
        self.fly()
        summary["wall_time_s"] = time.monotonic() - t0
        self.finish_last_frame()
        summary["flight_monotonic_s"] = [t0, time.monotonic()]  # CLOCK_MONOTONIC, one clock for the host
        return 1 if self.trip is not None else 0

    def _wind_down(self, status: int, summary: dict[str, Any]) -> None:
        """However the run ended: leave the VSS disengaged, collect the nodes' diagnostics and the monitor's
        summaries, stop every process and the recorder."""
        if self.client is not None and status not in (2,):
            if status == 0:
                self._disengage_quietly()
            elif self.trip is None:
                self.dump("end of run")
            time.sleep(0.2)
        if self.client is not None:
            summary["diagnostics"] = {n: self.client.diagnostic(n) for n in self.node_names()}
        if self.monitor is not None:
            summary["following_errors"] = self.monitor.following_summary()
            summary["latency"] = self.monitor.latency_summary()
            summary["status_history"] = [
                {"frame": s.frame, "state": s.state, "cause": s.cause, "message": s.message}
                for s in self.monitor.status_history
            ]
        self.stop()
        rec = self.stop_recording()
        if rec is not None:
            summary["bag"] = str(rec.bag)
            summary["recorder"] = {"status": rec.returncode, "dropped": rec.dropped, "losses": rec.losses()}

    def _conclude(self, status: int, summary: dict[str, Any]) -> int:
        """The exit status after the run (a node that did not exit cleanly: 1; a lossy bag: DATA_LOST, unless
        --allow-drops), with the summary written and reported."""
        summary["exit_codes"] = self.exit_codes
        summary["processes"] = {name: list(c.nodes) for name, c in self.children.items()}
        summary["scheduling"] = self.scheduling.note or "normal (lockstep, or realtime.scheduling none)"
        bad = {n: describe_exit(rc) for n, rc in self.exit_codes.items() if rc != 0}
        if bad and status in (0, 130):
            self.say(f"nodes did not exit cleanly: {bad}")
            status = 1
        losses = (summary.get("recorder") or {}).get("losses") or []
        if losses:
            self.say("the bag lost data:\n" + "\n".join(f"    {x}" for x in losses))
            if status == 0 and not self.allow_drops:
                status = DATA_LOST
        summary["status"] = status
        self.report(summary)
        return status

    def _disengage_quietly(self) -> None:
        from tifs_msgs.srv import Disengage

        st = self.child_of("safety_trip")
        if st is not None and st.started and st.poll() is None:
            self.client.call(Disengage, "/vss/disengage", Disengage.Request(station="rig"), 3.0)

    def report(self, summary: dict[str, Any]) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        path = self.out_dir / "summary.json"
        path.write_text(json.dumps(summary, indent=1, default=str))
        fe = summary.get("following_errors") or {}
        n_eng = fe.get("_frames", {}).get("following", 0)
        if n_eng:
            self.say(f"following errors over {n_eng} engaged frames (model minus TIFS):")
            print(f"    {'error':16s} {'rms':>10s} {'max |e|':>10s}  unit", file=self.log)
            for name, v in fe.items():
                if not name.startswith("_"):
                    print(f"    {name:16s} {v['rms']:10.4f} {v['max_abs']:10.4f}  {v['unit']}", file=self.log)
        for name, v in (summary.get("latency") or {}).items():
            self.say(
                f"latency {name} ({self.clock}): p50 {v['p50_ms']:.2f} ms, p99 {v['p99_ms']:.2f} ms, "
                f"max {v['max_ms']:.2f} ms over {v['n']} frames"
            )
        codes = ", ".join(f"{n} {describe_exit(rc)}" for n, rc in summary.get("exit_codes", {}).items())
        self.say(f"nodes: {codes}")
        self.say(
            f"outputs: summary {path}; logs {self.out_dir / 'logs'}"
            + (f"; bag {summary['bag']}" if "bag" in summary else "")
        )
        rec = summary.get("recorder") or {}
        if rec.get("losses"):
            what = f"{rec['dropped']} messages on {len(rec['losses'])} topics" if rec["dropped"] else rec["losses"][0]
            note = ", tolerated (--allow-drops)" if self.allow_drops else ""
            self.say(f"exit status {summary['status']}: the bag lost data ({what}){note}")
        else:
            self.say(f"exit status {summary['status']}")
