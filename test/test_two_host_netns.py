"""The README's two-host set-up flown for real: the servo box, the VSS and the ground station each on a network
stack of its own (three network namespaces joined by veth pairs, :mod:`helpers.netns`), over mutual TLS with
the certificates of ``tifs certs`` naming the hosts' addresses, each station holding only its own pair, and
link faults flown on the way (:mod:`helpers.two_host`):

* a 2-s partition of the servo link and of the ground link (nftables drop rules in a namespace);
* 5 % random packet loss on the servo link (nftables ``numgen random mod 100 < 5 drop``, each direction);
* a rate limit of the servo link (``tc tbf`` on both ends);
* 50 ms of one-way delay each way on the servo link (no netem here: a delay relay on the box's host).

What must hold, whatever the load of the machine does to the lockstep graph:

* each time the box hands the surfaces to the safety pilot it does so within its documented fail-safe bound
  (240 ms after the VSS's last heartbeat, plus its own measured scheduling delay: the one timing assertion,
  a safety requirement, docs/zenoh.md), and the safety trip trips;
* the servo partition makes the box lose the VSS, and the link comes back after it (the VSS flies on
  through the box again, disengaged);
* the ground station's bag holds every telemetry sample of the flight except those sent while the ground
  link was cut and those the downlink never sampled once the servo link was disturbed (the lockstep graph
  stalls and its nodes jump frames), each counted exactly against the downlink's own counters, and the
  station reports every one it lost; the rest equal the rig's own bag;
* nothing but the two Zenoh links crosses between the hosts (no DDS, no multicast), and nothing is left
  behind: namespaces, processes.

The long trials fly each fault several times in flights of their own and write the figures
(``TIFS_LONG_TESTS=1``; docs/zenoh.md has the table).
"""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT
from helpers import netns
from helpers.two_host import TwoHostFlight, make_certificates
from helpers.two_host_figures import (
    box_outcome,
    ground_accounting,
    in_span,
    long_summary,
    phase_table,
    revert_bound,
    revert_within_bound,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
SERVO_RATE = "128kbit"  # below what the lockstep servo link carries here (about 170 kbit/s down, docs/zenoh.md)


@pytest.fixture(scope="module")
def lab():
    why = netns.unavailable_reason()
    if why:
        pytest.skip(f"two hosts in network namespaces: {why}")
    try:
        lab = netns.Lab().up()
    except netns.NetnsUnavailableError as exc:
        pytest.skip(f"two hosts in network namespaces: {exc}")
    try:
        yield lab
    finally:
        left = lab.down()
    assert left == [], f"namespaces left behind: {left}"


@pytest.fixture(scope="module")
def certs(lab, tmp_path_factory):
    return make_certificates(tmp_path_factory.mktemp("certs"))


def test_the_lab_stays_apart_and_leaves_nothing_behind():
    """Each namespace has only its loopback and its own links, and down() stops what runs inside and removes
    the namespaces, also when processes are still running there."""
    why = netns.unavailable_reason()
    if why:
        pytest.skip(f"two hosts in network namespaces: {why}")
    lab = netns.Lab().up()
    try:
        for role in netns.ROLES:
            links = json.loads(lab.sh(role, "ip", "-j", "link", "show").stdout)
            assert sorted(x["ifname"] for x in links) == sorted(["lo", *netns.LINKS[role]])
            routes = json.loads(lab.sh(role, "ip", "-j", "route", "show").stdout)
            assert all("gateway" not in r for r in routes) and all(r.get("dst") != "default" for r in routes)
        sleeper = lab.popen("box", ["sleep", "600"])
    finally:
        left = lab.down()
    assert left == [] and sleeper.wait(10) is not None
    assert not set(lab.names.values()) & set(
        subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split()
    )


def test_the_delay_relay_holds_every_byte_for_its_delay():
    """The relay in place of netem: nothing arrives before its delay, each way (it can only be later)."""
    srv = socket.create_server(("127.0.0.1", 0))
    target = srv.getsockname()[1]

    def echo() -> None:
        conn, _ = srv.accept()
        with conn:
            while data := conn.recv(4096):
                conn.sendall(data)

    threading.Thread(target=echo, daemon=True).start()
    with socket.create_server(("127.0.0.1", 0)) as probe:
        port = probe.getsockname()[1]
    delay = 0.05
    relay = subprocess.Popen(
        [
            sys.executable,
            str(ROOT / "test" / "helpers" / "delay_relay.py"),
            "--listen",
            f"127.0.0.1:{port}",
            "--to",
            f"127.0.0.1:{target}",
            "--delay",
            str(delay),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert json.loads(relay.stdout.readline())["event"] == "ready"
        with socket.create_connection(("127.0.0.1", port)) as s:
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            trips = []
            for i in range(20):
                msg = f"{i:04d}".encode() * 25
                t0 = time.monotonic()
                s.sendall(msg)
                got = b""
                while len(got) < len(msg):
                    got += s.recv(4096)
                trips.append(time.monotonic() - t0)
                assert got == msg
        print(f"relay round trip {1e3 * min(trips):.1f} to {1e3 * max(trips):.1f} ms for {2e3 * delay:.0f} ms asked")
        assert min(trips) >= 2 * delay
    finally:
        relay.terminate()
        out = relay.communicate(timeout=15)[0]
        srv.close()
    stopped = json.loads(out.splitlines()[-1])
    assert stopped["event"] == "stopped" and stopped["bytes_down"] == stopped["bytes_up"] == 20 * 100


def _fly_the_faults(lab, flight: TwoHostFlight) -> None:
    """One engaged flight, the faults one after another, each held for frames of the graph (the partitions
    for 2 s of wall time), the servo partition last: it trips the VSS."""
    nothing = lambda: None  # noqa: E731
    both = {"box": "s0", "vss": "s0"}
    flight.procs["servo_box"].wait_event("engaged", 600)
    flight.phase("clean", nothing, nothing, frames=20)
    flight.phase(
        "ground link partition 2 s",
        lambda: lab.partition("ground", "g0"),
        lambda: lab.heal("ground"),
        seconds=2.0,
        dropped=lambda: lab.dropped("ground", "partition"),
    )
    flight.phase(
        f"rate limit {SERVO_RATE}",
        lambda: lab.rate_limit(both, SERVO_RATE),
        lambda: lab.unlimit(both),
        frames=40,
        tbf_vss=lambda: lab.tbf_stats("vss", "s0"),
    )
    flight.phase(
        "delay 50 ms each way", lambda: flight.relay_signal(True), lambda: flight.relay_signal(False), frames=20
    )
    flight.phase(
        "loss 5 %",
        lambda: lab.loss("box", "s0", 5),
        lambda: lab.heal("box"),
        frames=40,
        dropped=lambda: lab.dropped("box", "loss"),
    )
    cut = flight.phase(
        "servo link partition 2 s",
        lambda: lab.partition("box", "s0"),
        lambda: lab.heal("box"),
        seconds=2.0,
        dropped=lambda: lab.dropped("box", "partition"),
    )
    flight.wait_box_event("vss_link_up", since=cut["m1"])


@pytest.mark.timeout(1200)  # one flight of the rig with four stations, on a loaded 2-core machine
def test_the_two_host_rig_flies_through_link_faults(lab, certs, tmp_path):
    flight = TwoHostFlight(lab, certs, tmp_path / "flight", duration=8.0, relay_delay=0.05, relay_off=True)
    try:
        flight.start_stations()
        flight.start_rig()
        _fly_the_faults(lab, flight)
        r = flight.finish()
    finally:
        flight.close()
    phases = {ph["name"]: ph for ph in r.phases}
    table = phase_table(r)
    box = box_outcome(r)
    cut = phases["servo link partition 2 s"]
    ground = ground_accounting(r, [phases["ground link partition 2 s"]], disturbed_at=cut["t0"])
    print("\n" + "\n".join(json.dumps(row) for row in table))
    print(json.dumps({"box": box, "ground": ground, "relay": r.relay}))
    out = r.rig_output

    # the stations came up as the README says, over mutual TLS between the hosts' addresses
    assert r.box("ready")[0]["profile"] == "servo_box.json5" and box["engaged_at"] == [100], out
    assert r.bridge().get("servo_link.profile") == "vss.json5", r.bridge()
    assert lab.stray_packets() == {"vss": 0, "box": 0, "ground": 0}, "only the Zenoh links cross between hosts"

    # every hand-over to the safety pilot within the fail-safe bound, and the VSS tripped
    assert box["reverts"], "the servo partition hands the surfaces to the safety pilot, if nothing did before"
    for rev in box["reverts"] + box["after_flight"]:
        # the block's third frame without an engage-enable (fewer in this run if a link back paused an earlier one)
        assert rev["reason"] in ("vss link lost", "silence") and 1 <= rev["free_frames"] <= 3, rev
        bound = revert_bound(box, rev)
        assert revert_within_bound(rev, bound), (rev, bound)
    assert r.trips() and r.rig_status == 1 and "error" not in r.summary, out

    # the partition cut the box off from the VSS, and the link came back: the VSS drives the box again
    assert cut["dropped"] > 0 and any(in_span(e, cut) for e in r.box("vss_link_lost")), box
    assert any(t > cut["m1"] for t in box["link_ups"]), box
    assert any(e["t"] > cut["m1"] for e in r.box("driven")), box

    # the ground station: nothing lost but what the partitions ate, every loss reported, the rig's values
    assert ground["in_order"] and ground["value_mismatches"] == [], ground
    assert ground["recorded"] == ground["reported_samples"] == ground["received"], ground
    assert ground["first"] == 0 and ground["missing_tail_before_disturbance"] == 0, ground
    assert ground["unexplained"] == [], ground
    assert ground["lost_on_link"] == ground["missing_in_outage"], ground
    assert ground["never_sampled"] == ground["missing_after_disturbance"], ground
    assert ground["downlink_frames"] == ground["frames_made"], ground
    assert ground["reported_gaps"] + ground["missing_tail"] == ground["missing"], "the station reports every gap"
    assert r.downlink["downlink.dropped_queue_full"] == "0" and r.downlink["downlink.send_errors"] == "0"
    assert ground["downlink_queued"] == ground["downlink_sent"], ground


# ---------------------------------------------------------------------------------------------------------
# Long trials: each fault in flights of its own, several times
# ---------------------------------------------------------------------------------------------------------
TRIALS = int(os.environ.get("TIFS_NETNS_TRIALS", "3"))
FAULTS = ("servo partition", "ground partition", "loss 5 %", "rate 128kbit", "rate 64kbit", "delay 50 ms")


def _one_fault(lab, flight: TwoHostFlight, fault: str) -> None:
    both = {"box": "s0", "vss": "s0"}
    flight.procs["servo_box"].wait_event("engaged", 600)
    flight.phase("clean", lambda: None, lambda: None, frames=40)
    if fault == "servo partition":
        flight.phase(
            fault,
            lambda: lab.partition("box", "s0"),
            lambda: lab.heal("box"),
            seconds=2.0,
            dropped=lambda: lab.dropped("box", "partition"),
        )
    elif fault == "ground partition":
        flight.phase(
            fault,
            lambda: lab.partition("ground", "g0"),
            lambda: lab.heal("ground"),
            seconds=2.0,
            dropped=lambda: lab.dropped("ground", "partition"),
        )
    elif fault == "loss 5 %":
        flight.phase(
            fault,
            lambda: lab.loss("box", "s0", 5),
            lambda: lab.heal("box"),
            frames=300,
            dropped=lambda: lab.dropped("box", "loss"),
        )
    elif fault.startswith("rate"):
        rate = fault.split()[1]
        flight.phase(
            fault,
            lambda: lab.rate_limit(both, rate),
            lambda: lab.unlimit(both),
            frames=300,
            tbf_vss=lambda: lab.tbf_stats("vss", "s0"),
            tbf_box=lambda: lab.tbf_stats("box", "s0"),
        )
    else:
        flight.phase(fault, lambda: flight.relay_signal(True), lambda: flight.relay_signal(False), frames=150)


@pytest.mark.long
@pytest.mark.timeout(1200 * TRIALS)
@pytest.mark.parametrize("fault", FAULTS)
def test_long_trials_of_each_link_fault(lab, certs, tmp_path, fault):
    results = []
    folder = Path(os.environ.get("TIFS_NETNS_RESULTS", tmp_path / "results"))
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / f"{fault.replace(' ', '_').replace('%', 'pct')}.json"
    for trial in range(TRIALS):
        flight = TwoHostFlight(
            lab,
            certs,
            tmp_path / f"trial{trial}",
            duration=6.0,
            relay_delay=0.05 if fault.startswith("delay") else None,
            relay_off=True,
        )
        try:
            flight.start_stations()
            flight.start_rig()
            _one_fault(lab, flight, fault)
            r = flight.finish()
        finally:
            flight.close()
        outages = [ph for ph in r.phases if ph["name"] == "ground partition"]
        cuts = [ph["t0"] for ph in r.phases if ph["name"] == "servo partition"]
        row = {
            "fault": fault,
            "trial": trial,
            "rig_status": r.rig_status,
            "trips": r.trips(),
            "phases": phase_table(r),
            "box": box_outcome(r),
            "ground": ground_accounting(r, outages, min(cuts, default=math.inf)),
            "bridge": {k: v for k, v in r.bridge().items() if k.startswith("servo_link")},
            "downlink": {k: v for k, v in r.downlink.items() if k.startswith("downlink")},
            "relay": r.relay,
        }
        print(json.dumps(row), flush=True)
        results.append(row)
        out.write_text(json.dumps(results, indent=1))
        box, ground = row["box"], row["ground"]
        for rev in box["reverts"] + box["after_flight"]:
            bound = revert_bound(box, rev)
            assert revert_within_bound(rev, bound), (rev, bound)
        assert not box["reverts"] or r.trips(), "a hand-over to the safety pilot trips the VSS"
        assert ground["unexplained"] == [] and ground["missing_tail_before_disturbance"] == 0, ground
        assert ground["reported_gaps"] + ground["missing_tail"] == ground["missing"], ground
        assert ground["lost_on_link"] == ground["missing_in_outage"], ground
        assert ground["never_sampled"] == ground["missing_after_disturbance"], ground
        assert ground["downlink_frames"] == ground["frames_made"], ground
    print(json.dumps(long_summary(results)), flush=True)
