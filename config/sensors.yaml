# TIFS air-data sensors as the airframe produces them (tifs_vss/core/blocks/sensors.py): flow vanes on the nose boom
# and the pitot-static system. The gust estimator (config/gust_estimator.yaml) compensates with the same
# geometry. Report Sections 5.3 and 6.1. Positions are body axes FRD from the TIFS c.g.
# The report gives no vane or probe location ("vanes have been mounted on the TIFS vehicle", Section 6.1);
# the values below are an assumed nose-boom installation ahead of the evaluation cockpit.

alpha_vane:
  position:
    x: {value: 45.0, unit: ft, min: -100.0, max: 100.0, source: "assumed: nose boom", description: "forward of the c.g."}
    y: {value: 0.0, unit: ft, min: -60.0, max: 60.0, source: "assumed: nose boom", description: "right of the c.g."}
    z: {value: 0.0, unit: ft, min: -20.0, max: 20.0, source: "assumed: nose boom", description: "below the c.g."}
  gain: {value: 1.0, unit: "1", min: 0.5, max: 2.0, source: "assumed: no upwash calibration known",
         description: "local-flow calibration alpha_vane = gain * alpha_local + bias (Section 6.1 'position error')"}
  bias: {value: 0.0, unit: deg, min: -5.0, max: 5.0, source: "assumed", description: "vane zero offset"}
  noise: {value: 0.0, unit: deg, min: 0.0, max: 2.0, source: "off by default", description: "rms white noise, seeded"}

beta_vane:
  position:
    x: {value: 44.0, unit: ft, min: -100.0, max: 100.0, source: "assumed: nose boom, 1 ft aft of the alpha vane", description: "forward of the c.g."}
    y: {value: 0.0, unit: ft, min: -60.0, max: 60.0, source: "assumed: nose boom", description: "right of the c.g."}
    z: {value: 0.0, unit: ft, min: -20.0, max: 20.0, source: "assumed: nose boom", description: "below the c.g."}
  gain: {value: 1.0, unit: "1", min: 0.5, max: 2.0, source: "assumed: no sidewash calibration known",
         description: "beta_vane (flank angle) = gain * local flank angle + bias"}
  bias: {value: 0.0, unit: deg, min: -5.0, max: 5.0, source: "assumed", description: "vane zero offset"}
  noise: {value: 0.0, unit: deg, min: 0.0, max: 2.0, source: "off by default", description: "rms white noise, seeded"}

vane_dynamics:
  enabled: {value: false, source: "off by default", description: "second-order vane response"}
  natural_frequency: {value: 12.0, unit: Hz, min: 1.0, max: 100.0, source: "assumed: typical flow vane at approach speed",
                      description: "vane natural frequency"}
  damping: {value: 0.3, unit: "1", min: 0.05, max: 2.0, source: "assumed", description: "vane damping ratio"}

pitot_static:
  pitot_position:
    x: {value: 46.0, unit: ft, min: -100.0, max: 100.0, source: "assumed: nose boom tip", description: "forward of the c.g."}
    y: {value: 0.0, unit: ft, min: -60.0, max: 60.0, source: "assumed", description: "right of the c.g."}
    z: {value: 0.0, unit: ft, min: -20.0, max: 20.0, source: "assumed", description: "below the c.g."}
  static_position_error: {value: 0.0, unit: "1", min: -0.1, max: 0.1, source: "Section 5.3 (effect noted, not quantified)",
                          description: "static source error (p_s,measured - p_s) / q_c"}
  position_error_correction: {value: true, source: "air-data computer", description: "correct CAS and h_p for the static error (IAS stays uncorrected)"}
  static_pressure_noise: {value: 0.0, unit: Pa, min: 0.0, max: 500.0, source: "off by default", description: "rms white noise"}
  total_pressure_noise: {value: 0.0, unit: Pa, min: 0.0, max: 500.0, source: "off by default", description: "rms white noise"}
