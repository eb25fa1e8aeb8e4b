#include "macrocal/positions.h"

#include <cmath>
#include <string>
#include <unordered_map>

#include "macrocal/number_format.h"
#include "macrocal/observations.h"

namespace macrocal {
namespace {

constexpr const char* kAxes[3] = {"x", "y", "z"};

}  // namespace

const char* ToString(PositionStatus status) {
  switch (status) {
    case PositionStatus::kAnchor:
      return "anchor";
    case PositionStatus::kEstimated:
      return "estimated";
    case PositionStatus::kUnidentified:
      return "unidentified";
  }
  return "?";
}

Result<KnownPositions> ReadPositions(const std::string& path) {
  Result<CsvTable> table = CsvTable::ReadFile(path);
  if (!table.ok()) return table.status();
  return ParsePositions(*table);
}

Result<KnownPositions> ParsePositions(const CsvTable& table) {
  KnownPositions out;
  out.name = table.name();
  int columns[4] = {table.ColumnIndex("device"), table.ColumnIndex("x"),
                    table.ColumnIndex("y"), table.ColumnIndex("z")};
  for (int c = 0; c < 3; ++c) {
    if (columns[c] < 0) {
      return InvalidInput(table.name() + ":1: missing column '" +
                          (c == 0 ? std::string("device") : kAxes[c - 1]) +
                          "' (a positions file has the columns device,x,y "
                          "or device,x,y,z)");
    }
  }
  out.dimension = columns[3] >= 0 ? 3 : 2;
  const int status_column = table.ColumnIndex("status");
  std::unordered_map<std::string, int64_t> first_line;
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    // A file from --positions-out: devices it could not place are no
    // anchors.
    if (status_column >= 0 && table.Field(r, status_column) ==
                                  ToString(PositionStatus::kUnidentified)) {
      continue;
    }
    const std::string_view id = table.Field(r, columns[0]);
    if (const char* why = InvalidDeviceId(id)) {
      return InvalidInput(table.Where(r, columns[0]) + ": device id " +
                          QuotedForMessage(id) + " " + why);
    }
    const int64_t line = table.LineNumber(r);
    auto [it, added] = first_line.emplace(std::string(id), line);
    if (!added) {
      return InvalidInput(table.Where(r, columns[0]) + ": device " +
                          QuotedForMessage(id) +
                          " is listed twice (first on line " +
                          std::to_string(it->second) + ")");
    }
    for (int axis = 0; axis < out.dimension; ++axis) {
      const int c = columns[axis + 1];
      const std::string_view text = table.Field(r, c);
      if (text.empty()) {
        return InvalidInput(table.Where(r, c) + ": " + kAxes[axis] +
                            " is empty (every device of a positions file "
                            "needs all its coordinates)");
      }
      Result<double> v =
          ParseFiniteDouble(text, table.Where(r, c), kAxes[axis]);
      if (!v.ok()) return v.status();
      if (std::abs(*v) > kMaxObservationMagnitude) {
        return InvalidInput(table.Where(r, c) + ": " + kAxes[axis] + " " +
                            std::string(text) + " is beyond ±1e150");
      }
      out.coordinates.push_back(*v);
    }
    out.device.emplace_back(id);
    out.line.push_back(line);
  }
  return out;
}

std::string PositionsCsv(const PositionEstimates& estimates,
                         const DeviceRegistry& devices) {
  const int dim = estimates.dimension;
  std::string out = "device";
  for (int a = 0; a < dim; ++a) out += std::string(",") + kAxes[a];
  for (int a = 0; a < dim; ++a) out += std::string(",sigma_") + kAxes[a];
  out += ",status\n";
  auto number = [](double v) {
    return std::isfinite(v) ? FormatShortest(v) : std::string();
  };
  for (int32_t d = 0; d < estimates.num_devices(); ++d) {
    out += CsvEscape(devices.name(d));
    const size_t base = static_cast<size_t>(d) * dim;
    for (int a = 0; a < dim; ++a)
      out += "," + number(estimates.position[base + a]);
    for (int a = 0; a < dim; ++a)
      out += "," + number(estimates.sigma[base + a]);
    out += std::string(",") + ToString(estimates.status[d]) + "\n";
  }
  return out;
}

}  // namespace macrocal
