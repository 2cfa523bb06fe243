"""The flights ``tifs reduce`` reads: which signals, one bag's series and description (scenario, flight
condition, engaged span, first trip), and the alignment of model and TIFS as increments from engagement
(the layout of report Figures 5.1 to 5.7)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.data import analysis
from ..io import bag
from ..io.bag import columns as bag_columns

# (field, label) of the model-following pages (Figures 5.1 to 5.7); model_tcg.<field> against tifs.<field>
LONGITUDINAL = [
    ("q", "pitch rate Δq"),
    ("theta", "pitch attitude Δθ"),
    ("alpha", "angle of attack Δα"),
    ("n_z_pilot", "normal load factor at the pilot Δn_z,p"),
    ("airspeed_dot", "airspeed rate ΔV̇"),
]
LATERAL = [
    ("p", "roll rate Δp"),
    ("phi", "bank angle Δφ"),
    ("beta", "sideslip Δβ"),
    ("r", "yaw rate Δr"),
    ("n_y_pilot", "lateral load factor at the pilot Δn_y,p"),
]
INPUTS = {
    "longitudinal": ["auto.elevator", "auto.throttle", "model_ctl.elevator"],
    "lateral": ["auto.aileron", "auto.rudder", "model_ctl.aileron", "model_ctl.rudder"],
}
# Figures 6.2 to 6.12: (figure numbers, title, kind, signals)
PSD_FIGURES = [
    ("6.2, 6.7", "Gust angle of attack α_g (input)", "bags", ["gust.alpha_g"]),
    ("6.3", "TIFS normal load factor at the pilot n_z,p", "bags", ["tifs.n_z_pilot"]),
    ("6.4, 6.10", "Gust sideslip β_g (input)", "bags", ["gust.beta_g"]),
    ("6.5", "TIFS sideslip β", "bags", ["tifs.beta"]),
    ("6.6", "TIFS lateral load factor at the pilot n_y,p", "bags", ["tifs.n_y_pilot"]),
    ("6.8", "Angle of attack: model against TIFS", "model", ["model_tcg.alpha", "tifs.alpha"]),
    ("6.9", "Normal load factor at the pilot: model against TIFS", "model", ["model_tcg.n_z_pilot", "tifs.n_z_pilot"]),
    ("6.11", "Sideslip: model against TIFS", "model", ["model_tcg.beta", "tifs.beta"]),
    (
        "6.12",
        "Lateral load factor at the pilot: model against TIFS",
        "model",
        ["model_tcg.n_y_pilot", "tifs.n_y_pilot"],
    ),
]
# Mode analyses per input axis: (response field, method, kind of input it applies to)
MODES = {
    "elevator": [
        ("alpha", "maximum_slope", "step"),
        ("q", "log_decrement", "pulse/doublet"),
        ("alpha", "log_decrement", "pulse/doublet"),
    ],
    "throttle": [],
    "aileron": [("beta", "log_decrement", "pulse/doublet"), ("r", "log_decrement", "pulse/doublet")],
    "rudder": [("beta", "log_decrement", "pulse/doublet"), ("r", "log_decrement", "pulse/doublet")],
}
ENGAGE_SETTLE = 0.05  # [s] after engagement: the model computer starts from its own trim in the frame after
HOLD = 2.0  # [s] an input held this long is a step; quicker reversals make a pulse or doublet
AXIS_GROUP = {"elevator": "longitudinal", "throttle": "longitudinal", "aileron": "lateral", "rudder": "lateral"}
# Least-squares equations: (name, response, regressors) for the TIFS and, with prefix swap, the model
FITS = [
    ("pitch", "q_dot", ["alpha", "q"], {"tifs": "servo.elevator.position", "model": "model_ctl.elevator"}),
    ("roll", "p_dot", ["beta", "p", "r"], {"tifs": "servo.aileron.position", "model": "model_ctl.aileron"}),
    ("yaw", "r_dot", ["beta", "p", "r"], {"tifs": "servo.rudder.position", "model": "model_ctl.rudder"}),
]
EXCEEDANCE_SIGNALS = [
    "tifs.n_z_pilot",
    "tifs.n_y_pilot",
    "servo.direct_lift_flap.rate",
    "servo.side_force_surface.rate",
]
CONDITION_SIGNALS = ["tifs.equivalent_airspeed", "tifs.airspeed", "tifs.altitude", "tifs.mach", "vss.state"]
# The surfaces beside each page's responses (Table 4.1), so saturation can be told from a gain problem
SURFACES = {
    "longitudinal": ["elevator", "direct_lift_flap", "throttle"],
    "lateral": ["aileron", "rudder", "side_force_surface"],
}
SERVO_FLAGS = ("rate_saturated", "hinge_moment_saturated")  # recorded by the servos (ServoState.msg)
# Recorded following errors (FollowingErrors.msg) checked against config/safety.yaml limits, and the
# time-history channel each belongs to
ERRORS = {
    "e_q": "q",
    "e_theta": "theta",
    "e_alpha": "alpha",
    "e_n_z": "n_z_pilot",
    "e_p": "p",
    "e_phi": "phi",
    "e_beta": "beta",
    "e_r": "r",
}


def needed_signals() -> list[str]:
    names = []
    for f, _ in LONGITUDINAL + LATERAL:
        names += [f"model_tcg.{f}", f"tifs.{f}"]
    for lst in INPUTS.values():
        names += lst
    for _, _, _, sigs in PSD_FIGURES:
        names += sigs
    for _, resp, regs, ctl in FITS:
        names += [f"tifs.{resp}", f"model.{resp}"] + [f"tifs.{r}" for r in regs] + [f"model.{r}" for r in regs]
        names += list(ctl.values())
    names += EXCEEDANCE_SIGNALS + CONDITION_SIGNALS
    for ch in SURFACES["longitudinal"] + SURFACES["lateral"]:
        names += [f"servo.{ch}.command", f"servo.{ch}.position"]
        names += [f"servo.{ch}.{flag}" for flag in SERVO_FLAGS] if ch != "throttle" else []
    names += [f"err.{e}" for e in ERRORS]
    return list(dict.fromkeys(names))


@dataclass
class BagData:
    """One bag's signals and descriptive data."""

    path: Path
    label: str
    series: dict[str, bag.Series]
    custom: dict[str, str]
    problems: list[str]
    topics: dict[str, int]
    t0: float
    fs: float
    engaged: tuple[float, float] | None  # [s] span where the VSS was engaged
    condition: dict = field(default_factory=dict)
    scenario: str = "not recorded"
    flight_condition: str | None = None  # as recorded in custom_data
    disengage: dict | None = None  # the first trip or dump: {t, frame, cause, signal, message}
    servo_config: str = "servos.yaml"  # the servo file the flight used (travel stops)
    scales: dict = field(default_factory=dict)  # unit -> largest magnitude of that quantity [SI]

    def get(self, name: str) -> bag.Series | None:
        s = self.series.get(name)
        return s if s is not None and len(s.t) and np.any(np.isfinite(s.values)) else None


