# Engage-enable heartbeat from the safety trip to the servos (report Section VIII: "if electrical power is
# removed, the system automatically disengages"). Published every frame while the VSS may drive the servos.
# The servo emulator obeys surface commands only while this heartbeat is fresh.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "vss"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)
bool engage              # true: the servos may follow surface commands this frame
uint64 sequence          # increments every heartbeat; a repeated value is a frozen sender
