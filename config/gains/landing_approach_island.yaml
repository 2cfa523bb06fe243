# The model-following gains of Reference 4 (the TIFS design and development report) for the landing-approach
# island, as AFFDL-TR-72-39 publishes them: Table 5.1 (lateral-directional feedforward and gust compensator,
# "Landing Approach Island" column), Table 5.2 (lateral feedback, "Previous Gains (Ref. 4)"), Table 5.3
# (longitudinal feedforward and gust compensator, "Landing Approach Island (Ref. 4)") and Table 5.4
# (longitudinal feedback, "Previous Gains (Ref. 4)").
#
# Units are the report's, inferred: surface and throttle-lever deflections in deg; model signals in deg, deg/s,
# deg/s^2, ft/s, ft/s^2 and g (the throttle checks: delta_T/Delta sin(gamma) = g x delta_T/V-dot in ft/s^2 holds
# to 5 digits in Table 5.3's Phase columns, 202.309 = 32.2 x 6.283 and 404.618 = 32.2 x 12.566; rudder
# delta_r/phi over delta_r/beta-dot is g/V_t = 32.17/273 = 0.1178 1/s as the beta-dot equation demands,
# 0.2487/2.110 = 0.1179). The loader converts to SI (rad per SI unit).
#
# OCR readings (the scan drops minus signs and decimal points; each restored sign is the physics' sign, which
# the synthesized gains confirm, test/test_gain_synthesis.py). docs/model_following.md lists them all.
name: landing_approach_island
description: "Reference 4 model-following gains, landing-approach island (h 5,000 ft, V_t 273 ft/s, alpha_t 4.16 deg)"
source: "AFFDL-TR-72-39 Tables 5.1, 5.2 (previous), 5.3 (landing approach island), 5.4 (previous); Section 6.2"
design:
  condition: conditions/landing_approach_island.yaml
  altitude: {value: 5000, unit: ft, source: "Section 6.2"}
  airspeed: {value: 273, unit: ft/s, source: "Section 6.2", description: "true airspeed"}
  alpha: {value: 4.16, unit: deg, source: "Section 6.2"}
  speed_ratio: {value: 1.0, unit: "1"}

feedforward:
  lateral:
    form: lumped
    gains:
      aileron:
        p_dot: {value: -0.535, unit: deg/(deg/s^2), source: "Table 5.1", description: "OCR '535': sign and point restored (delta_a + rolls left, so delta_a/p-dot < 0)"}
        p: {value: -1.227, unit: deg/(deg/s), source: "Table 5.1", description: "OCR 'S_a/P_m -1.227'"}
        beta: {value: -0.6478, unit: deg/deg, source: "Table 5.1", description: "OCR '6478': sign restored, equal to delta_a/beta_g as (6.5) requires"}
      rudder:
        p: {value: -0.1473, unit: deg/(deg/s), source: "Table 5.1", description: "OCR 'S_r/rho_m 1473': the roll rate p (the rudder row of the (5.1) matrix has 0 in the p-dot column, its first gain in the p column); sign restored: the body-axis beta-dot equation's p sin(alpha_t), -sin(4.16 deg) x delta_r/beta-dot = -0.0725 x 2.110 = -0.153"}
        phi: {value: -0.2487, unit: deg/deg, source: "Table 5.1", description: "OCR '2487': phi, not phi-dot: -(g/V) x delta_r/beta-dot = -0.1178 x 2.110 = -0.2486"}
        r_dot: {value: -0.896, unit: deg/(deg/s^2), source: "Table 5.1", description: "OCR '896': sign restored (delta_r + yaws nose left)"}
        r: {value: 1.835, unit: deg/(deg/s), source: "Table 5.1"}
        beta_dot: {value: 2.110, unit: deg/(deg/s), source: "Table 5.1"}
        beta: {value: 1.438, unit: deg/deg, source: "Table 5.1"}
      side_force_surface:
        r_dot: {value: 0.6528, unit: deg/(deg/s^2), source: "Table 5.1", description: "cancels the rudder's side force"}
        beta: {value: 2.218, unit: deg/deg, source: "Table 5.1"}
        n_y: {value: 104.0, unit: deg/g, source: "Table 5.1", description: "OCR '104.'"}
  longitudinal:
    form: lumped
    gains:
      elevator:
        q_dot: {value: -0.346, unit: deg/(deg/s^2), source: "Table 5.3", description: "OCR '346': sign and point restored (delta_e + is trailing edge down, nose down)"}
        q: {value: 0.0, unit: deg/(deg/s), source: "Table 5.3"}
        V: {value: 0.0, unit: deg/(ft/s), source: "Table 5.3"}
        alpha_dot: {value: 0.0, unit: deg/(deg/s), source: "Table 5.3"}
        alpha: {value: 0.0, unit: deg/deg, source: "Table 5.3"}
        n_z: {value: 0.0, unit: deg/g, source: "Table 5.3"}
        V_dot: {value: 0.296, unit: deg/(ft/s^2), source: "Table 5.3", description: "OCR 'S_e/V_mTCG . 296': V-dot (the throttle row below has the same symbol); cancels the thrust pitching moment"}
      throttle:
        V_dot: {value: 8.311, unit: deg/(ft/s^2), source: "Table 5.3"}
        V: {value: 0.0, unit: deg/(ft/s), source: "Table 5.3"}
        alpha: {value: 0.0, unit: deg/deg, source: "Table 5.3"}
        sin_gamma: {value: 0.0, unit: deg/1, source: "Table 5.3"}
        n_z: {value: 0.0, unit: deg/g, source: "Table 5.3"}
      direct_lift_flap:
        V: {value: 0.0, unit: deg/(ft/s), source: "Table 5.3"}
        alpha_dot: {value: -8.753, unit: deg/(deg/s), source: "Table 5.3", description: "1/Z_delta_z of (2.39)"}
        alpha: {value: -7.844, unit: deg/deg, source: "Table 5.3", description: "-Z_alpha/Z_delta_z of (2.39)"}
        n_z: {value: 0.0, unit: deg/g, source: "Table 5.3"}
        q: {value: 9.175, unit: deg/(deg/s), source: "Table 5.3", description: "-1/Z_delta_z of (2.39) (theta-dot = q)"}

