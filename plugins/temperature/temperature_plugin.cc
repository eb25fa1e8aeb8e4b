#include "temperature/temperature_plugin.h"

#include "temperature/temperature_model.h"
#include "temperature/temperature_simulator.h"

namespace macrocal::temperature {
namespace {

using Type = OptionSpec::Type;

std::vector<OptionSpec> ModelOptions() {
  return {
      {"unit",
       Type::kString,
       "°C",
       "unit of the readings (a label for the outputs)",
       {},
       false},
      {"gain",
       Type::kBool,
       true,
       "estimate a gain per sensor (false: offsets only)",
       {},
       false},
      {"value_column",
       Type::kString,
       "value",
       "column of the readings",
       {},
       false},
      {"order_column",
       Type::kString,
       "time",
       "column that orders the events for blocked folds, if the file has it "
       "(none: ignore one)",
       {},
       false},
      {"centre",
       Type::kNumber,
       nullptr,
       "reading at which offsets are given (calibrated values do not depend "
       "on it); default the median reading, rounded",
       {},
       false},
      {"constant_stimulus",
       Type::kString,
       nullptr,
       "per sensor whose stimulus did not vary its mean reading: its gain "
       "is held at 1 (filled from the data)",
       {},
       true}};
}

std::vector<OptionSpec> SimulatorOptions() {
  const TemperatureSimulationOptions d;
  return {
      {"seed", Type::kInteger, 1, "random seed", {}, false},
      {"sensors", Type::kInteger, d.sensors, "sensors", {}, false},
      {"events",
       Type::kInteger,
       d.events,
       "instants of the stimulus per group",
       {},
       false},
      {"groups",
       Type::kInteger,
       d.groups,
       "groups of sensors (sites) seeing different stimuli: separate "
       "components",
       {},
       false},
      {"mean", Type::kNumber, d.mean, "mean stimulus, °C", {}, false},
      {"site_step",
       Type::kNumber,
       d.site_step,
       "difference of the groups' mean stimuli, °C",
       {},
       false},
      {"amplitude",
       Type::kNumber,
       d.amplitude,
       "amplitude of the diurnal curve, °C (0 and drift 0: a constant "
       "stimulus)",
       {},
       false},
      {"drift",
       Type::kNumber,
       d.drift,
       "linear drift over the span, °C",
       {},
       false},
      {"period",
       Type::kNumber,
       d.period,
       "period of the diurnal curve, s",
       {},
       false},
      {"duration",
       Type::kNumber,
       d.duration,
       "span of the events, s",
       {},
       false},
      {"offset_sd",
       Type::kNumber,
       d.offset_sd,
       "sensor offset spread, °C",
       {},
       false},
      {"gain_sd", Type::kNumber, d.gain_sd, "sensor gain spread", {}, false},
      {"noise", Type::kNumber, d.noise, "reading noise (sd), °C", {}, false},
      {"missing",
       Type::kNumber,
       d.missing,
       "probability that a reading is missing",
       {},
       false},
      {"movers",
       Type::kInteger,
       d.movers,
       "sensors per group that move to the next site halfway through (they "
       "link the sites)",
       {},
       false}};
}

Result<Simulated> Run(const nlohmann::json& j) {
  TemperatureSimulationOptions o;
  o.seed = j.at("seed").get<uint64_t>();
  o.sensors = j.at("sensors").get<int>();
  o.events = j.at("events").get<int>();
  o.groups = j.at("groups").get<int>();
  o.mean = j.at("mean").get<double>();
  o.site_step = j.at("site_step").get<double>();
  o.amplitude = j.at("amplitude").get<double>();
  o.drift = j.at("drift").get<double>();
  o.period = j.at("period").get<double>();
  o.duration = j.at("duration").get<double>();
  o.offset_sd = j.at("offset_sd").get<double>();
  o.gain_sd = j.at("gain_sd").get<double>();
  o.noise = j.at("noise").get<double>();
  o.missing = j.at("missing").get<double>();
  o.movers = j.at("movers").get<int>();
  Result<TemperatureSimulation> sim = SimulateTemperature(o);
  if (!sim.ok()) return sim.status();
  Simulated out;
  out.csv = SimulationToCsv(*sim);
  out.truth = nlohmann::json::parse(TrueSensorsJson(*sim));
  out.devices = sim->readings.devices.size();
  out.rows = sim->readings.size();
  out.targets.value_column = "value";
  out.targets.roles = {{"sensor", "sensor"}};
  out.targets.order_column = "time";
  out.targets.noise_sd.assign(sim->readings.size(), o.noise);
  return out;
}

}  // namespace

Status RegisterTemperaturePlugin(Registry& registry) {
  ModelPlugin model;
  model.name = "temperature";
  model.summary =
      "sensor offset and gain from readings of a shared stimulus: "
      "calibrated = centre + offset + gain*(value - centre)";
  model.kind = ObservationKind::kEvents;
  model.options = ModelOptions();
  model.methods = {Method::kJoint, Method::kNone, Method::kReference};
  model.split = SplitRule::kEvent;
  model.create_event_model = &TemperatureModel::Create;
  if (Status s = registry.Add(std::move(model)); !s.ok()) return s;
  for (const char* layout : {"temperature", "array"}) {
    if (Status s = registry.Add(SimulatorPlugin{
            layout,
            "a sensor array under a shared stimulus: a diurnal curve plus "
            "drift, one per group of sensors (°C)",
            "temperature", SimulatorOptions(), &Run});
        !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace macrocal::temperature
