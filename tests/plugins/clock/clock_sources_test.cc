// The sources table of `fit --model clock` (ClockModel::SourcesTable, in
// the manner of `chronyc sources`), on the simulated clock network: one
// line per clock with its offset ± σ, skew ± σ (ppm), readings and the
// residual of its last reading, each checked against the fit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "clock/clock_model.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/simulate_request.h"

namespace macrocal::clock {
namespace {

// "+1234ns", "-12us", ... in ns.
double Nanoseconds(const std::string& text) {
  size_t used = 0;
  const double v = std::stod(text, &used);
  const std::string unit = text.substr(used);
  if (unit == "ns") return v;
  if (unit == "us") return v * 1e3;
  if (unit == "ms") return v * 1e6;
  EXPECT_EQ(unit, "s") << text;
  return v * 1e9;
}

// The resolution of a chronyc time: 1 of its unit.
double Resolution(const std::string& text) {
  if (text.find("ns") != std::string::npos) return 1;
  if (text.find("us") != std::string::npos) return 1e3;
  if (text.find("ms") != std::string::npos) return 1e6;
  return 1e9;
}

TEST(ClockSources, TheTableAgreesWithTheFit) {
  Result<Simulated> sim = Simulate(
      BuiltinRegistry(), "clock",
      {{"seed", 7}, {"clocks", 10}, {"broadcasters", 2}, {"events", 30}});
  ASSERT_TRUE(sim.ok()) << sim.status().message();
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("macrocal_clock_sources_" + std::to_string(::getpid()) + ".csv"))
          .string();
  std::ofstream(path) << sim->csv;
  FitRequest request;
  request.model = "clock";
  request.input = path;
  Result<FitOutcome> fit = Fit(BuiltinRegistry(), request);
  std::filesystem::remove(path);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const std::string text = FitReportText(*fit);
  const size_t at = text.find("sources (as chronyc sources");
  ASSERT_NE(at, std::string::npos) << text;
  std::istringstream lines(text.substr(at));
  std::string line;
  std::getline(lines, line);  // title
  std::getline(lines, line);
  for (const char* column : {"Clock", "Offset", "Skew ppm", "Readings", "Last"})
    EXPECT_NE(line.find(column), std::string::npos) << line;
  std::getline(lines, line);
  EXPECT_EQ(line.find_first_not_of('='), std::string::npos) << line;

  const DeviceRegistry& clocks = fit->data.devices();
  const EventObservations& obs = fit->data.events;
  const CalibrationResult& r = fit->result;
  ASSERT_TRUE(r.uncertainty.available);
  ASSERT_EQ(clocks.size(), 10);
  for (int32_t d = 0; d < clocks.size(); ++d) {
    ASSERT_TRUE(std::getline(lines, line));
    std::istringstream fields(line);
    std::string name, offset, offset_sigma, skew, skew_sigma, last;
    int64_t readings = 0;
    fields >> name >> offset >> offset_sigma >> skew >> skew_sigma >>
        readings >> last;
    EXPECT_EQ(name, clocks.name(d));
    // Offset and its σ in chronyc's units, to their last digit.
    const double value = r.values.value(d, ClockModel::kOffset);
    EXPECT_NEAR(Nanoseconds(offset), value, 0.5 * Resolution(offset)) << line;
    ASSERT_EQ(offset_sigma.rfind("±", 0), 0u) << line;
    EXPECT_NEAR(Nanoseconds(offset_sigma.substr(2)),
                r.uncertainty.Sigma(d, ClockModel::kOffset),
                0.5 * Resolution(offset_sigma))
        << line;
    EXPECT_NEAR(std::stod(skew), r.values.value(d, ClockModel::kSkew), 0.5e-4);
    ASSERT_EQ(skew_sigma.rfind("±", 0), 0u) << line;
    const double sigma = r.uncertainty.Sigma(d, ClockModel::kSkew);
    EXPECT_NEAR(std::stod(skew_sigma.substr(2)), sigma, 0.05 * sigma);
    // Readings fitted, and the residual of the clock's last one.
    int64_t count = 0, last_row = -1;
    double last_residual = NAN;
    for (int64_t i = 0; i < obs.size(); ++i) {
      if (obs.device[i] != d || !std::isfinite(fit->residual[i])) continue;
      ++count;
      if (obs.input_row[i] > last_row) {
        last_row = obs.input_row[i];
        last_residual = fit->residual[i];
      }
    }
    EXPECT_GT(count, 0);
    EXPECT_EQ(readings, count) << line;
    EXPECT_NEAR(Nanoseconds(last), last_residual, 0.5 * Resolution(last))
        << line;
  }
}

}  // namespace
}  // namespace macrocal::clock
