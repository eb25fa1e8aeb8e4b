#include "ranging/ranging_plugin.h"

#include "ranging/rssi_model.h"
#include "ranging/tof_full_model.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

using Type = OptionSpec::Type;

const std::vector<Method> kPairMethods = {Method::kJoint, Method::kNone,
                                          Method::kUniform, Method::kIterative,
                                          Method::kMean};
// The time-of-flight model's predictions are distances: it also takes the
// auto-calibration.
const std::vector<Method> kTofMethods = {Method::kJoint,   Method::kNone,
                                         Method::kUniform, Method::kIterative,
                                         Method::kMean,    Method::kAuto};

OptionSpec Unit() {
  return {"unit", Type::kString,
          "m",    "distance unit of measured and truth (a label)",
          {},     false};
}

std::vector<OptionSpec> TofOptionSpecs() {
  return {Unit(),
          {"tie_tx_rx",
           Type::kBool,
           false,
           "one bias and one gain per device for both roles (UWB antenna "
           "delays)",
           {},
           false},
          {"fixed_gain",
           Type::kBool,
           false,
           "hold every gain at 1/2: bias-only calibration",
           {},
           false},
          {"units",
           Type::kString,
           "distance",
           "dw1000: also give each device's antenna delay as integer DW1000 "
           "TX and RX register values (the bias, sign flipped, in units of "
           "c/(128*499.2 MHz), split equally between TX and RX; unit m, cm "
           "or mm)",
           {"distance", "dw1000"},
           false}};
}

std::vector<OptionSpec> TofFullOptionSpecs() {
  const TofFullOptions d;
  return {Unit(),
          {"k",
           Type::kNumber,
           d.k_per_khz,
           "frequency effect k, 1/kHz (fixed)",
           {},
           false},
          {"epsilon_khz",
           Type::kNumber,
           d.epsilon_khz,
           "width of the smoothed corner of |F_T - F_R|, kHz",
           {},
           false},
          {"tx_frequency_khz",
           Type::kNumber,
           d.tx_frequency_khz,
           "nominal sounder frequency (default F_T), kHz",
           {},
           false},
          {"rx_frequency_khz",
           Type::kNumber,
           d.rx_frequency_khz,
           "nominal detector frequency (default F_R), kHz",
           {},
           false},
          {"fixed_frequency",
           Type::kBool,
           d.fixed_frequency,
           "hold every frequency at its nominal value",
           {},
           false}};
}

std::vector<OptionSpec> RssiOptionSpecs() {
  return {
      {"exponent",
       Type::kString,
       "global",
       "path-loss exponent: one for the network, one per receiver, or fixed",
       {"global", "receiver", "fixed"},
       false},
      {"exponent_default",
       Type::kNumber,
       2.0,
       "uncalibrated path-loss exponent",
       {},
       false},
      {"tx_power",
       Type::kNumber,
       0.0,
       "nominal transmit power, dBm",
       {},
       false},
      {"frequency",
       Type::kNumber,
       nullptr,
       "carrier frequency, MHz (default 2440)",
       {},
       false},
      {"channel",
       Type::kInteger,
       nullptr,
       "IEEE 802.15.4 channel 11..26 instead of the frequency",
       {},
       false},
      {"swap_direction",
       Type::kBool,
       false,
       "read the receiver column as the transmitter and the other way round",
       {},
       false},
      {"value_column",
       Type::kString,
       "measured",
       "column of the RSSI (dBm)",
       {},
       false},
      {"output",
       Type::kString,
       "distance",
       "calibrated value: the distance estimate (m), or the RSS the model "
       "predicts at the true distance (dBm)",
       {"distance", "rss"},
       false}};
}

std::vector<OptionSpec> SimulatorOptions(Layout layout) {
  const SimulationOptions d;
  const DeviceVariation v;
  std::vector<OptionSpec> o = {
      {"seed", Type::kInteger, 1, "random seed", {}, false},
      {"repeats",
       Type::kInteger,
       d.repeats,
       "estimates per ordered pair",
       {},
       false},
      {"noise_free",
       Type::kBool,
       false,
       "no frequency, orientation or detection-lag effects: the data follow "
       "eq. (7) exactly (plus --noise, if given)",
       {},
       false},
      {"noise",
       Type::kNumber,
       d.noise_cm,
       "Gaussian error on the true distance (sd), cm",
       {},
       false},
      {"weights",
       Type::kBool,
       false,
       "add a column weight: 1/variance of the random error (cm^-2)",
       {},
       false},
      {"outliers",
       Type::kNumber,
       d.outlier_fraction,
       "fraction of estimates turned into gross errors (a late echo: "
       "outlier_factor times long); adds a column outlier",
       {},
       false},
      {"outlier_factor",
       Type::kNumber,
       d.outlier_factor,
       "how many times too long an outlier reads",
       {},
       false},
      {"startup_mean",
       Type::kNumber,
       v.startup_mean_cm,
       "mean start-up delay per device and role, cm",
       {},
       false},
      {"startup_sd",
       Type::kNumber,
       v.startup_sd_cm,
       "its spread, cm",
       {},
       false},
      {"gain_min", Type::kNumber, v.gain_min, "smallest gain share", {}, false},
      {"gain_max",
       Type::kNumber,
       v.gain_max,
       "largest gain share (<= 0.5)",
       {},
       false},
      {"frequency_effect",
       Type::kNumber,
       v.frequency_effect_per_khz,
       "gain lost per kHz of sounder/detector mismatch",
       {},
       false},
      {"orientation_effect",
       Type::kNumber,
       v.orientation_effect,
       "gain lost at the worst bearing",
       {},
       false},
      {"lag_sd",
       Type::kNumber,
       v.detection_lag_sd_cm,
       "detection lag spread (half-normal), cm",
       {},
       false},
      {"lag_relative",
       Type::kNumber,
       v.detection_lag_relative,
       "extra detection lag spread per cm of distance",
       {},
       false}};
  if (layout == Layout::kGrid) {
    o.push_back({"nx", Type::kInteger, d.grid_x, "grid columns", {}, false});
    o.push_back({"ny", Type::kInteger, d.grid_y, "grid rows", {}, false});
    o.push_back({"spacing",
                 Type::kNumber,
                 d.spacing_cm,
                 "grid spacing, cm",
                 {},
                 false});
  }
  if (layout == Layout::kRandom) {
    o.push_back({"devices", Type::kInteger, d.devices, "devices", {}, false});
    o.push_back({"radius",
                 Type::kNumber,
                 d.radius_cm,
                 "neighbour radius, cm",
                 {},
                 false});
    o.push_back({"min_distance",
                 Type::kNumber,
                 d.min_distance_cm,
                 "shortest range, cm",
                 {},
                 false});
    o.push_back({"neighbours",
                 Type::kNumber,
                 d.mean_neighbours,
                 "mean neighbours per device",
                 {},
                 false});
  }
  return o;
}