def load_bag(path: str | Path, progress: bool = True) -> BagData:
    """Read a bag's reduction signals (tolerating truncation) and describe it."""
    reader = bag.BagReader(path, progress=progress)
    topics = {t: i.message_count for t, i in reader.topics().items()}
    series = {n: _one_per_frame(s) for n, s in bag_columns.read_signals(reader, needed_signals()).items()}
    if not any(len(s.t) for s in series.values()):
        found = ", ".join(f"{t} ({i.type or 'no schema'})" for t, i in reader.topics().items()) or "no topics"
        why = "; ".join(reader.problems) or f"it has {found}"
        raise bag.BagError(
            f"{path}: nothing to reduce: {why}. tifs reduce reads the patch panel's tifs_msgs topics "
            "(/tifs/state, /model/state_tcg, /vss/status, ...) of a rosbag2 MCAP bag"
        )
    custom = reader.custom_data
    starts = [s.t[0] for s in series.values() if len(s.t)]
    t0 = min(starts) if starts else 0.0
    fs = _rate(series)
    label = reader.describe("label", reader.name)
    if reader.describe("gust_alleviation"):
        label += f" (alleviation {reader.describe('gust_alleviation')})"
    data = BagData(Path(path), label, series, custom, list(reader.problems), topics, t0, fs, None)
    data.scenario = reader.describe("scenario", "not recorded")
    data.flight_condition = reader.describe("flight_condition")
    data.servo_config = reader.describe("servo_config") or "servos.yaml"
    vss = data.get("vss.state")
    if vss is not None:
        on = vss.values == 1
        if on.any():
            data.engaged = (float(vss.t[on][0]), float(vss.t[on][-1]))
    data.condition = _condition(data)
    data.disengage = _first_disengage(reader, data.get("vss.state"))
    tifs = data.get("tifs.q")
    if data.disengage is not None and tifs is not None and data.disengage["frame"] > int(tifs.frame.max()):
        # after the last frame: the safety trip disengaging as the run was shut down, not a trip in flight
        data.disengage["end_of_run"] = True
        data.disengage["cause"] = "end of run"
    return data


