#include "macrocal/csv_table.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "csv/csv_chars.h"
#include "huge_pages.h"

namespace macrocal {

using csv_internal::IsBlank;

namespace {

// A record (a line, or several joined by line breaks in quoted fields) may
// be at most this long; the 31-bit field lengths could address 2 GiB.
constexpr size_t kMaxRowLength = CsvTable::kMaxLineBytes;

// Characters that end an unquoted field. '\0' is the sentinel std::string
// keeps after its last character (the text has no other: ParseText refuses
// NUL bytes); '\r' ends a line only as part of "\r\n".
constexpr std::array<bool, 256> kStopsUnquoted = [] {
  std::array<bool, 256> table{};
  table[static_cast<unsigned char>(',')] = true;
  table[static_cast<unsigned char>('\n')] = true;
  table[static_cast<unsigned char>('\r')] = true;
  table[0] = true;
  return table;
}();

// The number of '\n' in [begin, end), 16 bytes at a time where SSE2 exists.
size_t CountNewlines(const char* begin, const char* end) {
  size_t count = 0;
#if defined(__SSE2__)
  const __m128i newline = _mm_set1_epi8('\n');
  const __m128i zero = _mm_setzero_si128();
  while (end - begin >= 16) {
    // Per-byte counters (a match is -1) for at most 255 blocks, then summed.
    __m128i counters = zero;
    for (int blocks = 0; blocks < 255 && end - begin >= 16;
         ++blocks, begin += 16) {
      const __m128i bytes =
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(begin));
      counters = _mm_sub_epi8(counters, _mm_cmpeq_epi8(bytes, newline));
    }
    const __m128i sums = _mm_sad_epu8(counters, zero);
    count += static_cast<size_t>(_mm_cvtsi128_si32(sums)) +
             static_cast<size_t>(_mm_extract_epi16(sums, 4));
  }
#endif
  return count + static_cast<size_t>(std::count(begin, end, '\n'));
}

}  // namespace

Status CsvTable::ParseRecord(size_t begin, int64_t line, Record* record) {
  record->extents.clear();
  record->escapes.clear();
  const char* const base = text_.data();
  const char* const end = base + text_.size();
  const char* const row = base + begin;
  const char* s = row;
  int64_t extra_lines = 0;  // line breaks inside quoted fields
  uint32_t column = 0;      // 0-based index of the field being parsed
  auto too_long = [&] {
    return InvalidInput(name_ + ":" + std::to_string(line) +
                        ": the line is longer than " +
                        std::to_string(kMaxRowLength >> 20) + " MiB");
  };
  for (;;) {
    while (IsBlank(*s)) ++s;  // stops at the '\0' after the text
    if (*s == '"') {
      const char* const content = s + 1;
      const char* close = content;
      bool escaped = false;
      for (;;) {
        close = static_cast<const char*>(
            std::memchr(close, '"', static_cast<size_t>(end - close)));
        if (close == nullptr) {
          return InvalidInput(name_ + ":" + std::to_string(line + extra_lines) +
                              ":" + std::to_string(column + 1) +
                              ": unterminated quoted field (no closing '\"')");
        }
        if (close + 1 < end && close[1] == '"') {
          escaped = true;
          close += 2;
          continue;
        }
        break;
      }
      if (static_cast<size_t>(close - row) > kMaxRowLength) return too_long();
      extra_lines += std::count(content, close, '\n');
      uint32_t length = static_cast<uint32_t>(close - content);
      if (escaped) {
        const size_t offset = unescaped_.size();
        for (const char* c = content; c < close; ++c) {
          unescaped_.push_back(*c);
          if (*c == '"') ++c;  // the second quote of a ""
        }
        record->escapes.push_back(
            Escape{column, offset, unescaped_.size() - offset});
        length |= kEscapedBit;
      }
      record->extents.push_back(static_cast<uint32_t>(content - row));
      record->extents.push_back(length);
      ++column;
      s = close + 1;
      while (IsBlank(*s)) ++s;
      if (s < end && *s == ',') {
        ++s;
        continue;
      }
      if (s == end) {
        record->end = record->next = text_.size();
      } else if (*s == '\n') {
        record->end = static_cast<size_t>(s - base);
        record->next = record->end + 1;
      } else if (*s == '\r' && (s + 1 == end || s[1] == '\n')) {
        record->end = static_cast<size_t>(s - base);
        record->next = std::min(record->end + 2, text_.size());
      } else if (*s == '\r') {
        return BareCarriageReturn(line + extra_lines, column);
      } else {
        return InvalidInput(name_ + ":" + std::to_string(line + extra_lines) +
                            ":" + std::to_string(column) +
                            ": unexpected text after the closing quote of a "
                            "quoted field");
      }
      break;
    }
    // Unquoted field: up to the next ',' or line break.
    const char* const field_begin = s;
    while (!kStopsUnquoted[static_cast<unsigned char>(*s)]) ++s;
    if (*s == '\r' && s + 1 < end && s[1] != '\n') {
      return BareCarriageReturn(line + extra_lines, column + 1);
    }
    const char* field_end = s;
    const bool at_line_end = *s != ',';
    const char* const line_end = field_end;
    if (*s == '\r') ++s;  // to the '\n' of "\r\n", or the end
    while (field_end > field_begin && IsBlank(field_end[-1])) --field_end;
    if (static_cast<size_t>(line_end - row) > kMaxRowLength) return too_long();
    record->extents.push_back(static_cast<uint32_t>(field_begin - row));
    record->extents.push_back(static_cast<uint32_t>(field_end - field_begin));
    ++column;
    if (!at_line_end) {
      ++s;
      continue;
    }
    record->end = static_cast<size_t>(line_end - base);
    record->next = s == end ? text_.size() : static_cast<size_t>(s - base) + 1;
    break;
  }
  if (record->end - begin > kMaxRowLength) return too_long();
  record->lines = 1 + extra_lines;
  return Status::Ok();
}

