#include <algorithm>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <string>
#include <string_view>
#include <utility>

#include "csv/csv_record.h"
#include "huge_pages.h"
#include "macrocal/csv_table.h"

namespace macrocal {

using csv_internal::CountNewlines;
using csv_internal::Record;

void CsvTable::Widen() {
  wide_.reserve(std::max(narrow_.capacity(), narrow_.size() * 2));
  AdviseHugePages(wide_.data(), wide_.capacity() * sizeof(uint32_t));
  for (size_t i = 0; i < narrow_.size(); i += 2) {
    wide_.push_back(narrow_[i]);
    const uint32_t length = narrow_[i + 1];
    wide_.push_back((length & kNarrowEscapedBit) != 0
                        ? (length & ~uint32_t{kNarrowEscapedBit}) | kEscapedBit
                        : length);
  }
  narrow_.clear();
  narrow_.shrink_to_fit();
  is_wide_ = true;
}

void CsvTable::AppendRow(size_t begin, int64_t line, const Record& record) {
  static_assert(kEscapedBit == csv_internal::kEscapedBit);
  const int64_t row = static_cast<int64_t>(row_line_.size_);
  const uint64_t first_field =
      static_cast<uint64_t>(row) * static_cast<uint64_t>(header_.size());
  if (!is_wide_ && record.end - begin > kMaxNarrowRow) Widen();
  if (is_wide_) {
    wide_.insert(wide_.end(), record.extents.begin(), record.extents.end());
  } else {
    for (size_t i = 0; i < record.extents.size(); i += 2) {
      narrow_.push_back(static_cast<uint16_t>(record.extents[i]));
      const uint32_t length = record.extents[i + 1];
      narrow_.push_back(static_cast<uint16_t>(
          (length & kEscapedBit) != 0 ? (length & 0xFFFF) | kNarrowEscapedBit
                                      : length));
    }
  }
  for (const csv_internal::RecordEscape& escape : record.escapes) {
    escapes_.push_back(
        Escape{first_field + escape.field, escape.offset, escape.length});
  }
  const uint64_t offset = begin;
  while (row_begin_high_.size() < (offset >> 32))
    row_begin_high_.push_back(row);
  row_begin_low_.push_back(static_cast<uint32_t>(offset));
  if (row_line_.jumps_.empty() ||
      row_line_.jumps_.back().offset != line - row) {
    row_line_.jumps_.push_back(LineIndex::Jump{row, line - row});
  }
  ++row_line_.size_;
}

Status CsvTable::ParseText() {
  const char* const base = text_.data();
  const size_t size = text_.size();
  size_t pos = 0;
  if (size >= 3 && std::memcmp(base, "\xEF\xBB\xBF", 3) == 0) pos = 3;
  if (const void* nul = std::memchr(base, '\0', size)) {
    const size_t at = static_cast<size_t>(static_cast<const char*>(nul) - base);
    return InvalidInput(name_ + ":" +
                        std::to_string(1 + std::count(base, base + at, '\n')) +
                        ": a NUL byte: this is binary data, not a text file");
  }

  int64_t line = 1;
  bool need_more = false;
  if (!csv_internal::SkipBlankLines(base, size, true, &pos, &line,
                                    &need_more)) {
    return InvalidInput(name_ + ": the file is empty (expected a header line)");
  }

  // The header.
  Record record;
  Status status = csv_internal::ParseRecord(base, size, pos, line, true, name_,
                                            &unescaped_, &record, &need_more);
  if (!status.ok()) return status;
  raw_header_.assign(base + pos, record.end - pos);
  status = csv_internal::ReadHeader(base, pos, record, unescaped_, name_, line,
                                    &header_);
  if (!status.ok()) return status;
  const size_t columns = header_.size();
  unescaped_.clear();
  pos = record.next;
  line += record.lines;

  // Every line break starts at most one row: reserve once, never reallocate.
  const size_t max_rows = CountNewlines(base + pos, base + size) + 1;
  narrow_.reserve(2 * max_rows * columns);
  row_begin_low_.reserve(max_rows);
  AdviseHugePages(narrow_.data(), narrow_.capacity() * sizeof(uint16_t));
  AdviseHugePages(row_begin_low_.data(),
                  row_begin_low_.capacity() * sizeof(uint32_t));

  while (
      csv_internal::SkipBlankLines(base, size, true, &pos, &line, &need_more)) {
    status = csv_internal::ParseRecord(base, size, pos, line, true, name_,
                                       &unescaped_, &record, &need_more);
    if (!status.ok()) return status;
    const size_t found = record.extents.size() / 2;
    if (found != columns) {
      return InvalidInput(name_ + ":" + std::to_string(line) + ": expected " +
                          std::to_string(columns) +
                          " fields (as in the header), found " +
                          std::to_string(found));
    }
    AppendRow(pos, line, record);
    pos = record.next;
    line += record.lines;
  }
  // Release what blank lines or multi-line fields left unused, if it matters.
  if (row_line_.size_ < max_rows / 2) {
    narrow_.shrink_to_fit();
    wide_.shrink_to_fit();
    row_begin_low_.shrink_to_fit();
  }
  return Status::Ok();
}

}  // namespace macrocal
