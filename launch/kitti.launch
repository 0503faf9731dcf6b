<!--
  Plays a stereo bag through msd_vo's stereo odometry and shows it in rviz.

  A bag made by kitti_to_bag (from a KITTI odometry folder or make_synthetic_sequence):
    rosrun msd_vo kitti_to_bag ~/kitti/odometry/00 00.bag
    roslaunch msd_vo kitti.launch bag:=$PWD/00.bag

  Another converter's topic names go in as arguments; rosbag play renames them to the
  /stereo/... topics the odometry listens to. kitti2bag (KITTI raw, synced + rectified:
  the image_raw topics hold rectified images despite the name; it also writes /tf with
  world -> base_link from the GPS/INS, which would give base_link a second parent, so play
  only the cameras and /tf_static):
    roslaunch msd_vo kitti.launch bag:=$PWD/kitti_2011_09_26_drive_0001_synced.bag
      left_image:=/kitti/camera_gray_left/image_raw left_info:=/kitti/camera_gray_left/camera_info
      right_image:=/kitti/camera_gray_right/image_raw right_info:=/kitti/camera_gray_right/camera_info
      topics:="/kitti/camera_gray_left/image_raw /kitti/camera_gray_left/camera_info
               /kitti/camera_gray_right/image_raw /kitti/camera_gray_right/camera_info /tf_static"

  A bag of raw images (kitti_to_bag of a make_synthetic_sequence raw folder: /stereo/.../image_raw
  with the raw camera_info) is rectified on the way by image_proc (stereo_odometry.launch rectify):
    roslaunch msd_vo kitti.launch bag:=$PWD/raw.bag rectify:=true

  rviz (config/rviz/kitti.rviz, fixed frame odom) shows the odometry path (red), the
  ground truth path of bags that have /ground_truth/path (green), the odometry arrows,
  the inlier points and the left image with the tracked features.
  Sim time: use_sim_time is set and rosbag play publishes /clock from the bag.
-->
<launch>
  <arg name="bag" doc="absolute path of the bag to play (rosbag play runs in ~/.ros)"/>
  <arg name="rate" default="1" doc="playback speed factor (rosbag play -r)"/>
  <arg name="start" default="0" doc="start this many seconds into the bag (rosbag play -s)"/>
  <arg name="delay" default="3" doc="wall seconds to wait before playing, so the odometry subscribes first"/>
  <arg name="loop" default="false" doc="play the bag in a loop (the odometry resets when time jumps back)"/>
  <arg name="topics" default="" doc="play only these topics (space-separated, names in the bag); empty: all"/>
  <arg name="play_args" default="" doc="more rosbag play options"/>
  <arg name="rviz" default="true" doc="open rviz with config/rviz/kitti.rviz"/>
  <arg name="config" default="$(find msd_vo)/config/msd_vo.yaml" doc="YAML file of pipeline parameters"/>
  <arg name="standalone" default="false" doc="run stereo_odometry_node instead of the nodelet"/>
  <arg name="base_frame_id" default="base_link" doc="the odometry's robot frame (parent of the camera in tf)"/>
  <arg name="rectify" default="false"
       doc="the bag's images are raw (image_raw + the raw camera_info): rectify them with image_proc first"/>
  <arg name="image" value="$(eval 'image_raw' if rectify else 'image_rect')"/>
  <arg name="use_imu" default="false" doc="gyro-aided motion prediction from the bag's IMU (kitti_to_bag of a folder with imu.txt)"/>
  <arg name="imu" default="/imu/data" doc="IMU topic in the bag"/>

  <!-- Topics in the bag; the defaults are kitti_to_bag's. -->
  <arg name="left_image" default="/stereo/left/$(arg image)" doc="left image topic in the bag (raw with rectify)"/>
  <arg name="right_image" default="/stereo/right/$(arg image)" doc="right image topic in the bag (raw with rectify)"/>
  <arg name="left_info" default="/stereo/left/camera_info" doc="left camera_info topic in the bag"/>
  <arg name="right_info" default="/stereo/right/camera_info" doc="right camera_info topic in the bag"/>

  <arg name="loop_option" value="$(eval '--loop' if loop else '')"/>
  <arg name="topics_option" value="$(eval '--topics ' + topics if topics.strip() else '')"/>

  <param name="use_sim_time" value="true"/>

  <!-- The sleep prefix delays the start of playback (rosbag play's own -d sleeps after every topic). -->
  <node pkg="rosbag" type="play" name="player" output="screen"
        launch-prefix="bash -c 'sleep $(arg delay); exec &quot;$0&quot; &quot;$@&quot;'"
        args="$(arg bag) --clock -r $(arg rate) -s $(arg start) $(arg loop_option) $(arg play_args) $(arg topics_option)">
    <remap from="$(arg left_image)" to="/stereo/left/$(arg image)"/>
    <remap from="$(arg right_image)" to="/stereo/right/$(arg image)"/>
    <remap from="$(arg left_info)" to="/stereo/left/camera_info"/>
    <remap from="$(arg right_info)" to="/stereo/right/camera_info"/>
  </node>

  <include file="$(find msd_vo)/launch/stereo_odometry.launch">
    <arg name="stereo" value="stereo"/>
    <arg name="image" value="image_rect"/>
    <arg name="rectify" value="$(arg rectify)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="standalone" value="$(arg standalone)"/>
    <arg name="base_frame_id" value="$(arg base_frame_id)"/>
    <arg name="use_imu" value="$(arg use_imu)"/>
    <arg name="imu" value="$(arg imu)"/>
    <arg name="rviz" value="false"/>
  </include>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find msd_vo)/config/rviz/kitti.rviz"/>
</launch>
