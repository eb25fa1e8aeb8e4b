#include "cli_common.h"

#include <charconv>
#include <iostream>

#include "builtin/builtin_models.h"
#include "macrocal/pair_observation_io.h"

namespace macrocal::cli {

int ExitCode(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kInvalidInput:
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 2;
    case StatusCode::kUnidentifiable:
    case StatusCode::kNumerical:
    case StatusCode::kIoError:
      return 1;
  }
  return 1;
}

int Fail(const std::string& command, const Status& status) {
  std::cerr << "macrocal " << command << ": error: " << status.message()
            << "\n";
  return ExitCode(status);
}

void ModelFlags::Add(CLI::App* app) {
  app->add_option("--model", model, "model (tof, rssi, clock)")
      ->capture_default_str();
  app->add_option("--unit", unit,
                  "distance unit of measured and truth, a label (tof); time "
                  "unit ns or s (clock, default ns)")
      ->capture_default_str();
  app->add_flag("--tie-tx-rx", tie_tx_rx,
                "one bias and one gain per device for both roles (tof; UWB "
                "antenna delays)");
  app->add_flag("--fixed-gain", fixed_gain,
                "hold every gain at 1/2: bias-only calibration (tof)");
  app->add_option("--option", options, "extra model option key=value")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

Result<nlohmann::json> ModelFlags::ToJson() const {
  nlohmann::json j = nlohmann::json::object();
  if (model == "tof") {
    j["unit"] = unit;
    j["tie_tx_rx"] = tie_tx_rx;
    j["fixed_gain"] = fixed_gain;
  } else if (model == "clock" && unit != "m") {
    j["unit"] = unit;  // ns (default) or s
  } else if (model == "tof-full") {
    j["unit"] = unit;
    if (tie_tx_rx || fixed_gain) {
      return InvalidArgument(
          "--tie-tx-rx and --fixed-gain are options of the tof model, not of "
          "tof-full");
    }
  }
  for (const std::string& kv : options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      return InvalidArgument("--option expects key=value, got '" + kv + "'");
    }
    const std::string key = kv.substr(0, eq);
    const std::string value = kv.substr(eq + 1);
    if (value == "true" || value == "false") {
      j[key] = value == "true";
    } else {
      double d = 0;
      auto [end, ec] =
          std::from_chars(value.data(), value.data() + value.size(), d);
      if (ec == std::errc() && end == value.data() + value.size()) {
        j[key] = d;
      } else {
        j[key] = value;
      }
    }
  }
  return j;
}

Result<std::unique_ptr<Model>> CreateModel(const std::string& name,
                                           const nlohmann::json& options) {
  return BuiltinModels().Create(name, options);
}

Result<LoadedObservations> LoadObservations(const std::string& path,
                                            const Model& model,
                                            bool require_reference,
                                            bool ignore_reference) {
  Result<CsvTable> table = CsvTable::ReadFile(path);
  if (!table.ok()) return table.status();
  PairReadOptions options;
  options.require_reference = require_reference;
  PairColumns columns = model.columns();
  if (ignore_reference) {
    columns.reference.clear();
    columns.weight.clear();
  }
  Result<PairObservations> obs = ReadPairObservations(*table, columns, options);
  if (!obs.ok()) return obs.status();
  return LoadedObservations{std::move(table).value(), std::move(obs).value()};
}

}  // namespace macrocal::cli
