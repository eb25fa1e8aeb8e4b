// Event fits (core/src/events): the reduction to pairs of readings solves
// the event-level least squares exactly — parameters, χ², degrees of
// freedom, per-reading residuals and standard errors against a dense solve
// with every event's stimulus as an unknown.
#include "macrocal/event_fit.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "testing/test_event_models.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

struct Simulated {
  EventObservations obs;
  std::vector<double> offset, gain;  // true parameters (calibrated = a + b·y)
};

// `sensors` sensors see `events` stimuli; each event is seen by a random
// subset of at least two of them, plus one event seen by sensor 0 only.
Simulated SimulateSensors(int sensors, int events, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Simulated s;
  for (int d = 0; d < sensors; ++d) {
    s.obs.devices.Intern("s" + std::to_string(d));
    s.offset.push_back(d == 0 ? 0.0 : 2.0 * uniform(rng) - 1.0);
    s.gain.push_back(d == 0 ? 1.0 : 0.8 + 0.4 * uniform(rng));
  }
  const auto add = [&](int e, int d, double stimulus) {
    const double y = (stimulus - s.offset[d]) / s.gain[d] + noise(rng);
    s.obs.event.push_back(e);
    s.obs.device.push_back(d);
    s.obs.value.push_back(ExactNumber::FromDouble(y));
    s.obs.weight.push_back(0.5 + uniform(rng));
    s.obs.input_row.push_back(static_cast<int64_t>(s.obs.event.size()) - 1);
  };
  for (int e = 0; e < events; ++e) {
    s.obs.event_ids.push_back("e" + std::to_string(e));
    const double stimulus = 20 + 10 * std::sin(0.3 * e) + uniform(rng);
    int seen = 0;
    for (int d = 0; d < sensors; ++d) {
      if (uniform(rng) < 0.6 || (d >= sensors - 2 && seen < 2)) {
        add(e, d, stimulus);
        ++seen;
      }
    }
  }
  s.obs.event_ids.push_back("lonely");
  add(events, 0, 25.0);
  return s;
}

// The dense event-level fit: unknowns θ of sensors 1.. (sensor 0 pinned at
// offset 0, gain 1) and one stimulus per event with ≥ 2 readings.
struct DenseFit {
  Eigen::VectorXd theta;  // (offset, gain) of sensors 1..n-1
  Eigen::MatrixXd covariance;
  std::vector<double> residual;  // per reading, NaN if unused
  double chi2 = 0;
  int64_t dof = 0;
};

DenseFit SolveDense(const EventObservations& obs, int sensors) {
  const auto by = obs.ByEvent();
  std::vector<int> stimulus(by.size(), -1);
  int m = 0;
  for (size_t e = 0; e < by.size(); ++e) {
    if (by[e].size() >= 2) stimulus[e] = m++;
  }
  const int p = 2 * (sensors - 1);
  std::vector<int64_t> used;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (stimulus[obs.event[i]] >= 0) used.push_back(i);
  }
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(used.size(), p + m);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(used.size());
  Eigen::VectorXd w(used.size());
  for (size_t r = 0; r < used.size(); ++r) {
    const int64_t i = used[r];
    const int d = obs.device[i];
    const double y = obs.value[i].ToDouble();
    if (d == 0) {
      b(r) = -y;
    } else {
      a(r, 2 * (d - 1)) = 1;
      a(r, 2 * (d - 1) + 1) = y;
    }
    a(r, p + stimulus[obs.event[i]]) = -1;
    w(r) = obs.weight_of(i);
  }
  const Eigen::MatrixXd normal = a.transpose() * w.asDiagonal() * a;
  const Eigen::VectorXd x =
      normal.ldlt().solve(a.transpose() * w.asDiagonal() * b);
  DenseFit fit;
  fit.theta = x.head(p);
  const Eigen::VectorXd r = a * x - b;
  fit.residual.assign(obs.size(), std::nan(""));
  for (size_t k = 0; k < used.size(); ++k) {
    fit.residual[used[k]] = r(k);
    fit.chi2 += w(k) * r(k) * r(k);
  }
  fit.dof = static_cast<int64_t>(used.size()) - m - p;
  fit.covariance = (fit.chi2 / static_cast<double>(fit.dof)) *
                   normal.inverse().topLeftCorner(p, p);
  return fit;
}

