// The help that comes from the registry and the CLI's own flags: the
// listing of models, methods, options and layouts in --help, --help-all,
// the manual page (`macrocal man`), bash completion (`macrocal completion
// bash`), and the error for an unknown command.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "cli_common.h"
#include "help.h"
#include "macrocal/calibration.h"

namespace macrocal::cli {
namespace {

std::string Join(const std::vector<std::string>& words,
                 const std::string& separator) {
  std::string out;
  for (const std::string& w : words) {
    if (!out.empty()) out += separator;
    out += w;
  }
  return out;
}

std::vector<std::string> ModelNames(const Registry& registry) {
  std::vector<std::string> names;
  for (const ModelPlugin* p : registry.models()) names.push_back(p->name);
  return names;
}

std::vector<std::string> LayoutNames(const Registry& registry) {
  std::vector<std::string> names;
  for (const SimulatorPlugin* s : registry.simulators()) {
    names.push_back(s->layout);
  }
  return names;
}

std::string MethodsOf(const ModelPlugin& p) {
  std::vector<std::string> names;
  for (Method m : p.methods) names.push_back(ToString(m));
  return Join(names, ", ");
}

// Every method any model takes, in the order of their first appearance.
std::vector<std::string> AllMethodNames(const Registry& registry) {
  std::vector<std::string> names;
  for (const ModelPlugin* p : registry.models()) {
    for (Method m : p->methods) {
      const std::string name = ToString(m);
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        names.push_back(name);
      }
    }
  }
  return names;
}

// The subcommands in the order they were added.
std::vector<CLI::App*> Commands(CLI::App& app) {
  return app.get_subcommands([](CLI::App*) { return true; });
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1,
                         diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// --- roff ---------------------------------------------------------------

// Text for roff: backslashes escaped, '-' as \-, non-ASCII as \[uXXXX], a
// leading '.' or '\'' protected.
std::string Roff(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (c == '\\') {
        out += "\\e";
      } else if (c == '-') {
        out += "\\-";
      } else {
        out += static_cast<char>(c);
      }
      ++i;
      continue;
    }
    // Decode one UTF-8 sequence.
    int length = (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : 4;
    unsigned code = c & (length == 2 ? 0x1F : length == 3 ? 0x0F : 0x07);
    for (int k = 1; k < length && i + static_cast<size_t>(k) < text.size();
         ++k) {
      code =
          (code << 6) |
          (static_cast<unsigned char>(text[i + static_cast<size_t>(k)]) & 0x3F);
    }
    char buffer[16];
    std::snprintf(buffer, sizeof buffer, "\\[u%04X]", code);
    out += buffer;
    i += static_cast<size_t>(length);
  }
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out = "\\&" + out;
  return out;
}

std::string OptionNames(const CLI::Option& opt) {
  std::vector<std::string> names;
  for (const std::string& s : opt.get_snames()) names.push_back("-" + s);
  for (const std::string& l : opt.get_lnames()) names.push_back("--" + l);
  return Join(names, ", ");
}

void RoffOptions(const CLI::App& cmd, std::ostream& out) {
  for (const CLI::Option* opt : cmd.get_options()) {
    out << ".TP\n";
    if (opt->get_positional()) {
      out << ".I " << Roff(opt->get_name(true)) << "\n";
    } else {
      out << ".B " << Roff(OptionNames(*opt));
      if (opt->get_type_size() != 0) {
        out << " \\fI" << Roff(opt->get_type_name()) << "\\fR";
      }
      out << "\n";
    }
    std::string description = opt->get_description();
    const std::string fallback = opt->get_default_str();
    if (!fallback.empty() && opt->get_type_size() != 0) {
      description += " (default: " + fallback + ")";
    }
    out << Roff(description) << "\n";
  }
}

void RoffPluginOptions(const std::vector<OptionSpec>& specs,
                       const std::string& owner, bool layout,
                       std::ostream& out) {
  for (const OptionSpec& s : specs) {
    out << ".TP\n.B "
        << Roff(s.from_data ? s.name : PluginFlagName(s.name, owner, layout))
        << "\n";
    std::string text = std::string("(") + ToString(s.type);
    if (!s.default_value.is_null()) {
      text += ", default " + (s.default_value.is_string()
                                  ? s.default_value.get<std::string>()
                                  : s.default_value.dump());
    }
    if (!s.choices.empty()) text += "; one of " + Join(s.choices, ", ");
    text += ") " + s.help;
    if (s.from_data) text += " [filled from the data]";
    out << Roff(text) << "\n";
  }
}

// --- bash ---------------------------------------------------------------

// Long and short flags of a command, and whether each takes a value.
struct Flags {
  std::set<std::string> all;
  std::set<std::string> with_value;
};

Flags FlagsOf(const CLI::App& cmd) {
  Flags f;
  for (const CLI::Option* opt : cmd.get_options()) {
    if (opt->get_positional()) continue;
    const bool value = opt->get_type_size() != 0;
    for (const std::string& s : opt->get_snames()) {
      f.all.insert("-" + s);
      if (value) f.with_value.insert("-" + s);
    }
    for (const std::string& l : opt->get_lnames()) {
      f.all.insert("--" + l);
      if (value) f.with_value.insert("--" + l);
    }
  }
  return f;
}

void AddPluginFlags(const std::vector<OptionSpec>& specs,
                    const std::string& owner, bool layout, Flags* f,
                    std::map<std::string, std::set<std::string>>* choices) {
  for (const OptionSpec& s : specs) {
    if (s.from_data) continue;
    const std::string flag = PluginFlagName(s.name, owner, layout);
    f->all.insert(flag);
    if (s.type == OptionSpec::Type::kBool) {
      const bool on =
          s.default_value.is_boolean() && s.default_value.get<bool>();
      if (on) f->all.insert("--no-" + flag.substr(2));
      continue;
    }
    f->with_value.insert(flag);
    for (const std::string& c : s.choices) (*choices)[flag].insert(c);
  }
}

std::string Words(const std::set<std::string>& words) {
  return Join(std::vector<std::string>(words.begin(), words.end()), " ");
}

}  // namespace

