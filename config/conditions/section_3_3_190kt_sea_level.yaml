# The running example of AFFDL-TR-72-39 Sections 3.3 and 4.4: 190 kt at sea level, level flight.
# The TIFS trims with the direct-lift flaps at 9 deg and the side-force surfaces at zero (Section 4.4.1:
# "the trim direct lift flap deflection is 9 deg ... the trim side force surface deflection is 0"); a model
# ignores those entries (it has no such controls). Gear up: Section 4.4.1 does not say; its level-flight throttle
# of 66.3 deg matches neither gear up (55.3 deg) nor down (70.3 deg) with (3.13) (docs/planner.md).
name: section_3_3_190kt_sea_level
description: "190 KEAS, sea level, level flight (Sections 3.3 and 4.4.1)"
source: "AFFDL-TR-72-39 Sections 3.3, 4.4.1"
altitude: {value: 0, unit: ft}
airspeed: {value: 190, unit: kt}
airspeed_kind: eas
gamma: {value: 0, unit: deg}
configuration:
  gear: up
  fowler_flap: {value: 0, unit: deg}
fixed:
  direct_lift_flap: {value: 9, unit: deg, source: "Section 4.4.1"}
  side_force_surface: {value: 0, unit: deg, source: "Section 4.4.1"}
