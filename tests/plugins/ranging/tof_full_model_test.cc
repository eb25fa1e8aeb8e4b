// The full TOF model (eq. 6, tof-full): Jacobian against finite
// differences, exact recovery of known parameters up to the gauge, the
// core's Gauss–Newton optimum against Ceres, convergence from the default
// start, and the held-out gain over eq. (7) on the simulated testbed.
#include "ranging/tof_full_model.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "macrocal/calibration.h"
#include "macrocal/comparison.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

using Slot = TofFullModel::Slot;

std::unique_ptr<TofFullModel> MakeModel() {
  Result<std::unique_ptr<Model>> m = TofFullModel::Create({{"unit", "cm"}});
  EXPECT_TRUE(m.ok());
  return std::unique_ptr<TofFullModel>(
      static_cast<TofFullModel*>(std::move(m).value().release()));
}

Simulation SimulateRaw(SimulationOptions o) {
  Result<Simulation> sim = SimulateTof(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return std::move(sim).value();
}

// The true eq. (6) values of a simulation (frequencies in kHz).
ParameterValues TrueValues(const TofFullModel& model, const Simulation& sim) {
  std::vector<double> defaults;
  for (const auto& p : model.parameters()) defaults.push_back(p.default_value);
  ParameterValues v(static_cast<int32_t>(sim.devices.size()), defaults);
  for (size_t d = 0; d < sim.devices.size(); ++d) {
    const SimulatedDevice& t = sim.devices[d];
    const int32_t i = static_cast<int32_t>(d);
    v.value(i, Slot::kTxBias) = t.tx_bias;
    v.value(i, Slot::kRxBias) = t.rx_bias;
    v.value(i, Slot::kTxGain) = t.tx_gain;
    v.value(i, Slot::kRxGain) = t.rx_gain;
    v.value(i, Slot::kTxFrequency) = t.tx_frequency_khz;
    v.value(i, Slot::kRxFrequency) = t.rx_frequency_khz;
  }
  return v;
}

// Observations whose estimates follow the model exactly (noise free):
// d = (d* − B_T − B_R) / (G_T + G_R + k·s(F_T − F_R)).
PairObservations ModelData(const TofFullModel& model, const Simulation& sim,
                           const ParameterValues& truth) {
  PairObservations obs = SimulationToObservations(sim);
  const double k = model.full_options().k_per_khz;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i], r = obs.target[i];
    const double gain = truth.value(t, Slot::kTxGain) +
                        truth.value(r, Slot::kRxGain) +
                        k * model.SmoothAbs(truth.value(t, Slot::kTxFrequency) -
                                            truth.value(r, Slot::kRxFrequency));
    obs.value[i] = (obs.reference[i] - truth.value(t, Slot::kTxBias) -
                    truth.value(r, Slot::kRxBias)) /
                   gain;
  }
  return obs;
}

CalibrationResult Fit(const Model& model, const PairObservations& obs,
                      GaugePolicy gauge = GaugePolicy::kSumToZero) {
  CalibrationOptions o;
  o.gauge = gauge;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return std::move(r).value();
}

TEST(TofFullModel, LinearisationIsExactAtThePointAndMatchesFiniteDifferences) {
  SimulationOptions so;
  so.layout = Layout::kGrid;
  so.grid_x = 3;
  so.grid_y = 2;
  const Simulation sim = SimulateRaw(so);
  const PairObservations obs = SimulationToObservations(sim);
  const auto owned = MakeModel();
  const TofFullModel& model = *owned;
  ParameterValues at = TrueValues(model, sim);
  // Put some pairs near the smoothed corner of |x|.
  at.value(0, Slot::kTxFrequency) = at.value(1, Slot::kRxFrequency) + 0.003;
  DesignRows rows;
  ASSERT_TRUE(model.Linearize(obs, at, &rows).ok());
  ASSERT_EQ(rows.num_terms(), 6);
  const std::vector<double> f = model.Calibrate(obs, at);
  const int w = rows.num_terms();
  for (int64_t i = 0; i < obs.size(); ++i) {
    double p = rows.offset[i];
    for (int k = 0; k < w; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      p += rows.coefficients[i * w + k] * at.value(d, term.slot);
    }
    EXPECT_NEAR(p, f[i], 1e-10 * std::abs(f[i]));
    for (int k = 0; k < w; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      const double h = 1e-6;
      ParameterValues plus = at, minus = at;
      plus.value(d, term.slot) += h;
      minus.value(d, term.slot) -= h;
      const double fd =
          (model.Calibrate(obs, plus)[i] - model.Calibrate(obs, minus)[i]) /
          (2 * h);
      EXPECT_NEAR(rows.coefficients[i * w + k], fd, 1e-6 * (1 + std::abs(fd)))
          << "row " << i << " term " << k;
    }
  }
}

