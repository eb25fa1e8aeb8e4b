#include "macrocal/input_rows.h"

#include <algorithm>
#include <iterator>
#include <utility>

namespace macrocal {

InputRows::InputRows(std::string name, std::vector<std::string> header,
                     std::string raw_header, bool keep_raw_rows)
    : name_(std::move(name)),
      header_(std::move(header)),
      raw_header_(std::move(raw_header)),
      keep_raw_(keep_raw_rows) {}

int InputRows::ColumnIndex(std::string_view column_name) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column_name) return static_cast<int>(i);
  }
  return -1;
}

int64_t InputRows::LineNumber(int64_t row) const {
  // The last run starting at or before `row`.
  auto it = std::upper_bound(
      jumps_.begin(), jumps_.end(), row,
      [](int64_t r, const Jump& jump) { return r < jump.row; });
  return row + std::prev(it)->offset;
}

std::string_view InputRows::RawRow(int64_t row) const {
  const size_t r = static_cast<size_t>(row);
  const size_t begin = r == 0 ? 0 : raw_end_[r - 1];
  return std::string_view(raw_).substr(begin, raw_end_[r] - begin);
}

}  // namespace macrocal
