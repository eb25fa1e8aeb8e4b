// CsvReader against CsvTable: the same records, fields, lines, raw rows and
// errors, from memory, from a file read in several blocks and from a pipe;
// progress fractions that only grow.
#include "macrocal/csv_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "macrocal/csv_table.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

struct Rows {
  std::vector<std::vector<std::string>> fields;
  std::vector<int64_t> lines;
  std::vector<std::string> raw;
};

Result<Rows> ReadAll(CsvReader& reader) {
  Rows rows;
  Status status;
  while (reader.Next(&status)) {
    std::vector<std::string> fields;
    for (int c = 0; c < reader.num_columns(); ++c) {
      fields.emplace_back(reader.Field(c));
    }
    rows.fields.push_back(fields);
    rows.lines.push_back(reader.line());
    rows.raw.emplace_back(reader.RawRow());
  }
  if (!status.ok()) return status;
  return rows;
}

void ExpectSameAsTableInBlocks(const std::string& text, size_t block);

// The reader from memory, whole and in blocks of a few bytes, must agree
// with the table on `text`.
void ExpectSameAsTable(const std::string& text) {
  SCOPED_TRACE(text);
  for (size_t block : {0, 1, 2, 3, 8}) ExpectSameAsTableInBlocks(text, block);
}

void ExpectSameAsTableInBlocks(const std::string& text, size_t block) {
  SCOPED_TRACE(block);
  Result<CsvTable> table = CsvTable::Parse(text, "t.csv");
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::FromText(text, "t.csv", block);
  Result<Rows> rows = reader.ok() ? ReadAll(**reader) : reader.status();
  ASSERT_EQ(table.ok(), rows.ok())
      << (table.ok() ? rows.status().message() : table.status().message());
  if (!table.ok()) {
    EXPECT_EQ(table.status().message(), rows.status().message());
    return;
  }
  EXPECT_EQ((*reader)->header(), table->header());
  EXPECT_EQ((*reader)->RawHeader(), table->RawHeader());
  ASSERT_EQ(static_cast<int64_t>(rows->fields.size()), table->num_rows());
  for (int64_t r = 0; r < table->num_rows(); ++r) {
    for (int c = 0; c < table->num_columns(); ++c) {
      EXPECT_EQ(rows->fields[r][c], table->Field(r, c));
    }
    EXPECT_EQ(rows->lines[r], table->LineNumber(r));
    EXPECT_EQ(rows->raw[r], table->RawRow(r));
  }
}

TEST(CsvReaderTest, AgreesWithTheTable) {
  for (const std::string& text : std::vector<std::string>{
           "a,b\n1,2\n3,4\n",
           "a,b\n1,2\n3,4",
           "a,b\r\n1,2\r\n\"q\",\"r\"\r\n3, 4 \r\n",
           "\xEF\xBB\xBF"
           "a,b\n1,2\n",
           "\n\n  \na,b\n\n1,2\n\n\n3,4\n",
           "a,b\n1,\"two\nlines\"\n3,4\n\n5,6\n",
           "a,b\n1,\"\"\"\"\n\"x\"\"y\",\" z \"  \n",
           "a,b\r\n1,2\r",
           "a\n\"x\r\ny\"\r\n",
           "a,b\n5\"3,x\n",
           "",
           "\n\n",
           "a,a\n1,2\n",
           "a,,b\n",
           "a,b\n1\n",
           "a,b\n1,2,3\n",
           "a,b\n1,\"open\n",
           "a,b\n\"x\"y,2\n",
           "a,b\n1\r2,3\n",
           std::string("a,b\n1,2\n3,\0\n", 13),
       }) {
    ExpectSameAsTable(text);
  }
}

class CsvReaderFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_csv_reader_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& text) const {
    const std::string path = (dir_ / "in.csv").string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::filesystem::path dir_;
};

// Records of every length cross the 4 MiB block boundaries somewhere.
std::string LargeText() {
  std::string text = "id,value,note\n";
  for (int i = 0; text.size() < (size_t{9} << 20); ++i) {
    text += "d" + std::to_string(i) + "," + std::to_string(i * 0.25) + ",";
    if (i % 7 == 0) {
      text += "\"multi\nline, \"\"quoted\"\"\"";
    } else {
      text += std::string(static_cast<size_t>(i % 13), 'x');
    }
    text += i % 5 == 0 ? "\r\n" : "\n";
    if (i % 11 == 0) text += "\n";
  }
  return text;
}

TEST_F(CsvReaderFileTest, BlocksOfALargeFileAgreeWithTheTable) {
  const std::string text = LargeText();
  const std::string path = Write(text);
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_TRUE(table.ok()) << table.status().message();
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  Result<Rows> rows = ReadAll(**reader);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(static_cast<int64_t>(rows->fields.size()), table->num_rows());
  for (int64_t r = 0; r < table->num_rows(); ++r) {
    ASSERT_EQ(rows->fields[r][2], table->Field(r, 2)) << r;
    ASSERT_EQ(rows->lines[r], table->LineNumber(r)) << r;
    ASSERT_EQ(rows->raw[r], table->RawRow(r)) << r;
  }
}

