"""bench/benchmarks/: every benchmark runs in its tiny mode and writes well-formed JSON with every field.

No figure is checked against a target here: timing is measured only by ``tifs bench`` itself, beside its
baselines from the same run (a shared machine). What is checked: the benchmarks run end to end on the real rig,
recorder, reducer and JSBSim; every result has its fields and its verdict rows; and the pieces with a closed
form (percentiles, verdicts, the benchmark scenarios, the tiling of a bag) give exactly what they should.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tifs_vss.cli.bench import benchmarks
from tifs_vss.core.contract import signals
from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.io import bag

ROOT = Path(__file__).resolve().parents[1]
TARGET_KEYS = {"name", "value", "unit", "baseline", "baseline_name", "baseline_unit", "limit", "target", "met", "note"}
bench = benchmarks()  # the package bench/benchmarks/ of this checkout
DIST_KEYS = {"n", "p50_ms", "p99_ms", "max_ms", "mean_ms"}


@pytest.fixture(scope="module")
def tiny_all(tmp_path_factory):
    """One ``tifs bench all --tiny`` (two short rigs, one after the other), its stdout and its results file.
    (bench.ros_env() is the session's environment of the ros_env fixture: its domain, loopback only.)"""
    tmp = tmp_path_factory.mktemp("bench")
    out = tmp / "results.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tifs_vss.cli",
            "bench",
            "all",
            "--tiny",
            "--output",
            str(out),
            "--work",
            str(tmp / "w"),
        ],
        capture_output=True,
        text=True,
        env=bench.ros_env(),
        timeout=900,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout), json.loads(out.read_text()), proc.stderr


def _check_targets(res: dict) -> None:
    assert res["targets"], res["benchmark"]
    for t in res["targets"]:
        assert set(t) == TARGET_KEYS, t
        assert t["met"] in (True, False, None)
        assert isinstance(t["name"], str) and t["target"]
        if t["limit"] is not None and t["value"] is not None:
            assert t["met"] is not None


def _check_dist(d: dict) -> None:
    assert DIST_KEYS <= set(d), d
    if d["n"]:
        assert d["p50_ms"] <= d["p99_ms"] <= d["max_ms"]


@pytest.mark.slow
def test_all_tiny_writes_every_benchmark(tiny_all):
    doc, written, stderr = tiny_all
    assert doc == written  # stdout and the results file are the same document
    assert set(doc) >= {"date", "git_head", "plan", "machine", "results", "wall_s"}
    assert doc["plan"] == "tiny"
    assert len(doc["machine"]["load_avg"]) == 3 and len(doc["machine"]["load_avg_end"]) == 3
    assert list(doc["results"]) == list(bench.NAMES)
    for name, res in doc["results"].items():
        assert "error" not in res, (name, res.get("error"))
        assert res["benchmark"] == name
        assert {"wall_s", "load_avg_before", "load_avg_after"} <= set(res)
        _check_targets(res)
    assert "benchmark" in stderr and ("MISSED" in stderr or "met" in stderr)  # the table


@pytest.mark.slow
def test_rig_latency_fields(tiny_all):
    res = tiny_all[0]["results"]["rig_latency"]
    assert res["hops"] == bench.LATENCY_HOPS
    (entry,) = res["rates"]
    assert entry["rate_hz"] == 100.0
    base = entry["baselines"]
    _check_dist(base["sleep_loop"])
    assert base["sleep_loop"]["n"] == base["sleep_loop"]["frames"] > 0
    _check_dist(base["pingpong"]["per_hop"])
    assert base["pingpong"]["matched"] and base["pingpong"]["sent"] > 0
    assert base["pingpong"]["per_hop"]["n"] == 2 * base["pingpong"]["answered"]  # two hops per answered ping
    (run,) = entry["runs"]  # tiny: the engaged run only
    assert run["kind"] == "engaged"
    for key in ("exit_status", "engaged", "trip_frame", "frames_expected", "frames_published", "frames_not_published"):
        assert key in run
    assert run["frames_published"] > 0
    _check_dist(run["latency"]["pilot_to_cmd"])
    assert run["latency"]["pilot_to_cmd"]["n"] > 0
    assert set(run["lateness"]) == set(bench.NODE_TOPICS)
    for d in run["lateness"].values():
        _check_dist(d)
        assert "over_one_period" in d and "frames_missing" in d
    assert set(run["diagnostics_window"]) >= set(bench.NODE_TOPICS)
    assert "lateness_ms_p99" in run["airframe"]
    names = [t["name"] for t in res["targets"]]
    assert any("p99 pilot force to surface command" in n for n in names)
    assert sum("frame lateness" in n for n in names) == len(bench.NODE_TOPICS)


