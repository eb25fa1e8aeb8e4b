// Temperature fits against simulation truth, closed forms and an
// independent dense solve: recovery within the analytic noise level and the
// reported σ, the gauges (mean gain 1 / mean offset 0, the reference at its
// defaults, the same calibrated readings up to the scale's affine map), a
// constant stimulus that cannot identify gains, the centre that changes no
// calibrated value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "macrocal/event_comparison.h"
#include "macrocal/event_fit.h"
#include "temperature/temperature_model.h"
#include "temperature/temperature_simulator.h"

namespace macrocal::temperature {
namespace {

using ::testing::HasSubstr;

constexpr int kOffset = TemperatureModel::kOffset;
constexpr int kGain = TemperatureModel::kGain;

// The model with `options`, completed from the data (the centre).
std::unique_ptr<EventModel> MakeModel(const EventObservations& obs,
                                      const nlohmann::json& options = {}) {
  Result<std::unique_ptr<EventModel>> m = TemperatureModel::Create(
      options.is_null() ? nlohmann::json::object() : options);
  EXPECT_TRUE(m.ok()) << m.status().message();
  Result<nlohmann::json> filled = (*m)->OptionsFromData(obs);
  EXPECT_TRUE(filled.ok()) << filled.status().message();
  m = TemperatureModel::Create(*filled);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return std::move(m).value();
}

TemperatureSimulation Simulate(const TemperatureSimulationOptions& o) {
  Result<TemperatureSimulation> sim = SimulateTemperature(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return std::move(sim).value();
}

EventFitResult FitOrDie(const EventModel& model, const EventObservations& obs,
                        const CalibrationOptions& options) {
  Result<EventFitResult> fit = CalibrateEvents(model, obs, options);
  EXPECT_TRUE(fit.ok()) << fit.status().message();
  return fit.ok() ? std::move(fit).value() : EventFitResult{};
}

CalibrationOptions ReferenceGauge(const std::string& reference) {
  CalibrationOptions o;
  o.gauge = GaugePolicy::kReference;
  o.reference = reference;
  return o;
}

// The true parameters of sensor i in the reference gauge of sensor r (r's
// raw readings taken as the temperature scale), in the model's centred
// form: calibrated = C + offset + gain·(y − C).
struct Relative {
  double offset, gain;
};
Relative TrueRelative(const TemperatureSimulation& sim, int i, int r,
                      double centre) {
  // truth = o_i + g_i y_i; r's scale: x_r = (truth − o_r) / g_r.
  const double gain = sim.gain[i] / sim.gain[r];
  const double offset0 = (sim.offset[i] - sim.offset[r]) / sim.gain[r];
  return {offset0 - (1 - gain) * centre, gain};
}

TemperatureSimulationOptions Small(uint64_t seed) {
  TemperatureSimulationOptions o;
  o.sensors = 6;
  o.events = 80;
  o.noise = 0.05;
  o.seed = seed;
  return o;
}

// Calibrated readings of `fit` as doubles.
std::vector<double> Calibrated(const EventModel& model,
                               const EventObservations& obs,
                               const ParameterValues& values) {
  std::vector<double> out;
  for (const auto& x : CalibrateReadings(model, obs, values)) {
    out.push_back(x ? x->ToDouble() : NAN);
  }
  return out;
}

TEST(TemperatureFit, JointRecoversOffsetsAndGainsWithinTheNoiseLevel) {
  const TemperatureSimulation sim = Simulate(Small(3));
  const auto model = MakeModel(sim.readings);
  const double centre = static_cast<const TemperatureModel&>(*model).centre();
  const EventFitResult fit =
      FitOrDie(*model, sim.readings, ReferenceGauge("s0"));
  const ParameterValues& v = fit.calibration.values;
  const double sigma = sim.options.noise;
  for (int i = 1; i < sim.options.sensors; ++i) {
    const Relative truth = TrueRelative(sim, i, 0, centre);
    // Analytic: against the reference, a gain is a slope of m readings
    // (variance ≈ 2σ²/Syy in the reference's scale, less with more
    // sensors) and an offset a difference of means at the centre, plus the
    // slope's error times the gap between the centre and the mean reading.
    double mean = 0, syy = 0;
    std::vector<double> y;
    for (int64_t k = 0; k < sim.readings.size(); ++k) {
      if (sim.readings.device[k] == i) {
        y.push_back(sim.readings.value[k].ToDouble());
      }
    }
    for (double t : y) mean += t / static_cast<double>(y.size());
    for (double t : y) syy += (t - mean) * (t - mean);
    const double sd_gain = std::sqrt(2 * sigma * sigma / syy);
    const double sd_offset =
        std::sqrt(2 * sigma * sigma / static_cast<double>(y.size())) +
        std::abs(mean - centre) * sd_gain;
    EXPECT_NEAR(v.value(i, kGain), truth.gain, 5 * sd_gain) << "sensor " << i;
    EXPECT_NEAR(v.value(i, kOffset), truth.offset, 5 * sd_offset)
        << "sensor " << i;
  }
  EXPECT_EQ(v.value(0, kGain), 1.0);
  EXPECT_EQ(v.value(0, kOffset), 0.0);
  // The residual noise is the simulated one (the readings' noise times the
  // gains ≈ 1), not the trivial zero of the scale gauge.
  EXPECT_GT(fit.calibration.statistics.rms_residual, 0.5 * sigma);
  EXPECT_LT(fit.calibration.statistics.rms_residual, 1.5 * sigma);
  EXPECT_THAT(fit.calibration.notes, ::testing::IsEmpty());
}

TEST(TemperatureFit, JointRecoversTheTruthWithinTheReportedUncertainty) {
  // Over 20 simulations, the truth relative to s0 lies inside value ±
  // 1.96 σ (σ as reported) about 95 % of the time. In a regime where the
  // shrinkage of the scale pin (next test) is small against σ: there the
  // bias is (N/2) σ² / var(y) ≈ 5e-5, σ(gain) ≈ 1e-3.
  int64_t inside = 0, total = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    TemperatureSimulationOptions o = Small(seed);
    o.sensors = 4;
    o.events = 60;
    o.amplitude = 10;
    const TemperatureSimulation sim = Simulate(o);
    const auto model = MakeModel(sim.readings);
    const double centre = static_cast<const TemperatureModel&>(*model).centre();
    const EventFitResult fit =
        FitOrDie(*model, sim.readings, ReferenceGauge("s0"));
    const ParameterUncertainty& u = fit.calibration.uncertainty;
    ASSERT_TRUE(u.available) << u.skipped_because;
    for (int i = 1; i < sim.options.sensors; ++i) {
      const Relative truth = TrueRelative(sim, i, 0, centre);
      const ParameterValues& v = fit.calibration.values;
      inside +=
          std::abs(v.value(i, kGain) - truth.gain) <= 1.96 * u.Sigma(i, kGain);
      inside += std::abs(v.value(i, kOffset) - truth.offset) <=
                1.96 * u.Sigma(i, kOffset);
      total += 2;
    }
  }
  const double coverage =
      static_cast<double>(inside) / static_cast<double>(total);
  // 120 intervals: the binomial sd of the coverage is 2 %.
  EXPECT_NEAR(coverage, 0.95, 0.05) << inside << " of " << total;
}

TEST(TemperatureFit, TheScalePinShrinksTheOtherGainsByAboutHalfNSigma2OverVar) {
  // What the core can express: least squares on calibrated values with one
  // gain pinned (model.h, scale gauges). Every other gain can lower χ² by
  // shrinking (χ² scales with the gains), so relative to the pinned sensor
  // the gains come out low by about (N/2) σ² / var(y) (N sensors, reading
  // noise σ; for N = 2 this is the attenuation of an ordinary regression
  // of one sensor on the other): first order in the noise, growing with N.
  // Measured here over 4 seeds × 5 sensors (0.36 %), against the
  // prediction (0.32 %).
  double sum = 0, predicted = 0;
  int n = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    TemperatureSimulationOptions o = Small(seed);
    o.events = 400;
    o.noise = 0.1;
    const TemperatureSimulation sim = Simulate(o);
    const auto model = MakeModel(sim.readings);
    const EventFitResult fit =
        FitOrDie(*model, sim.readings, ReferenceGauge("s0"));
    double mean = 0, m2 = 0, k = 0;
    for (int64_t i = 0; i < sim.readings.size(); ++i) {
      if (sim.readings.device[i] != 0) continue;
      const double y = sim.readings.value[i].ToDouble();
      k += 1;
      const double delta = y - mean;
      mean += delta / k;
      m2 += delta * (y - mean);
    }
    const double var = m2 / (k - 1);
    predicted += 0.5 * o.sensors * o.noise * o.noise / var;
    for (int i = 1; i < o.sensors; ++i) {
      sum +=
          fit.calibration.values.value(i, kGain) / (sim.gain[i] / sim.gain[0]) -
          1;
      ++n;
    }
  }
  predicted /= 4;
  const double bias = sum / n;
  EXPECT_LT(bias, -0.7 * predicted) << "predicted " << -predicted;
  EXPECT_GT(bias, -1.4 * predicted) << "predicted " << -predicted;
}

TEST(TemperatureFit, TwoOffsetOnlySensorsDifferByTheMeanDifference) {
  const TemperatureSimulation sim = [] {
    TemperatureSimulationOptions o = Small(5);
    o.sensors = 2;
    o.events = 40;
    o.missing = 0.1;
    return Simulate(o);
  }();
  const auto model = MakeModel(sim.readings, {{"gain", false}});
  const EventFitResult fit =
      FitOrDie(*model, sim.readings, ReferenceGauge("s0"));
  // Closed form: offset[s1] = mean over shared events of y0 − y1.
  std::vector<double> y0(sim.readings.num_events(), NAN),
      y1(sim.readings.num_events(), NAN);
  for (int64_t k = 0; k < sim.readings.size(); ++k) {
    (sim.readings.device[k] == 0 ? y0 : y1)[sim.readings.event[k]] =
        sim.readings.value[k].ToDouble();
  }
  double sum = 0;
  int n = 0;
  for (size_t e = 0; e < y0.size(); ++e) {
    if (std::isnan(y0[e]) || std::isnan(y1[e])) continue;
    sum += y0[e] - y1[e];
    ++n;
  }
  ASSERT_GT(n, 20);
  const ParameterValues& v = fit.calibration.values;
  EXPECT_NEAR(v.value(1, kOffset), sum / n, 1e-12);
  EXPECT_EQ(v.value(1, kGain), 1.0);
  EXPECT_EQ(v.status(1, kGain), ParameterStatus::kFixed);
  // The mean gauge splits the difference.
  const EventFitResult mean = FitOrDie(*model, sim.readings, {});
  EXPECT_NEAR(mean.calibration.values.value(0, kOffset), -sum / n / 2, 1e-12);
  EXPECT_NEAR(mean.calibration.values.value(1, kOffset), sum / n / 2, 1e-12);
}

// The dense event-level least squares: unknowns (offset, gain) of sensors
// 1.. (sensor 0 at offset 0, gain 1) and one stimulus per event with ≥ 2
// readings; rows C + offset_i + gain_i·(y − C) − x_e = 0.
Eigen::VectorXd SolveDense(const EventObservations& obs, int sensors,
                           double centre) {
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
  for (size_t r = 0; r < used.size(); ++r) {
    const int64_t i = used[r];
    const int d = obs.device[i];
    const double y = obs.value[i].ToDouble() - centre;
    if (d == 0) {
      b(r) = -(centre + y);
    } else {
      b(r) = -centre;
      a(r, 2 * (d - 1)) = 1;
      a(r, 2 * (d - 1) + 1) = y;
    }
    a(r, p + stimulus[obs.event[i]]) = -1;
  }
  return a.colPivHouseholderQr().solve(b).head(p);
}

TEST(TemperatureFit, JointEqualsTheDenseSolveWithTheStimuliAsUnknowns) {
  TemperatureSimulationOptions o = Small(11);
  o.sensors = 5;
  o.events = 30;
  o.missing = 0.25;
  const TemperatureSimulation sim = Simulate(o);
  for (const nlohmann::json& options :
       {nlohmann::json::object(), nlohmann::json{{"centre", 0}}}) {
    SCOPED_TRACE(options.dump());
    const auto model = MakeModel(sim.readings, options);
    const double centre = static_cast<const TemperatureModel&>(*model).centre();
    const EventFitResult fit =
        FitOrDie(*model, sim.readings, ReferenceGauge("s0"));
    const Eigen::VectorXd dense = SolveDense(sim.readings, o.sensors, centre);
    for (int i = 1; i < o.sensors; ++i) {
      for (int slot : {kOffset, kGain}) {
        const double want = dense(2 * (i - 1) + slot);
        EXPECT_NEAR(fit.calibration.values.value(i, slot), want,
                    1e-9 * std::max(1.0, std::abs(want)))
            << "sensor " << i << " slot " << slot;
      }
    }
  }
}

TEST(TemperatureFit, GaugesAreTheMeanOrTheReferenceAndCalibrateAlike) {
  const TemperatureSimulation sim = Simulate(Small(7));
  const auto model = MakeModel(sim.readings);
  // The mean gauge is the core's pin of the scale at one sensor's gain
  // (the reference device: here s2 as well), then the model's map to the
  // mean: the same solution as the reference gauge at s2.
  CalibrationOptions mean_gauge;
  mean_gauge.reference = "s2";
  const EventFitResult mean = FitOrDie(*model, sim.readings, mean_gauge);
  const EventFitResult ref =
      FitOrDie(*model, sim.readings, ReferenceGauge("s2"));
  const int n = sim.options.sensors;
  double gain = 0, offset = 0;
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(mean.calibration.values.status(i, kGain),
              ParameterStatus::kEstimated);
    gain += mean.calibration.values.value(i, kGain) / n;
    offset += mean.calibration.values.value(i, kOffset) / n;
  }
  EXPECT_NEAR(gain, 1.0, 1e-12);
  EXPECT_NEAR(offset, 0.0, 1e-12);
  ASSERT_EQ(mean.calibration.gauge.size(), 1u);
  EXPECT_TRUE(mean.calibration.gauge[0].reference.empty());
  // Reference gauge: s2 at its defaults, set by the gauge.
  EXPECT_EQ(ref.calibration.values.value(2, kGain), 1.0);
  EXPECT_EQ(ref.calibration.values.value(2, kOffset), 0.0);
  EXPECT_EQ(ref.calibration.values.status(2, kOffset),
            ParameterStatus::kGaugeFixed);
  EXPECT_EQ(ref.calibration.gauge[0].reference, "s2");
  // The same calibration up to one affine map of the temperature scale:
  // gains in the same ratios, calibrated readings related by λ x + μ.
  const double lambda = mean.calibration.values.value(2, kGain);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(mean.calibration.values.value(i, kGain),
                lambda * ref.calibration.values.value(i, kGain), 1e-9);
  }
  const std::vector<double> a =
      Calibrated(*model, sim.readings, ref.calibration.values);
  const std::vector<double> b =
      Calibrated(*model, sim.readings, mean.calibration.values);
  const double c = static_cast<const TemperatureModel&>(*model).centre();
  const double mu = b[0] - c - lambda * (a[0] - c);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(b[k], c + lambda * (a[k] - c) + mu, 1e-9) << "reading " << k;
  }
  // Same residuals (in each gauge's scale) and the same χ² up to λ².
  EXPECT_NEAR(mean.calibration.statistics.chi2,
              lambda * lambda * ref.calibration.statistics.chi2,
              1e-9 * ref.calibration.statistics.chi2);
}