Result<Simulated> RunTofSimulation(Layout layout, const nlohmann::json& j) {
  SimulationOptions o;
  o.layout = layout;
  o.seed = j.at("seed").get<uint64_t>();
  o.repeats = j.at("repeats").get<int>();
  o.noise_free = j.at("noise_free").get<bool>();
  o.noise_cm = j.at("noise").get<double>();
  o.weights = j.at("weights").get<bool>();
  o.outlier_fraction = j.at("outliers").get<double>();
  o.outlier_factor = j.at("outlier_factor").get<double>();
  DeviceVariation& v = o.variation;
  v.startup_mean_cm = j.at("startup_mean").get<double>();
  v.startup_sd_cm = j.at("startup_sd").get<double>();
  v.gain_min = j.at("gain_min").get<double>();
  v.gain_max = j.at("gain_max").get<double>();
  v.frequency_effect_per_khz = j.at("frequency_effect").get<double>();
  v.orientation_effect = j.at("orientation_effect").get<double>();
  v.detection_lag_sd_cm = j.at("lag_sd").get<double>();
  v.detection_lag_relative = j.at("lag_relative").get<double>();
  if (layout == Layout::kGrid) {
    o.grid_x = j.at("nx").get<int>();
    o.grid_y = j.at("ny").get<int>();
    o.spacing_cm = j.at("spacing").get<double>();
  }
  if (layout == Layout::kRandom) {
    o.devices = j.at("devices").get<int64_t>();
    o.radius_cm = j.at("radius").get<double>();
    o.min_distance_cm = j.at("min_distance").get<double>();
    o.mean_neighbours = j.at("neighbours").get<double>();
  }
  Result<Simulation> sim = SimulateTof(o);
  if (!sim.ok()) return sim.status();
  Simulated out;
  out.csv = SimulationToCsv(*sim);
  out.truth = TrueParametersJson(*sim);
  out.positions_csv = PositionsCsv(*sim);
  out.devices = static_cast<int64_t>(sim->devices.size());
  out.rows = static_cast<int64_t>(sim->rows.size());
  out.targets.value_column = "measured";
  out.targets.roles = {{"transmitter", "transmitter"},
                       {"receiver", "receiver"}};
  out.targets.noise_sd.reserve(sim->rows.size());
  for (const SimulatedRow& row : sim->rows) {
    out.targets.noise_sd.push_back(row.noise_sd_cm / row.gain);
  }
  return out;
}

SimulatorPlugin TofSimulator(const char* layout, Layout kind,
                             const char* summary) {
  return {layout, summary, "tof", SimulatorOptions(kind),
          [kind](const nlohmann::json& options) {
            return RunTofSimulation(kind, options);
          }};
}

}  // namespace

Status RegisterRangingPlugin(Registry& registry) {
  ModelPlugin tof;
  tof.name = "tof";
  tof.summary =
      "time-of-flight ranging: d* = B_T + B_R + (G_T + G_R) d (paper eq. 7)";
  tof.options = TofOptionSpecs();
  tof.methods = kTofMethods;
  tof.create_pair_model = &TofModel::Create;
  ModelPlugin full;
  full.name = "tof-full";
  full.summary =
      "time-of-flight ranging with frequency mismatch: d* = B_T + B_R + "
      "(G_T + G_R) d + k |F_T - F_R| d (paper eq. 6, nonlinear)";
  full.options = TofFullOptionSpecs();
  full.methods = kPairMethods;
  full.create_pair_model = &TofFullModel::Create;
  ModelPlugin rssi;
  rssi.name = "rssi";
  rssi.summary =
      "received signal strength: RSSI = P_T + G_R - 10 eta log10(d*) (dBm, "
      "m); calibrated value: the distance estimate";
  rssi.options = RssiOptionSpecs();
  rssi.methods = kPairMethods;
  rssi.create_pair_model = &RssiModel::Create;
  for (ModelPlugin* p : {&tof, &full, &rssi}) {
    if (Status s = registry.Add(std::move(*p)); !s.ok()) return s;
  }
  for (SimulatorPlugin s :
       {TofSimulator("calamari", Layout::kCalamari,
                     "the paper's 32-node 8x4 grid testbed (TOF, cm)"),
        TofSimulator("grid", Layout::kGrid,
                     "a TOF grid of nx x ny devices (cm)"),
        TofSimulator("random", Layout::kRandom,
                     "a random geometric TOF network (cm)")}) {
    if (Status st = registry.Add(std::move(s)); !st.ok()) return st;
  }
  return Status::Ok();
}

}  // namespace macrocal::ranging
