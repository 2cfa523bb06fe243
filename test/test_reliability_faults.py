"""Fault injection during an engaged lockstep flight, every node a process of its own over real DDS (the
harness is test/reliability_graph.py, its bounds test/reliability_bounds.py, the figures are in
docs/reliability.md).

Faults: ``kill`` (SIGKILL), ``stop`` (SIGSTOP, SIGCONT 5 s later), ``flood`` (a babbling process replaying the
node's inputs as fast as it can for 2 s) and ``clock_step`` (the node's system clock stepped back 10 minutes, as
an NTP step does; LD_PRELOAD shim built here with the C compiler). For each trial:

* the time from the fault to the disengage (the servos back on the safety pilot) is within the bound stated
  from the configuration (config/nodes.yaml stall_timeout, config/safety.yaml stale_after_frames,
  config/servos.yaml heartbeat_timeout_frames, the safety trip's frame_watchdog; ``Bounds``), and the
  detection is the project's own (frame ages, heartbeat, frame watchdog, node supervision), far inside the
  ~20 s DDS lease;
* no automatic re-engagement: with the fault removed (SIGCONT, the killed node restarted and activated, the
  flood over) the node's outputs are fresh again, and the VSS stays tripped through 50 fresh frames, until
  ``/vss/reset_trip`` and a new ``/vss/engage``, which then engage again;
* a clock step changes nothing: no disengage, the node's timers run on (steady clock), and the following errors
  are bit-identical to a clean flight.

Then restarts (test/restart_harness.py): a node killed mid-flight and started again with the rig's command line,
then the next flight must start, engage and fly bit-identical to a clean flight, without a stall.

A clean engaged flight that stalls, is refused or trips before its fault (a false disengage under load) is
never hidden: it is recorded with its reason, printed, and a problem of its trial, so these tests fail on one.

CI flies one node per fault (the ones whose watchdog each fault exercises) and three restarts (the frame master
twice); the long mode (TIFS_LONG_TESTS=1) flies 20 trials of every node and fault and 20 restarts of every node,
and writes the tables of docs/reliability.md.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np
import pytest
from conftest import ROOT
from reliability_bounds import ENGAGE_FRAME, FAULTS, FLOOD, NODES, REFLY_BOUND, Bounds, Trial, problems
from reliability_graph import shared_graph
from reliability_harness import markdown, plan, summarize
from restart_harness import fly_restarts, restart_problems, summarize_restarts

# kill: the safety trip (the heartbeat fail-safe, and a restarted monitor powering up disengaged); stop: the
# frame master (no frames at all: the frame watchdog); flood: a data node; clock step: the safety trip (its
# watchdog and graph supervision on the steady clock)
CI_SET = [("safety_trip", "kill"), ("airframe", "stop"), ("gust_estimator", "flood"), ("safety_trip", "clock_step")]
# restarts: the frame master (a new participant publishing frame 0) twice, and the first node it feeds
RESTART_CI = ["airframe", "pilot_source", "airframe"]
LONG_TRIALS = 20


@pytest.fixture(autouse=True, scope="module")
def _graph_released_at_module_end():
    """The shared graph must not outlive this module: later modules start nodes of the same names."""
    from reliability_graph import release_shared_graph

    yield
    release_shared_graph()


def test_the_bounds_follow_from_the_configuration():
    b = Bounds.from_config()
    # config/nodes.yaml stall_timeout 1 s, config/safety.yaml 3 frames, config/servos.yaml heartbeat 3 frames,
    # frame_watchdog 2 s (nodes/safety_trip.py)
    assert (b.stall_timeout, b.stale_after_frames, b.heartbeat_timeout_frames, b.frame_watchdog) == (1.0, 3, 3, 2.0)
    assert b.data_age() == pytest.approx(2 * 1.25 + 4 * 0.1)
    assert b.master() == pytest.approx(2.0 + 0.05 + 1.25 + 0.1)
    assert b.for_fault("gust_estimator", "flood") == pytest.approx(FLOOD + b.data_age())
    assert math.isinf(b.for_fault("airframe", "clock_step"))
    assert all(b.for_node(n) < 20.0 for n in NODES), "far inside the DDS lease: our watchdogs, not liveliness"


def test_a_resumed_campaign_flies_only_the_missing_trials_round_by_round():
    done = [Trial("airframe", "kill"), Trial("airframe", "kill"), Trial("airframe", "stop")]
    done.append(Trial("airframe", "stop", notes=["harness error: the graph did not compute frame 0"]))
    todo = plan(3, nodes=("airframe", "safety_trip"), faults=("kill", "stop"), done=done)
    # a harness error is not a flown trial; every pair gets its n-th trial before any gets its n+1-th
    assert todo == [
        (0, "safety_trip", "kill"),
        (0, "safety_trip", "stop"),
        (1, "airframe", "stop"),
        (1, "safety_trip", "kill"),
        (1, "safety_trip", "stop"),
        (2, "airframe", "kill"),
        (2, "airframe", "stop"),
        (2, "safety_trip", "kill"),
        (2, "safety_trip", "stop"),
    ]
    assert plan(2, nodes=("airframe",), faults=("kill",), done=done) == []


def _fly(ros_env, tmp_path_factory, cases, name):
    g = shared_graph(ros_env, tmp_path_factory.mktemp("graph"))
    if g.reference_err is None and any(f in ("flood", "clock_step") for _n, f in cases):
        g.reference_flight(ENGAGE_FRAME + 100 + int(FLOOD * 100) + 200)
    rng = np.random.default_rng(11)
    results = []
    for node, fault in cases:
        results.append(g.trial(node, fault, rng))
    out = ROOT / "out" / "reliability"
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps([asdict(t) for t in results], indent=1))
    table = markdown(summarize(results))
    (out / f"{name}.md").write_text(table + "\n")
    print(table)
    for why in g.reflown:  # a false disengage of a clean flight: shown here, and a problem of its trial
        print(f"re-flown: a clean engaged flight failed before the fault: {why}")
    return results


@pytest.mark.slow
def test_one_node_per_fault_disengages_within_the_bound_and_stays_tripped(ros_env, tmp_path_factory):
    results = _fly(ros_env, tmp_path_factory, CI_SET, "faults_ci")
    bad = {f"{t.node} {t.fault}": p for t in results if (p := problems(t))}
    assert not bad, bad  # a re-flown clean flight is a problem of its trial
    kill = results[0]
    # the monitor itself is dead: the servos revert on the missing heartbeat, and the restarted safety trip
    # powers up disengaged (no trip latched, engaging takes a request)
    assert not kill.tripped and "powered up disengaged" in " ".join(kill.notes), kill
    stop = results[1]
    assert "frame watchdog" in stop.message, stop.message  # no frames: only the watchdog can see it


@pytest.mark.slow
def test_a_dump_no_frame_followed_is_the_cause_when_the_safety_trip_leaves(ros_env, tmp_path_factory):
    """The rig dumps at the end of a run and stops the nodes: the safety trip's farewell status names the dump
    (CAUSE_DUMP) when no frame processed it, not the node leaving (the reduce report's last trip)."""
    from tifs_msgs.srv import Disengage
    from tifs_vss.rig.graph_client import wait_for

    g = shared_graph(ros_env, tmp_path_factory.mktemp("graph"))
    g.engaged_flight(ENGAGE_FRAME + 30)
    obs = g.observer
    g.set_hold(0)  # the frame master holds at its next frame: no frame follows the dump
    resp = g.client.call(Disengage, "/vss/disengage", Disengage.Request(station="test_engineer"), 5.0)
    assert resp is not None and resp.accepted, resp
    t0 = __import__("time").monotonic()
    assert g.client.change_state("safety_trip", "deactivate", 10.0)
    got = wait_for(lambda: obs.first_status_after(t0, 2), 5.0)
    assert got, obs.story()
    status = got[1]
    assert status.cause == status.CAUSE_DUMP and status.signal == "dump", status
    assert "dump from test_engineer" in status.message, status.message  # processed by a frame, or the farewell
    g.new_flight()  # every node active again for the next user


@pytest.mark.slow
def test_a_killed_and_restarted_node_never_stops_the_next_flight(ros_env, tmp_path_factory):
    """The frame master and a data node killed (SIGKILL) mid-flight and restarted with the rig's command line: the
    next flight starts, engages and flies bit-identical to a clean flight, without a stall (the README's open
    limit "a restarted frame master sometimes does not start the next flight", and test_doctor's killed node)."""
    results = _restarts(ros_env, tmp_path_factory, RESTART_CI, "restarts_ci")
    bad = [p for t in results for p in restart_problems(t)]
    assert not bad and len(results) == len(RESTART_CI), bad


@pytest.mark.slow
@pytest.mark.long
@pytest.mark.timeout(4 * 3600)  # 160 restarts, 20 to 60 s each on this loaded VM
def test_every_node_killed_and_restarted_twenty_times(ros_env, tmp_path_factory):
    results = _restarts(ros_env, tmp_path_factory, list(NODES) * LONG_TRIALS, "restarts_long")
    assert len(results) == len(NODES) * LONG_TRIALS and all(t.started for t in results)
    _assert_only_bounded_reflies(results, 2, restart_problems)  # two clean flights a trial: before and after


def _assert_only_bounded_reflies(results, flights_per_trial, problems_of):
    """Long mode: every promise kept, but for false disengages of clean flights under load, which are counted,
    printed and bounded (REFLY_BOUND of the flights flown; the CI tests accept none)."""
    reflies = [why for t in results for why in t.reflown]
    flights = flights_per_trial * len(results) + len(reflies)
    other = [p for t in results for p in problems_of(t) if not p.startswith("a clean engaged flight failed")]
    print(f"false disengages of clean flights: {len(reflies)} of {flights} flights (bound {REFLY_BOUND:.0%})")
    assert not other, "\n".join(other)
    assert len(reflies) <= REFLY_BOUND * flights, "\n".join(reflies)


def _restarts(ros_env, tmp_path_factory, nodes, name):
    g = shared_graph(ros_env, tmp_path_factory.mktemp("graph"))
    out = ROOT / "out" / "reliability"
    results = fly_restarts(g, nodes, np.random.default_rng(13), out / f"{name}.json")
    table = summarize_restarts(results)
    (out / f"{name}.md").write_text(table + "\n")
    print(table)
    return results


@pytest.mark.slow
@pytest.mark.long
def test_every_node_and_fault_twenty_times(ros_env, tmp_path_factory):
    cases = [(n, f) for _ in range(LONG_TRIALS) for n in NODES for f in FAULTS]
    results = _fly(ros_env, tmp_path_factory, cases, "faults_long")
    _assert_only_bounded_reflies(results, 1, problems)


def test_a_thawed_servo_emulator_counts_the_frames_it_missed_as_missed_heartbeats(ros_env):
    """The trials found it (servo_emulator SIGSTOP/SIGCONT): frozen while engaged, the emulator came back after
    the VSS had tripped, jumped to the graph's frame and, its heartbeat merely missing for that frame, obeyed stale
    commands for heartbeat_timeout_frames (3) more frames -- servo states engaged after the trip. The frames it
    never computed now count as missed heartbeats: it reverts on the first frame it computes."""
    from node_harness import NodeUnderTest
    from reliability_graph import release_shared_graph
    from test_node_servo_emulator import _frame

    release_shared_graph()  # its servo_emulator would answer for this one
    node = NodeUnderTest(
        "servo_emulator", ["cmd", "safety_pilot", "tifs", "enable"], ["servo"], ros_env, {"stall_timeout": 0.3}
    )
    try:
        node.bring_up()
        for k in range(10):
            cmd, sp, tifs, enable = _frame(k, sequence=k + 1)
            for prefix, rec in (("cmd", cmd), ("safety_pilot", sp), ("tifs", tifs), ("enable", enable)):
                node.send(prefix, rec)
            assert node.wait_frame("servo", k).vss_engaged  # the heartbeat fresh and advancing: engaged
        # the node "thaws" 20 frames later: the graph's frames are there, the heartbeat of its frame is not
        for k in (30, 31):
            cmd, sp, tifs, _ = _frame(k, sequence=0)
            for prefix, rec in (("cmd", cmd), ("safety_pilot", sp), ("tifs", tifs)):
                node.send(prefix, rec)
        first = node.wait_frame("servo", 31, timeout=15)
        assert not first.vss_engaged and not first.heartbeat_fresh, "reverted on the first frame after the gap"
        assert all(r.frame <= 9 or not r.vss_engaged for r in node.received["servo"])
        diag = node.diagnostic(frame=31)
        assert int(diag["heartbeats_missed_in_gaps"]) >= 20 and int(diag["resyncs"]) == 1, diag
    finally:
        rc, out = node.stop()
    assert rc == 0, out
