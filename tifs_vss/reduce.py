"""``tifs reduce <bag>...``: data reduction of recorded flights into an HTML report, PNG plots, JSON and CSV.

What the report's overnight reduction produced (Sections V, VI and VIII), from one bag or several side by
side, read without ROS (decoding from the embedded schemas):

1. **Model following, time histories**, laid out like Figures 5.1 to 5.7: the automatic or pilot input,
   then q, theta, alpha, n_z at the pilot and V-dot (longitudinal page), and p, phi, beta, r and n_y at the
   pilot (lateral-directional page), model at the TIFS c.g. (dashed) against the TIFS (solid), as
   increments from the trim at the start of the record.
2. **Following-error statistics** per channel: RMS, peak and mean of model minus TIFS, correlation, the
   TIFS's delay behind the model (cross-correlation), over the engaged part of the record.
3. **Power spectra** with the comparisons of Figures 6.2 to 6.12: gust inputs and responses across bags
   (alleviation on against off), and model against TIFS within each bag.
4. **Natural frequency and damping** of the responses to each input: maximum-slope method on the
   angle-of-attack step response (heavily damped short period), logarithmic decrement on the free
   Dutch-roll oscillation after a rudder or aileron input, for the model and for the TIFS.
5. **Least-squares fits** of the pitch and roll/yaw equations (derivatives) and **harmonic analysis**
   (model-to-TIFS gain and phase at each channel's dominant frequency).
6. **Gust-exceedance counts** of load factors and surface rates against Rice's equation (Section 4.4.4).

Every figure's data is written as CSV, every table as JSON (``report.json``), beside ``index.html``.
"""

from __future__ import annotations

import argparse
import csv
import html
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal as sps

from . import bag
from .core import analysis
from .quicklook import display_unit

HELP = "reduce bags to an HTML report: model-following time histories, error statistics, PSDs, modes, fits"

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

    def get(self, name: str) -> bag.Series | None:
        s = self.series.get(name)
        return s if s is not None and len(s.t) and np.any(np.isfinite(s.values)) else None


def load_bag(path: str | Path, progress: bool = True) -> BagData:
    """Read a bag's reduction signals (tolerating truncation) and describe it."""
    reader = bag.BagReader(path, progress=progress)
    topics = {t: i.message_count for t, i in reader.topics().items()}
    series = bag.read_signals(reader, needed_signals())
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


def _value(x: float, unit: str) -> str:
    """A reference value for a title: 3 significant digits; below 5e-5 (deg, deg/s, g, m/s²: nothing) a zero."""
    return f"0 {unit}" if abs(x) < 5e-5 else f"{x:.3g} {unit}"


# -- figures -------------------------------------------------------------------------------------------


class Figures:
    """Writes PNG figures and their CSV data into the report directory."""

    def __init__(self, out: Path):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        self.plt = plt
        self.out = out
        (out / "data").mkdir(parents=True, exist_ok=True)
        self.items: list[dict] = []

    def save(self, fig, name: str, title: str, columns: dict[str, np.ndarray], section: str) -> dict:
        png = self.out / f"{name}.png"
        fig.savefig(png, dpi=100)
        self.plt.close(fig)
        csv_path = self.out / "data" / f"{name}.csv"
        _write_csv(csv_path, columns)
        item = {"name": name, "title": title, "png": png.name, "csv": f"data/{csv_path.name}", "section": section}
        self.items.append(item)
        return item


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    n = max((len(v) for v in columns.values()), default=0)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(columns))
        for i in range(n):
            w.writerow([_fmt_csv(v[i]) if i < len(v) else "" for v in columns.values()])


def _fmt_csv(x) -> str:
    x = float(x)
    return "" if not math.isfinite(x) else f"{x:.6g}"


