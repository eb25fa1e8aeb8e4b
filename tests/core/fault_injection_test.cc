// Fault injection (fault_injection.h) on a simulator of the test's own: each
// kind changes only the chosen devices' readings in the chosen role, by the
// stated size in noise σ, marks them in the column `fault`, and lists them
// in the truth; bad requests are errors; the same options give the same
// bytes.
#include "macrocal/fault_injection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include "macrocal/csv_table.h"
#include "macrocal/simulate_request.h"

namespace macrocal {
namespace {

// Four devices a0..a3 each reading 40 instants (time 0..39 s) of a value
// 10 + time / 10 in role "sensor", as source of pairs with a "target"
// column, noise σ 0.5 (the data themselves are exact).
Registry TestRegistry(bool with_time, double sd = 0.5) {
  Registry r;
  SimulatorPlugin s;
  s.layout = "test";
  s.model = "none";
  s.summary = "test layout";
  s.options = {{"seed", OptionSpec::Type::kInteger, 1, "seed", {}, false}};
  s.run = [with_time, sd](const nlohmann::json&) -> Result<Simulated> {
    Simulated out;
    out.csv =
        with_time ? "sensor,target,value,time\n" : "sensor,target,value\n";
    for (int t = 0; t < 40; ++t) {
      for (int d = 0; d < 4; ++d) {
        out.csv += "a" + std::to_string(d) + ",b" +
                   std::to_string((d + 1) % 4) + "," +
                   std::to_string(10 + t / 10.0);
        if (with_time) out.csv += "," + std::to_string(t);
        out.csv += "\n";
        out.targets.noise_sd.push_back(sd);
      }
    }
    out.rows = 160;
    out.devices = 4;
    out.targets.value_column = "value";
    out.targets.roles = {{"sensor", "sensor"}, {"target", "target"}};
    if (with_time) out.targets.order_column = "time";
    return out;
  };
  EXPECT_TRUE(r.Add(std::move(s)).ok());
  return r;
}

struct Changed {
  std::map<std::string, std::vector<double>> delta;  // by sensor
  std::vector<int> fault;
};

// The change of each reading against the clean simulation, by device.
Changed Compare(const Simulated& clean, const Simulated& faulty) {
  Result<CsvTable> a = CsvTable::Parse(clean.csv, "clean");
  Result<CsvTable> b = CsvTable::Parse(faulty.csv, "faulty");
  EXPECT_TRUE(a.ok() && b.ok());
  Changed c;
  const int fault_col = b->ColumnIndex("fault");
  EXPECT_GE(fault_col, 0);
  for (int64_t i = 0; i < a->num_rows(); ++i) {
    const double va = std::stod(std::string(a->Field(i, 2)));
    const double vb = std::stod(std::string(b->Field(i, 2)));
    c.delta[std::string(a->Field(i, 0))].push_back(vb - va);
    c.fault.push_back(std::stoi(std::string(b->Field(i, fault_col))));
  }
  return c;
}

Simulated SimulateWith(const Registry& r, const nlohmann::json& faults) {
  Result<Simulated> s = Simulate(r, "test", nlohmann::json::object(), faults);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : Simulated{};
}

TEST(FaultInjection, NoneLeavesTheSimulationAsItIs) {
  const Registry r = TestRegistry(true);
  const Simulated clean = SimulateWith(r, {});
  EXPECT_EQ(SimulateWith(r, {{"fault", "none"}}).csv, clean.csv);
  EXPECT_FALSE(clean.truth.contains("injected_faults"));
}

TEST(FaultInjection, BiasMovesOneDeviceBySizeSigma) {
  const Registry r = TestRegistry(true);
  const Simulated clean = SimulateWith(r, {});
  const Simulated f = SimulateWith(r, {{"fault", "bias"}, {"fault_size", 4.0}});
  const Changed c = Compare(clean, f);
  const auto& devices = f.truth["injected_faults"]["devices"];
  ASSERT_EQ(devices.size(), 1u);
  const std::string bad = devices[0];
  for (const auto& [device, deltas] : c.delta) {
    for (double d : deltas) {
      EXPECT_NEAR(d, device == bad ? 2.0 : 0.0, 1e-9) << device;
    }
  }
  int marked = 0;
  for (int x : c.fault) marked += x;
  EXPECT_EQ(marked, 40);
  EXPECT_EQ(f.truth["injected_faults"]["lines"].size(), 40u);
  EXPECT_EQ(f.truth["injected_faults"]["role"], "sensor");
  EXPECT_EQ(f.truth["injected_faults"]["kind"], "bias");
}

TEST(FaultInjection, CountAndRoleChooseTheDevices) {
  const Registry r = TestRegistry(true);
  const Simulated f = SimulateWith(
      r, {{"fault", "bias"}, {"fault_count", 3}, {"fault_role", "target"}});
  std::set<std::string> devices;
  for (const auto& d : f.truth["injected_faults"]["devices"]) devices.insert(d);
  EXPECT_EQ(devices.size(), 3u);
  for (const std::string& d : devices) EXPECT_EQ(d[0], 'b');
}

TEST(FaultInjection, NoiseScalesTheDevicesNoise) {
  const Registry r = TestRegistry(true);
  const Changed c =
      Compare(SimulateWith(r, {}),
              SimulateWith(r, {{"fault", "noise"}, {"fault_size", 3.0}}));
  // The added noise has sd 0.5·√(3² − 1) ≈ 1.41 on the faulty device.
  int noisy = 0;
  for (const auto& [device, deltas] : c.delta) {
    double ss = 0;
    for (double d : deltas) ss += d * d;
    const double rms = std::sqrt(ss / static_cast<double>(deltas.size()));
    if (rms > 0) {
      ++noisy;
      EXPECT_GT(rms, 1.0);
      EXPECT_LT(rms, 2.0);
    }
  }
  EXPECT_EQ(noisy, 1);
}

TEST(FaultInjection, StuckRepeatsTheFirstReading) {
  const Registry r = TestRegistry(true);
  const Simulated f = SimulateWith(r, {{"fault", "stuck"}});
  Result<CsvTable> t = CsvTable::Parse(f.csv, "f");
  ASSERT_TRUE(t.ok());
  const std::string bad = f.truth["injected_faults"]["devices"][0];
  std::set<std::string> values;
  for (int64_t i = 0; i < t->num_rows(); ++i) {
    if (t->Field(i, 0) == bad) values.insert(std::string(t->Field(i, 2)));
  }
  EXPECT_EQ(values.size(), 1u);
}

TEST(FaultInjection, StepAndDriftStartInTheMiddleHalf) {
  const Registry r = TestRegistry(true);
  const Simulated clean = SimulateWith(r, {});
  for (const char* kind : {"step", "drift"}) {
    const Changed c = Compare(clean, SimulateWith(r, {{"fault", kind}}));
    for (const auto& [device, d] : c.delta) {
      if (d.back() == 0) continue;
      EXPECT_NEAR(d.back(), 2.5, 1e-9) << kind;  // 5 σ at the end
      EXPECT_EQ(d.front(), 0.0) << kind;
      // The change starts between the 25th and 75th percentile of time.
      size_t start = 0;
      while (start < d.size() && d[start] == 0) ++start;
      EXPECT_GE(start, 9u) << kind;
      EXPECT_LE(start, 31u) << kind;
      if (std::string(kind) == "step") {
        for (size_t k = start; k < d.size(); ++k) EXPECT_NEAR(d[k], 2.5, 1e-9);
      } else {
        for (size_t k = start + 1; k < d.size(); ++k) EXPECT_GT(d[k], d[k - 1]);
      }
    }
  }
}

TEST(FaultInjection, NlosDelaysAFractionByBetweenSizeAndTwiceSize) {
  const Registry r = TestRegistry(true);
  const Changed c =
      Compare(SimulateWith(r, {}),
              SimulateWith(r, {{"fault", "nlos"}, {"fault_fraction", 0.5}}));
  int delayed = 0;
  for (const auto& [device, d] : c.delta) {
    for (double x : d) {
      if (x == 0) continue;
      ++delayed;
      EXPECT_GE(x, 2.5 - 1e-9);
      EXPECT_LE(x, 5.0 + 1e-9);
    }
  }
  EXPECT_GT(delayed, 10);
  EXPECT_LT(delayed, 30);
}

TEST(FaultInjection, GainScalesAboutTheMedian) {
  const Registry r = TestRegistry(true);
  const Changed c =
      Compare(SimulateWith(r, {}), SimulateWith(r, {{"fault", "gain"}}));
  for (const auto& [device, d] : c.delta) {
    if (d.back() == 0) continue;
    EXPECT_LT(d.front(), 0);  // below the median: lower
    EXPECT_GT(d.back(), 0);   // above: higher
    double ss = 0;
    for (double x : d) ss += x * x;
    // The change at one sd of the readings is 5 σ = 2.5.
    EXPECT_NEAR(std::sqrt(ss / static_cast<double>(d.size())), 2.5, 0.1);
  }
}

TEST(FaultInjection, SameOptionsSameBytes) {
  const Registry r = TestRegistry(true);
  const nlohmann::json f = {{"fault", "nlos"}, {"fault_count", 2}};
  EXPECT_EQ(SimulateWith(r, f).csv, SimulateWith(r, f).csv);
  EXPECT_NE(SimulateWith(r, f).csv,
            SimulateWith(
                r, {{"fault", "nlos"}, {"fault_count", 2}, {"fault_seed", 7}})
                .csv);
}

TEST(FaultInjection, BadRequestsAreErrors) {
  const Registry timed = TestRegistry(true);
  const Registry untimed = TestRegistry(false);
  const Registry silent = TestRegistry(true, 0.0);
  struct Case {
    const Registry* r;
    nlohmann::json faults;
    const char* says;
  } cases[] = {
      {&untimed, {{"fault", "step"}}, "ordered in time"},
      {&timed, {{"fault", "bias"}, {"fault_role", "clock"}}, "sensor, target"},
      {&timed, {{"fault", "bias"}, {"fault_count", 5}}, "more than the 4"},
      {&timed, {{"fault", "bias"}, {"fault_count", 0}}, "at least 1"},
      {&timed, {{"fault", "noise"}, {"fault_size", 0.5}}, "at least 1"},
      {&timed, {{"fault", "nlos"}, {"fault_fraction", 0.0}}, "(0, 1]"},
      {&timed, {{"fault", "bias"}, {"fault_size", -1.0}}, "positive"},
      {&timed, {{"fault", "sideways"}}, "sideways"},
      {&silent, {{"fault", "bias"}}, "without noise"},
      {&timed, {{"fault_size", 3.0}}, "without a fault kind"},
      {&timed, {{"fault", "none"}, {"fault_count", 2}}, "fault_count"},
  };
  for (const Case& c : cases) {
    Result<Simulated> s =
        Simulate(*c.r, "test", nlohmann::json::object(), c.faults);
    ASSERT_FALSE(s.ok()) << c.faults.dump();
    EXPECT_NE(s.status().message().find(c.says), std::string::npos)
        << s.status().message();
  }
  // A stuck device needs no noise.
  EXPECT_TRUE(
      Simulate(silent, "test", nlohmann::json::object(), {{"fault", "stuck"}})
          .ok());
}

}  // namespace
}  // namespace macrocal
