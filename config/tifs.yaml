# The Total In-Flight Simulator (C-131H TIFS) as data: AFFDL-TR-72-39 Table 3.2 and the fits of Sections 3.2 and 4.2.
# Same schema as every model aircraft (tifs_vss/core/physics/aircraft.py); config/models/tifs_identity.yaml uses this very
# file as the model that is the TIFS itself. Each coefficient keeps its report equation number. The fits take
# angles in degrees, rates in deg/s and V in ft/s, as the report states ("all angles in degrees, V in fps").
name: tifs
description: "C-131H Total In-Flight Simulator, aerodynamics and thrust as fitted in AFFDL-TR-72-39"
source: "AFFDL-TR-72-39 Table 3.2; eqs. (3.12), (3.13), (3.21), (3.22), (4.16), (4.17), (4.18); Table 4.1"

mass:
  weight: {value: 52000, unit: lb, min: 40000, max: 54600, source: "Table 3.2", description: "gross weight (max take-off 54,600 lb, Section 9.4)"}
  I_xx: {value: 239000, unit: slug ft^2, min: 0, source: "Table 3.2"}
  I_yy: {value: 532000, unit: slug ft^2, min: 0, source: "Table 3.2"}
  I_zz: {value: 764000, unit: slug ft^2, min: 0, source: "Table 3.2"}
  I_xz: {value: 0, unit: slug ft^2, source: "Table 3.2", description: "negligible"}

geometry:
  wing_area: {value: 920, unit: ft^2, source: "Table 3.2"}
  chord: {value: 9.52, unit: ft, source: "Table 3.2", description: "reference (mean aerodynamic) chord"}
  span: {value: 105.3, unit: ft, source: "Table 3.2"}

points:
  # Body axes FRD relative to the moment reference point of the fits: 26.6 % MAC on the fuselage reference line
  # (eq. 4.18 transfers C_m with (x_CG/9.52 - .266) C_L; here the code transfers every moment exactly).
  cg:
    x: {value: 0.0, unit: ft, min: -2.0, max: 2.0, source: "eq. (4.18)", description: "c.g. forward of 26.6 % MAC (x_CG/9.52 - .266 = -x/9.52)"}
    z: {value: 0.0, unit: ft, min: -3.0, max: 3.0, description: "c.g. below the reference line"}
  pilot_station:
    x: {value: 35.0, unit: ft, source: "estimate", description: "evaluation-pilot eye point ahead of the reference; not given in the report"}
    z: {value: -2.0, unit: ft, source: "estimate", description: "above the reference line"}

variables: {alpha: deg, beta: deg, alpha_dot: deg/s, p: deg/s, q: deg/s, r: deg/s, V: ft/s, qbar: psf, h_p: ft, T: lb}

controls:
  elevator:           {symbol: delta_e, unit: deg, travel: {value: [-26, 12], unit: deg}, source: "Table 4.1", description: "+ trailing edge down"}
  aileron:            {symbol: delta_a, unit: deg, travel: {value: [-48, 48], unit: deg}, source: "Table 4.1", description: "total aileron, + giving a left (negative) rolling moment"}
  rudder:             {symbol: delta_r, unit: deg, travel: {value: [-18, 18], unit: deg}, source: "Table 4.1", description: "+ trailing edge left"}
  throttle:           {symbol: delta_T, unit: deg, travel: {value: [34, 90], unit: deg}, source: "Table 4.1, eq. (3.21)", description: "throttle lever; 34 deg is zero thrust"}
  side_force_surface: {symbol: delta_y, unit: deg, travel: {value: [-30, 30], unit: deg}, source: "Table 4.1", description: "+ giving side force to the right"}
  direct_lift_flap:   {symbol: delta_z, unit: deg, travel: {value: [-40, 40], unit: deg}, source: "Table 4.1", description: "+ trailing edge down; physical stops, operational limit +-35 deg (3.14)"}
  fowler_flap:        {symbol: delta_F, unit: deg, travel: {value: [0, 40], unit: deg}, configuration: true, source: "eq. (3.19)"}
  gear:               {symbol: G, unit: "1", travel: {value: [0, 1], unit: "1"}, configuration: true, source: "eq. (3.13)", description: "0 up, 1 down"}

