#include "cli_common.h"

#include <iostream>
#include <set>

namespace macrocal::cli {

int ExitCode(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kInvalidInput:
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 2;
    case StatusCode::kUnidentifiable:
    case StatusCode::kNumerical:
    case StatusCode::kIoError:
      return 1;
  }
  return 1;
}

int Fail(const std::string& command, const Status& status) {
  std::cerr << "macrocal " << command << ": error: " << status.message()
            << "\n";
  // The library names remedies in its own terms; here are the flags.
  if (status.code() == StatusCode::kUnidentifiable &&
      status.message().rfind("positions: ", 0) == 0) {
    // The geometry of a localisation: no hold or prior of a calibration
    // parameter fixes it.
    std::cerr << "macrocal " << command
              << ": hint: list more anchors in the --positions file\n";
  } else if (status.code() == StatusCode::kUnidentifiable) {
    std::cerr << "macrocal " << command
              << ": hint: hold a parameter with --hold DEVICE:PARAMETER=VALUE "
                 "(or --hold-file), or give a prior with --prior "
                 "DEVICE:PARAMETER=MEAN,SIGMA (or --prior-file)\n";
  }
  return ExitCode(status);
}

std::string FlagName(const std::string& option) {
  std::string flag = "--" + option;
  for (char& c : flag) {
    if (c == '_') c = '-';
  }
  return flag;
}

std::string PluginFlagName(const std::string& option, const std::string& plugin,
                           bool layout) {
  // The flags of fit, apply, compare and faults (models) and of simulate
  // (layouts) that a plugin option of the same name would meet.
  static const std::set<std::string> kModelCommandFlags = {
      "aggregate",   "alpha",       "anchors",
      "folds",       "format",      "help",
      "hold",        "hold_file",   "loss",
      "loss_tuning", "max_rounds",  "method",
      "methods",     "model",       "option",
      "output",      "params",      "prior",
      "prior_file",  "reference",   "reference_receiver",
      "residuals",   "seed",        "sigma_from_weights",
      "strict",      "uncertainty", "exclude_faults",
      "where"};
  static const std::set<std::string> kLayoutCommandFlags = {
      "help", "option", "output", "truth_params"};
  const auto& taken = layout ? kLayoutCommandFlags : kModelCommandFlags;
  return FlagName(taken.count(option) ? plugin + "_" + option : option);
}

void PluginFlags::Add(CLI::App* app, const std::vector<OptionSpec>& specs,
                      const std::string& owner, bool with_option_flag) {
  for (const OptionSpec& spec : specs) {
    if (spec.from_data) continue;
    // `owner` is "model NAME" or "layout NAME".
    const std::string flag =
        PluginFlagName(spec.name, owner.substr(owner.find(' ') + 1),
                       owner.rfind("layout ", 0) == 0);
    if (app->get_option_no_throw(flag) != nullptr) continue;
    flags_.push_back(Flag{&spec, nullptr, {}, false});
    Flag& f = flags_.back();
    std::string help = spec.help + " (" + owner + ")";
    if (spec.type == OptionSpec::Type::kBool) {
      const bool on =
          spec.default_value.is_boolean() && spec.default_value.get<bool>();
      // A flag that turns on what is off by default; --no-NAME turns off
      // what is on.
      f.option = on ? app->add_flag(flag + ",!--no-" + flag.substr(2), f.value,
                                    help + "; on by default")
                    : app->add_flag(flag, f.value, help);
      continue;
    }
    if (!spec.default_value.is_null()) {
      help += "; default " + (spec.default_value.is_string()
                                  ? spec.default_value.get<std::string>()
                                  : spec.default_value.dump());
    }
    f.option = app->add_option(flag, f.text, help);
    if (!spec.choices.empty()) {
      f.option->check(CLI::IsMember(spec.choices));
    }
  }
  if (with_option_flag && app->get_option_no_throw("--option") == nullptr) {
    app->add_option("--option", options_,
                    "any option of the model as key=value (repeatable)")
        ->allow_extra_args(false)
        ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  }
}

Result<nlohmann::json> PluginFlags::GivenJson(
    const std::vector<OptionSpec>& specs, const std::string& owner) const {
  Result<nlohmann::json> all = ToJson(specs, owner);
  if (!all.ok()) return all;
  std::vector<std::string> texts = options_;
  for (const Flag& f : flags_) {
    if (f.option != nullptr && f.option->count() > 0) {
      texts.push_back(f.spec->name + "=");
    }
  }
  nlohmann::json given = nlohmann::json::object();
  for (const std::string& kv : texts) {
    const std::string key = kv.substr(0, kv.find('='));
    if (all->contains(key)) given[key] = (*all)[key];
  }
  return given;
}

Result<nlohmann::json> PluginFlags::ToJson(const std::vector<OptionSpec>& specs,
                                           const std::string& owner) const {
  std::vector<std::string> texts = options_;
  for (const Flag& f : flags_) {
    if (f.option == nullptr || f.option->count() == 0) continue;
    // Only flags of these specs (a flag set for another model is an error).
    bool mine = false;
    for (const OptionSpec& s : specs) mine |= &s == f.spec;
    if (!mine) continue;
    texts.push_back(f.spec->name + "=" +
                    (f.spec->type == OptionSpec::Type::kBool
                         ? std::string(f.value ? "true" : "false")
                         : f.text));
  }
  return OptionsFromText(specs, texts, owner);
}

std::string ModelNamed(int argc, char** argv, const std::string& fallback) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) return argv[i + 1];
    if (a.rfind("--model=", 0) == 0) return a.substr(8);
  }
  return fallback;
}

std::string LayoutNamed(int argc, char** argv, const Registry& registry) {
  bool after = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (!after) {
      after = a == "simulate";
      continue;
    }
    if (registry.FindSimulator(a) != nullptr) return a;
  }
  return "";
}

std::string AddNamedModelFlags(CLI::App* cmd, int argc, char** argv,
                               const Registry& registry, PluginFlags* flags) {
  const std::string model = ModelNamed(argc, argv, registry.default_model());
  if (const ModelPlugin* plugin = registry.FindModel(model)) {
    flags->Add(cmd, plugin->options, "model " + plugin->name);
  } else {
    flags->Add(cmd, {}, "");
  }
  return model;
}

void AddWhereFlag(CLI::App* cmd, std::vector<std::string>* specs) {
  cmd->add_option("--where", *specs,
                  "COLUMN=VALUE: use only the input rows where the column has "
                  "this value (as text, or equal as numbers); repeatable, "
                  "every condition must hold")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

Result<std::vector<RowCondition>> ParseWhere(
    const std::vector<std::string>& specs) {
  std::vector<RowCondition> conditions;
  for (const std::string& spec : specs) {
    Result<RowCondition> c = ParseRowCondition(spec);
    if (!c.ok()) return c.status();
    conditions.push_back(std::move(c).value());
  }
  return conditions;
}

void OptionsText(const std::vector<OptionSpec>& specs, const std::string& owner,
                 bool layout, std::ostream& out) {
  for (const OptionSpec& s : specs) {
    out << "    "
        << (s.from_data ? s.name : PluginFlagName(s.name, owner, layout))
        << " (" << ToString(s.type);
    if (!s.default_value.is_null()) {
      out << ", default "
          << (s.default_value.is_string() ? s.default_value.get<std::string>()
                                          : s.default_value.dump());
    }
    out << "): " << s.help << (s.from_data ? " [filled from the data]" : "")
        << "\n";
  }
}

}  // namespace macrocal::cli
