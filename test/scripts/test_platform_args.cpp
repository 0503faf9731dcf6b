// Runs test/scripts/test_platform_args.sh (scripts/test_platform's argument handling and
// refusals; no chroot is built) inside the gtest suite, one test per check, so that
// catkin_make run_tests writes a JUnit result for it and catkin_test_results counts each check.
// A check the script skips (exit 77: no_space without root) is reported as skipped.

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <string>

#ifndef MSD_VO_SOURCE_DIR
#error "MSD_VO_SOURCE_DIR must give the package's source folder (see CMakeLists.txt)"
#endif

namespace
{

struct CheckRun
{
  int exit_code = -1;  ///< -1 when the script could not be started or a signal ended it
  std::string output;  ///< stdout and stderr
};

CheckRun runCheck(const std::string& check)
{
  const std::string command =
      "bash '" MSD_VO_SOURCE_DIR "/test/scripts/test_platform_args.sh' " + check + " 2>&1 < /dev/null";
  CheckRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr)
    return run;
  char buffer[4096];
  std::size_t count = 0;
  while ((count = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0)
    run.output.append(buffer, count);
  const int status = pclose(pipe);
  run.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  return run;
}

void expectCheckPasses(const std::string& check)
{
  const CheckRun run = runCheck(check);
  // the script's own lines, in the test's log
  std::printf("%s", run.output.c_str());
  if (run.exit_code == 77)
    GTEST_SKIP() << run.output;
  EXPECT_EQ(run.exit_code, 0) << run.output;
}

}  // namespace

TEST(TestPlatformArgs, HelpPrintsUsageAndExitsZero)
{
  expectCheckPasses("help");
}

TEST(TestPlatformArgs, UnknownDistIsAUsageError)
{
  expectCheckPasses("unknown_dist");
}

TEST(TestPlatformArgs, BadOptionIsAUsageError)
{
  expectCheckPasses("bad_option");
}

TEST(TestPlatformArgs, RefusesToRunWithoutRoot)
{
  expectCheckPasses("non_root");
}

TEST(TestPlatformArgs, UnreachableMirrorFailsFastWithOneLine)
{
  expectCheckPasses("unreachable_mirror");
}

TEST(TestPlatformArgs, NoSpaceFailsWithOneLineAndNoMount)
{
  expectCheckPasses("no_space");
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
