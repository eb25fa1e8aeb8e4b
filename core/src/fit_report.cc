#include "macrocal/fit_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "macrocal/faults.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/row_filter.h"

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

// A value with six significant digits, or more when its standard error (or,
// without one, its magnitude: a clock offset of 1e8 ns) needs them to show
// the digits that matter: down to a tenth of σ, or to 1e-3 of the unit.
std::string ReportValue(double v, double sigma) {
  int digits = 6;
  if (v != 0 && std::isfinite(v)) {
    const int magnitude = static_cast<int>(std::floor(std::log10(std::abs(v))));
    const int needed =
        sigma > 0
            ? magnitude - static_cast<int>(std::floor(std::log10(sigma))) + 2
            : magnitude + 4;
    digits = std::clamp(needed, 6, 15);
  }
  return FormatSignificant(v, digits);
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

std::string FitReportText(const FitOutcome& fit) {
  std::ostringstream out;
  const CalibrationResult& r = fit.result;
  const auto& specs = fit.model.parameters();
  const FitStatistics& st = r.statistics;
  const std::string unit = fit.model.residual_unit();
  const DeviceRegistry& devices = fit.data.devices();
  const bool events = fit.model.kind() == ObservationKind::kEvents;
  const std::string kind = fit.model.roles().front();
  out << "method " << ToString(r.method) << ", model " << fit.model.name()
      << ", ";
  if (events) {
    out << fit.data.size() << " readings of " << fit.events.events
        << " events, " << devices.size() << " " << kind << "s";
  } else {
    out << fit.data.size() << " observations, " << devices.size() << " devices";
  }
  out << "\n";
  if (!fit.data.where.empty()) {
    const int64_t kept = fit.data.table.num_rows();
    out << "rows: " << kept << " of " << kept + fit.data.skipped_rows
        << " input rows have " << RowConditionsText(fit.data.where) << "\n";
  }
  if (fit.faults) {
    out << ExcludedFaultsSummary(*fit.faults) << "\n";
    for (const DeviceTest& d : fit.faults->flagged_devices) {
      out << "  flagged " << d.role << " " << d.id << ": " << d.kind << "\n";
    }
    for (const std::string& note : fit.faults->notes) {
      out << "  fault detection: " << note << "\n";
    }
  }
  for (const std::string& stage : r.stages) out << "  stage: " << stage << "\n";
  out << "gauge " << ToString(r.gauge_policy) << ":";
  if (r.gauge.empty()) out << " none needed";
  out << "\n";
  for (const std::string& line : GaugeReportLines(r)) out << line << "\n";
  for (const UnidentifiedPart& p : r.unidentified_parts) {
    out << "  weak corner in component " << p.component << ": "
        << p.parameters.size() << " parameter(s) of " << p.devices.size()
        << " device(s) unidentified (";
    for (size_t i = 0; i < p.devices.size() && i < 5; ++i) {
      out << (i ? ", " : "") << p.devices[i];
    }
    if (p.devices.size() > 5) out << ", ...";
    out << ")\n";
  }
  out << "fit: " << st.unknowns << " unknowns, " << st.gauge_constraints
      << " gauge constraints, " << st.degrees_of_freedom
      << " degrees of freedom, RMS residual "
      << FormatSignificant(st.rms_residual, 6) << " " << unit << "\n";
  if (events) {
    out << "readings: " << fit.events.readings_used << " used in "
        << fit.events.events_used << " events (" << fit.events.pair_rows
        << " pairs of readings); residuals against each event's estimated "
           "value\n";
  }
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
    if (!st.backend_reason.empty()) {
      out << "solver chosen: " << st.backend_reason << "\n";
    }
    if (st.solver_iterations > 0) {
      out << "optimality: |A'W r| / |A'W b| = "
          << FormatSignificant(st.relative_gradient, 3) << " after "
          << st.solver_iterations << " iterations\n";
    }
  }
  if (r.uncertainty.available) {
    out << "uncertainty: value ± one standard error, " << r.uncertainty.scale
        << "\n";
  } else if (!r.uncertainty.skipped_because.empty()) {
    out << "uncertainty: not computed: " << r.uncertainty.skipped_because
        << "\n";
  }
  for (const std::string& note : r.notes) out << "note: " << note << "\n";
  const ReportSection section =
      fit.model.pair ? fit.model.pair->Report(devices, r.values)
                     : fit.model.event->Report(devices, r.values);
  for (const std::string& line : section.lines) out << line << "\n";
  const DerivedQuantities derived =
      fit.model.pair ? fit.model.pair->Derived(devices, r.values,
                                               DerivedCovariance(r.uncertainty))
                     : DerivedQuantities{};
  for (const std::string& note : derived.notes) out << note << "\n";
  std::vector<std::string> sources;  // after the device table
  if (events) {
    // The model's sources table: readings and the residual of the last
    // reading (in input order) of every device.
    DeviceSummary summary;
    summary.devices = &devices;
    summary.values = &r.values;
    summary.covariance = DerivedCovariance(r.uncertainty);
    summary.readings.assign(static_cast<size_t>(devices.size()), 0);
    summary.last_residual.assign(static_cast<size_t>(devices.size()), NAN);
    summary.residual_unit = unit;
    std::vector<int64_t> last_row(static_cast<size_t>(devices.size()), -1);
    const EventObservations& obs = fit.data.events;
    for (int64_t i = 0; i < obs.size(); ++i) {
      const double residual = i < static_cast<int64_t>(fit.residual.size())
                                  ? fit.residual[static_cast<size_t>(i)]
                                  : NAN;
      if (!std::isfinite(residual)) continue;
      const size_t d = static_cast<size_t>(obs.device[i]);
      ++summary.readings[d];
      if (obs.input_row[i] > last_row[d]) {
        last_row[d] = obs.input_row[i];
        summary.last_residual[d] = residual;
      }
    }
    sources = fit.model.event->SourcesTable(summary);
  }
  out << "\n" << (events ? kind : std::string("device"));
  for (const auto& s : specs) out << "\t" << s.name << " [" << s.unit << "]";
  for (const std::string& c : section.column_names) out << "\t" << c;
  for (const DerivedQuantity& q : derived.quantities) {
    out << "\t" << q.name << " [" << q.unit << "]";
  }
  const PositionEstimates* positions =
      fit.positions ? &*fit.positions : nullptr;
  if (positions) {
    for (int a = 0; a < positions->dimension; ++a) {
      out << "\t"
          << "xyz"[a] << " [" << fit.model.pair->calibrated_unit() << "]";
    }
  }
  out << "\n";
  for (int32_t d = 0; d < devices.size(); ++d) {
    out << devices.name(d);
    for (size_t s = 0; s < specs.size(); ++s) {
      const int slot = static_cast<int>(s);
      const ParameterStatus status = r.values.status(d, slot);
      out << "\t";
      if (status == ParameterStatus::kUnidentified) {
        out << "unidentified";
        continue;
      }
      const double sigma =
          r.uncertainty.available ? r.uncertainty.Sigma(d, slot) : NAN;
      out << ReportValue(r.values.value(d, slot), sigma);
      if (sigma > 0) out << " ± " << FormatSignificant(sigma, 2);
      if (status != ParameterStatus::kEstimated) {
        out << " (" << ToString(status) << ")";
      }
    }
    for (const auto& column : section.columns) {
      out << "\t" << column[static_cast<size_t>(d)];
    }
    for (const DerivedQuantity& q : derived.quantities) {
      const double x = q.value[static_cast<size_t>(d)];
      const double sigma = q.sigma[static_cast<size_t>(d)];
      out << "\t";
      if (!q.Writable(x)) {
        out << "unidentified";
        continue;
      }
      out << (q.integer ? std::to_string(std::llround(x))
                        : ReportValue(x, sigma));
      if (sigma > 0) out << " ± " << FormatSignificant(sigma, 2);
    }
    for (int a = 0; positions && a < positions->dimension; ++a) {
      const size_t k = static_cast<size_t>(d) * positions->dimension + a;
      const PositionStatus status = positions->status[d];
      out << "\t";
      if (status == PositionStatus::kUnidentified) {
        out << "unidentified";
        continue;
      }
      const double sigma = positions->sigma[k];
      out << ReportValue(positions->position[k], sigma);
      if (sigma > 0) out << " ± " << FormatSignificant(sigma, 2);
      if (status == PositionStatus::kAnchor) out << " (anchor)";
    }
    out << "\n";
  }
  if (!sources.empty()) out << "\n";
  for (const std::string& line : sources) out << line << "\n";
  return out.str();
}

