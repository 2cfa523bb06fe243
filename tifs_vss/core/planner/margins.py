"""Margins of every limit, positive inside: travel and hinge moments (Table 4.1), the lift limits (3.14)-(3.19) and
1.15 V_s, the DLF range of an abrupt input, SFS stall, the load-factor envelope (4.3.1), the engage condition."""

from __future__ import annotations

import math
from collections.abc import Mapping

from scipy import optimize

from ..blocks.servo import HYDRAULIC_CHANNELS
from ..contract.units import DEG
from ..physics import hinge_moments, limits, tifs_aero, trim
from .inputs import _RHO0, VSS_CHANNELS, PlanInputs
from .operating_points import OperatingPoint


def _travel(inputs: PlanInputs, channel: str) -> tuple[float, float]:
    return inputs.servos.travel(channel)


def hinge_limits(inputs: PlanInputs, surface: str, *, qbar: float, alpha: float, reference: float = 0.0):
    """(lower, upper) deflection [rad] of a hydraulic surface at its relief-valve limit (Table 4.1)."""
    hm = inputs.servos.hydraulic[surface].hinge_moment_limit
    lo, hi = hinge_moments.deflection_limits(surface, qbar, alpha, hinge_moment_limit=hm, reference=reference)
    return float(lo), float(hi)


def available_range(
    inputs: PlanInputs, channel: str, *, qbar: float, alpha: float, reference: float = 0.0, beta: float = 0.0
) -> tuple[tuple[float, str], tuple[float, str]]:
    """The deflection range a control can reach now, with the limit setting each end: travel (Table 4.1), the
    hinge-moment limit (Table 4.1; the elevator's about its trim ``reference``), the DLF operational limit
    (3.14), the SFS stall (config/safety.yaml, about the local flow delta_y - k beta)."""
    lo, hi = _travel(inputs, channel)
    ends = [[(lo, f"travel.{channel}")], [(hi, f"travel.{channel}")]]
    if channel in HYDRAULIC_CHANNELS:
        hlo, hhi = hinge_limits(inputs, channel, qbar=qbar, alpha=alpha, reference=reference)
        ends[0].append((hlo, f"hinge_moment.{channel}"))
        ends[1].append((hhi, f"hinge_moment.{channel}"))
    if channel == "direct_lift_flap":
        dlo, dhi = limits.direct_lift_flap_limits()
        ends[0].append((dlo, "dlf_operational"))
        ends[1].append((dhi, "dlf_operational"))
    if channel == "side_force_surface":
        k = inputs.sfs_sideslip_factor * beta
        ends[0].append((k - inputs.sfs_stall_limit, "sfs_stall"))
        ends[1].append((k + inputs.sfs_stall_limit, "sfs_stall"))
    low = max(ends[0], key=lambda e: e[0])
    high = min(ends[1], key=lambda e: e[0])
    return low, high


def dlf_lift_envelope(inputs: PlanInputs, op: OperatingPoint) -> tuple[tuple[float, str], tuple[float, str]]:
    """The DLF range the lift limits allow at ``op``'s angle of attack, before alpha has changed (an abrupt DLF
    input): stall (3.15) and high-speed buffet (3.16) are lines in (alpha, delta_z), the aft-fuselage limit
    (3.17) a line in (C_L, delta_z); the safety trip checks all three against the *commanded* DLF. Each end is
    the nearer of these and :func:`available_range`'s."""
    (lo, llim), (hi, hlim) = available_range(inputs, "direct_lift_flap", qbar=op.qbar, alpha=op.alpha)
    ends_lo, ends_hi = [(lo, llim)], [(hi, hlim)]
    a = op.alpha

    def aft(dz):
        return op.coefficients(inputs.tifs, direct_lift_flap=dz)["C_L"] - limits.aft_fuselage_min_lift_coefficient(dz)

    span = (-80 * DEG, 80 * DEG)
    for name, fn, side in (
        ("stall", lambda dz: limits.stall_angle_of_attack(dz) - a, "hi"),  # alpha <= stall(dz): dz below the root
        ("buffet", lambda dz: a - limits.buffet_angle_of_attack(dz), "lo"),  # alpha >= buffet(dz): dz above it
        ("aft_fuselage", aft, "lo"),
    ):
        f_lo, f_hi = fn(span[0]), fn(span[1])
        if f_lo * f_hi > 0:
            continue
        root = float(optimize.brentq(fn, *span, xtol=1e-10))
        (ends_hi if side == "hi" else ends_lo).append((root, name))
    return max(ends_lo, key=lambda e: e[0]), min(ends_hi, key=lambda e: e[0])