Status CsvTable::BareCarriageReturn(int64_t line, uint32_t column) const {
  return InvalidInput(
      name_ + ":" + std::to_string(line) + ":" + std::to_string(column) +
      ": a carriage return (CR) that does not end a line; if the file has "
      "CR-only line endings (classic Mac OS), save it with LF or CRLF line "
      "endings");
}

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
  for (const Escape& escape : record.escapes) {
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

  // Skips blank lines from `pos`; returns false at the end of the text.
  int64_t line = 1;
  auto skip_blank_lines = [&]() {
    for (;;) {
      size_t q = pos;
      while (IsBlank(base[q])) ++q;  // base[size] is '\0'
      if (q == size) {
        pos = size;
        return false;
      }
      if (base[q] == '\n') {
        pos = q + 1;
      } else if (base[q] == '\r' && (q + 1 == size || base[q + 1] == '\n')) {
        pos = std::min(q + 2, size);
      } else {
        return true;
      }
      ++line;
    }
  };

  if (!skip_blank_lines()) {
    return InvalidInput(name_ + ": the file is empty (expected a header line)");
  }

  // The header.
  Record record;
  Status status = ParseRecord(pos, line, &record);
  if (!status.ok()) return status;
  const int64_t header_line = line;
  raw_header_.assign(base + pos, record.end - pos);
  const size_t columns = record.extents.size() / 2;
  if (columns > static_cast<size_t>(std::numeric_limits<int>::max() / 2)) {
    return InvalidInput(name_ + ":" + std::to_string(header_line) +
                        ": too many columns");
  }
  header_.reserve(columns);
  for (size_t i = 0, e = 0; i < columns; ++i) {
    if ((record.extents[2 * i + 1] & kEscapedBit) != 0) {
      const Escape& escape = record.escapes[e++];
      header_.emplace_back(unescaped_, escape.offset, escape.length);
    } else {
      header_.emplace_back(base + pos + record.extents[2 * i],
                           record.extents[2 * i + 1]);
    }
  }
  std::unordered_map<std::string_view, int> seen;
  for (size_t i = 0; i < header_.size(); ++i) {
    const std::string where =
        name_ + ":" + std::to_string(header_line) + ":" + std::to_string(i + 1);
    if (header_[i].empty()) {
      return InvalidInput(where + ": empty column name in the header");
    }
    auto [it, inserted] = seen.emplace(header_[i], static_cast<int>(i));
    if (!inserted) {
      return InvalidInput(where + ": duplicate column name '" + header_[i] +
                          "' in the header (also column " +
                          std::to_string(it->second + 1) + ")");
    }
  }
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

  while (skip_blank_lines()) {
    status = ParseRecord(pos, line, &record);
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
