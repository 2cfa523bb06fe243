"""ICAO/ISA standard atmosphere by pressure altitude, and the airspeed conversions of the air-data system.

The report flies by pressure altitude h_p and quotes true, equivalent (KEAS) and indicated (KIAS) airspeeds
(Section 5.3): :func:`isa` to 32 km (NaN outside -610 m ... 32 km, or ``strict=True`` to raise), and exact
conversions between TAS, EAS, CAS (= IAS without position error) and Mach through the impact pressure
(isentropic below Mach 1, Rayleigh above). SI in, SI out; everything broadcasts. Design notes: docs/physics.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contract.units import G0
from ..contract.values import scalar_or_array

GAMMA = 1.4  # ratio of specific heats of air [1]
R_AIR = 287.05287  # specific gas constant of dry air [J/(kg K)] (ISA)
T0 = 288.15  # sea-level standard temperature [K]
P0 = 101325.0  # sea-level standard pressure [Pa]
RHO0 = P0 / (R_AIR * T0)  # sea-level standard density [kg/m^3] = 1.225
A0 = float(np.sqrt(GAMMA * R_AIR * T0))  # sea-level speed of sound [m/s] = 340.294

H_MIN = -610.0  # lowest tabulated ISA altitude [m]
H_MAX = 32000.0  # top of the layers implemented here [m]

# ISA layers: base geopotential altitude [m], base temperature [K], lapse rate [K/m]
_LAYERS = ((0.0, 288.15, -0.0065), (11000.0, 216.65, 0.0), (20000.0, 216.65, 0.001))


def _layer_pressures() -> tuple[float, ...]:
    out = [P0]
    for (h0, t0, lapse), (h1, _, _) in zip(_LAYERS[:-1], _LAYERS[1:], strict=True):
        out.append(_layer_p(h1 - h0, t0, lapse, out[-1]))
    return tuple(out)


def _layer_p(dh, t_base, lapse, p_base):
    if lapse == 0.0:
        return p_base * np.exp(-G0 * dh / (R_AIR * t_base))
    return p_base * ((t_base + lapse * dh) / t_base) ** (-G0 / (R_AIR * lapse))


_P_BASE = _layer_pressures()
_RAYLEIGH = 1.2**3.5 * 6.0**2.5  # Rayleigh pitot constant (gamma = 1.4) = 166.92158


@dataclass(frozen=True)
class Atmosphere:
    """Standard-atmosphere state at a pressure altitude. Arrays (or floats) of the input's shape."""

    temperature: np.ndarray  # static temperature T [K]
    pressure: np.ndarray  # static pressure p [Pa]
    density: np.ndarray  # rho [kg/m^3]
    speed_of_sound: np.ndarray  # a [m/s]

    @property
    def density_ratio(self) -> np.ndarray:
        """sigma = rho / rho_0 [1]."""
        return self.density / RHO0


def isa(h_p, *, strict: bool = False) -> Atmosphere:
    """ISA temperature, pressure, density and speed of sound at pressure altitude ``h_p`` [m].

    NaN outside [-610 m, 32 km] (``strict=True`` raises ``ValueError`` instead).
    """
    h = np.asarray(h_p, dtype=float)
    bad = ~((h >= H_MIN) & (h <= H_MAX))
    if strict and np.any(bad):
        raise ValueError(f"pressure altitude {h[bad].ravel()[0]!r} m outside the ISA range [{H_MIN}, {H_MAX}] m")
    temperature = np.full(h.shape, np.nan)
    pressure = np.full(h.shape, np.nan)
    for i, (h0, t0, lapse) in enumerate(_LAYERS):
        top = _LAYERS[i + 1][0] if i + 1 < len(_LAYERS) else H_MAX
        sel = ((h >= H_MIN) if i == 0 else (h > h0)) & (h <= top)
        if np.any(sel):
            dh = h[sel] - h0
            temperature[sel] = t0 + lapse * dh
            pressure[sel] = _layer_p(dh, t0, lapse, _P_BASE[i])
    density = pressure / (R_AIR * temperature)
    a = np.sqrt(GAMMA * R_AIR * temperature)
    return Atmosphere(
        scalar_or_array(temperature), scalar_or_array(pressure), scalar_or_array(density), scalar_or_array(a)
    )


