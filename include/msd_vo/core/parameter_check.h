#ifndef MSD_VO_CORE_PARAMETER_CHECK_H
#define MSD_VO_CORE_PARAMETER_CHECK_H

#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

namespace msd_vo
{

/**
 * @brief Checks the fields of a params struct one after another and keeps the first violation,
 *        so that every validate() words its messages the same way:
 *        "section/name = value: must be in [a, b]" (or the rule that was broken).
 *
 * @code
 * ParameterCheck check;
 * check.inRange("detector/fast_threshold", fast_threshold, 1, 254)
 *      .rule(low <= fast_threshold, "detector/fast_threshold_low", low, "must be <= detector/fast_threshold");
 * return check.message();
 * @endcode
 * Floating-point values must also be finite: NaN and infinity fail every check.
 */
class ParameterCheck
{
public:
  /// @brief @p value must lie in [@p low, @p high].
  template <class T>
  ParameterCheck& inRange(const std::string& name, T value, T low, T high)
  {
    return rule(finite(value) && value >= low && value <= high, name, value,
                "must be in [" + text(low) + ", " + text(high) + "]");
  }

  /// @brief @p value must lie in (@p low, @p high].
  template <class T>
  ParameterCheck& inRangeAbove(const std::string& name, T value, T low, T high)
  {
    return rule(finite(value) && value > low && value <= high, name, value,
                "must be in (" + text(low) + ", " + text(high) + "]");
  }

  /// @brief @p value must be >= @p low.
  template <class T>
  ParameterCheck& atLeast(const std::string& name, T value, T low)
  {
    return rule(finite(value) && value >= low, name, value,
                std::string(std::is_floating_point<T>::value ? "must be finite and >= " : "must be >= ") + text(low));
  }

  /// @brief @p value must be > @p low.
  template <class T>
  ParameterCheck& greaterThan(const std::string& name, T value, T low)
  {
    return rule(finite(value) && value > low, name, value,
                std::string(std::is_floating_point<T>::value ? "must be finite and > " : "must be > ") + text(low));
  }

  /// @brief A rule of its own: when @p ok is false, "name = value: @p what".
  template <class T>
  ParameterCheck& rule(bool ok, const std::string& name, const T& value, const std::string& what)
  {
    if (!ok && message_.empty())
      message_ = name + " = " + text(value) + ": " + what;
    return *this;
  }

  /// @brief Empty when every check passed, otherwise the first violation.
  const std::string& message() const
  {
    return message_;
  }

  bool ok() const
  {
    return message_.empty();
  }

  /// @brief How values appear in the messages (also for bounds built from other parameters).
  template <class T>
  static std::string text(const T& value)
  {
    std::ostringstream out;
    out << value;
    return out.str();
  }

private:
  // ([[maybe_unused]]: gcc 9 warns for the integer instantiation, which does not read it.)
  template <class T>
  static bool finite([[maybe_unused]] T value)
  {
    if constexpr (std::is_floating_point<T>::value)
      return std::isfinite(value);
    else
      return true;
  }

  std::string message_;
};

}  // namespace msd_vo

#endif  // MSD_VO_CORE_PARAMETER_CHECK_H
