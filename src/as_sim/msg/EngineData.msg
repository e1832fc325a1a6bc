# What the DevKit's engine driver reports, left and right drive.
Header header
float64 speed_left     # motor speed, rpm (positive: the wheel drives the vehicle forward)
float64 speed_right
float64 current_left   # motor current, A (positive: driving forward)
float64 current_right
float64 torque_left    # wheel torque, N m
float64 torque_right
