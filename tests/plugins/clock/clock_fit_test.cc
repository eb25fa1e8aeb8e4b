// Clock fits against simulation truth, an independent solver and closed
// forms: recovery within the analytic noise level, the gauge (no trivial
// zero solution), the exact receptions→pairs reduction, joint vs reference.
#include "clock/clock_fit.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iomanip>
#include <numeric>

#include "clock/clock_comparison.h"
#include "clock/clock_simulator.h"

namespace macrocal::clock {
namespace {

struct Problem {
  ClockSimulation sim;
  std::unique_ptr<ClockModel> model;
  std::vector<int64_t> centres;
  ClockPairs pairs;
};

Problem Make(const ClockSimulationOptions& o, bool skew = true) {
  Problem p;
  Result<ClockSimulation> sim = SimulateClocks(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  p.sim = std::move(sim).value();
  auto model = BuildClockModel({{"skew", skew}}, p.sim.receptions);
  EXPECT_TRUE(model.ok()) << model.status().message();
  p.model = std::move(model).value();
  p.centres = *p.model->CentresFor(p.sim.receptions.receivers);
  p.pairs = ReceptionsToPairs(p.sim.receptions, p.centres);
  return p;
}

// True parameters of clock i relative to clock r (r's clock taken as global
// time): rate ratio and the correction at i's centre, in the model's terms.
struct Relative {
  double skew_ppm;
  double offset_ns;
};
Relative TrueRelative(const Problem& p, int i, int r) {
  const long double ri = 1 + 1e-6L * p.sim.skew_ppm[i];
  const long double rr = 1 + 1e-6L * p.sim.skew_ppm[r];
  const long double c = static_cast<long double>(p.centres[i]);
  // Global true time at i's local c, then into r's local time.
  const long double g = p.sim.offset_ns[i] + ri * c;
  const long double local_r = (g - p.sim.offset_ns[r]) / rr;
  return {static_cast<double>((ri / rr - 1) * 1e6L),
          static_cast<double>(local_r - c)};
}

ClockSimulationOptions OneDomain() {
  ClockSimulationOptions o;
  o.clocks = 12;
  o.broadcasters = 1;
  o.range = 10;  // everybody hears everything
  o.events = 80;
  o.jitter_ns = 40;
  o.seed = 3;
  return o;
}

TEST(ClockFit, JointRecoversOffsetsAndSkewsWithinTheNoiseLevel) {
  Problem p = Make(OneDomain());
  ClockFitOptions fo;
  fo.gauge = GaugePolicy::kReference;
  fo.reference = "c0";
  Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  ASSERT_EQ(fit->components.size(), 1u);
  EXPECT_EQ(fit->components[0].reference, "c0");
  const double sigma = p.sim.options.jitter_ns;
  const int m = p.sim.options.events;
  for (int i = 1; i < p.sim.options.clocks; ++i) {
    const Relative truth = TrueRelative(p, i, 0);
    // Analytic: relative to the reference, each offset is a difference of two
    // means of m readings (variance ≈ 2σ²/m, less with more clocks) and each
    // skew a difference of two slopes (variance ≈ 2σ²/Sxx).
    double sxx = 0, mean = 0;
    std::vector<double> tau;
    const Receptions& r = p.sim.receptions;
    for (int64_t k = 0; k < r.size(); ++k) {
      if (r.receiver[k] == i) tau.push_back(r.time[k].Minus(p.centres[i]));
    }
    for (double t : tau) mean += t / static_cast<double>(tau.size());
    for (double t : tau) sxx += (t - mean) * (t - mean);
    const double sd_skew_ppm = std::sqrt(2 * sigma * sigma / sxx) * 1e6;
    // The offset at the centre also carries the skew error times the gap
    // between the centre and the mean local time.
    const double sd_offset =
        std::sqrt(2 * sigma * sigma / m) + std::abs(mean) * sd_skew_ppm * 1e-6;
    EXPECT_NEAR(fit->values.value(i, ClockModel::kSkew), truth.skew_ppm,
                5 * sd_skew_ppm)
        << "clock " << i;
    EXPECT_NEAR(fit->values.value(i, ClockModel::kOffset), truth.offset_ns,
                5 * sd_offset)
        << "clock " << i;
    // Not a trivial solution: the skews are the simulated tens of ppm.
    EXPECT_GT(fit->values.value(i, ClockModel::kSkew), -1000);
  }
  EXPECT_LT(fit->rms_residual, 2 * sigma);
  EXPECT_GT(fit->rms_residual, 0.3 * sigma);
}

TEST(ClockFit, JointRecoversOffsetsAndSkewsWithinTheReportedUncertainty) {
  // Over 30 simulations of one domain, the truth relative to the reference
  // clock lies inside value ± 1.96 σ (σ as reported) about 95 % of the time.
  int64_t inside = 0, total = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    ClockSimulationOptions o = OneDomain();
    o.seed = seed;
    Problem p = Make(o);
    ClockFitOptions fo;
    fo.gauge = GaugePolicy::kReference;
    fo.reference = "c0";
    Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    ASSERT_FALSE(fit->sigma.empty()) << fit->sigma_note;
    EXPECT_EQ(fit->Sigma(0, ClockModel::kSkew), 0.0) << "pinned reference";
    for (int i = 1; i < o.clocks; ++i) {
      const Relative truth = TrueRelative(p, i, 0);
      const double es =
          fit->values.value(i, ClockModel::kSkew) - truth.skew_ppm;
      const double eo =
          fit->values.value(i, ClockModel::kOffset) - truth.offset_ns;
      inside += std::abs(es) <= 1.96 * fit->Sigma(i, ClockModel::kSkew);
      inside += std::abs(eo) <= 1.96 * fit->Sigma(i, ClockModel::kOffset);
      total += 2;
    }
  }
  const double coverage =
      static_cast<double>(inside) / static_cast<double>(total);
  EXPECT_NEAR(coverage, 0.95, 0.035) << inside << " of " << total;
}

TEST(ClockFit, MeanGaugeUncertaintyCoversTheNormalisedTruth) {
  // The truth relative to c0, mapped by the model into the mean-of-clocks
  // gauge, must lie inside value ± 1.96 σ about 95 % of the time.
  int64_t inside = 0, total = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    ClockSimulationOptions o = OneDomain();
    o.seed = seed;
    Problem p = Make(o);
    ClockFitOptions fo;  // sum-to-zero: the mean of the clocks
    Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    ASSERT_FALSE(fit->sigma.empty()) << fit->sigma_note;
    ParameterValues truth(o.clocks, {0.0, 0.0});
    for (int i = 0; i < o.clocks; ++i) {
      const Relative r = TrueRelative(p, i, 0);
      truth.value(i, ClockModel::kSkew) = i == 0 ? 0.0 : r.skew_ppm;
      truth.value(i, ClockModel::kOffset) = i == 0 ? 0.0 : r.offset_ns;
      truth.set_status(i, ClockModel::kSkew, ParameterStatus::kEstimated);
      truth.set_status(i, ClockModel::kOffset, ParameterStatus::kEstimated);
    }
    std::vector<int32_t> all(o.clocks);
    std::iota(all.begin(), all.end(), 0);
    p.model->NormalizeGauge(all, &truth);
    for (int i = 0; i < o.clocks; ++i) {
      for (int slot : {ClockModel::kOffset, ClockModel::kSkew}) {
        const double sigma = fit->Sigma(i, slot);
        ASSERT_GT(sigma, 0.0) << "clock " << i << " slot " << slot;
        inside += std::abs(fit->values.value(i, slot) - truth.value(i, slot)) <=
                  1.96 * sigma;
        ++total;
      }
    }
  }
  const double coverage =
      static_cast<double>(inside) / static_cast<double>(total);
  EXPECT_NEAR(coverage, 0.95, 0.035) << inside << " of " << total;
}

TEST(ClockFit, MeanGaugeIsTheMeanOfTheClocksAndPredictsTheSame) {
  Problem p = Make(OneDomain());
  ClockFitOptions ref;
  ref.gauge = GaugePolicy::kReference;
  Result<ClockFit> a = FitClocks(*p.model, p.pairs, ref);
  Result<ClockFit> b = FitClocks(*p.model, p.pairs, {});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(b->components[0].reference.empty());
  EXPECT_EQ(b->components[0].directions.size(), 2u);
  double skew_sum = 0;
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    skew_sum += b->values.value(i, ClockModel::kSkew);
    EXPECT_EQ(b->values.status(i, ClockModel::kSkew),
              ParameterStatus::kEstimated);
  }
  EXPECT_NEAR(skew_sum, 0, 1e-6);
  // Pair predictions are gauge-invariant up to the overall rate
  // (residuals scale with β = 1 + O(ppm)).
  const auto ea = p.model->Calibrate(p.pairs.pairs, a->values);
  const auto eb = p.model->Calibrate(p.pairs.pairs, b->values);
  for (size_t k = 0; k < ea.size(); ++k) {
    EXPECT_NEAR(ea[k], eb[k], 1e-3 * (1 + std::abs(ea[k])));
  }
  // Mean correction zero at any time: Σ_i (offset_i + skew_i·(t − c_i)) = 0.
  for (int64_t t : {p.centres[0], p.centres[0] + 30000000000}) {
    double sum = 0;
    for (int i = 0; i < p.sim.options.clocks; ++i) {
      sum += b->values.value(i, ClockModel::kOffset) +
             1e-6 * b->values.value(i, ClockModel::kSkew) *
                 static_cast<double>(t - p.centres[i]);
    }
    EXPECT_NEAR(sum / p.sim.options.clocks, 0, 1e-4);
  }
  EXPECT_EQ(a->values.status(a->values.num_devices() > 0
                                 ? p.sim.receptions.receivers.Find(
                                       a->components[0].reference)
                                 : 0,
                             ClockModel::kSkew),
            ParameterStatus::kGaugeFixed);
}