TEST(TemperatureFit, TheCentreChangesNoCalibratedReading) {
  const TemperatureSimulation sim = Simulate(Small(9));
  const auto centred = MakeModel(sim.readings);
  const auto plain = MakeModel(sim.readings, {{"centre", 0}});
  // The median reading, rounded (the stimulus is 20 °C + 5 °C diurnal +
  // 2 °C drift).
  EXPECT_EQ(static_cast<const TemperatureModel&>(*centred).centre(), 21.0);
  for (const CalibrationOptions& options :
       {CalibrationOptions{}, ReferenceGauge("s1")}) {
    const EventFitResult a = FitOrDie(*centred, sim.readings, options);
    const EventFitResult b = FitOrDie(*plain, sim.readings, options);
    const std::vector<double> ca =
        Calibrated(*centred, sim.readings, a.calibration.values);
    const std::vector<double> cb =
        Calibrated(*plain, sim.readings, b.calibration.values);
    for (size_t k = 0; k < ca.size(); ++k) EXPECT_NEAR(ca[k], cb[k], 1e-9);
    for (int i = 0; i < sim.options.sensors; ++i) {
      EXPECT_NEAR(a.calibration.values.value(i, kGain),
                  b.calibration.values.value(i, kGain), 1e-9);
    }
  }
}

