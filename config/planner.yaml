# Settings of the capability planner, `tifs plan` (the package tifs_vss/core/planner/, docs/planner.md).
# The physics, limits and servo data are NOT here: they come from config/tifs.yaml, config/servos.yaml,
# config/safety.yaml (load-factor envelope, SFS stall) and tifs_vss/core/physics/limits.py. This file holds only what an
# experiment plan chooses: the speeds to sweep, the maneuvers and disturbances to size, the TIFS configurations to
# offer. Defaults are the choices of the report's running example (AFFDL-TR-72-39 Sections 3.3, 3.4, 4.4, 4.5).
# Every value: {value, unit, min, max, source, description}, read through tifs_vss.core.contract.config.Section.

one_to_one:
  speed_min: {value: 110.0, unit: KEAS, min: 60.0, max: 295.0, source: "planner", description: "lowest equivalent airspeed of the one-to-one sweeps (Sections 3.3.1, 3.3.2)"}
  speed_max: {value: 300.0, unit: KEAS, min: 100.0, max: 400.0, source: "planner; (3.18) 295 KEAS", description: "highest equivalent airspeed of the sweeps (a little beyond V_max, so that (3.18) can show)"}
  sweep_points: {value: 39, unit: "1", min: 5, max: 400, source: "planner", description: "grid points of the speed sweeps; edges are then refined by root finding"}
  # Section 3.3.2: "an acceptable simulation range is obtained by operating with the gear down and delta_F = 0".
  flight_path_options:
    - {name: "gear down, delta_F = 0", gear: down, fowler_flap: {value: 0.0, unit: deg}, source: "Section 3.3.2, Figure 3.4"}
    - {name: "gear up, delta_F = 0", gear: up, fowler_flap: {value: 0.0, unit: deg}, source: "Section 3.3.2 ('above 204 kt the TIFS gear must be up')"}
    - {name: "gear down, delta_F = 20 deg", gear: down, fowler_flap: {value: 20.0, unit: deg}, source: "Section 3.3.2 (Fowler flap for drag), limited by (3.19)"}
  glide_slope: {value: -3.0, unit: deg, min: -20.0, max: 20.0, source: "Section 3.3.2: 'a nominal approach point at 190 kt and a three-degree glide slope'", description: "flight-path angle of the approach point (thrust coefficients of 3.3.2, crosswind of 3.3.3)"}

sideslip:
  figure_alpha: {value: 5.0, unit: deg, min: -5.0, max: 15.0, source: "Figure 3.3 ('C_Y,TRIM is plotted for alpha = 5 deg')", description: "angle of attack of the reference capability curve drawn beside the one at the trim angle of attack"}
  beta_max: {value: 12.3, unit: deg, min: 1.0, max: 30.0, source: "eq. (3.22): fitted for -12.3 <= beta <= 12.3 deg", description: "largest sideslip searched (the validity of the C_Y fit)"}
  crosswind_perturbation_margin: {value: 4.0, unit: deg, min: 0.0, max: 10.0, source: "Section 3.3.3: 'which would allow beta_m = +-4 deg about the trim condition'", description: "sideslip kept free for perturbations when the crosswind is sized"}

velocity_mismatch:
  # Section 3.4: "the model at 380 knots and TIFS at 190 knots, both initially in level flight", with the model's
  # flaps retracted (config/models/bomber_table_3_1_clean.yaml). Leave model_file empty to use --model.
  model_file: models/bomber_table_3_1_clean.yaml
  model_airspeed: {value: 380.0, unit: KEAS, min: 50.0, max: 700.0, source: "Section 3.4", description: "equivalent airspeed of the model (the TIFS flies the condition's airspeed)"}
  maneuver_load_factor: {value: 1.1, unit: g, min: 1.001, max: 3.0, source: "Sections 4.5.2, 4.5.3: '1.1 g pullup', '1.1 g turn'", description: "load factor of the sustained pull-up and the level turn"}

dynamic:
  # Section 4.4.1, c.g. offset (4.22): "an abrupt model elevator motion". The offset itself comes from the pilot
  # stations of the model and TIFS files (seats aligned).
  model_elevator_step: {value: 1.0, unit: deg, min: 0.01, max: 30.0, source: "Section 4.4.1 (4.22); amplitude chosen by the planner", description: "abrupt model elevator input sized per unit; the planner reports the largest the TIFS can follow"}