def engage_margins(inputs: PlanInputs, tr: trim.TrimResult) -> dict[str, float]:
    """The safety trip's hinge-moment engage condition at a trim (config/safety.yaml ``engage``): every hydraulic
    servo's |hinge moment| below the fraction of its current limit ("keep hinge moments low and thus keep
    disengagement transients to a minimum", Section VIII). Margins as fractions of the limit; the elevator's
    trim tab zeroes its hinge moment at trim."""
    o, c = tr.outputs, tr.controls
    out = {}
    for ch in HYDRAULIC_CHANNELS:
        if ch == "elevator":
            continue
        hm = float(hinge_moments.hinge_moment(ch, c[ch], o["dynamic_pressure"], o["alpha"]))
        limit = float(inputs.servos.hydraulic[ch].hinge_moment_limit)
        out[f"engage_hinge_moment.{ch}"] = inputs.engage_hinge_moment_fraction - abs(hm) / limit
    return out


def lift_margins(
    inputs: PlanInputs,
    *,
    alpha: float,
    delta_z: float,
    lift_coefficient: float,
    ve: float,
    configuration: Mapping[str, float],
    load_factor: float = 1.0,
    qbar: float | None = None,
) -> dict[str, float]:
    """The lift limits of the report's method (Section 3.2): (3.14)-(3.19), 1.15 V_s, the DLF hinge moment and,
    in maneuvers, the load-factor envelope. ``lift_coefficient`` is the TIFS C_L at ``load_factor``."""
    dz = delta_z if math.isfinite(delta_z) else math.copysign(80 * DEG, lift_coefficient - 0.5)
    fowler = configuration.get("fowler_flap", 0.0)
    m = limits.envelope_margins(
        alpha=alpha, delta_z=dz, lift_coefficient=lift_coefficient, equivalent_airspeed=ve, fowler_flap=fowler
    )
    cl_max = tifs_aero.min_speed_lift_coefficient(dz, fowler, 0.0, inputs.tifs)
    m["min_speed"] = float(cl_max) - lift_coefficient / load_factor
    q = 0.5 * _RHO0 * ve**2 if qbar is None else qbar
    lo, hi = hinge_limits(inputs, "direct_lift_flap", qbar=q, alpha=alpha)
    m["hinge_moment.direct_lift_flap"] = min(dz - lo, hi - dz)
    if load_factor != 1.0:
        nlo, nhi = inputs.envelope.limits(ve, dz)
        m["load_factor"] = float(min(nhi - load_factor, load_factor - nlo))
    return {k: float(v) for k, v in m.items()}


def trim_margins(inputs: PlanInputs, tr: trim.TrimResult, *, load_factor: float = 1.0) -> dict[str, float]:
    """Every limit at a 6-DOF TIFS trim: Section 3.2 and 4.3.1 (tifs_aero.envelope), travel of the six VSS
    controls, hinge moments (not the elevator's: the trim tab zeroes it at trim), SFS stall and the load-factor
    envelope."""
    o, c = tr.outputs, tr.controls
    m = {k: float(v) for k, v in tifs_aero.envelope(o, c, aircraft=inputs.tifs).items()}
    if load_factor != 1.0:
        cl_max = tifs_aero.min_speed_lift_coefficient(
            c["direct_lift_flap"], c.get("fowler_flap", 0.0), c["elevator"], inputs.tifs
        )
        m["min_speed"] = float(cl_max) - tr.coefficients["C_L"] / load_factor
    for ch in VSS_CHANNELS:
        lo, hi = _travel(inputs, ch)
        m[f"travel.{ch}"] = min(c[ch] - lo, hi - c[ch])
    for ch in HYDRAULIC_CHANNELS:
        if ch == "elevator":
            continue
        lo, hi = hinge_limits(inputs, ch, qbar=o["dynamic_pressure"], alpha=o["alpha"])
        m[f"hinge_moment.{ch}"] = min(c[ch] - lo, hi - c[ch])
    local = c["side_force_surface"] - inputs.sfs_sideslip_factor * o["beta"]
    m["sfs_stall"] = inputs.sfs_stall_limit - abs(local)
    n = -o["n_z"]
    nlo, nhi = inputs.envelope.limits(o["equivalent_airspeed"], c["direct_lift_flap"])
    m["load_factor"] = float(min(nhi - n, n - nlo))
    return m
