#include "clock/clock_simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>

#include "clock/clock_model.h"

namespace macrocal::clock {

std::string FormatTime(const ExactNumber& t) {
  // whole + fraction with the fraction rounded to 4 decimals.
  constexpr int64_t kPerDecimal = ExactNumber::kAttoPerUnit / 10000;
  int64_t whole = t.whole;
  int64_t frac = (t.atto + kPerDecimal / 2) / kPerDecimal;
  if (frac >= 10000) {
    frac -= 10000;
    ++whole;
  }
  char b[48];
  if (whole < 0 && frac > 0) {  // −(|w| − 1) − (1 − f)
    std::snprintf(b, sizeof(b), "-%lld.%04lld",
                  static_cast<long long>(-(whole + 1)),
                  static_cast<long long>(10000 - frac));
  } else {
    std::snprintf(b, sizeof(b), "%lld.%04lld", static_cast<long long>(whole),
                  static_cast<long long>(frac));
  }
  return b;
}

namespace {

// x rounded to 1e-4 (the precision the simulator writes).
ExactNumber Rounded(long double x) {
  const long double w = std::floor(x);
  ExactNumber t;
  t.whole = static_cast<int64_t>(w);
  int64_t frac = static_cast<int64_t>(std::round((x - w) * 1e4L));
  if (frac >= 10000) {
    frac = 0;
    ++t.whole;
  }
  t.atto = frac * (ExactNumber::kAttoPerUnit / 10000);
  return t;
}

}  // namespace

Result<ClockSimulation> SimulateClocks(const ClockSimulationOptions& o) {
  if (o.clocks < 2 || o.broadcasters < 1 || o.events < 2) {
    return InvalidArgument(
        "simulate clock: need at least 2 clocks, 1 broadcaster and 2 events");
  }
  if (!(o.range > 0) || !(o.duration_s > 0) || o.jitter_ns < 0 ||
      o.offset_sd_ns < 0 || o.skew_sd_ppm < 0 || !(o.start_ns >= 0) ||
      o.start_ns > 1e15) {
    return InvalidArgument(
        "simulate clock: range and duration must be > 0, spreads >= 0, start "
        "in [0, 1e15] ns");
  }
  ClockSimulation sim;
  sim.options = o;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double length = o.broadcasters;
  for (int i = 0; i < o.clocks; ++i) {
    sim.position.push_back((i + uniform(rng)) / o.clocks * length);
    sim.offset_ns.push_back(o.offset_sd_ns * normal(rng));
    sim.skew_ppm.push_back(o.skew_sd_ppm * normal(rng));
  }
  EventObservations& r = sim.receptions;
  for (int i = 0; i < o.clocks; ++i) r.devices.Intern("c" + std::to_string(i));
  struct Event {
    long double time;
    int broadcaster;
  };
  std::vector<Event> events;
  for (int k = 0; k < o.broadcasters; ++k) {
    for (int m = 0; m < o.events; ++m) {
      events.push_back(
          {static_cast<long double>(o.start_ns) +
               static_cast<long double>(uniform(rng) * o.duration_s * 1e9),
           k});
    }
  }
  std::sort(events.begin(), events.end(),
            [](const Event& a, const Event& b) { return a.time < b.time; });
  int64_t row = 0;
  for (size_t e = 0; e < events.size(); ++e) {
    const Event& ev = events[e];
    const int32_t id = static_cast<int32_t>(r.event_ids.size());
    r.event_ids.push_back("b" + std::to_string(ev.broadcaster) + "e" +
                          std::to_string(e));
    const ExactNumber truth = Rounded(ev.time);
    for (int i = 0; i < o.clocks; ++i) {
      if (std::abs(sim.position[i] - (ev.broadcaster + 0.5)) >= o.range) {
        continue;
      }
      const long double local =
          (ev.time - sim.offset_ns[i]) /
              (1.0L + 1e-6L * static_cast<long double>(sim.skew_ppm[i])) +
          o.jitter_ns * normal(rng);
      r.event.push_back(id);
      r.device.push_back(i);
      r.value.push_back(Rounded(local));
      r.truth.push_back(truth);
      r.input_row.push_back(row++);
    }
  }
  return sim;
}

std::string SimulationToCsv(const ClockSimulation& sim) {
  const EventObservations& r = sim.receptions;
  std::string out = "event,receiver,time,truth\n";
  for (int64_t i = 0; i < r.size(); ++i) {
    out += r.event_ids[r.event[i]] + "," + r.devices.name(r.device[i]) + "," +
           FormatTime(r.value[i]) + "," + FormatTime(r.truth[i]) + "\n";
  }
  return out;
}

std::string TrueClocksJson(const ClockSimulation& sim) {
  using nlohmann::ordered_json;
  // In the model's terms: the correction at every clock's centre (the
  // median integer part of its times, as a fit finds it) and the skew,
  // relative to the true global time.
  std::map<std::string, int64_t> centres;
  Result<std::unique_ptr<EventModel>> model =
      ClockModel::Create(nlohmann::json::object());
  if (model.ok()) {
    Result<nlohmann::json> filled = (*model)->OptionsFromData(sim.receptions);
    if (filled.ok()) {
      for (const auto& [clock, centre] : (*filled)["centres"].items()) {
        centres[clock] = centre.get<int64_t>();
      }
    }
  }
  ordered_json devices = ordered_json::array();
  for (size_t i = 0; i < sim.offset_ns.size(); ++i) {
    const std::string id = sim.receptions.devices.name(static_cast<int32_t>(i));
    const auto it = centres.find(id);
    const long double centre =
        it == centres.end() ? 0.0L : static_cast<long double>(it->second);
    const double offset = static_cast<double>(sim.offset_ns[i] +
                                              1e-6L * sim.skew_ppm[i] * centre);
    devices.push_back(
        {{"id", id},
         {"position", sim.position[i]},
         {"offset_at_local_zero_ns", sim.offset_ns[i]},
         {"parameters",
          {{"offset",
            {{"value", offset}, {"unit", "ns"}, {"status", "estimated"}}},
           {"skew",
            {{"value", sim.skew_ppm[i]},
             {"unit", "ppm"},
             {"status", "estimated"}}}}}});
  }
  ordered_json centre_json = ordered_json::object();
  for (const auto& [clock, centre] : centres) centre_json[clock] = centre;
  ordered_json j = {
      {"format", "macrocal-parameters"},
      {"version", 1},
      {"model",
       {{"name", "clock"},
        {"options",
         {{"centres", centre_json},
          {"delay_column", "delay"},
          {"skew", true},
          {"time_column", "time"},
          {"unit", "ns"}}}}},
      {"method", "truth"},
      {"convention",
       "global = local + offset + skew*1e-6*(local - centre), ns; true global "
       "time"},
      {"seed", sim.options.seed},
      {"parameters",
       ordered_json::array(
           {{{"name", "offset"}, {"unit", "ns"}, {"default", 0.0}},
            {{"name", "skew"}, {"unit", "ppm"}, {"default", 0.0}}})},
      {"devices", std::move(devices)}};
  return j.dump(2) + "\n";
}

}  // namespace macrocal::clock
