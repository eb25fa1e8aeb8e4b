#include "macrocal/csv_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <utility>

namespace macrocal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

CsvTable ParseOk(std::string text, std::string name = "t.csv") {
  Result<CsvTable> table = CsvTable::Parse(std::move(text), std::move(name));
  EXPECT_TRUE(table.ok()) << table.status().message();
  if (!table.ok()) return CsvTable();
  return std::move(table).value();
}

Status ParseError(std::string text, std::string name = "t.csv") {
  Result<CsvTable> table = CsvTable::Parse(std::move(text), std::move(name));
  EXPECT_FALSE(table.ok());
  return table.status();
}

// A fresh directory for files on disk, removed afterwards.
class CsvTableFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_csv_table_test." + std::to_string(::getpid()) + "." +
            std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  std::string WriteFile(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out << content;
    return path;
  }
  std::filesystem::path dir_;
};

// ---------------------------------------------------------------------------
// Structure.

TEST(CsvTableTest, ParsesHeaderAndRows) {
  const CsvTable table =
      ParseOk("transmitter,receiver,measured\nn1,n2,3.5\nn2,n3,-4\n");
  EXPECT_EQ(table.name(), "t.csv");
  EXPECT_THAT(table.header(),
              ::testing::ElementsAre("transmitter", "receiver", "measured"));
  EXPECT_EQ(table.num_columns(), 3);
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(0, 0), "n1");
  EXPECT_EQ(table.Field(0, 1), "n2");
  EXPECT_EQ(table.Field(0, 2), "3.5");
  EXPECT_EQ(table.Field(1, 0), "n2");
  EXPECT_EQ(table.Field(1, 2), "-4");
  EXPECT_EQ(table.LineNumber(0), 2);
  EXPECT_EQ(table.LineNumber(1), 3);
  EXPECT_EQ(table.RawHeader(), "transmitter,receiver,measured");
  EXPECT_EQ(table.RawRow(0), "n1,n2,3.5");
  EXPECT_EQ(table.RawRow(1), "n2,n3,-4");
}

TEST(CsvTableTest, ColumnIndex) {
  const CsvTable table = ParseOk("a,b,c\n1,2,3\n");
  EXPECT_EQ(table.ColumnIndex("a"), 0);
  EXPECT_EQ(table.ColumnIndex("c"), 2);
  EXPECT_EQ(table.ColumnIndex("d"), -1);
  EXPECT_EQ(table.ColumnIndex("A"), -1);
  EXPECT_EQ(table.ColumnIndex(""), -1);
}

TEST(CsvTableTest, HeaderOnlyHasZeroRows) {
  const CsvTable table = ParseOk("a,b\n");
  EXPECT_EQ(table.num_columns(), 2);
  EXPECT_EQ(table.num_rows(), 0);
  const CsvTable no_newline = ParseOk("a,b");
  EXPECT_EQ(no_newline.num_rows(), 0);
  EXPECT_EQ(no_newline.RawHeader(), "a,b");
}

TEST(CsvTableTest, SingleColumn) {
  const CsvTable table = ParseOk("x\n1\n2\n");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(1, 0), "2");
}

TEST(CsvTableTest, FinalLineWithoutNewline) {
  const CsvTable table = ParseOk("a,b\n1,2\n3,4");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(1, 1), "4");
  EXPECT_EQ(table.RawRow(1), "3,4");
}

TEST(CsvTableTest, EmptyFields) {
  const CsvTable table = ParseOk("a,b,c\n,,\n1,,3\n1,2,\n");
  ASSERT_EQ(table.num_rows(), 3);
  EXPECT_EQ(table.Field(0, 0), "");
  EXPECT_EQ(table.Field(0, 2), "");
  EXPECT_EQ(table.Field(1, 1), "");
  EXPECT_EQ(table.Field(2, 2), "");
  EXPECT_EQ(table.Field(2, 1), "2");
}

// ---------------------------------------------------------------------------
// Quoting.

TEST(CsvTableTest, QuotedFields) {
  const CsvTable table =
      ParseOk("name,\"note, with comma\"\n\"n1\",\"a,b\"\n\"\",x\n");
  EXPECT_EQ(table.header()[1], "note, with comma");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(0, 0), "n1");
  EXPECT_EQ(table.Field(0, 1), "a,b");
  EXPECT_EQ(table.Field(1, 0), "");
  EXPECT_EQ(table.Field(1, 1), "x");
  EXPECT_EQ(table.RawRow(0), "\"n1\",\"a,b\"");
  EXPECT_EQ(table.RawHeader(), "name,\"note, with comma\"");
}

