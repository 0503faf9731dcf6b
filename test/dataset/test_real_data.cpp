#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/pose_file.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

namespace msd_vo
{
namespace
{

/// The real-data folder from MSD_VO_DATA, or empty (the test then skips).
std::string dataFolder()
{
  const char* folder = std::getenv("MSD_VO_DATA");
  return folder == nullptr ? std::string() : std::string(folder);
}

#define REQUIRE_DATA()                                                                   \
  if (dataFolder().empty())                                                              \
  {                                                                                      \
    GTEST_SKIP() << "MSD_VO_DATA is not set (e.g. MSD_VO_DATA=/work/shared/data)";     \
  }

TEST(RealData, KittiRawDrive)
{
  REQUIRE_DATA();
  const KittiSequence sequence(dataFolder() + "/kitti_raw_0001");
  EXPECT_EQ(sequence.size(), 54u);
  EXPECT_EQ(sequence.imageSize(), cv::Size(1242, 375));
  EXPECT_NEAR(sequence.camera().fx, 721.5377, 1e-9);
  EXPECT_NEAR(sequence.camera().fy, 721.5377, 1e-9);
  EXPECT_NEAR(sequence.camera().cx, 609.5593, 1e-9);
  EXPECT_NEAR(sequence.camera().cy, 172.854, 1e-9);
  EXPECT_NEAR(sequence.camera().baseline, 0.537, 1e-3);
  ASSERT_TRUE(sequence.hasGroundTruth());
  EXPECT_EQ(sequence.groundTruth().size(), 54u);
  EXPECT_GT(sequence.groundTruth().back().translation().z(), 50.0) << "the car drives forward (+z of camera 0)";
  EXPECT_DOUBLE_EQ(sequence.timestamp(0), 0.0);
  cv::Mat left;
  cv::Mat right;
  sequence.readFrame(53, left, right);
  EXPECT_EQ(left.type(), CV_8UC1);
  EXPECT_EQ(right.size(), cv::Size(1242, 375));
}

TEST(RealData, EurocStatic)
{
  REQUIRE_DATA();
  const KittiSequence sequence(dataFolder() + "/euroc_v101_static");
  EXPECT_EQ(sequence.size(), 74u);
  EXPECT_EQ(sequence.imageSize(), cv::Size(752, 480));
  EXPECT_NEAR(sequence.camera().fx, 436.2, 0.1);
  EXPECT_NEAR(sequence.camera().baseline, 0.110, 1e-3);
  EXPECT_EQ(sequence.groundTruth().size(), 74u);
  cv::Mat left;
  cv::Mat right;
  sequence.readFrame(0, left, right);
  EXPECT_EQ(left.type(), CV_8UC1);
}

TEST(RealData, EvoReferenceTrajectories)
{
  REQUIRE_DATA();
  EXPECT_EQ(readPoseFile(dataFolder() + "/evo_refs/KITTI_00_gt.txt").size(), 4541u);
  EXPECT_EQ(readPoseFile(dataFolder() + "/evo_refs/KITTI_00_ORB.txt").size(), 4541u);
}

}  // namespace
}  // namespace msd_vo
