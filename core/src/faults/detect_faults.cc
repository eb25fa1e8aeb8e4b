// Detection, identification and exclusion (faults.h).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "faults/event_tests.h"
#include "faults/fault_rounds.h"
#include "faults/fault_statistics.h"
#include "faults/flag_devices.h"
#include "macrocal/faults.h"
#include "macrocal/number_format.h"

namespace macrocal {

using faults_internal::DeviceRole;
using faults_internal::DeviceRoles;
using faults_internal::EventRoundTests;
using faults_internal::EventTestResult;
using faults_internal::FitRound;
using faults_internal::MakeReadingTest;
using faults_internal::RawValues;
using faults_internal::RoleName;
using faults_internal::RoundResiduals;
using faults_internal::RoundTests;
using faults_internal::StuckDevices;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The candidate event to exclude in this round, or null for the worst
// reading (faults.h): the candidate holding the worst reading; else the
// most significant candidate, when no reading rejects or its
// Šidák-adjusted p-value is not above the worst reading's.
const EventTestResult* ChooseEvent(const EventRoundTests& events,
                                   const Dataset& data, int64_t worst,
                                   bool reading_rejects,
                                   const RoundTests& tests) {
  const EventTestResult* best = nullptr;
  for (const EventTestResult& t : events.events) {
    if (!t.candidate) continue;
    if (worst >= 0 && t.event == data.events.event[worst]) return &t;
    if (best == nullptr || t.p_value < best->p_value ||
        (t.p_value == best->p_value &&
         t.statistic / t.dof > best->statistic / best->dof)) {
      best = &t;
    }
  }
  if (best == nullptr || !reading_rejects) return best;
  const double event_p = faults_internal::SidakAdjusted(
      best->p_value, static_cast<int64_t>(events.events.size()));
  const double reading_p = faults_internal::SidakAdjusted(
      faults_internal::NormalTwoSidedTail(tests.w[worst]), tests.num_testable);
  return event_p <= reading_p ? best : nullptr;
}

// The last round: what it would have excluded leaves the fit
// unidentifiable (`why`), so nothing is excluded and the rounds stop.
void StopUnidentifiable(const Status& why, FaultRound* fr,
                        FaultReport* report) {
  report->notes.push_back("excluding " + fr->excluded +
                          " would leave the fit unidentifiable (" +
                          why.message() + "): stopped");
  fr->excluded.clear();
  report->rounds.push_back(*fr);
}

std::string JoinLines(const std::vector<int64_t>& lines) {
  std::string s;
  for (size_t k = 0; k < lines.size(); ++k) {
    s += (k ? ", " : "") + std::to_string(lines[k]);
  }
  return s;
}

// What every test needs of the request, checked before anything is read.
Status CheckRequest(const FitRequest& request, const FaultOptions& options) {
  if (!(options.alpha > 0 && options.alpha < 1)) {
    return InvalidArgument(
        "the false-alarm rate alpha must be in (0, 1), got " +
        FormatShortest(options.alpha));
  }
  if (!request.calibration.priors.empty() ||
      !request.constraints.prior_specs.empty() ||
      !request.constraints.prior_file.empty()) {
    return InvalidArgument(
        "fault detection does not take priors yet (their rows would change "
        "every leverage)");
  }
  return Status::Ok();
}

// The joint least-squares fit in the reference gauge: every test is
// gauge-invariant, and the leverages need a fit without free directions.
FitRequest TestedFit(const FitRequest& request) {
  FitRequest fit_request = request;
  fit_request.calibration.method = Method::kJoint;
  fit_request.method_given = true;
  fit_request.calibration.gauge = GaugePolicy::kReference;
  fit_request.calibration.loss = Loss::kSquared;
  fit_request.calibration.uncertainty = UncertaintyMode::kOff;
  fit_request.exclude_faults.reset();
  return fit_request;
}

}  // namespace

Result<FaultReport> DetectFaults(const Registry& registry,
                                 const FitRequest& request,
                                 const FaultOptions& options) {
  if (Status s = CheckRequest(request, options); !s.ok()) return s;
  Result<FitOutcome> first = Fit(registry, TestedFit(request));
  if (!first.ok()) return first.status();
  return DetectFaults(first->model, first->data, request, options);
}

