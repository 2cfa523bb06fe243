"""The model-following block (tifs_vss/core/blocks/model_following.py): the control law of AFFDL-TR-72-39 Section V
(feedforward + feedback + gust compensation, eqs. 5.1-5.5), engage transients (Section 2.5), loop switches
(Section 6.3), anti-windup, the pseudo angle of attack (2.46)-(2.47), and the nonlinear identity check:
the TIFS following the TIFS itself (config/models/tifs_identity.yaml) with the feedforward alone."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tifs_vss.core.blocks import gain_set
from tifs_vss.core.blocks.airframe import Airframe
from tifs_vss.core.blocks.model_computer import EnsembleModelComputer, ModelComputer
from tifs_vss.core.blocks.model_following import ModelFollowing, ModelFollowingSettings, control_shapes
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.units import DEG, FT
from tifs_vss.core.design import gain_synthesis as gs
from tifs_vss.core.physics.trim import load_condition

ENGAGED = signals.VssStatus(state=signals.VssStatus.STATE_ENGAGED)
DISENGAGED = signals.VssStatus(state=signals.VssStatus.STATE_DISENGAGED)
TRIPPED = signals.VssStatus(state=signals.VssStatus.STATE_TRIPPED)
DT = 0.01


@pytest.fixture(scope="module")
def syn():
    """Gains synthesized at the landing-approach island (feedback: the structured design)."""
    return gs.synthesize(load_condition("conditions/landing_approach_island.yaml"))


@pytest.fixture(scope="module")
def rec(syn):
    """make(dx=..., controls=...) -> an AircraftState of the TIFS trim with a full-state perturbation."""
    tr = syn.plant_trim
    dyn = tr.dynamics
    names = ("north", "east", "down", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi")

    def make(controls=None, **dx):
        x = tr.x.copy()
        for k, v in dx.items():
            x[names.index(k)] += v
        u = dict(tr.controls)
        u.update(controls or {})
        return dyn.state_record(dyn.from_full(x), u)

    return make


@pytest.fixture(scope="module")
def pilot(syn):
    return signals.SurfaceCommands(source="safety_pilot", **{c: syn.plant_trim.controls[c] for c in gain_set.CONTROLS})


def _u(cmd) -> np.ndarray:
    return np.array([getattr(cmd, c) for c in gain_set.CONTROLS], dtype=float)


def _block(syn, **kw):
    """The law's algebra is checked on the linear law (no control shapes); the shapes have their own tests."""
    kw.setdefault("shapes", {})
    return ModelFollowing(syn.gains, ModelFollowingSettings(**kw))


# -- engagement ---------------------------------------------------------------------------------------------


def test_disengaged_it_tracks_the_safety_pilot_and_engages_smoothly(syn, rec, pilot):
    """Section 2.5: while disengaged the commands are the safety pilot's positions and the
    integrators hold at zero; on the first engaged frame (vss[k-1] ENGAGED) the command is still exactly the
    safety pilot's -- whatever the model and TIFS states, and whatever gust is blowing -- and only then do the
    increments start."""
    mf = _block(syn)
    model, tifs = rec(q=0.02, theta=0.01, w=0.5, r=-0.01), rec()
    gust = signals.GustEstimate(source=1, alpha_g=2 * DEG, beta_g=-1 * DEG, airspeed_g=1.0)
    moving = pilot
    for k in range(5):
        moving = dataclasses.replace(pilot, elevator=pilot.elevator + 0.001 * k)
        cmd, err = mf.step(DT, model, tifs, gust, DISENGAGED, moving)
        np.testing.assert_array_equal(_u(cmd), _u(moving))
        assert cmd.source == "safety_pilot" and math.isnan(cmd.fowler_flap) and math.isnan(cmd.gear)
        assert all(v == 0.0 for v in mf.integrators.values())
        assert err.e_q == pytest.approx(0.02, rel=1e-9)  # disengaged: the absolute model-minus-TIFS difference
    cmd, err = mf.step(DT, model, tifs, gust, ENGAGED, moving)
    np.testing.assert_allclose(_u(cmd), _u(moving), rtol=0, atol=1e-15)
    assert cmd.source == "model_following" and err.e_q == 0.0 and err.e_theta == 0.0
    # the safety pilot's controls are disconnected once engaged: the reference stays the engage position
    cmd2, _ = mf.step(DT, model, tifs, gust, ENGAGED, pilot)
    np.testing.assert_allclose(_u(cmd2), _u(moving), atol=1e-15)
    # an increment of the model now moves the surfaces
    cmd3, err3 = mf.step(DT, rec(q=0.03, theta=0.01, w=0.5, r=-0.01), tifs, gust, ENGAGED, pilot)
    assert err3.e_q == pytest.approx(0.01, rel=1e-9)
    assert np.linalg.norm(_u(cmd3) - _u(moving)) > 1e-4


