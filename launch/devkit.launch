<launch>
  <!-- The ActiveShuttle DevKit (paper §4.3, §5.1), with the vehicle simulated:

         manual_input_node -/velDes-> [PathFilter -/velDesFil->] engine_sim_node -/engine_data->

       roslaunch launch/devkit.launch                      drives S_FIELD once at 200 kg with the
                                                           filter, records a bag, then exits
       roslaunch launch/devkit.launch path_filter:=false   the same without the filter
       roslaunch launch/devkit.launch path_filter:=feedback   with the feedback filter
                                                           (estimator measured: it also
                                                           gets /measured_velocity)
       roslaunch launch/devkit.launch plant:=fmu           the same with the filter and the
                                                           vehicle as FMUs in one generic
                                                           fmi_adapter_node (the same topics)

       roslaunch's exit status is 0 however the run ended; for one that says
       whether the profile was played (1: a node died, 130: Ctrl-C):
       scripts/run_launch.py with done-by manual_input (launch/README.md) -->
  <arg name="path_filter" default="true" doc="insert the Path Filter between /velDes and the engine driver: true (the paper's filter), feedback (the feedback filter, fed /measured_velocity) or false"/>
  <arg name="plant" default="sim" doc="sim: engine_sim_node (and path_filter_node); fmu: PathFilter.fmu and DevKitPlant.fmu connected in one fmi_adapter_node (as_mil/config/devkit_system.yaml)"/>
  <arg name="mass" default="200" doc="vehicle mass, kg (150, 200, 250 or any the plant accepts: (0, 2000])"/>
  <arg name="input" default="profile" doc="manual-mode input: profile, joystick or keyboard"/>
  <arg name="profile" default="S_FIELD" doc="the profile played in input:=profile (S_FIELD, S_TURN, S_REV, S_BF)"/>
  <arg name="record" default="true" doc="record /velDes, /velDesFil, /engine_data, /measured_velocity and /sim_truth into bag_dir (true or false), the bag named by mass, filter (filter-on, filter-off, filter-feedback) and date"/>
  <arg name="bag_dir" default="$(dirname)/../bags/runs" doc="where the bags go, an absolute path (created when missing)"/>
  <arg name="sim_speed" default="fast" doc="realtime, or fast: simulated time in lockstep, as fast as the nodes go (or at real_time_factor), the same bag on any machine at any load"/>
  <arg name="real_time_factor" default="0" doc="with sim_speed:=fast, simulated s per wall s at most (0: as fast as the nodes go); it changes how long a run takes, never what it records"/>
  <arg name="clock_period" default="0.01" doc="with sim_speed:=fast, the tick of simulated time, s: the commands' and engine data's period"/>
  <arg name="patience" default="10" doc="with sim_speed:=fast, wall s the clock waits for a node's part of a tick before it names the node and ends the run (status 1)"/>
  <arg name="plant_step" default="" doc="plant:=fmu: the plant FMU's communication step, s, a multiple of 1 ms (empty: 1 ms, the filter's)"/>
  <arg name="filter_params" default="" doc="a rosparam YAML of Path Filter parameters loaded last, on top of path_filter's config/devkit.yaml (and config/feedback.yaml with path_filter:=feedback): a tuning, such as the study's best.yaml"/>
  <arg name="seed" default="1" doc="seed of the simulated floor's micro-slip"/>
  <arg name="plant_params" default="" doc="a rosparam YAML of scalar plant parameters by name (as_sim.params: sigma_rel, mu_bore, ...), for either plant"/>
  <arg name="compliance" default="0" doc="vehicle model: 0 rigid drive trains, 1 elastic (docs/compliance.md)"/>
  <arg name="load_transfer" default="0" doc="vehicle model: 0 static normal forces, 1 shifted by the body's acceleration"/>
  <arg name="device" default="/dev/input/js0" doc="joystick device for input:=joystick"/>

  <!-- Checked while the file loads, before a master or a node starts: a bad
       argument is one line naming it and the launch is refused (exit status 1).
       bag_dir is created here, so that rosbag cannot fail once the vehicle drives.
       setsid: a Ctrl-C while the file loads stops roslaunch, not the check in the
       middle of Python's start-up (which no handler can make quiet). -->
  <param name="devkit/run" command="setsid $(dirname)/../.venv/bin/python $(dirname)/devkit_check.py
      --path_filter='$(arg path_filter)' --record='$(arg record)' --mass='$(arg mass)'
      --input='$(arg input)' --profile='$(arg profile)' --sim_speed='$(arg sim_speed)'
      --plant='$(arg plant)' --bag_dir='$(arg bag_dir)' --compliance='$(arg compliance)'
      --load_transfer='$(arg load_transfer)' --plant_step='$(arg plant_step)'
      --plant_params='$(arg plant_params)' --patience='$(arg patience)'"/>

  <arg name="fast" value="$(eval sim_speed == 'fast')"/>
  <!-- path_filter as checked above: true / false (roslaunch may give them as
       booleans) or feedback; the bags say which: filter-on, -off, -feedback -->
  <arg name="filter_tag" value="$(eval {'true': 'on', 'false': 'off', 'feedback': 'feedback'}[str(path_filter).lower()])"/>
  <arg name="filter_on" value="$(eval filter_tag != 'off')"/>
  <arg name="fmu" value="$(eval plant == 'fmu')"/>
  <arg name="plant_tag" value="$(eval '_fmu' if plant == 'fmu' else '')"/>
  <param name="use_sim_time" value="$(arg fast)"/>
  <!-- sim_speed:=fast is lockstep (node_kit.lockstep_ros): the clock master (engine_sim,
       or devkit_fmus) lets time past a tick only once these nodes have done their part
       of it and every message of the chain is handled, the recorder's too -->
  <arg name="recording" value="$(eval str(record).lower() == 'true')"/>
  <param if="$(arg fast)" name="lockstep/participants" type="yaml"
         value="$(eval str(['manual_input'] + (['PathFilter'] if filter_on and not fmu else []) + (['record'] if recording else [])))"/>
  <param if="$(arg fast)" name="lockstep/patience" value="$(arg patience)" type="double"/>

  <!-- required: a node the run cannot do without ends the launch when it ends
       (manual_input: when its profile is done). The Path Filter is not: when it
       dies the engine driver's ~cmd_timeout stops the vehicle, as on the real
       DevKit, and the profile runs to its end; scripts/run_launch.py makes
       that run's exit status non-zero. -->
  <node name="manual_input" pkg="as_sim" type="manual_input_node" output="screen"
        required="$(eval input == 'profile')" launch-prefix="$(eval 'xterm -e' if input == 'keyboard' else '')">
    <param name="mode" value="$(arg input)"/>
    <param name="profile" value="$(arg profile)"/>
    <param name="device" value="$(arg device)"/>
  </node>

  <!-- The Path Filter is the paper's two-line change: one node added ... -->
  <node if="$(eval filter_on and not fmu)" name="PathFilter" pkg="path_filter" type="path_filter_node" output="screen">
    <rosparam command="load" file="$(find path_filter)/config/devkit.yaml"/>
    <!-- the feedback filter: estimator measured, on top of the same tuning;
         it subscribes measured_velocity, which engine_sim publishes -->
    <rosparam if="$(eval filter_tag == 'feedback')" command="load"
              file="$(find path_filter)/config/feedback.yaml"/>
    <!-- a tuning last: it is what the user asked for -->
    <rosparam if="$(eval filter_params != '')" command="load" file="$(arg filter_params)"/>
  </node>

  <!-- the vehicle, and in sim_speed:=fast the clock: without it the rest waits for /clock -->
  <node unless="$(arg fmu)" name="engine_sim" pkg="as_sim" type="engine_sim_node" output="screen" required="true">
    <!-- ... and one remap: the engine driver listens to the filtered command. -->
    <remap if="$(arg filter_on)" from="velDes" to="/velDesFil"/>
    <rosparam if="$(eval plant_params != '')" command="load" file="$(arg plant_params)"/>
    <param name="mass" value="$(arg mass)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="compliance" value="$(arg compliance)"/>
    <param name="load_transfer" value="$(arg load_transfer)"/>
    <param name="publish_clock" value="$(arg fast)"/>
    <param name="clock_period" value="$(arg clock_period)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
  </node>

  <!-- plant:=fmu: the filter and the vehicle as FMUs, connected by the system
       description (filter.v_fil -> plant.v_cmd ...) and stepped in lockstep at
       1 ms in one generic node; /velDes in, /velDesFil, /engine_data,
       /measured_velocity and /sim_truth out with the message types of the nodes
       above (as_mil/config/devkit_fmu_io.yaml, as_sim/config/devkit_fmu_*.yaml map
       their fields); in sim_speed:=fast the node is the clock master. -->
  <node if="$(arg fmu)" name="devkit_fmus" pkg="fmi_adapter" type="fmi_adapter_node" output="screen" required="true">
    <rosparam if="$(arg filter_on)" param="system" command="load" file="$(find as_mil)/config/devkit_system.yaml"/>
    <rosparam if="$(arg filter_on)" command="load" file="$(find as_mil)/config/devkit_fmu_io.yaml"/>
    <rosparam if="$(arg filter_on)" ns="system/components/filter/parameters" command="load" file="$(find path_filter)/config/devkit.yaml"/>
    <!-- the feedback filter: the system connects plant.v_meas, w_meas to the
         filter's inputs (every plant step, not at 100 Hz one sample late as
         over /measured_velocity); estimator measured is the FMU's Integer 1 -->
    <rosparam if="$(eval filter_tag == 'feedback')" ns="system/components/filter/parameters" command="load" file="$(find path_filter)/config/feedback.yaml"/>
    <rosparam if="$(eval filter_on and filter_params != '')" ns="system/components/filter/parameters" command="load" file="$(arg filter_params)"/>
    <param if="$(eval filter_tag == 'feedback')" name="system/components/filter/parameters/estimator" value="1" type="int"/>
    <rosparam unless="$(arg filter_on)" command="load" file="$(find as_sim)/config/devkit_fmu_io_no_filter.yaml"/>
    <rosparam command="load" file="$(find as_sim)/config/devkit_fmu_plant_outputs.yaml"/>
    <rosparam if="$(eval plant_params != '')" ns="system/components/plant/parameters" command="load" file="$(arg plant_params)"/>
    <param name="system/components/plant/parameters/m" value="$(arg mass)" type="double"/>
    <param name="system/components/plant/parameters/seed" value="$(arg seed)" type="int"/>
    <param name="system/components/plant/parameters/compliance" value="$(arg compliance)" type="int"/>
    <param name="system/components/plant/parameters/load_transfer" value="$(arg load_transfer)" type="int"/>
    <param if="$(eval plant_step != '')" name="system/components/plant/step_size" value="$(arg plant_step)" type="double"/>
    <param name="interpolate_input" value="false"/>
    <param name="update_period" value="$(arg clock_period)"/>
    <param name="clock_master" value="$(arg fast)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
  </node>

  <!-- a run without its bag is no run. 32 KB chunks (rosbag's default is
       768 KB): a recorder killed with -9 loses at most about half a second
       of simulated data instead of the whole run so far. In lockstep the
       recorder takes part in the ticks (node_kit's lockstep_record): time
       waits until the bag has each tick's messages. -->
  <arg name="bag_prefix" value="$(arg bag_dir)/devkit_$(arg mass)kg_filter-$(arg filter_tag)$(arg plant_tag)"/>
  <arg name="recorded" value="/velDes /velDesFil /engine_data /measured_velocity /sim_truth"/>
  <node if="$(eval recording and fast)" name="record" pkg="node_kit" type="lockstep_record" output="screen" required="true"
        args="--lz4 --chunksize=32 -o '$(arg bag_prefix)' $(arg recorded)"/>
  <node if="$(eval recording and not fast)" name="record" pkg="rosbag" type="record" output="screen" required="true"
        args="--lz4 --chunksize=32 -o '$(arg bag_prefix)' $(arg recorded)"/>
</launch>
