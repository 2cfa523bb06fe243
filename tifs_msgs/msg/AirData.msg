# TIFS air-data sensors (report Sections 5.3 and 6.1): flow vanes and the pitot-static system.
# Vane angles are as measured at the vane: they include the gust, the local flow of the vane's position
# and the rate terms that the gust estimator compensates (Section 6.1). SI units. Unknown values are NaN.

std_msgs/Header header   # stamp: time the sample represents; frame_id: "tifs/body_frd"
uint64 frame             # VSS frame counter k
uint32 input_age         # largest age of any input this sample was computed from, at its node or upstream in the frame [frames] (0: all fresh)

float64 alpha_vane       # angle-of-attack vane [rad], + nose up relative to the local flow
float64 beta_vane        # sideslip (flank) vane: atan2(v, u) of the local flow at the vane [rad], + wind from the right
float64 static_pressure  # p_s [Pa]
float64 total_pressure   # p_t, pitot [Pa]
float64 impact_pressure  # q_c = p_t - p_s [Pa]
float64 static_temperature  # [K]
float64 pressure_altitude   # h_p [m]
float64 indicated_airspeed  # [m/s]
float64 calibrated_airspeed # [m/s]
float64 equivalent_airspeed # [m/s]
float64 true_airspeed       # [m/s]
float64 mach                # [1]