def pressure_altitude(static_pressure) -> np.ndarray | float:
    """Inverse of :func:`isa`: the pressure altitude [m] of a static pressure [Pa] (NaN outside the layers)."""
    p = np.asarray(static_pressure, dtype=float)
    h = np.full(p.shape, np.nan)
    for i, (h0, t0, lapse) in enumerate(_LAYERS):
        p_top = _P_BASE[i + 1] if i + 1 < len(_LAYERS) else _layer_p(H_MAX - h0, t0, lapse, _P_BASE[i])
        p_bottom = _layer_p(H_MIN, t0, lapse, P0) if i == 0 else _P_BASE[i]
        sel = (p <= p_bottom * (1 + 1e-12)) & (p >= p_top * (1 - 1e-12))
        if np.any(sel):
            ratio = p[sel] / _P_BASE[i]
            if lapse == 0.0:
                h[sel] = h0 - R_AIR * t0 / G0 * np.log(ratio)
            else:
                h[sel] = h0 + t0 / lapse * (ratio ** (-R_AIR * lapse / G0) - 1.0)
    return scalar_or_array(h)


# -- airspeeds -------------------------------------------------------------------------------------------


def dynamic_pressure(tas, h_p) -> np.ndarray | float:
    """q-bar = rho V^2 / 2 [Pa] from true airspeed [m/s] at pressure altitude [m]."""
    return scalar_or_array(0.5 * np.asarray(isa(h_p).density) * np.asarray(tas, dtype=float) ** 2)


def mach_from_tas(tas, h_p) -> np.ndarray | float:
    """Mach number [1] from true airspeed [m/s]."""
    return scalar_or_array(np.asarray(tas, dtype=float) / np.asarray(isa(h_p).speed_of_sound))


def tas_from_mach(mach, h_p) -> np.ndarray | float:
    """True airspeed [m/s] from Mach number."""
    return scalar_or_array(np.asarray(mach, dtype=float) * np.asarray(isa(h_p).speed_of_sound))


def eas_from_tas(tas, h_p) -> np.ndarray | float:
    """Equivalent airspeed V_e = V sqrt(rho/rho_0) [m/s] (report nomenclature)."""
    return scalar_or_array(np.asarray(tas, dtype=float) * np.sqrt(np.asarray(isa(h_p).density) / RHO0))


def tas_from_eas(eas, h_p) -> np.ndarray | float:
    """True airspeed [m/s] from equivalent airspeed [m/s]."""
    return scalar_or_array(np.asarray(eas, dtype=float) / np.sqrt(np.asarray(isa(h_p).density) / RHO0))


def impact_pressure_ratio(mach) -> np.ndarray | float:
    """q_c / p as a function of Mach: isentropic below Mach 1, Rayleigh pitot (normal shock) above."""
    m = np.abs(np.asarray(mach, dtype=float))
    sub = (1.0 + 0.2 * m**2) ** 3.5 - 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        sup = _RAYLEIGH * m**7 / np.maximum(7.0 * m**2 - 1.0, 1e-300) ** 2.5 - 1.0
    return scalar_or_array(np.where(m < 1.0, sub, sup))


def mach_from_impact_pressure_ratio(qc_over_p) -> np.ndarray | float:
    """Inverse of :func:`impact_pressure_ratio`: closed form below Mach 1, Newton iteration on Rayleigh above."""
    r = np.asarray(qc_over_p, dtype=float)
    with np.errstate(invalid="ignore"):
        m_sub = np.sqrt(5.0 * ((r + 1.0) ** (2.0 / 7.0) - 1.0))
    supersonic = r > 1.2**3.5 - 1.0  # q_c/p at Mach 1 = 0.8929
    if not np.any(supersonic):
        return scalar_or_array(m_sub)
    m = np.where(supersonic, m_sub, 1.0)  # the isentropic value overestimates: Newton descends monotonically
    for _ in range(50):
        k = 7.0 * m**2 - 1.0
        f = _RAYLEIGH * m**7 / k**2.5 - 1.0 - r
        df = _RAYLEIGH * m**6 * (14.0 * m**2 - 7.0) / k**3.5
        step = np.where(supersonic, f / df, 0.0)
        m = m - step
        if np.all(np.abs(step) < 1e-14 * m):
            break
    return scalar_or_array(np.where(supersonic, m, m_sub))


