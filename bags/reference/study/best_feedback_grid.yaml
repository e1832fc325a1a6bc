# path_filter_node settings from the tuning study in out/feedback_grid (feedback filter, S_FIELD, 150,200,250 kg, seeds 1,2,3).
# Worst over them: effort 1.012 (peak-current ratio), transfer time 5.379 s, targets missed 0.
# Load it on top of devkit.yaml: rosparam load best.yaml /path_filter
estimator: measured
trail_c: 0.04  # m
w_max: 1.0  # rad/s
T_yaw: 0.5  # s
flip_curvature: 0.04  # rad/m
lead_angle: 0.3  # rad
torque_share: 0.45
