"""Section 4.4.4, gust simulation: Rice's equation (4.28)-(4.37) for the control-rate exceedances of the DLF and
SFS in Dryden turbulence, and the Memo 130 reference case."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import atmosphere, turbulence
from ..units import DEG, FT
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
    spec: turbulence.TurbulenceSpec
    airspeed: float  # true [m/s]
    quadrature: turbulence.RiceStatistics
    lyapunov: turbulence.RiceStatistics

    def rate_psd(self, omega) -> np.ndarray:
        """(4.31): Phi_delta-dot = |delta-dot/gust|^2 Phi_gust, two-sided [rad^2/s^2 per rad/s]."""
        s = 1j * np.asarray(omega, dtype=float)
        return np.abs(np.polyval(self.num, s) / np.polyval(self.den, s)) ** 2 * turbulence.psd(
            self.component, omega, self.spec, self.airspeed
        )


def rice_case(name: str, surface: str, component: str, num, den, spec, airspeed: float) -> RiceCase:
    """Evaluate (4.29), (4.30) by integrating the spectrum (4.31) numerically, and check it against the exact
    Lyapunov solution of :mod:`..turbulence` (the "Appendix E of Reference 17" tables)."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    lyap = turbulence.gust_response_statistics(num, den, spec, airspeed, component)
    L = float(getattr(spec, f"L_{component}"))
    scale = airspeed / L
    case = RiceCase(name, surface, component, num, den, spec, airspeed, lyap, lyap)
    var = turbulence.spectral_moment(case.rate_psd, 0, scale=scale)
    m2 = turbulence.spectral_moment(case.rate_psd, 2, scale=scale)
    quad = turbulence.RiceStatistics(math.sqrt(var), math.sqrt(m2))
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
    spec = turbulence.TurbulenceSpec.isotropic(st.gust_sigma, st.gust_scale_length, t.span)
    out = []
    for surface, comp, c_m, c_t in (("direct_lift_flap", "w", cla_m, cld), ("side_force_surface", "v", cyb_m, cyd)):
        p = inputs.servos.hydraulic[surface]
        num, den = turbulence.dlf_gust_simulation_rate_tf(
            abs(c_m / c_t), ratio, op.tas, float(p.omega_n), float(p.damping_ratio)
        )
        out.append(rice_case(f"gust simulation, {surface}", surface, comp, num, den, spec, op.tas))
    rc = st.reference_case
    v_ref = float(atmosphere.tas_from_eas(rc["equivalent_airspeed"], rc["altitude"]))
    num, den = turbulence.dlf_gust_alleviation_rate_tf(rc["lift_ratio"], v_ref, rc["omega_n"], rc["damping_ratio"])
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
