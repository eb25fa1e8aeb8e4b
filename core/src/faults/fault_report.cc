// The fault report as text and JSON (faults.h).
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "macrocal/faults.h"
#include "macrocal/number_format.h"
#include "macrocal/version.h"

namespace macrocal {
namespace {

using Json = nlohmann::ordered_json;

// JSON has no NaN: absent values are null.
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json GlobalJson(const GlobalTest& g) {
  return {{"chi2", Number(g.chi2)},         {"dof", g.dof},
          {"p_value", Number(g.p_value)},   {"sigma", Number(g.sigma)},
          {"sigma_source", g.sigma_source}, {"passed", g.passed}};
}

Json ReadingJson(const ReadingTest& r) {
  return {{"line", r.line},
          {"devices", r.devices},
          {"residual", Number(r.residual)},
          {"standardised_residual", Number(r.standardised_residual)},
          {"redundancy", Number(r.redundancy)},
          {"p_value", Number(r.p_value)}};
}

std::string G(double v) { return FormatSignificant(v, 4); }

std::string Devices(const std::vector<std::string>& ids) {
  std::string s;
  for (size_t i = 0; i < ids.size(); ++i) s += (i ? " -> " : "") + ids[i];
  return s;
}

void GlobalLine(const char* label, const GlobalTest& g, std::ostream& out) {
  out << label << ": chi2 " << G(g.chi2) << " on " << g.dof
      << " degrees of freedom, p = " << G(g.p_value) << " ("
      << (g.passed ? "passes" : "fails") << "); sigma " << G(g.sigma)
      << " (noise scale of sqrt(weight) x residual), " << g.sigma_source
      << "\n";
}

}  // namespace

std::string FaultReportText(const FaultReport& report) {
  std::ostringstream out;
  out << "fault detection, model " << report.model << ", "
      << report.observations << " observations, alpha " << G(report.alpha)
      << " (family-wise, per family of tests)\n";
  if (!report.calibration.empty()) {
    out << "tested against the calibration in " << report.calibration
        << " (not refitted: no exclusion rounds)\n";
  }
  GlobalLine("global test", report.initial, out);
  if (report.rounds.size() > 1)
    GlobalLine("after exclusion", report.final_test, out);
  out << "reading threshold |w| > " << G(report.reading_threshold)
      << " (Sidak over the testable readings)\n";
  out << "\nrounds:\n";
  for (size_t k = 0; k < report.rounds.size(); ++k) {
    const FaultRound& r = report.rounds[k];
    out << "  " << k << ": chi2 " << G(r.global.chi2) << "/" << r.global.dof
        << ", p = " << G(r.global.p_value);
    if (!r.excluded.empty()) {
      out << "; excluded " << r.excluded << " (statistic " << G(r.statistic)
          << ", p = " << G(r.p_value) << ")";
    }
    out << "\n";
  }
  if (report.restored > 0) {
    out << "  " << report.restored
        << " excluded reading(s) tried back in and kept (swamping check)\n";
  }
  out << "\nflagged devices: " << report.flagged_devices.size() << "\n";
  if (!report.flagged_devices.empty()) {
    out << "id\trole\tkind\tstatistic\treadings\tp_value\teffect ["
        << report.unit << "]\n";
    for (const DeviceTest& d : report.flagged_devices) {
      out << d.id << "\t" << d.role << "\t" << d.kind << "\t" << G(d.statistic)
          << "\t" << d.readings << "\t" << G(d.p_value) << "\t" << G(d.effect)
          << "\n";
    }
  }
  out << "\nflagged observations: " << report.flagged_observations.size()
      << "\n";
  if (!report.flagged_observations.empty()) {
    out << "line\tdevices\tresidual [" << report.unit
        << "]\tw\tredundancy\tp_value\n";
    for (const ReadingTest& r : report.flagged_observations) {
      out << r.line << "\t" << Devices(r.devices) << "\t" << G(r.residual)
          << "\t" << G(r.standardised_residual) << "\t" << G(r.redundancy)
          << "\t" << G(r.p_value) << "\n";
    }
  }
  if (!report.flagged_events.empty()) {
    out << "\nflagged events (excluded whole): " << report.flagged_events.size()
        << "\n"
        << "event\tstatistic\tdof\tp_value\twithout worst\tp_value\t"
           "lines\n";
    for (const EventTest& e : report.flagged_events) {
      out << e.event << "\t" << G(e.statistic) << "\t" << G(e.dof) << "\t"
          << G(e.p_value) << "\t" << G(e.remainder) << "\t"
          << G(e.remainder_p_value) << "\t";
      for (size_t k = 0; k < e.lines.size(); ++k) {
        out << (k ? "," : "") << e.lines[k];
      }
      out << "\n";
    }
  }
  if (!report.untestable.empty()) {
    out << "\nuntestable observations (redundancy too low to test): "
        << report.untestable.size() << "\n";
    for (const ReadingTest& r : report.untestable) {
      out << "  line " << r.line << " " << Devices(r.devices) << ", redundancy "
          << G(r.redundancy) << "\n";
    }
  }
  for (const std::string& n : report.notes) out << "note: " << n << "\n";
  return out.str();
}

std::string FaultReportJson(const FaultReport& report) {
  Json j;
  j["macrocal_version"] = MacrocalVersion();
  j["model"] = report.model;
  if (!report.calibration.empty()) j["calibration"] = report.calibration;
  j["unit"] = report.unit;
  j["alpha"] = report.alpha;
  j["observations"] = report.observations;
  j["reading_threshold"] = Number(report.reading_threshold);
  j["global"] = GlobalJson(report.initial);
  j["final"] = GlobalJson(report.final_test);
  Json rounds = Json::array();
  for (const FaultRound& r : report.rounds) {
    Json jr = {{"global", GlobalJson(r.global)}};
    if (!r.excluded.empty()) {
      jr["excluded"] = r.excluded;
      jr["lines"] = r.lines;
      if (!r.device.empty()) jr["device"] = r.device;
      if (!r.event.empty()) jr["event"] = r.event;
      jr["statistic"] = Number(r.statistic);
      jr["p_value"] = Number(r.p_value);
      if (r.dof > 0) jr["dof"] = r.dof;
    }
    rounds.push_back(jr);
  }
  j["rounds"] = rounds;
  j["restored"] = report.restored;
  Json devices = Json::array();
  for (const DeviceTest& d : report.flagged_devices) {
    devices.push_back({{"id", d.id},
                       {"role", d.role},
                       {"kind", d.kind},
                       {"statistic", Number(d.statistic)},
                       {"readings", d.readings},
                       {"p_value", Number(d.p_value)},
                       {"effect", Number(d.effect)},
                       {"unit", d.effect_unit}});
  }
  j["flagged_devices"] = devices;
  Json readings = Json::array();
  for (const ReadingTest& r : report.flagged_observations) {
    readings.push_back(ReadingJson(r));
  }
  j["flagged_observations"] = readings;
  Json events = Json::array();
  for (const EventTest& e : report.flagged_events) {
    events.push_back({{"event", e.event},
                      {"lines", e.lines},
                      {"devices", e.devices},
                      {"statistic", Number(e.statistic)},
                      {"dof", Number(e.dof)},
                      {"p_value", Number(e.p_value)},
                      {"remainder", Number(e.remainder)},
                      {"remainder_p_value", Number(e.remainder_p_value)}});
  }
  j["flagged_events"] = events;
  Json untestable = Json::array();
  for (const ReadingTest& r : report.untestable) {
    untestable.push_back(ReadingJson(r));
  }
  j["untestable"] = untestable;
  j["notes"] = report.notes;
  return j.dump(2) + "\n";
}

}  // namespace macrocal
