// ReadPairObservations: with the columns of a built-in pair model, a table
// is read into observations that keep their promises (valid ids, no device
// paired with itself, finite readings within ±1e150, positive weights and,
// where the model needs it, positive references, each value the number its
// field says), or refused naming file:line:column.
//
// Input: byte 0 picks the model and the options; the rest is the CSV file.
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "fuzz/fuzz_support.h"
#include "macrocal/device_registry.h"
#include "macrocal/model_instance.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal::fuzz {
namespace {

const std::vector<const ModelPlugin*>& PairModels() {
  static const std::vector<const ModelPlugin*> models = [] {
    std::vector<const ModelPlugin*> out;
    for (const ModelPlugin* p : BuiltinRegistry().models()) {
      if (p->kind == ObservationKind::kPairs) out.push_back(p);
    }
    return out;
  }();
  return models;
}

}  // namespace

void FuzzPairObservations(std::string_view data) {
  if (data.empty() || PairModels().empty()) return;
  const unsigned char pick = static_cast<unsigned char>(data[0]);
  data.remove_prefix(1);
  const ModelPlugin* plugin = PairModels()[pick % PairModels().size()];
  Result<ModelInstance> model =
      CreateModel(BuiltinRegistry(), plugin->name, nlohmann::json::object());
  FUZZ_CHECK(model.ok(), "model " + plugin->name + " with default options: " +
                             model.status().message());
  const PairColumns columns = model->pair->columns();
  PairReadOptions options;
  options.require_reference = (pick & 0x40) != 0;
  options.allow_empty = (pick & 0x80) != 0;
  options.allow_missing_reference = (pick & 0x20) != 0;

  const std::string name = "pairs.csv";
  Result<CsvTable> table = CsvTable::Parse(std::string(data), name);
  if (!table.ok()) return;  // the CSV harness checks these
  Result<PairObservations> read =
      ReadPairObservations(*table, columns, options);
  if (!read.ok()) {
    CheckNamesInput(read.status(), name, data);
    return;
  }
  const PairObservations& obs = *read;
  const CsvTable& t = *table;
  const int64_t n = obs.size();
  FUZZ_CHECK(n == t.num_rows(), "rows lost");
  FUZZ_CHECK(n > 0 || options.allow_empty, "an empty table accepted");
  FUZZ_CHECK(obs.target.size() == static_cast<size_t>(n) &&
                 obs.value.size() == static_cast<size_t>(n) &&
                 obs.input_row.size() == static_cast<size_t>(n),
             "columns of different lengths");
  const int c_reference = t.ColumnIndex(columns.reference);
  const int c_weight = t.ColumnIndex(columns.weight);
  const int c_value = t.ColumnIndex(columns.value);
  FUZZ_CHECK(c_reference >= 0 || !options.require_reference,
             "no reference column although required");
  FUZZ_CHECK(obs.reference.size() ==
                 (c_reference >= 0 ? static_cast<size_t>(n) : size_t{0}),
             "reference column length");
  FUZZ_CHECK(
      obs.weight.size() == (c_weight >= 0 ? static_cast<size_t>(n) : size_t{0}),
      "weight column length");
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    FUZZ_CHECK(InvalidDeviceId(obs.devices.name(d)) == nullptr,
               "invalid device id " + QuotedForMessage(obs.devices.name(d)));
  }
  for (int64_t i = 0; i < n; ++i) {
    const std::string at = "observation " + std::to_string(i);
    FUZZ_CHECK(obs.source[i] >= 0 && obs.source[i] < obs.devices.size() &&
                   obs.target[i] >= 0 && obs.target[i] < obs.devices.size(),
               at + ": device index out of range");
    FUZZ_CHECK(obs.source[i] != obs.target[i], at + ": paired with itself");
    FUZZ_CHECK(obs.input_row[i] == i, at + ": input row");
    FUZZ_CHECK(std::isfinite(obs.value[i]) &&
                   std::abs(obs.value[i]) <= kMaxObservationMagnitude,
               at + ": value " + std::to_string(obs.value[i]));
    Result<double> field = ParseFiniteDouble(t.Field(i, c_value), "", "");
    FUZZ_CHECK(field.ok() && *field == obs.value[i], at + ": value differs");
    if (obs.has_reference() && std::isnan(obs.reference[i])) {
      FUZZ_CHECK(
          options.allow_missing_reference && t.Field(i, c_reference).empty(),
          at + ": a missing reference read from '" +
              std::string(t.Field(i, c_reference)) + "'");
    } else if (obs.has_reference()) {
      const double ref = obs.reference[i];
      FUZZ_CHECK(
          std::isfinite(ref) && std::abs(ref) <= kMaxObservationMagnitude,
          at + ": reference " + std::to_string(ref));
      FUZZ_CHECK(!columns.reference_must_be_positive || ref > 0,
                 at + ": reference not positive");
    }
    FUZZ_CHECK(std::isfinite(obs.weight_of(i)) && obs.weight_of(i) > 0,
               at + ": weight " + std::to_string(obs.weight_of(i)));
  }
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzPairObservations)
