"""Gain synthesis of the TIFS model-following system (AFFDL-TR-72-39 Sections II.3, II.4, V and VI): a trim
condition, the linearized TIFS there, and from it the whole gain set that :mod:`..blocks.model_following` flies,
feedforward (:mod:`.feedforward`), gust compensation and feedback (:mod:`.feedback`); and its comparison with a
published set (Tables 5.1 to 5.4).

SI in code; gain files in the report's units (:mod:`..blocks.gain_set`). Design notes: docs/model_following.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..blocks.gain_set import (
    CHANNEL_CONTROLS,
    CONTROLS,
    DEFAULT_GUST_CONTROLS,
    DEFAULT_GUSTS,
    DEFAULT_INTEGRATOR_AUTHORITY,
    DEFAULT_SUBSTITUTIONS,
    DYNAMIC_ROWS,
    FORMS,
    DesignPoint,
    EquationsOfMotion,
    Gain,
    GainSet,
    SynthesisError,
    eom_gains,
    ratio_unit,
    report_unit,
)
from ..contract import units
from ..contract.units import DEG, FT
from ..physics.aircraft import load_aircraft
from ..physics.linearize import LinearModel, linearize
from ..physics.trim import TrimError, require_converged, trim
from .feedback import ClosedLoop, actuator_lags, closed_loop, design_feedback, design_structured_feedback
from .feedforward import (
    FeedforwardSolution,
    equations_of_motion,
    feedforward_solution,
    gust_compensation,
    lumped_gains,
    signal_map,
)

# -- the whole synthesis ---------------------------------------------------------------------------------------------


@dataclass
class Synthesis:
    """A synthesized gain set with what it came from and its checks."""

    gains: GainSet
    plant_trim: Any
    linear: LinearModel
    feedforward: FeedforwardSolution
    closed_loop: ClosedLoop
    model_trim: Any = None
    feedback_method: str = ""
    warnings: list[str] = field(default_factory=list)


def _table(values: Mapping[str, Mapping[str, float]], kind: str, source: str) -> dict[str, dict[str, Gain]]:
    return {c: {s: Gain.from_si(v, report_unit(c, s, kind), source) for s, v in d.items()} for c, d in values.items()}


def trim_for(
    condition,
    *,
    aircraft: str = "tifs.yaml",
    model: str | None = None,
    tifs_airspeed: float | None = None,
    match_alpha: bool = False,
    equations: str = "full",
):
    """(TIFS trim, model trim or None, warnings).

    The TIFS is trimmed at ``condition`` as written -- the trim the airframe flies -- at ``tifs_airspeed``
    [m/s TAS] if given (velocity mismatch, Section 2.4). A model is trimmed at ``condition`` too, for the design
    record (its speed against the TIFS's gives V_m/V_p of the pseudo state). With ``match_alpha`` the TIFS
    instead matches the model's angle of attack, hence its attitude, with the direct-lift flaps freed (Section
    3.3.1); if that trim fails or leaves a control outside its travel, the condition as written is used and a
    warning says so."""
    tifs = load_aircraft(aircraft)
    warnings: list[str] = []
    model_trim = None
    cond = condition if tifs_airspeed is None else condition.replace(airspeed=tifs_airspeed, airspeed_kind="tas")
    if model is not None:
        model_trim = require_converged(trim(load_aircraft(model), condition, equations=equations))
    if model_trim is not None and match_alpha:
        fixed = {k: v for k, v in cond.fixed.items() if k != "direct_lift_flap"}
        matched = cond.replace(alpha=model_trim.outputs["alpha"], fixed=fixed)
        try:
            plant = require_converged(trim(tifs, matched, equations=equations))
            outside = plant.aircraft.controls_outside_travel(plant.controls)
            if outside:
                raise TrimError(f"controls outside travel: {sorted(outside)}")
            return plant, model_trim, warnings + list(plant.warnings)
        except TrimError as exc:
            warnings.append(f"TIFS cannot match the model's alpha ({exc}); trimmed at the condition as written")
    plant = require_converged(trim(tifs, cond, equations=equations))
    return plant, model_trim, warnings + list(plant.warnings)


def synthesize(
    condition,
    *,
    forms: Mapping[str, str] | None = None,
    controls: Sequence[str] = CONTROLS,
    gusts: Sequence[str] = DEFAULT_GUSTS,
    gust_controls: Sequence[str] | None = None,
    feedback: GainSet | str = "design",
    substitutions: Mapping[str, Mapping[str, str]] | None = None,
    density_feedforward: bool = True,
    name: str | None = None,
    prune: float = 1e-9,
    **trim_options: Any,
) -> Synthesis:
    """Trim the TIFS (:func:`trim_for`), linearize, and synthesize feedforward (lumped or
    equations-of-motion form per channel), gust compensation and feedback, with the closed-loop eigenvalues at
    the condition. ``feedback``: "design" (:func:`design_structured_feedback`, the report's loop structure),
    "lqr" (:func:`design_feedback`, full-state) or a loaded GainSet whose feedback is copied.
    ``gust_controls`` get gust compensation (default all but the throttle, :data:`DEFAULT_GUST_CONTROLS`;
    without the throttle the X-force row is left out of (6.3)). ``prune`` drops lumped gains below that many
    rad per SI unit (round-off). ``trim_options`` are :func:`trim_for`'s keywords (``aircraft``, ``model``,
    ``tifs_airspeed``, ``match_alpha``, ``equations``)."""
    forms = {"longitudinal": "lumped", "lateral": "lumped", **(forms or {})}
    for ch, f in forms.items():
        if ch not in CHANNEL_CONTROLS or f not in FORMS:
            raise SynthesisError(f"form {ch}={f}: channels {list(CHANNEL_CONTROLS)}, forms {list(FORMS)}")
    controls = tuple(controls)
    plant, model_trim, warnings = trim_for(condition, **trim_options)
    lin = linearize(plant)
    smap = signal_map(lin)
    lags = {c: v for c, v in actuator_lags().items() if c in controls}
    sol = feedforward_solution(lin, controls)
    if sol.rank < len(controls):
        warnings.append(f"G_p has rank {sol.rank} < {len(controls)} controls: the least-squares solution is used")
    subs = DEFAULT_SUBSTITUTIONS if substitutions is None else substitutions
    ff, eoms = _feedforward(lin, sol, controls, forms, smap, subs, density_feedforward, prune)
    gctl = tuple(c for c in (DEFAULT_GUST_CONTROLS if gust_controls is None else gust_controls) if c in controls)
    grows = DYNAMIC_ROWS if "throttle" in gctl else tuple(r for r in DYNAMIC_ROWS if r != "V")
    gust = gust_compensation(lin, gctl, gusts, grows) if gusts and gctl else {}
    gust = {c: {g: v for g, v in d.items() if abs(v) > prune} for c, d in gust.items()}
    fb_values, fb, authority, method = _feedback(feedback, lin, controls, lags, prune)
    cl = closed_loop(lin, fb_values, controls, smap=smap, lags=lags)
    if not cl.stable:
        warnings.append("the closed-loop error dynamics (through the surface lags) are NOT stable at this condition")
    design = _design_point(plant, model_trim)
    eig = ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in sorted(cl.eigenvalues, key=lambda z: (z.real, z.imag)))
    notes = (
        f"feedforward: eq. (2.34) solved exactly (rank {sol.rank}, condition {sol.condition:.3g}); "
        f"forms: {dict(forms)}",
        f"gust compensation: eq. (6.3) for {list(gusts)} with {list(gctl)} over the rows {list(grows)}",
        f"feedback: {method}",
        f"closed-loop error eigenvalues through the servo lags [1/s]: {eig}",
        *warnings,
    )
    gs = GainSet(
        name=name or f"synthesized_{plant.condition.name or 'condition'}",
        description=f"Synthesized from the linearized TIFS at {plant.condition.name or 'the condition'}"
        + (f" for the model {design.model}" if design.model else ""),
        source="tifs gains --synthesize (tifs_vss.core.design.gain_synthesis)",
        design=design,
        feedforward=ff,
        forms=dict(forms),
        equations_of_motion=eoms,
        gust=_table(gust, "gust", "synthesized, eq. (6.3)"),
        feedback=fb,
        integrator_authority=authority,
        notes=notes,
    )
    return Synthesis(gs, plant, lin, sol, cl, model_trim, method, warnings)


def _feedforward(lin, sol, controls, forms, smap, substitutions, density_feedforward: bool, prune: float):
    """The feedforward gains per control, lumped (Tables 5.1, 5.3) or equations-of-motion form per channel."""
    lumped = lumped_gains(sol.P, controls, smap, substitutions)
    src = "synthesized, eq. (2.34)"
    ff: dict[str, dict[str, Gain]] = {}
    eoms: dict[str, EquationsOfMotion] = {}
    for channel, chc in CHANNEL_CONTROLS.items():
        present = [c for c in chc if c in controls]
        if forms[channel] == "equations_of_motion" and present:
            eom = equations_of_motion(lin, channel, controls=present, density_feedforward=density_feedforward)
            eoms[channel] = eom
            ff.update(eom_gains(eom))
            continue
        for c in present:
            gains = {s: v for s, v in lumped[c].items() if abs(v) > prune and (density_feedforward or s != "h")}
            ff[c] = {s: Gain.from_si(v, report_unit(c, s), src) for s, v in gains.items()}
    return ff, eoms


def _feedback(feedback, lin, controls, lags, prune: float):
    """The feedback: copied from a loaded GainSet, or designed ("design" structured, "lqr" full state).
    Returns (values, gain table, integrator authority, the method in words)."""
    if isinstance(feedback, GainSet):
        fb_values = {c: d for c, d in feedback.values("feedback").items() if c in controls}
        fb = {c: dict(d) for c, d in feedback.feedback.items() if c in controls}
        authority = dict(feedback.integrator_authority)
        method = f"loaded from {feedback.name} ({feedback.file or 'gain set'})"
    elif feedback in ("design", "lqr"):
        if feedback == "design":
            fb_values, rep = design_structured_feedback(lin, controls=controls, lags=lags)
            src = "designed, LQ-optimal with the structure of Tables 5.2 and 5.4"
            method = (
                "LQ-optimal output feedback with the loop structure of Tables 5.2 and 5.4 (present gains and the "
                "previous flap and throttle integrals as the start, Bryson weights, through the servo lags): "
                f"cost {rep['initial_cost']:.4g} -> {rep['cost']:.4g}"
            )
        else:
            fb_values = design_feedback(lin, controls)
            src = "designed, full-state LQR"
            method = "full-state LQR on the error dynamics with integrals of theta, beta and V (Bryson weights)"
        fb_values = {c: {e: v for e, v in d.items() if abs(v) > prune} for c, d in fb_values.items()}
        fb = _table(fb_values, "error", src)
        authority = {c: v * DEG for c, v in DEFAULT_INTEGRATOR_AUTHORITY.items()}
    else:
        raise SynthesisError(f"feedback {feedback!r}: 'design', 'lqr' or a loaded GainSet")
    return fb_values, fb, authority, method


def _design_point(plant, model_trim) -> DesignPoint:
    """The condition the gains are designed for, with the model's speed ratio (Section 2.4)."""
    o = plant.outputs
    ratio = 1.0
    if model_trim is not None:
        ratio = float(model_trim.outputs["inertial_speed"] / o["inertial_speed"])
    design = DesignPoint(
        condition=plant.condition.name,
        altitude=float(o["altitude"]),
        airspeed=float(o["airspeed"]),
        alpha=float(o["alpha"]),
        theta=float(o["theta"]),
        dynamic_pressure=float(o["dynamic_pressure"]),
        model=model_trim.aircraft.name if model_trim is not None else "",
        speed_ratio=ratio,
    )
    return design