CAUSES = {
    1: "limit",
    2: "rate limit",
    3: "combination",
    4: "stale input",
    5: "non-finite value",
    6: "dump",
    7: "node lost",
    8: "following error",
    9: "link lost",
}


def _one_per_frame(s: bag.Series) -> bag.Series:
    """The series with one sample per frame (the last one received): a frame a node published twice would
    otherwise give two samples at one time, and differences of zero time."""
    if s.frame.size < 2 or not (s.frame >= 0).all() or (np.diff(s.frame) > 0).all():
        return s
    rev = s.frame[::-1]
    _, first = np.unique(rev, return_index=True)
    keep = np.sort(s.frame.size - 1 - first)
    return bag.Series(s.name, s.unit, s.t[keep], s.values[keep], s.frame[keep], s.topic, s.field, s.description)


def _first_disengage(reader: bag.BagReader, vss: bag.Series | None) -> dict | None:
    """The first tripped ``/vss/status`` of the record (a trip or a dump): when, why, and the crew's line.
    Found in the state series already read; only that one message is decoded (long bags stay fast)."""
    if vss is None or not np.any(vss.values == 2):
        return None
    frame = int(vss.frame[np.argmax(vss.values == 2)])
    for m in reader.messages(["/vss/status"]):
        try:
            if m.header()[2] != frame:
                continue
            rec = m.record()
        except Exception:  # an undecodable status is a read problem, not a trip
            continue
        if int(rec.state) == 2:
            return {
                "t": float(m.header()[0]) * 1e-9,
                "frame": int(rec.frame),
                "cause": CAUSES.get(int(rec.cause), f"cause {int(rec.cause)}"),
                "signal": rec.signal,
                "message": rec.message,
            }
    return None


def _rate(series: dict[str, bag.Series]) -> float:
    for s in series.values():
        if len(s.t) > 10:
            dt = np.median(np.diff(s.t))
            if dt > 0:
                return float(1.0 / dt)
    return 100.0


def _mean(data: BagData, name: str) -> float:
    s = data.get(name)
    return float(np.nanmean(s.values)) if s is not None else math.nan


def _condition(data: BagData) -> dict:
    kt, ft = 1852.0 / 3600.0, 0.3048
    c = {
        "equivalent_airspeed_kt": _mean(data, "tifs.equivalent_airspeed") / kt,
        "true_airspeed_kt": _mean(data, "tifs.airspeed") / kt,
        "altitude_ft": _mean(data, "tifs.altitude") / ft,
        "mach": _mean(data, "tifs.mach"),
    }
    text = data.flight_condition
    if not text:
        parts = []
        if math.isfinite(c["equivalent_airspeed_kt"]):
            parts.append(f"{c['equivalent_airspeed_kt']:.0f} KEAS")
        if math.isfinite(c["true_airspeed_kt"]):
            parts.append(f"{c['true_airspeed_kt']:.0f} KTAS")
        if math.isfinite(c["altitude_ft"]):
            parts.append(f"{c['altitude_ft']:,.0f} ft")
        if math.isfinite(c["mach"]):
            parts.append(f"M {c['mach']:.2f}")
        text = ", ".join(parts) + " (mean of the record)" if parts else "not recorded"
    c["text"] = text
    return c


