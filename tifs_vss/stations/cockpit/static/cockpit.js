// The evaluation cockpit page: draws what the server sends (the running graph's instruments, lights and VSS
// status) every animation frame, and sends the pilot's forces from a gamepad (Gamepad API), the keyboard and the
// mouse, 60 times a second. A page that hears nothing from the rig for the lost-input bound says the rig is lost;
// the rig that hears nothing from the page for as long loses the pilot input and the safety trip acts.
"use strict";

const I = window.Instruments;
const $ = (id) => document.getElementById(id);
const AXES = ["column", "wheel", "pedals"];
const SEND_PERIOD_MS = 1000 / 60;

const state = {
  config: null, latest: null, drawn: null, lastRx: 0, ws: null, seq: 0, connected: false,
  keys: { column: 0, wheel: 0, pedals: 0 }, keyForce: { column: 0, wheel: 0, pedals: 0 },
  mouse: { column: 0, wheel: 0, pedals: 0 }, pad: { column: 0, wheel: 0, pedals: 0 },
  sent: { column: 0, wheel: 0, pedals: 0 }, lastStep: performance.now(), source: "none",
  stats: { messages: 0, paints: 0, inputsSent: 0 },
};
window.cockpitStats = state.stats;

const draw = {
  mach: I.makeMach($("mach")), adi: I.makeAdi($("adi")), altimeter: I.makeAltimeter($("altimeter")),
  vvi: I.makeVvi($("vvi")), hsi: I.makeHsi($("hsi")), sideslip: I.makeSideslip($("sideslip")),
  accel: I.makeAccel($("accel")), clock: I.makeClock($("clock")), engines: I.makeEngines($("engines")),
  controls: I.makeControls($("yoke"), $("pedals")),
};

// ---- the link to the rig --------------------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  state.ws = ws;
  ws.onopen = () => { state.connected = true; };
  ws.onclose = () => { state.connected = false; state.ws = null; setTimeout(connect, 1000); };
  ws.onerror = () => {};
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    state.lastRx = performance.now();
    state.stats.messages++;
    if (msg.t === "hello") { state.config = msg.config; $("scenario").textContent = msg.scenario || ""; }
    else if (msg.t === "state") state.latest = msg;
    else if (msg.t === "disengage") $("disengage-reply").textContent =
      (msg.accepted ? "dump accepted: " : "dump refused: ") + msg.reason;
  };
}

function send(obj) {
  if (state.ws && state.ws.readyState === WebSocket.OPEN) { state.ws.send(JSON.stringify(obj)); return true; }
  return false;
}

// ---- pilot input: gamepad, keyboard, mouse ----------------------------------------------------------------
const KEYMAP = {
  KeyW: ["column", -1], ArrowUp: ["column", -1], KeyS: ["column", 1], ArrowDown: ["column", 1],
  KeyA: ["wheel", -1], ArrowLeft: ["wheel", -1], KeyD: ["wheel", 1], ArrowRight: ["wheel", 1],
  KeyQ: ["pedals", -1], KeyE: ["pedals", 1],
};
const held = new Set();
function keysToTargets() {
  for (const a of AXES) state.keys[a] = 0;
  for (const code of held) { const [a, s] = KEYMAP[code]; state.keys[a] += s; }
}
addEventListener("keydown", (ev) => {
  if (!(ev.code in KEYMAP)) return;
  ev.preventDefault();
  held.add(ev.code); keysToTargets();
});
addEventListener("keyup", (ev) => { if (held.delete(ev.code)) keysToTargets(); });
addEventListener("blur", () => { held.clear(); keysToTargets(); });

function stepKeyboard(dt) {
  const c = state.config;
  for (const a of AXES) {
    const target = Math.max(-1, Math.min(1, state.keys[a])) * c.keyboard_force[a];
    const rate = c.keyboard_ramp_time > 0 ? c.keyboard_force[a] / c.keyboard_ramp_time : Infinity;
    const d = target - state.keyForce[a], step = rate * dt;
    state.keyForce[a] = Math.abs(d) <= step ? target : state.keyForce[a] + Math.sign(d) * step;
  }
}

function readGamepad() {
  const c = state.config, pads = navigator.getGamepads ? navigator.getGamepads() : [];
  const pad = Array.from(pads || []).find((p) => p && p.connected);
  for (const a of AXES) state.pad[a] = 0;
  if (!pad) return false;
  for (const a of AXES) {
    const m = c.gamepad[a];
    if (m.axis < 0 || m.axis >= pad.axes.length) continue;
    const v = pad.axes[m.axis], dz = c.deadzone;
    const x = Math.abs(v) <= dz ? 0 : Math.sign(v) * (Math.abs(v) - dz) / (1 - dz);
    state.pad[a] = m.sign * Math.max(-1, Math.min(1, x)) * c.max_force[a];
  }
  return true;
}

const yoke = $("yoke");
function onPointer(ev) {
  if (!state.config || !(ev.buttons & 1)) return;
  const r = yoke.getBoundingClientRect();
  const fx = Math.max(-1, Math.min(1, (ev.clientX - (r.left + r.width / 2)) / (r.width / 2)));
  const fy = Math.max(-1, Math.min(1, (ev.clientY - (r.top + r.height / 2)) / (r.height / 2)));
  const s = state.config.mouse_full_scale;
  state.mouse.wheel = fx * s * state.config.max_force.wheel;
  state.mouse.column = fy * s * state.config.max_force.column;  // drag down: pull (column aft)
}
yoke.addEventListener("pointerdown", (ev) => { yoke.setPointerCapture(ev.pointerId); onPointer(ev); });
yoke.addEventListener("pointermove", onPointer);
yoke.addEventListener("pointerup", () => { state.mouse.wheel = 0; state.mouse.column = 0; });