TEST(CsvTableTest, DoubledQuotesAreUnescaped) {
  const CsvTable table = ParseOk(
      "a,b,c\n"
      "\"say \"\"hi\"\"\",plain,\"\"\"\"\n"
      "\"x\"\"y\",\"no escape\",\"\"\"lead\"\n");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(0, 0), "say \"hi\"");
  EXPECT_EQ(table.Field(0, 1), "plain");
  EXPECT_EQ(table.Field(0, 2), "\"");
  EXPECT_EQ(table.Field(1, 0), "x\"y");
  EXPECT_EQ(table.Field(1, 1), "no escape");
  EXPECT_EQ(table.Field(1, 2), "\"lead");
  // The raw row keeps the quoting as written.
  EXPECT_EQ(table.RawRow(0), "\"say \"\"hi\"\"\",plain,\"\"\"\"");
}

TEST(CsvTableTest, QuotedHeaderWithDoubledQuotes) {
  const CsvTable table = ParseOk("\"a\"\"b\",c\n1,2\n");
  EXPECT_EQ(table.header()[0], "a\"b");
  EXPECT_EQ(table.ColumnIndex("a\"b"), 0);
  EXPECT_EQ(table.Field(0, 0), "1");
}

TEST(CsvTableTest, QuotedFieldKeepsInnerSpacesAndOuterOnesAreTrimmed) {
  const CsvTable table = ParseOk("a,b\n  \" x \"  ,\t\"\ty\t\"\t\n");
  ASSERT_EQ(table.num_rows(), 1);
  EXPECT_EQ(table.Field(0, 0), " x ");
  EXPECT_EQ(table.Field(0, 1), "\ty\t");
}

TEST(CsvTableTest, QuotedFieldWithLineBreakSpansLines) {
  const CsvTable table = ParseOk("a,b\n1,\"two\nlines\"\n3,4\n\n5,6\n");
  ASSERT_EQ(table.num_rows(), 3);
  EXPECT_EQ(table.Field(0, 1), "two\nlines");
  EXPECT_EQ(table.LineNumber(0), 2);
  EXPECT_EQ(table.LineNumber(1), 4);
  EXPECT_EQ(table.LineNumber(2), 6);
  EXPECT_EQ(table.RawRow(0), "1,\"two\nlines\"");
}

TEST(CsvTableTest, RawRowEndsAfterTheLastField) {
  const CsvTable table = ParseOk(
      "a,b\n"
      "1,\"x\"  \n"
      "2,\"y\"\"z\" \t\r\n"
      "3,\n"
      "4,  \r\n"
      "5,\"\"\n"
      "\"6\",w \n"
      "7,\"multi\nline\"\n");
  ASSERT_EQ(table.num_rows(), 7);
  EXPECT_EQ(table.RawRow(0), "1,\"x\"  ");
  EXPECT_EQ(table.RawRow(1), "2,\"y\"\"z\" \t");
  EXPECT_EQ(table.Field(1, 1), "y\"z");
  EXPECT_EQ(table.RawRow(2), "3,");
  EXPECT_EQ(table.RawRow(3), "4,  ");
  EXPECT_EQ(table.Field(3, 1), "");
  EXPECT_EQ(table.RawRow(4), "5,\"\"");
  EXPECT_EQ(table.Field(4, 1), "");
  EXPECT_EQ(table.RawRow(5), "\"6\",w ");
  EXPECT_EQ(table.Field(5, 1), "w");
  EXPECT_EQ(table.RawRow(6), "7,\"multi\nline\"");
}