thrust:
  # (3.21) reconstructed: T = (delta_T - 34)[320 + (V/100)(8.88 h_p/10^4 - 36.4) - 63.2 h_p/10^4] lb.
  # At 190 kt sea level the bracket is 203.3 lb/deg: from delta_T,trim = 66.3 deg it gives Delta T_max = +4818 lb
  # and Delta T_min = -6566 lb, the report's 4800 and -6600 lb (Section 4.4.1).
  expression: "(delta_T - 34.) * (320. + V/100. * (8.88*h_p/1.e4 - 36.4) - 63.2*h_p/1.e4)"
  unit: lb
  source: "eq. (3.21), reconstructed; thrust along the fuselage reference line (3.20)"

definitions:
  dlf_z: {expression: "(delta_z + 3.5) / 30.", source: "eq. (3.12)"}
  dlf_f: {expression: "dlf_z * (.3 + dlf_z**2) / (.1 + dlf_z**2)", source: "eq. (3.12)", description: "DLF shape function, also in (3.15)-(3.17)"}
  C_L_clean: {expression: ".15 + .105*alpha + .34*dlf_f", source: "eq. (3.12)", description: "C_L at delta_F = delta_e = 0, the C_L of eq. (4.18)"}
  C_D0: {expression: ".028 + .023*(delta_z/30.)**2 + .037*(delta_F/30.)**2 + .027*G + .045*(delta_y/30.)**2", source: "eq. (3.13)"}
  k_induced: {expression: ".037 + .034*(delta_z/30.)**2 - .011*(delta_z/30.)**3", source: "eq. (3.13)", description: "OCR 'S_9' in the cubic read as delta_z"}
  sfs_s: {expression: "(delta_y - .72*beta) / 10.", source: "eq. (3.22)", description: "side-force-surface angle to the local flow / 10 deg"}
  thrust_term: {expression: "T * 1.e-3 / qbar", source: "eqs. (4.17), (4.18)", description: "T x 10^-3 / q-bar [ft^2]"}

aerodynamics:
  force_axes: wind
  C_L: {expression: "C_L_clean + .012*delta_e + .25*(delta_F/40.)", source: "eq. (3.12)"}
  C_D: {expression: "C_D0 + k_induced * C_L**2", source: "eq. (3.13)"}
  C_Y:
    expression: "-.017*beta + (1. - .23*alpha/10.) * (.075*sfs_s - .0056*sfs_s**3) + .005*delta_r + .367*r/V"
    source: "eq. (3.22), wind axes; fitted for -12.3 <= beta <= 12.3 deg at delta_z = delta_F = G = 0"
  C_l:
    expression: "(-.0018 + .00005*alpha)*beta + .0005*delta_r + (-.0017 + .00001*abs(delta_a))*delta_a - .00005*delta_y + .14*r/V - .48*p/V"
    source: "eq. (4.16)"
  C_n:
    expression: "(.0019 - .00007*alpha)*beta - .0019*delta_r - .00017*delta_a + .00017*delta_y - .127*r/V + (-.015 - .0045*alpha)*p/V - .027*thrust_term"
    source: "eq. (4.17)"
  C_m:
    # (4.18), reconstructed from the OCR: a cubic in C_L,clean (the C_L subscript "delta_F = 0, delta_e = 0"),
    # DLF terms in (delta_z/30), (delta_z/30)^2, (delta_z/30)^3 whose coefficients are linear in C_L,clean, a
    # Fowler-flap term in (delta_F/40) with its power effect, the power term .74 T 10^-3/q-bar, the elevator
    # (-.035/deg, the value Section 4.4.1 quotes) and the rate terms. The first term of (4.18),
    # (x_CG/9.52 - .266) C_L, is the transfer from 26.6 % MAC to the c.g.: the code applies it (points.cg).
    expression: >-
      .103 - .092*C_L_clean + .081*C_L_clean**2 - .104*C_L_clean**3 - .015*G
      + (.086 - .070*C_L_clean)*(delta_z/30.) + (.018 + .006*C_L_clean)*(delta_z/30.)**2
      + (-.023 + .016*C_L_clean)*(delta_z/30.)**3
      + (.15 + .005*alpha + (-.68 + .030*alpha)*thrust_term)*(delta_F/40.)
      + .74*thrust_term - .035*delta_e - 1.41*alpha_dot/V - 3.74*q/V
    source: "eq. (4.18), reconstructed; about 26.6 % MAC"