TEST(ClockFit, WithoutTheScaleGaugeLeastSquaresWouldStopEveryClock) {
  // The homogeneous system is solved exactly by skew = −1e6 ppm, offset =
  // −(centre difference): prove it, so that the pin is what prevents it.
  Problem p = Make(OneDomain());
  ParameterValues trivial = DefaultValues(*p.model, p.sim.options.clocks);
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    trivial.value(i, ClockModel::kSkew) = -1e6;
    trivial.value(i, ClockModel::kOffset) =
        -static_cast<double>(p.centres[i] - p.centres[0]);
  }
  for (double e : p.model->Calibrate(p.pairs.pairs, trivial)) {
    EXPECT_NEAR(e, 0, 1e-3);
  }
  Result<ClockFit> fit = FitClocks(*p.model, p.pairs, {});
  ASSERT_TRUE(fit.ok());
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    EXPECT_LT(std::abs(fit->values.value(i, ClockModel::kSkew)), 200);
  }
}

TEST(ClockFit, PairReductionEqualsTheEventLeastSquaresWithEventTimes) {
  // Independent dense solve with every event's global time as an unknown:
  // unknowns o_1..o_{n-1}, s_1..s_{n-1} (clock 0 is the reference), T_e;
  // rows  T_e − (t_ie − c_i) − o_i − s_i·1e-6·τ_ie = c_i − C  per reception.
  ClockSimulationOptions o;
  o.clocks = 6;
  o.broadcasters = 2;
  o.events = 15;
  o.jitter_ns = 30;
  o.seed = 11;
  Problem p = Make(o);
  const Receptions& r = p.sim.receptions;
  const int n = o.clocks;
  const int ne = r.num_events();
  const int cols = 2 * (n - 1) + ne;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(r.size(), cols);
  Eigen::VectorXd b(r.size());
  for (int64_t k = 0; k < r.size(); ++k) {
    const int i = r.receiver[k];
    const double tau = r.time[k].Minus(p.centres[i]);
    // global = c_i + τ + o_i + s_i·1e-6·τ, relative to C = c_0.
    a(k, 2 * (n - 1) + r.event[k]) = 1;
    if (i > 0) {
      a(k, i - 1) = -1;
      a(k, n - 1 + i - 1) = -1e-6 * tau;
    }
    b(k) = static_cast<double>(p.centres[i] - p.centres[0]) + tau;
  }
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
  ClockFitOptions fo;
  fo.gauge = GaugePolicy::kReference;
  fo.reference = "c0";
  Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  for (int i = 1; i < n; ++i) {
    EXPECT_NEAR(fit->values.value(i, ClockModel::kOffset), x(i - 1), 1e-4);
    EXPECT_NEAR(fit->values.value(i, ClockModel::kSkew), x(n - 1 + i - 1),
                1e-6);
  }
}

