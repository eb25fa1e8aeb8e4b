#include "ranging/tof_simulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <unordered_map>

#include "macrocal/number_format.h"

namespace macrocal::ranging {
namespace {

std::vector<std::pair<double, double>> GridPositions(int nx, int ny,
                                                     double spacing) {
  std::vector<std::pair<double, double>> p;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) p.emplace_back(x * spacing, y * spacing);
  }
  return p;
}

}  // namespace

Result<Simulation> SimulateTof(const SimulationOptions& o) {
  const DeviceVariation& v = o.variation;
  if (o.repeats < 1) return InvalidArgument("--repeats must be at least 1");
  if (!(o.outlier_fraction >= 0 && o.outlier_fraction <= 1)) {
    return InvalidArgument("--outliers must be a fraction between 0 and 1");
  }
  if (!(o.noise_cm >= 0) || !std::isfinite(o.noise_cm)) {
    return InvalidArgument("--noise must be a standard deviation >= 0 (cm)");
  }
  if (o.weights && o.noise_free && o.noise_cm == 0) {
    return InvalidArgument(
        "--weights: a noise-free simulation without --noise has no variance "
        "to weight by");
  }
  if (!(o.outlier_factor > 0) || !std::isfinite(o.outlier_factor)) {
    return InvalidArgument("--outlier-factor must be a positive number");
  }
  if (v.gain_min <= 0 || v.gain_max < v.gain_min ||
      2 * v.gain_max + std::abs(v.orientation_effect) > 1 ||
      2 * v.gain_min - std::abs(v.orientation_effect) -
              v.frequency_effect_per_khz *
                  std::max(v.tx_frequency_max_khz - v.rx_frequency_min_khz,
                           v.rx_frequency_max_khz - v.tx_frequency_min_khz) <=
          0) {
    return InvalidArgument(
        "device variation: need 0 < gain_min <= gain_max, 2·gain_max + "
        "orientation_effect <= 1 (estimates never shorter than the truth) and "
        "a positive gain for every pair");
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);

  std::vector<std::pair<double, double>> pos;
  switch (o.layout) {
    case Layout::kCalamari:
      pos = GridPositions(8, 4, 30.0);
      break;
    case Layout::kGrid:
      if (o.grid_x < 1 || o.grid_y < 1 || o.grid_x * o.grid_y < 2 ||
          !(o.spacing_cm > 0)) {
        return InvalidArgument("a grid needs at least 2 nodes and spacing > 0");
      }
      pos = GridPositions(o.grid_x, o.grid_y, o.spacing_cm);
      break;
    case Layout::kRandom: {
      if (o.devices < 2 || !(o.radius_cm > o.min_distance_cm) ||
          !(o.mean_neighbours > 0)) {
        return InvalidArgument(
            "a random layout needs --devices >= 2, --radius > --min-distance "
            "and --neighbours > 0");
      }
      const double area =
          static_cast<double>(o.devices) * std::numbers::pi *
          (o.radius_cm * o.radius_cm - o.min_distance_cm * o.min_distance_cm) /
          o.mean_neighbours;
      const double side = std::sqrt(area);
      for (int64_t i = 0; i < o.devices; ++i) {
        pos.emplace_back(unit(rng) * side, unit(rng) * side);
      }
      break;
    }
  }

  Simulation sim;
  sim.with_weights = o.weights;
  const int64_t n = static_cast<int64_t>(pos.size());
  sim.devices.resize(n);
  auto startup = [&]() {
    return -std::max(0.0, v.startup_mean_cm + v.startup_sd_cm * normal(rng));
  };
  for (int64_t i = 0; i < n; ++i) {
    SimulatedDevice& d = sim.devices[i];
    d.id = "n" + std::to_string(i);
    d.x_cm = pos[i].first;
    d.y_cm = pos[i].second;
    d.tx_bias = startup();
    d.rx_bias = startup();
    d.tx_gain = v.gain_min + (v.gain_max - v.gain_min) * unit(rng);
    d.rx_gain = v.gain_min + (v.gain_max - v.gain_min) * unit(rng);
    d.tx_frequency_khz =
        v.tx_frequency_min_khz +
        (v.tx_frequency_max_khz - v.tx_frequency_min_khz) * unit(rng);
    d.rx_frequency_khz =
        v.rx_frequency_min_khz +
        (v.rx_frequency_max_khz - v.rx_frequency_min_khz) * unit(rng);
  }

  // Ordered pairs: all of them on grids, neighbours within the radius on
  // random layouts (found through a cell grid of the radius' size).
  std::vector<std::pair<int32_t, int32_t>> pairs;
  if (o.layout == Layout::kRandom) {
    const double cell = o.radius_cm;
    std::unordered_map<int64_t, std::vector<int32_t>> cells;
    auto key = [](int64_t cx, int64_t cy) { return cx * 1000003 + cy; };
    for (int64_t i = 0; i < n; ++i) {
      cells[key(static_cast<int64_t>(pos[i].first / cell),
                static_cast<int64_t>(pos[i].second / cell))]
          .push_back(static_cast<int32_t>(i));
    }
    for (int64_t i = 0; i < n; ++i) {
      const int64_t cx = static_cast<int64_t>(pos[i].first / cell);
      const int64_t cy = static_cast<int64_t>(pos[i].second / cell);
      for (int64_t dx = -1; dx <= 1; ++dx) {
        for (int64_t dy = -1; dy <= 1; ++dy) {
          auto it = cells.find(key(cx + dx, cy + dy));
          if (it == cells.end()) continue;
          for (int32_t j : it->second) {
            if (j == i) continue;
            const double dist = std::hypot(pos[j].first - pos[i].first,
                                           pos[j].second - pos[i].second);
            if (dist >= o.min_distance_cm && dist <= o.radius_cm) {
              pairs.emplace_back(static_cast<int32_t>(i), j);
            }
          }
        }
      }
    }
  } else {
    for (int64_t i = 0; i < n; ++i) {
      for (int64_t j = 0; j < n; ++j) {
        if (i != j)
          pairs.emplace_back(static_cast<int32_t>(i), static_cast<int32_t>(j));
      }
    }
  }
  std::sort(pairs.begin(), pairs.end());

  constexpr double kMicBearing = std::numbers::pi / 4;
  sim.rows.reserve(pairs.size() * static_cast<size_t>(o.repeats));
  for (const auto& [t, r] : pairs) {
    const SimulatedDevice& tx = sim.devices[t];
    const SimulatedDevice& rx = sim.devices[r];
    const double truth = std::hypot(rx.x_cm - tx.x_cm, rx.y_cm - tx.y_cm);
    const double bearing = std::atan2(rx.y_cm - tx.y_cm, rx.x_cm - tx.x_cm);
    double gain = tx.tx_gain + rx.rx_gain;
    if (!o.noise_free) {
      gain -= v.frequency_effect_per_khz *
              std::abs(tx.tx_frequency_khz - rx.rx_frequency_khz);
      gain -= v.orientation_effect * std::cos(bearing - kMicBearing);
    }
    const double sigma =
        o.noise_free ? 0.0
                     : v.detection_lag_sd_cm + v.detection_lag_relative * truth;
    const double noise_sd = std::sqrt(
        sigma * sigma * (1 - 2 / std::numbers::pi) + o.noise_cm * o.noise_cm);
    for (int k = 0; k < o.repeats; ++k) {
      const double lag = o.noise_free ? 0.0 : -std::abs(sigma * normal(rng));
      const double gaussian = o.noise_cm > 0 ? o.noise_cm * normal(rng) : 0.0;
      const double measured =
          (truth - tx.tx_bias - rx.rx_bias - lag + gaussian) / gain;
      sim.rows.push_back({t, r, measured, truth, noise_sd, gain});
    }
  }
  if (o.outlier_fraction > 0) {
    sim.with_outliers = true;
    std::mt19937_64 outlier_rng(o.seed ^ 0x6f75746c69657273ULL);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (SimulatedRow& row : sim.rows) {
      if (u(outlier_rng) < o.outlier_fraction) {
        row.measured *= o.outlier_factor;
        row.outlier = true;
      }
    }
  }
  return sim;
}

