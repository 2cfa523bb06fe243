"""The figures of ``tifs reduce``: time histories in the layout of report Figures 5.1 to 5.7 with the surface
positions beside the responses, power spectra as Figures 6.2 to 6.12 with their confidence bands, and gust
exceedances against Rice (Section 4.4.4); each PNG with its data as CSV.

matplotlib is imported when the figures are drawn: its backend is chosen (Agg) before pyplot is imported.
"""

from __future__ import annotations

import csv
import functools
import warnings
from pathlib import Path

import numpy as np

from ..core.blocks import servo as servo_mod
from ..core.data import analysis, reduction
from .data import (
    ENGAGE_SETTLE,
    INPUTS,
    LATERAL,
    LONGITUDINAL,
    SURFACES,
    BagData,
    _engaged_record,
    _increments,
    _pair,
    _sign,
    _value,
    scale,
    slug,
)
from .quicklook import display_unit

# -- figures -------------------------------------------------------------------------------------------


class Figures:
    """Writes PNG figures and their CSV data into the report directory."""

    def __init__(self, out: Path):
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        # titles at a fixed height: placing them clear of the tick labels measured every label of every axes
        matplotlib.rcParams.update({"axes.titley": 1.0, "axes.titlepad": 4.0})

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
    """Columns of unequal length side by side, NaN as an empty cell, 6 significant digits (numpy, not per value)."""
    n = max((len(v) for v in columns.values()), default=0)
    cells = np.full((n, len(columns)), "", dtype=object)
    for j, v in enumerate(columns.values()):
        v = np.asarray(v, dtype=float)
        text = np.char.mod("%.6g", v).astype(object)
        text[~np.isfinite(v)] = ""
        cells[: v.size, j] = text
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(columns))
        w.writerows(cells.tolist())


MAX_POINTS = 4000  # per drawn trace: a page is about 1000 pixels wide; min and max of each bin keep the peaks