TEST(CsvTableTest, LongRowsSwitchToWideStorage) {
  // Rows of 32 KiB or more need wider offsets; rows before and after must
  // keep their fields, escapes and line numbers.
  const std::string long_field(40000, 'x');
  std::string text = "a,b,c\n";
  text += "1,\"q\"\"1\",short\n";
  text += "\n";
  text += "2," + long_field + ",\"" + long_field + "\"\"\"\n";
  text += "3,\"q\"\"3\", tail \n";
  const CsvTable table = ParseOk(text);
  ASSERT_EQ(table.num_rows(), 3);
  EXPECT_EQ(table.Field(0, 1), "q\"1");
  EXPECT_EQ(table.Field(0, 2), "short");
  EXPECT_EQ(table.RawRow(0), "1,\"q\"\"1\",short");
  EXPECT_EQ(table.Field(1, 1), long_field);
  EXPECT_EQ(table.Field(1, 2), long_field + "\"");
  EXPECT_EQ(table.RawRow(1).size(), 2 + 40000 + 1 + 40004);
  EXPECT_EQ(table.Field(2, 0), "3");
  EXPECT_EQ(table.Field(2, 1), "q\"3");
  EXPECT_EQ(table.Field(2, 2), "tail");
  EXPECT_EQ(table.RawRow(2), "3,\"q\"\"3\", tail ");
  EXPECT_EQ(table.LineNumber(0), 2);
  EXPECT_EQ(table.LineNumber(1), 4);
  EXPECT_EQ(table.LineNumber(2), 5);
}

TEST(CsvTableTest, LongFirstRow) {
  const std::string long_field(70000, 'y');
  const CsvTable table = ParseOk("a,b\n" + long_field + ",1\n2,3\n");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(0, 0), long_field);
  EXPECT_EQ(table.Field(1, 1), "3");
  EXPECT_EQ(table.RawRow(1), "2,3");
}

TEST(CsvTableTest, ManyEscapedFields) {
  std::string text = "k,v\n";
  for (int i = 0; i < 1000; ++i) {
    text += std::to_string(i) + (i % 3 == 0 ? ",\"a\"\"" : ",\"b") +
            std::to_string(i) + "\"\n";
  }
  const CsvTable table = ParseOk(text);
  ASSERT_EQ(table.num_rows(), 1000);
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(table.Field(i, 1),
              (i % 3 == 0 ? "a\"" : "b") + std::to_string(i));
  }
}

TEST(CsvTableTest, UnterminatedQuoteAfterAMultiLineField) {
  const Status status = ParseError("a,b\n\"x\ny\",\"z\n");
  EXPECT_THAT(status.message(), StartsWith("t.csv:3:2: "));
}

TEST(CsvTableTest, WrongFieldCountAfterAMultiLineField) {
  const Status status = ParseError("a,b\n\"x\n\ny\",1\n2\n");
  EXPECT_EQ(status.message(),
            "t.csv:5: expected 2 fields (as in the header), found 1");
}

TEST(CsvTableTest, EmbeddedNulIsRefused) {
  const Status status = ParseError(std::string("a,b\n1,2\nx\0y,z\n", 14));
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:3: "));
  EXPECT_THAT(status.message(), HasSubstr("NUL byte"));
}

TEST(CsvTableTest, CarriageReturnThatEndsNoLineIsRefused) {
  // CR-only line endings (classic Mac OS): one long header line.
  Status status = ParseError("a,b\r1,2\r3,4\r");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:1:2: "));
  EXPECT_THAT(status.message(), HasSubstr("CR-only line endings"));
  // Inside a data field, and after a quoted field.
  EXPECT_THAT(ParseError("a,b\n1,x\ry\n").message(), StartsWith("t.csv:2:2: "));
  EXPECT_THAT(ParseError("a,b\n1,\"x\"\ry\n").message(),
              StartsWith("t.csv:2:2: "));
  // Inside quotes a CR is data; before LF or at the end it ends the line.
  const CsvTable table = ParseOk("a,b\r\n1,\"x\ry\"\r\n2,z\r");
  ASSERT_EQ(table.num_rows(), 2);
  EXPECT_EQ(table.Field(0, 1), "x\ry");
  EXPECT_EQ(table.Field(1, 1), "z");
}

TEST(CsvTableTest, QuoteInsideUnquotedFieldIsLiteral) {
  const CsvTable table = ParseOk("a,b\n5\"3,x\n");
  EXPECT_EQ(table.Field(0, 0), "5\"3");
}

TEST(CsvTableTest, UnterminatedQuoteNamesLineAndColumn) {
  const Status status = ParseError("a,b,c\n1,2,3\n4,\"5,6\n7,8,9\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:3:2: "));
  EXPECT_THAT(status.message(), HasSubstr("unterminated"));
}

TEST(CsvTableTest, UnterminatedQuoteInHeader) {
  const Status status = ParseError("\"a,b\n1,2\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:1:1: "));
  EXPECT_THAT(status.message(), HasSubstr("unterminated"));
}

TEST(CsvTableTest, TextAfterClosingQuoteIsAnError) {
  const Status status = ParseError("a,b\n1,\"2\"x\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:2:2: "));
  EXPECT_THAT(status.message(), HasSubstr("closing quote"));
}

