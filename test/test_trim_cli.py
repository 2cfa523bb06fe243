"""`tifs trim` (tifs_vss/cli/trim.py): text and JSON output, flags over condition files, exit statuses."""

import json
import subprocess
import sys

import pytest

from tifs_vss.cli import trim as trim_cli
from tifs_vss.core.contract.units import DEG, KT


def _run(capsys, *argv):
    rc = trim_cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_tifs_from_a_condition_file_prints_trim_and_derivatives(capsys):
    rc, out, err = _run(capsys, "--condition", "conditions/section_3_3_190kt_sea_level.yaml")
    assert rc == 0, err
    assert "trim of tifs" in out and "converged: True" in out
    assert "direct_lift_flap" in out and "9.0000 deg" in out
    for name in ("Z_alpha", "M_q", "M_alpha_dot", "Z_delta_z", "L_delta_a", "N_r", "Y_delta_y", "D_V"):
        assert f"    {name} " in out
    assert "F (longitudinal: V, alpha, q, theta)" in out and "F (lateral: beta, p, r, phi)" in out


def test_model_from_flags_json(capsys):
    rc, out, _ = _run(
        capsys, "--model", "models/bomber_table_3_1.yaml", "--altitude", "0ft", "--airspeed", "190kt",
        "--airspeed-kind", "eas", "--json",
    )  # fmt: skip
    assert rc == 0
    d = json.loads(out)
    assert d["aircraft"] == "bomber_table_3_1" and d["converged"]
    alpha = d["report_units"]["alpha_deg"]
    assert d["report_units"]["controls"]["elevator"] == pytest.approx(-6.2 - 0.26 * alpha, abs=1e-6)  # Table 3.1
    assert d["state_si"]["airspeed"] == pytest.approx(190 * KT)
    assert "Z_delta_e" in d["derivatives"] and len(d["linear_model"]["F"]) == 10
    assert d["linear_model"]["states"][:2] == ["V", "alpha"]


def test_flags_override_the_file(capsys):
    rc, out, _ = _run(
        capsys, "--condition", "conditions/section_3_3_190kt_sea_level.yaml", "--fix", "direct_lift_flap=0deg",
        "--gamma", "-3", "--gear", "down", "--json", "--no-derivatives",
    )  # fmt: skip
    d = json.loads(out)
    assert rc == 0 and "derivatives" not in d
    assert d["controls_si"]["direct_lift_flap"] == 0.0 and d["controls_si"]["gear"] == 1.0
    assert d["report_units"]["gamma_deg"] == pytest.approx(-3.0, abs=1e-9)
    rc, out, _ = _run(
        capsys, "--condition", "conditions/section_3_3_190kt_sea_level.yaml", "--free", "direct_lift_flap",
        "--alpha", "2", "--json", "--no-derivatives",
    )  # fmt: skip
    d = json.loads(out)
    assert rc == 0 and d["report_units"]["alpha_deg"] == pytest.approx(2.0) and "direct_lift_flap" in d["solved"]


def test_turns_and_sideslip_flags(capsys):
    rc, out, _ = _run(
        capsys, "--model", "models/bomber_table_3_1.yaml", "--altitude", "1000", "--airspeed", "180",
        "--bank", "20deg", "--coordinated-turn", "--json", "--no-derivatives",
    )  # fmt: skip
    d = json.loads(out)
    assert rc == 0 and "turn_rate" in d["solved"] and d["state_si"]["phi"] == pytest.approx(20 * DEG)
    rc, out, _ = _run(
        capsys, "--model", "models/bomber_table_3_1.yaml", "--altitude", "0", "--airspeed", "190",
        "--beta", "2", "--json", "--no-derivatives",
    )  # fmt: skip
    d = json.loads(out)
    assert d["controls_si"]["rudder"] / d["state_si"]["beta"] == pytest.approx(2.47, abs=0.01)  # Section 3.3.3


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--altitude", "0parsec", "--airspeed", "190"], "--altitude: got '0parsec', expected a known length unit"),
        (["--altitude", "0", "--airspeed", "190deg"], "a speed unit, not angle"),
        (["--airspeed", "190"], "a condition file or --altitude and --airspeed"),
        (["--condition", "conditions/nope.yaml"], "an existing YAML file"),
        (["--altitude", "0", "--airspeed", "190"], "fix direct_lift_flap or give alpha"),
        (["--model", "models/missing.yaml", "--altitude", "0", "--airspeed", "190"], "an existing YAML file"),
        (["--altitude", "0", "--airspeed", "190", "--fix", "dlf"], "CONTROL=VALUE"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, fragment):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2 and out == ""
    assert fragment in err and err.count("\n") == 1


def test_the_tifs_command_runs_it():
    proc = subprocess.run(
        [sys.executable, "-m", "tifs_vss.cli", "trim", "--condition", "conditions/landing_approach_island.yaml",
         "--json"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["report_units"]["alpha_deg"] == pytest.approx(4.16) and d["converged"]
