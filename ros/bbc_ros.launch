<!-- bbc_ros beside a host SLAM (docs/ros.md). The host publishes keyframe/image,
     keyframe/pose and keyframe/points (remap them to its own names) and camera_info, or the
     camera is given here. The model defaults to the released one installed beside this file. -->
<launch>
  <arg name="model" default="$(dirname)/../models/bbcnet_randomized.onnx"/>
  <arg name="global_ba" default="true"/>
  <arg name="image" default="keyframe/image"/>
  <arg name="pose" default="keyframe/pose"/>
  <arg name="points" default="keyframe/points"/>
  <arg name="camera_info" default="camera_info"/>
  <node pkg="bbcnet" type="bbc_ros" name="bbc_ros" output="screen">
    <param name="model" value="$(arg model)"/>
    <param name="global_ba" value="$(arg global_ba)"/>
    <remap from="keyframe/image" to="$(arg image)"/>
    <remap from="keyframe/pose" to="$(arg pose)"/>
    <remap from="keyframe/points" to="$(arg points)"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
  </node>
</launch>
