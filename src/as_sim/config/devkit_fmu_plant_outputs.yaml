# What the DevKit's engine driver and the simulator's ground truth report, read
# off DevKitPlant.fmu (the component "plant" of the system) by fmi_adapter_node:
# the topics engine_sim_node publishes, with the same message types, at 100 Hz
# of FMU time. The currents are those the engine driver reports (I_rep_L,
# I_rep_R: the controller's I_L, I_R through its low-pass tau_I), as
# engine_sim_node's. Loaded by launch/devkit.launch plant:=fmu with either
# as_mil's config/devkit_fmu_io.yaml (with the Path Filter) or
# devkit_fmu_io_no_filter.yaml.
outputs:
  engine_data:
    type: as_sim/EngineData
    rate: 100.0
    frame_id: base_link
    fields:
      speed_left: plant.n_L
      speed_right: plant.n_R
      current_left: plant.I_rep_L
      current_right: plant.I_rep_R
      torque_left: plant.T_L
      torque_right: plant.T_R
  measured_velocity:
    type: geometry_msgs/TwistStamped
    rate: 100.0
    frame_id: base_link
    fields:
      twist.linear.x: plant.v_meas
      twist.angular.z: plant.w_meas
  sim_truth:
    type: as_sim/CasterTruth
    rate: 100.0
    frame_id: base_link
    fields:
      pose.x: plant.X
      pose.y: plant.Y
      pose.theta: plant.theta
      v: plant.v
      v_y: plant.v_y
      w: plant.w
      caster_angle[0]: plant.phi_LF
      caster_angle[1]: plant.phi_RF
      caster_angle[2]: plant.phi_LB
      caster_angle[3]: plant.phi_RB
      caster_mode[0]: plant.mode_LF
      caster_mode[1]: plant.mode_RF
      caster_mode[2]: plant.mode_LB
      caster_mode[3]: plant.mode_RB
      bore_torque[0]: plant.T_bore_LF
      bore_torque[1]: plant.T_bore_RF
      bore_torque[2]: plant.T_bore_LB
      bore_torque[3]: plant.T_bore_RB
      normal_force[0]: plant.F_N_L
      normal_force[1]: plant.F_N_R
      normal_force[2]: plant.F_N_LF
      normal_force[3]: plant.F_N_RF
      normal_force[4]: plant.F_N_LB
      normal_force[5]: plant.F_N_RB
