# The gust estimator (tifs_vss/core/blocks/gust_estimator.py, report Section 6.1 and Fig. 6.1). The vane and pitot
# geometry it compensates for is config/sensors.yaml's (one source of truth).

mode: {value: alleviate_only, source: "Section 2.5",
       description: "alleviate_only | alleviate_measured_to_model | alleviate_canned_to_model | smooth_air"}

filter:
  enabled: {value: true, source: "Section 6.3", description: "first-order filter on the measured gust"}
  corner: {value: 6.4, unit: Hz, min: 0.5, max: 50.0, source: "Section 6.3 (1.6 Hz with the MIL spectra, Section 6.4)",
           description: "corner frequency; added when the VSS dumped on the DLF rates the gust commanded"}

rate_gusts:
  method: {value: frozen_field, source: "MIL-F-8785C 3.7.2 definitions; Taylor's frozen turbulence",
           description: "frozen_field: q_g = (dw_g/dt)/V, r_g = -(dv_g/dt)/V with the spanwise lags; unobservable: NaN"}
  wingspan: {value: 105.3, unit: ft, min: 10.0, max: 400.0, source: "Table 3.2 (TIFS parameters)",
             description: "TIFS span b of the spanwise lags 4b/(pi V) and 3b/(pi V)"}
