// Parse benchmark: reading pair observations from CSV, as `macrocal fit`
// does (CsvReader streaming the file in blocks, numbers, device ids).
//
//   build/release/tests/benchmarks/parse_benchmark [--benchmark_filter=...] a
//   synthetic file MACROCAL_PARSE_CSV=/tmp/pd/rgg_100k.csv .../parse_benchmark
//
// The synthetic file is written once to $TMPDIR (default /tmp): 2 000 000
// rows "n<id>,n<id>,<measured>,<truth>" among 100 000 devices, like the
// random networks of ../shared/peers/gen.py. Reported: bytes/s of CSV and
// rows/s ("items"). The columns are transmitter, receiver, measured, truth.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <random>
#include <string>

#include "macrocal/csv_reader.h"
#include "macrocal/csv_table.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal {
namespace {

std::string SyntheticFile() {
  const char* tmp = std::getenv("TMPDIR");
  const std::string path =
      std::string(tmp ? tmp : "/tmp") + "/macrocal_parse_benchmark_2m.csv";
  if (std::ifstream(path).good()) return path;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> device(0, 99999);
  std::uniform_real_distribution<double> range(1.0, 500.0);
  std::string text = "transmitter,receiver,measured,truth\n";
  char line[96];
  for (int i = 0; i < 2000000; ++i) {
    const double truth = range(rng);
    std::snprintf(line, sizeof line, "n%d,n%d,%.3f,%.3f\n", device(rng),
                  device(rng), truth * 1.1 + 30.0, truth);
    text += line;
  }
  const std::string partial = path + ".part";
  std::ofstream(partial, std::ios::binary) << text;
  std::rename(partial.c_str(), path.c_str());
  return path;
}

std::string InputPath() {
  const char* given = std::getenv("MACROCAL_PARSE_CSV");
  return given ? std::string(given) : SyntheticFile();
}

PairColumns RangingColumns() {
  PairColumns columns;
  columns.source = "transmitter";
  columns.target = "receiver";
  columns.value = "measured";
  columns.reference = "truth";
  return columns;
}

int64_t FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  return static_cast<int64_t>(in.tellg());
}

// The whole read: open, stream, parse numbers, intern ids.
void BM_ReadPairObservations(benchmark::State& state) {
  const std::string path = InputPath();
  const PairColumns columns = RangingColumns();
  int64_t rows = 0;
  for (auto _ : state) {
    Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(path);
    if (!reader.ok()) {
      state.SkipWithError(reader.status().message().c_str());
      return;
    }
    Result<PairObservations> obs =
        ReadPairObservations(**reader, columns, PairReadOptions{});
    if (!obs.ok()) {
      state.SkipWithError(obs.status().message().c_str());
      return;
    }
    rows = obs->size();
    benchmark::DoNotOptimize(obs->value.data());
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_ReadPairObservations)->Unit(benchmark::kMillisecond);

// Records only: the CSV layer without numbers or ids.
void BM_CsvRecords(benchmark::State& state) {
  const std::string path = InputPath();
  for (auto _ : state) {
    Result<std::unique_ptr<CsvReader>> reader = CsvReader::Open(path);
    if (!reader.ok()) {
      state.SkipWithError(reader.status().message().c_str());
      return;
    }
    Status status;
    size_t bytes = 0;
    while ((*reader)->Next(&status)) bytes += (*reader)->Field(2).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_CsvRecords)->Unit(benchmark::kMillisecond);

// The in-memory table (hold and prior files, tests) for comparison.
void BM_CsvTableReadFile(benchmark::State& state) {
  const std::string path = InputPath();
  for (auto _ : state) {
    Result<CsvTable> table = CsvTable::ReadFile(path);
    if (!table.ok()) {
      state.SkipWithError(table.status().message().c_str());
      return;
    }
    benchmark::DoNotOptimize(table->num_rows());
  }
  state.SetBytesProcessed(state.iterations() * FileBytes(path));
}
BENCHMARK(BM_CsvTableReadFile)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace macrocal

BENCHMARK_MAIN();
