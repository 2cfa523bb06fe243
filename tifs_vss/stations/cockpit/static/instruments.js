// The PIFAX flight instruments of Figure 8.2 (report Section VIII), drawn in SVG. Each instrument is built
// once; update(values) moves its needles and cards and writes the shown values into data-* attributes (what
// a test reads from the DOM). Units as the panel shows them: deg, kt, ft, ft/min, g.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const RAD = Math.PI / 180;

function el(parent, tag, attrs, text) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  parent.appendChild(e);
  return e;
}

function fmt(x, digits) { return x === null || x === undefined ? "--" : x.toFixed(digits); }

function setData(svg, values) {
  for (const [k, v] of Object.entries(values)) svg.dataset[k] = v === null || v === undefined ? "" : String(v);
}

// A round dial: ticks from a value range over an angle range (deg, clockwise from 12 o'clock).
function dial(svg, { lo, hi, a0, a1, major, minor, label, r = 96, labels }) {
  el(svg, "circle", { r: 104, fill: "#111", stroke: "#555", "stroke-width": 2 });
  const ang = (v) => a0 + ((v - lo) / (hi - lo)) * (a1 - a0);
  for (let v = lo; v <= hi + 1e-9; v += minor) {
    const a = ang(v) * RAD, isMajor = Math.abs(((v - lo) / major) - Math.round((v - lo) / major)) < 1e-6;
    const r0 = isMajor ? r - 14 : r - 7;
    el(svg, "line", { x1: r0 * Math.sin(a), y1: -r0 * Math.cos(a), x2: r * Math.sin(a), y2: -r * Math.cos(a),
      stroke: "#eee", "stroke-width": isMajor ? 2.5 : 1 });
    if (isMajor && labels !== false) {
      const rl = r - 27, txt = labels ? labels(v) : String(v);
      el(svg, "text", { x: rl * Math.sin(a), y: -rl * Math.cos(a) + 5, "text-anchor": "middle", "font-size": 13 }, txt);
    }
  }
  if (label) el(svg, "text", { x: 0, y: -22, "text-anchor": "middle", "font-size": 10, fill: "#aaa" }, label);
  return ang;
}

function needle(svg, length, width, color) {
  const g = el(svg, "g", {});
  el(g, "polygon", { points: `0,${-length} ${width},0 0,${length * 0.18} ${-width},0`, fill: color || "#fff" });
  el(svg, "circle", { r: 6, fill: "#333", stroke: "#aaa" });
  return g;
}

function rotate(g, deg) { g.setAttribute("transform", `rotate(${deg})`); }

// Mach / true airspeed with the digital indicated-airspeed readout ("altered to provide a digital readout of
// indicated airspeed" for low-speed simulations).
function makeMach(svg) {
  const ang = dial(svg, { lo: 0, hi: 400, a0: -150, a1: 150, major: 50, minor: 10, label: "TAS KT" });
  const n = needle(svg, 86, 5);
  el(svg, "rect", { x: -30, y: 14, width: 60, height: 24, rx: 3, fill: "#000", stroke: "#888" });
  const ias = el(svg, "text", { id: "ias-digital", x: 0, y: 33, "text-anchor": "middle", "font-size": 20,
    "font-family": "DejaVu Sans Mono", fill: "#7f7" }, "---");
  el(svg, "text", { x: 0, y: 48, "text-anchor": "middle", "font-size": 9, fill: "#aaa" }, "IAS KT");
  const mach = el(svg, "text", { x: 0, y: -38, "text-anchor": "middle", "font-size": 14 }, "M -.---");
  return (v) => {
    rotate(n, ang(Math.max(0, Math.min(400, v.tas_kt || 0))));
    ias.textContent = fmt(v.ias_kt, 0);
    mach.textContent = "M " + fmt(v.mach, 3);
    setData(svg, { iasKt: v.ias_kt, tasKt: v.tas_kt, mach: v.mach });
  };
}

