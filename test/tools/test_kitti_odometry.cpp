// Runs the kitti_odometry program as a user would: arguments, exit codes, messages and the files
// it writes, on a small sequence written by make_synthetic_sequence into a temporary folder.

#include "program_test.h"

#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/pose_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#ifndef MSD_VO_KITTI_ODOMETRY
#error "MSD_VO_KITTI_ODOMETRY must give the path of the kitti_odometry program (see CMakeLists.txt)"
#endif

namespace fs = std::filesystem;

namespace
{

constexpr int kFrames = 12;

using msd_vo::test::lines;
using msd_vo::test::ProgramRun;
using msd_vo::test::quoted;
using msd_vo::test::readText;

class KittiOdometryProgram : public msd_vo::test::SyntheticSequenceTest
{
protected:
  static void SetUpTestSuite()
  {
    writeSequence("msd_vo_kitti_odometry_test", kFrames, 480, 160);
  }

  /// Runs kitti_odometry with @p arguments (already quoted where needed).
  ProgramRun run(const std::string& arguments) const
  {
    return msd_vo::test::runProgram(MSD_VO_KITTI_ODOMETRY, arguments, work_ + "/stdout.txt", work_ + "/stderr.txt");
  }

  /// Files in the work folder (the outputs, and nothing half-written next to them).
  std::vector<std::string> workFiles() const
  {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(work_))
      names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

TEST_F(KittiOdometryProgram, HelpPrintsUsageAndExitsZero)
{
  const ProgramRun r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: kitti_odometry SEQUENCE_DIR --output POSES"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--set"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");
}

TEST_F(KittiOdometryProgram, MissingArgumentsExitTwoWithAMessage)
{
  ProgramRun r = run("");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error: SEQUENCE_DIR is required"), std::string::npos) << r.err;

  r = run(quoted(sequence()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error: --output POSES is required"), std::string::npos) << r.err;

  r = run("--output " + quoted(work_ + "/poses.txt"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("SEQUENCE_DIR"), std::string::npos) << r.err;
  EXPECT_TRUE(workFiles().empty());
}

TEST_F(KittiOdometryProgram, BadOptionsExitTwo)
{
  const std::string base = quoted(sequence()) + " --output " + quoted(work_ + "/poses.txt");
  for (const std::string& extra :
       { std::string("--set matcher/ratio"), std::string("--set matcher/ratio=2"), std::string("--bogus"),
         std::string("--frames many"), std::string("--frame-step 0"), std::string("--frame-step -3"),
         std::string("--config ") + quoted(work_ + "/missing.yaml"),
         std::string("extra_positional_argument") })
  {
    const ProgramRun r = run(base + " " + extra);
    EXPECT_EQ(r.exit_code, 2) << extra << ": " << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << extra << ": " << r.err;
  }
  EXPECT_TRUE(workFiles().empty());
}

TEST_F(KittiOdometryProgram, UnknownSetParameterIsNamed)
{
  const ProgramRun r = run(quoted(sequence()) + " --output " + quoted(work_ + "/poses.txt") + " --set matcher/rato=0.8");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("matcher/rato"), std::string::npos) << r.err;
}

TEST_F(KittiOdometryProgram, MissingFolderExitsOne)
{
  const ProgramRun r = run(quoted(work_ + "/no_such_sequence") + " --output " + quoted(work_ + "/poses.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("no_such_sequence"), std::string::npos) << r.err;
  EXPECT_TRUE(workFiles().empty());
}

TEST_F(KittiOdometryProgram, UnwritableOutputExitsOneAndLeavesNothing)
{
  const ProgramRun r = run(quoted(sequence()) + " --quiet --output " + quoted(work_ + "/missing_folder/poses.txt") +
                    " --stats " + quoted(work_ + "/stats.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  // The stats file is committed after the poses only: neither it nor a temporary file remains.
  EXPECT_EQ(workFiles(), std::vector<std::string>{});
}

TEST_F(KittiOdometryProgram, GoodRunWritesPosesAndStats)
{
  const std::string poses = work_ + "/poses.txt";
  const std::string stats = work_ + "/stats.csv";
  const ProgramRun r = run(quoted(sequence()) + " --output " + quoted(poses) + " --stats " + quoted(stats));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(workFiles(), (std::vector<std::string>{ "poses.txt", "stats.csv" }));

  const std::vector<std::string> pose_lines = lines(readText(poses));
  ASSERT_EQ(pose_lines.size(), static_cast<std::size_t>(kFrames));
  for (const std::string& line : pose_lines)
  {
    std::istringstream in(line);
    std::vector<double> values;
    double v;
    while (in >> v)
      values.push_back(v);
    EXPECT_TRUE(in.eof()) << line;
    ASSERT_EQ(values.size(), 12u) << line;
  }
  {
    // Frame 0 is the world frame: identity.
    std::istringstream in(pose_lines[0]);
    const double identity[12] = { 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0 };
    for (double expected : identity)
    {
      double v;
      in >> v;
      EXPECT_NEAR(v, expected, 1e-12);
    }
  }

  const std::vector<std::string> csv = lines(readText(stats));
  ASSERT_EQ(csv.size(), static_cast<std::size_t>(kFrames + 1));
  EXPECT_EQ(csv[0].rfind("frame,stamp,status,", 0), 0u) << csv[0];
  EXPECT_NE(csv[0].find(",exposure_change,point_share"), std::string::npos) << csv[0];
  const auto columns = std::count(csv[0].begin(), csv[0].end(), ',');
  EXPECT_EQ(csv[1].rfind("0,0,first_frame,", 0), 0u) << csv[1];
  int ok = 0;
  for (std::size_t i = 1; i < csv.size(); ++i)
  {
    EXPECT_EQ(std::count(csv[i].begin(), csv[i].end(), ','), columns) << csv[i];
    EXPECT_EQ(csv[i].rfind(std::to_string(i - 1) + ",", 0), 0u) << csv[i];
    ok += csv[i].find(",ok,") != std::string::npos;
  }
  EXPECT_EQ(ok, kFrames - 1) << readText(stats);

  // The summary names the outputs and, with poses.txt in the folder, the accuracy.
  EXPECT_NE(r.out.find("poses written to " + poses), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames not tracked: 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("translational error"), std::string::npos) << r.out;
}

TEST_F(KittiOdometryProgram, StatsSayWhyAFrameWasNotTracked)
{
  // More corners needed than any image has: every frame after the first is lost, and its row
  // carries the reason (prose, its commas replaced so that the columns stay aligned).
  const std::string poses = work_ + "/poses.txt";
  const std::string stats = work_ + "/stats.csv";
  const ProgramRun r = run(quoted(sequence()) + " --quiet --frames 3 --set odometry/min_corners=1000000 --output " +
                           quoted(poses) + " --stats " + quoted(stats));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<std::string> csv = lines(readText(stats));
  ASSERT_EQ(csv.size(), 4u);
  EXPECT_NE(csv[0].find(",point_share,reason,window_reason"), std::string::npos) << csv[0];
  const auto columns = std::count(csv[0].begin(), csv[0].end(), ',');
  for (std::size_t i = 2; i < csv.size(); ++i)
  {
    EXPECT_EQ(std::count(csv[i].begin(), csv[i].end(), ','), columns) << csv[i];
    EXPECT_NE(csv[i].find(",too_few_corners,"), std::string::npos) << csv[i];
    const std::string tail = csv[i].substr(csv[i].rfind(',', csv[i].rfind(',') - 1) + 1);
    EXPECT_EQ(tail.rfind("too few corners", 0), 0u) << csv[i];
  }
}

TEST_F(KittiOdometryProgram, FramesLimitAndOverridesApply)
{
  const std::string poses = work_ + "/poses.txt";
  const ProgramRun r = run(quoted(sequence()) + " --quiet --frames 4 --set matcher/ratio=0.8 --set bucketing/max_per_bucket=3"
                                         " --output " + quoted(poses));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines(readText(poses)).size(), 4u);
  EXPECT_EQ(r.err, "");  // --quiet
}

/// A copy of @p sequence with every @p step-th frame only (the images as links, times.txt and
/// poses.txt cut to the same lines) in @p folder: what --frame-step must be the same as.
void writeEveryNthFrame(const std::string& sequence, std::size_t step, const std::string& folder)
{
  for (const char* images : { "image_0", "image_1" })
    fs::create_directories(fs::path(folder) / images);
  fs::copy_file(fs::path(sequence) / "calib.txt", fs::path(folder) / "calib.txt");
  for (const char* text : { "times.txt", "poses.txt" })
  {
    const std::vector<std::string> all = lines(readText(sequence + "/" + text));
    std::ofstream out(folder + "/" + text);
    for (std::size_t i = 0; i < all.size(); i += step)
      out << all[i] << "\n";
  }
  for (std::size_t i = 0, j = 0; fs::exists(fs::path(sequence) / "image_0" / msd_vo::kittiImageName(i)); i += step, ++j)
    for (const char* images : { "image_0", "image_1" })
      fs::create_symlink(fs::path(sequence) / images / msd_vo::kittiImageName(i),
                         fs::path(folder) / images / msd_vo::kittiImageName(j));
}

TEST_F(KittiOdometryProgram, FrameStepIsTheSequenceWithEveryNthFrame)
{
  const std::string copy = work_ + "/every_third";
  writeEveryNthFrame(sequence(), 3, copy);
  const std::string poses = work_ + "/poses.txt";
  const std::string stats = work_ + "/stats.csv";
  const ProgramRun r =
      run(quoted(sequence()) + " --quiet --frame-step 3 --output " + quoted(poses) + " --stats " + quoted(stats));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const ProgramRun reference = run(quoted(copy) + " --quiet --output " + quoted(work_ + "/copy_poses.txt"));
  ASSERT_EQ(reference.exit_code, 0) << reference.err;

  // The same poses, and the ground truth compared at the same frames (the same metric).
  EXPECT_EQ(lines(readText(poses)).size(), static_cast<std::size_t>((kFrames + 2) / 3));
  EXPECT_EQ(readText(poses), readText(work_ + "/copy_poses.txt"));
  const auto accuracy = [](const std::string& out) { return out.substr(out.find("accuracy vs poses.txt")); };
  ASSERT_NE(r.out.find("accuracy vs poses.txt"), std::string::npos) << r.out;
  ASSERT_NE(reference.out.find("accuracy vs poses.txt"), std::string::npos) << reference.out;
  EXPECT_EQ(accuracy(r.out), accuracy(reference.out));
  EXPECT_NE(r.out.find(std::to_string((kFrames + 2) / 3) + " frames (--frame-step 3: of the sequence's " +
                       std::to_string(kFrames) + ")"),
            std::string::npos)
      << r.out;
  // The stats name each frame by its index in the sequence.
  const std::vector<std::string> csv = lines(readText(stats));
  ASSERT_EQ(csv.size(), static_cast<std::size_t>((kFrames + 2) / 3 + 1));
  for (std::size_t row = 1; row < csv.size(); ++row)
    EXPECT_EQ(csv[row].rfind(std::to_string(3 * (row - 1)) + ",", 0), 0u) << csv[row];

  // --frames counts the frames used.
  const ProgramRun limited = run(quoted(sequence()) + " --quiet --frame-step 3 --frames 2 --output " + quoted(poses));
  ASSERT_EQ(limited.exit_code, 0) << limited.err;
  EXPECT_EQ(lines(readText(poses)).size(), 2u);
}

// The printed "direction of travel, poses.txt minus estimate (...): lateral A +- ..., vertical B
// +- ..." as {A, B}; NaN when the line is missing.
std::pair<double, double> travelDirection(const std::string& out)
{
  const std::size_t line = out.find("direction of travel, poses.txt minus estimate");
  const std::size_t lateral = out.find("lateral ", line);
  const std::size_t vertical = out.find("vertical ", line);
  if (line == std::string::npos || lateral == std::string::npos || vertical == std::string::npos)
    return { NAN, NAN };
  return { std::stod(out.substr(lateral + 8)), std::stod(out.substr(vertical + 9)) };
}

TEST_F(KittiOdometryProgram, GroundTruthInATurnedCameraFrameShowsAsADirectionOffset)
{
  const ProgramRun exact = run(quoted(sequence()) + " --quiet --output " + quoted(work_ + "/poses.txt"));
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  const auto [lateral, vertical] = travelDirection(exact.out);
  // The rendered drive's exact ground truth: no offset beyond the noise of 12 small frames
  // (about 0.2 deg; 0.01-0.03 deg on the real clips' 50 frames).
  EXPECT_LT(std::abs(lateral), 0.5) << exact.out;
  EXPECT_LT(std::abs(vertical), 0.5) << exact.out;

  // The same images with the ground truth's camera frame turned (as a GPS/INS-to-camera calibration
  // off by that would give it) so that it heads 2 deg further right and 1 deg further down: that
  // offset is printed, against the exact run's.
  const std::string turned = work_ + "/turned";
  fs::create_directories(turned);
  for (const char* entry : { "image_0", "image_1", "calib.txt", "times.txt" })
    fs::create_symlink(fs::path(sequence()) / entry, fs::path(turned) / entry);
  const Eigen::Matrix3d camera_turn =
      (Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-1.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  std::vector<Eigen::Isometry3d> truth = msd_vo::readPoseFile(sequence() + "/poses.txt");
  for (Eigen::Isometry3d& pose : truth)
    pose.linear() = pose.linear() * camera_turn.transpose();
  msd_vo::writePoseFile(turned + "/poses.txt", truth);
  const ProgramRun r = run(quoted(turned) + " --quiet --output " + quoted(work_ + "/turned_poses.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readText(work_ + "/turned_poses.txt"), readText(work_ + "/poses.txt"));  // same images, same run
  const auto [turned_lateral, turned_vertical] = travelDirection(r.out);
  EXPECT_NEAR(turned_lateral - lateral, 2.0, 0.01) << r.out;
  EXPECT_NEAR(turned_vertical - vertical, 1.0, 0.01) << r.out;
}

TEST_F(KittiOdometryProgram, RealImagesAreTrackedAtFourTimesTheSpeed)
{
  // Every 4th frame of the KITTI clips: 4.7 m (kitti_raw_0001) and 4.6 m (kitti_odom06_0050)
  // between frames, as at 170 km/h at 10 Hz (README, "Faster driving"). No frame may be lost.
  const char* data = std::getenv("MSD_VO_DATA");
  if (data == nullptr)
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";
  for (const char* clip : { "kitti_raw_0001", "kitti_odom06_0050" })
  {
    const ProgramRun r = run(quoted(std::string(data) + "/" + clip) + " --quiet --frame-step 4 --output " +
                             quoted(work_ + "/poses.txt"));
    ASSERT_EQ(r.exit_code, 0) << clip << ": " << r.err;
    EXPECT_NE(r.out.find("frames not tracked: 0\n"), std::string::npos) << clip << ": " << r.out;
    EXPECT_NE(r.out.find("translational error"), std::string::npos) << clip << ": " << r.out;
  }
}

TEST_F(KittiOdometryProgram, PrintConfigShowsTheEffectiveParameters)
{
  const std::string config = work_ + "/params.yaml";
  std::ofstream(config) << "matcher:\n  knn: 5\n";
  const ProgramRun r = run("--print-config --config " + quoted(config) + " --set matcher/ratio=0.8");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // YAML in the layout of config/msd_vo.yaml: the file value, the override and the defaults.
  const std::size_t matcher = r.out.find("\nmatcher:\n");
  ASSERT_NE(matcher, std::string::npos) << r.out;
  const std::size_t next_section = r.out.find("\n\n", matcher + 1);
  const std::string section = r.out.substr(matcher, next_section - matcher);
  EXPECT_NE(section.find("\n  knn: 5\n"), std::string::npos) << section;
  EXPECT_NE(section.find("\n  ratio: 0.8\n"), std::string::npos) << section;
  EXPECT_NE(r.out.find("detector:\n"), std::string::npos) << r.out;

  // The printout is a valid --config: read back, it prints the same.
  const std::string printed = work_ + "/printed.yaml";
  std::ofstream(printed) << r.out;
  const ProgramRun again = run("--print-config --config " + quoted(printed));
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(again.out, r.out);
}

TEST_F(KittiOdometryProgram, BadConfigFileExitsTwoNamingIt)
{
  const std::string config = work_ + "/params.yaml";
  std::ofstream(config) << "matcher:\n  knn_typo: 5\n";
  const ProgramRun r = run(quoted(sequence()) + " --output " + quoted(work_ + "/poses.txt") + " --config " + quoted(config));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(config), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("matcher/knn_typo"), std::string::npos) << r.err;
}

TEST_F(KittiOdometryProgram, RealDriveCovarianceIsCalibrated)
{
  // The calibration's fit (README, Results): the mean NEES of kitti_raw_0001's motions against
  // its re-timed ground truth is in 3-12 (5.2 when fitted), and both halves are printed.
  const char* data = std::getenv("MSD_VO_DATA");
  if (data == nullptr)
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";
  const ProgramRun r = run(quoted(std::string(data) + "/kitti_raw_0001") + " --output " + quoted(work_ + "/poses.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string label = "against the re-timed ground truth: NEES mean ";
  const std::size_t at = r.out.find(label);
  ASSERT_NE(at, std::string::npos) << r.out;
  const double nees = std::stod(r.out.substr(at + label.size()));
  EXPECT_GT(nees, 3.0) << r.out;
  EXPECT_LT(nees, 12.0) << r.out;
  EXPECT_NE(r.out.find("first half: NEES mean "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("second half: NEES mean "), std::string::npos) << r.out;
}

}  // namespace

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
