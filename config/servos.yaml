# TIFS control-surface servos (report AFFDL-TR-72-39, Section 4.3.2, Table 4.1 "Control Servo Characteristics").
# Read by tifs_vss/core/blocks/servo.py (ServoEmulator) and by the safety trip (travel and hinge-moment limits).
# Every value: {value, unit, min, max, source, description}; loaded through tifs_vss.core.contract.config.Section,
# which converts to SI and rejects a value outside [min, max] or an unknown key.
#
# Servo model (tifs_vss/core/blocks/servo.py): valve-saturated second-order position servo
#     x'' = omega_n^2 (u - x) - 2 zeta omega_n x',  with the valve's rate command omega_n/(2 zeta) (u - x)
#     limited to the load-dependent rate r(H) = r_0 sqrt(1 - H/H_stall)  (flow through a servo valve),
# omega_n = 2 pi f_90 (phase lag 90 deg at f_90 for any damping), H_stall chosen so that r(H_design) equals
# the table's rate "under design servo hinge moment". The relief valve caps the servo's hinge moment at
# hinge_moment_limit, which against the aerodynamic hinge moment (tifs_vss/core/physics/hinge_moments.py) is the
# Table 4.1 deflection limit in q-bar. Values marked "assumed" are not in the report.

heartbeat_timeout_frames:
  value: 3
  unit: frames
  min: 1
  max: 100
  source: "docs/architecture.md (engage-enable heartbeat); Section VIII ('if electrical power is removed, the system automatically disengages')"
  description: "the servos revert to the safety pilot when the engage-enable heartbeat's sequence has not advanced for this many frames"

substeps:
  value: 2
  unit: "1"
  min: 1
  max: 50
  source: "numerical"
  description: "integration sub-steps per frame of the servo dynamics (the linear part is exact for any value; sub-steps refine the switching into and out of rate saturation)"

