# The Table 3.1 bomber with its flaps retracted, as AFFDL-TR-72-39 Section 3.4 assumes for its velocity-mismatch
# example: "For the purposes of this example assume that when the model's flaps are at zero the trim lift
# coefficient is given by C_L,m,trim = .190 + .126 alpha_m,trim" (Section 3.4; also Sections 4.5.2 and 4.5.3, where
# C_L,m = .190 + .126 alpha_m + 1.22 q_m/V_m). Table 3.1 trims to 1.38 + .126 alpha (delta_e,trim = -6.2 - .26
# alpha), so the flaps-up lift is Table 3.1's with C_L0 = 1.47 - (1.38 - .190) = .283; every other derivative is
# Table 3.1's. Fits take angles in degrees, rates in deg/s and V in ft/s, as in the report.
name: bomber_table_3_1_clean
description: "Table 3.1 bomber, flaps retracted (Section 3.4 velocity-mismatch example: model at 380 kt)"
source: "AFFDL-TR-72-39 Table 3.1 and Section 3.4"

mass:
  weight: {value: 350000, unit: lb, source: "Table 3.1"}
  I_xx: {value: 2350000, unit: slug ft^2, source: "Table 3.1"}
  I_yy: {value: 6750000, unit: slug ft^2, source: "Table 3.1"}
  I_zz: {value: 8890000, unit: slug ft^2, source: "Table 3.1"}
  I_xz: {value: -90000, unit: slug ft^2, source: "Table 3.1"}

geometry:
  wing_area: {value: 1950, unit: ft^2, source: "Table 3.1"}
  chord: {value: 15.3, unit: ft, source: "Table 3.1"}
  span: {value: 136.7, unit: ft, source: "Table 3.1"}

points:
  # as config/models/bomber_table_3_1.yaml (seats aligned, the TIFS c.g. at x = 50 ft, z = -10 ft, Section 4.4.1)
  pilot_station:
    x: {value: 85.0, unit: ft, source: "assumed, Section 4.4.1 example", description: "pilot eye point ahead of the c.g."}
    z: {value: -12.0, unit: ft, source: "assumed, Section 4.4.1 example", description: "above the c.g."}

variables: {alpha: deg, beta: deg, alpha_dot: deg/s, p: deg/s, q: deg/s, r: deg/s, V: ft/s}

controls:
  # Travel is not given in the report; as config/models/bomber_table_3_1.yaml.
  elevator: {symbol: delta_e, unit: deg, travel: {value: [-30, 20], unit: deg}, source: "assumed", description: "+ trailing edge down"}
  aileron:  {symbol: delta_a, unit: deg, travel: {value: [-30, 30], unit: deg}, source: "assumed", description: "+ giving a negative rolling moment"}
  rudder:   {symbol: delta_r, unit: deg, travel: {value: [-30, 30], unit: deg}, source: "assumed", description: "+ trailing edge left"}
  throttle: {symbol: delta_T, unit: deg, travel: {value: [30, 90], unit: deg}, source: "Section 3.3.2: T = 0 at delta_T = 30 deg and T_max at 90 deg, as config/models/bomber_table_3_1.yaml (the same engines, flaps up): (90 - 30) x 1000 lb = 60,000 lb (the text's 50,000 lb contradicts its own 90 deg and Table 3.1's thrust, docs/planner.md)"}

thrust:
  expression: "(delta_T - 30.) * 1000."
  unit: lb
  source: "Table 3.1: in the x, z plane along the x axis (through the c.g.)"

aerodynamics:
  force_axes: wind
  C_L: {expression: ".283 + .13*alpha + .015*delta_e + 2.39*q/V + .17*alpha_dot/V", source: "Section 3.4 (flaps up: trims to .190 + .126 alpha); Table 3.1 derivatives"}
  # The report gives no flaps-up drag. The landing polar of Table 3.1 (.120 + .0384 C_L^2) would need 120,000 lb of
  # thrust at 380 kt, beyond the 50,000 lb the model has. A clean zero-lift drag of .020 (typical of a large jet
  # bomber, assumed) is used instead; it changes only the model's trim throttle, which no limit of Sections 3.4, 4.5
  # depends on.
  C_D: {expression: ".020 + .0384*C_L**2", source: "assumed clean C_D0 = .020; induced drag factor of Table 3.1"}
  C_Y: {expression: "-.012*beta + .0026*delta_r + .00046*delta_a + .037*r/V", source: "Table 3.1"}
  C_l: {expression: "-.0003*beta + .0002*delta_r - .0013*delta_a - .74*p/V + .25*r/V", source: "Table 3.1"}
  C_m: {expression: "-.31 - .013*alpha - .05*delta_e - 3.90*q/V - 1.44*alpha_dot/V", source: "Table 3.1"}
  C_n: {expression: ".0025*beta - .0010*delta_r - .0002*delta_a - .13*p/V - .18*r/V", source: "Table 3.1"}

model:
  inputs: {elevator: elevator, aileron: aileron, rudder: rudder, throttle: throttle}
