# The DevKit without the Path Filter, as fmi_adapter_node runs it: the plant
# alone, /velDes straight into the engine driver (the paper's launch file
# without the filter's two lines). (The plant's topics:
# devkit_fmu_plant_outputs.yaml.)
system:
  name: DevKit
  components:
    plant:
      fmu: package://as_sim/DevKitPlant.fmu
inputs:
  velDes:
    type: geometry_msgs/TwistStamped
    fields:
      twist.linear.x: plant.v_cmd
      twist.angular.z: plant.w_cmd
