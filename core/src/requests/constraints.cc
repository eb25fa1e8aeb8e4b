#include "macrocal/constraints.h"

#include <cmath>
#include <optional>
#include <string_view>

#include "macrocal/input_file.h"

namespace macrocal {
namespace {

// One row of a constraint table: the device ('' = every device), the
// parameter ('' = every parameter) and the numbers of the value columns
// (NaN where an optional one is empty).
struct ConstraintRow {
  std::string device;
  std::string parameter;
  std::vector<double> numbers;
};

struct NumberColumn {
  const char* name;
  bool required;          // the column must exist and every field be set
  bool positive = false;  // > 0 (a standard deviation)
};

std::string ParameterNames(const std::vector<ParameterSpec>& params) {
  std::string names;
  for (const auto& p : params) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

// Splits "DEVICE[:PARAMETER]" at the last ':' when what follows is one of
// the model's parameters; '*' as device means every device (empty).
Status SplitTarget(std::string_view text,
                   const std::vector<ParameterSpec>& params,
                   bool need_parameter, std::string* device,
                   std::string* parameter, const std::string& spec,
                   const char* what) {
  const size_t colon = text.rfind(':');
  device->assign(text);
  parameter->clear();
  if (colon != std::string_view::npos &&
      FindParameter(params, std::string(text.substr(colon + 1))) >= 0) {
    device->assign(text.substr(0, colon));
    parameter->assign(text.substr(colon + 1));
  } else if (colon != std::string_view::npos || need_parameter) {
    return InvalidArgument(std::string(what) + " '" + spec +
                           "': expected DEVICE:PARAMETER with PARAMETER one "
                           "of " +
                           ParameterNames(params));
  }
  if (*device == "*") device->clear();
  if (device->empty() && parameter->empty()) {
    return InvalidArgument(std::string(what) + " '" + spec +
                           "' names no device and no parameter");
  }
  return Status::Ok();
}

Result<std::vector<ConstraintRow>> ReadConstraintRows(
    const CsvTable& table, const ModelInstance& model,
    const DeviceRegistry& devices, bool parameter_required,
    const std::vector<NumberColumn>& numbers) {
  const auto column = [&](const char* name, bool required) -> Result<int> {
    const int c = table.ColumnIndex(name);
    if (c < 0 && required) {
      return InvalidInput(table.name() + ":1: missing column '" + name + "'");
    }
    return c;
  };
  Result<int> device_column = column("device", true);
  if (!device_column.ok()) return device_column.status();
  Result<int> parameter_column = column("parameter", true);
  if (!parameter_column.ok()) return parameter_column.status();
  std::vector<int> number_columns;
  for (const NumberColumn& n : numbers) {
    Result<int> c = column(n.name, n.required);
    if (!c.ok()) return c.status();
    number_columns.push_back(*c);
  }
  std::vector<ConstraintRow> rows;
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    ConstraintRow row;
    const std::string_view device = table.Field(r, *device_column);
    const std::string_view parameter = table.Field(r, *parameter_column);
    if (device != "*") {
      if (const char* why = InvalidDeviceId(device)) {
        return InvalidInput(table.Where(r, *device_column) + ": device id " +
                            QuotedForMessage(device) + " " + why);
      }
      if (devices.Find(device) < 0) {
        return InvalidInput(table.Where(r, *device_column) + ": device " +
                            QuotedForMessage(device) +
                            " is not in the observations");
      }
      row.device = std::string(device);
    }
    if (!parameter.empty() || parameter_required) {
      if (FindParameter(model.parameters(), std::string(parameter)) < 0) {
        return InvalidInput(table.Where(r, *parameter_column) + ": model '" +
                            model.name() + "' has no parameter " +
                            QuotedForMessage(parameter) + " (it has " +
                            ParameterNames(model.parameters()) + ")");
      }
      row.parameter = std::string(parameter);
    }
    for (size_t k = 0; k < numbers.size(); ++k) {
      const int c = number_columns[k];
      if (c < 0 || (!numbers[k].required && table.Field(r, c).empty())) {
        row.numbers.push_back(std::nan(""));
        continue;
      }
      Result<double> v = ParseFiniteDouble(table.Field(r, c), table.Where(r, c),
                                           numbers[k].name);
      if (!v.ok()) return v.status();
      if (numbers[k].positive && !(*v > 0)) {
        return InvalidInput(table.Where(r, c) + ": " + numbers[k].name +
                            " must be positive");
      }
      row.numbers.push_back(*v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

Result<HeldParameter> ParseHoldSpec(const std::string& spec,
                                    const std::vector<ParameterSpec>& params) {
  HeldParameter h;
  std::string_view text = spec;
  const size_t eq = text.find('=');
  if (eq != std::string_view::npos) {
    Result<double> v =
        ParseFiniteDouble(text.substr(eq + 1), "hold " + spec, "value");
    if (!v.ok()) return v.status();
    h.value = *v;
    text = text.substr(0, eq);
  }
  if (Status s = SplitTarget(text, params, false, &h.device, &h.parameter, spec,
                             "hold");
      !s.ok()) {
    return s;
  }
  if (eq != std::string_view::npos && h.parameter.empty()) {
    return InvalidArgument("hold '" + spec +
                           "': a value needs a parameter (DEVICE:PARAMETER="
                           "VALUE)");
  }
  return h;
}

Result<ParameterPrior> ParsePriorSpec(
    const std::string& spec, const std::vector<ParameterSpec>& params) {
  ParameterPrior p;
  const size_t eq = spec.find('=');
  const size_t comma = spec.find(',', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || comma == std::string::npos) {
    return InvalidArgument("prior '" + spec +
                           "': expected DEVICE:PARAMETER=MEAN,SIGMA");
  }
  if (Status s = SplitTarget(std::string_view(spec).substr(0, eq), params, true,
                             &p.device, &p.parameter, spec, "prior");
      !s.ok()) {
    return s;
  }
  Result<double> mean =
      ParseFiniteDouble(std::string_view(spec).substr(eq + 1, comma - eq - 1),
                        "prior " + spec, "mean");
  if (!mean.ok()) return mean.status();
  Result<double> sigma = ParseFiniteDouble(
      std::string_view(spec).substr(comma + 1), "prior " + spec, "sigma");
  if (!sigma.ok()) return sigma.status();
  if (!(*sigma > 0)) {
    return InvalidArgument("prior '" + spec + "': sigma must be positive");
  }
  p.mean = *mean;
  p.sigma = *sigma;
  return p;
}

Result<std::vector<HeldParameter>> ReadHoldTable(
    const CsvTable& table, const ModelInstance& model,
    const DeviceRegistry& devices) {
  Result<std::vector<ConstraintRow>> rows =
      ReadConstraintRows(table, model, devices, /*parameter_required=*/false,
                         {{"value", /*required=*/false}});
  if (!rows.ok()) return rows.status();
  std::vector<HeldParameter> holds;
  for (ConstraintRow& row : *rows) {
    HeldParameter h;
    h.device = std::move(row.device);
    h.parameter = std::move(row.parameter);
    h.value = row.numbers[0];
    holds.push_back(std::move(h));
  }
  return holds;
}

Result<std::vector<ParameterPrior>> ReadPriorTable(
    const CsvTable& table, const ModelInstance& model,
    const DeviceRegistry& devices) {
  Result<std::vector<ConstraintRow>> rows = ReadConstraintRows(
      table, model, devices, /*parameter_required=*/true,
      {{"mean", /*required=*/true}, {"sigma", /*required=*/true, true}});
  if (!rows.ok()) return rows.status();
  std::vector<ParameterPrior> priors;
  for (ConstraintRow& row : *rows) {
    ParameterPrior p;
    p.device = std::move(row.device);
    p.parameter = std::move(row.parameter);
    p.mean = row.numbers[0];
    p.sigma = row.numbers[1];
    priors.push_back(std::move(p));
  }
  return priors;
}

Result<std::vector<HeldParameter>> AnchorHolds(const ParameterFile& file,
                                               const std::string& name,
                                               const ModelInstance& model,
                                               const DeviceRegistry& devices) {
  if (Status s =
          CheckParameterFile(file, model.name(), model.parameters(), name);
      !s.ok()) {
    return s;
  }
  // Values in another unit (or under other model options) would be held as
  // they are: refuse instead. Options filled from the data (a clock's
  // centres) are the anchor file's own.
  const nlohmann::json current = model.model_options();
  for (const auto& [key, value] : file.model_options.items()) {
    bool from_data = false;
    for (const OptionSpec& spec : model.plugin->options) {
      from_data |= spec.name == key && spec.from_data;
    }
    if (!from_data && current.contains(key) && current[key] != value) {
      return InvalidInput(
          name + ": its parameters were fitted with model option " + key +
          " = " + value.dump() + ", this fit has " + current[key].dump());
    }
  }
  std::vector<HeldParameter> holds;
  int64_t used = 0;
  for (size_t d = 0; d < file.devices.size(); ++d) {
    if (devices.Find(file.devices[d]) < 0) continue;
    ++used;
    for (size_t s = 0; s < file.parameter_names.size(); ++s) {
      const int32_t fd = static_cast<int32_t>(d);
      const int slot = static_cast<int>(s);
      if (!file.values.usable(fd, slot)) continue;
      HeldParameter h;
      h.device = file.devices[d];
      h.parameter = file.parameter_names[s];
      h.value = file.values.value(fd, slot);
      holds.push_back(std::move(h));
    }
  }
  if (used == 0) {
    return InvalidInput(name + ": none of its devices is in the observations");
  }
  return holds;
}

Status AddConstraints(const ConstraintSources& sources,
                      const ModelInstance& model, const DeviceRegistry& devices,
                      CalibrationOptions* options) {
  for (const std::string& spec : sources.hold_specs) {
    Result<HeldParameter> h = ParseHoldSpec(spec, model.parameters());
    if (!h.ok()) return h.status();
    options->hold.push_back(*h);
  }
  for (const std::string& spec : sources.prior_specs) {
    Result<ParameterPrior> p = ParsePriorSpec(spec, model.parameters());
    if (!p.ok()) return p.status();
    options->priors.push_back(*p);
  }
  if (!sources.hold_file.empty()) {
    Result<CsvTable> table = CsvTable::ReadFile(sources.hold_file);
    if (!table.ok()) return table.status();
    Result<std::vector<HeldParameter>> holds =
        ReadHoldTable(*table, model, devices);
    if (!holds.ok()) return holds.status();
    options->hold.insert(options->hold.end(), holds->begin(), holds->end());
  }
  if (!sources.prior_file.empty()) {
    Result<CsvTable> table = CsvTable::ReadFile(sources.prior_file);
    if (!table.ok()) return table.status();
    Result<std::vector<ParameterPrior>> priors =
        ReadPriorTable(*table, model, devices);
    if (!priors.ok()) return priors.status();
    options->priors.insert(options->priors.end(), priors->begin(),
                           priors->end());
  }
  if (!sources.anchors.empty()) {
    Result<ParameterFile> file = ReadParameterFile(sources.anchors);
    if (!file.ok()) return file.status();
    Result<std::vector<HeldParameter>> holds =
        AnchorHolds(*file, InputName(sources.anchors), model, devices);
    if (!holds.ok()) return holds.status();
    options->hold.insert(options->hold.end(), holds->begin(), holds->end());
  }
  return Status::Ok();
}

}  // namespace macrocal
