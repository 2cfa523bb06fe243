# The landing approach of Sections 3.3 and 4.4: "the one-to-one simulation of a large bomber on an emergency
# landing approach" (the Table 3.1 bomber at 190 kt on a three-degree glide slope, the TIFS with gear down,
# Fowler flaps up and its direct-lift flaps at the 9 deg of Section 4.4.1), flown through natural turbulence with
# the measured gust fed to the model, as the evaluation approaches of Section 5.3 were flown "in varying levels
# of turbulence" (Section 2.5: "the experimenter can use the same measured gust signals as disturbances to the
# model"). sigma_w = 6 ft/s, not the 8 ft/s Section 4.4.4's analysis assumes (TIFS Memo 130): in that air the
# flaps reach their limits every 13 s on average by Rice's (4.28) on the report's own numbers, and 3 of 4
# 30-s approaches trip on a genuine limit (docs/batch.md, "Turbulence"). The pilot's inputs are small
# representative glide-slope corrections, not read from a record (the report gives none).
name: landing_approach
description: "Section 3.3 emergency landing approach of the Table 3.1 bomber in natural turbulence, sigma_w 6 ft/s"
source: "Sections 3.3, 4.4.1, 4.4.4 and 5.3"
model: bomber_table_3_1
condition: section_3_3_glide_slope   # 190 KEAS, sea level, 3 deg glide slope, gear down, delta_z 9 deg
duration: {value: 30.0, unit: s}
frame_rate: {value: 100.0, unit: Hz, source: "Section VIII", description: "data system rate, 100 samples/s"}
seed: 58
engage_time: {value: 1.0, unit: s}
gust:
  natural_turbulence: true
  model_source: measured
  turbulence:
    natural:
      intensity: {value: given}
      sigma: {value: 6.0, unit: ft/s, source: "below Section 4.4.4's 8 ft/s (TIFS Memo 130): air the approach can fly"}
      scale_length: {value: 1000.0, unit: ft, source: "Section 4.4.4 (TIFS Memo 130), Dryden (4.35)"}
inputs:
  - channel: pilot.column_force     # + aft: a glide-slope correction, up and back
    shape: table
    time: {value: [0.0, 4.0, 5.0, 8.0, 9.0, 14.0, 15.0, 18.0, 19.0], unit: s}
    value: {value: [0.0, 0.0, 5.0, 5.0, 0.0, 0.0, -5.0, -5.0, 0.0], unit: lb}
  - channel: pilot.wheel_force      # + clockwise: a small lateral correction
    shape: table
    time: {value: [0.0, 21.0, 21.5, 23.5, 24.0, 25.5, 26.0], unit: s}
    value: {value: [0.0, 0.0, 6.0, 6.0, -6.0, -6.0, 0.0], unit: lb}