// Attitude director indicator: pitch and roll (the horizon), turn rate, horizontal and vertical steering needles.
function makeAdi(svg) {
  const clip = el(el(svg, "defs"), "clipPath", { id: "adi-clip" });
  el(clip, "circle", { r: 92 });
  const ball = el(svg, "g", { "clip-path": "url(#adi-clip)" });
  const horizon = el(ball, "g", {});
  const PX = 4; // px per degree of pitch
  el(horizon, "rect", { x: -300, y: -600, width: 600, height: 600, fill: "#2a6fb8" });
  el(horizon, "rect", { x: -300, y: 0, width: 600, height: 600, fill: "#7a4a22" });
  el(horizon, "line", { x1: -300, y1: 0, x2: 300, y2: 0, stroke: "#fff", "stroke-width": 2 });
  for (let p = -30; p <= 30; p += 5) {
    if (p === 0) continue;
    const w = p % 10 === 0 ? 30 : 15, y = -p * PX;
    el(horizon, "line", { x1: -w, y1: y, x2: w, y2: y, stroke: "#fff", "stroke-width": 1.5 });
    if (p % 10 === 0) el(horizon, "text", { x: w + 4, y: y + 4, "font-size": 10 }, String(Math.abs(p)));
  }
  // fixed: the airplane symbol and the roll scale
  for (const a of [-60, -45, -30, -20, -10, 0, 10, 20, 30, 45, 60]) {
    const r0 = 92, r1 = a % 30 === 0 ? 80 : 86;
    el(svg, "line", { x1: r0 * Math.sin(a * RAD), y1: -r0 * Math.cos(a * RAD), x2: r1 * Math.sin(a * RAD),
      y2: -r1 * Math.cos(a * RAD), stroke: "#fff", "stroke-width": 2 });
  }
  const roll = el(svg, "g", {});
  el(roll, "polygon", { points: "0,-80 -6,-70 6,-70", fill: "#fff" });
  el(svg, "path", { d: "M -48 0 H -14 L -8 8 M 48 0 H 14 L 8 8", stroke: "#fc3", "stroke-width": 4, fill: "none" });
  el(svg, "circle", { r: 3, fill: "#fc3" });
  // steering needles (flight director): vertical = roll steering, horizontal = pitch steering
  const vNeedle = el(svg, "line", { x1: 0, y1: -60, x2: 0, y2: 60, stroke: "#f3f", "stroke-width": 3 });
  const hNeedle = el(svg, "line", { x1: -60, y1: 0, x2: 60, y2: 0, stroke: "#f3f", "stroke-width": 3 });
  // turn-rate needle below the ball: one standard-rate turn (3 deg/s) at the mark
  el(svg, "rect", { x: -40, y: 92, width: 80, height: 12, fill: "#000", stroke: "#666" });
  for (const x of [-24, 0, 24]) el(svg, "line", { x1: x, y1: 92, x2: x, y2: 104, stroke: "#aaa" });
  const turn = el(svg, "rect", { x: -3, y: 93, width: 6, height: 10, fill: "#fff" });
  return (v) => {
    const pitch = v.pitch_deg || 0, rollDeg = v.roll_deg || 0;
    horizon.setAttribute("transform", `rotate(${-rollDeg}) translate(0 ${pitch * PX})`);
    rotate(roll, -rollDeg);
    const su = v.steer_up || 0, sr = v.steer_right || 0;
    vNeedle.setAttribute("transform", `translate(${sr * 50} 0)`);
    hNeedle.setAttribute("transform", `translate(0 ${-su * 50})`);
    turn.setAttribute("x", String(-3 + Math.max(-1.6, Math.min(1.6, v.turn_rate_std || 0)) * 24));
    setData(svg, { pitchDeg: v.pitch_deg, rollDeg: v.roll_deg, turnRateStd: v.turn_rate_std,
      steerUp: v.steer_up, steerRight: v.steer_right });
  };
}