double FitNoiseScale(const FitOutcome& fit) {
  std::vector<double> scaled;
  for (size_t i = 0; i < fit.residual.size(); ++i) {
    const double r = fit.residual[i];
    if (!std::isfinite(r)) continue;
    const int64_t k = static_cast<int64_t>(i);
    const double w = fit.model.kind() == ObservationKind::kPairs
                         ? fit.data.pairs.weight_of(k)
                         : fit.data.events.weight_of(k);
    scaled.push_back(std::abs(r) * std::sqrt(w));
  }
  const int64_t dof = fit.result.statistics.degrees_of_freedom;
  if (scaled.empty() || dof <= 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // The median, and the MAD of a normal law is 1/1.4826 of its σ; the mean
  // redundancy of the fitted rows is dof / n.
  const size_t mid = scaled.size() / 2;
  std::nth_element(scaled.begin(),
                   scaled.begin() + static_cast<std::ptrdiff_t>(mid),
                   scaled.end());
  double median = scaled[mid];
  if (scaled.size() % 2 == 0) {
    median =
        0.5 * (median + *std::max_element(
                            scaled.begin(),
                            scaled.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return 1.482602218505602 * median *
         std::sqrt(static_cast<double>(scaled.size()) /
                   static_cast<double>(dof));
}

// The --where conditions the rows were selected by, as COLUMN=VALUE texts
// (the parameter file records them: a report or a refit can select the
// same rows).
nlohmann::json WhereJson(const FitOutcome& fit) {
  nlohmann::json out = nlohmann::json::array();
  for (const RowCondition& c : fit.data.where) {
    out.push_back(c.column + "=" + c.value);
  }
  return out;
}

ParameterReport FitParameterReport(const FitOutcome& fit) {
  const double noise = FitNoiseScale(fit);
  const nlohmann::json noise_json =
      std::isfinite(noise) ? nlohmann::json(noise) : nlohmann::json(nullptr);
  if (fit.model.kind() == ObservationKind::kPairs) {
    ParameterReport r =
        PairParameterReport(*fit.model.pair, fit.data.pairs, fit.result);
    r.extra_fit = {{"noise_scale", noise_json}};
    if (!fit.data.where.empty()) r.extra_fit["where"] = WhereJson(fit);
    return r;
  }
  const EventObservations& obs = fit.data.events;
  ParameterReport r;
  r.model_name = fit.model.name();
  r.model_options = fit.model.model_options();
  r.observation_kind = "events";
  r.parameters = &fit.model.parameters();
  r.roles = fit.model.roles();
  r.devices = &obs.devices;
  // Components: the devices linked through shared events (a star per
  // event), and readings per device.
  PairObservations links;
  links.devices = obs.devices;
  std::vector<int64_t> first(obs.num_events(), -1);
  r.observations.assign(1, std::vector<int64_t>(obs.devices.size(), 0));
  for (int64_t i = 0; i < obs.size(); ++i) {
    ++r.observations[0][obs.device[i]];
    int64_t& f = first[obs.event[i]];
    if (f < 0) {
      f = i;
      continue;
    }
    links.source.push_back(obs.device[f]);
    links.target.push_back(obs.device[i]);
  }
  r.component = ObservationGraph(links).component();
  r.result = &fit.result;
  r.residual_unit = fit.model.residual_unit();
  r.nonlinear = fit.model.event->nonlinear();
  r.extra_fit = {{"readings", obs.size()},
                 {"readings_used", fit.events.readings_used},
                 {"events", fit.events.events},
                 {"events_used", fit.events.events_used},
                 {"single_reading_events", fit.events.single_reading_events},
                 {"pair_rows", fit.events.pair_rows},
                 {"noise_scale", noise_json}};
  if (!fit.data.where.empty()) r.extra_fit["where"] = WhereJson(fit);
  return r;
}

nlohmann::json FitParametersJson(const FitOutcome& fit) {
  nlohmann::json j = ParametersToJson(FitParameterReport(fit));
  if (fit.faults) j["excluded"] = ExcludedFaultsJson(*fit.faults);
  return j;
}

std::string FitParametersJsonText(const FitOutcome& fit) {
  nlohmann::json extra = nlohmann::json::object();
  if (fit.faults) extra["excluded"] = ExcludedFaultsJson(*fit.faults);
  return ParametersToJsonText(FitParameterReport(fit), extra);
}

std::string FitParametersCsv(const FitOutcome& fit) {
  return ParametersToCsv(FitParameterReport(fit));
}

Result<std::string> FitResidualsCsv(const FitOutcome& fit) {
  if (fit.aggregated) {
    return InvalidArgument(
        "residuals list input rows; they cannot be written after repeated "
        "measurements were aggregated");
  }
  const InputRows& table = fit.data.table;
  if (!table.has_raw_rows()) {
    return InvalidArgument(
        "residuals list input rows: the fit must keep them "
        "(FitRequest::keep_input_rows)");
  }
  const bool pairs = fit.model.kind() == ObservationKind::kPairs;
  std::vector<double> residual(table.num_rows(), NAN);
  std::vector<double> weight(table.num_rows(), NAN);
  for (int64_t i = 0; i < fit.data.size(); ++i) {
    const int64_t row = fit.data.input_row(i);
    residual[row] = fit.residual[i];
    if (pairs && !fit.result.robust_weight.empty()) {
      weight[row] = fit.result.robust_weight[i];
    }
  }
  std::string out(table.RawHeader());
  out += pairs ? ",residual,robust_weight\n" : ",residual\n";
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    out += table.RawRow(r);
    out += ',';
    if (std::isfinite(residual[r])) out += FormatShortest(residual[r]);
    if (pairs) {
      out += ',';
      if (std::isfinite(weight[r])) out += FormatShortest(weight[r]);
    }
    out += '\n';
  }
  return out;
}

std::string FitTimingsText(const FitOutcome& fit, double report_seconds,
                           double write_seconds) {
  const FitStatistics& st = fit.result.statistics;
  auto s = [](double v) { return FormatSignificant(v, 3) + " s"; };
  return "macrocal fit: timings: read " + s(fit.timings.read_seconds) +
         ", fit " + s(fit.timings.fit_seconds) + " (solver: assemble/analyse " +
         s(st.analyse_seconds) + ", factor/setup " + s(st.factor_seconds) +
         ", solve " + s(st.solve_seconds) + "), report " + s(report_seconds) +
         ", write " + s(write_seconds) + "\n";
}

}  // namespace macrocal