def test_disengage_returns_to_the_safety_pilot_and_reengage_restarts_the_integrators(syn, rec, pilot):
    mf = _block(syn)
    tifs = rec()
    mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
    for _ in range(20):
        mf.step(DT, rec(theta=0.02, v=0.5), tifs, None, ENGAGED, pilot)
    assert mf.integrators["int_theta"] == pytest.approx(20 * DT * 0.02, rel=1e-6)
    assert mf.integrators["int_beta"] != 0.0
    for vss in (TRIPPED, DISENGAGED):
        cmd, _ = mf.step(DT, rec(theta=0.02), tifs, None, vss, pilot)
        np.testing.assert_array_equal(_u(cmd), _u(pilot))
        assert all(v == 0.0 for v in mf.integrators.values())
    cmd, _ = mf.step(DT, rec(theta=0.02), tifs, None, ENGAGED, pilot)  # re-engage: new references
    np.testing.assert_allclose(_u(cmd), _u(pilot), atol=1e-15)


def test_no_status_yet_is_disengaged(syn, rec, pilot):
    """Frame 0 of a run has no vss[k-1]: the block is disengaged (the model computer too, core/sim/batch.py)."""
    mf = _block(syn)
    cmd, _ = mf.step(DT, rec(q=0.01), rec(), None, None, pilot)
    assert not mf.engaged and cmd.source == "safety_pilot"
    np.testing.assert_array_equal(_u(cmd), _u(pilot))


# -- the three parts and their switches -------------------------------------------------------------------------


def _three_frames(mf, rec, pilot, gust=None):
    """Engage on trim, then two frames with the model off the TIFS in every axis (and integrals running)."""
    tifs = rec()
    g0 = signals.GustEstimate(source=1, alpha_g=0.0, beta_g=0.0, airspeed_g=0.0) if gust is not None else None
    mf.step(DT, tifs, tifs, g0, ENGAGED, pilot)
    model = rec(u=0.5, v=0.4, w=0.3, p=0.01, q=0.02, r=-0.015, phi=0.01, theta=0.02, psi=0.01)
    mf.step(DT, model, tifs, gust, ENGAGED, pilot)
    return mf.step(DT, model, tifs, gust, ENGAGED, pilot)


def test_each_feedback_loop_opens_on_its_own(syn, rec, pilot):
    """Section 6.3 flew the side-force-surface loop open: opening one loop (control, error) changes that
    control's command by exactly -K e and leaves every other command as it was."""
    base_cmd, base_err = _three_frames(_block(syn), rec, pilot)
    base = _u(base_cmd)
    errors = {**{f: getattr(base_err, f) for f in dir(base_err) if f.startswith(("e_", "int_e_"))}}
    field = {**{e: f"e_{e}" for e in ("alpha", "theta", "q", "beta", "phi", "psi", "p", "r", "airspeed")}}
    field.update(int_theta="int_e_theta", int_beta="int_e_beta", int_airspeed="int_e_airspeed", int_alpha="int_e_alpha")
    n = 0
    for c, d in syn.gains.feedback.items():
        for e, g in d.items():
            mf = _block(syn, open_loops=(f"{c}.{e}",))
            assert not mf.loop_closed(c, "feedback", e) and mf.loop_closed(c, "feedback")
            u = _u(_three_frames(mf, rec, pilot)[0])
            i = gain_set.CONTROLS.index(c)
            others = [j for j in range(len(gain_set.CONTROLS)) if j != i]
            np.testing.assert_allclose(u[others], base[others], rtol=0, atol=1e-14)
            if e in field:
                assert base[i] - u[i] == pytest.approx(g.value * errors[field[e]], rel=1e-9, abs=1e-14), (c, e)
            else:
                assert u[i] != base[i]  # alpha_dot, airspeed_dot: errors the record does not carry
            n += 1
    assert n == sum(len(d) for d in syn.gains.feedback.values()) >= 10
    # a whole control's feedback at once
    u = _u(_three_frames(_block(syn, open_loops=("side_force_surface",)), rec, pilot)[0])
    i = gain_set.CONTROLS.index("side_force_surface")
    assert u[i] != base[i] and np.allclose(np.delete(u, i), np.delete(base, i), atol=1e-14)


