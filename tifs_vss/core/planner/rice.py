"""Section 4.4.4, gust simulation: Rice's equation (4.28)-(4.37) for the control-rate exceedances of the DLF and
SFS in Dryden turbulence, and the Memo 130 reference case. scipy.stats is imported late, by the one integral that
needs it, to keep it out of the planner's start-up."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..blocks import model_following
from ..contract.units import DEG, FT
from ..physics import atmosphere, turbulence_model
from .aero import coefficients, pitch_trim
from .inputs import PlanInputs
from .operating_points import OperatingPoint
from .results import PlanSection


@dataclass(frozen=True)
class RiceCase:
    """One control-rate-in-turbulence case: delta-dot/gust = num/den (4.34 or 4.37), the gust component and the
    turbulence, and the statistics by quadrature of the spectra and by the Lyapunov equation."""

    name: str
    surface: str
    component: str  # "w" or "v"
    num: np.ndarray
    den: np.ndarray
    spec: turbulence_model.TurbulenceSpec
    airspeed: float  # true [m/s]
    quadrature: turbulence_model.RiceStatistics
    lyapunov: turbulence_model.RiceStatistics

    def rate_psd(self, omega) -> np.ndarray:
        """(4.31): Phi_delta-dot = |delta-dot/gust|^2 Phi_gust, two-sided [rad^2/s^2 per rad/s]."""
        s = 1j * np.asarray(omega, dtype=float)
        return np.abs(np.polyval(self.num, s) / np.polyval(self.den, s)) ** 2 * turbulence_model.psd(
            self.component, omega, self.spec, self.airspeed
        )


def rice_case(name: str, surface: str, component: str, num, den, spec, airspeed: float) -> RiceCase:
    """Evaluate (4.29), (4.30) by integrating the spectrum (4.31) numerically, and check it against the exact
    Lyapunov solution of :mod:`..turbulence` (the "Appendix E of Reference 17" tables)."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    lyap = turbulence_model.gust_response_statistics(num, den, spec, airspeed, component)
    L = float(getattr(spec, f"L_{component}"))
    scale = airspeed / L
    case = RiceCase(name, surface, component, num, den, spec, airspeed, lyap, lyap)
    var = turbulence_model.spectral_moment(case.rate_psd, 0, scale=scale)
    m2 = turbulence_model.spectral_moment(case.rate_psd, 2, scale=scale)
    quad = turbulence_model.RiceStatistics(math.sqrt(var), math.sqrt(m2))
    return RiceCase(name, surface, component, num, den, spec, airspeed, quad, lyap)


def rice_cases(inputs: PlanInputs, op: OperatingPoint) -> list[RiceCase]:
    """The gust-simulation cases of the plan, velocity matched (4.36), (4.37): the DLF against w_g and (the same
    form, lateral) the SFS against v_g, with the emulated servos of config/servos.yaml, and the TIFS Memo 130
    gust-alleviation reference case of the report (4.32)-(4.35)."""
    st = inputs.settings
    m, t = inputs.model, inputs.tifs
    ratio = inputs.wing_loading_ratio()
    h = 1e-5
    mo = inputs.model
    _, dem = pitch_trim(mo, op.alpha, tas=op.tas, altitude=op.altitude)

    def model_coeff(**kw):
        return coefficients(m, {"elevator": dem}, tas=op.tas, altitude=op.altitude, **kw)

    cla_m = (model_coeff(alpha=op.alpha + h)["C_L"] - model_coeff(alpha=op.alpha - h)["C_L"]) / (2 * h)
    cyb_m = (model_coeff(alpha=op.alpha, beta=h)["C_Y"] - model_coeff(alpha=op.alpha, beta=-h)["C_Y"]) / (2 * h)
    cld = (
        op.coefficients(t, direct_lift_flap=op.controls["direct_lift_flap"] + h)["C_L"]
        - op.coefficients(t, direct_lift_flap=op.controls["direct_lift_flap"] - h)["C_L"]
    ) / (2 * h)
    cyd = (
        op.coefficients(t, side_force_surface=op.controls["side_force_surface"] + h)["C_Y"]
        - op.coefficients(t, side_force_surface=op.controls["side_force_surface"] - h)["C_Y"]
    ) / (2 * h)
    spec = turbulence_model.TurbulenceSpec.isotropic(st.gust_sigma, st.gust_scale_length, t.span)
    out = []
    for surface, comp, c_m, c_t in (("direct_lift_flap", "w", cla_m, cld), ("side_force_surface", "v", cyb_m, cyd)):
        p = inputs.servos.hydraulic[surface]
        num, den = turbulence_model.dlf_gust_simulation_rate_tf(
            abs(c_m / c_t), ratio, op.tas, float(p.omega_n), float(p.damping_ratio)
        )
        out.append(rice_case(f"gust simulation, {surface}", surface, comp, num, den, spec, op.tas))
    rc = st.reference_case
    v_ref = float(atmosphere.tas_from_eas(rc["equivalent_airspeed"], rc["altitude"]))
    num, den = turbulence_model.dlf_gust_alleviation_rate_tf(
        rc["lift_ratio"], v_ref, rc["omega_n"], rc["damping_ratio"]
    )
    out.append(rice_case("TIFS Memo 130 reference (gust alleviation)", "direct_lift_flap", "w", num, den, spec, v_ref))
    return out