TEST(ClockFit, OffsetOnlyClocks) {
  ClockSimulationOptions o = OneDomain();
  o.skew_sd_ppm = 0;
  Problem p = Make(o, /*skew=*/false);
  ClockFitOptions fo;
  fo.gauge = GaugePolicy::kReference;
  fo.reference = "c0";
  for (Strategy s : {Strategy::kJoint, Strategy::kReference}) {
    fo.strategy = s;
    Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    EXPECT_EQ(fit->components[0].directions.size(), 1u);
    const double sd = std::sqrt(2.0 / o.events) * o.jitter_ns;
    for (int i = 1; i < o.clocks; ++i) {
      EXPECT_EQ(fit->values.status(i, ClockModel::kSkew),
                ParameterStatus::kFixed);
      EXPECT_NEAR(fit->values.value(i, ClockModel::kOffset),
                  TrueRelative(p, i, 0).offset_ns, 5 * sd)
          << ToString(s) << " clock " << i;
    }
  }
}

TEST(ClockFit, ReferenceStrategyIsClassicRbsOnOneDomain) {
  // Two clocks: the chained pairwise regression is the joint fit.
  ClockSimulationOptions o = OneDomain();
  o.clocks = 2;
  Problem p = Make(o);
  ClockFitOptions fo;
  fo.gauge = GaugePolicy::kReference;
  fo.reference = "c0";
  Result<ClockFit> joint = FitClocks(*p.model, p.pairs, fo);
  fo.strategy = Strategy::kReference;
  Result<ClockFit> rbs = FitClocks(*p.model, p.pairs, fo);
  ASSERT_TRUE(joint.ok() && rbs.ok());
  EXPECT_NEAR(rbs->values.value(1, ClockModel::kOffset),
              joint->values.value(1, ClockModel::kOffset), 1e-4);
  EXPECT_NEAR(rbs->values.value(1, ClockModel::kSkew),
              joint->values.value(1, ClockModel::kSkew), 1e-6);
}

