// The core layer sees OpenCV, Eigen and the standard library only. Its CMake target has no ROS
// include path and links with --no-undefined, but on Debian the ROS headers live in
// /usr/include, where any target finds them: this test reads the core's sources and fails on an
// include of ROS, of a message package, or of an upper layer of msd_vo.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace
{

std::vector<std::filesystem::path> sourcesUnder(const std::filesystem::path& folder)
{
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(folder))
  {
    const std::string extension = entry.path().extension().string();
    if (entry.is_regular_file() && (extension == ".h" || extension == ".hpp" || extension == ".cpp"))
      files.push_back(entry.path());
  }
  return files;
}

/// Includes of @p file matching @p forbidden, as "file:line: text".
std::vector<std::string> forbiddenIncludes(const std::filesystem::path& file, const std::regex& forbidden)
{
  std::vector<std::string> found;
  std::ifstream in(file);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number)
  {
    if (std::regex_search(line, forbidden))
      found.push_back(file.string() + ":" + std::to_string(number) + ": " + line);
  }
  return found;
}

const std::regex& rosOrUpperLayer()
{
  static const std::regex pattern(
      R"(^\s*#\s*include\s*[<"](ros/|rosbag/|nodelet/|pluginlib/|tf2|tf/|cv_bridge/|image_transport/|)"
      R"(image_geometry/|message_filters/|dynamic_reconfigure/|[a-z_]+_msgs/|std_srvs/|yaml-cpp/|)"
      R"(msd_vo/(dataset|eval|ros)/))");
  return pattern;
}

TEST(Layering, CoreIncludesNeitherRosNorUpperLayers)
{
  const std::filesystem::path root(MSD_VO_SOURCE_DIR);
  std::vector<std::filesystem::path> files = sourcesUnder(root / "src" / "core");
  const std::vector<std::filesystem::path> headers = sourcesUnder(root / "include" / "msd_vo" / "core");
  files.insert(files.end(), headers.begin(), headers.end());
  ASSERT_GE(files.size(), 10u) << "the core's sources were not found under " << root;
  for (const auto& file : files)
  {
    for (const std::string& hit : forbiddenIncludes(file, rosOrUpperLayer()))
      ADD_FAILURE() << "the core must not include this: " << hit;
  }
}

TEST(Layering, PatternCatchesWhatItShould)
{
  // The check itself: it must fire on these and not on the core's own includes.
  for (const char* bad : { "#include <ros/ros.h>", "#include <sensor_msgs/Image.h>", " # include \"tf2_ros/buffer.h\"",
                           "#include \"msd_vo/dataset/kitti_sequence.h\"", "#include <yaml-cpp/yaml.h>" })
    EXPECT_TRUE(std::regex_search(std::string(bad), rosOrUpperLayer())) << bad;
  for (const char* good : { "#include \"msd_vo/core/stereo_camera.h\"", "#include <opencv2/core.hpp>",
                            "#include <Eigen/Core>", "// see ros/ros.h" })
    EXPECT_FALSE(std::regex_search(std::string(good), rosOrUpperLayer())) << good;
}

}  // namespace

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
