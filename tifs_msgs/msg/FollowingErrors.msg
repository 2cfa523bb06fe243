# Model-following errors, model minus TIFS at the TIFS c.g. (report eqs. 5.1 and 5.5, e_p = p_m - p).
# SI units; load factors in g0.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 e_airspeed       # [m/s]
float64 e_airspeed_dot   # [m/s^2]
float64 e_alpha          # [rad]
float64 e_alpha_dot      # [rad/s]
float64 e_theta          # [rad]
float64 e_q              # [rad/s]
float64 e_n_z            # [1]
float64 e_gamma          # e of sin(gamma) [1]
float64 e_beta           # [rad]
float64 e_phi            # [rad]
float64 e_psi            # [rad]
float64 e_p              # [rad/s]
float64 e_r              # [rad/s]
float64 e_n_y            # [1]

# Integrals of errors, as used by the control laws (Tables 5.2 and 5.4)
float64 int_e_beta       # [rad s]
float64 int_e_n_y        # [s]
float64 int_e_theta      # [rad s]
float64 int_e_airspeed   # [m]
float64 int_e_alpha      # [rad s]