def rice_section(inputs: PlanInputs, op: OperatingPoint) -> PlanSection:
    """Rice's equation (4.28)-(4.31) for the control rates in turbulence: N_0, sigma and the mean time between
    exceedances of each rate level (the settings' levels and the servo rate limits, Table 4.1)."""
    sec = PlanSection("rice", "Control-rate exceedances in turbulence (Rice)", "Section 4.4.4, (4.28)-(4.37)")
    st = inputs.settings
    cases = rice_cases(inputs, op)
    rows = []
    for i, c in enumerate(cases):
        tag = ("dlf", "sfs", "reference")[i]
        q = c.quadrature
        sec.add(
            f"sigma_rate_per_fps[{tag}]",
            f"sigma_rate per ft/s of gust rms, {c.name}",
            q.sigma / (st.gust_sigma / FT),
            "deg/s per ft/s",
            equation="(4.30)",
        )
        sec.add(f"n0[{tag}]", f"N_0, {c.name}", q.n0, "1/s", equation="(4.29)")
        sec.add(
            f"sigma_rate[{tag}]",
            f"sigma_rate at sigma_gust = {st.gust_sigma / FT:g} ft/s, {c.name}",
            q.sigma,
            "deg/s",
            equation="(4.30)",
        )
        sec.add(f"quadrature_vs_lyapunov[{tag}]", f"quadrature / Lyapunov sigma, {c.name}", q.sigma / c.lyapunov.sigma)
        p = inputs.servos.hydraulic[c.surface]
        levels = sorted({*st.rate_levels, float(p.rate_design_load), float(p.rate_no_load)})
        for lv in levels:
            n2 = float(q.exceedance_rate(lv))
            key = f"{lv / DEG:g}"
            sec.add(f"exceedance_rate[{tag}][{key}]", f"2N({key} deg/s), {c.name}", n2, "1/s", equation="(4.28)")
            sec.add(
                f"time_between[{tag}][{key}]",
                f"mean time between |rate| > {key} deg/s, {c.name}",
                1.0 / n2 if n2 > 0 else math.inf,
                "s",
            )
            rows.append([c.name, lv / DEG, q.sigma / DEG, q.n0, n2, 1.0 / n2 if n2 > 0 else math.inf])
    sec.tables["rice"] = {
        "caption": "Rice's equation: expected exceedances of |control rate| per second and the time between them",
        "columns": ["case", "level [deg/s]", "sigma [deg/s]", "N_0 [1/s]", "2N [1/s]", "mean time [s]"],
        "rows": rows,
    }
    sec.data["cases"] = [
        {
            "name": c.name,
            "surface": c.surface,
            "component": c.component,
            "num": c.num.tolist(),
            "den": c.den.tolist(),
            "airspeed": c.airspeed,
            "sigma": c.quadrature.sigma,
            "sigma_rate": c.quadrature.sigma_rate,
            "n0": c.quadrature.n0,
        }
        for c in cases
    ]
    sec.notes.append(
        f"Dryden spectrum (4.35), sigma = {st.gust_sigma / FT:g} ft/s, L = {st.gust_scale_length / FT:g} ft; rate "
        "per gust from (4.36), (4.37) with the servo of config/servos.yaml. The integrals (4.29), (4.30) are "
        "evaluated by quadrature of the spectra and checked against the exact Lyapunov solution."
    )
    return sec


