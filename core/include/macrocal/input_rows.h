// InputRows: what outputs need of an input table once its observations are
// read: its name, header, the line of every data row and, when asked for
// (an output that carries every input column through: `apply`, `fit
// --residuals`), every row's raw text.
//
// Rows are numbered from 0 in file order; lines are 1-based (the header is
// line 1 unless blank lines precede it).
#ifndef MACROCAL_INPUT_ROWS_H_
#define MACROCAL_INPUT_ROWS_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace macrocal {

class InputRows {
 public:
  InputRows() = default;
  InputRows(std::string name, std::vector<std::string> header,
            std::string raw_header, bool keep_raw_rows);

  const std::string& name() const { return name_; }
  const std::vector<std::string>& header() const { return header_; }
  // Index of the column with this exact header name, or -1.
  int ColumnIndex(std::string_view column_name) const;
  std::string_view RawHeader() const { return raw_header_; }
  int64_t num_rows() const { return rows_; }
  // 1-based line of data row `row`.
  int64_t LineNumber(int64_t row) const;
  // Whether RawRow may be called.
  bool has_raw_rows() const { return keep_raw_; }
  // The row as it appears in the file, without its line ending.
  std::string_view RawRow(int64_t row) const;

  // Appends the next row (its line, and its text when raw rows are kept).
  void Add(int64_t line, std::string_view raw) {
    if (jumps_.empty() || jumps_.back().offset != line - rows_) {
      jumps_.push_back(Jump{rows_, line - rows_});
    }
    ++rows_;
    if (keep_raw_) {
      raw_.append(raw);
      raw_end_.push_back(raw_.size());
    }
  }

 private:
  // Line numbers as the few places where `line - row` changes.
  struct Jump {
    int64_t row;     // first row of a run
    int64_t offset;  // line - row within the run
  };
  std::string name_;
  std::vector<std::string> header_;
  std::string raw_header_;
  bool keep_raw_ = false;
  int64_t rows_ = 0;
  std::vector<Jump> jumps_;
  std::string raw_;                // raw rows, one after the other
  std::vector<uint64_t> raw_end_;  // end of each in raw_
};

}  // namespace macrocal

#endif  // MACROCAL_INPUT_ROWS_H_