std::string ModelsHelp(const Registry& registry) {
  std::ostringstream out;
  out << "Models (--model NAME; `macrocal fit --model NAME --help` shows its "
         "flags, `macrocal models` its parameters):\n";
  for (const ModelPlugin* p : registry.models()) {
    out << "  " << p->name << " (" << ToString(p->kind) << "): " << p->summary
        << "\n    methods: " << MethodsOf(*p) << " (default "
        << ToString(p->methods[0]) << ")\n";
    if (!p->options.empty()) out << "    options:\n";
    std::ostringstream options;
    OptionsText(p->options, p->name, false, options);
    std::istringstream lines(options.str());
    for (std::string line; std::getline(lines, line);) {
      out << "  " << line << "\n";
    }
  }
  return out.str();
}

std::string LayoutsHelp(const Registry& registry) {
  std::ostringstream out;
  out << "Simulator layouts (macrocal simulate LAYOUT):\n";
  for (const SimulatorPlugin* s : registry.simulators()) {
    out << "  " << s->layout << " (model " << s->model << "): " << s->summary
        << "\n";
    std::ostringstream options;
    OptionsText(s->options, s->layout, true, options);
    std::istringstream lines(options.str());
    for (std::string line; std::getline(lines, line);) {
      out << "  " << line << "\n";
    }
  }
  return out.str();
}

std::string TopHelpFooter(const Registry& registry) {
  std::ostringstream out;
  out << "Models: " << Join(ModelNames(registry), ", ") << " (default "
      << registry.default_model() << ")\n";
  for (const ModelPlugin* p : registry.models()) {
    out << "  " << p->name << ": methods " << MethodsOf(*p) << "\n";
  }
  out << "Simulator layouts: " << Join(LayoutNames(registry), ", ") << "\n"
      << "`macrocal COMMAND --help` shows a command's flags (with every "
         "model's options), `macrocal models` the models' parameters, "
         "`macrocal --help-all` every command's help, `macrocal man` the "
         "manual page, `macrocal completion bash` bash completion.";
  return out.str();
}

std::string UnknownCommand(CLI::App& app, const std::string& word) {
  std::vector<std::string> names;
  std::string best;
  size_t best_distance = 3;  // suggest within an edit distance of 2
  for (CLI::App* cmd : Commands(app)) {
    names.push_back(cmd->get_name());
    const size_t d = EditDistance(word, cmd->get_name());
    const bool prefix = !word.empty() && cmd->get_name().rfind(word, 0) == 0;
    if (d < best_distance || (prefix && best.empty())) {
      best_distance = prefix ? 0 : d;
      best = cmd->get_name();
    }
  }
  std::string message = "macrocal: unknown command '" + word +
                        "'; commands: " + Join(names, ", ");
  if (!best.empty()) message += " (did you mean '" + best + "'?)";
  return message;
}

