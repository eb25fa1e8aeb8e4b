// macrocal models: the models and simulator layouts the registry knows, with
// their options, methods and parameters (text, or JSON with --format json).
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/model_instance.h"
#include "macrocal/version.h"

namespace macrocal::cli {
namespace {

struct ModelsArgs {
  const Registry* registry = nullptr;
  std::string format = "text";
};

nlohmann::ordered_json OptionsJson(const std::vector<OptionSpec>& specs,
                                   const std::string& owner, bool layout) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const OptionSpec& s : specs) {
    nlohmann::ordered_json o = {
        {"name", s.name},
        {"flag", s.from_data ? "" : PluginFlagName(s.name, owner, layout)},
        {"type", ToString(s.type)},
        {"default", s.default_value},
        {"help", s.help}};
    if (!s.choices.empty()) o["choices"] = s.choices;
    if (s.from_data) o["from_data"] = true;
    out.push_back(std::move(o));
  }
  return out;
}

int RunModels(const ModelsArgs& args) {
  if (args.format != "text" && args.format != "json") {
    return Fail("models", InvalidArgument("--format must be text or json"));
  }
  nlohmann::ordered_json models = nlohmann::ordered_json::array();
  std::ostringstream text;
  for (const ModelPlugin* p : args.registry->models()) {
    Result<ModelInstance> m = CreateModel(*args.registry, p->name, {});
    if (!m.ok()) return Fail("models", m.status());
    const std::vector<std::string> roles = m->roles();
    std::string methods;
    nlohmann::ordered_json method_names = nlohmann::ordered_json::array();
    for (Method method : p->methods) {
      methods += (methods.empty() ? "" : ", ") + std::string(ToString(method));
      method_names.push_back(ToString(method));
    }
    nlohmann::ordered_json params = nlohmann::ordered_json::array();
    text << p->name << " (" << ToString(p->kind) << "): " << p->summary << "\n"
         << "  methods: " << methods << " (default " << ToString(p->methods[0])
         << ")\n  parameters:\n";
    for (const ParameterSpec& s : m->parameters()) {
      const std::string role = roles[static_cast<size_t>(s.role)];
      text << "    " << s.name << " [" << s.unit << "], " << role
           << ", default " << s.default_value << ": " << s.description << "\n";
      params.push_back({{"name", s.name},
                        {"unit", s.unit},
                        {"role", role},
                        {"default", s.default_value},
                        {"description", s.description}});
    }
    text << "  options:\n";
    OptionsText(p->options, p->name, false, text);
    models.push_back({{"name", p->name},
                      {"kind", ToString(p->kind)},
                      {"summary", p->summary},
                      {"methods", method_names},
                      {"parameters", params},
                      {"options", OptionsJson(p->options, p->name, false)}});
  }
  nlohmann::ordered_json layouts = nlohmann::ordered_json::array();
  text << "\nsimulator layouts (macrocal simulate LAYOUT):\n";
  for (const SimulatorPlugin* s : args.registry->simulators()) {
    text << s->layout << " (model " << s->model << "): " << s->summary << "\n";
    OptionsText(s->options, s->layout, true, text);
    layouts.push_back({{"layout", s->layout},
                       {"model", s->model},
                       {"summary", s->summary},
                       {"options", OptionsJson(s->options, s->layout, true)}});
  }
  if (args.format == "json") {
    std::cout << nlohmann::ordered_json{{"macrocal_version", MacrocalVersion()},
                                        {"models", models},
                                        {"layouts", layouts}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << text.str();
  }
  return 0;
}

}  // namespace

void AddModelsCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<ModelsArgs>();
  args->registry = line.registry;
  CLI::App* cmd = app.add_subcommand(
      "models", "the models and simulator layouts, with their options");
  cmd->add_option("--format", args->format, "text or json")
      ->capture_default_str();
  cmd->callback([args, run] { *run = [args] { return RunModels(*args); }; });
}

}  // namespace macrocal::cli
