#ifndef MSD_VO_DATASET_NUMBER_TEXT_H
#define MSD_VO_DATASET_NUMBER_TEXT_H

#include <string>

namespace msd_vo
{

/**
 * @brief Appends @p value in scientific notation ("1.5e+00") with the fewest significant digits
 *        that read back to the same double, whatever the process's C locale.
 *
 * Written for the compilers the package supports: floating-point std::to_chars only came with
 * GCC 11's libstdc++ (Ubuntu 20.04 has GCC 9, Debian 11 GCC 10).
 */
void appendShortestScientific(std::string& out, double value);

/**
 * @brief Appends @p value as printf("%.*e", precision) would in the "C" locale.
 * @param precision digits after the decimal point, 0..40
 */
void appendScientific(std::string& out, double value, int precision);

/**
 * @brief Reads the whole of [first, last) as one decimal number, whatever the C locale.
 *
 * Accepts what std::from_chars (general format) accepts plus a leading '+': an optional sign,
 * digits with an optional '.', an optional exponent, "inf", "infinity", "nan". Hexadecimal
 * numbers, leading white space and trailing characters are refused. A value too large for a
 * double becomes +-infinity, one too small a denormal or zero (the caller decides).
 * @return false when the text is not such a number; @p value is unchanged then
 */
bool parseDouble(const char* first, const char* last, double& value);

}  // namespace msd_vo

#endif  // MSD_VO_DATASET_NUMBER_TEXT_H
