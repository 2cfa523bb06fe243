"""`tifs plan` (tifs_vss/cli/plan.py): the HTML report with its PNG figures and JSON, the text summary, flags over
condition files, and the exit statuses (0 planned, 1 a section failed, 2 bad input)."""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

from tifs_vss import cli
from tifs_vss.cli import plan
from tifs_vss.core import planner

MODEL = "models/bomber_table_3_1.yaml"
CONDITION = "conditions/section_3_3_190kt_sea_level.yaml"
SECTIONS = "speed_and_alpha,flight_path,trim_sideslip,normal_acceleration,structural,rice,abrupt"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    rc = cli.main(
        ["plan", "--model", MODEL, "--condition", CONDITION, "--quick", "--sections", SECTIONS, "--out", str(out)]
    )
    return rc, out


def test_report_files(written):
    rc, out = written
    assert rc == 0
    page = (out / "plan.html").read_text()
    doc = json.loads((out / "plan.json").read_text())
    assert set(doc["sections"]) == set(SECTIONS.split(","))
    assert doc["summary"]["methods"] == ["report"]
    for fig in ("lift_capability", "side_force", "flight_path", "normal_acceleration", "structural", "rice"):
        png = out / "figures" / f"{fig}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", fig
        assert f"figures/{fig}.png" in page
    assert "Range in V and alpha" in page and "aft-fuselage structure" in page
    # the JSON carries SI and shown values of the same item
    it = doc["sections"]["speed_and_alpha"]["items"]["ve_max"]
    assert it["unit"] == "kt" and it["value"] == pytest.approx(it["value_si"] / 0.514444, rel=1e-5)
    assert it["limit"] == "aft_fuselage"


def test_flags_equal_the_condition_file(capsys):
    """--altitude/--airspeed/--airspeed-kind/--gear give the same plan as the condition file."""
    common = ["plan", "--model", MODEL, "--quick", "--sections", "speed_and_alpha", "--no-report", "--json"]
    assert cli.main([*common, "--condition", CONDITION]) == 0
    a = json.loads(capsys.readouterr().out)
    assert (
        cli.main([*common, "--altitude", "0ft", "--airspeed", "190kt", "--airspeed-kind", "eas", "--gear", "up"]) == 0
    )
    b = json.loads(capsys.readouterr().out)
    for k in ("alpha_min", "alpha_max", "ve_min", "ve_max"):
        assert a["sections"]["speed_and_alpha"]["items"][k]["value"] == pytest.approx(
            b["sections"]["speed_and_alpha"]["items"][k]["value"], rel=1e-9
        )


def test_text_summary_names_the_limits(capsys):
    assert (
        cli.main(
            [
                "plan",
                "--model",
                MODEL,
                "--condition",
                CONDITION,
                "--quick",
                "--sections",
                "steady_roll,mismatch_steady",
                "--no-report",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "steady roll rate" in text
    assert "<- high-speed buffet" in text and "<- DLF operational limit" in text


def test_model_airspeed_flag(capsys):
    """--model-airspeed moves the velocity-mismatch case: at 285 kt (V_m/V - 1 = .5) the limits double."""
    common = [
        "plan",
        "--model",
        MODEL,
        "--condition",
        CONDITION,
        "--quick",
        "--sections",
        "mismatch_steady",
        "--no-report",
        "--json",
    ]
    assert cli.main(common) == 0
    a = json.loads(capsys.readouterr().out)["sections"]["mismatch_steady"]["items"]
    assert cli.main([*common, "--model-airspeed", "285kt"]) == 0
    b = json.loads(capsys.readouterr().out)["sections"]["mismatch_steady"]["items"]
    assert b["speed_factor"]["value"] == pytest.approx(0.5, rel=1e-6)
    assert b["chi_m_max"]["value"] == pytest.approx(2 * b["beta_max"]["value"], rel=1e-6)
    assert a["speed_factor"]["value"] == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize(
    "argv, what",
    [
        (["--condition", CONDITION, "--airspeed", "190furlongs"], "--airspeed"),
        (["--condition", CONDITION, "--sections", "nonsense"], "--sections"),
        (["--condition", CONDITION, "--model-airspeed=-5kt"], "--model-airspeed"),
        (["--condition", "conditions/nowhere.yaml"], "nowhere"),
        ([], "--condition"),
    ],
)
def test_bad_input_exits_2(argv, what, capsys):
    assert cli.main(["plan", "--model", MODEL, "--quick", "--no-report", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("config error:") and what in err and len(err.strip().splitlines()) == 1


def test_missing_model_exits_2(capsys):
    assert cli.main(["plan", "--model", "models/no_such_model.yaml", "--condition", CONDITION, "--quick"]) == 2
    assert "no_such_model" in capsys.readouterr().err


def test_a_failed_section_exits_1(capsys, monkeypatch):
    """A section that cannot be computed is reported (text, JSON) and the exit status is 1, not a crash."""

    def broken(inputs):
        raise planner.trim.TrimError("no trim at the condition (injected)")

    monkeypatch.setattr(planner, "flight_path_range", broken)
    assert (
        cli.main(
            [
                "plan",
                "--model",
                MODEL,
                "--condition",
                CONDITION,
                "--quick",
                "--sections",
                "flight_path,steady_roll",
                "--no-report",
            ]
        )
        == 1
    )
    text = capsys.readouterr().out
    assert "NOT COMPUTED: TrimError: no trim at the condition (injected)" in text
    assert "steady roll rate" in text


def test_console_script():
    """The installed `tifs` entry point runs the planner as a user would."""
    exe = shutil.which("tifs")
    if exe is None:
        pytest.skip("the tifs console script is not on PATH")
    r = subprocess.run(
        [
            exe,
            "plan",
            "--model",
            MODEL,
            "--condition",
            CONDITION,
            "--quick",
            "--sections",
            "steady_roll",
            "--no-report",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "Steady rolling performance" in r.stdout


def test_format_helpers():
    assert plan.fmt(float("nan")) == "--" and plan.fmt(float("inf")) == "inf"
    assert plan.fmt(1.23456e-5) == "1.235e-05" and plan.fmt(12.3456) == "12.35"


@pytest.mark.slow
def test_monte_carlo_and_verify_flags(tmp_path):
    """--monte-carlo and --verify put their tables in the HTML and JSON and the MC points on the Rice figure."""
    from tifs_vss.core.contract.config import config_dir

    text = (config_dir() / "planner.yaml").read_text()
    text = text.replace("ensemble: {value: 16,", "ensemble: {value: 2,").replace(
        "duration: {value: 120.0,", "duration: {value: 5.0,"
    )
    text = text.replace("duration: {value: 6.0,", "duration: {value: 3.0,")
    settings = tmp_path / "planner.yaml"
    settings.write_text(text)
    out = tmp_path / "rep"
    rc = cli.main(
        [
            "plan",
            "--model",
            MODEL,
            "--condition",
            CONDITION,
            "--sections",
            "cg_offset,rice",
            "--settings",
            str(settings),
            "--monte-carlo",
            "--verify",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    doc = json.loads((out / "plan.json").read_text())
    assert doc["monte_carlo"]["ensemble"] == 2 and doc["monte_carlo"]["points"]
    assert {c["edge"] for c in doc["verify"]["cases"]} == {"largest_elevator_step"}
    page = (out / "plan.html").read_text()
    assert "Monte Carlo exceedance rates" in page and "Verification with the batch simulator" in page
