"""The tables of ``tifs reduce``: following-error statistics, the inputs found, natural frequency and damping,
least-squares derivatives, harmonic analysis and gust exceedances (report Sections V, VI, VIII, 4.4.4)."""

from __future__ import annotations

import functools

import numpy as np
from scipy import signal as sps

from ..core.blocks import safety_config
from ..core.blocks import servo as servo_mod
from ..core.data import analysis, reduction
from ..core.data import fdr as fdr_mod
from .data import (
    AXIS_GROUP,
    ENGAGE_SETTLE,
    ERRORS,
    EXCEEDANCE_SIGNALS,
    FITS,
    HOLD,
    LATERAL,
    LONGITUDINAL,
    MODES,
    SERVO_FLAGS,
    SURFACES,
    BagData,
    _engaged_record,
    _increments,
    _pair,
    _sign,
    scale,
)
from .quicklook import display_unit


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


PERIODOGRAM_POINTS = 1 << 17  # 0.0008 Hz at 100 frames/s


def following_table(data: BagData) -> list[dict]:
    """Error statistics per channel; ``model_still`` / ``tifs_still`` where that record is numerically zero
    (:func:`tifs_vss.core.data.reduction.numerically_zero` at the flight's scale of the quantity), so a ratio to
    it, a correlation or a delay would be a number without meaning."""
    rows = []
    for f, label, _t, m, x in _following_pairs(data):
        try:
            st = analysis.following_error(m, x, data.fs)
        except ValueError:
            continue
        k, unit = display_unit(f"tifs.{f}", data.series[f"tifs.{f}"].unit)
        k *= _sign(f)  # n_z positive up, as on the time histories
        s = scale(data, f"tifs.{f}")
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
                "model_still": reduction.numerically_zero(m, s),
                "tifs_still": reduction.numerically_zero(x, s),
                "error_still": reduction.numerically_zero(m - x, s) and not np.any(m - x),
                "zero_floor": reduction.roundoff_floor(s, st.n) * abs(k),
            }
        )
    return rows


def drift_table(data: BagData, limits: dict[str, float]) -> list[dict]:
    """Recorded following errors (err.*) against the configured limits over the engaged span: each one's peak
    as a fraction of its limit and, where its moving mean passes ``DRIFT_FRACTION`` of it, where the TIFS and
    the model drift apart (:func:`tifs_vss.core.data.reduction.drift`), with both responses there."""
    rows = []
    for e, f in ERRORS.items():
        s, limit = data.get(f"err.{e}"), limits.get(e)
        if s is None or limit is None:
            continue
        keep = np.isfinite(s.values)
        if data.engaged is not None:
            keep &= (s.t >= data.engaged[0] + ENGAGE_SETTLE) & (s.t <= data.engaged[1])
        if keep.sum() < 16:
            continue
        t, v = s.t[keep], s.values[keep]
        k, unit = display_unit(f"tifs.{f}", s.unit)
        row = {
            "error": e,
            "channel": f,
            "unit": unit,
            "limit": limit * k,
            "peak": float(np.max(np.abs(v))) * k,
            "fraction": float(np.max(np.abs(v))) / limit,
            "drift": None,
        }
        d = reduction.drift(e, t, v, limit, data.fs)
        if d is not None:
            row["drift"] = {
                "t_from_s": d.t_from - data.t0,
                "t_peak_s": d.t_peak - data.t0,
                "peak": d.peak * k,
                "fraction": d.fraction,
                "rising": d.rising,
                **_responses_at(data, f, d.t_peak),
            }
        rows.append(row)
    return rows


def _responses_at(data: BagData, f: str, t: float) -> dict:
    """Model and TIFS increments of channel ``f`` at time ``t`` [display unit] (the time-history values)."""
    pair = _pair(data, f"model_tcg.{f}", f"tifs.{f}")
    if pair is None:
        return {}
    tt, m, x = pair
    dm, dx, _, _ = _increments(data, tt, m, x)
    k, _ = display_unit(f"tifs.{f}", data.series[f"tifs.{f}"].unit)
    i = int(np.clip(np.searchsorted(tt, t), 0, tt.size - 1))
    return {"model": float(dm[i]) * k * _sign(f), "tifs": float(dx[i]) * k * _sign(f)}


@functools.cache
def _fdr_full_scales() -> dict[str, float]:
    return {c.name: c.full_scale for c in fdr_mod.load_config().channels}


def fdr_resolution(name: str) -> float:
    """One word of the report's flight data recorder for a signal [SI]: full scale / 1023 (Section VIII,
    "a 10-bit binary number plus a sign bit"; config/fdr.yaml full scales); 0 for a signal it does not record."""
    return _fdr_full_scales().get(name, 0.0) / fdr_mod.FULL_SCALE_WORD


def following_limits() -> dict[str, float]:
    """The following-error trip limits of config/safety.yaml [SI]."""
    return dict(safety_config.load_config().following_error.get("limits", {}))


def surface_table(data: BagData, servos: servo_mod.ServoConfig, axis: str) -> list[dict]:
    """Time each surface of a page spent at a limit while engaged: at a travel stop of config/servos.yaml
    (within one word of the flight data recorder, 1/1024 of the channel's full scale: closer than that the
    report's data system could not tell), rate-limited and held by its relief valve (recorded flags)."""
    rows = []
    for ch in SURFACES[axis]:
        pos = data.get(f"servo.{ch}.position")
        if pos is None:
            continue
        keep = np.ones(pos.t.size, bool)
        if data.engaged is not None:
            keep = (pos.t >= data.engaged[0]) & (pos.t <= data.engaged[1])
        lo, hi = servos.travel(ch)
        tol = fdr_resolution(f"servo.{ch}.position")
        x, dt = pos.values[keep], 1.0 / data.fs
        row = {
            "surface": ch,
            "engaged_s": float(keep.sum()) * dt,
            "travel_deg": [float(np.degrees(lo)), float(np.degrees(hi))],
            "at_travel_stop_s": reduction.time_at((x <= lo + tol) | (x >= hi - tol), dt),
        }
        for flag in SERVO_FLAGS:
            fl = data.get(f"servo.{ch}.{flag}")
            if fl is not None and fl.values.size == keep.size:  # the same servo-state messages
                row[f"{flag}_s"] = reduction.time_at(fl.values[keep] > 0.5, dt)
        rows.append(row)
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
            if all(reduction.numerically_zero(x[r], scale(data, f"{who}.{r}")) for r in regs):
                why = f"{', '.join(regs)} did not move (numerically zero)"
                rows.append({"equation": name, "who": who, "error": why})
                continue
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
        if reduction.numerically_zero(m, scale(data, f"tifs.{f}")):
            rows.append({"channel": f, "label": label, "still": "the model did not move (numerically zero)"})
            continue
        # the model's dominant frequency, from a zero-padded periodogram of the whole span (fine resolution);
        # padded to at most PERIODOGRAM_POINTS (an hour's record is fine enough as it is)
        nfft = max(m.size, min(8 * m.size, PERIODOGRAM_POINTS))
        freq, pxx = sps.periodogram(m, data.fs, window="hann", detrend="linear", nfft=nfft)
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
        if x.size < 256 or reduction.numerically_zero(x, scale(data, name) if name.startswith("tifs.") else 0.0):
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
