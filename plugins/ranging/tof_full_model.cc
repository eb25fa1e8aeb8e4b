#include "ranging/tof_full_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"

namespace macrocal::ranging {

TofFullModel::TofFullModel(TofFullOptions options)
    : options_(std::move(options)) {
  const std::string& u = options_.unit;
  const double gain =
      (1.0 - options_.k_per_khz * SmoothAbs(options_.tx_frequency_khz -
                                            options_.rx_frequency_khz)) /
      2.0;
  specs_ = {
      {"tx_bias", u, 0.0, 0, "transmitter start-up delay, as a distance", true},
      {"rx_bias", u, 0.0, 1, "receiver start-up delay, as a distance", true},
      {"tx_gain", "1", gain, 0, "transmitter share of the distance scale"},
      {"rx_gain", "1", gain, 1, "receiver share of the distance scale"},
      {"tx_frequency", "kHz", options_.tx_frequency_khz, 0,
       "sounder frequency F_T", true},
      {"rx_frequency", "kHz", options_.rx_frequency_khz, 1,
       "tone-detector centre frequency F_R", true},
  };
  // Shares of the distance scale and frequencies are positive.
  for (int s : {kTxGain, kRxGain, kTxFrequency, kRxFrequency}) {
    specs_[s].plausible_min = 0.0;
  }
}

double TofFullModel::SmoothAbs(double x) const {
  const double e = options_.epsilon_khz;
  const double a = std::abs(x);
  return a <= e ? x * x / (2 * e) : a - e / 2;
}

double TofFullModel::SmoothAbsDerivative(double x) const {
  return std::clamp(x / options_.epsilon_khz, -1.0, 1.0);
}

Result<std::unique_ptr<Model>> TofFullModel::Create(
    const nlohmann::json& json) {
  TofFullOptions o;
  if (!json.is_object()) {
    return InvalidArgument(
        "tof-full model: options must be a JSON object, got " +
        std::string(json.type_name()));
  }
  for (const auto& [key, value] : json.items()) {
    if (key == "unit" && value.is_string()) {
      o.unit = value.get<std::string>();
    } else if (key == "k" && value.is_number()) {
      o.k_per_khz = value.get<double>();
    } else if (key == "epsilon_khz" && value.is_number()) {
      o.epsilon_khz = value.get<double>();
    } else if (key == "tx_frequency_khz" && value.is_number()) {
      o.tx_frequency_khz = value.get<double>();
    } else if (key == "rx_frequency_khz" && value.is_number()) {
      o.rx_frequency_khz = value.get<double>();
    } else if (key == "fixed_frequency" && value.is_boolean()) {
      o.fixed_frequency = value.get<bool>();
    } else {
      return InvalidArgument(
          "tof-full model: unknown or mistyped option '" + key +
          "' (options: unit, k, epsilon_khz, tx_frequency_khz, "
          "rx_frequency_khz, fixed_frequency)");
    }
  }
  if (!std::isfinite(o.k_per_khz) || o.k_per_khz == 0) {
    return InvalidArgument("tof-full model: k must be finite and non-zero");
  }
  if (!(o.epsilon_khz > 0) || !std::isfinite(o.epsilon_khz)) {
    return InvalidArgument("tof-full model: epsilon_khz must be positive");
  }
  if (!std::isfinite(o.tx_frequency_khz) ||
      !std::isfinite(o.rx_frequency_khz)) {
    return InvalidArgument(
        "tof-full model: nominal frequencies must be finite");
  }
  return std::unique_ptr<Model>(new TofFullModel(std::move(o)));
}

PairColumns TofFullModel::columns() const { return RangingColumns(); }

std::vector<GaugeDirection> TofFullModel::declared_gauge() const {
  std::vector<GaugeDirection> g = {
      {"tx_bias + c, rx_bias - c", {1, -1, 0, 0, 0, 0}},
      {"tx_gain + c, rx_gain - c", {0, 0, 1, -1, 0, 0}}};
  if (!options_.fixed_frequency) {
    g.push_back({"tx_frequency + c, rx_frequency + c", {0, 0, 0, 0, 1, 1}});
  }
  return g;
}

ParameterConstraints TofFullModel::constraints() const {
  ParameterConstraints c;
  if (options_.fixed_frequency) c.fixed_slots = {kTxFrequency, kRxFrequency};
  return c;
}

nlohmann::json TofFullModel::options() const {
  return {{"unit", options_.unit},
          {"k", options_.k_per_khz},
          {"epsilon_khz", options_.epsilon_khz},
          {"tx_frequency_khz", options_.tx_frequency_khz},
          {"rx_frequency_khz", options_.rx_frequency_khz},
          {"fixed_frequency", options_.fixed_frequency}};
}

Status TofFullModel::InitialValues(const PairObservations& obs,
                                   ParameterValues* values) const {
  // 1. The eq. (7) fit: biases, and gains that include each device's average
  //    frequency mismatch.
  TofModel linear({options_.unit});
  CalibrationOptions copt;
  copt.method = Method::kJoint;
  Result<CalibrationResult> fit = ::macrocal::Calibrate(linear, obs, copt);
  if (!fit.ok()) return fit.status();
  const ParameterValues& v7 = fit->values;
  const int32_t n = obs.devices.size();
  auto estimated = [&](int32_t d, int slot) {
    return v7.status(d, slot) == ParameterStatus::kEstimated ||
           v7.status(d, slot) == ParameterStatus::kGaugeFixed;
  };
  // 2. The spread. Under eq. (6) a device's eq. (7) gain is its own gain plus
  //    k times its mean mismatch with the other role. When transmitters sit
  //    mostly below receivers (the Calamari bands: sounders nominally 4.3,
  //    detectors 4.5 kHz), a transmitter's mean mismatch is the receivers'
  //    mean frequency minus its own: the gain a transmitter lost against the
  //    role's mean, divided by −k, is how far below the transmitters' nominal
  //    frequency it sits; a receiver's, how far above the receivers' nominal.
  //    This places each role about its nominal frequency, ordered by eq. (7)
  //    gain, transmitters below receivers (which picks one of the two mirror
  //    images), the two sets overlapping where the gains say they do.
  const int gain_slot[2] = {TofModel::kTxGain, TofModel::kRxGain};
  double mean[2] = {0, 0};
  int64_t count[2] = {0, 0};
  for (int role = 0; role < 2; ++role) {
    for (int32_t d = 0; d < n; ++d) {
      if (!estimated(d, gain_slot[role])) continue;
      mean[role] += v7.value(d, gain_slot[role]);
      ++count[role];
    }
    if (count[role] > 0) mean[role] /= static_cast<double>(count[role]);
  }
  const bool free_frequency = !options_.fixed_frequency;
  for (int32_t d = 0; d < n; ++d) {
    for (int role = 0; role < 2; ++role) {
      const int freq = role == 0 ? kTxFrequency : kRxFrequency;
      if (!free_frequency || !estimated(d, gain_slot[role])) continue;
      // Extra mean mismatch against the role's average device (kHz).
      const double m =
          (v7.value(d, gain_slot[role]) - mean[role]) / options_.k_per_khz;
      values->value(d, freq) = role == 0 ? options_.tx_frequency_khz - m
                                         : options_.rx_frequency_khz + m;
    }
  }
  // 3. Biases and gains given these frequencies: the eq. (7) fit of the
  //    targets with the frequency term taken out, d* − k·s(F_T − F_R)·d.
  PairObservations corrected = obs;
  for (int64_t i = 0; i < obs.size(); ++i) {
    corrected.reference[i] -=
        options_.k_per_khz *
        SmoothAbs(values->value(obs.source[i], kTxFrequency) -
                  values->value(obs.target[i], kRxFrequency)) *
        obs.value[i];
  }
  Result<CalibrationResult> refit =
      ::macrocal::Calibrate(linear, corrected, copt);
  if (!refit.ok()) return refit.status();
  for (int32_t d = 0; d < n; ++d) {
    for (int role = 0; role < 2; ++role) {
      const int b7 = role == 0 ? TofModel::kTxBias : TofModel::kRxBias;
      if (refit->values.usable(d, b7)) {
        values->value(d, role == 0 ? kTxBias : kRxBias) =
            refit->values.value(d, b7);
      }
      if (refit->values.usable(d, gain_slot[role])) {
        values->value(d, role == 0 ? kTxGain : kRxGain) =
            refit->values.value(d, gain_slot[role]);
      }
    }
  }
  // 4. Coordinate search: the kinks of |F_T − F_R| make the χ² surface
  //    rugged, so Gauss–Newton alone stops in the nearest valley. Each
  //    device's frequency is set, in turn, to the best value on a grid over
  //    the whole frequency range (its own bias and gain re-fitted in closed
  //    form for every candidate, everything else held), for a few sweeps.
  //    No move increases χ² (the current value is a candidate).
  if (free_frequency) CoordinateSearch(obs, values);
  return Status::Ok();
}

void TofFullModel::CoordinateSearch(const PairObservations& obs,
                                    ParameterValues* v) const {
  constexpr int kSweeps = 4;
  constexpr int kGridPoints = 241;
  const int32_t n = obs.devices.size();
  const double k = options_.k_per_khz;
  // Rows of every device in each role.
  std::vector<std::vector<int64_t>> rows_of(static_cast<size_t>(n) * 2);
  for (int64_t i = 0; i < obs.size(); ++i) {
    rows_of[2 * static_cast<size_t>(obs.source[i])].push_back(i);
    rows_of[2 * static_cast<size_t>(obs.target[i]) + 1].push_back(i);
  }
  std::vector<double> y;
  for (int sweep = 0; sweep < kSweeps; ++sweep) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (int32_t d = 0; d < n; ++d) {
      for (int s : {kTxFrequency, kRxFrequency}) {
        lo = std::min(lo, v->value(d, s));
        hi = std::max(hi, v->value(d, s));
      }
    }
    const double margin = 0.25 * (hi - lo) + 2 * options_.epsilon_khz;
    lo -= margin;
    hi += margin;
    for (int role = 0; role < 2; ++role) {
      const int bias = role == 0 ? kTxBias : kRxBias;
      const int gain = role == 0 ? kTxGain : kRxGain;
      const int freq = role == 0 ? kTxFrequency : kRxFrequency;
      const int other_bias = role == 0 ? kRxBias : kTxBias;
      const int other_gain = role == 0 ? kRxGain : kTxGain;
      const int other_freq = role == 0 ? kRxFrequency : kTxFrequency;
      for (int32_t d = 0; d < n; ++d) {
        const std::vector<int64_t>& rows =
            rows_of[2 * static_cast<size_t>(d) + role];
        if (rows.empty() || v->status(d, freq) != ParameterStatus::kDefault ||
            v->status(d, gain) != ParameterStatus::kDefault) {
          continue;
        }
        // Best (sse, f, bias, gain) over the candidates.
        double best_sse = std::numeric_limits<double>::infinity();
        double best_f = v->value(d, freq), best_b = v->value(d, bias),
               best_g = v->value(d, gain);
        for (int c = -1; c < kGridPoints; ++c) {
          const double f = c < 0 ? v->value(d, freq)
                                 : lo + (hi - lo) * c / (kGridPoints - 1);
          // y = d* − other's bias and gain − frequency term; fit y ≈ B + G·d.
          double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
          for (int64_t i : rows) {
            const int32_t o = role == 0 ? obs.target[i] : obs.source[i];
            const double x = obs.value[i];
            const double mismatch = role == 0 ? f - v->value(o, other_freq)
                                              : v->value(o, other_freq) - f;
            const double yi =
                obs.reference[i] - v->value(o, other_bias) -
                (v->value(o, other_gain) + k * SmoothAbs(mismatch)) * x;
            const double w = obs.weight_of(i);
            sw += w;
            sx += w * x;
            sy += w * yi;
            sxx += w * x * x;
            sxy += w * x * yi;
            syy += w * yi * yi;
          }
          const double det = sw * sxx - sx * sx;
          double b, g;
          if (det > 1e-12 * sw * sxx) {
            g = (sw * sxy - sx * sy) / det;
            b = (sy - g * sx) / sw;
          } else {  // one distance: keep the bias, fit the gain
            b = v->value(d, bias);
            g = sxx > 0 ? (sxy - b * sx) / sxx : v->value(d, gain);
          }
          const double sse = syy - 2 * b * sy - 2 * g * sxy + b * b * sw +
                             2 * b * g * sx + g * g * sxx;
          if (c < 0 || sse < best_sse - 1e-12 * std::abs(best_sse)) {
            best_sse = sse;
            best_f = f;
            best_b = b;
            best_g = g;
          }
        }
        v->value(d, freq) = best_f;
        v->value(d, bias) = best_b;
        v->value(d, gain) = best_g;
      }
    }
  }
}

