# Evaluation-cockpit feel system (report AFFDL-TR-72-39, Section VII; Tables 7.1, 7.2 and 7.3).
# Read by tifs_vss/core/blocks/feel.py (FeelSystem). Every value: {value, unit, min, max, source, description}.
# min/max are Table 7.1's ranges (Tables 7.2, 7.3 for trim); the code enforces the tables whatever is written
# here, so a value outside them stops start-up with a one-line ConfigError.
#
# The default setting is an example for the large bomber of Table 3.1 (350,000 lb, S = 1950 ft^2) on its
# 190-kt emergency approach (Section 3.3). The report gives the capability, not a setting, so the numbers
# below are engineering choices, explained per value. The elevator sizing: for the Table 3.1 model at 190 kt
# a steady pull-up needs about -4.4 deg of elevator per g (C_L and C_m of Table 3.1 with q = g/V); with
# 2 deg/in and 20 lb/in that is 2.2 in and about 45 lb per g, plus breakout -- a heavy-airplane feel.
# Model controls are increments from the model's trim deflections unless FeelSystem.reset(neutral=...) is
# given the trim deflections.

notes: "Signs: column + aft, wheel + clockwise, pedals + right forward; they give negative elevator, aileron, rudder."

column:
  gradient: {value: 20.0, unit: lb/in, min: 1.0, max: 500.0, source: "Table 7.1 range; example value", description: "force gradient"}
  breakout: {value: 3.0, unit: lb, min: 0.0, max: 10.0, source: "Table 7.1 range; example value", description: "breakout force (+-)"}
  hysteresis: {value: 1.0, unit: lb, min: 0.0, max: 10.0, source: "Table 7.1 range; example value", description: "hysteresis (friction band half-width, +-)"}
  split_hysteresis: {value: 0.0, unit: lb, min: 0.0, max: 20.0, source: "Table 7.1 range", description: "split hysteresis (band that closes at neutral, +-)"}
  deadband: {value: 0.0, unit: in, min: 0.0, max: 1.0, source: "Table 7.1 range", description: "deadband (free play, +-)"}
  natural_frequency: {value: 18.0, unit: rad/s, min: 0.0, max: 50.0, source: "Table 7.1 range; example value (heavy column)", description: "feel second-order natural frequency; 0: no dynamics"}
  damping_ratio: {value: 0.7, unit: "1", min: 0.0, max: 2.0, source: "Table 7.1 range; example value", description: "feel damping ratio"}
  max_force: {value: 100.0, unit: lb, min: 0.0, max: 100.0, source: "Table 7.1", description: "maximum force (force-sensor and actuator limit)"}
  max_displacement: {value: 5.0, unit: in, min: 0.0, max: 5.0, source: "Table 7.1", description: "maximum displacement (+-)"}
  gearing:
    from: position
    position: {value: 2.0, unit: deg/in, min: 0.0, max: 10.0, source: "Table 7.1 maximum gearing; example value", description: "model elevator per column displacement"}
    force: {value: 0.1, unit: deg/lb, min: 0.0, max: 0.5, source: "Table 7.1 maximum gearing; example value", description: "model elevator per column force (used when from: force)"}
  bobweight:
    force_per_g: {value: 0.0, unit: lb, min: 0.0, max: 100.0, source: "Section VII item 7; none by default", description: "bobweight force per g of incremental normal load factor"}
    arm: {value: 0.0, unit: ft, min: -200.0, max: 200.0, source: "Section VII item 7", description: "bobweight position ahead of the model c.g. (pitch-acceleration term)"}
  gradient_schedule: null   # e.g. {signal: dynamic_pressure, breakpoints: {value: [60, 120, 250], unit: psf}, factors: {value: [0.6, 1.0, 1.8], unit: "1"}}
  boost:
    enabled: true
    time_constant: {value: 0.05, unit: s, min: 0.0, max: 2.0, source: "Section VII ('a first-order lag with a rate limit ... to simulate a boosted control system'); example value", description: "boost lag"}
    rate_limit: {value: 30.0, unit: deg/s, min: 0.0, max: 200.0, source: "Section VII; example value for a large bomber's elevator actuator", description: "boost rate limit on the model elevator"}
  trim:
    mode: rate
    injection: surface   # the movable-stabilizer case of Section VII item 3
    rate: {value: 0.5, unit: deg/s, min: 0.0, max: 2.0, source: "Table 7.2 (maximum 2 deg/s); example value", description: "trim rate at full switch"}
    authority: {value: 10.0, unit: deg, min: 0.0, max: 10.0, source: "Table 7.3 (maximum +-10 deg)", description: "trim authority (+-)"}