TEST(TofFullModel, UncalibratedDevicesReportTheRawEstimate) {
  const auto owned = MakeModel();
  const TofFullModel& model = *owned;
  PairObservations obs;
  obs.devices.Intern("a");
  obs.devices.Intern("b");
  obs.source = {0, 1};
  obs.target = {1, 0};
  obs.value = {37.5, 112.25};
  obs.input_row = {0, 1};
  std::vector<double> defaults;
  for (const auto& p : model.parameters()) defaults.push_back(p.default_value);
  const std::vector<double> out =
      model.Calibrate(obs, ParameterValues(2, defaults));
  EXPECT_NEAR(out[0], 37.5, 1e-12);
  EXPECT_NEAR(out[1], 112.25, 1e-12);
}

TEST(TofFullModel, DeclaredGaugeChangesNoPrediction) {
  const Simulation sim = SimulateRaw({});
  const PairObservations obs = SimulationToObservations(sim);
  const auto owned = MakeModel();
  const TofFullModel& model = *owned;
  const ParameterValues v = TrueValues(model, sim);
  const std::vector<double> before = model.Calibrate(obs, v);
  ASSERT_EQ(model.declared_gauge().size(), 3u);
  for (const GaugeDirection& g : model.declared_gauge()) {
    ParameterValues shifted = v;
    for (int32_t d = 0; d < shifted.num_devices(); ++d) {
      for (int s = 0; s < 6; ++s)
        shifted.value(d, s) += 0.37 * g.coefficients[s];
    }
    const std::vector<double> after = model.Calibrate(obs, shifted);
    for (int64_t i = 0; i < obs.size(); ++i) {
      EXPECT_NEAR(after[i], before[i], 1e-9 * before[i]) << g.description;
    }
  }
}

// Started from the truth instead of InitialValues (optionally perturbed).
class StartAt : public TofFullModel {
 public:
  StartAt(const TofFullModel& base, ParameterValues start)
      : TofFullModel(base.full_options()), start_(std::move(start)) {}
  Status InitialValues(const PairObservations&,
                       ParameterValues* values) const override {
    for (int32_t d = 0; d < values->num_devices(); ++d) {
      for (int s = 0; s < values->num_slots(); ++s) {
        values->value(d, s) = start_.value(d, s);
      }
    }
    return Status::Ok();
  }

 private:
  ParameterValues start_;
};

// Noise-free data from the model itself on the Calamari testbed: Gauss–
// Newton started near the truth (biases ±0.5 cm, gains ±0.01, frequencies
// ±0.005 kHz off) returns to it: every observation reproduced, biases and
// the frequencies the data determine equal to the truth up to the gauge.
TEST(TofFullModel, RecoversKnownParametersOnNoiseFreeDataUpToGauge) {
  SimulationOptions so;
  so.seed = 1;
  const Simulation sim = SimulateRaw(so);
  const auto owned = MakeModel();
  const TofFullModel& model = *owned;
  const ParameterValues truth = TrueValues(model, sim);
  const PairObservations obs = ModelData(model, sim, truth);
  ParameterValues start = truth;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int32_t d = 0; d < start.num_devices(); ++d) {
    for (int s = 0; s < 6; ++s) {
      start.value(d, s) += (s < 2 ? 0.5 : s < 4 ? 0.01 : 0.005) * u(rng);
    }
  }
  const StartAt near(model, start);
  const CalibrationResult r = Fit(near, obs);
  EXPECT_TRUE(r.statistics.nonlinear_converged) << r.stages[0];
  EXPECT_LT(r.statistics.chi2, 1e-12);
  const std::vector<double> calibrated = model.Calibrate(obs, r.values);
  for (int64_t i = 0; i < obs.size(); ++i) {
    EXPECT_NEAR(calibrated[i], obs.reference[i], 1e-6 * obs.reference[i]);
  }
  const double cb =
      r.values.value(0, Slot::kTxBias) - truth.value(0, Slot::kTxBias);
  double cf = 0;
  int estimated = 0;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    EXPECT_NEAR(
        r.values.value(d, Slot::kTxBias) - truth.value(d, Slot::kTxBias), cb,
        1e-6);
    EXPECT_NEAR(
        r.values.value(d, Slot::kRxBias) - truth.value(d, Slot::kRxBias), -cb,
        1e-6);
    for (int s : {Slot::kTxFrequency, Slot::kRxFrequency}) {
      if (r.values.status(d, s) != ParameterStatus::kEstimated) continue;
      const double diff = r.values.value(d, s) - truth.value(d, s);
      if (estimated++ == 0) cf = diff;
      EXPECT_NEAR(diff, cf, 1e-6) << model.parameters()[s].name << " " << d;
    }
  }
  // The overlap of the bands determines a good part of the frequencies;
  // the rest (a sounder below every detector) are held, with a note.
  EXPECT_GT(estimated, 16);
  ASSERT_EQ(r.gauge.size(), 1u);
  EXPECT_EQ(r.gauge[0].directions.size(), 3u);
}

