// evaluate_odometry: KITTI devkit metric, ATE and RPE of an estimated trajectory against ground
// truth, and a top-view plot. Both files in the KITTI pose format (12 numbers a line).

#include "interruption.h"
#include "msd_vo/dataset/atomic_file.h"
#include "msd_vo/dataset/pose_file.h"
#include "msd_vo/eval/evaluation_report.h"
#include "msd_vo/eval/trajectory_plot.h"

#include <boost/program_options.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace po = boost::program_options;

namespace
{
const char* const kUsage =
    "Usage: evaluate_odometry GT_POSES [EST_POSES] [options]\n"
    "\n"
    "Compares an estimated trajectory with the ground truth (both KITTI pose files: 12 numbers a\n"
    "line, the 3x4 row-major camera-to-world pose of each frame) and prints:\n"
    "  - the KITTI odometry devkit metric: translational error [%] and rotational error [deg/m],\n"
    "    means over segments of 100..800 m starting every 10th frame (for a path shorter than\n"
    "    100 m: segments of 20/40/60/80 % of the path, each error divided by the distance the\n"
    "    segment covers; the figure divided by the nominal length, as the devkit does, is\n"
    "    printed too: 3-5 % higher on a short clip), also per segment length;\n"
    "  - ATE: RMSE/mean/median/max of position differences after aligning the estimate;\n"
    "  - RPE over consecutive frames and over a path distance (pairs picked as evo does);\n"
    "  - the direction of travel, the ground truth's minus the estimate's as the camera sees it\n"
    "    (lateral, vertical; pairs of frames 1 m apart): a constant offset is an angle between\n"
    "    the camera and the frame the ground truth gives for it (a GPS/INS-to-camera calibration);\n"
    "    the KITTI metric of the estimate turned by the mean offset says what that offset costs\n"
    "    (a diagnosis only: the turn is measured on the same ground truth).\n"
    "With only GT_POSES it prints the frame count and path length (and plots with --plot).\n"
    "\n"
    "Options";

std::string baseName(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string format(const char* pattern, double value)
{
  if (!std::isfinite(value))
  {
    return "n/a";
  }
  char text[64];
  std::snprintf(text, sizeof(text), pattern, value);
  return text;
}

std::string pathText(double length)
{
  return format(length < 10.0 ? "%.3g m" : "%.1f m", length);
}

std::vector<Eigen::Isometry3d> readTrajectory(const std::string& path)
{
  std::vector<Eigen::Isometry3d> poses = msd_vo::readPoseFile(path);
  if (poses.size() < 2)
  {
    throw std::runtime_error("'" + path + "' holds " + std::to_string(poses.size()) +
                             " pose; a trajectory to evaluate needs at least 2");
  }
  return poses;
}

void writePlot(const std::string& path, const cv::Mat& image)
{
  msd_vo::writeFileAtomically(path, [&image](const std::string& temporary_path) {
    return cv::imwrite(temporary_path, image);
  });
}
}  // namespace

/// The program; main() runs it through runInterruptible() (signal handlers first).
static int run(int argc, char** argv)
{
  std::string ground_truth_path;
  std::string estimate_path;
  std::string plot_path;
  std::string alignment_name;
  std::string title;
  double rpe_distance = 10.0;
  bool json = false;

  po::options_description options(kUsage);
  options.add_options()
    ("help,h", "print this help and exit")
    ("json", po::bool_switch(&json), "print one JSON object on stdout instead of the table")
    ("plot", po::value<std::string>(&plot_path)->value_name("PNG"),
     "write a top view (x-z plane, z up) of ground truth and estimate to this PNG file")
    ("align", po::value<std::string>(&alignment_name)->default_value("se3")->value_name("se3|sim3|none"),
     "alignment of the estimate before the ATE: se3 (rigid), sim3 (rigid + scale) or none")
    ("title", po::value<std::string>(&title)->value_name("T"),
     "name of the run, first line of the output and of the plot (default: the file names)")
    ("rpe-delta", po::value<double>(&rpe_distance)->default_value(10.0)->value_name("M"),
     "path distance of the distance-based RPE [m]");
  po::options_description hidden;
  hidden.add_options()
    ("ground-truth", po::value<std::string>(&ground_truth_path))
    ("estimate", po::value<std::string>(&estimate_path));
  po::options_description all;
  all.add(options).add(hidden);
  po::positional_options_description positional;
  positional.add("ground-truth", 1).add("estimate", 1);

  msd_vo::EvaluationParams params;
  try
  {
    po::variables_map values;
    po::store(po::command_line_parser(argc, argv).options(all).positional(positional).run(), values);
    if (values.count("help"))
    {
      std::cout << options << "\n"
                << "Examples:\n"
                << "  evaluate_odometry poses.txt estimate.txt --plot trajectory.png\n"
                << "  evaluate_odometry poses.txt estimate.txt --json --align sim3\n"
                << "  evaluate_odometry poses.txt --plot ground_truth.png\n"
                << "\nExit status: 0 ok, 1 unreadable or inconsistent input, 2 bad arguments, 130 / 143 interrupted\n"
                   "by SIGINT / SIGTERM (no plot written).\n";
      return 0;
    }
    po::notify(values);
    if (ground_truth_path.empty())
    {
      throw po::error("the ground-truth pose file GT_POSES is missing");
    }
    try
    {
      params.ate.alignment = msd_vo::parseAlignment(alignment_name);
    }
    catch (const std::runtime_error& error)
    {
      throw po::error(std::string("--align: ") + error.what());
    }
    if (!(rpe_distance > 0.0) || !std::isfinite(rpe_distance))
    {
      throw po::error("--rpe-delta must be a positive number of metres");
    }
    params.rpe_distance = rpe_distance;
    const std::string png = ".png";
    if (!plot_path.empty() &&
        (plot_path.size() <= png.size() || plot_path.compare(plot_path.size() - png.size(), png.size(), png) != 0))
    {
      throw po::error("--plot: the file name must end in .png, got '" + plot_path + "'");
    }
  }
  catch (const po::error& error)
  {
    std::cerr << "error: " << error.what() << "\n(see evaluate_odometry --help)\n";
    return 2;
  }

  try
  {
    const std::vector<Eigen::Isometry3d> ground_truth = readTrajectory(ground_truth_path);
    std::vector<Eigen::Isometry3d> estimate;
    if (!estimate_path.empty())
    {
      estimate = readTrajectory(estimate_path);
    }
    if (title.empty())
    {
      title = estimate_path.empty() ? baseName(ground_truth_path) :
                                      baseName(estimate_path) + " vs " + baseName(ground_truth_path);
    }

    msd_vo::EvaluationReport report;
    msd_vo::TrajectoryPlotParams plot;
    plot.title = title;
    if (estimate_path.empty())
    {
      report = msd_vo::describeGroundTruth(ground_truth, title);
      plot.subtitle = std::to_string(report.frames) + " frames, path " + pathText(report.path_length);
    }
    else
    {
      report = msd_vo::evaluateTrajectory(ground_truth, estimate, params, title);
      plot.subtitle = "t_err " + format("%.2f", report.kitti.translation_error_percent) + " %   r_err " +
                      format("%.4f", report.kitti.rotation_error_deg_per_m) + " deg/m   ATE rmse " +
                      format("%.3f", report.ate.translation.rmse) + " m (" +
                      msd_vo::alignmentName(report.ate.alignment) + ")   path " + pathText(report.path_length);
    }

    if (msd_vo::tools::interruptSignal())
    {
      std::cerr << "error: interrupted by " << msd_vo::tools::interruptName() << ": nothing written\n";
      return msd_vo::tools::interruptedExitStatus();
    }
    if (!plot_path.empty())
    {
      // The plot shows the estimate as it is, unaligned: the picture of the odometry's own drift.
      writePlot(plot_path, msd_vo::plotTrajectoryTopView(ground_truth, estimate, plot));
    }
    if (json)
    {
      std::cout << msd_vo::formatReportJson(report);
    }
    else
    {
      std::cout << msd_vo::formatReportText(report);
      if (!plot_path.empty())
      {
        std::cout << "\nplot written to " << plot_path << "\n";
      }
    }
    return 0;
  }
  catch (const std::exception& error)
  {
    std::cerr << "error: " << error.what() << "\n";
    return 1;  // 130 / 143 instead when a signal came first: see main()
  }
}

int main(int argc, char** argv)
{
  return msd_vo::tools::runInterruptible(run, argc, argv);
}
