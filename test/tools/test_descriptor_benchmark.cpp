// Runs the descriptor_benchmark program (the descriptor study) as a user would, on a small
// sequence written by make_synthetic_sequence into a temporary folder: the tables and the plot it
// writes, and its exit codes and messages on bad arguments, a bad folder, a folder without ground
// truth and an output folder it cannot write to.

#include "program_test.h"

#include "msd_vo/core/descriptor_extractor.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#ifndef MSD_VO_DESCRIPTOR_BENCHMARK
#error "MSD_VO_DESCRIPTOR_BENCHMARK must give the path of the descriptor_benchmark program (see CMakeLists.txt)"
#endif

namespace fs = std::filesystem;

namespace
{

constexpr int kFrames = 8;

using msd_vo::test::lines;
using msd_vo::test::ProgramRun;
using msd_vo::test::quoted;
using msd_vo::test::readText;

std::vector<std::string> split(const std::string& line, char separator)
{
  std::vector<std::string> fields;
  std::stringstream in(line);
  std::string field;
  while (std::getline(in, field, separator))
    fields.push_back(field);
  return fields;
}

/// A CSV file as one map (column name -> value) per data row.
std::vector<std::map<std::string, std::string>> readCsv(const std::string& path)
{
  const std::vector<std::string> text = lines(readText(path));
  std::vector<std::map<std::string, std::string>> rows;
  if (text.empty())
    return rows;
  const std::vector<std::string> header = split(text[0], ',');
  for (std::size_t i = 1; i < text.size(); ++i)
  {
    const std::vector<std::string> fields = split(text[i], ',');
    EXPECT_EQ(fields.size(), header.size()) << path << ": " << text[i];
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < std::min(fields.size(), header.size()); ++k)
      row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

class DescriptorBenchmarkProgram : public msd_vo::test::SyntheticSequenceTest
{
protected:
  static void SetUpTestSuite()
  {
    writeSequence("msd_vo_descriptor_benchmark_test", kFrames, 480, 200);
  }

  /// Runs descriptor_benchmark with @p arguments; its output goes next to the work folder.
  ProgramRun run(const std::string& arguments) const
  {
    const std::string out = work_ + "/../" + ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".out";
    return msd_vo::test::runProgram(MSD_VO_DESCRIPTOR_BENCHMARK, arguments, out, out + ".err");
  }

  /// Names of the entries of @p folder, sorted (hidden temporary files included).
  static std::vector<std::string> filesIn(const std::string& folder)
  {
    std::vector<std::string> names;
    if (!fs::is_directory(folder))
      return names;
    for (const auto& entry : fs::directory_iterator(folder))
      names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }
};

TEST_F(DescriptorBenchmarkProgram, HelpPrintsUsageAndExitsZero)
{
  const ProgramRun r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("Usage: descriptor_benchmark SEQUENCE_DIR --output-dir DIR"), std::string::npos) << r.out;
  for (const char* option : { "--descriptors", "--config", "--set", "--tolerance-px" })
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  EXPECT_EQ(r.err, "");
}

TEST_F(DescriptorBenchmarkProgram, BadArgumentsExitTwo)
{
  const std::string out = work_ + "/out";
  const std::string base = quoted(sequence()) + " --output-dir " + quoted(out);
  ProgramRun r = run(quoted(sequence()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--output-dir DIR is required"), std::string::npos) << r.err;

  r = run(base + " --descriptors msd,brisk");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("brisk"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("gsurf"), std::string::npos) << "the message lists the valid names: " << r.err;

  for (const std::string& extra : { std::string("--tolerance-px 0"), std::string("--tolerance-px -1"),
                                    std::string("--descriptors msd,msd"), std::string("--set matcher/ratio=2"),
                                    std::string("--set matcher/rato=0.8"), std::string("--frames 1"),
                                    std::string("--bogus") })
  {
    r = run(base + " " + extra);
    EXPECT_EQ(r.exit_code, 2) << extra << ": " << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << extra << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(DescriptorBenchmarkProgram, MissingFolderExitsOneNamingIt)
{
  const std::string out = work_ + "/out";
  const ProgramRun r = run(quoted(work_ + "/no_such_sequence") + " --output-dir " + quoted(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("no_such_sequence"), std::string::npos) << r.err;
  EXPECT_TRUE(filesIn(out).empty());
}

TEST_F(DescriptorBenchmarkProgram, NoGroundTruthExitsOneSayingSo)
{
  const std::string copy = work_ + "/sequence";
  fs::copy(sequence(), copy, fs::copy_options::recursive);
  fs::remove(copy + "/poses.txt");
  const std::string out = work_ + "/out";
  const ProgramRun r = run(quoted(copy) + " --output-dir " + quoted(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("poses.txt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ground-truth"), std::string::npos) << r.err;
  EXPECT_TRUE(filesIn(out).empty());
}

TEST_F(DescriptorBenchmarkProgram, UnwritableOutputFolderExitsOne)
{
  // A regular file where the folder should be (the tests may run as root: no permission tricks).
  const std::string blocker = work_ + "/a_file";
  std::ofstream(blocker) << "not a folder\n";
  const ProgramRun r = run(quoted(sequence()) + " --quiet --output-dir " + quoted(blocker + "/out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(blocker), std::string::npos) << r.err;
  EXPECT_EQ(filesIn(work_), std::vector<std::string>{ "a_file" });
}

TEST_F(DescriptorBenchmarkProgram, WritesTheTablesAndThePlot)
{
  const std::string out = work_ + "/out";
  const ProgramRun r = run(quoted(sequence()) + " --output-dir " + quoted(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(filesIn(out), (std::vector<std::string>{ "fig3_msd_scales.png", "fig3_scales.csv", "table1.csv",
                                                     "table1.md", "table2.csv", "table2.md" }));
  EXPECT_NE(r.err.find("precision pass"), std::string::npos) << "progress goes to stderr: " << r.err;

  // Table I: one row per descriptor in the order asked, AP a fraction, times and errors finite.
  const auto table1 = readCsv(out + "/table1.csv");
  std::vector<std::string> types;
  for (const msd_vo::DescriptorType type : msd_vo::availableDescriptorTypes())
    types.push_back(msd_vo::toString(type));
  ASSERT_EQ(table1.size(), types.size());
  for (std::size_t i = 0; i < table1.size(); ++i)
  {
    const auto& row = table1[i];
    EXPECT_EQ(row.at("type"), types[i]);
    const double ap = std::stod(row.at("ap"));
    EXPECT_GE(ap, 0.0) << row.at("descriptor");
    EXPECT_LE(ap, 1.0) << row.at("descriptor");
    EXPECT_GT(std::stod(row.at("apt_ms")), 0.0) << row.at("descriptor");
    EXPECT_GT(std::stoi(row.at("counted")), 0) << row.at("descriptor");
    EXPECT_EQ(std::stoi(row.at("precision_frames")), kFrames - 1) << row.at("descriptor");
    EXPECT_GE(std::stod(row.at("t_err_percent")), 0.0) << row.at("descriptor");
  }
  EXPECT_EQ(table1[0].at("descriptor"), "MSD-108");
  // Where this build has no SIFT, Table I says why its row is missing.
  if (!msd_vo::siftUnavailableReason().empty())
  {
    EXPECT_NE(readText(out + "/table1.md").find("SIFT is left out: "), std::string::npos) << readText(out + "/table1.md");
  }
  // The synthetic street is well textured and the ground truth exact: MSD's nearest neighbour is
  // right for nearly all queries (0.997 here). With the motion inverted, it drops to 0.50.
  EXPECT_GT(std::stod(table1[0].at("ap")), 0.9) << readText(out + "/table1.csv");

  // Table II: a row per descriptor, stage times that add up to no more than the total.
  const auto table2 = readCsv(out + "/table2.csv");
  ASSERT_EQ(table2.size(), types.size());
  for (const auto& row : table2)
  {
    double stages = 0.0;
    for (const char* key : { "corners_mean_ms", "descriptor_mean_ms", "matching_mean_ms", "motion_estimation_mean_ms" })
    {
      EXPECT_GE(std::stod(row.at(key)), 0.0) << key;
      stages += std::stod(row.at(key));
    }
    EXPECT_LE(stages, std::stod(row.at("total_mean_ms")) * 1.001 + 0.01) << row.at("descriptor");
  }

  // Fig. 3: 2, 3, 4 scales x 9 factors; 3 scales at f = 1.7 is the default 9, 15, 25.
  const auto fig3 = readCsv(out + "/fig3_scales.csv");
  EXPECT_EQ(fig3.size(), 27u);
  bool default_found = false;
  for (const auto& row : fig3)
  {
    const double ap = std::stod(row.at("ap"));
    EXPECT_GE(ap, 0.0);
    EXPECT_LE(ap, 1.0);
    EXPECT_EQ(std::stoi(row.at("dimension")), std::stoi(row.at("scales")) * 36);
    if (row.at("scales") == "3" && row.at("factor") == "1.7")
    {
      default_found = true;
      EXPECT_EQ(row.at("patch_sizes"), "9 15 25");
      EXPECT_EQ(row.at("ap"), table1[0].at("ap")) << "the same descriptor on the same queries";
    }
  }
  EXPECT_TRUE(default_found);
  const cv::Mat plot = cv::imread(out + "/fig3_msd_scales.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(plot.empty());
  EXPECT_EQ(plot.cols, 960);
  EXPECT_EQ(plot.rows, 640);

  // The Markdown tables are printed and state the rule.
  EXPECT_NE(r.out.find("# Table I"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("# Table II"), std::string::npos) << r.out;
  EXPECT_NE(readText(out + "/table1.md").find("AP rule."), std::string::npos);
  EXPECT_NE(readText(out + "/table1.md").find("| MSD-108 | 108 |"), std::string::npos);
}

TEST_F(DescriptorBenchmarkProgram, DescriptorSubsetAndNoFig3)
{
  const std::string out = work_ + "/out";
  const ProgramRun r =
      run(quoted(sequence()) + " --quiet --no-fig3 --descriptors orb,msd --frames 4 --output-dir " + quoted(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(filesIn(out), (std::vector<std::string>{ "table1.csv", "table1.md", "table2.csv", "table2.md" }));
  const auto table1 = readCsv(out + "/table1.csv");
  ASSERT_EQ(table1.size(), 2u);
  EXPECT_EQ(table1[0].at("descriptor"), "ORB");
  EXPECT_EQ(table1[1].at("descriptor"), "MSD-108");
  EXPECT_EQ(std::stoi(table1[1].at("precision_frames")), 3);
}

}  // namespace

// catkin_add_gtest links gtest without gtest_main on Debian.
int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
