#include "macrocal/pair_observation_io.h"

#include <cmath>
#include <string>
#include <utility>

namespace macrocal {
namespace {

Status MissingColumn(const CsvTable& table, const std::string& column,
                     const std::string& why) {
  std::string have;
  for (const auto& h : table.header()) have += (have.empty() ? "" : ", ") + h;
  return Status(StatusCode::kInvalidInput,
                table.name() + ":1: missing column '" + column + "'" + why +
                    " (the header has: " + have + ")");
}

Status CheckMagnitude(double v, const CsvTable& table, int64_t row,
                      int column) {
  if (std::abs(v) <= kMaxObservationMagnitude) return Status::Ok();
  return InvalidInput(table.Where(row, column) + ": " +
                      QuotedForMessage(table.Field(row, column)) +
                      " is beyond ±1e150, the range in which macrocal can "
                      "square numbers without overflow");
}

}  // namespace

Result<PairObservations> ReadPairObservations(const CsvTable& table,
                                              const PairColumns& columns,
                                              const PairReadOptions& options) {
  const int source = table.ColumnIndex(columns.source);
  const int target = table.ColumnIndex(columns.target);
  const int value = table.ColumnIndex(columns.value);
  const int reference = table.ColumnIndex(columns.reference);
  const int weight = table.ColumnIndex(columns.weight);
  if (source < 0) return MissingColumn(table, columns.source, "");
  if (target < 0) return MissingColumn(table, columns.target, "");
  if (value < 0) return MissingColumn(table, columns.value, "");
  if (reference < 0 && options.require_reference) {
    return MissingColumn(table, columns.reference,
                         ", which this command needs (the known answer)");
  }
  if (table.num_rows() == 0 && !options.allow_empty) {
    return InvalidInput(table.name() +
                        ": no observations (the file has a header only)");
  }
  PairObservations obs;
  const int64_t n = table.num_rows();
  obs.source.reserve(n);
  obs.target.reserve(n);
  obs.value.reserve(n);
  obs.input_row.reserve(n);
  if (reference >= 0) obs.reference.reserve(n);
  if (weight >= 0) obs.weight.reserve(n);
  for (int64_t r = 0; r < n; ++r) {
    const std::string_view s = table.Field(r, source);
    const std::string_view t = table.Field(r, target);
    if (s.empty()) {
      return InvalidInput(table.Where(r, source) + ": empty device id");
    }
    if (t.empty()) {
      return InvalidInput(table.Where(r, target) + ": empty device id");
    }
    if (s == t) {
      return InvalidInput(table.Where(r, target) + ": device " +
                          QuotedForMessage(s) + " is paired with itself");
    }
    Result<double> v = ParseFiniteDouble(table.Field(r, value),
                                         table.Where(r, value), columns.value);
    if (!v.ok()) return v.status();
    if (Status range = CheckMagnitude(*v, table, r, value); !range.ok()) {
      return range;
    }
    // Ids are checked once, when first seen.
    for (const auto& [id, column] : {std::pair{s, source}, {t, target}}) {
      const int32_t known = obs.devices.size();
      const int32_t index = obs.devices.Intern(id);
      (column == source ? obs.source : obs.target).push_back(index);
      if (index < known) continue;
      if (const char* why = InvalidDeviceId(id)) {
        return InvalidInput(table.Where(r, column) + ": device id " +
                            QuotedForMessage(id) + " " + why);
      }
    }
    obs.value.push_back(*v);
    obs.input_row.push_back(r);
    if (reference >= 0) {
      Result<double> ref =
          ParseFiniteDouble(table.Field(r, reference),
                            table.Where(r, reference), columns.reference);
      if (!ref.ok()) return ref.status();
      if (Status range = CheckMagnitude(*ref, table, r, reference);
          !range.ok()) {
        return range;
      }
      if (columns.reference_must_be_positive && !(*ref > 0)) {
        return InvalidInput(table.Where(r, reference) + ": " +
                            columns.reference + " must be > 0, found '" +
                            std::string(table.Field(r, reference)) + "'");
      }
      obs.reference.push_back(*ref);
    }
    if (weight >= 0) {
      Result<double> w = ParseFiniteDouble(
          table.Field(r, weight), table.Where(r, weight), columns.weight);
      if (!w.ok()) return w.status();
      if (!(*w > 0)) {
        return InvalidInput(table.Where(r, weight) + ": " + columns.weight +
                            " must be > 0, found '" +
                            std::string(table.Field(r, weight)) + "'");
      }
      obs.weight.push_back(*w);
    }
  }
  return obs;
}

}  // namespace macrocal
