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
 * A scenario makes the whole SyntheticTrajectory (streets, frame poses, continuous motion and,
 * for "traffic", the cars driving through the town, msd_vo/sim/traffic.h) from the sequence
 * options; it may also set the town around its streets (adjust, e.g. the highway's open
 * roadside), while the cameras, the photometric effects and the IMU noise stay those of the
 * options. To add one: write its make function and add a row to the table in scenarios.cpp.
 */
struct SyntheticScenario
{
  std::string name;         ///< what --scenario takes, e.g. "fast_turns"
  std::string description;  ///< one line for --help
  SyntheticTrajectory (*make)(const SyntheticSequenceOptions& options);
  /// Changes the scenario makes to the options before the trajectory and the town are made
  /// (nullptr: none); applyScenario calls it.
  void (*adjust)(SyntheticSequenceOptions& options) = nullptr;
};

/// @brief Every scenario, the default ("street", makeSyntheticTrajectory) first.
const std::vector<SyntheticScenario>& syntheticScenarios();

/// @brief The scenario called @p name, or nullptr.
const SyntheticScenario* findSyntheticScenario(const std::string& name);

/**
 * @brief The options of scenario @p name: @p options with the scenario's adjustments (the town of
 *        the highway, ...). Call it before makeScenarioTrajectory and writeSyntheticSequence.
 * @throws std::invalid_argument for an unknown name (the message lists the known ones)
 */
SyntheticSequenceOptions applyScenario(const std::string& name, SyntheticSequenceOptions options);

/**
 * @brief The trajectory of scenario @p name.
 * @throws std::invalid_argument for an unknown name (the message lists the known ones) or invalid options
 */
SyntheticTrajectory makeScenarioTrajectory(const std::string& name, const SyntheticSequenceOptions& options);

}  // namespace msd_vo

#endif  // MSD_VO_SIM_SCENARIOS_H
