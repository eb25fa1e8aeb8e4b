#include "faults/flag_devices.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace macrocal::faults_internal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::vector<DeviceTest> FlagDevices(const FinalRound& f,
                                    const FaultOptions& options) {
  const ModelInstance& model = f.model;
  const Dataset& data = f.data;
  const std::vector<DeviceRole>& roles = f.roles;
  const std::vector<double>& raw = f.raw;
  const std::vector<double>& times = f.times;
  const std::vector<uint8_t>& stuck = f.stuck;
  const RoundResiduals* round = &f.round;
  const RoundTests& tests = f.tests;
  const std::vector<uint8_t>& excluded = f.excluded;
  const std::vector<uint8_t>& by_event = f.by_event;
  const std::vector<ReadingTest>& at_exclusion = f.at_exclusion;
  std::vector<DeviceTest> flagged;
  // Devices: those whose test rejects on the final fit (kind from their
  // residuals there), and those with several readings excluded, judged by
  // the excluded readings' residuals against the final fit: of one sign
  // "outliers" (NLOS-like), of both "noise".
  // Against swamping between devices: in order of their first test, each
  // device role flagged takes its readings out of the later ones' tests (a
  // noisy transmitter's ranges would otherwise make its receivers look
  // noisy too).
  const double device_level =
      SidakLevel(options.alpha, static_cast<int64_t>(roles.size()));
  // Order: the roles whose test rejects, most significant first, then by
  // how many of their readings were excluded.
  std::vector<size_t> order(roles.size());
  std::vector<double> first_p(roles.size());
  std::vector<int64_t> excluded_count(roles.size(), 0);  // not by event
  for (size_t k = 0; k < roles.size(); ++k) {
    order[k] = k;
    const DeviceTest t = TestDeviceRole(roles[k], *round, tests, raw, times,
                                        stuck[roles[k].device]);
    double sum_w2 = t.statistic;
    int64_t n = t.readings;
    for (int64_t i : roles[k].readings) {
      if (!excluded[i] || by_event[i]) continue;
      ++excluded_count[k];
      sum_w2 += at_exclusion[i].standardised_residual *
                at_exclusion[i].standardised_residual;
      ++n;
    }
    first_p[k] = ChiSquaredUpperTail(sum_w2, static_cast<double>(n));
  }
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const bool ra = first_p[a] < device_level, rb = first_p[b] < device_level;
    if (ra != rb) return ra;
    if (ra) return first_p[a] < first_p[b];
    return excluded_count[a] > excluded_count[b];
  });
  RoundTests masked = tests;
  // By a flagged role, or by an event excluded whole (its readings say the
  // event was wrong, not their devices).
  std::vector<uint8_t> explained = by_event;
  for (size_t k : order) {
    const DeviceRole& role = roles[k];
    DeviceTest t =
        TestDeviceRole(role, *round, masked, raw, times, stuck[role.device]);
    int64_t dropped = 0, positive = 0;
    double sum_w2 = 0, sum_r = 0, sum_r2 = 0, max_w2 = 0;
    for (int64_t i : role.readings) {
      if (!excluded[i] || explained[i]) continue;
      ++dropped;
      const double w = at_exclusion[i].standardised_residual;
      sum_w2 += w * w;
      max_w2 = std::max(max_w2, w * w);
      const double r = round->predicted[i];
      if (std::isfinite(r)) {
        sum_r += r;
        sum_r2 += r * r;
        positive += r > 0;
      }
    }
    const bool rejects = t.p_value < device_level;
    const double final_statistic = t.statistic;
    const int64_t final_readings = t.readings;
    // Its readings on the final fit and those excluded (their w when
    // excluded) together: a device with few readings may show its fault
    // only in both.
    const double combined_p = ChiSquaredUpperTail(
        t.statistic + sum_w2, static_cast<double>(t.readings + dropped));
    // ... and still without its worst excluded reading: one gross error is
    // a fault of that reading, not of its device.
    const bool combined_rejects =
        dropped > 0 && combined_p < device_level &&
        ChiSquaredUpperTail(t.statistic + sum_w2 - max_w2,
                            static_cast<double>(t.readings + dropped - 1)) <
            device_level;
    if (stuck[role.device]) {
      // Excluded before any test: no statistic.
      t.kind = "stuck";
      t.statistic = kNan;
      t.readings = dropped;
      t.p_value = kNan;
      // Its readings against the final fit, when its parameters are still
      // known there (they are not once every reading is excluded).
      int64_t finite = 0;
      for (int64_t i : role.readings) {
        finite += excluded[i] && std::isfinite(round->predicted[i]);
      }
      t.effect = finite > 0 ? sum_r / static_cast<double>(finite) : kNan;
      if (finite == 0 && dropped > 0) {  // its residuals when excluded
        double sum = 0;
        for (int64_t i : role.readings) {
          if (excluded[i]) sum += at_exclusion[i].residual;
        }
        t.effect = sum / static_cast<double>(dropped);
      }
    } else if (!rejects && (combined_rejects ||
                            dropped >= options.min_readings_for_device)) {
      // Of one sign (NLOS-like) when enough were excluded to tell; with
      // fewer, the kind its readings on the final fit suggest.
      const bool enough = dropped >= options.min_readings_for_device;
      const bool one_sided = enough && (positive == 0 || positive == dropped);
      t.kind = one_sided ? "outliers" : enough ? "noise" : t.kind;
      t.statistic = sum_w2;
      t.readings = dropped;
      t.p_value = ChiSquaredUpperTail(sum_w2, static_cast<double>(dropped));
      if (combined_rejects) {
        t.statistic += final_statistic;
        t.readings += final_readings;
        t.p_value = combined_p;
      }
      t.effect = one_sided ? sum_r / static_cast<double>(dropped)
                           : std::sqrt(sum_r2 / static_cast<double>(dropped));
    } else if (!rejects) {
      continue;
    } else if (t.kind != "gain" && t.kind != "step" && t.kind != "drift") {
      // Enough excluded readings, all of one sign: NLOS-like.
      if (t.kind == "noise" && dropped >= kOneSided &&
          (positive == 0 || positive == dropped)) {
        t.kind = "outliers";
      }
      // The size of the effect over all its readings, excluded ones too,
      // against the final fit.
      double sum = 0, sum2 = 0, count = 0;
      for (int64_t i : role.readings) {
        const double r = round->predicted[i];
        if (!std::isfinite(r) || by_event[i]) continue;
        sum += r;
        sum2 += r * r;
        count += 1;
      }
      if (count > 0) {
        t.effect = t.kind == "noise" ? std::sqrt(sum2 / count) : sum / count;
      }
    }
    t.id = data.devices().name(role.device);
    t.role = RoleName(model, role.role);
    flagged.push_back(t);
    for (int64_t i : role.readings) {
      masked.testable[i] = 0;
      explained[i] = 1;
    }
  }
  return flagged;
}

}  // namespace macrocal::faults_internal
