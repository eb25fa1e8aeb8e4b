#include "macrocal/fit_report.h"

#include <cmath>
#include <map>
#include <sstream>

#include "macrocal/number_format.h"

namespace macrocal {
namespace {

constexpr size_t kComponentsShown = 5;

// "tx_bias[n0] = 0" -> "tx_bias": what a pin fixes, without the device.
std::string PinnedParameter(const std::string& pinned) {
  return pinned.substr(0, pinned.find('['));
}

// Everything of a component's line but its number, size-independent parts
// first: components with the same key share a line.
std::string GroupKey(const ComponentGauge& g) {
  std::string key = std::to_string(g.num_devices) + "|" +
                    std::to_string(g.unknowns) + "|" + std::to_string(g.rank) +
                    "|" + std::to_string(g.held) + "|" +
                    std::to_string(g.unidentified);
  for (const auto& d : g.directions) key += "|d" + d;
  for (const auto& p : g.pinned) key += "|p" + PinnedParameter(p);
  for (const auto& d : g.determined) key += "|f" + d;
  return key;
}

// The part of a component's line after "N devices): ".
std::string Description(const ComponentGauge& g, const char* policy,
                        bool one_component) {
  std::string out = "rank " + std::to_string(g.rank) + " of " +
                    std::to_string(g.unknowns) + " unknowns";
  if (g.held > 0) out += ", " + std::to_string(g.held) + " held";
  if (g.unidentified > 0) {
    out += ", " + std::to_string(g.unidentified) + " unidentified";
  }
  out += ";";
  if (g.directions.empty()) out += " no gauge freedom left";
  for (const auto& d : g.directions) out += " [" + d + "]";
  if (!g.pinned.empty()) {
    out += " fixed by";
    if (one_component) {
      for (const auto& p : g.pinned) out += " " + p;
    } else {
      out += " each one's reference device (";
      for (size_t i = 0; i < g.pinned.size(); ++i) {
        out += (i ? ", " : "") + PinnedParameter(g.pinned[i]);
      }
      out += "; first: " + g.reference + ")";
    }
  } else if (!g.directions.empty()) {
    out += std::string(" fixed by ") + policy;
  }
  for (const auto& d : g.determined) out += "; " + d;
  return out;
}

}  // namespace

std::vector<std::string> GaugeReportLines(const CalibrationResult& r) {
  std::map<std::string, size_t> group_of;
  std::vector<std::vector<const ComponentGauge*>> groups;
  for (const ComponentGauge& g : r.gauge) {
    auto [it, fresh] = group_of.emplace(GroupKey(g), groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(&g);
  }
  const char* policy = ToString(r.gauge_policy);
  std::vector<std::string> lines;
  for (const auto& members : groups) {
    const ComponentGauge& first = *members.front();
    if (members.size() == 1) {
      lines.push_back("  component " + std::to_string(first.component) + " (" +
                      std::to_string(first.num_devices) +
                      " devices): " + Description(first, policy, true));
      continue;
    }
    std::string numbers;
    for (size_t i = 0; i < members.size() && i < kComponentsShown; ++i) {
      numbers += (i ? ", " : "") + std::to_string(members[i]->component);
    }
    if (members.size() > kComponentsShown) {
      numbers +=
          " and " + std::to_string(members.size() - kComponentsShown) + " more";
    }
    lines.push_back("  " + std::to_string(members.size()) + " components (" +
                    numbers + ") of " + std::to_string(first.num_devices) +
                    " devices each: " + Description(first, policy, false));
  }
  return lines;
}

std::string FitReportText(const Model& model, const PairObservations& obs,
                          const CalibrationResult& r) {
  std::ostringstream out;
  const auto& specs = model.parameters();
  const FitStatistics& st = r.statistics;
  const std::string unit = model.residual_unit();
  out << "method " << ToString(r.method) << ", model " << model.name() << ", "
      << obs.size() << " observations, " << obs.devices.size() << " devices\n";
  for (const std::string& stage : r.stages) out << "  stage: " << stage << "\n";
  out << "gauge " << ToString(r.gauge_policy) << ":";
  if (r.gauge.empty()) out << " none needed";
  out << "\n";
  for (const std::string& line : GaugeReportLines(r)) out << line << "\n";
  out << "fit: " << st.unknowns << " unknowns, " << st.gauge_constraints
      << " gauge constraints, " << st.degrees_of_freedom
      << " degrees of freedom, RMS residual "
      << FormatSignificant(st.rms_residual, 6) << " " << unit << "\n";
  out << "chi2 " << FormatSignificant(st.chi2, 6) << " on "
      << st.degrees_of_freedom << " degrees of freedom (chi2/dof "
      << FormatSignificant(st.reduced_chi2, 4) << ")\n";
  if (st.irls_iterations > 0) {
    out << "robust loss " << ToString(r.loss) << ": " << st.irls_iterations
        << " reweighting iterations, robust scale "
        << FormatSignificant(st.robust_scale, 4) << " " << unit << ", "
        << st.downweighted << " observations down-weighted below 0.5\n";
  }
  if (!st.backend.empty()) {
    out << "solver: " << st.backend << "; analyse "
        << FormatSignificant(st.analyse_seconds, 3) << " s, factor "
        << FormatSignificant(st.factor_seconds, 3) << " s ("
        << FormatSignificant(st.factor_nonzeros, 3) << " nonzeros), solve "
        << FormatSignificant(st.solve_seconds, 3) << " s\n";
  }
  if (r.uncertainty.available) {
    out << "uncertainty: value ± one standard error, " << r.uncertainty.scale
        << "\n";
  } else if (!r.uncertainty.skipped_because.empty()) {
    out << "uncertainty: not computed: " << r.uncertainty.skipped_because
        << "\n";
  }
  for (const std::string& note : r.notes) out << "note: " << note << "\n";
  out << "\ndevice";
  for (const auto& s : specs) out << "\t" << s.name << " [" << s.unit << "]";
  out << "\n";
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    out << obs.devices.name(d);
    for (size_t s = 0; s < specs.size(); ++s) {
      const int slot = static_cast<int>(s);
      const ParameterStatus status = r.values.status(d, slot);
      out << "\t";
      if (status == ParameterStatus::kUnidentified) {
        out << "unidentified";
        continue;
      }
      out << FormatSignificant(r.values.value(d, slot), 6);
      const double sigma =
          r.uncertainty.available ? r.uncertainty.Sigma(d, slot) : NAN;
      if (sigma > 0) out << " ± " << FormatSignificant(sigma, 2);
      if (status != ParameterStatus::kEstimated) {
        out << " (" << ToString(status) << ")";
      }
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace macrocal