structural:
  # Section 4.4.4: ".1 g peak acceleration ... If the oscillation is at 1. hertz".
  acceleration: {value: 0.1, unit: g, min: 0.001, max: 2.0, source: "Section 4.4.4", description: "peak sinusoidal acceleration to reproduce"}
  frequency: {value: 1.0, unit: Hz, min: 0.01, max: 20.0, source: "Section 4.4.4", description: "frequency of the oscillation"}
  frequency_min: {value: 0.1, unit: Hz, min: 0.001, max: 1.0, source: "planner", description: "lowest frequency of the capability-versus-frequency curves"}
  frequency_max: {value: 10.0, unit: Hz, min: 1.0, max: 50.0, source: "planner (Table 9.2 modes lie at 3.35 to 6.60 Hz)", description: "highest frequency of the curves"}
  modes:
    # Table 9.2, "Lowest Frequency Structural Modes (Ref. TIFS Memo No. 569)".
    - {name: "symmetric 1: wing bending", frequency: {value: 3.35, unit: Hz}, damping_ratio: 0.10, symmetric: true, source: "Table 9.2"}
    - {name: "symmetric 2: wing coupled bending with engine nacelle motion", frequency: {value: 4.90, unit: Hz}, damping_ratio: 0.04, symmetric: true, source: "Table 9.2"}
    - {name: "symmetric 3: wing-fuselage bending", frequency: {value: 6.60, unit: Hz}, damping_ratio: 0.06, symmetric: true, source: "Table 9.2"}
    - {name: "antisymmetric 1: wing bending-torsion", frequency: {value: 4.20, unit: Hz}, damping_ratio: 0.07, symmetric: false, source: "Table 9.2"}
    - {name: "antisymmetric 2: fuselage torsion and stabilizer bending", frequency: {value: 4.65, unit: Hz}, damping_ratio: 0.11, symmetric: false, source: "Table 9.2"}
    - {name: "antisymmetric 3: wing-fuselage bending and torsion", frequency: {value: 4.80, unit: Hz}, damping_ratio: 0.15, symmetric: false, source: "Table 9.2"}

gust:
  # Rice's equation, Section 4.4.4 (4.28)-(4.37): the velocity-matched gust simulation of (4.36), (4.37) at the
  # plan's condition, in a Dryden field of these statistics (the Memo 130 values: L = 1000 ft, sigma = 8 ft/s).
  sigma: {value: 8.0, unit: ft/s, min: 0.1, max: 100.0, source: "Section 4.4.4 (TIFS Memo 130): sigma_wg = 8 ft/sec", description: "rms vertical and lateral gust velocity"}
  scale_length: {value: 1000.0, unit: ft, min: 10.0, max: 10000.0, source: "Section 4.4.4 (TIFS Memo 130): L = 1000 feet", description: "Dryden scale length of w_g and v_g"}
  rate_levels: {value: [40.0, 60.0], unit: deg/s, source: "Section 4.4.4 ('exceed |delta_z dot| = 60 deg/sec', 'the 40 deg/sec limit')", description: "control-rate levels whose exceedances are counted"}
  # The TIFS Memo 130 gust-alleviation case the report quotes (4.32)-(4.35); computed as a reference beside the plan.
  reference_case:
    equivalent_airspeed: {value: 200.0, unit: KEAS, source: "Section 4.4.4"}
    altitude: {value: 10000.0, unit: ft, source: "Section 4.4.4"}
    lift_ratio: {value: 5.22, unit: "1", source: "Section 4.4.4: C_L_alpha / C_L_delta_z = 5.22"}
    omega_n: {value: 10.0, unit: 1/s, source: "Section 4.4.4: omega_n = 10 rad/sec (DLF actuator, 4.33)"}
    damping_ratio: {value: 0.7, unit: "1", source: "Section 4.4.4: zeta = .7"}

monte_carlo:
  # Exceedance rates measured with the batch simulator (tifs_vss/core/sim/batch.py) beside Rice's values.
  ensemble: {value: 16, unit: "1", min: 1, max: 4096, source: "planner", description: "runs flown at once (one vectorized batch)"}
  duration: {value: 120.0, unit: s, min: 5.0, max: 36000.0, source: "planner", description: "length of each run after engagement"}
  seed: {value: 409, unit: "1", min: 0, source: "planner", description: "seed of the ensemble (default_rng([seed, block_id]))"}

verify:
  # `tifs plan --verify`: fly the batch simulator at each predicted edge and just beyond it.
  beyond: {value: 0.05, unit: "1", min: 0.001, max: 1.0, source: "planner", description: "how far beyond the predicted edge the second run goes, as a fraction of the distance from the nominal point"}
  duration: {value: 6.0, unit: s, min: 2.0, max: 600.0, source: "planner", description: "length of each verification run (engagement at 1 s, abrupt inputs at 2 s: the edges show within a few frames of either)"}