def time_history_figure(figs: Figures, data: BagData, axis: str) -> dict:
    """Figures 5.x layout: input on top, then the five channels, model dashed against TIFS solid."""
    rows = LONGITUDINAL if axis == "longitudinal" else LATERAL
    plt = figs.plt
    fig, axes = plt.subplots(len(rows) + 1, 1, sharex=True, figsize=(8.5, 10.5))
    cols: dict[str, np.ndarray] = {}
    ax = axes[0]
    drew = False
    for name in INPUTS[axis]:
        s = data.get(name)
        if s is None or not np.any(np.abs(s.values) > 0):
            continue
        k, unit = display_unit(name, s.unit)
        ax.plot(s.t - data.t0, s.values * k, lw=1.0, label=name)
        cols[f"t_{name} [s]"] = s.t - data.t0
        cols[f"{name} [{unit}]"] = s.values * k
        drew = True
    ax.set_ylabel("input\n[deg]", fontsize=8)
    if drew:
        ax.legend(fontsize=7, loc="best")
    else:
        ax.text(0.5, 0.5, "no input recorded", transform=ax.transAxes, ha="center", color="0.4")
    handles = None
    for ax, (f, label) in zip(axes[1:], rows, strict=True):
        pair = _pair(data, f"model_tcg.{f}", f"tifs.{f}", engaged=False)
        src = data.get(f"tifs.{f}") or data.get(f"model_tcg.{f}")
        k, unit = display_unit(f"tifs.{f}", src.unit if src else "")
        k *= _sign(f)
        if pair is None:
            ax.text(0.5, 0.5, "not recorded", transform=ax.transAxes, ha="center", color="r")
        else:
            t, m, x = pair
            dm, dx, rm, rx = _increments(data, t, m, x)
            # the model flies from engagement on (before it, the model computer only tracks the TIFS)
            on = np.ones(t.size, bool)
            if data.engaged is not None:
                on = (t >= data.engaged[0] + ENGAGE_SETTLE) & (t <= data.engaged[1])
            ax.plot(t - data.t0, np.where(on, dm * k, np.nan), "--", color="tab:blue", lw=1.3, label="model")
            ax.plot(t - data.t0, dx * k, "-", color="k", lw=0.9, label="TIFS")
            handles = ax.get_legend_handles_labels()
            cols.setdefault("t [s]", t - data.t0)
            if len(cols["t [s]"]) == len(t):
                cols[f"model_tcg.{f} increment [{unit}]"] = np.where(on, dm * k, np.nan)
                cols[f"tifs.{f} increment [{unit}]"] = dx * k
            ref = "at engage" if data.engaged is not None else "at start"
            up = " (+ up)" if _sign(f) < 0 else ""
            ax.set_title(
                f"{label}{up}   [{ref}: model {_value(rm * k, unit)}, TIFS {_value(rx * k, unit)}]",
                fontsize=9,
                loc="left",
            )
        ax.set_ylabel(f"[{unit}]", fontsize=8)
        ax.grid(True, lw=0.3)
    for ax in axes:
        _mark_events(ax, data)
    axes[0].grid(True, lw=0.3)
    axes[-1].set_xlabel("time from start of record [s]")
    title = "longitudinal" if axis == "longitudinal" else "lateral-directional"
    fig.suptitle(
        f"Model following, {title} (layout of Figs. 5.1–5.7): increments from engagement\n{data.label}\n"
        f"{data.condition['text']}",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    if handles:
        labels = ["model at the TIFS c.g. (dashed)", "TIFS (solid)"]
        fig.legend(handles[0], labels, loc="lower center", fontsize=8, ncol=2, frameon=False)
    name = f"{_slug(data.label)}_{axis}"
    return figs.save(fig, name, f"{data.label}: model following, {title}", cols, "time histories")


def _mark_events(ax, data: BagData) -> None:
    """Vertical lines at engagement (green) and at the first trip or dump (red), named on the top axes."""
    top = ax is ax.figure.axes[0]
    marks = []
    if data.engaged is not None:
        marks.append((data.engaged[0] - data.t0, "VSS engaged", "tab:green", "left", 2))
    d = data.disengage
    if d is not None:
        text = "end of run: disengaged" if d.get("end_of_run") else f"trip: {d['cause']} ({d['signal'] or d['cause']})"
        marks.append((d["t"] - data.t0, text, "tab:red", "right", -2))
    for t, text, color, ha, dx in marks:
        ax.axvline(t, color=color, lw=0.8, ls=":")
        if top:
            xy = (t, 1.0)
            ax.annotate(text, xy, xycoords=("data", "axes fraction"), xytext=(dx, 3), textcoords="offset points",
                        fontsize=7, color=color, ha=ha, va="bottom")  # fmt: skip


def psd_figure(figs: Figures, bags: list[BagData], spec) -> dict | None:
    numbers, title, kind, names = spec
    plt = figs.plt
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    cols: dict[str, np.ndarray] = {}
    drew = False
    unit_label = ""
    for data in bags:
        curves = (
            [(names[0], data.label)]
            if kind == "bags"
            else [(names[0], f"model — {data.label}"), (names[1], f"TIFS — {data.label}")]
        )
        for j, (name, label) in enumerate(curves):
            s, x = _engaged_record(data, name)
            if x.size < 64:
                continue
            k, unit = display_unit(name, s.unit)
            unit_label = unit
            sp = analysis.psd(x * k, data.fs)
            style = "--" if (kind == "model" and j == 0) else "-"
            ax.loglog(sp.f[1:], sp.pxx[1:], style, lw=1.1, label=label)
            cols[f"f_{label} [Hz]"] = sp.f
            cols[f"PSD {name} {label} [{unit}^2/Hz]"] = sp.pxx
            drew = True
    if not drew:
        plt.close(fig)
        return None
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"power spectral density [{unit_label}²/Hz]")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{title}\n(compare Fig. {numbers}; Welch, Hann, engaged part of the record)", fontsize=9)
    fig.tight_layout()
    return figs.save(fig, f"psd_{numbers.split(',')[0].replace('.', '_')}", f"Fig. {numbers}: {title}", cols, "spectra")


