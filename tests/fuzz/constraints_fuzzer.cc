// ParseHoldSpec, ParsePriorSpec, ReadHoldTable and ReadPriorTable, for the
// parameters of a built-in model: a spec or table is refused naming the spec
// or file:line:column, or read into holds and priors that keep their
// promises (a known parameter or every one, a device of the observations or
// every one, finite values, a positive finite sigma); what they read, the
// fit's CalibrationOptions::Validate either refuses or can weigh (a finite
// positive 1/sigma²).
//
// Input: byte 0 picks the model; line 1 is a hold spec, line 2 a prior
// spec, the rest a CSV table read both as a hold and as a prior table.
#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "fuzz/fuzz_support.h"
#include "macrocal/calibration.h"
#include "macrocal/constraints.h"
#include "macrocal/model_instance.h"

namespace macrocal::fuzz {
namespace {

const std::vector<ModelInstance>& Models() {
  static const std::vector<ModelInstance>* models = [] {
    auto* out = new std::vector<ModelInstance>;
    for (const ModelPlugin* p : BuiltinRegistry().models()) {
      Result<ModelInstance> m =
          CreateModel(BuiltinRegistry(), p->name, nlohmann::json::object());
      if (m.ok()) out->push_back(std::move(m).value());
    }
    return out;
  }();
  return *models;
}

const DeviceRegistry& Devices() {
  static const DeviceRegistry* devices = [] {
    auto* d = new DeviceRegistry;
    for (const char* id : {"a", "b", "c", "dev 1", "x:y", "\xC3\xA9"}) {
      d->Intern(id);
    }
    return d;
  }();
  return *devices;
}

void CheckTarget(const std::string& device, const std::string& parameter,
                 const std::vector<ParameterSpec>& params, bool from_table) {
  FUZZ_CHECK(parameter.empty() || FindParameter(params, parameter) >= 0,
             "unknown parameter '" + parameter + "' accepted");
  FUZZ_CHECK(!(device.empty() && parameter.empty()) || from_table,
             "a spec naming no device and no parameter accepted");
  if (from_table && !device.empty()) {
    FUZZ_CHECK(
        Devices().Find(device) >= 0,
        "device " + QuotedForMessage(device) + " not in the observations");
  }
}

void CheckPrior(const ParameterPrior& p,
                const std::vector<ParameterSpec>& params, bool from_table) {
  CheckTarget(p.device, p.parameter, params, from_table);
  FUZZ_CHECK(!p.parameter.empty(), "a prior without a parameter");
  FUZZ_CHECK(std::isfinite(p.mean), "prior mean not finite");
  FUZZ_CHECK(std::isfinite(p.sigma) && p.sigma > 0, "prior sigma");
}

// What a fit does first with the holds and priors read: validate them. It
// refuses, with a message, what it could not use: a value or mean beyond
// ±1e150, a sigma whose weight 1/sigma² is not a finite positive number.
void CheckValidate(const std::vector<HeldParameter>& holds,
                   const std::vector<ParameterPrior>& priors) {
  CalibrationOptions options;
  options.hold = holds;
  options.priors = priors;
  const Status s = options.Validate();
  if (!s.ok()) {
    FUZZ_CHECK(!s.message().empty(), "Validate refused without a message");
    return;
  }
  for (const HeldParameter& h : holds) {
    FUZZ_CHECK(std::isnan(h.value) || std::abs(h.value) <= 1e150,
               "hold value beyond 1e150 validated");
  }
  for (const ParameterPrior& p : priors) {
    const double weight = 1.0 / (p.sigma * p.sigma);
    FUZZ_CHECK(std::isfinite(weight) && weight > 0,
               "prior sigma " + std::to_string(p.sigma) +
                   " validated: its weight 1/sigma^2 is " +
                   std::to_string(weight));
  }
}

}  // namespace

void FuzzConstraints(std::string_view data) {
  if (data.empty() || Models().empty()) return;
  const ModelInstance& model =
      Models()[static_cast<unsigned char>(data[0]) % Models().size()];
  data.remove_prefix(1);
  const std::vector<ParameterSpec>& params = model.parameters();
  const std::string hold_spec(TakeLine(&data));
  const std::string prior_spec(TakeLine(&data));

  Result<HeldParameter> hold = ParseHoldSpec(hold_spec, params);
  if (hold.ok()) {
    CheckValidate({*hold}, {});
    CheckTarget(hold->device, hold->parameter, params, false);
    FUZZ_CHECK(std::isnan(hold->value) || std::isfinite(hold->value),
               "hold value infinite");
    FUZZ_CHECK(std::isnan(hold->value) || !hold->parameter.empty(),
               "a value without a parameter");
  } else {
    FUZZ_CHECK(
        hold.status().message().find(hold_spec) != std::string::npos,
        "the message does not name the spec: " + hold.status().message());
  }
  Result<ParameterPrior> prior = ParsePriorSpec(prior_spec, params);
  if (prior.ok()) {
    CheckPrior(*prior, params, false);
    CheckValidate({}, {*prior});
  } else {
    FUZZ_CHECK(
        prior.status().message().find(prior_spec) != std::string::npos,
        "the message does not name the spec: " + prior.status().message());
  }

  const std::string name = "constraints.csv";
  Result<CsvTable> table = CsvTable::Parse(std::string(data), name);
  if (!table.ok()) return;  // the CSV harness checks these
  Result<std::vector<HeldParameter>> holds =
      ReadHoldTable(*table, model, Devices());
  if (holds.ok()) {
    FUZZ_CHECK(static_cast<int64_t>(holds->size()) == table->num_rows(),
               "hold rows lost");
    for (const HeldParameter& h : *holds) {
      CheckTarget(h.device, h.parameter, params, true);
      FUZZ_CHECK(std::isnan(h.value) || std::isfinite(h.value),
                 "hold value infinite");
    }
    CheckValidate(*holds, {});
  } else {
    CheckNamesInput(holds.status(), name, data);
  }
  Result<std::vector<ParameterPrior>> priors =
      ReadPriorTable(*table, model, Devices());
  if (priors.ok()) {
    FUZZ_CHECK(static_cast<int64_t>(priors->size()) == table->num_rows(),
               "prior rows lost");
    for (const ParameterPrior& p : *priors) CheckPrior(p, params, true);
    CheckValidate({}, *priors);
  } else {
    CheckNamesInput(priors.status(), name, data);
  }
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzConstraints)