std::string HelpAll(CLI::App& app) {
  std::string out = app.help();
  for (CLI::App* cmd : Commands(app)) {
    out += "\n" + std::string(78, '-') + "\n" + cmd->help();
  }
  return out;
}

std::string ManPage(CLI::App& app, const Registry& registry) {
  std::ostringstream out;
  out << ".TH MACROCAL 1 \"\" \"macrocal " << MACROCAL_VERSION
      << "\" \"User Commands\"\n"
      << ".SH NAME\nmacrocal \\- relative calibration of sensor networks as "
         "parameter estimation\n"
      << ".SH SYNOPSIS\n.B macrocal\n.I command\n[\\fIoptions\\fR] "
         "[\\fIinput\\fR]\n.br\n.B macrocal\n.B \\-\\-help\\-all\n"
      << ".SH DESCRIPTION\n"
      << Roff(app.get_description()) << "\n"
      << ".PP\n"
      << Roff(
             "Every device gets a few parameters; pairs of devices measuring "
             "each other (or events read by several devices) are fitted at "
             "once so that the whole network agrees. Input is CSV with a "
             "header; bad input is an error naming file, line and column.")
      << "\n"
      << ".SH OPTIONS\n";
  RoffOptions(app, out);
  out << ".TP\n.B \\-\\-help\\-all\n"
      << Roff("print the help of every command") << "\n";
  out << ".SH COMMANDS\n";
  for (CLI::App* cmd : Commands(app)) {
    out << ".SS \"" << Roff("macrocal " + cmd->get_name()) << "\"\n"
        << Roff(cmd->get_description()) << "\n";
    RoffOptions(*cmd, out);
  }
  out << ".SH MODELS\n"
      << Roff("Chosen with --model NAME (default " + registry.default_model() +
              "); each option is also --option KEY=VALUE.")
      << "\n";
  for (const ModelPlugin* p : registry.models()) {
    out << ".SS \"" << Roff(p->name) << "\"\n"
        << Roff(p->summary + " (" + ToString(p->kind) + "). Methods: " +
                MethodsOf(*p) + " (default " + ToString(p->methods[0]) + ").")
        << "\n";
    RoffPluginOptions(p->options, p->name, false, out);
  }
  out << ".SH SIMULATOR LAYOUTS\n";
  for (const SimulatorPlugin* s : registry.simulators()) {
    out << ".SS \"" << Roff(s->layout) << "\"\n"
        << Roff(s->summary + " (model " + s->model + ").") << "\n";
    RoffPluginOptions(s->options, s->layout, true, out);
  }
  out << ".SH EXIT STATUS\n"
      << Roff(
             "0 on success; 2 for bad usage or bad input (the message names "
             "the file, line and column); 1 when a fit or a write failed.")
      << "\n"
      << ".SH FILES\n"
      << Roff(
             "Outputs are written completely or not at all (a temporary "
             "file renamed). JSON outputs carry the program's version.")
      << "\n"
      << ".SH SEE ALSO\n"
      << Roff(
             "docs/cli.md and the other pages of docs/ in the macrocal "
             "repository.")
      << "\n";
  return out.str();
}