# -- comparison with a published set -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Comparison:
    """One gain of a published set beside the synthesized one (SI values; ratio = synthesized / published)."""

    part: str
    control: str
    signal: str
    published: float
    synthesized: float
    unit: str
    source: str

    @property
    def ratio(self) -> float:
        return self.synthesized / self.published if self.published else math.nan

    @property
    def sign_agrees(self) -> bool:
        return bool(self.published != 0.0 and np.sign(self.published) == np.sign(self.synthesized))

    def report(self) -> tuple[float, float]:
        """(published, synthesized) in the published unit."""
        f = ratio_unit(self.unit)[0]
        return self.published / f, self.synthesized / f


COMPARE_ALIASES = {"n_z": "n_z_wind", "n_y": "n_y_wind"}


def compare(
    published: GainSet,
    synthesized: GainSet,
    parts: Sequence[str] = ("feedforward", "gust"),
    aliases: Mapping[str, str] = COMPARE_ALIASES,
) -> list[Comparison]:
    """Every gain of ``published`` in ``parts`` beside the synthesized gain on the same signal (0 if absent).

    Where the synthesized set lacks the signal, an alias stands in: the report's Delta n_z of the
    equations-of-motion form (5.3) is the wind-axis n_z of our form (the two differ by alpha n_x)."""
    rows = []
    for part in parts:
        pub, syn = getattr(published, part), getattr(synthesized, part)
        for c, d in pub.items():
            for s, g in d.items():
                mine = syn.get(c, {})
                v = mine.get(s) or mine.get(aliases.get(s, s))
                rows.append(Comparison(part, c, s, g.value, v.value if v else 0.0, g.unit, g.source))
    return rows


