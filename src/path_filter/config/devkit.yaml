# Path Filter parameters of the ActiveShuttle DevKit (design note §5), loaded
# into path_filter_node's private namespace. Units SI.
x_c: 0.40          # representative caster: right front (RF) swivel axis, m
y_c: -0.25
r_c: 0.05          # caster wheel radius, m
trail_c: 0.0       # 0 = the paper's trail-free map
w_max: 100.0       # eq. (12), rad/s
T_phi: 0.01        # estimator time constants, s
T_w: 0.01
phi_hat_init: 0.0  # casters trailing forward at start (eq. 13)
w_hat_init: 0.0
h_int: 0.001       # the FMU's internal step, s
v_eps: 1.0e-6      # standstill threshold, m/s
