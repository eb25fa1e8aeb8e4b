// --where: RowCondition parsing and CsvReader::Where (row_filter.h).
#include "macrocal/row_filter.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "macrocal/csv_reader.h"

namespace macrocal {
namespace {

TEST(RowCondition, SplitsAtTheFirstEquals) {
  Result<RowCondition> c = ParseRowCondition("phase=a=b");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->column, "phase");
  EXPECT_EQ(c->value, "a=b");
  Result<RowCondition> empty = ParseRowCondition("note=");
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->value, "");
  EXPECT_FALSE(ParseRowCondition("channel").ok());
  EXPECT_FALSE(ParseRowCondition("=11").ok());
  EXPECT_EQ(RowConditionsText({{"a", "1"}, {"b", "x"}}), "a=1, b=x");
}

// The lines (in the file) of the rows kept, and their `id` fields.
struct Kept {
  std::vector<int64_t> lines;
  std::string ids;
  int64_t skipped = 0;
  Status status;
};

Kept Select(const std::string& text, const std::vector<RowCondition>& where,
            size_t block_bytes = 0) {
  Kept kept;
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::FromText(text, "t.csv", block_bytes);
  EXPECT_TRUE(reader.ok());
  CsvReader& r = **reader;
  kept.status = r.Where(where);
  if (!kept.status.ok()) return kept;
  InputRows rows(r.name(), r.header(), std::string(r.RawHeader()), true);
  r.RecordRows(&rows);
  Status status;
  int64_t expected_row = 0;
  while (r.Next(&status)) {
    EXPECT_EQ(r.row(), expected_row++);
    kept.lines.push_back(r.line());
    kept.ids += std::string(r.Field(0)) + ";";
  }
  kept.status = status;
  kept.skipped = r.skipped();
  EXPECT_EQ(rows.num_rows(), static_cast<int64_t>(kept.lines.size()));
  for (size_t i = 0; i < kept.lines.size(); ++i) {
    EXPECT_EQ(rows.LineNumber(static_cast<int64_t>(i)), kept.lines[i]);
  }
  return kept;
}

const char kTable[] =
    "id,phase,channel\n"
    "a,calibration,11\n"
    "b,test,11\n"
    "c,calibration,26\n"
    "\n"
    "d,\"calibration\",11.0\n"
    "e,calibration,1.1e1\n"
    "f,calibration,011\n"
    "g,,11\n";

TEST(CsvReaderWhere, KeepsRowsWhereEveryConditionHolds) {
  Kept k = Select(kTable, {{"phase", "calibration"}, {"channel", "11"}});
  ASSERT_TRUE(k.status.ok()) << k.status.message();
  // Numbers compare numerically: 11.0, 1.1e1 and 011 are 11.
  EXPECT_EQ(k.ids, "a;d;e;f;");
  EXPECT_EQ(k.lines, (std::vector<int64_t>{2, 6, 7, 8}));
  EXPECT_EQ(k.skipped, 3);
  // The same across small blocks.
  Kept blocks =
      Select(kTable, {{"phase", "calibration"}, {"channel", "11"}}, 7);
  EXPECT_EQ(blocks.ids, k.ids);
  EXPECT_EQ(blocks.lines, k.lines);
}

TEST(CsvReaderWhere, TextValuesCompareAsText) {
  EXPECT_EQ(Select(kTable, {{"phase", "test"}}).ids, "b;");
  EXPECT_EQ(Select(kTable, {{"phase", ""}}).ids, "g;");
  EXPECT_EQ(Select(kTable, {{"phase", "Calibration"}}).ids, "");
  // A value that is not a number matches only its own text.
  EXPECT_EQ(Select(kTable, {{"channel", "1.1e1"}}).ids, "a;b;d;e;f;g;");
  EXPECT_EQ(Select(kTable, {{"channel", "eleven"}}).ids, "");
  // No condition: every row.
  EXPECT_EQ(Select(kTable, {}).ids, "a;b;c;d;e;f;g;");
}

TEST(CsvReaderWhere, AMissingColumnIsNamed) {
  Kept k = Select(kTable, {{"phase", "test"}, {"chanel", "11"}});
  ASSERT_FALSE(k.status.ok());
  EXPECT_EQ(k.status.code(), StatusCode::kInvalidInput);
  EXPECT_EQ(k.status.message(),
            "t.csv: --where chanel=11: no column 'chanel' (columns: id, "
            "phase, channel)");
}

TEST(CsvReaderWhere, SkippedRowsAreStillChecked) {
  Kept k = Select("id,phase\na,x\nb,y,extra\nc,x\n", {{"phase", "x"}});
  ASSERT_FALSE(k.status.ok());
  EXPECT_NE(k.status.message().find("t.csv:3: expected 2 fields"),
            std::string::npos)
      << k.status.message();
}

}  // namespace
}  // namespace macrocal