def impact_pressure(tas, h_p) -> np.ndarray | float:
    """Impact pressure q_c = p_t - p_s [Pa] that a perfect pitot-static probe measures at true airspeed [m/s]."""
    atm = isa(h_p)
    mach = np.asarray(tas, dtype=float) / np.asarray(atm.speed_of_sound)
    return scalar_or_array(np.asarray(atm.pressure) * np.asarray(impact_pressure_ratio(mach)))


def cas_from_impact_pressure(qc) -> np.ndarray | float:
    """Calibrated airspeed [m/s] for an impact pressure [Pa] (sea-level standard reference)."""
    m0 = np.asarray(mach_from_impact_pressure_ratio(np.asarray(qc, dtype=float) / P0))
    return scalar_or_array(A0 * m0)


def cas_from_tas(tas, h_p) -> np.ndarray | float:
    """Calibrated airspeed [m/s] (= indicated airspeed with no position error) from true airspeed [m/s]."""
    return cas_from_impact_pressure(impact_pressure(tas, h_p))


def tas_from_cas(cas, h_p) -> np.ndarray | float:
    """True airspeed [m/s] from calibrated (= indicated, no position error) airspeed [m/s]."""
    atm = isa(h_p)
    qc = P0 * np.asarray(impact_pressure_ratio(np.asarray(cas, dtype=float) / A0))
    mach = np.asarray(mach_from_impact_pressure_ratio(qc / np.asarray(atm.pressure)))
    return scalar_or_array(mach * np.asarray(atm.speed_of_sound))


def eas_from_cas(cas, h_p) -> np.ndarray | float:
    """Equivalent airspeed [m/s] from calibrated airspeed [m/s]."""
    return eas_from_tas(tas_from_cas(cas, h_p), h_p)


def cas_from_eas(eas, h_p) -> np.ndarray | float:
    """Calibrated airspeed [m/s] from equivalent airspeed [m/s]."""
    return cas_from_tas(tas_from_eas(eas, h_p), h_p)


def tas_from(speed, kind: str, h_p) -> np.ndarray | float:
    """True airspeed [m/s] from a speed [m/s] of ``kind`` 'tas', 'eas', 'cas' or 'ias' (no position error)."""
    kind = kind.lower()
    if kind == "tas":
        return scalar_or_array(np.asarray(speed, dtype=float) + 0.0 * np.asarray(isa(h_p).density))
    if kind == "eas":
        return tas_from_eas(speed, h_p)
    if kind in ("cas", "ias"):
        return tas_from_cas(speed, h_p)
    raise ValueError(f"airspeed kind {kind!r}: expected one of tas, eas, cas, ias")


def air_data(tas, h_p) -> dict[str, np.ndarray | float]:
    """Every air-data quantity of a perfect pitot-static system at true airspeed [m/s] and pressure altitude [m].

    Keys match the AirData record: static_pressure, total_pressure, impact_pressure, static_temperature,
    pressure_altitude, indicated_airspeed, calibrated_airspeed, equivalent_airspeed, true_airspeed, mach; plus
    density and dynamic_pressure.
    """
    atm = isa(h_p)
    tas = np.asarray(tas, dtype=float)
    qc = np.asarray(impact_pressure(tas, h_p))
    cas = np.asarray(cas_from_impact_pressure(qc))
    return {
        "static_pressure": atm.pressure,
        "total_pressure": scalar_or_array(np.asarray(atm.pressure) + qc),
        "impact_pressure": scalar_or_array(qc),
        "static_temperature": atm.temperature,
        "pressure_altitude": scalar_or_array(np.asarray(h_p, dtype=float) + 0.0 * qc),
        "indicated_airspeed": scalar_or_array(cas),
        "calibrated_airspeed": scalar_or_array(cas),
        "equivalent_airspeed": eas_from_tas(tas, h_p),
        "true_airspeed": scalar_or_array(tas + 0.0 * qc),
        "mach": scalar_or_array(tas / np.asarray(atm.speed_of_sound)),
        "density": atm.density,
        "dynamic_pressure": scalar_or_array(0.5 * np.asarray(atm.density) * tas**2),
    }