def exceedance_figure(figs: Figures, bags: list[BagData], rows: list[dict]) -> dict | None:
    plt = figs.plt
    names = sorted({r["signal"] for r in rows})
    if not names:
        return None
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.8), squeeze=False)
    cols: dict[str, np.ndarray] = {}
    for ax, name in zip(axes[0], names, strict=True):
        for r in [r for r in rows if r["signal"] == name]:
            lv = np.asarray(r["levels"])
            ax.semilogy(lv, np.maximum(np.asarray(r["counted_per_s"]), 1e-4), "o", label=f"counted — {r['bag']}")
            ax.semilogy(lv, np.asarray(r["rice_per_s"]), "-", label=f"Rice 2N — {r['bag']}")
            cols[f"{name} {r['bag']} level [{r['unit']}]"] = lv
            cols[f"{name} {r['bag']} counted [1/s]"] = np.asarray(r["counted_per_s"])
            cols[f"{name} {r['bag']} Rice [1/s]"] = np.asarray(r["rice_per_s"])
        ax.set_xlabel(f"|{name}| level [{_unit_of(rows, name)}]")
        ax.set_ylabel("exceedances per second [1/s]")
        ax.set_title(name, fontsize=9)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("Gust exceedances against Rice's equation (eq. 4.28, Section 4.4.4)", fontsize=10)
    fig.tight_layout()
    return figs.save(fig, "exceedances", "Gust exceedances against Rice", cols, "exceedances")


def _unit_of(rows: list[dict], name: str) -> str:
    return next((r["unit"] for r in rows if r["signal"] == name), "")


# -- tables --------------------------------------------------------------------------------------------


def _following_pairs(data: BagData):
    """``(field, label, t, model, tifs)`` of every model-following channel the bag has (engaged part), each as
    increments from its value at engagement: the model flies from its own trim, so model - TIFS in absolute
    values would be the difference of the two trims (10 deg of alpha at Section 5.3), not a following error."""
    for f, label in LONGITUDINAL + LATERAL:
        pair = _pair(data, f"model_tcg.{f}", f"tifs.{f}")
        if pair is not None:
            t, m, x = pair
            dm, dx, _, _ = _increments(data, t, m, x)
            yield (f, label, t, dm, dx)


def following_table(data: BagData) -> list[dict]:
    rows = []
    for f, label, _t, m, x in _following_pairs(data):
        try:
            st = analysis.following_error(m, x, data.fs)
        except ValueError:
            continue
        k, unit = display_unit(f"tifs.{f}", data.series[f"tifs.{f}"].unit)
        k *= _sign(f)  # n_z positive up, as on the time histories
        rows.append(
            {
                "channel": f,
                "label": label,
                "unit": unit,
                "rms": st.rms * abs(k),
                "peak": st.peak * k,
                "mean": st.mean * k,
                "model_rms": st.model_rms * abs(k),
                "relative_rms": st.relative_rms,
                "correlation": st.correlation,
                "delay_s": st.delay,
                "samples": st.n,
            }
        )
    return rows


