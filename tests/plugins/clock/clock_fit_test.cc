// Clock fits through the event core against simulation truth, an
// independent solver and closed forms: recovery within the analytic noise
// level and the reported uncertainty, the gauge (no trivial zero solution,
// the mean of the clocks), joint against chained reference broadcasts, and
// 19-digit timestamps without loss.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iomanip>
#include <numeric>

#include "clock/clock_model.h"
#include "clock/clock_simulator.h"
#include "macrocal/event_comparison.h"
#include "macrocal/event_fit.h"

namespace macrocal::clock {
namespace {

// The clock model completed from the data (every clock's centre).
std::unique_ptr<EventModel> BuildModel(const nlohmann::json& options,
                                       const EventObservations& obs) {
  Result<std::unique_ptr<EventModel>> bare = ClockModel::Create(options);
  EXPECT_TRUE(bare.ok()) << bare.status().message();
  Result<nlohmann::json> filled = (*bare)->OptionsFromData(obs);
  EXPECT_TRUE(filled.ok()) << filled.status().message();
  Result<std::unique_ptr<EventModel>> model = ClockModel::Create(*filled);
  EXPECT_TRUE(model.ok()) << model.status().message();
  return std::move(model).value();
}

struct Problem {
  ClockSimulation sim;
  std::unique_ptr<EventModel> model;
  std::vector<int64_t> centres;
  const ClockModel& clock() const {
    return static_cast<const ClockModel&>(*model);
  }
  const EventObservations& obs() const { return sim.receptions; }
};

void Complete(Problem* p, bool skew) {
  p->model = BuildModel({{"skew", skew}}, p->sim.receptions);
  p->centres = *p->clock().CentresFor(p->sim.receptions.devices);
}

Problem Make(const ClockSimulationOptions& o, bool skew = true) {
  Problem p;
  Result<ClockSimulation> sim = SimulateClocks(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  p.sim = std::move(sim).value();
  Complete(&p, skew);
  return p;
}

CalibrationOptions Options(Method method, GaugePolicy gauge,
                           const std::string& reference = "") {
  CalibrationOptions o;
  o.method = method;
  o.gauge = gauge;
  o.reference = reference;
  return o;
}

CalibrationOptions ReferenceC0(Method method = Method::kJoint) {
  return Options(method, GaugePolicy::kReference, "c0");
}

Result<EventFitResult> Fit(const Problem& p, const CalibrationOptions& o) {
  return CalibrateEvents(*p.model, p.obs(), o);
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

// The largest disagreement of the calibrated readings of one event.
double WorstEventSpread(const Problem& p, const ParameterValues& values) {
  const std::vector<std::optional<ExactNumber>> t =
      CalibrateReadings(*p.model, p.obs(), values);
  double worst = 0;
  for (const std::vector<int64_t>& readings : p.obs().ByEvent()) {
    for (int64_t k : readings) {
      if (!t[k] || !t[readings[0]]) continue;
      worst = std::max(worst, std::abs(t[k]->Minus(*t[readings[0]])));
    }
  }
  return worst;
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
  Result<EventFitResult> fit = Fit(p, ReferenceC0());
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const CalibrationResult& c = fit->calibration;
  ASSERT_EQ(c.gauge.size(), 1u);
  EXPECT_EQ(c.gauge[0].reference, "c0");
  const double sigma = p.sim.options.jitter_ns;
  const int m = p.sim.options.events;
  for (int i = 1; i < p.sim.options.clocks; ++i) {
    const Relative truth = TrueRelative(p, i, 0);
    // Analytic: relative to the reference, each offset is a difference of two
    // means of m readings (variance ≈ 2σ²/m, less with more clocks) and each
    // skew a difference of two slopes (variance ≈ 2σ²/Sxx).
    double sxx = 0, mean = 0;
    std::vector<double> tau;
    for (int64_t k = 0; k < p.obs().size(); ++k) {
      if (p.obs().device[k] == i) {
        tau.push_back(p.obs().value[k].Minus(p.centres[i]));
      }
    }
    for (double t : tau) mean += t / static_cast<double>(tau.size());
    for (double t : tau) sxx += (t - mean) * (t - mean);
    const double sd_skew_ppm = std::sqrt(2 * sigma * sigma / sxx) * 1e6;
    // The offset at the centre also carries the skew error times the gap
    // between the centre and the mean local time.
    const double sd_offset =
        std::sqrt(2 * sigma * sigma / m) + std::abs(mean) * sd_skew_ppm * 1e-6;
    EXPECT_NEAR(c.values.value(i, ClockModel::kSkew), truth.skew_ppm,
                5 * sd_skew_ppm)
        << "clock " << i;
    EXPECT_NEAR(c.values.value(i, ClockModel::kOffset), truth.offset_ns,
                5 * sd_offset)
        << "clock " << i;
  }
  // Per-reading residuals about each broadcast's estimated time: the
  // jitter, less the event's and the clocks' share of the degrees of
  // freedom (dof = readings − events − unknowns).
  const int64_t readings = p.obs().size();
  EXPECT_EQ(fit->readings_used, readings);
  EXPECT_EQ(fit->events_used, m);
  EXPECT_EQ(c.statistics.degrees_of_freedom,
            readings - m - 2 * (p.sim.options.clocks - 1));
  EXPECT_NEAR(
      c.statistics.chi2 / static_cast<double>(c.statistics.degrees_of_freedom),
      sigma * sigma, 0.2 * sigma * sigma);
}

TEST(ClockFit, JointRecoversOffsetsAndSkewsWithinTheReportedUncertainty) {
  // Over 30 simulations of one domain, the truth relative to the reference
  // clock lies inside value ± 1.96 σ (σ as reported) about 95 % of the time.
  int64_t inside = 0, total = 0;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    ClockSimulationOptions o = OneDomain();
    o.seed = seed;
    Problem p = Make(o);
    Result<EventFitResult> fit = Fit(p, ReferenceC0());
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    const CalibrationResult& c = fit->calibration;
    ASSERT_TRUE(c.uncertainty.available) << c.uncertainty.skipped_because;
    EXPECT_EQ(c.uncertainty.Sigma(0, ClockModel::kSkew), 0.0)
        << "pinned reference";
    for (int i = 1; i < o.clocks; ++i) {
      const Relative truth = TrueRelative(p, i, 0);
      const double es = c.values.value(i, ClockModel::kSkew) - truth.skew_ppm;
      const double eo =
          c.values.value(i, ClockModel::kOffset) - truth.offset_ns;
      inside +=
          std::abs(es) <= 1.96 * c.uncertainty.Sigma(i, ClockModel::kSkew);
      inside +=
          std::abs(eo) <= 1.96 * c.uncertainty.Sigma(i, ClockModel::kOffset);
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
    Result<EventFitResult> fit =
        Fit(p, Options(Method::kJoint, GaugePolicy::kSumToZero));
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    const CalibrationResult& c = fit->calibration;
    ASSERT_TRUE(c.uncertainty.available) << c.uncertainty.skipped_because;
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
    p.model->NormalizeGauge(p.obs().devices, all, &truth);
    for (int i = 0; i < o.clocks; ++i) {
      for (int slot : {ClockModel::kOffset, ClockModel::kSkew}) {
        const double sigma = c.uncertainty.Sigma(i, slot);
        ASSERT_GT(sigma, 0.0) << "clock " << i << " slot " << slot;
        inside += std::abs(c.values.value(i, slot) - truth.value(i, slot)) <=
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
  Result<EventFitResult> a =
      Fit(p, Options(Method::kJoint, GaugePolicy::kReference));
  Result<EventFitResult> b =
      Fit(p, Options(Method::kJoint, GaugePolicy::kSumToZero));
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  const ParameterValues& va = a->calibration.values;
  const ParameterValues& vb = b->calibration.values;
  EXPECT_TRUE(b->calibration.gauge[0].reference.empty());
  EXPECT_EQ(b->calibration.gauge[0].directions.size(), 2u);
  double skew_sum = 0;
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    skew_sum += vb.value(i, ClockModel::kSkew);
    EXPECT_EQ(vb.status(i, ClockModel::kSkew), ParameterStatus::kEstimated);
  }
  EXPECT_NEAR(skew_sum, 0, 1e-6);
  // Residuals are gauge-invariant up to the overall rate (they scale with
  // β = 1 + O(ppm)).
  ASSERT_EQ(a->residual.size(), b->residual.size());
  for (size_t k = 0; k < a->residual.size(); ++k) {
    EXPECT_NEAR(a->residual[k], b->residual[k],
                1e-3 * (1 + std::abs(a->residual[k])));
  }
  // Mean correction zero at any time: Σ_i (offset_i + skew_i·(t − c_i)) = 0.
  for (int64_t t : {p.centres[0], p.centres[0] + 30000000000}) {
    double sum = 0;
    for (int i = 0; i < p.sim.options.clocks; ++i) {
      sum += vb.value(i, ClockModel::kOffset) +
             1e-6 * vb.value(i, ClockModel::kSkew) *
                 static_cast<double>(t - p.centres[i]);
    }
    EXPECT_NEAR(sum / p.sim.options.clocks, 0, 1e-4);
  }
  const int32_t ref = p.obs().devices.Find(a->calibration.gauge[0].reference);
  ASSERT_GE(ref, 0);
  EXPECT_EQ(va.status(ref, ClockModel::kSkew), ParameterStatus::kGaugeFixed);
}

TEST(ClockFit, WithoutTheScaleGaugeLeastSquaresWouldStopEveryClock) {
  // The homogeneous system is solved exactly by skew = −1e6 ppm, offset =
  // −(centre difference): prove it, so that the pin is what prevents it.
  Problem p = Make(OneDomain());
  ParameterValues trivial(p.sim.options.clocks, {0.0, 0.0});
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    trivial.value(i, ClockModel::kSkew) = -1e6;
    trivial.value(i, ClockModel::kOffset) =
        -static_cast<double>(p.centres[i] - p.centres[0]);
    trivial.set_status(i, ClockModel::kSkew, ParameterStatus::kEstimated);
    trivial.set_status(i, ClockModel::kOffset, ParameterStatus::kEstimated);
  }
  EXPECT_LT(WorstEventSpread(p, trivial), 1e-3);
  Result<EventFitResult> fit = Fit(p, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  for (int i = 0; i < p.sim.options.clocks; ++i) {
    EXPECT_LT(std::abs(fit->calibration.values.value(i, ClockModel::kSkew)),
              200);
  }
}

TEST(ClockFit, JointEqualsTheDenseSolveWithEveryBroadcastTimeUnknown) {
  // Independent dense solve with every event's global time as an unknown:
  // unknowns o_1..o_{n-1}, s_1..s_{n-1} (clock 0 is the reference), T_e;
  // rows  T_e − o_i − s_i·1e-6·τ_ie = (c_i − C) + τ_ie  per reception.
  ClockSimulationOptions o;
  o.clocks = 6;
  o.broadcasters = 2;
  o.events = 15;
  o.jitter_ns = 30;
  o.seed = 11;
  Problem p = Make(o);
  const EventObservations& r = p.obs();
  const int n = o.clocks;
  const int ne = r.num_events();
  const int cols = 2 * (n - 1) + ne;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(r.size(), cols);
  Eigen::VectorXd b(r.size());
  for (int64_t k = 0; k < r.size(); ++k) {
    const int i = r.device[k];
    const double tau = r.value[k].Minus(p.centres[i]);
    a(k, 2 * (n - 1) + r.event[k]) = 1;
    if (i > 0) {
      a(k, i - 1) = -1;
      a(k, n - 1 + i - 1) = -1e-6 * tau;
    }
    b(k) = static_cast<double>(p.centres[i] - p.centres[0]) + tau;
  }
  const Eigen::VectorXd x = a.colPivHouseholderQr().solve(b);
  Result<EventFitResult> fit = Fit(p, ReferenceC0());
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  for (int i = 1; i < n; ++i) {
    EXPECT_NEAR(fit->calibration.values.value(i, ClockModel::kOffset), x(i - 1),
                1e-4);
    EXPECT_NEAR(fit->calibration.values.value(i, ClockModel::kSkew),
                x(n - 1 + i - 1), 1e-6);
  }
}

TEST(ClockFit, OffsetOnlyClocks) {
  ClockSimulationOptions o = OneDomain();
  o.skew_sd_ppm = 0;
  Problem p = Make(o, /*skew=*/false);
  for (Method method : {Method::kJoint, Method::kReference}) {
    Result<EventFitResult> fit = Fit(p, ReferenceC0(method));
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    EXPECT_EQ(fit->calibration.gauge[0].directions.size(), 1u);
    const double sd = std::sqrt(2.0 / o.events) * o.jitter_ns;
    for (int i = 1; i < o.clocks; ++i) {
      EXPECT_EQ(fit->calibration.values.status(i, ClockModel::kSkew),
                ParameterStatus::kFixed);
      EXPECT_NEAR(fit->calibration.values.value(i, ClockModel::kOffset),
                  TrueRelative(p, i, 0).offset_ns, 5 * sd)
          << ToString(method) << " clock " << i;
    }
  }
}

TEST(ClockFit, ReferenceMethodIsClassicRbsOnOneDomain) {
  // Two clocks: the chained pairwise regression is the joint fit.
  ClockSimulationOptions o = OneDomain();
  o.clocks = 2;
  Problem p = Make(o);
  Result<EventFitResult> joint = Fit(p, ReferenceC0());
  Result<EventFitResult> rbs = Fit(p, ReferenceC0(Method::kReference));
  ASSERT_TRUE(joint.ok()) << joint.status().message();
  ASSERT_TRUE(rbs.ok()) << rbs.status().message();
  EXPECT_NEAR(rbs->calibration.values.value(1, ClockModel::kOffset),
              joint->calibration.values.value(1, ClockModel::kOffset), 1e-4);
  EXPECT_NEAR(rbs->calibration.values.value(1, ClockModel::kSkew),
              joint->calibration.values.value(1, ClockModel::kSkew), 1e-6);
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
  EventObservations& r = p.sim.receptions;
  int64_t first_c0 = 0;
  while (r.device[first_c0] != 0) ++first_c0;
  const int32_t zz = r.num_events();
  r.event_ids.push_back("zz");
  const int32_t c99 = r.devices.Intern("c99");
  for (const auto& [clock, late] :
       {std::pair<int32_t, int64_t>{0, 0}, {c99, 436}}) {
    r.event.push_back(zz);
    r.device.push_back(clock);
    ExactNumber t = r.value[first_c0];
    t.whole += late;
    r.value.push_back(t);
    r.truth.push_back(r.truth[first_c0]);
    r.input_row.push_back(r.size());
  }
  Complete(&p, true);
  return p;
}

bool Noted(const CalibrationResult& c, const std::string& text) {
  for (const std::string& n : c.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(ClockFit, HeldSkewIsReportedAtItsHeldValueInEveryGauge) {
  Problem p = WithSingleReceptionClock();
  const int32_t c99 = p.obs().devices.Find("c99");
  for (Method method : {Method::kJoint, Method::kReference}) {
    for (GaugePolicy gauge :
         {GaugePolicy::kSumToZero, GaugePolicy::kReference}) {
      SCOPED_TRACE(std::string(ToString(method)) + " " + ToString(gauge));
      Result<EventFitResult> fit = Fit(p, Options(method, gauge));
      ASSERT_TRUE(fit.ok()) << fit.status().message();
      const CalibrationResult& c = fit->calibration;
      EXPECT_EQ(c.values.status(c99, ClockModel::kSkew),
                ParameterStatus::kHeld);
      EXPECT_EQ(c.values.value(c99, ClockModel::kSkew), 0.0);
      EXPECT_TRUE(Noted(c, "skew[c99]")) << ::testing::PrintToString(c.notes);
      if (method == Method::kJoint) {
        // No standard error for a convention; an honest one for the offset
        // (about √2 × the 50 ns jitter: one pair with c0).
        EXPECT_FALSE(c.uncertainty.Sigma(c99, ClockModel::kSkew) > 0);
        EXPECT_GT(c.uncertainty.Sigma(c99, ClockModel::kOffset), 60);
        EXPECT_LT(c.uncertainty.Sigma(c99, ClockModel::kOffset), 120);
      }
      // Its one event is still fitted exactly: holding the skew there moved
      // the offset along the direction the data cannot see.
      const auto t = CalibrateReadings(*p.model, p.obs(), c.values);
      ASSERT_TRUE(t.back() && t[t.size() - 2]);
      EXPECT_NEAR(t.back()->Minus(*t[t.size() - 2]), 0, 1e-6);
    }
  }
}

TEST(ClockFit, MeanGaugeDoesNotDependOnTheClockTheScaleWasPinnedAt) {
  // Under sum-to-zero the core pins the scale at a reference clock and the
  // model maps the result to the mean of the clocks: the answer must not
  // depend on that internal choice, held clocks included.
  Problem p = WithSingleReceptionClock();
  std::vector<ParameterValues> fits;
  for (const char* pin : {"c0", "c5", "c21"}) {
    Result<EventFitResult> fit =
        Fit(p, Options(Method::kJoint, GaugePolicy::kSumToZero, pin));
    ASSERT_TRUE(fit.ok()) << fit.status().message();
    fits.push_back(fit->calibration.values);
  }
  for (size_t k = 1; k < fits.size(); ++k) {
    for (int32_t d = 0; d < p.obs().devices.size(); ++d) {
      const std::string& name = p.obs().devices.name(d);
      EXPECT_NEAR(fits[k].value(d, ClockModel::kOffset),
                  fits[0].value(d, ClockModel::kOffset), 1e-3)
          << name;
      EXPECT_NEAR(fits[k].value(d, ClockModel::kSkew),
                  fits[0].value(d, ClockModel::kSkew), 1e-8)
          << name;
    }
  }
}

TEST(ClockFit, MeanGaugeIsTheMeanOfTheClocksWhoseSkewIsEstimated) {
  Problem p = WithSingleReceptionClock();
  Result<EventFitResult> fit = Fit(p, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const ParameterValues& v = fit->calibration.values;
  const int32_t n = p.obs().devices.size();
  double skew_sum = 0;
  int estimated = 0;
  for (int32_t d = 0; d < n; ++d) {
    if (v.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) continue;
    skew_sum += v.value(d, ClockModel::kSkew);
    ++estimated;
  }
  EXPECT_EQ(estimated, n - 1);
  EXPECT_NEAR(skew_sum, 0, 1e-6);
  for (int64_t t : {p.centres[0], p.centres[0] + 30000000000}) {
    double sum = 0;
    for (int32_t d = 0; d < n; ++d) {
      if (v.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) continue;
      sum += v.value(d, ClockModel::kOffset) +
             1e-6 * v.value(d, ClockModel::kSkew) *
                 static_cast<double>(t - p.centres[d]);
    }
    EXPECT_NEAR(sum / estimated, 0, 1e-4);
  }
}

TEST(ClockFit, UserHoldsKeepTheirValuesUnderTheMeanGauge) {
  // A held skew fixes the scale (no pin besides it), a held offset keeps
  // the scale at the reference clock; either way the value held is the
  // value reported, and the fit is the reference-gauge fit moved along the
  // gauge orbit (the same χ² up to the overall rate).
  Problem p = WithSingleReceptionClock();
  const int32_t c3 = p.obs().devices.Find("c3");
  CalibrationOptions ref =
      Options(Method::kJoint, GaugePolicy::kReference, "c3");
  ref.uncertainty = UncertaintyMode::kOff;
  Result<EventFitResult> base = Fit(p, ref);
  ASSERT_TRUE(base.ok()) << base.status().message();
  const CalibrationResult& bc = base->calibration;
  for (int slot : {ClockModel::kSkew, ClockModel::kOffset}) {
    SCOPED_TRACE(slot == ClockModel::kSkew ? "skew" : "offset");
    CalibrationOptions o;
    o.uncertainty = UncertaintyMode::kOff;
    o.hold = {{"c3", slot == ClockModel::kSkew ? "skew" : "offset", 2.0}};
    Result<EventFitResult> r = Fit(p, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const CalibrationResult& c = r->calibration;
    EXPECT_EQ(c.values.status(c3, slot), ParameterStatus::kAnchored);
    EXPECT_EQ(c.values.value(c3, slot), 2.0);
    // χ² scales with the square of the overall rate, here within ~10 ppm
    // of c3's; pinning the scale on top of a held skew would misfit by ms.
    EXPECT_NEAR(c.statistics.chi2, bc.statistics.chi2,
                1e-4 * bc.statistics.chi2);
    EXPECT_EQ(c.statistics.gauge_constraints, 1);
    if (slot == ClockModel::kSkew) {  // rates relative to c3's as in `base`
      for (int32_t d = 0; d < p.obs().devices.size(); ++d) {
        if (c.values.status(d, ClockModel::kSkew) == ParameterStatus::kHeld) {
          continue;
        }
        const double ratio = (1 + 1e-6 * c.values.value(d, slot)) /
                             (1 + 1e-6 * c.values.value(c3, slot));
        EXPECT_NEAR(ratio, 1 + 1e-6 * bc.values.value(d, slot), 1e-12) << d;
      }
    } else {
      EXPECT_TRUE(Noted(c, "scale gauge stays at the reference device"))
          << ::testing::PrintToString(c.notes);
    }
  }
}

// The receptions written as CSV (times exactly to 1e-4) and read back.
Result<EventObservations> RoundTrip(const ClockSimulation& sim,
                                    const EventModel& model) {
  Result<CsvTable> t = CsvTable::Parse(SimulationToCsv(sim), "clk.csv");
  if (!t.ok()) return t.status();
  return ReadEventObservations(*t, model.columns());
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
  for (ExactNumber& t : shifted.receptions.value) t.whole += kShift;
  for (ExactNumber& t : shifted.receptions.truth) t.whole += kShift;
  ASSERT_NE(SimulationToCsv(shifted).find(",17000050"), std::string::npos);
  Result<std::unique_ptr<EventModel>> reader =
      ClockModel::Create(nlohmann::json::object());
  ASSERT_TRUE(reader.ok());
  Result<EventObservations> small = RoundTrip(*sim, **reader);
  Result<EventObservations> big = RoundTrip(shifted, **reader);
  ASSERT_TRUE(small.ok()) << small.status().message();
  ASSERT_TRUE(big.ok()) << big.status().message();
  auto model_small = BuildModel(nlohmann::json::object(), *small);
  auto model_big = BuildModel(nlohmann::json::object(), *big);
  const auto centres_small =
      *static_cast<const ClockModel&>(*model_small).CentresFor(small->devices);
  const auto centres_big =
      *static_cast<const ClockModel&>(*model_big).CentresFor(big->devices);
  for (size_t d = 0; d < centres_small.size(); ++d) {
    EXPECT_EQ(centres_big[d] - centres_small[d], kShift);
  }
  for (Method method : {Method::kJoint, Method::kReference}) {
    for (GaugePolicy gauge :
         {GaugePolicy::kSumToZero, GaugePolicy::kReference}) {
      SCOPED_TRACE(std::string(ToString(method)) + " " + ToString(gauge));
      Result<EventFitResult> a =
          CalibrateEvents(*model_small, *small, Options(method, gauge));
      Result<EventFitResult> b =
          CalibrateEvents(*model_big, *big, Options(method, gauge));
      ASSERT_TRUE(a.ok()) << a.status().message();
      ASSERT_TRUE(b.ok()) << b.status().message();
      for (int32_t d = 0; d < small->devices.size(); ++d) {
        for (int slot : {ClockModel::kOffset, ClockModel::kSkew}) {
          const double x = a->calibration.values.value(d, slot);
          EXPECT_NEAR(b->calibration.values.value(d, slot), x,
                      1e-9 * std::max(1.0, std::abs(x)))
              << d << " " << slot;
        }
      }
      const double rms = a->calibration.statistics.rms_residual;
      EXPECT_NEAR(b->calibration.statistics.rms_residual, rms, 1e-9 * rms);
      EXPECT_LT(rms, 2 * o.jitter_ns);
    }
  }
}

// RMS over the clocks of the error of the relative offset (at each clock's
// centre, clock c0 as global time) against the truth.
double OffsetErrorRms(const Problem& p, const ParameterValues& values) {
  double sum = 0;
  for (int i = 1; i < p.sim.options.clocks; ++i) {
    const double e =
        values.value(i, ClockModel::kOffset) - TrueRelative(p, i, 0).offset_ns;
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
    SCOPED_TRACE(o.broadcasters);
    Problem p = Make(o);
    // Held-out broadcasts: the synchronisation error of pairs.
    Result<std::vector<EventMethodComparison>> c =
        CompareEventMethods(*p.model, p.obs(), {});
    ASSERT_TRUE(c.ok()) << c.status().message();
    ASSERT_EQ(c->size(), 3u);
    const EventMethodComparison& none = (*c)[0];
    const EventMethodComparison& rbs = (*c)[1];
    const EventMethodComparison& joint = (*c)[2];
    EXPECT_EQ(none.method, Method::kNone);
    EXPECT_EQ(rbs.method, Method::kReference);
    EXPECT_EQ(joint.method, Method::kJoint);
    ASSERT_TRUE(rbs.ok && joint.ok) << rbs.message << joint.message;
    EXPECT_GT(none.heldout.rmse, 100 * rbs.heldout.rmse) << "ms offsets";
    EXPECT_EQ(joint.heldout.evaluated, joint.heldout.total);
    EXPECT_LE(joint.heldout.rmse, rbs.heldout.rmse * 1.0001);
    EXPECT_LE(joint.truth_heldout.rmse, rbs.truth_heldout.rmse * 1.0001);
    // Pairwise error of perfectly synchronised clocks is √2·σ per pair.
    EXPECT_GT(joint.heldout.rmse, 1.2 * o.jitter_ns);
    EXPECT_LT(joint.heldout.rmse, 2.0 * o.jitter_ns);
    // The parameters themselves against the truth, all events fitted.
    Result<EventFitResult> jf = Fit(p, ReferenceC0());
    Result<EventFitResult> rf = Fit(p, ReferenceC0(Method::kReference));
    ASSERT_TRUE(jf.ok() && rf.ok());
    const double ej = OffsetErrorRms(p, jf->calibration.values);
    const double er = OffsetErrorRms(p, rf->calibration.values);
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

TEST(ClockCompare, BlockedFoldsAreContiguousInTime) {
  Problem p = Make(OneDomain());
  // Without an order column the events are cut in order of appearance.
  const std::vector<int> folds = AssignEventFolds(p.obs(), 4, 1, true);
  ASSERT_EQ(folds.size(), static_cast<size_t>(p.obs().num_events()));
  for (size_t e = 1; e < folds.size(); ++e) EXPECT_GE(folds[e], folds[e - 1]);
  EXPECT_EQ(folds.front(), 0);
  EXPECT_EQ(folds.back(), 3);
  EventComparisonOptions o;
  o.blocked = true;
  Result<std::vector<EventMethodComparison>> c =
      CompareEventMethods(*p.model, p.obs(), o);
  ASSERT_TRUE(c.ok()) << c.status().message();
  // Extrapolating skews to a block of time not fitted costs accuracy, but
  // the clocks stay synchronised to the jitter level.
  EXPECT_LT((*c)[2].heldout.rmse, 3.0 * p.sim.options.jitter_ns);
}

}  // namespace
}  // namespace macrocal::clock
