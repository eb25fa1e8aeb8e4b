// Property test: what a TOF fit reports does not depend on how the same
// network is written down. A random valid network, with its readings and
// truths rescaled (biases scale with them, gains do not), its weights
// rescaled (nothing changes), its rows shuffled, its device ids renamed, or
// its lines ended with CRLF, gives the same parameters, standard errors,
// statuses and messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/csv_table.h"
#include "macrocal/fit_report.h"
#include "macrocal/pair_observation_io.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

struct Row {
  std::string transmitter, receiver;
  double measured, truth, weight;
};

std::string Number(double v) {
  char buffer[32];
  auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, end);
}

std::string ToCsv(const std::vector<Row>& rows, const char* eol) {
  std::string csv =
      std::string("transmitter,receiver,measured,truth,weight") + eol;
  for (const Row& r : rows) {
    csv += r.transmitter + "," + r.receiver + "," + Number(r.measured) + "," +
           Number(r.truth) + "," + Number(r.weight) + eol;
  }
  return csv;
}

struct Fitted {
  PairObservations observations;
  CalibrationResult result;
};

Fitted Fit(const std::string& csv, Method method, GaugePolicy gauge) {
  Result<CsvTable> table = CsvTable::Parse(csv, "net.csv");
  EXPECT_TRUE(table.ok()) << table.status().message();
  const TofModel model(TofOptions{});
  Result<PairObservations> obs =
      ReadPairObservations(*table, model.columns(), {true, false});
  EXPECT_TRUE(obs.ok()) << obs.status().message();
  CalibrationOptions options;
  options.method = method;
  options.gauge = gauge;
  Result<CalibrationResult> r = Calibrate(model, *obs, options);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return {std::move(obs).value(), std::move(r).value()};
}

// A random network in which some devices only transmit and one receiver
// hears a single distance, so holds, unidentified parameters and notes are
// part of what must not change.
std::vector<Row> RandomNetwork(uint64_t seed) {
  SimulationOptions o;
  o.layout = Layout::kRandom;
  o.devices = 30;
  o.seed = seed;
  o.mean_neighbours = 12;
  Result<Simulation> sim = SimulateTof(o);
  EXPECT_TRUE(sim.ok());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> weight(0.5, 2.0);
  std::vector<Row> rows;
  for (const SimulatedRow& r : sim->rows) {
    // Device 0 never receives: its receiver parameters are unidentified.
    if (r.receiver == 0) continue;
    rows.push_back({sim->devices[r.transmitter].id, sim->devices[r.receiver].id,
                    r.measured, r.truth, weight(rng)});
  }
  rows.push_back({sim->devices[1].id, "lonely", 123.4, 100.0, 1.0});
  return rows;
}

// Compares two fits of the same network; device ids of `b` are mapped back
// by `rename` (identity when empty); biases of `b` are `scale` times those
// of `a`.
void ExpectSameFit(const Fitted& a, const Fitted& b, double scale,
                   const std::map<std::string, std::string>& rename = {}) {
  const auto& ra = a.result;
  const auto& rb = b.result;
  ASSERT_EQ(a.observations.devices.size(), b.observations.devices.size());
  const bool bias[] = {true, true, false, false};
  for (int32_t d = 0; d < a.observations.devices.size(); ++d) {
    std::string id = a.observations.devices.name(d);
    if (!rename.empty()) id = rename.at(id);
    const int32_t e = b.observations.devices.Find(id);
    ASSERT_GE(e, 0) << id;
    for (int s = 0; s < 4; ++s) {
      SCOPED_TRACE("device " + id + " slot " + std::to_string(s));
      EXPECT_EQ(ra.values.status(d, s), rb.values.status(e, s));
      if (!ra.values.usable(d, s)) continue;
      const double f = bias[s] ? scale : 1.0;
      const double va = ra.values.value(d, s) * f, vb = rb.values.value(e, s);
      // Rounding of the rewritten numbers, amplified by the conditioning of
      // the problem: far below the statistical uncertainty.
      const double sigma = ra.uncertainty.available
                               ? ra.uncertainty.Sigma(d, s) * f
                               : std::abs(va);
      EXPECT_NEAR(vb, va,
                  1e-6 * (std::isnan(sigma) ? 0.0 : sigma) +
                      1e-9 * std::abs(va) + 1e-12 * f);
      if (ra.uncertainty.available) {
        ASSERT_TRUE(rb.uncertainty.available);
        const double sa = ra.uncertainty.Sigma(d, s) * f;
        const double sb = rb.uncertainty.Sigma(e, s);
        if (std::isnan(sa)) {
          EXPECT_TRUE(std::isnan(sb));
        } else {
          EXPECT_NEAR(sb, sa, 1e-6 * sa + 1e-12 * f);
        }
      }
    }
  }
  EXPECT_EQ(ra.notes.size(), rb.notes.size());
  EXPECT_EQ(ra.statistics.degrees_of_freedom, rb.statistics.degrees_of_freedom);
  EXPECT_NEAR(rb.statistics.rms_residual, ra.statistics.rms_residual * scale,
              1e-9 * ra.statistics.rms_residual * scale);
  if (rename.empty()) {
    EXPECT_EQ(GaugeReportLines(ra).size(), GaugeReportLines(rb).size());
  }
}

