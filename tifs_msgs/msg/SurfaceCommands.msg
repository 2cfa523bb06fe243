# Position commands to the TIFS control-surface servos (report Section V, eqs. 5.1 to 5.5).
# Also used for the safety pilot's control positions, to which the servos revert on disengage.
# Angles in rad, signs as in the report (Fig. 2.1): elevator + trailing edge down, aileron + giving a left
# (negative) rolling moment, rudder + trailing edge left, side-force surfaces + giving side force to the right,
# direct-lift flaps + trailing edge down, Fowler flap + extended. NaN means "no command on this channel".

std_msgs/Header header   # stamp: time the sample represents; frame_id: "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 elevator           # delta_e [rad]
float64 aileron            # delta_a, total aileron [rad]
float64 rudder             # delta_r [rad]
float64 throttle           # delta_T, throttle lever [rad]; Table 4.1 travel 34 to 90 deg
float64 side_force_surface # delta_y [rad]
float64 direct_lift_flap   # delta_z [rad]
float64 fowler_flap        # delta_F [rad]
float64 gear               # landing gear G: 0 up, 1 down [1]

string source              # "model_following", "safety_pilot", "replay"
