# Turbulence: the canned (taped) gust fed to the model and the natural atmosphere the TIFS flies through.
# Read by tifs_vss/core/blocks/turbulence.py (load_settings, TurbulenceSource). Report AFFDL-TR-72-39 Sections 2.5,
# 4.4.4 (the Dryden spectrum 4.35) and 6.4; MIL-F-8785B/C 3.7 (the report's Reference 18).
# Every physical value: {value, unit, min, max, source, description}. Units are converted to SI on load.
# A scenario may override any key of a section (scenario gust.turbulence), e.g. {canned: {intensity: severe}}.

aircraft:
  ground_elevation: {value: 0.0, unit: ft, min: -1500.0, max: 15000.0, source: "assumed: sea-level field",
                     description: "field elevation; height above ground = pressure altitude - this (MIL-F-8785C low-altitude model)"}

canned:
  enabled: {value: true, source: "Section 2.5", description: "play the canned turbulence (off: smooth air to the model)"}
  model: {value: dryden, source: "Section 6.4 (MIL-F-8785B spectra)", description: "dryden | von_karman | none (discrete gusts only)"}
  intensity: {value: moderate, source: "MIL-F-8785C Figs. 7 and 11",
              description: "light | moderate | severe from altitude, or given (sigma and scale_length below)"}
  sigma: {value: 8.0, unit: ft/s, min: 0.0, max: 100.0, source: "Section 4.4.4 (TIFS Memo 130)",
          description: "rms gust velocity sigma_u = sigma_v = sigma_w when intensity is given"}
  scale_length: {value: 1000.0, unit: ft, min: 10.0, max: 10000.0, source: "Section 4.4.4 (TIFS Memo 130)",
                 description: "scale length L_u = L_v = L_w when intensity is given"}
  wingspan: {value: 136.7, unit: ft, min: 10.0, max: 400.0, source: "Table 3.1 (the simulated airplane)",
             description: "span b of the airplane flying through the canned turbulence, the model: p_g, q_g, r_g spectra"}
  components: {value: [u, v, w, p, q, r], source: "MIL-F-8785C 3.7.2", description: "gust components played; the others are zero"}
  output_filter:
    enabled: {value: true, source: "Section 6.4", description: "first-order filter on the canned gust"}
    corner: {value: 1.6, unit: Hz, min: 0.05, max: 50.0, source: "Section 6.4",
             description: "added when the VSS dumped on the surface rates the MIL spectra commanded"}
  discrete_gusts: []      # e.g. [{component: w, amplitude: {value: 10, unit: ft/s}, length: {value: 300, unit: ft}, start: {value: 5, unit: s}}]

natural:
  enabled: {value: false, source: "project choice", description: "the airframe flies through seeded turbulence (off: smooth air)"}
  model: {value: dryden, source: "MIL-F-8785C 3.7.2", description: "dryden | von_karman | none (discrete gusts only)"}
  intensity: {value: moderate, source: "MIL-F-8785C Figs. 7 and 11",
              description: "light | moderate | severe from altitude, or given (sigma and scale_length below)"}
  sigma: {value: 8.0, unit: ft/s, min: 0.0, max: 100.0, source: "Section 4.4.4 (TIFS Memo 130)",
          description: "rms gust velocity when intensity is given"}
  scale_length: {value: 1000.0, unit: ft, min: 10.0, max: 10000.0, source: "Section 4.4.4 (TIFS Memo 130)",
                 description: "scale length when intensity is given"}
  wingspan: {value: 105.3, unit: ft, min: 10.0, max: 400.0, source: "Table 3.2 (TIFS parameters)",
             description: "span b of the TIFS (keep equal to geometry.span of config/tifs.yaml): p_g, q_g, r_g spectra"}
  components: {value: [u, v, w, p, q, r], source: "MIL-F-8785C 3.7.2", description: "gust components present"}
  output_filter:
    enabled: {value: false, source: "physics", description: "the natural atmosphere is not filtered"}
    corner: {value: 10.0, unit: Hz, min: 0.05, max: 50.0, source: "unused", description: "corner if enabled"}
  discrete_gusts: []