def detect_inputs(data: BagData) -> list[dict]:
    """Automatic (else feel-system) inputs of the model controls: steps (held at least ``HOLD``) and
    pulses/doublets (reversed within ``HOLD`` and back to the start value), in time order."""
    events = []
    for axis in ("elevator", "throttle", "aileron", "rudder"):
        s = data.get(f"auto.{axis}") or data.get(f"model_ctl.{axis}")
        if s is None:
            continue
        v = np.nan_to_num(s.values)
        span = float(np.max(v) - np.min(v))
        if not span > 1e-6:
            continue
        idx = np.flatnonzero(np.abs(np.diff(v)) > 0.2 * span) + 1
        jumps: list[int] = []
        for i in idx:  # a ramped input is one jump
            if not jumps or s.t[i] - s.t[jumps[-1]] > 0.1:
                jumps.append(int(i))
        groups: list[list[int]] = []
        for j in jumps:
            if groups and s.t[j] - s.t[groups[-1][-1]] < HOLD:
                groups[-1].append(j)
            else:
                groups.append([j])
        for g in groups:
            before, after = v[max(g[0] - 1, 0)], v[min(g[-1] + 5, v.size - 1)]
            kind = "step" if len(g) == 1 else ("pulse/doublet" if abs(after - before) < 0.1 * span else "steps")
            events.append(
                {"axis": axis, "source": s.name, "kind": kind, "t_start": float(s.t[g[0]]), "t_end": float(s.t[g[-1]])}
            )
    events.sort(key=lambda e: e["t_start"])
    t_last = max((s.t[-1] for s in data.series.values() if len(s.t)), default=0.0)
    for i, ev in enumerate(events):  # the response runs free until the next input of the same axes
        group = AXIS_GROUP[ev["axis"]]
        later = [e["t_start"] for e in events[i + 1 :] if e["t_start"] > ev["t_end"] and AXIS_GROUP[e["axis"]] == group]
        ev["t_next"] = float(min([*later, t_last]))
    return events


def mode_table(data: BagData, events: list[dict]) -> list[dict]:
    rows = []
    smooth = max(7, int(0.3 * data.fs) | 1)  # Savitzky-Golay window for the slope: 0.3 s
    for ev in events:
        for f, method, kind in MODES[ev["axis"]]:
            if kind != ev["kind"]:
                continue
            row = {
                "input": f"{ev['axis']} {ev['kind']} at {ev['t_start'] - data.t0:.2f} s",
                "response": f,
                "method": "maximum slope" if method == "maximum_slope" else "logarithmic decrement",
            }
            if method == "maximum_slope":
                t0, t1 = ev["t_start"] - 0.5, ev["t_next"]
            else:
                t0, t1 = ev["t_end"] + 0.05, min(ev["t_next"], ev["t_end"] + 15.0)
            for who in ("model_tcg", "tifs"):
                s = data.get(f"{who}.{f}")
                if s is None:
                    row[who] = {"error": "no data"}
                    continue
                keep = (s.t >= t0) & (s.t < t1) & np.isfinite(s.values)
                try:
                    if method == "maximum_slope":
                        m = analysis.maximum_slope(s.t[keep], s.values[keep], step_time=ev["t_start"], smooth=smooth)
                    else:
                        m = analysis.log_decrement(s.t[keep], s.values[keep])
                    row[who] = {"omega_n": m.omega_n, "frequency_hz": m.frequency, "zeta": m.zeta}
                    scatter = m.detail.get("tail_scatter", 0.0)
                    if scatter > 0.05:
                        row[who]["note"] = f"noisy: end scatter {100 * scatter:.0f} % of the step"
                    elif method == "maximum_slope" and m.zeta < 0.3:
                        row[who]["note"] = "lightly damped: outside the maximum-slope method's range"
                except ValueError as exc:
                    row[who] = {"error": str(exc).split(": ", 1)[-1]}
            rows.append(row)
    return rows


