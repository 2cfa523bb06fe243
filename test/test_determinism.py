"""Determinism regression: golden digests of every shipped scenario's recorded signals.

The batch simulator records every frame signal of the closed loop (``Result.signals``: the same numbers the
lockstep graph puts in its bag, record for record -- test/test_lockstep_equals_batch.py). For each scenario in
config/scenarios, ``test/golden/<scenario>.json`` keeps, for a short flight (:func:`short_frames`: engagement,
the first input and 0.5 s of its response) and for the whole flight:

* ``sha256``: the digest of every signal's float64 bits as computed (NaN canonical), over all and per signal;
* ``samples``: each signal at ``N_SAMPLES`` evenly spaced frames, quantized to 12 significant digits, and its
  largest magnitude -- the portable fingerprint;
* ``platform``: numpy, scipy, Python, glibc, CPU and BLAS of the blessing;

with the reason it was blessed, when, at which commit, and every earlier blessing (``history``).

**Exact or portable.** On the blessing platform (same numpy, scipy, Python, glibc, CPU model and OpenBLAS kernels)
the digest must match bit for bit: any change to any number fails. Elsewhere the last bits differ (OpenBLAS picks
its kernels by CPU or by ``OPENBLAS_CORETYPE``, and sums in another order), so the test compares the quantized
samples within ``PORTABLE_RTOL`` of each signal's magnitude or ``PORTABLE_ATOL``, whichever is larger. Measured
spread of the whole flights across four kernels: 7e-10 of a signal's magnitude at most (docs/reliability_inputs.md);
a change of 1e-4 in any aerodynamic coefficient moves the short flights by far more, and is caught and named
(:func:`test_a_change_of_1e_4_in_an_aerodynamic_coefficient_is_caught_and_named`).
``TIFS_GOLDEN_EXACT=1`` demands the exact digest anywhere.

**Re-blessing** -- only when a number changed on purpose (a corrected formula, new gains, a changed scenario),
never to make a failing test pass without knowing why::

    python test/test_determinism.py --bless --reason "codegen: float path for the EOM"
    python test/test_determinism.py --bless --reason "..." --scenario elevator_step --long

CI checks the short flights of ``CI_SCENARIOS`` (a longitudinal, a lateral and a turbulent one; each flight
costs its gain synthesis, a few seconds); the opt-in long mode (TIFS_LONG_TESTS=1) every scenario, short and
whole.
"""

from __future__ import annotations

import argparse
import datetime as dt
import hashlib
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
GOLDEN = HERE / "golden"
SHORT_AFTER_INPUT = 50  # frames of the short flight after the scenario's first input (0.5 s at 100 Hz)
CI_SCENARIOS = ("elevator_step", "rudder_doublet_flight_1")  # longitudinal in smooth air; lateral in turbulence
N_SAMPLES = 16  # frames of the portable fingerprint, evenly spaced
SIGNIFICANT = 12  # digits of the quantized samples
PORTABLE_RTOL = 1e-8  # of a signal's largest magnitude: 14 x the spread measured across OpenBLAS kernels
PORTABLE_ATOL = 1e-9  # [SI]: a signal of round-off alone (gust estimates in smooth air, 1e-13 m/s)
PHYSICS = [
    "tifs_vss/core/physics/codegen.py",
    "tifs_vss/core/physics/aircraft.py",
    "tifs_vss/core/physics/rigid_body.py",
    "tifs_vss/core/blocks/airframe.py",
    "tifs_vss/core/blocks/model_computer.py",
    "tifs_vss/core/sim/batch.py",
]
REBLESS = (
    "If the change is intended (a corrected formula, new gains, a changed scenario), re-bless with the reason:\n"
    '    python test/test_determinism.py --bless --reason "<why the numbers changed>" --scenario {name}{long}\n'
    "If it is not, a change to the code has moved the numbers of a shipped flight: find it before re-blessing."
)

sys.path.insert(0, str(ROOT))


def scenario_names() -> list[str]:
    from tifs_vss.core.sim import scenario

    return scenario.names()


