<launch>
  <!-- The ActiveShuttle DevKit (paper §4.3, §5.1), with the vehicle simulated:

         manual_input_node -/velDes-> [PathFilter -/velDesFil->] engine_sim_node -/engine_data->

       roslaunch launch/devkit.launch                      drives S_FIELD once at 200 kg with the
                                                           filter, records a bag, then exits
       roslaunch launch/devkit.launch path_filter:=false   the same without the filter
       roslaunch launch/devkit.launch path_filter:=feedback   with the feedback filter
                                                           (estimator measured: it also
                                                           gets /measured_velocity)

       roslaunch's exit status is 0 however the run ended; for one that says
       whether the profile was played (1: a node died, 130: Ctrl-C):
       scripts/run_launch.py with done-by manual_input (see the README) -->
  <arg name="path_filter" default="true" doc="insert the Path Filter between /velDes and the engine driver: true (the paper's filter), feedback (the feedback filter, fed /measured_velocity) or false"/>
  <arg name="mass" default="200" doc="vehicle mass, kg (150, 200, 250 or any the plant accepts)"/>
  <arg name="input" default="profile" doc="manual-mode input: profile, joystick or keyboard"/>
  <arg name="profile" default="S_FIELD" doc="the profile played in input:=profile (S_FIELD, S_TURN, S_REV, S_BF)"/>
  <arg name="record" default="true" doc="record /velDes, /velDesFil, /engine_data and the ground truth into bag_dir"/>
  <arg name="bag_dir" default="$(dirname)/../bags/runs" doc="where the bags go (created when missing)"/>
  <arg name="sim_speed" default="fast" doc="realtime, or fast: simulated time run faster than real time"/>
  <arg name="real_time_factor" default="3" doc="with sim_speed:=fast, how much faster than real time (0: as fast as possible; above about 3 the message latencies, ten times larger in simulated time, begin to show in the currents)"/>
  <arg name="filter_params" default="$(find path_filter)/config/devkit.yaml" doc="rosparam YAML of the Path Filter"/>
  <arg name="seed" default="1" doc="seed of the simulated floor's micro-slip"/>
  <arg name="compliance" default="0" doc="vehicle model: 0 rigid drive trains, 1 elastic (src/as_sim/doc/compliance.md)"/>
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
      --bag_dir='$(arg bag_dir)' --compliance='$(arg compliance)'
      --load_transfer='$(arg load_transfer)'"/>

  <arg name="fast" value="$(eval sim_speed == 'fast')"/>
  <!-- path_filter as checked above: true / false (roslaunch may give them as
       booleans) or feedback; the bags say which: filter-on, -off, -feedback -->
  <arg name="filter_tag" value="$(eval {'true': 'on', 'false': 'off', 'feedback': 'feedback'}[str(path_filter).lower()])"/>
  <arg name="filter_on" value="$(eval filter_tag != 'off')"/>
  <param name="use_sim_time" value="$(arg fast)"/>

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
  <node if="$(arg filter_on)" name="PathFilter" pkg="path_filter" type="path_filter_node" output="screen">
    <rosparam command="load" file="$(arg filter_params)"/>
    <!-- the feedback filter: estimator measured, on top of the same tuning;
         it subscribes measured_velocity, which engine_sim publishes -->
    <rosparam if="$(eval filter_tag == 'feedback')" command="load"
              file="$(find path_filter)/config/feedback.yaml"/>
  </node>

  <!-- the vehicle, and in sim_speed:=fast the clock: without it the rest waits for /clock -->
  <node name="engine_sim" pkg="as_sim" type="engine_sim_node" output="screen" required="true">
    <!-- ... and one remap: the engine driver listens to the filtered command. -->
    <remap if="$(arg filter_on)" from="velDes" to="/velDesFil"/>
    <param name="mass" value="$(arg mass)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="compliance" value="$(arg compliance)"/>
    <param name="load_transfer" value="$(arg load_transfer)"/>
    <param name="publish_clock" value="$(arg fast)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <!-- time starts once the recorder listens: the bag has the profile's start -->
    <param name="wait_for_recorder" value="$(arg record)"/>
  </node>

  <!-- a run without its bag is no run. 32 KB chunks (rosbag's default is
       768 KB): a recorder killed with -9 loses at most about half a second
       of simulated data instead of the whole run so far. -->
  <node if="$(arg record)" name="record" pkg="rosbag" type="record" output="screen" required="true"
        args="--lz4 --chunksize=32 -o $(arg bag_dir)/devkit_$(arg mass)kg_filter-$(arg filter_tag) /velDes /velDesFil /engine_data /measured_velocity /sim_truth"/>
</launch>
