# tifs campaign: the Section 4.4.4 control-rate exceedances measured by a Monte Carlo of turbulence seeds,
# beside Rice's (4.28) on the plan's (4.37) transfer function and through the (3.12) flap (docs/batch.md).
# Each task is the planner's Monte Carlo flight (tifs plan --monte-carlo: the model in canned Dryden
# turbulence of config/planner.yaml, sigma 8 ft/s, L 1000 ft, the TIFS in still air, velocity matched,
# (4.36)-(4.37)) with a seed of its own: engaged at 1 s, 2 s to settle, then `duration` counted.
name: rice_section_4_4_4
description: "Section 4.4.4: DLF and SFS rate exceedances, 1000 turbulence seeds, beside Rice (4.28)"
source: "AFFDL-TR-72-39 Section 4.4.4, (4.28)-(4.37); TIFS Memo 130"
flight:
  kind: plan_monte_carlo
  model: models/bomber_table_3_1.yaml                 # Table 3.1 bomber, the running example of Sections 3.3, 4.4
  condition: conditions/section_3_3_190kt_sea_level.yaml  # 190 KEAS at sea level (Sections 3.3, 4.4.1)
  settings: planner.yaml                               # sigma, L and the servos of the plan
  duration: {value: 3.0, unit: s, min: 1.0, max: 3600.0, source: "campaign", description: "counted time of each run, after engagement and 2 s to settle"}
  members: {value: 25, unit: "1", min: 1, max: 4096, source: "campaign", description: "seeds per task, flown as one vectorized ensemble (member i the single run of its seed, to rounding)"}
grid:
  seeds: {first: 1, count: 1000}
exceedances:
  signals: [servo.direct_lift_flap.rate, servo.side_force_surface.rate]
  # 40 and 60 deg/s are the report's levels (Section 4.4.4); 40 is also the DLF's design-load rate and 58 its
  # no-load rate (Table 4.1, config/servos.yaml): 60 deg/s is beyond the DLF servo; 43.8 as in docs/planner.md
  levels: {value: [5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 43.8, 50.0, 60.0], unit: deg/s, source: "Section 4.4.4, Table 4.1", description: "levels of |surface rate| whose exceedances are counted"}
  after: {value: 0.0, unit: s, min: 0.0, max: 3600.0, source: "campaign", description: "count from this time of the flight on (at least the settled engagement)"}
