#include "clock/clock_report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "macrocal/number_format.h"

namespace macrocal::clock {
namespace {

std::string Cell(const ParameterValues& v, int32_t d, int slot, double sigma) {
  const ParameterStatus s = v.status(d, slot);
  if (s == ParameterStatus::kUnidentified) return "unidentified";
  std::string text =
      FormatFixed(v.value(d, slot), slot == ClockModel::kOffset ? 3 : 6);
  if (sigma > 0) text += " ± " + FormatSignificant(sigma, 2);
  if (s != ParameterStatus::kEstimated) {
    text += std::string(" (") + ToString(s) + ")";
  }
  return text;
}

nlohmann::ordered_json ComponentsJson(const ClockFit& fit) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const ComponentGauge& g : fit.components) {
    a.push_back({{"component", g.component},
                 {"clocks", g.num_devices},
                 {"reference", g.reference},
                 {"directions", g.directions},
                 {"pinned", g.pinned}});
  }
  return a;
}

nlohmann::ordered_json SummaryJson(const SyncErrorSummary& s) {
  return {{"mean_abs", s.mean_abs}, {"rms", s.rms},
          {"p95_abs", s.p95},       {"max_abs", s.max_abs},
          {"pairs", s.evaluated},   {"total_pairs", s.total}};
}

}  // namespace

std::string GaugeName(GaugePolicy gauge) {
  return gauge == GaugePolicy::kSumToZero
             ? "mean of the clocks (sum-to-zero: mean skew 0 and mean "
               "correction 0, per connected component)"
             : "reference clock (its offset and skew are 0, per connected "
               "component)";
}

std::string FitText(const ClockModel& model, const Receptions& r,
                    const ClockFit& fit) {
  const std::string unit = model.calibrated_unit();
  std::ostringstream out;
  out << "strategy " << ToString(fit.strategy) << ", model clock ("
      << (model.clock_options().skew ? "offset and skew" : "offset only")
      << "), " << r.num_events() << " events, " << r.size() << " receptions, "
      << fit.pair_rows << " receiver pairs, " << r.receivers.size()
      << " clocks\n";
  out << "gauge: " << GaugeName(fit.gauge) << "\n";
  for (const ComponentGauge& g : fit.components) {
    out << "  component " << g.component << " (" << g.num_devices << " clocks)";
    if (!g.reference.empty()) out << ": reference " << g.reference;
    for (const std::string& p : g.pinned) out << ", " << p;
    out << "\n";
  }
  out << "fit: " << fit.unknowns << " unknowns, RMS pair residual "
      << FormatSignificant(fit.rms_residual, 6) << " " << unit << " ("
      << fit.backend << ")\n";
  for (const std::string& n : fit.notes) out << "note: " << n << "\n";
  if (!fit.sigma_note.empty()) {
    out << "uncertainty: " << fit.sigma_note << "\n";
  }
  out << "\nclock\toffset [" << unit << "]\tskew [ppm]\tcentre [" << unit
      << "]\n";
  const auto centres = model.CentresFor(r.receivers);
  for (int32_t d = 0; d < r.receivers.size(); ++d) {
    out << r.receivers.name(d) << "\t"
        << Cell(fit.values, d, ClockModel::kOffset,
                fit.Sigma(d, ClockModel::kOffset))
        << "\t"
        << Cell(fit.values, d, ClockModel::kSkew,
                fit.Sigma(d, ClockModel::kSkew))
        << "\t" << (centres.ok() ? std::to_string((*centres)[d]) : "?") << "\n";
  }
  out << "\nglobal = local + offset + skew*1e-6*(local - centre)\n";
  return out.str();
}

nlohmann::ordered_json FitJson(const ClockModel& model, const Receptions& r,
                               const ClockFit& fit) {
  nlohmann::ordered_json clocks = nlohmann::ordered_json::array();
  const auto centres = model.CentresFor(r.receivers);
  for (int32_t d = 0; d < r.receivers.size(); ++d) {
    nlohmann::ordered_json c = {{"clock", r.receivers.name(d)}};
    if (centres.ok()) c["centre"] = (*centres)[d];
    for (int s : {ClockModel::kOffset, ClockModel::kSkew}) {
      const auto& spec = model.parameters()[s];
      nlohmann::ordered_json p = {
          {"unit", spec.unit}, {"status", ToString(fit.values.status(d, s))}};
      if (fit.values.usable(d, s)) p["value"] = fit.values.value(d, s);
      if (fit.Sigma(d, s) >= 0) p["sigma"] = fit.Sigma(d, s);
      c[spec.name] = p;
    }
    clocks.push_back(std::move(c));
  }
  return {
      {"model", {{"name", "clock"}, {"options", model.options()}}},
      {"convention", "global = local + offset + skew*1e-6*(local - centre)"},
      {"strategy", ToString(fit.strategy)},
      {"gauge", ToString(fit.gauge)},
      {"gauge_description", GaugeName(fit.gauge)},
      {"components", ComponentsJson(fit)},
      {"fit",
       {{"events", r.num_events()},
        {"receptions", r.size()},
        {"pairs", fit.pair_rows},
        {"unknowns", fit.unknowns},
        {"rms_pair_residual", fit.rms_residual},
        {"backend", fit.backend}}},
      {"notes", fit.notes},
      {"clocks", clocks}};
}

