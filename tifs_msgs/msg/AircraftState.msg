# Rigid-body state of an airplane at a reference point (report Section II, Figs. 2.1 to 2.3).
# The same type carries the model at its own c.g., the model transformed to the TIFS c.g. (eqs. 4.10 to 4.15),
# and the TIFS inertial state measured by its sensors.
#
# Axes: body axes FRD (x forward, y right wing, z down) and earth axes NED (north, east, down),
# as in the report. This is a declared exception to REP-103 (FLU/ENU), stated here and in frame_id.
# Units SI (REP-103): m, m/s, rad, rad/s, Pa. Load factors are dimensionless, in units of g0 = 9.80665 m/s^2.
# Unknown values are NaN.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "<airframe>/body_frd", e.g. "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

uint8 REFERENCE_MODEL_CG = 0       # model at its own centre of gravity
uint8 REFERENCE_MODEL_AT_TIFS_CG = 1  # model motion transformed to the TIFS c.g. (eqs. 4.10 to 4.15)
uint8 REFERENCE_TIFS_CG = 2        # TIFS, at its own centre of gravity
uint8 reference

# Position, earth axes NED, relative to the run's origin
float64 north            # [m]
float64 east             # [m]
float64 down             # [m]
float64 altitude         # pressure altitude h_p [m], + up

# Inertial velocity, body axes FRD (u_I, v_I, w_I)
float64 u                # [m/s]
float64 v                # [m/s]
float64 w                # [m/s]

# Inertial angular velocity, body axes FRD (p_I, q_I, r_I)
float64 p                # roll rate [rad/s], + right wing down
float64 q                # pitch rate [rad/s], + nose up
float64 r                # yaw rate [rad/s], + nose right

# Euler angles, body relative to NED, 3-2-1 sequence (psi, theta, phi)
float64 phi              # bank [rad], + right wing down
float64 theta            # pitch attitude [rad], + nose up
float64 psi              # heading [rad], + clockwise from north

# Angular accelerations, body axes FRD
float64 p_dot            # [rad/s^2]
float64 q_dot            # [rad/s^2]
float64 r_dot            # [rad/s^2]

# Air-relative (total aerodynamic) quantities, gust included: V_T, alpha_T, beta_T of Section 2.1
float64 airspeed         # true airspeed V_T [m/s]
float64 alpha            # angle of attack [rad], + nose up relative to the air
float64 beta             # sideslip [rad], + wind from the right (nose left of the relative wind)
float64 airspeed_dot     # dV_T/dt [m/s^2]
float64 alpha_dot        # [rad/s]
float64 beta_dot         # [rad/s]
float64 dynamic_pressure # q-bar [Pa]
float64 equivalent_airspeed  # V_e [m/s]
float64 mach             # [1]

# Inertial (earth-relative) angles: V_I, alpha_I, beta_I of Section 2.1
float64 inertial_speed   # [m/s]
float64 alpha_inertial   # [rad]
float64 beta_inertial    # [rad]

# Flight path, wind-axis Euler angles of Fig. 3.1
float64 gamma            # flight-path angle [rad], + climbing
float64 chi              # track angle [rad], clockwise from north

# Specific force at the reference point, body axes FRD, in g0: n_z = -1 in level flight (eq. 4.6)
float64 n_x              # [1]
float64 n_y              # [1]
float64 n_z              # [1]

# Specific force at the pilot station (eq. 4.5), body axes FRD, in g0
float64 n_x_pilot        # [1]
float64 n_y_pilot        # [1]
float64 n_z_pilot        # [1]