@pytest.mark.slow
def test_lockstep_batch_recorder_reduce_memory_fields(tiny_all):
    r = tiny_all[0]["results"]
    ls = r["lockstep_rtf"]
    assert ls["rig_exit_status"] == 0 and ls["node_processes"] == 8 and ls["processes"] >= 9
    assert ls["real_time_factor"] > 0 and ls["batch"]["real_time_factor"] > 0
    bj = r["batch_vs_jsbsim"]
    assert bj["jsbsim"]["frames_per_second"] > 0 and bj["single"]["frames_per_second"] > 0
    assert [e["members"] for e in bj["ensembles"]] == list(bench.TINY.batch_ensembles)
    cp = r["campaign"]
    assert [x["workers"] for x in cp["runs"]] == [1, 2] * bench.TINY.campaign_rounds
    assert all(x["flights"] == bench.TINY.campaign_seeds and not x["lost"] and not x["errors"] for x in cp["runs"])
    assert cp["ratio"] > 0
    rec = r["recorder"]
    (run,) = rec["runs"]
    assert run["multiple"] == bench.RECORDER_MULTIPLE
    assert run["sent"] == run["in_bag"] + run["dropped"] and run["in_bag"] > 0 and run["bag_bytes"] > 0
    assert run["recorder_status"] == 0 and run["mb_per_second"] > 0
    red = r["reduce"]
    assert red["bag"]["messages"] == red["rosbags"]["messages"] > 0  # rosbags read every message written
    assert red["bag"]["reused_cache"] is False
    assert Path(red["tifs_reduce"]["report"]).name == "index.html"
    assert "/tifs/state" in red["tifs_reduce"]["topics_read"]
    mem = r["memory"]
    # every node measured: alone in its process, or in a composed process of the default layout
    in_processes = set(mem["processes"]) | {n for p in mem["hosted"] if p in mem["processes"] for n in mem["hosted"][p]}
    assert set(bench.NODE_TOPICS) <= in_processes and "rig" in mem["processes"]
    assert mem["bare_rclpy_node"]["rss_mb"] > 0
    for rec in mem["processes"].values():
        assert rec["rss_mb"] > 0 and rec["runs"]


def test_dist_percentiles_and_period_count():
    d = bench.dist([0.001 * i for i in range(1, 102)], period=0.05)  # 1 .. 101 ms
    assert d["n"] == 101 and d["p50_ms"] == pytest.approx(51.0) and d["max_ms"] == pytest.approx(101.0)
    assert d["p99_ms"] == pytest.approx(100.0)  # numpy's linear percentile: 1 + 0.99 * 100
    assert d["over_one_period"] == 51  # 51 .. 101 ms exceed 50 ms
    empty = bench.dist([math.nan])
    assert empty["n"] == 0 and empty["p99_ms"] is None


def test_target_verdicts():
    assert bench.target("a", 4.0, 5.0, unit="ms", target_text="<= 5")["met"] is True
    assert bench.target("a", 6.0, 5.0, unit="ms", target_text="<= 5")["met"] is False
    assert bench.target("a", 6.0, 5.0, unit="x", target_text=">= 5", higher_is_better=True)["met"] is True
    assert bench.target("a", None, 5.0, unit="ms", target_text="<= 5")["met"] is None
    assert bench.target("a", 1.0, None, unit="MB", target_text="-")["met"] is None
    text = bench.table([{"benchmark": "b", "targets": [bench.target("fig", 6.0, 5.0, unit="ms", target_text="<= 5")]}])
    assert "MISSED" in text and "fig" in text


def test_bench_scenario_loads_through_the_overlay(tmp_path, monkeypatch):
    name, text = bench.bench_scenario_text("elevator_step", 200.0, 60.0)
    overlay = bench.config_overlay(tmp_path, {name: text})
    monkeypatch.setenv("TIFS_CONFIG_DIR", str(overlay))
    sc = scenario_mod.load(name)
    base = scenario_mod.load("elevator_step")
    assert sc.frame_rate == 200.0 and sc.duration == 60.0 and sc.n_frames == 12000
    assert sc.engage_time == base.engage_time and sc.seed == base.seed
    assert (overlay / "rig.yaml").is_symlink() and (overlay / "nodes.yaml").is_symlink()
    assert scenario_mod.load("aileron_step").name == "aileron_step"  # the shipped ones are still there


def test_synthesize_tiles_and_restamps(tmp_path):
    seg = tmp_path / "seg"
    with bag.BagWriter(seg) as w:
        for k in range(5):
            w.write_record("tifs", signals.AircraftState(frame=k, stamp=k * 0.01, q=float(k)))
            w.write_record("cmd", signals.SurfaceCommands(frame=k, stamp=k * 0.01))
    p = bench.Progress(quiet=True)
    info = bench.synthesize_hour(seg, tmp_path / "long", 0.12, 100.0, p)
    assert info["frames"] == 12 and info["messages"] == 24 and info["segment_frames"] == 5
    q = bag.read_signals(tmp_path / "long", ["tifs.q"])["tifs.q"]
    np.testing.assert_array_equal(q.frame, np.arange(12))
    np.testing.assert_allclose(q.t, np.arange(12) * 0.01, atol=1e-9)
    np.testing.assert_array_equal(q.values, [0, 1, 2, 3, 4] * 2 + [0, 1])  # frame k is segment frame k mod 5
    from rosbags.highlevel import AnyReader

    with AnyReader([tmp_path / "long"]) as r:  # the independent reader sees the re-stamped headers
        stamps = [r.deserialize(raw, c.msgtype).header.stamp for c, _, raw in r.messages() if c.topic == "/tifs/state"]
    assert [s.sec * 10**9 + s.nanosec for s in stamps] == [k * 10_000_000 for k in range(12)]