class TofInvarianceTest
    : public ::testing::TestWithParam<std::tuple<Method, GaugePolicy>> {};

TEST_P(TofInvarianceTest, WritingTheNetworkDifferentlyChangesNothing) {
  const auto [method, gauge] = GetParam();
  for (uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const std::vector<Row> rows = RandomNetwork(seed);
    const Fitted base = Fit(ToCsv(rows, "\n"), method, gauge);

    {
      SCOPED_TRACE("CRLF");
      const Fitted crlf = Fit(ToCsv(rows, "\r\n"), method, gauge);
      ExpectSameFit(base, crlf, 1.0);
    }
    for (double scale : {0x1p-500, 1e-150, 1e-3, 7.0, 1e140}) {
      SCOPED_TRACE("readings and truth times " + Number(scale));
      std::vector<Row> scaled = rows;
      for (Row& r : scaled) {
        r.measured *= scale;
        r.truth *= scale;
      }
      ExpectSameFit(base, Fit(ToCsv(scaled, "\n"), method, gauge), scale);
    }
    for (double scale : {1e-300, 1e-20, 1e280}) {
      SCOPED_TRACE("weights times " + Number(scale));
      std::vector<Row> scaled = rows;
      for (Row& r : scaled) r.weight *= scale;
      ExpectSameFit(base, Fit(ToCsv(scaled, "\n"), method, gauge), 1.0);
    }
    {
      SCOPED_TRACE("rows shuffled");
      std::vector<Row> shuffled = rows;
      std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937_64(seed));
      ExpectSameFit(base, Fit(ToCsv(shuffled, "\n"), method, gauge), 1.0);
    }
    if (gauge == GaugePolicy::kSumToZero) {
      // The reference gauge's default reference is the most observed
      // device, which renaming can change among equals.
      SCOPED_TRACE("device ids renamed");
      std::map<std::string, std::string> rename;
      std::vector<std::string> ids;
      for (const Row& r : rows) {
        for (const std::string& id : {r.transmitter, r.receiver}) {
          if (!rename.count(id)) {
            rename[id] = "";
            ids.push_back(id);
          }
        }
      }
      std::vector<std::string> shuffled = ids;
      std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937_64(seed));
      for (size_t i = 0; i < ids.size(); ++i) {
        rename[ids[i]] = "dev-" + shuffled[i];
      }
      std::vector<Row> renamed = rows;
      for (Row& r : renamed) {
        r.transmitter = rename[r.transmitter];
        r.receiver = rename[r.receiver];
      }
      ExpectSameFit(base, Fit(ToCsv(renamed, "\n"), method, gauge), 1.0,
                    rename);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    MethodsAndGauges, TofInvarianceTest,
    ::testing::Values(std::tuple{Method::kJoint, GaugePolicy::kSumToZero},
                      std::tuple{Method::kJoint, GaugePolicy::kReference},
                      std::tuple{Method::kUniform, GaugePolicy::kSumToZero},
                      std::tuple{Method::kMean, GaugePolicy::kSumToZero}),
    [](const auto& param_info) {
      return std::string(ToString(std::get<0>(param_info.param))) + "_" +
             (std::get<1>(param_info.param) == GaugePolicy::kReference
                  ? "reference"
                  : "sum_to_zero");
    });

}  // namespace
}  // namespace macrocal::ranging
