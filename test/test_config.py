"""The config loader: values in SI, and every bad value stops with file, key, value and expected range."""

from __future__ import annotations

import math

import pytest

from tifs_vss.core.contract import units
from tifs_vss.core.contract.config import ConfigError, Section, load_yaml


def _section(tmp_path, text: str) -> Section:
    p = tmp_path / "x.yaml"
    p.write_text(text)
    return Section.open(p)


def test_quantity_is_converted_to_si(tmp_path):
    s = _section(tmp_path, "a: {value: 12.0, unit: deg, min: -40, max: 40, source: 'Table 4.1'}\n")
    q = s.quantity("a", "angle")
    assert q.value == pytest.approx(math.radians(12.0))
    assert q.source == "Table 4.1" and q.max == pytest.approx(math.radians(40))
    s.finish()


def test_out_of_range_names_file_key_value_and_range(tmp_path):
    s = _section(tmp_path, "servo:\n  rate: {value: 500, unit: deg/s, min: 1, max: 200}\n")
    with pytest.raises(ConfigError) as e:
        s.section("servo").quantity("rate", "angular_rate")
    msg = str(e.value)
    assert "x.yaml" in msg and "servo.rate" in msg and "500" in msg and "[1, 200] deg/s" in msg
    assert "\n" not in msg


def test_hard_bounds_from_code(tmp_path):
    s = _section(tmp_path, "w: {value: 90000, unit: lb}\n")
    with pytest.raises(ConfigError, match=r"\[40000, 60000\] lb"):
        s.quantity("w", "force", bounds=(40000, 60000), bounds_unit="lb")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("a: {value: 1, unit: ft}\n", "angle unit, not length"),
        ("a: {value: 1, unit: furlong}\n", "known unit"),
        ("a: {value: x, unit: deg}\n", "a number"),
        ("a: 3\n", "a mapping"),
        ("a: {value: .inf, unit: deg}\n", "finite"),
        ("a: {value: 1, unit: deg, typo: 2}\n", "only the keys"),
        ("b: {value: 1, unit: deg}\n", "present"),
    ],
)
def test_bad_values(tmp_path, text, expected):
    s = _section(tmp_path, text)
    with pytest.raises(ConfigError, match=expected):
        s.quantity("a", "angle")


def test_unknown_key_is_reported(tmp_path):
    s = _section(tmp_path, "a: {value: 1, unit: deg}\nsurplus: 2\n")
    s.quantity("a", "angle")
    with pytest.raises(ConfigError, match="surplus.*no such key"):
        s.finish()


def test_malformed_yaml_gives_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("a: [1, 2\nb: 3\n")
    with pytest.raises(ConfigError, match="malformed YAML at line"):
        load_yaml(p)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="existing YAML file"):
        load_yaml(tmp_path / "none.yaml")


def test_units_round_trip():
    assert units.to_si(1.0, "kt") == pytest.approx(0.514444, rel=1e-5)
    assert units.to_si(1.0, "slug ft^2") == pytest.approx(1.35582, rel=1e-5)
    assert units.to_si(1.0, "psf") == pytest.approx(47.8803, rel=1e-5)
    assert units.convert(1.0, "ft", "in") == pytest.approx(12.0)
    with pytest.raises(ValueError):
        units.convert(1.0, "ft", "deg")