// The default simulation (24 clocks, 4 domains, seed 1) plus a clock c99
// that hears one event, with c0: its skew cannot be separated from its
// offset and is held (the reliability issue's reproducer).
Problem WithSingleReceptionClock() {
  Problem p;
  ClockSimulationOptions o;
  o.seed = 1;
  Result<ClockSimulation> sim = SimulateClocks(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  p.sim = std::move(sim).value();
  Receptions& r = p.sim.receptions;
  int64_t first_c0 = 0;
  while (r.receiver[first_c0] != 0) ++first_c0;
  const int32_t zz = r.num_events();
  r.event_names.push_back("zz");
  const int32_t c99 = r.receivers.Intern("c99");
  for (const auto& [clock, late] :
       {std::pair<int32_t, int64_t>{0, 0}, {c99, 436}}) {
    r.event.push_back(zz);
    r.receiver.push_back(clock);
    ExactNumber t = r.time[first_c0];
    t.whole += late;
    r.time.push_back(t);
    r.truth.push_back(r.truth[first_c0]);
    r.input_row.push_back(r.size());
  }
  auto model = BuildClockModel({{"skew", true}}, r);
  EXPECT_TRUE(model.ok()) << model.status().message();
  p.model = std::move(model).value();
  p.centres = *p.model->CentresFor(r.receivers);
  p.pairs = ReceptionsToPairs(r, p.centres);
  return p;
}

TEST(ClockFit, HeldSkewIsReportedAtItsHeldValueInEveryGauge) {
  Problem p = WithSingleReceptionClock();
  const int32_t c99 = p.sim.receptions.receivers.Find("c99");
  for (Strategy strategy : {Strategy::kJoint, Strategy::kReference}) {
    for (GaugePolicy gauge :
         {GaugePolicy::kSumToZero, GaugePolicy::kReference}) {
      SCOPED_TRACE(std::string(ToString(strategy)) + " " + ToString(gauge));
      ClockFitOptions fo;
      fo.strategy = strategy;
      fo.gauge = gauge;
      Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
      ASSERT_TRUE(fit.ok()) << fit.status().message();
      EXPECT_EQ(fit->values.status(c99, ClockModel::kSkew),
                ParameterStatus::kHeld);
      EXPECT_EQ(fit->values.value(c99, ClockModel::kSkew), 0.0);
      bool noted = false;
      for (const std::string& n : fit->notes) {
        noted |= n.find(strategy == Strategy::kJoint
                            ? "skew[c99] is held at 0"
                            : "skew held at 0 (c99)") != std::string::npos;
      }
      EXPECT_TRUE(noted);
      if (strategy == Strategy::kJoint) {
        // No standard error for a convention; an honest one for the offset
        // (about √2 × the 50 ns jitter: one pair with c0).
        EXPECT_FALSE(fit->Sigma(c99, ClockModel::kSkew) > 0);
        EXPECT_GT(fit->Sigma(c99, ClockModel::kOffset), 60);
        EXPECT_LT(fit->Sigma(c99, ClockModel::kOffset), 120);
      }
      // Its one pair is still fitted exactly: holding the skew there moved
      // the offset along the direction the data cannot see.
      const std::vector<double> e =
          p.model->Calibrate(p.pairs.pairs, fit->values);
      for (int64_t i = 0; i < p.pairs.pairs.size(); ++i) {
        if (p.pairs.pairs.target[i] == c99 || p.pairs.pairs.source[i] == c99) {
          EXPECT_NEAR(e[i], 0, 1e-6);
        }
      }
    }
  }
}

TEST(ClockFit, MeanGaugeDoesNotDependOnTheClockTheScaleWasPinnedAt) {
  // Under sum-to-zero the core pins the scale at a reference clock and the
  // model maps the result to the mean of the clocks: the answer must not
  // depend on that internal choice, held clocks included.
  Problem p = WithSingleReceptionClock();
  std::vector<ClockFit> fits;
  for (const char* pin : {"c0", "c5", "c21"}) {
    ClockFitOptions fo;
    fo.reference = pin;
    Result<ClockFit> fit = FitClocks(*p.model, p.pairs, fo);
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    fits.push_back(std::move(fit).value());
  }
  for (size_t k = 1; k < fits.size(); ++k) {
    for (int32_t d = 0; d < p.sim.receptions.receivers.size(); ++d) {
      const std::string& name = p.sim.receptions.receivers.name(d);
      EXPECT_NEAR(fits[k].values.value(d, ClockModel::kOffset),
                  fits[0].values.value(d, ClockModel::kOffset), 1e-3)
          << name;
      EXPECT_NEAR(fits[k].values.value(d, ClockModel::kSkew),
                  fits[0].values.value(d, ClockModel::kSkew), 1e-8)
          << name;
    }
  }
}

TEST(ClockFit, MeanGaugeIsTheMeanOfTheClocksWhoseSkewIsEstimated) {
  Problem p = WithSingleReceptionClock();
  Result<ClockFit> fit = FitClocks(*p.model, p.pairs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const int32_t n = p.sim.receptions.receivers.size();
  double skew_sum = 0;
  int estimated = 0;
  for (int32_t d = 0; d < n; ++d) {
    if (fit->values.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) {
      continue;
    }
    skew_sum += fit->values.value(d, ClockModel::kSkew);
    ++estimated;
  }
  EXPECT_EQ(estimated, n - 1);
  EXPECT_NEAR(skew_sum, 0, 1e-6);
  for (int64_t t : {p.centres[0], p.centres[0] + 30000000000}) {
    double sum = 0;
    for (int32_t d = 0; d < n; ++d) {
      if (fit->values.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) {
        continue;
      }
      sum += fit->values.value(d, ClockModel::kOffset) +
             1e-6 * fit->values.value(d, ClockModel::kSkew) *
                 static_cast<double>(t - p.centres[d]);
    }
    EXPECT_NEAR(sum / estimated, 0, 1e-4);
  }
}

TEST(ClockFit, UserHoldsKeepTheirValuesUnderTheMeanGauge) {
  // Holds through the core's options: a held skew fixes the scale (no
  // pin besides it), a held offset keeps the scale at the reference clock;
  // either way the value held is the value reported, and the fit is the
  // reference-gauge fit moved along the gauge orbit (same residuals).
  Problem p = WithSingleReceptionClock();
  const int32_t c3 = p.sim.receptions.receivers.Find("c3");
  CalibrationOptions ref;
  ref.uncertainty = UncertaintyMode::kOff;
  ref.gauge = GaugePolicy::kReference;
  ref.reference = "c3";
  Result<CalibrationResult> base = Calibrate(*p.model, p.pairs.pairs, ref);
  ASSERT_TRUE(base.ok()) << base.status().message();
  for (int slot : {ClockModel::kSkew, ClockModel::kOffset}) {
    SCOPED_TRACE(slot == ClockModel::kSkew ? "skew" : "offset");
    CalibrationOptions o;
    o.uncertainty = UncertaintyMode::kOff;
    o.hold = {{"c3", slot == ClockModel::kSkew ? "skew" : "offset", 2.0}};
    Result<CalibrationResult> r = Calibrate(*p.model, p.pairs.pairs, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->values.status(c3, slot), ParameterStatus::kAnchored);
    EXPECT_EQ(r->values.value(c3, slot), 2.0);
    // χ² scales with the square of the overall rate, here within ~10 ppm
    // of c3's; pinning the scale on top of a held skew would misfit by ms.
    EXPECT_NEAR(r->statistics.chi2, base->statistics.chi2,
                1e-4 * base->statistics.chi2);
    EXPECT_EQ(r->statistics.gauge_constraints, 1);
    if (slot == ClockModel::kSkew) {  // rates relative to c3's as in `base`
      for (int32_t d = 0; d < p.sim.receptions.receivers.size(); ++d) {
        if (r->values.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) {
          continue;
        }
        const double ratio = (1 + 1e-6 * r->values.value(d, slot)) /
                             (1 + 1e-6 * r->values.value(c3, slot));
        EXPECT_NEAR(ratio, 1 + 1e-6 * base->values.value(d, slot), 1e-12) << d;
      }
    } else {
      bool noted = false;
      for (const std::string& n : r->notes) {
        noted |= n.find("scale gauge stays at the reference device") !=
                 std::string::npos;
      }
      EXPECT_TRUE(noted);
    }
  }
}

// The receptions written as CSV (times exactly to 1e-4) and read back.
Result<Receptions> RoundTrip(const ClockSimulation& sim) {
  Result<CsvTable> t = CsvTable::Parse(SimulationToCsv(sim), "clk.csv");
  if (!t.ok()) return t.status();
  return ReadReceptions(*t);
}

TEST(ClockFit, TimesShiftedBy1p7e18NanosecondsGiveTheSameParameters) {
  // Unix-epoch nanoseconds: 19 digits, beyond a double's 2^53. Read from
  // text and fitted, they must give the parameters of the same network at
  // small times.
  constexpr int64_t kShift = 1700000000000000000;
  ClockSimulationOptions o;
  o.seed = 2;
  o.clocks = 12;
  o.broadcasters = 2;
  Result<ClockSimulation> sim = SimulateClocks(o);
  ASSERT_TRUE(sim.ok()) << sim.status().message();
  ClockSimulation shifted = *sim;
  for (ExactNumber& t : shifted.receptions.time) t.whole += kShift;
  for (ExactNumber& t : shifted.receptions.truth) t.whole += kShift;
  ASSERT_NE(SimulationToCsv(shifted).find(",17000050"), std::string::npos);
  Result<Receptions> small = RoundTrip(*sim), big = RoundTrip(shifted);
  ASSERT_TRUE(small.ok()) << small.status().message();
  ASSERT_TRUE(big.ok()) << big.status().message();
  auto model_small = BuildClockModel(nlohmann::json::object(), *small);
  auto model_big = BuildClockModel(nlohmann::json::object(), *big);
  ASSERT_TRUE(model_small.ok() && model_big.ok());
  const auto centres_small = *(*model_small)->CentresFor(small->receivers);
  const auto centres_big = *(*model_big)->CentresFor(big->receivers);
  for (size_t d = 0; d < centres_small.size(); ++d) {
    EXPECT_EQ(centres_big[d] - centres_small[d], kShift);
  }
  const ClockPairs pairs_small = ReceptionsToPairs(*small, centres_small);
  const ClockPairs pairs_big = ReceptionsToPairs(*big, centres_big);
  for (Strategy strategy : {Strategy::kJoint, Strategy::kReference}) {
    for (GaugePolicy gauge :
         {GaugePolicy::kSumToZero, GaugePolicy::kReference}) {
      SCOPED_TRACE(std::string(ToString(strategy)) + " " + ToString(gauge));
      ClockFitOptions fo;
      fo.strategy = strategy;
      fo.gauge = gauge;
      Result<ClockFit> a = FitClocks(**model_small, pairs_small, fo);
      Result<ClockFit> b = FitClocks(**model_big, pairs_big, fo);
      ASSERT_TRUE(a.ok() && b.ok());
      for (int32_t d = 0; d < small->receivers.size(); ++d) {
        for (int slot : {ClockModel::kOffset, ClockModel::kSkew}) {
          const double x = a->values.value(d, slot);
          EXPECT_NEAR(b->values.value(d, slot), x,
                      1e-9 * std::max(1.0, std::abs(x)))
              << d << " " << slot;
        }
      }
      EXPECT_NEAR(b->rms_residual, a->rms_residual, 1e-9 * a->rms_residual);
    }
  }
  // And against the truth: the offsets are the simulated ms, not rounding.
  Result<ClockFit> fit = FitClocks(**model_big, pairs_big, {});
  ASSERT_TRUE(fit.ok());
  EXPECT_LT(fit->rms_residual, 2 * o.jitter_ns);
}

// RMS over the clocks of the error of the relative offset (at each clock's
// centre, clock c0 as global time) against the truth.
double OffsetErrorRms(const Problem& p, const ClockFit& fit) {
  double sum = 0;
  for (int i = 1; i < p.sim.options.clocks; ++i) {
    const double e = fit.values.value(i, ClockModel::kOffset) -
                     TrueRelative(p, i, 0).offset_ns;
    sum += e * e;
  }
  return std::sqrt(sum / (p.sim.options.clocks - 1));
}

TEST(ClockCompare, JointNoWorseOnOneDomainAndBetterOnMultiHop) {
  ClockSimulationOptions single = OneDomain();
  ClockSimulationOptions multi;  // 5 domains on a line, gateways between
  multi.clocks = 30;
  multi.broadcasters = 5;
  multi.events = 40;
  multi.jitter_ns = 50;
  multi.seed = 4;
  for (const auto& o : {single, multi}) {
    Problem p = Make(o);
    // Held-out broadcasts: the synchronisation error of pairs.
    Result<ClockComparison> c =
        CompareClockStrategies(*p.model, p.sim.receptions, {});
    ASSERT_TRUE(c.ok()) << c.status().message();
    ASSERT_EQ(c->strategies.size(), 3u);
    const StrategyComparison& none = c->strategies[0];
    const StrategyComparison& rbs = c->strategies[1];
    const StrategyComparison& joint = c->strategies[2];
    EXPECT_GT(none.heldout.rms, 100 * rbs.heldout.rms) << "ms offsets";
    ASSERT_TRUE(rbs.ok && joint.ok) << rbs.message << joint.message;
    EXPECT_EQ(joint.heldout.evaluated, joint.heldout.total);
    EXPECT_LE(joint.heldout.rms, rbs.heldout.rms * 1.0001);
    EXPECT_LE(joint.truth_rms, rbs.truth_rms * 1.0001);
    // Pairwise error of perfectly synchronised clocks is √2·σ per pair.
    EXPECT_GT(joint.heldout.rms, 1.2 * o.jitter_ns);
    EXPECT_LT(joint.heldout.rms, 2.0 * o.jitter_ns);
    // The parameters themselves against the truth, all events fitted.
    ClockFitOptions fo;
    fo.gauge = GaugePolicy::kReference;
    fo.reference = "c0";
    Result<ClockFit> jf = FitClocks(*p.model, p.pairs, fo);
    fo.strategy = Strategy::kReference;
    Result<ClockFit> rf = FitClocks(*p.model, p.pairs, fo);
    ASSERT_TRUE(jf.ok() && rf.ok());
    const double ej = OffsetErrorRms(p, *jf), er = OffsetErrorRms(p, *rf);
    // One complete domain: a balanced two-way layout, where the joint
    // estimate of clock differences is the pairwise mean difference.
    EXPECT_LE(ej, er * (1 + 1e-6))
        << std::setprecision(12) << ej << " vs " << er;
    if (o.broadcasters > 1) {
      EXPECT_LT(ej, 0.7 * er)
          << "multi-hop: joint " << ej << " ns, reference " << er << " ns";
    }
  }
}

TEST(ClockCompare, SummaryPercentileAndMean) {
  std::vector<double> e;
  for (int i = 1; i <= 100; ++i) e.push_back(i % 2 ? i : -i);
  e.push_back(std::nan(""));
  const SyncErrorSummary s = Summarize(e);
  EXPECT_EQ(s.evaluated, 100);
  EXPECT_EQ(s.total, 101);
  EXPECT_DOUBLE_EQ(s.mean_abs, 50.5);
  EXPECT_DOUBLE_EQ(s.p95, 95);
  EXPECT_DOUBLE_EQ(s.max_abs, 100);
  EXPECT_NEAR(s.rms, std::sqrt(338350.0 / 100), 1e-12);
}

}  // namespace
}  // namespace macrocal::clock