def fit_table(data: BagData) -> list[dict]:
    rows = []
    for name, resp, regs, ctl in FITS:
        for who in ("model", "tifs"):
            y = data.get(f"{who}.{resp}")
            cols = [data.get(f"{who}.{r}") for r in regs] + [data.get(ctl[who])]
            if y is None or any(c is None for c in cols):
                continue
            x = {}
            for c, label in zip(cols, [*regs, "control"], strict=True):
                x[label] = np.interp(y.t, c.t, c.values)
            if data.engaged is not None:
                keep = (y.t >= data.engaged[0]) & (y.t <= data.engaged[1])
                x = {k: v[keep] for k, v in x.items()}
                yv = y.values[keep]
            else:
                yv = y.values
            try:
                fit = analysis.least_squares(x, yv)
            except ValueError as exc:
                rows.append({"equation": name, "who": who, "error": str(exc)})
                continue
            rows.append(
                {
                    "equation": name,
                    "who": who,
                    "response": resp,
                    "r_squared": fit.r_squared,
                    "residual_rms": fit.residual_rms,
                    "samples": fit.n,
                    "coefficients": {
                        k: {"value": float(c), "std_error": float(s)} for k, (c, s) in fit.as_dict().items()
                    },
                }
            )
    return rows


def harmonic_table(data: BagData) -> list[dict]:
    rows = []
    for f, label, t, m, x in _following_pairs(data):
        if np.std(m) == 0:
            continue
        # the model's dominant frequency, from a zero-padded periodogram of the whole span (fine resolution)
        freq, pxx = sps.periodogram(m, data.fs, window="hann", detrend="linear", nfft=8 * m.size)
        band = freq > max(0.05, 2.0 / max(t[-1] - t[0], 1e-9))
        if not band.any():
            continue
        f0 = float(freq[band][np.argmax(pxx[band])])
        try:
            gain, phase = analysis.harmonic_response(t, m, x, f0)
        except ValueError:
            continue
        rows.append({"channel": f, "label": label, "frequency_hz": f0, "gain": gain, "phase_deg": phase})
    return rows


def exceedance_rows(data: BagData) -> list[dict]:
    rows = []
    for name in EXCEEDANCE_SIGNALS:
        s, x = _engaged_record(data, name)
        if x.size < 256 or np.std(x) == 0:
            continue
        k, unit = display_unit(name, s.unit)
        ex = analysis.exceedances(x * k, data.fs)
        rows.append(
            {
                "bag": data.label,
                "signal": name,
                "unit": unit,
                "sigma": ex.sigma,
                "n0_per_s": ex.n0,
                "duration_s": ex.duration,
                "levels": ex.levels.tolist(),
                "counted": ex.counted.tolist(),
                "counted_per_s": ex.rate.tolist(),
                "rice_per_s": ex.rice.tolist(),
            }
        )
    return rows


# -- the report ----------------------------------------------------------------------------------------


