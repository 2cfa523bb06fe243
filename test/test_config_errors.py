"""Configuration errors in every config file stop the tools before anything starts.

For every file of config/ (the YAML files, the models, conditions, scenarios and gain sets, the Zenoh
profiles) and every kind of fault -- malformed text, an unknown key, a missing key, a wrong type, an
out-of-range value -- a broken copy of the whole config directory is written to tmp_path and the tool that
reads the file is run on it through ``TIFS_CONFIG_DIR`` (tifs_vss.core.contract.config.config_dir). Each must answer
with ONE line naming the file, the key, the value and what was expected, and exit status 2, before any
process, session or flight starts:

* in-process through the ``tifs`` entry point (``tifs_vss.cli.main``: trim, gains, sim, plan, rig,
  patch-panel), which is what the console script runs;
* the Zenoh profiles and link settings through the loaders the Zenoh stations call first (``tifs servo-box``
  and ``tifs ground`` would otherwise open a session), one of them also as a real ``tifs servo-box`` process;
* config/nodes.yaml (ROS parameters) through a real node executable with ``--params-file``;
* and a few real ``tifs`` processes for the exit status itself.

Faults are generated from each file's own content: the first documented quantity with a range gets a value
beyond it (out of range) or a string (wrong type); a required key is removed (the first top-level key whose
removal the loader reports); an unknown key is added at the top and inside the first section.
"""

from __future__ import annotations

import copy
import functools
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
FAULTS = ("malformed", "unknown_key", "unknown_nested_key", "missing_key", "wrong_type", "out_of_range")
SIM = ["sim", "--scenario", "elevator_step", "--duration", "0.02", "--gains", "phase_i", "--progress", "off"]


def _cli_for(rel: str) -> list[str] | None:
    """The ``tifs`` command that reads a config file first (None: not a tifs-command file)."""
    d, name = (rel.split("/", 1) + [""])[:2] if "/" in rel else ("", rel)
    stem = Path(rel).stem
    if d == "models":
        return ["trim", "--model", rel, "--condition", "conditions/section_5_3.yaml", "--no-derivatives"]
    if d == "conditions":
        return ["trim", "--condition", rel, "--no-derivatives"]
    if d == "gains":
        return ["gains", "--show", rel]
    if d == "campaigns":
        return ["campaign", rel, "--check"]
    if d == "scenarios":
        return ["sim", "--scenario", stem, "--duration", "0.02", "--gains", "phase_i", "--progress", "off"]
    return {
        "tifs.yaml": ["trim", "--condition", "conditions/section_5_3.yaml", "--no-derivatives"],
        "planner.yaml": [
            "plan",
            "--model",
            "models/bomber_table_3_1.yaml",
            "--condition",
            "conditions/section_5_3.yaml",
            "--settings",
            "planner.yaml",
            "--quick",
        ],
        # a scenario that does not exist: the rig description is read first, so a good one would fail on the
        # scenario (status 2 too, but naming another file) and nothing can start either way
        "rig.yaml": ["rig", "--no-record", "--scenario", "no_such_scenario"],
        "patch_panel.yaml": ["patch-panel", "--topics"],
        "fdr.yaml": ["record", "--fdr-from", "no_such_bag", "--output", "no_such_output"],
        "cockpit.yaml": ["cockpit", "--print-config"],
    }.get(name, SIM)


# which files are read by something other than the tifs entry point
NODE_PARAMS = {"nodes.yaml"}
ZENOH_LINK = {"zenoh_link.yaml"}


def config_files() -> list[str]:
    out = []
    for p in sorted(CONFIG.rglob("*")):
        if p.is_file() and p.suffix in (".yaml", ".json5"):
            out.append(str(p.relative_to(CONFIG)))
    return out


