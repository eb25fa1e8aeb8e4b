// Known and estimated device positions, for joint localisation and
// calibration (localisation.h).
//
// A positions file is CSV with a header: `device,x,y` (2-D) or
// `device,x,y,z` (3-D), one row per device, coordinates in the distance
// unit of the observations (the unit of their `truth`), any origin and
// orientation. Other columns are ignored, so a file written by
// `--positions-out` (which adds sigma_x, ... and status) reads back as
// anchors (its rows with status "unidentified", which have no coordinates,
// are skipped; the estimated ones become anchors). Every problem names
// file:line:column: a missing column, a
// device id that is not valid, a device listed twice, a coordinate that is
// empty or not a finite number within ±1e150.
#ifndef MACROCAL_POSITIONS_H_
#define MACROCAL_POSITIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/status.h"

namespace macrocal {

struct KnownPositions {
  std::string name;  // the file, for messages
  int dimension = 2;
  std::vector<std::string> device;
  std::vector<double> coordinates;  // device × dimension
  std::vector<int64_t> line;        // line of each device in the file
  int64_t size() const { return static_cast<int64_t>(device.size()); }
  double coordinate(int64_t i, int axis) const {
    return coordinates[static_cast<size_t>(i) * dimension + axis];
  }
};

Result<KnownPositions> ReadPositions(const std::string& path);
Result<KnownPositions> ParsePositions(const CsvTable& table);

// What a joint localisation gives for every device of the observations.
enum class PositionStatus : uint8_t {
  kAnchor,        // known, from the positions file
  kEstimated,     // estimated with the calibration
  kUnidentified,  // the observations cannot place it: no value
};
const char* ToString(PositionStatus status);

struct PositionEstimates {
  int dimension = 2;
  std::vector<double> position;  // device × dimension (NaN: unidentified)
  std::vector<double> sigma;     // device × dimension (0 for anchors; NaN
                                 // where not available)
  std::vector<PositionStatus> status;  // per device
  int32_t num_devices() const { return static_cast<int32_t>(status.size()); }
};

// `--positions-out`: device,x,y[,z],sigma_x,sigma_y[,sigma_z],status in
// registry order; empty fields where there is no value.
std::string PositionsCsv(const PositionEstimates& estimates,
                         const DeviceRegistry& devices);

}  // namespace macrocal

#endif  // MACROCAL_POSITIONS_H_
