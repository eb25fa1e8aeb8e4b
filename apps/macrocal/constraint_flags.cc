#include "constraint_flags.h"

#include <cmath>
#include <string_view>

#include "macrocal/constraint_files.h"
#include "macrocal/csv_table.h"
#include "macrocal/input_file.h"
#include "macrocal/parameter_file.h"

namespace macrocal::cli {
namespace {

// Splits "DEVICE[:PARAMETER]" at the last ':' when what follows is one of the
// model's parameters; '*' as device means every device (empty).
Status SplitTarget(std::string_view text, const Model& model,
                   bool need_parameter, std::string* device,
                   std::string* parameter, const std::string& spec,
                   const char* flag) {
  const size_t colon = text.rfind(':');
  device->assign(text);
  parameter->clear();
  if (colon != std::string_view::npos &&
      model.SlotIndex(std::string(text.substr(colon + 1))) >= 0) {
    device->assign(text.substr(0, colon));
    parameter->assign(text.substr(colon + 1));
  } else if (colon != std::string_view::npos || need_parameter) {
    std::string names;
    for (const auto& p : model.parameters()) {
      names += (names.empty() ? "" : ", ") + p.name;
    }
    return InvalidArgument(std::string(flag) + " '" + spec +
                           "': expected DEVICE:PARAMETER with PARAMETER one "
                           "of " +
                           names);
  }
  if (*device == "*") device->clear();
  if (device->empty() && parameter->empty()) {
    return InvalidArgument(std::string(flag) + " '" + spec +
                           "' names no device and no parameter");
  }
  return Status::Ok();
}

}  // namespace

Result<HeldParameter> ParseHold(const std::string& spec, const Model& model) {
  HeldParameter h;
  std::string_view text = spec;
  const size_t eq = text.find('=');
  if (eq != std::string_view::npos) {
    Result<double> v =
        ParseFiniteDouble(text.substr(eq + 1), "--hold " + spec, "value");
    if (!v.ok()) return v.status();
    h.value = *v;
    text = text.substr(0, eq);
  }
  if (Status s = SplitTarget(text, model, false, &h.device, &h.parameter, spec,
                             "--hold");
      !s.ok()) {
    return s;
  }
  if (eq != std::string_view::npos && h.parameter.empty()) {
    return InvalidArgument("--hold '" + spec +
                           "': a value needs a parameter (DEVICE:PARAMETER="
                           "VALUE)");
  }
  return h;
}

Result<ParameterPrior> ParsePrior(const std::string& spec, const Model& model) {
  ParameterPrior p;
  const size_t eq = spec.find('=');
  const size_t comma = spec.find(',', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || comma == std::string::npos) {
    return InvalidArgument("--prior '" + spec +
                           "': expected DEVICE:PARAMETER=MEAN,SIGMA");
  }
  if (Status s = SplitTarget(std::string_view(spec).substr(0, eq), model, true,
                             &p.device, &p.parameter, spec, "--prior");
      !s.ok()) {
    return s;
  }
  Result<double> mean =
      ParseFiniteDouble(std::string_view(spec).substr(eq + 1, comma - eq - 1),
                        "--prior " + spec, "mean");
  if (!mean.ok()) return mean.status();
  Result<double> sigma = ParseFiniteDouble(
      std::string_view(spec).substr(comma + 1), "--prior " + spec, "sigma");
  if (!sigma.ok()) return sigma.status();
  if (!(*sigma > 0)) {
    return InvalidArgument("--prior '" + spec + "': sigma must be positive");
  }
  p.mean = *mean;
  p.sigma = *sigma;
  return p;
}

void ConstraintFlags::Add(CLI::App* app) {
  app->add_option("--hold", hold,
                  "hold DEVICE[:PARAMETER][=VALUE] fixed (DEVICE '*' = all "
                  "devices; default value: the parameter's default); "
                  "repeatable")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app->add_option("--hold-file", hold_file,
                  "CSV of parameters to hold: device,parameter[,value]");
  app->add_option("--anchors", anchors,
                  "parameter file (JSON from fit): hold every device of it "
                  "that is in the observations at its values");
  app->add_option("--prior", prior,
                  "Gaussian prior DEVICE:PARAMETER=MEAN,SIGMA (DEVICE '*' = "
                  "all devices); repeatable")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app->add_option("--prior-file", prior_file,
                  "CSV of priors: device,parameter,mean,sigma");
  app->add_option("--uncertainty", uncertainty,
                  "standard errors: auto (unless the problem is very large), "
                  "on or off")
      ->capture_default_str();
  app->add_flag("--sigma-from-weights", sigma_from_weights,
                "the weights are inverse variances: do not rescale the "
                "covariance by chi2/dof");
}

Status ConstraintFlags::Apply(const Model& model,
                              const PairObservations& observations,
                              CalibrationOptions* options) const {
  Result<UncertaintyMode> mode = ParseUncertaintyMode(uncertainty);
  if (!mode.ok()) return mode.status();
  options->uncertainty = *mode;
  options->weights_are_inverse_variances = sigma_from_weights;
  for (const std::string& spec : hold) {
    Result<HeldParameter> h = ParseHold(spec, model);
    if (!h.ok()) return h.status();
    options->hold.push_back(*h);
  }
  for (const std::string& spec : prior) {
    Result<ParameterPrior> p = ParsePrior(spec, model);
    if (!p.ok()) return p.status();
    options->priors.push_back(*p);
  }
  const DeviceRegistry& devices = observations.devices;
  if (!hold_file.empty()) {
    Result<CsvTable> table = CsvTable::ReadFile(hold_file);
    if (!table.ok()) return table.status();
    Result<std::vector<HeldParameter>> holds =
        ReadHoldTable(*table, model, devices);
    if (!holds.ok()) return holds.status();
    options->hold.insert(options->hold.end(), holds->begin(), holds->end());
  }
  if (!prior_file.empty()) {
    Result<CsvTable> table = CsvTable::ReadFile(prior_file);
    if (!table.ok()) return table.status();
    Result<std::vector<ParameterPrior>> priors =
        ReadPriorTable(*table, model, devices);
    if (!priors.ok()) return priors.status();
    options->priors.insert(options->priors.end(), priors->begin(),
                           priors->end());
  }
  if (!anchors.empty()) {
    Result<ParameterFile> file = ReadParameterFile(anchors);
    if (!file.ok()) return file.status();
    Result<std::vector<HeldParameter>> holds =
        AnchorHolds(*file, InputName(anchors), model, devices);
    if (!holds.ok()) {
      const Status& s = holds.status();
      if (s.message().find("model option") == std::string::npos) return s;
      return Status(s.code(), s.message() +
                                  " (--unit, --tie-tx-rx, --fixed-gain, "
                                  "--option)");
    }
    options->hold.insert(options->hold.end(), holds->begin(), holds->end());
  }
  return Status::Ok();
}

}  // namespace macrocal::cli
