// CsvReader: a CSV file read record by record, streaming: the file (or
// standard input, a pipe, a FIFO, a device) is read in blocks of a few MiB
// with read(2) and each record is parsed in place in the block, so memory
// does not grow with the file.
//
// The format, the limits and every error message are those of CsvTable
// (csv_table.h, which parses the same way: csv/csv_record.h) and of
// ReadInputFile (input_file.h) for what concerns the bytes: a NUL byte is
// refused with its line and column, and in a stream a line longer than
// CsvTable::kMaxLineBytes is refused as soon as it is seen. Errors are found
// in file order: a problem late in a large file is reported only once the
// records before it are read (CsvTable, which checks the whole text first,
// reports a NUL byte or a malformed record anywhere before any problem a
// caller finds in an earlier record). A file larger than memory is fine.
//
// Optionally the reader records every data row's line (and raw text) in an
// InputRows, and reports the fraction of the file read to a ProgressSink.
#ifndef MACROCAL_CSV_READER_H_
#define MACROCAL_CSV_READER_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/input_file.h"
#include "macrocal/input_rows.h"
#include "macrocal/progress.h"
#include "macrocal/row_filter.h"
#include "macrocal/status.h"

namespace macrocal {

namespace csv_internal {
struct Record;
}  // namespace csv_internal

class CsvReader {
 public:
  // Opens `path` ("-": standard input) and reads its header.
  static Result<std::unique_ptr<CsvReader>> Open(const std::string& path);
  // Reads text already in memory (as CsvTable::Parse does; `name` is used in
  // messages in place of a path).
  // With `block_bytes` > 0 the text is taken `block_bytes` at a time, as a
  // file is read (tests: records across block boundaries).
  static Result<std::unique_ptr<CsvReader>> FromText(std::string_view text,
                                                     std::string name,
                                                     size_t block_bytes = 0);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::string& name() const { return name_; }
  const std::vector<std::string>& header() const { return header_; }
  int num_columns() const { return static_cast<int>(header_.size()); }
  // Index of the column with this exact header name, or -1.
  int ColumnIndex(std::string_view column_name) const;
  std::string_view RawHeader() const { return raw_header_; }

  // Every data row read from now on is added to *rows (with its raw text
  // when rows->has_raw_rows()); `rows` must outlive the reader's use.
  void RecordRows(InputRows* rows) { rows_ = rows; }
  // Reports ("reading", fraction of the bytes read) to `sink` every few
  // thousand records; a stream of unknown size reports 0.
  void ReportTo(ProgressSink* sink) { progress_ = sink; }

  // Keeps only the rows where every condition holds (row_filter.h); fails
  // naming the file and the column when a column is not in the header.
  // Rows skipped are still checked as records (quoting, field count), are
  // not counted by row() and not recorded; line() stays the file's line.
  Status Where(const std::vector<RowCondition>& conditions);
  // From now on the field `column` of every row kept is parsed as a number
  // and appended to *values (NaN when it is not a finite number); `values`
  // must outlive the reader's use. Several captures may be set.
  void Capture(int column, std::vector<double>* values) {
    captures_.push_back({column, values});
  }
  // Records read and skipped by the conditions of Where so far.
  int64_t skipped() const { return skipped_; }
  // Whether Next reached the end of the input without an error.
  bool finished() const { return finished_; }

  // Reads the next record (of those Where keeps). Returns false at the end
  // of the file, and false with *status set when the input is bad. Views
  // from Field and RawRow stay valid until the next call.
  bool Next(Status* status);

  // 0-based index of the current record, 1-based line it starts on.
  int64_t row() const { return row_; }
  int64_t line() const { return record_line_; }
  // A field of the current record: quotes removed and "" unescaped.
  std::string_view Field(int column) const;
  // The current record as it appears in the file, without its line ending.
  std::string_view RawRow() const;
  // "file:line:column (column_name)" for a field of the current record.
  std::string Where(int column) const { return WhereAt(record_line_, column); }
  // The same for a field on another line.
  std::string WhereAt(int64_t line, int column) const;

  // The number of data rows the whole input likely has, from the bytes
  // and rows read so far (0 when that cannot be told).
  int64_t EstimatedRows() const;

 private:
  CsvReader();
  Status Start();
  // Reads more of the input after the unparsed text; false at the end.
  Status Refill();
  Status CheckNewBytes(size_t from);
  // The next record whatever the conditions of Where.
  bool NextRecord(Status* status);

  std::string name_;
  InputDescriptor input_;
  bool from_memory_ = false;
  std::string source_;       // FromText in blocks: the text,
  size_t source_pos_ = 0;    // the bytes of it taken so far,
  size_t source_block_ = 0;  // and how many at a time
  std::unique_ptr<char[]> buffer_;
  size_t capacity_ = 0;
  size_t valid_ = 0;       // bytes in buffer_, buffer_[valid_] == '\0'
  size_t pos_ = 0;         // start of the unparsed text (a line start)
  size_t line_begin_ = 0;  // streams: start of the latest line seen
  bool eof_ = false;
  uint64_t consumed_ = 0;  // input bytes before buffer_[0]
  bool bom_ = false;       // the input starts with a byte-order mark
  int64_t line_ = 1;       // line at pos_

  std::vector<std::string> header_;
  std::string raw_header_;
  std::unique_ptr<csv_internal::Record> record_;
  std::string unescaped_;
  size_t record_begin_ = 0;
  int64_t record_line_ = 0;
  int64_t row_ = -1;
  InputRows* rows_ = nullptr;
  ProgressSink* progress_ = nullptr;
  RowFilter filter_;
  int64_t skipped_ = 0;
  bool finished_ = false;
  struct CaptureTo {
    int column;
    std::vector<double>* values;
  };
  std::vector<CaptureTo> captures_;
};

}  // namespace macrocal

#endif  // MACROCAL_CSV_READER_H_
