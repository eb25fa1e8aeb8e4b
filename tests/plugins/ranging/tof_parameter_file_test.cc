// The parameter file: JSON round trip, validation against the model,
// re-indexing to other observations, and errors that name the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/parameter_file.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using Slot = ranging::TofModel::Slot;

void AddRow(PairObservations* obs, const std::string& s, const std::string& t,
            double value, double truth) {
  obs->source.push_back(obs->devices.Intern(s));
  obs->target.push_back(obs->devices.Intern(t));
  obs->value.push_back(value);
  obs->reference.push_back(truth);
  obs->input_row.push_back(obs->size() - 1);
}

class ParameterFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_parameter_file_test." + std::to_string(::getpid()) + "." +
            std::to_string(counter++));
    std::filesystem::create_directories(dir_);

    AddRow(&obs_, "alpha", "beta", 10, 11);
    AddRow(&obs_, "beta", "gamma", 20, 21);
    AddRow(&obs_, "gamma", "alpha", 30, 31);
    AddRow(&obs_, "alpha", "gamma", 40, 41);
    obs_.devices.Intern("lonely");  // in no observation

    result_.method = Method::kJoint;
    result_.gauge_policy = GaugePolicy::kReference;
    result_.values = DefaultValues(model_, obs_.devices.size());
    ParameterValues& v = result_.values;
    // Awkward values: the round trip must be exact.
    v.value(0, Slot::kTxBias) = 0.1 + 0.2;
    v.set_status(0, Slot::kTxBias, ParameterStatus::kGaugeFixed);
    v.value(0, Slot::kRxBias) = -1.0 / 3.0;
    v.set_status(0, Slot::kRxBias, ParameterStatus::kEstimated);
    v.value(0, Slot::kTxGain) = 0.5000000000000001;
    v.set_status(0, Slot::kTxGain, ParameterStatus::kEstimated);
    v.value(1, Slot::kTxBias) = 1e-300;
    v.set_status(1, Slot::kTxBias, ParameterStatus::kHeld);
    v.value(1, Slot::kRxGain) = 123456.78901234567;
    v.set_status(1, Slot::kRxGain, ParameterStatus::kEstimated);
    v.value(2, Slot::kRxBias) = -7.25e-5;
    v.set_status(2, Slot::kRxBias, ParameterStatus::kFixed);
    for (int s = 0; s < 4; ++s) {
      v.value(3, s) = 99.0;  // must not survive: no value for these
      v.set_status(3, s, ParameterStatus::kUnidentified);
    }
    ComponentGauge g;
    g.component = 0;
    g.num_devices = 3;
    g.reference = "alpha";
    g.directions = {"tx_bias + c, rx_bias - c"};
    g.pinned = {"tx_bias[alpha] = 0.3"};
    result_.gauge = {g};
    result_.statistics.observations = 4;
    result_.statistics.unknowns = 3;
    result_.statistics.backend = "test";
    result_.stages = {"joint: test"};
    result_.notes = {"a note"};
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string Write(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out << content;
    return path;
  }
  std::string WriteJson(const std::string& name, const nlohmann::json& j) {
    return Write(name, j.dump(2));
  }
  // The parameter file that ParametersToJson writes for result_.
  nlohmann::json Json() const {
    return ParametersToJson(model_, obs_, result_);
  }
  // Reads a file that must be rejected (kInvalidInput), returning the
  // message; a thrown exception is a failure, not a crash.
  std::string Rejected(const std::string& path) {
    try {
      Result<ParameterFile> r = ReadParameterFile(path);
      EXPECT_FALSE(r.ok()) << path << " was accepted";
      if (r.ok()) return "";
      EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput)
          << r.status().message();
      EXPECT_THAT(r.status().message(), HasSubstr(path));
      return r.status().message();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "ReadParameterFile threw: " << e.what();
      return "";
    }
  }

  std::filesystem::path dir_;
  ranging::TofModel model_{ranging::TofOptions{"cm"}};
  PairObservations obs_;
  CalibrationResult result_;
};

