<launch>
  <!-- Demo: the cloth pinned at two corners above a table (config/demo.yaml) through cloth.launch, plus rviz with
       config/cloth.rviz showing the stretch-coloured cloth, its pins and grasps and the table. -->
  <!-- YAML file with the node's private parameters, passed to cloth.launch. -->
  <arg name="config" default="$(find sbd_cloth)/config/demo.yaml"/>
  <!-- Where the cloth node's log goes: screen or log. -->
  <arg name="output" default="screen"/>
  <!-- false: no rviz (e.g. to look at the scene from another machine). -->
  <arg name="rviz" default="true"/>

  <include file="$(find sbd_cloth)/launch/cloth.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <node if="$(arg rviz)" name="rviz" pkg="rviz" type="rviz" args="-d $(find sbd_cloth)/config/cloth.rviz"/>
</launch>
