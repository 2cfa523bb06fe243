"""``tifs cockpit``: the evaluation cockpit's server (Section VIII) on 127.0.0.1, between the graph and the page.

An aiohttp application (one page, its assets shipped in ``static/``, nothing from the internet) with one
WebSocket per page: to the page, at ``display_rate``, the instruments of the source the MF-RF switch selects,
the VSS status and the controls; from the page, the pilot forces (``/cockpit/pilot_input``), the MF-RF switch
and the safety pilot's DISENGAGE (``/vss/disengage``). The graph side listens with raw subscriptions and
decodes only what it sends. Details: docs/cockpit.md.

aiohttp (0.2 s), rclpy's deserializer and tifs_msgs' services are imported where they are used: ``tifs --help``
loads this module through ``tifs cockpit``, and runs without a ROS runtime.
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any

from ...core.contract import patch_panel as pp
from ...io import convert
from ...io.cdr import peek_frame
from ...nodes.framework import message_type, topic_qos
from ...nodes.pilot_source import PILOT_INPUT_TOPIC
from ...rig.graph_client import GraphClient
from . import STATION
from . import settings as settings_mod
from .panel import ModelThrust, Panel

READY_LINE = "tifs cockpit: serving"
STATIC = Path(__file__).with_name("static")
LISTENED = ("tifs", "model", "air", "vss", "cockpit", "pilot", "model_ctl")  # patch-panel prefixes
KEEP_FRAMES = 16  # frames of each state kept, to pair a state with its frame's air data


class CockpitHub:
    """The graph side: raw subscriptions, the newest frames, the pilot-input publisher and the dump button."""

    def __init__(self, cfg: settings_mod.CockpitSettings, scenario: Any = None, client: Any = None):
        self.cfg = cfg
        self.source = cfg.instruments
        thrust = ModelThrust.for_scenario(scenario) if scenario is not None else None
        self.panel = Panel(cfg, thrust)
        self.client = client or GraphClient("tifs_cockpit")
        self._lock = threading.Lock()
        self._raw: dict[str, OrderedDict[int, bytes]] = {p: OrderedDict() for p in LISTENED}
        self._types = {p: message_type(p) for p in LISTENED}
        panel = pp.default()
        for p in LISTENED:
            self.client.node.create_subscription(
                self._types[p], panel.topics[p].topic, self._on_raw(p), topic_qos(p), raw=True
            )
        self._pub = self.client.publisher(PILOT_INPUT_TOPIC, message_type("pilot"), 1)
        self.inputs = 0
        self.pages = 0

    def _on_raw(self, prefix: str):
        def on_message(data: bytes) -> None:
            frame = peek_frame(data)
            if frame is None:
                return
            with self._lock:
                buf = self._raw[prefix]
                buf[int(frame)] = bytes(data)
                buf.move_to_end(int(frame))
                while len(buf) > KEEP_FRAMES:
                    buf.popitem(last=False)

        return on_message

    def _record(self, prefix: str, frame: int | None = None) -> Any:
        """The record of ``frame`` (None: the newest) of a topic, or None."""
        from rclpy.serialization import deserialize_message

        with self._lock:
            buf = self._raw[prefix]
            if not buf:
                return None
            data = buf.get(frame) if frame is not None else buf[next(reversed(buf))]
        if data is None:
            return None
        return convert.from_msg(deserialize_message(data, self._types[prefix]))

    def snapshot(self) -> dict[str, Any]:
        """Everything the page draws, for the newest frame of the selected source."""
        vss = self._record("vss")
        engaged = vss is not None and int(vss.state) == int(vss.STATE_ENGAGED)
        state = self._record(self.source)
        out: dict[str, Any] = {"t": "state", "source": self.source, "server_time": time.time()}
        if state is not None:
            air = self._record("air", int(state.frame)) if self.source == "tifs" else None
            out["instruments"] = self.panel.instruments(state, air, engaged)
        out["engines"] = self.panel.engines(self._record("model"), self._record("model_ctl"))
        out["vss"] = self.panel.status(vss)
        out["controls"] = self.panel.controls(self._record("cockpit"), self._record("pilot"))
        diag = self.client.diagnostic("pilot_source") or {}
        out["link"] = {"rig": diag.get("cockpit_link", "unknown"), "pages": self.pages, "inputs": self.inputs}
        return out

    def set_source(self, source: str) -> None:
        if source in settings_mod.SOURCES:
            self.source = source

    def send_input(self, forces: dict[str, float], seq: int) -> None:
        """The page's forces [N] onto /cockpit/pilot_input (clipped to the Table 7.1 maximum forces)."""
        msg = message_type("pilot")()
        now = time.time()
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(now), int((now % 1.0) * 1e9)
        msg.header.frame_id = "evaluation_cockpit"
        msg.frame = max(0, int(seq))
        for axis, name in (("column", "column_force"), ("wheel", "wheel_force"), ("pedals", "pedal_force")):
            lim = self.cfg.max_force[axis]
            setattr(msg, name, min(lim, max(-lim, float(forces[axis]))))
        msg.throttle_lever = math.nan
        msg.pitch_trim = msg.roll_trim = msg.yaw_trim = 0.0
        msg.source = "cockpit"
        self._pub.publish(msg)
        self.inputs += 1

    def disengage(self) -> tuple[bool, str]:
        """The safety pilot's dump button: /vss/disengage, the rig's own dump path (latched)."""
        from tifs_msgs.srv import Disengage

        resp = self.client.call(Disengage, "/vss/disengage", Disengage.Request(station=STATION), 5.0)
        if resp is None:
            return False, "no answer from /vss/disengage"
        return bool(resp.accepted), str(resp.reason)

    def close(self) -> None:
        self.client.close()