hydraulic:
  elevator:
    travel_min: {value: -26.0, unit: deg, min: -40.0, max: 0.0, source: "Table 4.1", description: "travel stop, trailing edge up"}
    travel_max: {value: 12.0, unit: deg, min: 0.0, max: 40.0, source: "Table 4.1", description: "travel stop, trailing edge down"}
    surface_design_hinge_moment: {value: 1124.0, unit: ft lb, min: 0.0, max: 20000.0, source: "Table 4.1 (Ref. 16)", description: "surface structural design hinge moment"}
    design_servo_hinge_moment: {value: 1027.0, unit: ft lb, min: 1.0, max: 20000.0, source: "Table 4.1 (Ref. TM486)", description: "servo design hinge moment, at which the surface rate is rate_design_load"}
    hinge_moment_limit: {value: 207.0, unit: ft lb, min: 0.0, max: 1124.0, source: "Table 4.1 current hinge moment limit (Ref. 16)", description: "relief-valve limit of the servo hinge moment; gives the +-632/q-bar deflection limit from trim"}
    relief_valve_setting: {value: 424.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting (for reference; the model uses hinge_moment_limit)"}
    rate_no_load: {value: 88.0, unit: deg/s, min: 1.0, max: 500.0, source: "Table 4.1 (Ref. 4)", description: "surface rate limit at no load"}
    rate_design_load: {value: 60.0, unit: deg/s, min: 0.1, max: 500.0, source: "Table 4.1 (Ref. 3)", description: "surface rate limit under the design servo hinge moment"}
    phase_90_frequency: {value: 2.0, unit: Hz, min: 0.1, max: 50.0, source: "Table 4.1 (Ref. 4)", description: "frequency of 90 deg phase lag; omega_n = 2 pi f"}
    damping_ratio: {value: 0.7, unit: "1", min: 0.05, max: 2.0, source: "assumed: Section 4.4.4 (TIFS Memo 130 DLF actuator, eq. 4.33) uses zeta = .7", description: "servo damping ratio"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of the FAILURE_SLOW mode"}
    hydraulic_bleed_time: {value: 2.0, unit: s, min: 0.01, max: 60.0, source: "fault injection (assumed)", description: "time for the supply pressure to fall to zero after a loss of hydraulics"}
  aileron:
    travel_min: {value: -48.0, unit: deg, min: -60.0, max: 0.0, source: "Table 4.1 (OCR '1 48' read as +-48 deg total aileron, as config/tifs.yaml)", description: "travel stop, total aileron"}
    travel_max: {value: 48.0, unit: deg, min: 0.0, max: 60.0, source: "Table 4.1 (OCR '1 48' read as +-48 deg total aileron)", description: "travel stop, total aileron"}
    surface_design_hinge_moment: {value: 410.0, unit: ft lb, min: 0.0, max: 20000.0, source: "Table 4.1 (Ref. 16)", description: "surface structural design hinge moment"}
    design_servo_hinge_moment: {value: 410.0, unit: ft lb, min: 1.0, max: 20000.0, source: "Table 4.1 (Ref. TM486)", description: "servo design hinge moment"}
    hinge_moment_limit: {value: 148.0, unit: ft lb, min: 0.0, max: 410.0, source: "Table 4.1 current hinge moment limit (Ref. 16)", description: "relief-valve limit; gives +-2230/(q-bar (1 + 2 alpha/30)) deg"}
    relief_valve_setting: {value: 265.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting (for reference)"}
    rate_no_load: {value: 77.0, unit: deg/s, min: 1.0, max: 500.0, source: "Table 4.1 (Ref. 4)", description: "surface rate limit at no load"}
    rate_design_load: {value: 60.0, unit: deg/s, min: 0.1, max: 500.0, source: "Table 4.1 (Ref. 3)", description: "surface rate limit under the design servo hinge moment"}
    phase_90_frequency: {value: 3.7, unit: Hz, min: 0.1, max: 50.0, source: "Table 4.1 (Ref. 4)", description: "frequency of 90 deg phase lag"}
    damping_ratio: {value: 0.7, unit: "1", min: 0.05, max: 2.0, source: "assumed (as elevator)", description: "servo damping ratio"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
    hydraulic_bleed_time: {value: 2.0, unit: s, min: 0.01, max: 60.0, source: "fault injection (assumed)", description: "supply-pressure decay time after a loss of hydraulics"}
  rudder:
    travel_min: {value: -18.0, unit: deg, min: -40.0, max: 0.0, source: "Table 4.1", description: "travel stop, trailing edge right"}
    travel_max: {value: 18.0, unit: deg, min: 0.0, max: 40.0, source: "Table 4.1", description: "travel stop, trailing edge left"}
    surface_design_hinge_moment: {value: 1205.0, unit: ft lb, min: 0.0, max: 20000.0, source: "Table 4.1 (Ref. 16)", description: "surface structural design hinge moment"}
    design_servo_hinge_moment: {value: 1205.0, unit: ft lb, min: 1.0, max: 20000.0, source: "Table 4.1 (Ref. TM486)", description: "servo design hinge moment"}
    hinge_moment_limit: {value: 1205.0, unit: ft lb, min: 0.0, max: 1205.0, source: "Table 4.1 current hinge moment limit (Ref. 16)", description: "relief-valve limit; gives +-1980/q-bar deg (servo acts on the surface, bypassing the spring tab)"}
    relief_valve_setting: {value: 975.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting (for reference)"}
    rate_no_load: {value: 76.0, unit: deg/s, min: 1.0, max: 500.0, source: "Table 4.1 (Ref. 4)", description: "surface rate limit at no load"}
    rate_design_load: {value: 60.0, unit: deg/s, min: 0.1, max: 500.0, source: "Table 4.1 (Ref. 3)", description: "surface rate limit under the design servo hinge moment"}
    phase_90_frequency: {value: 3.0, unit: Hz, min: 0.1, max: 50.0, source: "Table 4.1 (Ref. 4)", description: "frequency of 90 deg phase lag"}
    damping_ratio: {value: 0.7, unit: "1", min: 0.05, max: 2.0, source: "assumed (as elevator)", description: "servo damping ratio"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
    hydraulic_bleed_time: {value: 2.0, unit: s, min: 0.01, max: 60.0, source: "fault injection (assumed)", description: "supply-pressure decay time after a loss of hydraulics"}
  side_force_surface:
    travel_min: {value: -30.0, unit: deg, min: -40.0, max: 0.0, source: "Table 4.1", description: "travel stop"}
    travel_max: {value: 30.0, unit: deg, min: 0.0, max: 40.0, source: "Table 4.1", description: "travel stop"}
    surface_design_hinge_moment: {value: 3750.0, unit: ft lb, min: 0.0, max: 20000.0, source: "Table 4.1 (TM471)", description: "surface structural design hinge moment"}
    design_servo_hinge_moment: {value: 3750.0, unit: ft lb, min: 1.0, max: 20000.0, source: "Table 4.1 (Ref. TM486)", description: "servo design hinge moment"}
    hinge_moment_limit: {value: 1310.0, unit: ft lb, min: 0.0, max: 3750.0, source: "Table 4.1 current hinge moment limit (Ref. 16); Section 4.3.2: 'overly limited' by conservative relief valves", description: "relief-valve limit; gives +-3200/q-bar deg"}
    relief_valve_setting: {value: 500.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting (for reference)"}
    rate_no_load: {value: 89.0, unit: deg/s, min: 1.0, max: 500.0, source: "Table 4.1 (Ref. 4)", description: "surface rate limit at no load"}
    rate_design_load: {value: 60.0, unit: deg/s, min: 0.1, max: 500.0, source: "Table 4.1 (Ref. 3)", description: "surface rate limit under the design servo hinge moment"}
    phase_90_frequency: {value: 7.0, unit: Hz, min: 0.1, max: 50.0, source: "Table 4.1 (Ref. 4)", description: "frequency of 90 deg phase lag"}
    damping_ratio: {value: 0.7, unit: "1", min: 0.05, max: 2.0, source: "assumed (as elevator)", description: "servo damping ratio"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
    hydraulic_bleed_time: {value: 2.0, unit: s, min: 0.01, max: 60.0, source: "fault injection (assumed)", description: "supply-pressure decay time after a loss of hydraulics"}
  direct_lift_flap:
    travel_min: {value: -40.0, unit: deg, min: -40.0, max: 0.0, source: "Table 4.1; eq. (3.14): physical stops at +-40 deg", description: "travel stop, trailing edge up"}
    travel_max: {value: 40.0, unit: deg, min: 0.0, max: 40.0, source: "Table 4.1; eq. (3.14): physical stops at +-40 deg", description: "travel stop, trailing edge down"}
    surface_design_hinge_moment: {value: 8000.0, unit: ft lb, min: 0.0, max: 20000.0, source: "Table 4.1 (TM197)", description: "surface structural design hinge moment"}
    design_servo_hinge_moment: {value: 8000.0, unit: ft lb, min: 1.0, max: 20000.0, source: "Table 4.1 (Ref. TM486)", description: "servo design hinge moment"}
    hinge_moment_limit: {value: 8000.0, unit: ft lb, min: 0.0, max: 8000.0, source: "Table 4.1 current hinge moment limit (Ref. 16)", description: "relief-valve limit; gives +-10,700/q-bar - 4.7 (1 + .29 alpha) deg (reconstructed, see hinge_moments.py)"}
    relief_valve_setting_teu: {value: 1325.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting, trailing edge up (for reference)"}
    relief_valve_setting_ted: {value: 1430.0, unit: psi, min: 0.0, max: 5000.0, source: "Table 4.1 (Ref. 16)", description: "current relief-valve setting, trailing edge down (for reference)"}
    rate_no_load: {value: 58.0, unit: deg/s, min: 1.0, max: 500.0, source: "Table 4.1 (Ref. 4)", description: "surface rate limit at no load"}
    rate_design_load: {value: 40.0, unit: deg/s, min: 0.1, max: 500.0, source: "Table 4.1 (Ref. 3); Section 4.4.4 ('the 40 deg/sec limit (occurring only at rated load)')", description: "surface rate limit under the design servo hinge moment"}
    phase_90_frequency: {value: 4.1, unit: Hz, min: 0.1, max: 50.0, source: "Table 4.1 (Ref. 4)", description: "frequency of 90 deg phase lag"}
    damping_ratio: {value: 0.7, unit: "1", min: 0.05, max: 2.0, source: "Section 4.4.4, eq. (4.33): zeta = .7 for the DLF actuator", description: "servo damping ratio"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
    hydraulic_bleed_time: {value: 2.0, unit: s, min: 0.01, max: 60.0, source: "fault injection (assumed)", description: "supply-pressure decay time after a loss of hydraulics"}

# Rate-limited drives without an aerodynamic hinge-moment model.
drive:
  throttle:
    travel_min: {value: 34.0, unit: deg, min: 0.0, max: 90.0, source: "Table 4.1 (mechanical stop); eq. (3.21) 34 <= delta_T <= 90", description: "throttle lever travel stop (the electronic limits can be set inside it)"}
    travel_max: {value: 90.0, unit: deg, min: 34.0, max: 120.0, source: "Table 4.1 (mechanical stop)", description: "throttle lever travel stop"}
    rate_limit: {value: 100.0, unit: deg/s, min: 0.1, max: 1000.0, source: "assumed: Table 4.1 gives 'NA' (clutch-driven lever, 17.3 ft-lb slip torque)", description: "lever drive rate"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
    clutch_torque: {value: 17.3, unit: ft lb, min: 0.0, max: 100.0, source: "Table 4.1 (TM486)", description: "clutch slip torque (for reference: no aerodynamic load on the lever)"}
  fowler_flap:
    travel_min: {value: 0.0, unit: deg, min: 0.0, max: 0.0, source: "eq. (3.12)/(3.19)", description: "retracted"}
    travel_max: {value: 40.0, unit: deg, min: 0.0, max: 40.0, source: "eqs. (3.12), (3.19): delta_F <= 40 deg", description: "fully extended"}
    rate_limit: {value: 2.7, unit: deg/s, min: 0.01, max: 100.0, source: "assumed: about 15 s for full travel (not in the report)", description: "flap drive rate"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}
  gear:
    travel_min: {value: 0.0, unit: "1", min: 0.0, max: 0.0, source: "eq. (3.13): G = 0 gear up", description: "up"}
    travel_max: {value: 1.0, unit: "1", min: 1.0, max: 1.0, source: "eq. (3.13): G = 1 gear down", description: "down"}
    rate_limit: {value: 0.1, unit: 1/s, min: 0.01, max: 10.0, source: "assumed: 10 s transit (not in the report)", description: "gear transit rate (fraction of travel per second)"}
    slow_factor: {value: 0.25, unit: "1", min: 0.0, max: 1.0, source: "fault injection (assumed)", description: "rate-limit factor of FAILURE_SLOW"}

thrust_time_constant:
  value: 1.0
  unit: s
  min: 0.0
  max: 10.0
  source: "Section 5.3 (Figure 5.3): 'a time lag on the order of one second to a throttle step command'"
  description: "first-order lag from throttle-lever position to thrust"
