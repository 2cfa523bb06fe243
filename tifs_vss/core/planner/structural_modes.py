"""Section 4.4.4, structural-mode simulation: deflection and rate for a sinusoidal Delta n (4.26), (4.27), the
largest Delta n against frequency, the servo response and Table 9.2's modes, from the plan's own trims (the
report's range "with delta_z,TRIM = 0" is reachable only from a 9 deg trim: docs/planner.md, Reconstructions)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy import optimize

from ..contract.units import DEG
from .inputs import PlanInputs
from .margins import _travel, available_range
from .operating_points import OperatingPoint
from .results import PlanSection


def _force_table(inputs: PlanInputs, op: OperatingPoint, surface: str) -> tuple[np.ndarray, np.ndarray]:
    """(deflection [rad], force coefficient) on the monotone branch of a force surface at ``op``: C_L(delta_z)
    of (3.12) over the DLF travel, C_Y(delta_y) of (3.22) between the SFS stall angles (other controls held)."""
    if surface == "direct_lift_flap":
        lo, hi = _travel(inputs, surface)
        d = np.linspace(lo, hi, 801)
        c = op.coefficients(inputs.tifs, direct_lift_flap=d)["C_L"]
    else:
        k = inputs.sfs_sideslip_factor * op.beta
        lo, hi = _travel(inputs, surface)
        d = np.linspace(max(lo, k - inputs.sfs_stall_limit), min(hi, k + inputs.sfs_stall_limit), 801)
        c = op.coefficients(inputs.tifs, side_force_surface=d)["C_Y"]
    return d, np.broadcast_to(np.asarray(c, dtype=float), d.shape)


def sinusoid_requirement(
    inputs: PlanInputs, op: OperatingPoint, surface: str, delta_coefficient: float, frequency: float
) -> dict[str, float]:
    """The deflection range and peak rate that produce a sinusoidal force-coefficient change of amplitude
    ``delta_coefficient`` at ``frequency`` [Hz] about ``op`` (4.26), (4.27): the deflection is the inverse of
    the (nonlinear) force curve, so "delta_z will not be sinusoidal" and its peak rate is taken numerically."""
    d, c = _force_table(inputs, op, surface)
    c0 = float(np.interp(op.controls[surface], d, c))
    wt = np.linspace(0.0, 2.0 * math.pi, 2001)
    target = c0 + delta_coefficient * np.sin(wt)
    inside = bool(target.min() >= c.min() and target.max() <= c.max())
    defl = np.interp(target, c, d)
    rate = np.gradient(defl, wt) * 2.0 * math.pi * frequency
    return {
        "lower": float(defl.min()),
        "upper": float(defl.max()),
        "peak_rate": float(np.max(np.abs(rate))),
        "reachable": inside,
        "trim": float(op.controls[surface]),
    }


def _rate_limited_coefficient(inputs, op, surface, rate, frequency, cap):
    """The largest sinusoidal coefficient amplitude (up to ``cap``) whose peak surface rate stays below ``rate``."""

    def excess(dc):
        return sinusoid_requirement(inputs, op, surface, dc, frequency)["peak_rate"] - rate

    if excess(cap) <= 0:
        return cap
    return float(optimize.brentq(excess, 1e-9, cap, xtol=1e-7))


def servo_response(inputs: PlanInputs, surface: str, frequency) -> tuple[np.ndarray, np.ndarray]:
    """|H| and phase [rad] of the servo omega_n^2/(s^2 + 2 zeta omega_n s + omega_n^2) (Table 4.1, servos.yaml)."""
    p = inputs.servos.hydraulic[surface]
    wn, z = float(p.omega_n), float(p.damping_ratio)
    s = 2j * math.pi * np.asarray(frequency, dtype=float)
    h = wn**2 / (s**2 + 2 * z * wn * s + wn**2)
    return np.abs(h), np.angle(h)


def structural(inputs: PlanInputs, ops: Sequence[OperatingPoint]) -> PlanSection:
    """Section 4.4.4: sinusoidal accelerations (gusts, structural modes) at the cockpit from the DLF and SFS:
    Delta n_yW = Delta C_Y / C_L,trim (4.26), Delta n_zW = -Delta C_L / C_L,trim (4.27); the deflections and
    rates needed, against Table 4.1's limits and servo bandwidth, and the Table 9.2 structural modes."""
    sec = PlanSection(
        "structural",
        "Gust and structural-mode simulation: deflection, rate, bandwidth",
        "Section 4.4.4, (4.26), (4.27), Tables 4.1 and 9.2",
    )
    st = inputs.settings
    dn = st.structural_acceleration
    surfaces = (("side_force_surface", "delta_y", "(4.26)"), ("direct_lift_flap", "delta_z", "(4.27)"))
    _sinusoid_requirements(inputs, sec, ops, surfaces)
    # capability against frequency, and the structural modes
    op = ops[-1]
    freqs = np.geomspace(st.frequency_min, st.frequency_max, 40)
    curves = {"frequency_hz": freqs.tolist()}
    for surface, sym, _ in surfaces:
        p = inputs.servos.hydraulic[surface]
        d, c = _force_table(inputs, op, surface)
        c0 = float(np.interp(op.controls[surface], d, c))
        (lo, _), (hi, _) = available_range(inputs, surface, qbar=op.qbar, alpha=op.alpha, beta=op.beta)
        c_lo, c_hi = np.interp([lo, hi], d, c)
        cap = float(min(c_hi - c0, c0 - c_lo))
        curves[f"{sym}_deflection"] = cap / op.lift_coefficient
        for rate_name in ("rate_design_load", "rate_no_load"):
            rate = float(getattr(p, rate_name))
            curves[f"{sym}_{rate_name}"] = [
                _rate_limited_coefficient(inputs, op, surface, rate, float(f), cap) / op.lift_coefficient for f in freqs
            ]
        mag, ph = servo_response(inputs, surface, freqs)
        curves[f"{sym}_servo_gain"] = mag.tolist()
        curves[f"{sym}_servo_phase_deg"] = (ph / DEG).tolist()
        sec.add(
            f"{sym}_bandwidth",
            f"{surface} frequency of 90 deg phase lag (Table 4.1)",
            float(p.phase_90_frequency),
            "Hz",
        )
        sec.add(
            f"{sym}_max_acceleration_deflection",
            f"largest Delta n from {sym} deflection ({op.label})",
            cap / op.lift_coefficient,
            "g",
        )
        f_rate = _crossover(freqs, curves[f"{sym}_rate_design_load"], dn)
        sec.add(f"{sym}_rate_limited_above", f"{dn:g} g becomes rate limited (design load) above", f_rate, "Hz")
    sec.data["capability"] = curves
    _modes_table(inputs, sec, op, curves)
    sec.notes.append(
        "Above the servo's 90-degree frequency (Table 4.1) the surface lags and attenuates; the Table 9.2 modes "
        "(3.35 to 6.6 Hz) lie at or beyond the DLF's 4.1 Hz and the elevator's 2 Hz, where 'both the capacity to "
        "produce control motion and the ability to analyze the cockpit motion on a rigid-body basis deteriorate'."
    )
    return sec


