<library path="lib/libmsd_vo_nodelet">
  <class name="msd_vo/StereoOdometryNodelet" type="msd_vo::StereoOdometryNodelet" base_class_type="nodelet::Nodelet">
    <description>
      Stereo visual odometry (FAST + MSD descriptors, circular matching, RANSAC + Gauss-Newton) on a
      rectified stereo pair: publishes nav_msgs/Odometry, pose, path, status and tf odom -> base_link.
    </description>
  </class>
</library>
