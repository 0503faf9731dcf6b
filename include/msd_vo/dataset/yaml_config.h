#ifndef MSD_VO_DATASET_YAML_CONFIG_H
#define MSD_VO_DATASET_YAML_CONFIG_H

#include "msd_vo/core/stereo_odometry.h"

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Reads pipeline parameters from a YAML file (the format of config/msd_vo.yaml).
 *
 * The file nests the parameters by section, e.g. `detector: {fast_threshold: 30}`; the same file
 * loads into a ROS node's private namespace with rosparam. Parameters the file does not mention
 * keep their value in @p params. A top-level `ros` section (ROS-only settings) is ignored here.
 * @throws std::runtime_error when the file cannot be read or parsed, names an unknown parameter,
 *         or a value has the wrong type; the message names the file and the parameter.
 */
void loadParametersFromYaml(const std::string& path, StereoOdometryParams& params);

/**
 * @brief Applies command-line overrides of the form "section/name=value", e.g.
 *        "matcher/ratio=0.8" or "descriptor/patch_sizes=[9,15,25]" (values in YAML syntax).
 * @throws std::runtime_error on an unknown name, a missing '=', or a value of the wrong type.
 */
void applyParameterOverrides(const std::vector<std::string>& overrides, StereoOdometryParams& params);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_YAML_CONFIG_H
