// CsvReader against CsvTable on the same bytes, the reader taking the text
// whole and in blocks of 1, 2, 5 and 64 bytes: both accept the text or
// both refuse it with the same message (the reader after handing out the
// rows before the error); an accepted text gives the same header, fields,
// lines and raw rows. The streaming parser shares its
// record code with the table, so a difference is a bug of the blocks
// (csv/csv_record.h: "need more" at a block's end).
#include <memory>
#include <string>
#include <string_view>

#include "fuzz/fuzz_support.h"
#include "macrocal/csv_reader.h"
#include "macrocal/csv_table.h"

namespace macrocal::fuzz {

namespace {

// The table looks for NUL bytes in the whole text before anything else; the
// reader in each block as it arrives, so in small blocks an earlier error
// comes first. Then only the refusal must agree, not its message.
bool SameRefusal(const std::string& reader, const std::string& table) {
  return reader == table ||
         table.find(": a NUL byte: this is binary data") != std::string::npos;
}

// The reader taking the text `block` bytes at a time (0: whole).
void Compare(std::string_view data, const Result<CsvTable>& table,
             size_t block) {
  const std::string name = "in.csv";
  Result<std::unique_ptr<CsvReader>> opened =
      CsvReader::FromText(data, name, block);
  if (!opened.ok()) {
    FUZZ_CHECK(!table.ok(), "the reader refused what the table accepted: " +
                                opened.status().message());
    FUZZ_CHECK(SameRefusal(opened.status().message(), table.status().message()),
               "different errors: '" + opened.status().message() + "' vs '" +
                   table.status().message() + "'");
    return;
  }
  CsvReader& reader = **opened;
  Status status;
  int64_t row = 0;
  while (reader.Next(&status)) {
    // A stream hands out the rows before its first error (the table, which
    // reads everything first, has none to compare with): the error must
    // still come, with the table's message, below.
    if (!table.ok()) continue;
    FUZZ_CHECK(row < table->num_rows(), "the reader has more rows");
    FUZZ_CHECK(reader.line() == table->LineNumber(row), "different line");
    FUZZ_CHECK(reader.RawRow() == table->RawRow(row), "different raw row");
    for (int c = 0; c < reader.num_columns(); ++c) {
      FUZZ_CHECK(reader.Field(c) == table->Field(row, c), "different field");
    }
    ++row;
  }
  if (!status.ok()) {
    FUZZ_CHECK(!table.ok(), "the reader refused what the table accepted: " +
                                status.message());
    FUZZ_CHECK(SameRefusal(status.message(), table.status().message()),
               "different errors: '" + status.message() + "' vs '" +
                   table.status().message() + "'");
    return;
  }
  FUZZ_CHECK(table.ok(), "the reader accepted what the table refused: " +
                             table.status().message());
  FUZZ_CHECK(row == table->num_rows(), "the reader has fewer rows");
  FUZZ_CHECK(reader.header() == table->header(), "different header");
  FUZZ_CHECK(reader.RawHeader() == table->RawHeader(), "different raw header");
}

}  // namespace

void FuzzCsvReader(std::string_view data) {
  const Result<CsvTable> table = CsvTable::Parse(std::string(data), "in.csv");
  for (size_t block : {0, 1, 2, 5, 64}) Compare(data, table, block);
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzCsvReader)
