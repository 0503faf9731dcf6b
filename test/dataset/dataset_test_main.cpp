// catkin_add_gtest links gtest without gtest_main on Debian: each test binary brings its main.

#include <gtest/gtest.h>

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