TEST_F(ParameterFileTest, JsonHasTheDocumentedShape) {
  const nlohmann::json j = Json();
  EXPECT_EQ(j["format"], "macrocal-parameters");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["model"]["name"], "tof");
  EXPECT_EQ(j["model"]["options"]["unit"], "cm");
  EXPECT_EQ(j["method"], "joint");
  EXPECT_EQ(j["gauge"]["policy"], "reference");
  ASSERT_EQ(j["parameters"].size(), 4u);
  EXPECT_EQ(j["parameters"][2]["name"], "tx_gain");
  EXPECT_EQ(j["parameters"][2]["default"], 0.5);
  EXPECT_EQ(j["parameters"][1]["role"], "receiver");
  ASSERT_EQ(j["devices"].size(), 4u);
  EXPECT_EQ(j["devices"][0]["id"], "alpha");
  EXPECT_EQ(j["devices"][0]["observations"]["transmitter"], 2);
  EXPECT_EQ(j["devices"][0]["observations"]["receiver"], 1);
  EXPECT_EQ(j["devices"][3]["id"], "lonely");
  EXPECT_NE(j["devices"][3]["component"], j["devices"][0]["component"]);
  EXPECT_TRUE(j["devices"][3]["parameters"]["tx_bias"]["value"].is_null());
  EXPECT_EQ(j["devices"][3]["parameters"]["tx_bias"]["status"], "unidentified");
  EXPECT_EQ(j["devices"][0]["parameters"]["tx_bias"]["status"], "gauge");
  EXPECT_EQ(j["fit"]["observations"], 4);
  EXPECT_EQ(j["fit"]["residual_unit"], "cm");
}

TEST_F(ParameterFileTest, RoundTripKeepsValuesAndStatusesExactly) {
  const std::string path = WriteJson("p.json", Json());
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ParameterFile& file = *r;
  EXPECT_EQ(file.model, "tof");
  EXPECT_EQ(file.model_options, model_.options());
  EXPECT_THAT(file.parameter_names,
              ElementsAre("tx_bias", "rx_bias", "tx_gain", "rx_gain"));
  EXPECT_THAT(file.devices, ElementsAre("alpha", "beta", "gamma", "lonely"));
  ASSERT_EQ(file.values.num_devices(), 4);
  ASSERT_EQ(file.values.num_slots(), 4);
  for (int32_t d = 0; d < 4; ++d) {
    for (int s = 0; s < 4; ++s) {
      SCOPED_TRACE("device " + std::to_string(d) + " slot " +
                   std::to_string(s));
      EXPECT_EQ(file.values.status(d, s), result_.values.status(d, s));
      if (result_.values.status(d, s) != ParameterStatus::kUnidentified) {
        EXPECT_EQ(file.values.value(d, s), result_.values.value(d, s));
      }
    }
  }
  // Statuses seen in this file, spelled out.
  EXPECT_EQ(file.values.status(0, Slot::kTxBias), ParameterStatus::kGaugeFixed);
  EXPECT_EQ(file.values.status(1, Slot::kTxBias), ParameterStatus::kHeld);
  EXPECT_EQ(file.values.status(2, Slot::kRxBias), ParameterStatus::kFixed);
  EXPECT_EQ(file.values.status(2, Slot::kTxBias), ParameterStatus::kDefault);
  EXPECT_FALSE(file.values.usable(3, Slot::kRxGain));
  EXPECT_EQ(file.values.value(1, Slot::kTxBias), 1e-300);
  EXPECT_EQ(file.values.value(0, Slot::kTxBias), 0.1 + 0.2);
  EXPECT_TRUE(CheckParameterFile(file, model_, path).ok());
}

TEST_F(ParameterFileTest, RoundTripOfARealFit) {
  // Fitted values from Calibrate survive the file unchanged.
  ranging::SimulationOptions so;
  so.layout = ranging::Layout::kGrid;
  so.grid_x = 3;
  so.grid_y = 3;
  Result<ranging::Simulation> sim = ranging::SimulateTof(so);
  ASSERT_TRUE(sim.ok()) << sim.status().message();
  const PairObservations obs = ranging::SimulationToObservations(*sim);
  Result<CalibrationResult> fit = Calibrate(model_, obs, CalibrationOptions());
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const std::string path =
      WriteJson("fit.json", ParametersToJson(model_, obs, *fit));
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(CheckParameterFile(*r, model_, path).ok());
  std::vector<std::string> missing;
  const ParameterValues mapped = MapParameters(*r, obs, &missing);
  EXPECT_THAT(missing, IsEmpty());
  EXPECT_EQ(mapped.raw(), fit->values.raw());
  EXPECT_EQ(model_.Calibrate(obs, mapped), model_.Calibrate(obs, fit->values));
}

