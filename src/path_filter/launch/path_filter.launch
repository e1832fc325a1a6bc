<launch>
  <!-- The Path Filter between a path tracker (/velDes) and an engine driver (/velDesFil). -->
  <arg name="params" default="$(find path_filter)/config/devkit.yaml" doc="rosparam YAML of the filter's parameters"/>
  <arg name="enabled" default="true" doc="false: pass /velDes through unchanged"/>
  <arg name="in" default="/velDes" doc="the command topic the filter subscribes"/>
  <arg name="out" default="/velDesFil" doc="the topic of the filtered command (the engine driver's input)"/>
  <node name="PathFilter" pkg="path_filter" type="path_filter_node" output="screen" required="true">
    <rosparam command="load" file="$(arg params)"/>
    <param name="enabled" value="$(arg enabled)"/>
    <remap from="velDes" to="$(arg in)"/>
    <remap from="velDesFil" to="$(arg out)"/>
  </node>
</launch>