def test_feedforward_and_gust_switch_per_control(syn, rec, pilot):
    gust = signals.GustEstimate(source=1, alpha_g=1.0 * DEG, beta_g=0.5 * DEG, airspeed_g=0.0)
    base = _u(_three_frames(_block(syn), rec, pilot, gust)[0])
    for part, key in (("feedforward", "feedforward_off"), ("gust", "gust_off")):
        for i, c in enumerate(gain_set.CONTROLS):
            table = syn.gains.feedforward if part == "feedforward" else syn.gains.gust
            mf = _block(syn, **{key: (c,)})
            assert not mf.loop_closed(c, part)
            u = _u(_three_frames(mf, rec, pilot, gust)[0])
            np.testing.assert_allclose(np.delete(u, i), np.delete(base, i), rtol=0, atol=1e-14)
            assert (u[i] != base[i]) == bool(table.get(c)), (part, c)
    with pytest.raises(ValueError):
        _block(syn).set_loop("spoiler")
    with pytest.raises(ValueError):
        _block(syn).set_loop("rudder", "feedback", error="nonsense", closed=False)


def test_phase_ii_flies_with_the_side_force_surface_loop_open(pilot, rec):
    """Section 6.3: "the best model following has been obtained when the side force surfaces were operated open
    loop" -- config/gains/phase_ii.yaml says so, and the block obeys."""
    mf = ModelFollowing.from_config("gains/phase_ii.yaml")
    assert not mf.loop_closed("side_force_surface") and mf.loop_closed("side_force_surface", "feedforward")
    assert mf.loop_closed("rudder") and mf.loop_closed("elevator")
    cmd, _ = mf.step(DT, rec(), rec(), None, ENGAGED, pilot)
    assert np.all(np.isfinite(_u(cmd)))


# -- integrators --------------------------------------------------------------------------------------------


def test_anti_windup_stops_an_integral_whose_surface_is_beyond_travel(syn, rec, pilot):
    """Conditional integration: with the elevator commanded beyond its travel by a large pitch error, the
    theta integral (which pushes the same way) stops; and no integral ever gives a surface more than its
    integrator_authority."""
    tifs = rec()
    mf = _block(syn)
    mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
    big = rec(theta=0.5)  # 29 deg of pitch error: the elevator goes to its stop
    values = []
    for _ in range(30):
        cmd, err = mf.step(DT, big, tifs, None, ENGAGED, pilot)
        values.append(mf.integrators["int_theta"])
    assert mf.saturated["elevator"]
    assert values[-1] == values[-2]  # frozen
    mf2 = _block(syn)
    mf2.step(DT, tifs, tifs, None, ENGAGED, pilot)
    small = rec(theta=0.002)
    for _ in range(3000):
        mf2.step(DT, small, tifs, None, ENGAGED, pilot)
    k = {c: abs(d["int_theta"].value) for c, d in syn.gains.feedback.items() if "int_theta" in d}
    bound = min(syn.gains.integrator_authority[c] / v for c, v in k.items())
    assert abs(mf2.integrators["int_theta"]) == pytest.approx(bound)


# -- gusts ------------------------------------------------------------------------------------------------------