Result<FaultReport> DetectFaults(const ModelInstance& model,
                                 const Dataset& data, const FitRequest& request,
                                 const FaultOptions& options) {
  if (Status s = CheckRequest(request, options); !s.ok()) return s;
  CalibrationOptions options_used = TestedFit(request).calibration;
  if (Status s = options_used.Validate(); !s.ok()) return s;
  if (Status s = AddConstraints(request.constraints, model, data.devices(),
                                &options_used);
      !s.ok()) {
    return s;
  }
  const bool a_priori = options_used.weights_are_inverse_variances;
  FaultReport report;
  report.model = model.name();
  report.unit = model.residual_unit();
  report.alpha = options.alpha;
  report.observations = data.size();
  report.lines.reserve(static_cast<size_t>(data.size()));
  for (int64_t i = 0; i < data.size(); ++i) {
    report.lines.push_back(data.table.LineNumber(data.input_row(i)));
  }
  if (request.calibration.loss != Loss::kSquared) {
    report.notes.push_back(
        "the tests run on the least-squares fit; the robust loss asked for "
        "is not used here");
  }
  const std::vector<DeviceRole> roles = DeviceRoles(data);
  const std::vector<double> raw = RawValues(data);
  const std::vector<double> times = data.kind == ObservationKind::kEvents
                                        ? data.events.order
                                        : std::vector<double>{};
  const std::vector<uint8_t> stuck = StuckDevices(data);
  const std::vector<std::vector<int64_t>> readings_of_event =
      data.kind == ObservationKind::kEvents
          ? data.events.ByEvent()
          : std::vector<std::vector<int64_t>>{};
  std::vector<uint8_t> excluded(data.size(), 0);
  std::vector<int64_t> excluded_readings;  // one at a time, in order
  // Events excluded whole by their event test, in order, and which readings
  // went with an event (they do not count against their devices).
  std::vector<EventTest> excluded_events;
  std::vector<std::vector<int64_t>> excluded_event_readings;
  std::vector<uint8_t> by_event(data.size(), 0);
  // What each excluded reading showed in the round that excluded it.
  std::vector<ReadingTest> at_exclusion(data.size());
  Result<RoundResiduals> round = FitRound(model, data, excluded, options_used);
  if (!round.ok()) return round.status();
  RoundTests tests = faults_internal::TestRound(*round, options, a_priori);
  report.initial = tests.global;
  // A stuck device (its readings never change while the events it saw do)
  // carries no information and pulls every event's estimated stimulus: it
  // goes first, whole.
  for (int32_t d = 0; d < static_cast<int32_t>(stuck.size()); ++d) {
    if (!stuck[d]) continue;
    std::vector<uint8_t> trial = excluded;
    for (int64_t i = 0; i < data.size(); ++i) {
      if (data.events.device[i] == d) trial[i] = 1;
    }
    Result<RoundResiduals> next = FitRound(model, data, trial, options_used);
    if (!next.ok()) continue;
    FaultRound fr;
    fr.global = tests.global;
    fr.device = data.devices().name(d);
    fr.statistic = kNan;  // excluded on its readings alone, before any test
    fr.p_value = kNan;
    for (int64_t i = 0; i < data.size(); ++i) {
      if (trial[i] && !excluded[i]) {
        at_exclusion[i] = MakeReadingTest(data, i, *round, tests);
        fr.lines.push_back(at_exclusion[i].line);
      }
    }
    fr.excluded = RoleName(model, 0) + " " + data.devices().name(d) +
                  " (stuck: its readings do not change while the events it "
                  "saw do)";
    report.rounds.push_back(fr);
    excluded = std::move(trial);
    round = std::move(next);
    tests = faults_internal::TestRound(*round, options, a_priori);
  }
  for (int k = 0;; ++k) {
    FaultRound fr;
    fr.global = tests.global;
    if (tests.global.passed || tests.global.dof <= 0 ||
        k >= options.max_rounds) {
      if (tests.global.dof <= 0) {
        report.notes.push_back(
            "no degrees of freedom left: nothing can be tested");
      } else if (!tests.global.passed && k >= options.max_rounds) {
        report.notes.push_back("stopped after " +
                               std::to_string(options.max_rounds) +
                               " exclusions (max_rounds)");
      }
      report.rounds.push_back(fr);
      break;
    }
    // The worst reading, and whether a device role stands behind it.
    int64_t worst = -1;
    for (size_t i = 0; i < tests.w.size(); ++i) {
      if (!tests.testable[i]) continue;
      if (worst < 0 || std::abs(tests.w[i]) > std::abs(tests.w[worst])) {
        worst = static_cast<int64_t>(i);
      }
    }
    const bool reading_rejects =
        worst >= 0 && std::abs(tests.w[worst]) > tests.reading_threshold;
    const EventRoundTests event_tests =
        data.kind == ObservationKind::kEvents
            ? faults_internal::TestEvents(readings_of_event, *round, tests,
                                          options)
            : EventRoundTests{};
    const EventTestResult* event =
        ChooseEvent(event_tests, data, worst, reading_rejects, tests);
    if (!reading_rejects && event == nullptr) {
      report.notes.push_back(
          "the global test fails but no single reading's w-test rejects" +
          std::string(event_tests.events.empty()
                          ? ""
                          : " (nor any event's test beyond its worst "
                            "reading)") +
          ": the noise may be larger than the weights say, or spread over "
          "many readings");
      report.rounds.push_back(fr);
      break;
    }
    if (event != nullptr) {
      // The event as a whole: its stimulus, not one reading, is wrong.
      std::vector<uint8_t> trial = excluded;
      EventTest et;
      et.event = data.events.event_ids[event->event];
      for (int64_t i : event->readings) {
        trial[i] = 1;
        et.lines.push_back(data.table.LineNumber(data.input_row(i)));
        et.devices.push_back(data.devices().name(data.events.device[i]));
      }
      et.statistic = event->statistic;
      et.dof = event->dof;
      et.p_value = event->p_value;
      et.remainder = event->remainder;
      et.remainder_p_value = event->remainder_p_value;
      fr.event = et.event;
      fr.lines = et.lines;
      fr.statistic = et.statistic;
      fr.p_value = et.p_value;
      fr.dof = et.dof;
      fr.excluded = "event " + et.event + " (lines " + JoinLines(et.lines) +
                    "; its readings disagree beyond one faulty reading: " +
                    FormatSignificant(et.remainder, 4) + " on " +
                    FormatSignificant(event->remainder_dof, 4) +
                    " degrees of freedom without its worst, p = " +
                    FormatSignificant(et.remainder_p_value, 4) + ")";
      Result<RoundResiduals> next = FitRound(model, data, trial, options_used);
      if (!next.ok()) {
        StopUnidentifiable(next.status(), &fr, &report);
        break;
      }
      report.rounds.push_back(fr);
      for (int64_t i : event->readings) {
        at_exclusion[i] = MakeReadingTest(data, i, *round, tests);
        by_event[i] = 1;
      }
      excluded_events.push_back(std::move(et));
      excluded_event_readings.push_back(event->readings);
      excluded = std::move(trial);
      round = std::move(next);
      tests = faults_internal::TestRound(*round, options, a_priori);
      continue;
    }
    std::vector<uint8_t> trial = excluded;
    trial[worst] = 1;
    fr.excluded =
        "line " + std::to_string(data.table.LineNumber(data.input_row(worst)));
    // An event read by two devices gives both readings the same |w|: the
    // test says the event disagrees, not which reading is wrong, so the
    // event goes as a whole.
    std::vector<int64_t> partners;
    if (data.kind == ObservationKind::kEvents) {
      for (int64_t i : readings_of_event[data.events.event[worst]]) {
        if (i != worst && !excluded[i] && std::isfinite(round->residual[i])) {
          partners.push_back(i);
        }
      }
      if (partners.size() == 1) {
        trial[partners[0]] = 1;
        fr.event = data.events.event_ids[data.events.event[worst]];
        fr.lines.push_back(data.table.LineNumber(data.input_row(partners[0])));
        fr.excluded =
            "event " + data.events.event_ids[data.events.event[worst]] +
            " (lines " + fr.excluded.substr(5) + ", " +
            std::to_string(data.table.LineNumber(data.input_row(partners[0]))) +
            "; with two readings the test cannot say which is "
            "wrong)";
      } else {
        partners.clear();
      }
    }
    fr.statistic = std::abs(tests.w[worst]);
    fr.p_value = faults_internal::NormalTwoSidedTail(tests.w[worst]);
    fr.lines = {data.table.LineNumber(data.input_row(worst))};
    Result<RoundResiduals> next = FitRound(model, data, trial, options_used);
    if (!next.ok()) {
      StopUnidentifiable(next.status(), &fr, &report);
      break;
    }
    report.rounds.push_back(fr);
    excluded_readings.push_back(worst);
    at_exclusion[worst] = MakeReadingTest(data, worst, *round, tests);
    for (int64_t i : partners) {
      excluded_readings.push_back(i);
      at_exclusion[i] = MakeReadingTest(data, i, *round, tests);
    }
    excluded = std::move(trial);
    round = std::move(next);
    tests = faults_internal::TestRound(*round, options, a_priori);
  }
  // Against swamping: each event excluded whole tried back in, and kept
  // when its event test, its readings' tests and the global test pass.
  std::vector<uint8_t> event_kept(excluded_events.size(), 0);
  for (size_t k = 0; k < excluded_events.size(); ++k) {
    std::vector<uint8_t> trial = excluded;
    for (int64_t i : excluded_event_readings[k]) trial[i] = 0;
    Result<RoundResiduals> back = FitRound(model, data, trial, options_used);
    if (!back.ok()) continue;
    const RoundTests t = faults_internal::TestRound(*back, options, a_priori);
    if (!t.global.passed) continue;
    bool clean = true;
    for (int64_t i : excluded_event_readings[k]) {
      clean =
          clean && (!t.testable[i] || std::abs(t.w[i]) <= t.reading_threshold);
    }
    const EventRoundTests te =
        faults_internal::TestEvents(readings_of_event, *back, t, options);
    for (const EventTestResult& e : te.events) {
      if (e.event == data.events.event[excluded_event_readings[k][0]]) {
        clean = clean && !e.rejects;
      }
    }
    if (!clean) continue;
    excluded = std::move(trial);
    round = std::move(back);
    tests = t;
    event_kept[k] = 1;
    for (int64_t i : excluded_event_readings[k]) by_event[i] = 0;
    report.restored += static_cast<int64_t>(excluded_event_readings[k].size());
  }
  for (size_t k = 0; k < excluded_events.size(); ++k) {
    if (!event_kept[k]) report.flagged_events.push_back(excluded_events[k]);
  }
  // Against swamping: each excluded reading tried back in.
  for (int64_t i : excluded_readings) {
    std::vector<uint8_t> trial = excluded;
    trial[i] = 0;
    Result<RoundResiduals> back = FitRound(model, data, trial, options_used);
    if (!back.ok()) continue;
    const RoundTests t = faults_internal::TestRound(*back, options, a_priori);
    if (t.testable[i] && std::abs(t.w[i]) <= t.reading_threshold &&
        t.global.passed) {
      excluded = std::move(trial);
      round = std::move(back);
      tests = t;
      ++report.restored;
    }
  }
  report.final_test = tests.global;
  report.reading_threshold = tests.reading_threshold;
  report.excluded = excluded;
  report.residual = round->residual;
  report.standardised_residual = tests.w;
  report.redundancy = tests.redundancy;
  // Flagged readings: the excluded ones, as they showed when excluded;
  // untestable ones of the final fit.
  for (int64_t i = 0; i < data.size(); ++i) {
    if (excluded[i]) {
      // Its test as when excluded; its residual against the final fit,
      // which it no longer pulls.
      ReadingTest t = at_exclusion[i];
      // (A device excluded whole has no parameters in the final fit: its
      // readings keep their residual from the round that excluded them.)
      if (std::isfinite(round->predicted[i])) t.residual = round->predicted[i];
      report.flagged_observations.push_back(t);
    } else if (std::isfinite(round->residual[i]) && !tests.testable[i]) {
      report.untestable.push_back(MakeReadingTest(data, i, *round, tests));
    }
  }
  report.flagged_devices = faults_internal::FlagDevices(
      {model, data, roles, raw, times, stuck, *round, tests, excluded, by_event,
       at_exclusion},
      options);
  for (DeviceTest& t : report.flagged_devices) {
    t.effect_unit =
        t.kind == "gain" ? report.unit + " per unit of reading" : report.unit;
  }
  std::sort(report.flagged_devices.begin(), report.flagged_devices.end(),
            [](const DeviceTest& a, const DeviceTest& b) {
              return a.p_value < b.p_value;
            });
  return report;
}

}  // namespace macrocal