TEST_F(ParameterFileTest, TextIsTheDumpOfTheJsonByteForByte) {
  // ParametersToJsonText writes the devices one at a time; the bytes must be
  // those of the whole document dumped at once, with extra top-level keys,
  // σ and correlations, an id that is not UTF-8, and no devices at all.
  constexpr auto kReplace = nlohmann::json::error_handler_t::replace;
  auto dump = [&](const nlohmann::json& j) {
    return j.dump(2, ' ', false, kReplace) + "\n";
  };
  ParameterReport report = PairParameterReport(model_, obs_, result_);
  EXPECT_EQ(ParametersToJsonText(report), dump(ParametersToJson(report)));
  const nlohmann::json extra = {{"excluded", {{"devices", {"beta"}}}},
                                {"zzz", 1}};
  nlohmann::json with_extra = ParametersToJson(report);
  for (const auto& [key, value] : extra.items()) with_extra[key] = value;
  EXPECT_EQ(ParametersToJsonText(report, extra), dump(with_extra));
  // Keys that sort before "devices", or replace it: still the same bytes.
  for (const char* key : {"aaa", "devices", "Zed"}) {
    const nlohmann::json early = {{key, {1, 2}}};
    nlohmann::json with_early = ParametersToJson(report);
    with_early[key] = early[key];
    EXPECT_EQ(ParametersToJsonText(report, early), dump(with_early)) << key;
  }

  ParameterUncertainty& u = result_.uncertainty;
  u.available = true;
  u.num_slots = 4;
  obs_.devices.Intern("bad\xff\xfeid");
  u.sigma.assign(obs_.devices.size() * 4, 0.5);
  u.sigma[1] = NAN;
  u.covariance.assign(obs_.devices.size() * 16, 0.125);
  result_.values = DefaultValues(model_, obs_.devices.size());
  report = PairParameterReport(model_, obs_, result_);
  EXPECT_EQ(ParametersToJsonText(report), dump(ParametersToJson(report)));

  PairObservations none;
  CalibrationResult empty;
  empty.values = DefaultValues(model_, 0);
  report = PairParameterReport(model_, none, empty);
  EXPECT_EQ(ParametersToJsonText(report), dump(ParametersToJson(report)));
}

TEST_F(ParameterFileTest, CheckRejectsWrongParameterNames) {
  nlohmann::json j = Json();
  j["parameters"][1]["name"] = "rx_delay";
  for (auto& dev : j["devices"]) {
    dev["parameters"]["rx_delay"] = dev["parameters"]["rx_bias"];
  }
  const std::string path = WriteJson("renamed.json", j);
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Status s = CheckParameterFile(*r, model_, path);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidInput);
  EXPECT_THAT(s.message(), AllOf(HasSubstr(path), HasSubstr("rx_delay"),
                                 HasSubstr("rx_bias")));
}

TEST_F(ParameterFileTest, CheckRejectsWrongParameterOrder) {
  nlohmann::json j = Json();
  std::swap(j["parameters"][2], j["parameters"][3]);
  const std::string path = WriteJson("swapped.json", j);
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Status s = CheckParameterFile(*r, model_, path);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), AllOf(HasSubstr(path), HasSubstr("rx_gain"),
                                 HasSubstr("tx_gain")));
}

TEST_F(ParameterFileTest, CheckRejectsWrongParameterCount) {
  nlohmann::json j = Json();
  j["parameters"].erase(3);
  const std::string path = WriteJson("three.json", j);
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->values.num_slots(), 3);
  const Status s = CheckParameterFile(*r, model_, path);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(),
              AllOf(HasSubstr(path), HasSubstr("has 3"), HasSubstr("has 4")));

  nlohmann::json more = Json();
  more["parameters"].push_back(
      {{"name", "extra"}, {"default", 0}, {"unit", "1"}});
  for (auto& dev : more["devices"]) {
    dev["parameters"]["extra"] = {{"value", 1.0}, {"status", "estimated"}};
  }
  const std::string more_path = WriteJson("five.json", more);
  Result<ParameterFile> five = ReadParameterFile(more_path);
  ASSERT_TRUE(five.ok()) << five.status().message();
  EXPECT_FALSE(CheckParameterFile(*five, model_, more_path).ok());
}