# -- alignment helpers ----------------------------------------------------------------------------------


def _pair(data: BagData, a: str, b: str, engaged: bool = True):
    """Common frames of two series: (t, a, b), restricted to the engaged span when there is one."""
    sa, sb = data.get(a), data.get(b)
    if sa is None or sb is None:
        return None
    if (sa.frame >= 0).all() and (sb.frame >= 0).all():
        common, ia, ib = np.intersect1d(sa.frame, sb.frame, return_indices=True)
        t, va, vb = sa.t[ia], sa.values[ia], sb.values[ib]
    else:
        t = sa.t
        va, vb = sa.values, np.interp(sa.t, sb.t, sb.values)
    if engaged and data.engaged is not None:
        keep = (t >= data.engaged[0] + ENGAGE_SETTLE) & (t <= data.engaged[1])
        t, va, vb = t[keep], va[keep], vb[keep]
    ok = np.isfinite(va) & np.isfinite(vb)
    if ok.sum() < 16:
        return None
    return t[ok], va[ok], vb[ok]


def _engaged_record(data: BagData, name: str) -> tuple[bag.Series | None, np.ndarray]:
    """A signal's longest gap-free run within the engaged span (spectra and exceedances need no gaps)."""
    s = data.get(name)
    if s is None:
        return None, np.empty(0)
    t, x = analysis.finite_span(s.t, s.values)
    if data.engaged is not None:
        x = x[(t >= data.engaged[0] + ENGAGE_SETTLE) & (t <= data.engaged[1])]
    return s, x


def _reference(data: BagData, t: np.ndarray, values: np.ndarray) -> float:
    """The value increments are taken from: just after engagement (``ENGAGE_SETTLE``: the model computer
    tracks the TIFS until the frame after engagement, then flies from its own trim, so model and TIFS each
    have their own reference), else the mean of the first 0.5 s of the record."""
    if data.engaged is not None:
        at = values[(t >= data.engaged[0] + ENGAGE_SETTLE) & np.isfinite(values)]
        if at.size:
            return float(at[0])
    at = values[((t - data.t0) < 0.5) & np.isfinite(values)]
    return float(np.mean(at)) if at.size else 0.0


def _increments(data: BagData, t: np.ndarray, m: np.ndarray, x: np.ndarray):
    """Model and TIFS as increments from their own values at engagement (the report's Figs. 5.x)."""
    rm, rx = _reference(data, t, m), _reference(data, t, x)
    return m - rm, x - rx, rm, rx


def _sign(field: str) -> float:
    """Normal load factor plotted positive up, as the report plots it (body axes: n_z is -1 g in level flight)."""
    return -1.0 if field.startswith("n_z") else 1.0


def scale(data: BagData, name: str) -> float:
    """The largest magnitude [SI] the quantity of ``name`` reaches in the record, over the model and TIFS
    channels of the same unit (angles with the trim attitudes, rates with rates, load factors and V-dot as
    accelerations): the scale against which :func:`tifs_vss.core.data.reduction.numerically_zero` judges it."""
    s = data.get(name)
    unit = s.unit if s is not None else ""
    if unit not in data.scales:
        peaks = [0.0]
        for f, _ in LONGITUDINAL + LATERAL:
            for who in ("model_tcg", "tifs"):
                c = data.get(f"{who}.{f}")
                if c is not None and _family(c.unit) == _family(unit):
                    peaks.append(float(np.nanmax(np.abs(c.values))) * _to_g(c.unit))
        data.scales[unit] = max(peaks) / _to_g(unit)
    return data.scales[unit]


def _family(unit: str) -> str:
    return "acceleration" if unit in ("1", "g", "m/s^2") else unit


def _to_g(unit: str) -> float:
    return 1.0 / 9.80665 if unit == "m/s^2" else 1.0


def slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_")[:60] or "bag"


def _value(x: float, unit: str) -> str:
    """A reference value for a title: 3 significant digits; below 5e-5 (deg, deg/s, g, m/s²: nothing) a zero."""
    return f"0 {unit}" if abs(x) < 5e-5 else f"{x:.3g} {unit}"