TEST_F(CsvReaderFileTest, AnErrorLateInALargeFileNamesItsLine) {
  std::string text = LargeText();
  const int64_t lines = 1 + std::count(text.begin(), text.end(), '\n');
  text += "short\n";
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(Write(text));
  ASSERT_TRUE(reader.ok());
  Result<Rows> rows = ReadAll(**reader);
  ASSERT_FALSE(rows.ok());
  EXPECT_THAT(rows.status().message(),
              HasSubstr("in.csv:" + std::to_string(lines) +
                        ": expected 3 fields (as in the header), found 1"));
}

TEST_F(CsvReaderFileTest, StandardInputThroughAPipe) {
  const std::string text = LargeText();
  const std::string path = Write(text);
  // A pipe in place of standard input: what `macrocal fit -` reads.
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const int saved = ::dup(0);
  ASSERT_EQ(::dup2(fds[0], 0), 0);
  ::close(fds[0]);
  FILE* writer = nullptr;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(0);
    writer = ::fdopen(fds[1], "w");
    std::fwrite(text.data(), 1, text.size(), writer);
    std::fclose(writer);
    ::_exit(0);
  }
  ::close(fds[1]);
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open("-");
  Result<Rows> rows = reader.ok() ? ReadAll(**reader) : reader.status();
  ::dup2(saved, 0);
  ::close(saved);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_TRUE(table.ok());
  ASSERT_EQ(static_cast<int64_t>(rows->fields.size()), table->num_rows());
  EXPECT_EQ(rows->raw.back(), table->RawRow(table->num_rows() - 1));
  EXPECT_EQ(rows->lines.back(), table->LineNumber(table->num_rows() - 1));
}

class Fractions : public ProgressSink {
 public:
  void Update(std::string_view stage, double fraction) override {
    stages.emplace_back(stage);
    fractions.push_back(fraction);
  }
  std::vector<std::string> stages;
  std::vector<double> fractions;
};

TEST_F(CsvReaderFileTest, ProgressFractionsGrowToOne) {
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::Open(Write(LargeText()));
  ASSERT_TRUE(reader.ok());
  Fractions sink;
  (*reader)->ReportTo(&sink);
  ASSERT_TRUE(ReadAll(**reader).ok());
  ASSERT_GE(sink.fractions.size(), 3u);
  for (size_t i = 0; i < sink.fractions.size(); ++i) {
    EXPECT_EQ(sink.stages[i], "reading");
    EXPECT_GE(sink.fractions[i], 0.0);
    EXPECT_LE(sink.fractions[i], 1.0);
    if (i > 0) {
      EXPECT_GE(sink.fractions[i], sink.fractions[i - 1]);
    }
  }
  EXPECT_EQ(sink.fractions.back(), 1.0);
  EXPECT_LT(sink.fractions.front(), 0.5);
}

TEST_F(CsvReaderFileTest, PairObservationsFromAFileAndFromATableAgree) {
  std::string text = "transmitter,receiver,measured,truth\n";
  for (int i = 0; i < 20000; ++i) {
    text += "a-long-device-name-" + std::to_string(i % 977) + ",n" +
            std::to_string((i * 31) % 1009) + "," + std::to_string(i) +
            ".5,1e2\n";
  }
  PairColumns columns;
  columns.source = "transmitter";
  columns.target = "receiver";
  columns.value = "measured";
  columns.reference = "truth";
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(Write(text));
  ASSERT_TRUE(reader.ok());
  Result<PairObservations> streamed =
      ReadPairObservations(**reader, columns, PairReadOptions{});
  Result<CsvTable> table = CsvTable::Parse(text, "in.csv");
  ASSERT_TRUE(table.ok());
  Result<PairObservations> in_memory =
      ReadPairObservations(*table, columns, PairReadOptions{});
  ASSERT_TRUE(streamed.ok()) << streamed.status().message();
  ASSERT_TRUE(in_memory.ok());
  EXPECT_EQ(streamed->source, in_memory->source);
  EXPECT_EQ(streamed->target, in_memory->target);
  EXPECT_EQ(streamed->value, in_memory->value);
  EXPECT_EQ(streamed->devices.names(), in_memory->devices.names());
  EXPECT_EQ(streamed->devices.size(), 977 + 1009);
  EXPECT_EQ(
      streamed->devices.name(streamed->devices.Find("a-long-device-name-5")),
      "a-long-device-name-5");
  EXPECT_EQ(streamed->devices.Find("nope"), -1);
}

TEST_F(CsvReaderFileTest, BadIdAfterManyRowsIsReportedInFileOrder) {
  // A bad id (not UTF-8) on line 100 and a bad number on line 101: the id,
  // interned in a batch, is still the error reported.
  std::string text = "transmitter,receiver,measured\n";
  for (int i = 0; i < 98; ++i) text += "a,b,1\n";
  text += "\xff,b,1\n";
  text += "a,b,x\n";
  PairColumns columns;
  columns.source = "transmitter";
  columns.target = "receiver";
  columns.value = "measured";
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(Write(text));
  ASSERT_TRUE(reader.ok());
  Result<PairObservations> obs =
      ReadPairObservations(**reader, columns, PairReadOptions{});
  ASSERT_FALSE(obs.ok());
  EXPECT_THAT(obs.status().message(),
              HasSubstr("in.csv:100:1 (transmitter): device id '\\xff' is not "
                        "valid UTF-8"));
}

}  // namespace
}  // namespace macrocal
