#include "ranging/rssi_model.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "macrocal/number_format.h"

namespace macrocal::ranging {
namespace {

constexpr double kSpeedOfLight = 299792458.0;  // m/s

const char* ToString(ExponentMode m) {
  switch (m) {
    case ExponentMode::kGlobal:
      return "global";
    case ExponentMode::kPerReceiver:
      return "receiver";
    case ExponentMode::kFixed:
      return "fixed";
  }
  return "global";
}

Status BadOption(const std::string& key, const std::string& why) {
  return InvalidArgument(
      "rssi model: option '" + key + "' " + why +
      " (options: exponent=global|receiver|fixed, exponent_default, "
      "tx_power, frequency, channel, swap_direction, value_column, "
      "output=distance|rss)");
}

}  // namespace

double FreeSpacePowerAt1m(double tx_power_dbm, double frequency_mhz) {
  const double wavelength = kSpeedOfLight / (frequency_mhz * 1e6);
  return tx_power_dbm - 20.0 * std::log10(4.0 * std::numbers::pi / wavelength);
}

RssiModel::RssiModel(RssiOptions options) : options_(std::move(options)) {
  if (options_.channel != 0) {
    options_.frequency_mhz = 2405.0 + 5.0 * (options_.channel - 11);
  }
  const double p0 =
      FreeSpacePowerAt1m(options_.tx_power_dbm, options_.frequency_mhz);
  specs_ = {
      {"tx_power", "dBm", p0, 0,
       "power received at 1 m from this transmitter (transmit power, antenna "
       "and free-space loss at 1 m)"},
      {"rx_gain", "dB", 0.0, 1, "receiver gain offset: antenna and RSSI bias"},
      {"exponent", "1", options_.exponent_default, 1,
       options_.exponent == ExponentMode::kGlobal
           ? "path-loss exponent, one for the whole network"
           : "path-loss exponent of this receiver's links",
       /*hold_first=*/true},
  };
  // Received power falls with distance: the path-loss exponent is positive.
  specs_[kExponent].plausible_min = 0.0;
}

Result<std::unique_ptr<Model>> RssiModel::Create(const nlohmann::json& json) {
  RssiOptions o;
  if (!json.is_object()) {
    return InvalidArgument("rssi model: options must be a JSON object, got " +
                           std::string(json.type_name()));
  }
  bool have_frequency = false;
  for (const auto& [key, value] : json.items()) {
    if (key == "exponent") {
      const std::string v = value.is_string() ? value.get<std::string>() : "";
      if (v == "global") {
        o.exponent = ExponentMode::kGlobal;
      } else if (v == "receiver") {
        o.exponent = ExponentMode::kPerReceiver;
      } else if (v == "fixed") {
        o.exponent = ExponentMode::kFixed;
      } else {
        return BadOption(key, "must be global, receiver or fixed");
      }
    } else if (key == "exponent_default") {
      if (!value.is_number() || !(value.get<double>() > 0)) {
        return BadOption(key, "must be a number > 0");
      }
      o.exponent_default = value.get<double>();
    } else if (key == "tx_power") {
      if (!value.is_number()) return BadOption(key, "must be a number (dBm)");
      o.tx_power_dbm = value.get<double>();
    } else if (key == "frequency") {
      if (!value.is_number() || !(value.get<double>() > 0)) {
        return BadOption(key, "must be a number > 0 (MHz)");
      }
      o.frequency_mhz = value.get<double>();
      have_frequency = true;
    } else if (key == "channel") {
      const double c = value.is_number() ? value.get<double>() : 0.0;
      if (!(c >= 11 && c <= 26) || c != std::floor(c)) {
        return BadOption(key, "must be an IEEE 802.15.4 channel 11..26");
      }
      o.channel = static_cast<int>(c);
    } else if (key == "swap_direction") {
      if (!value.is_boolean()) return BadOption(key, "must be true or false");
      o.swap_direction = value.get<bool>();
    } else if (key == "value_column") {
      if (!value.is_string() || value.get<std::string>().empty()) {
        return BadOption(key, "must be a column name");
      }
      o.value_column = value.get<std::string>();
    } else if (key == "output") {
      const std::string v = value.is_string() ? value.get<std::string>() : "";
      if (v == "distance") {
        o.output = RssiOutput::kDistance;
      } else if (v == "rss") {
        o.output = RssiOutput::kRss;
      } else {
        return BadOption(key, "must be distance or rss");
      }
    } else {
      return BadOption(key, "is unknown");
    }
  }
  if (have_frequency && o.channel != 0) {
    return InvalidArgument(
        "rssi model: give either 'frequency' or 'channel', not both");
  }
  return std::unique_ptr<Model>(new RssiModel(std::move(o)));
}

PairColumns RssiModel::columns() const {
  PairColumns c;
  c.source = options_.swap_direction ? "receiver" : "transmitter";
  c.target = options_.swap_direction ? "transmitter" : "receiver";
  if (options_.output == RssiOutput::kDistance) {
    c.value = options_.value_column;
    c.reference = "truth";
    c.reference_must_be_positive = true;
  } else {
    c.value = "truth";
    c.reference = options_.value_column;
  }
  c.weight = "weight";
  return c;
}

std::vector<GaugeDirection> RssiModel::declared_gauge() const {
  return {{"tx_power + c, rx_gain - c", {1, -1, 0}}};
}

ParameterConstraints RssiModel::constraints() const {
  ParameterConstraints c;
  if (options_.exponent == ExponentMode::kGlobal) c.shared_slots = {kExponent};
  if (options_.exponent == ExponentMode::kFixed) c.fixed_slots = {kExponent};
  return c;
}

nlohmann::json RssiModel::options() const {
  nlohmann::json j = {
      {"exponent", ToString(options_.exponent)},
      {"exponent_default", options_.exponent_default},
      {"tx_power", options_.tx_power_dbm},
      {"frequency", options_.frequency_mhz},
      {"swap_direction", options_.swap_direction},
      {"value_column", options_.value_column},
      {"output", options_.output == RssiOutput::kRss ? "rss" : "distance"}};
  if (options_.channel != 0) {
    j.erase("frequency");
    j["channel"] = options_.channel;
  }
  return j;
}

Status RssiModel::Linearize(const PairObservations& obs,
                            const ParameterValues& /*at*/,
                            DesignRows* rows) const {
  const bool rss_out = options_.output == RssiOutput::kRss;
  const std::vector<double>& distance = rss_out ? obs.value : obs.reference;
  const std::vector<double>& rssi = rss_out ? obs.reference : obs.value;
  if (!rss_out && !obs.has_reference()) {
    return InvalidArgument(
        "rssi model: fitting needs the true distance of every link (column "
        "'truth', metres): the model predicts the RSSI from it");
  }
  const int64_t n = obs.size();
  rows->terms = {{0, kTxPower}, {1, kRxGain}, {1, kExponent}};
  rows->coefficients.resize(static_cast<size_t>(n) * 3);
  rows->offset.assign(n, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    const double d = distance[i];
    if (!(d > 0) || !std::isfinite(d)) {
      return InvalidInput(
          "rssi model: observation " + std::to_string(i + 1) + " (input row " +
          std::to_string(obs.input_row.empty() ? i + 1 : obs.input_row[i] + 1) +
          "): the true distance must be > 0 m, found " + std::to_string(d));
    }
    double* c = &rows->coefficients[i * 3];
    c[0] = 1.0;
    c[1] = 1.0;
    c[2] = -10.0 * std::log10(d);
  }
  if (rss_out && !obs.has_reference()) {
    rows->target.clear();
  } else {
    rows->target = rssi;
  }
  return Status::Ok();
}

std::vector<double> RssiModel::Calibrate(const PairObservations& obs,
                                         const ParameterValues& v) const {
  std::vector<double> out(obs.size());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const bool rss_out = options_.output == RssiOutput::kRss;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i];
    const int32_t r = obs.target[i];
    if (!v.usable(t, kTxPower) || !v.usable(r, kRxGain) ||
        !v.usable(r, kExponent)) {
      out[i] = nan;
      continue;
    }
    const double p = v.value(t, kTxPower) + v.value(r, kRxGain);
    const double eta = v.value(r, kExponent);
    if (rss_out) {
      const double d = obs.value[i];
      out[i] = d > 0 ? p - 10.0 * eta * std::log10(d) : nan;
    } else {
      out[i] =
          eta > 0 ? std::pow(10.0, (p - obs.value[i]) / (10.0 * eta)) : nan;
    }
  }
  return out;
}

}  // namespace macrocal::ranging