TEST_F(ParameterFileTest, MapParametersReindexesByIdAndListsMissingDevices) {
  const std::string path = WriteJson("p.json", Json());
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  // New observations: devices in another order, one the file does not know.
  PairObservations other;
  AddRow(&other, "gamma", "newcomer", 1, 1);
  AddRow(&other, "beta", "alpha", 1, 1);
  std::vector<std::string> missing;
  const ParameterValues v = MapParameters(*r, other, &missing);
  EXPECT_THAT(missing, ElementsAre("newcomer"));
  ASSERT_EQ(v.num_devices(), 4);
  ASSERT_EQ(v.num_slots(), 4);
  const int32_t gamma = other.devices.Find("gamma");
  const int32_t newcomer = other.devices.Find("newcomer");
  const int32_t beta = other.devices.Find("beta");
  const int32_t alpha = other.devices.Find("alpha");
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(v.value(gamma, s), result_.values.value(2, s));
    EXPECT_EQ(v.status(gamma, s), result_.values.status(2, s));
    EXPECT_EQ(v.value(beta, s), result_.values.value(1, s));
    EXPECT_EQ(v.status(beta, s), result_.values.status(1, s));
    EXPECT_EQ(v.value(alpha, s), result_.values.value(0, s));
    EXPECT_EQ(v.status(newcomer, s), ParameterStatus::kUnidentified);
    EXPECT_FALSE(v.usable(newcomer, s));
  }
  // Calibrating with the mapped values: rows with the newcomer have none.
  const std::vector<double> calibrated = model_.Calibrate(other, v);
  EXPECT_TRUE(std::isnan(calibrated[0]));
  EXPECT_FALSE(std::isnan(calibrated[1]));
  // The list is optional.
  const ParameterValues again = MapParameters(*r, other, nullptr);
  EXPECT_EQ(again.raw().size(), v.raw().size());
}

TEST_F(ParameterFileTest, MissingFileIsNotFound) {
  const std::string path = (dir_ / "absent.json").string();
  Result<ParameterFile> r = ReadParameterFile(path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr(path));
}

TEST_F(ParameterFileTest, NotJsonIsRejected) {
  EXPECT_THAT(Rejected(Write("bad.json", "{\"format\": ")), HasSubstr("JSON"));
  Rejected(Write("csv.json", "device,parameter,value\n"));
  Rejected(Write("empty.json", ""));
}

TEST_F(ParameterFileTest, WrongFormatIsRejected) {
  nlohmann::json j = Json();
  j["format"] = "something-else";
  EXPECT_THAT(Rejected(WriteJson("format.json", j)), HasSubstr("format"));
  j.erase("format");
  Rejected(WriteJson("noformat.json", j));
  Rejected(WriteJson("array.json", nlohmann::json::array({1, 2})));
}

// Found by fuzz_parameter_file: two slots of one name shared one key of
// every device's "parameters" object.
TEST_F(ParameterFileTest, ParameterListedTwiceIsRejected) {
  nlohmann::json j = Json();
  j["parameters"][2]["name"] = j["parameters"][0]["name"];
  EXPECT_THAT(Rejected(WriteJson("twice.json", j)),
              HasSubstr("/parameters/2/name: parameter 'tx_bias' is listed "
                        "twice (also /parameters/0)"));
}

// Found by fuzz_parameter_file: JSON can spell ids that no reader accepts
// ("\u0000r0"); they were read as they were.
TEST_F(ParameterFileTest, InvalidDeviceIdIsRejected) {
  for (const std::string& id :
       {std::string("\0r0", 3), std::string(""), std::string("a\nb")}) {
    nlohmann::json j = Json();
    j["devices"][1]["id"] = id;
    EXPECT_THAT(Rejected(WriteJson("id.json", j)),
                HasSubstr("/devices/1/id: device id"));
  }
}

TEST_F(ParameterFileTest, NonStringFormatIsRejectedNotThrown) {
  nlohmann::json j = Json();
  j["format"] = 1;
  Rejected(WriteJson("format_number.json", j));
}

