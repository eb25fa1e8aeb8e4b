// CsvTable::Parse and ParseFiniteDouble: a table either parses or names
// file:line[:column]; a parsed table's fields, written back with CsvEscape,
// parse to the same table; each raw row re-parses to the same fields; a
// number is accepted exactly when it is a finite decimal and equals strtod's.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz/fuzz_support.h"
#include "macrocal/csv_table.h"

namespace macrocal::fuzz {
namespace {

using Rows = std::vector<std::vector<std::string>>;

Rows Fields(const CsvTable& t) {
  Rows rows;
  for (int64_t r = 0; r < t.num_rows(); ++r) {
    std::vector<std::string> row;
    for (int c = 0; c < t.num_columns(); ++c) row.emplace_back(t.Field(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

// One line of CSV: every field escaped, an empty one as "" (an empty line
// would be a blank line).
std::string Line(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t c = 0; c < fields.size(); ++c) {
    if (c > 0) line += ',';
    line += fields[c].empty() ? std::string("\"\"") : CsvEscape(fields[c]);
  }
  return line;
}

// Only the characters of a decimal floating-point number (no hex, inf, nan,
// spaces): then strtod and ParseFiniteDouble must agree.
bool PlainDecimal(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' ||
          c == '+' || c == '-')) {
      return false;
    }
  }
  return true;
}

void CheckNumber(std::string_view text, const std::string& where) {
  Result<double> v = ParseFiniteDouble(text, where, "value");
  const std::string copy(text);
  char* end = nullptr;
  const double expected = std::strtod(copy.c_str(), &end);
  const bool whole = end == copy.c_str() + copy.size();
  if (v.ok()) {
    FUZZ_CHECK(std::isfinite(*v), "'" + copy + "' accepted as non-finite");
    FUZZ_CHECK(whole && *v == expected,
               "'" + copy + "' read as " + std::to_string(*v) +
                   ", strtod reads " + std::to_string(expected));
    return;
  }
  FUZZ_CHECK(
      v.status().message().compare(0, where.size() + 2, where + ": ") == 0,
      "the message does not start with where: " + v.status().message());
  FUZZ_CHECK(!(PlainDecimal(text) && whole && std::isfinite(expected)),
             "'" + copy + "' (strtod: " + std::to_string(expected) +
                 ") refused: " + v.status().message());
}

}  // namespace

void FuzzCsvTable(std::string_view data) {
  const std::string name = "fuzz.csv";
  Result<CsvTable> table = CsvTable::Parse(std::string(data), name);
  if (!table.ok()) {
    CheckNamesInput(table.status(), name, data);
    return;
  }
  const CsvTable& t = *table;
  FUZZ_CHECK(t.num_columns() >= 1, "a table without columns");
  FUZZ_CHECK(t.name() == name, "the table's name changed");
  const int64_t lines = 1 + std::count(data.begin(), data.end(), '\n');
  int64_t previous = 1;
  for (int64_t r = 0; r < t.num_rows(); ++r) {
    FUZZ_CHECK(t.LineNumber(r) > previous && t.LineNumber(r) <= lines,
               "row " + std::to_string(r) + " on line " +
                   std::to_string(t.LineNumber(r)));
    previous = t.LineNumber(r);
    const std::string where = t.Where(r, 0);
    FUZZ_CHECK(where.compare(0, name.size() + 1, name + ":") == 0,
               "Where() " + where);
  }
  const Rows rows = Fields(t);

  // Written back: the same header and fields. After a byte-order mark, which
  // the reader skips: a header that starts with U+FEFF keeps it.
  std::string written = "\xEF\xBB\xBF" + Line(t.header()) + "\n";
  for (const auto& row : rows) written += Line(row) + "\n";
  Result<CsvTable> again = CsvTable::Parse(written, "again.csv");
  FUZZ_CHECK(again.ok(), "the table written back does not parse: " +
                             again.status().message() + "\n" + written);
  FUZZ_CHECK(again->header() == t.header(), "header changed:\n" + written);
  FUZZ_CHECK(Fields(*again) == rows, "fields changed:\n" + written);

  // Each raw row, under the raw header, is the same row.
  for (int64_t r = 0; r < t.num_rows() && r < 64; ++r) {
    const std::string one = "\xEF\xBB\xBF" + std::string(t.RawHeader()) + "\n" +
                            std::string(t.RawRow(r)) + "\n";
    Result<CsvTable> single = CsvTable::Parse(one, "row.csv");
    FUZZ_CHECK(single.ok(),
               "raw row " + std::to_string(r) +
                   " does not parse: " + single.status().message());
    FUZZ_CHECK(single->header() == t.header(), "raw header differs");
    FUZZ_CHECK(single->num_rows() == 1 && Fields(*single)[0] == rows[r],
               "raw row " + std::to_string(r) + " differs: '" +
                   std::string(t.RawRow(r)) + "'");
  }

  // Every field (of the first rows) as a number.
  for (int64_t r = 0; r < t.num_rows() && r < 64; ++r) {
    for (int c = 0; c < t.num_columns() && c < 16; ++c) {
      CheckNumber(t.Field(r, c), t.Where(r, c));
    }
  }
  for (const std::string& h : t.header()) CheckNumber(h, name + ":1");
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzCsvTable)