def test_gust_compensation_acts_on_the_increment_from_engage(syn, rec, pilot):
    """The steady gust at engage is part of the trim (module doc); a change of alpha_g by 1 deg moves each
    surface by its (6.3) gain; gust_reference="zero" compensates the whole gust; SOURCE_NONE is smooth air."""
    tifs = rec()
    g = syn.gains.values("gust")

    def run(reference, alpha_g0, alpha_g1, source=1):
        mf = _block(syn, gust_reference=reference, open_loops=tuple(gain_set.CONTROLS))
        mf.step(DT, tifs, tifs, signals.GustEstimate(source=source, alpha_g=alpha_g0, beta_g=0.0), ENGAGED, pilot)
        return _u(
            mf.step(DT, tifs, tifs, signals.GustEstimate(source=source, alpha_g=alpha_g1, beta_g=0.0), ENGAGED, pilot)[
                0
            ]
        )

    expected = np.array([g.get(c, {}).get("alpha_g", 0.0) for c in gain_set.CONTROLS]) * 1.0 * DEG
    np.testing.assert_allclose(run("engage", 4 * DEG, 5 * DEG) - _u(pilot), expected, atol=1e-12)
    np.testing.assert_allclose(run("zero", 4 * DEG, 5 * DEG) - _u(pilot), 5 * expected, atol=1e-12)
    np.testing.assert_allclose(run("zero", 4 * DEG, 5 * DEG, source=0), _u(pilot), atol=1e-15)


def test_unobservable_gust_components_are_ignored_and_a_failed_vane_reaches_the_commands(syn, rec, pilot):
    """The estimator reports p_g (and without the frozen-field method q_g, r_g) as NaN: components without
    gains are ignored. A NaN in alpha_g, which has gains, makes those controls' commands NaN -- the safety
    trip trips on a non-finite command (CAUSE_NON_FINITE) instead of the vane failure passing silently."""
    tifs = rec()
    mf = _block(syn)
    ok = signals.GustEstimate(source=1, alpha_g=0.0, beta_g=0.0, p_g=math.nan, q_g=math.nan, r_g=math.nan)
    cmd, _ = mf.step(DT, tifs, tifs, ok, ENGAGED, pilot)
    assert np.all(np.isfinite(_u(cmd)))
    bad = dataclasses.replace(ok, alpha_g=math.nan)
    u = _u(mf.step(DT, tifs, tifs, bad, ENGAGED, pilot)[0])
    has = [c for c in gain_set.CONTROLS if syn.gains.gust.get(c, {}).get("alpha_g")]
    for i, c in enumerate(gain_set.CONTROLS):
        assert np.isnan(u[i]) == (c in has), c


# -- signals ----------------------------------------------------------------------------------------------------


def test_errors_are_inertial(syn, rec, pilot):
    """Section 2.5: the compared signals are inertial. A gust in the TIFS's air data (its total alpha, beta and
    airspeed) does not enter the errors; the inertial motion does."""
    mf = _block(syn)
    tifs = rec()
    mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
    gusty = dataclasses.replace(tifs, alpha=tifs.alpha + 0.05, beta=tifs.beta + 0.03, airspeed=tifs.airspeed + 3.0)
    _, err = mf.step(DT, tifs, gusty, None, ENGAGED, pilot)
    assert err.e_alpha == 0.0 and err.e_beta == 0.0 and err.e_airspeed == 0.0
    _, err = mf.step(DT, tifs, rec(w=1.0), None, ENGAGED, pilot)  # the TIFS sinks relative to the model
    assert err.e_alpha == pytest.approx(-math.atan2(tifs.w + 1.0, tifs.u) + math.atan2(tifs.w, tifs.u), rel=1e-9)