namespace macrocal::ranging {

std::vector<std::string> RssiModel::PlausibilityNotes(
    const PairObservations& observations, const ParameterValues& values) const {
  // Measured path-loss exponents lie between about 1.5 (corridors) and 6
  // (obstructed buildings); free space is 2. Below 0 received power would
  // grow with distance.
  constexpr double kHighest = 10;
  int64_t negative = 0, high = 0;
  std::string example;
  for (int32_t d = 0; d < observations.devices.size(); ++d) {
    if (!values.usable(d, kExponent) ||
        values.status(d, kExponent) == ParameterStatus::kDefault) {
      continue;
    }
    const double eta = values.value(d, kExponent);
    if (eta <= 0 || eta > kHighest) {
      (eta <= 0 ? negative : high) += 1;
      if (example.empty()) {
        example = FormatSignificant(eta, 4);
      }
    }
    if (options_.exponent == ExponentMode::kGlobal) break;  // one value
  }
  std::vector<std::string> notes;
  if (negative + high > 0) {
    notes.push_back(
        "the fit looks implausible: the path-loss exponent is " + example +
        (negative > 0 ? ", so the received power would grow with distance"
                      : ", far above the 1.5-6 measured in buildings") +
        (negative + high > 1
             ? " (" + std::to_string(negative + high) + " receivers)"
             : std::string()) +
        "; check that `" + options_.value_column +
        "` holds received signal strengths in dBm and `truth` distances in "
        "metres (this looks like another kind of data)");
  }
  return notes;
}

}  // namespace macrocal::ranging
