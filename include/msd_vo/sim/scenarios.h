#ifndef MSD_VO_SIM_SCENARIOS_H
#define MSD_VO_SIM_SCENARIOS_H

#include "msd_vo/dataset/synthetic_sequence.h"

#include <string>
#include <vector>

namespace msd_vo
{

/**
 * @brief A named way of moving the rig through the synthetic town (make_synthetic_sequence --scenario).
 *
 * A scenario makes the whole SyntheticTrajectory (streets, frame poses, continuous motion) from the
 * sequence options; the town, the cameras, the photometric effects and the IMU noise stay those of
 * the options. To add one: write its make function and add a row to the table in scenarios.cpp.
 */
struct SyntheticScenario
{
  std::string name;         ///< what --scenario takes, e.g. "fast_turns"
  std::string description;  ///< one line for --help
  SyntheticTrajectory (*make)(const SyntheticSequenceOptions& options);
};

/// @brief Every scenario, the default ("street", makeSyntheticTrajectory) first.
const std::vector<SyntheticScenario>& syntheticScenarios();

/// @brief The scenario called @p name, or nullptr.
const SyntheticScenario* findSyntheticScenario(const std::string& name);

/**
 * @brief The trajectory of scenario @p name.
 * @throws std::invalid_argument for an unknown name (the message lists the known ones) or invalid options
 */
SyntheticTrajectory makeScenarioTrajectory(const std::string& name, const SyntheticSequenceOptions& options);

}  // namespace msd_vo

#endif  // MSD_VO_SIM_SCENARIOS_H