// Altimeter: hundreds needle (1000 ft a turn), thousands needle, digital readout.
function makeAltimeter(svg) {
  const ang = dial(svg, { lo: 0, hi: 1000, a0: 0, a1: 360, major: 100, minor: 20, label: "ALT FT",
    labels: (x) => (x < 1000 ? String(x / 100) : "") });
  const thousands = needle(svg, 50, 7, "#bbb");
  const hundreds = needle(svg, 88, 4);
  el(svg, "rect", { x: -36, y: 16, width: 72, height: 24, rx: 3, fill: "#000", stroke: "#888" });
  const dig = el(svg, "text", { id: "alt-digital", x: 0, y: 34, "text-anchor": "middle", "font-size": 17,
    "font-family": "DejaVu Sans Mono" }, "-----");
  return (v) => {
    const h = v.altitude_ft || 0;
    rotate(hundreds, ang(((h % 1000) + 1000) % 1000));
    rotate(thousands, (h / 10000) * 360);
    dig.textContent = fmt(v.altitude_ft, 0);
    setData(svg, { altitudeFt: v.altitude_ft });
  };
}

// Vertical velocity (sandwich type: with the radar altitude above the simulated ground).
function makeVvi(svg) {
  const ang = dial(svg, { lo: -4000, hi: 4000, a0: -250, a1: 70, major: 1000, minor: 500, label: "VS FT/MIN",
    labels: (x) => String(Math.abs(x) / 1000) });
  const n = needle(svg, 84, 4);
  el(svg, "text", { x: 0, y: 46, "text-anchor": "middle", "font-size": 9, fill: "#aaa" }, "RADAR ALT FT");
  const radar = el(svg, "text", { x: 0, y: 30, "text-anchor": "middle", "font-size": 15,
    "font-family": "DejaVu Sans Mono" }, "----");
  return (v) => {
    rotate(n, ang(Math.max(-4000, Math.min(4000, v.vertical_speed_fpm || 0))));
    radar.textContent = fmt(v.radar_altitude_ft, 0);
    setData(svg, { vsFpm: v.vertical_speed_fpm, radarFt: v.radar_altitude_ft });
  };
}

// Horizontal situation indicator: the heading card under a fixed lubber line.
function makeHsi(svg) {
  el(svg, "circle", { r: 104, fill: "#111", stroke: "#555", "stroke-width": 2 });
  const card = el(svg, "g", {});
  for (let h = 0; h < 360; h += 5) {
    const r0 = h % 10 === 0 ? 80 : 86, a = h * RAD;
    el(card, "line", { x1: r0 * Math.sin(a), y1: -r0 * Math.cos(a), x2: 94 * Math.sin(a), y2: -94 * Math.cos(a),
      stroke: "#eee", "stroke-width": h % 30 === 0 ? 2.5 : 1 });
    if (h % 30 === 0) {
      const t = { 0: "N", 90: "E", 180: "S", 270: "W" }[h] || String(h / 10);
      el(card, "text", { x: 0, y: -64, "text-anchor": "middle", "font-size": 14, transform: `rotate(${h})` }, t);
    }
  }
  el(svg, "polygon", { points: "0,-100 -7,-88 7,-88", fill: "#fc3" });
  el(svg, "path", { d: "M 0 -30 V 30 M -22 0 H 22 M -10 24 H 10", stroke: "#fc3", "stroke-width": 3, fill: "none" });
  el(svg, "rect", { x: -22, y: 34, width: 44, height: 20, rx: 3, fill: "#000", stroke: "#888" });
  const dig = el(svg, "text", { x: 0, y: 50, "text-anchor": "middle", "font-size": 15,
    "font-family": "DejaVu Sans Mono" }, "---");
  return (v) => {
    rotate(card, -(v.heading_deg || 0));
    dig.textContent = fmt(v.heading_deg, 0).padStart(3, "0");
    setData(svg, { headingDeg: v.heading_deg });
  };
}

// Sideslip meter ("added in the middle column of instruments between the ADI and the HSI").
function makeSideslip(svg) {
  const ang = dial(svg, { lo: -10, hi: 10, a0: -60, a1: 60, major: 5, minor: 1, label: "SIDESLIP DEG" });
  const n = needle(svg, 88, 4);
  return (v) => {
    rotate(n, ang(Math.max(-10, Math.min(10, v.sideslip_deg || 0))));
    setData(svg, { sideslipDeg: v.sideslip_deg });
  };
}

// Accelerometer at the pilot station, -2 g to +4 g.
function makeAccel(svg) {
  const ang = dial(svg, { lo: -2, hi: 4, a0: -135, a1: 135, major: 1, minor: 0.5, label: "ACCEL G" });
  const n = needle(svg, 86, 4);
  return (v) => {
    rotate(n, ang(Math.max(-2, Math.min(4, v.accel_g || 0))));
    setData(svg, { accelG: v.accel_g });
  };
}

