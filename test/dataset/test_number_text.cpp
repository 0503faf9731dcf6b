#include "msd_vo/dataset/number_text.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <clocale>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#if __has_include(<charconv>)
#include <charconv>
#endif

namespace msd_vo
{
namespace
{

std::string shortest(double value)
{
  std::string text;
  appendShortestScientific(text, value);
  return text;
}

bool parses(const std::string& text, double& value)
{
  return parseDouble(text.data(), text.data() + text.size(), value);
}

/// Doubles of every magnitude, denormals included, from a fixed seed.
std::vector<double> randomDoubles(std::size_t count)
{
  std::mt19937_64 engine(7);
  std::vector<double> values;
  while (values.size() < count)
  {
    const std::uint64_t bits = engine();
    double value = 0.0;
    std::memcpy(&value, &bits, sizeof(value));
    if (std::isfinite(value))
    {
      values.push_back(value);
    }
  }
  return values;
}

TEST(NumberText, ShortestScientificHasTheFewestDigitsThatReadBack)
{
  EXPECT_EQ(shortest(0.0), "0e+00");
  EXPECT_EQ(shortest(1.0), "1e+00");
  EXPECT_EQ(shortest(1.5), "1.5e+00");
  EXPECT_EQ(shortest(0.1), "1e-01");
  EXPECT_EQ(shortest(-721.5377), "-7.215377e+02");
  EXPECT_EQ(shortest(1.0 / 3.0), "3.333333333333333e-01");
  EXPECT_EQ(shortest(0.1 + 0.2), "3.0000000000000004e-01");
  EXPECT_EQ(shortest(std::numeric_limits<double>::denorm_min()), "5e-324");
  EXPECT_EQ(shortest(DBL_MAX), "1.7976931348623157e+308");
  EXPECT_EQ(shortest(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(shortest(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(NumberText, ShortestScientificReadsBackExactly)
{
  for (double value : randomDoubles(20000))
  {
    const std::string text = shortest(value);
    double back = 0.0;
    ASSERT_TRUE(parses(text, back)) << text;
    ASSERT_EQ(back, value) << text;
  }
}

#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
// Where the standard library has floating-point to_chars (GCC 11 on), the text is the same as the
// one the pose files had when they were written with it, so files stay byte-identical.
TEST(NumberText, ShortestScientificEqualsToChars)
{
  for (double value : randomDoubles(20000))
  {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::scientific);
    ASSERT_EQ(shortest(value), std::string(buffer, result.ptr));
  }
}
#endif

TEST(NumberText, FixedPrecisionScientific)
{
  std::string text;
  appendScientific(text, 721.5377, 12);
  text += ' ';
  appendScientific(text, -0.0, 2);
  text += ' ';
  appendScientific(text, 0.1, 9);
  EXPECT_EQ(text, "7.215377000000e+02 -0.00e+00 1.000000000e-01");
}

TEST(NumberText, ParsesWhatFromCharsParsesAndALeadingPlus)
{
  struct Case
  {
    const char* text;
    double value;
  };
  const Case cases[] = { { "1", 1.0 },         { "-2.5e3", -2500.0 }, { "+4", 4.0 },   { ".5", 0.5 },
                         { "5.", 5.0 },        { "1E-2", 0.01 },      { "+-1", -1.0 }, { "4.97e-60", 4.97e-60 },
                         { "1e999", HUGE_VAL } };
  for (const Case& c : cases)
  {
    double value = 0.0;
    ASSERT_TRUE(parses(c.text, value)) << c.text;
    EXPECT_EQ(value, c.value) << c.text;
  }
  double value = 0.0;
  ASSERT_TRUE(parses("1e-400", value));  // underflow: zero, not an error (the caller decides)
  EXPECT_EQ(value, 0.0);
  ASSERT_TRUE(parses("inf", value));
  EXPECT_TRUE(std::isinf(value));
  ASSERT_TRUE(parses("-Infinity", value));
  EXPECT_TRUE(std::isinf(value) && value < 0.0);
  ASSERT_TRUE(parses("nan", value));
  EXPECT_TRUE(std::isnan(value));
}

TEST(NumberText, RefusesAnythingElseAndLeavesTheValue)
{
  for (const char* text : { "", "+", "++1", "-", "2,5", "1e", "1.2.3", "0x10", "0x1p3", " 1", "1 ", "abc", "e5",
                            "1;", "--1", "\v1" })
  {
    double value = 42.0;
    EXPECT_FALSE(parses(text, value)) << "'" << text << "'";
    EXPECT_EQ(value, 42.0) << "'" << text << "'";
  }
}

TEST(NumberText, IgnoresADecimalCommaLocale)
{
  const char* names[] = { "de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8" };
  const std::string previous = std::setlocale(LC_NUMERIC, nullptr);
  const char* found = nullptr;
  for (const char* name : names)
  {
    if (std::setlocale(LC_NUMERIC, name) != nullptr)
    {
      found = name;
      break;
    }
  }
  if (found == nullptr)
  {
    GTEST_SKIP() << "no German or French locale is installed (locales-all); nothing to compare";
  }
  double value = 0.0;
  const bool parsed = parses("2.5", value);
  const std::string text = shortest(2.5);
  std::string fixed;
  appendScientific(fixed, 2.5, 3);
  std::setlocale(LC_NUMERIC, previous.c_str());
  EXPECT_TRUE(parsed) << found;
  EXPECT_EQ(value, 2.5) << found;
  EXPECT_EQ(text, "2.5e+00") << found;
  EXPECT_EQ(fixed, "2.500e+00") << found;
}

}  // namespace
}  // namespace msd_vo
