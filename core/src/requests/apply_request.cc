#include "macrocal/apply_request.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "macrocal/dataset.h"
#include "macrocal/event_fit.h"
#include "macrocal/input_file.h"
#include "macrocal/model_instance.h"
#include "macrocal/number_format.h"
#include "macrocal/parameter_file.h"
#include "macrocal/uncalibrated_rows.h"

namespace macrocal {
namespace {

// The first ten of `items`, comma-separated.
std::string FirstOf(const std::vector<std::string>& items) {
  std::string list;
  for (size_t i = 0; i < items.size() && i < 10; ++i) {
    list += (i ? ", " : "") + items[i];
  }
  if (items.size() > 10) list += ", ...";
  return list;
}

std::vector<bool> KnownDevices(const DeviceRegistry& devices,
                               const std::vector<std::string>& missing) {
  std::vector<bool> known(static_cast<size_t>(devices.size()), true);
  for (const std::string& name : missing) {
    const int32_t d = devices.Find(name);
    if (d >= 0) known[static_cast<size_t>(d)] = false;
  }
  return known;
}

// "N<what>: lines a, b, ..." when `rows` (observation indices) is not empty.
void Warn(const std::vector<int64_t>& rows, const std::string& what,
          const Dataset& data, std::vector<std::string>* warnings) {
  if (rows.empty()) return;
  std::string lines;
  for (size_t i = 0; i < rows.size() && i < 10; ++i) {
    lines += (i ? ", " : "") +
             std::to_string(data.table.LineNumber(data.input_row(rows[i])));
  }
  if (rows.size() > 10) lines += ", ...";
  warnings->push_back(std::to_string(rows.size()) + what +
                      (rows.size() == 1 ? ": line " : ": lines ") + lines);
}

// Why readings of an event model have no calibrated value.
UncalibratedRows ExplainReadings(
    const EventModel& model, const EventObservations& obs,
    const ParameterValues& values, const std::vector<bool>& known,
    const std::vector<std::optional<ExactNumber>>& calibrated) {
  UncalibratedRows why;
  ReadingRows rows;
  const bool linearised = model.LinearizeReadings(obs, values, &rows).ok();
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (calibrated[i].has_value()) continue;
    const int32_t d = obs.device[i];
    if (!known[static_cast<size_t>(d)]) {
      why.device_unknown.push_back(i);
      continue;
    }
    bool unidentified = false;
    for (int s : linearised ? rows.slots : std::vector<int>{}) {
      if (values.usable(d, s)) continue;
      unidentified = true;
      const std::string name =
          obs.devices.name(d) + ":" + model.parameters()[s].name;
      if (std::find(why.unidentified_parameters.begin(),
                    why.unidentified_parameters.end(),
                    name) == why.unidentified_parameters.end()) {
        why.unidentified_parameters.push_back(name);
      }
    }
    (unidentified ? why.parameter_unidentified : why.not_finite).push_back(i);
  }
  return why;
}

}  // namespace

Result<ApplyOutcome> Apply(const Registry& registry,
                           const ApplyRequest& request) {
  Result<ParameterFile> file = ReadParameterFile(request.params);
  if (!file.ok()) return file.status();
  const std::string params = InputName(request.params);
  Result<ModelInstance> model =
      CreateModel(registry, file->model, file->model_options);
  if (!model.ok()) {
    return Status(model.status().code(),
                  params + ": " + model.status().message());
  }
  if (Status s =
          CheckParameterFile(*file, model->name(), model->parameters(), params);
      !s.ok()) {
    return s;
  }
  DatasetOptions read;
  read.ignore_truth = true;
  read.keep_raw_rows = true;
  read.where = request.where;
  read.progress = request.progress;
  Result<Dataset> data = ReadDataset(*model, request.input, read);
  if (!data.ok()) return data.status();
  const InputRows& table = data->table;
  if (table.ColumnIndex(request.column) >= 0) {
    return InvalidInput(table.name() + ":1: the input already has a column '" +
                        request.column + "' (choose another name)");
  }
  std::vector<std::string> missing;
  const ParameterValues values =
      MapParameters(*file, data->devices(), &missing);
  // Calibrated text per input row.
  std::vector<std::string> text(table.num_rows());
  UncalibratedRows why;
  const std::vector<bool> known = KnownDevices(data->devices(), missing);
  if (model->kind() == ObservationKind::kPairs) {
    const std::vector<double> calibrated =
        model->pair->Calibrate(data->pairs, values);
    for (int64_t i = 0; i < data->size(); ++i) {
      if (std::isfinite(calibrated[i])) {
        text[data->input_row(i)] = FormatShortest(calibrated[i]);
      }
    }
    why = ExplainUncalibrated(*model->pair, data->pairs, values, known,
                              calibrated);
  } else {
    const std::vector<std::optional<ExactNumber>> calibrated =
        CalibrateReadings(*model->event, data->events, values);
    // A reading that passes through exactly (a clock's time plus its
    // correction) keeps every digit; one computed in double precision
    // (offset + gain · value) is written as the shortest text of that double.
    const bool exact = model->event->reading_coefficient() == 1;
    for (int64_t i = 0; i < data->size(); ++i) {
      if (calibrated[i]) {
        text[data->input_row(i)] =
            exact ? FormatExactNumber(*calibrated[i])
                  : FormatShortest(calibrated[i]->ToDouble());
      }
    }
    why =
        ExplainReadings(*model->event, data->events, values, known, calibrated);
  }
  ApplyOutcome out;
  out.rows = table.num_rows();
  out.csv.reserve(static_cast<size_t>(table.num_rows()) * 48);
  out.csv += table.RawHeader();
  out.csv += ',';
  out.csv += CsvEscape(request.column);
  out.csv += '\n';
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    out.csv += table.RawRow(r);
    out.csv += ',';
    out.csv += text[r];
    out.csv += '\n';
  }
  out.uncalibrated = why.total();
  const std::string of = " of " + std::to_string(table.num_rows()) +
                         " rows have no calibrated value because ";
  Warn(why.device_unknown,
       of + "a device is not in " + params + " (" + FirstOf(missing) + ")",
       *data, &out.warnings);
  Warn(why.parameter_unidentified,
       of + "a parameter they need is unidentified in " + params + " (" +
           FirstOf(why.unidentified_parameters) + ")",
       *data, &out.warnings);
  Warn(why.not_finite,
       of + "the calibration function gives no finite value for the reading "
            "(the parameters are implausible for it)",
       *data, &out.warnings);
  return out;
}

}  // namespace macrocal