// Clock: the flight's simulated time (elapsed).
function makeClock(svg) {
  const ang = dial(svg, { lo: 0, hi: 60, a0: 0, a1: 360, major: 5, minor: 1, label: "SIM TIME",
    labels: (x) => (x < 60 ? String(x) : "") });
  const sec = needle(svg, 88, 3, "#f66");
  const dig = el(svg, "text", { x: 0, y: 30, "text-anchor": "middle", "font-size": 15,
    "font-family": "DejaVu Sans Mono" }, "--:--.-");
  return (v) => {
    const t = v.t || 0;
    rotate(sec, ang(t % 60));
    const m = Math.floor(t / 60), s = t - 60 * m;
    dig.textContent = `${String(m).padStart(2, "0")}:${s.toFixed(1).padStart(4, "0")}`;
    setData(svg, { t: v.t });
  };
}

// The four instruments of each of the four engines, "all connected to the model thrust signal".
function makeEngines(svg) {
  const rows = ["% THRUST", "% RPM", "EGT", "FUEL FLOW"], bars = [];
  rows.forEach((name, i) => {
    const y = 18 + i * 43;
    el(svg, "text", { x: 6, y: y + 14, "font-size": 10, fill: "#aaa" }, name);
    for (let e = 0; e < 4; e++) {
      const x = 78 + e * 45;
      el(svg, "rect", { x, y, width: 38, height: 22, fill: "#111", stroke: "#555" });
      bars.push(el(svg, "rect", { x: x + 1, y: y + 1, width: 0, height: 20, fill: "#3a7" }));
      if (i === 0) el(svg, "text", { x: x + 19, y: 12, "text-anchor": "middle", "font-size": 10, fill: "#aaa" }, `ENG ${e + 1}`);
    }
  });
  const text = el(svg, "text", { x: 130, y: 186, "text-anchor": "middle", "font-size": 11 }, "thrust --");
  return (v) => {
    const pct = v.thrust_pct;
    for (const b of bars) b.setAttribute("width", String(pct === null ? 0 : Math.max(0, Math.min(100, pct)) * 0.36));
    text.textContent = `model thrust ${fmt(pct, 1)} %`;
    setData(svg, { thrustPct: pct });
  };
}

// The control box: column (y, + aft = down) and wheel (x) positions from the feel system, pedals below.
function makeControls(yoke, pedals) {
  el(yoke, "rect", { x: -98, y: -98, width: 196, height: 196, fill: "none", stroke: "#555" });
  el(yoke, "path", { d: "M -98 0 H 98 M 0 -98 V 98", stroke: "#333" });
  const force = el(yoke, "circle", { r: 5, fill: "none", stroke: "#fc3", "stroke-width": 2 });
  const pos = el(yoke, "path", { d: "M -12 0 H 12 M 0 -12 V 12", stroke: "#7f7", "stroke-width": 3 });
  el(pedals, "rect", { x: -98, y: -14, width: 196, height: 28, fill: "none", stroke: "#555" });
  el(pedals, "line", { x1: 0, y1: -14, x2: 0, y2: 14, stroke: "#333" });
  const ped = el(pedals, "rect", { x: -3, y: -12, width: 6, height: 24, fill: "#7f7" });
  return (c, maxForce) => {
    const wx = (c.wheel_position || 0) * 90, cy = (c.column_position || 0) * 90;
    pos.setAttribute("transform", `translate(${wx} ${cy})`);
    const fx = ((c.wheel_force_lb || 0) * 4.4482216152605 / maxForce.wheel) * 90;
    const fy = ((c.column_force_lb || 0) * 4.4482216152605 / maxForce.column) * 90;
    force.setAttribute("transform", `translate(${fx} ${fy})`);
    ped.setAttribute("x", String(-3 + (c.pedals_position || 0) * 90));
  };
}

window.Instruments = { makeMach, makeAdi, makeAltimeter, makeVvi, makeHsi, makeSideslip, makeAccel, makeClock,
  makeEngines, makeControls, fmt, setData };
