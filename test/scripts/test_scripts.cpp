// Runs the repository's shell checks (test/scripts/*.sh) as gtests, so that catkin's run_tests
// counts them: each script prints one line per check and exits non-zero when one fails (77: the
// check cannot run here, reported as skipped).

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

namespace
{

struct ScriptRun
{
  int code = -1;
  std::string output;
};

ScriptRun runScript(const std::string& name, const std::string& arguments = "")
{
  const std::string command =
      "PATH=/usr/bin:$PATH bash '" MSD_VO_SOURCE_DIR "/test/scripts/" + name + "' " + arguments + " 2>&1 < /dev/null";
  ScriptRun run;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe)
  {
    run.output = "popen failed for " + command;
    return run;
  }
  std::array<char, 4096> buffer{};
  std::size_t read = 0;
  while ((read = std::fread(buffer.data(), 1, buffer.size(), pipe.get())) > 0)
    run.output.append(buffer.data(), read);
  const int status = pclose(pipe.release());
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

TEST(Scripts, RosdepKeysOfPackageXmlAreTheDebianInstallList)
{
  const ScriptRun run = runScript("test_dependency_keys.sh");
  std::cout << run.output;
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("OK: "), std::string::npos) << run.output;
}

TEST(Scripts, FusionExampleLaunchLoadsWithTheGuidesParameters)
{
  const ScriptRun run = runScript("test_launch_examples.sh");
  if (run.code == 77)
    GTEST_SKIP() << run.output;
  EXPECT_EQ(run.code, 0) << run.output;
}

TEST(Scripts, RectifyLaunchPutsTheRectifiersIntoTheOdometrysManager)
{
  const ScriptRun run = runScript("test_launch_rectify.sh");
  if (run.code == 77)
    GTEST_SKIP() << run.output;
  std::cout << run.output;
  EXPECT_EQ(run.code, 0) << run.output;
}

TEST(Scripts, PythonFilesParseWithPython38)
{
  const ScriptRun run = runScript("test_python_versions.sh");
  std::cout << run.output;
  EXPECT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("ok: scripts/odometry_to_kitti.py"), std::string::npos) << run.output;
}

/// One check of test_platform_args.sh (scripts/test_platform's argument handling and refusals;
/// no chroot is built).
void expectPlatformCheckPasses(const std::string& check)
{
  const ScriptRun run = runScript("test_platform_args.sh", check);
  std::cout << run.output;
  if (run.code == 77)
    GTEST_SKIP() << run.output;
  EXPECT_EQ(run.code, 0) << run.output;
}

TEST(TestPlatformArgs, HelpPrintsUsageAndExitsZero)
{
  expectPlatformCheckPasses("help");
}

TEST(TestPlatformArgs, UnknownDistIsAUsageError)
{
  expectPlatformCheckPasses("unknown_dist");
}

TEST(TestPlatformArgs, BadOptionIsAUsageError)
{
  expectPlatformCheckPasses("bad_option");
}

TEST(TestPlatformArgs, RefusesToRunWithoutRoot)
{
  expectPlatformCheckPasses("non_root");
}

TEST(TestPlatformArgs, UnreachableMirrorFailsFastWithOneLine)
{
  expectPlatformCheckPasses("unreachable_mirror");
}

TEST(TestPlatformArgs, NoSpaceFailsWithOneLineAndNoMount)
{
  expectPlatformCheckPasses("no_space");
}

}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