PairObservations SimulationToObservations(const Simulation& sim) {
  PairObservations obs;
  for (const SimulatedDevice& d : sim.devices) obs.devices.Intern(d.id);
  for (size_t i = 0; i < sim.rows.size(); ++i) {
    const SimulatedRow& row = sim.rows[i];
    obs.source.push_back(row.transmitter);
    obs.target.push_back(row.receiver);
    obs.value.push_back(row.measured);
    obs.reference.push_back(row.truth);
    obs.input_row.push_back(static_cast<int64_t>(i));
  }
  return obs;
}

std::string SimulationToCsv(const Simulation& sim) {
  std::string out =
      "transmitter,receiver,measured,truth,tx_frequency_khz,rx_frequency_khz";
  if (sim.with_weights) out += ",weight";
  out += sim.with_outliers ? ",outlier\n" : "\n";
  out.reserve(sim.rows.size() * 64);
  for (const SimulatedRow& row : sim.rows) {
    const SimulatedDevice& tx = sim.devices[row.transmitter];
    const SimulatedDevice& rx = sim.devices[row.receiver];
    out += tx.id;
    out += ',';
    out += rx.id;
    out += ',';
    out += FormatShortest(row.measured);
    out += ',';
    out += FormatShortest(row.truth);
    out += ',';
    out += FormatShortest(tx.tx_frequency_khz);
    out += ',';
    out += FormatShortest(rx.rx_frequency_khz);
    if (sim.with_weights) {
      out += ',';
      out += FormatShortest(1 / (row.noise_sd_cm * row.noise_sd_cm));
    }
    if (sim.with_outliers) out += row.outlier ? ",1" : ",0";
    out += '\n';
  }
  return out;
}

