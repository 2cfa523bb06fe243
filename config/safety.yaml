# The VSS safety trip (report AFFDL-TR-72-39, Sections IV.3.1, VIII and IX). Read by tifs_vss/core/blocks/safety.py.
# Every value: {value, unit, min, max, source, description}. Signals are patch-panel names
# (config/patch_panel.yaml, `tifs patch-panel`): <prefix>.<field>, e.g. servo.elevator.hinge_moment.
# Travel and hinge-moment limits come from config/servos.yaml, the envelope functions from
# tifs_vss/core/physics/limits.py, the TIFS weight and wing area (for C_L) from config/tifs.yaml: one source each.
#
# "The safety trip system can easily be connected to monitor in flight any of the several hundred signals
# available on the VSS computer patch panel ... Any value of one or preselected combination of these
# parameters can be used to trip the system." (Section VIII)

stations:
  engage: [evaluation_pilot, test_engineer, rig]     # who may request engagement (Engage.srv)
  reset: [safety_pilot, test_engineer, rig]          # who may clear a latched trip (ResetTrip.srv)
  # a dump is accepted from any station: "any of the four pilots or the test engineers pushing the dump button"

# Inputs of the safety trip and their freshness. An input is stale when no new frame of it has arrived for
# stale_after_frames frames (counting from the frame it is expected: lag_frames is its nominal delay, 1 for
# the servo states of frame k-1). Stale while engaged trips; stale while disengaged forbids engaging.
inputs:
  cmd:   {stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md (data age, not DDS liveliness)", description: "surface commands of frame k"}, lag_frames: 0}
  tifs:  {stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md", description: "TIFS state of frame k"}, lag_frames: 0}
  air:   {stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md", description: "air data of frame k"}, lag_frames: 0}
  err:   {stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md", description: "following errors of frame k"}, lag_frames: 0}
  servo: {stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md (servo[k-1])", description: "servo states of frame k-1"}, lag_frames: 1}

# The inputs of every other node: each frame record carries input_age, the largest age of any input it was
# computed from at its node or upstream in the frame. A node that computes on with a lost input must not pass
# for fresh: an input_age this large is stale like an input of the safety trip's own.
upstream_stale_after_frames: {value: 3, unit: frames, min: 1, max: 1000, source: "docs/architecture.md (data age, not DDS liveliness)", description: "an input of any node this many frames old trips as stale"}

# Nodes that must report active when the graph passes their states (nodes_active); the batch simulator runs
# every block in one process and passes none.
required_nodes: [feel_system, model_computer, model_following, gust_estimator, servo_emulator, airframe]

engage:
  timeout_frames: {value: 500, unit: frames, min: 1, max: 1000000, source: "assumed (5 s at 100 Hz)", description: "an engage request not satisfied within this many frames after at_frame is cancelled"}
  hinge_moment_fraction: {value: 0.3, unit: "1", min: 0.0, max: 1.0, source: "Section VIII: the safety pilots 'keep hinge moments low and thus keep disengagement transients to a minimum'; value assumed", description: "engage only while every hydraulic servo's |hinge moment| is below this fraction of its current limit"}
  command_mismatch: {value: 2.0, unit: deg, min: 0.0, max: 90.0, source: "Section 2.5 (smooth engagement); value assumed", description: "engage only while each VSS surface command is this close to the surface position"}
  throttle_mismatch: {value: 5.0, unit: deg, min: 0.0, max: 90.0, source: "value assumed", description: "engage only while the throttle command is this close to the lever"}

# Built-in monitors. Each can be switched off; persistence_frames is how many consecutive frames a
# violation must last before it trips (1: the frame it appears, "within one frame").
builtin:
  command_travel: {enabled: true, persistence_frames: 1}           # cmd.<channel> inside Table 4.1 travel
  command_hinge_moment:                                             # cmd.<surface> inside the Table 4.1 hinge-moment deflection limit
    enabled: true
    persistence_frames: 1
    margin: {value: 1.0, unit: "1", min: 0.5, max: 5.0, source: "Table 4.1 current hinge-moment limits", description: "trip when the hinge moment the command needs exceeds margin x the limit"}
  dlf_operational: {enabled: true, persistence_frames: 1}           # (3.14) |cmd.direct_lift_flap| <= 35 deg
  stall: {enabled: true, persistence_frames: 1}                     # (3.15) tifs.alpha below the stall line at the commanded DLF
  buffet: {enabled: true, persistence_frames: 1}                    # (3.16) tifs.alpha above the high-speed buffet line
  aft_fuselage: {enabled: true, persistence_frames: 1}              # (3.17) C_L above the aft-fuselage structural line
  max_speed: {enabled: true, persistence_frames: 1}                 # (3.18) air.equivalent_airspeed <= 295 KEAS
  fowler_flap: {enabled: true, persistence_frames: 1}               # (3.19) servo.fowler_flap.position vs V_e
  vertical_tail: {enabled: true, persistence_frames: 1}             # (4.19) ellipse ratio <= 1 (75 % allowable fin load)
  load_factor: {enabled: true, persistence_frames: 1}               # 75 % load-factor envelope (tifs_vss/core/physics/envelopes.py)
  side_force_surface_stall:                                         # SFS below stall, eq. (3.22)
    enabled: true
    persistence_frames: 1
    limit: {value: 21.13, unit: deg, min: 0.0, max: 40.0, source: "eq. (3.22): dC_Y/d delta_y = 0 at (delta_y - .72 beta)/10 = sqrt(.075/(3 x .0056)); Section 4.4.1 'delta_y for SFS stall'", description: "|delta_y - .72 beta| limit"}
    sideslip_factor: {value: 0.72, unit: "1", min: 0.0, max: 2.0, source: "eq. (3.22)", description: "SFS local-flow angle delta_y - k beta"}
  servo_failure: {enabled: true, persistence_frames: 1}             # any servo failure code
  servo_link: {enabled: true, persistence_frames: 1}                # servos report not engaged while the VSS is engaged

load_factor_envelope:
  design:
    n_positive: {value: 2.5, unit: g, min: 1.0, max: 5.0, source: "Section 4.3.1: C-131H +2.5 g", description: "design positive maneuver load factor"}
    n_negative: {value: -1.0, unit: g, min: -3.0, max: 0.0, source: "Section 4.3.1: C-131H -1.0 g to 283 KEAS", description: "design negative maneuver load factor"}
    n_negative_at_dive: {value: 0.0, unit: g, min: -3.0, max: 0.0, source: "Section 4.3.1: -0.0 g at the 353 KEAS dive speed", description: "negative load factor at the dive speed"}
    cruise_speed: {value: 283.0, unit: KEAS, min: 100.0, max: 400.0, source: "Section 4.3.1", description: "speed to which -1.0 g applies"}
    dive_speed: {value: 353.0, unit: KEAS, min: 100.0, max: 400.0, source: "Section 4.3.1: original C-131H dive speed", description: "design dive speed"}
    speed_limit: {value: 295.0, unit: KEAS, min: 100.0, max: 400.0, source: "Section IX: dive speed reduced to 295 knots", description: "end of the TIFS envelope"}
    allowable_fraction: {value: 0.75, unit: "1", min: 0.1, max: 1.0, source: "Section 4.3.1: 'limited to the 75 % allowable load point'", description: "fraction of the load-factor increment from 1 g"}
  # Replace the derived envelope by digitized Figures 4.2-4.7 here (rows: speeds, columns: flap), e.g.
  # table: {equivalent_airspeed: {value: [152, 175, 196, 218, 240, 260], unit: KEAS},
  #         direct_lift_flap: {value: [-30, 0, 30], unit: deg}, n_max: {value: [...18 numbers...], unit: g},
  #         n_min: {value: [...], unit: g}, source: "Figures 4.2-4.7"}
  table: null

# Model-following errors (err.*): |error| <= limit while engaged, armed arm_delay_frames after engagement.
following_error:
  enabled: true
  arm_delay_frames: {value: 100, unit: frames, min: 0, max: 100000, source: "assumed (1 s: the engage transient, Section 2.5)", description: "frames after engagement before the error monitors are armed"}
  persistence_frames: {value: 5, unit: frames, min: 1, max: 1000, source: "assumed", description: "consecutive frames over the limit before a trip"}
  limits:
    e_q: {value: 5.0, unit: deg/s, min: 0.0, source: "assumed: several times the following errors of Figures 5.1-5.7", description: "pitch rate error"}
    e_theta: {value: 3.0, unit: deg, min: 0.0, source: "assumed", description: "pitch attitude error"}
    e_alpha: {value: 3.0, unit: deg, min: 0.0, source: "assumed", description: "angle-of-attack error"}
    e_n_z: {value: 0.3, unit: g, min: 0.0, source: "assumed", description: "normal load factor error"}
    e_p: {value: 10.0, unit: deg/s, min: 0.0, source: "assumed", description: "roll rate error"}
    e_phi: {value: 5.0, unit: deg, min: 0.0, source: "assumed", description: "bank angle error"}
    e_beta: {value: 3.0, unit: deg, min: 0.0, source: "assumed", description: "sideslip error"}
    e_r: {value: 5.0, unit: deg/s, min: 0.0, source: "assumed", description: "yaw rate error"}

# Any patch-panel signal: value limits (min/max) and rate limits (rate_max on |d signal/dt|).
monitors:
  - signal: servo.elevator.hinge_moment
    min: {value: -1124.0, unit: ft lb, source: "Table 4.1 surface design hinge moment", description: "relief-valve failure detector"}
    max: {value: 1124.0, unit: ft lb, source: "Table 4.1 surface design hinge moment"}
  - signal: servo.aileron.hinge_moment
    min: {value: -410.0, unit: ft lb, source: "Table 4.1 surface design hinge moment"}
    max: {value: 410.0, unit: ft lb, source: "Table 4.1 surface design hinge moment"}
  - signal: servo.rudder.hinge_moment
    min: {value: -1205.0, unit: ft lb, source: "Table 4.1 surface design hinge moment"}
    max: {value: 1205.0, unit: ft lb, source: "Table 4.1 surface design hinge moment"}
    persistence_frames: 2
  - signal: servo.side_force_surface.hinge_moment
    min: {value: -3750.0, unit: ft lb, source: "Table 4.1 surface design hinge moment (TM471)"}
    max: {value: 3750.0, unit: ft lb, source: "Table 4.1 surface design hinge moment (TM471)"}
  - signal: servo.direct_lift_flap.hinge_moment
    min: {value: -8000.0, unit: ft lb, source: "Table 4.1 surface design hinge moment (TM197)"}
    max: {value: 8000.0, unit: ft lb, source: "Table 4.1 surface design hinge moment (TM197)"}
    persistence_frames: 2
  - signal: cmd.direct_lift_flap
    rate_max: {value: 300.0, unit: deg/s, source: "assumed: 5x the 58 deg/s no-load rate of Table 4.1", description: "VSS malfunction detector (a command far faster than the servo)"}
  - signal: cmd.side_force_surface
    rate_max: {value: 450.0, unit: deg/s, source: "assumed: 5x the 89 deg/s no-load rate of Table 4.1", description: "VSS malfunction detector"}

# Preselected combinations: value = norm over terms of signal/scale ("sum": signed sum, "rss": root sum of
# squares, "max": largest magnitude); trips when value > max. Example (not enabled):
#   - {name: dlf_and_sfs, norm: rss, max: 1.0, terms: [{signal: cmd.direct_lift_flap, scale: {value: 35, unit: deg}},
#                                                     {signal: cmd.side_force_surface, scale: {value: 25, unit: deg}}]}
combinations: []
