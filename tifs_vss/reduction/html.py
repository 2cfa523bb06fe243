"""The HTML page of ``tifs reduce``: findings in words first, then the flights, the time histories, the
following-error statistics, spectra, modes, fits and exceedances; a figure that means nothing is a dash with
its reason, never a number."""

from __future__ import annotations

import html
import math

e = html.escape


def _dash(why: str) -> str:
    return f"<span class='note'>– ({e(why)})</span>"


def _delay(row: dict) -> str:
    """The TIFS delay [ms], only where model and TIFS are alike enough for it to mean something."""
    if row["model_still"]:
        return _dash("the model did not move")
    if row["tifs_still"]:
        return _dash("the TIFS did not move")
    if not math.isfinite(row["delay_s"]):
        return _dash("no correlation peak within ±1 s, the search limit")
    if not (row["correlation"] >= 0.5):
        return _dash("correlation < 0.5")
    return _num(1000 * row["delay_s"], 3)


def _relative(row: dict, key: str, digits: int) -> str:
    """A ratio to the model's motion (RMS ratio, correlation): '–' where either record did not move."""
    if row["model_still"]:
        return _dash("the model did not move")
    if row["tifs_still"] and key == "correlation":
        return _dash("the TIFS did not move")
    return _num(row[key], digits)


def _error(row: dict, key: str) -> str:
    """An error statistic; exactly zero where model and TIFS are the same numbers."""
    return "0" if row["error_still"] else _num(row[key])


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


def page(report: dict, per_bag_figs: dict[str, list[dict]], ex_fig: dict | None) -> str:
    """The whole report page."""
    h = [
        f"<!doctype html><html><head><meta charset='utf-8'><title>TIFS data reduction</title><style>{_CSS}</style>"
        "</head><body>",
        "<h1>TIFS VSS data reduction</h1>",
        f"<p class='note'>Generated {e(report['generated'])} by <code>tifs reduce</code>. Report AFFDL-TR-72-39: "
        "time histories as Figs. 5.1–5.7, spectra as Figs. 6.2–6.12, exceedances as Section 4.4.4. "
        "Model = model at the TIFS c.g. (dashed); TIFS = TIFS sensors (solid). Errors are model minus TIFS. "
        "Angles in deg, rates in deg/s, load factors in g. Data of every figure: data/*.csv; tables: "
        "report.json. A dash (–) stands where a figure would mean nothing, with the reason.</p>",
    ]
    h += _findings(report)
    h += _flights(report)
    h.append("<h2>1. Model following: time histories (Figs. 5.1–5.7)</h2><div class='row'>")
    for items in per_bag_figs.values():
        for it in items:
            h.append(
                f"<figure><a href='{it['png']}'><img src='{it['png']}' width='900'></a>"
                f"<figcaption>{e(it['title'])} — <a href='{it['csv']}'>CSV</a></figcaption></figure>"
            )
    h.append("</div>")
    h += _following(report)
    h += _limits(report)
    h += _spectra(report)
    h += _modes(report)
    h += _fits(report)
    h += _exceedances(report, ex_fig)
    h.append("</body></html>")
    return "\n".join(h)


def _findings(report: dict) -> list[str]:
    h = ["<h2>Findings</h2><ul>"]
    for f in report["findings"]:
        cls = "warn" if f["level"] == "warn" else "note"
        h.append(f"<li class='{cls}'>{e(f['text'])}</li>")
    if not report["findings"]:
        h.append("<li class='note'>nothing to report</li>")
    return [*h, "</ul>"]


