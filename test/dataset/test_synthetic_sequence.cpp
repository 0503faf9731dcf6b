#include "msd_vo/dataset/kitti_sequence.h"
#include "msd_vo/dataset/synthetic_sequence.h"

#include "temporary_folder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace msd_vo
{
namespace
{

double rotationAngle(const Eigen::Matrix3d& rotation)
{
  return Eigen::AngleAxisd(rotation).angle();
}

TEST(SyntheticTrajectory, DrivesLikeACarAndStopsOnce)
{
  for (std::uint32_t seed = 1; seed <= 4; ++seed)
  {
    SCOPED_TRACE("seed " + std::to_string(seed));
    SyntheticSequenceOptions options;
    options.seed = seed;
    const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
    ASSERT_EQ(trajectory.T_world_left.size(), 300u);
    ASSERT_EQ(trajectory.times.size(), 300u);
    EXPECT_DOUBLE_EQ(trajectory.times[0], 0.0);
    EXPECT_DOUBLE_EQ(trajectory.times[299], 29.9);
    // Throws if a camera comes within 0.8 m of a facade, car, pole or kerb.
    EXPECT_NO_THROW(makeSyntheticWorld(options, trajectory));

    double fastest = 0.0;
    double largest_turn = 0.0;
    int longest_stop = 0;
    int stop = 0;
    for (std::size_t i = 1; i < trajectory.T_world_left.size(); ++i)
    {
      const Eigen::Isometry3d& a = trajectory.T_world_left[i - 1];
      const Eigen::Isometry3d& b = trajectory.T_world_left[i];
      fastest = std::max(fastest, (b.translation() - a.translation()).norm() * options.rate);
      largest_turn = std::max(largest_turn, rotationAngle(a.linear().transpose() * b.linear()));
      stop = a.matrix() == b.matrix() ? stop + 1 : 0;
      longest_stop = std::max(longest_stop, stop + 1);
      EXPECT_NEAR(b.translation().z(), options.trajectory.camera_height, 0.05);
      // Optical axis roughly horizontal: pitch and roll of a car.
      EXPECT_LT(std::abs(b.linear().col(2).z()), std::sin(2.0 * M_PI / 180.0));
      EXPECT_LT(std::abs(b.linear().col(0).z()), std::sin(2.0 * M_PI / 180.0));
    }
    EXPECT_GT(fastest, 8.0);
    EXPECT_LT(fastest, 13.5);
    EXPECT_LT(largest_turn, 5.0 * M_PI / 180.0) << "at most 5 deg per frame";
    EXPECT_GE(longest_stop, 10) << "a full stop: >= 10 identical poses";
    EXPECT_GE(trajectory.stationary_frames, 10u);
    EXPECT_GT(trajectory.path_length, 150.0);
    EXPECT_GT(trajectory.streets.size(), 1u) << "at least one turn";
  }
}

TEST(SyntheticTrajectory, GroundTruthIsInTheFrameOfCameraZero)
{
  SyntheticSequenceOptions options;
  options.frames = 30;
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  const std::vector<Eigen::Isometry3d> truth = trajectory.groundTruth();
  ASSERT_EQ(truth.size(), 30u);
  EXPECT_TRUE(truth[0].isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  // KITTI convention: driving forward moves along +z of camera 0, x and y stay small.
  EXPECT_GT(truth[20].translation().z(), 14.0);
  EXPECT_LT(std::abs(truth[20].translation().x()), 1.0);
  EXPECT_LT(std::abs(truth[20].translation().y()), 1.0);
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    const Eigen::Isometry3d expected = trajectory.T_world_left[0].inverse() * trajectory.T_world_left[i];
    EXPECT_TRUE(truth[i].isApprox(expected, 1e-12));
  }
}

TEST(SyntheticTrajectory, NoStopInShortSequences)
{
  SyntheticSequenceOptions options;
  options.frames = 60;
  EXPECT_EQ(makeSyntheticTrajectory(options).stationary_frames, 0u);
  options.frames = 1;
  EXPECT_EQ(makeSyntheticTrajectory(options).T_world_left.size(), 1u);
}

TEST(SyntheticSequenceOptions, ValidateNamesTheBadValue)
{
  SyntheticSequenceOptions options;
  EXPECT_EQ(options.validate(), "");
  options.frames = 0;
  EXPECT_NE(options.validate().find("frames"), std::string::npos);
  EXPECT_THROW(makeSyntheticTrajectory(options), std::invalid_argument);
  options = SyntheticSequenceOptions();
  options.camera.baseline = -0.5;
  EXPECT_NE(options.validate().find("baseline"), std::string::npos);
  options = SyntheticSequenceOptions();
  options.photometric.noise_sigma = -1.0;
  EXPECT_NE(options.validate().find("noise"), std::string::npos);
}

SyntheticSequenceOptions tinyOptions(int frames)
{
  SyntheticSequenceOptions options;
  options.frames = frames;
  options.width = 96;
  options.height = 64;
  options.camera.fx = options.camera.fy = 80.0;
  options.camera.cx = 47.3;
  options.camera.cy = 31.6;
  options.render.threads = 1;
  return options;
}

TEST(SyntheticSequence, WritesAKittiFolderThatReadsBack)
{
  test::TemporaryFolder folder;
  const SyntheticSequenceOptions options = tinyOptions(12);
  std::size_t reported = 0;
  const SyntheticSequenceSummary summary =
      writeSyntheticSequence(folder.path(), options, false, [&](std::size_t done, std::size_t total) {
        EXPECT_EQ(done, reported + 1);
        EXPECT_EQ(total, 12u);
        reported = done;
      });
  EXPECT_EQ(reported, 12u);
  EXPECT_EQ(summary.frames, 12u);
  EXPECT_NEAR(summary.duration, 1.1, 1e-12);
  EXPECT_GT(summary.path_length, 5.0);
  EXPECT_GT(summary.primitives, 20u);
  EXPECT_EQ(folder.entries(), 5u) << "image_0, image_1, calib.txt, times.txt, poses.txt and nothing else";
  EXPECT_EQ(folder.entries("image_0"), 12u);

  const KittiSequence sequence(folder.path());
  ASSERT_EQ(sequence.size(), 12u);
  EXPECT_EQ(sequence.imageSize(), cv::Size(96, 64));
  EXPECT_NEAR(sequence.camera().fx, 80.0, 1e-9);
  EXPECT_NEAR(sequence.camera().cx, 47.3, 1e-9);
  EXPECT_NEAR(sequence.camera().cy, 31.6, 1e-9);
  EXPECT_NEAR(sequence.camera().baseline, 0.537, 1e-9);
  EXPECT_NEAR(sequence.timestamp(7), 0.7, 1e-9);
  const SyntheticTrajectory trajectory = makeSyntheticTrajectory(options);
  const std::vector<Eigen::Isometry3d> truth = trajectory.groundTruth();
  ASSERT_TRUE(sequence.hasGroundTruth());
  for (std::size_t i = 0; i < truth.size(); ++i)
  {
    EXPECT_TRUE(sequence.groundTruth()[i].matrix() == truth[i].matrix()) << "pose " << i;
  }
  cv::Mat left, right, expected_left, expected_right;
  sequence.readFrame(5, left, right);
  renderSyntheticFrame(makeSyntheticWorld(options, trajectory), options, trajectory, 5, expected_left, expected_right);
  EXPECT_EQ(cv::norm(left, expected_left, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(right, expected_right, cv::NORM_INF), 0.0);
}

TEST(SyntheticSequence, RefusesANonEmptyFolderUnlessForced)
{
  test::TemporaryFolder folder;
  folder.write("notes.txt", "mine");
  try
  {
    writeSyntheticSequence(folder.path(), tinyOptions(3));
    FAIL() << "wrote into a non-empty folder";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_EQ(folder.entries(), 1u);
  writeSyntheticSequence(folder.path(), tinyOptions(6), true);
  EXPECT_EQ(folder.entries("image_1"), 6u);
  writeSyntheticSequence(folder.path(), tinyOptions(4), true);
  EXPECT_EQ(folder.entries("image_0"), 4u) << "stale frames of the longer run are removed";
  EXPECT_EQ(folder.entries("image_1"), 4u);
  EXPECT_EQ(KittiSequence(folder.path()).size(), 4u);
  EXPECT_TRUE(std::filesystem::exists(folder / "notes.txt")) << "--force overwrites, it does not wipe the folder";
}

}  // namespace
}  // namespace msd_vo
