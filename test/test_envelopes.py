"""Load-factor envelope derived from the C-131H design values of Section 4.3.1 (AFFDL-TR-72-39) at 75 % of the
allowable load increment, ending at the 295 KEAS TIFS limit of Section IX; and its replacement by a table."""

import numpy as np
import pytest

from tifs_vss.core.contract.config import ConfigError, Section
from tifs_vss.core.contract.units import DEG, KT
from tifs_vss.core.physics import envelopes

ENV = envelopes.derive_c131h()


def test_default_is_75_percent_of_the_design_increment():
    """+2.5/-1.0 g to 283 KEAS -> 1 + .75 (n - 1) = +2.125/-0.5 g."""
    lo, hi = ENV.limits(200.0 * KT)
    assert (lo, hi) == pytest.approx((-0.5, 2.125))
    lo, hi = ENV.limits(283.0 * KT)
    assert (lo, hi) == pytest.approx((-0.5, 2.125))


def test_negative_limit_rises_linearly_toward_the_dive_speed():
    """-1.0 g at 283 KEAS to 0 g at the 353 KEAS dive speed (V-n diagram), cut at 295 KEAS (Section IX)."""
    n_design = -1.0 + (295.0 - 283.0) / (353.0 - 283.0)
    assert ENV.limits(295.0 * KT)[0] == pytest.approx(1 + 0.75 * (n_design - 1))
    assert ENV.limits(289.0 * KT)[0] == pytest.approx(0.5 * (ENV.limits(283 * KT)[0] + ENV.limits(295 * KT)[0]))


def test_published_points_lie_inside_or_on_the_derived_envelope():
    """Table 9.1: TIFS flown from -0.05 to 2.0 g at 140 to 260 KIAS; Figure 4.6: 2.08 g at 240 kt with the
    DLF at -5 deg is a 75 % point that the flap reduces below the clean-wing limit."""
    for v in (140.0, 200.0, 240.0, 260.0):
        assert ENV.margin(2.0, v * KT) > 0 and ENV.margin(-0.05, v * KT) > 0
    assert ENV.limits(240.0 * KT)[1] > 2.08
    assert ENV.margin(2.2, 240.0 * KT) < 0 and ENV.margin(-0.6, 240 * KT) < 0


def test_margin_is_distance_to_the_nearer_limit_and_broadcasts():
    n = np.array([[1.0], [2.0]])
    v = np.array([150.0, 290.0]) * KT
    m = ENV.margin(n, v)
    assert m.shape == (2, 2)
    assert m[0, 0] == pytest.approx(1.125) and m[1, 0] == pytest.approx(0.125)


def test_table_with_flap_axis_replaces_the_derivation():
    """Digitized Figures 4.2-4.7 go in as a table over V_e and DLF deflection (bilinear)."""
    data = {
        "design": {
            "n_positive": {"value": 2.5, "unit": "g"},
            "n_negative": {"value": -1.0, "unit": "g"},
            "n_negative_at_dive": {"value": 0.0, "unit": "g"},
            "cruise_speed": {"value": 283, "unit": "KEAS"},
            "dive_speed": {"value": 353, "unit": "KEAS"},
            "speed_limit": {"value": 295, "unit": "KEAS"},
            "allowable_fraction": {"value": 0.75, "unit": "1"},
        },
        "table": {
            "equivalent_airspeed": {"value": [150, 250], "unit": "KEAS"},
            "direct_lift_flap": {"value": [-30, 30], "unit": "deg"},
            "n_max": {"value": [2.0, 1.8, 2.1, 1.6], "unit": "g"},
            "n_min": {"value": [0.0, 0.2, -0.4, 0.0], "unit": "g"},
            "source": "test table",
        },
    }
    env = envelopes.from_config(Section(data, "test.yaml", "load_factor_envelope"))
    assert env.source == "test table"
    assert env.limits(150 * KT, -30 * DEG)[1] == pytest.approx(2.0)
    assert env.limits(250 * KT, 30 * DEG)[1] == pytest.approx(1.6)
    assert env.limits(200 * KT, 0.0)[1] == pytest.approx(np.mean([2.0, 1.8, 2.1, 1.6]))
    assert env.limits(400 * KT, 99 * DEG)[1] == pytest.approx(1.6)  # held beyond the ends
    data["table"]["n_min"]["value"] = [0.0, 0.2, 2.5, 0.0]
    with pytest.raises(ConfigError, match="n_min must be below n_max"):
        envelopes.from_config(Section(data, "test.yaml", "load_factor_envelope"))
    data["table"]["n_min"]["value"] = [0.0, 0.2]
    with pytest.raises(ConfigError, match="a list of 4 numbers"):
        envelopes.from_config(Section(data, "test.yaml", "load_factor_envelope"))


def test_shipped_safety_config_uses_the_derivation():
    from tifs_vss.core.blocks import safety_config

    env = safety_config.load_config().envelope
    np.testing.assert_allclose(env.n_max, ENV.n_max)
    np.testing.assert_allclose(env.n_min, ENV.n_min)
    assert "derived" in env.source


def test_bad_derivation_inputs_are_rejected():
    with pytest.raises(ValueError, match="allowable_fraction"):
        envelopes.derive_c131h(allowable_fraction=1.5)
    with pytest.raises(ValueError, match="speed_limit"):
        envelopes.derive_c131h(speed_limit=400.0 * KT)