def _flights(report: dict) -> list[str]:
    h = [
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
    return h


def _following(report: dict) -> list[str]:
    h = [
        "<h2>2. Following-error statistics (engaged part; error = model − TIFS)</h2><p class='note'>A record is "
        "numerically zero when its motion is below n·ε·S: the rounding n frames of double-precision arithmetic "
        "can accumulate at S, the largest magnitude of that quantity in the flight (trim attitudes for angles).</p>"
    ]
    for b in report["bags"]:
        h.append(
            f"<h3>{e(b['label'])}</h3><table><tr><th class='l'>channel</th><th>unit</th><th>RMS</th>"
            "<th>peak</th><th>mean</th><th>model RMS</th><th>RMS / model RMS</th><th>correlation</th>"
            "<th>TIFS delay [ms]</th></tr>"
        )
        for r in b["following"]:
            model_rms = _dash("numerically zero") if r["model_still"] else _num(r["model_rms"])
            h.append(
                f"<tr><td class='l'>{e(r['label'])}</td><td>{e(r['unit'])}</td><td>{_error(r, 'rms')}</td>"
                f"<td>{_error(r, 'peak')}</td><td>{_error(r, 'mean')}</td><td>{model_rms}</td>"
                f"<td>{_relative(r, 'relative_rms', 2)}</td><td>{_relative(r, 'correlation', 4)}</td>"
                f"<td>{_delay(r)}</td></tr>"
            )
        h.append("</table>")
    return h


def _limits(report: dict) -> list[str]:
    """Recorded errors against their trip limits, and the surfaces' time at a limit."""
    h = ["<h2>2a. Recorded following errors against their limits; surfaces at a limit</h2>"]
    for b in report["bags"]:
        h.append(f"<h3>{e(b['label'])}</h3>")
        if b["drift"]:
            h.append(
                "<table><tr><th class='l'>error</th><th>peak |e|</th><th>trip limit</th><th>peak / limit</th>"
                "<th class='l'>drift (moving mean of 1 s beyond a tenth of the limit)</th></tr>"
            )
            for r in b["drift"]:
                d = r["drift"]
                text = _dash("none") if d is None else e(f"from {d['t_from_s']:.1f} s, {d['peak']:.3g} {r['unit']} "
                                                         f"at {d['t_peak_s']:.1f} s")  # fmt: skip
                h.append(
                    f"<tr><td class='l'>{e(r['error'])}</td><td>{_num(r['peak'])} {e(r['unit'])}</td>"
                    f"<td>{_num(r['limit'])} {e(r['unit'])}</td><td>{100 * r['fraction']:.0f} %</td>"
                    f"<td class='l'>{text}</td></tr>"
                )
            h.append("</table>")
        else:
            h.append("<p class='note'>no following errors recorded (/vss/following_errors)</p>")
        if b["surfaces"]:
            h.append(
                "<table><tr><th class='l'>surface</th><th>travel [deg]</th><th>at a travel stop [s]</th>"
                "<th>rate-limited [s]</th><th>relief valve [s]</th><th>engaged [s]</th></tr>"
            )
            for r in b["surfaces"]:
                lo, hi = r["travel_deg"]
                h.append(
                    f"<tr><td class='l'>{e(r['surface'])}</td><td>{lo:.3g} to {hi:.3g}</td>"
                    f"<td>{r['at_travel_stop_s']:.2f}</td><td>{_num(r.get('rate_saturated_s'))}</td>"
                    f"<td>{_num(r.get('hinge_moment_saturated_s'))}</td><td>{r['engaged_s']:.1f}</td></tr>"
                )
            h.append("</table>")
    return h


def _spectra(report: dict) -> list[str]:
    h = [
        "<h2>3. Power spectral densities (Figs. 6.2–6.12)</h2><p class='note'>Welch, Hann, 50 % overlap; the "
        "shaded band is the 90 % confidence interval, χ² with 2K degrees of freedom for K averages.</p>"
        "<div class='row'>"
    ]
    rows = []
    for it in report["spectra"]:
        if "png" in it:
            h.append(
                f"<figure><a href='{it['png']}'><img src='{it['png']}' width='520'></a>"
                f"<figcaption>{e(it['title'])} — <a href='{it['csv']}'>CSV</a></figcaption></figure>"
            )
        for c in it["curves"]:
            what = _dash(c["omitted"]) if "omitted" in c else f"{c['averages']}"
            bands = "; ".join(f"{b['f_lo']:g}–{b['f_hi']:g} Hz: {b['power']:.3g}" for b in c.get("bands", [])) or "–"
            rows.append(
                f"<tr><td class='l'>{e(it['title'])}</td><td class='l'>{e(c['label'])}</td><td>{what}</td>"
                f"<td class='l'>{e(bands)} {e(c['unit'])}²</td></tr>"
            )
    h.append("</div>")
    h.append(
        "<table><tr><th class='l'>figure</th><th class='l'>record</th><th>averages K</th>"
        "<th class='l'>band power</th></tr>"
    )
    return [*h, *rows, "</table>"]


def _modes(report: dict) -> list[str]:
    h = [
        "<h2>4. Natural frequency and damping</h2><p class='note'>Maximum-slope method on step responses "
        "(heavily damped modes); logarithmic decrement on the free oscillation after a pulse or doublet "
        "(lightly damped modes). ω<sub>n</sub> in rad/s.</p>"
    ]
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
                    cells.append(f"<td colspan=2 class='l note'>– ({e(v['error'])})</td>")
                else:
                    note = f" <span class='warn'>({e(v['note'])})</span>" if "note" in v else ""
                    cells.append(f"<td>{_num(v['omega_n'])}</td><td>{_num(v['zeta'])}{note}</td>")
            h.append(
                f"<tr><td class='l'>{e(r['input'])}</td><td class='l'>{e(r['response'])}</td>"
                f"<td class='l'>{e(r['method'])}</td>{''.join(cells)}</tr>"
            )
        h.append("</table>")
    return h


def _fits(report: dict) -> list[str]:
    h = ["<h2>5. Least-squares fits and harmonic analysis</h2>"]
    for b in report["bags"]:
        h.append(f"<h3>{e(b['label'])}: derivatives (SI per unit of each regressor; bias in the response's unit)</h3>")
        if not b["fits"]:
            h.append("<p class='note'>angular accelerations or controls not recorded: no fit</p>")
        for r in b["fits"]:
            if "error" in r:
                h.append(f"<p class='note'>{e(r['equation'])} ({e(r['who'])}): – ({e(r['error'])})</p>")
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
                if "still" in r:
                    h.append(f"<tr><td class='l'>{e(r['label'])}</td><td colspan=3>{_dash(r['still'])}</td></tr>")
                    continue
                h.append(
                    f"<tr><td class='l'>{e(r['label'])}</td><td>{_num(r['frequency_hz'])}</td>"
                    f"<td>{_num(r['gain'])}</td><td>{_num(r['phase_deg'])}</td></tr>"
                )
            h.append("</table>")
    return h


def _exceedances(report: dict, ex_fig: dict | None) -> list[str]:
    h = ["<h2>6. Gust exceedances (Section 4.4.4, Rice's equation 4.28)</h2>"]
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
    h.append("</table>")
    return h