Status TofFullModel::Linearize(const PairObservations& obs,
                               const ParameterValues& at,
                               DesignRows* rows) const {
  const int64_t n = obs.size();
  rows->terms = {{0, kTxBias}, {1, kRxBias},      {0, kTxGain},
                 {1, kRxGain}, {0, kTxFrequency}, {1, kRxFrequency}};
  rows->coefficients.resize(static_cast<size_t>(n) * 6);
  rows->offset.resize(n);
  const double k = options_.k_per_khz;
  for (int64_t i = 0; i < n; ++i) {
    const double d = obs.value[i];
    const double ft = at.value(obs.source[i], kTxFrequency);
    const double fr = at.value(obs.target[i], kRxFrequency);
    const double x = ft - fr;
    const double slope = k * SmoothAbsDerivative(x) * d;
    double* c = &rows->coefficients[i * 6];
    c[0] = 1.0;
    c[1] = 1.0;
    c[2] = d;
    c[3] = d;
    c[4] = slope;
    c[5] = -slope;
    // f(at) − J·at: biases and gains are linear and cancel.
    rows->offset[i] = k * SmoothAbs(x) * d - slope * x;
  }
  rows->target = obs.reference;
  return Status::Ok();
}

std::vector<double> TofFullModel::Calibrate(const PairObservations& obs,
                                            const ParameterValues& v) const {
  std::vector<double> out(obs.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i];
    const int32_t r = obs.target[i];
    if (!v.usable(t, kTxBias) || !v.usable(r, kRxBias) ||
        !v.usable(t, kTxGain) || !v.usable(r, kRxGain) ||
        !v.usable(t, kTxFrequency) || !v.usable(r, kRxFrequency)) {
      out[i] = nan;
      continue;
    }
    const double d = obs.value[i];
    out[i] = v.value(t, kTxBias) + v.value(r, kRxBias) +
             (v.value(t, kTxGain) + v.value(r, kRxGain) +
              options_.k_per_khz * SmoothAbs(v.value(t, kTxFrequency) -
                                             v.value(r, kRxFrequency))) *
                 d;
  }
  return out;
}

}  // namespace macrocal::ranging
