"""The evaluation cockpit in a browser (tifs_vss/cockpit): instrument values, and a real headless Chromium
flying a real lockstep rig through it as a pilot would.

The browser test opens `tifs rig --cockpit`'s page in Debian's Chromium (driven by Playwright pointed at the
system browser), reads pitch, airspeed and altitude from the DOM and checks them against /tifs/state or
/model/state as the MF-RF switch says, flies with the keyboard and a simulated gamepad and sees the forces
arrive as pilot forces (and the feel system move the column), presses DISENGAGE and sees the trip latched,
then closes the page and sees the lost-input trip.
"""

from __future__ import annotations

import math
import os
import shutil
import socket
import tempfile
from argparse import Namespace

import pytest
from test_rig import RigRun, _no_rig_outlives_its_test, needs_every_node  # noqa: F401

from tifs_vss.core.contract import units
from tifs_vss.stations.cockpit import panel, settings

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
    "--autoplay-policy=no-user-gesture-required",
]


def _browser_missing() -> str | None:
    if not os.access(CHROMIUM, os.X_OK):
        return "no Chromium: scripts/bootstrap.sh installs Debian's chromium as root (apt-get install chromium)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "no playwright in the venv (requirements.txt): run make bootstrap"
    return None


needs_browser = pytest.mark.skipif(_browser_missing() is not None, reason=_browser_missing() or "")


# ---------------------------------------------------------------------------------------------------------
# Instruments (pure)
# ---------------------------------------------------------------------------------------------------------
def _state(**kw):
    base = dict(frame=7, stamp=0.07, north=0.0, east=0.0, down=-3048.0, altitude=3048.0, u=70.0, v=0.0, w=0.0,
                p=0.0, q=0.0, r=0.0, phi=0.0, theta=0.0, psi=0.0, airspeed=70.0, mach=0.21, beta=0.0,
                n_z_pilot=-1.0)  # fmt: skip
    base.update(kw)
    return Namespace(**base)


def test_turn_rate_vertical_speed_and_ias():
    # a coordinated 30-deg banked turn at 70 m/s: psi-dot = g tan(phi) / V
    phi = math.radians(30)
    psi_dot = units.G0 * math.tan(phi) / 70.0
    s = _state(phi=phi, q=psi_dot * math.sin(phi), r=psi_dot * math.cos(phi))
    assert panel.turn_rate(s) == pytest.approx(psi_dot, rel=1e-12)
    # climbing at 5 deg of flight path, wings level: h-dot = V sin(gamma)
    g = math.radians(5)
    s = _state(theta=g, u=70.0, w=0.0)
    assert panel.vertical_speed(s) == pytest.approx(70.0 * math.sin(g), rel=1e-12)
    # IAS: at sea level the calibrated airspeed is the true airspeed
    s = _state(altitude=0.0)
    assert panel.indicated_airspeed(s) == pytest.approx(70.0, rel=1e-9)


def test_lights_director_and_status_words():
    cfg = settings.load()
    cfg = type(cfg)(**{**cfg.__dict__, "markers_north": (1000.0,), "ground_elevation": 0.0})
    p = panel.Panel(cfg)
    over = _state(north=1000.0 + 100.0, altitude=300.0)  # 100 m off, 300 m up: inside a 40-deg cone
    assert p.marker(over) and not p.marker(_state(north=2000.0, altitude=300.0))
    assert p.instruments(_state(altitude=0.0))["touchdown"] and not p.instruments(_state())["touchdown"]
    # the steering needles hold the engage attitude: centred at engagement, fly-down when the nose is up
    d = panel.FlightDirector(math.radians(5), math.radians(15))
    assert d.needles(_state(theta=0.05), engaged=True) == (0.0, 0.0)
    up, right = d.needles(_state(theta=0.05 + math.radians(2.5), phi=math.radians(-30)), engaged=True)
    assert up == pytest.approx(-0.5) and right == 1.0
    from tifs_vss.core.contract.signals import VssStatus

    st = panel.Panel.status(VssStatus(state=2, trip_latched=True, cause=VssStatus.CAUSE_DUMP, message="dump"))
    assert st["state"] == "TRIPPED" and st["cause"] == "dump button" and st["latched"]