def format_comparison(rows: Sequence[Comparison]) -> str:
    """A table: gain, published, synthesized, ratio, sign agreement (published units)."""
    lines = [f"{'gain':<38} {'unit':<16} {'published':>11} {'synthesized':>12} {'ratio':>7}  sign  source"]
    for r in rows:
        p, s = r.report()
        ratio = f"{r.ratio:7.3f}" if r.published else "    -  "
        sign = ("yes" if r.sign_agrees else "NO") if r.published else "n/a"
        lines.append(
            f"{r.control + '/' + r.signal:<38} {r.unit:<16} {p:11.4g} {s:12.4g} {ratio}  {sign:<4}  {r.source}"
        )
    return "\n".join(lines)


def format_gain_set(gs: GainSet) -> str:
    """Human-readable gain set in the report's units."""
    lines = [f"gain set {gs.name}: {gs.description}"]
    if gs.design:
        d = gs.design
        lines.append(
            f"  design: {d.condition} h {d.altitude / FT:.0f} ft, V_t {d.airspeed / FT:.1f} ft/s, "
            f"alpha {d.alpha / DEG:.2f} deg, theta {d.theta / DEG:.2f} deg, "
            f"q-bar {d.dynamic_pressure / units.PSF:.1f} psf"
            + (f", model {d.model}, V_m/V_p {d.speed_ratio:.4f}" if d.model else "")
        )
    for part, title in (("feedforward", "feedforward"), ("gust", "gust compensation"), ("feedback", "feedback")):
        table = getattr(gs, part)
        if not table:
            continue
        lines.append(f"  {title}:")
        for c, d in table.items():
            for s, g in d.items():
                lines.append(f"    ({c}/{s}){'':<{max(1, 34 - len(c) - len(s))}} {g.raw: .5g} {g.unit}")
    for ch, eom in gs.equations_of_motion.items():
        lines.append(f"  {ch} equations of motion {list(eom.equations)} for {list(eom.controls)}:")
        for k, g in eom.derivatives.items():
            lines.append(f"    {k:<20} {g.raw: .6g} {g.unit}")
    for n in gs.notes:
        lines.append(f"  note: {n}")
    return "\n".join(lines)


def gain_set_json(gs: GainSet) -> dict[str, Any]:
    """JSON-friendly: SI values and the as-written report values."""

    def table(t):
        return {
            c: {s: {"si": g.value, "value": g.raw, "unit": g.unit, "source": g.source} for s, g in d.items()}
            for c, d in t.items()
        }

    return {
        "name": gs.name,
        "description": gs.description,
        "design": dataclasses.asdict(gs.design) if gs.design else None,
        "forms": gs.forms,
        "feedforward": table(gs.feedforward),
        "gust_compensation": table(gs.gust),
        "feedback": table(gs.feedback),
        "equations_of_motion": {
            ch: {
                "equations": list(e.equations),
                "controls": list(e.controls),
                "airspeed_m_s": e.airspeed,
                "derivatives_si": {k: g.value for k, g in e.derivatives.items()},
            }
            for ch, e in gs.equations_of_motion.items()
        },
        "integrator_authority_rad": gs.integrator_authority,
        "open_loops": list(gs.open_loops),
        "notes": list(gs.notes),
    }
