# All TIFS control-surface servos of one frame (report Table 4.1, Section VIII).

std_msgs/Header header   # stamp: time the sample represents; frame_id: "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

ServoState elevator
ServoState aileron
ServoState rudder
ServoState throttle
ServoState side_force_surface
ServoState direct_lift_flap
ServoState fowler_flap
ServoState gear

bool vss_engaged         # the servos obey VSS surface commands (else the safety pilot's positions)
bool heartbeat_fresh     # the safety trip's engage-enable heartbeat is fresh
float64 thrust           # engine thrust after the throttle-to-thrust lag [N]
