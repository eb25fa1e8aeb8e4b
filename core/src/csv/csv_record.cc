#include "csv/csv_record.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <string_view>
#include <unordered_map>

#include "csv/csv_chars.h"
#include "macrocal/csv_table.h"

namespace macrocal::csv_internal {
namespace {

// A record may be at most this long; the 31-bit field lengths could
// address 2 GiB.
constexpr size_t kMaxRowLength = CsvTable::kMaxLineBytes;

// Characters that end an unquoted field. '\0' is the sentinel after the
// text (the text has no other); '\r' ends a line only as part of "\r\n".
constexpr std::array<bool, 256> kStopsUnquoted = [] {
  std::array<bool, 256> table{};
  table[static_cast<unsigned char>(',')] = true;
  table[static_cast<unsigned char>('\n')] = true;
  table[static_cast<unsigned char>('\r')] = true;
  table[0] = true;
  return table;
}();

}  // namespace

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

Status BareCarriageReturn(const std::string& name, int64_t line,
                          uint32_t column) {
  return InvalidInput(
      name + ":" + std::to_string(line) + ":" + std::to_string(column) +
      ": a carriage return (CR) that does not end a line; if the file has "
      "CR-only line endings (classic Mac OS), save it with LF or CRLF line "
      "endings");
}

Status ParseRecord(const char* base, size_t size, size_t begin, int64_t line,
                   bool complete, const std::string& name,
                   std::string* unescaped, Record* record, bool* need_more) {
  *need_more = false;
  record->extents.clear();
  record->escapes.clear();
  const size_t unescaped_size = unescaped->size();
  const char* const end = base + size;
  const char* const row = base + begin;
  const char* s = row;
  int64_t extra_lines = 0;  // line breaks inside quoted fields
  uint32_t column = 0;      // 0-based index of the field being parsed
  auto too_long = [&] {
    return InvalidInput(name + ":" + std::to_string(line) +
                        ": the line is longer than " +
                        std::to_string(kMaxRowLength >> 20) + " MiB");
  };
  // The record runs to the end of the text read so far.
  auto more = [&] {
    unescaped->resize(unescaped_size);
    *need_more = true;
    return Status::Ok();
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
          if (!complete) return more();
          return InvalidInput(name + ":" + std::to_string(line + extra_lines) +
                              ":" + std::to_string(column + 1) +
                              ": unterminated quoted field (no closing '\"')");
        }
        if (close + 1 < end && close[1] == '"') {
          escaped = true;
          close += 2;
          continue;
        }
        if (close + 1 == end && !complete) return more();
        break;
      }
      if (static_cast<size_t>(close - row) > kMaxRowLength) return too_long();
      extra_lines += std::count(content, close, '\n');
      uint32_t length = static_cast<uint32_t>(close - content);
      if (escaped) {
        const size_t offset = unescaped->size();
        for (const char* c = content; c < close; ++c) {
          unescaped->push_back(*c);
          if (*c == '"') ++c;  // the second quote of a ""
        }
        record->escapes.push_back(
            RecordEscape{column, offset, unescaped->size() - offset});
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
        if (!complete) return more();
        record->end = record->next = size;
      } else if (*s == '\n') {
        record->end = static_cast<size_t>(s - base);
        record->next = record->end + 1;
      } else if (*s == '\r' && (s + 1 == end || s[1] == '\n')) {
        if (s + 1 == end && !complete) return more();
        record->end = static_cast<size_t>(s - base);
        record->next = std::min(record->end + 2, size);
      } else if (*s == '\r') {
        return BareCarriageReturn(name, line + extra_lines, column);
      } else {
        return InvalidInput(name + ":" + std::to_string(line + extra_lines) +
                            ":" + std::to_string(column) +
                            ": unexpected text after the closing quote of a "
                            "quoted field");
      }
      break;
    }
    // Unquoted field: up to the next ',' or line break.
    const char* const field_begin = s;
    while (!kStopsUnquoted[static_cast<unsigned char>(*s)]) ++s;
    if (!complete && (s == end || (*s == '\r' && s + 1 == end))) {
      return more();
    }
    if (*s == '\r' && s + 1 < end && s[1] != '\n') {
      return BareCarriageReturn(name, line + extra_lines, column + 1);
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
    record->next = s == end ? size : static_cast<size_t>(s - base) + 1;
    break;
  }
  if (record->end - begin > kMaxRowLength) return too_long();
  record->lines = 1 + extra_lines;
  return Status::Ok();
}

bool SkipBlankLines(const char* base, size_t size, bool complete, size_t* pos,
                    int64_t* line, bool* need_more) {
  *need_more = false;
  for (;;) {
    size_t q = *pos;
    while (IsBlank(base[q])) ++q;  // base[size] is '\0'
    if (q == size) {
      if (!complete) {
        *need_more = true;
        return false;
      }
      *pos = size;
      return false;
    }
    if (base[q] == '\n') {
      *pos = q + 1;
    } else if (base[q] == '\r' && (q + 1 == size || base[q + 1] == '\n')) {
      if (q + 1 == size && !complete) {
        *need_more = true;
        return false;
      }
      *pos = std::min(q + 2, size);
    } else {
      return true;
    }
    ++*line;
  }
}

Status ReadHeader(const char* base, size_t begin, const Record& record,
                  const std::string& unescaped, const std::string& name,
                  int64_t line, std::vector<std::string>* header) {
  const size_t columns = record.extents.size() / 2;
  if (columns > static_cast<size_t>(std::numeric_limits<int>::max() / 2)) {
    return InvalidInput(name + ":" + std::to_string(line) +
                        ": too many columns");
  }
  header->clear();
  header->reserve(columns);
  for (size_t i = 0, e = 0; i < columns; ++i) {
    if ((record.extents[2 * i + 1] & kEscapedBit) != 0) {
      const RecordEscape& escape = record.escapes[e++];
      header->emplace_back(unescaped, escape.offset, escape.length);
    } else {
      header->emplace_back(base + begin + record.extents[2 * i],
                           record.extents[2 * i + 1]);
    }
  }
  std::unordered_map<std::string_view, int> seen;
  for (size_t i = 0; i < header->size(); ++i) {
    const std::string& column = (*header)[i];
    const std::string where =
        name + ":" + std::to_string(line) + ":" + std::to_string(i + 1);
    if (column.empty()) {
      return InvalidInput(where + ": empty column name in the header");
    }
    auto [it, inserted] = seen.emplace(column, static_cast<int>(i));
    if (!inserted) {
      return InvalidInput(where + ": duplicate column name '" + column +
                          "' in the header (also column " +
                          std::to_string(it->second + 1) + ")");
    }
  }
  return Status::Ok();
}

}  // namespace macrocal::csv_internal
