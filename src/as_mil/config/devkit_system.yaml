# The DevKit in the loop as rosparam YAML: the same system as devkit_system.ssd
# (fmi_adapter.system_description's mapping form; tests/as_mil/test_devkit_system.py
# holds the two equal). fmi_adapter_node loads it as ~system; launch/devkit.launch
# plant:=fmu adds the filter's and the plant's parameters under
# system/components/<name>/parameters.
name: DevKitMiL
stop_time: 13.0       # s: S_TURN's length, the container's default run
components:
  filter:
    fmu: package://path_filter/PathFilter.fmu
  plant:
    fmu: package://as_sim/DevKitPlant.fmu
connections:
  - filter.v_fil -> plant.v_cmd
  - filter.w_fil -> plant.w_cmd
  # the measured motion back into the filter: the feedback filter (estimator 1)
  # steers by it; the paper's (estimator 0) ignores these inputs
  - plant.v_meas -> filter.v_meas
  - plant.w_meas -> filter.w_meas
connectors:             # the system's own interface (DevKitMiL.fmu's variables)
  v_des: filter.v_des
  w_des: filter.w_des
  m: plant.m
  seed: plant.seed
  caster_angle: plant.caster_angle
  phi_hat_init: filter.phi_hat_init
  v_fil: filter.v_fil
  w_fil: filter.w_fil
  n_L: plant.n_L
  n_R: plant.n_R
  I_L: plant.I_L
  I_R: plant.I_R
  I_rep_L: plant.I_rep_L
  I_rep_R: plant.I_rep_R
  T_L: plant.T_L
  T_R: plant.T_R
  v_meas: plant.v_meas
  w_meas: plant.w_meas
  X: plant.X
  Y: plant.Y
  theta: plant.theta
  v: plant.v
  w: plant.w
  phi_LF: plant.phi_LF
  phi_RF: plant.phi_RF
  phi_LB: plant.phi_LB
  phi_RB: plant.phi_RB
  T_bore_sum: plant.T_bore_sum