std::string PositionsCsv(const Simulation& sim) {
  std::string out = "device,x,y\n";
  for (const SimulatedDevice& d : sim.devices) {
    out += d.id + "," + FormatShortest(d.x_cm) + "," + FormatShortest(d.y_cm) +
           "\n";
  }
  return out;
}

nlohmann::json TrueParametersJson(const Simulation& sim) {
  using nlohmann::json;
  json devices = json::array();
  for (const SimulatedDevice& d : sim.devices) {
    auto p = [](double v, const char* unit) {
      return json{{"value", v}, {"unit", unit}, {"status", "estimated"}};
    };
    devices.push_back({{"id", d.id},
                       {"x_cm", d.x_cm},
                       {"y_cm", d.y_cm},
                       {"tx_frequency_khz", d.tx_frequency_khz},
                       {"rx_frequency_khz", d.rx_frequency_khz},
                       {"parameters",
                        {{"tx_bias", p(d.tx_bias, "cm")},
                         {"rx_bias", p(d.rx_bias, "cm")},
                         {"tx_gain", p(d.tx_gain, "1")},
                         {"rx_gain", p(d.rx_gain, "1")}}}});
  }
  return {
      {"format", "macrocal-parameters"},
      {"version", 1},
      {"model",
       {{"name", "tof"},
        {"options",
         {{"unit", "cm"}, {"tie_tx_rx", false}, {"fixed_gain", false}}}}},
      {"method", "truth"},
      {"parameters",
       json::array({{{"name", "tx_bias"}, {"unit", "cm"}, {"default", 0.0}},
                    {{"name", "rx_bias"}, {"unit", "cm"}, {"default", 0.0}},
                    {{"name", "tx_gain"}, {"unit", "1"}, {"default", 0.5}},
                    {{"name", "rx_gain"}, {"unit", "1"}, {"default", 0.5}}})},
      {"devices", std::move(devices)}};
}

}  // namespace macrocal::ranging
