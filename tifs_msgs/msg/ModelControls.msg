# Control deflections of the simulated airplane (the model), as input to the model computer.
# Used for the feel-system output and, on a separate topic, for automatic test inputs
# (the report injected its automatic steps here, Figures 5.1, 5.3 and 5.4).
# Angles in rad. Signs as in the report (Fig. 2.1): elevator + trailing edge down,
# aileron + producing a negative (left) rolling moment, rudder + trailing edge left.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "model"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 elevator         # delta_e_m [rad], + trailing edge down
float64 aileron          # delta_a_m [rad]
float64 rudder           # delta_r_m [rad], + trailing edge left
float64 throttle         # delta_T_m [rad] of throttle lever; Table 3.1 thrust T = (delta_T - 30 deg) * 1000 lb
float64 flap             # model flap [rad]; NaN if the model has none

string source            # "feel_system", "auto_input:<name>", "replay"
