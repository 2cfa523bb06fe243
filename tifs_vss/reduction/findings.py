"""The findings of ``tifs reduce`` in words, for the top of the report: where the TIFS and the model drift apart
(recorded errors against the limits of config/safety.yaml), surfaces held at a limit (saturation, not gain),
channels that did not move, and band powers of the spectra compared (report Figures 6.2 to 6.12)."""

from __future__ import annotations

from ..core.data import reduction
from .figures import BANDS

LABELS = {
    "q": "q",
    "theta": "θ",
    "alpha": "α",
    "n_z_pilot": "n_z,p",
    "p": "p",
    "phi": "φ",
    "beta": "β",
    "r": "r",
    "n_y_pilot": "n_y,p",
}


def findings(report: dict) -> list[dict]:
    """``[{"level": "warn" | "note", "text": ...}]``: per flight, then across the spectra."""
    out: list[dict] = []
    for b in report["bags"]:
        who = b["label"] if len(report["bags"]) > 1 else "this flight"
        d = b["disengage"]
        if d and not d.get("end_of_run"):
            out.append(_warn(f"{who}: tripped at {d['t_s']:.2f} s (frame {d['frame']}, {d['cause']}): {d['message']}"))
        out += _drifts(who, b["drift"])
        out += _surfaces(who, b["surfaces"])
        out += _still(who, b["following"])
    for sp in report["spectra"]:
        out += _spectrum(sp)
    return out


def _warn(text: str) -> dict:
    return {"level": "warn", "text": text}


def _note(text: str) -> dict:
    return {"level": "note", "text": text}


def _drifts(who: str, rows: list[dict]) -> list[dict]:
    out = []
    for r in rows:
        d = r["drift"]
        if d is None:
            continue
        name = LABELS.get(r["channel"], r["channel"])
        there = ""
        if "tifs" in d:
            there = f"; there TIFS Δ{name} {d['tifs']:.3g} {r['unit']} against the model's {d['model']:.3g} {r['unit']}"
        grow = "; still growing at the end of the record" if d["rising"] else ""
        out.append(
            _warn(
                f"{who}: {name}: the TIFS and the model drift apart from {d['t_from_s']:.1f} s: the recorded error "
                f"{r['error']} reaches {d['peak']:.3g} {r['unit']} at {d['t_peak_s']:.1f} s, "
                f"{100 * d['fraction']:.0f} % of its {r['limit']:.3g} {r['unit']} trip limit (config/safety.yaml)"
                f"{there}{grow}"
            )
        )
    if rows and not out:
        top = max(rows, key=lambda r: r["fraction"])
        out.append(
            _note(
                f"{who}: the 1-s mean of every recorded following error stays below "
                f"{100 * reduction.DRIFT_FRACTION:.0f} % of its trip limit (largest peak: {top['error']} "
                f"{100 * top['fraction']:.0f} % of {top['limit']:.3g} {top['unit']})"
            )
        )
    return out


def _surfaces(who: str, rows: list[dict]) -> list[dict]:
    held = []
    for r in rows:
        parts = [
            (r.get("at_travel_stop_s", 0.0), "at a travel stop"),
            (r.get("rate_saturated_s", 0.0), "rate-limited"),
            (r.get("hinge_moment_saturated_s", 0.0), "held by its relief valve"),
        ]
        said = [
            f"{what} {t:.2f} s ({100 * t / max(r['engaged_s'], 1e-9):.0f} % of engaged)" for t, what in parts if t > 0
        ]
        if said:
            held.append(f"{r['surface'].replace('_', ' ')} " + ", ".join(said))
    if held:
        return [_warn(f"{who}: surfaces at a limit: {'; '.join(held)}: errors there are saturation, not gain")]
    if rows:
        return [_note(f"{who}: no surface reached a travel stop, its rate limit or its relief valve while engaged")]
    return []


def _still(who: str, rows: list[dict]) -> list[dict]:
    still = [r["channel"] for r in rows if r["model_still"]]
    out = []
    if still:
        out.append(
            _note(
                f"{who}: the model did not move in {', '.join(LABELS.get(c, c) for c in still)} (numerically zero): "
                "no ratio, correlation or delay is given there; the TIFS's motion in them is its own"
            )
        )
    lost = [r["channel"] for r in rows if not r["model_still"] and r["delay_s"] != r["delay_s"]]
    if lost:
        out.append(_note(f"{who}: no delay found in {', '.join(lost)}: the correlation peaks at the ±1 s search limit"))
    return out


def _spectrum(sp: dict) -> list[dict]:
    """Omitted records, and band powers of each flight against the first where the 90 % interval of their ratio
    excludes 1 (alleviation on against off); higher n_z power where people feel it most is a warning."""
    out = [_note(f"{sp['title']}: {c['label']}: {c['omitted']}") for c in sp["curves"] if "omitted" in c]
    drawn = [c for c in sp["curves"] if "bands" in c]
    if sp.get("kind") != "bags" or len(drawn) < 2:
        return out
    ref = drawn[0]
    for c in drawn[1:]:
        said, loud = [], False
        for ba, bb in zip(c["bands"], ref["bands"], strict=False):
            r = reduction.band_ratio(reduction.BandPower(**ba), reduction.BandPower(**bb))
            if not (r.higher or r.lower):
                continue
            name = next(n for lo, _, n in BANDS if lo == ba["f_lo"])
            said.append(
                f"{name}: {r.ratio:.2g} x, {'higher' if r.higher else 'lower'} (90 %: {r.low:.2g} to {r.high:.2g})"
            )
            loud |= r.higher and ba["f_lo"] == BANDS[-1][0] and "n_z" in c["signal"]
        head = f"{sp['title']}: {c['label']} against {ref['label']}: "
        if said:
            out.append((_warn if loud else _note)(head + "power " + "; ".join(said)))
        else:
            out.append(_note(head + "no band's power told apart at 90 % confidence"))
    return out
