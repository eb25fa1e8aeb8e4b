// A model the program has never heard of, registered from this test target
// alone, runs through every code path of the command line (fit, apply,
// compare, simulate, models, option flags from its specs): adding a model
// needs its plugin and one registration, nothing in core/ or apps/.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli.h"
#include "macrocal/registry.h"
#include "testing/test_event_models.h"
#include "testing/test_models.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

Registry TestRegistry() {
  Registry registry;
  ModelPlugin scale;
  scale.name = "test-scale";
  scale.summary = "a test pair model: target = scale[source] * factor * value";
  scale.kind = ObservationKind::kPairs;
  scale.options = {{"factor",
                    OptionSpec::Type::kNumber,
                    1.0,
                    "multiplies every value",
                    {},
                    false}};
  scale.methods = {Method::kJoint, Method::kNone};
  scale.create_pair_model =
      [](const nlohmann::json& options) -> Result<std::unique_ptr<Model>> {
    return std::unique_ptr<Model>(
        new testing::ScaleModel(options.at("factor").get<double>()));
  };
  EXPECT_TRUE(registry.Add(std::move(scale)).ok());
  ModelPlugin sensor;
  sensor.name = "test-sensor";
  sensor.summary = "a test event model: calibrated = offset + gain * value";
  sensor.kind = ObservationKind::kEvents;
  sensor.methods = {Method::kJoint, Method::kNone, Method::kReference};
  sensor.split = SplitRule::kEvent;
  sensor.create_event_model =
      [](const nlohmann::json&) -> Result<std::unique_ptr<EventModel>> {
    return std::unique_ptr<EventModel>(new testing::LinearSensorModel);
  };
  EXPECT_TRUE(registry.Add(std::move(sensor)).ok());
  SimulatorPlugin sim;
  sim.layout = "test-pairs";
  sim.summary = "three sources, one target each";
  sim.model = "test-scale";
  sim.options = {
      {"scale", OptionSpec::Type::kNumber, 2.0, "the true scale", {}, false}};
  sim.run = [](const nlohmann::json& options) -> Result<Simulated> {
    const double s = options.at("scale").get<double>();
    Simulated out;
    out.csv = "source,target,value,reference\n";
    for (const char* d : {"a", "b", "c"}) {
      for (int v = 1; v <= 3; ++v) {
        out.csv += std::string(d) + ",t," + std::to_string(v) + "," +
                   std::to_string(s * v) + "\n";
      }
    }
    out.truth = {{"scale", s}};
    out.devices = 4;
    out.rows = 9;
    return out;
  };
  EXPECT_TRUE(registry.Add(std::move(sim)).ok());
  return registry;
}

class TestPluginCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_test_plugin_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  static std::string Slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  int Run(std::vector<std::string> args) {
    static const Registry registry = TestRegistry();
    args.insert(args.begin(), "macrocal");
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    ::testing::internal::CaptureStdout();
    ::testing::internal::CaptureStderr();
    const int code =
        cli::RunCli(static_cast<int>(argv.size()), argv.data(), registry);
    out_ = ::testing::internal::GetCapturedStdout();
    err_ = ::testing::internal::GetCapturedStderr();
    return code;
  }
  std::filesystem::path dir_;
  std::string out_, err_;
};

TEST_F(TestPluginCli, PairModelThroughSimulateFitApplyCompare) {
  ASSERT_EQ(
      Run({"simulate", "test-pairs", "--scale", "3", "-o", Path("obs.csv")}), 0)
      << err_;
  ASSERT_EQ(Run({"fit", "--model", "test-scale", "--factor", "1", "-o",
                 Path("p.json"), Path("obs.csv")}),
            0)
      << err_;
  const auto p = nlohmann::json::parse(Slurp(Path("p.json")));
  EXPECT_EQ(p["model"]["name"], "test-scale");
  ASSERT_EQ(p["devices"].size(), 4u);
  for (const auto& d : p["devices"]) {
    if (d["id"] == "t") continue;
    EXPECT_NEAR(d["parameters"]["scale"]["value"].get<double>(), 3.0, 1e-12);
  }
  ASSERT_EQ(Run({"apply", "--params", Path("p.json"), "-o", Path("cal.csv"),
                 Path("obs.csv")}),
            0)
      << err_;
  EXPECT_THAT(Slurp(Path("cal.csv")),
              HasSubstr("source,target,value,reference,calibrated\na,t,1,"
                        "3.000000,3"));
  ASSERT_EQ(Run({"compare", "--model", "test-scale", "--format", "json",
                 Path("obs.csv")}),
            0)
      << err_;
  const auto c = nlohmann::json::parse(out_);
  EXPECT_NEAR(c["methods"]["joint"]["train"]["rmse"].get<double>(), 0, 1e-9);
}

TEST_F(TestPluginCli, EventModelThroughFitApplyCompare) {
  std::ofstream(Path("ev.csv")) << "event,sensor,value\n"
                                   "e1,a,10\ne1,b,21\n"
                                   "e2,a,20\ne2,b,41\n"
                                   "e3,a,30\ne3,b,61\n"
                                   "e4,a,40\ne4,b,81.5\n";
  ASSERT_EQ(Run({"fit", "--model", "test-sensor", "-o", Path("p.json"),
                 Path("ev.csv")}),
            0)
      << err_;
  const auto p = nlohmann::json::parse(Slurp(Path("p.json")));
  EXPECT_EQ(p["format"], "macrocal-parameters");
  ASSERT_EQ(p["devices"].size(), 2u);
  // Mean gain 1 over the two sensors; b reads about twice what a reads.
  const double ga = p["devices"][0]["parameters"]["gain"]["value"];
  const double gb = p["devices"][1]["parameters"]["gain"]["value"];
  EXPECT_NEAR(ga + gb, 2.0, 1e-9);
  EXPECT_NEAR(ga / gb, 2.0, 0.05);
  ASSERT_EQ(Run({"apply", "--params", Path("p.json"), "-o", Path("cal.csv"),
                 Path("ev.csv")}),
            0)
      << err_;
  EXPECT_THAT(Slurp(Path("cal.csv")),
              HasSubstr("event,sensor,value,calibrated"));
  ASSERT_EQ(Run({"compare", "--model", "test-sensor", "--folds", "blocked:2",
                 Path("ev.csv")}),
            0)
      << err_;
  EXPECT_THAT(out_, HasSubstr("reference"));
  // Methods and options come from the registry too.
  EXPECT_EQ(Run({"fit", "--model", "test-sensor", "--method", "iterative",
                 Path("ev.csv")}),
            2);
  EXPECT_THAT(err_, HasSubstr("joint, none, reference"));
}

TEST_F(TestPluginCli, ModelsListsTheTestPluginsAndNoBuiltIn) {
  ASSERT_EQ(Run({"models"}), 0) << err_;
  EXPECT_THAT(out_, HasSubstr("test-scale"));
  EXPECT_THAT(out_, HasSubstr("--factor"));
  EXPECT_THAT(out_, HasSubstr("test-sensor"));
  EXPECT_THAT(out_, HasSubstr("test-pairs"));
  EXPECT_THAT(out_, ::testing::Not(HasSubstr("tof")));
  EXPECT_EQ(Run({"fit", "--model", "tof", Path("obs.csv")}), 2);
  EXPECT_THAT(err_, HasSubstr("test-scale"));
}

}  // namespace
}  // namespace macrocal
