<launch>
  <!-- Any FMU as a ROS node, or a system of FMUs. Examples:
       roslaunch fmi_adapter fmi_adapter_node.launch fmu_path:=/path/to/Model.fmu
       roslaunch fmi_adapter fmi_adapter_node.launch system:=/path/to/System.ssd io_file:=/path/to/io.yaml -->
  <arg name="fmu_path" default="" doc="the FMU file to run (this or system)"/>
  <arg name="system" default="" doc="a system of FMUs: an .ssd, .ssp or .yaml file (this or fmu_path)"/>
  <arg name="io_file" default="" doc="with system: a rosparam YAML of inputs and outputs (message mappings)"/>
  <arg name="node_name" default="fmi_adapter_node" doc="the node's name, and so its topics' namespace"/>
  <arg name="step_size" default="0.0" doc="communication step in s; 0 = the FMU's default experiment step"/>
  <arg name="update_period" default="0.01" doc="period of the timer that steps the FMU, s"/>
  <arg name="interpolate_input" default="true" doc="linear interpolation between input samples (false: hold)"/>
  <arg name="params_file" default="" doc="a rosparam YAML of FMU parameter values, loaded into the node's namespace"/>
  <arg name="clock_master" default="false" doc="publish /clock and own ROS time"/>
  <arg name="real_time_factor" default="0.0" doc="with clock_master: simulated s per wall s; 0 = as fast as possible"/>
  <arg name="interface" default="" doc="CoSimulation or ModelExchange; empty = co-simulation where offered"/>
  <arg name="honour_stop_time" default="false" doc="end the node at the FMU's stop time"/>

  <node name="$(arg node_name)" pkg="fmi_adapter" type="fmi_adapter_node" output="screen" required="true">
    <param if="$(eval fmu_path != '' or system == '')" name="fmu_path" value="$(arg fmu_path)"/>
    <param if="$(eval system != '')" name="system" value="$(arg system)"/>
    <rosparam if="$(eval io_file != '')" command="load" file="$(arg io_file)"/>
    <param name="step_size" value="$(arg step_size)"/>
    <param name="update_period" value="$(arg update_period)"/>
    <param name="interpolate_input" value="$(arg interpolate_input)"/>
    <param name="clock_master" value="$(arg clock_master)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="interface" type="str" value="$(arg interface)"/>
    <param name="honour_stop_time" value="$(arg honour_stop_time)"/>
    <rosparam if="$(eval arg('params_file') != '')" command="load" file="$(arg params_file)"/>
  </node>
</launch>