// ---------------------------------------------------------------------------
// Line endings, BOM, whitespace, blank lines.

TEST(CsvTableTest, CrLfLineEndings) {
  const CsvTable table = ParseOk("a,b\r\n1,2\r\n\"q\",\"r\"\r\n3, 4 \r\n");
  EXPECT_EQ(table.RawHeader(), "a,b");
  EXPECT_EQ(table.header()[1], "b");
  ASSERT_EQ(table.num_rows(), 3);
  EXPECT_EQ(table.Field(0, 1), "2");
  EXPECT_EQ(table.Field(1, 1), "r");
  EXPECT_EQ(table.Field(2, 1), "4");
  EXPECT_EQ(table.RawRow(0), "1,2");
  EXPECT_EQ(table.RawRow(1), "\"q\",\"r\"");
  EXPECT_EQ(table.RawRow(2), "3, 4 ");
  EXPECT_EQ(table.LineNumber(2), 4);
}

TEST(CsvTableTest, CrLfWithoutFinalNewlineAndTrailingCr) {
  const CsvTable table = ParseOk("a,b\r\n1,2\r");
  ASSERT_EQ(table.num_rows(), 1);
  EXPECT_EQ(table.Field(0, 1), "2");
  EXPECT_EQ(table.RawRow(0), "1,2");
}

TEST(CsvTableTest, CrInsideQuotedFieldIsKept) {
  const CsvTable table = ParseOk("a\r\n\"x\r\ny\"\r\n");
  ASSERT_EQ(table.num_rows(), 1);
  EXPECT_EQ(table.Field(0, 0), "x\r\ny");
}

TEST(CsvTableTest, Utf8BomIsSkipped) {
  const CsvTable table = ParseOk("\xEF\xBB\xBFtransmitter,receiver\nn1,n2\n");
  EXPECT_EQ(table.header()[0], "transmitter");
  EXPECT_EQ(table.ColumnIndex("transmitter"), 0);
  EXPECT_EQ(table.RawHeader(), "transmitter,receiver");
  EXPECT_EQ(table.LineNumber(0), 2);
}

TEST(CsvTableTest, BomOnlyInTheFirstPosition) {
  // A BOM later on is data, not skipped.
  const CsvTable table = ParseOk("a\n\xEF\xBB\xBFx\n");
  EXPECT_EQ(table.Field(0, 0), "\xEF\xBB\xBFx");
}

TEST(CsvTableTest, TrimsSpacesAndTabsAroundUnquotedFields) {
  const CsvTable table = ParseOk(" a ,\tb\t, c c \n  1 ,\t 2 \t,3   \n");
  EXPECT_THAT(table.header(), ::testing::ElementsAre("a", "b", "c c"));
  ASSERT_EQ(table.num_rows(), 1);
  EXPECT_EQ(table.Field(0, 0), "1");
  EXPECT_EQ(table.Field(0, 1), "2");
  EXPECT_EQ(table.Field(0, 2), "3");
  EXPECT_EQ(table.RawRow(0), "  1 ,\t 2 \t,3   ");
}

TEST(CsvTableTest, BlankLinesAreSkippedButCounted) {
  const CsvTable table =
      ParseOk("\n  \na,b\n\n1,2\n \t \n\r\n3,4\n\n\n5,6\n\n   ");
  EXPECT_EQ(table.RawHeader(), "a,b");
  ASSERT_EQ(table.num_rows(), 3);
  EXPECT_EQ(table.LineNumber(0), 5);
  EXPECT_EQ(table.LineNumber(1), 8);
  EXPECT_EQ(table.LineNumber(2), 11);
  EXPECT_EQ(table.Field(2, 1), "6");
  EXPECT_EQ(table.Where(1, 1), "t.csv:8:2 (b)");
}

TEST(CsvTableTest, WhereNamesFileLineColumnAndHeader) {
  std::string text = "transmitter,receiver,measured\n";
  for (int line = 2; line < 17; ++line) text += "n1,n2,1\n";
  text += "n" + std::string("123") + ",n7,42.5\n";
  const CsvTable table = ParseOk(text, "obs.csv");
  ASSERT_EQ(table.num_rows(), 16);
  EXPECT_EQ(table.LineNumber(15), 17);
  EXPECT_EQ(table.Where(15, 2), "obs.csv:17:3 (measured)");
  EXPECT_EQ(table.Where(0, 0), "obs.csv:2:1 (transmitter)");
}

