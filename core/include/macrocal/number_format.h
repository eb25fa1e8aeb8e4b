// Number formatting for the text macrocal writes: the one place where a
// double becomes text.
//
// Three forms are in use: the shortest text that reads back as the same
// double (parameter files, CSV outputs: nothing is lost), a number of
// significant digits (reports and messages, printf's %.Ng) and a number of
// decimals (printf's %.Nf). Each gives the same bytes as the printf or
// std::to_chars call it stands for, including "nan", "inf" and "-0".
#ifndef MACROCAL_NUMBER_FORMAT_H_
#define MACROCAL_NUMBER_FORMAT_H_

#include <string>

namespace macrocal {

// The shortest text that reads back as exactly `v` (std::to_chars without a
// precision): "0.1", "1e+300", "30".
std::string FormatShortest(double v);

// `v` with `digits` significant digits, trailing zeros dropped, exponent
// notation for very large or small magnitudes (printf's "%.<digits>g"):
// FormatSignificant(11.156600591, 6) == "11.1566".
std::string FormatSignificant(double v, int digits);

// `v` with `decimals` digits after the decimal point (printf's
// "%.<decimals>f"): FormatFixed(0.5, 3) == "0.500".
std::string FormatFixed(double v, int decimals);

}  // namespace macrocal

#endif  // MACROCAL_NUMBER_FORMAT_H_
