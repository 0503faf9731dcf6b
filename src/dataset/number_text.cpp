#include "msd_vo/dataset/number_text.h"

#include <locale.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace msd_vo
{
namespace
{

/// The "C" locale, made once: snprintf and strtod follow the calling thread's locale, and a
/// program (or a library it loads) may have called setlocale(LC_ALL, "") with a decimal comma.
locale_t cLocale()
{
  static const locale_t locale = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
  return locale;
}

/// Switches the calling thread to the "C" locale for the lifetime of the object.
class CLocaleScope
{
public:
  CLocaleScope() : previous_(uselocale(cLocale()))
  {
  }
  ~CLocaleScope()
  {
    uselocale(previous_);
  }
  CLocaleScope(const CLocaleScope&) = delete;
  CLocaleScope& operator=(const CLocaleScope&) = delete;

private:
  locale_t previous_;
};

/// printf("%.*e") into @p buffer (C locale already in force); returns the length.
int formatScientific(char* buffer, std::size_t size, double value, int precision)
{
  const int length = std::snprintf(buffer, size, "%.*e", precision, value);
  if (length < 0 || static_cast<std::size_t>(length) >= size)
  {
    throw std::logic_error("formatScientific: buffer too small");
  }
  return length;
}

}  // namespace

void appendShortestScientific(std::string& out, double value)
{
  CLocaleScope c_locale;
  char buffer[64];
  // 17 significant digits always read back (DBL_DECIMAL_DIG); fewer digits read back for a
  // contiguous range of precisions from some minimum on, so a binary search finds it.
  int low = 0;
  int high = 16;
  if (!std::isfinite(value))
  {
    low = high;
  }
  while (low < high)
  {
    const int middle = (low + high) / 2;
    formatScientific(buffer, sizeof(buffer), value, middle);
    if (std::strtod(buffer, nullptr) == value)
    {
      high = middle;
    }
    else
    {
      low = middle + 1;
    }
  }
  out.append(buffer, formatScientific(buffer, sizeof(buffer), value, low));
}

void appendScientific(std::string& out, double value, int precision)
{
  CLocaleScope c_locale;
  char buffer[96];
  out.append(buffer, formatScientific(buffer, sizeof(buffer), value, std::clamp(precision, 0, 40)));
}

bool parseDouble(const char* first, const char* last, double& value)
{
  if (first < last && *first == '+')
  {
    ++first;
  }
  if (first == last || !(std::isdigit(static_cast<unsigned char>(*first)) || *first == '-' || *first == '.' ||
                         *first == 'i' || *first == 'I' || *first == 'n' || *first == 'N'))
  {
    return false;
  }
  // strtod also reads hexadecimal ("0x1p3"), which from_chars' general format refuses.
  if (std::any_of(first, last, [](char c) { return c == 'x' || c == 'X'; }))
  {
    return false;
  }
  const std::string text(first, last);  // strtod needs a terminated string
  CLocaleScope c_locale;
  char* end = nullptr;
  const double parsed = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size())
  {
    return false;
  }
  value = parsed;
  return true;
}

}  // namespace msd_vo