std::string ComparisonText(const ClockModel& model, const Receptions& r,
                           const ClockComparison& c,
                           const ClockComparisonOptions& options) {
  const std::string unit = model.calibrated_unit();
  std::ostringstream out;
  out << r.num_events() << " events, " << r.size() << " receptions, "
      << r.receivers.size() << " clocks, model clock ("
      << (model.clock_options().skew ? "offset and skew" : "offset only")
      << ", " << unit << "); gauge " << ToString(options.fit.gauge) << "\n";
  out << "fitted on " << c.train_events << " events, held out "
      << c.heldout_events << " (seed " << options.seed
      << "); synchronisation error = global time of clock b - of clock a for "
         "one event, over every pair of receivers of an event\n\n";
  char line[256];
  std::snprintf(line, sizeof(line),
                "%-10s %10s %10s %10s | %10s %10s %10s %10s %9s", "strategy",
                "train mean", "RMS", "p95", "held mean", "RMS", "p95", "max",
                "pairs");
  out << line << "\n";
  for (const StrategyComparison& s : c.strategies) {
    if (!s.ok) {
      out << ToString(s.strategy) << ": failed: " << s.message << "\n";
      continue;
    }
    const auto n = [](double v) { return FormatSignificant(v, 4); };
    std::snprintf(line, sizeof(line),
                  "%-10s %10s %10s %10s | %10s %10s %10s %10s %9lld",
                  ToString(s.strategy), n(s.train.mean_abs).c_str(),
                  n(s.train.rms).c_str(), n(s.train.p95).c_str(),
                  n(s.heldout.mean_abs).c_str(), n(s.heldout.rms).c_str(),
                  n(s.heldout.p95).c_str(), n(s.heldout.max_abs).c_str(),
                  static_cast<long long>(s.heldout.evaluated));
    out << line;
    if (s.heldout.evaluated < s.heldout.total) {
      out << "  (" << s.heldout.total - s.heldout.evaluated
          << " held-out pairs involve an uncalibrated clock)";
    }
    out << "\n";
  }
  out << "\nmean = mean |error|, p95 = 95th percentile of |error|; in " << unit
      << ".\n";
  if (r.has_truth()) {
    out << "\nper-clock error against truth on held-out events (" << unit
        << ", after one affine gauge map to true time; RMS includes the "
           "reception jitter, mean is the clock's bias):\nclock";
    for (const StrategyComparison& s : c.strategies) {
      out << "\t" << ToString(s.strategy) << " RMS\tmean";
    }
    out << "\n";
    for (int32_t d = 0; d < r.receivers.size(); ++d) {
      out << r.receivers.name(d);
      for (const StrategyComparison& s : c.strategies) {
        const bool ok = s.ok && std::isfinite(s.clock_rms[d]);
        out << "\t" << (ok ? FormatSignificant(s.clock_rms[d], 4) : "-") << "\t"
            << (ok ? FormatSignificant(s.clock_mean[d], 3) : "-");
      }
      out << "\n";
    }
    out << "all";
    for (const StrategyComparison& s : c.strategies) {
      out << "\t" << (s.ok ? FormatSignificant(s.truth_rms, 4) : "-") << "\t"
          << (s.ok ? FormatSignificant(s.bias_rms, 3) : "-");
    }
    out << "\n(all: RMS over every held-out reception, and RMS over the "
           "clocks of their mean error)\n";
  }
  return out.str();
}

nlohmann::ordered_json ComparisonJson(const ClockModel& model,
                                      const Receptions& r,
                                      const ClockComparison& c,
                                      const ClockComparisonOptions& options) {
  nlohmann::ordered_json strategies = nlohmann::ordered_json::object();
  for (const StrategyComparison& s : c.strategies) {
    nlohmann::ordered_json j;
    if (!s.ok) {
      j["error"] = s.message;
    } else {
      j["train"] = SummaryJson(s.train);
      j["heldout"] = SummaryJson(s.heldout);
      if (r.has_truth()) {
        nlohmann::ordered_json per = nlohmann::ordered_json::object();
        for (int32_t d = 0; d < r.receivers.size(); ++d) {
          if (std::isfinite(s.clock_rms[d])) {
            per[r.receivers.name(d)] = {{"rms", s.clock_rms[d]},
                                        {"mean", s.clock_mean[d]},
                                        {"receptions", s.clock_count[d]}};
          }
        }
        j["truth_rms"] = s.truth_rms;
        j["clock_bias_rms"] = s.bias_rms;
        j["clock_truth_rms"] = per;
      }
      j["fit"] = FitJson(model, r, s.fit);
    }
    strategies[ToString(s.strategy)] = std::move(j);
  }
  return {{"model", {{"name", "clock"}, {"options", model.options()}}},
          {"unit", model.calibrated_unit()},
          {"gauge", ToString(options.fit.gauge)},
          {"seed", options.seed},
          {"train_fraction", options.train_fraction},
          {"train_events", c.train_events},
          {"heldout_events", c.heldout_events},
          {"strategies", std::move(strategies)}};
}

}  // namespace macrocal::clock
