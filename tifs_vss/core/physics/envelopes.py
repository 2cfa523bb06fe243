"""Load-factor envelope of the TIFS for the safety trip (report Sections 4.3.1 and IX).

Figures 4.2 to 4.7 are not in the OCR text, so the default envelope is derived from the design values the text
quotes (+2.5/-1.0 g to 283 KEAS, 75 % of the allowable increment, dive speed 295 kt) and is replaceable by a
table (``config/safety.yaml``, ``load_factor_envelope.table``). Load factor is positive up, ``n = -n_z``.
SI in and out. Derivation and checks (Figure 4.6, Table 9.1): docs/servo_feel_safety.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contract.config import Section
from ..contract.units import KT


@dataclass(frozen=True)
class LoadFactorEnvelope:
    """n_min/n_max tables over equivalent airspeed [m/s] and DLF deflection [rad], interpolated linearly and
    held constant beyond the ends. ``n_max`` and ``n_min`` have shape (len(speeds), len(flaps))."""

    speeds: np.ndarray  # V_e breakpoints [m/s], increasing
    flaps: np.ndarray  # delta_z breakpoints [rad], increasing (one entry: no flap dependence)
    n_max: np.ndarray  # [1], load factor n = -n_z
    n_min: np.ndarray
    source: str = ""

    def __post_init__(self):
        s, f = np.asarray(self.speeds, float), np.asarray(self.flaps, float)
        shape = (len(s), len(f))
        for name in ("n_max", "n_min"):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"{name} must have shape {shape} (speeds x flaps)")
        if np.any(np.diff(s) <= 0) or np.any(np.diff(f) <= 0):
            raise ValueError("envelope breakpoints must be strictly increasing")
        if np.any(np.asarray(self.n_min) >= np.asarray(self.n_max)):
            raise ValueError("n_min must be below n_max everywhere")

    def _interp(self, table, ve, dz):
        ve = np.asarray(ve, dtype=float)
        dz = np.asarray(dz, dtype=float)
        t = np.asarray(table, dtype=float)
        if len(self.flaps) == 1:
            return np.interp(ve, self.speeds, t[:, 0])
        # bilinear, clamped at the edges
        si = np.clip(np.searchsorted(self.speeds, ve) - 1, 0, len(self.speeds) - 2) if len(self.speeds) > 1 else 0
        fi = np.clip(np.searchsorted(self.flaps, dz) - 1, 0, len(self.flaps) - 2)
        if len(self.speeds) == 1:
            return np.interp(dz, self.flaps, t[0, :])
        s0, s1 = self.speeds[si], self.speeds[si + 1]
        f0, f1 = self.flaps[fi], self.flaps[fi + 1]
        ws = np.clip((ve - s0) / (s1 - s0), 0.0, 1.0)
        wf = np.clip((dz - f0) / (f1 - f0), 0.0, 1.0)
        return (
            (1 - ws) * (1 - wf) * t[si, fi]
            + ws * (1 - wf) * t[si + 1, fi]
            + (1 - ws) * wf * t[si, fi + 1]
            + ws * wf * t[si + 1, fi + 1]
        )

    def limits(self, equivalent_airspeed, direct_lift_flap=0.0):
        """(n_min, n_max) [1] at ``equivalent_airspeed`` [m/s] and DLF deflection [rad]."""
        return (
            self._interp(self.n_min, equivalent_airspeed, direct_lift_flap),
            self._interp(self.n_max, equivalent_airspeed, direct_lift_flap),
        )

    def margin(self, load_factor, equivalent_airspeed, direct_lift_flap=0.0):
        """Distance to the nearer limit [g], positive inside the envelope (``load_factor`` n = -n_z)."""
        lo, hi = self.limits(equivalent_airspeed, direct_lift_flap)
        n = np.asarray(load_factor, dtype=float)
        return np.minimum(hi - n, n - lo)


def derive_c131h(
    *,
    n_positive: float = 2.5,
    n_negative: float = -1.0,
    n_negative_at_dive: float = 0.0,
    cruise_speed: float = 283.0 * KT,
    dive_speed: float = 353.0 * KT,
    speed_limit: float = 295.0 * KT,
    allowable_fraction: float = 0.75,
) -> LoadFactorEnvelope:
    """The default envelope from the C-131H design V-n values (Section 4.3.1), at a fraction of the allowable
    load increment from 1 g, ending at the TIFS speed limit (Section IX). Speeds in m/s."""
    if not 0.0 < allowable_fraction <= 1.0:
        raise ValueError("allowable_fraction must be in (0, 1]")
    if not 0.0 < cruise_speed < dive_speed:
        raise ValueError("need 0 < cruise_speed < dive_speed")
    if not cruise_speed < speed_limit <= dive_speed:
        raise ValueError("need cruise_speed < speed_limit <= dive_speed")
    speeds = np.array([0.0, cruise_speed, speed_limit])
    neg = np.interp(speeds, [cruise_speed, dive_speed], [n_negative, n_negative_at_dive])
    pos = np.full_like(speeds, n_positive)

    def scaled(n):
        return 1.0 + allowable_fraction * (n - 1.0)

    return LoadFactorEnvelope(
        speeds=speeds,
        flaps=np.array([0.0]),
        n_max=scaled(pos)[:, None],
        n_min=scaled(neg)[:, None],
        source=(
            f"derived: C-131H design +{n_positive:g}/{n_negative:g} g to {cruise_speed / KT:g} KEAS, "
            f"{n_negative_at_dive:g} g at {dive_speed / KT:g} KEAS, {allowable_fraction:.0%} of the load "
            f"increment, to {speed_limit / KT:g} KEAS (Sections 4.3.1, IX)"
        ),
    )


def from_config(sec: Section) -> LoadFactorEnvelope:
    """The envelope of a ``load_factor_envelope`` config section: the derivation's inputs, or a ``table``."""
    table = sec.raw("table", required=False)
    d = sec.section("design")
    derived = derive_c131h(
        n_positive=d.si("n_positive", "dimensionless"),
        n_negative=d.si("n_negative", "dimensionless"),
        n_negative_at_dive=d.si("n_negative_at_dive", "dimensionless"),
        cruise_speed=d.si("cruise_speed", "speed"),
        dive_speed=d.si("dive_speed", "speed"),
        speed_limit=d.si("speed_limit", "speed"),
        allowable_fraction=d.si("allowable_fraction", "dimensionless", bounds=(0.0, 1.0)),
    )
    if table is None:
        return derived
    t = sec.section("table")
    speeds = np.array(t.array("equivalent_airspeed", "speed"))
    flaps = np.array(t.array("direct_lift_flap", "angle"))
    shape = (len(speeds), len(flaps))
    n_max = np.array(t.array("n_max", "dimensionless", length=shape[0] * shape[1])).reshape(shape)
    n_min = np.array(t.array("n_min", "dimensionless", length=shape[0] * shape[1])).reshape(shape)
    source = t.text("source", required=False, default="config table")
    try:
        return LoadFactorEnvelope(speeds, flaps, n_max, n_min, source)
    except ValueError as exc:
        raise t.error("n_max", "...", str(exc)) from None


__all__ = ["LoadFactorEnvelope", "derive_c131h", "from_config"]