def test_the_page_ships_every_asset_it_uses():
    import re
    from pathlib import Path

    static = Path(panel.__file__).with_name("static")
    html = (static / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', html)
    assert refs and all(r.startswith("/static/") for r in refs), refs
    for r in refs:
        assert (static / r.removeprefix("/static/")).is_file(), r
    for f in static.iterdir():
        assert "http://" not in f.read_text().replace("http://www.w3.org/2000/svg", ""), f"{f.name} loads from the net"


# ---------------------------------------------------------------------------------------------------------
# A real browser on a real rig
# ---------------------------------------------------------------------------------------------------------
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Listener:
    """The test's own view of the graph: states by frame, pilot forces, cockpit controls and VSS status."""

    def __init__(self):
        from tifs_vss.io import convert
        from tifs_vss.nodes.framework import message_type, topic_qos
        from tifs_vss.rig.graph_client import GraphClient

        self.client = GraphClient("test_cockpit")
        self.data = {p: {} for p in ("tifs", "model", "pilot", "cockpit", "vss")}
        from tifs_vss.core.contract import patch_panel as pp

        topics = pp.default().topics
        for prefix in self.data:

            def cb(msg, prefix=prefix):
                self.data[prefix][int(msg.frame)] = convert.from_msg(msg)

            self.client.subscribe(topics[prefix].topic, message_type(prefix), cb, topic_qos(prefix))

    def newest(self, prefix):
        d = self.data[prefix]
        return d[max(d)] if d else None

    def close(self):
        self.client.close()


def _read_panel(page):
    return page.evaluate(
        """() => ({frame: document.getElementById('panel').dataset.frame,
                  source: document.getElementById('panel').dataset.source,
                  pitch: document.getElementById('adi').dataset.pitchDeg,
                  tas: document.getElementById('mach').dataset.tasKt,
                  alt: document.getElementById('altimeter').dataset.altitudeFt})"""
    )


def _check_instruments(page, listener, source):
    from tifs_vss.rig.graph_client import wait_for

    page.click(f"#mfrf-{source}")
    assert wait_for(lambda: _read_panel(page)["source"] == source, 30), _read_panel(page)

    def shown_and_seen():
        # a frame the panel shows that the test's own subscription has too (a frame published before the
        # test's volatile subscription matched, or dropped from its queue under load, is never seen by it)
        shown = _read_panel(page)
        rec = listener.data[source].get(int(shown["frame"]))
        return (shown, rec) if rec is not None else None

    got = wait_for(shown_and_seen, 30)
    assert got is not None, f"no /{source} frame the panel showed was seen by the test (last {_read_panel(page)})"
    shown, rec = got
    assert float(shown["pitch"]) == pytest.approx(rec.theta / units.DEG, rel=1e-9, abs=1e-12)
    assert float(shown["tas"]) == pytest.approx(rec.airspeed / units.KT, rel=1e-9)
    assert float(shown["alt"]) == pytest.approx(rec.altitude / units.FT, rel=1e-9)
    return rec


@pytest.mark.slow
@needs_every_node
@needs_browser
def test_a_browser_flies_the_rig_disengages_and_loses_the_pilot_input(tmp_path, ros_env):
    """One story, kept whole: a pilot's flight in one browser session, each phase starting where the last ended."""
    from playwright.sync_api import sync_playwright

    from tifs_msgs.srv import Engage, ResetTrip
    from tifs_vss.core.contract.signals import VssStatus
    from tifs_vss.rig.graph_client import wait_for

    port = _free_port()
    # the lost-input bound of this run is 3 s (the feel system's stall_timeout): a 1-s stall of a headless
    # browser or of the server is seen on this shared 2-core machine under a load of 30 to 50
    bound = 3.0
    args = ["--cockpit", str(port), "--duration", "300", "--no-record", "--param", f"feel_system:stall_timeout={bound}"]
    run = RigRun(args, ros_env, tmp_path / "run")
    listener = Listener()
    kf = settings.load().keyboard_force["column"]
    try:
        run.wait_line(f"cockpit: http://127.0.0.1:{port}/", timeout=180)
        with sync_playwright() as pw:
            browser = pw.chromium.launch_persistent_context(
                tempfile.mkdtemp(dir=tmp_path), executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
                viewport={"width": 1500, "height": 900},
            )  # fmt: skip
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{port}/")
            run.wait_line("cockpit page connected", timeout=240)
            assert wait_for(lambda: page.get_attribute("#vss-state", "data-state") == "ENGAGED", 240), run.output
            assert page.get_attribute("#light-engage", "class") == "light on"

            # the MF-RF switch: the instruments follow the TIFS's sensors, then the computed model
            _check_instruments(page, listener, "tifs")
            _check_instruments(page, listener, "model")

            # keyboard: a held S pulls the column with the configured force; the feel system moves it aft
            page.keyboard.down("s")
            pulled = wait_for(
                lambda: (p := listener.newest("pilot")) is not None and p.column_force > 0.999 * kf and p, 60
            )
            assert pulled and pulled.source == "cockpit", listener.newest("pilot")
            assert wait_for(lambda: (c := listener.newest("cockpit")) is not None and c.column_position > 0, 30)
            page.keyboard.up("s")
            assert wait_for(lambda: listener.newest("pilot").column_force == 0.0, 60)

            # a simulated gamepad: axis 0 at +0.5 is a clockwise wheel force past the dead zone
            cfg = settings.load()
            expected = (0.5 - cfg.deadzone) / (1 - cfg.deadzone) * cfg.max_force["wheel"]
            page.evaluate(
                "() => { navigator.getGamepads = () => [{connected: true, id: 'test yoke', index: 0,"
                " axes: [0.5, 0, 0, 0], buttons: []}]; }"
            )
            assert wait_for(lambda: abs(listener.newest("pilot").wheel_force - expected) < 1e-6, 60), listener.newest(
                "pilot"
            )
            assert wait_for(lambda: listener.newest("cockpit").wheel_position > 0, 30)
            page.evaluate("() => { navigator.getGamepads = () => []; }")
            assert wait_for(lambda: listener.newest("pilot").wheel_force == 0.0, 60)

            # DISENGAGE: the safety pilot's dump, latched; the page flashes and beeps and says why
            st = listener.newest("vss")
            assert st.state == VssStatus.STATE_ENGAGED, f"not engaged before the dump: {st.message}"
            page.click("#disengage")
            tripped = wait_for(
                lambda: next((s for s in list(listener.data["vss"].values()) if s.state == s.STATE_TRIPPED), None), 60
            )
            assert tripped and tripped.cause == VssStatus.CAUSE_DUMP and tripped.trip_latched, tripped
            assert "safety_pilot" in tripped.message
            assert wait_for(lambda: page.get_attribute("#vss-state", "data-state") == "TRIPPED", 30)
            assert "dump button" in page.text_content("#trip-cause")
            assert wait_for(lambda: "warning" in (page.get_attribute("body", "class") or ""), 30)
            assert page.get_attribute("body", "data-beeping") == "1"
            assert "dump accepted" in page.text_content("#disengage-reply")
            latched = listener.newest("vss")
            assert latched.state == VssStatus.STATE_TRIPPED and latched.trip_latched

            # the test engineer resets and engages again; then the page is closed: the pilot input is lost
            c = listener.client
            assert c.call(ResetTrip, "/vss/reset_trip", ResetTrip.Request(station="test_engineer")).accepted
            assert c.call(Engage, "/vss/engage", Engage.Request(station="test_engineer", at_frame=0)).accepted
            assert wait_for(lambda: listener.newest("vss").state == VssStatus.STATE_ENGAGED, 60)
            engaged_at = max(listener.data["vss"])
            page.close()
            lost = wait_for(
                lambda: next(
                    (s for k, s in list(listener.data["vss"].items()) if k > engaged_at and s.state == s.STATE_TRIPPED),
                    None,
                ),
                120,
            )
            assert lost is not None, run.output
            assert lost.cause == VssStatus.CAUSE_STALE and "computed from an input" in lost.message, lost
            # the pilot source's diagnostics come once a second: the trip may be heard before the next one
            assert wait_for(lambda: (c.diagnostic("pilot_source") or {}).get("cockpit_link") == "lost", 10)

            # a page whose rig stops says the rig is lost
            page = browser.new_page()
            page.goto(f"http://127.0.0.1:{port}/")
            assert wait_for(lambda: page.get_attribute("#link", "data-state") == "up", 60)
            run.close()
            assert wait_for(lambda: page.get_attribute("#link", "data-state") == "rig-lost", 60)
            assert "RIG LOST" in page.text_content("#banner")
            browser.close()
    finally:
        listener.close()
