#include "msd_vo/dataset/kitti_sequence.h"

#include "temporary_folder.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace msd_vo
{
namespace
{

const char* const kCalib =
    "P0: 7.070912e+02 0.000000e+00 6.018873e+02 0.000000e+00 0.000000e+00 7.070912e+02 1.831104e+02 "
    "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "P1: 7.070912e+02 0.000000e+00 6.018873e+02 -3.798145e+02 0.000000e+00 7.070912e+02 1.831104e+02 "
    "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "P2: 7.070912e+02 0.000000e+00 6.018873e+02 4.688783e+01 0.000000e+00 7.070912e+02 1.831104e+02 "
    "1.178601e-01 0.000000e+00 0.000000e+00 1.000000e+00 6.203223e-03\n"
    "Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n";

const char* const kTimes = "0.000000e+00\n1.036200e-01\n2.072400e-01\n";

const char* const kPoses =
    "1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 0.000000e+00 "
    "0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "1 0 0 0.1 0 1 0 -0.2 0 0 1 1.5\n"
    "0 -1 0 1 1 0 0 2 0 0 1 3\n";

/// The message of the std::runtime_error that @p action throws, or "no error".
template <class Action>
std::string messageOf(const Action& action)
{
  try
  {
    action();
  }
  catch (const std::runtime_error& e)
  {
    return e.what();
  }
  return "no error";
}

/// A valid 3-frame sequence with 32x24 images; each test then breaks one thing.
class KittiFolder : public ::testing::Test
{
protected:
  void SetUp() override
  {
    folder_.write("calib.txt", kCalib);
    folder_.write("times.txt", kTimes);
    folder_.write("poses.txt", kPoses);
    std::filesystem::create_directories(folder_ / "image_0");
    std::filesystem::create_directories(folder_ / "image_1");
    for (int i = 0; i < 3; ++i)
    {
      writeImage("image_0", i, cv::Mat(24, 32, CV_8UC1, cv::Scalar(10 + i)));
      writeImage("image_1", i, cv::Mat(24, 32, CV_8UC1, cv::Scalar(100 + i)));
    }
  }

  void writeImage(const std::string& sub, int index, const cv::Mat& image) const
  {
    ASSERT_TRUE(cv::imwrite(folder_ / (sub + "/" + kittiImageName(index)), image));
  }

  /// The message of the runtime_error that opening (and reading every frame of) the folder throws.
  std::string error() const
  {
    return messageOf([this]() {
      const KittiSequence sequence(folder_.path());
      cv::Mat left;
      cv::Mat right;
      for (std::size_t i = 0; i < sequence.size(); ++i)
      {
        sequence.readFrame(i, left, right);
      }
    });
  }

  test::TemporaryFolder folder_;
};

#define EXPECT_MESSAGE(message, part) EXPECT_NE((message).find(part), std::string::npos) << (message)

TEST_F(KittiFolder, ReadsCameraTimesPosesAndImages)
{
  const KittiSequence sequence(folder_.path());
  ASSERT_EQ(sequence.size(), 3u);
  EXPECT_DOUBLE_EQ(sequence.camera().fx, 707.0912);
  EXPECT_DOUBLE_EQ(sequence.camera().fy, 707.0912);
  EXPECT_DOUBLE_EQ(sequence.camera().cx, 601.8873);
  EXPECT_DOUBLE_EQ(sequence.camera().cy, 183.1104);
  EXPECT_NEAR(sequence.camera().baseline, 379.8145 / 707.0912, 1e-12);
  EXPECT_EQ(sequence.imageSize(), cv::Size(32, 24));
  EXPECT_DOUBLE_EQ(sequence.timestamp(1), 0.10362);
  EXPECT_EQ(sequence.timestamps().size(), 3u);
  EXPECT_THROW(sequence.timestamp(3), std::runtime_error);
  ASSERT_TRUE(sequence.hasGroundTruth());
  ASSERT_EQ(sequence.groundTruth().size(), 3u);
  EXPECT_TRUE(sequence.groundTruth()[0].isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(sequence.groundTruth()[1].translation().isApprox(Eigen::Vector3d(0.1, -0.2, 1.5)));
  // Row-major: the second pose turns x into y.
  EXPECT_TRUE((sequence.groundTruth()[2].linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  cv::Mat left;
  cv::Mat right;
  sequence.readFrame(2, left, right);
  EXPECT_EQ(left.type(), CV_8UC1);
  EXPECT_EQ(left.at<std::uint8_t>(5, 5), 12);
  EXPECT_EQ(right.at<std::uint8_t>(5, 5), 102);
  EXPECT_EQ(sequence.leftImagePath(2), folder_ / "image_0/000002.png");
  EXPECT_EQ(sequence.directory(), folder_.path());
  EXPECT_MESSAGE(messageOf([&]() { sequence.readFrame(3, left, right); }), "frame 3 does not exist");
}

TEST_F(KittiFolder, GroundTruthIsOptionalAndOtherFilesAreIgnored)
{
  std::filesystem::remove(folder_ / "poses.txt");
  folder_.write("image_0/notes.txt", "not an image");
  folder_.write("image_0/00001.png", "wrong name length: ignored");
  const KittiSequence sequence(folder_.path());
  EXPECT_FALSE(sequence.hasGroundTruth());
  EXPECT_TRUE(sequence.groundTruth().empty());
  EXPECT_EQ(sequence.size(), 3u);
}

TEST_F(KittiFolder, ColourImagesAreConvertedToGrey)
{
  writeImage("image_0", 1, cv::Mat(24, 32, CV_8UC3, cv::Scalar(0, 0, 200)));  // pure red, BGR
  const KittiSequence sequence(folder_.path());
  cv::Mat left;
  cv::Mat right;
  sequence.readFrame(1, left, right);
  EXPECT_EQ(left.type(), CV_8UC1);
  EXPECT_NEAR(left.at<std::uint8_t>(0, 0), 0.299 * 200, 1.0);
}

TEST_F(KittiFolder, MissingFoldersAndImages)
{
  EXPECT_MESSAGE(messageOf([&]() { KittiSequence(folder_ / "nowhere"); }), "does not exist");
  EXPECT_MESSAGE(messageOf([&]() { KittiSequence(folder_ / "calib.txt"); }), "is not a folder");

  std::filesystem::remove(folder_ / "image_1/000002.png");
  EXPECT_MESSAGE(error(), "image_0 has 3 images but image_1 has 2");
  std::filesystem::remove(folder_ / "image_1/000000.png");
  EXPECT_MESSAGE(error(), "lacks 000000.png although it has 000001.png");
  std::filesystem::remove_all(folder_ / "image_1");
  EXPECT_MESSAGE(error(), "image_1");
  std::filesystem::remove_all(folder_ / "image_0");
  EXPECT_MESSAGE(error(), "image_0");
}

TEST_F(KittiFolder, EmptyImageFolder)
{
  std::filesystem::remove_all(folder_ / "image_0");
  std::filesystem::create_directories(folder_ / "image_0");
  EXPECT_MESSAGE(error(), "holds no images");
}

TEST_F(KittiFolder, BadCalibration)
{
  std::filesystem::remove(folder_ / "calib.txt");
  EXPECT_MESSAGE(error(), "calib.txt");
  folder_.write("calib.txt", "");
  EXPECT_MESSAGE(error(), "is empty");
  folder_.write("calib.txt", "P0: 1 0 1 0 0 1 1 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "no 'P1:' line");
  folder_.write("calib.txt", "P1: 1 0 1 0 0 1 1 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "no 'P0:' line");
  folder_.write("calib.txt", "P0: 700 0 600 0 0 700 180 0 0 0 1\nP1: 700 0 600 -350 0 700 180 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "calib.txt:1: P0 must hold 12 numbers");
  folder_.write("calib.txt", "P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 700 0 600 nan 0 700 180 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "calib.txt:2: P1 value 4 is not finite");
  folder_.write("calib.txt", "P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 700 0 600 -350 0 700 180 zero 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "calib.txt:2: 'zero' is not a number");
  folder_.write("calib.txt", "P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 700 0 600 350 0 700 180 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "baseline must be positive");
  folder_.write("calib.txt", "P0: 700 0 600 0 0 700 180 0 0 0 1 0\nP1: 710 0 600 -350 0 700 180 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "must share their intrinsics");
  folder_.write("calib.txt", std::string(kCalib) + "P0: 700 0 600 0 0 700 180 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "P0 given a second time");
}

TEST_F(KittiFolder, BadTimes)
{
  folder_.write("times.txt", "0\n0.1\n");
  EXPECT_MESSAGE(error(), "times.txt has 2 times but there are 3 stereo frames");
  folder_.write("times.txt", "");
  EXPECT_MESSAGE(error(), "times.txt' is empty");
  folder_.write("times.txt", "0\n0.2\n0.1\n");
  EXPECT_MESSAGE(error(), "times.txt:3: time 0.1 s does not increase");
  folder_.write("times.txt", "0\n0.1 0.2\n0.3\n");
  EXPECT_MESSAGE(error(), "times.txt:2: expected one time");
  folder_.write("times.txt", "0\ninf\n0.3\n");
  EXPECT_MESSAGE(error(), "times.txt:2: time is not finite");
  folder_.write("times.txt", "0\r\n0.1\r\n0.2\r\n\n\n");  // Windows line ends and trailing blank lines are fine
  EXPECT_EQ(error(), "no error");
}

TEST_F(KittiFolder, BadPoses)
{
  folder_.write("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "poses.txt has 1 poses but there are 3 stereo frames");
  folder_.write("poses.txt", "");
  EXPECT_MESSAGE(error(), "is empty");
  folder_.write("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "poses.txt:2: expected 12 numbers");
  folder_.write("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 nan 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "poses.txt:2: value 8 is not finite");
  folder_.write("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 2 0 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "poses.txt:3: the rotation part is not a rotation matrix");
  folder_.write("poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n\n1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_MESSAGE(error(), "poses.txt:2: blank line");
}

TEST_F(KittiFolder, BadImages)
{
  folder_.write("image_1/000001.png", "this is not a PNG");
  EXPECT_MESSAGE(error(), "cannot read image '" + (folder_ / "image_1/000001.png") + "'");
  writeImage("image_1", 1, cv::Mat(24, 32, CV_8UC1, cv::Scalar(3)));
  writeImage("image_0", 2, cv::Mat(24, 32, CV_16UC1, cv::Scalar(1000)));
  EXPECT_MESSAGE(error(), "is not 8-bit");
  writeImage("image_0", 2, cv::Mat(24, 30, CV_8UC1, cv::Scalar(3)));
  EXPECT_MESSAGE(error(), "is 30x24 but frame 0 is 32x24");
  writeImage("image_0", 2, cv::Mat(24, 32, CV_8UC1, cv::Scalar(3)));
  writeImage("image_1", 2, cv::Mat(20, 32, CV_8UC1, cv::Scalar(3)));
  EXPECT_MESSAGE(error(), "is 32x20 but the left image of the frame is 32x24");
  writeImage("image_1", 2, cv::Mat(24, 32, CV_8UC1, cv::Scalar(3)));
  EXPECT_EQ(error(), "no error");
  folder_.write("image_0/000000.png", "");
  EXPECT_MESSAGE(error(), "cannot read image");  // frame 0 is read by the constructor
}

}  // namespace
}  // namespace msd_vo
