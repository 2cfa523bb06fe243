"""`tifs ground`: the ground station, the modern form of the report's quick look (Section VIII: "any 8 of the 58
channels ... on the strip chart").

It subscribes over Zenoh to the telemetry downlink (:mod:`tifs_vss.nodes.telemetry_downlink`), draws a terminal
or web strip chart (127.0.0.1 only, no external assets), records the samples as received into a rosbag2 MCAP
bag, counts the samples the link lost and offers a live Foxglove view. It only subscribes, so it may join and
leave at any time. Its views, bag and counts: docs/zenoh.md, The ground downlink.

The bag writer (:mod:`tifs_vss.io.bag`, 0.13 s) is imported where the recording starts: ``tifs --help`` loads
this module through ``tifs ground``.
"""

from __future__ import annotations

import json
import math
import os
import threading
from collections import deque
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

DEFAULT_CONNECT = "tcp/127.0.0.1:7448"
TOPIC = "/ground/telemetry"
_SPARK = " ▁▂▃▄▅▆▇█"


@dataclass
class Channel:
    name: str
    unit: str
    t: deque = field(default_factory=deque)
    v: deque = field(default_factory=deque)


class StripChart:
    """The received samples by channel, for the last ``history`` seconds of sample time; thread-safe."""

    def __init__(self, history: float, units: dict[str, str]):
        self.history = history
        self.units = units
        self.channels: list[Channel] = []
        self.lock = threading.Lock()
        self.samples = 0
        self.gaps = 0  # frames missing between consecutive samples, beyond the decimation
        self.last_frame: int | None = None
        self.step: int | None = None  # frames between samples (the downlink's decimation), as seen
        self.seq = 0  # increments with every sample: the web page asks for what is newer
        self.log: deque = deque(maxlen=4096)  # (seq, t, values) for the web page

    def add(self, sample: Any) -> None:
        t = float(sample.stamp) if math.isfinite(sample.stamp) else float(sample.frame)
        with self.lock:
            if [c.name for c in self.channels] != list(sample.names):  # a new channel set: start afresh
                self.channels = [Channel(n, self.units.get(n, "")) for n in sample.names]
                self.log.clear()
            k = int(sample.frame)
            if self.last_frame is not None and k > self.last_frame:
                d = k - self.last_frame
                self.step = d if self.step is None else min(self.step, d)
                self.gaps += d // self.step - 1
            self.last_frame = k
            self.samples += 1
            self.seq += 1
            for c, v in zip(self.channels, sample.values, strict=False):
                c.t.append(t)
                c.v.append(float(v))
                while c.t and c.t[0] < t - self.history:
                    c.t.popleft()
                    c.v.popleft()
            self.log.append((self.seq, t, [float(v) for v in sample.values]))

    def since(self, seq: int) -> dict:
        """What the web page needs: channel names and units, and every sample newer than ``seq``."""
        with self.lock:
            rows = [r for r in self.log if r[0] > seq]
            return {
                "seq": self.seq,
                "history": self.history,
                "channels": [{"name": c.name, "unit": c.unit} for c in self.channels],
                "t": [r[1] for r in rows],
                "values": [[None if not math.isfinite(x) else x for x in r[2]] for r in rows],
                "samples": self.samples,
                "gaps": self.gaps,
                "frame": self.last_frame,
            }

    def render(self, width: int) -> list[str]:
        """The terminal chart: one line per channel, ``name value unit |trace|``."""
        with self.lock:
            lines = []
            trace_w = max(10, width - 44)
            for c in self.channels:
                vals = list(c.v)[-trace_w:]
                finite = [x for x in vals if math.isfinite(x)]
                if finite:
                    lo, hi = min(finite), max(finite)
                    span = hi - lo or 1.0
                    trace = "".join(_SPARK[1 + int(7 * (x - lo) / span)] if math.isfinite(x) else "?" for x in vals)
                    value = f"{vals[-1]:+11.4g}" if math.isfinite(vals[-1]) else "        nan"
                else:
                    trace, value = "", "          -"
                lines.append(f"{c.name[:22]:22s} {value} {c.unit[:7]:7s} |{trace:{trace_w}s}|")
            head = f"frame {self.last_frame}  samples {self.samples}  gaps {self.gaps}"
            return [head, *lines]


_PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>TIFS ground station</title>
<style>body{font:13px monospace;background:#111;color:#ddd;margin:8px}canvas{background:#000;width:100%;height:85vh}
#s{margin:4px 0}</style></head>
<body><div id="s">TIFS ground station: waiting for telemetry</div><canvas id="c"></canvas>
<script>
"use strict";
const cv = document.getElementById("c"), st = document.getElementById("s"), g = cv.getContext("2d");
const colors = ["#4f4", "#4cf", "#fc4", "#f6c", "#f84", "#aaf", "#8fd", "#fff"];
let seq = 0, chans = [], T = [], V = [], hist = 30;
async function poll() {
  try {
    const r = await fetch("/data.json?since=" + seq);
    const d = await r.json();
    const names = d.channels.map(c => c.name).join();
    if (names !== chans.map(c => c.name).join()) { chans = d.channels; T = []; V = chans.map(() => []); }
    seq = d.seq; hist = d.history;
    for (let i = 0; i < d.t.length; i++) { T.push(d.t[i]); d.values[i].forEach((x, j) => V[j] && V[j].push(x)); }
    const t1 = T.length ? T[T.length - 1] : 0;
    while (T.length && T[0] < t1 - hist) { T.shift(); V.forEach(v => v.shift()); }
    st.textContent = "frame " + d.frame + "   samples " + d.samples + "   gaps " + d.gaps;
    draw(t1);
  } catch (e) { st.textContent = "ground station: no answer (" + e + ")"; }
  setTimeout(poll, 200);
}
function draw(t1) {
  const W = cv.width = cv.clientWidth, H = cv.height = cv.clientHeight, n = Math.max(1, chans.length);
  const h = H / n;
  chans.forEach((c, j) => {
    const v = V[j].filter(x => x !== null), y0 = j * h;
    const lo = Math.min(...v), hi = Math.max(...v), span = (hi - lo) || 1;
    g.strokeStyle = "#333"; g.strokeRect(0, y0, W, h);
    g.strokeStyle = colors[j % 8]; g.beginPath();
    let pen = false;
    T.forEach((t, i) => {
      const x = W * (1 - (t1 - t) / hist), val = V[j][i];
      if (val === null) { pen = false; return; }
      const y = y0 + h - 4 - (h - 8) * (val - lo) / span;
      pen ? g.lineTo(x, y) : g.moveTo(x, y); pen = true;
    });
    g.stroke();
    const last = V[j].length ? V[j][V[j].length - 1] : null;
    g.fillStyle = colors[j % 8];
    g.fillText(c.name + " " + (last === null ? "-" : last.toPrecision(5)) + " " + c.unit +
               "   [" + (v.length ? lo.toPrecision(4) + ", " + hi.toPrecision(4) : "") + "]", 6, y0 + 14);
  });
}
poll();
</script></body></html>
"""


def serve_web(chart: StripChart, port: int) -> ThreadingHTTPServer:
    """The web strip chart on 127.0.0.1:``port`` (0: any free port), in a thread; returns the server."""

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self):
            if self.path == "/" or self.path.startswith("/index"):
                body, kind = _PAGE.encode(), "text/html; charset=utf-8"
            elif self.path.startswith("/data.json"):
                try:
                    since = int(self.path.partition("since=")[2] or 0)
                except ValueError:
                    since = 0
                body, kind = json.dumps(chart.since(since)).encode(), "application/json"
            else:
                self.send_error(404)
                return
            self.send_response(200)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args):  # quiet: the terminal chart owns the screen
            pass

    server = ThreadingHTTPServer(("127.0.0.1", port), Handler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, name="ground-web", daemon=True).start()
    return server


def open_recorder(path: str | os.PathLike, rig: str, channels_hint: tuple[str, ...]):
    """The bag the station records into (a rosbag2 directory, MCAP storage)."""
    from ..io import bag

    writer = bag.BagWriter(
        path, custom_data={"recorded_by": "tifs ground", "rig": rig, "channels": ",".join(channels_hint)}
    )
    writer.add_topic(
        TOPIC,
        "tifs_msgs/SignalSample",
        {"reliability": "best_effort", "durability": "volatile", "history": "keep_last", "depth": 100},
    )
    return writer
