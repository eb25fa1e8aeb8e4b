#include "macrocal/pair_observation_io.h"

#include <cmath>
#include <limits>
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
  // Device ids are interned in batches: the ids of kBatch rows are kept,
  // their table entries prefetched, then interned in row order. Every check
  // still fails in file order: before a row's error the ids of the rows
  // before it (and its own, for the checks that follow the id check) are
  // interned and checked.
  constexpr size_t kBatch = 32;
  struct PendingIds {
    std::string id[2];  // source, target
    int64_t line = 0;
  };
  std::vector<PendingIds> batch(kBatch);
  size_t pending = 0;
  const int id_column[2] = {source, target};
  const auto flush = [&]() -> Status {
    for (size_t i = 0; i < pending; ++i) {
      obs.devices.Prefetch(batch[i].id[0]);
      obs.devices.Prefetch(batch[i].id[1]);
    }
    const size_t count = pending;
    pending = 0;
    for (size_t i = 0; i < count; ++i) {
      for (int j = 0; j < 2; ++j) {
        const std::string& id = batch[i].id[j];
        const int32_t known = obs.devices.size();
        const int32_t index = obs.devices.Intern(id);
        (j == 0 ? obs.source : obs.target).push_back(index);
        if (index < known) continue;  // ids are checked once, when first seen
        if (const char* why = InvalidDeviceId(id)) {
          return InvalidInput(reader.WhereAt(batch[i].line, id_column[j]) +
                              ": device id " + QuotedForMessage(id) + " " +
                              why);
        }
      }
    }
    return Status::Ok();
  };
  // A row's error: the rows before it are checked first.
  const auto fail = [&](Status error) -> Status {
    if (Status earlier = flush(); !earlier.ok()) return earlier;
    return error;
  };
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
      return fail(InvalidInput(reader.Where(source) + ": empty device id"));
    }
    if (t.empty()) {
      return fail(InvalidInput(reader.Where(target) + ": empty device id"));
    }
    if (s == t) {
      return fail(InvalidInput(reader.Where(target) + ": device " +
                               QuotedForMessage(s) + " is paired with itself"));
    }
    double v = 0;
    if (Status e = ReadNumber(reader, value, columns.value, &v); !e.ok()) {
      return fail(e);
    }
    if (Status range = CheckMagnitude(v, reader, value); !range.ok()) {
      return fail(range);
    }
    PendingIds& ids = batch[pending++];
    ids.id[0].assign(s);
    ids.id[1].assign(t);
    ids.line = reader.line();
    obs.value.push_back(v);
    obs.input_row.push_back(r);
    if (reference >= 0 && options.allow_missing_reference &&
        reader.Field(reference).empty()) {
      obs.reference.push_back(std::numeric_limits<double>::quiet_NaN());
    } else if (reference >= 0) {
      if (reader.Field(reference).empty()) {
        return fail(InvalidInput(
            reader.Where(reference) + ": " + columns.reference +
            " is empty (only the auto-calibration, --method auto, takes rows "
            "without a known value)"));
      }
      double ref = 0;
      if (Status e = ReadNumber(reader, reference, columns.reference, &ref);
          !e.ok()) {
        return fail(e);
      }
      if (Status range = CheckMagnitude(ref, reader, reference); !range.ok()) {
        return fail(range);
      }
      if (columns.reference_must_be_positive && !(ref > 0)) {
        return fail(InvalidInput(reader.Where(reference) + ": " +
                                 columns.reference + " must be > 0, found '" +
                                 std::string(reader.Field(reference)) + "'"));
      }
      obs.reference.push_back(ref);
    }
    if (weight >= 0) {
      double w = 0;
      if (Status e = ReadNumber(reader, weight, columns.weight, &w); !e.ok()) {
        return fail(e);
      }
      if (!(w > 0)) {
        return fail(InvalidInput(reader.Where(weight) + ": " + columns.weight +
                                 " must be > 0, found '" +
                                 std::string(reader.Field(weight)) + "'"));
      }
      obs.weight.push_back(w);
    }
    if (pending == kBatch) {
      if (Status e = flush(); !e.ok()) return e;
    }
  }
  if (!status.ok()) return fail(status);
  if (Status e = flush(); !e.ok()) return e;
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
