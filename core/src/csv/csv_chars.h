// Internal to the CSV reader: character classes shared by its parts.
#ifndef MACROCAL_CSV_CSV_CHARS_H_
#define MACROCAL_CSV_CSV_CHARS_H_

namespace macrocal::csv_internal {

inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

}  // namespace macrocal::csv_internal

#endif  // MACROCAL_CSV_CSV_CHARS_H_
