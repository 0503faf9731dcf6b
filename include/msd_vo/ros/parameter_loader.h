#ifndef MSD_VO_ROS_PARAMETER_LOADER_H
#define MSD_VO_ROS_PARAMETER_LOADER_H

#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/ros/odometry_health.h"

#include <ros/node_handle.h>

#include <string>
#include <vector>

namespace msd_vo
{

/// @brief Parameters of the ROS wrapper only (private namespace, top level: ~odom_frame_id, ...).
struct RosWrapperParams
{
  std::string odom_frame_id = "odom";       ///< frame of the published pose (REP-105 odom)
  std::string base_frame_id = "base_link";  ///< the robot frame whose pose is published
  bool publish_tf = true;                   ///< broadcast odom -> base_link
  bool invert_tf = false;                   ///< broadcast base_link -> odom instead (base_link has another parent)
  bool approximate_sync = false;            ///< ApproximateTime instead of ExactTime synchronisation
  int queue_size = 5;                       ///< subscriber and synchroniser queue length [messages], 1..100
  int path_max_length = 2000;               ///< poses kept in ~path, the oldest dropped first (0 = all) [poses], 0..1e6
  double tf_timeout = 0.5;                  ///< wait for the base <- camera transform at the first frame [s], 0..60
  double mono16_max = 65535.0;              ///< mono16 value shown as white (4095 for 12-bit cameras), 1..65535
  /// The images were rectified from raw ones by image_proc / stereo_image_proc, and the camera_info
  /// that comes with them is the raw camera's (D and R of the raw image, P of the rectified one):
  /// a non-zero D is then expected and not warned about. stereo_odometry.launch sets it with rectify:=true.
  bool images_rectified_upstream = false;
  /// Wall time without a synchronised stereo set (while some inputs arrive) before the warning that
  /// names the topics that do arrive [s], (0, 3600]
  double sync_check_period = 15.0;
  DiagnosticsParams diagnostics;  ///< the report on /diagnostics (~diagnostics/...)

  /// @return empty when consistent, otherwise the parameter and what to change.
  std::string validate() const;
};

/// @brief What loadParameters() found.
struct ParameterReport
{
  std::vector<std::string> errors;    ///< wrong types, unreadable values, failed validation: do not start
  std::vector<std::string> warnings;  ///< unknown names under the pipeline sections (typos?)
};

/**
 * @brief The one place that reads the node's configuration from the parameter server.
 *
 * Pipeline parameters are read as "section/field" (e.g. ~detector/fast_threshold), the names
 * visitParameters() lists, so loading config/msd_vo.yaml with rosparam into the private namespace
 * configures the node; names not on the server keep the value already in @p core. Values of the
 * wrong type are errors (an int is accepted for a double, never a double for an int). Names under
 * the sections that visitParameters() does not know are warnings. After reading, both structs are
 * validated.
 * @param private_nh the node's private node handle
 * @param core in: defaults; out: the loaded pipeline parameters
 * @param wrapper in: defaults; out: the loaded wrapper parameters
 * @return the errors and warnings, each naming the parameter with its full name
 */
ParameterReport loadParameters(const ros::NodeHandle& private_nh, StereoOdometryParams& core,
                               RosWrapperParams& wrapper);

/// @brief One "name: value" line per wrapper parameter (for logging the effective configuration).
std::string formatParameters(const RosWrapperParams& params);

}  // namespace msd_vo

#endif  // MSD_VO_ROS_PARAMETER_LOADER_H
