# Evaluation-cockpit controller positions and forces produced by the feel system (report Section VII).
# The feel system commands each controller's position through its hydraulic actuator from the measured force.
# SI units. Signs as in PilotForces: column + aft, wheel + clockwise, pedals + right pedal forward.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "evaluation_cockpit"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 column_position  # column displacement from neutral [m], + aft
float64 column_rate      # [m/s]
float64 column_force     # force sensed at the column [N], + aft
float64 column_trim      # trim injected on this axis, in the unit of the configured trim mode [m, N or rad]

float64 wheel_position   # wheel angle from neutral [rad], + clockwise
float64 wheel_rate       # [rad/s]
float64 wheel_force      # wheel rim force [N], + clockwise
float64 wheel_trim       # [rad, N or rad of surface]

float64 pedal_position   # pedal displacement from neutral [m], + right pedal forward
float64 pedal_rate       # [m/s]
float64 pedal_force      # [N], + right pedal forward
float64 pedal_trim       # [m, N or rad of surface]

float64 throttle_lever   # [rad]

bool column_saturated    # at maximum force or displacement (Table 7.1)
bool wheel_saturated
bool pedal_saturated
