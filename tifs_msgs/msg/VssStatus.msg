# Status of the variable-stability system, published by the safety trip every frame (report Section VIII).

std_msgs/Header header   # stamp: time the sample represents; frame_id: "vss"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

uint8 STATE_DISENGAGED = 0  # safety pilot flies; engage possible when ready
uint8 STATE_ENGAGED = 1     # the evaluation pilot flies through the VSS
uint8 STATE_TRIPPED = 2     # disengaged by a trip; latched until reset
uint8 state

bool engage_light        # green engage light in the evaluation cockpit
bool disengage_warning   # flashing lights and interphone beeping after a disengage
bool ready_to_engage     # every input fresh, every node active, engage conditions hold
bool trip_latched

uint8 CAUSE_NONE = 0
uint8 CAUSE_LIMIT = 1          # a monitored value out of its limits
uint8 CAUSE_RATE_LIMIT = 2     # a monitored rate out of its limits
uint8 CAUSE_COMBINATION = 3    # a preselected combination (e.g. vertical-tail ellipse, eq. 4.19)
uint8 CAUSE_STALE = 4          # an input older than its allowed age
uint8 CAUSE_NON_FINITE = 5     # NaN or Inf in a monitored signal
uint8 CAUSE_DUMP = 6           # dump button
uint8 CAUSE_NODE_LOST = 7      # a node of the graph stopped or left the active state
uint8 CAUSE_FOLLOWING_ERROR = 8
uint8 CAUSE_LINK_LOST = 9      # a remote link (servo box) lost its heartbeat
uint8 cause

string signal            # patch-panel name of the offending signal, e.g. "servo.elevator.hinge_moment"
float64 value            # its value at the trip [signal unit]
float64 limit            # the limit it crossed [signal unit]
uint64 trip_frame        # frame of the trip
builtin_interfaces/Time trip_stamp  # time of the trip
string message           # one line for the crew