def _sinusoid_requirements(
    inputs: PlanInputs, sec: PlanSection, ops: Sequence[OperatingPoint], surfaces: Sequence[tuple[str, str, str]]
) -> None:
    """The deflections and rates of :func:`structural` for the sinusoidal Delta n at each operating point."""
    st = inputs.settings
    f0, dn = st.structural_frequency, st.structural_acceleration
    for op, tag in zip(ops, ("", "_trim"), strict=False):
        cl = op.lift_coefficient
        dc = dn * cl
        sec.add(f"lift_coefficient{tag}", f"C_L,trim ({op.label})", cl)
        sec.add(f"delta_coefficient{tag}", f"Delta C for {dn:g} g ({op.label})", dc, equation="(4.26), (4.27)")
        for surface, sym, eq in surfaces:
            r = sinusoid_requirement(inputs, op, surface, dc, f0)
            sec.add(f"{sym}_lower{tag}", f"{sym} lowest for +-{dn:g} g ({op.label})", r["lower"], "deg", equation=eq)
            sec.add(f"{sym}_upper{tag}", f"{sym} highest for +-{dn:g} g ({op.label})", r["upper"], "deg", equation=eq)
            sec.add(f"{sym}_rate{tag}", f"peak {sym} rate at {f0:g} Hz ({op.label})", r["peak_rate"], "deg/s")
            p = inputs.servos.hydraulic[surface]
            sec.add(
                f"{sym}_rate_margin{tag}",
                f"{sym} rate / design-load rate limit ({op.label})",
                r["peak_rate"] / float(p.rate_design_load),
            )
    if st.figure_alpha is not None and ops:
        op = ops[0]
        fop = OperatingPoint(
            f"alpha = {st.figure_alpha / DEG:g} deg",
            st.figure_alpha,
            op.tas,
            op.altitude,
            op.controls,
            op.beta,
            op.lift_coefficient,
        )
        r = sinusoid_requirement(inputs, fop, "side_force_surface", dn * op.lift_coefficient, f0)
        sec.add(
            "delta_y_upper_figure_alpha", f"delta_y highest for +-{dn:g} g at the Figure 3.3 alpha", r["upper"], "deg"
        )
        sec.add(
            "delta_y_rate_figure_alpha", f"peak delta_y rate at {f0:g} Hz, Figure 3.3 alpha", r["peak_rate"], "deg/s"
        )


