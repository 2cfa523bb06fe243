"""Load-factor envelope of the TIFS for the safety trip (report Sections 4.3.1 and IX).

Figures 4.2 to 4.7 of the report (load-factor limits against DLF deflection at 152 to 260 kt, at 75 % of
allowable load) are images that the OCR text does not hold. The default envelope is therefore *derived*
from the design values the text quotes, and stays replaceable by a table (``config/safety.yaml``,
``load_factor_envelope.table``) when the figures are digitized:

* "The C-131H was originally designed to +2.5, -1.0 g's maneuver load factor at speeds up to 283 KEAS and
  +2.5, -0.0 g's at the 353 KEAS dive speed" (Section 4.3.1). Between 283 and 353 KEAS the negative limit
  is the usual straight line of a V-n diagram (-1.0 g at V_C to 0 g at V_D).
* "The load factor is limited to the 75 % allowable load point rather than 100 %" (Section 4.3.1). The
  curves are obtained "by trimming the airplane at 1 g ... and then ... maneuvering to the g limit", so the
  75 % applies to the load *increment* from 1 g: ``n_75 = 1 + 0.75 (n_design - 1)``, i.e. +2.125 g and
  -0.5 g to 283 KEAS. Two report figures support reading the increment rather than the total
  (0.75 x 2.5 = 1.875 g): the example of Figure 4.6 (2.08 g at 240 kt with the flap at -5 deg, where "these
  design numbers are reduced" by the flap) and Table 9.1, where TIFS was flown to 2.0 g at 200 to 260 KIAS.
* "The dive speed has been reduced to 295 knots" (Section IX): the envelope ends there (the 295 KEAS limit
  is monitored on its own, eq. 3.18); at 295 KEAS the negative limit is -0.371 g.
* Not derived (it needs the figures): the reduction with DLF deflection and the gust points. The table
  format carries a DLF axis for them; the default has one flap column (no flap dependence).

Load factor here is the usual positive-up ``n = -n_z`` (n_z is the body-axis specific force, -1 in level
flight, AircraftState). SI in and out; knots appear only in the derivation's inputs.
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
