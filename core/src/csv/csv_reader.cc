#include "macrocal/csv_reader.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "csv/csv_chars.h"
#include "csv/csv_record.h"
#include "macrocal/csv_table.h"

namespace macrocal {

using csv_internal::CountNewlines;
using csv_internal::IsBlank;
using csv_internal::kEscapedBit;

namespace {

// Bytes read at a time. A record is at most CsvTable::kMaxLineBytes, so a
// block always holds the record being parsed whole.
constexpr size_t kBlockBytes = size_t{4} << 20;
static_assert(kBlockBytes > 2 * CsvTable::kMaxLineBytes);
// Progress is reported every this many records.
constexpr int64_t kProgressRows = int64_t{1} << 16;

}  // namespace

CsvReader::CsvReader() : record_(std::make_unique<csv_internal::Record>()) {}
CsvReader::~CsvReader() = default;

Result<std::unique_ptr<CsvReader>> CsvReader::Open(const std::string& path) {
  std::unique_ptr<CsvReader> reader(new CsvReader());
  reader->name_ = InputName(path);
  if (Status s = OpenInput(path, &reader->input_); !s.ok()) return s;
  reader->capacity_ = kBlockBytes;
  reader->buffer_ = std::make_unique<char[]>(reader->capacity_ + 1);
  reader->buffer_[0] = '\0';
  if (Status s = reader->Start(); !s.ok()) return s;
  return reader;
}

Result<std::unique_ptr<CsvReader>> CsvReader::FromText(std::string_view text,
                                                       std::string name,
                                                       size_t block_bytes) {
  std::unique_ptr<CsvReader> reader(new CsvReader());
  reader->name_ = std::move(name);
  reader->from_memory_ = true;
  if (block_bytes > 0) {
    reader->source_.assign(text);
    reader->source_block_ = block_bytes;
    reader->capacity_ = 2 * block_bytes;
    reader->buffer_ = std::make_unique<char[]>(reader->capacity_ + 1);
    reader->buffer_[0] = '\0';
    if (Status s = reader->Start(); !s.ok()) return s;
    return reader;
  }
  reader->capacity_ = text.size();
  reader->buffer_ = std::make_unique<char[]>(text.size() + 1);
  std::memcpy(reader->buffer_.get(), text.data(), text.size());
  reader->buffer_[text.size()] = '\0';
  reader->valid_ = text.size();
  reader->eof_ = true;
  if (Status s = reader->CheckNewBytes(0); !s.ok()) return s;
  if (Status s = reader->Start(); !s.ok()) return s;
  return reader;
}

Status CsvReader::CheckNewBytes(size_t from) {
  const char* const base = buffer_.get();
  if (const void* nul = std::memchr(base + from, '\0', valid_ - from)) {
    const size_t at = static_cast<size_t>(static_cast<const char*>(nul) - base);
    const int64_t line =
        line_ + static_cast<int64_t>(CountNewlines(base + pos_, base + at));
    if (from_memory_) {
      return InvalidInput(name_ + ":" + std::to_string(line) +
                          ": a NUL byte: this is binary data, not a text file");
    }
    size_t line_start = pos_;
    size_t column_base = 1;
    if (const void* nl = ::memrchr(base + pos_, '\n', at - pos_)) {
      line_start = static_cast<size_t>(static_cast<const char*>(nl) - base) + 1;
    } else if (bom_ && line_ == 1 && consumed_ + pos_ == 3) {
      column_base += 3;
    }
    return InvalidInput(name_ + ":" + std::to_string(line) + ":" +
                        std::to_string(at - line_start + column_base) +
                        ": a NUL byte: this is binary data, not a text file");
  }
  if (from_memory_ || input_.regular()) return Status::Ok();
  // A stream: refuse an over-long line as soon as it is seen (an endless
  // stream without line breaks fails at once).
  const size_t limit = CsvTable::kMaxLineBytes;
  auto too_long = [&] {
    const int64_t line = line_ + static_cast<int64_t>(CountNewlines(
                                     base + pos_, base + line_begin_));
    return InvalidInput(name_ + ":" + std::to_string(line) +
                        ":1: the line is longer than " +
                        std::to_string(limit >> 20) + " MiB");
  };
  for (const char* p = base + from;;) {
    const char* const newline = static_cast<const char*>(
        std::memchr(p, '\n', static_cast<size_t>(base + valid_ - p)));
    const size_t line_end =
        static_cast<size_t>((newline ? newline : base + valid_) - base);
    if (line_end - line_begin_ > limit) return too_long();
    if (newline == nullptr) break;
    line_begin_ = line_end + 1;
    p = newline + 1;
  }
  return Status::Ok();
}

Status CsvReader::Refill() {
  if ((from_memory_ && source_block_ == 0) || eof_) {
    eof_ = true;
    return Status::Ok();
  }
  char* const base = buffer_.get();
  if (pos_ > 0) {
    std::memmove(base, base + pos_, valid_ - pos_);
    consumed_ += pos_;
    valid_ -= pos_;
    line_begin_ = line_begin_ >= pos_ ? line_begin_ - pos_ : 0;
    pos_ = 0;
  }
  if (source_block_ > 0) {
    // Text in memory taken a block at a time.
    const size_t n = std::min(source_block_, source_.size() - source_pos_);
    if (capacity_ - valid_ < n) {
      auto bigger = std::make_unique<char[]>(2 * (valid_ + n) + 1);
      std::memcpy(bigger.get(), buffer_.get(), valid_);
      buffer_ = std::move(bigger);
      capacity_ = 2 * (valid_ + n);
    }
    std::memcpy(buffer_.get() + valid_, source_.data() + source_pos_, n);
    source_pos_ += n;
    const size_t from = valid_;
    valid_ += n;
    buffer_[valid_] = '\0';
    eof_ = source_pos_ == source_.size();
    return CheckNewBytes(from);
  }
  if (valid_ == capacity_) {
    // Not reached while a block holds any record the parser accepts.
    auto bigger = std::make_unique<char[]>(2 * capacity_ + 1);
    std::memcpy(bigger.get(), base, valid_);
    buffer_ = std::move(bigger);
    capacity_ *= 2;
  }
  for (;;) {
    const ssize_t got =
        ::read(input_.fd(), buffer_.get() + valid_, capacity_ - valid_);
    if (got < 0) {
      if (errno == EINTR) continue;
      return Status(StatusCode::kIoError,
                    name_ + ": cannot read (" + std::strerror(errno) + ")");
    }
    if (got == 0) {
      eof_ = true;
      buffer_[valid_] = '\0';
      return Status::Ok();
    }
    const size_t from = valid_;
    valid_ += static_cast<size_t>(got);
    buffer_[valid_] = '\0';
    return CheckNewBytes(from);
  }
}

Status CsvReader::Start() {
  while (!eof_ && valid_ < 3) {
    if (Status s = Refill(); !s.ok()) return s;
  }
  if (valid_ >= 3 && std::memcmp(buffer_.get(), "\xEF\xBB\xBF", 3) == 0) {
    bom_ = true;
    pos_ = 3;
  }
  bool need_more = false;
  for (;;) {
    if (csv_internal::SkipBlankLines(buffer_.get(), valid_, eof_, &pos_, &line_,
                                     &need_more)) {
      break;
    }
    if (!need_more) {
      return InvalidInput(name_ +
                          ": the file is empty (expected a header line)");
    }
    if (Status s = Refill(); !s.ok()) return s;
  }
  csv_internal::Record& record = *record_;
  for (;;) {
    Status status =
        csv_internal::ParseRecord(buffer_.get(), valid_, pos_, line_, eof_,
                                  name_, &unescaped_, &record, &need_more);
    if (!status.ok()) return status;
    if (!need_more) break;
    if (valid_ - pos_ > CsvTable::kMaxLineBytes + 2) {
      return InvalidInput(
          name_ + ":" + std::to_string(line_) + ": the line is longer than " +
          std::to_string(CsvTable::kMaxLineBytes >> 20) + " MiB");
    }
    if (Status s = Refill(); !s.ok()) return s;
  }
  raw_header_.assign(buffer_.get() + pos_, record.end - pos_);
  if (Status s = csv_internal::ReadHeader(buffer_.get(), pos_, record,
                                          unescaped_, name_, line_, &header_);
      !s.ok()) {
    return s;
  }
  pos_ = record.next;
  line_ += record.lines;
  return Status::Ok();
}

int CsvReader::ColumnIndex(std::string_view column_name) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column_name) return static_cast<int>(i);
  }
  return -1;
}