def test_pseudo_angle_of_attack_with_speed_mismatch(syn, rec, pilot):
    """(2.47): with V_m/V_p = 0.8 the model's Delta alpha becomes Delta alpha + 0.2 (Delta theta - Delta alpha)
    in the errors (and the feedforward); with pseudo_state off it is Delta alpha."""
    tifs = rec()
    model = rec(w=0.6, theta=0.01)
    d_alpha = math.atan2(tifs.w + 0.6, tifs.u) - math.atan2(tifs.w, tifs.u)
    for pseudo, expected in ((True, d_alpha + 0.2 * (0.01 - d_alpha)), (False, d_alpha)):
        mf = _block(syn, speed_ratio=0.8, pseudo_state=pseudo)
        mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
        _, err = mf.step(DT, model, tifs, None, ENGAGED, pilot)
        assert err.e_alpha == pytest.approx(expected, rel=1e-9)
    assert _block(syn).speed_ratio == syn.gains.design.speed_ratio == 1.0


def _f_3_12(dz_deg):
    """The (3.12) shape function f(z) and its slope f'(z), z = (delta_z + 3.5)/30."""
    z = (np.asarray(dz_deg, dtype=float) + 3.5) / 30.0
    return z * (0.3 + z * z) / (0.1 + z * z), 1.0 + 0.2 * (0.1 - z * z) / (0.1 + z * z) ** 2


def test_the_flap_shape_is_eq_3_12():
    """control_shapes(): the direct-lift flaps' C_L over their travel is .34 f(z) of (3.12), the only control with
    a shape. Its slope .34/30 f'(z) per deg runs from 3 x .34/30 at delta_z = -3.5 deg to 0.772 x at the Section
    5.3 trim (17 deg) and 2.155 x at the landing island's 0.6 deg (table of 0.05 deg: values within 1e-6 of C_L,
    slopes within 1e-6 relative); the inverse returns the position to 1e-9 rad, beyond the travel too, where the
    shape goes on with its end slopes (a command past a stop must still reach the safety trip)."""
    shapes = control_shapes()
    assert set(shapes) == {"direct_lift_flap"}
    sh = shapes["direct_lift_flap"]
    dz = np.array([-35.0, -3.5, 0.6, 5.15, 17.0, 35.0])
    f, fp = _f_3_12(dz)
    np.testing.assert_allclose(sh.value(dz * DEG) - sh.value(0.0), 0.34 * (f - _f_3_12(0.0)[0]), atol=1e-6)
    np.testing.assert_allclose(sh.derivative(dz * DEG) * DEG, 0.34 / 30.0 * fp, rtol=1e-6)
    assert fp[[1, 2, 4]] == pytest.approx([3.0, 2.155, 0.772], abs=1e-3)
    u = np.linspace(-50.0, 50.0, 201) * DEG
    np.testing.assert_allclose(sh.inverse(sh.value(u)), u, rtol=0, atol=1e-9)
    assert sh.value(45 * DEG) - sh.value(40 * DEG) == pytest.approx(sh.derivative(40 * DEG) * 5 * DEG, rel=1e-9)


def test_a_shaped_flap_command_makes_the_lift_the_linear_law_sized(syn, rec, pilot):
    """Module doc, "Control shapes": the flaps' linear increment (feedforward + gust + feedback) is read as a lift
    increment at the engage position's slope, C_L(delta) - C_L(delta_engage) = C_L'(delta_engage) Delta delta,
    exactly however large; every other control commands what the linear law commands."""
    shape = control_shapes()["direct_lift_flap"]
    linear, shaped = _block(syn), _block(syn, shapes=control_shapes())
    tifs, model = rec(), rec(w=2.0, q=0.02)
    out = []
    for mf in (linear, shaped):
        mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
        out.append(_u(mf.step(DT, model, tifs, None, ENGAGED, pilot)[0]))
    i = gain_set.CONTROLS.index("direct_lift_flap")
    du = out[0][i] - pilot.direct_lift_flap
    assert abs(du) > 5 * DEG and abs(out[1][i] - out[0][i]) > 0.5 * DEG  # a large increment: the shape matters
    lift = shape.value(out[1][i]) - shape.value(pilot.direct_lift_flap)
    assert lift == pytest.approx(shape.derivative(pilot.direct_lift_flap) * du, rel=1e-9)
    others = [j for j in range(len(gain_set.CONTROLS)) if j != i]
    np.testing.assert_array_equal(out[0][others], out[1][others])