wheel:
  gradient: {value: 1.0, unit: lb/deg, min: 0.1, max: 10.0, source: "Table 7.1 range; example value", description: "force gradient (rim force per wheel degree)"}
  breakout: {value: 2.0, unit: lb, min: 0.0, max: 10.0, source: "Table 7.1 range; example value", description: "breakout force (+-)"}
  hysteresis: {value: 0.5, unit: lb, min: 0.0, max: 10.0, source: "Table 7.1 range; example value", description: "hysteresis (+-)"}
  split_hysteresis: {value: 0.0, unit: lb, min: 0.0, max: 20.0, source: "Table 7.1 range", description: "split hysteresis (+-)"}
  deadband: {value: 0.0, unit: deg, min: 0.0, max: 10.0, source: "Table 7.1 range", description: "deadband (+-)"}
  natural_frequency: {value: 15.0, unit: rad/s, min: 0.0, max: 50.0, source: "Table 7.1 range; example value", description: "feel natural frequency"}
  damping_ratio: {value: 0.7, unit: "1", min: 0.0, max: 2.0, source: "Table 7.1 range; example value", description: "feel damping ratio"}
  max_force: {value: 100.0, unit: lb, min: 0.0, max: 100.0, source: "Table 7.1", description: "maximum force"}
  max_displacement: {value: 80.0, unit: deg, min: 0.0, max: 95.0, source: "Table 7.1 range (+-95 deg); example value", description: "maximum wheel angle (+-)"}
  gearing:
    from: position
    position: {value: 0.25, unit: deg/deg, min: 0.0, max: 1.0, source: "Table 7.1 maximum gearing; example value", description: "model aileron per wheel angle"}
    force: {value: 0.3, unit: deg/lb, min: 0.0, max: 1.0, source: "Table 7.1 maximum gearing; example value", description: "model aileron per wheel force (used when from: force)"}
  gradient_schedule: null
  boost:
    enabled: true
    time_constant: {value: 0.05, unit: s, min: 0.0, max: 2.0, source: "Section VII; example value", description: "boost lag"}
    rate_limit: {value: 40.0, unit: deg/s, min: 0.0, max: 200.0, source: "Section VII; example value", description: "boost rate limit on the model aileron"}
  trim:
    mode: rate
    injection: force
    rate: {value: 2.0, unit: lb/s, min: 0.0, max: 4.0, source: "Table 7.2 (maximum 4 lb/s); example value", description: "trim rate at full switch"}
    authority: {value: 20.0, unit: lb, min: 0.0, max: 20.0, source: "Table 7.3 (maximum +-20 lb)", description: "trim authority (+-)"}

pedals:
  gradient: {value: 50.0, unit: lb/in, min: 4.0, max: 4000.0, source: "Table 7.1 range; example value", description: "force gradient"}
  breakout: {value: 10.0, unit: lb, min: 0.0, max: 20.0, source: "Table 7.1 range; example value", description: "breakout force (+-)"}
  hysteresis: {value: 2.0, unit: lb, min: 0.0, max: 20.0, source: "Table 7.1 range; example value", description: "hysteresis (+-)"}
  split_hysteresis: {value: 0.0, unit: lb, min: 0.0, max: 40.0, source: "Table 7.1 range", description: "split hysteresis (+-)"}
  deadband: {value: 0.0, unit: in, min: 0.0, max: 0.5, source: "Table 7.1 range", description: "deadband (+-)"}
  natural_frequency: {value: 20.0, unit: rad/s, min: 0.0, max: 50.0, source: "Table 7.1 range; example value", description: "feel natural frequency"}
  damping_ratio: {value: 0.7, unit: "1", min: 0.0, max: 2.0, source: "Table 7.1 range; example value", description: "feel damping ratio"}
  max_force: {value: 200.0, unit: lb, min: 0.0, max: 200.0, source: "Table 7.1", description: "maximum force"}
  max_displacement: {value: 3.5, unit: in, min: 0.0, max: 3.5, source: "Table 7.1", description: "maximum displacement (+-)"}
  gearing:
    from: position
    position: {value: 6.0, unit: deg/in, min: 0.0, max: 20.0, source: "Table 7.1 maximum gearing; example value", description: "model rudder per pedal displacement"}
    force: {value: 0.1, unit: deg/lb, min: 0.0, max: 0.2, source: "Table 7.1 maximum gearing; example value", description: "model rudder per pedal force (used when from: force)"}
  gradient_schedule: null
  boost:
    enabled: true
    time_constant: {value: 0.05, unit: s, min: 0.0, max: 2.0, source: "Section VII; example value", description: "boost lag"}
    rate_limit: {value: 30.0, unit: deg/s, min: 0.0, max: 200.0, source: "Section VII; example value", description: "boost rate limit on the model rudder"}
  trim:
    mode: rate
    injection: force
    rate: {value: 4.0, unit: lb/s, min: 0.0, max: 8.0, source: "Table 7.2 (maximum 8 lb/s); example value", description: "trim rate at full switch"}
    authority: {value: 40.0, unit: lb, min: 0.0, max: 40.0, source: "Table 7.3 (maximum +-40 lb)", description: "trim authority (+-)"}
