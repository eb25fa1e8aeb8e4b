#include "constraint_flags.h"

#include <cmath>
#include <string_view>

#include "macrocal/csv_table.h"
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
  auto column = [](const CsvTable& t, const char* name,
                   bool required) -> Result<int> {
    const int c = t.ColumnIndex(name);
    if (c < 0 && required) {
      return InvalidInput(t.name() + ":1: missing column '" + name + "'");
    }
    return c;
  };
  if (!hold_file.empty()) {
    Result<CsvTable> t = CsvTable::ReadFile(hold_file);
    if (!t.ok()) return t.status();
    Result<int> dc = column(*t, "device", true),
                pc = column(*t, "parameter", true),
                vc = column(*t, "value", false);
    if (!dc.ok()) return dc.status();
    if (!pc.ok()) return pc.status();
    for (int64_t r = 0; r < t->num_rows(); ++r) {
      HeldParameter h;
      h.device = std::string(t->Field(r, *dc));
      h.parameter = std::string(t->Field(r, *pc));
      if (h.device == "*") h.device.clear();
      if (!h.parameter.empty() && model.SlotIndex(h.parameter) < 0) {
        return InvalidInput(t->Where(r, *pc) + ": model '" + model.name() +
                            "' has no parameter '" + h.parameter + "'");
      }
      if (!h.device.empty() && observations.devices.Find(h.device) < 0) {
        return InvalidInput(t->Where(r, *dc) + ": device '" + h.device +
                            "' is not in the observations");
      }
      if (*vc >= 0 && !t->Field(r, *vc).empty()) {
        Result<double> v =
            ParseFiniteDouble(t->Field(r, *vc), t->Where(r, *vc), "value");
        if (!v.ok()) return v.status();
        h.value = *v;
      }
      options->hold.push_back(h);
    }
  }
  if (!prior_file.empty()) {
    Result<CsvTable> t = CsvTable::ReadFile(prior_file);
    if (!t.ok()) return t.status();
    Result<int> dc = column(*t, "device", true),
                pc = column(*t, "parameter", true),
                mc = column(*t, "mean", true), sc = column(*t, "sigma", true);
    for (const Result<int>* c : {&dc, &pc, &mc, &sc}) {
      if (!c->ok()) return c->status();
    }
    for (int64_t r = 0; r < t->num_rows(); ++r) {
      ParameterPrior p;
      p.device = std::string(t->Field(r, *dc));
      p.parameter = std::string(t->Field(r, *pc));
      if (p.device == "*") p.device.clear();
      if (model.SlotIndex(p.parameter) < 0) {
        return InvalidInput(t->Where(r, *pc) + ": model '" + model.name() +
                            "' has no parameter '" + p.parameter + "'");
      }
      if (!p.device.empty() && observations.devices.Find(p.device) < 0) {
        return InvalidInput(t->Where(r, *dc) + ": device '" + p.device +
                            "' is not in the observations");
      }
      Result<double> mean =
          ParseFiniteDouble(t->Field(r, *mc), t->Where(r, *mc), "mean");
      if (!mean.ok()) return mean.status();
      Result<double> sigma =
          ParseFiniteDouble(t->Field(r, *sc), t->Where(r, *sc), "sigma");
      if (!sigma.ok()) return sigma.status();
      if (!(*sigma > 0)) {
        return InvalidInput(t->Where(r, *sc) + ": sigma must be positive");
      }
      p.mean = *mean;
      p.sigma = *sigma;
      options->priors.push_back(p);
    }
  }
  if (!anchors.empty()) {
    Result<ParameterFile> file = ReadParameterFile(anchors);
    if (!file.ok()) return file.status();
    if (Status s = CheckParameterFile(*file, model, anchors); !s.ok()) return s;
    // Values in another unit (or under other model options) would be held
    // as they are: refuse instead.
    const nlohmann::json current = model.options();
    for (const auto& [key, value] : file->model_options.items()) {
      if (current.contains(key) && current[key] != value) {
        return InvalidInput(anchors +
                            ": its parameters were fitted with model "
                            "option " +
                            key + " = " + value.dump() + ", this fit has " +
                            current[key].dump() +
                            " (--unit, --tie-tx-rx, --fixed-gain, --option)");
      }
    }
    int64_t used = 0;
    for (size_t d = 0; d < file->devices.size(); ++d) {
      if (observations.devices.Find(file->devices[d]) < 0) continue;
      ++used;
      for (size_t s = 0; s < file->parameter_names.size(); ++s) {
        const int32_t fd = static_cast<int32_t>(d);
        const int slot = static_cast<int>(s);
        if (!file->values.usable(fd, slot)) continue;
        HeldParameter h;
        h.device = file->devices[d];
        h.parameter = file->parameter_names[s];
        h.value = file->values.value(fd, slot);
        options->hold.push_back(h);
      }
    }
    if (used == 0) {
      return InvalidInput(anchors +
                          ": none of its devices is in the observations");
    }
  }
  return Status::Ok();
}

}  // namespace macrocal::cli