Status CsvReader::Where(const std::vector<RowCondition>& conditions) {
  Result<RowFilter> filter = RowFilter::Bind(conditions, header_, name_);
  if (!filter.ok()) return filter.status();
  filter_ = std::move(filter).value();
  return Status::Ok();
}

bool CsvReader::Next(Status* status) {
  for (;;) {
    if (!NextRecord(status)) {
      finished_ = status->ok();
      return false;
    }
    if (filter_.empty() ||
        filter_.Keep([this](int column) { return Field(column); })) {
      break;
    }
    ++skipped_;
  }
  ++row_;
  for (const CaptureTo& capture : captures_) {
    double value = std::numeric_limits<double>::quiet_NaN();
    if (!TryParseFiniteDouble(Field(capture.column), &value)) {
      value = std::numeric_limits<double>::quiet_NaN();
    }
    capture.values->push_back(value);
  }
  if (rows_ != nullptr) {
    rows_->Add(record_line_,
               rows_->has_raw_rows() ? RawRow() : std::string_view());
  }
  if (progress_ != nullptr && row_ % kProgressRows == 0) {
    const uint64_t size = input_.size();
    progress_->Update("reading", size == 0
                                     ? 0.0
                                     : static_cast<double>(consumed_ + pos_) /
                                           static_cast<double>(size));
  }
  return true;
}