TEST(TemperatureFit, ReferenceMethodAndNone) {
  const TemperatureSimulation sim = Simulate(Small(4));
  const auto model = MakeModel(sim.readings);
  CalibrationOptions o = ReferenceGauge("s0");
  o.method = Method::kReference;
  const EventFitResult chained = FitOrDie(*model, sim.readings, o);
  const double centre = static_cast<const TemperatureModel&>(*model).centre();
  for (int i = 1; i < sim.options.sensors; ++i) {
    const Relative truth = TrueRelative(sim, i, 0, centre);
    EXPECT_NEAR(chained.calibration.values.value(i, kGain), truth.gain, 0.02);
    EXPECT_NEAR(chained.calibration.values.value(i, kOffset), truth.offset,
                0.05);
  }
  o.method = Method::kNone;
  const EventFitResult none = FitOrDie(*model, sim.readings, o);
  for (int i = 0; i < sim.options.sensors; ++i) {
    EXPECT_EQ(none.calibration.values.value(i, kGain), 1.0);
    EXPECT_EQ(none.calibration.values.value(i, kOffset), 0.0);
  }
  // Uniform is a pair-model method: the core refuses it for events.
  o.method = Method::kUniform;
  EXPECT_FALSE(CalibrateEvents(*model, sim.readings, o).ok());
}

