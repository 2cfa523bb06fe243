# The model that is the TIFS itself: the identity check of the whole chain. Its data is literally
# config/tifs.yaml, so following it must need no correction: the feedforward gains of the model-following
# controller reduce to u_p = u_m and every following error stays zero.
name: tifs_identity
description: "The TIFS as its own model (identity check)"
aircraft_file: ../tifs.yaml
model:
  # The model computer drives the four conventional controls; the direct-lift flaps, side-force surfaces,
  # Fowler flap and gear of the model stay where the TIFS was trimmed at engagement.
  inputs: {elevator: elevator, aileron: aileron, rudder: rudder, throttle: throttle}
  held: {side_force_surface: trim, direct_lift_flap: trim, fowler_flap: trim, gear: trim}
