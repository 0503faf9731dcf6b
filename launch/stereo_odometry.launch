<!--
  msd_vo stereo visual odometry on a rectified stereo pair.

    roslaunch msd_vo stereo_odometry.launch stereo:=/stereo image:=image_rect

  Subscribes $(arg stereo)/$(arg left)/$(arg image), $(arg stereo)/$(arg right)/$(arg image) and
  their camera_info; publishes /$(arg node_name)/odometry, pose, path, info, point_cloud,
  features_image and tf odom -> base_link. The YAML file fills the node's private namespace
  (~detector/fast_threshold, ...); the frame and tf arguments below override it. With
  use_imu:=true the odometry also subscribes ~imu (remapped to $(arg imu)) for the gyro-aided
  motion prediction.

  Raw cameras (a driver's image_raw + camera_info with the calibration D, K, R, P):

    roslaunch msd_vo stereo_odometry.launch stereo:=/stereo rectify:=true

  loads one image_proc/rectify nodelet per camera into the odometry's nodelet manager:
  $(arg stereo)/$(arg left)/$(arg raw_image) + camera_info -> $(arg stereo)/$(arg left)/$(arg image)
  (the same for right), passed to the odometry without a copy. The odometry reads the
  calibration from the camera_info's P (that of the rectified image) and is told
  (~images_rectified_upstream) that the D it sees belongs to the raw image. With
  standalone:=true the node cannot share a manager: the rectifiers then run in
  stereo_odometry_manager (or the one given by manager) and the rectified images reach the
  node over a ROS connection (serialised, one copy each).
-->
<launch>
  <arg name="stereo" default="stereo" doc="namespace of the cameras (stereo/left/..., stereo/right/...)"/>
  <arg name="left" default="left" doc="namespace of the left camera below stereo"/>
  <arg name="right" default="right" doc="namespace of the right camera below stereo"/>
  <arg name="image" default="image_rect" doc="rectified image topic below each camera namespace (the odometry's input)"/>
  <arg name="rectify" default="false"
       doc="rectify raw images with image_proc/rectify nodelets in the odometry's manager (raw_image + camera_info -> image)"/>
  <arg name="raw_image" default="image_raw" doc="with rectify: the driver's raw image topic below each camera namespace"/>
  <arg name="rectify_interpolation" default="2"
       doc="with rectify: image_proc's interpolation (0 nearest, 1 linear, 2 cubic, 4 Lanczos); cubic: see the README"/>
  <arg name="manager" default=""
       doc="nodelet manager to join (odometry and rectifiers); empty: start stereo_odometry_manager when one is needed"/>
  <arg name="node_name" default="stereo_odometry" doc="name of the nodelet or node (and of its outputs' namespace)"/>
  <arg name="odom_frame_id" default="odom" doc="frame of the published pose"/>
  <arg name="base_frame_id" default="base_link" doc="robot frame whose pose in odom is published"/>
  <arg name="publish_tf" default="true" doc="broadcast odom -> base_link"/>
  <arg name="invert_tf" default="false" doc="broadcast base_link -> odom instead"/>
  <arg name="approximate_sync" default="false" doc="ApproximateTime instead of ExactTime synchronisation"/>
  <arg name="config" default="$(find msd_vo)/config/msd_vo.yaml" doc="YAML file of pipeline parameters"/>
  <arg name="rviz" default="false" doc="open rviz with config/rviz/stereo_odometry.rviz"/>
  <arg name="standalone" default="false"
       doc="run stereo_odometry_node instead of the nodelet (with rectify the rectifiers still need a manager)"/>
  <arg name="output" default="screen" doc="log output of the odometry: screen or log"/>
  <!-- use_imu:=true adds the gyro ($(arg imu), sensor_msgs/Imu) to the motion prediction. -->
  <arg name="use_imu" default="false"
       doc="gyro-aided motion prediction: sets imu/enabled and subscribes ~imu (sensor_msgs/Imu); the IMU's mounting comes from tf"/>
  <arg name="imu" default="/imu/data" doc="the IMU topic (remapped to the odometry's ~imu)"/>

  <!-- A manager is needed by the odometry nodelet and by the rectifiers, also beside the node. -->
  <arg name="needs_manager" value="$(eval not standalone or rectify)"/>
  <arg name="own_manager" value="$(eval manager == '' and needs_manager)"/>
  <arg name="manager_name" value="$(eval 'stereo_odometry_manager' if manager == '' else manager)"/>
  <arg name="left_ns" value="$(arg stereo)/$(arg left)"/>
  <arg name="right_ns" value="$(arg stereo)/$(arg right)"/>

  <!-- The private namespace of the nodelet or node, whichever runs. -->
  <group ns="$(arg node_name)">
    <rosparam command="load" file="$(arg config)"/>
    <param name="odom_frame_id" value="$(arg odom_frame_id)"/>
    <param name="base_frame_id" value="$(arg base_frame_id)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="invert_tf" value="$(arg invert_tf)"/>
    <param name="approximate_sync" value="$(arg approximate_sync)"/>
    <param name="images_rectified_upstream" value="$(arg rectify)"/>
    <param name="imu/enabled" value="$(arg use_imu)"/>
  </group>

  <node if="$(arg own_manager)" pkg="nodelet" type="nodelet" name="stereo_odometry_manager" args="manager"
        output="$(arg output)"/>

  <!-- image_proc/rectify subscribes image_mono and the camera_info beside it, publishes image_rect. -->
  <group if="$(arg rectify)">
    <node pkg="nodelet" type="nodelet" name="$(arg node_name)_rectify_left"
          args="load image_proc/rectify $(arg manager_name)" output="$(arg output)">
      <remap from="image_mono" to="$(arg left_ns)/$(arg raw_image)"/>
      <remap from="image_rect" to="$(arg left_ns)/$(arg image)"/>
      <param name="interpolation" value="$(arg rectify_interpolation)"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="$(arg node_name)_rectify_right"
          args="load image_proc/rectify $(arg manager_name)" output="$(arg output)">
      <remap from="image_mono" to="$(arg right_ns)/$(arg raw_image)"/>
      <remap from="image_rect" to="$(arg right_ns)/$(arg image)"/>
      <param name="interpolation" value="$(arg rectify_interpolation)"/>
    </node>
  </group>

  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg node_name)"
        args="load msd_vo/StereoOdometryNodelet $(arg manager_name)" output="$(arg output)">
    <remap from="left/image_rect" to="$(arg left_ns)/$(arg image)"/>
    <remap from="right/image_rect" to="$(arg right_ns)/$(arg image)"/>
    <remap from="left/camera_info" to="$(arg left_ns)/camera_info"/>
    <remap from="right/camera_info" to="$(arg right_ns)/camera_info"/>
    <remap from="$(arg node_name)/imu" to="$(arg imu)"/>
  </node>

  <node if="$(arg standalone)" pkg="msd_vo" type="stereo_odometry_node" name="$(arg node_name)"
        output="$(arg output)">
    <remap from="left/image_rect" to="$(arg left_ns)/$(arg image)"/>
    <remap from="right/image_rect" to="$(arg right_ns)/$(arg image)"/>
    <remap from="left/camera_info" to="$(arg left_ns)/camera_info"/>
    <remap from="right/camera_info" to="$(arg right_ns)/camera_info"/>
    <remap from="$(arg node_name)/imu" to="$(arg imu)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="$(anon rviz)"
        args="-d $(find msd_vo)/config/rviz/stereo_odometry.rviz"/>
</launch>