// ---------------------------------------------------------------------------
// Errors.

TEST(CsvTableTest, TooFewFields) {
  const Status status = ParseError("a,b,c\n1,2,3\n4,5\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_EQ(status.message(),
            "t.csv:3: expected 3 fields (as in the header), found 2");
}

TEST(CsvTableTest, TooManyFields) {
  const Status status = ParseError("a,b\n1,2,3,4\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_EQ(status.message(),
            "t.csv:2: expected 2 fields (as in the header), found 4");
}

TEST(CsvTableTest, WrongFieldCountLineCountsBlankLinesAndCrLf) {
  const Status status = ParseError("a,b\r\n1,2\r\n\r\n  \r\n3\r\n");
  EXPECT_EQ(status.message(),
            "t.csv:5: expected 2 fields (as in the header), found 1");
}

TEST(CsvTableTest, CommaInsideQuotesDoesNotCountAsSeparator) {
  const Status status = ParseError("a,b\n\"1,2\"\n");
  EXPECT_EQ(status.message(),
            "t.csv:2: expected 2 fields (as in the header), found 1");
}

TEST(CsvTableTest, EmptyTextIsAnError) {
  for (const std::string& text :
       {std::string(), std::string("\n"), std::string("\n \n\t\r\n  "),
        std::string("\xEF\xBB\xBF"), std::string("\xEF\xBB\xBF\r\n")}) {
    const Status status = ParseError(text);
    EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
    EXPECT_EQ(status.message(),
              "t.csv: the file is empty (expected a header line)");
  }
}

TEST(CsvTableTest, DuplicateHeaderName) {
  const Status status = ParseError("a,b,a\n1,2,3\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:1:3: "));
  EXPECT_THAT(status.message(), HasSubstr("duplicate column name 'a'"));
  EXPECT_THAT(status.message(), HasSubstr("column 1"));
}

TEST(CsvTableTest, DuplicateHeaderNameAfterTrimming) {
  const Status status = ParseError("a, b ,b\n");
  EXPECT_THAT(status.message(), StartsWith("t.csv:1:3: "));
  EXPECT_THAT(status.message(), HasSubstr("duplicate"));
}

TEST(CsvTableTest, EmptyHeaderName) {
  const Status status = ParseError("a,,b\n1,2,3\n");
  EXPECT_EQ(status.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(status.message(), StartsWith("t.csv:1:2: "));
  EXPECT_THAT(status.message(), HasSubstr("empty column name"));

  EXPECT_THAT(ParseError("a,b,\n").message(), StartsWith("t.csv:1:3: "));
  EXPECT_THAT(ParseError("a,  \"\"\n").message(), StartsWith("t.csv:1:2: "));
}

TEST(CsvTableTest, HeaderErrorsNameItsRealLine) {
  EXPECT_THAT(ParseError("\n\na,a\n").message(), StartsWith("t.csv:3:2: "));
}

// ---------------------------------------------------------------------------
// Ownership: fields stay valid when the table is moved or copied (short texts
// live in the string's small buffer, whose address changes on a move).

TEST(CsvTableTest, MovedAndCopiedTablesKeepTheirFields) {
  CsvTable table = ParseOk("a,b\n1,\"\"\"\"\n");
  CsvTable moved = std::move(table);
  EXPECT_EQ(moved.RawHeader(), "a,b");
  EXPECT_EQ(moved.Field(0, 0), "1");
  EXPECT_EQ(moved.Field(0, 1), "\"");
  EXPECT_EQ(moved.RawRow(0), "1,\"\"\"\"");
  const CsvTable copy = moved;
  EXPECT_EQ(copy.RawHeader(), "a,b");
  EXPECT_EQ(copy.Field(0, 0), "1");
  EXPECT_EQ(copy.Field(0, 1), "\"");
}

TEST(CsvTableTest, ManyRows) {
  std::string text = "transmitter,receiver,measured,truth\n";
  constexpr int kRows = 100000;
  for (int i = 0; i < kRows; ++i) {
    text += "n" + std::to_string(i) + ",n" + std::to_string(i + 1) + "," +
            std::to_string(i) + ".5,\"" + std::to_string(-i) + "\"\n";
  }
  const CsvTable table = ParseOk(std::move(text));
  ASSERT_EQ(table.num_rows(), kRows);
  EXPECT_EQ(table.Field(kRows - 1, 0), "n99999");
  EXPECT_EQ(table.Field(kRows - 1, 2), "99999.5");
  EXPECT_EQ(table.Field(kRows - 1, 3), "-99999");
  EXPECT_EQ(table.LineNumber(kRows - 1), kRows + 1);
}

// ---------------------------------------------------------------------------
// Files.

TEST_F(CsvTableFileTest, ReadsFile) {
  const std::string path = WriteFile("obs.csv",
                                     "\xEF\xBB\xBF"
                                     "a,b\r\n1,\"x\"\"y\"\r\n\r\n2,3\r\n");
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_TRUE(table.ok()) << table.status().message();
  EXPECT_EQ(table->name(), path);
  ASSERT_EQ(table->num_rows(), 2);
  EXPECT_EQ(table->Field(0, 1), "x\"y");
  EXPECT_EQ(table->Field(1, 1), "3");
  EXPECT_EQ(table->Where(1, 0), path + ":4:1 (a)");
}

TEST_F(CsvTableFileTest, ErrorsNameThePath) {
  const std::string path = WriteFile("bad.csv", "a,b\n1\n");
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().message(),
            path + ":2: expected 2 fields (as in the header), found 1");
}

