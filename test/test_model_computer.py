"""The model computer (core/blocks/model_computer.py): the identity check of the whole chain, tracking and smooth
engagement, the frame rule, the model at the TIFS c.g. (eqs. 4.5, 4.10 to 4.15)."""

import math

import numpy as np
import pytest

from tifs_vss.core.blocks.airframe import Airframe
from tifs_vss.core.blocks.model_computer import ModelComputer
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.units import DEG, FT, G0
from tifs_vss.core.physics import transforms
from tifs_vss.core.physics.trim import load_condition, trim

DT = 0.01
COND = "conditions/section_3_3_190kt_sea_level.yaml"


@pytest.fixture(scope="module")
def tifs_trim():
    af = Airframe()
    return trim(af.aircraft, load_condition(COND))


def _fly_identity(tifs_trim, auto_at, auto, frames=300):
    af = Airframe()
    af.reset(tifs_trim)
    mc = ModelComputer("models/tifs_identity.yaml")
    pilot = signals.ModelControls(**{k: tifs_trim.controls[k] for k in ("elevator", "aileron", "rudder", "throttle")})
    errors = []
    for k in range(frames):
        tifs, _ = af.output(k, k * DT)
        model, at_tcg = mc.step(
            DT, pilot, auto if k >= auto_at else None, frame=k, stamp=k * DT, tifs_state=tifs,
            tifs_controls=tifs_trim.controls,
        )  # fmt: skip
        errors.append([getattr(at_tcg, n) - getattr(tifs, n) for n in ("q", "alpha", "airspeed", "n_z", "p", "phi")])
        af.step(DT, {**mc.controls, "thrust": math.nan})  # perfect following of the identity model: u_p = u_m
    return np.array(errors), mc, af


def test_identity_model_needs_no_correction(tifs_trim):
    """The identity check, "a model that is the TIFS itself: following it must need no correction". The model computer
    running config/models/tifs_identity.yaml (the very data of config/tifs.yaml), driven by steps and doublets,
    and the TIFS flown with u_p = u_m, agree to rounding every frame."""
    auto = signals.ModelControls(elevator=-1.5 * DEG, aileron=2.0 * DEG, rudder=1.0 * DEG, throttle=5 * DEG)
    errors, mc, af = _fly_identity(tifs_trim, 20, auto)
    assert np.max(np.abs(errors[:, [0, 1, 2, 4, 5]])) < 1e-12  # q, alpha, airspeed, p, phi: every frame
    # n_z too, except on the one frame where the input steps: model[k] has its derivatives at u_m[k], the TIFS's
    # frame-k accelerometers still see servo[k-1] (docs/architecture.md)
    n_z = np.abs(errors[:, 3])
    assert n_z[20] > 1e-3 and np.max(np.delete(n_z, 20)) < 1e-12
    assert mc.r_bar.tolist() == [0.0, 0.0, 0.0]
    assert mc.held_values["direct_lift_flap"] == pytest.approx(9 * DEG)  # held where the TIFS was trimmed
    # and the motion was not trivial
    assert abs(af.state[7]) > 0.01 and abs(af.state[9]) > 0.01


def test_tracking_and_smooth_engagement_of_the_bomber(tifs_trim):
    """While disengaged the model tracks the TIFS; engaged, it starts in its own trim at the TIFS's speed and
    flight path (Section 2.5), so with trim controls nothing moves."""
    af = Airframe()
    af.reset(tifs_trim)
    mc = ModelComputer("models/bomber_table_3_1.yaml")
    assert mc.r_bar / FT == pytest.approx([50.0, 0.0, -10.0])  # seats aligned: the Section 4.4.1 offset
    nan_pilot = signals.ModelControls()  # NaN everywhere: trim values
    for k in range(5):
        tifs, _ = af.output(k, k * DT)
        model, at_tcg = mc.step(DT, nan_pilot, frame=k, engaged=False, tifs_state=tifs)
        af.step(DT, tifs_trim.controls)
        # tracking: the model at the TIFS c.g. is the TIFS state (transform and inverse)
        for n in ("airspeed", "alpha", "q", "theta", "n_z", "altitude"):
            assert getattr(at_tcg, n) == pytest.approx(getattr(tifs, n), rel=1e-9, abs=1e-9), n
    for k in range(5, 205):
        tifs, _ = af.output(k, k * DT)
        model, at_tcg = mc.step(DT, nan_pilot, frame=k, engaged=True, tifs_state=tifs)
        af.step(DT, tifs_trim.controls)
        if k == 5:
            first = model
    assert mc.last_trim is not None and mc.last_trim.converged
    assert first.airspeed == pytest.approx(tifs.airspeed, rel=1e-9)  # speed continuous at engagement
    assert first.gamma == pytest.approx(0.0, abs=1e-9)
    assert model.q == pytest.approx(0.0, abs=1e-9) and model.alpha == pytest.approx(first.alpha, abs=1e-9)
    assert model.reference == signals.AircraftState.REFERENCE_MODEL_CG
    assert at_tcg.reference == signals.AircraftState.REFERENCE_MODEL_AT_TIFS_CG