def _forces(msg: dict) -> dict[str, float] | None:
    """The page's forces [N], or None if any is missing or not a finite number."""
    out = {}
    for axis in settings_mod.AXES:
        v = msg.get(axis)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            return None
        out[axis] = float(v)
    return out


def make_app(hub: CockpitHub, lost_after: float, scenario_name: str = ""):
    """The aiohttp application: the page, its assets and the WebSocket."""
    from aiohttp import WSMsgType, web

    hello = {"t": "hello", "config": hub.cfg.page_config(lost_after), "scenario": scenario_name}

    async def index(_request):
        return web.FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    async def sender(ws) -> None:
        period = 1.0 / hub.cfg.display_rate
        loop = asyncio.get_running_loop()
        while not ws.closed:
            t0 = loop.time()
            await ws.send_str(json.dumps(await loop.run_in_executor(None, hub.snapshot)))
            await asyncio.sleep(max(0.0, period - (loop.time() - t0)))

    async def on_text(ws, text: str) -> None:
        try:
            msg = json.loads(text)
        except ValueError:
            return
        kind = msg.get("t") if isinstance(msg, dict) else None
        if kind == "input":
            forces = _forces(msg)
            if forces is not None:
                hub.send_input(forces, msg.get("seq", 0) if isinstance(msg.get("seq"), int) else 0)
        elif kind == "mfrf":
            hub.set_source(str(msg.get("source")))
        elif kind == "disengage":
            accepted, reason = await asyncio.get_running_loop().run_in_executor(None, hub.disengage)
            await ws.send_str(json.dumps({"t": "disengage", "accepted": accepted, "reason": reason}))

    pages: set = set()

    async def websocket(request):
        ws = web.WebSocketResponse(max_msg_size=64 * 1024)
        await ws.prepare(request)
        pages.add(ws)
        hub.pages += 1
        await ws.send_str(json.dumps(hello))
        task = asyncio.create_task(sender(ws))
        try:
            async for m in ws:
                if m.type == WSMsgType.TEXT:
                    await on_text(ws, m.data)
        finally:
            pages.discard(ws)
            hub.pages -= 1
            task.cancel()
        return ws

    async def close_pages(_app) -> None:  # a stopping server tells its pages at once (they say RIG LOST)
        for ws in list(pages):
            await ws.close(message=b"cockpit server stopping")

    app = web.Application()
    app.on_shutdown.append(close_pages)
    app.router.add_get("/", index)
    app.router.add_get("/ws", websocket)
    app.router.add_static("/static/", STATIC)
    return app


async def serve(hub: CockpitHub, port: int, lost_after: float, scenario_name: str, stop: asyncio.Event) -> None:
    from aiohttp import web

    runner = web.AppRunner(make_app(hub, lost_after, scenario_name), handle_signals=False, shutdown_timeout=2.0)
    await runner.setup()
    site = web.TCPSite(runner, "127.0.0.1", port)
    await site.start()
    bound = runner.addresses[0][1] if runner.addresses else port
    print(f"{READY_LINE} http://127.0.0.1:{bound}/", flush=True)
    try:
        await stop.wait()
    finally:
        await runner.cleanup()
