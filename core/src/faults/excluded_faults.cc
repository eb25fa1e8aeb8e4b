// What a fit after fault exclusion records of the detection (faults.h): the
// parameter file's "excluded" object and the summary's sentence.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/faults.h"
#include "macrocal/number_format.h"

namespace macrocal {
namespace {

constexpr size_t kLinesShown = 10;

// JSON has no NaN: absent values are null.
nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// The readings excluded in the end, in input order.
std::vector<const ReadingTest*> Excluded(const FaultReport& report) {
  std::vector<const ReadingTest*> out;
  for (const ReadingTest& t : report.flagged_observations) {
    const size_t i = static_cast<size_t>(t.observation);
    if (t.observation >= 0 && i < report.excluded.size() &&
        report.excluded[i]) {
      out.push_back(&t);
    }
  }
  return out;
}

}  // namespace

nlohmann::json ExcludedFaultsJson(const FaultReport& report) {
  using nlohmann::json;
  const GlobalTest& g = report.final_test;
  json readings = json::array();
  for (const ReadingTest* t : Excluded(report)) {
    readings.push_back(
        {{"line", t->line},
         {"devices", t->devices},
         {"standardised_residual", Number(t->standardised_residual)},
         {"p_value", Number(t->p_value)}});
  }
  json devices = json::array();
  for (const DeviceTest& d : report.flagged_devices) {
    devices.push_back({{"id", d.id}, {"role", d.role}, {"kind", d.kind}});
  }
  return {{"alpha", report.alpha},
          {"final",
           {{"chi2", Number(g.chi2)},
            {"dof", g.dof},
            {"p_value", Number(g.p_value)},
            {"sigma", Number(g.sigma)},
            {"sigma_source", g.sigma_source},
            {"passed", g.passed}}},
          {"readings", std::move(readings)},
          {"flagged_devices", std::move(devices)},
          {"notes", report.notes}};
}

std::string ExcludedFaultsSummary(const FaultReport& report) {
  const std::vector<const ReadingTest*> excluded = Excluded(report);
  std::string out =
      "fault exclusion (alpha " + FormatSignificant(report.alpha, 4) +
      "): " + std::to_string(excluded.size()) +
      (excluded.size() == 1 ? " reading" : " readings") + " excluded";
  if (!excluded.empty()) {
    out += excluded.size() == 1 ? " (line " : " (lines ";
    for (size_t k = 0; k < excluded.size() && k < kLinesShown; ++k) {
      out += (k ? ", " : "") + std::to_string(excluded[k]->line);
    }
    if (excluded.size() > kLinesShown) {
      out += " and " + std::to_string(excluded.size() - kLinesShown) + " more";
    }
    out += ")";
  }
  const GlobalTest& g = report.final_test;
  out += "; global test after exclusion: chi2 " + FormatSignificant(g.chi2, 4) +
         " on " + std::to_string(g.dof) +
         " degrees of freedom, p = " + FormatSignificant(g.p_value, 4) +
         (g.passed ? " (passes)" : " (fails)");
  return out;
}

}  // namespace macrocal
