"""Unit conversions between the report's units (ft, lb, slug, kt, deg, psf) and SI.

The report (AFFDL-TR-72-39) states its fits in English units and degrees. They appear only inside the
fitted formulas and in the config loaders; everything else in the project is SI (REP-103).
"""

from __future__ import annotations

import math

G0 = 9.80665  # standard gravity [m/s^2]
G0_FT = 32.174  # standard gravity [ft/s^2]; the report rounds it to 32.2

FT = 0.3048  # [m]
IN = 0.0254  # [m]
LBF = 4.4482216152605  # [N]
LBM = 0.45359237  # [kg]
SLUG = LBF / FT  # [kg] = 14.5939...
KT = 1852.0 / 3600.0  # [m/s]
MPH = 0.44704  # [m/s]
FPS = FT  # [m/s]
PSF = LBF / FT**2  # [Pa] = 47.880...
PSI = LBF / IN**2  # [Pa]
DEG = math.pi / 180.0  # [rad]
SLUG_FT2 = SLUG * FT**2  # [kg m^2] = 1.35582...
FT_LB = LBF * FT  # [N m]
HP = 745.69987158227  # [W]

# Unit name -> (dimension, factor to SI). Values in config files carry one of these names.
_UNITS: dict[str, tuple[str, float]] = {
    "1": ("dimensionless", 1.0),
    "g": ("dimensionless", 1.0),  # load factor, in units of g0
    "%": ("dimensionless", 0.01),
    "m": ("length", 1.0),
    "ft": ("length", FT),
    "in": ("length", IN),
    "km": ("length", 1000.0),
    "kg": ("mass", 1.0),
    "slug": ("mass", SLUG),
    "lbm": ("mass", LBM),
    "N": ("force", 1.0),
    "lb": ("force", LBF),
    "lbf": ("force", LBF),
    "m/s": ("speed", 1.0),
    "ft/s": ("speed", FPS),
    "fps": ("speed", FPS),
    "kt": ("speed", KT),
    "KEAS": ("speed", KT),
    "KIAS": ("speed", KT),
    "mph": ("speed", MPH),
    "m/s^2": ("acceleration", 1.0),
    "ft/s^2": ("acceleration", FT),
    "rad": ("angle", 1.0),
    "deg": ("angle", DEG),
    "rad/s": ("angular_rate", 1.0),
    "deg/s": ("angular_rate", DEG),
    "rad/s^2": ("angular_acceleration", 1.0),
    "deg/s^2": ("angular_acceleration", DEG),
    "Hz": ("frequency", 1.0),
    "rad/s_freq": ("frequency", 1.0 / (2.0 * math.pi)),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "Pa": ("pressure", 1.0),
    "psf": ("pressure", PSF),
    "psi": ("pressure", PSI),
    "K": ("temperature", 1.0),
    "kg m^2": ("inertia", 1.0),
    "slug ft^2": ("inertia", SLUG_FT2),
    "N m": ("moment", 1.0),
    "ft lb": ("moment", FT_LB),
    "ft-lb": ("moment", FT_LB),
    "in lb": ("moment", LBF * IN),
    "m^2": ("area", 1.0),
    "ft^2": ("area", FT**2),
    "N/m": ("force_gradient", 1.0),
    "lb/in": ("force_gradient", LBF / IN),
    "N/rad": ("force_per_angle", 1.0),
    "lb/deg": ("force_per_angle", LBF / DEG),
    "rad/N": ("gearing_force", 1.0),
    "deg/lb": ("gearing_force", DEG / LBF),
    "rad/m": ("gearing_position", 1.0),
    "deg/in": ("gearing_position", DEG / IN),
    "rad/rad": ("gearing_angle", 1.0),
    "deg/deg": ("gearing_angle", 1.0),
    "m/s_per_s": ("rate_of_length", 1.0),
    "in/s": ("rate_of_length", IN),
    "N/s": ("rate_of_force", 1.0),
    "lb/s": ("rate_of_force", LBF),
    "W": ("power", 1.0),
    "hp": ("power", HP),
    "1/s": ("inverse_time", 1.0),
    "frames": ("count", 1.0),
    "count": ("count", 1.0),
    "B": ("bytes", 1.0),
    "MB": ("bytes", 1e6),
}


def known_units() -> list[str]:
    """Every unit name a config file may use."""
    return sorted(_UNITS)


def dimension(unit: str) -> str:
    """Dimension of a unit name, e.g. ``dimension("kt") == "speed"``. Raises KeyError if unknown."""
    return _UNITS[unit][0]


def to_si(value: float, unit: str) -> float:
    """Convert ``value`` in ``unit`` to SI. Raises KeyError for an unknown unit."""
    return value * _UNITS[unit][1]


def from_si(value: float, unit: str) -> float:
    """Convert an SI ``value`` to ``unit``."""
    return value / _UNITS[unit][1]


def convert(value: float, unit_from: str, unit_to: str) -> float:
    """Convert between two units of the same dimension."""
    if dimension(unit_from) != dimension(unit_to):
        raise ValueError(f"cannot convert {unit_from} ({dimension(unit_from)}) to {unit_to} ({dimension(unit_to)})")
    return from_si(to_si(value, unit_from), unit_to)