# ---------------------------------------------------------------------------------------------------------
# Faults
# ---------------------------------------------------------------------------------------------------------
def _quantities(node: Any, path: tuple = ()) -> list[tuple[tuple, dict]]:
    """Every documented quantity ({value: number, ...}) of a YAML tree, in file order."""
    out = []
    if isinstance(node, dict):
        if "value" in node and isinstance(node["value"], (int, float)) and not isinstance(node["value"], bool):
            return [(path, node)]
        for k, v in node.items():
            out += _quantities(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _quantities(v, (*path, i))
    return out


def _get(tree: Any, path: tuple) -> Any:
    for k in path:
        tree = tree[k]
    return tree


def _key_text(path: tuple) -> str:
    """The last mapping key of a path (what the one-line error must name)."""
    return next(str(k) for k in reversed(path) if isinstance(k, str))


@functools.cache
def _parsed(rel: str) -> Any:
    return yaml.safe_load((CONFIG / rel).read_text())


def fault(rel: str, kind: str) -> tuple[str, str, str] | None:
    """(new text, key the error must name, value the error must show) for one fault of one YAML file; None when
    the file has no such part (a file without ranged values has no out-of-range fault)."""
    text = (CONFIG / rel).read_text()
    if kind == "malformed":
        return text + "\nbroken: [unclosed, {mapping\n", "<top level>", "malformed YAML at line"
    data = copy.deepcopy(_parsed(rel))
    if kind == "unknown_key":
        data["zz_unknown_key"] = 1
        return yaml.safe_dump(data, sort_keys=False), "zz_unknown_key", "zz_unknown_key"
    if kind == "unknown_nested_key":
        first = next((k for k, v in data.items() if isinstance(v, dict) and "value" not in v), None)
        if first is None:
            return None
        data[first]["zz_unknown_key"] = 1
        return yaml.safe_dump(data, sort_keys=False), "zz_unknown_key", "zz_unknown_key"
    if kind == "missing_key":
        key = MISSING.get(rel, next(iter(data)))
        del data[key]
        # without aircraft_file a model file is a whole aircraft, and the first aircraft key it lacks is named
        named = "mass" if rel == "models/tifs_identity.yaml" else key
        return yaml.safe_dump(data, sort_keys=False), named, "<missing>"
    if (rel, kind) in SPECIAL:
        path, value, key, shown = SPECIAL[rel, kind]
        _get(data, path[:-1])[path[-1]] = value
        return yaml.safe_dump(data, sort_keys=False), key, shown
    ranged = [(p, q) for p, q in _quantities(data) if "min" in q or "max" in q]
    if kind == "wrong_type":
        qs = ranged or _quantities(data)
        if not qs:
            return None
        path, q = qs[0]
        q["value"] = "fast"
        return yaml.safe_dump(data, sort_keys=False), _key_text(path), "fast"
    if kind == "out_of_range":
        if not ranged:  # no range written: infinity is out of every range
            qs = _quantities(data)
            if not qs:
                return None
            path, q = qs[0]
            q["value"] = math.inf
            return yaml.safe_dump(data, sort_keys=False), _key_text(path), "inf"
        path, q = ranged[0]
        hi, lo = q.get("max"), q.get("min")
        q["value"] = (hi + 10 * (abs(hi) + 1)) if hi is not None else (lo - 10 * (abs(lo) + 1))
        return yaml.safe_dump(data, sort_keys=False), _key_text(path), f"{q['value']:g}"
    raise ValueError(kind)


# required keys chosen by hand where the first top-level key is documentation (name, description) or optional
MISSING: dict[str, str] = {
    **{f"conditions/{c.name}": "altitude" for c in (CONFIG / "conditions").glob("*.yaml")},
    "feel.yaml": "column",
    "models/tifs_identity.yaml": "aircraft_file",
}
# files without documented quantities: (path, value, key named, value shown) for a wrong type and an out-of-range
SPECIAL: dict[tuple[str, str], tuple[tuple, Any, str, str]] = {
    ("models/tifs_identity.yaml", "wrong_type"): (("aircraft_file",), 42, "aircraft_file", "42"),
    ("models/tifs_identity.yaml", "out_of_range"): (
        ("model", "inputs", "elevator"),
        "gear_box",
        "elevator",
        "gear_box",
    ),
    ("patch_panel.yaml", "wrong_type"): (("topics", "pilot", "type"), 42, "type", "42"),
    ("patch_panel.yaml", "out_of_range"): (("topics", "pilot", "qos"), "no_such_profile", "qos", "no_such_profile"),
}


def json5_fault(rel: str, kind: str) -> tuple[str, str, str] | None:
    text = (CONFIG / rel).read_text()
    body = text.index("{")
    if kind == "malformed":
        return text + "\n}}\n", "", "a valid Zenoh"
    if kind == "unknown_key":
        return text[: body + 1] + "\n  zz_unknown_key: 1," + text[body + 1 :], "zz_unknown_key", ""
    # Zenoh's parser names the place (line and column) and the value, not the key
    if kind == "wrong_type":
        return re.sub(r'mode: "peer"', "mode: 42", text, count=1), "line", "42"
    if kind == "out_of_range":
        return re.sub(r'mode: "peer"', 'mode: "satellite"', text, count=1), "line", "satellite"
    return None  # json5 profiles: every key is optional (Zenoh's defaults); no missing-key fault


# ---------------------------------------------------------------------------------------------------------
# Running the tools on a broken copy
# ---------------------------------------------------------------------------------------------------------
def broken_config(tmp: Path, rel: str, text: str) -> Path:
    root = tmp / "config"
    shutil.copytree(CONFIG, root)
    (root / rel).write_text(text)
    return root


def _clear_caches() -> None:
    from tifs_vss.core.contract import patch_panel
    from tifs_vss.core.physics import tifs_aero

    patch_panel.default.cache_clear()
    tifs_aero._cached.cache_clear()


def run_tifs(argv: list[str], root: Path, monkeypatch, capsys) -> tuple[int, str]:
    """``tifs <argv>`` in this process on the config directory ``root``: (exit status, stderr)."""
    from tifs_vss import cli

    monkeypatch.setenv("TIFS_CONFIG_DIR", str(root))
    monkeypatch.chdir(root.parent)  # relative paths resolve in the broken copy, never in the checkout
    _clear_caches()
    capsys.readouterr()
    try:
        rc = cli.main(argv)
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 1
    finally:
        _clear_caches()
    return rc, capsys.readouterr().err


def check_line(err: str, rel: str, key: str, value: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one line, got {len(lines)}:\n{err}"
    line = lines[0]
    assert Path(rel).name in line, f"the file is not named: {line}"
    assert key in line, f"the key {key!r} is not named: {line}"
    assert value in line, f"the value {value!r} is not shown: {line}"
    assert "expected" in line, f"what was expected is not said: {line}"


YAML_CASES = [
    (rel, kind) for rel in config_files() if rel.endswith(".yaml") and rel not in NODE_PARAMS for kind in FAULTS
]


@pytest.mark.parametrize(("rel", "kind"), YAML_CASES)
def test_a_broken_yaml_file_stops_its_tool_with_one_line(rel, kind, tmp_path, monkeypatch, capsys):
    f = fault(rel, kind)
    if f is None:
        pytest.skip(f"{rel} has no part for a {kind} fault")
    text, key, value = f
    root = broken_config(tmp_path, rel, text)
    if rel in ZENOH_LINK:
        from tifs_vss.core.contract.config import ConfigError
        from tifs_vss.io import zenoh_link

        monkeypatch.setenv("TIFS_CONFIG_DIR", str(root))
        with pytest.raises(ConfigError) as exc:
            zenoh_link.load_settings(root / rel)
        check_line(f"config error: {exc.value}", rel, key, value)
        return
    rc, err = run_tifs(_cli_for(rel), root, monkeypatch, capsys)
    assert rc == 2, f"tifs {' '.join(_cli_for(rel))}: exit {rc}\n{err}"
    check_line(err, rel, key, value)


@pytest.mark.parametrize("rel", [r for r in config_files() if r.endswith(".json5")])
@pytest.mark.parametrize("kind", ("malformed", "unknown_key", "wrong_type", "out_of_range"))
def test_a_broken_zenoh_profile_is_refused_before_a_session_opens(rel, kind, tmp_path, monkeypatch):
    from tifs_vss.core.contract.config import ConfigError
    from tifs_vss.io import zenoh_link

    f = json5_fault(rel, kind)
    text, key, value = f
    root = broken_config(tmp_path, rel, text)
    monkeypatch.setenv("TIFS_CONFIG_DIR", str(root))
    with pytest.raises(ConfigError) as exc:
        zenoh_link.build_config(Path(rel).stem)
    check_line(f"config error: {exc.value}", rel, key, value)


# ---------------------------------------------------------------------------------------------------------
# ROS parameters (config/nodes.yaml) through a node executable, and real tifs processes for the exit status
# ---------------------------------------------------------------------------------------------------------
NODE_FAULTS = {
    "out_of_range": ("stall_timeout: 1.0", "stall_timeout: 0.0", "stall_timeout", "0.0"),
    "wrong_type": ("stall_timeout: 1.0", "stall_timeout: fast", "stall_timeout", "fast"),
    "unknown_key": ("stall_timeout: 1.0", "stall_timout: 1.0", "stall_timout", "stall_timout"),
    "malformed": ("stall_timeout: 1.0", "stall_timeout: [1.0", "stall_timeout", "line"),
}


def _node_executable(name: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return f"{get_package_prefix('tifs_vss')}/lib/tifs_vss/{name}"


@pytest.mark.parametrize("kind", NODE_FAULTS)
def test_a_broken_node_parameter_file_stops_the_node(kind, tmp_path, ros_env):
    """A node started with a broken ``--params-file`` exits 2 with one line before it joins the graph (no
    required key: every parameter has a declared default, so a missing one is not an error)."""
    old, new, key, value = NODE_FAULTS[kind]
    text = (CONFIG / "nodes.yaml").read_text()
    assert old in text
    params = tmp_path / "nodes.yaml"
    params.write_text(text.replace(old, new))
    try:
        p = subprocess.run(
            [_node_executable("feel_system"), "--ros-args", "--params-file", str(params)],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=90,  # a node that accepts the file runs on: this is how long it has to refuse it (loaded machine)
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"feel_system started with {new!r} in its parameter file (no error within 90 s)")
    assert p.returncode == 2, f"exit {p.returncode}:\n{p.stderr[-1500:]}"
    line = p.stderr.strip()
    assert key in line and value in line and "expected" in line and len(line.splitlines()) == 1, line
    assert "nodes.yaml" in line, f"the file is not named: {line}"


@pytest.mark.parametrize(
    ("argv", "rel", "old", "new", "key"),
    [
        (SIM, "feel.yaml", "max_force: {value: 100.0", "max_force: {value: 1000.0", "max_force"),
        (["rig", "--no-record", "--scenario", "no_such_scenario"], "rig.yaml", "clock: lockstep", "clock: 42", "clock"),
        (
            ["servo-box", "--profile", "servo_box", "--listen", "tcp/127.0.0.1:0", "--link-config", "zenoh_link.yaml"],
            "zenoh_link.yaml",
            "period: {value: 20,",
            "period: {value: 2000,",
            "period",
        ),
    ],
    ids=["sim-feel", "rig-rig", "servo_box-zenoh_link"],
)
def test_the_tifs_command_exits_2_with_one_line(argv, rel, old, new, key, tmp_path, ros_env):
    """Real ``tifs`` processes, for the exit status and stderr as a user sees them."""
    text = (CONFIG / rel).read_text()
    assert old in text, f"{rel} changed: pick another value for this test"
    root = broken_config(tmp_path, rel, text.replace(old, new, 1))
    env = {**ros_env, "TIFS_CONFIG_DIR": str(root)}
    p = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", *argv], env=env, capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 2, f"tifs {' '.join(argv)}: exit {p.returncode}\n{p.stderr[-1500:]}"
    line = p.stderr.strip()
    assert len(line.splitlines()) == 1 and Path(rel).name in line and key in line and "expected" in line, line


def main() -> None:  # pragma: no cover - a helper to see what every fault gives
    import contextlib
    import io
    import tempfile

    from tifs_vss import cli

    for rel, kind in YAML_CASES:
        f = fault(rel, kind)
        if f is None:
            print(f"{rel:40s} {kind:18s} -")
            continue
        with tempfile.TemporaryDirectory() as d:
            root = broken_config(Path(d), rel, f[0])
            os.environ["TIFS_CONFIG_DIR"] = str(root)
            os.chdir(d)
            _clear_caches()
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                try:
                    rc = cli.main(_cli_for(rel)) if rel not in ZENOH_LINK else 0
                except BaseException as exc:
                    rc = f"{type(exc).__name__}: {exc}"
            print(f"{rel:40s} {kind:18s} rc={rc} want {f[1]!r} {f[2]!r} | {err.getvalue().strip()[:200]}")


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    main()