def _modes_table(inputs: PlanInputs, sec: PlanSection, op: OperatingPoint, curves: Mapping[str, Any]) -> None:
    """The Table 9.2 modes of :func:`structural` against the rate-limited capability ``curves`` at ``op``."""
    st = inputs.settings
    rows = []
    for mode in st.modes:
        surface, sym = ("direct_lift_flap", "delta_z") if mode.symmetric else ("side_force_surface", "delta_y")
        p = inputs.servos.hydraulic[surface]
        d, c = _force_table(inputs, op, surface)
        c0 = float(np.interp(op.controls[surface], d, c))
        cap = curves[f"{sym}_deflection"] * op.lift_coefficient
        dcmax = _rate_limited_coefficient(inputs, op, surface, float(p.rate_design_load), mode.frequency, cap)
        mag, ph = servo_response(inputs, surface, mode.frequency)
        rows.append(
            [
                mode.name,
                mode.frequency,
                mode.damping_ratio,
                surface,
                dcmax / op.lift_coefficient,
                float(mag),
                float(ph) / DEG,
            ]
        )
        del c0
    sec.tables["modes"] = {
        "caption": f"Table 9.2 structural modes against the TIFS's ability to reproduce motion there ({op.label})",
        "columns": [
            "mode",
            "f [Hz]",
            "zeta",
            "surface",
            "largest Delta n [g] (design-load rate)",
            "servo |H|",
            "servo phase [deg]",
        ],
        "rows": rows,
    }


def _crossover(freqs: np.ndarray, values: Sequence[float], level: float) -> float:
    """The first frequency where ``values`` (decreasing) fall below ``level`` (log interpolation); NaN if never."""
    v = np.asarray(values, dtype=float)
    below = np.nonzero(v < level)[0]
    if len(below) == 0:
        return math.nan
    i = int(below[0])
    if i == 0:
        return float(freqs[0])
    x0, x1 = math.log(freqs[i - 1]), math.log(freqs[i])
    y0, y1 = v[i - 1], v[i]
    return float(math.exp(x0 + (level - y0) * (x1 - x0) / (y1 - y0)))
