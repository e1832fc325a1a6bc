# The feedback Path Filter of the ActiveShuttle DevKit (estimator 1: the
# caster kinematics driven by the measured motion, paper §6), loaded on top of
# devkit.yaml into path_filter_node's private namespace: what differs from the
# FMU's defaults. One tuning for 150, 200 and 250 kg (docs/feedback_filter.md). Units SI.
estimator: measured  # or 1; the node then needs measured_velocity
trail_c: 0.04        # the casters' trail, m: the kinematics divide by it
w_max: 1.0           # rolling rate of the representative caster at which the
                     # command is followed fully, rad/s (eq. 12)
