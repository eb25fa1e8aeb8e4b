#include "macrocal/constraint_files.h"

#include <cmath>
#include <optional>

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

Result<std::vector<ConstraintRow>> ReadConstraintRows(
    const CsvTable& table, const Model& model, const DeviceRegistry& devices,
    bool parameter_required, const std::vector<NumberColumn>& numbers) {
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
      if (model.SlotIndex(std::string(parameter)) < 0) {
        std::string names;
        for (const auto& p : model.parameters()) {
          names += (names.empty() ? "" : ", ") + p.name;
        }
        return InvalidInput(table.Where(r, *parameter_column) + ": model '" +
                            model.name() + "' has no parameter " +
                            QuotedForMessage(parameter) + " (it has " + names +
                            ")");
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

Result<std::vector<HeldParameter>> ReadHoldTable(
    const CsvTable& table, const Model& model, const DeviceRegistry& devices) {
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
    const CsvTable& table, const Model& model, const DeviceRegistry& devices) {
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
                                               const Model& model,
                                               const DeviceRegistry& devices) {
  if (Status s = CheckParameterFile(file, model, name); !s.ok()) return s;
  // Values in another unit (or under other model options) would be held as
  // they are: refuse instead.
  const nlohmann::json current = model.options();
  for (const auto& [key, value] : file.model_options.items()) {
    if (current.contains(key) && current[key] != value) {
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

}  // namespace macrocal