TEST(TemperatureFit, AConstantStimulusLeavesTheGainsUnidentified) {
  TemperatureSimulationOptions o = Small(2);
  o.amplitude = 0;
  o.drift = 0;
  o.events = 40;
  for (double noise : {0.0, 0.05}) {
    SCOPED_TRACE(noise);
    o.noise = noise;
    const TemperatureSimulation sim = Simulate(o);
    const auto model = MakeModel(sim.readings);
    Result<EventFitResult> fit =
        CalibrateEvents(*model, sim.readings, CalibrationOptions{});
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    const CalibrationResult& r = fit->calibration;
    std::string notes;
    for (const std::string& note : r.notes) notes += note + "\n";
    for (int i = 0; i < o.sensors; ++i) {
      const std::string id = "s" + std::to_string(i);
      EXPECT_THAT(notes, HasSubstr("gain[" + id +
                                   "] is not identified: the stimulus it "
                                   "saw did not vary"));
      // Exactly constant readings: the core cannot separate a gain from
      // its offset. Noisy ones: the model finds that the stimulus did not
      // vary (constant_stimulus, from the data) and gives the gain a
      // constant coefficient, so again the core holds it at 1: no number
      // is fitted to noise.
      EXPECT_EQ(r.values.status(i, kGain), ParameterStatus::kHeld) << id;
      EXPECT_EQ(r.values.value(i, kGain), 1.0) << id;
      EXPECT_EQ(r.values.status(i, kOffset), ParameterStatus::kEstimated);
      EXPECT_TRUE(model->options()["constant_stimulus"].contains(id)) << id;
    }
    // The calibrated values are the readings plus the offsets (gains
    // 1), which make the sensors agree on average.
    const std::vector<double> calibrated =
        Calibrated(*model, sim.readings, r.values);
    for (int64_t k = 0; k < sim.readings.size(); ++k) {
      EXPECT_NEAR(calibrated[k],
                  sim.readings.value[k].ToDouble() +
                      r.values.value(sim.readings.device[k], kOffset),
                  1e-9);
    }
    if (noise == 0) {
      // The offsets are still found: the calibrated readings of every
      // event agree (each sensor read one value, y_i; gains held at 1).
      for (int64_t k = 0; k < sim.readings.size(); ++k) {
        EXPECT_NEAR(calibrated[k], calibrated[0], 1e-9) << "reading " << k;
      }
    }
  }
}

