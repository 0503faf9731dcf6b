<!--
  msd_vo stereo visual odometry on a rectified stereo pair.

    roslaunch msd_vo stereo_odometry.launch stereo:=/stereo image:=image_rect

  Subscribes $(arg stereo)/left/$(arg image), $(arg stereo)/right/$(arg image) and their
  camera_info; publishes /$(arg node_name)/odometry, pose, path, info, point_cloud,
  features_image and tf odom -> base_link. The YAML file fills the node's private namespace
  (~detector/fast_threshold, ...); the frame and tf arguments below override it.
-->
<launch>
  <arg name="stereo" default="stereo" doc="namespace of the camera topics (left/..., right/...)"/>
  <arg name="image" default="image_rect" doc="image topic name below left/ and right/ (rectified images)"/>
  <arg name="manager" default="" doc="nodelet manager to join; empty: start stereo_odometry_manager"/>
  <arg name="node_name" default="stereo_odometry" doc="name of the nodelet or node (and of its outputs' namespace)"/>
  <arg name="odom_frame_id" default="odom" doc="frame of the published pose"/>
  <arg name="base_frame_id" default="base_link" doc="robot frame whose pose in odom is published"/>
  <arg name="publish_tf" default="true" doc="broadcast odom -> base_link"/>
  <arg name="invert_tf" default="false" doc="broadcast base_link -> odom instead"/>
  <arg name="approximate_sync" default="false" doc="ApproximateTime instead of ExactTime synchronisation"/>
  <arg name="config" default="$(find msd_vo)/config/msd_vo.yaml" doc="YAML file of pipeline parameters"/>
  <arg name="rviz" default="false" doc="open rviz with config/rviz/stereo_odometry.rviz"/>
  <arg name="standalone" default="false" doc="run stereo_odometry_node instead of the nodelet"/>
  <arg name="output" default="screen" doc="log output of the odometry: screen or log"/>
  <!-- use_imu:=true adds the gyro ($(arg imu), sensor_msgs/Imu) to the motion prediction. -->
  <arg name="use_imu" default="false"
       doc="gyro-aided motion prediction: sets imu/enabled and subscribes ~imu (sensor_msgs/Imu); the IMU's mounting comes from tf"/>
  <arg name="imu" default="/imu/data" doc="the IMU topic (remapped to the odometry's ~imu)"/>

  <arg name="own_manager" value="$(eval manager == '' and not standalone)"/>
  <arg name="manager_name" value="$(eval 'stereo_odometry_manager' if manager == '' else manager)"/>

  <remap from="left/image_rect" to="$(arg stereo)/left/$(arg image)"/>
  <remap from="right/image_rect" to="$(arg stereo)/right/$(arg image)"/>
  <remap from="left/camera_info" to="$(arg stereo)/left/camera_info"/>
  <remap from="right/camera_info" to="$(arg stereo)/right/camera_info"/>
  <remap from="$(arg node_name)/imu" to="$(arg imu)"/>

  <!-- The private namespace of the nodelet or node, whichever runs. -->
  <group ns="$(arg node_name)">
    <rosparam command="load" file="$(arg config)"/>
    <param name="odom_frame_id" value="$(arg odom_frame_id)"/>
    <param name="base_frame_id" value="$(arg base_frame_id)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="invert_tf" value="$(arg invert_tf)"/>
    <param name="approximate_sync" value="$(arg approximate_sync)"/>
    <param name="imu/enabled" value="$(arg use_imu)"/>
  </group>

  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="stereo_odometry_manager" args="manager"
        output="$(arg output)"/>

  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg node_name)"
        args="load msd_vo/StereoOdometryNodelet $(arg manager_name)" output="$(arg output)"/>

  <node if="$(arg standalone)" pkg="msd_vo" type="stereo_odometry_node" name="$(arg node_name)"
        output="$(arg output)"/>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="$(anon rviz)"
        args="-d $(find msd_vo)/config/rviz/stereo_odometry.rviz"/>
</launch>