def thin(t: np.ndarray, *ys: np.ndarray) -> tuple[np.ndarray, ...]:
    """At most ``MAX_POINTS`` samples per trace: each bin's first time with its minimum and maximum, so a
    long record is drawn with its envelope (a peak or a saturation is never thinned away)."""
    n = t.size
    if n <= MAX_POINTS:
        return (t, *ys)
    per = int(np.ceil(n / (MAX_POINTS // 2)))
    m = n // per * per
    tb = t[:m].reshape(-1, per)
    out_t = np.repeat(tb[:, 0], 2)
    out = []
    for y in ys:
        yb = y[:m].reshape(-1, per)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a bin before engagement is all NaN: stays NaN
            lo, hi = np.nanmin(yb, axis=1), np.nanmax(yb, axis=1)
        out.append(np.column_stack([lo, hi]).ravel())
    return (out_t, *out)


def time_history_figure(figs: Figures, data: BagData, axis: str) -> dict:
    """Figures 5.x layout: input on top, then the five channels, model dashed against TIFS solid and the error
    (model − TIFS, red, its own scale on the right); beside them the page's surfaces against their travel."""
    rows = LONGITUDINAL if axis == "longitudinal" else LATERAL
    plt = figs.plt
    fig = plt.figure(figsize=(13.0, 10.5))
    grid = fig.add_gridspec(len(rows) + 1, 2, width_ratios=(2.2, 1.0))
    axes = [fig.add_subplot(grid[0, 0])]
    axes += [fig.add_subplot(grid[i, 0], sharex=axes[0]) for i in range(1, len(rows) + 1)]
    cols: dict[str, np.ndarray] = {}
    _draw_inputs(axes[0], data, axis, cols)
    handles = None
    for ax, (f, label) in zip(axes[1:], rows, strict=True):
        handles = _draw_response(ax, data, f, label, cols) or handles
    for ax in axes:
        _mark_events(ax, data)
    axes[0].grid(True, lw=0.3)
    axes[-1].set_xlabel("time from start of record [s]")
    _draw_surfaces(fig, grid, data, axis, axes[0], cols)
    title = "longitudinal" if axis == "longitudinal" else "lateral-directional"
    fig.suptitle(
        f"Model following, {title} (layout of Figs. 5.1–5.7): increments from engagement\n{data.label}\n"
        f"{data.condition['text']}",
        fontsize=10,
    )
    # fixed margins: matplotlib's tight layout measures every tick label and took two thirds of the drawing time
    fig.subplots_adjust(left=0.06, right=0.98, top=0.89, bottom=0.08, hspace=0.62, wspace=0.22)
    if handles:
        labels = ["model at the TIFS c.g. (dashed)", "TIFS (solid)", "error, model − TIFS (red, right scale)"]
        fig.legend(handles, labels, loc="lower center", fontsize=8, ncol=3, frameon=False)
    name = f"{slug(data.label)}_{axis}"
    return figs.save(fig, name, f"{data.label}: model following, {title}", cols, "time histories")


def _draw_inputs(ax, data: BagData, axis: str, cols: dict) -> None:
    drew = False
    for name in INPUTS[axis]:
        s = data.get(name)
        if s is None or not np.any(np.abs(s.values) > 0):
            continue
        k, unit = display_unit(name, s.unit)
        t, v = thin(s.t - data.t0, s.values * k)
        ax.plot(t, v, lw=1.0, label=name)
        cols[f"t_{name} [s]"], cols[f"{name} [{unit}]"] = t, v
        drew = True
    ax.set_ylabel("input\n[deg]", fontsize=8)
    if drew:
        ax.legend(fontsize=7, loc="best")
    else:
        ax.text(0.5, 0.5, "no input recorded", transform=ax.transAxes, ha="center", color="0.4")


def _draw_response(ax, data: BagData, f: str, label: str, cols: dict):
    """One channel: model and TIFS increments and the error on a twin axis; the legend handles."""
    pair = _pair(data, f"model_tcg.{f}", f"tifs.{f}", engaged=False)
    src = data.get(f"tifs.{f}") or data.get(f"model_tcg.{f}")
    k, unit = display_unit(f"tifs.{f}", src.unit if src else "")
    k *= _sign(f)
    ax.set_ylabel(f"[{unit}]", fontsize=8)
    ax.grid(True, lw=0.3)
    if pair is None:
        ax.text(0.5, 0.5, "not recorded", transform=ax.transAxes, ha="center", color="r")
        return None
    t, m, x = pair
    dm, dx, rm, rx = _increments(data, t, m, x)
    # the model flies from engagement on (before it, the model computer only tracks the TIFS)
    on = np.ones(t.size, bool)
    if data.engaged is not None:
        on = (t >= data.engaged[0] + ENGAGE_SETTLE) & (t <= data.engaged[1])
    tt, mm, xx, ee = thin(t - data.t0, np.where(on, dm * k, np.nan), dx * k, np.where(on, (dm - dx) * k, np.nan))
    h1 = ax.plot(tt, mm, "--", color="tab:blue", lw=1.3)[0]
    h2 = ax.plot(tt, xx, "-", color="k", lw=0.9)[0]
    err = ax.twinx()
    h3 = err.plot(tt, ee, "-", color="tab:red", lw=0.7, alpha=0.8)[0]
    err.tick_params(axis="y", labelsize=7, colors="tab:red")
    err.set_ylabel(f"error [{unit}]", fontsize=7, color="tab:red")
    cols.setdefault("t [s]", tt)
    if len(cols["t [s]"]) == len(tt):
        cols[f"model_tcg.{f} increment [{unit}]"] = mm
        cols[f"tifs.{f} increment [{unit}]"] = xx
        cols[f"error {f}, model - TIFS [{unit}]"] = ee
    ref = "at engage" if data.engaged is not None else "at start"
    up = " (+ up)" if _sign(f) < 0 else ""
    ax.set_title(
        f"{label}{up}   [{ref}: model {_value(rm * k, unit)}, TIFS {_value(rx * k, unit)}]", fontsize=9, loc="left"
    )
    return [h1, h2, h3]


def _draw_surfaces(fig, grid, data: BagData, axis: str, share, cols: dict) -> None:
    """The page's surfaces (Table 4.1): position and command against the travel stops of config/servos.yaml,
    with the spans where the servo was rate-limited or held by its relief valve shaded."""
    names = SURFACES[axis]
    rows = grid.nrows
    per = max(1, rows // len(names))
    servos = load_servos(data.servo_config)
    for i, ch in enumerate(names):
        ax = fig.add_subplot(grid[i * per : (i + 1) * per if i < len(names) - 1 else rows, 1], sharex=share)
        pos, cmd = data.get(f"servo.{ch}.position"), data.get(f"servo.{ch}.command")
        ax.set_title(f"{ch.replace('_', ' ')} (Table 4.1)", fontsize=9, loc="left")
        ax.grid(True, lw=0.3)
        if pos is None:
            ax.text(0.5, 0.5, "not recorded", transform=ax.transAxes, ha="center", color="0.4")
            continue
        k, unit = display_unit(f"servo.{ch}.position", pos.unit)
        t, p = thin(pos.t - data.t0, pos.values * k)
        ax.plot(t, p, "-", color="k", lw=0.9, label="position")
        cols[f"t_{ch} [s]"], cols[f"servo.{ch}.position [{unit}]"] = t, p
        if cmd is not None and cmd.values.size == pos.values.size:
            ax.plot(t, thin(pos.t, cmd.values * k)[1], ":", color="tab:blue", lw=0.9, label="command")
        lo, hi = servos.travel(ch)
        for stop in (lo, hi):
            ax.axhline(stop * k, color="tab:red", lw=0.8, ls="--")
        ax.text(0.99, 0.02, f"travel {lo * k:.3g} to {hi * k:.3g} {unit}", transform=ax.transAxes, fontsize=7,
                ha="right", va="bottom", color="tab:red")  # fmt: skip
        for flag, color in (("rate_saturated", "orange"), ("hinge_moment_saturated", "tab:purple")):
            fl = data.get(f"servo.{ch}.{flag}")
            if fl is not None and np.any(fl.values > 0.5):
                ax.fill_between(fl.t - data.t0, 0, 1, where=fl.values > 0.5, transform=ax.get_xaxis_transform(),
                                color=color, alpha=0.25, lw=0, label=flag.replace("_", " "))  # fmt: skip
        ax.set_ylabel(f"[{unit}]", fontsize=8)
        ax.legend(fontsize=6, loc="upper left")
        _mark_events(ax, data)


@functools.cache
def load_servos(path: str = "servos.yaml") -> servo_mod.ServoConfig:
    """The servo file of a flight (travel stops), read once."""
    return servo_mod.load_config(path)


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
    """One of Figures 6.2 to 6.12: each record's Welch PSD with its 90 % chi-square band (2K degrees of freedom
    for K averages, the count in the legend) and its band powers; a record that is numerically zero (the gust
    input in smooth air) is not drawn, and the item says why."""
    numbers, title, kind, names = spec
    plt = figs.plt
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    cols: dict[str, np.ndarray] = {}
    curves_out: list[dict] = []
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
            who = "model" if j == 0 and kind == "model" else "tifs"
            curve = {"bag": data.label, "signal": name, "label": label, "unit": unit, "who": who}
            curves_out.append(curve)
            if reduction.numerically_zero(x, scale(data, name)):
                curve["omitted"] = "numerically zero (rounding at the flight's scale): no spectrum"
                continue
            sp = analysis.psd(x * k, data.fs, nperseg=min(PSD_SEGMENT, _quarter(x.size)))
            lo, hi = reduction.psd_band(sp)
            style = "--" if (kind == "model" and j == 0) else "-"
            line = ax.loglog(sp.f[1:], sp.pxx[1:], style, lw=1.1, label=f"{label} (K = {sp.averages} averages)")[0]
            ax.fill_between(sp.f[1:], lo[1:], hi[1:], color=line.get_color(), alpha=0.18, lw=0)
            cols[f"f_{label} [Hz]"] = sp.f
            cols[f"PSD {name} {label} [{unit}^2/Hz]"] = sp.pxx
            cols[f"90 % low {name} {label} [{unit}^2/Hz]"] = lo
            cols[f"90 % high {name} {label} [{unit}^2/Hz]"] = hi
            curve.update(averages=sp.averages, bands=[vars(b) for b in _bands(sp)])
    if not any("averages" in c for c in curves_out):
        plt.close(fig)
        return {"title": f"Fig. {numbers}: {title}", "kind": kind, "curves": curves_out} if curves_out else None
    if any("n_z" in n for n in names):  # the band where people feel vertical vibration most
        lo, hi, _ = BANDS[-1]
        ax.axvspan(lo, hi, color="0.85", alpha=0.5, lw=0, label=f"{lo:g}–{hi:g} Hz (ISO 2631-1)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"power spectral density [{unit_label}²/Hz]")
    ax.minorticks_off()  # a log axis's minor ticks were a third of the drawing time
    ax.grid(True, which="major", lw=0.3)
    ax.legend(fontsize=7)
    omitted = "; ".join(f"{c['label']}: {c['omitted']}" for c in curves_out if "omitted" in c)
    ax.set_title(
        f"{title}\n(compare Fig. {numbers}; Welch, Hann, engaged part; shaded: 90 % confidence, χ² with 2K dof)"
        + (f"\nnot drawn — {omitted}" if omitted else ""),
        fontsize=8,
    )
    fig.subplots_adjust(left=0.12, right=0.97, top=0.83 if omitted else 0.87, bottom=0.11)
    name = f"psd_{numbers.split(',')[0].replace('.', '_')}"
    item = figs.save(fig, name, f"Fig. {numbers}: {title}", cols, "spectra")
    return {**item, "kind": kind, "curves": curves_out}


PSD_SEGMENT = 4096  # samples at most a Welch segment (0.024 Hz at 100/s): an hour's record then has about 175 averages


def _quarter(n: int) -> int:
    """:func:`tifs_vss.core.data.analysis.psd`'s default segment: the power of two below a quarter of the record."""
    return max(16, int(2 ** np.floor(np.log2(n / 4))))


BANDS = (  # [Hz]: the last is ISO 2631-1's band of greatest sensitivity to vertical whole-body vibration
    (0.1, 1.0, "0.1–1 Hz"),
    (1.0, 3.0, "1–3 Hz"),
    (3.0, 8.0, "3–8 Hz, where people feel vertical vibration most (ISO 2631-1)"),
)


def _bands(sp) -> list:
    return [b for lo, hi, _ in BANDS if (b := reduction.band_power(sp, lo, hi)) is not None]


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
        ax.minorticks_off()
        ax.grid(True, which="major", lw=0.3)
        ax.legend(fontsize=6)
    fig.suptitle("Gust exceedances against Rice's equation (eq. 4.28, Section 4.4.4)", fontsize=10)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.84, bottom=0.14, wspace=0.35)
    return figs.save(fig, "exceedances", "Gust exceedances against Rice", cols, "exceedances")


def _unit_of(rows: list[dict], name: str) -> str:
    return next((r["unit"] for r in rows if r["signal"] == name), "")
