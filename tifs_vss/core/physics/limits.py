"""The TIFS flight-envelope limits of AFFDL-TR-72-39 as functions: SI in, SI out, the report's units inside.

The six limits of Section 3.2 on C_L and C_D in 1 g flight, eqs. (3.14) to (3.19), the vertical-tail load ellipse
(4.19) and its trim-sideslip form (4.20), and the direct-lift flap's shape function (:func:`dlf_shape`);
:func:`envelope_margins` gives every margin, positive inside. Everything broadcasts. Reconstructed from the OCR:
(3.16)'s constant (+0.3, checked against Section 3.4's 6.0-deg buffet alpha), (3.19)'s V_e in knots and (4.19)'s
rudder term (Figure 4.8). Design notes: docs/physics.md.
"""

from __future__ import annotations

import numpy as np

from ..contract.units import DEG, FT, KT, PSF
from ..contract.values import scalar_or_array

# (3.14): operational limit of the direct-lift flaps; the physical stops are at +-40 deg.
DLF_OPERATIONAL_LIMIT = 35.0 * DEG  # [rad]
DLF_PHYSICAL_STOP = 40.0 * DEG  # [rad]
# (3.18): V_max, or equivalently C_L,min in 1 g flight (the dive speed is 295 kt, Section IX).
MAX_EQUIVALENT_AIRSPEED = 295.0 * KT  # [m/s]
MIN_LIFT_COEFFICIENT_1G = 0.19  # [1]
# Section 3.3.1: "the operational limit of 1.15 V_s at the low-speed end".
MIN_SPEED_OVER_STALL_SPEED = 1.15  # [1]
# (3.19): Fowler flap placard.
FOWLER_FLAP_MAX = 40.0 * DEG  # [rad]
# (4.19): the ellipse's dynamic-pressure scale [psf] and quadratic-form coefficients.
TAIL_ELLIPSE_QBAR = 1010.0
TAIL_ELLIPSE_CROSS = 0.521
TAIL_ELLIPSE_RUDDER = 0.586


def dlf_shape(delta_z) -> np.ndarray | float:
    """The DLF shape function f(delta_z) of eqs. (3.12), (3.15) to (3.17) [1]; ``delta_z`` in rad."""
    z = (np.asarray(delta_z, dtype=float) / DEG + 3.5) / 30.0
    return scalar_or_array(z * (0.3 + z**2) / (0.1 + z**2))


def direct_lift_flap_limits() -> tuple[float, float]:
    """Operational DLF travel (3.14): (-35 deg, +35 deg) in rad."""
    return (-DLF_OPERATIONAL_LIMIT, DLF_OPERATIONAL_LIMIT)


def stall_angle_of_attack(delta_z) -> np.ndarray | float:
    """Stall limit (3.15): the largest angle of attack [rad] at DLF deflection ``delta_z`` [rad]."""
    return scalar_or_array((10.4 - 1.46 * np.asarray(dlf_shape(delta_z))) * DEG)


def buffet_angle_of_attack(delta_z) -> np.ndarray | float:
    """High-speed buffet limit (3.16, reconstructed, see docs/physics.md): the smallest angle of attack [rad]."""
    return scalar_or_array((-1.52 - 7.39 * np.asarray(dlf_shape(delta_z))) * DEG)


def aft_fuselage_min_lift_coefficient(delta_z) -> np.ndarray | float:
    """Aft-fuselage structural limit (3.17): the smallest C_L [1] at DLF deflection ``delta_z`` [rad]."""
    return scalar_or_array(0.16 + 0.14 * np.asarray(dlf_shape(delta_z)))


def max_equivalent_airspeed() -> float:
    """V_max (3.18): 295 KEAS [m/s]."""
    return MAX_EQUIVALENT_AIRSPEED


def fowler_flap_max_deflection(equivalent_airspeed) -> np.ndarray | float:
    """Fowler-flap structural limit (3.19): delta_F <= (40/66)(206 - V_e,kt) <= 40 deg; returns rad, >= 0."""
    ve_kt = np.asarray(equivalent_airspeed, dtype=float) / KT
    return scalar_or_array(np.clip(40.0 / 66.0 * (206.0 - ve_kt), 0.0, 40.0) * DEG)


def vertical_tail_sideslip(beta, p, r, tas) -> np.ndarray | float:
    """beta_VT of (4.19) [rad]: the sideslip at the fin, beta - 36.6 ft r/V + 11.4 ft p/V (rates in rad/s)."""
    v = np.asarray(tas, dtype=float)
    return scalar_or_array(
        np.asarray(beta, dtype=float) - (36.6 * FT) * np.asarray(r) / v + (11.4 * FT) * np.asarray(p) / v
    )