TEST(TemperatureFit, ASensorThatSawOnlyAFlatStretchIsListed) {
  // s5 only read the first 10 instants, during which the stimulus is held
  // at one temperature; the others read the whole varying day.
  TemperatureSimulation sim = Simulate(Small(12));
  const double flat = 22.5;
  EventObservations& r = sim.readings;
  EventObservations kept = r;
  kept.event.clear();
  kept.device.clear();
  kept.value.clear();
  kept.truth.clear();
  kept.order.clear();
  kept.input_row.clear();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int64_t k = 0; k < r.size(); ++k) {
    const int e = r.event[k], d = r.device[k];
    if (d == 5 && e >= 10) continue;
    double y = r.value[k].ToDouble();
    if (e < 10) y = (flat - sim.offset[d]) / sim.gain[d] + noise(rng);
    kept.event.push_back(e);
    kept.device.push_back(d);
    kept.value.push_back(ExactNumber::FromDouble(y));
    kept.input_row.push_back(static_cast<int64_t>(kept.input_row.size()));
  }
  const auto model = MakeModel(kept);
  const nlohmann::json listed = model->options()["constant_stimulus"];
  EXPECT_EQ(listed.size(), 1u) << listed.dump();
  EXPECT_TRUE(listed.contains("s5")) << listed.dump();
  const EventFitResult fit = FitOrDie(*model, kept, {});
  EXPECT_EQ(fit.calibration.values.status(5, kGain), ParameterStatus::kHeld);
  EXPECT_EQ(fit.calibration.values.status(0, kGain),
            ParameterStatus::kEstimated);
  std::string notes;
  for (const std::string& note : fit.calibration.notes) notes += note + "\n";
  EXPECT_THAT(notes, HasSubstr("gain[s5] is not identified: the stimulus it "
                               "saw did not vary"));
  EXPECT_THAT(notes, ::testing::Not(HasSubstr("gain[s0] is not")));
  // A varying stimulus lists no sensor.
  const TemperatureSimulation varying = Simulate(Small(12));
  EXPECT_TRUE(
      MakeModel(varying.readings)->options()["constant_stimulus"].empty());
}

