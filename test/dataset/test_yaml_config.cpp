// YAML parameter files and command-line overrides (yaml_config.h), and the shipped
// config/msd_vo.yaml against the built-in defaults.

#include "msd_vo/dataset/yaml_config.h"

#include "msd_vo/core/parameters.h"
#include "temporary_folder.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef MSD_VO_SOURCE_DIR
#error "MSD_VO_SOURCE_DIR must name the package source folder (see CMakeLists.txt)"
#endif

namespace msd_vo
{
namespace
{

const std::string kShippedConfig = std::string(MSD_VO_SOURCE_DIR) + "/config/msd_vo.yaml";

/// Every parameter as "name: value" with doubles printed to round-trip (formatParameters rounds
/// to 6 digits, which would hide e.g. 1e-8 vs 1.0000001e-8).
class ExactPrinter : public ParameterVisitor
{
public:
  void visit(const std::string& name, bool& value, const char*) override
  {
    out << name << ": " << value << "\n";
  }
  void visit(const std::string& name, int& value, const char*) override
  {
    out << name << ": " << value << "\n";
  }
  void visit(const std::string& name, unsigned int& value, const char*) override
  {
    out << name << ": " << value << "\n";
  }
  void visit(const std::string& name, double& value, const char*) override
  {
    out << name << ": " << std::setprecision(17) << value << "\n";
  }
  void visit(const std::string& name, std::vector<int>& value, const char*) override
  {
    out << name << ":";
    for (int v : value)
      out << " " << v;
    out << "\n";
  }
  void visit(const std::string& name, std::string& value, const char*) override
  {
    out << name << ": '" << value << "'\n";
  }
  std::ostringstream out;
};

std::string exact(StereoOdometryParams params)
{
  ExactPrinter printer;
  visitParameters(params, printer);
  return printer.out.str();
}

/// The message of the std::runtime_error that @p f throws ("" when it throws none).
template <typename F>
std::string errorOf(F f)
{
  try
  {
    f();
  }
  catch (const std::runtime_error& e)
  {
    return e.what();
  }
  return "";
}

std::string loadError(const test::TemporaryFolder& folder, const std::string& contents)
{
  const std::string path = folder.write("params.yaml", contents);
  StereoOdometryParams params;
  return errorOf([&] { loadParametersFromYaml(path, params); });
}

std::string overrideError(const std::string& entry)
{
  StereoOdometryParams params;
  return errorOf([&] { applyParameterOverrides({ entry }, params); });
}

bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

TEST(ShippedConfig, EqualsTheBuiltInDefaults)
{
  // A parameter the file does not mention keeps its default here: ListsEveryParameter checks
  // that none is missing.
  StereoOdometryParams loaded;
  ASSERT_NO_THROW(loadParametersFromYaml(kShippedConfig, loaded));
  EXPECT_EQ(formatParameters(loaded), formatParameters(StereoOdometryParams()));
  EXPECT_EQ(exact(loaded), exact(StereoOdometryParams()));
  EXPECT_EQ(loaded.validate(), "");
}

TEST(ShippedConfig, ListsEveryParameter)
{
  // The loader's error messages send users to this file for the known names.
  std::ifstream file(kShippedConfig);
  ASSERT_TRUE(file.good()) << kShippedConfig;
  std::stringstream text;
  text << file.rdbuf();
  std::string section;
  std::vector<std::string> listed;
  std::string line;
  const std::regex section_line(R"(^([a-z_]+):\s*(#.*)?$)");
  const std::regex field_line(R"(^\s+([a-z_]+):.*$)");
  while (std::getline(text, line))
  {
    std::smatch m;
    if (std::regex_match(line, m, section_line))
      section = m[1];
    else if (std::regex_match(line, m, field_line))
      listed.push_back(section + "/" + m[1].str());
  }
  for (const std::string& name : parameterNames())
    EXPECT_TRUE(std::find(listed.begin(), listed.end(), name) != listed.end())
        << name << " is missing from " << kShippedConfig;
}

TEST(LoadParameters, ReadsSectionsFlatNamesAndKeepsTheRest)
{
  test::TemporaryFolder folder;
  const std::string path = folder.write("params.yaml",
                                        "# comment\n"
                                        "detector:\n"
                                        "  fast_threshold: 25\n"
                                        "  nonmax_suppression: false\n"
                                        "descriptor:\n"
                                        "  patch_sizes: [7, 13, 21]\n"
                                        "bucketing/max_per_bucket: 3\n"
                                        "matcher:\n"
                                        "  seed: 7\n"
                                        "estimator: {inlier_threshold_px: 1.5}\n"
                                        "ros:\n"
                                        "  publish_tf: false\n"
                                        "  anything_goes: [1, 2]\n");
  StereoOdometryParams params;
  params.odometry.min_matches = 33;  // not in the file: must stay
  loadParametersFromYaml(path, params);
  StereoOdometryParams expected;
  expected.detector.fast_threshold = 25;
  expected.detector.nonmax_suppression = false;
  expected.descriptor.patch_sizes = { 7, 13, 21 };
  expected.bucketing.max_per_bucket = 3;
  expected.matcher.seed = 7;
  expected.estimator.inlier_threshold_px = 1.5;
  expected.odometry.min_matches = 33;
  EXPECT_EQ(exact(params), exact(expected));
}

TEST(LoadParameters, FlatNameNextToItsSectionIsNotLost)
{
  // "matcher/ratio" given flat while a matcher section exists too: it is a known name (so no
  // error), and must then be applied, not dropped silently.
  test::TemporaryFolder folder;
  const std::string path = folder.write("params.yaml", "matcher/ratio: 0.75\nmatcher:\n  seed: 7\n");
  StereoOdometryParams params;
  loadParametersFromYaml(path, params);
  EXPECT_EQ(params.matcher.seed, 7u);
  EXPECT_DOUBLE_EQ(params.matcher.ratio, 0.75);
}

TEST(LoadParameters, EmptyFileChangesNothing)
{
  test::TemporaryFolder folder;
  const std::string path = folder.write("empty.yaml", "# nothing here\n");
  StereoOdometryParams params;
  params.matcher.knn = 5;
  loadParametersFromYaml(path, params);
  StereoOdometryParams expected;
  expected.matcher.knn = 5;
  EXPECT_EQ(exact(params), exact(expected));
}

TEST(LoadParameters, UnknownParameterThrowsNamingFileAndName)
{
  test::TemporaryFolder folder;
  std::string why = loadError(folder, "detector:\n  fast_treshold: 20\n");
  EXPECT_TRUE(contains(why, folder / "params.yaml")) << why;
  EXPECT_TRUE(contains(why, "detector/fast_treshold")) << why;

  why = loadError(folder, "detektor:\n  fast_threshold: 20\n");
  EXPECT_TRUE(contains(why, "detektor/fast_threshold")) << why;

  why = loadError(folder, "min_matches: 20\n");  // a field without its section
  EXPECT_TRUE(contains(why, folder / "params.yaml")) << why;
  EXPECT_TRUE(contains(why, "min_matches")) << why;
}

TEST(LoadParameters, WrongTypeThrowsNamingFileAndParameter)
{
  test::TemporaryFolder folder;
  const struct
  {
    const char* yaml;
    const char* name;
  } cases[] = {
    { "matcher:\n  knn: many\n", "matcher/knn" },
    { "matcher:\n  knn: 2.5\n", "matcher/knn" },
    { "matcher:\n  ratio: [0.8]\n", "matcher/ratio" },
    { "matcher:\n  mutual_check: 3\n", "matcher/mutual_check" },
    { "matcher:\n  seed: -1\n", "matcher/seed" },
    { "descriptor:\n  patch_sizes: 9\n", "descriptor/patch_sizes" },
    { "descriptor:\n  patch_sizes: [9, x, 25]\n", "descriptor/patch_sizes" },
    { "odometry:\n  failure_variance: {a: 1}\n", "odometry/failure_variance" },
  };
  for (const auto& c : cases)
  {
    const std::string why = loadError(folder, c.yaml);
    EXPECT_TRUE(contains(why, folder / "params.yaml")) << c.yaml << " -> '" << why << "'";
    EXPECT_TRUE(contains(why, c.name)) << c.yaml << " -> '" << why << "'";
  }
}

TEST(LoadParameters, UnreadableFileThrowsNamingIt)
{
  test::TemporaryFolder folder;
  const std::string missing = folder / "no_such_file.yaml";
  StereoOdometryParams params;
  const std::string why = errorOf([&] { loadParametersFromYaml(missing, params); });
  EXPECT_TRUE(contains(why, missing)) << why;
  // A folder is not a file either.
  const std::string folder_error = errorOf([&] { loadParametersFromYaml(folder.path(), params); });
  EXPECT_TRUE(contains(folder_error, folder.path())) << folder_error;
}

TEST(LoadParameters, InvalidYamlThrowsNamingTheFile)
{
  test::TemporaryFolder folder;
  for (const char* yaml : { "detector: [1, 2\n", "detector:\n  fast_threshold: 1\n bad indent: 2\n", "- 1\n- 2\n",
                            "just a string\n" })
  {
    const std::string why = loadError(folder, yaml);
    EXPECT_TRUE(contains(why, folder / "params.yaml")) << yaml << " -> '" << why << "'";
  }
}

TEST(LoadParameters, FailedLoadIsNotHalfApplied)
{
  // Unknown names are checked before any value is read.
  test::TemporaryFolder folder;
  const std::string path = folder.write("params.yaml", "detector:\n  fast_threshold: 5\n  bogus: 1\n");
  StereoOdometryParams params;
  EXPECT_THROW(loadParametersFromYaml(path, params), std::runtime_error);
  EXPECT_EQ(exact(params), exact(StereoOdometryParams()));
}

TEST(ParameterOverrides, ApplyInOrder)
{
  StereoOdometryParams params;
  applyParameterOverrides({ "matcher/ratio=0.8", "descriptor/patch_sizes=[7, 13, 21]",
                            "detector/nonmax_suppression=false", "matcher/seed=9", "matcher/knn=4",
                            "matcher/knn=6" },
                          params);
  StereoOdometryParams expected;
  expected.matcher.ratio = 0.8;
  expected.descriptor.patch_sizes = { 7, 13, 21 };
  expected.detector.nonmax_suppression = false;
  expected.matcher.seed = 9;
  expected.matcher.knn = 6;
  EXPECT_EQ(exact(params), exact(expected));

  applyParameterOverrides({}, params);
  EXPECT_EQ(exact(params), exact(expected));
}

TEST(ParameterOverrides, MalformedOnesThrowNamingTheEntry)
{
  for (const char* entry : { "matcher/ratio", "=0.8", "matcher/ratio0.8", "matcher/nope=1", "ratio=0.8",
                             "matcher/knn=abc", "matcher/knn=[1,", "matcher/ratio=", "matcher/mutual_check=maybe" })
  {
    const std::string why = overrideError(entry);
    EXPECT_TRUE(contains(why, entry)) << entry << " -> '" << why << "'";
  }
}

TEST(ParameterNames, AreUniqueAndSectioned)
{
  const std::vector<std::string> names = parameterNames();
  std::vector<std::string> sorted = names;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::adjacent_find(sorted.begin(), sorted.end()), sorted.end());
  const std::regex form(
      R"((detector|descriptor|matcher|bucketing|refinement|estimator|odometry|window|imu)/[a-z0-9_]+)");
  for (const std::string& name : names)
    EXPECT_TRUE(std::regex_match(name, form)) << name;
}

/// Changes every parameter: numbers to awkward values (many digits, tiny, huge), flags flipped.
class Perturber : public ParameterVisitor
{
public:
  void visit(const std::string&, bool& value, const char*) override
  {
    value = !value;
  }
  void visit(const std::string&, int& value, const char*) override
  {
    value = value * 3 + 7;
  }
  void visit(const std::string&, unsigned int& value, const char*) override
  {
    value = value * 3 + 4000000000u;  // above INT_MAX
  }
  void visit(const std::string&, double& value, const char*) override
  {
    static const double awkward[] = { 0.1 + 0.2, 1e-8, 1.0 / 3.0, 12345678.9, 2.5e-300, 7.0, -0.0625 };
    value = awkward[count_++ % 7];
  }
  void visit(const std::string&, std::vector<int>& value, const char*) override
  {
    value = { 5, 11, 31, 45 };
  }
  void visit(const std::string&, std::string& value, const char*) override
  {
    value = value == "sift" ? "orb" : "sift";
  }

private:
  int count_ = 0;
};

TEST(FormatParameters, ReadsBackExactly)
{
  // The printout is what kitti_odometry --print-config writes and what the shipped file is made
  // from: loading it must give the same parameters to the last bit, with or without comments.
  StereoOdometryParams changed;
  Perturber perturber;
  visitParameters(changed, perturber);
  ASSERT_NE(exact(changed), exact(StereoOdometryParams()));
  test::TemporaryFolder folder;
  for (const StereoOdometryParams& params : { StereoOdometryParams(), changed })
  {
    for (bool with_descriptions : { false, true })
    {
      const std::string path = folder.write("printed.yaml", formatParameters(params, with_descriptions));
      StereoOdometryParams loaded;
      ASSERT_NO_THROW(loadParametersFromYaml(path, loaded)) << formatParameters(params, with_descriptions);
      EXPECT_EQ(exact(loaded), exact(params)) << formatParameters(params, with_descriptions);
    }
  }
}

TEST(ShippedConfig, IsThePrintoutOfTheDefaults)
{
  // Below its header comment, the shipped file is formatParameters(defaults, true) verbatim (it says
  // to regenerate it with kitti_odometry --print-config), descriptions included.
  std::ifstream file(kShippedConfig);
  ASSERT_TRUE(file.good()) << kShippedConfig;
  std::stringstream text;
  text << file.rdbuf();
  std::string body = text.str();
  while (!body.empty() && (body[0] == '#' || body[0] == '\n'))
    body.erase(0, body[0] == '#' ? body.find('\n') + 1 : 1);
  EXPECT_EQ(body, formatParameters(StereoOdometryParams(), true));
}

}  // namespace
}  // namespace msd_vo

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