def test_the_model_is_followed_in_the_tifs_axes(syn, rec, pilot):
    """Sections 2.4 and 2.5: the model trimmed 10 deg nose-up against the TIFS, rolling at 0.1 rad/s about its own
    x axis, asks the TIFS for a roll of 0.1 cos(10 deg) and a yaw of -0.1 sin(10 deg); a change of its n_x by 0.1
    is -0.1 sin(10 deg) of n_z for the TIFS. With plant_axes=False the model's own axes are compared."""
    d = 10 * DEG
    tifs, model0 = rec(), rec(theta=d)
    rolling = rec(theta=d, p=0.1)
    pushed = dataclasses.replace(model0, n_x=model0.n_x + 0.1)
    for plant_axes in (True, False):
        mf = _block(syn, plant_axes=plant_axes)
        mf.step(DT, model0, tifs, None, ENGAGED, pilot)  # the first engaged frame sets the axes
        _, roll = mf.step(DT, rolling, tifs, None, ENGAGED, pilot)
        _, push = mf.step(DT, pushed, tifs, None, ENGAGED, pilot)
        c, s = (math.cos(d), math.sin(d)) if plant_axes else (1.0, 0.0)
        # to 1e-4: the island's trim has 0.24 deg of bank, the offset is not a pure pitch (sin .24 sin 10 x 0.1)
        assert roll.e_p == pytest.approx(0.1 * c, abs=1e-4) and roll.e_r == pytest.approx(-0.1 * s, abs=1e-4)
        assert roll.e_theta == pytest.approx(0.0, abs=1e-4) and roll.e_q == pytest.approx(0.0, abs=1e-4)
        assert push.e_n_z == pytest.approx(-0.1 * s, abs=1e-4)


def test_feedback_scheduled_with_dynamic_pressure(syn, rec, pilot):
    """Section 2.3: "making the feedback gains functions of dynamic pressure": at half the design q-bar the
    feedback increments double."""
    tifs = rec()
    low = dataclasses.replace(tifs, dynamic_pressure=0.5 * syn.gains.design.dynamic_pressure)
    model = rec(theta=0.01, p=0.01)
    out = []
    for schedule in (False, True):
        mf = _block(syn, schedule_feedback=schedule, feedforward_off=gain_set.CONTROLS)
        mf.step(DT, low, low, None, ENGAGED, pilot)
        out.append(_u(mf.step(DT, model, low, None, ENGAGED, pilot)[0]) - _u(pilot))
    np.testing.assert_allclose(out[1], 2.0 * out[0], rtol=1e-9, atol=1e-15)
    with pytest.raises(ValueError, match="dynamic_pressure"):
        ModelFollowing(gain_set.load_gain_set("gains/phase_i.yaml"), ModelFollowingSettings(schedule_feedback=True))


def test_bad_input_never_crashes_and_never_passes_silently(syn, rec, pilot):
    mf = _block(syn)
    for dt in (0.0, -0.01, math.nan, math.inf, "0.01"):
        with pytest.raises(ValueError):
            mf.step(dt, rec(), rec(), None, ENGAGED, pilot)
    tifs = rec()
    mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
    cmd, _ = mf.step(DT, dataclasses.replace(tifs, q=math.nan), tifs, None, ENGAGED, pilot)
    assert np.any(np.isnan(_u(cmd)))  # reaches the safety trip as a non-finite command


def test_an_ensemble_equals_its_single_runs(syn, rec, pilot):
    """Every record field an array over 3 members (different motions, one member disengaged) gives per member
    exactly what a single block gives."""
    tifs = rec()
    models = [rec(q=0.01 * i, theta=0.005 * i, v=0.3 * i) for i in range(3)]
    states = [1, 1, 0]

    def stack(recs):
        return dataclasses.replace(
            recs[0], **{f: np.array([getattr(r, f) for r in recs]) for f in signals.numeric_fields(type(recs[0]))}
        )

    batch = _block(syn)
    singles = [_block(syn) for _ in range(3)]
    for frame in range(4):
        ms = models if frame else [tifs] * 3
        vss = signals.VssStatus(state=np.array(states))
        cmd_b, err_b = batch.step(DT, stack(ms), stack([tifs] * 3), None, vss, pilot)
        for i in range(3):
            cmd_s, err_s = singles[i].step(DT, ms[i], tifs, None, signals.VssStatus(state=states[i]), pilot)
            np.testing.assert_allclose(_u(cmd_b)[:, i], _u(cmd_s), rtol=1e-12, atol=1e-15)
            assert err_b.e_theta[i] == pytest.approx(err_s.e_theta, abs=1e-15)