def short_frames(name: str) -> int:
    """Frames of the short flight: engagement, the first input of the scenario and 0.5 s of its response (the
    shipped scenarios all fly the same trim until their first input, so a shorter flight would not tell them
    apart)."""
    from tifs_vss.core.sim import scenario

    sc = scenario.load(name)
    t = np.arange(sc.n_frames) * sc.dt
    starts = [int(np.flatnonzero(np.abs(v) > 0)[0]) for v in map(np.asarray, sc.channel_values(t).values()) if v.any()]
    first = min(starts) if starts else sc.engage_frame
    return min(sc.n_frames, max(sc.engage_frame, first) + SHORT_AFTER_INPUT)


def fly(name: str, frames: int | None) -> dict[str, np.ndarray]:
    """The recorded signals of one scenario, first ``frames`` frames (None: the whole flight)."""
    from tifs_vss.core.sim import batch, scenario

    sc = scenario.load(name)
    settings = batch.Settings(duration=None if frames is None else frames * sc.dt)
    result = batch.run_scenario(sc, settings, keep_records=False)
    return {n: np.asarray(v) for n, v in result.signals.items()}


def platform_fingerprint() -> dict[str, str]:
    """What the last bits of the numbers depend on: the libraries, libm and the CPU (OpenBLAS kernels)."""
    import scipy

    cpu = ""
    try:
        cpu = next(
            (
                ln.split(":", 1)[1].strip()
                for ln in Path("/proc/cpuinfo").read_text().splitlines()
                if "model name" in ln
            ),
            "",
        )
    except OSError:
        pass
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas_id = f"{blas.get('name')} {blas.get('version')}"
    except Exception:  # numpy without the dict form
        blas_id = "?"
    return {
        "blas_kernels": blas_kernels(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "libc": " ".join(platform.libc_ver()),
        "machine": platform.machine(),
        "cpu": cpu,
        "blas": blas_id,
    }


def blas_kernels() -> str:
    """The OpenBLAS kernels numpy and scipy picked here (by CPU, or by OPENBLAS_CORETYPE): "numpy/scipy"."""
    import ctypes

    names = []
    for pkg, symbol in (("numpy", "scipy_openblas_get_corename64_"), ("scipy", "scipy_openblas_get_corename")):
        libs = sorted((Path(__import__(pkg).__file__).parent.parent / f"{pkg}.libs").glob("*openblas*.so*"))
        try:
            fn = getattr(ctypes.CDLL(str(libs[0])), symbol)
            fn.restype = ctypes.c_char_p
            names.append(fn().decode())
        except (IndexError, OSError, AttributeError):  # another BLAS build: its kernels are not named
            names.append("?")
    return "/".join(names)


def _canonical(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype="<f8")
    return np.where(np.isnan(a), np.nan, a)  # one NaN bit pattern


def _quantize(x: float) -> float | None:
    return float(f"{x:.{SIGNIFICANT}g}") if np.isfinite(x) else None


def digests(signals: dict[str, np.ndarray]) -> dict:
    """The exact digest (over all, and per signal) and the portable fingerprint of a flight's signals."""
    per = {}
    total = hashlib.sha256()
    n = len(next(iter(signals.values())))
    at = np.unique(np.linspace(0, n - 1, N_SAMPLES).round().astype(int))
    for name in sorted(signals):
        a = _canonical(signals[name])
        finite = a[np.isfinite(a)]
        per[name] = {
            "sha256": hashlib.sha256(a.tobytes()).hexdigest()[:16],
            "max_abs": _quantize(float(np.abs(finite).max())) if finite.size else None,
            "samples": [_quantize(float(a[i])) for i in at],
        }
        total.update(name.encode() + b"\0" + a.tobytes())
    return {"sha256": total.hexdigest(), "sample_frames": at.tolist(), "signals": per}


def portable_differences(gold: dict, now: dict, rtol: float = PORTABLE_RTOL, atol: float = PORTABLE_ATOL) -> list[str]:
    """Signals whose quantized samples differ by more than ``rtol`` of the signal's magnitude or ``atol``,
    whichever is larger (or in NaN-ness)."""
    out = []
    for s, g in gold["signals"].items():
        n = now["signals"].get(s)
        if n is None:
            out.append(f"{s}: no longer recorded")
            continue
        tol = max(rtol * max(abs(g["max_abs"] or 0.0), abs(n["max_abs"] or 0.0)), atol)
        for i, (a, b) in enumerate(zip(g["samples"], n["samples"], strict=True)):
            if (a is None) != (b is None) or (a is not None and abs(a - b) > tol):
                out.append(f"{s}: frame {gold['sample_frames'][i]}: {a!r} -> {b!r} (tolerance {tol:.3g})")
                break
    return out


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def golden_path(name: str) -> Path:
    return GOLDEN / f"{name}.json"


def bless(name: str, reason: str, long: bool) -> dict:
    """Fly the scenario, write its digests with the reason, the commit and the platform; keep the history."""
    if not reason.strip():
        raise SystemExit("bless: --reason is required (say why the numbers changed)")
    path = golden_path(name)
    old = json.loads(path.read_text()) if path.exists() else {}
    entry = {
        "blessed_at": dt.datetime.now(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "reason": reason,
        "commit": _git("rev-parse", "--short", "HEAD"),
        "physics_commit": _git("log", "-1", "--format=%h %s", "--", *PHYSICS)[:100],
        "uncommitted_physics": bool(_git("status", "--porcelain", "--", *PHYSICS)),
    }
    doc = {k: v for k, v in old.items() if k != "history"}
    doc.update(scenario=name, **entry, platform=platform_fingerprint())
    for key, frames in (("short", short_frames(name)), ("full", None)):
        if key == "full" and not long:
            doc.pop("full", None)  # a full digest of other code would fail the long test for no reason
            continue
        signals = fly(name, frames)
        doc[key] = {"frames": len(next(iter(signals.values()))), **digests(signals)}
    doc["history"] = [
        *old.get("history", []),
        {**entry, "short": doc["short"]["sha256"][:16], "full": doc.get("full", {}).get("sha256", "")[:16]},
    ]
    GOLDEN.mkdir(exist_ok=True)
    path.write_text(_dumps(doc))
    return doc


def _dumps(doc: dict) -> str:
    """JSON with one line per signal (a diff of a re-blessing shows which signals moved)."""
    lines = []
    for key, value in doc.items():
        if isinstance(value, dict) and "signals" in value:
            head = {k: v for k, v in value.items() if k != "signals"}
            sigs = ",\n".join(f"   {json.dumps(n)}: {json.dumps(v)}" for n, v in value["signals"].items())
            lines.append(f' {json.dumps(key)}: {json.dumps(head)[:-1]}, "signals": {{\n{sigs}\n  }}}}')
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def compare(name: str, key: str) -> list[str]:
    """Differences between the golden digests and a new flight (empty: the same numbers)."""
    path = golden_path(name)
    long = " --long" if key == "full" else ""
    if not path.exists():
        return [f"no golden file {path.relative_to(ROOT)}", REBLESS.format(name=name, long=long)]
    doc = json.loads(path.read_text())
    if key not in doc:
        return [f"{path.name} has no {key!r} digest", REBLESS.format(name=name, long=" --long")]
    gold = doc[key]
    now = digests(fly(name, None if key == "full" else gold["frames"]))
    if now["sha256"] == gold["sha256"]:
        return []
    same_platform = doc.get("platform") == platform_fingerprint()
    exact = same_platform or os.environ.get("TIFS_GOLDEN_EXACT") == "1"
    portable = portable_differences(gold, now)
    if not exact and not portable:
        return []  # another platform: last bits only, within PORTABLE_RTOL
    changed = [s for s in gold["signals"] if now["signals"].get(s, {}).get("sha256") != gold["signals"][s]["sha256"]]
    lines = [
        f"{name} ({key}, {gold['frames']} frames): {len(changed)} of {len(gold['signals'])} signals changed"
        + ("" if same_platform else " (blessed on another platform: compared within the portable tolerance)")
    ]
    lines += [f"  {d}" for d in (portable or [f"{s}: last bits" for s in changed])[:8]]
    added = sorted(set(now["signals"]) - set(gold["signals"]))
    if added:
        lines.append(f"  {len(added)} signals recorded since the blessing: {', '.join(added[:8])}")
    since = _git("log", "--format=%h %s", f"{doc.get('commit', 'HEAD')}..HEAD", "--", *PHYSICS)
    if since:
        lines.append("  physics commits since the blessing: " + "; ".join(since.splitlines()[:5]))
    lines.append(REBLESS.format(name=name, long=long))
    return lines


@pytest.mark.parametrize("name", CI_SCENARIOS)
def test_short_flights_reproduce_their_golden_digests(name):
    problems = compare(name, "short")
    assert not problems, "\n".join(problems)


@pytest.mark.long
@pytest.mark.parametrize("name", [n for n in scenario_names() if n not in CI_SCENARIOS])
def test_short_flights_of_the_other_scenarios(name):
    problems = compare(name, "short")
    assert not problems, "\n".join(problems)


@pytest.mark.long
@pytest.mark.parametrize("name", scenario_names())
def test_whole_flights_reproduce_their_golden_digests(name):
    problems = compare(name, "full")
    assert not problems, "\n".join(problems)


@pytest.mark.long
def test_a_lockstep_rig_bag_reproduces_the_golden_digest(tmp_path, ros_env):
    """The real graph: ``tifs rig`` flies elevator_step's short flight in lockstep (every node its own process,
    DDS between them, the recorder writing MCAP); the bag's records, frame by frame, give the golden digest bit
    for bit (the graph equals the batch simulator: test/test_lockstep_equals_batch.py)."""
    from tifs_vss.core.contract import patch_panel
    from tifs_vss.core.sim import batch
    from tifs_vss.io import bag

    name = "elevator_step"
    doc = json.loads(golden_path(name).read_text())
    n = doc["short"]["frames"]
    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "rig", "--scenario", name, "--duration", f"{n / 100:g}", "--out",
         str(out)],
        env=ros_env, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    summary = json.loads((out / "summary.json").read_text())
    reader = bag.BagReader(summary["bag"])
    panel = patch_panel.default()
    recorder = batch.Recorder(n, ())
    frames: dict[int, dict] = {}
    for prefix in batch.FRAME_PREFIXES:
        for rec in reader.records(panel.topics[prefix].topic):
            frames.setdefault(int(rec.frame), {}).setdefault(prefix, rec)  # a re-sent frame is the same record
    for k in range(n):
        recorder.add(k, frames.get(k, {}))
    now = digests(recorder.finish(n))
    if now["sha256"] != doc["short"]["sha256"] and doc.get("platform") == platform_fingerprint():
        changed = [s for s in doc["short"]["signals"] if now["signals"].get(s, {}) != doc["short"]["signals"][s]]
        pytest.fail(f"the rig's bag differs from the golden digest in {len(changed)} signals: {changed[:8]}")
    assert not portable_differences(doc["short"], now)


def test_every_shipped_scenario_has_a_golden_file():
    missing = [n for n in scenario_names() if not golden_path(n).exists()]
    assert not missing, f"no golden digests for {missing}: " + REBLESS.format(name=missing[0], long=" --long")
    for n in scenario_names():
        doc = json.loads(golden_path(n).read_text())
        assert doc["reason"].strip() and doc["history"], f"{n}: a blessing without a reason"


def test_a_changed_number_is_caught_and_named():
    """The exact digest sees a one-ulp change in one sample of one signal and names the signal; the portable
    comparison ignores it (last bits) but not a change of 1e-5."""
    rng = np.random.default_rng(3)
    signals = {"tifs.q": rng.normal(size=50), "tifs.alpha": rng.normal(size=50), "err.e_q": np.full(50, np.nan)}
    before = digests(signals)
    k = before["sample_frames"][5]
    signals["tifs.q"][k] = np.nextafter(signals["tifs.q"][k], np.inf)
    after = digests(signals)
    assert after["sha256"] != before["sha256"]
    assert [s for s in before["signals"] if before["signals"][s]["sha256"] != after["signals"][s]["sha256"]] == [
        "tifs.q"
    ]
    assert not portable_differences(before, after), "one ulp is below the portable tolerance"
    signals["tifs.q"][k] *= 1 + 1e-5
    assert [d.split(":")[0] for d in portable_differences(before, digests(signals))] == ["tifs.q"]
    signals["err.e_q"] = np.full(50, np.float64("nan")) * -1.0  # another NaN bit pattern: the same "unknown"
    assert digests(signals)["signals"]["err.e_q"] == after["signals"]["err.e_q"]


AERO_COEFFICIENTS = ("C_L", "C_D", "C_Y", "C_l", "C_m", "C_n")
AIRCRAFT_FILES = {"TIFS": "tifs.yaml", "model": "models/bomber_table_3_1.yaml"}


def _perturbed_config(tmp_path: Path, file: str, edit) -> Path:
    """A copy of config/ whose ``file`` has ``edit(aerodynamics section)`` applied."""
    import shutil

    import yaml

    cfg = tmp_path / "config"
    shutil.copytree(ROOT / "config", cfg)
    doc = yaml.safe_load((cfg / file).read_text())
    edit(doc["aerodynamics"])
    (cfg / file).write_text(yaml.safe_dump(doc, sort_keys=False))
    return cfg


def _caught(monkeypatch, cfg: Path) -> list[str]:
    """The golden comparison of elevator_step's short flight flown with the configuration ``cfg``."""
    from tifs_vss.core.physics import tifs_aero

    monkeypatch.setenv("TIFS_CONFIG_DIR", str(cfg))
    tifs_aero._cached.cache_clear()
    try:
        return compare("elevator_step", "short")
    finally:
        tifs_aero._cached.cache_clear()


def test_a_copy_of_the_configuration_flies_the_golden_flight(tmp_path, monkeypatch):
    """The control of the test below: the copied and re-written configuration, unchanged, is not flagged."""
    assert _caught(monkeypatch, _perturbed_config(tmp_path, AIRCRAFT_FILES["TIFS"], lambda aero: None)) == []


@pytest.mark.parametrize("aircraft", AIRCRAFT_FILES)
@pytest.mark.parametrize("coefficient", AERO_COEFFICIENTS)
def test_a_change_of_1e_4_in_an_aerodynamic_coefficient_is_caught_and_named(
    aircraft, coefficient, tmp_path, monkeypatch
):
    """C + 1e-4 in one force or moment coefficient of the TIFS or of the model, anywhere else the same: the portable
    comparison (the one another CPU gets) fails, and names the changed signals."""

    def edit(aero):
        aero[coefficient]["expression"] = f"({aero[coefficient]['expression']}) + 1e-4"

    problems = _caught(monkeypatch, _perturbed_config(tmp_path, AIRCRAFT_FILES[aircraft], edit))
    assert problems and "signals changed" in problems[0], problems
    named = [ln.strip().split(":")[0] for ln in problems[1:] if ": frame " in ln]
    assert named and all(n.count(".") >= 1 for n in named), problems


def _literals(text: str) -> list[tuple[int, int]]:
    """(offset, length) of each numeric literal of an expression, in order."""
    import ast

    lines = [0]
    for ln in text.splitlines(keepends=True):
        lines.append(lines[-1] + len(ln))
    nodes = [n for n in ast.walk(ast.parse(text, mode="eval")) if isinstance(n, ast.Constant)]
    spans = [(lines[n.lineno - 1] + n.col_offset, n.end_col_offset - n.col_offset) for n in nodes]
    return sorted(spans)


def _model_literals() -> list[tuple[str, int]]:
    import yaml

    doc = yaml.safe_load((ROOT / "config" / AIRCRAFT_FILES["model"]).read_text())
    return [(c, i) for c in AERO_COEFFICIENTS for i in range(len(_literals(doc["aerodynamics"][c]["expression"])))]


@pytest.mark.long
@pytest.mark.parametrize("coefficient,index", _model_literals())
def test_a_change_of_1e_4_in_any_table_3_1_derivative_is_caught(coefficient, index, tmp_path, monkeypatch):
    """Each stability and control derivative of the model (Table 3.1), + 1e-4 alone: caught and named."""

    def edit(aero):
        text = aero[coefficient]["expression"]
        at, n = _literals(text)[index]
        aero[coefficient]["expression"] = f"{text[:at]}({text[at : at + n]} + 1e-4){text[at + n :]}"

    problems = _caught(monkeypatch, _perturbed_config(tmp_path, AIRCRAFT_FILES["model"], edit))
    assert problems and "signals changed" in problems[0], problems


def test_blessing_needs_a_reason():
    with pytest.raises(SystemExit, match="reason"):
        bless("elevator_step", "  ", long=False)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="bless the golden digests of the shipped scenarios (test/golden)")
    p.add_argument("--bless", action="store_true", required=True)
    p.add_argument("--reason", required=True, help="why the numbers changed (kept in the file's history)")
    p.add_argument("--scenario", action="append", help="scenario name (repeatable; default: all)")
    p.add_argument("--long", action="store_true", help="also the whole flights (the long-mode digest)")
    args = p.parse_args(argv)
    for name in args.scenario or scenario_names():
        doc = bless(name, args.reason, args.long)
        full = doc.get("full", {}).get("sha256", "-")[:16]
        print(f"blessed {name}: short {doc['short']['sha256'][:16]} ({doc['short']['frames']} frames), full {full}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
