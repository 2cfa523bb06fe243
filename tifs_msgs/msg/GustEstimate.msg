# Gust components (report Sections 2.5 and 6.1): measured by the gust estimator (vane minus inertial),
# or canned turbulence for the model. SI units, body axes FRD. A component that cannot be observed is NaN.
# Angle and rate gusts are increments of the air-relative quantity (alpha_T = alpha_I + alpha_g,
# p_T = p_I + p_g); in a linear gust field q_g = dw_g/dx, r_g = -dv_g/dx, p_g = -dw_g/dy.
# u_g, v_g, w_g are the air-mass velocity: V_T = V_I - W.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

uint8 SOURCE_NONE = 0      # smooth air
uint8 SOURCE_MEASURED = 1  # vane minus inertial (Section 6.1)
uint8 SOURCE_CANNED = 2    # generated turbulence (Dryden, von Karman, discrete)
uint8 source

float64 alpha_g          # gust angle of attack [rad]: alpha_T = alpha_I + alpha_g
float64 beta_g           # gust sideslip [rad]: beta_T = beta_I + beta_g
float64 airspeed_g       # gust airspeed V_g [m/s]: V_T = V_I + V_g
float64 p_g              # gust roll rate [rad/s]
float64 q_g              # gust pitch rate [rad/s]
float64 r_g              # gust yaw rate [rad/s]
float64 u_g              # air-mass velocity along body x [m/s]
float64 v_g              # air-mass velocity along body y [m/s]
float64 w_g              # air-mass velocity along body z [m/s]
