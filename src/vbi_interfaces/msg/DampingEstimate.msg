# Bridge damping identified from one crossing of the instrumented vehicle (drive-by monitoring).
# header.stamp: the crossing's end (rear axle leaving the bridge) on the data's clock, the same
# time base as the Imu stamps; header.frame_id: "bridge" (x = 0 at the entrance support, the frame
# of the road profiles and of the midspan displacement).

uint8 STATUS_OK = 0
uint8 STATUS_LOW_CONFIDENCE = 1
uint8 STATUS_REJECTED = 2
uint8 STATUS_MODEL_MISMATCH = 3   # calibrated, but the models do not explain the bridge section

std_msgs/Header header

# which bridge (its configured name, e.g. bridge_15m) and the running number of the crossing
# (0, 1, ... since the identifier started or was reset)
string bridge_id
uint32 crossing_index

# the crossing: front axle entering to rear axle leaving the bridge (sample time)
builtin_interfaces/Time crossing_start
builtin_interfaces/Time crossing_end
# mean speed over the record [m/s]
float64 speed
# samples per axle in the record
uint32 samples

# damping ratio [-]: the grid minimum and the refined minimum (NaN when rejected)
float64 damping
float64 damping_refined
# bridge stiffness factor (EJ model multiplier) when searched, else NaN
float64 stiffness_factor

# uncertainty of the refined estimate [-]: standard error and 90 % interval (NaN where not computed)
float64 std
float64 interval_low
float64 interval_high
# accelerometer noise standard deviation estimated from the record, front and rear [m/s^2]
float64 noise_front
float64 noise_rear

# the grid of damping ratios tried [-] and r_error at each [m^2]
float64[] grid
float64[] error

# quality: relative depth 1 - min/max of the error curve, relative curvature at the minimum,
# RMS dynamic/total bridge displacement under the front wheel
float64 depth
float64 sharpness
float64 dynamic_fraction

# the vehicle calibration from the approach road: factors over the configured vehicle [-],
# entrance offset along the odometry [m], odometry minus accelerometer time [s], RMS residual of
# the two wheels' profiles on the approach [m]; status calibrated, nominal or off, and why
float64 calibration_k1_factor
float64 calibration_k2_factor
float64 calibration_c1_factor
float64 calibration_c2_factor
float64 calibration_distance_factor
float64 calibration_entrance_offset
float64 calibration_time_offset
float64 calibration_approach_residual
string calibration_status
string calibration_reason

uint8 status
string reason
