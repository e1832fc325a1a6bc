# The DevKit with the Path Filter, as fmi_adapter_node runs it with ~system =
# devkit_system.yaml: /velDes (the manual-mode command) into the filter, the
# filtered command out on /velDesFil at 100 Hz, as path_filter_node's topics.
# (The plant's topics: as_sim's config/devkit_fmu_plant_outputs.yaml.)
inputs:
  velDes:
    type: geometry_msgs/TwistStamped
    fields:
      twist.linear.x: filter.v_des
      twist.angular.z: filter.w_des
outputs:
  velDesFil:
    type: geometry_msgs/TwistStamped
    rate: 100.0
    frame_id: base_link
    fields:
      twist.linear.x: filter.v_fil
      twist.angular.z: filter.w_fil