TEST_F(CsvTableFileTest, MissingFile) {
  const std::string path = (dir_ / "missing.csv").string();
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(table.status().message(), path + ": no such file");

  const std::string in_missing_dir = (dir_ / "nodir" / "x.csv").string();
  EXPECT_EQ(CsvTable::ReadFile(in_missing_dir).status().code(),
            StatusCode::kNotFound);
}

TEST_F(CsvTableFileTest, DirectoryIsNotAFile) {
  Result<CsvTable> table = CsvTable::ReadFile(dir_.string());
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().code(), StatusCode::kInvalidInput);
  EXPECT_THAT(table.status().message(), StartsWith(dir_.string() + ": "));
}

TEST_F(CsvTableFileTest, UnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root can read any file";
  const std::string path = WriteFile("secret.csv", "a\n1\n");
  ASSERT_EQ(::chmod(path.c_str(), 0), 0);
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_FALSE(table.ok());
  EXPECT_TRUE(table.status().code() == StatusCode::kNotFound ||
              table.status().code() == StatusCode::kIoError);
  EXPECT_THAT(table.status().message(), StartsWith(path + ": "));
}

TEST_F(CsvTableFileTest, EmptyFile) {
  for (const std::string& content : {std::string(), std::string("\n\n  \n")}) {
    const std::string path = WriteFile("empty.csv", content);
    Result<CsvTable> table = CsvTable::ReadFile(path);
    ASSERT_FALSE(table.ok());
    EXPECT_EQ(table.status().code(), StatusCode::kInvalidInput);
    EXPECT_EQ(table.status().message(),
              path + ": the file is empty (expected a header line)");
  }
}

TEST_F(CsvTableFileTest, LargerThanOneReadBuffer) {
  std::string content = "k,v\n";
  for (int i = 0; i < 50000; ++i) content += std::to_string(i) + ",x\n";
  const std::string path = WriteFile("big.csv", content);
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_TRUE(table.ok()) << table.status().message();
  EXPECT_EQ(table->num_rows(), 50000);
  EXPECT_EQ(table->Field(49999, 0), "49999");
}

// ---------------------------------------------------------------------------
// ParseFiniteDouble.

double ParseOkDouble(std::string_view text) {
  Result<double> value = ParseFiniteDouble(text, "w", "x");
  EXPECT_TRUE(value.ok()) << text << ": " << value.status().message();
  return value.ok() ? *value : std::numeric_limits<double>::quiet_NaN();
}

TEST(ParseFiniteDoubleTest, ParsesNumbers) {
  EXPECT_EQ(ParseOkDouble("0"), 0.0);
  EXPECT_EQ(ParseOkDouble("3.5"), 3.5);
  EXPECT_EQ(ParseOkDouble("-3.5"), -3.5);
  EXPECT_EQ(ParseOkDouble("+3.5"), 3.5);
  EXPECT_EQ(ParseOkDouble("1e3"), 1000.0);
  EXPECT_EQ(ParseOkDouble("1E-3"), 0.001);
  EXPECT_EQ(ParseOkDouble("+1e+3"), 1000.0);
  EXPECT_EQ(ParseOkDouble(".5"), 0.5);
  EXPECT_EQ(ParseOkDouble("5."), 5.0);
  EXPECT_EQ(ParseOkDouble("007"), 7.0);
  EXPECT_TRUE(std::signbit(ParseOkDouble("-0")));
  EXPECT_EQ(ParseOkDouble("1.7976931348623157e308"),
            std::numeric_limits<double>::max());
  EXPECT_EQ(ParseOkDouble("4.9406564584124654e-324"),
            std::numeric_limits<double>::denorm_min());
}

