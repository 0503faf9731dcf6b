#include "msd_vo/dataset/atomic_file.h"
#include "msd_vo/dataset/pose_file.h"

#include "temporary_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace msd_vo
{
namespace
{

std::string contentsOf(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<Eigen::Isometry3d> randomPoses(std::size_t count, std::uint32_t seed)
{
  std::mt19937 engine(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Eigen::Isometry3d> poses;
  for (std::size_t i = 0; i < count; ++i)
  {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    const Eigen::Quaterniond rotation(unit(engine), unit(engine), unit(engine), unit(engine));
    pose.linear() = rotation.normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(unit(engine), unit(engine), unit(engine)) * 1000.0;
    poses.push_back(pose);
  }
  return poses;
}

TEST(PoseFile, RoundTripIsExact)
{
  test::TemporaryFolder folder;
  const std::vector<Eigen::Isometry3d> poses = randomPoses(50, 7);
  writePoseFile(folder / "poses.txt", poses);
  const std::vector<Eigen::Isometry3d> back = readPoseFile(folder / "poses.txt");
  ASSERT_EQ(back.size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i)
  {
    EXPECT_LE((back[i].matrix() - poses[i].matrix()).cwiseAbs().maxCoeff(), 1e-9) << "pose " << i;
    EXPECT_TRUE(back[i].matrix() == poses[i].matrix()) << "pose " << i << " is not read back bit for bit";
  }
  EXPECT_EQ(folder.entries(), 1u) << "a temporary file was left behind";
}

TEST(PoseFile, FormatIsKittiLike)
{
  test::TemporaryFolder folder;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.5, -2.0, 12.25);
  writePoseFile(folder / "poses.txt", { pose });
  EXPECT_EQ(contentsOf(folder / "poses.txt"),
            "1e+00 0e+00 0e+00 5e-01 0e+00 1e+00 0e+00 -2e+00 0e+00 0e+00 1e+00 1.225e+01\n");
}

TEST(PoseFile, AcceptsTrailingBlankLinesCarriageReturnsAndPlusSigns)
{
  test::TemporaryFolder folder;
  const std::string path =
      folder.write("poses.txt", "+1.0 0 0 1e-60 0 1 0 0 0 0 1 +2\r\n1 0 0 0 0 1 0 0 0 0 1 0\n\n  \n");
  const std::vector<Eigen::Isometry3d> poses = readPoseFile(path);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_DOUBLE_EQ(poses[0].translation().z(), 2.0);
}

TEST(PoseFile, ReadErrorsNameFileAndLine)
{
  test::TemporaryFolder folder;
  const auto message = [](const std::string& path) {
    try
    {
      readPoseFile(path);
    }
    catch (const std::runtime_error& e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(folder / "missing.txt").find("missing.txt': the file does not exist"), std::string::npos);
  const std::string bad = folder.write("bad.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 -1 0 0 0 0 1 0\n");
  EXPECT_NE(message(bad).find("bad.txt:2: the rotation part is not a rotation matrix"), std::string::npos)
      << message(bad);  // det = -1: a reflection
}

TEST(PoseFile, WriterIntoMissingFolderFailsCleanly)
{
  test::TemporaryFolder folder;
  try
  {
    writePoseFile(folder / "no_such_folder/poses.txt", randomPoses(3, 1));
    FAIL() << "writing into a missing folder succeeded";
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_NE(std::string(e.what()).find("no_such_folder"), std::string::npos) << e.what();
  }
  EXPECT_EQ(folder.entries(), 0u);
}

TEST(AtomicFile, NothingAppearsUntilCommit)
{
  test::TemporaryFolder folder;
  const std::string path = folder / "out.csv";
  {
    AtomicFile file(path);
    file.stream() << "a,b\n";
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(std::filesystem::exists(file.temporaryPath()));
    EXPECT_EQ(std::filesystem::path(file.temporaryPath()).parent_path(), std::filesystem::path(folder.path()));
  }  // not committed: as if an exception had left the scope
  EXPECT_EQ(folder.entries(), 0u);
  {
    AtomicFile file(path);
    file.stream() << "a,b\n1,2\n";
    file.commit();
    EXPECT_THROW(file.commit(), std::runtime_error);
  }
  EXPECT_EQ(contentsOf(path), "a,b\n1,2\n");
  EXPECT_EQ(folder.entries(), 1u);
}

TEST(AtomicFile, ReplacesAnExistingFileWholeOrNotAtAll)
{
  test::TemporaryFolder folder;
  const std::string path = folder.write("plot.png", "old");
  EXPECT_THROW(writeFileAtomically(path, [](const std::string& temporary) {
                 std::ofstream(temporary) << "half";
                 return false;  // the writer failed
               }),
               std::runtime_error);
  EXPECT_THROW(writeFileAtomically(path, [](const std::string& temporary) -> bool {
                 std::ofstream(temporary) << "half";
                 throw std::runtime_error("encoder crashed");
               }),
               std::runtime_error);
  EXPECT_EQ(contentsOf(path), "old");
  EXPECT_EQ(folder.entries(), 1u);
  writeFileAtomically(path, [](const std::string& temporary) {
    EXPECT_EQ(std::filesystem::path(temporary).extension(), ".png") << "the extension picks cv::imwrite's format";
    std::ofstream(temporary) << "new";
    return true;
  });
  EXPECT_EQ(contentsOf(path), "new");
  EXPECT_EQ(folder.entries(), 1u);
  EXPECT_THROW(writeFileAtomically(folder / "missing/plot.png", [](const std::string&) { return true; }),
               std::runtime_error);
}

TEST(ParseNumbers, ReportsTheBadToken)
{
  EXPECT_EQ(parseNumbers("  1 -2.5e3\t+4 ", "x").size(), 3u);
  try
  {
    parseNumbers("1 2,5 3", "file.txt:7");
    FAIL();
  }
  catch (const std::runtime_error& e)
  {
    EXPECT_STREQ(e.what(), "file.txt:7: '2,5' is not a number");
  }
}

}  // namespace
}  // namespace msd_vo