def vertical_tail_load_ratio(beta, rudder, p, r, tas, dynamic_pressure) -> np.ndarray | float:
    """Vertical-tail load ratio of the ellipse (4.19): 1.0 on the boundary (75 % of allowable load).

    (4.19) reads (beta_VT^2 - .521 beta_VT delta_r + .586 delta_r^2) (q-bar/1010)^2 = 1 with angles in deg and
    q-bar in psf. We return the square root of the left side, which scales linearly with the sideslip, the
    rudder and q-bar: 0.5 means half of the boundary's load, 1.0 is on it, > 1.0 is outside.
    Inputs: beta, rudder [rad]; p, r [rad/s]; tas [m/s]; dynamic_pressure [Pa].
    """
    b = np.asarray(vertical_tail_sideslip(beta, p, r, tas)) / DEG
    d = np.asarray(rudder, dtype=float) / DEG
    q = np.asarray(dynamic_pressure, dtype=float) / PSF
    form = b**2 - TAIL_ELLIPSE_CROSS * b * d + TAIL_ELLIPSE_RUDDER * d**2
    return scalar_or_array(np.sqrt(np.maximum(form, 0.0)) * np.abs(q) / TAIL_ELLIPSE_QBAR)


def vertical_tail_trim_sideslip_limit(dynamic_pressure, rudder_per_sideslip=None) -> np.ndarray | float:
    """Largest trim sideslip [rad] the fin allows, (4.20): beta_trim = 1010 / q-bar deg (q-bar in psf).

    The report reaches (4.20) with delta_r,trim = .87 beta_trim (alpha = 5 deg, delta_y = 0), for which the
    ellipse's quadratic form is 0.990 beta^2, and rounds it to beta^2. Given the trim ratio
    ``rudder_per_sideslip`` = delta_r/beta of a particular trim, the exact limit is returned instead:
    1010/q-bar / sqrt(1 - .521 k + .586 k^2).
    """
    q = np.asarray(dynamic_pressure, dtype=float) / PSF
    beta_deg = TAIL_ELLIPSE_QBAR / q
    if rudder_per_sideslip is not None:
        k = np.asarray(rudder_per_sideslip, dtype=float)
        beta_deg = beta_deg / np.sqrt(1.0 - TAIL_ELLIPSE_CROSS * k + TAIL_ELLIPSE_RUDDER * k**2)
    return scalar_or_array(beta_deg * DEG)


def envelope_margins(
    *,
    alpha,
    delta_z,
    lift_coefficient,
    equivalent_airspeed,
    fowler_flap=0.0,
    beta=0.0,
    rudder=0.0,
    p=0.0,
    r=0.0,
    tas=None,
    dynamic_pressure=None,
) -> dict[str, np.ndarray | float]:
    """Every Section 3.2 / 4.3.1 limit as a margin, positive inside the envelope, in the limit's own SI unit.

    Keys: ``dlf_operational`` [rad] (3.14), ``stall`` [rad] (3.15), ``buffet`` [rad] (3.16),
    ``aft_fuselage`` [1] (3.17), ``max_speed`` [m/s] (3.18), ``fowler_flap`` [rad] (3.19) and, when ``tas`` and
    ``dynamic_pressure`` are given, ``vertical_tail`` [1] (1 - load ratio of 4.19).
    """
    dz = np.asarray(delta_z, dtype=float)
    out = {
        "dlf_operational": scalar_or_array(DLF_OPERATIONAL_LIMIT - np.abs(dz)),
        "stall": scalar_or_array(np.asarray(stall_angle_of_attack(dz)) - np.asarray(alpha)),
        "buffet": scalar_or_array(np.asarray(alpha) - np.asarray(buffet_angle_of_attack(dz))),
        "aft_fuselage": scalar_or_array(
            np.asarray(lift_coefficient) - np.asarray(aft_fuselage_min_lift_coefficient(dz))
        ),
        "max_speed": scalar_or_array(MAX_EQUIVALENT_AIRSPEED - np.asarray(equivalent_airspeed, dtype=float)),
        "fowler_flap": scalar_or_array(
            np.asarray(fowler_flap_max_deflection(equivalent_airspeed)) - np.asarray(fowler_flap)
        ),
    }
    if tas is not None and dynamic_pressure is not None:
        ratio = vertical_tail_load_ratio(beta, rudder, p, r, tas, dynamic_pressure)
        out["vertical_tail"] = scalar_or_array(1.0 - np.asarray(ratio))
    return out
