"""The capability planner: can the TIFS simulate this aircraft, and over what envelope (AFFDL-TR-72-39, III and IV).

The report's stated purpose is "to give the reader the basic information for planning a TIFS experiment";
Sections III and IV work it out by hand for the Table 3.1 bomber. This module does the same analysis for any
model aircraft file and flight condition, with the project's physics and limits (it computes nothing the core
does not already define), by two methods side by side: ``report`` (the report's own simplifications, so its
worked examples check number by number) and ``trim`` (both airplanes trimmed in six degrees of freedom).

Public API::

    inputs = PlanInputs.load(model_file, condition_or_file, settings="planner.yaml")   # ConfigError on bad input
    report = plan(inputs, sections=None, with_trims=True)   # PlanReport: report["abrupt"]["p_dot_lower"].shown
    monte_carlo(inputs, report, ensemble=None, duration=None) -> dict;  verify(inputs, report) -> dict

Design notes (the sections, the sources, the reconstructions of the report's text): docs/planner.md.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from . import atmosphere, envelopes, hinge_moments, limits, signals, tifs_aero, transforms, trim, turbulence, units
from .aircraft import AircraftModel, load_aircraft
from .config import ConfigError, Section
from .servo import HYDRAULIC_CHANNELS, ServoConfig
from .servo import load_config as load_servo_config
from .units import DEG, FT, G0, KT

METHODS = ("report", "trim")
SECTIONS = (
    "speed_and_alpha",
    "flight_path",
    "trim_sideslip",
    "crosswind",
    "mismatch_steady",
    "pull_up",
    "level_turn",
    "abrupt",
    "cg_offset",
    "steady_roll",
    "normal_acceleration",
    "structural",
    "rice",
)
VSS_CHANNELS = tifs_aero.VSS_CONTROLS
_RHO0 = atmosphere.RHO0

# Names of the limits an edge can be set by (keys of every margins dict), with their report references.
LIMIT_LABELS: dict[str, str] = {
    "dlf_operational": "DLF operational limit +-35 deg (3.14)",
    "stall": "stall: alpha vs delta_z (3.15)",
    "buffet": "high-speed buffet: alpha vs delta_z (3.16)",
    "aft_fuselage": "aft-fuselage structure: C_L vs delta_z (3.17)",
    "max_speed": "V_max = 295 KEAS (3.18)",
    "fowler_flap": "Fowler flap vs V_e (3.19)",
    "min_speed": "operational limit 1.15 V_s (3.3.1)",
    "vertical_tail": "vertical-tail load ellipse (4.19)",
    "sfs_stall": "side-force-surface stall (3.22)",
    "load_factor": "75 % load-factor envelope (4.3.1)",
    "no_trim": "no trim solution",
    "search_end": "end of the search range",
}


def limit_label(key: str) -> str:
    """A readable name of a limit key (``travel.<control>`` and ``hinge_moment.<surface>`` included)."""
    if key in LIMIT_LABELS:
        return LIMIT_LABELS[key]
    kind, _, ch = key.partition(".")
    if kind == "travel":
        return f"{ch} travel (Table 4.1)"
    if kind == "hinge_moment":
        return f"{ch} hinge-moment limit (Table 4.1)"
    if kind == "model_travel":
        return f"model {ch} travel (model file)"
    if kind == "engage_hinge_moment":
        return f"{ch} hinge moment too high to engage (config/safety.yaml engage)"
    return key


# ---------------------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------------------
# display-only units (not config units): factor = SI value of one display unit
_DISPLAY_ONLY = {"h": 3600.0, "1/deg": 1.0 / DEG, "deg/g": DEG, "deg/s per ft/s": DEG}


def to_display(value: float, unit: str) -> float:
    """An SI value in a display unit (units.py names, plus h, 1/deg, deg/g, and deg/s per ft/s of gust)."""
    if unit in _DISPLAY_ONLY:
        return value / _DISPLAY_ONLY[unit]
    return units.from_si(value, unit)


@dataclass(frozen=True)
class Item:
    """One planner result. ``value`` is SI; ``unit`` the unit it is shown in (``shown``)."""

    key: str
    label: str
    value: float
    unit: str = "1"
    equation: str = ""
    limit: str = ""  # the governing limit (LIMIT_LABELS key) when the item is an edge
    note: str = ""

    @property
    def shown(self) -> float:
        return to_display(self.value, self.unit) if math.isfinite(self.value) else self.value

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "label": self.label,
            "value_si": _json_float(self.value),
            "value": _json_float(self.shown),
            "unit": self.unit,
            "equation": self.equation,
            "limit": self.limit,
            "limit_label": limit_label(self.limit) if self.limit else "",
            "note": self.note,
        }


@dataclass
class PlanSection:
    """One section of the plan: its items, tables (columns + rows, shown units), notes and figure data."""

    key: str
    title: str
    reference: str
    items: dict[str, Item] = field(default_factory=dict)
    tables: dict[str, dict[str, Any]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    error: str = ""

    def add(self, key: str, label: str, value: float, unit: str = "1", **kw: str) -> Item:
        it = Item(key, label, float(value), unit, **kw)
        self.items[key] = it
        return it

    def __getitem__(self, key: str) -> Item:
        return self.items[key]

    def to_dict(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "title": self.title,
            "reference": self.reference,
            "error": self.error,
            "items": {k: v.to_dict() for k, v in self.items.items()},
            "tables": _jsonable(self.tables),
            "notes": list(self.notes),
            "data": _jsonable(self.data),
        }


@dataclass
class PlanReport:
    """Everything ``tifs plan`` computes, by section (see the module doc)."""

    summary: dict[str, Any]
    sections: dict[str, PlanSection]
    warnings: list[str] = field(default_factory=list)

    def __getitem__(self, key: str) -> PlanSection:
        return self.sections[key]

    @property
    def errors(self) -> dict[str, str]:
        return {k: s.error for k, s in self.sections.items() if s.error}

    def to_dict(self) -> dict[str, Any]:
        return {
            "summary": _jsonable(self.summary),
            "warnings": list(self.warnings),
            "errors": self.errors,
            "sections": {k: s.to_dict() for k, s in self.sections.items()},
        }


def _json_float(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _jsonable(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (float, np.floating)):
        return _json_float(float(x))
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


# ---------------------------------------------------------------------------------------------------------
# Settings (config/planner.yaml)
# ---------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FlightPathOption:
    name: str
    configuration: dict[str, float]  # gear [1], fowler_flap [rad]
    source: str = ""


@dataclass(frozen=True)
class StructuralMode:
    name: str
    frequency: float  # [Hz]
    damping_ratio: float
    symmetric: bool
    source: str = ""


@dataclass(frozen=True)
class PlanSettings:
    """config/planner.yaml, SI (see the file for each value's meaning and source)."""

    speed_min: float
    speed_max: float
    sweep_points: int
    flight_path_options: tuple[FlightPathOption, ...]
    glide_slope: float
    figure_alpha: float
    beta_max: float
    crosswind_margin: float
    mismatch_model_file: str
    mismatch_model_airspeed: float  # EAS [m/s]
    maneuver_load_factor: float
    model_elevator_step: float
    structural_acceleration: float  # [g]
    structural_frequency: float
    frequency_min: float
    frequency_max: float
    modes: tuple[StructuralMode, ...]
    gust_sigma: float
    gust_scale_length: float
    rate_levels: tuple[float, ...]
    reference_case: dict[str, float]
    mc_ensemble: int
    mc_duration: float
    mc_seed: int
    verify_beyond: float
    verify_duration: float
    file: str = "<config>"

    def replace(self, **kw: Any) -> PlanSettings:
        import dataclasses

        return dataclasses.replace(self, **kw)


def load_settings(path: str | os.PathLike = "planner.yaml") -> PlanSettings:
    """Read config/planner.yaml (one-line ConfigError on any problem)."""
    sec = Section.open(path)
    oo = sec.section("one_to_one")
    speed_min = oo.si("speed_min", "speed", bounds=(0.0, None))
    speed_max = oo.si("speed_max", "speed")
    if not speed_max > speed_min:
        raise oo.error("speed_max", speed_max, f"a speed above speed_min = {speed_min:g} m/s")
    options = []
    raw_options = oo.raw("flight_path_options")
    if not isinstance(raw_options, list) or not raw_options:
        raise oo.error("flight_path_options", raw_options, "a non-empty list of {name, gear, fowler_flap}")
    for i, raw in enumerate(raw_options):
        s = Section(raw, sec.file, f"one_to_one.flight_path_options[{i}]")
        gear = s.choice("gear", ("up", "down"))
        options.append(
            FlightPathOption(
                s.text("name"),
                {
                    "gear": 1.0 if gear == "down" else 0.0,
                    "fowler_flap": s.si("fowler_flap", "angle", bounds=(0, 40), bounds_unit="deg"),
                },
                s.text("source", required=False, default=""),
            )
        )
        s.finish()
    ss = sec.section("sideslip")
    vm = sec.section("velocity_mismatch")
    dy = sec.section("dynamic")
    st = sec.section("structural")
    modes = []
    raw_modes = st.raw("modes")
    if not isinstance(raw_modes, list):
        raise st.error("modes", raw_modes, "a list of {name, frequency, damping_ratio, symmetric}")
    for i, raw in enumerate(raw_modes):
        s = Section(raw, sec.file, f"structural.modes[{i}]")
        modes.append(
            StructuralMode(
                s.text("name"),
                s.si("frequency", "frequency", bounds=(0.0, None)),
                s.number("damping_ratio", bounds=(0.0, 1.0)),
                s.flag("symmetric"),
                s.text("source", required=False, default=""),
            )
        )
        s.finish()
    gs = sec.section("gust")
    rc = gs.section("reference_case")
    mc = sec.section("monte_carlo")
    ve = sec.section("verify")
    levels = gs.array("rate_levels", "angular_rate")
    if not levels or not all(v > 0 for v in levels):
        raise gs.error("rate_levels", levels, "a non-empty list of positive rates")
    out = PlanSettings(
        speed_min=speed_min,
        speed_max=speed_max,
        sweep_points=oo.integer("sweep_points", bounds=(5, 400)),
        flight_path_options=tuple(options),
        glide_slope=oo.si("glide_slope", "angle", bounds=(-20, 20), bounds_unit="deg"),
        figure_alpha=ss.si("figure_alpha", "angle", bounds=(-10, 20), bounds_unit="deg"),
        beta_max=ss.si("beta_max", "angle", bounds=(0.5, 30), bounds_unit="deg"),
        crosswind_margin=ss.si("crosswind_perturbation_margin", "angle", bounds=(0, 10), bounds_unit="deg"),
        mismatch_model_file=vm.text("model_file", required=False, default="") or "",
        mismatch_model_airspeed=vm.si("model_airspeed", "speed", bounds=(0.0, None)),
        maneuver_load_factor=vm.si("maneuver_load_factor", "dimensionless", bounds=(1.0, 5.0)),
        model_elevator_step=dy.si("model_elevator_step", "angle", bounds=(0, 45), bounds_unit="deg"),
        structural_acceleration=st.si("acceleration", "dimensionless", bounds=(0.0, 5.0)),
        structural_frequency=st.si("frequency", "frequency", bounds=(0.0, None)),
        frequency_min=st.si("frequency_min", "frequency", bounds=(0.0, None)),
        frequency_max=st.si("frequency_max", "frequency", bounds=(0.0, None)),
        modes=tuple(modes),
        gust_sigma=gs.si("sigma", "speed", bounds=(0.0, None)),
        gust_scale_length=gs.si("scale_length", "length", bounds=(0.0, None)),
        rate_levels=tuple(levels),
        reference_case={
            "equivalent_airspeed": rc.si("equivalent_airspeed", "speed", bounds=(0.0, None)),
            "altitude": rc.si("altitude", "length"),
            "lift_ratio": rc.si("lift_ratio", "dimensionless", bounds=(0.0, None)),
            "omega_n": rc.si("omega_n", "inverse_time", bounds=(0.0, None)),
            "damping_ratio": rc.si("damping_ratio", "dimensionless", bounds=(0.0, 5.0)),
        },
        mc_ensemble=mc.integer("ensemble", bounds=(1, 4096)),
        mc_duration=mc.si("duration", "time", bounds=(0.0, None)),
        mc_seed=mc.integer("seed", bounds=(0, None)),
        verify_beyond=ve.si("beyond", "dimensionless", bounds=(0.0, 1.0)),
        verify_duration=ve.si("duration", "time", bounds=(0.0, None)),
        file=sec.file,
    )
    if not out.frequency_max > out.frequency_min > 0:
        raise st.error("frequency_max", out.frequency_max, "frequency_min < frequency_max")
    sec.finish()
    return out


# ---------------------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------------------
@dataclass
class PlanInputs:
    """The airplanes, the flight condition and every limit the plan uses (all SI).

    ``condition`` is the one-to-one flight condition (altitude, airspeed, gamma, the TIFS configuration: gear
    and Fowler flap); entries of ``condition.fixed`` are ignored where the plan matches alpha with the DLF.
    """

    tifs: AircraftModel
    model: AircraftModel
    condition: trim.FlightCondition
    settings: PlanSettings
    servos: ServoConfig
    envelope: envelopes.LoadFactorEnvelope
    sfs_stall_limit: float  # |delta_y - k beta| [rad] (config/safety.yaml)
    sfs_sideslip_factor: float
    mismatch_model: AircraftModel
    engage_hinge_moment_fraction: float = 1.0  # engage only below this fraction of each hinge-moment limit
    files: dict[str, str] = field(default_factory=dict)

    @classmethod
    def load(
        cls,
        model_file: str | os.PathLike,
        condition: trim.FlightCondition | str | os.PathLike,
        *,
        tifs_file: str | os.PathLike = tifs_aero.TIFS_FILE,
        settings: PlanSettings | str | os.PathLike = "planner.yaml",
        servos_file: str | os.PathLike = "servos.yaml",
        safety_file: str | os.PathLike = "safety.yaml",
        mismatch_model_file: str | os.PathLike | None = None,
    ) -> PlanInputs:
        """Load every input from its config file; ConfigError (exit 2) on any problem."""
        st = settings if isinstance(settings, PlanSettings) else load_settings(settings)
        cond = condition if isinstance(condition, trim.FlightCondition) else trim.load_condition(condition)
        model = load_aircraft(model_file)
        mm_file = mismatch_model_file or st.mismatch_model_file or model_file
        mismatch = load_aircraft(mm_file) if str(mm_file) != str(model_file) else model
        sec = Section.open(safety_file)
        env = envelopes.from_config(sec.section("load_factor_envelope"))
        sfs = sec.section("builtin").section("side_force_surface_stall")
        inputs = cls(
            tifs=load_aircraft(tifs_file),
            model=model,
            condition=cond,
            settings=st,
            servos=load_servo_config(servos_file),
            envelope=env,
            sfs_stall_limit=sfs.si("limit", "angle"),
            sfs_sideslip_factor=sfs.si("sideslip_factor", "dimensionless"),
            mismatch_model=mismatch,
            engage_hinge_moment_fraction=sec.section("engage").si("hinge_moment_fraction", "dimensionless"),
            files={
                "model": str(model_file),
                "mismatch_model": str(mm_file),
                "tifs": str(tifs_file),
                "settings": st.file,
                "servos": str(servos_file),
                "safety": str(safety_file),
            },
        )
        inputs.check()
        return inputs

    def check(self) -> None:
        for name, ac in (("model", self.model), ("mismatch model", self.mismatch_model)):
            if "elevator" not in ac.controls:
                raise ConfigError(ac.file, "controls.elevator", "<missing>", f"an elevator on the {name}")
        missing = [c for c in (*VSS_CHANNELS, "gear", "fowler_flap") if c not in self.tifs.controls]
        if missing:
            raise ConfigError(self.tifs.file, "controls", missing, "the six VSS controls, gear and fowler_flap")
        ve = self.equivalent_airspeed
        if not (math.isfinite(ve) and ve > 0):
            raise ConfigError("<condition>", "airspeed", self.condition.airspeed, "a positive airspeed")

    # -- derived ----------------------------------------------------------------------------------------
    @property
    def altitude(self) -> float:
        return float(self.condition.altitude)

    @property
    def true_airspeed(self) -> float:
        return float(self.condition.true_airspeed)

    @property
    def equivalent_airspeed(self) -> float:
        return float(atmosphere.eas_from_tas(self.true_airspeed, self.altitude))

    @property
    def dynamic_pressure(self) -> float:
        return 0.5 * _RHO0 * self.equivalent_airspeed**2

    @property
    def configuration(self) -> dict[str, float]:
        """The TIFS configuration of the condition: gear [1] and Fowler flap [rad]."""
        c = {"gear": 0.0, "fowler_flap": 0.0}
        c.update({k: v for k, v in self.condition.configuration.items() if k in c})
        return c

    def wing_loading_ratio(self, model: AircraftModel | None = None) -> float:
        """(W/S) / (W/S)_m, the factor of (3.9)-(3.11)."""
        m = model or self.model
        return (self.tifs.weight / self.tifs.wing_area) / (m.weight / m.wing_area)

    def tas(self, ve: float, h: float | None = None) -> float:
        return float(atmosphere.tas_from_eas(ve, self.altitude if h is None else h))


# ---------------------------------------------------------------------------------------------------------
# Aerodynamic helpers (thin wrappers of the aircraft model: no physics of their own)
# ---------------------------------------------------------------------------------------------------------
def coefficients(
    aircraft: AircraftModel,
    controls: Mapping[str, Any],
    *,
    tas,
    altitude,
    alpha=0.0,
    beta=0.0,
    p=0.0,
    q=0.0,
    r=0.0,
    thrust=None,
) -> dict[str, Any]:
    """Wind-axis C_L, C_D, C_Y (any force_axes), the fits' C_l, C_m, C_n, thrust [N], and body forces and moments
    about the c.g. [N, N m] (thrust included) of ``aircraft`` at a flow condition (SI in); unspecified controls
    default. Broadcasts over arrays (floats for scalar inputs)."""
    ctl = aircraft.default_controls()
    ctl.update(controls)
    fl = tifs_aero.flow(alpha=alpha, beta=beta, tas=tas, h_p=altitude, p=p, q=q, r=r)
    res = aircraft.aero(fl, ctl, thrust)
    qs = np.asarray(res.qbar, dtype=float) * aircraft.wing_area
    c = res.coefficients
    if "C_L" in c:
        cl, cd, cy = (np.asarray(c[k], dtype=float) for k in ("C_L", "C_D", "C_Y"))
    else:  # body-axis fits: rotate the aerodynamic force (thrust removed) to wind axes
        t = np.asarray(res.thrust, dtype=float)
        ct, st_ = math.cos(aircraft.thrust_incidence), math.sin(aircraft.thrust_incidence)
        aero_body = np.asarray(res.force_body, dtype=float) - transforms.vec3(t * ct, 0.0 * t, -t * st_)
        fw = transforms.apply(transforms.body_to_wind(alpha, beta), aero_body)
        cd, cy, cl = -fw[..., 0] / qs, fw[..., 1] / qs, -fw[..., 2] / qs
    out = {"C_L": cl, "C_D": cd, "C_Y": cy, **{k: np.asarray(c[k], dtype=float) for k in ("C_l", "C_m", "C_n")}}
    out.update(thrust=np.asarray(res.thrust, dtype=float), qbar=np.asarray(res.qbar, dtype=float), qS=qs)
    out = {k: (float(v) if np.ndim(v) == 0 else v) for k, v in out.items()}
    out["force"] = np.asarray(res.force_body, dtype=float)
    out["moment"] = np.asarray(res.moment_body, dtype=float)
    return out


def _root(fn: Callable[[float], float], lo: float, hi: float, *, x0: float | None = None, xtol=1e-12) -> float:
    """A root of ``fn`` in [lo, hi] (brentq), or by the secant method from ``x0`` if there is no sign change."""
    flo, fhi = fn(lo), fn(hi)
    if np.isfinite(flo) and np.isfinite(fhi) and flo * fhi <= 0:
        return float(optimize.brentq(fn, lo, hi, xtol=xtol))
    start = 0.5 * (lo + hi) if x0 is None else x0
    sol = optimize.root_scalar(fn, x0=start, x1=start + 0.01 * (hi - lo), method="secant", xtol=xtol)
    return float(sol.root) if sol.converged else math.nan


def pitch_trim(
    aircraft: AircraftModel,
    alpha: float,
    *,
    tas: float,
    altitude: float,
    q: float = 0.0,
    controls: Mapping[str, float] | None = None,
) -> tuple[float, float]:
    """(C_L, elevator [rad]) with the elevator trimming the pitching moment about the c.g. at ``alpha``.

    Section 3.3.1: "For trim, Table 3.1 gives C_m,m = 0 = -.31 - .013 alpha - .05 delta_e ... substituting for
    delta_e in the equation for C_L,m ... gives C_L,m,trim = 1.38 + .126 alpha". ``q`` [rad/s] adds the pitch
    rate of a pull-up (4.49).
    """
    base = dict(controls or {})

    def moment(de):
        return coefficients(aircraft, {**base, "elevator": de}, tas=tas, altitude=altitude, alpha=alpha, q=q)["moment"][
            1
        ]

    de = _root(moment, -60 * DEG, 60 * DEG, x0=0.0)
    return coefficients(aircraft, {**base, "elevator": de}, tas=tas, altitude=altitude, alpha=alpha, q=q)["C_L"], de


def lateral_trim(
    aircraft: AircraftModel,
    beta,
    *,
    alpha,
    tas: float,
    altitude: float,
    controls: Mapping[str, Any] | None = None,
    p=0.0,
    r=0.0,
) -> dict[str, Any]:
    """Aileron and rudder [rad] that zero the rolling and yawing moments about the c.g. (C_l = C_n = 0) at
    sideslip ``beta``, the other controls as given: the steady-sideslip trim of Sections 3.3.3 and 4.3.1 ("for
    trim sideslips ... C_l = C_n = 0"). Newton's method, vectorized over arrays of beta, alpha and controls.
    Returns aileron, rudder, C_Y and the largest residual moment [N m]."""
    base = dict(controls or {})
    shape = np.broadcast(np.asarray(beta), np.asarray(alpha), *(np.asarray(v) for v in base.values())).shape
    xa, xr = np.zeros(shape), np.zeros(shape)
    h = 1e-6

    def moments(a, rr):
        c = coefficients(
            aircraft, {**base, "aileron": a, "rudder": rr}, tas=tas, altitude=altitude, alpha=alpha, beta=beta, p=p, r=r
        )
        mom = np.broadcast_to(c["moment"], (*shape, 3))
        return mom[..., 0], mom[..., 2], c

    for _ in range(20):
        L, N, c = moments(xa, xr)
        La, Na, _ = moments(xa + h, xr)
        Lr, Nr, _ = moments(xa, xr + h)
        j00, j01, j10, j11 = (La - L) / h, (Lr - L) / h, (Na - N) / h, (Nr - N) / h
        det = j00 * j11 - j01 * j10
        da = -(j11 * L - j01 * N) / det
        dr = -(-j10 * L + j00 * N) / det
        xa, xr = xa + da, xr + dr
        if np.max(np.abs(da)) + np.max(np.abs(dr)) < 1e-13:
            break
    L, N, c = moments(xa, xr)
    cy = np.broadcast_to(np.asarray(c["C_Y"]), shape)
    res = float(np.max(np.abs(np.concatenate([np.ravel(L), np.ravel(N)]))))
    conv = (lambda x: float(x)) if not shape else (lambda x: np.array(x))
    return {"aileron": conv(xa), "rudder": conv(xr), "C_Y": conv(cy), "residual": res}


def dlf_for_lift(
    tifs: AircraftModel,
    lift_coefficient: float,
    *,
    alpha: float,
    tas: float,
    altitude: float,
    controls: Mapping[str, float] | None = None,
) -> float:
    """The direct-lift-flap deflection [rad] giving ``lift_coefficient`` at ``alpha`` from (3.12), the other
    controls as given (elevator 0 unless given: "C_L_delta_e can be neglected", Section 3.1). Beyond the
    stops the fit is extrapolated (up to +-80 deg) so that margins stay continuous; NaN if even that fails."""
    base = dict(controls or {})

    def err(dz):
        c = coefficients(tifs, {**base, "direct_lift_flap": dz}, tas=tas, altitude=altitude, alpha=alpha)
        return c["C_L"] - lift_coefficient

    lo, hi = -80 * DEG, 80 * DEG
    if err(lo) * err(hi) > 0:
        return math.nan
    return float(optimize.brentq(err, lo, hi, xtol=1e-12))


def throttle_for_thrust(aircraft: AircraftModel, thrust_n: float, *, tas: float, altitude: float) -> float:
    """Throttle [rad] giving ``thrust_n`` [N] from the thrust fit (3.21), extrapolated beyond the travel."""
    lo, hi = aircraft.controls["throttle"].travel
    span = hi - lo

    def err(x):
        return float(tifs_aero.thrust(x, tas, altitude, aircraft)) - thrust_n

    return _root(err, lo - span, hi + span, x0=0.5 * (lo + hi))


def eas_from_lift(aircraft: AircraftModel, lift_coefficient, *, load_factor=1.0, gamma=0.0):
    """V_e [m/s] at which ``lift_coefficient`` carries n W cos(gamma): Section 3.3.1's V_e = (295 (W/S)/C_L)^1/2."""
    cl = np.asarray(lift_coefficient, dtype=float)
    w = aircraft.weight * load_factor * math.cos(gamma)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(cl > 0, np.sqrt(2.0 * w / (_RHO0 * aircraft.wing_area * np.where(cl > 0, cl, 1.0))), np.nan)
    return float(out) if out.ndim == 0 else out


# ---------------------------------------------------------------------------------------------------------
# Margins (positive inside) and edges
# ---------------------------------------------------------------------------------------------------------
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


_FAILURES = (trim.TrimError, ValueError, ArithmeticError, np.linalg.LinAlgError)


@dataclass(frozen=True)
class Edge:
    """Where a one-parameter search leaves the envelope: the parameter value and the limit reached first."""

    value: float
    limit: str
    inside: bool = True  # False: the nominal point itself is outside (``limit`` lists what it violates)


def crossings(
    margins: Callable[[float], Mapping[str, float]],
    s0: float,
    end: float,
    n: int,
    *,
    xtol: float,
    stop_at_first: bool = False,
) -> tuple[dict[str, float], list[tuple[float, dict]]]:
    """Walk from ``s0`` to ``end`` on ``n`` steps; for every limit, the first value of the parameter where its
    margin falls below zero (refined by brentq), and the samples. A point whose margins cannot be computed
    (no trim) ends the walk with a ``no_trim`` crossing, located by bisection. ``stop_at_first`` ends the walk
    at the first interval with any crossing (for the expensive trim sweeps)."""
    cache: dict[float, dict] = {}

    def m(s):
        if s not in cache:
            cache[s] = {k: float(v) for k, v in margins(s).items()}
        return cache[s]

    out: dict[str, float] = {}
    samples = [(s0, m(s0))]
    grid = np.linspace(s0, end, n + 1)[1:]
    prev = s0
    failed = False
    for s in grid:
        try:
            ms = m(float(s))
        except _FAILURES:
            a, b = prev, float(s)
            for _ in range(7):  # 1/128 of a grid step: enough to place a failure, and failing trims are slow
                mid = 0.5 * (a + b)
                try:
                    m(mid)
                    a = mid
                except _FAILURES:
                    b = mid
            out.setdefault("no_trim", a)
            failed = True
            if a == prev:
                break
            s, ms = a, m(a)  # the last computable point: limits crossed before it still count
        samples.append((float(s), ms))
        pm = m(prev)
        for k, v in ms.items():
            if k in out:
                continue
            a_val = pm.get(k, math.nan)
            if not v >= 0.0 and a_val >= 0.0:
                if math.isfinite(v):
                    out[k] = float(optimize.brentq(lambda x, k=k: m(x)[k], prev, float(s), xtol=xtol))
                else:
                    out[k] = float(s)
        if failed or (stop_at_first and out):
            break
        prev = float(s)
    return out, samples


def edge_from(crossed: Mapping[str, float], s0: float, end: float) -> Edge:
    """The crossing nearest to ``s0`` (the governing limit), or the search end."""
    if not crossed:
        return Edge(end, "search_end")
    k = min(crossed, key=lambda key: abs(crossed[key] - s0))
    return Edge(crossed[k], k)


def find_edges(
    margins: Callable[[float], Mapping[str, float]],
    s0: float,
    lo: float,
    hi: float,
    n: int,
    *,
    xtol: float,
    stop_at_first: bool = False,
    guess: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Both edges of the envelope along a parameter from the nominal ``s0``: ``lower``/``upper`` Edges, the
    per-limit crossings of each side and the samples (sorted). ``guess`` (lower, upper), e.g. the report
    method's edges for a trim sweep, concentrates the grid there first (trims far outside the envelope fail,
    slowly); the search continues to ``lo``/``hi`` if nothing is crossed near the guess."""
    base = {k: float(v) for k, v in margins(s0).items()}
    bad = sorted(k for k, v in base.items() if not v >= 0.0)
    if bad:
        e = Edge(s0, ",".join(bad), inside=False)
        return {"lower": e, "upper": e, "lower_crossings": {}, "upper_crossings": {}, "samples": [(s0, base)]}
    n_side = max(2, n // 2)

    def side(end, g):
        near = end if g is None or not math.isfinite(g) else s0 + 1.3 * (g - s0)
        if (end - s0) * (near - s0) <= 0 or abs(near - s0) >= abs(end - s0):
            near = end
        c, smp = crossings(margins, s0, near, n_side, xtol=xtol, stop_at_first=stop_at_first)
        if c or near == end:
            return c, smp
        c2, smp2 = crossings(margins, near, end, n_side, xtol=xtol, stop_at_first=stop_at_first)
        return c2, smp + smp2

    down, s_down = side(lo, guess[0] if guess else None)
    up, s_up = side(hi, guess[1] if guess else None)
    samples = sorted({s: v for s, v in s_down + s_up}.items())
    return {
        "lower": edge_from(down, s0, lo),
        "upper": edge_from(up, s0, hi),
        "lower_crossings": down,
        "upper_crossings": up,
        "samples": samples,
    }


# ---------------------------------------------------------------------------------------------------------
# Trim helpers
# ---------------------------------------------------------------------------------------------------------
def model_condition(
    inputs: PlanInputs,
    ve: float,
    *,
    gamma: float | None = None,
    beta: float | None = None,
    load_factor: float | None = None,
    altitude: float | None = None,
) -> trim.FlightCondition:
    """A condition at equivalent airspeed ``ve`` (the plan's altitude unless given), straight flight."""
    c = inputs.condition
    return trim.FlightCondition(
        altitude=c.altitude if altitude is None else altitude,
        airspeed=ve,
        airspeed_kind="eas",
        gamma=c.gamma if gamma is None else gamma,
        beta=beta,
        load_factor=load_factor,
        name=f"{c.name or 'condition'} at {ve / KT:.1f} KEAS",
    )


def initial_from(tr: trim.TrimResult | None) -> dict[str, float] | None:
    """Starting values for :func:`.trim.trim` from a neighbouring trim (a warm start along a sweep)."""
    if tr is None:
        return None
    o = tr.outputs
    out = {k: float(o[k]) for k in ("theta", "alpha", "beta", "phi")}
    out.update({k: float(v) for k, v in tr.controls.items()})
    return out


def matched_trim(
    inputs: PlanInputs,
    ve: float,
    *,
    gamma: float | None = None,
    beta: float | None = None,
    load_factor: float | None = None,
    configuration: Mapping[str, float] | None = None,
    model: AircraftModel | None = None,
    near: tuple[trim.TrimResult, trim.TrimResult] | None = None,
) -> tuple[trim.TrimResult, trim.TrimResult]:
    """One-to-one trims: the model at ``ve`` (gamma, sideslip or load factor as given), then the TIFS at the
    same speed, flight path, alpha (and beta and bank, in a sideslip) with the DLF matching alpha (3.9-3.11).
    Without a sideslip the SFS is held at zero (wings-level straight flight). ``near`` warm-starts both trims.
    Raises TrimError."""
    m = model or inputs.model
    cond = model_condition(inputs, ve, gamma=gamma, beta=beta, load_factor=load_factor)
    mt = trim.require_converged(trim.trim(m, cond, initial=initial_from(near[0] if near else None)))
    cfg = dict(inputs.configuration if configuration is None else configuration)
    if beta is None:
        tc = cond.replace(alpha=mt.outputs["alpha"], configuration=cfg, fixed={"side_force_surface": 0.0})
    else:
        tc = cond.replace(alpha=mt.outputs["alpha"], beta=beta, bank=mt.outputs["phi"], configuration=cfg, fixed={})
    tt = trim.require_converged(trim.trim(inputs.tifs, tc, initial=initial_from(near[1] if near else None)))
    return mt, tt


class TrimSweep:
    """Matched (or TIFS-only) trims along one parameter, cached, each warm-started from the nearest one done."""

    def __init__(self, solve: Callable[..., Any]):
        self.solve = solve
        self.done: dict[float, Any] = {}

    def __call__(self, s: float):
        if s not in self.done:
            near = self.done[min(self.done, key=lambda k: abs(k - s))] if self.done else None
            self.done[s] = self.solve(s, near)
        return self.done[s]


def tifs_trim_at(
    inputs: PlanInputs,
    ve: float,
    alpha: float,
    *,
    gamma: float = 0.0,
    load_factor: float | None = None,
    configuration: Mapping[str, float] | None = None,
    near: trim.TrimResult | None = None,
) -> trim.TrimResult:
    """The TIFS trimmed at ``ve`` and ``alpha`` (DLF solved, SFS at zero), wings level, optionally in a pull-up."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    cond = model_condition(inputs, ve, gamma=gamma, load_factor=load_factor).replace(
        alpha=alpha, configuration=cfg, fixed={"side_force_surface": 0.0}
    )
    return trim.require_converged(trim.trim(inputs.tifs, cond, initial=initial_from(near)))


@dataclass(frozen=True)
class OperatingPoint:
    """A TIFS flight state for the dynamic analyses (Section 4.4): flow and every control [SI]."""

    label: str
    alpha: float
    tas: float
    altitude: float
    controls: dict[str, float]
    beta: float = 0.0
    lift_coefficient: float = math.nan  # C_L,trim of (4.26), (4.27)

    @property
    def qbar(self) -> float:
        return float(atmosphere.dynamic_pressure(self.tas, self.altitude))

    @property
    def equivalent_airspeed(self) -> float:
        return float(atmosphere.eas_from_tas(self.tas, self.altitude))

    def coefficients(self, aircraft: AircraftModel, **override: float) -> dict[str, Any]:
        return coefficients(
            aircraft,
            {**self.controls, **override},
            tas=self.tas,
            altitude=self.altitude,
            alpha=self.alpha,
            beta=self.beta,
        )


def report_operating_point(inputs: PlanInputs) -> OperatingPoint:
    """The one-to-one trim as the report builds it (Section 4.4.1): alpha matched to the model's, the DLF from
    the lift (3.12) with the elevator at zero, the throttle from the drag balance of level flight (or the
    condition's gamma), everything else zero."""
    tas, h, gamma = inputs.true_airspeed, inputs.altitude, inputs.condition.gamma
    cfg = inputs.configuration
    cl = inputs.tifs.weight * math.cos(gamma) / (inputs.dynamic_pressure * inputs.tifs.wing_area)
    alpha = _model_alpha_for_lift(inputs, cl / inputs.wing_loading_ratio(), tas=tas)
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=tas, altitude=h, controls=cfg)
    ctl = {**inputs.tifs.default_controls(), **cfg, "direct_lift_flap": dz, "elevator": 0.0}
    c = coefficients(inputs.tifs, ctl, tas=tas, altitude=h, alpha=alpha)
    thrust = c["C_D"] * c["qS"] + inputs.tifs.weight * math.sin(gamma)
    ctl["throttle"] = throttle_for_thrust(inputs.tifs, thrust, tas=tas, altitude=h)
    return OperatingPoint("report method", alpha, tas, h, ctl, lift_coefficient=cl)


def trim_operating_point(tr: trim.TrimResult, label: str = "6-DOF trim") -> OperatingPoint:
    o = tr.outputs
    return OperatingPoint(
        label, o["alpha"], o["airspeed"], o["altitude"], dict(tr.controls), o["beta"], tr.coefficients["C_L"]
    )


def _model_alpha_for_lift(
    inputs: PlanInputs, cl_model: float, *, tas: float, model: AircraftModel | None = None, q: float = 0.0
) -> float:
    """The model's angle of attack at which its pitch-trimmed C_L equals ``cl_model``."""
    m = model or inputs.model

    def err(a):
        return pitch_trim(m, a, tas=tas, altitude=inputs.altitude, q=q)[0] - cl_model

    return _root(err, -20 * DEG, 30 * DEG, x0=2 * DEG, xtol=1e-12)


def _fit_line(alpha: np.ndarray, cl: np.ndarray) -> tuple[float, float]:
    """C_L = a + b alpha (alpha in rad): the report's linear trim lines (3.3.1, 4.4.3, 4.5.2)."""
    b, a = np.polyfit(np.asarray(alpha, float), np.asarray(cl, float), 1)
    return float(a), float(b)


def _line_text(a: float, b: float) -> str:
    return f"{a:.3f} {'+' if b >= 0 else '-'} {abs(b) * DEG:.4f} alpha_deg"


# ---------------------------------------------------------------------------------------------------------
# Section 3.3.1: range in V and alpha, one-to-one
# ---------------------------------------------------------------------------------------------------------
def _report_lift_point(inputs: PlanInputs, alpha: float, *, tas: float, configuration, model=None, ratio=None):
    """The report's one-to-one point at ``alpha``: model pitch-trimmed C_L, TIFS C_L through W/S (3.11 without
    T_zW), the speed it flies at (1 g), the DLF of (3.12) and the margins."""
    m = model or inputs.model
    clm, dem = pitch_trim(m, alpha, tas=tas, altitude=inputs.altitude)
    cl = (ratio or inputs.wing_loading_ratio(m)) * clm
    ve = eas_from_lift(inputs.tifs, cl, gamma=inputs.condition.gamma)
    if not math.isfinite(ve):
        raise ValueError(f"no positive lift at alpha = {alpha / DEG:.2f} deg")
    v = inputs.tas(ve)
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=v, altitude=inputs.altitude, controls=configuration)
    point = {"alpha": alpha, "C_L_model": clm, "elevator_model": dem, "C_L": cl, "ve": ve, "delta_z": dz}
    return point, lift_margins(inputs, alpha=alpha, delta_z=dz, lift_coefficient=cl, ve=ve, configuration=configuration)


def speed_and_alpha_range(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.3.1: the range in V and alpha of one-to-one, unaccelerated flight.

    Report method: along the model's trim line C_L,m(alpha) (elevator trimming C_m), the TIFS lift C_L =
    (W/S)/(W/S)_m C_L,m (3.11) is produced with the DLF at the same alpha (3.12), at the speed V_e = (2 W cos
    gamma/(rho_0 S C_L))^1/2; the edges are where the first of (3.14)-(3.19) or 1.15 V_s is reached.
    Trim method: both airplanes trimmed in 6 DOF at each V_e, alpha matched (3.9)-(3.11) with the DLF.
    """
    sec = PlanSection("speed_and_alpha", "Range in V and alpha, one-to-one unaccelerated flight", "Section 3.3.1")
    st = inputs.settings
    cfg = inputs.configuration
    ratio = inputs.wing_loading_ratio()
    tas0, ve0 = inputs.true_airspeed, inputs.equivalent_airspeed
    cl0 = inputs.tifs.weight * math.cos(inputs.condition.gamma) / (inputs.dynamic_pressure * inputs.tifs.wing_area)
    alpha0 = _model_alpha_for_lift(inputs, cl0 / ratio, tas=tas0)
    points: dict[float, dict] = {}

    def margins(a):
        p, mg = _report_lift_point(inputs, a, tas=tas0, configuration=cfg, ratio=ratio)
        points[a] = p
        return mg

    res = find_edges(margins, alpha0, alpha0 - 15 * DEG, alpha0 + 15 * DEG, 2 * st.sweep_points, xtol=1e-7)
    lo, hi = res["lower"], res["upper"]
    a_grid = np.linspace(lo.value, hi.value, 25) if lo.inside else np.array([alpha0 - DEG, alpha0 + DEG])
    clm = np.array([pitch_trim(inputs.model, a, tas=tas0, altitude=inputs.altitude)[0] for a in a_grid])
    am, bm = _fit_line(a_grid, clm)
    sec.add("W_S_ratio", "(W/S) / (W/S)_m", ratio, equation="(3.9)-(3.11)")
    sec.add("model_line_intercept", "model trim line C_L,m = a + b alpha: a", am, equation="3.3.1")
    sec.add("model_line_slope", "model trim line: b", bm, "1/deg", equation="3.3.1")
    sec.add("tifs_line_intercept", "TIFS line C_L,TIFS,trim = a + b alpha: a", ratio * am, equation="(3.11)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * bm, "1/deg", equation="(3.11)")
    sec.add("lift_coefficient", "C_L,TIFS at the condition (1 g)", cl0, equation="(3.11)")
    sec.add("alpha_trim", "alpha at the condition (report method)", alpha0, "deg")
    p0 = _report_lift_point(inputs, alpha0, tas=tas0, configuration=cfg, ratio=ratio)[0]
    sec.add(
        "delta_z_trim", "delta_z at the condition (report method, delta_e = 0)", p0["delta_z"], "deg", equation="(3.12)"
    )
    for name, e, vlabel in (("alpha_min", lo, "ve_max"), ("alpha_max", hi, "ve_min")):
        sec.add(
            name,
            f"{'lowest' if name == 'alpha_min' else 'highest'} alpha (report method)",
            e.value,
            "deg",
            limit=e.limit,
            equation="(3.14)-(3.19)",
        )
        ve = eas_from_lift(
            inputs.tifs,
            ratio * pitch_trim(inputs.model, e.value, tas=tas0, altitude=inputs.altitude)[0],
            gamma=inputs.condition.gamma,
        )
        sec.add(
            vlabel,
            f"{'highest' if vlabel == 've_max' else 'lowest'} V_e (report method)",
            ve,
            "kt",
            limit=e.limit,
            equation="V_e = (295 (W/S)/C_L)^1/2",
        )
    for side in ("lower", "upper"):
        for k, v in res[f"{side}_crossings"].items():
            sec.data.setdefault(f"report_{side}_crossings_deg", {})[k] = v / DEG
    sec.data["report_line"] = {"alpha_deg": (a_grid / DEG).tolist(), "C_L": (ratio * clm).tolist()}
    sec.data["figure_3_2"] = lift_chart(inputs, cfg)
    sec.data["report_points"] = [
        {
            "alpha_deg": a / DEG,
            "C_L": p["C_L"],
            "C_L_model": p["C_L_model"],
            "ve_kt": p["ve"] / KT,
            "delta_z_deg": p["delta_z"] / DEG,
        }
        for a, p in sorted(points.items())
    ]
    sec.notes.append(
        "Report method: T_zW and C_L_delta_e neglected (3.3.1, 'as suggested on page 40'); 6-DOF trims include "
        "the TIFS elevator's lift (.012/deg), which lowers the DLF needed and moves the aft-fuselage edge."
    )
    if inputs.condition.fixed:
        sec.notes.append("the condition's fixed controls are not used here: the DLF is solved to match alpha")
    if not with_trims:
        return sec
    # the six-degree-of-freedom trims along V_e
    trims = TrimSweep(lambda ve, near: matched_trim(inputs, ve, near=near))

    def trim_margins_at(ve):
        return trim_margins(inputs, trims(ve)[1])

    tres = find_edges(
        trim_margins_at,
        ve0,
        st.speed_min,
        st.speed_max,
        st.sweep_points // 2,
        xtol=0.01 * KT,
        stop_at_first=True,
        guess=(sec.items["ve_min"].value, sec.items["ve_max"].value),
    )
    tlo, thi = tres["lower"], tres["upper"]
    sec.add("ve_min_trim", "lowest V_e (6-DOF trims)", tlo.value, "kt", limit=tlo.limit)
    sec.add("ve_max_trim", "highest V_e (6-DOF trims)", thi.value, "kt", limit=thi.limit)
    for name, e in (("alpha_max_trim", tlo), ("alpha_min_trim", thi)):
        a = trims(e.value)[0].outputs["alpha"] if e.limit != "no_trim" else math.nan
        sec.add(
            name,
            f"alpha at {'lowest' if name == 'alpha_max_trim' else 'highest'} V_e (6-DOF trims)",
            a,
            "deg",
            limit=e.limit,
        )
    if ve0 in trims.done:
        mt, tt = trims(ve0)
        sec.add("delta_z_trim_6dof", "delta_z at the condition (6-DOF trim)", tt.controls["direct_lift_flap"], "deg")
        sec.add("elevator_trim_6dof", "TIFS elevator at the condition (6-DOF trim)", tt.controls["elevator"], "deg")
        sec.add("alpha_trim_6dof", "alpha at the condition (6-DOF trim)", tt.outputs["alpha"], "deg")
        sec.data["trim_at_condition"] = {"model": mt.to_dict(), "tifs": tt.to_dict()}
        em = engage_margins(inputs, tt)
        for k, v in em.items():
            sec.add(
                f"{k}_fraction",
                f"{k.partition('.')[2]} |hinge moment| / limit at the condition",
                inputs.engage_hinge_moment_fraction - v,
                equation="engage condition (Section VIII)",
            )
        # where the TIFS can still be engaged (the hinge-moment engage condition at the trim): a narrower range
        # than it can be flown in once engaged, since the report's range is flown from an engaged trim
        eres = find_edges(
            lambda ve: engage_margins(inputs, trims(ve)[1]),
            ve0,
            tlo.value,
            thi.value,
            8,
            xtol=0.01 * KT,
            stop_at_first=True,
        )
        for name, e in (("ve_min_engage", eres["lower"]), ("ve_max_engage", eres["upper"])):
            sec.add(
                name,
                f"{'lowest' if 'min' in name else 'highest'} V_e at which the VSS can be engaged",
                e.value,
                "kt",
                limit=e.limit if e.limit != "search_end" else "",
            )
    sec.data["trim_points"] = [
        {
            "ve_kt": ve / KT,
            "alpha_deg": mt.outputs["alpha"] / DEG,
            "C_L": tt.coefficients["C_L"],
            "delta_z_deg": tt.controls["direct_lift_flap"] / DEG,
            "elevator_deg": tt.controls["elevator"] / DEG,
            "throttle_deg": tt.controls["throttle"] / DEG,
            "margins": trim_margins(inputs, tt),
        }
        for ve, (mt, tt) in sorted(trims.done.items())
    ]
    return sec


# ---------------------------------------------------------------------------------------------------------
# Section 3.3.2: range in flight-path angle (Figure 3.4)
# ---------------------------------------------------------------------------------------------------------
def _gamma_from_thrust(thrust_coefficient: float, drag_coefficient: float, lift_coefficient: float) -> float:
    """(3.23): tan gamma = (T/(q-bar S) - C_D) / C_L."""
    return math.atan2(thrust_coefficient - drag_coefficient, lift_coefficient)


def flight_path_point(inputs: PlanInputs, ve: float, configuration: Mapping[str, float]) -> dict[str, float]:
    """The TIFS and model flight-path range at one speed (3.23): the model pitch-trimmed at its lift, the TIFS at
    the model's alpha with the DLF of (3.12), thrust at the ends of each throttle's travel."""
    h, v = inputs.altitude, inputs.tas(ve)
    q = 0.5 * _RHO0 * ve**2
    m, t = inputs.model, inputs.tifs
    clm = m.weight / (q * m.wing_area)
    alpha = _model_alpha_for_lift(inputs, clm, tas=v)
    _, dem = pitch_trim(m, alpha, tas=v, altitude=h)
    cm = coefficients(m, {"elevator": dem}, tas=v, altitude=h, alpha=alpha)
    cl = t.weight / (q * t.wing_area)
    dz = dlf_for_lift(t, cl, alpha=alpha, tas=v, altitude=h, controls=configuration)
    ct = coefficients(t, {**configuration, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=alpha)
    out = {
        "ve": ve,
        "alpha": alpha,
        "delta_z": dz,
        "C_L": cl,
        "C_D": ct["C_D"],
        "C_L_model": clm,
        "C_D_model": cm["C_D"],
    }
    for who, ac, cd, c_l in (("tifs", t, ct["C_D"], cl), ("model", m, cm["C_D"], clm)):
        lo, hi = ac.controls["throttle"].travel
        for end, thr in (("min", lo), ("max", hi)):
            tq = float(tifs_aero.thrust(thr, v, h, ac)) / (q * ac.wing_area)
            out[f"gamma_{who}_{end}"] = _gamma_from_thrust(tq, cd, c_l)
            out[f"thrust_coefficient_{who}_{end}"] = tq
    fowler_ok = configuration.get("fowler_flap", 0.0) <= float(limits.fowler_flap_max_deflection(ve)) + 1e-9
    if not fowler_ok or not math.isfinite(dz) or abs(dz) > limits.DLF_OPERATIONAL_LIMIT:
        for end in ("min", "max"):
            out[f"gamma_tifs_{end}"] = math.nan
    return out


def approach_point(inputs: PlanInputs) -> dict[str, float]:
    """The nominal approach point of Section 3.3.2 (the condition's speed on the glide slope, the first
    flight-path option's configuration): thrust coefficients T/(q-bar S) = C_L tan gamma + C_D of both airplanes
    and the TIFS throttle that holds the glide slope."""
    st = inputs.settings
    cfg = st.flight_path_options[0].configuration
    ve = inputs.equivalent_airspeed
    p = flight_path_point(inputs, ve, cfg)
    g = st.glide_slope
    v, h = inputs.tas(ve), inputs.altitude
    q = 0.5 * _RHO0 * ve**2
    tq = p["C_L"] * math.tan(g) + p["C_D"]
    tqm = p["C_L_model"] * math.tan(g) + p["C_D_model"]
    throttle = throttle_for_thrust(inputs.tifs, tq * q * inputs.tifs.wing_area, tas=v, altitude=h)
    return {
        **p,
        "gamma": g,
        "thrust_coefficient": tq,
        "thrust_coefficient_model": tqm,
        "throttle": throttle,
        "tas": v,
        "qbar": q,
        "configuration": dict(cfg),
    }


def flight_path_range(inputs: PlanInputs) -> PlanSection:
    """Section 3.3.2 and Figure 3.4: the range of gamma at each trim speed for each TIFS gear/Fowler-flap option,
    against the model's, and the speed up to which a full-throttle go-around can be matched."""
    sec = PlanSection("flight_path", "Range in flight-path angle, one-to-one", "Section 3.3.2, Figure 3.4, (3.23)")
    st = inputs.settings
    ves = np.linspace(st.speed_min, min(st.speed_max, limits.MAX_EQUIVALENT_AIRSPEED), st.sweep_points)
    ve0 = inputs.equivalent_airspeed
    curves = []
    for opt in st.flight_path_options:
        pts = [flight_path_point(inputs, float(ve), opt.configuration) for ve in ves]
        curves.append({"name": opt.name, "configuration": opt.configuration, "points": pts})
        p0 = flight_path_point(inputs, ve0, opt.configuration)
        tag = f"[{opt.name}]"
        sec.add(
            f"gamma_min[{opt.name}]",
            f"TIFS gamma_min at the condition {tag}",
            p0["gamma_tifs_min"],
            "deg",
            equation="(3.23)",
        )
        sec.add(
            f"gamma_max[{opt.name}]",
            f"TIFS gamma_max at the condition {tag}",
            p0["gamma_tifs_max"],
            "deg",
            equation="(3.23)",
        )

        def go_around(ve, cfg=opt.configuration):
            p = flight_path_point(inputs, ve, cfg)
            return p["gamma_tifs_max"] - p["gamma_model_max"]

        vals = [go_around(float(ve)) for ve in ves]
        up_to = math.nan
        for (v1, g1), (v2, g2) in zip(zip(ves, vals, strict=True), zip(ves[1:], vals[1:], strict=True), strict=False):
            if v2 < ve0:
                continue
            if g1 >= 0 > g2 or (g1 >= 0 and not math.isfinite(g2)):
                up_to = float(optimize.brentq(go_around, v1, v2, xtol=1e-4)) if math.isfinite(g2) else float(v1)
                break
        sec.add(
            f"go_around_matched_up_to[{opt.name}]",
            f"full-throttle go-around matched up to {tag}",
            up_to,
            "kt",
            note="NaN: matched over the whole sweep above the condition, or not at the condition",
        )
    p0 = flight_path_point(inputs, ve0, st.flight_path_options[0].configuration)
    sec.add("gamma_model_min", "model gamma_min at the condition (idle)", p0["gamma_model_min"], "deg")
    sec.add("gamma_model_max", "model gamma_max at the condition (full throttle)", p0["gamma_model_max"], "deg")
    ap = approach_point(inputs)
    sec.add("glide_slope", "approach glide slope", ap["gamma"], "deg")
    sec.add("approach_lift_coefficient", "TIFS C_L,trim on the approach", ap["C_L"], equation="C_L = W/(q-bar S)")
    sec.add("approach_drag_coefficient", "TIFS C_D on the approach", ap["C_D"], equation="(3.13)")
    sec.add(
        "thrust_coefficient",
        "TIFS T/(q-bar S) on the glide slope",
        ap["thrust_coefficient"],
        equation="C_L tan gamma + C_D",
    )
    sec.add(
        "thrust_coefficient_model",
        "model T_m/(q-bar S_m) on the glide slope",
        ap["thrust_coefficient_model"],
        equation="C_L,m tan gamma + C_D,m",
    )
    sec.add("approach_throttle", "TIFS throttle on the glide slope", ap["throttle"], "deg", equation="(3.21)")
    lo, hi = inputs.tifs.controls["throttle"].travel
    sec.add(
        "approach_throttle_fraction",
        "TIFS throttle on the glide slope, fraction of travel",
        (ap["throttle"] - lo) / (hi - lo),
    )
    sec.data["curves"] = curves
    sec.data["approach"] = ap
    sec.notes.append(
        "gamma from (3.23) with C_L = W/(q-bar S) and C_D of (3.13) at the matched alpha and delta_z; an option is "
        "left out (NaN) where its Fowler flap exceeds (3.19) or the DLF needed exceeds 35 deg."
    )
    return sec


# ---------------------------------------------------------------------------------------------------------
# Section 3.3.3: trim sideslip (Figure 3.3) and the crosswind (3.28)-(3.30)
# ---------------------------------------------------------------------------------------------------------
_SFS_GRID = 361  # points of the delta_y grid of a side-force curve


@dataclass(frozen=True)
class SideForcePoint:
    """Where the TIFS flies at a sideslip: flow and the controls held (the DLF etc.); SI."""

    alpha: float
    tas: float
    altitude: float
    qbar: float
    controls: dict[str, float]


def side_force_curve(inputs: PlanInputs, point: SideForcePoint, beta: float) -> dict[str, np.ndarray]:
    """The TIFS side force at ``beta`` with the SFS over its travel, aileron and rudder trimming C_l = C_n = 0
    (the C_Y,TRIM of Figure 3.3: (3.22), (4.16), (4.17)). Arrays over the delta_y grid."""
    lo, hi = _travel(inputs, "side_force_surface")
    dy = np.linspace(lo, hi, _SFS_GRID)
    lt = lateral_trim(
        inputs.tifs,
        beta,
        alpha=point.alpha,
        tas=point.tas,
        altitude=point.altitude,
        controls={**point.controls, "side_force_surface": dy},
    )
    return {"delta_y": dy, "C_Y": lt["C_Y"], "rudder": lt["rudder"], "aileron": lt["aileron"]}


def side_force_range(inputs: PlanInputs, point: SideForcePoint, beta: float, *, bounds=None) -> dict[str, float]:
    """The smallest and largest trimmed C_Y at ``beta`` (and the delta_y giving them) with the SFS within
    ``bounds`` [rad] (default: travel): the SFS-stall capability of Figure 3.3."""
    c = side_force_curve(inputs, point, beta)
    ok = (
        np.ones_like(c["delta_y"], dtype=bool)
        if bounds is None
        else (c["delta_y"] >= bounds[0]) & (c["delta_y"] <= bounds[1])
    )
    cy = np.where(ok, c["C_Y"], np.nan)
    i_max, i_min = int(np.nanargmax(cy)), int(np.nanargmin(cy))
    return {
        "C_Y_max": float(cy[i_max]),
        "delta_y_max": float(c["delta_y"][i_max]),
        "C_Y_min": float(cy[i_min]),
        "delta_y_min": float(c["delta_y"][i_min]),
    }


def sideslip_controls(inputs: PlanInputs, point: SideForcePoint, beta: float, required_cy: float) -> dict[str, float]:
    """SFS, rudder and aileron [rad] of the steady sideslip giving ``required_cy``, on the unstalled branch of
    the side-force curve (clipped at its extremes when the side force is out of reach), and the capability
    margin min(C_Y,max - C_Y, C_Y - C_Y,min)."""
    c = side_force_curve(inputs, point, beta)
    cy = c["C_Y"]
    i_min, i_max = int(np.argmin(cy)), int(np.argmax(cy))
    a, b = sorted((i_min, i_max))
    branch = slice(a, b + 1)
    order = np.argsort(cy[branch])
    x = np.clip(required_cy, cy[i_min], cy[i_max])
    out = {
        k: float(np.interp(x, cy[branch][order], c[v][branch][order]))
        for k, v in (("side_force_surface", "delta_y"), ("rudder", "rudder"), ("aileron", "aileron"))
    }
    out["capability_margin"] = float(min(cy[i_max] - required_cy, required_cy - cy[i_min]))
    return out


def sideslip_margins(inputs: PlanInputs, point: SideForcePoint, beta: float, required_cy: float) -> dict[str, float]:
    """Every limit of a steady sideslip needing side force ``required_cy``: SFS stall (the C_Y capability of
    Figure 3.3), SFS travel and hinge moment, the vertical-tail ellipse (4.19) at the trimmed rudder, rudder
    travel and hinge moment, aileron hinge moment."""
    ctl = sideslip_controls(inputs, point, beta, required_cy)
    m = {"sfs_stall": ctl["capability_margin"]}
    dy_req, rudder, aileron = ctl["side_force_surface"], ctl["rudder"], ctl["aileron"]
    q, al = point.qbar, point.alpha
    for ch, val in (("side_force_surface", dy_req), ("rudder", rudder), ("aileron", aileron)):
        lo, hi = _travel(inputs, ch)
        m[f"travel.{ch}"] = min(val - lo, hi - val)
        hlo, hhi = hinge_limits(inputs, ch, qbar=q, alpha=al)
        m[f"hinge_moment.{ch}"] = min(val - hlo, hhi - val)
    ratio = limits.vertical_tail_load_ratio(beta, rudder, 0.0, 0.0, point.tas, q)
    m["vertical_tail"] = 1.0 - float(ratio)
    return m


def _sideslip_point(inputs: PlanInputs, alpha: float, ap: Mapping[str, Any]) -> SideForcePoint:
    ctl = {**ap["configuration"], "direct_lift_flap": ap["delta_z"]}
    return SideForcePoint(alpha, ap["tas"], inputs.altitude, ap["qbar"], ctl)


def model_sideslip(inputs: PlanInputs, beta: float, ap: Mapping[str, Any], model: AircraftModel | None = None):
    """The model's steady sideslip trim (C_l = C_n = 0, Table 3.1): its C_Y,m (3.26)."""
    m = model or inputs.model
    _, dem = pitch_trim(m, ap["alpha"], tas=ap["tas"], altitude=inputs.altitude)
    return lateral_trim(m, beta, alpha=ap["alpha"], tas=ap["tas"], altitude=inputs.altitude, controls={"elevator": dem})


def required_side_force(inputs: PlanInputs, beta: float, ap: Mapping[str, Any]) -> float:
    """(3.24): C_Y = T/(q-bar S) sin beta + (W/S)/(W/S)_m (C_Y,m - T_m/(q-bar_m S_m) sin beta_m), beta_m = beta."""
    cym = model_sideslip(inputs, beta, ap)["C_Y"]
    sb = math.sin(beta)
    return ap["thrust_coefficient"] * sb + inputs.wing_loading_ratio() * (cym - ap["thrust_coefficient_model"] * sb)


def _beta_limits(inputs, point, required: Callable[[float], float], bmax: float) -> dict[str, Any]:
    res = find_edges(lambda b: sideslip_margins(inputs, point, b, required(b)), 0.0, -bmax, bmax, 24, xtol=1e-6)
    return res


def trim_sideslip_range(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.3.3: the trim-sideslip range of a one-to-one simulation: the side force (3.24)-(3.27) against
    the TIFS's trimmed side-force capability (Figure 3.3), the vertical tail (4.19), (4.20) and the SFS, rudder
    and aileron limits; at the approach point of Section 3.3.2."""
    sec = PlanSection(
        "trim_sideslip",
        "Range in trim sideslip, one-to-one",
        "Section 3.3.3, Figure 3.3, (3.24)-(3.27), (4.19), (4.20)",
    )
    st = inputs.settings
    ap = approach_point(inputs)
    h = 1.0 * DEG
    ms = model_sideslip(inputs, h, ap)
    sec.add("model_rudder_per_beta", "model delta_r,trim / beta_m", ms["rudder"] / h, equation="C_l,m = C_n,m = 0")
    sec.add("model_aileron_per_beta", "model delta_a,trim / beta_m", ms["aileron"] / h, equation="C_l,m = C_n,m = 0")
    sec.add("model_side_force_slope", "model C_Y,m,trim per beta_m", ms["C_Y"] / h, "1/deg", equation="(3.26)")
    slope = required_side_force(inputs, h, ap) / h
    sec.add("required_side_force_slope", "TIFS C_Y needed per beta", slope, "1/deg", equation="(3.25), (3.27)")
    bmax = st.beta_max
    required = lambda b: required_side_force(inputs, b, ap)  # noqa: E731
    for tag, alpha in (("", ap["alpha"]), ("_figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        res = _beta_limits(inputs, point, required, bmax)
        where = "at the trim alpha" if not tag else f"at alpha = {st.figure_alpha / DEG:g} deg (Figure 3.3)"
        for side, sign in (("upper", "+"), ("lower", "-")):
            e = res[side]
            sec.add(
                f"beta_{'max' if side == 'upper' else 'min'}{tag}",
                f"trim sideslip limit {sign} {where}",
                e.value,
                "deg",
                limit=e.limit,
            )
        for k in (
            "sfs_stall",
            "vertical_tail",
            "hinge_moment.side_force_surface",
            "travel.rudder",
            "hinge_moment.rudder",
        ):
            v = res["upper_crossings"].get(k, math.nan)
            sec.add(f"beta[{k}]{tag}", f"beta where {limit_label(k)} is reached, {where}", v, "deg", limit=k)
        bt = res["upper_crossings"].get("vertical_tail", math.nan)
        if math.isfinite(bt):
            k_r = sideslip_controls(inputs, point, bt, required(bt))["rudder"] / bt
            sec.add(
                f"rudder_per_beta_at_tail_limit{tag}", f"delta_r/beta at the fin limit, {where}", k_r, equation="(4.19)"
            )
        sec.data[f"crossings{tag}_deg"] = {
            s: {k: v / DEG for k, v in res[f"{s}_crossings"].items()} for s in ("lower", "upper")
        }
    sec.add("alpha", "TIFS alpha at the approach point", ap["alpha"], "deg")
    q = ap["qbar"]
    sec.add(
        "tail_limit_4_20",
        "vertical-tail trim-sideslip limit 1010/q-bar (4.20)",
        float(limits.vertical_tail_trim_sideslip_limit(q)),
        "deg",
        equation="(4.20)",
    )
    # Figure 3.3 curves
    betas = np.linspace(-bmax, bmax, 49)
    fig = {"beta_deg": (betas / DEG).tolist(), "required": [required(b) for b in betas]}
    for tag, alpha in (("trim_alpha", ap["alpha"]), ("figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        hb = hinge_limits(inputs, "side_force_surface", qbar=q, alpha=alpha)
        rng = [side_force_range(inputs, point, b) for b in betas]
        rng_h = [side_force_range(inputs, point, b, bounds=hb) for b in betas]
        zero = [
            float(
                lateral_trim(
                    inputs.tifs,
                    b,
                    alpha=alpha,
                    tas=point.tas,
                    altitude=inputs.altitude,
                    controls={**point.controls, "side_force_surface": 0.0},
                )["C_Y"]
            )
            for b in betas
        ]
        fig[tag] = {
            "alpha_deg": alpha / DEG,
            "C_Y_max": [r["C_Y_max"] for r in rng],
            "C_Y_min": [r["C_Y_min"] for r in rng],
            "C_Y_max_hinge": [r["C_Y_max"] for r in rng_h],
            "C_Y_min_hinge": [r["C_Y_min"] for r in rng_h],
            "C_Y_sfs_zero": zero,
        }
    sec.data["figure_3_3"] = fig
    if with_trims:
        trims = TrimSweep(
            lambda b, near: matched_trim(
                inputs,
                inputs.equivalent_airspeed,
                gamma=st.glide_slope,
                beta=b,
                configuration=ap["configuration"],
                near=near,
            )
        )
        tres = find_edges(
            lambda b: trim_margins(inputs, trims(b)[1]),
            0.0,
            -bmax,
            bmax,
            12,
            xtol=1e-5,
            stop_at_first=True,
            guess=(sec.items["beta_min"].value, sec.items["beta_max"].value),
        )
        for side in ("upper", "lower"):
            e = tres[side]
            sec.add(
                f"beta_{'max' if side == 'upper' else 'min'}_trim",
                f"trim sideslip limit ({side}, 6-DOF trims)",
                e.value,
                "deg",
                limit=e.limit,
            )
        e = tres["upper"]
        if e.limit not in ("no_trim", "search_end"):
            mt, tt = trims(e.value)
            sec.add("model_bank_at_beta_max_trim", "model bank at that sideslip (6-DOF trim)", mt.outputs["phi"], "deg")
            sec.add(
                "rudder_at_beta_max_trim", "TIFS rudder at that sideslip (6-DOF trim)", tt.controls["rudder"], "deg"
            )
            sec.add(
                "sfs_at_beta_max_trim",
                "TIFS SFS at that sideslip (6-DOF trim)",
                tt.controls["side_force_surface"],
                "deg",
            )
    sec.notes.append(
        "C_Y,TRIM (Figure 3.3) is the side force with aileron and rudder trimming C_l = C_n = 0 (4.16), (4.17); "
        "'SFS stall' is its extreme over the SFS travel. The report draws Figure 3.3 at alpha = 5 deg; both that "
        "and the approach alpha are computed."
    )
    return sec


def crosswind_limits(inputs: PlanInputs) -> PlanSection:
    """Section 3.3.3, crosswind simulation: the largest crab sideslip of the TIFS flying wings level in still air
    ((3.28) with mu = 0: C_Y = T/(q-bar S) sin beta), the crosswind it represents, the largest bank after the
    decrab ((3.30): sin mu = q-bar S C_Y,max,beta=0 / (m g cos gamma)) and the model's decrab bank (3.29)."""
    sec = PlanSection(
        "crosswind", "Crosswind simulation: crab sideslip and decrab bank", "Section 3.3.3, (3.28)-(3.30)"
    )
    st = inputs.settings
    ap = approach_point(inputs)
    tq, g, v = ap["thrust_coefficient"], ap["gamma"], ap["tas"]
    for tag, alpha in (("", ap["alpha"]), ("_figure_alpha", st.figure_alpha)):
        point = _sideslip_point(inputs, alpha, ap)
        where = "at the trim alpha" if not tag else f"at alpha = {st.figure_alpha / DEG:g} deg"
        res = _beta_limits(inputs, point, lambda b: tq * math.sin(b), st.beta_max)
        e = res["upper"]
        sec.add(
            f"beta_max{tag}",
            f"largest crab sideslip, wings level, {where}",
            e.value,
            "deg",
            limit=e.limit,
            equation="(3.28), mu = 0",
        )
        rres = _beta_limits(inputs, point, lambda b: -tq * math.sin(b), st.beta_max)
        rev = rres["upper"]
        sec.add(
            f"beta_max_thrust_sign_reversed{tag}",
            f"the same with T_yW of the opposite sign, {where}",
            rev.value,
            "deg",
            limit=rev.limit,
            note="the report's reading of Figure 3.3 (see the module doc)",
        )
        for k in ("sfs_stall", "vertical_tail", "hinge_moment.side_force_surface"):
            sec.add(
                f"beta[{k}]{tag}",
                f"crab sideslip where {limit_label(k)} is reached, {where}",
                res["upper_crossings"].get(k, math.nan),
                "deg",
                limit=k,
            )
            sec.add(
                f"beta_thrust_sign_reversed[{k}]{tag}",
                f"the same, T_yW of the opposite sign, {where}",
                rres["upper_crossings"].get(k, math.nan),
                "deg",
                limit=k,
            )
        sec.add(
            f"crosswind_max{tag}",
            f"largest crosswind, {where}",
            v * math.sin(e.value),
            "kt",
            equation="y_dot = V_m sin beta",
        )
        b_m = max(e.value - st.crosswind_margin, 0.0)
        sec.add(
            f"crosswind_with_margin{tag}",
            f"crosswind keeping +-{st.crosswind_margin / DEG:g} deg for perturbations, {where}",
            v * math.sin(b_m),
            "kt",
        )
        hb = hinge_limits(inputs, "side_force_surface", qbar=ap["qbar"], alpha=alpha)
        r0 = side_force_range(inputs, point, 0.0, bounds=hb)
        cy_max = min(r0["C_Y_max"], -r0["C_Y_min"])
        sin_mu = ap["qbar"] * inputs.tifs.wing_area * cy_max / (inputs.tifs.weight * math.cos(g))
        sec.add(f"side_force_max_beta0{tag}", f"C_Y,max at beta = 0 (SFS stall or hinge moment), {where}", cy_max)
        sec.add(f"sin_mu_max{tag}", f"(sin mu_m)_max, {where}", sin_mu, equation="(3.30)")
        sec.add(
            f"mu_max{tag}",
            f"largest bank after the decrab, {where}",
            math.asin(min(sin_mu, 1.0)),
            "deg",
            equation="(3.30)",
        )
    # the model's bank for a wing-down decrab at beta_m: (3.28) with C_l,m = C_n,m = 0
    m = inputs.model
    qsm = ap["qbar"] * m.wing_area

    def model_bank(beta):
        cym = model_sideslip(inputs, beta, ap)["C_Y"]
        t_yw = -ap["thrust_coefficient_model"] * qsm * math.sin(beta)
        return math.asin(-(t_yw + qsm * cym) / (m.weight * math.cos(g)))

    h = 1.0 * DEG
    sec.add("model_bank_per_beta", "model decrab bank mu_m / beta_m", model_bank(h) / h, equation="(3.28), (3.29)")
    b = sec.items["beta_max"].value
    sec.add("model_bank_for_beta_max", "model bank for a decrab of the largest crab sideslip", model_bank(b), "deg")
    sec.notes.append(
        "(3.20): T_yW = -T sin beta, so a wings-level crab needs C_Y = +T/(q-bar S) sin beta: the SFS must also "
        "balance the thrust's side component, and the limit lies inside the C_Y = 0 limit of Section 3.4."
    )
    return sec


# ---------------------------------------------------------------------------------------------------------
# Sections 3.4, 4.5: velocity not matched
# ---------------------------------------------------------------------------------------------------------
def alpha_range_at_lift(
    inputs: PlanInputs,
    lift_coefficient: float,
    alpha0: float,
    *,
    ve: float,
    load_factor: float = 1.0,
    configuration=None,
) -> dict[str, Any]:
    """The angle-of-attack range over which the TIFS holds ``lift_coefficient`` (report method: the DLF of (3.12)
    at each alpha, delta_e = 0), from ``alpha0``: Figure 3.2 read along a horizontal line (3.46)."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    v = inputs.tas(ve)

    def margins(a):
        dz = dlf_for_lift(inputs.tifs, lift_coefficient, alpha=a, tas=v, altitude=inputs.altitude, controls=cfg)
        return lift_margins(
            inputs,
            alpha=a,
            delta_z=dz,
            lift_coefficient=lift_coefficient,
            ve=ve,
            configuration=cfg,
            load_factor=load_factor,
        )

    return find_edges(margins, alpha0, alpha0 - 15 * DEG, alpha0 + 15 * DEG, 30, xtol=1e-7)


def alpha_range_trim(
    inputs: PlanInputs,
    alpha0: float,
    *,
    ve: float,
    load_factor: float | None = None,
    configuration=None,
    guess: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """The same with 6-DOF TIFS trims at each alpha (wings level, in a pull-up at ``load_factor``); ``guess``:
    the report method's edges (see :func:`find_edges`)."""
    sweep = TrimSweep(
        lambda a, near: tifs_trim_at(inputs, ve, a, load_factor=load_factor, configuration=configuration, near=near)
    )
    n = 1.0 if load_factor is None else load_factor
    res = find_edges(
        lambda a: trim_margins(inputs, sweep(a), load_factor=n),
        alpha0,
        alpha0 - 12 * DEG,
        alpha0 + 12 * DEG,
        16,
        xtol=1e-6,
        stop_at_first=True,
        guess=guess,
    )
    res["trims"] = sweep
    return res


@dataclass
class MismatchCase:
    """The velocity-mismatch case of Section 3.4: model trim at V_m, TIFS trim at V with theta matched."""

    model_trim: trim.TrimResult
    ve: float  # TIFS [m/s]
    tas: float
    model_tas: float
    lift_coefficient: float  # TIFS C_L,trim = W/(q-bar S) (3.46, thrust neglected)
    alpha: float  # TIFS alpha = theta_m (level)
    delta_z: float  # report method
    thrust_coefficient: float

    @property
    def speed_factor(self) -> float:
        """V_m / V - 1 of (3.39)-(3.44), (4.42)-(4.53)."""
        return self.model_tas / self.tas - 1.0


def mismatch_case(inputs: PlanInputs) -> MismatchCase:
    st = inputs.settings
    mm = inputs.mismatch_model
    mt = trim.require_converged(
        trim.trim(mm, model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0).replace(name="model, mismatched"))
    )
    ve = inputs.equivalent_airspeed
    v = inputs.tas(ve)
    q = 0.5 * _RHO0 * ve**2
    cl = inputs.tifs.weight / (q * inputs.tifs.wing_area)
    alpha = mt.outputs["theta"]  # level flight: theta = alpha
    dz = dlf_for_lift(inputs.tifs, cl, alpha=alpha, tas=v, altitude=inputs.altitude, controls=inputs.configuration)
    c = coefficients(
        inputs.tifs, {**inputs.configuration, "direct_lift_flap": dz}, tas=v, altitude=inputs.altitude, alpha=alpha
    )
    return MismatchCase(mt, ve, v, mt.outputs["airspeed"], cl, alpha, dz, c["C_D"])


def mismatch_steady(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 3.4: attitude matching with velocity not matched, steady flight. The TIFS matches theta at its own
    speed; the new rates of climb and headings it can follow are set by its alpha and beta ranges at that speed
    (3.43)-(3.46)."""
    sec = PlanSection(
        "mismatch_steady", "Attitude matching with velocity not matched: steady flight", "Section 3.4, (3.39)-(3.46)"
    )
    st = inputs.settings
    mc = mismatch_case(inputs)
    mt = mc.model_trim
    k = mc.speed_factor
    sec.add("model_airspeed", "model equivalent airspeed", st.mismatch_model_airspeed, "kt")
    sec.add("model_lift_coefficient", "model C_L,m,trim", mt.coefficients["C_L"])
    sec.add("model_alpha", "model alpha_m,trim = theta_m,trim (level)", mt.outputs["alpha"], "deg")
    sec.add("speed_ratio", "V_m / V", mc.model_tas / mc.tas)
    sec.add("tifs_lift_coefficient", "TIFS C_L,trim = W/(q-bar S)", mc.lift_coefficient, equation="(3.46)")
    sec.add("tifs_alpha", "TIFS alpha,trim for theta matched", mc.alpha, "deg", equation="(3.1)")
    sec.add("delta_z_trim", "TIFS delta_z,trim (report method)", mc.delta_z, "deg", equation="(3.12)")
    res = alpha_range_at_lift(inputs, mc.lift_coefficient, mc.alpha, ve=mc.ve)
    lo, hi = res["lower"], res["upper"]
    sec.add("alpha_min", "TIFS alpha_min (report method)", lo.value, "deg", limit=lo.limit, equation="Figure 3.2")
    sec.add("alpha_max", "TIFS alpha_max (report method)", hi.value, "deg", limit=hi.limit, equation="Figure 3.2")
    ap = {
        "alpha": mc.alpha,
        "tas": mc.tas,
        "qbar": 0.5 * _RHO0 * mc.ve**2,
        "delta_z": mc.delta_z,
        "configuration": inputs.configuration,
    }
    point = _sideslip_point(inputs, mc.alpha, ap)
    tq = mc.thrust_coefficient
    cases = (
        ("", point, lambda b: 0.0, "C_Y = 0 (thrust neglected)"),
        ("_thrust", point, lambda b: tq * math.sin(b), "C_Y = T/(q-bar S) sin beta"),
        (
            "_figure_alpha",
            _sideslip_point(inputs, st.figure_alpha, ap),
            lambda b: 0.0,
            f"C_Y = 0 at alpha = {st.figure_alpha / DEG:g} deg (Figure 3.3)",
        ),
    )
    for tag, pt, req, what in cases:
        r = _beta_limits(inputs, pt, req, st.beta_max)
        e = r["upper"]
        sec.add(f"beta_max{tag}", f"TIFS |beta|_max, {what}", e.value, "deg", limit=e.limit, equation="(3.45)")
        for lim in ("sfs_stall", "vertical_tail", "hinge_moment.side_force_surface"):
            sec.add(
                f"beta[{lim}]{tag}",
                f"beta where {limit_label(lim)} is reached, {what}",
                r["upper_crossings"].get(lim, math.nan),
                "deg",
                limit=lim,
            )
    beta0, beta_t = sec["beta_max"], sec["beta_max_thrust"]
    if abs(k) < 1e-6:
        sec.notes.append("velocity matched (V_m = V): no flight-path or heading limit from (3.43), (3.44)")
        return sec
    sec.add("speed_factor", "(V_m/V - 1)", k)
    sec.add("chi_m_max", "|Delta chi_m|_max", beta0.value / abs(k), "deg", limit=beta0.limit, equation="(3.43)")
    sec.add(
        "chi_m_max_thrust",
        "|Delta chi_m|_max, thrust side force included",
        beta_t.value / abs(k),
        "deg",
        limit=beta_t.limit,
        equation="(3.43)",
    )
    sec.add("gamma_m_min", "Delta gamma_m,min", -(hi.value - mc.alpha) / k, "deg", limit=hi.limit, equation="(3.44)")
    sec.add("gamma_m_max", "Delta gamma_m,max", -(lo.value - mc.alpha) / k, "deg", limit=lo.limit, equation="(3.44)")
    sec.add(
        "gamma_m_min_report_form",
        "-alpha_max/(V_m/V - 1) (the report's figure)",
        -hi.value / k,
        "deg",
        note="the report's Delta gamma uses alpha_max, not alpha_max - alpha_trim",
    )
    sec.add("gamma_m_max_report_form", "-alpha_min/(V_m/V - 1) (the report's figure)", -lo.value / k, "deg")
    if with_trims:
        tt = tifs_trim_at(inputs, mc.ve, mc.alpha, gamma=0.0)
        sec.add("delta_z_trim_6dof", "TIFS delta_z,trim (6-DOF trim)", tt.controls["direct_lift_flap"], "deg")
        sec.add("elevator_trim_6dof", "TIFS elevator (6-DOF trim)", tt.controls["elevator"], "deg")
        tr = alpha_range_trim(inputs, mc.alpha, ve=mc.ve, guess=(lo.value, hi.value))
        sec.add("alpha_min_trim", "TIFS alpha_min (6-DOF trims)", tr["lower"].value, "deg", limit=tr["lower"].limit)
        sec.add("alpha_max_trim", "TIFS alpha_max (6-DOF trims)", tr["upper"].value, "deg", limit=tr["upper"].limit)
        sec.add(
            "gamma_m_min_trim",
            "Delta gamma_m,min (6-DOF trims)",
            -(tr["upper"].value - mc.alpha) / k,
            "deg",
            limit=tr["upper"].limit,
        )
        sec.add(
            "gamma_m_max_trim",
            "Delta gamma_m,max (6-DOF trims)",
            -(tr["lower"].value - mc.alpha) / k,
            "deg",
            limit=tr["lower"].limit,
        )
    sec.data["alpha_crossings_deg"] = {
        s: {kk: v / DEG for kk, v in res[f"{s}_crossings"].items()} for s in ("lower", "upper")
    }
    return sec


def pull_up(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 4.5.2: a sustained pull-up (and push-over) with velocity not matched. The TIFS matches the model's
    normal acceleration ((4.46), (4.48): C_L = n C_L,trim) and attitude; its alpha falls as the flight path
    steepens until a lift limit is met: gamma_m,max = (V_m/V - 1)^-1 (alpha_m - alpha) (4.47)."""
    sec = PlanSection("pull_up", "Pull-up with velocity not matched", "Section 4.5.2, (4.47)-(4.50)")
    st = inputs.settings
    mc = mismatch_case(inputs)
    k = mc.speed_factor
    mm = inputs.mismatch_model
    n = st.maneuver_load_factor
    loads = np.linspace(1.0, n + 0.1, 5)
    mts = [
        trim.require_converged(
            trim.trim(mm, model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0, load_factor=float(x)))
        )
        for x in loads
    ]
    a, b = _fit_line([t.outputs["alpha"] for t in mts], [t.coefficients["C_L"] for t in mts])
    sec.add("model_line_intercept", "model C_L,m = a + b alpha_m in pull-ups: a", a, equation="(4.49), (4.50)")
    sec.add("model_line_slope", "model pull-up line: b", b, "1/deg", equation="(4.50)")
    ratio = mc.lift_coefficient / mt_cl if (mt_cl := mts[0].coefficients["C_L"]) else math.nan
    sec.add("lift_ratio", "C_L,trim / C_L,m,trim", ratio, equation="(4.48)")
    sec.add("tifs_line_intercept", "TIFS C_L = a + b alpha_m: a", ratio * a, equation="(4.48)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * b, "1/deg", equation="(4.48)")
    for tag, nn in (("", n), ("_push_over", 2.0 - n)):
        mtn = trim.require_converged(
            trim.trim(mm, model_condition(inputs, st.mismatch_model_airspeed, gamma=0.0, load_factor=nn))
        )
        am = mtn.outputs["alpha"]
        cl = nn * mc.lift_coefficient
        res = alpha_range_at_lift(inputs, cl, am, ve=mc.ve, load_factor=nn)
        e = res["lower"] if nn > 1 else res["upper"]
        gm = (am - e.value) / k
        what = "pull-up" if nn > 1 else "push-over"
        sec.add(f"load_factor{tag}", f"{what} load factor", nn, "g")
        sec.add(f"model_lift{tag}", f"model C_L,m in the {what}", mtn.coefficients["C_L"])
        sec.add(f"model_alpha{tag}", f"model alpha_m in the {what}", am, "deg")
        sec.add(f"tifs_lift{tag}", f"TIFS C_L in the {what}", cl, equation="(4.48)")
        sec.add(
            f"tifs_alpha_limit{tag}", f"TIFS alpha at the limit ({what}, report method)", e.value, "deg", limit=e.limit
        )
        sec.add(f"gamma_m_max{tag}", f"gamma_m reached ({what})", gm, "deg", limit=e.limit, equation="(4.47)")
        rate = G0 * (nn - 1.0) / mc.model_tas
        sec.add(
            f"duration{tag}",
            f"seconds of sustained {what}",
            gm / rate,
            "s",
            limit=e.limit,
            equation="gamma_m,max / (g (n - 1) / V_m)",
        )
        nlo, nhi = inputs.envelope.limits(
            mc.ve, limits.DLF_OPERATIONAL_LIMIT if nn > 1 else -limits.DLF_OPERATIONAL_LIMIT
        )
        sec.add(
            f"envelope_margin{tag}", f"load-factor envelope margin at {nn:g} g", float(min(nhi - nn, nn - nlo)), "g"
        )
        if with_trims:
            tr = alpha_range_trim(inputs, am, ve=mc.ve, load_factor=nn, guess=(res["lower"].value, res["upper"].value))
            et = tr["lower"] if nn > 1 else tr["upper"]
            sec.add(
                f"tifs_alpha_limit_trim{tag}",
                f"TIFS alpha at the limit ({what}, 6-DOF trims)",
                et.value,
                "deg",
                limit=et.limit,
            )
            sec.add(
                f"gamma_m_max_trim{tag}",
                f"gamma_m reached ({what}, 6-DOF trims)",
                (am - et.value) / k,
                "deg",
                limit=et.limit,
            )
            sec.add(
                f"duration_trim{tag}",
                f"seconds of sustained {what} (6-DOF trims)",
                (am - et.value) / k / rate,
                "s",
                limit=et.limit,
            )
    return sec


def level_turn(inputs: PlanInputs, pull: PlanSection | None = None, steady: PlanSection | None = None) -> PlanSection:
    """Section 4.5.3: a coordinated level turn with velocity not matched. Heading is matched, so the TIFS
    sideslips: chi_m = (V_m/V - 1)^-1 (beta_m - beta) n (4.53), limited by the SFS (C_Y ~ 0 in the coordinated
    turn) and, through (4.51) (beta - beta_m) = (alpha_m - alpha) cot phi_m, by the DLF limit of 4.5.2."""
    sec = PlanSection("level_turn", "Level turn with velocity not matched", "Section 4.5.3, (4.51)-(4.53)")
    st = inputs.settings
    mc = mismatch_case(inputs)
    k = mc.speed_factor
    n = st.maneuver_load_factor
    pull = pull or pull_up(inputs, with_trims=False)
    steady = steady or mismatch_steady(inputs, with_trims=False)
    phi = math.acos(1.0 / n)
    sec.add("load_factor", "turn load factor", n, "g")
    sec.add("bank", "bank angle phi_m = arccos(1/n)", phi, "deg")
    beta = steady["beta_max"].value
    chi_sfs = abs(beta) * n / abs(k)
    sec.add("beta_max", "TIFS |beta|_max (C_Y = 0, coordinated turn)", beta, "deg", limit=steady["beta_max"].limit)
    sec.add(
        "chi_m_max_sfs",
        "chi_m,max from the sideslip limit",
        chi_sfs,
        "deg",
        limit=steady["beta_max"].limit,
        equation="(4.53)",
    )
    for tag, what in (("", "at the trim alpha"), ("_figure_alpha", "at the Figure 3.3 alpha")):
        b_stall = steady[f"beta[sfs_stall]{tag}"].value
        sec.add(
            f"chi_m_max_sfs_stall{tag}",
            f"chi_m,max from SFS stall alone, {what}",
            abs(b_stall) * n / abs(k),
            "deg",
            limit="sfs_stall",
            equation="(4.53)",
        )
    da = pull["gamma_m_max"].value * k  # (alpha_m - alpha)_max of the pull-up at the same load factor
    sec.add(
        "alpha_difference_max",
        "(alpha_m - alpha)_max from the pull-up analysis",
        da,
        "deg",
        limit=pull["gamma_m_max"].limit,
    )
    db = da / math.tan(phi)
    sec.add(
        "beta_difference_max",
        "(beta - beta_m)_max = (alpha_m - alpha)_max cot phi_m",
        db,
        "deg",
        limit=pull["gamma_m_max"].limit,
        equation="(4.51)",
    )
    chi_dlf = abs(db) * n / abs(k)
    sec.add(
        "chi_m_max_dlf",
        "chi_m,max from the DLF limit",
        chi_dlf,
        "deg",
        limit=pull["gamma_m_max"].limit,
        equation="(4.53)",
    )
    if chi_sfs <= chi_dlf:
        chi, lim = chi_sfs, steady["beta_max"].limit
    else:
        chi, lim = chi_dlf, pull["gamma_m_max"].limit
    sec.add("chi_m_max", "chi_m,max (the smaller)", chi, "deg", limit=lim)
    rate = G0 * math.tan(phi) / mc.model_tas
    sec.add("turn_rate", "model turn rate g tan(phi)/V_m", rate, "deg/s")
    sec.add("duration", "seconds in the turn", chi / rate, "s", limit=lim)
    return sec


# ---------------------------------------------------------------------------------------------------------
# Section 4.4: dynamic motion
# ---------------------------------------------------------------------------------------------------------
_PRIMARY = {
    "throttle": ("n_x", "Delta n_xW", "g"),
    "side_force_surface": ("n_y", "Delta n_yW", "g"),
    "direct_lift_flap": ("n_z", "Delta n_zW", "g"),
    "direct_lift_flap@envelope": ("n_z", "Delta n_zW within the lift envelope", "g"),
    "aileron": ("p_dot", "p-dot", "deg/s^2"),
    "elevator": ("q_dot", "q-dot", "deg/s^2"),
    "rudder": ("r_dot", "r-dot", "deg/s^2"),
}
_RESPONSES = ("n_x", "n_y", "n_z", "p_dot", "q_dot", "r_dot")


def responses(aircraft: AircraftModel, op: OperatingPoint, **override: float) -> np.ndarray:
    """Wind-axis specific forces n_xW, n_yW, n_zW [g] (aerodynamics and thrust, (4.21)) and body angular
    accelerations p-dot, q-dot, r-dot [rad/s^2] (I omega-dot = M, rates zero) at ``op`` with controls changed."""
    c = op.coefficients(aircraft, **override)
    t, a, b = c["thrust"], op.alpha, op.beta
    qs = c["qS"]
    fw = np.array(
        [
            t * math.cos(a) * math.cos(b) - qs * c["C_D"],
            qs * c["C_Y"] - t * math.cos(a) * math.sin(b),
            -qs * c["C_L"] - t * math.sin(a),
        ]
    )
    omega_dot = np.linalg.solve(aircraft.inertia, c["moment"])
    return np.concatenate([fw / aircraft.weight, omega_dot])


def abrupt_accelerations(inputs: PlanInputs, op: OperatingPoint) -> list[dict[str, Any]]:
    """(4.21): each TIFS control moved from its trim to the limit available at ``op`` (travel, hinge moment,
    DLF operational limit, SFS stall), the resulting abrupt accelerations (all six: the coupling the report
    neglects is in the same rows) and the time to get there at the Table 4.1 rates. The DLF appears twice: to
    +-35 deg as the report moves it, and within the lift envelope at the trim alpha (``direct_lift_flap@envelope``,
    :func:`dlf_lift_envelope`: stall, buffet and the aft-fuselage line, which the safety trip checks against the
    command before alpha changes)."""
    rows = []
    base = responses(inputs.tifs, op)
    for ch in (
        "throttle",
        "side_force_surface",
        "direct_lift_flap",
        "direct_lift_flap@envelope",
        "aileron",
        "elevator",
        "rudder",
    ):
        name, ch = ch, ch.partition("@")[0]
        u0 = op.controls[ch]
        ref = u0 if ch == "elevator" else 0.0
        if name.endswith("@envelope"):
            (lo, llim), (hi, hlim) = dlf_lift_envelope(inputs, op)
        else:
            (lo, llim), (hi, hlim) = available_range(
                inputs, ch, qbar=op.qbar, alpha=op.alpha, reference=ref, beta=op.beta
            )
        row = {"control": name, "trim": u0, "lower": lo, "lower_limit": llim, "upper": hi, "upper_limit": hlim}
        for end, u in (("lower", lo), ("upper", hi)):
            d = responses(inputs.tifs, op, **{ch: u}) - base
            row[f"{end}_response"] = dict(zip(_RESPONSES, d.tolist(), strict=True))
        if ch in inputs.servos.hydraulic:
            p = inputs.servos.hydraulic[ch]
            rates = (float(p.rate_no_load), float(p.rate_design_load))
        else:
            rates = (float(inputs.servos.drive[ch].rate_limit),) * 2
        row["time_no_load"] = max(abs(hi - u0), abs(u0 - lo)) / rates[0]
        row["time_design_load"] = max(abs(hi - u0), abs(u0 - lo)) / rates[1]
        rows.append(row)
    return rows


def _abrupt_section(inputs: PlanInputs, ops: Sequence[OperatingPoint]) -> PlanSection:
    sec = PlanSection("abrupt", "Abrupt accelerations from full-rate control deflection", "Section 4.4.1, (4.21)")
    for op, tag in zip(ops, ("", "_trim"), strict=False):
        rows = abrupt_accelerations(inputs, op)
        for row in rows:
            name = row["control"]
            ch, _, env = name.partition("@")
            key, label, unit = _PRIMARY[name]
            suffix = f"_{env}" if env else ""
            sec.add(f"{ch}_trim{tag}", f"{ch} at trim ({op.label})", row["trim"], "deg")
            for end in ("lower", "upper"):
                sec.add(
                    f"{ch}_{end}{suffix}{tag}",
                    f"{ch} {end} end{' (lift envelope)' if env else ''} ({op.label})",
                    row[end],
                    "deg",
                    limit=row[f"{end}_limit"],
                )
                v = row[f"{end}_response"][key]
                sec.add(
                    f"{key}_{end}{suffix}{tag}",
                    f"{label} at the {end} {ch} limit ({op.label})",
                    v,
                    unit,
                    limit=row[f"{end}_limit"],
                    equation="(4.21)",
                )
            if ch == "throttle":
                c = [
                    float(tifs_aero.thrust(row[x], op.tas, op.altitude, inputs.tifs))
                    for x in ("trim", "lower", "upper")
                ]
                sec.add(f"thrust_increase{tag}", f"Delta T_max ({op.label})", c[2] - c[0], "lb")
                sec.add(f"thrust_decrease{tag}", f"Delta T_min ({op.label})", c[1] - c[0], "lb")
        sec.tables[f"abrupt{tag}"] = {
            "caption": f"Abrupt accelerations, {op.label}: every response of each control (the coupling of 4.21)",
            "columns": ["control", "trim [deg]", "to [deg]", "limit", *[f"{r}" for r in _RESPONSES], "t_no_load [s]"],
            "rows": [
                [
                    r["control"],
                    r["trim"] / DEG,
                    r[end] / DEG,
                    r[f"{end}_limit"],
                    *[r[f"{end}_response"][k] / (DEG if k.endswith("dot") else 1.0) for k in _RESPONSES],
                    r["time_no_load"],
                ]
                for r in rows
                for end in ("lower", "upper")
            ],
        }
        sec.add(f"alpha{tag}", f"alpha ({op.label})", op.alpha, "deg")
        sec.add(f"qbar{tag}", f"dynamic pressure ({op.label})", op.qbar, "psf")
    sec.notes.append(
        "n in g (wind axes, 4.21), angular accelerations in deg/s^2 (body axes, I omega-dot = Delta M). The "
        "elevator's hinge-moment limit is about its trim (the trim tab, Table 4.1); the others about zero. "
        "The report moves the DLF abruptly to +-35 deg; 'within the lift envelope' keeps it inside stall, buffet "
        "and the aft-fuselage line at the trim alpha, which the safety trip enforces on the command."
    )
    return sec


def control_jacobian(aircraft: AircraftModel, op: OperatingPoint, names: Sequence[str], h: float = 1e-4) -> np.ndarray:
    """d(body force [N], body moment about the c.g. [N m]) / d(control [rad]) at ``op``, central differences."""
    cols = []
    for n in names:
        up = op.coefficients(aircraft, **{n: op.controls[n] + h})
        dn = op.coefficients(aircraft, **{n: op.controls[n] - h})
        cols.append(np.concatenate([up["force"] - dn["force"], up["moment"] - dn["moment"]]) / (2 * h))
    return np.array(cols).T


def cg_offset(inputs: PlanInputs, op: OperatingPoint, model_trim: trim.TrimResult) -> PlanSection:
    """Section 4.4.1 with the c.g.'s apart, (4.5)-(4.9) at the instant after an abrupt model input (rates zero,
    body axes parallel, so (4.22)): the TIFS c.g. must feel n_m + omega-dot_m x r (r: TIFS c.g. from the model
    c.g., seats aligned) and the angular accelerations of the model. Each model control is stepped; the TIFS
    control increments that match it follow from the control-effectiveness matrix at ``op`` (linear in the
    step), with and without the offset, and the largest step the TIFS can follow."""
    sec = PlanSection("cg_offset", "Abrupt model inputs, with the c.g. offset", "Section 4.4.1, (4.5)-(4.9), (4.22)")
    st = inputs.settings
    m, t = inputs.model, inputs.tifs
    r = m.pilot_from_cg - t.pilot_from_cg  # TIFS c.g. in the model's body axes [m]
    sec.add("offset_x", "x-bar (TIFS c.g. ahead of the model c.g.)", r[0], "ft")
    sec.add("offset_z", "z-bar (TIFS c.g. below the model c.g.)", r[2], "ft")
    mo = trim_operating_point(model_trim, "model trim")
    names = list(VSS_CHANNELS)
    jac = control_jacobian(t, op, names)
    step = st.model_elevator_step
    rows = []
    for mc_name in [c for c in ("elevator", "aileron", "rudder") if c in m.controls]:
        c0 = mo.coefficients(m)
        c1 = mo.coefficients(m, **{mc_name: mo.controls[mc_name] + step})
        d_force_m, d_moment_m = c1["force"] - c0["force"], c1["moment"] - c0["moment"]
        omega_dot = np.linalg.solve(m.inertia, d_moment_m)
        for tag, rr in (("", r), ("_coincident", np.zeros(3))):
            need = np.concatenate([t.mass * (d_force_m / m.mass + np.cross(omega_dot, rr)), t.inertia @ omega_dot])
            du, *_ = np.linalg.lstsq(jac, need, rcond=None)
            s_max, lim, sign = math.inf, "", -1.0
            for j, ch in enumerate(names):
                if abs(du[j]) < 1e-12:
                    continue
                ref = op.controls[ch] if ch == "elevator" else 0.0
                if ch == "direct_lift_flap":
                    (lo, llim), (hi, hlim) = dlf_lift_envelope(inputs, op)
                else:
                    (lo, llim), (hi, hlim) = available_range(inputs, ch, qbar=op.qbar, alpha=op.alpha, reference=ref)
                u0 = op.controls[ch]
                room = min((hi - u0) / abs(du[j]), (u0 - lo) / abs(du[j]))  # the step may have either sign
                if room < s_max:
                    up = (hi - u0) <= (u0 - lo)  # the control's binding end is its upper one
                    s_max, lim = room, hlim if up else llim
                    sign = 1.0 if up == (du[j] > 0) else -1.0  # the model step's sign that drives it there
            mlo, mhi = m.controls[mc_name].travel
            room_m = min(mhi - mo.controls[mc_name], mo.controls[mc_name] - mlo) / step
            if room_m < s_max:
                s_max, lim = room_m, f"model_travel.{mc_name}"
            if tag == "":
                sec.data[f"{mc_name}_step_sign"] = sign
            rows.append(
                {
                    "model_control": mc_name,
                    "offset": tag == "",
                    "per_unit": dict(zip(names, du.tolist(), strict=True)),
                    "largest_step": s_max * step,
                    "limit": lim,
                    "omega_dot": omega_dot.tolist(),
                }
            )
            sec.add(
                f"largest_{mc_name}_step{tag}",
                f"largest abrupt model {mc_name} step the TIFS follows{' (c.g.s coincident)' if tag else ''}",
                s_max * step,
                "deg",
                limit=lim,
            )
            for ch in ("direct_lift_flap", "elevator", "side_force_surface", "throttle"):
                sec.add(
                    f"{ch}_per_model_{mc_name}{tag}",
                    f"TIFS Delta {ch} per model Delta {mc_name}{' (coincident)' if tag else ''}",
                    du[names.index(ch)] / step,
                )
        if mc_name == "elevator":
            qd = omega_dot[1]
            am = model_trim.outputs["alpha"]
            sec.add("model_q_dot_per_deg", "model q-dot per degree of elevator", qd / (step / DEG), "deg/s^2")
            sec.add(
                "lift_term",
                "q-dot_m (alpha_m z-bar - x-bar) per degree",
                qd * (am * r[2] - r[0]) / (step / DEG),
                "ft/s^2",
                equation="(4.22), lift",
            )
            sec.add(
                "drag_term",
                "q-dot_m (z-bar - alpha_m x-bar) per degree",
                qd * (r[2] - am * r[0]) / (step / DEG),
                "ft/s^2",
                equation="(4.22), drag",
            )
            sec.add(
                "lift_coefficient_term",
                "TIFS Delta C_L for the offset, per degree",
                -t.mass * qd * (am * r[2] - r[0]) / (op.qbar * t.wing_area) / (step / DEG),
            )
    sec.tables["steps"] = {
        "caption": "TIFS control increments [deg per deg of model control] that match an abrupt model input",
        "columns": ["model control", "c.g. offset", *names, "largest step [deg]", "limit"],
        "rows": [
            [
                r_["model_control"],
                "yes" if r_["offset"] else "no",
                *[r_["per_unit"][n] / step for n in names],
                r_["largest_step"] / DEG,
                r_["limit"],
            ]
            for r_ in rows
        ],
    }
    sec.notes.append("linear in the step about the trim: the TIFS control effectiveness is taken at the trim")
    return sec


def steady_roll(inputs: PlanInputs, op: OperatingPoint) -> dict[str, float]:
    """Section 4.4.2: the steady roll rate with the aileron at its hinge-moment (or travel) limit.

    (4.23): C_l(delta_a,EXT, p) = 0 alone (rudder and SFS at trim), the report's approximation; and the full
    solution of (3.22), (4.16), (4.17) "simultaneously for delta_a maximum ... C_Y = 0 and C_l = C_n = 0" with
    the rudder and SFS solved too (beta = 0, r = 0).
    """
    t = inputs.tifs
    (lo, llim), (hi, hlim) = available_range(inputs, "aileron", qbar=op.qbar, alpha=op.alpha)
    out: dict[str, float] = {"aileron_lower": lo, "aileron_upper": hi}
    out["aileron_limit"] = hlim  # type: ignore[assignment]

    def coeffs(da, p, dr=None, dy=None):
        ctl = {**op.controls, "aileron": da}
        if dr is not None:
            ctl.update(rudder=dr, side_force_surface=dy)
        return coefficients(t, ctl, tas=op.tas, altitude=op.altitude, alpha=op.alpha, beta=op.beta, p=p)

    scale = op.qbar * t.wing_area * t.span
    for end, da in (("upper", hi), ("lower", lo)):
        p_approx = _root(lambda p, da=da: coeffs(da, p)["moment"][0], -3.0, 3.0)

        def eqs(x, da=da):
            c = coeffs(da, x[0], x[1], x[2])
            return [c["force"][1] / (op.qbar * t.wing_area), c["moment"][0] / scale, c["moment"][2] / scale]

        x0 = [p_approx, op.controls["rudder"], op.controls["side_force_surface"]]
        sol = optimize.least_squares(eqs, x0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
        out[f"p_approx_{end}"] = p_approx
        out[f"p_{end}"] = float(sol.x[0])
        out[f"rudder_{end}"] = float(sol.x[1])
        out[f"side_force_surface_{end}"] = float(sol.x[2])
        out[f"residual_{end}"] = float(np.max(np.abs(sol.fun)))
    return out


def _steady_roll_section(inputs: PlanInputs, ops: Sequence[OperatingPoint]) -> PlanSection:
    sec = PlanSection("steady_roll", "Steady rolling performance", "Section 4.4.2, (4.23), (4.24)")
    for op, tag in zip(ops, ("", "_trim"), strict=False):
        r = steady_roll(inputs, op)
        sec.add(
            f"aileron_limit{tag}",
            f"delta_a,EXT ({op.label})",
            r["aileron_upper"],
            "deg",
            limit=str(r["aileron_limit"]),
            equation="(4.23), Table 4.1",
        )
        p = min(abs(r["p_approx_upper"]), abs(r["p_approx_lower"]))
        sec.add(f"roll_rate_approx{tag}", f"steady roll rate, (4.23) alone ({op.label})", p, "deg/s", equation="(4.23)")
        pf = min(abs(r["p_upper"]), abs(r["p_lower"]))
        sec.add(
            f"roll_rate{tag}",
            f"steady roll rate, C_Y = C_l = C_n = 0 ({op.label})",
            pf,
            "deg/s",
            equation="(3.22), (4.16), (4.17)",
        )
        sec.add(
            f"rudder_in_roll{tag}",
            f"rudder needed in the roll ({op.label})",
            max(abs(r["rudder_upper"]), abs(r["rudder_lower"])),
            "deg",
        )
        sec.add(
            f"sfs_in_roll{tag}",
            f"SFS needed in the roll ({op.label})",
            max(abs(r["side_force_surface_upper"]), abs(r["side_force_surface_lower"])),
            "deg",
        )
    return sec


def normal_acceleration(inputs: PlanInputs, *, with_trims: bool = True) -> PlanSection:
    """Section 4.4.3: steady normal acceleration, one-to-one. The model's pull-up line (elevator trimming C_m
    with the pitch rate of the maneuver, 4.49), the TIFS's C_L = (W/S)/(W/S)_m C_L,m and its DLF at the model's
    alpha, against the DLF limits and the 75 % load-factor envelope (Figures 4.2-4.7 as derived in
    core/envelopes.py)."""
    sec = PlanSection("normal_acceleration", "Steady normal acceleration, one-to-one", "Section 4.4.3, Figure 4.4")
    ve = inputs.equivalent_airspeed
    ratio = inputs.wing_loading_ratio()
    v = inputs.true_airspeed
    cfg = inputs.configuration
    qbar = inputs.dynamic_pressure
    m = inputs.model

    def model_at(n):
        """(4.49): the model at load factor n, pitch rate g (n - 1)/V, elevator trimming C_m."""
        clm = n * m.weight / (qbar * m.wing_area)
        return _model_alpha_for_lift(inputs, clm, tas=v, q=G0 * (n - 1.0) / v), clm

    loads = np.linspace(0.6, 2.0, 8)
    a, b = _fit_line(*zip(*[model_at(float(n)) for n in loads], strict=True))
    sec.add("model_line_intercept", "model pull-up line C_L,m = a + b alpha_m: a", a, equation="(4.49)")
    sec.add("model_line_slope", "model pull-up line: b", b, "1/deg")
    sec.add("tifs_line_intercept", "TIFS C_L = a + b alpha_m: a", ratio * a, equation="(4.25)")
    sec.add("tifs_line_slope", "TIFS line: b", ratio * b, "1/deg")
    points = {}

    def margins(n):
        am, clm = model_at(n)
        cl = ratio * clm
        dz = dlf_for_lift(inputs.tifs, cl, alpha=am, tas=v, altitude=inputs.altitude, controls=cfg)
        points[n] = {"load_factor": n, "alpha_deg": am / DEG, "C_L": cl, "delta_z_deg": dz / DEG}
        return lift_margins(inputs, alpha=am, delta_z=dz, lift_coefficient=cl, ve=ve, configuration=cfg, load_factor=n)

    res = find_edges(margins, 1.0, 0.0, 3.0, 24, xtol=1e-5)
    for side in ("lower", "upper"):
        for lim in ("dlf_operational", "aft_fuselage", "stall", "buffet", "load_factor"):
            v = res[f"{side}_crossings"].get(lim, math.nan)
            sec.add(
                f"load_factor[{lim}]_{side}",
                f"{side} load factor where {limit_label(lim)} is reached",
                v,
                "g",
                limit=lim,
            )
    sec.add(
        "load_factor_min",
        "lowest load factor n = -n_z (report method)",
        res["lower"].value,
        "g",
        limit=res["lower"].limit,
    )
    sec.add("load_factor_max", "highest load factor (report method)", res["upper"].value, "g", limit=res["upper"].limit)
    nlo, nhi = inputs.envelope.limits(ve, 0.0)
    sec.add("envelope_min", "75 % envelope n_min at this speed (derived)", float(nlo), "g")
    sec.add("envelope_max", "75 % envelope n_max at this speed (derived)", float(nhi), "g")
    if with_trims:
        sweep = TrimSweep(lambda n, near: matched_trim(inputs, ve, load_factor=n, near=near))
        tres = find_edges(
            lambda n: trim_margins(inputs, sweep(n)[1], load_factor=n),
            1.0,
            0.0,
            3.0,
            10,
            xtol=1e-4,
            stop_at_first=True,
            guess=(res["lower"].value, res["upper"].value),
        )
        sec.add(
            "load_factor_min_trim",
            "lowest load factor (6-DOF trims)",
            tres["lower"].value,
            "g",
            limit=tres["lower"].limit,
        )
        sec.add(
            "load_factor_max_trim",
            "highest load factor (6-DOF trims)",
            tres["upper"].value,
            "g",
            limit=tres["upper"].limit,
        )
    sec.data["points"] = [points[k] for k in sorted(points)]
    sec.data["envelope"] = {"n_min": float(nlo), "n_max": float(nhi)}
    sec.notes.append(
        "The load-factor limits of Figures 4.2-4.7 are images the text does not hold; the envelope is the one "
        "the safety trip enforces (config/safety.yaml: derived from the C-131H design values at 75 %)."
    )
    return sec


# ---------------------------------------------------------------------------------------------------------
# Section 4.4.4: gust and structural-mode simulation
# ---------------------------------------------------------------------------------------------------------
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
    f0, dn = st.structural_frequency, st.structural_acceleration
    surfaces = (("side_force_surface", "delta_y", "(4.26)"), ("direct_lift_flap", "delta_z", "(4.27)"))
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
    sec.notes.append(
        "Above the servo's 90-degree frequency (Table 4.1) the surface lags and attenuates; the Table 9.2 modes "
        "(3.35 to 6.6 Hz) lie at or beyond the DLF's 4.1 Hz and the elevator's 2 Hz, where 'both the capacity to "
        "produce control motion and the ability to analyze the cockpit motion on a rigid-body basis deteriorate'."
    )
    return sec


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


# ---------------------------------------------------------------------------------------------------------
# Section 4.4.4: Rice's equation (4.28)-(4.37)
# ---------------------------------------------------------------------------------------------------------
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
    Lyapunov solution of :mod:`.turbulence` (the "Appendix E of Reference 17" tables)."""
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


# ---------------------------------------------------------------------------------------------------------
# The plan
# ---------------------------------------------------------------------------------------------------------
def plan(
    inputs: PlanInputs,
    *,
    sections: Sequence[str] | None = None,
    with_trims: bool = True,
    progress: Callable[[str], None] | None = None,
) -> PlanReport:
    """Every analysis of Sections III and IV for ``inputs`` (or the chosen ``sections``). ``with_trims=False``
    leaves out the 6-DOF trim sweeps (the report's method only; several times faster). A section that fails
    (no trim at the condition, a model outside the fits) is kept with its error; the others still run."""
    wanted = tuple(sections or SECTIONS)
    unknown = [s for s in wanted if s not in SECTIONS]
    if unknown:
        raise ValueError(f"unknown plan sections {unknown}; known: {list(SECTIONS)}")
    out: dict[str, PlanSection] = {}
    warnings: list[str] = []
    cache: dict[str, Any] = {}

    def one_to_one_trim():
        if "trim" not in cache:
            cache["trim"] = matched_trim(inputs, inputs.equivalent_airspeed)
        return cache["trim"]

    def ops():
        if "ops" not in cache:
            lst = [report_operating_point(inputs)]
            if with_trims:
                lst.append(trim_operating_point(one_to_one_trim()[1]))
            cache["ops"] = lst
        return cache["ops"]

    builders: dict[str, Callable[[], PlanSection]] = {
        "speed_and_alpha": lambda: speed_and_alpha_range(inputs, with_trims=with_trims),
        "flight_path": lambda: flight_path_range(inputs),
        "trim_sideslip": lambda: trim_sideslip_range(inputs, with_trims=with_trims),
        "crosswind": lambda: crosswind_limits(inputs),
        "mismatch_steady": lambda: mismatch_steady(inputs, with_trims=with_trims),
        "pull_up": lambda: pull_up(inputs, with_trims=with_trims),
        "level_turn": lambda: level_turn(inputs, out.get("pull_up"), out.get("mismatch_steady")),
        "abrupt": lambda: _abrupt_section(inputs, ops()),
        "cg_offset": lambda: cg_offset(inputs, ops()[-1], one_to_one_trim()[0]),
        "steady_roll": lambda: _steady_roll_section(inputs, ops()),
        "normal_acceleration": lambda: normal_acceleration(inputs, with_trims=with_trims),
        "structural": lambda: structural(inputs, ops()),
        "rice": lambda: rice_section(inputs, ops()[-1]),
    }
    for key in SECTIONS:
        if key not in wanted:
            continue
        if progress:
            progress(key)
        try:
            out[key] = builders[key]()
        except (trim.TrimError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            sec = PlanSection(key, key.replace("_", " "), "")
            sec.error = f"{type(exc).__name__}: {exc}"
            out[key] = sec
            warnings.append(f"{key}: {sec.error}")
    summary = {
        "model": inputs.model.name,
        "mismatch_model": inputs.mismatch_model.name,
        "tifs": inputs.tifs.name,
        "condition": inputs.condition.name,
        "altitude_ft": inputs.altitude / FT,
        "equivalent_airspeed_kt": inputs.equivalent_airspeed / KT,
        "true_airspeed_kt": inputs.true_airspeed / KT,
        "gamma_deg": inputs.condition.gamma / DEG,
        "configuration": {
            "gear": inputs.configuration["gear"],
            "fowler_flap_deg": inputs.configuration["fowler_flap"] / DEG,
        },
        "wing_loading_ratio": inputs.wing_loading_ratio(),
        "files": dict(inputs.files),
        "methods": ["report", "trim"] if with_trims else ["report"],
    }
    if "trim" in cache:
        warnings.extend(f"one-to-one trim: {w}" for w in cache["trim"][0].warnings + cache["trim"][1].warnings)
    return PlanReport(summary, out, warnings)


def lift_chart(inputs: PlanInputs, configuration: Mapping[str, float] | None = None) -> dict[str, Any]:
    """The curves of a Figure 3.2-style lift-capability chart (delta_e = 0, the condition's gear and Fowler flap):
    C_L(alpha) of (3.12) for DLF deflections every 5 deg, and the limits (3.14)-(3.18) and 1.15 V_s drawn in the
    (alpha, C_L) plane, each parametrized by delta_z over the operational range. Angles in deg."""
    cfg = dict(inputs.configuration if configuration is None else configuration)
    t, v, h = inputs.tifs, inputs.true_airspeed, inputs.altitude
    alphas = np.linspace(-6.0, 14.0, 41) * DEG
    lines = {}
    for dz_deg in range(-35, 40, 5):
        c = coefficients(t, {**cfg, "direct_lift_flap": dz_deg * DEG}, tas=v, altitude=h, alpha=alphas)["C_L"]
        lines[str(dz_deg)] = {"alpha_deg": (alphas / DEG).tolist(), "C_L": np.asarray(c).tolist()}
    dz = np.linspace(-limits.DLF_OPERATIONAL_LIMIT, limits.DLF_OPERATIONAL_LIMIT, 71)
    c0 = np.asarray(coefficients(t, {**cfg, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=0.0)["C_L"])
    c1 = np.asarray(coefficients(t, {**cfg, "direct_lift_flap": dz}, tas=v, altitude=h, alpha=DEG)["C_L"])
    slope = (c1 - c0) / DEG  # (3.12) is linear in alpha

    def at_alpha(a):
        return {"alpha_deg": (np.asarray(a) / DEG).tolist(), "C_L": (c0 + slope * np.asarray(a)).tolist()}

    def at_lift(cl):
        return {"alpha_deg": (((np.asarray(cl) - c0) / slope) / DEG).tolist(), "C_L": np.asarray(cl).tolist()}

    fowler = cfg.get("fowler_flap", 0.0)
    cl_stall = np.asarray(tifs_aero.stall_lift_coefficient(dz, fowler, 0.0, t))
    bounds = {
        "stall": at_alpha(np.asarray(limits.stall_angle_of_attack(dz))),
        "buffet": at_alpha(np.asarray(limits.buffet_angle_of_attack(dz))),
        "aft_fuselage": at_lift(np.asarray(limits.aft_fuselage_min_lift_coefficient(dz))),
        "min_speed": at_lift(cl_stall / limits.MIN_SPEED_OVER_STALL_SPEED**2),
    }
    q_max = 0.5 * _RHO0 * limits.MAX_EQUIVALENT_AIRSPEED**2
    return {
        "dlf_lines": lines,
        "bounds": bounds,
        "max_speed_lift_coefficient": t.weight / (q_max * t.wing_area),
        "configuration": cfg,
    }


# ---------------------------------------------------------------------------------------------------------
# Simulation in the loop: Monte Carlo exceedance rates and --verify, with the batch simulator (core/batch.py)
# ---------------------------------------------------------------------------------------------------------
# what the safety trip calls each planner limit (core/safety.py check names), for --verify
SAFETY_CHECKS: dict[str, tuple[str, ...]] = {
    "dlf_operational": ("cmd.direct_lift_flap",),
    "stall": ("limits.stall",),
    "buffet": ("limits.buffet",),
    "aft_fuselage": ("limits.aft_fuselage",),
    "max_speed": ("air.equivalent_airspeed",),
    "fowler_flap": ("servo.fowler_flap.position",),
    "vertical_tail": ("limits.vertical_tail",),
    "sfs_stall": ("limits.side_force_surface_stall",),
    "load_factor": ("limits.load_factor",),
    "min_speed": (),  # an operational limit (3.3.1): no safety-trip monitor
}


def safety_checks_for(limit: str) -> tuple[str, ...]:
    """The safety-trip signals that enforce a planner limit (travel and hinge moment: the command checks)."""
    if limit in SAFETY_CHECKS:
        return SAFETY_CHECKS[limit]
    kind, _, ch = limit.partition(".")
    if kind in ("travel", "hinge_moment"):
        return (f"cmd.{ch}",)
    return ()


def planned_scenario(
    inputs: PlanInputs,
    condition: trim.FlightCondition,
    *,
    name: str,
    duration: float,
    inputs_: Sequence[Any] = (),
    gust: Any = None,
    seed: int = 0,
    frame_rate: float = 100.0,
    engage_time: float = 1.0,
) -> Any:
    """A batch-simulator scenario for the plan's model and a condition of the planner's own (not a config file):
    the scenario schema names its model and condition files, so this subclass answers both from the plan."""
    from . import scenario as scenario_mod

    @dataclass(frozen=True)
    class PlannedScenario(scenario_mod.Scenario):
        planned_condition: Any = None
        planned_model_file: str = ""

        def flight_condition(self):
            return self.planned_condition

        @property
        def model_file(self):
            from pathlib import Path

            return Path(self.planned_model_file)

    return PlannedScenario(
        name=name,
        description=f"tifs plan: {name}",
        source="tifs_vss/core/planner.py",
        model=inputs.model.name,
        condition=condition.name or "planned",
        duration=duration,
        frame_rate=frame_rate,
        seed=seed,
        engage_time=engage_time,
        gust=gust or scenario_mod.GustSettings(),
        inputs=tuple(inputs_),
        planned_condition=condition,
        planned_model_file=inputs.model.file,
    )


def one_to_one_condition(inputs: PlanInputs, ve: float | None = None) -> trim.FlightCondition:
    """The plan's condition at ``ve`` with the TIFS's alpha matched to the model's (the DLF solved, the SFS at
    zero): what the batch simulator trims the TIFS at before engaging (3.9)-(3.11)."""
    ve = inputs.equivalent_airspeed if ve is None else ve
    mt = trim.require_converged(trim.trim(inputs.model, model_condition(inputs, ve)))
    c = model_condition(inputs, ve).replace(
        alpha=mt.outputs["alpha"],
        configuration=dict(inputs.configuration),
        fixed={"side_force_surface": 0.0},
        name=f"one-to-one at {ve / KT:.1f} KEAS",
    )
    return c


def _poisson_interval(k: int, exposure: float, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Garwood) confidence interval of a Poisson rate from ``k`` events in ``exposure`` seconds."""
    from scipy import stats

    a = 1.0 - confidence
    lo = 0.0 if k == 0 else stats.chi2.ppf(a / 2, 2 * k) / 2
    hi = stats.chi2.ppf(1 - a / 2, 2 * k + 2) / 2
    return lo / exposure, hi / exposure


def monte_carlo(
    inputs: PlanInputs,
    report: PlanReport | None = None,
    *,
    ensemble: int | None = None,
    duration: float | None = None,
    seed: int | None = None,
    settle: float = 2.0,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Section 4.4.4's exceedance rates measured: the closed loop flown by the batch simulator as one
    vectorized ensemble, the model in the canned turbulence of the plan (Dryden, sigma and L of
    config/planner.yaml; v and w; no output filter, as (4.35)), the TIFS in still air, velocity matched --
    the gust simulation of (4.36), (4.37). The DLF and SFS surface rates are counted against each level and
    shown beside Rice's prediction for the same levels (from the plan's ``rice`` section, or computed), and
    beside Rice's equation with the measured sigma and N_0 (is the measured process Gaussian?)."""
    from . import batch
    from . import scenario as scenario_mod

    st = inputs.settings
    n = st.mc_ensemble if ensemble is None else int(ensemble)
    dur = st.mc_duration if duration is None else float(duration)
    engage = 1.0
    gust = scenario_mod.GustSettings(
        natural_turbulence=False,
        model_source="canned",
        turbulence={
            "canned": {
                "enabled": {"value": True},
                "model": {"value": "dryden"},
                "intensity": {"value": "given"},
                "sigma": {"value": st.gust_sigma, "unit": "m/s"},
                "scale_length": {"value": st.gust_scale_length, "unit": "m"},
                "wingspan": {"value": inputs.model.span, "unit": "m"},
                "components": {"value": ["v", "w"]},
                "output_filter": {"enabled": {"value": False}},
                "discrete_gusts": [],
            }
        },
    )
    cond = one_to_one_condition(inputs)
    sc = planned_scenario(
        inputs,
        cond,
        name="plan_monte_carlo",
        duration=engage + settle + dur,
        gust=gust,
        seed=st.mc_seed if seed is None else int(seed),
        engage_time=engage,
    )
    if progress:
        progress(f"Monte Carlo: {n} runs x {dur:g} s in turbulence (one vectorized batch)")
    names = [f"servo.{s}.{f}" for s in ("direct_lift_flap", "side_force_surface") for f in ("rate", "rate_saturated")]
    sim = batch.BatchSimulator(
        sc,
        ensemble=n,
        signals=[*names, "vss.state", "vss.trip_latched", "vss.trip_frame", "vss.cause", "vss.value", "vss.limit"],
        keep_records=False,
    )
    res = sim.run()
    safety = sim.blocks.safety  # the latched trip of each member: which check (its signal name)
    k0 = int(round((engage + settle) / sc.dt))
    engaged = np.asarray(res.engaged)[k0:]
    engaged = engaged if engaged.ndim > 1 else engaged[:, None]
    exposure = float(np.sum(engaged)) * sc.dt  # engaged time only: a tripped run counts until its trip
    pair = engaged[1:] & engaged[:-1]
    if report is not None and "rice" in report.sections and not report["rice"].error:
        rice = report["rice"]
    else:
        rice = rice_section(inputs, trim_operating_point(matched_trim(inputs, inputs.equivalent_airspeed)[1]))
    rows, points, summary = [], [], []
    for surface, tag in (("direct_lift_flap", "dlf"), ("side_force_surface", "sfs")):
        rate = np.asarray(res.signals[f"servo.{surface}.rate"])[k0:]
        rate = rate if rate.ndim > 1 else rate[:, None]
        sat = np.asarray(res.signals[f"servo.{surface}.rate_saturated"])[k0:]
        sat = (sat if sat.ndim > 1 else sat[:, None]) > 0.5
        live = rate[engaged]
        sigma = float(np.sqrt(np.mean(live**2))) if live.size else math.nan
        zero_up = float(np.sum((rate[1:] > 0) & (rate[:-1] <= 0) & pair)) / exposure if exposure > 0 else math.nan
        n_sat = int(np.sum(sat[1:] & ~sat[:-1] & pair))
        p = inputs.servos.hydraulic[surface]
        fixed = {*st.rate_levels, float(p.rate_design_load), float(p.rate_no_load)}
        levels = sorted(fixed | ({0.5 * sigma, sigma, 2 * sigma, 3 * sigma} if math.isfinite(sigma) else set()))
        q = rice.data["cases"][0 if tag == "dlf" else 1]
        for lv in levels:
            above = np.abs(rate) > lv
            k = int(np.sum(above[1:] & ~above[:-1] & pair))
            r = k / exposure if exposure > 0 else math.nan
            lo, hi = _poisson_interval(k, exposure) if exposure > 0 else (math.nan, math.nan)
            rice_plan = 2 * q["n0"] * math.exp(-(lv**2) / (2 * q["sigma"] ** 2))
            rice_meas = 2 * zero_up * math.exp(-(lv**2) / (2 * sigma**2)) if sigma > 0 else math.nan
            rows.append([surface, lv / DEG, k, r, lo, hi, rice_plan, rice_meas])
            if tag == "dlf":
                points.append(
                    {"level_deg_s": lv / DEG, "rate": r, "low": lo, "high": hi, "count": k, "rice": rice_plan}
                )
        summary.append(
            f"{surface}: measured sigma_rate {sigma / DEG:.3g} deg/s (Rice/plan {q['sigma'] / DEG:.3g}), "
            f"N_0 {zero_up:.3g}/s (plan {q['n0']:.3g}/s), rate-limit encounters {n_sat} in {exposure:.0f} s"
        )
    trips = res.trip_summary()
    tripped = np.atleast_1d(trips["tripped"])
    causes = {v: k[len("CAUSE_") :].lower() for k, v in vars(signals.VssStatus).items() if k.startswith("CAUSE_")}
    cols = [np.atleast_1d(trips[x]) for x in ("cause", "value", "limit", "trip_frame")]
    trip_rows = [
        [
            int(i),
            causes.get(int(cols[0][i]), str(cols[0][i])),
            safety.names[int(np.atleast_1d(safety.trip_index)[i])],
            float(cols[1][i]),
            float(cols[2][i]),
            int(cols[3][i]) * sc.dt,
        ]
        for i in np.nonzero(tripped)[0]
    ]
    whole = int(np.sum(engaged.all(axis=0)))
    trip_text = ", ".join(f"{r[2]} ({r[1]}) at {r[5]:.1f} s" for r in trip_rows) or "none"
    return {
        "title": "Monte Carlo exceedance rates (batch simulator) beside Rice's equation (Section 4.4.4)",
        "ensemble": n,
        "duration_s": dur,
        "exposure_s": exposure,
        "members_engaged_throughout": whole,
        "members_tripped": len(trip_rows),
        "trips": trip_rows,
        "frames_per_second": res.frames_per_second,
        "points": points,
        "summary": [
            *summary,
            f"{whole} of {n} runs engaged throughout; trips: {trip_text}; "
            f"{res.frames_per_second:.0f} frames/s for the whole ensemble",
        ],
        "tables": [
            {
                "caption": "Exceedances of |surface rate| per second: measured (counts, 95 % Poisson interval, over "
                "the engaged time), Rice from the (4.37) transfer function, Rice with the measured sigma and N_0",
                "columns": [
                    "surface",
                    "level [deg/s]",
                    "count",
                    "measured [1/s]",
                    "low",
                    "high",
                    "Rice (4.37) [1/s]",
                    "Rice, measured sigma, N_0 [1/s]",
                ],
                "rows": rows,
            },
            {
                "caption": "Runs that tripped (their exceedances count until the trip)",
                "columns": ["member", "cause", "signal", "value [SI]", "limit [SI]", "time [s]"],
                "rows": trip_rows,
            },
        ],
        "notes": [
            "The TIFS flies the model-following law of core/model_following.py with gains synthesized for the "
            "condition; Rice's (4.36)/(4.37) assume the DLF cancels the gust lift through its servo alone. The "
            "difference between the two columns is what the real law adds (feedback, the model's short-period "
            "response to the gust, the servo's load-dependent rate).",
            "Levels at or above a servo's rate limit cannot be exceeded by the surface itself: the encounters of "
            "its rate limit (rate_saturated onsets) are given in the summary.",
        ],
    }


def _first_event(res: Any, k0: int = 0) -> dict[str, Any]:
    """The first safety trip (signal, value, limit, time) and the first servo saturation of a single run."""
    out: dict[str, Any] = {"engaged": bool(np.any(res.engaged)), "tripped": bool(res.tripped)}
    if res.trips:
        t = res.trips[0]
        out.update(
            trip_signal=t.signal,
            trip_value=float(t.value),
            trip_limit=float(t.limit),
            trip_time=t.stamp,
            trip_message=t.message,
        )
    first = None
    for name, arr in res.signals.items():
        if not name.startswith("servo.") or not name.endswith("_saturated"):
            continue
        a = np.asarray(arr)[k0:] > 0.5
        if a.any():
            k = int(np.argmax(a)) + k0
            if first is None or k < first[0]:
                first = (k, name)
    if first is not None:
        out.update(saturation=first[1], saturation_time=first[0] * res.dt)
    return out


def _verdict(where: str, expected: Sequence[str], ev: Mapping[str, Any], messages: Sequence[str]):
    """(verdict text, agrees: True/False/None, what was reached) of one verification run."""
    if ev.get("tripped"):
        reached = f"trip on {ev.get('trip_signal', '?')}"
    elif ev.get("engaged"):
        reached = "engaged, no trip"
    elif ev.get("error"):
        reached = f"not flown: {ev['error']}"
    else:
        reached = "engage refused" + (f": {messages[-1]}" if messages else "")
    by_monitor = any(x and x in reached for x in expected)
    engage_condition = "hinge moment above" in reached
    if where == "inside":
        if ev.get("engaged") and not ev.get("tripped"):
            return "as predicted", True, reached
        if engage_condition:
            return "cannot be engaged here (the engage condition), not a flight limit", None, reached
        return "NOT as predicted", False, reached
    if not expected:
        return "not monitored by the safety trip (an operational limit)", None, reached
    if by_monitor:
        return "as predicted", True, reached
    return "NOT as predicted", False, reached


def verify(
    inputs: PlanInputs,
    report: PlanReport,
    *,
    duration: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """``tifs plan --verify``: fly the batch simulator just inside and just beyond each predicted edge that a
    steady or an abrupt run can show, and report which safety-trip limit (or servo saturation) is reached
    first, beside the limit the planner predicted:

    * the one-to-one speed range (6-DOF trims, 3.3.1): steady flight at the edge speed -/+ the settings'
      ``beyond`` fraction of its distance from the condition;
    * the largest abrupt model elevator step (4.4.1 with the c.g. offset, 4.22): the step at (1 -/+ beyond).
    """
    from . import batch
    from . import scenario as scenario_mod

    st = inputs.settings
    dur = st.verify_duration if duration is None else float(duration)
    frac = st.verify_beyond
    cases = []
    sa = report.sections.get("speed_and_alpha")
    ve0 = inputs.equivalent_airspeed
    if sa is not None and not sa.error and "ve_min_trim" in sa.items:
        for key in ("ve_min_trim", "ve_max_trim"):
            e = sa[key]
            if e.limit in ("search_end", "no_trim"):
                continue
            for where, f in (("inside", 1 - frac), ("beyond", 1 + frac)):
                ve = ve0 + f * (e.value - ve0)
                cases.append(
                    {
                        "edge": key,
                        "predicted": e.value,
                        "limit": e.limit,
                        "where": where,
                        "value": ve,
                        "unit": "kt",
                        "condition": lambda ve=ve: one_to_one_condition(inputs, ve),
                        "inputs": (),
                    }
                )
    cg = report.sections.get("cg_offset")
    step_time = 2.0  # one second after engagement (planned_scenario engages at 1 s)
    if cg is not None and not cg.error and "largest_elevator_step" in cg.items:
        e = cg["largest_elevator_step"]
        sign = cg.data.get("elevator_step_sign", -1.0)
        for where, f in (("inside", 1 - frac), ("beyond", 1 + frac)):
            amp = sign * f * e.value
            sig = scenario_mod.InputSignal(channel="auto.elevator", shape="step", start=step_time, amplitude=amp)
            cases.append(
                {
                    "edge": "largest_elevator_step",
                    "predicted": e.value,
                    "limit": e.limit,
                    "where": where,
                    "value": abs(amp),
                    "unit": "deg",
                    "condition": lambda: one_to_one_condition(inputs),
                    "inputs": (sig,),
                    "watch": {
                        ch: cg[f"{ch}_per_model_elevator"].value * amp for ch in ("direct_lift_flap", "elevator")
                    },
                    "watch_from": step_time,
                }
            )
    rows, summary = [], []
    for c in cases:
        if progress:
            progress(f"verify {c['edge']} {c['where']}: {to_display(c['value'], c['unit']):.4g} {c['unit']}")
        sc = planned_scenario(
            inputs, c["condition"](), name=f"verify_{c['edge']}_{c['where']}", duration=dur, inputs_=c["inputs"]
        )
        messages: list[str] = []

        def grab(k, rec, messages=messages):
            msg = getattr(rec, "message", "")
            if msg and (not messages or messages[-1] != msg):
                messages.append(msg)
            return rec

        try:
            sim = batch.BatchSimulator(sc, keep_records=False)
            sim.tap("vss", grab)
            res = sim.run()
            ev = _first_event(res, sc.engage_frame)
            if c.get("watch"):
                k1 = int(round(c["watch_from"] / sc.dt))
                kt = res.trips[0].frame if res.trips else res.n_frames
                for ch, pred in c["watch"].items():
                    cmd = np.asarray(res.signals[f"cmd.{ch}"])
                    seg = cmd[k1 : max(kt + 1, k1 + 1)] - cmd[k1 - 1]
                    peak = float(seg[np.argmax(np.abs(seg))]) if seg.size else math.nan
                    ev[f"peak_command_increment.{ch}"] = peak
                    ev[f"predicted_increment.{ch}"] = float(pred)
        except (trim.TrimError, ConfigError, ValueError) as exc:
            ev = {"engaged": False, "tripped": False, "error": f"{type(exc).__name__}: {exc}"}
        expected = safety_checks_for(c["limit"])
        verdict, agrees, reached = _verdict(c["where"], expected, ev, messages)
        row = {
            **{k: v for k, v in c.items() if k not in ("condition", "inputs", "watch")},
            **ev,
            "reached": reached,
            "safety_checks": list(expected),
            "agrees": agrees,
            "verdict": verdict,
            "messages": messages[-3:],
        }
        rows.append(row)
        summary.append(
            f"{c['edge']} {c['where']} ({to_display(c['value'], c['unit']):.4g} {c['unit']}; predicted "
            f"{limit_label(c['limit'])} at {to_display(c['predicted'], c['unit']):.4g}): {reached}"
            f"{'; first servo saturation ' + ev['saturation'] if ev.get('saturation') else ''} -> {verdict}"
            + "".join(
                f"; peak {ch} command {ev[f'peak_command_increment.{ch}'] / DEG:+.2f} deg "
                f"(planned {ev[f'predicted_increment.{ch}'] / DEG:+.2f})"
                for ch in c.get("watch", {})
                if f"peak_command_increment.{ch}" in ev
            )
        )
    return {
        "title": "Verification with the batch simulator: just inside and just beyond each predicted edge",
        "cases": rows,
        "summary": summary,
        "tables": [
            {
                "caption": "Each predicted edge flown in the closed loop (core/batch.py)",
                "columns": [
                    "edge",
                    "where",
                    "value",
                    "unit",
                    "predicted limit",
                    "engaged",
                    "first trip (signal)",
                    "first servo saturation",
                    "as predicted",
                ],
                "rows": [
                    [
                        r["edge"],
                        r["where"],
                        to_display(r["value"], r["unit"]),
                        r["unit"],
                        limit_label(r["limit"]),
                        "yes" if r.get("engaged") else "no",
                        r.get("reached", ""),
                        r.get("saturation", ""),
                        "yes" if r["agrees"] else "NO",
                    ]
                    for r in rows
                ],
            }
        ],
        "notes": [
            "'Inside' agrees when the run engages and does not trip; 'beyond' when the safety trip fires (or "
            "refuses to engage) on the check that enforces the predicted limit. 1.15 V_s is an operational limit "
            "with no safety-trip monitor: beyond it the run is expected not to trip.",
        ],
    }
