#ifndef MSD_VO_CORE_PARAMETERS_H
#define MSD_VO_CORE_PARAMETERS_H

#include "msd_vo/core/stereo_odometry.h"

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief Visits every pipeline parameter by name: the one list that the YAML loader, the ROS
 *        parameter loader and the configuration printout all walk.
 *
 * Names are "section/field" with the sections of StereoOdometryParams (detector, descriptor,
 * matcher, bucketing, refinement, estimator, odometry, window, imu), e.g. "detector/fast_threshold";
 * the YAML file and the ROS parameter namespace nest them the same way.
 */
class ParameterVisitor
{
public:
  virtual ~ParameterVisitor() = default;
  virtual void visit(const std::string& name, bool& value, const char* description) = 0;
  virtual void visit(const std::string& name, int& value, const char* description) = 0;
  virtual void visit(const std::string& name, unsigned int& value, const char* description) = 0;
  virtual void visit(const std::string& name, double& value, const char* description) = 0;
  virtual void visit(const std::string& name, std::vector<int>& value, const char* description) = 0;
  virtual void visit(const std::string& name, std::string& value, const char* description) = 0;
};

/// @brief Calls @p visitor once for every parameter of @p params, in a fixed order.
void visitParameters(StereoOdometryParams& params, ParameterVisitor& visitor);

/// @brief All parameter names, in visiting order.
std::vector<std::string> parameterNames();

/**
 * @brief The parameters as YAML in the layout of config/msd_vo.yaml (a section per stage).
 * @param with_descriptions precede each value with its description (with units) as a comment
 */
std::string formatParameters(const StereoOdometryParams& params, bool with_descriptions = false);

}  // namespace msd_vo

#endif  // MSD_VO_CORE_PARAMETERS_H
