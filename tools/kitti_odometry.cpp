// kitti_odometry: runs the stereo odometry over a KITTI-layout folder (real or synthetic) and
// writes the trajectory in KITTI pose format, a per-frame CSV and a timing summary.

#include "command_line.h"
#include "interruption.h"
#include "msd_vo/core/parameters.h"
#include "msd_vo/core/stereo_odometry.h"
#include "msd_vo/dataset/atomic_file.h"
#include "msd_vo/dataset/imu_data.h"
#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/pose_file.h"
#include "msd_vo/dataset/yaml_config.h"
#include "msd_vo/eval/kitti_metric.h"
#include "msd_vo/eval/motion_nees.h"
#include "msd_vo/eval/trajectory_error.h"

#include <boost/program_options.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <numeric>
#include <optional>
#include <unistd.h>

namespace po = boost::program_options;

namespace
{

/// Thrown by the frame loop when a signal came; main() exits with 128 + the signal number.
struct Interrupted
{
  std::size_t frame;
};

struct StageSeries
{
  const char* name;
  std::vector<double> values;
};

double median(std::vector<double> values)
{
  if (values.empty())
    return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

double mean(const std::vector<double>& values)
{
  return values.empty() ? 0.0 : std::accumulate(values.begin(), values.end(), 0.0) / values.size();
}

void writeStatsHeader(std::ostream& csv)
{
  csv << "frame,stamp,status,reference_changed,corners_left,corners_right,stereo_matches,temporal_matches,"
         "circular_matches,bucketed_matches,inliers,detect_ms,describe_ms,match_ms,estimate_ms,total_ms,"
         "read_ms,disparity_offset_px,right_scale_px,window_ms,window_status,window_keyframes,window_points,window_iterations,"
         "window_rejected_tracks,window_rejected_observations,track_age_mean,track_age_median,rejoined_tracks,prediction,prediction_reason,gyro_bias_x,"
         "gyro_bias_y,gyro_bias_z,exposure_change,point_share,reason,window_reason\n";
}

/// @p text as one CSV field: no commas, quotes or line breaks (reasons are prose).
std::string csvField(std::string text)
{
  std::replace(text.begin(), text.end(), ',', ';');
  std::replace(text.begin(), text.end(), '\n', ' ');
  std::replace(text.begin(), text.end(), '"', '\'');
  return text;
}

/// Where the gyro samples come from: --imu PATH, or with imu/enabled SEQ/imu.txt, else SEQ/oxts/.
std::string findImuInput(const std::string& given, const std::string& sequence_dir)
{
  if (!given.empty())
    return given;
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path root(sequence_dir);
  if (fs::is_regular_file(root / "imu.txt", error))
    return (root / "imu.txt").string();
  if (fs::is_directory(root / "oxts", error))
    return (root / "oxts").string();
  return "";
}

void writeStatsRow(std::ostream& csv, std::size_t frame, const msd_vo::FrameResult& r, double read_ms)
{
  const msd_vo::StageCounts& c = r.counts;
  const msd_vo::StageTimes& t = r.times;
  csv << frame << ',' << std::setprecision(17) << r.stamp << std::setprecision(6) << ',' << toString(r.status) << ','
      << (r.reference_changed ? 1 : 0) << ',' << c.corners_left << ',' << c.corners_right << ',' << c.stereo_matches
      << ',' << c.temporal_matches << ',' << c.circular_matches << ',' << c.bucketed_matches << ',' << c.inliers
      << ',' << std::fixed << std::setprecision(3) << t.detect_ms << ',' << t.describe_ms << ',' << t.match_ms
      << ',' << t.estimate_ms << ',' << t.total_ms << ',' << read_ms << ',' << r.disparity_offset_px << ','
      << r.right_scale_px << ',' << t.window_ms << std::defaultfloat << ',' << toString(r.window_status) << ',' << r.window_keyframes << ','
      << r.window_points << ',' << r.window_iterations << ',' << r.window_rejected_tracks << ',' << r.window_rejected_observations << ','
      << std::setprecision(4) << r.track_age_mean << ','
      << r.track_age_median << ',' << r.rejoined_tracks << ',' << toString(r.prediction) << ',' << csvField(r.prediction_reason) << ','
      << std::setprecision(6) << r.gyro_bias.x() << ',' << r.gyro_bias.y() << ',' << r.gyro_bias.z() << ','
      << std::setprecision(4) << r.exposure_change << ',' << r.point_share << ',' << csvField(r.reason) << ','
      << csvField(r.window_reason) << '\n';
}

/// The poses of the frames used (indices into the sequence).
std::vector<Eigen::Isometry3d> framesOf(const std::vector<Eigen::Isometry3d>& poses, const std::vector<std::size_t>& used)
{
  std::vector<Eigen::Isometry3d> selected;
  selected.reserve(used.size());
  for (std::size_t i : used)
    selected.push_back(poses[i]);
  return selected;
}

// The direction of travel against poses.txt: a constant offset is a camera-to-ground-truth angle
// (evaluate_odometry prints the same with its explanation).
void printTravelDirection(const msd_vo::TravelDirectionOffset& direction)
{
  if (direction.pairs < 2)
    return;
  using msd_vo::standardError;
  std::cout << std::defaultfloat << "direction of travel, poses.txt minus estimate (" << direction.pairs
            << " frame pairs " << direction.pair_distance << " m apart; + is right, down): " << std::fixed
            << std::setprecision(3) << "lateral " << direction.lateral.mean << " +- "
            << standardError(direction.lateral) << " deg, vertical " << direction.vertical.mean << " +- "
            << standardError(direction.vertical) << " deg\n"
            << std::defaultfloat;
}

/// How far the motion prediction (the centre of the search window, the start of the estimate) was
/// from the true motion, per source.
void printPredictionCheck(const std::vector<Eigen::Isometry3d>& truth, const std::vector<Eigen::Isometry3d>& predicted,
                          const std::vector<msd_vo::PredictionSource>& sources)
{
  std::map<std::string, std::vector<double>> rotation;  // [deg]
  std::map<std::string, std::vector<double>> translation;  // [m]
  for (std::size_t i = 2; i < predicted.size() && i < truth.size(); ++i)  // from 2: frame 1 knows no velocity
  {
    if (sources[i] == msd_vo::PredictionSource::None)
      continue;
    const Eigen::Isometry3d error = predicted[i].inverse() * (truth[i - 1].inverse() * truth[i]);
    rotation[toString(sources[i])].push_back(Eigen::AngleAxisd(error.linear()).angle() * 180.0 / M_PI);
    translation[toString(sources[i])].push_back(error.translation().norm());
  }
  if (rotation.empty())
    return;
  std::cout << std::setprecision(3) << "motion prediction vs ground truth (RMS over the frames of each source):";
  for (const auto& entry : rotation)
  {
    const auto rms = [](const std::vector<double>& v) {
      double sum = 0.0;
      for (double x : v)
        sum += x * x;
      return std::sqrt(sum / v.size());
    };
    std::cout << (entry.first == rotation.begin()->first ? " " : "; ") << entry.first << " " << rms(entry.second)
              << " deg, " << rms(translation[entry.first]) * 1000.0 << " mm (" << entry.second.size() << " frames)";
  }
  std::cout << "\n";
}

/// The covariance check: NEES of the frame-to-frame motions against the ground truth, also
/// against the ground truth moved to the image times when it was time-quantised, and on the two
/// halves of the sequence. @p truth: poses.txt at the frames used (@p used, indices into @p sequence).
void printCovarianceCheck(const msd_vo::KittiSequence& sequence, const std::vector<Eigen::Isometry3d>& truth,
                          const std::vector<std::size_t>& used,
                          const std::vector<Eigen::Isometry3d>& motions,
                          const std::vector<msd_vo::Covariance6d>& covariances, const std::vector<bool>& tracked)
{
  auto line = [](const char* label, const msd_vo::MotionNees& nees) {
    if (nees.frames == 0)
    {
      std::cout << "  " << label << ": n/a (no tracked frame to compare)\n";
      return;
    }
    std::cout << "  " << label << ": NEES mean " << nees.mean << " (median " << nees.median << ", translation "
              << nees.mean_translation << ", rotation " << nees.mean_rotation << ") over " << nees.frames
              << " frames; RMS error " << nees.rms_translation_error * 1000.0 << " mm, "
              << nees.rms_rotation_error * 180.0 / M_PI << " deg\n";
  };
  std::cout << std::setprecision(3)
            << "covariance check (frame-to-frame motion error vs ground truth, NEES with 6 dof, ideal 6):\n";
  line("against poses.txt", msd_vo::computeMotionNees(truth, motions, covariances, tracked));
  // Re-timed over every frame of the sequence (the quantisation is found from all of them), then
  // taken at the frames used.
  msd_vo::RetimedGroundTruth retimed =
      msd_vo::retimeQuantisedGroundTruth(sequence.groundTruth(), sequence.timestamps(), 0.01);
  retimed.poses = framesOf(retimed.poses, used);
  if (retimed.applied)
  {
    std::cout << "  the ground truth is time-quantised (samples of a 100 Hz clock, phase " << retimed.phase * 1000.0
              << " ms): moved to the image times, its speed is " << retimed.roughness_before / retimed.roughness_after
              << " times smoother\n";
    line("against the re-timed ground truth", msd_vo::computeMotionNees(retimed.poses, motions, covariances, tracked));
  }
  // The halves, against the better of the two, for fitting a calibration on one and checking it on the other.
  const std::vector<Eigen::Isometry3d>& better = retimed.applied ? retimed.poses : truth;
  const std::size_t half = tracked.size() / 2;
  std::vector<bool> first(tracked.size(), false);
  std::vector<bool> second(tracked.size(), false);
  for (std::size_t i = 0; i < tracked.size(); ++i)
    (i < half ? first : second)[i] = tracked[i];
  line("  first half", msd_vo::computeMotionNees(better, motions, covariances, first));
  line("  second half", msd_vo::computeMotionNees(better, motions, covariances, second));
}

}  // namespace

/// The program; main() runs it through runInterruptible() (signal handlers first).
static int run(int argc, char** argv)
{
  std::string sequence_dir;
  std::string output;
  std::string config;
  std::string stats;
  std::vector<std::string> overrides;
  msd_vo::tools::Unsigned<std::size_t> max_frames = 0;
  msd_vo::tools::Unsigned<std::size_t> frame_step = 1;
  std::string imu_input;
  po::options_description options(
      "Usage: kitti_odometry SEQUENCE_DIR --output POSES [options]\n\n"
      "Runs msd_vo stereo odometry over a KITTI odometry folder (image_0/, image_1/, calib.txt,\n"
      "times.txt, optional poses.txt) and writes the left camera poses in KITTI format.\n"
      "When the folder has poses.txt, prints the KITTI metric of the result.\n\nOptions");
  options.add_options()("help,h", "print this help and exit")(
      "output,o", po::value<std::string>(&output), "pose file to write (KITTI format, one 3x4 matrix a line)")(
      "config,c", po::value<std::string>(&config),
      "parameter file (YAML, see config/msd_vo.yaml); default: the built-in defaults")(
      "set,s", po::value<std::vector<std::string>>(&overrides)->composing(),
      "override one parameter, e.g. --set matcher/ratio=0.8 (repeatable)")(
      "stats", po::value<std::string>(&stats), "write per-frame counts and stage timings to this CSV file")(
      "frames", po::value<msd_vo::tools::Unsigned<std::size_t>>(&max_frames), "process only the first N frames (0: all)")(
      "frame-step", po::value<msd_vo::tools::Unsigned<std::size_t>>(&frame_step),
      "use every N-th frame only (frames 0, N, 2N, ...; default 1): a lower frame rate, or the same "
      "drive N times faster. The pose file, --stats and --frames then count the frames used; the "
      "ground truth is compared at the same frames")(
      "imu", po::value<std::string>(&imu_input),
      "gyro samples for the motion prediction: an imu.txt (make_synthetic_sequence --help has the format) or a "
      "KITTI raw oxts/ folder; sets imu/enabled=true (before --set). Without it, imu/enabled=true takes "
      "SEQUENCE_DIR/imu.txt, else SEQUENCE_DIR/oxts/. The IMU's rotation: Tr_imu_to_cam0 in calib.txt")(
      "print-config", "print the effective parameters as YAML (the format of --config) and exit")("quiet,q", "no progress on stderr");
  po::options_description hidden;
  hidden.add_options()("sequence", po::value<std::string>(&sequence_dir));
  po::options_description all;
  all.add(options).add(hidden);
  po::positional_options_description positional;
  positional.add("sequence", 1);

  po::variables_map vm;
  try
  {
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), vm);
    po::notify(vm);
  }
  catch (const po::error& e)
  {
    std::cerr << "error: " << e.what() << "\n(see kitti_odometry --help)\n";
    return 2;
  }
  if (vm.count("help"))
  {
    std::cout << options << "\nExample:\n  rosrun msd_vo kitti_odometry ~/kitti/00 --output 00.txt --stats 00.csv\n"
              << "\nExit status: 0 done, 1 unreadable input or unwritable output, 2 bad arguments or parameters,\n"
                 "130 / 143 interrupted by SIGINT / SIGTERM while processing (then nothing is written).\n";
    return 0;
  }

  msd_vo::StereoOdometryParams params;
  try
  {
    if (!config.empty())
      msd_vo::loadParametersFromYaml(config, params);
    if (!imu_input.empty())
      params.imu.enabled = true;
    msd_vo::applyParameterOverrides(overrides, params);
  }
  catch (const std::exception& e)
  {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const std::string bad_params = params.validate();
  if (!bad_params.empty())
  {
    std::cerr << "error: invalid parameters: " << bad_params << "\n";
    return 2;
  }
  if (vm.count("print-config"))
  {
    std::cout << msd_vo::formatParameters(params, true);
    return 0;
  }
  if (sequence_dir.empty() || output.empty())
  {
    std::cerr << "error: " << (sequence_dir.empty() ? "SEQUENCE_DIR" : "--output POSES")
              << " is required\n(see kitti_odometry --help)\n";
    return 2;
  }
  if (frame_step.value == 0)
  {
    std::cerr << "error: --frame-step must be 1 or more (1: every frame)\n(see kitti_odometry --help)\n";
    return 2;
  }
  const bool progress = !vm.count("quiet");
  const bool interactive = progress && isatty(STDERR_FILENO);
  if (params.imu.enabled)
  {
    imu_input = findImuInput(imu_input, sequence_dir);
    if (imu_input.empty())
    {
      std::cerr << "error: imu/enabled is true but " << sequence_dir
                << " has neither imu.txt nor oxts/: give the samples with --imu FILE\n(see kitti_odometry --help)\n";
      return 2;
    }
  }

  try
  {
    const msd_vo::KittiSequence sequence(sequence_dir);
    // The outputs are checked before the run: a long sequence is not processed for nothing, and
    // no input (the ground truth in poses.txt, say) is overwritten by a mistyped path.
    std::vector<std::string> inputs = sequence.inputPaths();
    inputs.push_back(imu_input);
    std::string clash = msd_vo::tools::outputsClash(output, stats);
    for (const std::string& path : { output, stats })
      if (clash.empty() && !path.empty())
        clash = msd_vo::tools::outputClash(path, inputs);
    if (!clash.empty())
    {
      std::cerr << "error: " << clash << ": give another output path\n(see kitti_odometry --help)\n";
      return 2;
    }
    msd_vo::tools::checkOutputWritable(output);
    // The frames used: every frame_step-th of the sequence, the first max_frames of them.
    std::vector<std::size_t> used;
    for (std::size_t i = 0; i < sequence.size() && (max_frames.value == 0 || used.size() < max_frames.value);
         i += frame_step.value)
      used.push_back(i);
    const std::size_t frames = used.size();
    const bool all_frames_used = frames == (sequence.size() + frame_step.value - 1) / frame_step.value;
    msd_vo::StereoOdometry odometry(sequence.camera(), params);

    // The gyro: all samples read first, handed to the odometry as the frames come (those up to
    // imu/max_gap past each frame, as a live IMU would have delivered them by the time the
    // odometry, waiting that long, processes the frame).
    std::vector<msd_vo::ImuSample> imu_samples;
    std::size_t imu_next = 0;
    std::size_t imu_rejected = 0;
    std::map<std::string, int> imu_rejections;
    std::map<std::string, int> predictions;
    if (params.imu.enabled)
    {
      const std::string calib = sequence_dir + "/calib.txt";
      const std::optional<Eigen::Isometry3d> camera_from_imu = msd_vo::readImuToCamera(calib);
      if (!camera_from_imu)
        throw std::runtime_error(calib + " has no line Tr_imu_to_cam0 (the IMU's pose in the left camera frame, "
                                 "3x4 row-major): the gyro cannot be used without it");
      odometry.setCameraFromImu(Eigen::Quaterniond(camera_from_imu->linear()));
      std::error_code error;
      imu_samples = std::filesystem::is_directory(imu_input, error) ? msd_vo::readKittiOxts(imu_input)
                                                                     : msd_vo::readImuFile(imu_input);
    }

    std::unique_ptr<msd_vo::AtomicFile> stats_file;
    if (!stats.empty())
    {
      stats_file = std::make_unique<msd_vo::AtomicFile>(stats);
      writeStatsHeader(stats_file->stream());
    }

    std::vector<Eigen::Isometry3d> poses;
    std::vector<Eigen::Isometry3d> motions;
    std::vector<msd_vo::Covariance6d> covariances;
    std::vector<bool> tracked;
    std::vector<Eigen::Isometry3d> predicted;  // the motion prediction of each frame
    std::vector<msd_vo::PredictionSource> prediction_sources;
    poses.reserve(frames);
    StageSeries series[] = { { "detect", {} }, { "describe", {} }, { "match", {} },
                             { "estimate", {} }, { "window", {} }, { "total", {} }, { "read PNGs", {} } };
    std::map<std::string, int> not_ok;
    std::string first_invalid_reason;
    cv::Mat left;
    cv::Mat right;
    for (std::size_t k = 0; k < frames; ++k)
    {
      const std::size_t i = used[k];  // the frame's index in the sequence
      if (msd_vo::tools::interruptSignal())
        throw Interrupted{ i };
      const auto read_start = std::chrono::steady_clock::now();
      sequence.readFrame(i, left, right);
      const double read_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - read_start).count();
      for (; imu_next < imu_samples.size() &&
             !(imu_samples[imu_next].stamp + params.imu.time_offset > sequence.timestamp(i) + params.imu.max_gap);
           ++imu_next)
      {
        const msd_vo::GyroSampleStatus added =
            odometry.addGyroSample(imu_samples[imu_next].stamp, imu_samples[imu_next].gyro);
        if (!added.accepted)
        {
          ++imu_rejected;
          // The kind of problem, without the numbers, so that a stream of them counts as one kind.
          ++imu_rejections[added.reason.substr(0, added.reason.find_first_of("0123456789("))];
        }
      }
      const msd_vo::FrameResult result = odometry.process(left, right, sequence.timestamp(i));
      if (params.imu.enabled && k > 0)
        ++predictions[std::string(toString(result.prediction)) +
                      (result.prediction == msd_vo::PredictionSource::Imu || result.prediction_reason.empty()
                           ? ""
                           : " (" + result.prediction_reason.substr(0, result.prediction_reason.find_first_of("0123456789")) + ")")];
      poses.push_back(result.pose);
      motions.push_back(result.motion);
      covariances.push_back(result.motion_covariance);
      tracked.push_back(result.ok());
      predicted.push_back(result.predicted_motion);
      prediction_sources.push_back(result.prediction);
      if (stats_file)
        writeStatsRow(stats_file->stream(), i, result, read_ms);
      if (result.status == msd_vo::TrackingStatus::InvalidInput && first_invalid_reason.empty())
        first_invalid_reason = result.reason;
      if (result.status != msd_vo::TrackingStatus::Ok && result.status != msd_vo::TrackingStatus::FirstFrame)
      {
        ++not_ok[toString(result.status)];
        if (progress)
          std::cerr << (interactive ? "\r" : "") << "frame " << i << ": " << toString(result.status) << ": "
                    << result.reason << "\n";
      }
      if (k > 0)  // the first frame has no motion to estimate: its timing is not comparable
      {
        const msd_vo::StageTimes& t = result.times;
        const double values[] = { t.detect_ms,   t.describe_ms, t.match_ms, t.estimate_ms,
                                  t.window_ms,   t.total_ms,    read_ms };
        for (int s = 0; s < 7; ++s)
          series[s].values.push_back(values[s]);
      }
      if (progress && (interactive ? true : (k + 1) % 100 == 0 || k + 1 == frames))
      {
        std::cerr << (interactive ? "\r" : "") << "frame " << (k + 1) << "/" << frames << "  "
                  << std::fixed << std::setprecision(1) << result.times.total_ms << " ms" << std::defaultfloat
                  << (interactive ? "   " : "\n") << std::flush;
      }
    }
    if (interactive)
      std::cerr << "\n";
    if (msd_vo::tools::interruptSignal())
      throw Interrupted{ frames == 0 ? 0 : used.back() };

    // Input that no frame could use (e.g. images smaller than the descriptor patch) gives no trajectory.
    const auto invalid = not_ok.find(toString(msd_vo::TrackingStatus::InvalidInput));
    if (frames > 0 && invalid != not_ok.end() && static_cast<std::size_t>(invalid->second) == frames)
      throw std::runtime_error("no frame of " + sequence_dir + " could be processed (" + first_invalid_reason +
                               "): nothing written");

    // From here on a signal no longer stops the program: both files are completed.
    msd_vo::writePoseFile(output, poses);
    if (stats_file)
      stats_file->commit();

    std::cout << "sequence " << sequence_dir << ": " << frames << " frames";
    if (frame_step.value > 1)
      std::cout << " (--frame-step " << frame_step.value << ": of the sequence's " << sequence.size() << ")";
    std::cout << ", " << sequence.imageSize().width << "x" << sequence.imageSize().height << " px\n";
    std::cout << "poses written to " << output << (stats.empty() ? "" : ", per-frame statistics to " + stats) << "\n";
    int failed = 0;
    for (const auto& entry : not_ok)
      failed += entry.second;
    std::cout << "frames not tracked: " << failed;
    for (const auto& entry : not_ok)
      std::cout << (entry.first == not_ok.begin()->first ? " (" : ", ") << entry.first << " " << entry.second;
    std::cout << (not_ok.empty() ? "" : ")") << "\n";
    if (params.imu.enabled)
    {
      std::cout << "gyro: " << imu_next << " samples from " << imu_input << ", " << imu_rejected << " rejected";
      for (const auto& entry : imu_rejections)
        std::cout << (entry.first == imu_rejections.begin()->first ? " (" : "; ") << entry.first << "x" << entry.second;
      std::cout << (imu_rejections.empty() ? "" : ")") << "; bias estimate (" << odometry.gyro().bias().transpose()
                << ") rad/s\n";
      std::cout << "motion prediction per frame:";
      for (const auto& entry : predictions)
        std::cout << (entry.first == predictions.begin()->first ? " " : ", ") << entry.first << " " << entry.second;
      std::cout << "\n";
    }
    std::cout << "time per frame [ms]     median     mean\n" << std::fixed << std::setprecision(2);
    for (const StageSeries& s : series)
      std::cout << "  " << std::left << std::setw(18) << s.name << std::right << std::setw(9) << median(s.values)
                << std::setw(9) << mean(s.values) << "\n";
    std::cout << std::defaultfloat;
    if (sequence.hasGroundTruth() && all_frames_used && frames >= 2)
    {
      const std::vector<Eigen::Isometry3d> truth = framesOf(sequence.groundTruth(), used);
      const msd_vo::KittiMetricResult metric = msd_vo::computeKittiMetric(truth, poses);
      const msd_vo::AteResult ate = msd_vo::computeAte(truth, poses);
      if (metric.path_length < 1.0)
        std::cout << std::setprecision(4) << "accuracy vs poses.txt: the camera moves " << metric.path_length
                  << " m in all, too little for errors per metre; ATE RMSE " << ate.translation.rmse << " m\n";
      else
      {
        std::cout << std::setprecision(4) << "accuracy vs poses.txt (" << metric.rule_description
                  << "): translational error " << metric.translation_error_percent << " %, rotational error "
                  << metric.rotation_error_deg_per_m << " deg/m";
        if (metric.rule == msd_vo::SegmentRule::ShortSequence)
          std::cout << " (divided by the nominal lengths, as the devkit does: "
                    << metric.translation_error_percent_nominal << " %, " << metric.rotation_error_deg_per_m_nominal
                    << " deg/m)";
        std::cout << ", ATE RMSE " << ate.translation.rmse << " m\n";
        printTravelDirection(msd_vo::computeTravelDirectionOffset(truth, poses));
      }
      printPredictionCheck(truth, predicted, prediction_sources);
      printCovarianceCheck(sequence, truth, used, motions, covariances, tracked);
    }
  }
  catch (const Interrupted& interrupted)
  {
    std::cerr << (interactive ? "\n" : "") << "error: interrupted by " << msd_vo::tools::interruptName()
              << " at frame " << interrupted.frame << ": nothing written (" << output
              << (stats.empty() ? "" : ", " + stats) << ")\n";
    return msd_vo::tools::interruptedExitStatus();
  }
  catch (const std::exception& e)
  {
    std::cerr << (interactive ? "\n" : "") << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

int main(int argc, char** argv)
{
  return msd_vo::tools::runInterruptible(run, argc, argv);
}
