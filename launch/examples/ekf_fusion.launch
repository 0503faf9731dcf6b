<!--
  Example (copy and adapt): msd_vo's odometry fused with wheel odometry and an IMU in
  robot_localization's EKF. The EKF owns odom -> base_link, so msd_vo publishes no tf.
  robot_localization is not a dependency of msd_vo: install it (Noetic:
  ros-noetic-robot-localization) before using this file.

    roslaunch msd_vo ekf_fusion.launch stereo:=/stereo wheel_odometry:=/wheel/odometry imu:=/imu/data

  Topics: msd_vo's twist (base_link, with covariance) goes in as velocities; its pose is left out,
  because it drifts and would fight the wheel odometry. Lost frames carry 1e3 variances, which the
  EKF weighs as no information.
-->
<launch>
  <arg name="stereo" default="stereo" doc="namespace of the rectified camera topics"/>
  <arg name="wheel_odometry" default="wheel/odometry" doc="nav_msgs/Odometry of the wheels ('' : none)"/>
  <arg name="imu" default="imu/data" doc="sensor_msgs/Imu ('' : none)"/>

  <include file="$(find msd_vo)/launch/stereo_odometry.launch">
    <arg name="stereo" value="$(arg stereo)"/>
    <arg name="publish_tf" value="false"/>
  </include>

  <node pkg="robot_localization" type="ekf_localization_node" name="ekf_odom" clear_params="true">
    <param name="frequency" value="30"/>
    <param name="two_d_mode" value="false"/>
    <param name="odom_frame" value="odom"/>
    <param name="base_link_frame" value="base_link"/>
    <param name="world_frame" value="odom"/>
    <param name="publish_tf" value="true"/>

    <!-- msd_vo: vx vy vz, vroll vpitch vyaw (the order is x y z, roll pitch yaw, vx vy vz,
         vroll vpitch vyaw, ax ay az) -->
    <param name="odom0" value="/stereo_odometry/odometry"/>
    <rosparam param="odom0_config">[false, false, false, false, false, false,
                                    true,  true,  true,  true,  true,  true,
                                    false, false, false]</rosparam>
    <param name="odom0_differential" value="false"/>
    <param name="odom0_queue_size" value="10"/>

    <param if="$(eval wheel_odometry != '')" name="odom1" value="$(arg wheel_odometry)"/>
    <rosparam if="$(eval wheel_odometry != '')" param="odom1_config">[false, false, false, false, false, false,
                                                                       true,  false, false, false, false, true,
                                                                       false, false, false]</rosparam>

    <param if="$(eval imu != '')" name="imu0" value="$(arg imu)"/>
    <rosparam if="$(eval imu != '')" param="imu0_config">[false, false, false, true,  true,  false,
                                                           false, false, false, true,  true,  true,
                                                           false, false, false]</rosparam>
    <param if="$(eval imu != '')" name="imu0_remove_gravitational_acceleration" value="true"/>
  </node>
</launch>
