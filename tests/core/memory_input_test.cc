// Text held in memory (memory_input.h) is read by every reader as a file
// is: the same checks and the same messages, under its name.
#include "macrocal/memory_input.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "macrocal/csv_reader.h"
#include "macrocal/csv_table.h"
#include "macrocal/input_file.h"
#include "macrocal/parameter_file.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

TEST(MemoryInput, ReadInputFileServesTheText) {
  const std::string text = "a,b\n1,2\n";
  MemoryInput input("DataFrame", text);
  EXPECT_TRUE(IsMemoryInputPath(input.path()));
  EXPECT_EQ(InputName(input.path()), "DataFrame");
  Result<std::string> read = ReadInputFile(input.path());
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(*read, text);
}

TEST(MemoryInput, PathsAreNeverFilePathsAndKeepEqualNamesApart) {
  MemoryInput a("DataFrame", "x\n1\n");
  MemoryInput b("DataFrame", "x\n2\n");
  EXPECT_NE(a.path(), b.path());
  EXPECT_EQ(a.path().front(), '\0');
  EXPECT_FALSE(IsMemoryInputPath("DataFrame"));
  EXPECT_FALSE(IsMemoryInputPath("-"));
  EXPECT_EQ(InputName("-"), "standard input");
  EXPECT_EQ(InputName("data.csv"), "data.csv");
  EXPECT_EQ(*ReadInputFile(b.path()), "x\n2\n");
  EXPECT_EQ(*ReadInputFile(a.path()), "x\n1\n");
}

TEST(MemoryInput, TheStreamingReaderReadsItAndNamesLineAndColumn) {
  MemoryInput input("DataFrame", "a,b\n1,2\n3,x\n");
  Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(input.path());
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  CsvReader& r = **reader;
  EXPECT_EQ(r.name(), "DataFrame");
  EXPECT_EQ(r.num_columns(), 2);
  Status status;
  ASSERT_TRUE(r.Next(&status));
  EXPECT_EQ(r.Field(1), "2");
  ASSERT_TRUE(r.Next(&status));
  EXPECT_EQ(r.Field(1), "x");
  // A DataFrame's second row (position 1) is line 3; b is column 2.
  EXPECT_EQ(r.Where(1), "DataFrame:3:2 (b)");
  EXPECT_FALSE(r.Next(&status));
  EXPECT_TRUE(status.ok()) << status.message();
}

TEST(MemoryInput, TableErrorsAreThoseOfTheSameText) {
  const std::string text = "a,b\n1,2\n3,\"x\n";
  MemoryInput input("DataFrame", text);
  Result<CsvTable> parsed = CsvTable::Parse(text, "DataFrame");
  ASSERT_FALSE(parsed.ok());
  Result<CsvTable> from_memory = CsvTable::ReadFile(input.path());
  ASSERT_FALSE(from_memory.ok());
  EXPECT_EQ(from_memory.status().message(), parsed.status().message());
  EXPECT_THAT(from_memory.status().message(), StartsWith("DataFrame:3"));
}

TEST(MemoryInput, ANulByteIsRefusedWithItsPosition) {
  MemoryInput input("DataFrame", std::string("a,b\n1,\0\n", 8));
  Result<std::string> read = ReadInputFile(input.path());
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().message(),
            "DataFrame:2:3: a NUL byte: this is binary data, not a text file");
}

TEST(MemoryInput, ParameterFilesAreReadFromMemory) {
  MemoryInput input("parameters", "{ not json");
  Result<ParameterFile> file = ReadParameterFile(input.path());
  ASSERT_FALSE(file.ok());
  EXPECT_THAT(file.status().message(), StartsWith("parameters"));
}

TEST(MemoryInput, AGoneInputIsNoSuchFile) {
  std::string path;
  {
    MemoryInput input("DataFrame", "a\n1\n");
    path = input.path();
  }
  EXPECT_FALSE(MemoryInputText(path));
  Result<std::string> read = ReadInputFile(path);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(read.status().message(), "DataFrame: no such file");
}

TEST(MemoryInput, AnEmptyTextIsAnEmptyInput) {
  MemoryInput input("empty", "");
  Result<std::string> read = ReadInputFile(input.path());
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(*read, "");
  Result<CsvTable> table = CsvTable::ReadFile(input.path());
  ASSERT_FALSE(table.ok());
  EXPECT_EQ(table.status().message(),
            CsvTable::Parse("", "empty").status().message());
}

}  // namespace
}  // namespace macrocal