// The chained reference stage holds an inseparable parameter after it has
// accumulated its normal equations: the held value's contribution
// (coefficient × held value) must leave the right-hand side, or the other
// parameters absorb it (for sensors a held gain of 1 made every offset the
// reference's reading minus the centre: 0.7114 instead of 0.3779 °C here).
TEST(TemperatureFit, ReferenceMethodWithHeldGainsKeepsTheirContribution) {
  TemperatureSimulationOptions o = Small(2);
  o.amplitude = 0;
  o.drift = 0;
  o.noise = 0;
  o.sensors = 4;
  o.events = 40;
  const TemperatureSimulation sim = Simulate(o);
  const auto model = MakeModel(sim.readings);
  CalibrationOptions options = ReferenceGauge("s0");
  options.method = Method::kReference;
  const EventFitResult chained = FitOrDie(*model, sim.readings, options);
  const std::vector<double> calibrated =
      Calibrated(*model, sim.readings, chained.calibration.values);
  for (int64_t k = 0; k < sim.readings.size(); ++k) {
    EXPECT_NEAR(calibrated[k], calibrated[0], 1e-9) << "reading " << k;
  }
}

TEST(TemperatureFit, NegativeGainGetsANote) {
  TemperatureSimulation sim = Simulate(Small(6));
  // Sensor s3 reads the stimulus upside down.
  for (int64_t k = 0; k < sim.readings.size(); ++k) {
    if (sim.readings.device[k] == 3) {
      sim.readings.value[k] =
          ExactNumber::FromDouble(40 - sim.readings.value[k].ToDouble());
    }
  }
  const auto model = MakeModel(sim.readings);
  const EventFitResult fit = FitOrDie(*model, sim.readings, {});
  std::string notes;
  for (const std::string& note : fit.calibration.notes) notes += note + "\n";
  EXPECT_THAT(notes, HasSubstr("gain[s3] = "));
  EXPECT_THAT(notes, HasSubstr("is not positive"));
}