TEST(ParseFiniteDoubleTest, UnderflowGivesTheNearestDouble) {
  EXPECT_EQ(ParseOkDouble("1e-400"), 0.0);
  EXPECT_TRUE(std::signbit(ParseOkDouble("-1e-400")));
}

TEST(ParseFiniteDoubleTest, FullPrecision) {
  EXPECT_EQ(ParseOkDouble("8605378893.865"), 8605378893.865);
  EXPECT_EQ(ParseOkDouble("1e13"), 1e13);
  EXPECT_EQ(ParseOkDouble("10000000000000"), 1e13);
  // 1e13 + 0.001 is not 1e13 in double precision (the spacing there is
  // 2^-9); a parser that loses digits returns 1e13.
  const double sum = 1e13 + 0.001;
  ASSERT_NE(sum, 1e13);
  EXPECT_EQ(ParseOkDouble("10000000000000.001"), sum);
  EXPECT_EQ(ParseOkDouble("0.1"), 0.1);
  EXPECT_EQ(ParseOkDouble("123456789.123456789"), 123456789.123456789);
}

TEST(ParseFiniteDoubleTest, SeventeenDigitsRoundTrip) {
  std::mt19937_64 random(42);
  int checked = 0;
  while (checked < 20000) {
    const uint64_t bits = random();
    double value;
    std::memcpy(&value, &bits, sizeof value);
    if (!std::isfinite(value)) continue;
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
    const double parsed = ParseOkDouble(buffer);
    ASSERT_EQ(std::memcmp(&parsed, &value, sizeof value), 0) << buffer;
    ++checked;
  }
  for (double value : {8605378893.865, 1e13 + 0.001, 0.1 + 0.2, -1.0 / 3.0,
                       6.02214076e23, 2.2250738585072014e-308}) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.17g", value);
    EXPECT_EQ(ParseOkDouble(buffer), value) << buffer;
  }
}

TEST(ParseFiniteDoubleTest, EmptyText) {
  Result<double> value = ParseFiniteDouble("", "obs.csv:3:3 (measured)", "x");
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(value.status().message(), "obs.csv:3:3 (measured): x is empty");
}

TEST(ParseFiniteDoubleTest, NotANumber) {
  Result<double> value =
      ParseFiniteDouble("abc", "obs.csv:3:3 (measured)", "the distance");
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(value.status().message(),
            "obs.csv:3:3 (measured): the distance 'abc' is not a number");
  for (const char* text :
       {"1.5x", "1.5 ", " 1.5", "1,5", "1e", "e5", "0x10", "--1", "+-1", "++1",
        "+", "-", ".", "1..2", "1e5.5", "1 2"}) {
    Result<double> bad = ParseFiniteDouble(text, "w", "x");
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.status().code(), StatusCode::kInvalidInput);
    EXPECT_EQ(bad.status().message(),
              "w: x '" + std::string(text) + "' is not a number");
  }
}

TEST(ParseFiniteDoubleTest, NotFinite) {
  Result<double> value = ParseFiniteDouble("nan", "w", "x");
  ASSERT_FALSE(value.ok());
  EXPECT_EQ(value.status().code(), StatusCode::kInvalidInput);
  EXPECT_EQ(value.status().message(), "w: x 'nan' is not finite");
  for (const char* text : {"NaN", "-nan", "+nan", "inf", "-inf", "+inf", "INF",
                           "infinity", "-Infinity", "nan(1)"}) {
    Result<double> bad = ParseFiniteDouble(text, "w", "x");
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.status().message(),
              "w: x '" + std::string(text) + "' is not finite");
  }
}

TEST(ParseFiniteDoubleTest, OverflowIsNotFinite) {
  for (const char* text : {"1e400", "-1e400", "+2e308"}) {
    Result<double> bad = ParseFiniteDouble(text, "w", "x");
    ASSERT_FALSE(bad.ok()) << text;
    EXPECT_EQ(bad.status().code(), StatusCode::kInvalidInput);
    EXPECT_THAT(bad.status().message(),
                StartsWith("w: x '" + std::string(text) + "' is not finite"));
  }
}