def reduce(bags: list[str | Path], output: str | Path, progress: bool = True) -> Path:
    """Reduce one or more bags into ``output/`` (index.html, PNGs, data/*.csv, report.json)."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    datas, skipped = [], []
    for b in bags:  # a bag with nothing usable is left out, with the reason, if the others can be reduced
        try:
            datas.append(load_bag(b, progress))
        except bag.BagError as exc:
            skipped.append(str(exc))
            print(f"tifs reduce: {exc}", file=sys.stderr)
    if not datas:
        raise bag.BagError(skipped[0] if len(skipped) == 1 else "no bag can be reduced: " + " | ".join(skipped))
    labels = [d.label for d in datas]
    for i, d in enumerate(datas):  # labels must tell the bags apart
        if labels.count(d.label) > 1:
            d.label = f"{d.label} [{i + 1}]"
    figs = Figures(out)
    report: dict = {"generated": time.strftime("%Y-%m-%d %H:%M:%S"), "bags": [], "skipped": skipped}
    per_bag_figs: dict[str, list[dict]] = {}
    exceed: list[dict] = []
    for d in datas:
        events = detect_inputs(d)
        entry = {
            "label": d.label,
            "path": str(d.path),
            "scenario": d.scenario,
            "flight_condition": d.condition,
            "topics": d.topics,
            "problems": d.problems,
            "engaged_s": None if d.engaged is None else [d.engaged[0] - d.t0, d.engaged[1] - d.t0],
            "disengage": None if d.disengage is None else {**d.disengage, "t_s": d.disengage["t"] - d.t0},
            "frame_rate_hz": d.fs,
            "record_counts": _record_counts(d),
            "inputs": events,
            "following": following_table(d),
            "modes": mode_table(d, events),
            "fits": fit_table(d),
            "harmonics": harmonic_table(d),
        }
        rows = exceedance_rows(d)
        exceed += rows
        entry["exceedances"] = rows
        report["bags"].append(entry)
        per_bag_figs[d.label] = [time_history_figure(figs, d, "longitudinal"), time_history_figure(figs, d, "lateral")]
    report["spectra"] = [f for spec in PSD_FIGURES if (f := psd_figure(figs, datas, spec)) is not None]
    ex_fig = exceedance_figure(figs, datas, exceed)
    report["figures"] = figs.items
    (out / "report.json").write_text(json.dumps(report, indent=1, default=_json_default))
    (out / "index.html").write_text(_html(report, per_bag_figs, ex_fig))
    return out / "index.html"


def _record_counts(d: BagData) -> dict:
    raw = d.custom.get("tifs_record_counts")
    if not raw:
        return {}
    try:
        counts = json.loads(raw)
    except ValueError:
        return {}
    return {
        "received": sum(c.get("received", 0) for c in counts.values()),
        "written": sum(c.get("written", 0) for c in counts.values()),
        "dropped": sum(c.get("dropped", 0) for c in counts.values()),
    }


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in text).strip("_")[:60] or "bag"


_STILL = 1e-9  # model RMS [display unit] below which the model did not move: nothing to compare against


def _delay(row: dict) -> str:
    """The TIFS delay [ms], only where model and TIFS are alike enough for it to mean something."""
    if not (row["model_rms"] >= _STILL):
        return "<span class='note'>– (the model did not move)</span>"
    if not (row["correlation"] >= 0.5):
        return "<span class='note'>– (correlation &lt; 0.5)</span>"
    return _num(1000 * row["delay_s"], 3)


def _relative(row: dict, key: str, digits: int) -> str:
    """A ratio to the model's motion (RMS ratio, correlation): '–' where the model did not move."""
    return _num(row[key], digits) if row["model_rms"] >= _STILL else "–"