def test_equations_of_motion_and_lumped_laws_command_the_same(rec, pilot):
    """Both forms of the longitudinal law (5.2)-(5.4) and (5.5) from the same trim command the same surfaces
    (the forms agree to first order, module doc). The model is the TIFS itself, off trim and with its own
    surfaces moved by half a degree, so both must return those surface increments (within 5 %: second-order
    remainder) and agree with each other within 1 % of the largest."""
    cond = load_condition("conditions/landing_approach_island.yaml")
    lumped = gs.synthesize(cond, feedback="lqr")
    eom = gs.synthesize(cond, forms={"longitudinal": "equations_of_motion"}, feedback=lumped.gains)
    tifs = rec()
    du = {"elevator": -0.5 * DEG, "throttle": 0.5 * DEG, "direct_lift_flap": 0.5 * DEG}
    model = rec(controls={c: pilot_value + du[c] for c, pilot_value in ((c, getattr(pilot, c)) for c in du)},
                w=0.2, q=0.002, theta=0.002, u=0.2)  # fmt: skip
    out = []
    for gains in (lumped.gains, eom.gains):
        mf = ModelFollowing(gains, ModelFollowingSettings(open_loops=gain_set.CONTROLS))
        mf.step(DT, tifs, tifs, None, ENGAGED, pilot)
        out.append(_u(mf.step(DT, model, tifs, None, ENGAGED, pilot)[0]) - _u(pilot))
    scale = max(abs(v) for v in du.values())
    for c in gain_set.LONGITUDINAL_CONTROLS:
        i = gain_set.CONTROLS.index(c)
        assert out[0][i] == pytest.approx(du[c], abs=0.05 * scale), c
        assert out[1][i] == pytest.approx(out[0][i], abs=0.01 * scale), c


# -- the nonlinear identity check ---------------------------------------------------------------------------------


def _pulse(t, t0, width, amp):
    x = (t - t0) / width
    return np.where((x >= 0) & (x <= 1), amp * np.sin(np.pi * x) ** 2, 0.0)


def _fly_identity(syn, amplitudes, open_loops, dt=0.02, duration=5.0):
    """The TIFS airframe (perfect surfaces, the commands applied as positions) following the model computer
    flying the TIFS identity model, engaged on frame 5; an ensemble over the input amplitudes. Returns the
    peak errors and the model's peak excursions (SI) over the engaged frames."""
    amps = np.asarray(amplitudes, dtype=float)
    shape = amps.shape
    tr = syn.plant_trim
    af = Airframe("tifs.yaml", dt=dt)
    af.reset(tr)
    af.x = np.broadcast_to(af.x, shape + af.x.shape).copy()
    mc = EnsembleModelComputer(lambda: ModelComputer("models/tifs_identity.yaml", controls="incremental"), shape)
    mf = ModelFollowing(syn.gains, ModelFollowingSettings(open_loops=open_loops))
    sp = signals.SurfaceCommands(**{c: tr.controls[c] for c in gain_set.CONTROLS})
    vss_prev = signals.VssStatus(state=np.zeros(shape, dtype=int))
    fields = ("theta", "alpha", "beta", "phi", "p", "q", "r", "airspeed", "n_z", "n_y")
    peak = dict.fromkeys(fields, np.zeros(shape))
    excursion = dict.fromkeys(fields, np.zeros(shape))
    ref = None
    for k in range(int(round(duration / dt))):
        t = k * dt
        tifs, _ = af.output(k, t)
        auto = signals.ModelControls(
            elevator=amps * (_pulse(t, 0.5, 1.0, -2 * DEG) - _pulse(t, 1.5, 1.0, -2 * DEG)),
            aileron=amps * _pulse(t, 2.5, 1.0, 3 * DEG),
            rudder=amps * (_pulse(t, 3.5, 0.6, 3 * DEG) - _pulse(t, 4.1, 0.6, 3 * DEG)),
            throttle=amps * _pulse(t, 3.0, 2.0, 4 * DEG),
        )
        engaged = np.asarray(vss_prev.state) == 1
        _, tcg = mc.step(dt, None, auto, None, frame=k, stamp=t, engaged=engaged, tifs_state=tifs,
                         tifs_controls=tr.controls)  # fmt: skip
        cmd, err = mf.step(dt, tcg, tifs, None, vss_prev, sp)
        af.step(dt, {c: getattr(cmd, c) for c in gain_set.CONTROLS})
        vss_prev = signals.VssStatus(state=np.full(shape, 1 if k >= 4 else 0))
        if np.all(engaged):
            ref = ref or tcg
            for f in fields:
                peak[f] = np.maximum(peak[f], np.abs(getattr(err, f"e_{f}")))
                excursion[f] = np.maximum(excursion[f], np.abs(getattr(tcg, f) - getattr(ref, f)))
    return peak, excursion