bool CsvReader::NextRecord(Status* status) {
  unescaped_.clear();
  csv_internal::Record& record = *record_;
  bool need_more = false;
  for (;;) {
    if (!csv_internal::SkipBlankLines(buffer_.get(), valid_, eof_, &pos_,
                                      &line_, &need_more)) {
      if (!need_more) {
        if (progress_ != nullptr) progress_->Update("reading", 1.0);
        return false;
      }
    } else {
      Status s =
          csv_internal::ParseRecord(buffer_.get(), valid_, pos_, line_, eof_,
                                    name_, &unescaped_, &record, &need_more);
      if (!s.ok()) {
        *status = std::move(s);
        return false;
      }
      if (!need_more) break;
      if (valid_ - pos_ > CsvTable::kMaxLineBytes + 2) {
        *status = InvalidInput(
            name_ + ":" + std::to_string(line_) + ": the line is longer than " +
            std::to_string(CsvTable::kMaxLineBytes >> 20) + " MiB");
        return false;
      }
    }
    if (Status s = Refill(); !s.ok()) {
      *status = std::move(s);
      return false;
    }
  }
  const size_t found = record.extents.size() / 2;
  if (found != header_.size()) {
    *status = InvalidInput(name_ + ":" + std::to_string(line_) + ": expected " +
                           std::to_string(header_.size()) +
                           " fields (as in the header), found " +
                           std::to_string(found));
    return false;
  }
  record_begin_ = pos_;
  record_line_ = line_;
  pos_ = record.next;
  line_ += record.lines;
  return true;
}

std::string_view CsvReader::Field(int column) const {
  const csv_internal::Record& record = *record_;
  const uint32_t start = record.extents[2 * static_cast<size_t>(column)];
  const uint32_t length = record.extents[2 * static_cast<size_t>(column) + 1];
  if ((length & kEscapedBit) != 0) {
    for (const csv_internal::RecordEscape& escape : record.escapes) {
      if (escape.field == static_cast<uint64_t>(column)) {
        return std::string_view(unescaped_.data() + escape.offset,
                                escape.length);
      }
    }
  }
  return std::string_view(buffer_.get() + record_begin_ + start, length);
}

std::string_view CsvReader::RawRow() const {
  // The row ends after its last field (and that field's closing quote) and
  // any blanks that follow; a quoted field's text is preceded by its quote.
  const csv_internal::Record& record = *record_;
  const uint32_t start = record.extents[record.extents.size() - 2];
  const uint32_t length = record.extents.back() & ~kEscapedBit;
  const char* const row_text = buffer_.get() + record_begin_;
  const char* end = row_text + start + length;
  if (start > 0 && row_text[start - 1] == '"') ++end;
  while (IsBlank(*end)) ++end;
  return std::string_view(row_text, static_cast<size_t>(end - row_text));
}

std::string CsvReader::WhereAt(int64_t line, int column) const {
  return name_ + ":" + std::to_string(line) + ":" + std::to_string(column + 1) +
         " (" + header_[static_cast<size_t>(column)] + ")";
}

int64_t CsvReader::EstimatedRows() const {
  const uint64_t size = !from_memory_       ? input_.size()
                        : source_block_ > 0 ? source_.size()
                                            : capacity_;
  const uint64_t read = consumed_ + pos_;
  if (size == 0 || read == 0 || row_ < 0) return 0;
  return static_cast<int64_t>(static_cast<double>(row_ + 1) *
                              static_cast<double>(size) /
                              static_cast<double>(read)) +
         1;
}

}  // namespace macrocal
