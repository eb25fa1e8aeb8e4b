#include "ranging/tof_model.h"

#include <cmath>
#include <limits>

#include "macrocal/number_format.h"

namespace macrocal::ranging {

TofModel::TofModel(TofOptions options) : options_(std::move(options)) {
  const std::string& u = options_.unit;
  specs_ = {
      {"tx_bias", u, 0.0, 0, "transmitter start-up delay, as a distance", true},
      {"rx_bias", u, 0.0, 1, "receiver start-up delay, as a distance", true},
      {"tx_gain", "1", 0.5, 0, "transmitter share of the distance scale"},
      {"rx_gain", "1", 0.5, 1, "receiver share of the distance scale"},
  };
  // A device's share of the distance scale is positive (a negative one
  // turns longer readings into shorter distances in the usual gauge).
  specs_[kTxGain].plausible_min = 0.0;
  specs_[kRxGain].plausible_min = 0.0;
  // Auto-calibration: the paper's pull of each gain toward its default, with
  // weight 1 (σ = 1), and the mean gain of each role held at 1/2 (the scale,
  // which nothing else sees); and a weak pull of each bias (σ = 100 distance
  // units), which only settles what symmetric pairs cannot see, each
  // device's tx_bias + rx_bias, where the triangle inequality leaves it
  // free.
  specs_[kTxGain].auto_pull_sigma = 1.0;
  specs_[kRxGain].auto_pull_sigma = 1.0;
  specs_[kTxGain].auto_mean_at_default = true;
  specs_[kRxGain].auto_mean_at_default = true;
  specs_[kTxBias].auto_pull_sigma = 100.0;
  specs_[kRxBias].auto_pull_sigma = 100.0;
}

Result<std::unique_ptr<Model>> TofModel::Create(const nlohmann::json& json) {
  TofOptions options;
  if (!json.is_object()) {
    return InvalidArgument("tof model: options must be a JSON object, got " +
                           std::string(json.type_name()));
  }
  for (const auto& [key, value] : json.items()) {
    if (key == "unit" && value.is_string()) {
      options.unit = value.get<std::string>();
    } else if (key == "tie_tx_rx" && value.is_boolean()) {
      options.tie_tx_rx = value.get<bool>();
    } else if (key == "fixed_gain" && value.is_boolean()) {
      options.fixed_gain = value.get<bool>();
    } else {
      return InvalidArgument("tof model: unknown or mistyped option '" + key +
                             "' (options: unit, tie_tx_rx, fixed_gain)");
    }
  }
  return std::unique_ptr<Model>(new TofModel(std::move(options)));
}

PairColumns RangingColumns() {
  PairColumns c;
  c.source = "transmitter";
  c.target = "receiver";
  c.value = "measured";
  c.reference = "truth";
  c.weight = "weight";
  c.reference_must_be_positive = true;
  return c;
}

PairColumns TofModel::columns() const { return RangingColumns(); }

std::vector<GaugeDirection> TofModel::declared_gauge() const {
  return {{"tx_bias + c, rx_bias - c", {1, -1, 0, 0}},
          {"tx_gain + c, rx_gain - c", {0, 0, 1, -1}}};
}

ParameterConstraints TofModel::constraints() const {
  ParameterConstraints c;
  if (options_.tie_tx_rx)
    c.tied_slots = {{kTxBias, kRxBias}, {kTxGain, kRxGain}};
  if (options_.fixed_gain) c.fixed_slots = {kTxGain, kRxGain};
  return c;
}

nlohmann::json TofModel::options() const {
  return {{"unit", options_.unit},
          {"tie_tx_rx", options_.tie_tx_rx},
          {"fixed_gain", options_.fixed_gain}};
}

Status TofModel::Linearize(const PairObservations& obs,
                           const ParameterValues& /*at*/,
                           DesignRows* rows) const {
  const int64_t n = obs.size();
  rows->terms = {{0, kTxBias}, {1, kRxBias}, {0, kTxGain}, {1, kRxGain}};
  rows->coefficients.resize(static_cast<size_t>(n) * 4);
  rows->offset.assign(n, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    double* c = &rows->coefficients[i * 4];
    c[0] = 1.0;
    c[1] = 1.0;
    c[2] = obs.value[i];
    c[3] = obs.value[i];
  }
  rows->target = obs.reference;  // empty when there is no truth
  return Status::Ok();
}

Status TofModel::ReferenceSlopes(const PairObservations& observations,
                                 const ParameterValues& /*at*/,
                                 std::vector<double>* slopes) const {
  slopes->assign(static_cast<size_t>(observations.size()), -1.0);
  return Status::Ok();
}

std::vector<double> TofModel::Calibrate(const PairObservations& obs,
                                        const ParameterValues& v) const {
  std::vector<double> out(obs.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i];
    const int32_t r = obs.target[i];
    if (!v.usable(t, kTxBias) || !v.usable(r, kRxBias) ||
        !v.usable(t, kTxGain) || !v.usable(r, kRxGain)) {
      out[i] = nan;
      continue;
    }
    out[i] = v.value(t, kTxBias) + v.value(r, kRxBias) +
             (v.value(t, kTxGain) + v.value(r, kRxGain)) * obs.value[i];
  }
  return out;
}

}  // namespace macrocal::ranging

namespace macrocal::ranging {

std::vector<std::string> TofModel::PlausibilityNotes(
    const PairObservations& observations, const ParameterValues& values) const {
  // The calibrated distance of a pair grows with its reading at the rate
  // G_T + G_R: a pair where it is ≤ 0 would turn longer readings into
  // shorter distances.
  int64_t pairs = 0;
  std::string example;
  for (int64_t i = 0; i < observations.size(); ++i) {
    const int32_t t = observations.source[i], r = observations.target[i];
    if (!values.usable(t, kTxGain) || !values.usable(r, kRxGain)) continue;
    const double slope = values.value(t, kTxGain) + values.value(r, kRxGain);
    if (slope > 0) continue;
    if (++pairs == 1) {
      example = observations.devices.name(t) + " -> " +
                observations.devices.name(r) + ": " +
                FormatSignificant(slope, 4);
    }
  }
  if (pairs == 0) return {};
  return {"the fit looks implausible: " + std::to_string(pairs) +
          " observation(s) have a total gain tx_gain + rx_gain ≤ 0 (first " +
          example +
          "), so a longer reading would give a shorter distance; the data may "
          "not determine the gains (check the readings and truth, or hold "
          "the gains)"};
}

}  // namespace macrocal::ranging
