// Replays every seed of tests/fuzz/corpus/<harness>/ and every input that
// fuzzing found in tests/fuzz/crashes/<harness>/ through the harness, so
// that the normal test run guards what the fuzzers found (README.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz/fuzz_support.h"

namespace macrocal::fuzz {
namespace {

namespace fs = std::filesystem;

struct Entry {
  const char* name;  // the folder under corpus/ and crashes/
  Harness harness;
};

const Entry kHarnesses[] = {
    {"csv_table", FuzzCsvTable},
    {"csv_reader", FuzzCsvReader},
    {"input_file", FuzzInputFile},
    {"pair_observations", FuzzPairObservations},
    {"event_observations", FuzzEventObservations},
    {"parameter_file", FuzzParameterFile},
    {"constraints", FuzzConstraints},
    {"exact_number", FuzzExactNumber},
    {"positions", FuzzPositions},
};

const fs::path kRoot = fs::path(MACROCAL_SOURCE_DIR) / "tests" / "fuzz";

std::vector<fs::path> Files(const fs::path& folder) {
  std::vector<fs::path> files;
  if (!fs::is_directory(folder)) return files;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && entry.path().filename() != "README.md") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

class CorpusReplay : public ::testing::TestWithParam<Entry> {};

// Runs every file of `folder`; returns how many.
int Replay(const Entry& entry, const fs::path& folder) {
  int count = 0;
  for (const fs::path& file : Files(folder)) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)),
                            std::istreambuf_iterator<char>());
    try {
      Run(entry.harness, reinterpret_cast<const uint8_t*>(bytes.data()),
          bytes.size());
    } catch (const PropertyFailure& failure) {
      ADD_FAILURE() << file.string() << ": " << failure.what();
    }
    ++count;
  }
  return count;
}

TEST_P(CorpusReplay, SeedsAndCrashesKeepTheProperties) {
  SetThrowOnFailure(true);
  const Entry& entry = GetParam();
  const int seeds = Replay(entry, kRoot / "corpus" / entry.name);
  EXPECT_GT(seeds, 0) << "no seed in corpus/" << entry.name;
  Replay(entry, kRoot / "crashes" / entry.name);
  SetThrowOnFailure(false);
}

TEST_P(CorpusReplay, HasADictionary) {
  EXPECT_TRUE(fs::is_regular_file(kRoot / "dictionaries" /
                                  (std::string(GetParam().name) + ".dict")));
}

INSTANTIATE_TEST_SUITE_P(Harnesses, CorpusReplay,
                         ::testing::ValuesIn(kHarnesses),
                         [](const ::testing::TestParamInfo<Entry>& param) {
                           return std::string(param.param.name);
                         });

}  // namespace
}  // namespace macrocal::fuzz
