#include "ranging/tof_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "macrocal/number_format.h"

namespace macrocal::ranging {

double MetresPerUnit(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  return 0.0;
}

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
    } else if (key == "units" && value.is_string() &&
               (value == "distance" || value == "dw1000")) {
      options.dw1000 = value == "dw1000";
    } else {
      return InvalidArgument(
          "tof model: unknown or mistyped option '" + key +
          "' (options: unit, tie_tx_rx, fixed_gain, units=distance|dw1000)");
    }
  }
  if (options.dw1000 && MetresPerUnit(options.unit) == 0) {
    return InvalidArgument(
        "tof model: units=dw1000 needs the distance unit "
        "m, cm or mm (unit is '" +
        options.unit + "')");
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

PairColumns TofModel::columns() const {
  PairColumns c = RangingColumns();
  // A UWB radio's range bias grows with the received power (Decawave
  // APS011): advise when the residuals follow it.
  c.diagnostics = {
      {"receive_power", "dBm", 10.0,
       "the residuals correlate with receive_power, which spans {spread}: "
       "the range bias depends on the received power (a UWB radio's range "
       "bias changes with the signal level, Decawave APS011); calibrate at "
       "the power of use, or correct the ranges for it first"}};
  return c;
}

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
  nlohmann::json j = {{"unit", options_.unit},
                      {"tie_tx_rx", options_.tie_tx_rx},
                      {"fixed_gain", options_.fixed_gain}};
  // Only when set: files of fits without it stay as they were.
  if (options_.dw1000) j["units"] = "dw1000";
  return j;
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

namespace macrocal::ranging {

DerivedQuantities TofModel::Derived(const DeviceRegistry& devices,
                                    const ParameterValues& values,
                                    const SlotCovariance& covariance) const {
  if (!options_.dw1000) return {};
  // The device's contribution to every two-way range it is part of: its
  // bias (tied) or the mean of its tx and rx biases, in register units with
  // the sign flipped (a positive delay makes ranges longer, the bias
  // shortens them). The same value goes to TX and RX (APS014's equal split:
  // the range error of a pair is (TX_a + RX_a + TX_b + RX_b) / 2).
  const double units_per_unit =
      MetresPerUnit(options_.unit) / kDw1000UnitMetres;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  DerivedQuantity tx{"tx_antenna_delay",
                     "DW1000",
                     "TX antenna delay register (TX_ANTD)",
                     true,
                     {},
                     {}};
  DerivedQuantity rx{"rx_antenna_delay",
                     "DW1000",
                     "RX antenna delay register (LDE_RXANTD)",
                     true,
                     {},
                     {}};
  for (int32_t d = 0; d < devices.size(); ++d) {
    double value = nan, sigma = nan;
    if (values.usable(d, kTxBias) && values.usable(d, kRxBias)) {
      const double mean =
          0.5 * (values.value(d, kTxBias) + values.value(d, kRxBias));
      value = -mean * units_per_unit;
      // var((a + b) / 2) = (var a + var b + 2 cov ab) / 4.
      const double var = covariance(d, kTxBias, kTxBias) +
                         covariance(d, kRxBias, kRxBias) +
                         2 * covariance(d, kTxBias, kRxBias);
      if (std::isfinite(var)) {
        sigma = 0.5 * std::sqrt(std::max(var, 0.0)) * units_per_unit;
      }
    }
    tx.value.push_back(value);
    tx.sigma.push_back(sigma);
    rx.value.push_back(value);
    rx.sigma.push_back(sigma);
  }
  DerivedQuantities out;
  out.quantities = {std::move(tx), std::move(rx)};
  out.notes.push_back(
      "DW1000 antenna delays: tx_antenna_delay and rx_antenna_delay are "
      "register values in DW1000 time units (1/(128 * 499.2 MHz) = 15.65 ps, "
      "c/(128 * 499.2 MHz) = " +
      FormatSignificant(kDw1000UnitMetres * 1000.0, 6) + " mm of range): " +
      std::string(options_.tie_tx_rx ? "each device's bias"
                                     : "the mean of each device's tx_bias and "
                                       "rx_bias (its contribution to a "
                                       "two-way range)") +
      " with the sign flipped, rounded, split equally between TX and RX "
      "(Decawave APS014); σ in the same units. They add to the delays in "
      "force when the ranges were measured (with delays of 0 they are the "
      "values to write)");
  if (!options_.fixed_gain) {
    out.notes.push_back(
        "DW1000 antenna delays: the gains were estimated, and a DW1000 has no "
        "register for a gain: the delays alone do not reproduce this fit "
        "(fit with --fixed-gain for delays to flash)");
  }
  return out;
}

}  // namespace macrocal::ranging
