#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal::calibration_internal {

void StageSolver::StoreScaleGaugeUncertainty(const CovarianceResult& cofactor,
                                             double s2) {
  const int slots = num_slots_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const ScaleCovariance& sc : scale_covariance_) {
    const std::vector<int32_t>& devices = scale_pins_[sc.pin].devices;
    auto clear = [&](int32_t d) {
      for (int a = 0; a < slots; ++a) {
        uncertainty_.sigma[static_cast<size_t>(d) * slots + a] = nan;
        for (int b = 0; b < slots; ++b) {
          uncertainty_
              .covariance[(static_cast<size_t>(d) * slots + a) * slots + b] =
              nan;
        }
      }
    };
    if (sc.block < 0) {
      for (int32_t d : devices) clear(d);
      notes_.push_back(
          "uncertainty: a component of " + std::to_string(devices.size()) +
          " devices is too large for the scale gauge's dense covariance; "
          "the reference gauge gives standard errors there");
      continue;
    }
    // Σ over the component's estimated unknowns (reference gauge, pinned
    // scale), then J by differences of NormalizeGauge at the reported point.
    const int m = static_cast<int>(sc.columns.size());
    const std::vector<double>& block = cofactor.block[sc.block];
    Eigen::MatrixXd sigma(m, m);
    for (int j = 0; j < m; ++j) {
      for (int k = 0; k < m; ++k) sigma(k, j) = block[k * m + j];
    }
    // Rows of J: every (device, slot) of the component.
    std::vector<std::pair<int32_t, int>> rows;
    for (int32_t d : devices) {
      for (int a = 0; a < slots; ++a) rows.emplace_back(d, a);
    }
    Eigen::MatrixXd jac =
        Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), m);
    // Perturbed in place and restored: the map only touches the
    // component's devices, so the cost stays that of the component.
    std::vector<double> reported(rows.size());
    for (size_t r = 0; r < rows.size(); ++r) {
      reported[r] = values_.value(rows[r].first, rows[r].second);
    }
    const auto restore = [&] {
      for (size_t r = 0; r < rows.size(); ++r) {
        values_.value(rows[r].first, rows[r].second) = reported[r];
      }
    };
    for (int j = 0; j < m; ++j) {
      const int32_t u = sc.unknowns[j];
      const double x = CurrentValue(u);
      const double h = 1e-6 * (1.0 + std::abs(x));
      for (const int64_t* key = mapping_.members_begin(u);
           key != mapping_.members_end(u); ++key) {
        values_.value(static_cast<int32_t>(*key / slots),
                      static_cast<int>(*key % slots)) += h;
      }
      MapToCanonicalGauge(scale_pins_[sc.pin], &values_);
      for (size_t r = 0; r < rows.size(); ++r) {
        const auto [d, a] = rows[r];
        jac(static_cast<Eigen::Index>(r), j) =
            (values_.value(d, a) - reported[r]) / h;
      }
      restore();
    }
    const Eigen::MatrixXd cov = s2 * jac * sigma * jac.transpose();
    for (size_t r = 0; r < rows.size(); ++r) {
      const auto [d, a] = rows[r];
      for (size_t q = 0; q < rows.size(); ++q) {
        if (rows[q].first != d) continue;
        const int b = rows[q].second;
        const bool known =
            values_.status(d, a) == ParameterStatus::kEstimated &&
            values_.status(d, b) == ParameterStatus::kEstimated;
        uncertainty_
            .covariance[(static_cast<size_t>(d) * slots + a) * slots + b] =
            known ? cov(static_cast<Eigen::Index>(r),
                        static_cast<Eigen::Index>(q))
                  : nan;
      }
      uncertainty_.sigma[static_cast<size_t>(d) * slots + a] =
          values_.status(d, a) == ParameterStatus::kEstimated
              ? std::sqrt(std::max(cov(static_cast<Eigen::Index>(r),
                                       static_cast<Eigen::Index>(r)),
                                   0.0))
              : nan;
    }
  }
}

// [scale-gauge] NormalizeGauge, then the held parameters back (see the
// declaration).
void StageSolver::MapToCanonicalGauge(const ScalePin& pin,
                                      ParameterValues* values) const {
  const auto first_key = [&](int32_t u) {
    const int64_t key = *mapping_.members_begin(u);
    return std::pair<int32_t, int>(static_cast<int32_t>(key / num_slots_),
                                   static_cast<int>(key % num_slots_));
  };
  std::vector<double> held(pin.holds.size());
  for (size_t i = 0; i < pin.holds.size(); ++i) {
    const auto [d, s] = first_key(holds_[pin.holds[i]].unknown);
    held[i] = values->value(d, s);
  }
  model_.NormalizeGauge(pin.devices, values);
  // In order: a later hold's direction does not move an earlier held
  // parameter (AnalyseLocalIdentifiability and HoldSharedAgainstDevices
  // make them so), so each stays where it is put.
  for (size_t i = 0; i < pin.holds.size(); ++i) {
    const Hold& hold = holds_[pin.holds[i]];
    const int32_t u = hold.unknown;
    const auto [hd, hs] = first_key(u);
    const double moved = values->value(hd, hs) - held[i];
    if (moved == 0.0) continue;
    double zu = 0;
    for (const auto& [v, z] : hold.null_direction) {
      if (v == u) zu = z;
    }
    if (zu == 0.0) continue;
    // Unscaled change of v per unit change of the held parameter.
    for (const auto& [v, z] : hold.null_direction) {
      const double step = -moved * (z / norm_[v]) / (zu / norm_[u]);
      for (const int64_t* k = mapping_.members_begin(v);
           k != mapping_.members_end(v); ++k) {
        values->value(static_cast<int32_t>(*k / num_slots_),
                      static_cast<int>(*k % num_slots_)) += step;
      }
    }
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      values->value(static_cast<int32_t>(*k / num_slots_),
                    static_cast<int>(*k % num_slots_)) = held[i];
    }
  }
}

}  // namespace macrocal::calibration_internal
