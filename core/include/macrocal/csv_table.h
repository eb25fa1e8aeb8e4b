// CsvTable: a whole CSV file held in memory, fields addressable by row and
// column.
//
// Format (RFC 4180 with the usual liberties): the first line is the header;
// fields are separated by ','; a field may be quoted with '"' (a quote inside
// a quoted field is written '""'); lines end in "\n" or "\r\n"; a final line
// without a newline is accepted; blank lines are ignored. A carriage return
// anywhere else than before a '\n' (CR-only line endings) and a NUL byte are
// errors, as is a record longer than kMaxLineBytes. Spaces around an
// unquoted field are trimmed. Every data row must have as many fields as the
// header, otherwise reading fails naming the line.
//
// Positions in messages are 1-based: line 1 is the header, column 1 is the
// first field of a line.
#ifndef MACROCAL_CSV_TABLE_H_
#define MACROCAL_CSV_TABLE_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/status.h"

namespace macrocal {

namespace csv_internal {
struct Record;
}  // namespace csv_internal

class CsvTable {
 public:
  // The longest record accepted, in bytes (a line, or the lines a quoted
  // field with line breaks joins).
  static constexpr size_t kMaxLineBytes = size_t{1} << 20;

  // Reads the whole file ("-": standard input, input_file.h). Fails
  // (kNotFound / kInvalidInput) for a missing or unreadable file, an empty
  // file; a file with a header only is fine (zero rows).
  static Result<CsvTable> ReadFile(const std::string& path);
  // Parses text already in memory; `name` is used in messages in place of a
  // path.
  static Result<CsvTable> Parse(std::string text, std::string name);

  const std::string& name() const { return name_; }
  const std::vector<std::string>& header() const { return header_; }
  int num_columns() const { return static_cast<int>(header_.size()); }
  int64_t num_rows() const { return static_cast<int64_t>(row_line_.size()); }

  // Index of the column with this exact header name, or -1.
  int ColumnIndex(std::string_view column_name) const;

  // The field's text with quotes removed and "" unescaped.
  std::string_view Field(int64_t row, int column) const;
  // The row as it appears in the file, without its line ending; used to carry
  // every input column through to an output file untouched.
  std::string_view RawRow(int64_t row) const;
  // The raw header line, without its line ending.
  std::string_view RawHeader() const { return raw_header_; }
  // The whole text as given (to read it again record by record, CsvReader).
  const std::string& text() const { return text_; }
  // 1-based line number of a data row in the file (header is line 1).
  int64_t LineNumber(int64_t row) const { return row_line_[row]; }

  // "file:line:column (column_name)" — the prefix for messages about a field.
  std::string Where(int64_t row, int column) const;

 private:
  // 1-based line numbers of the rows, stored as the few places where
  // `line - row` changes (blank lines, line breaks inside quoted fields).
  class LineIndex {
   public:
    int64_t operator[](int64_t row) const;
    size_t size() const { return size_; }

   private:
    friend class CsvTable;
    struct Jump {
      int64_t row;     // first row of a run
      int64_t offset;  // line - row within the run
    };
    std::vector<Jump> jumps_;
    size_t size_ = 0;
  };
  // A quoted field that contained "": its text is in unescaped_.
  struct Escape {
    uint64_t field;  // row * num_columns + column
    uint64_t offset;
    uint64_t length;
  };
  static constexpr uint32_t kEscapedBit = uint32_t{1} << 31;
  static constexpr uint16_t kNarrowEscapedBit = uint16_t{1} << 15;
  static constexpr size_t kMaxNarrowRow = 0x7FFF;

  // Parses text_ (after a leading byte-order mark, if any) into the members.
  Status ParseText();
  void AppendRow(size_t begin, int64_t line,
                 const csv_internal::Record& record);
  void Widen();
  uint64_t RowBegin(int64_t row) const;
  // The raw extent of a field relative to its row: for a quoted field the
  // text between the quotes. Sets *escaped when the field text is elsewhere.
  void Extent(size_t field, uint32_t* start, uint32_t* length,
              bool* escaped) const;

  std::string name_;
  std::string text_;
  std::string unescaped_;   // text of the quoted fields that contained ""
  std::string raw_header_;  // a copy: views into text_ would not survive SSO
  std::vector<std::string> header_;
  // Field extents, two entries (start, length) per field, row-major. 16 bits
  // each while every row is shorter than 32 KiB, else 32 bits (wide_).
  std::vector<uint16_t> narrow_;
  std::vector<uint32_t> wide_;
  bool is_wide_ = false;
  std::vector<Escape> escapes_;  // sorted by field
  // Row start offsets in text_: the low 32 bits, and for texts over 4 GiB
  // row_begin_high_[k] = the first row starting at or after (k + 1) << 32.
  std::vector<uint32_t> row_begin_low_;
  std::vector<int64_t> row_begin_high_;
  LineIndex row_line_;
};

// Parses a finite double from a whole field (no trailing characters). On
// failure returns kInvalidInput with "<where>: <what> '<text>' is not a number"
// or "... is not finite" for nan/inf.
Result<double> ParseFiniteDouble(std::string_view text,
                                 const std::string& where,
                                 std::string_view what);

// The fast path of ParseFiniteDouble: true with *value set when `text` is
// a finite double in range; false when ParseFiniteDouble must say why not
// (or must round a value beyond double range).
bool TryParseFiniteDouble(std::string_view text, double* value);

// Quotes a field for CSV output when it contains `,`, `"`, `\r` or `\n`.
std::string CsvEscape(std::string_view field);

}  // namespace macrocal

#endif  // MACROCAL_CSV_TABLE_H_