TEST(ParseFiniteDoubleTest, ParsesFieldsOfATable) {
  const CsvTable table = ParseOk("measured\n 8605378893.865 \n\"+1e13\"\n");
  EXPECT_EQ(ParseOkDouble(table.Field(0, 0)), 8605378893.865);
  EXPECT_EQ(ParseOkDouble(table.Field(1, 0)), 1e13);
}

// ---------------------------------------------------------------------------
// CsvEscape.

TEST(CsvEscapeTest, PlainFieldsAreUnchanged) {
  EXPECT_EQ(CsvEscape(""), "");
  EXPECT_EQ(CsvEscape("n123"), "n123");
  EXPECT_EQ(CsvEscape("-1.5e3"), "-1.5e3");
  EXPECT_EQ(CsvEscape("a b"), "a b");
}

TEST(CsvEscapeTest, QuotesWhenNeeded) {
  EXPECT_EQ(CsvEscape("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvEscape("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvEscape("\""), "\"\"\"\"");
  EXPECT_EQ(CsvEscape("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(CsvEscape("cr\r"), "\"cr\r\"");
  // Leading or trailing blanks would be trimmed by a reader.
  EXPECT_EQ(CsvEscape(" x"), "\" x\"");
  EXPECT_EQ(CsvEscape("x\t"), "\"x\t\"");
}

TEST(CsvEscapeTest, RoundTripsThroughTheParser) {
  const std::vector<std::string> fields = {
      "plain", "a,b", "\"", "say \"hi\"", "two\nlines", " pad ", "", "x\r\ny"};
  std::string text;
  for (size_t i = 0; i < fields.size(); ++i) {
    text += (i ? "," : "") + std::string("c") + std::to_string(i);
  }
  text += "\n";
  for (size_t i = 0; i < fields.size(); ++i) {
    text += (i ? "," : "") + CsvEscape(fields[i]);
  }
  text += "\n";
  const CsvTable table = ParseOk(text);
  ASSERT_EQ(table.num_rows(), 1);
  for (size_t i = 0; i < fields.size(); ++i) {
    EXPECT_EQ(table.Field(0, static_cast<int>(i)), fields[i]) << i;
  }
}

TEST(CsvEscapeTest, RandomTablesRoundTrip) {
  // Random fields (separators, quotes, line breaks, blanks), written with
  // CsvEscape and random line endings and blank lines, read back exactly.
  std::mt19937 random(7);
  const std::string alphabet = "ab1.,\"\r\n \t";
  for (int trial = 0; trial < 200; ++trial) {
    const int columns = 2 + static_cast<int>(random() % 4);
    const int rows = static_cast<int>(random() % 30);
    const bool long_rows = trial % 50 == 49;
    std::vector<std::vector<std::string>> expected(rows);
    std::vector<std::string> raw(rows);
    std::vector<int64_t> lines(rows);
    std::string text;
    int64_t line = 1;
    for (int c = 0; c < columns; ++c)
      text += (c ? ",h" : "h") + std::to_string(c);
    text += "\n";
    for (int r = 0; r < rows; ++r) {
      while (random() % 4 == 0) {
        text += random() % 2 ? " \t\n" : "\r\n";
        ++line;
      }
      ++line;
      lines[r] = line;
      for (int c = 0; c < columns; ++c) {
        std::string field;
        const size_t length = long_rows && c == 0 ? 40000 : random() % 6;
        for (size_t i = 0; i < length; ++i) {
          field += alphabet[random() % alphabet.size()];
        }
        const std::string escaped = CsvEscape(field);
        for (char ch : escaped) line += ch == '\n';
        raw[r] += (c ? "," : "") + escaped;
        expected[r].push_back(field);
      }
      text += raw[r] + (random() % 2 ? "\r\n" : "\n");
    }
    const CsvTable table = ParseOk(text);
    ASSERT_EQ(table.num_rows(), rows) << text;
    for (int r = 0; r < rows; ++r) {
      EXPECT_EQ(table.RawRow(r), raw[r]);
      EXPECT_EQ(table.LineNumber(r), lines[r]) << text;
      for (int c = 0; c < columns; ++c) {
        ASSERT_EQ(table.Field(r, c), expected[r][c]) << text;
      }
    }
  }
}

}  // namespace
}  // namespace macrocal
