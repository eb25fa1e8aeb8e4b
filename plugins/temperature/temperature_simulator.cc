#include "temperature/temperature_simulator.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "macrocal/number_format.h"
#include "temperature/temperature_model.h"

namespace macrocal::temperature {
namespace {

constexpr double kPi = 3.14159265358979323846;

// x to 4 decimals, as text and as the exact number that text is.
std::string Text4(double x) {
  std::string s = FormatFixed(x, 4);
  if (s == "-0.0000") s = "0.0000";
  return s;
}

ExactNumber Exact4(const std::string& text) {
  Result<ExactNumber> n = ParseExactNumber(text, "simulation", "value");
  return n.ok() ? *n : ExactNumber{};
}

// The group sensor i reads at instant e: its own, or the next one from
// the middle instant on for the last `movers` sensors of a group.
int GroupAt(const std::vector<int>& group, int i, int e,
            const TemperatureSimulationOptions& o) {
  const int g = group[i];
  if (o.movers == 0 || g + 1 >= o.groups || e < o.events / 2) return g;
  int later = 0;  // sensors of g after i
  for (size_t k = static_cast<size_t>(i) + 1; k < group.size(); ++k) {
    later += group[k] == g;
  }
  return later < o.movers ? g + 1 : g;
}

}  // namespace

Result<TemperatureSimulation> SimulateTemperature(
    const TemperatureSimulationOptions& o) {
  if (o.sensors < 2 || o.events < 2 || o.groups < 1 ||
      o.groups * 2 > o.sensors) {
    return InvalidArgument(
        "simulate temperature: need at least 2 sensors per group, 1 group "
        "and 2 events");
  }
  if (o.movers < 0 || (o.groups > 1 && o.movers >= o.sensors / o.groups)) {
    return InvalidArgument(
        "simulate temperature: movers must be >= 0 and leave every group a "
        "sensor that stays");
  }
  if (!(o.duration > 0) || !(o.period > 0) || !(o.offset_sd >= 0) ||
      !(o.gain_sd >= 0) || !(o.noise >= 0) || !(o.missing >= 0) ||
      !(o.missing < 1) || !std::isfinite(o.mean) ||
      !std::isfinite(o.amplitude) || !std::isfinite(o.drift) ||
      !std::isfinite(o.site_step) || std::abs(o.mean) > 1e6) {
    return InvalidArgument(
        "simulate temperature: duration and period must be > 0, spreads and "
        "noise >= 0, missing in [0, 1), mean, amplitude, drift and site "
        "step finite (|mean| <= 1e6)");
  }
  TemperatureSimulation sim;
  sim.options = o;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  EventObservations& r = sim.readings;
  for (int i = 0; i < o.sensors; ++i) {
    r.devices.Intern("s" + std::to_string(i));
    sim.group.push_back(
        static_cast<int>(static_cast<int64_t>(i) * o.groups / o.sensors));
    sim.offset.push_back(o.offset_sd * normal(rng));
    double g = 0;
    do {
      g = 1 + o.gain_sd * normal(rng);
    } while (!(g > 0.05));
    sim.gain.push_back(g);
  }
  int64_t row = 0;
  for (int e = 0; e < o.events; ++e) {
    const double t = std::round(e * o.duration / (o.events - 1));
    for (int g = 0; g < o.groups; ++g) {
      const double x = o.mean + g * o.site_step +
                       o.amplitude * std::sin(2 * kPi * t / o.period + g) +
                       o.drift * t / o.duration;
      const int32_t id = static_cast<int32_t>(r.event_ids.size());
      r.event_ids.push_back(
          (o.groups > 1 ? "g" + std::to_string(g) + "-" : std::string()) + "e" +
          std::to_string(e));
      const ExactNumber truth = Exact4(Text4(x));
      for (int i = 0; i < o.sensors; ++i) {
        if (GroupAt(sim.group, i, e, o) != g) continue;
        const double reading =
            (x - sim.offset[i]) / sim.gain[i] + o.noise * normal(rng);
        if (o.missing > 0 && uniform(rng) < o.missing) continue;
        r.event.push_back(id);
        r.device.push_back(i);
        r.value.push_back(Exact4(Text4(reading)));
        r.truth.push_back(truth);
        r.order.push_back(t);
        r.input_row.push_back(row++);
      }
    }
  }
  return sim;
}

std::string SimulationToCsv(const TemperatureSimulation& sim) {
  const EventObservations& r = sim.readings;
  std::string out = "event,sensor,value,truth,time\n";
  for (int64_t i = 0; i < r.size(); ++i) {
    out += r.event_ids[r.event[i]] + "," + r.devices.name(r.device[i]) + "," +
           Text4(r.value[i].ToDouble()) + "," + Text4(r.truth[i].ToDouble()) +
           "," + FormatShortest(r.order[i]) + "\n";
  }
  return out;
}

std::string TrueSensorsJson(const TemperatureSimulation& sim) {
  using nlohmann::ordered_json;
  // The model's terms: calibrated = centre + offset + gain·(value −
  // centre), with the centre a fit would take from these readings.
  nlohmann::json options = nlohmann::json::object();
  Result<std::unique_ptr<EventModel>> model =
      TemperatureModel::Create(nlohmann::json::object());
  if (model.ok()) {
    Result<nlohmann::json> filled = (*model)->OptionsFromData(sim.readings);
    if (filled.ok()) options = *filled;
  }
  const double centre =
      options.contains("centre") ? options["centre"].get<double>() : 0.0;
  ordered_json devices = ordered_json::array();
  for (size_t i = 0; i < sim.offset.size(); ++i) {
    const double offset = sim.offset[i] + (sim.gain[i] - 1) * centre;
    devices.push_back(
        {{"id", sim.readings.devices.name(static_cast<int32_t>(i))},
         {"group", sim.group[i]},
         {"offset_at_reading_zero", sim.offset[i]},
         {"parameters",
          {{"offset",
            {{"value", offset}, {"unit", "°C"}, {"status", "estimated"}}},
           {"gain",
            {{"value", sim.gain[i]},
             {"unit", "1"},
             {"status", "estimated"}}}}}});
  }
  ordered_json j = {
      {"format", "macrocal-parameters"},
      {"version", 1},
      {"model", {{"name", "temperature"}, {"options", options}}},
      {"method", "truth"},
      {"convention",
       "calibrated = centre + offset + gain*(value - centre); true "
       "temperature"},
      {"seed", sim.options.seed},
      {"parameters",
       ordered_json::array(
           {{{"name", "offset"}, {"unit", "°C"}, {"default", 0.0}},
            {{"name", "gain"}, {"unit", "1"}, {"default", 1.0}}})},
      {"devices", std::move(devices)}};
  return j.dump(2) + "\n";
}

}  // namespace macrocal::temperature