TEST(EventFitTest, ReductionEqualsTheDenseEventLevelLeastSquares) {
  const int sensors = 6;
  const Simulated sim = SimulateSensors(sensors, 40, 7);
  const testing::LinearSensorModel model;
  CalibrationOptions options;
  options.gauge = GaugePolicy::kReference;
  options.reference = "s0";
  Result<EventFitResult> fit = CalibrateEvents(model, sim.obs, options);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const DenseFit dense = SolveDense(sim.obs, sensors);
  const CalibrationResult& r = fit->calibration;
  EXPECT_EQ(r.values.value(0, 0), 0.0);
  EXPECT_EQ(r.values.value(0, 1), 1.0);
  for (int d = 1; d < sensors; ++d) {
    for (int s = 0; s < 2; ++s) {
      const double expected = dense.theta(2 * (d - 1) + s);
      EXPECT_NEAR(r.values.value(d, s), expected,
                  1e-9 * (1 + std::abs(expected)));
      const double sigma =
          std::sqrt(dense.covariance(2 * (d - 1) + s, 2 * (d - 1) + s));
      ASSERT_TRUE(r.uncertainty.available);
      EXPECT_NEAR(r.uncertainty.Sigma(d, s), sigma, 1e-7 * sigma);
    }
    // Covariance of a sensor's own offset and gain.
    EXPECT_NEAR(
        r.uncertainty.Covariance(d, 0, 1),
        dense.covariance(2 * (d - 1), 2 * (d - 1) + 1),
        1e-7 * std::abs(dense.covariance(2 * (d - 1), 2 * (d - 1) + 1)));
  }
  EXPECT_NEAR(r.statistics.chi2, dense.chi2, 1e-9 * dense.chi2);
  EXPECT_EQ(r.statistics.degrees_of_freedom, dense.dof);
  for (int64_t i = 0; i < sim.obs.size(); ++i) {
    if (std::isnan(dense.residual[i])) {
      EXPECT_TRUE(std::isnan(fit->residual[i])) << i;
    } else {
      EXPECT_NEAR(fit->residual[i], dense.residual[i], 1e-9) << i;
    }
  }
  EXPECT_EQ(fit->single_reading_events, 1);
  EXPECT_EQ(fit->events_used, 40);
  bool noted = false;
  for (const std::string& note : r.notes) {
    noted |=
        note.find("1 event(s) seen by a single sensor") != std::string::npos;
  }
  EXPECT_TRUE(noted);
}

TEST(EventFitTest, SumToZeroGaugeGivesTheSamePredictionsAndTheModelsMean) {
  const Simulated sim = SimulateSensors(5, 30, 3);
  const testing::LinearSensorModel model;
  CalibrationOptions reference;
  reference.gauge = GaugePolicy::kReference;
  Result<EventFitResult> a = CalibrateEvents(model, sim.obs, reference);
  Result<EventFitResult> b =
      CalibrateEvents(model, sim.obs, CalibrationOptions());
  ASSERT_TRUE(a.ok() && b.ok());
  double gain = 0, offset = 0;
  for (int d = 0; d < 5; ++d) {
    gain += b->calibration.values.value(d, 1) / 5;
    offset += b->calibration.values.value(d, 0) / 5;
  }
  EXPECT_NEAR(gain, 1.0, 1e-12);
  EXPECT_NEAR(offset, 0.0, 1e-12);
  // The residuals are in the unit of the calibrated values, which the
  // gauges scale differently; their pattern (χ² per its scale) is the same.
  EXPECT_EQ(a->calibration.statistics.degrees_of_freedom,
            b->calibration.statistics.degrees_of_freedom);
  const double scale =
      b->calibration.values.value(0, 1) / a->calibration.values.value(0, 1);
  for (int64_t i = 0; i < sim.obs.size(); ++i) {
    if (std::isnan(a->residual[i])) continue;
    EXPECT_NEAR(b->residual[i], scale * a->residual[i], 1e-9) << i;
  }
}

TEST(EventFitTest, ReadingsOf19DigitsKeepTheirDigits) {
  // Shifts of clocks at Unix nanosecond times: the differences within an
  // event are what the fit sees, formed exactly.
  EventObservations obs;
  const int64_t base = 1'700'000'000'000'000'000;
  const std::vector<double> shift = {0, 120, -35};
  for (int d = 0; d < 3; ++d) obs.devices.Intern("c" + std::to_string(d));
  std::mt19937_64 rng(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int e = 0; e < 50; ++e) {
    obs.event_ids.push_back("e" + std::to_string(e));
    for (int d = 0; d < 3; ++d) {
      // local = global − shift; global = base + e·1e9.
      ExactNumber local{
          base + e * 1'000'000'000LL - static_cast<int64_t>(shift[d]), 0};
      local = local.Plus(noise(rng));
      obs.event.push_back(e);
      obs.device.push_back(d);
      obs.value.push_back(local);
      obs.input_row.push_back(static_cast<int64_t>(obs.event.size()) - 1);
    }
  }
  const testing::ShiftModel model;
  CalibrationOptions options;
  options.gauge = GaugePolicy::kReference;
  options.reference = "c0";
  Result<EventFitResult> fit = CalibrateEvents(model, obs, options);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_NEAR(fit->calibration.values.value(1, 0), 120, 0.6);
  EXPECT_NEAR(fit->calibration.values.value(2, 0), -35, 0.6);
  const auto calibrated =
      CalibrateReadings(model, obs, fit->calibration.values);
  ASSERT_TRUE(calibrated[4].has_value());
  // Reading 4 is c1 at event 1: local + shift ≈ base + 1e9 (± noise).
  EXPECT_NEAR(calibrated[4]->Minus(ExactNumber{base + 1'000'000'000LL, 0}), 0,
              5);
}

TEST(EventFitTest, MethodsOtherThanNoneAndJointAreRefused) {
  const Simulated sim = SimulateSensors(4, 10, 1);
  const testing::LinearSensorModel model;
  CalibrationOptions options;
  options.method = Method::kIterative;
  Result<EventFitResult> fit = CalibrateEvents(model, sim.obs, options);
  ASSERT_FALSE(fit.ok());
  EXPECT_THAT(fit.status().message(), HasSubstr("not available for event"));
}

}  // namespace
}  // namespace macrocal