function pilotForces() {
  const now = performance.now(), dt = Math.min(0.1, (now - state.lastStep) / 1000);
  state.lastStep = now;
  stepKeyboard(dt);
  const hasPad = readGamepad();
  const out = {}, used = [];
  for (const a of AXES) {
    const lim = state.config.max_force[a];
    out[a] = Math.max(-lim, Math.min(lim, state.pad[a] + state.keyForce[a] + state.mouse[a]));
  }
  if (hasPad) used.push("gamepad");
  if (AXES.some((a) => state.keyForce[a] !== 0)) used.push("keyboard");
  if (AXES.some((a) => state.mouse[a] !== 0)) used.push("mouse");
  state.source = used.join("+") || "hands off";
  return out;
}

setInterval(() => {
  if (!state.config) return;
  const f = pilotForces();
  if (send({ t: "input", seq: ++state.seq, column: f.column, wheel: f.wheel, pedals: f.pedals })) {
    state.sent = f; state.stats.inputsSent++;
  }
}, SEND_PERIOD_MS);

// ---- the panel -----------------------------------------------------------------------------------------
let beeper = null;
function beep(on) {
  // the disengage warning's "audible beeping signal": 1 kHz, a quarter second on and off
  document.body.dataset.beeping = on ? "1" : "0";
  if (!on) { if (beeper) { clearInterval(beeper.timer); beeper.osc.stop(); beeper = null; } return; }
  if (beeper) return;
  try {
    const ctx = window.cockpitAudio || (window.cockpitAudio = new AudioContext());
    const osc = ctx.createOscillator(), gain = ctx.createGain();
    osc.frequency.value = 1000; gain.gain.value = 0; osc.connect(gain).connect(ctx.destination); osc.start();
    let phase = false;
    const timer = setInterval(() => { phase = !phase; gain.gain.value = phase ? 0.2 : 0; }, 250);
    beeper = { osc, timer };
  } catch (e) { beeper = null; }
}
addEventListener("pointerdown", () => { if (window.cockpitAudio) window.cockpitAudio.resume(); });

function light(id, on) { $(id).classList.toggle("on", !!on); }

function linkState() {
  const quiet = performance.now() - state.lastRx;
  const bound = state.config ? state.config.lost_after * 1000 : 1000;
  if (!state.connected || quiet > bound) return "rig-lost";
  const rig = state.latest && state.latest.link ? state.latest.link.rig : "unknown";
  return rig === "lost" ? "lost" : rig === "up" ? "up" : rig;
}

function drawLink() {
  const s = linkState(), el = $("link"), banner = $("banner");
  el.dataset.state = s;
  el.textContent = {
    "rig-lost": "RIG LOST: no data from the rig; the pilot input is lost",
    lost: "PILOT INPUT LOST: the rig has not heard from this page",
    up: "pilot input: connected",
    waiting: "pilot input: waiting for the rig",
  }[s] || `pilot input: ${s}`;
  const show = s === "rig-lost" || s === "lost";
  banner.classList.toggle("show", show);
  banner.textContent = show ? el.textContent : "";
}

function drawPanel(m) {
  const v = m.instruments;
  if (v) {
    $("panel").dataset.frame = v.frame;
    for (const k of ["mach", "adi", "altimeter", "vvi", "hsi", "sideslip", "accel", "clock"]) draw[k](v);
    light("light-marker", v.marker);
    light("light-touchdown", v.touchdown);
  }
  $("panel").dataset.source = m.source;
  for (const b of document.querySelectorAll("#mfrf button")) b.classList.toggle("selected", b.dataset.source === m.source);
  draw.engines(m.engines || {});
  const s = m.vss;
  light("light-engage", s.engage_light);
  const st = $("vss-state");
  st.textContent = s.state + (s.latched ? " (latched)" : "");
  st.className = s.state;
  st.dataset.state = s.state;
  $("trip-cause").textContent = s.state === "TRIPPED" || s.latched ? `cause: ${s.cause}` : "";
  $("trip-message").textContent = s.message || "";
  document.body.classList.toggle("warning", !!s.warning);
  beep(!!s.warning);
  const c = m.controls;
  draw.controls(c, state.config.max_force);
  I.setData($("controls"), { columnPosition: c.column_position, wheelPosition: c.wheel_position,
    pedalsPosition: c.pedals_position, columnForceLb: c.column_force_lb, wheelForceLb: c.wheel_force_lb,
    pedalsForceLb: c.pedals_force_lb, pilotFrame: c.pilot_frame, pilotSource: c.pilot_source });
  const lb = 4.4482216152605, f = state.sent;
  $("forces").textContent =
    `lb       column  wheel pedals\n` +
    `applied  ${I.fmt(f.column / lb, 1).padStart(6)} ${I.fmt(f.wheel / lb, 1).padStart(6)} ${I.fmt(f.pedals / lb, 1).padStart(6)}\n` +
    `at rig   ${I.fmt(c.column_force_lb, 1).padStart(6)} ${I.fmt(c.wheel_force_lb, 1).padStart(6)} ${I.fmt(c.pedals_force_lb, 1).padStart(6)}`;
  $("input-source").textContent = `(${state.source})`;
}

function frame() {
  state.stats.paints++;
  if (state.latest && state.latest !== state.drawn && state.config) {
    drawPanel(state.latest);
    state.drawn = state.latest;
  }
  drawLink();
  requestAnimationFrame(frame);
}

for (const b of document.querySelectorAll("#mfrf button")) b.addEventListener("click", () => send({ t: "mfrf", source: b.dataset.source }));
$("disengage").addEventListener("click", () => {
  $("disengage-reply").textContent = send({ t: "disengage" }) ? "dump sent" : "no link to the rig: dump not sent";
});

connect();
requestAnimationFrame(frame);
