// Internal to the CSV reader: parsing one record (a line, or the lines a
// quoted field with line breaks joins) of the format described in
// csv_table.h. Shared by CsvTable (whole text in memory) and CsvReader
// (blocks of a stream), so that both accept the same text and word their
// errors the same way.
#ifndef MACROCAL_CSV_CSV_RECORD_H_
#define MACROCAL_CSV_CSV_RECORD_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/status.h"

namespace macrocal::csv_internal {

// A field length with this bit set: the field held "" and its unescaped
// text is listed in Record::escapes.
inline constexpr uint32_t kEscapedBit = uint32_t{1} << 31;

struct RecordEscape {
  uint64_t field;   // 0-based column within the record
  uint64_t offset;  // into the unescaped text
  uint64_t length;
};

// One record's fields: (start, length) pairs relative to the record start.
struct Record {
  std::vector<uint32_t> extents;
  std::vector<RecordEscape> escapes;
  size_t end = 0;   // one past the last byte, before the line ending
  size_t next = 0;  // start of the next line
  int64_t lines = 0;
};

// Parses the record starting at base[begin] on line `line` into *record;
// base[size] must be '\0' and the text [0, size) holds no other NUL. The
// text of quoted fields that contained "" is appended to *unescaped.
// `complete` says whether the text ends at `size`; when it does not and the
// record runs to `size`, sets *need_more and returns Ok with *record
// unspecified (the caller reads more and parses the record again).
Status ParseRecord(const char* base, size_t size, size_t begin, int64_t line,
                   bool complete, const std::string& name,
                   std::string* unescaped, Record* record, bool* need_more);

// Skips blank lines from *pos (counting them in *line). Returns false at
// the end of the text; sets *need_more instead when `complete` is false and
// the blanks run to `size`.
bool SkipBlankLines(const char* base, size_t size, bool complete, size_t* pos,
                    int64_t* line, bool* need_more);

// The message for a carriage return that ends no line.
Status BareCarriageReturn(const std::string& name, int64_t line,
                          uint32_t column);

// The number of '\n' in [begin, end).
size_t CountNewlines(const char* begin, const char* end);

// Checks a header record: no empty and no duplicate names. Fills *header.
Status ReadHeader(const char* base, size_t begin, const Record& record,
                  const std::string& unescaped, const std::string& name,
                  int64_t line, std::vector<std::string>* header);

}  // namespace macrocal::csv_internal

#endif  // MACROCAL_CSV_CSV_RECORD_H_
