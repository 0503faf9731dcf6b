// Metrics on pose files: independent reference numbers (KITTI devkit, evo) on real trajectories,
// and the errors a user sees for bad files. Real data come from MSD_VO_DATA (skipped when unset).

#include "msd_vo/dataset/pose_file.h"
#include "msd_vo/eval/evaluation_report.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace msd_vo
{
namespace
{
std::string dataFolder()
{
  const char* data = std::getenv("MSD_VO_DATA");
  return data == nullptr ? std::string() : std::string(data);
}

#define REQUIRE_DATA()                                                                  \
  if (dataFolder().empty())                                                             \
  {                                                                                     \
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";      \
  }

struct Kitti00
{
  std::vector<Eigen::Isometry3d> ground_truth;
  std::vector<Eigen::Isometry3d> orb;
  std::vector<Eigen::Isometry3d> sptam;
};

const Kitti00& kitti00()
{
  static const Kitti00 data = [] {
    const std::string folder = dataFolder() + "/evo_refs/";
    return Kitti00{ readPoseFile(folder + "KITTI_00_gt.txt"), readPoseFile(folder + "KITTI_00_ORB.txt"),
                    readPoseFile(folder + "KITTI_00_SPTAM.txt") };
  }();
  return data;
}

// Reference figures: README of evo_refs (devkit, rounded) and evo's stats.json in res_files/*.zip.
TEST(PoseFileEvaluation, KittiDevkitMetricOfOrbSlamOnSequence00)
{
  REQUIRE_DATA();
  const KittiMetricResult kitti = computeKittiMetric(kitti00().ground_truth, kitti00().orb);
  EXPECT_EQ(kitti.rule, SegmentRule::Absolute);
  EXPECT_NEAR(kitti.translation_error_percent, 0.70, 0.005);
  EXPECT_NEAR(kitti.rotation_error_deg_per_m, 0.0025, 1e-4);
}

TEST(PoseFileEvaluation, EvoApeWithSe3Alignment)
{
  REQUIRE_DATA();
  const AteResult orb = computeAte(kitti00().ground_truth, kitti00().orb);
  EXPECT_NEAR(orb.translation.rmse, 1.3034497145650266, 1e-6);
  EXPECT_NEAR(orb.translation.median, 1.065624769555848, 1e-6);
  EXPECT_NEAR(orb.translation.max, 3.587949120678954, 1e-6);
  EXPECT_NEAR(orb.translation.std_dev, 0.6002822693968323, 1e-6);
  const AteResult sptam = computeAte(kitti00().ground_truth, kitti00().sptam);
  EXPECT_NEAR(sptam.translation.rmse, 3.738487907582613, 1e-6);
  EXPECT_NEAR(sptam.translation.mean, 3.4909766330848684, 1e-6);
}

TEST(PoseFileEvaluation, EvoRpeOverTenMetres)
{
  REQUIRE_DATA();
  // evo: delta 10 m, consecutive pairs, pairs picked on the estimate's path, not aligned.
  RpeParams params;
  params.delta = 10.0;
  params.unit = DeltaUnit::Meters;
  const RpeResult orb = computeRpe(kitti00().ground_truth, kitti00().orb, params);
  EXPECT_EQ(orb.pairs.size(), 353u);
  EXPECT_NEAR(orb.translation.rmse, 0.22626134329310163, 1e-6);
  EXPECT_NEAR(orb.translation.max, 1.2722090778658726, 1e-6);
  const RpeResult sptam = computeRpe(kitti00().ground_truth, kitti00().sptam, params);
  EXPECT_EQ(sptam.pairs.size(), 355u);
  EXPECT_NEAR(sptam.translation.rmse, 0.27607109043606004, 1e-6);
}

TEST(PoseFileEvaluation, RealDriveAgainstItselfAndScaled)
{
  REQUIRE_DATA();
  const std::vector<Eigen::Isometry3d> poses = readPoseFile(dataFolder() + "/kitti_raw_0001/poses.txt");
  ASSERT_EQ(poses.size(), 54u);
  const EvaluationReport same = evaluateTrajectory(poses, poses);
  EXPECT_EQ(same.kitti.rule, SegmentRule::ShortSequence);
  EXPECT_NEAR(same.path_length, 63.8, 0.05);
  EXPECT_EQ(same.kitti.translation_error_percent, 0.0);
  EXPECT_EQ(same.kitti.rotation_error_deg_per_m, 0.0);
  EXPECT_EQ(same.rpe_per_frame.translation.max, 0.0);
  EXPECT_LT(same.ate.translation.max, 1e-9);

  std::vector<Eigen::Isometry3d> scaled = poses;
  for (Eigen::Isometry3d& pose : scaled)
  {
    pose.translation() *= 1.01;
  }
  const EvaluationReport one_percent = evaluateTrajectory(poses, scaled);
  // On a short sequence the errors are per metre of ground truth covered, so a 1 % scale error
  // scores 1 %; the chord of a curved segment is a little shorter than its path, hence <= 1 %.
  EXPECT_NEAR(one_percent.kitti.translation_error_percent, 1.0, 0.005);
  EXPECT_LE(one_percent.kitti.translation_error_percent, 1.0 + 1e-9);
  EXPECT_NEAR(one_percent.kitti.rotation_error_deg_per_m, 0.0, 1e-12);
  for (const SegmentError& segment : one_percent.kitti.segments)
  {
    EXPECT_GT(segment.translation_error, 0.0099);
    EXPECT_LE(segment.translation_error, 0.0100 + 1e-9);
  }
}

class BadPoseFile : public ::testing::Test
{
protected:
  void SetUp() override
  {
    char folder[] = "/tmp/msd_vo_eval_test_XXXXXX";
    ASSERT_NE(mkdtemp(folder), nullptr);
    folder_ = folder;
  }
  void TearDown() override
  {
    for (const std::string& file : files_)
    {
      std::remove(file.c_str());
    }
    rmdir(folder_.c_str());
  }
  std::string write(const std::string& name, const std::string& contents)
  {
    const std::string path = folder_ + "/" + name;
    std::ofstream(path) << contents;
    files_.push_back(path);
    return path;
  }
  static std::string errorOf(const std::string& path)
  {
    try
    {
      readPoseFile(path);
    }
    catch (const std::runtime_error& error)
    {
      return error.what();
    }
    return "no error";
  }

  std::string folder_;
  std::vector<std::string> files_;
};

const char* const kIdentityLine = "1 0 0 0 0 1 0 0 0 0 1 0\n";

TEST_F(BadPoseFile, MessagesNameTheFileAndLine)
{
  const std::string missing = errorOf(folder_ + "/nothing_here.txt");
  EXPECT_NE(missing.find("nothing_here.txt"), std::string::npos) << missing;

  const std::string empty = errorOf(write("empty.txt", ""));
  EXPECT_NE(empty.find("empty.txt"), std::string::npos) << empty;

  const std::string short_line =
      errorOf(write("short_line.txt", std::string(kIdentityLine) + kIdentityLine + "1 0 0 0 0 1 0 0 0 0 1\n"));
  EXPECT_NE(short_line.find("short_line.txt:3"), std::string::npos) << short_line;

  const std::string word = errorOf(write("word.txt", std::string(kIdentityLine) + "1 0 0 x 0 1 0 0 0 0 1 0\n"));
  EXPECT_NE(word.find("word.txt:2"), std::string::npos) << word;
}

TEST_F(BadPoseFile, CountMismatchIsReported)
{
  const std::vector<Eigen::Isometry3d> three =
      readPoseFile(write("three.txt", std::string(kIdentityLine) + kIdentityLine + kIdentityLine));
  const std::vector<Eigen::Isometry3d> two = readPoseFile(write("two.txt", std::string(kIdentityLine) + kIdentityLine));
  try
  {
    evaluateTrajectory(three, two);
    FAIL() << "3 vs 2 poses accepted";
  }
  catch (const std::runtime_error& error)
  {
    EXPECT_NE(std::string(error.what()).find("pose count mismatch"), std::string::npos) << error.what();
  }
  const std::vector<Eigen::Isometry3d> one = readPoseFile(write("one.txt", kIdentityLine));
  EXPECT_THROW(evaluateTrajectory(one, one), std::runtime_error);
}

}  // namespace
}  // namespace msd_vo
