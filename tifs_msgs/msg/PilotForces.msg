# Forces the evaluation pilot applies at the evaluation-cockpit controls (report Section VII).
# The feel system turns these into controller positions (Table 7.1).
# SI units. Signs follow the pilot's intent, not the surface:
#   column + aft (pull, nose up), wheel + clockwise (right roll), pedals + right pedal forward (nose right).

std_msgs/Header header   # stamp: time the sample represents; frame_id: "evaluation_cockpit"
uint64 frame             # VSS frame counter k of the sample
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 column_force     # column force along its travel [N], + aft (pull)
float64 wheel_force      # wheel rim force [N], + clockwise (right roll)
float64 pedal_force      # differential pedal force [N], + right pedal forward
float64 throttle_lever   # model throttle lever position [rad], absolute; NaN holds the last value

# Trim switches, commanding rate trim (Table 7.2) or proportional trim (Table 7.3) as the feel system is configured.
float64 pitch_trim       # [-1, 1], + nose up
float64 roll_trim        # [-1, 1], + right wing down
float64 yaw_trim         # [-1, 1], + nose right

string source            # who produced it: "scenario:<name>", "keyboard", "joystick", "replay"