def shaped_flap_rate(inputs: PlanInputs, case: dict, trim_position: float, levels) -> dict[str, Any]:
    """The DLF rate of a gust-simulation case through the (3.12) lift shape: the rate sigma and the exceedance
    rates of |rate| > each level [1/s].

    (4.36) asks the flap for a lift increment; (4.37) takes it linear, delta = C_L/C_L,delta_z at the trim. The
    flap that makes that lift sits at y = E^-1(E(delta_0) + E'(delta_0) x), E the TIFS C_L over the flap travel
    (``model_following.control_shapes``), x the (4.37) Gaussian position: a monotone memoryless map, so its
    rate y' = g'(x) x' is not Gaussian (a flap below the trim, where (3.12) is steep, moves less; above it,
    more). Rice's level-crossing integral for y' (x' is independent of x and x''; x'' given x is Gaussian,
    mean -lam2/lam0 x, variance lam4 - lam2^2/lam0):
    nu(L) = integral p(x) p_x'(L/g') / g' E[(y'')+ | x, x' = L/g'] dx, y'' = g'' x'^2 + g' x'', with the
    spectral moments lam0, lam2, lam4 of x from the case (``rice_section``'s ``data["cases"]``: its rate
    transfer function, k s / den, and its quadrature sigma and sigma_rate). For a linear flap it is (4.28).
    The servo filters the shaped command rather than shaping the filtered one; its bandwidth (4 Hz) is well
    above the motion that sets g', so the two agree (test_monte_carlo_beside_rice)."""
    from scipy import stats

    num = np.asarray(case["num"], dtype=float)
    if num[-1] != 0.0:
        raise ValueError("a rate transfer function k s / den is needed for the position statistics")
    st = inputs.settings
    spec = turbulence_model.TurbulenceSpec.isotropic(st.gust_sigma, st.gust_scale_length, inputs.tifs.span)
    pos = turbulence_model.gust_response_statistics(num[:-1], case["den"], spec, case["airspeed"], case["component"])
    lam0, lam2, lam4 = pos.sigma**2, case["sigma"] ** 2, case["sigma_rate"] ** 2
    shape = model_following.control_shapes(inputs.tifs)[case["surface"]]
    x = np.linspace(-8.0, 8.0, 3201) * pos.sigma
    g1 = np.gradient(shape.position(trim_position, x), x)
    g2 = np.gradient(g1, x)
    px = stats.norm.pdf(x, scale=pos.sigma)
    s = g1 * math.sqrt(max(lam4 - lam2**2 / lam0, 0.0))
    rates = []
    for level in np.atleast_1d(np.asarray(levels, dtype=float)):
        xd = level / g1  # x' where |y'| = level
        density = stats.norm.pdf(xd / math.sqrt(lam2)) / (g1 * math.sqrt(lam2))
        m = g2 * xd**2 - g1 * (lam2 / lam0) * x  # mean of y'' at y' = +level (and at -level: x'^2 the same)
        up = m * stats.norm.cdf(m / s) + s * stats.norm.pdf(m / s)  # y' rises through +level
        down = -m * stats.norm.cdf(-m / s) + s * stats.norm.pdf(m / s)  # y' falls through -level
        rates.append(float(np.trapezoid(px * density * (up + down), x)))
    return {
        "position_sigma": pos.sigma,
        "sigma": math.sqrt(lam2 * float(np.trapezoid(px * g1**2, x))),
        "exceedance_rate": rates,
    }
