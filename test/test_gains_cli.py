"""`tifs gains` (tifs_vss/cli/gains.py): synthesize with --json and --write, show, compare, exit statuses.

One real `tifs` process checks the console entry point end to end; the rest call the module's main()."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from tifs_vss.cli import gains as gains_cli
from tifs_vss.core.blocks import gain_set
from tifs_vss.core.contract.units import DEG

LA = "conditions/landing_approach_island.yaml"


def _run(capsys, *argv):
    rc = gains_cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_the_tifs_command_synthesizes_json_and_writes_a_gain_file(tmp_path, repo_root):
    """`tifs gains --synthesize --condition ... --json --write ...` in a real process: JSON on stdout with the
    gain set (SI and report units), the trim, the closed-loop modes and the comparison; the written file loads
    back to the same gains."""
    exe = shutil.which("tifs")
    cmd = [exe] if exe else [sys.executable, "-m", "tifs_vss.cli"]
    out_file = tmp_path / "gains" / "la.yaml"
    proc = subprocess.run(
        [*cmd, "gains", "--synthesize", "--condition", LA, "--json", "--write", str(out_file),
         "--compare", "gains/landing_approach_island.yaml", "--feedback", "lqr"],
        capture_output=True, text=True, cwd=repo_root, env=os.environ.copy(), timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["closed_loop"]["stable"] and d["trim"]["converged"]
    assert d["feedforward_solution"]["rank"] == 6
    ff = d["feedforward"]["side_force_surface"]["n_y"]
    assert ff["unit"] == "deg/g" and ff["value"] == pytest.approx(102.4, rel=0.01)
    assert ff["si"] == pytest.approx(ff["value"] * DEG)
    rows = {(r["control"], r["signal"], r["part"]): r for r in d["comparison"]}
    assert rows[("throttle", "V_dot", "feedforward")]["published"] == pytest.approx(8.311)
    assert rows[("throttle", "V_dot", "feedforward")]["sign_agrees"] is True
    assert d["written"] == str(out_file)
    back = gain_set.load_gain_set(out_file)
    assert back.feedforward["side_force_surface"]["n_y"].value == pytest.approx(ff["si"], rel=1e-6)
    assert out_file.read_text().startswith("# Synthesized by `tifs gains --synthesize`")


def test_text_output_prints_gains_modes_and_the_published_table(capsys):
    rc, out, err = _run(capsys, "--synthesize", "--condition", LA, "--compare", "gains/landing_approach_island.yaml")
    assert rc == 0, err
    assert "gain set synthesized_landing_approach_island" in out
    assert "(direct_lift_flap/alpha_dot)" in out and "deg/(deg/s)" in out
    assert "closed loop (stable)" in out and "zeta" in out
    assert "compared with landing_approach_island" in out and "Table 5.3" in out
    assert "LQ-optimal output feedback with the loop structure of Tables 5.2 and 5.4" in out


def test_flags_and_forms(capsys):
    """Condition from flags (the Section 5.3 flight condition), equations-of-motion longitudinal form, a gust
    list and the feedback of a gain file."""
    rc, out, err = _run(
        capsys, "--synthesize", "--altitude", "10000ft", "--airspeed", "135kt", "--airspeed-kind", "ias",
        "--fowler-flap", "30deg", "--fix", "direct_lift_flap=17deg", "--fix", "side_force_surface=0deg",
        "--longitudinal-form", "equations_of_motion", "--gusts", "alpha_g,beta_g,V_g",
        "--feedback", "gains/phase_i.yaml", "--json",
    )  # fmt: skip
    assert rc == 0, err
    d = json.loads(out)
    assert d["forms"]["longitudinal"] == "equations_of_motion"
    eom = d["equations_of_motion"]["longitudinal"]
    assert eom["equations"] == ["x_force", "z_force", "pitch"] and "Z_delta_z" in eom["derivatives_si"]
    assert {"q_dot", "alpha_dot", "n_z_wind"} <= set(d["feedforward"]["elevator"])
    assert "V_g" in d["gust_compensation"]["direct_lift_flap"]
    assert d["feedback"]["elevator"]["theta"]["value"] == pytest.approx(-5.538)
    assert d["trim"]["controls_si"]["direct_lift_flap"] == pytest.approx(17 * DEG)


def test_show_a_gain_file(capsys):
    rc, out, _ = _run(capsys, "--show", "gains/phase_ii.yaml")
    assert rc == 0 and "gain set phase_ii" in out and "(throttle/sin_gamma)" in out
    rc, out, _ = _run(capsys, "--show", "gains/landing_approach_island.yaml", "--json")
    d = json.loads(out)
    assert d["feedforward"]["aileron"]["p_dot"]["source"] == "Table 5.1"


@pytest.mark.parametrize(
    "argv",
    [
        ["--synthesize"],  # no condition
        ["--synthesize", "--condition", LA, "--gusts", "alpha_g,w_g"],
        ["--synthesize", "--condition", LA, "--gust-controls", "spoiler"],
        ["--synthesize", "--condition", LA, "--airspeed", "fast"],
        ["--synthesize", "--condition", LA, "--feedback", "gains/nonexistent.yaml"],
        ["--show", "gains/nonexistent.yaml"],
        ["--synthesize", "--condition", LA, "--tifs-airspeed", "0kt"],
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, argv):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("config error:")


def test_a_condition_the_tifs_cannot_trim_at_exits_1(capsys):
    rc, _, err = _run(capsys, "--synthesize", "--altitude", "5000ft", "--airspeed", "20kt", "--feedback", "lqr")
    assert rc == 1 and "trim error" in err
