#include "clock/clock_plugin.h"

#include "clock/clock_model.h"
#include "clock/clock_simulator.h"

namespace macrocal::clock {
namespace {

using Type = OptionSpec::Type;

std::vector<OptionSpec> ModelOptions() {
  return {
      {"unit", Type::kString, "ns", "unit of the times", {"ns", "s"}, false},
      {"skew",
       Type::kBool,
       true,
       "estimate a rate error per clock (false: offsets only)",
       {},
       false},
      {"time_column",
       Type::kString,
       "time",
       "column of the local times",
       {},
       false},
      {"delay_column",
       Type::kString,
       "delay",
       "column of known propagation delays subtracted from the times "
       "(none: ignore one)",
       {},
       false},
      {"centres",
       Type::kString,
       nullptr,
       "per clock the integer centre of its times (filled from the data)",
       {},
       true}};
}

std::vector<OptionSpec> SimulatorOptions() {
  const ClockSimulationOptions d;
  return {{"seed", Type::kInteger, 1, "random seed", {}, false},
          {"clocks", Type::kInteger, d.clocks, "clocks", {}, false},
          {"broadcasters",
           Type::kInteger,
           d.broadcasters,
           "broadcasters on a line, one domain each",
           {},
           false},
          {"events",
           Type::kInteger,
           d.events,
           "broadcasts per broadcaster",
           {},
           false},
          {"range",
           Type::kNumber,
           d.range,
           "hearing range in broadcaster spacings (> 0.5 links neighbouring "
           "domains)",
           {},
           false},
          {"offset_sd",
           Type::kNumber,
           d.offset_sd_ns,
           "clock offset spread, ns",
           {},
           false},
          {"skew_sd",
           Type::kNumber,
           d.skew_sd_ppm,
           "clock skew spread, ppm",
           {},
           false},
          {"jitter",
           Type::kNumber,
           d.jitter_ns,
           "reception jitter (sd), ns",
           {},
           false},
          {"duration",
           Type::kNumber,
           d.duration_s,
           "span of the broadcasts, s",
           {},
           false},
          {"start",
           Type::kNumber,
           d.start_ns,
           "true time of the first span, ns",
           {},
           false}};
}

Result<Simulated> Run(const nlohmann::json& j) {
  ClockSimulationOptions o;
  o.seed = j.at("seed").get<uint64_t>();
  o.clocks = j.at("clocks").get<int>();
  o.broadcasters = j.at("broadcasters").get<int>();
  o.events = j.at("events").get<int>();
  o.range = j.at("range").get<double>();
  o.offset_sd_ns = j.at("offset_sd").get<double>();
  o.skew_sd_ppm = j.at("skew_sd").get<double>();
  o.jitter_ns = j.at("jitter").get<double>();
  o.duration_s = j.at("duration").get<double>();
  o.start_ns = j.at("start").get<double>();
  Result<ClockSimulation> sim = SimulateClocks(o);
  if (!sim.ok()) return sim.status();
  Simulated out;
  out.csv = SimulationToCsv(*sim);
  out.truth = nlohmann::json::parse(TrueClocksJson(*sim));
  out.devices = sim->receptions.devices.size();
  out.rows = sim->receptions.size();
  out.targets.value_column = "time";
  out.targets.roles = {{"clock", "receiver"}};
  out.targets.order_column = "time";
  out.targets.noise_sd.assign(sim->receptions.size(), o.jitter_ns);
  return out;
}

}  // namespace

Status RegisterClockPlugin(Registry& registry) {
  ModelPlugin model;
  model.name = "clock";
  model.summary =
      "clock offset and skew from reference broadcasts: global = local + "
      "offset + skew*1e-6*(local - centre)";
  model.kind = ObservationKind::kEvents;
  model.options = ModelOptions();
  model.methods = {Method::kJoint, Method::kNone, Method::kReference};
  model.split = SplitRule::kEvent;
  model.create_event_model = &ClockModel::Create;
  if (Status s = registry.Add(std::move(model)); !s.ok()) return s;
  return registry.Add(SimulatorPlugin{
      "clock",
      "a reference-broadcast clock network: broadcasters on a line, clocks "
      "hearing the nearest (ns)",
      "clock", SimulatorOptions(), &Run});
}

}  // namespace macrocal::clock
