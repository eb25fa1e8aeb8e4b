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

CovarianceRequest StageSolver::UncertaintyRequest(
    const std::vector<int32_t>& compact, std::vector<int32_t>* device_block) {
  CovarianceRequest request;
  if (options_.uncertainty == UncertaintyMode::kOn) {
    request.max_factor_nonzeros = std::numeric_limits<double>::infinity();
  }
  device_block->assign(num_devices_, -1);
  std::map<std::vector<int32_t>, int32_t> shared_blocks;
  std::vector<int32_t> cols;
  for (int32_t d = 0; d < num_devices_; ++d) {
    cols.clear();
    bool has_shared = false;
    for (int s = 0; s < num_slots_; ++s) {
      const int32_t u = mapping_.unknown(d, s);
      if (u < 0 || compact[u] < 0) continue;
      cols.push_back(compact[u]);
      has_shared |= mapping_.owner(u) < 0;
    }
    std::sort(cols.begin(), cols.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    if (cols.empty()) continue;
    if (has_shared) {
      auto [it, inserted] = shared_blocks.emplace(
          cols, static_cast<int32_t>(request.blocks.size()));
      if (inserted) request.blocks.push_back(cols);
      (*device_block)[d] = it->second;
    } else {
      (*device_block)[d] = static_cast<int32_t>(request.blocks.size());
      request.blocks.push_back(cols);
    }
  }
  if (options_.gauge == GaugePolicy::kSumToZero) {
    for (const auto& conds : component_conditions_) {
      for (size_t a = 0; a < conds.size(); ++a) {
        if (request.products.size() <= a) request.products.emplace_back();
        for (const auto& [u, b] : conds[a]) {
          if (compact[u] >= 0) request.products[a].emplace_back(compact[u], b);
        }
      }
    }
  }
  direction_products_ = request.products.size();
  // Scale gauges under sum-to-zero: the whole covariance of the component
  // (small networks only), one block over its estimated unknowns.
  constexpr size_t kMaxDenseUnknowns = 2000;
  scale_covariance_.clear();
  if (options_.gauge == GaugePolicy::kSumToZero && !scale_pins_.empty()) {
    std::vector<int32_t> pin_of(num_devices_, -1);
    for (size_t p = 0; p < scale_pins_.size(); ++p) {
      for (int32_t d : scale_pins_[p].devices) {
        pin_of[d] = static_cast<int32_t>(p);
      }
      scale_covariance_.push_back({p, {}, {}, -1});
    }
    // Unknowns in increasing order have increasing compact indices.
    for (int32_t u = 0; u < mapping_.num_unknowns(); ++u) {
      const int32_t owner = mapping_.owner(u);
      if (compact[u] < 0 || owner < 0 || pin_of[owner] < 0) continue;
      ScaleCovariance& sc = scale_covariance_[pin_of[owner]];
      sc.unknowns.push_back(u);
      sc.columns.push_back(compact[u]);
    }
    for (ScaleCovariance& sc : scale_covariance_) {
      if (sc.columns.empty() || sc.columns.size() > kMaxDenseUnknowns) {
        continue;
      }
      sc.block = static_cast<int64_t>(request.blocks.size());
      request.blocks.push_back(sc.columns);
    }
  }
  return request;
}

// The covariance of the reported values. Reference gauge: s²·C on the
// estimated unknowns, zero for pinned ones. Sum-to-zero: the reported
// values are P x + const with P = I − V G⁻¹ Bᵀ (V, B and G = BᵀV as in the
// shift), whose covariance is s²·P C Pᵀ = s²·(C − V G⁻¹ Yᵀ − Y G⁻ᵀ Vᵀ +
// V G⁻¹ BᵀY G⁻ᵀ Vᵀ) with Y = C B, entry by entry for the pairs reported.
void StageSolver::StoreUncertainty(const CovarianceResult& cofactor,
                                   const CovarianceRequest& request,
                                   const std::vector<int32_t>& device_block,
                                   const std::vector<int32_t>& compact,
                                   const FitStatistics& statistics) {
  // A stage without standard errors after one with them (iterative): say
  // so in a note and keep the earlier stage's.
  auto skip = [&](const std::string& why) {
    if (uncertainty_.available) {
      notes_.push_back(
          "uncertainty: no standard errors for the stage's "
          "parameters: " +
          why);
    } else {
      uncertainty_.skipped_because = why;
    }
  };
  if (!cofactor.computed) {
    skip(cofactor.skipped_because);
    return;
  }
  double s2 = 1.0;
  if (options_.weights_are_inverse_variances) {
    uncertainty_.scale = "a priori: the weights are inverse variances";
  } else if (statistics.degrees_of_freedom > 0) {
    s2 = statistics.reduced_chi2;
    uncertainty_.scale = "a posteriori: scaled by chi2/dof = " +
                         FormatSignificant(statistics.reduced_chi2, 6);
  } else {
    skip("no degrees of freedom left to estimate the noise level");
    return;
  }
  const bool projected = options_.gauge == GaugePolicy::kSumToZero;
  uncertainty_.available = true;
  const int32_t n = mapping_.num_unknowns();
  // Per component: directions as dense columns over unknowns, G⁻¹ and WᵀY.
  std::vector<int32_t> component_of(n, -1);
  const size_t k_max = direction_products_;
  std::vector<std::vector<double>> direction(k_max);
  std::vector<Eigen::MatrixXd> g_inverse(component_unknowns_.size());
  std::vector<Eigen::MatrixXd> wty(component_unknowns_.size());
  if (projected) {
    for (auto& dense : direction) dense.assign(n, 0.0);
    for (size_t c = 0; c < component_unknowns_.size(); ++c) {
      const auto& dirs = component_directions_[c];
      if (dirs.empty()) continue;
      const int k = static_cast<int>(dirs.size());
      for (int32_t u : component_unknowns_[c]) {
        component_of[u] = static_cast<int32_t>(c);
      }
      const auto& conds = component_conditions_[c];
      for (int a = 0; a < k; ++a) {
        for (const auto& [u, x] : dirs[a]) direction[a][u] = x;
      }
      // G = BᵀV and H = BᵀCB (B: the conditions; C·B: the products).
      Eigen::MatrixXd gram(k, k), w_y = Eigen::MatrixXd::Zero(k, k);
      for (int a = 0; a < k; ++a) {
        for (int b = 0; b < k; ++b) gram(a, b) = Dot(conds[a], direction[b]);
        for (const auto& [u, w] : conds[a]) {
          if (compact[u] < 0) continue;
          for (int b = 0; b < k; ++b) {
            w_y(a, b) += w * cofactor.product[b][compact[u]];
          }
        }
      }
      g_inverse[c] = gram.completeOrthogonalDecomposition().pseudoInverse();
      wty[c] = w_y;
    }
  }
  auto shifted = [&](int32_t u) {
    return removal_[u] == Removal::kNone || removal_[u] == Removal::kPinned;
  };
  // C between two unknowns of device d (both estimated or pinned).
  auto base = [&](int32_t d, int32_t u, int32_t v) {
    const int32_t ju = compact[u], jv = compact[v];
    if (ju < 0 || jv < 0) return 0.0;
    if (ju == jv) return cofactor.variance[ju];
    const int32_t b = device_block[d];
    if (b < 0) return std::numeric_limits<double>::quiet_NaN();
    const auto& cols = request.blocks[b];
    const auto pu = std::lower_bound(cols.begin(), cols.end(), ju);
    const auto pv = std::lower_bound(cols.begin(), cols.end(), jv);
    return cofactor
        .block[b][(pu - cols.begin()) * cols.size() + (pv - cols.begin())];
  };
  auto covariance = [&](int32_t d, int32_t u, int32_t v) {
    double c = base(d, u, v);
    const int32_t comp = projected ? component_of[u] : -1;
    if (comp >= 0 && component_of[v] == comp) {
      const int k = static_cast<int>(component_directions_[comp].size());
      Eigen::VectorXd vu(k), vv(k), yu(k), yv(k);
      for (int a = 0; a < k; ++a) {
        vu(a) = direction[a][u];
        vv(a) = direction[a][v];
        yu(a) = compact[u] >= 0 ? cofactor.product[a][compact[u]] : 0.0;
        yv(a) = compact[v] >= 0 ? cofactor.product[a][compact[v]] : 0.0;
      }
      // (P C Pᵀ)_uv with P = I − V G⁻¹ Bᵀ.
      const Eigen::MatrixXd& gi = g_inverse[comp];
      c += -vu.dot(gi * yv) - yu.dot(gi.transpose() * vv) +
           vu.dot(gi * wty[comp] * gi.transpose() * vv);
    }
    return s2 * c;
  };
  const int slots = num_slots_;
  for (int32_t d = 0; d < num_devices_; ++d) {
    for (int a = 0; a < slots; ++a) {
      const int32_t u = mapping_.unknown(d, a);
      if (u < 0 || !shifted(u)) continue;
      for (int b = 0; b < slots; ++b) {
        const int32_t v = mapping_.unknown(d, b);
        if (v < 0 || !shifted(v)) continue;
        const double c = covariance(d, u, v);
        uncertainty_
            .covariance[(static_cast<size_t>(d) * slots + a) * slots + b] = c;
        if (a == b) {
          uncertainty_.sigma[static_cast<size_t>(d) * slots + a] =
              std::sqrt(std::max(c, 0.0));
        }
      }
    }
  }
  if (projected && !scale_pins_.empty())
    StoreScaleGaugeUncertainty(cofactor, s2);
}

}  // namespace macrocal::calibration_internal
