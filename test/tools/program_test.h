// What the tests of the offline programs share: running a program as a user would and reading
// what it printed, and a fixture with one small synthetic sequence (written by
// make_synthetic_sequence) for all tests of a suite plus a work folder per test.

#ifndef MSD_VO_TEST_TOOLS_PROGRAM_TEST_H
#define MSD_VO_TEST_TOOLS_PROGRAM_TEST_H

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#ifndef MSD_VO_MAKE_SYNTHETIC_SEQUENCE
#error "MSD_VO_MAKE_SYNTHETIC_SEQUENCE must give the path of make_synthetic_sequence (see CMakeLists.txt)"
#endif

namespace msd_vo
{
namespace test
{

/// What a program run produced.
struct ProgramRun
{
  int exit_code = -1;  ///< -1 when a signal ended it
  std::string out;
  std::string err;
};

/// The whole file (empty when it cannot be read).
inline std::string readText(const std::string& path)
{
  std::ifstream file(path, std::ios::binary);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

inline std::vector<std::string> lines(const std::string& text)
{
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    out.push_back(line);
  return out;
}

/// @p s quoted for the shell.
inline std::string quoted(const std::string& s)
{
  std::string out = "'";
  for (char c : s)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Runs `program arguments` through the shell (@p arguments already quoted where needed), its
/// stdout and stderr through the files @p out_path and @p err_path, which are removed afterwards.
inline ProgramRun runProgram(const std::string& program, const std::string& arguments, const std::string& out_path,
                             const std::string& err_path)
{
  const std::string command = program + " " + arguments + " > " + quoted(out_path) + " 2> " + quoted(err_path);
  const int status = std::system(command.c_str());
  ProgramRun result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = readText(out_path);
  result.err = readText(err_path);
  std::error_code ignored;
  std::filesystem::remove(out_path, ignored);
  std::filesystem::remove(err_path, ignored);
  return result;
}

/**
 * One synthetic sequence for all tests of a suite (writing it is the slow part) in a temporary
 * folder, and a work folder per test below it. A suite derives from it and calls
 * writeSequence() from its own SetUpTestSuite().
 */
class SyntheticSequenceTest : public ::testing::Test
{
protected:
  /// Writes the sequence (@p frames of @p width x @p height) into a new folder named after @p suite.
  static void writeSequence(const std::string& suite, int frames, int width, int height)
  {
    root_ = new std::string(
        (std::filesystem::temp_directory_path() / (suite + "_" + std::to_string(::getpid()))).string());
    std::filesystem::remove_all(*root_);
    std::filesystem::create_directories(*root_);
    const std::string command = std::string(MSD_VO_MAKE_SYNTHETIC_SEQUENCE) + " " + quoted(sequence()) +
                                " --frames " + std::to_string(frames) + " --width " + std::to_string(width) +
                                " --height " + std::to_string(height) + " --quiet > " + quoted(*root_ + "/make.log") +
                                " 2>&1";
    sequence_status_ = std::system(command.c_str());
  }

  static void TearDownTestSuite()
  {
    std::error_code ignored;
    std::filesystem::remove_all(*root_, ignored);
    delete root_;
    root_ = nullptr;
  }

  void SetUp() override
  {
    ASSERT_TRUE(WIFEXITED(sequence_status_) && WEXITSTATUS(sequence_status_) == 0)
        << "make_synthetic_sequence failed: " << readText(*root_ + "/make.log");
    work_ = *root_ + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(work_);
  }

  static std::string sequence()
  {
    return *root_ + "/sequence";
  }

  inline static std::string* root_ = nullptr;
  inline static int sequence_status_ = -1;
  std::string work_;
};

}  // namespace test
}  // namespace msd_vo

#endif  // MSD_VO_TEST_TOOLS_PROGRAM_TEST_H