def _num(x, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return f"{x:.{digits}g}"


_CSS = """
body{font-family:system-ui,Arial,sans-serif;margin:24px;color:#111;max-width:1800px}
h1{font-size:22px;margin-bottom:4px} h2{font-size:18px;border-bottom:2px solid #333;margin-top:32px}
h3{font-size:15px;margin:16px 0 6px}
table{border-collapse:collapse;font-size:13px;margin:6px 0 14px}
td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}
th{background:#eee} td.l,th.l{text-align:left}
.row{display:flex;flex-wrap:wrap;gap:18px} .row figure{margin:0} figcaption{font-size:12px;color:#333}
img{border:1px solid #ccc;max-width:100%} .warn{color:#a00;font-weight:bold} .note{color:#555;font-size:13px}
"""


def _html(report: dict, per_bag_figs: dict[str, list[dict]], ex_fig: dict | None) -> str:
    e = html.escape
    h = [
        f"<!doctype html><html><head><meta charset='utf-8'><title>TIFS data reduction</title><style>{_CSS}</style>"
        "</head><body>",
        "<h1>TIFS VSS data reduction</h1>",
        f"<p class='note'>Generated {e(report['generated'])} by <code>tifs reduce</code>. Report AFFDL-TR-72-39: "
        "time histories as Figs. 5.1–5.7, spectra as Figs. 6.2–6.12, exceedances as Section 4.4.4. "
        "Model = model at the TIFS c.g. (dashed); TIFS = TIFS sensors (solid). Errors are model minus TIFS. "
        "Angles in deg, rates in deg/s, load factors in g. Data of every figure: data/*.csv; tables: "
        "report.json.</p>",
        "<h2>Flights</h2><table><tr><th class='l'>bag</th><th class='l'>scenario</th>"
        "<th class='l'>flight condition</th><th>engaged [s]</th><th class='l'>trip or dump</th>"
        "<th>frame rate [Hz]</th><th>messages</th><th>recorder drops</th><th class='l'>problems</th></tr>",
    ]
    for b in report["bags"]:
        rc = b["record_counts"]
        drops = "–" if not rc else (f"<span class='warn'>{rc['dropped']}</span>" if rc["dropped"] else "0")
        eng = "whole record" if b["engaged_s"] is None else f"{b['engaged_s'][0]:.1f} – {b['engaged_s'][1]:.1f}"
        probs = "; ".join(b["problems"]) or "none"
        trip = "none"
        if b["disengage"] and b["disengage"].get("end_of_run"):
            trip = f"none (disengaged at the end of the run, frame {b['disengage']['frame']})"
        elif b["disengage"]:
            d = b["disengage"]
            trip = (
                f"<span class='warn'>{d['t_s']:.2f} s, frame {d['frame']}: {e(d['cause'])}</span> — {e(d['message'])}"
            )
        h.append(
            f"<tr><td class='l'>{e(b['label'])}</td><td class='l'>{e(b['scenario'])}</td>"
            f"<td class='l'>{e(b['flight_condition']['text'])}</td><td>{eng}</td><td class='l'>{trip}</td>"
            f"<td>{b['frame_rate_hz']:.0f}</td>"
            f"<td>{sum(b['topics'].values())}</td><td>{drops}</td><td class='l'>{e(probs)}</td></tr>"
        )
    h.append("</table>")
    for why in report.get("skipped", []):
        h.append(f"<p class='warn'>not reduced: {e(why)}</p>")
    h.append("<h2>1. Model following: time histories (Figs. 5.1–5.7)</h2><div class='row'>")
    for items in per_bag_figs.values():
        for it in items:
            h.append(
                f"<figure><a href='{it['png']}'><img src='{it['png']}' width='560'></a>"
                f"<figcaption>{e(it['title'])} — <a href='{it['csv']}'>CSV</a></figcaption></figure>"
            )
    h.append("</div>")
    h.append("<h2>2. Following-error statistics (engaged part; error = model − TIFS)</h2>")
    for b in report["bags"]:
        h.append(
            f"<h3>{e(b['label'])}</h3><table><tr><th class='l'>channel</th><th>unit</th><th>RMS</th>"
            "<th>peak</th><th>mean</th><th>model RMS</th><th>RMS / model RMS</th><th>correlation</th>"
            "<th>TIFS delay [ms]</th></tr>"
        )
        for r in b["following"]:
            h.append(
                f"<tr><td class='l'>{e(r['label'])}</td><td>{e(r['unit'])}</td><td>{_num(r['rms'])}</td>"
                f"<td>{_num(r['peak'])}</td><td>{_num(r['mean'])}</td><td>{_num(r['model_rms'])}</td>"
                f"<td>{_relative(r, 'relative_rms', 2)}</td><td>{_relative(r, 'correlation', 4)}</td>"
                f"<td>{_delay(r)}</td></tr>"
            )
        h.append("</table>")
    h.append("<h2>3. Power spectral densities (Figs. 6.2–6.12)</h2><div class='row'>")
    for it in report["spectra"]:
        h.append(
            f"<figure><a href='{it['png']}'><img src='{it['png']}' width='520'></a>"
            f"<figcaption>{e(it['title'])} — <a href='{it['csv']}'>CSV</a></figcaption></figure>"
        )
    h.append("</div>")
    h.append(
        "<h2>4. Natural frequency and damping</h2><p class='note'>Maximum-slope method on step responses "
        "(heavily damped modes); logarithmic decrement on the free oscillation after a pulse or doublet "
        "(lightly damped modes). ω<sub>n</sub> in rad/s.</p>"
    )
    for b in report["bags"]:
        h.append(f"<h3>{e(b['label'])}</h3>")
        if not b["modes"]:
            h.append("<p class='note'>no automatic or pilot input detected in the record</p>")
            continue
        h.append(
            "<table><tr><th class='l'>input</th><th class='l'>response</th><th class='l'>method</th>"
            "<th>model ω<sub>n</sub></th><th>model ζ</th><th>TIFS ω<sub>n</sub></th><th>TIFS ζ</th></tr>"
        )
        for r in b["modes"]:
            cells = []
            for who in ("model_tcg", "tifs"):
                v = r[who]
                if "error" in v:
                    cells.append(f"<td colspan=2 class='l note'>{e(v['error'])}</td>")
                else:
                    note = f" <span class='warn'>({e(v['note'])})</span>" if "note" in v else ""
                    cells.append(f"<td>{_num(v['omega_n'])}</td><td>{_num(v['zeta'])}{note}</td>")
            h.append(
                f"<tr><td class='l'>{e(r['input'])}</td><td class='l'>{e(r['response'])}</td>"
                f"<td class='l'>{e(r['method'])}</td>{''.join(cells)}</tr>"
            )
        h.append("</table>")
    h.append("<h2>5. Least-squares fits and harmonic analysis</h2>")
    for b in report["bags"]:
        h.append(f"<h3>{e(b['label'])}: derivatives (SI per unit of each regressor; bias in the response's unit)</h3>")
        if not b["fits"]:
            h.append("<p class='note'>angular accelerations or controls not recorded: no fit</p>")
        for r in b["fits"]:
            if "error" in r:
                h.append(f"<p class='note'>{e(r['equation'])} ({e(r['who'])}): {e(r['error'])}</p>")
                continue
            coefs = ", ".join(
                f"{e(k)} = {_num(v['value'], 4)} ± {_num(v['std_error'], 2)}" for k, v in r["coefficients"].items()
            )
            h.append(
                f"<p>{e(r['equation'])} ({e(r['who'])}): {e(r['response'])} = … &nbsp; {coefs}; "
                f"R² = {_num(r['r_squared'], 4)}, {r['samples']} samples</p>"
            )
        if b["harmonics"]:
            h.append(
                "<table><tr><th class='l'>channel</th><th>frequency [Hz]</th><th>TIFS/model gain</th>"
                "<th>TIFS − model phase [deg]</th></tr>"
            )
            for r in b["harmonics"]:
                h.append(
                    f"<tr><td class='l'>{e(r['label'])}</td><td>{_num(r['frequency_hz'])}</td>"
                    f"<td>{_num(r['gain'])}</td><td>{_num(r['phase_deg'])}</td></tr>"
                )
            h.append("</table>")
    h.append("<h2>6. Gust exceedances (Section 4.4.4, Rice's equation 4.28)</h2>")
    if ex_fig:
        h.append(
            f"<figure><img src='{ex_fig['png']}' width='1100'><figcaption>{e(ex_fig['title'])} — "
            f"<a href='{ex_fig['csv']}'>CSV</a></figcaption></figure>"
        )
    h.append(
        "<table><tr><th class='l'>bag</th><th class='l'>signal</th><th>σ</th><th>N₀ [1/s]</th>"
        "<th class='l'>level: counted / Rice 2N [1/s]</th></tr>"
    )
    for b in report["bags"]:
        for r in b["exceedances"]:
            pairs = "; ".join(
                f"{lv:.3g} {e(r['unit'])}: {c:.3g} / {p:.3g}"
                for lv, c, p in zip(r["levels"], r["counted_per_s"], r["rice_per_s"], strict=True)
            )
            h.append(
                f"<tr><td class='l'>{e(r['bag'])}</td><td class='l'>{e(r['signal'])}</td>"
                f"<td>{_num(r['sigma'])} {e(r['unit'])}</td><td>{_num(r['n0_per_s'])}</td>"
                f"<td class='l'>{pairs}</td></tr>"
            )
    h.append("</table></body></html>")
    return "\n".join(h)


# -- CLI ----------------------------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("bags", nargs="+", help="bag directories (or .mcap files), compared side by side")
    p.add_argument("-o", "--out", dest="output", help="report directory (default <first bag>_report)")
    p.add_argument("--output", dest="output", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--quiet", action="store_true", help="no progress output")


def run(args) -> int:
    output = args.output or f"{Path(args.bags[0]).resolve().name}_report"
    t = time.monotonic()
    try:
        index = reduce(args.bags, output, progress=not args.quiet)
    except bag.BagError as exc:
        print(f"tifs reduce: {exc}", file=sys.stderr)
        return 2
    print(f"{index}  ({time.monotonic() - t:.1f} s)")
    return 0
