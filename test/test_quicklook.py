"""``tifs quicklook``: any 8 channels of a bag on one strip chart (report Section VIII: "an 8-channel Brush
recorder ... which allows any 8 of the 58 channels to be selected and played back on the strip chart")."""

from __future__ import annotations

import matplotlib.image as mpimg
import pytest
from data_synthetic import SyntheticFlight, write_bag

from tifs_vss import cli
from tifs_vss.reduction import quicklook
from tifs_vss.rig import recorder as record

EIGHT = "tifs.q,model_tcg.q,tifs.alpha,tifs.n_z_pilot,servo.elevator.position,gust.alpha_g,/tifs/state:theta,fdr:tifs.q"


@pytest.fixture(scope="module")
def bag_with_fdr(tmp_path_factory):
    d = tmp_path_factory.mktemp("quicklook")
    src = write_bag(d / "flight", SyntheticFlight(3.0), ["tifs", "model_tcg", "servo", "gust"])
    out = d / "flight_fdr"
    result = record.fdr_from_bag(src, out, frame_rate=100.0)
    assert result["samples"] == 300
    return out


def test_eight_channels_to_png(tmp_path, bag_with_fdr):
    png = tmp_path / "ql.png"
    assert cli.main(["quicklook", str(bag_with_fdr), "--channels", EIGHT, "-o", str(png)]) == 0
    eight = mpimg.imread(png)
    two = tmp_path / "two.png"
    assert cli.main(["quicklook", str(bag_with_fdr), "-c", "tifs.q", "tifs.r", "-o", str(two), "--start", "1"]) == 0
    assert eight.shape[0] > 2 * mpimg.imread(two).shape[0] > 0  # one pen per channel, stacked


def test_display_units_are_what_engineers_read():
    assert quicklook.display_unit("tifs.q", "rad/s")[1] == "deg/s"
    assert quicklook.display_unit("tifs.theta", "rad") == pytest.approx((57.29577951308232, "deg"))
    assert quicklook.display_unit("tifs.n_z_pilot", "1")[1] == "g"
    assert quicklook.display_unit("tifs.airspeed_dot", "m/s^2")[1] == "m/s²"


def test_bad_channel_lists_are_refused(tmp_path, bag_with_fdr, capsys):
    nine = EIGHT + ",tifs.r"
    assert cli.main(["quicklook", str(bag_with_fdr), "-c", nine, "-o", str(tmp_path / "x.png")]) == 2
    assert "8 pens" in capsys.readouterr().err
    assert cli.main(["quicklook", str(bag_with_fdr), "-c", "tifs.nothing", "-o", str(tmp_path / "y.png")]) == 2
    assert "no patch-panel signal" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "y.png").exists()
