#include "macrocal/csv_table.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

#include "csv/csv_chars.h"
#include "macrocal/input_file.h"

namespace macrocal {

using csv_internal::IsBlank;

Result<CsvTable> CsvTable::ReadFile(const std::string& path) {
  InputLimits limits;
  limits.max_line_bytes = kMaxLineBytes;
  Result<std::string> text = ReadInputFile(path, limits);
  if (!text.ok()) return text.status();
  return Parse(std::move(text).value(), InputName(path));
}

Result<CsvTable> CsvTable::Parse(std::string text, std::string name) {
  CsvTable table;
  table.text_ = std::move(text);
  table.name_ = std::move(name);
  Status status = table.ParseText();
  if (!status.ok()) return status;
  return table;
}

int64_t CsvTable::LineIndex::operator[](int64_t row) const {
  // The last run starting at or before `row`.
  auto it = std::upper_bound(
      jumps_.begin(), jumps_.end(), row,
      [](int64_t r, const Jump& jump) { return r < jump.row; });
  return row + std::prev(it)->offset;
}

uint64_t CsvTable::RowBegin(int64_t row) const {
  uint64_t high = 0;
  if (!row_begin_high_.empty()) {
    high = static_cast<uint64_t>(
        std::upper_bound(row_begin_high_.begin(), row_begin_high_.end(), row) -
        row_begin_high_.begin());
  }
  return high << 32 | row_begin_low_[static_cast<size_t>(row)];
}

void CsvTable::Extent(size_t field, uint32_t* start, uint32_t* length,
                      bool* escaped) const {
  if (is_wide_) {
    *start = wide_[2 * field];
    *length = wide_[2 * field + 1] & ~kEscapedBit;
    *escaped = (wide_[2 * field + 1] & kEscapedBit) != 0;
  } else {
    *start = narrow_[2 * field];
    *length = narrow_[2 * field + 1] & 0x7FFFu;
    *escaped = (narrow_[2 * field + 1] & kNarrowEscapedBit) != 0;
  }
}

int CsvTable::ColumnIndex(std::string_view column_name) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column_name) return static_cast<int>(i);
  }
  return -1;
}

std::string_view CsvTable::Field(int64_t row, int column) const {
  const size_t field =
      static_cast<size_t>(row) * header_.size() + static_cast<size_t>(column);
  uint32_t start;
  uint32_t length;
  bool escaped;
  Extent(field, &start, &length, &escaped);
  if (escaped) {
    const auto it = std::lower_bound(
        escapes_.begin(), escapes_.end(), field,
        [](const Escape& escape, size_t f) { return escape.field < f; });
    return std::string_view(unescaped_.data() + it->offset, it->length);
  }
  return std::string_view(text_.data() + RowBegin(row) + start, length);
}

std::string_view CsvTable::RawRow(int64_t row) const {
  // The row ends after its last field (and that field's closing quote) and
  // any blanks that follow; a quoted field's text is preceded by its quote.
  const uint64_t begin = RowBegin(row);
  uint32_t start;
  uint32_t length;
  bool escaped;
  Extent(static_cast<size_t>(row + 1) * header_.size() - 1, &start, &length,
         &escaped);
  const char* const row_text = text_.data() + begin;
  const char* end = row_text + start + length;
  if (start > 0 && row_text[start - 1] == '"') ++end;
  while (IsBlank(*end)) ++end;
  return std::string_view(row_text, static_cast<size_t>(end - row_text));
}

std::string CsvTable::Where(int64_t row, int column) const {
  return name_ + ":" + std::to_string(row_line_[row]) + ":" +
         std::to_string(column + 1) + " (" +
         header_[static_cast<size_t>(column)] + ")";
}

}  // namespace macrocal
