<launch>
  <!-- The paper's online experiment: kinoplan's simulator and the Navigator node.
       roslaunch kinoplan_ros sim.launch [seed:=N] [sim_time:=true] [rviz:=true]
       RViz: fixed frame "field"; its "2D Nav Goal" tool sends a new goal. -->
  <arg name="seed" default="0"/>
  <arg name="sim_time" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="record" default=""/>
  <param name="use_sim_time" value="$(arg sim_time)"/>

  <node pkg="kinoplan_ros" type="kinoplan_sim" name="kinoplan_sim" args="--seed $(arg seed)" output="screen">
    <param name="sim_time" value="$(arg sim_time)"/>
    <remap from="goal" to="/move_base_simple/goal"/>
  </node>

  <node pkg="kinoplan_ros" type="kinoplan_node" name="kinoplan" output="screen"
        args="$(eval '--record ' + arg('record') if arg('record') else '')">
    <param name="field_frame" value="field"/>
    <param name="odom_timeout" value="0.0667"/>
    <param name="obstacle_timeout" value="0.5"/>
    <remap from="goal" to="/move_base_simple/goal"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-f field"/>
</launch>