gust_compensation:
  aileron:
    beta_g: {value: -0.6478, unit: deg/deg, source: "Table 5.1", description: "OCR '6478': sign restored"}
  rudder:
    beta_g: {value: 1.439, unit: deg/deg, source: "Table 5.1"}
  side_force_surface:
    beta_g: {value: 2.218, unit: deg/deg, source: "Table 5.1"}
  throttle:
    alpha_g: {value: 2.037, unit: deg/deg, source: "Table 5.3", description: "OCR 'delta_kappa/alpha_g': the throttle (the symbol of the throttle row delta_x/Delta n_z); the report's (6.4) with the drag-only X equation (2.2) and D_delta_z neglected gives +1.99 with our derivatives"}
  direct_lift_flap:
    alpha_g: {value: -7.979, unit: deg/deg, source: "Table 5.3"}

feedback:
  aileron:
    p: {value: -1.6, unit: deg/(deg/s), source: "Table 5.2, previous (Ref. 4)"}
    phi: {value: -3.0, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)"}
  rudder:
    r: {value: -2.0, unit: deg/(deg/s), source: "Table 5.2, previous (Ref. 4)"}
    sin_psi: {value: -286.5, unit: deg/1, source: "Table 5.2, previous (Ref. 4)", description: "OCR 'Sy/siney ~286.5': the heading-error feedback to the rudder the text says was eliminated; 286.5 = 5 x 57.3, i.e. -5 deg/deg"}
    beta: {value: 1.695, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)", description: "beta at the TIFS c.g."}
    int_beta: {value: 2.224, unit: deg/(deg*s), source: "Table 5.2, previous (Ref. 4)", description: "OCR 'Sylferia': integral of e_beta (rudder pair, like the side-force-surface pair below)"}
  side_force_surface:
    beta: {value: 10.0, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)"}
    int_beta: {value: 10.0, unit: deg/(deg*s), source: "Table 5.2, previous (Ref. 4)", description: "OCR 'Sylferra': integral of e_beta"}
  elevator:
    q: {value: -1.0, unit: deg/(deg/s), source: "Table 5.4, previous (Ref. 4)"}
    theta: {value: -13.75, unit: deg/deg, source: "Table 5.4, previous (Ref. 4)", description: "OCR '13.75': sign restored as in every elevator error gain"}
    int_theta: {value: 0.0, unit: deg/(deg*s), source: "Table 5.4, previous (Ref. 4)"}
    alpha: {value: -1.0, unit: deg/deg, source: "Table 5.4, previous (Ref. 4)", description: "OCR 'delta_a/e_a': read as the elevator's alpha error (the present law moved the alpha loop to the flaps)"}
  throttle:
    airspeed_dot: {value: 5.0, unit: deg/(ft/s^2), source: "Table 5.4, previous (Ref. 4)"}
    airspeed: {value: 9.0, unit: deg/(ft/s), source: "Table 5.4, previous (Ref. 4)"}
    int_airspeed: {value: 4.0, unit: deg/ft, source: "Table 5.4, previous (Ref. 4)"}
  direct_lift_flap:
    alpha_dot: {value: 0.0, unit: deg/(deg/s), source: "Table 5.4, previous (Ref. 4)", description: "OCR 'delta_z/e_z'"}
    alpha: {value: -5.0, unit: deg/deg, source: "Table 5.4, previous (Ref. 4)", description: "OCR 'delta_y/e_Delta x': the Delta alpha error"}
    int_alpha: {value: -5.0, unit: deg/(deg*s), source: "Table 5.4, previous (Ref. 4)", description: "OCR 's_3/se_AX'"}

integrator_authority:
  elevator: {value: 5, unit: deg, description: "ours: the report gives no integrator limits"}
  aileron: {value: 10, unit: deg}
  rudder: {value: 5, unit: deg}
  throttle: {value: 10, unit: deg}
  side_force_surface: {value: 10, unit: deg}
  direct_lift_flap: {value: 10, unit: deg}
