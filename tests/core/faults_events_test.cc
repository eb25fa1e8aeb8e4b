// Event-level exclusion in fault detection (faults.h, event_tests.h) with
// the shift test model (a clock-like offset per device): an event whose
// stimulus is wrong, seen by 5 devices, goes whole and flags no device; a
// single faulty reading in a 5-reading event still goes alone.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "macrocal/faults.h"
#include "testing/test_event_models.h"

namespace macrocal {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

const Registry& Plugins() {
  static const Registry r = [] {
    Registry registry;
    ModelPlugin shift;
    shift.name = "test-shift";
    shift.kind = ObservationKind::kEvents;
    shift.methods = {Method::kJoint};
    shift.split = SplitRule::kEvent;
    shift.create_event_model =
        [](const nlohmann::json&) -> Result<std::unique_ptr<EventModel>> {
      return std::unique_ptr<EventModel>(new testing::ShiftModel);
    };
    EXPECT_TRUE(registry.Add(std::move(shift)).ok());
    return registry;
  }();
  return r;
}

constexpr double kSigma = 0.01;
constexpr int kDevices = 8;
constexpr int kEvents = 80;
constexpr int kPerEvent = 5;

// Readings = stimulus − shift[d] + noise (σ = 0.01, weights 1/σ²); event e
// is seen by devices e, e+1, ..., e+4 (mod 8). `error(e, k)` is added to
// the k-th reading of event e. Returns the CSV; `line_of(e, k)` its line.
std::string Events(uint64_t seed, double (*error)(int, int)) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  std::string csv = "event,device,value,weight\n";
  for (int e = 0; e < kEvents; ++e) {
    const double stimulus = 100 + 3.7 * e;
    for (int k = 0; k < kPerEvent; ++k) {
      const int d = (e + k) % kDevices;
      const double value = stimulus - 0.1 * d + noise(rng) + error(e, k);
      csv += "e" + std::to_string(e) + ",d" + std::to_string(d) + "," +
             std::to_string(value) + "," +
             std::to_string(1 / (kSigma * kSigma)) + "\n";
    }
  }
  return csv;
}

int64_t LineOf(int e, int k) { return 2 + e * kPerEvent + k; }

class FaultEvents : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_fault_events_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  Result<FaultReport> Detect(const std::string& csv) {
    const std::string path = (dir_ / "events.csv").string();
    std::ofstream(path) << csv;
    FitRequest r;
    r.model = "test-shift";
    r.input = path;
    r.calibration.weights_are_inverse_variances = true;
    return DetectFaults(Plugins(), r, {});
  }
  std::filesystem::path dir_;
};

TEST_F(FaultEvents, AWrongStimulusSeenByFiveDevicesGoesWholeAndFlagsNoDevice) {
  // Event 17's stimulus is wrong, and wrong differently for each device
  // (as an aircraft's reported position makes each receiver's subtracted
  // delay wrong by its own amount): −9 … +8 σ.
  const std::string csv = Events(7, [](int e, int k) {
    static const double kError[kPerEvent] = {8, -6, 3, -9, 5};
    return e == 17 ? kError[k] * kSigma : 0.0;
  });
  Result<FaultReport> r = Detect(csv);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string text = FaultReportText(*r);
  EXPECT_FALSE(r->initial.passed);
  EXPECT_TRUE(r->final_test.passed) << text;
  ASSERT_EQ(r->flagged_events.size(), 1u) << text;
  const EventTest& t = r->flagged_events[0];
  EXPECT_EQ(t.event, "e17");
  EXPECT_THAT(t.lines, ElementsAre(LineOf(17, 0), LineOf(17, 1), LineOf(17, 2),
                                   LineOf(17, 3), LineOf(17, 4)));
  EXPECT_EQ(t.devices.size(), 5u);
  // Five readings less the event's stimulus and a little device leverage.
  EXPECT_GT(t.dof, 3.5);
  EXPECT_LT(t.dof, 4);
  EXPECT_LT(t.p_value, 1e-10);
  EXPECT_LT(t.remainder_p_value, 1e-6);
  // One round excluded it, as an event.
  ASSERT_EQ(r->rounds.size(), 2u) << text;
  EXPECT_EQ(r->rounds[0].event, "e17");
  EXPECT_EQ(r->rounds[0].lines, t.lines);
  EXPECT_DOUBLE_EQ(r->rounds[0].dof, t.dof);
  EXPECT_THAT(r->flagged_devices, IsEmpty()) << text;
  EXPECT_EQ(r->flagged_observations.size(), 5u);
  const std::string json = FaultReportJson(*r);
  EXPECT_THAT(json, HasSubstr("\"flagged_events\""));
  EXPECT_THAT(json, HasSubstr("\"remainder_p_value\""));
  EXPECT_THAT(text, HasSubstr("flagged events (excluded whole): 1"));
}

TEST_F(FaultEvents, ASingleFaultyReadingInAFiveReadingEventGoesAlone) {
  // Event 40's third reading is 10 σ off, the rest are clean: the event
  // test rejects, but not once that reading is out.
  const std::string csv = Events(
      8, [](int e, int k) { return e == 40 && k == 2 ? 10 * kSigma : 0.0; });
  Result<FaultReport> r = Detect(csv);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string text = FaultReportText(*r);
  EXPECT_FALSE(r->initial.passed);
  EXPECT_TRUE(r->final_test.passed) << text;
  EXPECT_THAT(r->flagged_events, IsEmpty()) << text;
  ASSERT_EQ(r->flagged_observations.size(), 1u) << text;
  EXPECT_EQ(r->flagged_observations[0].line, LineOf(40, 2));
  EXPECT_EQ(r->rounds[0].event, "");
  EXPECT_EQ(r->rounds[0].dof, 0);
  EXPECT_THAT(r->flagged_devices, IsEmpty()) << text;
}

TEST_F(FaultEvents, WrongStimuliAndAFaultyReadingTogether) {
  // Two wrong events and a faulty reading in a third: each goes as what it
  // is.
  const std::string csv = Events(9, [](int e, int k) {
    static const double kError[kPerEvent] = {-7, 9, -4, 6, 2};
    if (e == 5 || e == 61) return kError[(k + e) % kPerEvent] * kSigma;
    return e == 33 && k == 4 ? -12 * kSigma : 0.0;
  });
  Result<FaultReport> r = Detect(csv);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string text = FaultReportText(*r);
  EXPECT_TRUE(r->final_test.passed) << text;
  std::vector<std::string> events;
  for (const EventTest& t : r->flagged_events) events.push_back(t.event);
  EXPECT_THAT(events, ::testing::UnorderedElementsAre("e5", "e61")) << text;
  EXPECT_EQ(r->flagged_observations.size(), 11u) << text;
  bool reading = false;
  for (const ReadingTest& t : r->flagged_observations) {
    reading = reading || t.line == LineOf(33, 4);
  }
  EXPECT_TRUE(reading) << text;
  EXPECT_THAT(r->flagged_devices, IsEmpty()) << text;
}

}  // namespace
}  // namespace macrocal
