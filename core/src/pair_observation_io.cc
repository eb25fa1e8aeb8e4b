#include "macrocal/pair_observation_io.h"

#include <cmath>
#include <memory>
#include <string>
#include <utility>

namespace macrocal {
namespace {

Status MissingColumn(const CsvReader& reader, const std::string& column,
                     const std::string& why) {
  std::string have;
  for (const auto& h : reader.header()) have += (have.empty() ? "" : ", ") + h;
  return Status(StatusCode::kInvalidInput,
                reader.name() + ":1: missing column '" + column + "'" + why +
                    " (the header has: " + have + ")");
}

Status CheckMagnitude(double v, const CsvReader& reader, int column) {
  if (std::abs(v) <= kMaxObservationMagnitude) return Status::Ok();
  return InvalidInput(reader.Where(column) + ": " +
                      QuotedForMessage(reader.Field(column)) +
                      " is beyond ±1e150, the range in which macrocal can "
                      "square numbers without overflow");
}

// A number field: the fast path, and ParseFiniteDouble's message (or its
// rounding of a value beyond double range) otherwise.
Status ReadNumber(const CsvReader& reader, int column, std::string_view what,
                  double* value) {
  const std::string_view text = reader.Field(column);
  if (TryParseFiniteDouble(text, value)) return Status::Ok();
  Result<double> v = ParseFiniteDouble(text, reader.Where(column), what);
  if (!v.ok()) return v.status();
  *value = *v;
  return Status::Ok();
}

}  // namespace

Result<PairObservations> ReadPairObservations(CsvReader& reader,
                                              const PairColumns& columns,
                                              const PairReadOptions& options) {
  const int source = reader.ColumnIndex(columns.source);
  const int target = reader.ColumnIndex(columns.target);
  const int value = reader.ColumnIndex(columns.value);
  const int reference = reader.ColumnIndex(columns.reference);
  const int weight = reader.ColumnIndex(columns.weight);
  if (source < 0) return MissingColumn(reader, columns.source, "");
  if (target < 0) return MissingColumn(reader, columns.target, "");
  if (value < 0) return MissingColumn(reader, columns.value, "");
  if (reference < 0 && options.require_reference) {
    return MissingColumn(reader, columns.reference,
                         ", which this command needs (the known answer)");
  }
  PairObservations obs;
  // Once a few thousand rows tell the bytes per row, room for the whole
  // file is reserved at once.
  constexpr int64_t kSampleRows = 4096;
  const auto reserve = [&](int64_t n) {
    obs.source.reserve(n);
    obs.target.reserve(n);
    obs.value.reserve(n);
    obs.input_row.reserve(n);
    if (reference >= 0) obs.reference.reserve(n);
    if (weight >= 0) obs.weight.reserve(n);
  };
  reserve(kSampleRows);
  Status status;
  while (reader.Next(&status)) {
    const int64_t r = reader.row();
    if (r == kSampleRows) {
      const int64_t estimate = reader.EstimatedRows();
      reserve(estimate + estimate / 32);
      obs.devices.Reserve(static_cast<size_t>(obs.devices.size()) * 2);
    }
    const std::string_view s = reader.Field(source);
    const std::string_view t = reader.Field(target);
    if (s.empty()) {
      return InvalidInput(reader.Where(source) + ": empty device id");
    }
    if (t.empty()) {
      return InvalidInput(reader.Where(target) + ": empty device id");
    }
    if (s == t) {
      return InvalidInput(reader.Where(target) + ": device " +
                          QuotedForMessage(s) + " is paired with itself");
    }
    double v = 0;
    if (Status e = ReadNumber(reader, value, columns.value, &v); !e.ok()) {
      return e;
    }
    if (Status range = CheckMagnitude(v, reader, value); !range.ok()) {
      return range;
    }
    // Ids are checked once, when first seen.
    for (const auto& [id, column] : {std::pair{s, source}, {t, target}}) {
      const int32_t known = obs.devices.size();
      const int32_t index = obs.devices.Intern(id);
      (column == source ? obs.source : obs.target).push_back(index);
      if (index < known) continue;
      if (const char* why = InvalidDeviceId(id)) {
        return InvalidInput(reader.Where(column) + ": device id " +
                            QuotedForMessage(id) + " " + why);
      }
    }
    obs.value.push_back(v);
    obs.input_row.push_back(r);
    if (reference >= 0) {
      double ref = 0;
      if (Status e = ReadNumber(reader, reference, columns.reference, &ref);
          !e.ok()) {
        return e;
      }
      if (Status range = CheckMagnitude(ref, reader, reference); !range.ok()) {
        return range;
      }
      if (columns.reference_must_be_positive && !(ref > 0)) {
        return InvalidInput(reader.Where(reference) + ": " +
                            columns.reference + " must be > 0, found '" +
                            std::string(reader.Field(reference)) + "'");
      }
      obs.reference.push_back(ref);
    }
    if (weight >= 0) {
      double w = 0;
      if (Status e = ReadNumber(reader, weight, columns.weight, &w); !e.ok()) {
        return e;
      }
      if (!(w > 0)) {
        return InvalidInput(reader.Where(weight) + ": " + columns.weight +
                            " must be > 0, found '" +
                            std::string(reader.Field(weight)) + "'");
      }
      obs.weight.push_back(w);
    }
  }
  if (!status.ok()) return status;
  if (obs.size() == 0 && !options.allow_empty) {
    return InvalidInput(reader.name() +
                        ": no observations (the file has a header only)");
  }
  return obs;
}

Result<PairObservations> ReadPairObservations(const CsvTable& table,
                                              const PairColumns& columns,
                                              const PairReadOptions& options) {
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::FromText(table.text(), table.name());
  if (!reader.ok()) return reader.status();
  return ReadPairObservations(**reader, columns, options);
}

}  // namespace macrocal