TEST_F(ParameterFileTest, WrongVersionIsRejected) {
  for (const nlohmann::json& version :
       {nlohmann::json(2), nlohmann::json(0), nlohmann::json("1"),
        nlohmann::json(1.5), nlohmann::json(nullptr)}) {
    SCOPED_TRACE(version.dump());
    nlohmann::json j = Json();
    j["version"] = version;
    EXPECT_THAT(Rejected(WriteJson("version.json", j)), HasSubstr("version"));
  }
  nlohmann::json j = Json();
  j.erase("version");
  EXPECT_THAT(Rejected(WriteJson("noversion.json", j)), HasSubstr("version"));
}

TEST_F(ParameterFileTest, HugeVersionIsNotTruncatedToOne) {
  nlohmann::json j = Json();
  j["version"] = int64_t{4294967297};
  Rejected(WriteJson("version_huge.json", j));
}

TEST_F(ParameterFileTest, MissingFieldsAreRejected) {
  {
    nlohmann::json j = Json();
    j.erase("model");
    EXPECT_THAT(Rejected(WriteJson("nomodel.json", j)), HasSubstr("model"));
  }
  {
    nlohmann::json j = Json();
    j["model"].erase("name");
    EXPECT_THAT(Rejected(WriteJson("nomodelname.json", j)),
                HasSubstr("/model/name"));
  }
  {
    nlohmann::json j = Json();
    j.erase("parameters");
    EXPECT_THAT(Rejected(WriteJson("noparams.json", j)),
                HasSubstr("/parameters"));
  }
  {
    nlohmann::json j = Json();
    j["parameters"][0].erase("default");
    EXPECT_THAT(Rejected(WriteJson("nodefault.json", j)),
                HasSubstr("/parameters"));
  }
  {
    nlohmann::json j = Json();
    j.erase("devices");
    EXPECT_THAT(Rejected(WriteJson("nodevices.json", j)),
                HasSubstr("/devices"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][1].erase("id");
    EXPECT_THAT(Rejected(WriteJson("noid.json", j)), HasSubstr("/devices/1"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][2]["parameters"].erase("rx_gain");
    EXPECT_THAT(Rejected(WriteJson("noparam.json", j)),
                HasSubstr("/devices/2/parameters/rx_gain"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][0]["parameters"]["tx_gain"]["status"] = "guessed";
    EXPECT_THAT(Rejected(WriteJson("badstatus.json", j)),
                HasSubstr("/devices/0/parameters/tx_gain/status"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][0]["parameters"]["tx_gain"].erase("status");
    EXPECT_THAT(Rejected(WriteJson("nostatus.json", j)),
                HasSubstr("/devices/0/parameters/tx_gain"));
  }
  {
    // An estimated parameter needs a value; only unidentified ones may be
    // null.
    nlohmann::json j = Json();
    j["devices"][0]["parameters"]["rx_bias"]["value"] = nullptr;
    EXPECT_THAT(Rejected(WriteJson("nullvalue.json", j)),
                HasSubstr("/devices/0/parameters/rx_bias/value"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][1]["parameters"]["rx_gain"]["value"] = "1.0";
    EXPECT_THAT(Rejected(WriteJson("stringvalue.json", j)),
                HasSubstr("/devices/1/parameters/rx_gain/value"));
  }
}

TEST_F(ParameterFileTest, MistypedParameterEntryIsRejectedNotThrown) {
  {
    nlohmann::json j = Json();
    j["devices"][0]["parameters"]["tx_gain"] = 0.5;
    EXPECT_THAT(Rejected(WriteJson("scalar.json", j)),
                HasSubstr("/devices/0/parameters/tx_gain"));
  }
  {
    nlohmann::json j = Json();
    j["devices"][0]["parameters"]["tx_gain"]["status"] = 3;
    EXPECT_THAT(Rejected(WriteJson("numberstatus.json", j)),
                HasSubstr("/devices/0/parameters/tx_gain"));
  }
}

TEST_F(ParameterFileTest, ParametersToCsvIsLongForm) {
  const std::string csv = ParametersToCsv(model_, obs_, result_);
  EXPECT_THAT(csv,
              ::testing::StartsWith("device,parameter,value,unit,status\n"));
  EXPECT_THAT(csv, HasSubstr("\nalpha,tx_bias,0.30000000000000004,cm,gauge\n"));
  EXPECT_THAT(csv, HasSubstr("\nlonely,rx_gain,,1,unidentified\n"));
  // One line per device and parameter, plus the header.
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 4 * 4);
}

}  // namespace
}  // namespace macrocal