std::string BashCompletion(CLI::App& app, const Registry& registry) {
  std::map<std::string, std::set<std::string>> choices;
  std::ostringstream cases;
  Flags top = FlagsOf(app);
  top.all.insert("--help-all");
  for (CLI::App* cmd : Commands(app)) {
    Flags f = FlagsOf(*cmd);
    const std::string name = cmd->get_name();
    if (name == "fit" || name == "compare" || name == "faults") {
      f.all.insert("--option");
      for (const ModelPlugin* p : registry.models()) {
        AddPluginFlags(p->options, p->name, false, &f, &choices);
      }
    }
    if (name == "simulate") {
      for (const SimulatorPlugin* s : registry.simulators()) {
        AddPluginFlags(s->options, s->layout, true, &f, &choices);
      }
    }
    cases << "    " << name << ") flags=\"" << Words(f.all) << "\";;\n";
  }
  std::ostringstream commands;
  for (CLI::App* cmd : Commands(app)) {
    commands << (commands.tellp() > 0 ? " " : "") << cmd->get_name();
  }
  const std::vector<std::string> methods = AllMethodNames(registry);
  std::ostringstream out;
  out << "# bash completion for macrocal " << MACROCAL_VERSION
      << " (generated by `macrocal completion bash` from the program's flags "
         "and its registry of models and layouts)\n"
      << "_macrocal() {\n"
      << "  local cur=\"${COMP_WORDS[COMP_CWORD]}\"\n"
      << "  local prev=\"\"\n"
      << "  (( COMP_CWORD > 0 )) && prev=\"${COMP_WORDS[COMP_CWORD-1]}\"\n"
      << "  local commands=\"" << commands.str() << "\"\n"
      << "  if (( COMP_CWORD == 1 )); then\n"
      << "    COMPREPLY=($(compgen -W \"$commands " << Words(top.all)
      << "\" -- \"$cur\"))\n"
      << "    return 0\n"
      << "  fi\n"
      << "  local command=\"${COMP_WORDS[1]}\"\n"
      << "  case \"$prev\" in\n"
      << "    --model) COMPREPLY=($(compgen -W \""
      << Join(ModelNames(registry), " ") << "\" -- \"$cur\")); return 0;;\n"
      << "    --method) COMPREPLY=($(compgen -W \"" << Join(methods, " ")
      << "\" -- \"$cur\")); return 0;;\n"
      << "    --methods) COMPREPLY=($(compgen -W \"" << Join(methods, ",")
      << " " << Join(methods, " ") << "\" -- \"$cur\")); return 0;;\n"
      << "    --gauge) COMPREPLY=($(compgen -W \"sum-to-zero reference\" -- "
         "\"$cur\")); return 0;;\n"
      << "    --loss) COMPREPLY=($(compgen -W \"squared huber cauchy tukey\" "
         "-- \"$cur\")); return 0;;\n"
      << "    --aggregate) COMPREPLY=($(compgen -W \"none mean median\" -- "
         "\"$cur\")); return 0;;\n"
      << "    --format) COMPREPLY=($(compgen -W \"text json csv auto\" -- "
         "\"$cur\")); return 0;;\n"
      << "    --uncertainty|--solver) COMPREPLY=($(compgen -W \"auto on off "
         "direct iterative\" -- \"$cur\")); return 0;;\n";
  for (const auto& [flag, values] : choices) {
    out << "    " << flag << ") COMPREPLY=($(compgen -W \"" << Words(values)
        << "\" -- \"$cur\")); return 0;;\n";
  }
  out << "  esac\n"
      << "  if [[ \"$command\" == simulate && COMP_CWORD -eq 2 && \"$cur\" != "
         "-* ]]; then\n"
      << "    COMPREPLY=($(compgen -W \"" << Join(LayoutNames(registry), " ")
      << "\" -- \"$cur\"))\n"
      << "    return 0\n"
      << "  fi\n"
      << "  if [[ \"$command\" == completion && \"$cur\" != -* ]]; then\n"
      << "    COMPREPLY=($(compgen -W \"bash\" -- \"$cur\"))\n"
      << "    return 0\n"
      << "  fi\n"
      << "  local flags=\"\"\n"
      << "  case \"$command\" in\n"
      << cases.str() << "  esac\n"
      << "  if [[ \"$cur\" == -* ]]; then\n"
      << "    COMPREPLY=($(compgen -W \"$flags\" -- \"$cur\"))\n"
      << "  else\n"
      << "    COMPREPLY=($(compgen -f -- \"$cur\"))\n"
      << "  fi\n"
      << "  return 0\n"
      << "}\n"
      << "complete -o filenames -o bashdefault -F _macrocal macrocal\n";
  return out.str();
}

void AddDocsCommands(CLI::App& app, const CommandLine& line, Action* run) {
  const Registry* registry = line.registry;
  CLI::App* man = app.add_subcommand(
      "man", "print the manual page (roff; e.g. macrocal man > macrocal.1)");
  man->callback([&app, registry, run] {
    *run = [&app, registry] {
      std::cout << ManPage(app, *registry);
      return 0;
    };
  });
  auto shell = std::make_shared<std::string>();
  CLI::App* completion = app.add_subcommand(
      "completion",
      "print a shell completion script: macrocal completion bash > "
      "/etc/bash_completion.d/macrocal (or source it)");
  completion->add_option("shell", *shell, "bash")->required();
  completion->callback([&app, registry, run, shell] {
    *run = [&app, registry, shell] {
      if (*shell != "bash") {
        return Fail(
            "completion",
            InvalidArgument("only bash is supported, not '" + *shell + "'"));
      }
      std::cout << BashCompletion(app, *registry);
      return 0;
    };
  });
}

}  // namespace macrocal::cli