// The same residuals and gauge handed to Ceres (Levenberg–Marquardt, dense
// QR): started away from the core's optimum, it returns to it.
struct Eq6Residual {
  double d, truth, k, eps, sqrt_w;
  template <typename T>
  bool operator()(const T* bt, const T* br, const T* gt, const T* gr,
                  const T* ft, const T* fr, T* residual) const {
    const T x = ft[0] - fr[0];
    // The Huber form of |x| (tof_full_model.h), written out again here.
    const T s = (x < T(eps) && x > T(-eps)) ? x * x / T(2 * eps)
                                            : ceres::abs(x) - T(eps / 2);
    residual[0] = T(sqrt_w) * (bt[0] + br[0] +
                               (gt[0] + gr[0] + T(k) * s) * T(d) - T(truth));
    return true;
  }
};

TEST(TofFullModel, GaussNewtonOptimumAgreesWithCeres) {
  SimulationOptions so;
  so.seed = 5;
  const Simulation sim = SimulateRaw(so);  // with lag noise and orientation
  const PairObservations obs = SimulationToObservations(sim);
  const auto owned = MakeModel();
  const TofFullModel& model = *owned;
  const CalibrationResult r = Fit(model, obs, GaugePolicy::kReference);
  ASSERT_TRUE(r.statistics.nonlinear_converged) << r.stages[0];
  const int32_t n = obs.devices.size();
  std::vector<double> x(r.values.raw());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  ceres::Problem problem;
  for (int32_t d = 0; d < n; ++d) {
    for (int s = 0; s < 6; ++s) {
      double* p = &x[static_cast<size_t>(d) * 6 + s];
      problem.AddParameterBlock(p, 1);
      const ParameterStatus st = r.values.status(d, s);
      if (st == ParameterStatus::kEstimated) {
        *p += (s < 2 ? 1e-2 : s < 4 ? 1e-4 : 1e-4) * noise(rng);
      } else {
        problem.SetParameterBlockConstant(p);  // gauge pins and holds
      }
    }
  }
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i], rr = obs.target[i];
    auto* cost =
        new ceres::AutoDiffCostFunction<Eq6Residual, 1, 1, 1, 1, 1, 1, 1>(
            new Eq6Residual{obs.value[i], obs.reference[i], -1.27, 0.03, 1.0});
    problem.AddResidualBlock(cost, nullptr, &x[t * 6 + 0], &x[rr * 6 + 1],
                             &x[t * 6 + 2], &x[rr * 6 + 3], &x[t * 6 + 4],
                             &x[rr * 6 + 5]);
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = 500;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  EXPECT_NEAR(2 * summary.final_cost, r.statistics.chi2,
              1e-9 * r.statistics.chi2);
  for (int32_t d = 0; d < n; ++d) {
    for (int s = 0; s < 6; ++s) {
      // Biases (cm) are the flattest directions of this χ².
      EXPECT_NEAR(x[static_cast<size_t>(d) * 6 + s], r.values.value(d, s),
                  s < 2 ? 1e-3 : 1e-5)
          << model.parameters()[s].name << "[" << obs.devices.name(d) << "]";
    }
  }
}

