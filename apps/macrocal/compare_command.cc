// macrocal compare: the methods side by side on any data set, on the data
// fitted and held out.
#include <charconv>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/compare_request.h"
#include "macrocal/output_paths.h"
#include "progress_line.h"

namespace macrocal::cli {
namespace {

struct CompareArgs {
  const Registry* registry = nullptr;
  std::string model;  // empty: the registry's default model
  PluginFlags model_flags;
  std::string aggregate = "none";
  std::vector<std::string> methods;
  std::vector<std::string> positions;
  ConstraintSources constraints;
  std::string gauge = "sum-to-zero";
  std::string folds = "5";
  uint64_t seed = 1;
  std::string input;
  std::vector<std::string> where;
  std::string output = "-";
  std::string format = "text";
  std::string reference;
  std::string reference_receiver;
  std::string loss = "squared";
  ProgressFlags progress;
};

// "5", "0", "blocked" (5 blocks) or "blocked:K".
Status ParseFolds(const std::string& text, int* folds, bool* blocked) {
  std::string count = text;
  *blocked = text == "blocked" || text.rfind("blocked:", 0) == 0;
  if (text == "blocked") count = "5";
  if (text.rfind("blocked:", 0) == 0) count = text.substr(8);
  const char* end = count.data() + count.size();
  auto [ptr, ec] = std::from_chars(count.data(), end, *folds);
  if (ec != std::errc() || ptr != end || count.empty()) {
    return InvalidArgument(
        "--folds must be a number, blocked or blocked:K, "
        "not '" +
        text + "'");
  }
  return Status::Ok();
}

int RunCompare(const CompareArgs& args) {
  const char* cmd = "compare";
  std::vector<RolePath> inputs = {{"input", args.input}};
  for (const std::string& file : args.positions) {
    inputs.push_back({"--positions", file});
  }
  inputs.push_back({"--hold-file", args.constraints.hold_file});
  inputs.push_back({"--prior-file", args.constraints.prior_file});
  if (Status s = CheckOutputPaths(inputs, {{"-o", args.output}}); !s.ok()) {
    return Fail(cmd, s);
  }
  Result<const ModelPlugin*> plugin = args.registry->Model(args.model);
  if (!plugin.ok()) return Fail(cmd, plugin.status());
  CompareRequest request;
  request.model = args.model;
  Result<nlohmann::json> options =
      args.model_flags.ToJson((*plugin)->options, "model '" + args.model + "'");
  if (!options.ok()) return Fail(cmd, options.status());
  request.model_options = *options;
  request.input = args.input;
  Result<std::vector<RowCondition>> where = ParseWhere(args.where);
  if (!where.ok()) return Fail(cmd, where.status());
  request.where = *where;
  request.positions = args.positions;
  request.constraints = args.constraints;
  for (const std::string& name : args.methods) {
    Result<Method> m = ParseMethod(name);
    if (!m.ok()) return Fail(cmd, m.status());
    request.methods.push_back(*m);
  }
  Result<GaugePolicy> gauge = ParseGaugePolicy(args.gauge);
  if (!gauge.ok()) return Fail(cmd, gauge.status());
  request.calibration.gauge = *gauge;
  request.calibration.reference = args.reference;
  request.calibration.reference_receiver = args.reference_receiver;
  Result<Loss> loss = ParseLoss(args.loss);
  if (!loss.ok()) return Fail(cmd, loss.status());
  request.calibration.loss = *loss;
  if (Status s = ParseFolds(args.folds, &request.folds, &request.blocked);
      !s.ok()) {
    return Fail(cmd, s);
  }
  request.seed = args.seed;
  Result<Aggregation> aggregation = ParseAggregation(args.aggregate);
  if (!aggregation.ok()) return Fail(cmd, aggregation.status());
  request.aggregate = *aggregation;
  if (args.format != "text" && args.format != "json") {
    return Fail(cmd, InvalidArgument("--format must be text or json"));
  }
  std::unique_ptr<ProgressLine> progress = args.progress.MakeSink();
  request.progress = progress.get();
  Result<CompareOutcome> compared = Compare(*args.registry, request);
  progress.reset();  // ends the progress line
  if (!compared.ok()) return Fail(cmd, compared.status());
  const std::string content =
      args.format == "json"
          ? CompareJson(*compared).dump(
                2, ' ', false,
                nlohmann::ordered_json::error_handler_t::replace) +
                "\n"
          : CompareText(*compared);
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail(cmd, s);
  }
  return 0;
}

}  // namespace

void AddCompareCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<CompareArgs>();
  args->registry = line.registry;
  args->model = line.registry->default_model();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "the methods side by side: error on the data fitted and on held-out "
      "pairs or events");
  cmd->add_option("--model", args->model,
                  "the model (macrocal models lists them)")
      ->capture_default_str();
  cmd->add_option("--methods", args->methods,
                  "methods to compare, comma-separated (default: every "
                  "method of the model)")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--reference", args->reference,
                  "gauge reference; iterative: reference transmitter");
  cmd->add_option("--reference-receiver", args->reference_receiver,
                  "iterative: reference receiver");
  cmd->add_option("--loss", args->loss,
                  "squared, huber, cauchy or tukey (robust fits by IRLS)")
      ->capture_default_str();
  cmd->add_option("--gauge", args->gauge, "reference or sum-to-zero")
      ->capture_default_str();
  cmd->add_option("--positions", args->positions,
                  "one more row per file (repeatable): joint localisation "
                  "and calibration with the known positions of its devices "
                  "(CSV device,x,y[,z], anchors), scored against the truth "
                  "it does not see")
      ->expected(1)
      ->allow_extra_args(false)
      ->take_all();
  cmd->add_option("--hold", args->constraints.hold_specs,
                  "hold DEVICE[:PARAMETER][=VALUE] in every method's fits "
                  "(DEVICE '*' = all devices), as for fit");
  cmd->add_option("--hold-file", args->constraints.hold_file,
                  "CSV of parameters to hold: device,parameter[,value]");
  cmd->add_option("--prior", args->constraints.prior_specs,
                  "Gaussian prior DEVICE:PARAMETER=MEAN,SIGMA in every "
                  "method's fits (DEVICE '*' = all devices), as for fit");
  cmd->add_option("--prior-file", args->constraints.prior_file,
                  "CSV of priors: device,parameter,mean,sigma");
  cmd->add_option("--folds", args->folds,
                  "k for k-fold held-out evaluation (0: none); event models "
                  "also blocked or blocked:K (contiguous blocks of events)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the fold assignment")
      ->capture_default_str();
  cmd->add_option("--aggregate", args->aggregate,
                  "repeated measurements (pair models): none, mean or median "
                  "per directed pair and known answer")
      ->capture_default_str();
  AddWhereFlag(cmd, &args->where);
  cmd->add_option("input", args->input, "observations CSV ('-' = stdin)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output file ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--format", args->format, "text or json")
      ->capture_default_str();
  args->progress.Add(cmd);
  // The model's own flags last: the command's flags keep their names.
  args->model = AddNamedModelFlags(cmd, line.argc, line.argv, *line.registry,
                                   &args->model_flags);
  cmd->callback([args, run] { *run = [args] { return RunCompare(*args); }; });
}

}  // namespace macrocal::cli
