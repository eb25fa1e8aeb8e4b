// Registry: what plugins contribute, by name — models and simulators — so
// that the library's requests and the command-line program know them only
// through it (a new model touches its folder under plugins/ and one
// registration line, nothing in core/ or apps/).
//
// A model plugin says what kind of observations its model reads (pairs of
// devices, or events seen by several devices), which options it takes
// (name, type, default, help: the command line makes a flag of each, and
// its help comes from here), which methods it supports, how `compare`
// splits its observations into folds, and how to create the model from a
// JSON object of options (the same object is stored in the parameter file,
// so `apply` rebuilds exactly the model that was fitted). A simulator
// plugin makes a seeded test network of one model.
//
// Options are checked against the specs before a factory sees them:
// unknown names, wrong types and values outside a list of choices are
// errors naming the option and what is allowed; absent options get their
// defaults. Registration is explicit (plugins/builtin), no static
// initialisers.
#ifndef MACROCAL_REGISTRY_H_
#define MACROCAL_REGISTRY_H_

#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/event_model.h"
#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal {

enum class ObservationKind { kPairs, kEvents };
const char* ToString(ObservationKind kind);

struct OptionSpec {
  enum class Type { kBool, kNumber, kInteger, kString };
  std::string name;  // the JSON key, e.g. "tie_tx_rx" (flag --tie-tx-rx)
  Type type = Type::kString;
  nlohmann::json default_value;  // null: absent unless given
  std::string help;
  std::vector<std::string> choices;  // strings: the allowed values, if any
  // Filled by the fit from the data (a clock's centres): stored in the
  // parameter file, not offered as a flag.
  bool from_data = false;
};
const char* ToString(OptionSpec::Type type);

// How `compare` forms its folds.
enum class SplitRule {
  kDirectedPair,  // every observation of a source→target pair in one fold
  kEvent,         // every reading of an event in one fold
};

struct ModelPlugin {
  std::string name;
  std::string summary;
  ObservationKind kind = ObservationKind::kPairs;
  std::vector<OptionSpec> options;
  std::vector<Method> methods;  // supported; the first is the default
  SplitRule split = SplitRule::kDirectedPair;
  // Exactly one, by kind.
  std::function<Result<std::unique_ptr<Model>>(const nlohmann::json&)>
      create_pair_model;
  std::function<Result<std::unique_ptr<EventModel>>(const nlohmann::json&)>
      create_event_model;
};

// Where a simulator's readings are, for fault injection
// (fault_injection.h): the reading's column, the device column of each
// role, the time/order column, and each data row's noise standard
// deviation in the reading's unit.
struct FaultTargets {
  std::string value_column;
  std::vector<std::pair<std::string, std::string>> roles;  // role, column
  std::string order_column;      // empty: none (no steps or drift)
  std::vector<double> noise_sd;  // per data row; empty: not injectable
};

// What a simulator produces: the observations as CSV text in the model's
// input format, and the true parameters as a parameter-file-like JSON.
struct Simulated {
  std::string csv;
  nlohmann::json truth;
  int64_t devices = 0;
  int64_t rows = 0;
  FaultTargets targets;
  // The devices' true positions as a positions file (positions.h:
  // device,x,y[,z] in the unit of the truth); empty when the layout has
  // none.
  std::string positions_csv;
};

struct SimulatorPlugin {
  std::string layout;  // e.g. "calamari"
  std::string summary;
  std::string model;  // the model whose input it writes
  std::vector<OptionSpec> options;
  std::function<Result<Simulated>(const nlohmann::json&)> run;
};

class Registry {
 public:
  Status Add(ModelPlugin plugin);
  Status Add(SimulatorPlugin plugin);

  // nullptr when unknown.
  const ModelPlugin* FindModel(const std::string& name) const;
  const SimulatorPlugin* FindSimulator(const std::string& layout) const;
  // The plugin, or an error listing the known names.
  Result<const ModelPlugin*> Model(const std::string& name) const;
  Result<const SimulatorPlugin*> Simulator(const std::string& layout) const;

  std::vector<const ModelPlugin*> models() const;  // by name
  // The model commands use when none is named: the first registered
  // (empty when there is none).
  const std::string& default_model() const { return default_model_; }
  std::vector<const SimulatorPlugin*> simulators() const;  // by layout

 private:
  std::map<std::string, ModelPlugin> models_;
  std::string default_model_;
  std::map<std::string, SimulatorPlugin> simulators_;
};

// kInvalidArgument unless `plugin` supports `method` (naming those it does).
Status CheckMethod(const ModelPlugin& plugin, Method method);

// `given` checked against `specs` and completed with the defaults (see the
// header comment); `owner` names the model or layout in messages.
Result<nlohmann::json> CheckOptions(const std::vector<OptionSpec>& specs,
                                    const nlohmann::json& given,
                                    const std::string& owner);

// Options from "key=value" texts: true/false for booleans, numbers for
// numeric options, the text otherwise (the spec decides; an unknown key is
// an error).
Result<nlohmann::json> OptionsFromText(const std::vector<OptionSpec>& specs,
                                       const std::vector<std::string>& texts,
                                       const std::string& owner);

}  // namespace macrocal

#endif  // MACROCAL_REGISTRY_H_
