"""Aerodynamic hinge moments of the TIFS control surfaces and the deflection limits they impose (Table 4.1).

Against a linear restoring hinge moment about a floating position, the relief valves' hinge-moment limit
(``config/servos.yaml``) becomes a deflection limit that shrinks with dynamic pressure. Table 4.1's OCR is
garbled: its five rows are reconstructed and checked against Section 4.4.1's worked example (the DLF offset
read as 4.7 deg, not 47). SI at the interface (rad, Pa, N m); everything broadcasts.
Design notes (the table, the reconstruction and its checks): docs/servo_feel_safety.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contract.units import DEG, FT_LB, PSF

# Reconstructed DLF floating offset (see docs/servo_feel_safety.md): delta_0 = -B (1 + c alpha), B [deg], c [1/deg]
DLF_FLOAT_OFFSET_DEG = 4.7
DLF_FLOAT_ALPHA_PER_DEG = 0.29
# Aileron hinge-moment growth with angle of attack, eq. (4.23): (1 + 2 alpha/30), alpha [deg]
AILERON_ALPHA_PER_DEG = 2.0 / 30.0
# Lower bound of the (1 + k alpha) factor: the fits are for the TIFS flight range, not for alpha < -7.5 deg
ALPHA_FACTOR_FLOOR = 0.5

SURFACES = ("elevator", "aileron", "rudder", "side_force_surface", "direct_lift_flap")


@dataclass(frozen=True)
class HingeMomentModel:
    """Linear aerodynamic hinge moment of one surface, in the report's units inside (Table 4.1).

    ``numerator`` [psf deg] and ``table_limit`` [ft-lb] are the Table 4.1 deflection-limit numerator and the
    current hinge-moment limit it was computed with; their ratio is the hinge-moment gradient ``K``.
    :func:`stack` makes one model whose fields are arrays over a trailing channel axis (a servo bank).
    """

    surface: str | tuple[str, ...]
    numerator: float  # psf deg: the "+-632. q^-1" of Table 4.1
    table_limit: float  # ft-lb: the current hinge-moment limit the numerator belongs to
    alpha_factor: float = 0.0  # 1/deg: K(alpha) = K (1 + alpha_factor alpha)
    float_offset: float = 0.0  # deg: B of delta_0 = delta_ref - B (1 + float_alpha alpha)
    float_alpha: float = 0.0  # 1/deg
    trim_tab: bool = False  # the zero-hinge-moment position moves with the trim tab (elevator)

    @property
    def gradient(self) -> float:
        """Hinge-moment gradient ``K`` [ft-lb per psf per deg] at alpha = 0."""
        return self.table_limit / self.numerator

    @property
    def gradient_si(self) -> float:
        """``K`` in SI: [N m per Pa per rad]."""
        return self.gradient * FT_LB / (PSF * DEG)

    def _alpha_scale(self, alpha_deg):
        return np.maximum(1.0 + self.alpha_factor * alpha_deg, ALPHA_FACTOR_FLOOR)

    def zero_moment_position(self, alpha, reference=0.0):
        """Floating (zero-hinge-moment) position ``delta_0`` [rad] at angle of attack ``alpha`` [rad].

        ``reference`` [rad] is the trim-tab setting expressed as the surface position it trims to; only
        surfaces with a trim tab (the elevator) use it.
        """
        a = np.asarray(alpha, dtype=float) / DEG
        ref = np.where(self.trim_tab, np.asarray(reference, dtype=float), 0.0)
        return ref - self.float_offset * (1.0 + self.float_alpha * a) * DEG

    def stiffness(self, qbar, alpha):
        """``dH/d delta`` magnitude [N m per rad] at dynamic pressure ``qbar`` [Pa] and ``alpha`` [rad]."""
        q = np.maximum(np.asarray(qbar, dtype=float), 0.0)
        return self.gradient_si * self._alpha_scale(np.asarray(alpha, dtype=float) / DEG) * q

    def hinge_moment(self, deflection, qbar, alpha, reference=0.0):
        """Aerodynamic hinge moment [N m] at ``deflection`` [rad], ``qbar`` [Pa], ``alpha`` [rad].

        Positive in the direction of positive deflection: restoring, so negative above ``delta_0``.
        """
        d0 = self.zero_moment_position(alpha, reference)
        return -self.stiffness(qbar, alpha) * (np.asarray(deflection, dtype=float) - d0)

    def deflection_limits(self, qbar, alpha, hinge_moment_limit=None, reference=0.0):
        """(lower, upper) deflection [rad] at which the hinge moment reaches ``hinge_moment_limit`` [N m].

        ``hinge_moment_limit`` defaults to the Table 4.1 current limit. At ``qbar <= 0`` the limits are
        infinite (no aerodynamic load); the travel stops then govern.
        """
        limit = self.table_limit * FT_LB if hinge_moment_limit is None else np.asarray(hinge_moment_limit, float)
        k = self.stiffness(qbar, alpha)
        with np.errstate(divide="ignore", invalid="ignore"):
            half = np.where(k > 0.0, limit / np.where(k > 0.0, k, 1.0), np.inf)
        d0 = self.zero_moment_position(alpha, reference)
        return d0 - half, d0 + half


MODELS: dict[str, HingeMomentModel] = {
    "elevator": HingeMomentModel("elevator", 632.0, 207.0, trim_tab=True),
    "aileron": HingeMomentModel("aileron", 2230.0, 148.0, alpha_factor=AILERON_ALPHA_PER_DEG),
    "rudder": HingeMomentModel("rudder", 1980.0, 1205.0),
    "side_force_surface": HingeMomentModel("side_force_surface", 3200.0, 1310.0),
    "direct_lift_flap": HingeMomentModel(
        "direct_lift_flap",
        10700.0,
        8000.0,
        float_offset=DLF_FLOAT_OFFSET_DEG,
        float_alpha=DLF_FLOAT_ALPHA_PER_DEG,
    ),
}


def stack(models: list[HingeMomentModel]) -> HingeMomentModel:
    """One model for several surfaces: every field an array along a trailing channel axis."""
    return HingeMomentModel(
        surface=tuple(m.surface for m in models),
        **{
            f: np.array([getattr(m, f) for m in models])
            for f in ("numerator", "table_limit", "alpha_factor", "float_offset", "float_alpha", "trim_tab")
        },
    )


def model(surface: str) -> HingeMomentModel:
    """The hinge-moment model of ``surface`` (one of :data:`SURFACES`)."""
    try:
        return MODELS[surface]
    except KeyError:
        raise KeyError(f"no hinge-moment model for {surface!r} (known: {', '.join(SURFACES)})") from None


def hinge_moment(surface: str, deflection, qbar, alpha, reference=0.0):
    """Aerodynamic hinge moment [N m] of ``surface``; see :meth:`HingeMomentModel.hinge_moment`."""
    return model(surface).hinge_moment(deflection, qbar, alpha, reference)


def deflection_limits(surface: str, qbar, alpha, hinge_moment_limit=None, reference=0.0):
    """(lower, upper) deflection limits due to hinge moment [rad], Table 4.1. SI in and out."""
    return model(surface).deflection_limits(qbar, alpha, hinge_moment_limit, reference)


def table_4_1_limits_deg(surface: str, qbar_psf, alpha_deg=0.0):
    """The Table 4.1 expression itself, in its own units: (lower, upper) [deg] from q-bar [psf], alpha [deg].

    The elevator's is relative to trim. Kept separate from the SI model so that tests compare the two.
    """
    q = np.asarray(qbar_psf, dtype=float)
    a = np.asarray(alpha_deg, dtype=float)
    with np.errstate(divide="ignore"):
        if surface == "elevator":
            return -632.0 / q, 632.0 / q
        if surface == "aileron":
            half = 2230.0 / (q * np.maximum(1.0 + 2.0 * a / 30.0, ALPHA_FACTOR_FLOOR))
            return -half, half
        if surface == "rudder":
            return -1980.0 / q, 1980.0 / q
        if surface == "side_force_surface":
            return -3200.0 / q, 3200.0 / q
        if surface == "direct_lift_flap":
            offset = DLF_FLOAT_OFFSET_DEG * (1.0 + DLF_FLOAT_ALPHA_PER_DEG * a)
            return -10700.0 / q - offset, 10700.0 / q - offset
    raise KeyError(f"no Table 4.1 hinge-moment limit for {surface!r}")