def test_the_engagement_trim_is_computed_ahead_of_the_engaged_frame():
    """The trim at the TIFS's flight condition is computed ahead (module doc, step 1): in the batch simulator the
    safety trip's status says from frame 1 that the engage is pending for frame 100; the model computer trims on
    frame 90 (0.1 s ahead) from that frame's TIFS state, and the first engaged frame (101, vss[100] ENGAGED)
    uses that trim instead of trimming again."""
    from tifs_vss.core.blocks import safety
    from tifs_vss.core.sim import batch

    sim = batch.BatchSimulator("elevator_step", batch.Settings(duration=1.2))
    mc = sim.blocks.model_computer
    prepared_at = []
    for k in range(102):
        out = sim.step()
        if k >= 1:
            assert safety.pending_engage_frame(out["vss"]) == (100 if k < 100 else -1), k
        if mc.prepared is not None and not prepared_at:
            prepared_at.append(k)
            ahead = mc.prepared[1]
    assert prepared_at == [90] and mc.prepared is None
    assert ahead.converged and mc.last_trim is ahead  # the engaged frame took the prepared trim
    assert out["vss"].state == signals.VssStatus.STATE_ENGAGED and mc.engaged


def test_frame_rule_outputs_x_k_with_derivatives_at_u_k():
    """docs/architecture.md step 4: model[k] is x_m[k] with derivatives at u_m[k]; integration follows."""
    mc = ModelComputer("models/bomber_table_3_1.yaml")
    res = trim(mc.aircraft, load_condition(COND))
    mc.reset(res)
    m0, _ = mc.step(DT, None, frame=0)
    step = signals.ModelControls(elevator=-2 * DEG)
    m1, _ = mc.step(DT, None, step, frame=1)
    assert m1.q == pytest.approx(m0.q, abs=1e-12)  # the state of frame 1 does not know the step yet
    assert m1.q_dot > 1e-3  # its derivatives do
    m2, _ = mc.step(DT, None, step, frame=2)
    assert m2.q > 0.0


def test_model_at_tifs_cg_accelerations_4_5_and_4_22():
    """An abrupt model elevator input at the Section 4.4.1 c.g. offset (x = 50 ft, z = -10 ft): the TIFS c.g.
    feels the model's n_z plus the q-dot x-bar term (eq. 4.5; the 'addition of q-dot_m(alpha_m z - x)' to the
    lift equation of 4.22)."""
    mc = ModelComputer("models/bomber_table_3_1.yaml")
    mc.reset(trim(mc.aircraft, load_condition(COND)))
    mc.step(DT, None, frame=0)
    model, at_tcg = mc.step(DT, None, signals.ModelControls(elevator=-3 * DEG), frame=1)
    x, z = mc.r_bar[0], mc.r_bar[2]
    assert at_tcg.n_z == pytest.approx(model.n_z - model.q_dot * x / G0, rel=1e-9)
    assert at_tcg.n_x == pytest.approx(model.n_x + model.q_dot * z / G0, rel=1e-9)
    assert at_tcg.q == model.q and at_tcg.q_dot == model.q_dot
    # (4.10): the TIFS c.g. 50 ft ahead sees w - q x-bar
    assert at_tcg.w == pytest.approx(model.w - model.q * x, abs=1e-12)


def test_small_angle_model_and_gust_input():
    mc = ModelComputer("models/bomber_table_3_1.yaml", equations="small_angle")
    mc.reset(trim(mc.aircraft, load_condition(COND), equations="small_angle"))
    gust = signals.GustEstimate(source=signals.GustEstimate.SOURCE_CANNED, alpha_g=1 * DEG)
    m, _ = mc.step(DT, None, None, gust, frame=0)
    assert m.alpha == pytest.approx(m.alpha_inertial + 1 * DEG)
    assert m.n_z < -1.05  # the gust loads the airplane: C_L,alpha * 1 deg
    none = signals.GustEstimate(source=signals.GustEstimate.SOURCE_NONE, alpha_g=1 * DEG)
    m2, _ = mc.step(DT, None, None, none, frame=1)
    assert m2.alpha == pytest.approx(m2.alpha_inertial)


def test_incremental_controls_and_errors():
    mc = ModelComputer("models/bomber_table_3_1.yaml", controls="incremental")
    res = trim(mc.aircraft, load_condition(COND))
    mc.reset(res)
    u = mc.model_controls(signals.ModelControls(elevator=1 * DEG), signals.ModelControls(elevator=0.5 * DEG))
    assert u["elevator"] == pytest.approx(res.controls["elevator"] + 1.5 * DEG)
    with pytest.raises(ValueError, match="tifs_state is required"):
        mc.step(DT, None, engaged=False)
    with pytest.raises(ValueError, match="'model' section"):
        ModelComputer("tifs.yaml")
    with pytest.raises(ValueError, match="absolute"):
        ModelComputer("models/bomber_table_3_1.yaml", controls="relative")


def test_exact_and_small_angle_transforms_agree_for_small_rates(tifs_trim):
    a = ModelComputer("models/bomber_table_3_1.yaml")
    b = ModelComputer("models/bomber_table_3_1.yaml", exact_transform=False)
    res = trim(a.aircraft, load_condition(COND))
    a.reset(res)
    b.reset(res)
    for k in range(50):
        auto = signals.ModelControls(elevator=-1 * DEG, aileron=1 * DEG)
        _, ta = a.step(DT, None, auto, frame=k)
        _, tb = b.step(DT, None, auto, frame=k)
    assert tb.alpha == pytest.approx(ta.alpha, abs=2e-4) and tb.beta == pytest.approx(ta.beta, abs=2e-4)
    assert transforms.angles_from_velocity([ta.u, ta.v, ta.w])[1] == pytest.approx(ta.alpha_inertial)
