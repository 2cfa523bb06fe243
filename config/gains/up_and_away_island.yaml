# Reference 4's lateral-directional feedforward and gust compensator gains for the up-and-away island, Table 5.1
# "Up-and-Away Island" column of AFFDL-TR-72-39, with the previous (Ref. 4) lateral feedback of Table 5.2.
# The report publishes neither the island's flight condition nor its longitudinal gains: this set has no
# longitudinal channel (the elevator, throttle and flaps hold their engage positions). The ratios to the
# landing-approach column (delta_y/n_y 51.7 vs 104, delta_r/r-dot 0.476 vs 0.896, delta_a/p-dot 0.298 vs 0.535)
# put its dynamic pressure near 1.8 to 2 times the landing island's 76 psf.
name: up_and_away_island
description: "Reference 4 lateral-directional gains, up-and-away island (flight condition not given)"
source: "AFFDL-TR-72-39 Table 5.1 (up-and-away island), Table 5.2 (previous, Ref. 4)"

feedforward:
  lateral:
    form: lumped
    gains:
      aileron:
        p_dot: {value: -0.298, unit: deg/(deg/s^2), source: "Table 5.1", description: "OCR '~. 298'"}
        p: {value: -0.8128, unit: deg/(deg/s), source: "Table 5.1", description: "OCR '8128': sign and point restored"}
        beta: {value: -0.9676, unit: deg/deg, source: "Table 5.1", description: "OCR '9676'"}
      rudder:
        p: {value: -0.0175, unit: deg/(deg/s), source: "Table 5.1", description: "OCR '0175': the roll rate p, sign restored, as the landing-approach column (-sin(alpha_t) x delta_r/beta-dot: alpha_t = 0.65 deg with 1.546)"}
        phi: {value: -0.2367, unit: deg/deg, source: "Table 5.1", description: "OCR '-,2367'"}
        r_dot: {value: -0.476, unit: deg/(deg/s^2), source: "Table 5.1", description: "OCR '476': sign and point restored"}
        r: {value: 1.465, unit: deg/(deg/s), source: "Table 5.1"}
        beta_dot: {value: 1.546, unit: deg/(deg/s), source: "Table 5.1"}
        beta: {value: 1.438, unit: deg/deg, source: "Table 5.1"}
      side_force_surface:
        r_dot: {value: 0.3264, unit: deg/(deg/s^2), source: "Table 5.1", description: "OCR '. 3264'"}
        beta: {value: 2.085, unit: deg/deg, source: "Table 5.1"}
        n_y: {value: 51.7, unit: deg/g, source: "Table 5.1"}

gust_compensation:
  aileron:
    beta_g: {value: -0.9677, unit: deg/deg, source: "Table 5.1", description: "OCR '9677'"}
  rudder:
    beta_g: {value: 1.438, unit: deg/deg, source: "Table 5.1"}
  side_force_surface:
    beta_g: {value: 2.086, unit: deg/deg, source: "Table 5.1"}

feedback:
  aileron:
    p: {value: -1.6, unit: deg/(deg/s), source: "Table 5.2, previous (Ref. 4)"}
    phi: {value: -3.0, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)"}
  rudder:
    r: {value: -2.0, unit: deg/(deg/s), source: "Table 5.2, previous (Ref. 4)"}
    sin_psi: {value: -286.5, unit: deg/1, source: "Table 5.2, previous (Ref. 4)"}
    beta: {value: 1.695, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)"}
    int_beta: {value: 2.224, unit: deg/(deg*s), source: "Table 5.2, previous (Ref. 4)"}
  side_force_surface:
    beta: {value: 10.0, unit: deg/deg, source: "Table 5.2, previous (Ref. 4)"}
    int_beta: {value: 10.0, unit: deg/(deg*s), source: "Table 5.2, previous (Ref. 4)"}