TEST(TemperatureFit, SensorsThatMoveBetweenSitesLinkThemIntoOneComponent) {
  TemperatureSimulationOptions o = Small(8);
  o.sensors = 8;
  o.groups = 2;
  o.movers = 1;
  const TemperatureSimulation sim = Simulate(o);
  const auto model = MakeModel(sim.readings);
  const EventFitResult fit = FitOrDie(*model, sim.readings, {});
  ASSERT_EQ(fit.calibration.gauge.size(), 1u);
  EXPECT_EQ(fit.calibration.gauge[0].num_devices, 8);
  // Calibrated readings of one instant agree across the moved sensor too.
  EXPECT_LT(fit.calibration.statistics.rms_residual, 2 * o.noise);
}

TEST(TemperatureFit, SeparateGroupsAreSeparateComponents) {
  TemperatureSimulationOptions o = Small(8);
  o.sensors = 8;
  o.groups = 2;
  const TemperatureSimulation sim = Simulate(o);
  const auto model = MakeModel(sim.readings);
  const EventFitResult fit = FitOrDie(*model, sim.readings, {});
  ASSERT_EQ(fit.calibration.gauge.size(), 2u);
  for (int g = 0; g < 2; ++g) {
    double gain = 0;
    for (int i = 4 * g; i < 4 * g + 4; ++i) {
      gain += fit.calibration.values.value(i, kGain) / 4;
    }
    EXPECT_NEAR(gain, 1.0, 1e-12) << "group " << g;
  }
}

TEST(TemperatureModelOptions, BadOptionsAreRefused) {
  EXPECT_FALSE(TemperatureModel::Create({{"gain", "yes"}}).ok());
  EXPECT_FALSE(TemperatureModel::Create({{"centre", "x"}}).ok());
  EXPECT_FALSE(TemperatureModel::Create({{"colour", 1}}).ok());
  Result<std::unique_ptr<EventModel>> m =
      TemperatureModel::Create({{"unit", "K"}, {"order_column", "none"}});
  ASSERT_TRUE(m.ok());
  EXPECT_EQ((*m)->unit(), "K");
  EXPECT_TRUE((*m)->columns().order.empty());
  EXPECT_EQ((*m)->options()["order_column"], "none");
}

TEST(TemperatureCompare, TruthErrorMapsEverySiteOntoTheTruthByItself) {
  // Two sites, each with its own gauge: one map for both would mix in the
  // sites' different true means; one per component leaves the noise.
  TemperatureSimulationOptions o = Small(3);
  o.sensors = 8;
  o.groups = 2;
  const TemperatureSimulation sim = Simulate(o);
  const auto model = MakeModel(sim.readings);
  Result<std::vector<EventMethodComparison>> c =
      CompareEventMethods(*model, sim.readings, {});
  ASSERT_TRUE(c.ok()) << c.status().message();
  const EventMethodComparison& joint = c->back();
  ASSERT_EQ(joint.method, Method::kJoint);
  EXPECT_LT(joint.truth_train.rmse, 2 * o.noise);
  EXPECT_GT(joint.truth_train.rmse, 0.5 * o.noise);
  EXPECT_LT(joint.truth_heldout.rmse, 2 * o.noise);
}

}  // namespace
}  // namespace macrocal::temperature
