// ParsePositions (the positions file of fit --positions, positions.h): a
// file is refused naming file:line[:column] within it, or read into valid,
// distinct device ids with finite coordinates within ±1e150, 2 or 3 per
// device, on increasing lines; written back (device,x,y[,z] and, as an
// estimate, PositionsCsv's layout with sigma and status columns) it reads
// as the same positions.
#include <cmath>
#include <set>
#include <string>
#include <string_view>

#include "fuzz/fuzz_support.h"
#include "macrocal/csv_table.h"
#include "macrocal/number_format.h"
#include "macrocal/observations.h"
#include "macrocal/positions.h"

namespace macrocal::fuzz {
namespace {

void CheckSame(const KnownPositions& a, const KnownPositions& b,
               const std::string& text) {
  FUZZ_CHECK(a.dimension == b.dimension && a.device == b.device &&
                 a.coordinates == b.coordinates,
             "written back, the positions differ:\n" + text);
}

}  // namespace

void FuzzPositions(std::string_view data) {
  const std::string name = "positions.csv";
  const std::string text(data);
  Result<CsvTable> table = CsvTable::Parse(text, name);
  if (!table.ok()) {
    CheckNamesInput(table.status(), name, text);
    return;
  }
  Result<KnownPositions> read = ParsePositions(*table);
  if (!read.ok()) {
    CheckNamesInput(read.status(), name, text);
    return;
  }
  const KnownPositions& k = *read;
  FUZZ_CHECK(k.dimension == 2 || k.dimension == 3,
             "a dimension of " + std::to_string(k.dimension));
  FUZZ_CHECK(k.coordinates.size() == k.device.size() * k.dimension &&
                 k.line.size() == k.device.size(),
             "coordinates of another shape than the devices");
  FUZZ_CHECK(std::set<std::string>(k.device.begin(), k.device.end()).size() ==
                 k.device.size(),
             "a device listed twice");
  for (size_t i = 0; i < k.device.size(); ++i) {
    FUZZ_CHECK(InvalidDeviceId(k.device[i]) == nullptr,
               "device id " + QuotedForMessage(k.device[i]) + " accepted");
    FUZZ_CHECK(i == 0 || k.line[i] > k.line[i - 1], "lines not increasing");
  }
  for (double v : k.coordinates) {
    FUZZ_CHECK(std::isfinite(v) && std::abs(v) <= kMaxObservationMagnitude,
               "a coordinate that is not finite within ±1e150");
  }

  // Written back as a positions file.
  const char* axes[3] = {"x", "y", "z"};
  std::string written = "device";
  for (int a = 0; a < k.dimension; ++a) written += std::string(",") + axes[a];
  written += "\n";
  for (int64_t i = 0; i < k.size(); ++i) {
    written += CsvEscape(k.device[static_cast<size_t>(i)]);
    for (int a = 0; a < k.dimension; ++a)
      written += "," + FormatShortest(k.coordinate(i, a));
    written += "\n";
  }
  Result<CsvTable> again_table = CsvTable::Parse(written, "again.csv");
  FUZZ_CHECK(again_table.ok(), "written back, the table is refused: " +
                                   again_table.status().message());
  Result<KnownPositions> again = ParsePositions(*again_table);
  FUZZ_CHECK(again.ok(), "written back, the file is refused: " +
                             again.status().message() + "\n" + written);
  CheckSame(k, *again, written);

  // As estimates (--positions-out): the same positions read back.
  DeviceRegistry devices;
  PositionEstimates estimates;
  estimates.dimension = k.dimension;
  for (int64_t i = 0; i < k.size(); ++i) {
    devices.Intern(k.device[static_cast<size_t>(i)]);
    estimates.status.push_back(PositionStatus::kAnchor);
    for (int a = 0; a < k.dimension; ++a) {
      estimates.position.push_back(k.coordinate(i, a));
      estimates.sigma.push_back(0);
    }
  }
  const std::string out = PositionsCsv(estimates, devices);
  Result<CsvTable> out_table = CsvTable::Parse(out, "out.csv");
  FUZZ_CHECK(out_table.ok(),
             "--positions-out refused: " + out_table.status().message());
  Result<KnownPositions> out_read = ParsePositions(*out_table);
  FUZZ_CHECK(out_read.ok(), "--positions-out refused as positions: " +
                                out_read.status().message() + "\n" + out);
  CheckSame(k, *out_read, out);
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzPositions)