@pytest.mark.slow
def test_the_tifs_follows_the_tifs_identity_model_with_the_feedforward_alone(syn):
    """Eq. (2.32) on the nonlinear airplane: the TIFS following itself (config/models/tifs_identity.yaml, the
    model computer of the physics core) through elevator and rudder doublets, an aileron pulse and a throttle
    pulse, every feedback loop open and no gust. The exact answer is u_p = u_m; the linear feedforward
    differs from it by the second-order remainder of the linearization only, so the state errors are a few
    per cent of a 1-2 deg motion and halving the inputs quarters them (within 30 %). The accelerometer errors
    n_y, n_z also carry the one-frame hold of the frame protocol (tifs[k] is evaluated with servo[k-1]): about
    dn/dt dt, i.e. pi dt / 0.6 s = 10 % of a 0.6 s pulse at 50 Hz, first order, so it halves with the input."""
    peak, excursion = _fly_identity(syn, [1.0, 0.5], tuple(gain_set.CONTROLS))
    print("\nidentity, feedforward only: peak error / model excursion (full, half amplitude)")
    for f in peak:
        print(f"  {f:<9} {peak[f][0]:.3g} / {excursion[f][0]:.3g}   {peak[f][1]:.3g} / {excursion[f][1]:.3g}")
    for f in ("theta", "alpha", "beta", "phi", "p", "q", "r", "airspeed"):
        assert excursion[f][0] > 0
        assert peak[f][0] < 0.04 * excursion[f][0], f
        assert peak[f][1] < 0.3 * peak[f][0], f  # second order: 1/4 at half amplitude
    for f in ("n_z", "n_y"):
        assert peak[f][0] < 0.12 * excursion[f][0], f
        assert 0.3 < peak[f][1] / peak[f][0] < 0.7, f  # first order: the frame hold
    assert excursion["theta"][0] > 0.5 * DEG and excursion["phi"][0] > 1.0 * DEG and excursion["airspeed"][0] > 0.1


@pytest.mark.slow
def test_with_the_feedback_closed_the_identity_errors_shrink(syn):
    """The error loops (Section 2.3: feedback "reduces the sensitivity to errors in the feedforwards") take the
    nonlinear remainder down by a factor of at least 2 in every state error (10 in pitch attitude)."""
    open_, _ = _fly_identity(syn, [1.0], tuple(gain_set.CONTROLS))
    closed, excursion = _fly_identity(syn, [1.0], ())
    for f in ("theta", "alpha", "beta", "phi", "p", "q", "r", "airspeed"):
        assert closed[f][0] < open_[f][0] / 2.0, (f, closed[f][0], open_[f][0])
    assert closed["theta"][0] < open_["theta"][0] / 10.0
    assert closed["theta"][0] < 0.01 * excursion["theta"][0]
    assert closed["airspeed"][0] < 0.5 * FT
