# The simulator's ground truth, for analysis only (a real vehicle has none of it).
Header header
geometry_msgs/Pose2D pose        # X, Y, theta of the AS frame in the world
float64 v                        # true body velocity along x_AS, m/s
float64 v_y                      # true lateral slip velocity, m/s
float64 w                        # true yaw rate, rad/s
float64[4] caster_angle          # LF, RF, LB, RB, rad (0: trailing forward)
int8[4] caster_mode              # -1, 0 (stuck), +1
float64[4] bore_torque           # N m
float64[6] normal_force          # L, R, LF, RF, LB, RB, N
