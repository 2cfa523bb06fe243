"""Fuzzing every subscription of every node over real DDS.

One node process per node class (its ros2-run executable, lockstep), fed all its input topics from this one
process with messages whose values, frame ids, frame counters, string sizes and burst shapes hypothesis
generates: NaN and Inf, extreme and out-of-range values (enumerations beyond their constants, 1e308, denormals),
wrong header frame ids, out-of-order / duplicated / skipped / far-future frame counters, impossible header
stamps, oversized strings (the messages of the node inputs have no sequences; strings are their unbounded
fields) and bursts of a whole queue depth (100, the ``frame`` QoS) back to back.

Hypothesis draws one *round* per example: for each input topic, 100 message slots with a counter pattern, a
poison schedule (which slots carry which drawn value in which field), a frame id and a string size. The round
is expanded into messages deterministically, published as fast as rclpy goes, and the next round waits until
the node's /diagnostics show every message of this one taken (so DDS never drops one and the counts are
exact). Rounds continue until every topic has had :data:`TARGET` messages (10,000 in CI; TIFS_LONG_TESTS=1:
50,000).

Checked per node: the process is alive at the end and exits 0 on SIGINT (no crash); its log has no Python
traceback and no failed frame (no unhandled exception; ``frames_failed`` on /diagnostics is 0); every message
that must not be used (Inf, bad stamp, corrupt counter, oversized string, wrong frame id:
tifs_vss.io.convert.received) is counted in ``<input>.rejected`` on /diagnostics, one for one. NaN is the
messages' "unknown" (AircraftState.msg, AirData.msg, GustEstimate.msg, SurfaceCommands.msg): it passes the
intake, and the safety trip trips on it where a monitored signal carries it (its own fuzz run shows the
CAUSE_NON_FINITE trips). The per-topic figures are printed and written to ``$TIFS_FUZZ_REPORT`` (JSON) if set.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tifs_vss.core.contract import patch_panel, signals
from tifs_vss.io import convert

LONG = os.environ.get("TIFS_LONG_TESTS") == "1"
TARGET = int(os.environ.get("TIFS_FUZZ_MESSAGES", 50_000 if LONG else 10_000))  # messages per topic
COHERENT_EVERY = 10  # one round in this many has every topic in order (the others mostly never make a frame)
PROGRESS = os.environ.get("TIFS_FUZZ_PROGRESS") == "1"
SLOTS = 100  # messages per topic in one round: the frame QoS depth, so a round never overflows a reader queue
NODES = (
    "pilot_source",
    "feel_system",
    "gust_estimator",
    "model_computer",
    "model_following",
    "safety_trip",
    "servo_emulator",
    "airframe",
)
WRONG_FRAME_IDS = ("", "base_link", "map", "tifs/body_flu", "ned", "model", "vss", "evaluation_cockpit")
SPECIAL = (math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 1e6, -1e6, 2.0**53)
FLOATS = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True))
COUNTERS = ("in_order", "duplicate", "skip", "reverse", "shuffle", "jump", "far_future", "corrupt", "zero")


def node_inputs(name: str) -> list[str]:
    """The input prefixes of a node class, as it subscribes them (model_gust: the scenario patches one)."""
    from tifs_vss.rig.bringup import node_class

    return [i.prefix for i in node_class(name).INPUTS]


# ------------------------------------------------------------------------------------------------------------
# Messages
# ------------------------------------------------------------------------------------------------------------
def _fields(msg_cls: Any, path: str = "") -> list[tuple[str, str]]:
    """(dotted field, rosidl type) of every leaf of a message type, headers and times excluded."""
    out = []
    for name, ftype in msg_cls.get_fields_and_field_types().items():
        if ftype in ("std_msgs/Header", "builtin_interfaces/Time") or name == "frame":
            continue
        if "/" in ftype:
            out += _fields(convert.message_class(ftype.split("/")[-1]), f"{path}{name}.")
        else:
            out.append((f"{path}{name}", ftype))
    return out


INT_RANGES = {"uint8": (0, 255), "int8": (-128, 127), "uint16": (0, 65535), "int32": (-(2**31), 2**31 - 1)}
INT_RANGES |= {"uint32": (0, 2**32 - 1), "int64": (-(2**63), 2**63 - 1), "uint64": (0, 2**64 - 1)}


def base_records() -> dict[str, Any]:
    """A plausible record per input prefix (the Section 5.3 trim), the values the poison is mixed into."""
    from node_harness import trimmed_frame

    fr = trimmed_frame(0)
    sp = signals.SurfaceCommands(**{**signals.to_dict(fr["cmd"]), "source": "safety_pilot"})
    extra = {
        "pilot": signals.PilotForces(),
        "model": signals.AircraftState(**{**signals.to_dict(fr["tifs"]), "reference": 0, "frame_id": "model"}),
        "auto": signals.ModelControls(elevator=0.0, aileron=0.0, rudder=0.0, throttle=0.0),
        "safety_pilot": sp,
        "vss": signals.VssStatus(),
        "enable": signals.EngageEnable(engage=False),
        "model_gust": fr["gust"],
    }
    out = {**fr, **extra}
    for p, rec in out.items():
        rec.frame_id = convert.expected_frame_id(p) or rec.frame_id
    return out


@dataclass
class TopicRound:
    """What hypothesis chose for one topic in one round."""

    counter: str
    jump: int
    poison_every: int
    values: list[float]
    ints: list[int]
    bools: bool
    frame_id: str | None  # None: the right one
    frame_id_every: int
    big_string: int  # characters; 0: none
    bad_stamp_every: int  # 0: none


@st.composite
def topic_rounds(draw) -> TopicRound:
    return TopicRound(
        counter=draw(st.sampled_from(COUNTERS)),
        jump=draw(st.integers(-5000, 5000)),
        poison_every=draw(st.integers(1, 25)),
        values=draw(st.lists(FLOATS, min_size=1, max_size=6)),
        ints=draw(st.lists(st.integers(0, 2**64 - 1), max_size=3)),
        bools=draw(st.booleans()),
        frame_id=draw(st.one_of(st.none(), st.sampled_from(WRONG_FRAME_IDS), st.text(max_size=24))),
        frame_id_every=draw(st.integers(1, 50)),
        big_string=draw(st.sampled_from((0, 0, 0, 300, 4096, 65536))),
        bad_stamp_every=draw(st.sampled_from((0, 0, 7, 31))),
    )


@dataclass
class TopicCount:
    sent: int = 0
    unusable: int = 0  # must be refused at intake (the oracle below, independent of convert.received)
    inf: int = 0  # messages with an infinite value
    nan: int = 0  # messages with a NaN put in (and no Inf): "unknown", passed on


def _mutated(msg: Any, dotted: str, value: Any, undo: list) -> None:
    *parents, leaf = dotted.split(".")
    obj = msg
    for p in parents:
        obj = getattr(obj, p)
    undo.append((obj, leaf, getattr(obj, leaf)))
    setattr(obj, leaf, value)


@dataclass
class Fuzzer:
    """Expands rounds into messages and publishes them: one template message per topic, mutated for each slot,
    published, and restored (a publish serializes at once), so millions of messages cost little here."""

    topics: list[str]
    pubs: dict[str, Any]
    base: dict[str, Any]
    k: int = 10  # the frame the in-order streams are at
    counts: dict[str, TopicCount] = field(default_factory=dict)
    rounds: int = 0

    def __post_init__(self):
        self.counts = {p: TopicCount() for p in self.topics}
        self.templates = {p: convert.to_msg(self.base[p]) for p in self.topics}
        self.fields = {p: _fields(type(self.templates[p])) for p in self.topics}

    def frames(self, r: TopicRound) -> list[int]:
        k, n = self.k, SLOTS
        seq = list(range(k, k + n))
        if r.counter == "duplicate":
            seq = [f for f in range(k, k + n // 2) for _ in (0, 1)]
        elif r.counter == "skip":
            seq = list(range(k, k + 3 * n, 3))
        elif r.counter == "reverse":
            seq = seq[::-1]
        elif r.counter == "shuffle":
            seq = [seq[(i * 37) % n] for i in range(n)]
        elif r.counter == "jump":
            seq = [max(0, f + r.jump) for f in seq]
        elif r.counter == "far_future":
            seq = [f + 10**7 for f in seq]
        elif r.counter == "corrupt":
            seq = [(2**64 - 1 - i) if i % 2 else f for i, f in enumerate(seq)]
        elif r.counter == "zero":
            seq = [0] * n
        return seq

    def publish_slot(self, prefix: str, r: TopicRound, i: int, frame: int) -> None:
        """Mutate the template for slot i, publish it, count it, restore the template."""
        msg, undo = self.templates[prefix], []
        fields = self.fields[prefix]
        floats = [f for f, t in fields if t in ("double", "float")]
        ints = [(f, t) for f, t in fields if t in INT_RANGES]
        strings = [f for f, t in fields if t == "string"]
        bools = [f for f, t in fields if t == "boolean"]
        expected_id = convert.expected_frame_id(prefix)
        unusable = has_inf = has_nan = False
        _mutated(msg, "frame", frame, undo)
        t = frame * 0.01 if frame <= convert.MAX_FRAME else 0.0
        ns = int(round(t * 1e9))
        sec, nanosec = ns // 10**9, ns % 10**9
        unusable |= frame > convert.MAX_FRAME
        if floats and i % r.poison_every == 0:
            poisoned = {floats[(i + 7 * j) % len(floats)]: v for j, v in enumerate(r.values)}  # the last write wins
            for f, v in poisoned.items():
                _mutated(msg, f, v, undo)
                has_inf |= math.isinf(v)
                has_nan |= math.isnan(v)
        for j, v in enumerate(r.ints):
            if ints and i % (r.poison_every + j + 1) == 0:
                f, ftype = ints[(i + j) % len(ints)]
                lo, hi = INT_RANGES[ftype]
                _mutated(msg, f, lo + v % (hi - lo + 1), undo)
        if bools and r.bools and i % 3 == 0:
            _mutated(msg, bools[i % len(bools)], bool(i % 2), undo)
        if r.frame_id is not None and i % r.frame_id_every == 0:
            _mutated(msg, "header.frame_id", r.frame_id, undo)
            unusable |= r.frame_id != expected_id or len(r.frame_id) > convert.MAX_STRING
        if strings and r.big_string and i % 10 == 5:
            _mutated(msg, strings[i % len(strings)], "x" * r.big_string, undo)
            unusable |= r.big_string > convert.MAX_STRING
        if r.bad_stamp_every and i % r.bad_stamp_every == 3:
            sec, nanosec = (2**31 - 1, 4_294_967_295) if i % 2 else (-5, 0)
            unusable = True
        _mutated(msg, "header.stamp.sec", sec, undo)
        _mutated(msg, "header.stamp.nanosec", nanosec, undo)
        self.pubs[prefix].publish(msg)
        for obj, leaf, old in reversed(undo):
            setattr(obj, leaf, old)
        c = self.counts[prefix]
        c.sent += 1
        c.unusable += unusable or has_inf
        c.inf += has_inf
        c.nan += has_nan and not has_inf

    def send(self, rounds: dict[str, TopicRound]) -> None:
        if self.rounds % COHERENT_EVERY == 0:  # every topic in step: whole frames, with the poison, reach the blocks
            rounds = {p: dataclasses.replace(r, counter="in_order") for p, r in rounds.items()}
        seqs = {p: self.frames(rounds[p]) for p in self.topics}
        # interleave the topics slot by slot, as the graph publishes a frame, so that frames complete
        for i in range(SLOTS):
            for p in self.topics:
                self.publish_slot(p, rounds[p], i, seqs[p][i])
        self.k += SLOTS
        self.rounds += 1


# ------------------------------------------------------------------------------------------------------------
# The nodes under test: all at once, each fed every input topic, their outputs remapped out of the way
# ------------------------------------------------------------------------------------------------------------
def topic_depth(prefix: str) -> int:
    from tifs_vss.nodes.framework import topic_qos

    return topic_qos(prefix).depth


def _executable(name: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return f"{get_package_prefix('tifs_vss')}/lib/tifs_vss/{name}"


def _taken(diag: dict | None, prefix: str) -> int:
    """Messages of an input the node has taken: received by the synchronizer, or refused at intake."""
    if not diag:
        return 0
    return int(diag.get(f"{prefix}.received", 0)) + int(diag.get(f"{prefix}.rejected", 0))


def _node_args(name: str, tmp: Path) -> list[str]:
    """The node's command line: lockstep, fast diagnostics, short stalls, every output on a private topic (the
    nodes under test must hear only this process, not each other)."""
    from tifs_vss.rig.bringup import node_class

    panel = patch_panel.default()
    cls = node_class(name)
    params = {"diagnostics_period": 0.05, "stall_timeout": 0.5}
    if name == "model_following":
        params["gains"] = "phase_i"  # a gain file, not a synthesis: a quicker start, the same controller code
    if name == "model_computer":  # a scenario that patches the measured gust into the model: every input in use
        from tifs_vss.core.contract.config import config_dir

        text = (config_dir() / "scenarios" / "elevator_step.yaml").read_text()
        (tmp / "measured_gust").mkdir(exist_ok=True)
        path = tmp / "measured_gust" / "elevator_step.yaml"
        path.write_text(text.replace("model_source: none", "model_source: measured"))
        params["scenario"] = str(path)
    if name == "safety_trip":
        params["frame_watchdog"] = 1.0
    args = [_executable(name), "--ros-args"] + [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
    for prefix in cls.OUTPUTS:
        topic = panel.topics[prefix].topic
        args += ["-r", f"{topic}:=/fuzz/{name}{topic}"]
    return args + ["-r", "/clock:=/fuzz/clock"]


@dataclass
class Campaign:
    reports: dict[str, Any]
    counts: dict[str, TopicCount]
    seconds: float
    rounds: int


def _start_nodes(env: dict, tmp: Path) -> tuple[dict[str, subprocess.Popen], dict[str, Path]]:
    """One process per node class, its output to ``<tmp>/<node>.log``: (processes, logs) by node."""
    procs, logs = {}, {}
    for n in NODES:
        logs[n] = tmp / f"{n}.log"
        with open(logs[n], "w") as out:
            procs[n] = subprocess.Popen(_node_args(n, tmp), env=env, stdout=out, stderr=subprocess.STDOUT, text=True)
    return procs, logs


def _bring_up(client: Any, procs: dict[str, subprocess.Popen], logs: dict[str, Path]) -> None:
    """Every node up, configured and active (gain synthesis and trims run in parallel)."""
    from tifs_vss.rig.graph_client import wait_for

    for n, proc in procs.items():
        up = wait_for(
            lambda n=n, proc=proc: proc.poll() is not None or client.get_state(n, 0.5) == "unconfigured", 180
        )  # eight Python processes importing rclpy, numpy and scipy at once on a loaded 2-core machine
        assert up and proc.poll() is None, logs[n].read_text()
    for n in NODES:
        assert client.change_state(n, "configure", timeout=120), logs[n].read_text()[-2000:]
    for n in NODES:
        assert client.change_state(n, "activate"), logs[n].read_text()[-2000:]


def _stop_nodes(procs: dict[str, subprocess.Popen]) -> tuple[dict[str, bool], dict[str, int], dict[str, bool]]:
    """SIGINT to every node still alive, then wait: (alive at the end, exit status, hung) by node."""
    alive = {}
    for n, proc in procs.items():
        alive[n] = proc.poll() is None
        if alive[n]:
            proc.send_signal(signal.SIGINT)
    rcs, hung = {}, {}
    for n, proc in procs.items():
        try:
            rcs[n] = proc.wait(timeout=20)
        except subprocess.TimeoutExpired:  # hung: have faulthandler write every thread's stack, then kill
            hung[n] = True
            proc.send_signal(signal.SIGABRT)
            try:
                rcs[n] = proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                rcs[n] = proc.wait()
    return alive, rcs, hung


def _node_report(n: str, text: str, diag: dict, stop: tuple, inputs: list[str], counts: dict) -> dict[str, Any]:
    """One node's figures: its end (``stop`` = _stop_nodes' three dicts), its log and, per input topic, what was
    sent against what it took, rejected and counted."""
    alive, rcs, hung = stop
    r = {
        "alive_at_end": alive[n],
        "hung_at_stop": hung.get(n, False),
        "exit_status": rcs[n],
        "tracebacks": text.count("Traceback") + text.count("Fatal Python error"),
        "frames_failed": int(diag.get("frames_failed", -1)),
        "frames_computed": int(diag.get("frames_computed", -1)),
        "publish_errors": int(diag.get("publish_errors", 0)),
        "topics": {},
    }
    for p in inputs:
        c = counts[p]
        r["topics"][p] = {
            "sent": c.sent,
            "taken": _taken(diag, p),
            "queue_depth": topic_depth(p),
            "unusable_sent": c.unusable,
            "rejected": int(diag[f"{p}.rejected"]) if f"{p}.rejected" in diag else None,
            "inf_sent": c.inf,
            "nan_sent": c.nan,
            **{k: int(diag.get(f"{p}.{k}", 0)) for k in ("duplicates", "out_of_order", "ahead", "late", "lost")},
        }
    if n == "safety_trip":
        r["vss_state"] = diag.get("vss_state")
        r["not_ready"] = diag.get("not_ready")
    r["log_tail"] = text[-4000:] if r["tracebacks"] or rcs[n] != 0 else ""
    return r


def run_campaign(env: dict, tmp: Path) -> Campaign:
    from tifs_vss.nodes.framework import message_type, topic_qos
    from tifs_vss.rig.graph_client import GraphClient, wait_for

    panel = patch_panel.default()
    inputs = {n: node_inputs(n) for n in NODES}
    topics = sorted({p for ps in inputs.values() for p in ps})
    client = GraphClient("fuzz_campaign")
    pubs = {p: client.publisher(panel.topics[p].topic, message_type(p), topic_qos(p)) for p in topics}
    procs, logs = _start_nodes(env, tmp)
    try:
        _bring_up(client, procs, logs)
        # our publishers existed before the nodes: a node's subscription matches them as it is made (at
        # configure), before it is announced, so ours having matched every one means both ends are matched
        want = {p: sum(p in ps for ps in inputs.values()) for p in topics}

        def unmatched() -> dict[str, int]:
            return {p: n for p in topics if (n := pubs[p].get_subscription_count()) < want[p]}

        assert wait_for(lambda: not unmatched(), 30), f"subscriptions matched, of {want}: {unmatched()}"
        fuzzer = Fuzzer(topics, pubs, base_records())
        t0 = time.monotonic()

        deep = {p for p in topics if topic_qos(p).depth >= SLOTS}  # a round fits their queues: nothing is dropped

        def wait_taken() -> None:
            def done():
                for n, ps in inputs.items():
                    d = client.diagnostic(n)
                    if procs[n].poll() is None and not all(
                        _taken(d, p) >= fuzzer.counts[p].sent for p in ps if p in deep
                    ):
                        return False
                return True

            wait_for(done, 10.0, period=0.01)

        @settings(
            max_examples=TARGET // SLOTS,
            database=None,
            derandomize=not LONG,
            deadline=None,
            suppress_health_check=list(HealthCheck),
        )
        @given(rounds=st.fixed_dictionaries({p: topic_rounds() for p in topics}))
        def feed(rounds):
            fuzzer.send(rounds)
            wait_taken()
            if PROGRESS and fuzzer.rounds % 10 == 0:
                print(f"round {fuzzer.rounds}: {time.monotonic() - t0:.1f} s", flush=True)

        feed()
        while min(c.sent for c in fuzzer.counts.values()) < TARGET:  # hypothesis ran short of distinct examples
            feed()
        wait_taken()
        elapsed = time.monotonic() - t0
        seen = {n: client.diagnostics.get(n) for n in NODES}  # the diagnostics read are the ones after the feed
        fresh = lambda n: client.diagnostics.get(n) is not seen[n] or procs[n].poll() is not None  # noqa: E731
        wait_for(lambda: all(fresh(n) for n in NODES), 10)
        diags = {n: client.diagnostic(n) or {} for n in NODES}
        stop = _stop_nodes(procs)
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        client.close()
    reports = {
        n: _node_report(n, logs[n].read_text(errors="replace"), diags[n], stop, inputs[n], fuzzer.counts) for n in NODES
    }
    return Campaign(reports, fuzzer.counts, round(elapsed, 1), fuzzer.rounds)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = os.environ["TIFS_TEST_DOMAIN"]
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONFAULTHANDLER"] = "1"  # a hung node shows its threads' stacks when it is stopped (SIGABRT)
    c = run_campaign(env, tmp_path_factory.mktemp("fuzz"))
    print(f"\nfuzz campaign: {c.rounds} rounds, {sum(x.sent for x in c.counts.values())} messages in {c.seconds} s")
    for p, x in c.counts.items():
        print(f"  {p:12s} sent {x.sent}, unusable {x.unusable}, with Inf {x.inf}, with NaN {x.nan}")
    path = os.environ.get("TIFS_FUZZ_REPORT")
    if path:
        doc = {"seconds": c.seconds, "rounds": c.rounds, "nodes": c.reports}
        Path(path).write_text(json.dumps(doc, indent=1) + "\n")
    return c


@pytest.mark.slow
@pytest.mark.timeout(600 + TARGET // 20)  # the campaign runs in the first test's set-up: ~1 s per round here, loaded
@pytest.mark.parametrize("name", NODES)
def test_fuzzed_inputs_never_crash_a_node_and_unusable_ones_are_counted(name, campaign):
    r = campaign.reports[name]
    print(f"\n{name}: frames computed {r['frames_computed']}")
    for p, t in r["topics"].items():
        print(f"  {p:12s} {json.dumps(t)}")
    assert r["alive_at_end"] and r["exit_status"] == 0, f"{name} crashed (exit {r['exit_status']}):\n{r['log_tail']}"
    assert r["tracebacks"] == 0, f"{name} logged a traceback:\n{r['log_tail']}"
    assert r["frames_failed"] == 0, f"{name}: {r['frames_failed']} frames failed"
    for p, t in r["topics"].items():
        assert t["sent"] >= TARGET, f"{name}.{p}: {t}"
        dropped = t["sent"] - t["taken"]  # by DDS: bursts of 100 into the depth-10 queues of vss and enable
        assert dropped == 0 or topic_depth(p) < SLOTS, f"{name}.{p}: {dropped} messages lost in a depth-100 queue"
        if t["rejected"] is not None:
            lo, hi = t["unusable_sent"] - dropped, t["unusable_sent"]
            assert lo <= t["rejected"] <= hi, f"{name}.{p}: refused {t['rejected']}, expected {lo} to {hi}"


@pytest.mark.slow
def test_nan_in_a_monitored_signal_trips_the_engaged_vss_and_inf_is_refused(ros_env):
    """The two answers to a non-finite input, over DDS: NaN ("unknown") in a signal the safety trip monitors
    trips the engaged VSS in that frame (CAUSE_NON_FINITE, the signal named); Inf is refused at the intake and
    counted (``cmd.rejected``), and the frame goes on with the last good sample (its age grows; a source that
    keeps sending Inf trips on data age)."""
    from node_harness import NodeUnderTest
    from test_node_safety_trip import INPUTS, _send_frame

    from tifs_msgs.srv import Engage

    node = NodeUnderTest("safety_trip", INPUTS, ["vss", "enable"], ros_env, {"stall_timeout": 0.3})
    try:
        node.bring_up()
        for k in range(25):
            if k == 2:
                assert node.client.call(Engage, "/vss/engage", Engage.Request(station="rig", at_frame=5)).accepted
            if k == 20:
                rec, _ = _send_frame(node, k, skip=("cmd",), engaged=range(5, 100))
                rec["cmd"].rudder = math.inf
                node.send("cmd", rec["cmd"])  # refused: frame 20 goes on with cmd[19] after the stall
                node.wait("vss", k + 1, timeout=15)
                continue
            if k == 22:
                rec, _ = _send_frame(node, k, skip=("cmd",), engaged=range(5, 100))
                rec["cmd"].rudder = math.nan
                node.send("cmd", rec["cmd"])
            else:
                _send_frame(node, k, engaged=range(5, 100))
            node.wait("vss", k + 1, timeout=15)
        vss = {v.frame: v for v in node.received["vss"]}
        E, T = signals.VssStatus.STATE_ENGAGED, signals.VssStatus.STATE_TRIPPED
        assert vss[21].state == E, "one refused sample does not trip: the frame went on with cmd[19]"
        assert vss[22].state == T and vss[22].cause == signals.VssStatus.CAUSE_NON_FINITE, vss[22].message
        assert vss[22].signal == "cmd.rudder"
        diag = node.diagnostic(**{"cmd.rejected": 1})
        assert diag and diag.get("cmd.rejected") == "1", diag
        assert "rudder = inf" in diag.get("cmd.rejected_reason", ""), diag
    finally:
        rc, out = node.stop()
    assert rc == 0, out


def markdown(report: dict) -> str:
    """The tables of docs/reliability_inputs.md from a ``$TIFS_FUZZ_REPORT`` file."""
    out = [
        f"{report['rounds']} rounds, {report['seconds']} s of fuzzing (lockstep, all eight nodes at once).",
        "",
        "| node | exit | crashes | tracebacks | failed frames | frames computed |",
        "|---|---|---|---|---|---|",
    ]
    for n, r in report["nodes"].items():
        crashed = int(not r["alive_at_end"] or r.get("hung_at_stop", False) or r["exit_status"] != 0)
        out.append(
            f"| {n} | {r['exit_status']} | {crashed} | {r['tracebacks']} | {r['frames_failed']} | "
            f"{r['frames_computed']} |"
        )
    out += [
        "",
        "| node | subscription | sent | taken | refused (counted) | unusable sent | with Inf | with NaN "
        "| duplicates | out of order | ahead (dropped) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for n, r in report["nodes"].items():
        for p, t in r["topics"].items():
            out.append(
                f"| {n} | {p} | {t['sent']} | {t['taken']} | {t['rejected']} | {t['unusable_sent']} | {t['inf_sent']} "
                f"| {t['nan_sent']} | {t['duplicates']} | {t['out_of_order']} | {t['ahead']} |"
            )
    return "\n".join(out)


if __name__ == "__main__":
    import sys

    print(markdown(json.loads(Path(sys.argv[1]).read_text())))