// From the default start (InitialValues) the fit converges on these
// testbeds and ends within 3 % of the χ² of the fit started at the truth,
// well below eq. (7)'s.
TEST(TofFullModel, ConvergesFromTheDefaultStartOnTheSimulatedTestbed) {
  for (uint64_t seed : {5, 6}) {
    SimulationOptions so;
    so.seed = seed;
    const Simulation sim = SimulateRaw(so);
    const PairObservations obs = SimulationToObservations(sim);
    const auto owned = MakeModel();
    const TofFullModel& model = *owned;
    const CalibrationResult r = Fit(model, obs);
    EXPECT_TRUE(r.statistics.nonlinear_converged) << r.stages[0];
    const StartAt oracle(model, TrueValues(model, sim));
    const CalibrationResult best = Fit(oracle, obs);
    EXPECT_LE(r.statistics.chi2, best.statistics.chi2 * 1.03)
        << "seed " << seed;
    const TofModel eq7({"cm"});
    const CalibrationResult linear = Fit(eq7, obs);
    EXPECT_LT(r.statistics.chi2, 0.9 * linear.statistics.chi2);
  }
}

// With ε = 0.01 kHz the start on seed 7 is singular beyond the declared
// gauge (a group of frequencies the data cannot place, docs §2): the core
// restarts from the defaults, where every frequency is confounded with its
// gain and held, and the fit is eq. (7)'s.
TEST(TofFullModel, SingularStartRestartsFromTheDefaultsAndEndsAtEq7) {
  SimulationOptions so;
  so.seed = 7;
  const PairObservations obs = SimulationToObservations(SimulateRaw(so));
  Result<std::unique_ptr<Model>> m =
      TofFullModel::Create({{"unit", "cm"}, {"epsilon_khz", 0.01}});
  ASSERT_TRUE(m.ok());
  const CalibrationResult r = Fit(**m, obs);
  bool restarted = false;
  for (const std::string& n : r.notes) {
    restarted |=
        n.find("restarted from the default values") != std::string::npos;
  }
  EXPECT_TRUE(restarted);
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    EXPECT_EQ(r.values.status(d, Slot::kTxFrequency), ParameterStatus::kHeld);
  }
  const TofModel eq7({"cm"});
  const CalibrationResult linear = Fit(eq7, obs);
  EXPECT_NEAR(r.statistics.chi2, linear.statistics.chi2,
              1e-9 * linear.statistics.chi2);
}

// What eq. (6) buys on the simulated testbed (docs/tof-full-model.md): a
// better fit of the pairs fitted, but no gain on held-out pairs (the 64
// frequencies overfit; 10-seed mean 11.8 % against eq. (7)'s 11.1 %). The
// test pins the measured seed-5 figures: train error lower by more than half
// a point, held-out error not more than 1 point higher.
TEST(TofFullModel, HeldOutErrorAgainstEq7OnTheSimulatedTestbed) {
  SimulationOptions so;
  so.seed = 5;
  const PairObservations obs = SimulationToObservations(SimulateRaw(so));
  ComparisonOptions co;
  co.methods = {Method::kJoint};
  co.folds = 5;
  const TofModel eq7({"cm"});
  const auto eq6 = MakeModel();
  Result<std::vector<MethodComparison>> a = CompareMethods(eq7, obs, co);
  Result<std::vector<MethodComparison>> b = CompareMethods(*eq6, obs, co);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE((*a)[0].ok && (*b)[0].ok) << (*b)[0].message;
  EXPECT_EQ((*b)[0].heldout.coverage(), 1.0);
  EXPECT_LT((*b)[0].train.avg_rel_error, (*a)[0].train.avg_rel_error - 0.005);
  const double e7 = (*a)[0].heldout.avg_rel_error;
  const double e6 = (*b)[0].heldout.avg_rel_error;
  EXPECT_NEAR(e6, 0.1123, 0.001);
  EXPECT_NEAR(e7, 0.1108, 0.001);
  EXPECT_LT(e6, e7 + 0.01);
}

}  // namespace
}  // namespace macrocal::ranging
