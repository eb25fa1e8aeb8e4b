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

// Unknowns shared across devices (a network-wide slot) can be inseparable
// from the devices' own unknowns even when every device block and the shared
// block are each of full rank: a role-wise stage where every receiver hears
// one distance cannot tell one network-wide exponent from the receivers'
// offsets. The shared unknowns are identifiable iff the Schur complement
//   S = G_ss − Σ_g C_gᵀ G_gg⁺ C_g
// (G_gg: device g's Gram over its unknowns still free, C_g: its cross Gram
// with the shared ones, unit-scaled columns) has full rank; each null
// direction holds one shared unknown, as for a device. The block sum is that
// Schur complement only when the device blocks are orthogonal, i.e. no row
// has free unknowns of two devices (role-wise stages, where one role is
// fixed); otherwise nothing is held here and the rank check of the solve
// reports any deficiency.
void StageSolver::HoldSharedAgainstDevices(
    const std::vector<std::vector<int32_t>>& members, int32_t shared_group,
    const std::vector<int32_t>& group_of, const std::vector<int32_t>& position,
    const std::vector<double>& gram, int max_size,
    std::vector<std::string>* hold_notes) {
  if (shared_group < 0 || members.size() < 2) return;
  std::vector<int32_t> shared;
  for (int32_t u : members[shared_group]) {
    if (removal_[u] == Removal::kNone) shared.push_back(u);
  }
  const int k = static_cast<int>(shared.size());
  if (k == 0) return;
  std::vector<int32_t> shared_pos(mapping_.num_unknowns(), -1);
  for (int i = 0; i < k; ++i) shared_pos[shared[i]] = i;
  const size_t block = static_cast<size_t>(max_size) * max_size;
  // Cross Gram per device group, max_size × k.
  std::vector<double> cross(members.size() * static_cast<size_t>(max_size) * k,
                            0.0);
  const int width = system_.width;
  for (int64_t r = 0; r < system_.num_rows; ++r) {
    const double w = system_.weight.empty() ? 1.0 : system_.weight[r];
    int32_t row_group = -1;
    for (int a = 0; a < width; ++a) {
      const int32_t ua = system_.column[r * width + a];
      if (ua < 0 || group_of[ua] < 0 || group_of[ua] == shared_group ||
          removal_[ua] != Removal::kNone) {
        continue;
      }
      if (row_group >= 0 && row_group != group_of[ua]) return;
      row_group = group_of[ua];
      const double va = system_.value[r * width + a] / norm_[ua];
      for (int b = 0; b < width; ++b) {
        const int32_t ub = system_.column[r * width + b];
        if (ub < 0 || shared_pos[ub] < 0) continue;
        const double vb = system_.value[r * width + b] / norm_[ub];
        cross[(group_of[ua] * static_cast<size_t>(max_size) + position[ua]) *
                  k +
              shared_pos[ub]] += w * va * vb;
      }
    }
  }
  Eigen::MatrixXd schur(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) {
      schur(a, b) = gram[shared_group * block + position[shared[a]] * max_size +
                         position[shared[b]]];
    }
  }
  // Per device group: its free unknowns and G_gg⁺ C_g, kept for the null
  // directions.
  struct Part {
    std::vector<int32_t> unknowns;
    Eigen::MatrixXd solve;  // G_gg⁺ C_g, |unknowns| × k
  };
  std::vector<Part> parts;
  for (size_t g = 0; g < members.size(); ++g) {
    if (static_cast<int32_t>(g) == shared_group) continue;
    std::vector<int> idx;
    for (size_t p = 0; p < members[g].size(); ++p) {
      if (removal_[members[g][p]] == Removal::kNone) {
        idx.push_back(static_cast<int>(p));
      }
    }
    const int m = static_cast<int>(idx.size());
    if (m == 0) continue;
    Eigen::MatrixXd gg(m, m), c(m, k);
    for (int a = 0; a < m; ++a) {
      for (int b = 0; b < m; ++b) {
        gg(a, b) = gram[g * block + idx[a] * max_size + idx[b]];
      }
      for (int j = 0; j < k; ++j) {
        c(a, j) = cross[(g * static_cast<size_t>(max_size) + idx[a]) * k + j];
      }
    }
    if (c.cwiseAbs().maxCoeff() == 0.0) continue;
    Part part;
    for (int a = 0; a < m; ++a) part.unknowns.push_back(members[g][idx[a]]);
    part.solve = gg.completeOrthogonalDecomposition().solve(c);
    schur -= c.transpose() * part.solve;
    parts.push_back(std::move(part));
  }
  if (parts.empty()) return;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(schur);
  std::vector<int> chosen;
  for (int e = 0; e < k; ++e) {
    if (eig.eigenvalues()(e) >= kLocalRankTolerance) continue;
    Eigen::VectorXd z = eig.eigenvectors().col(e);
    for (int p : chosen) z(p) = 0.0;
    const double zmax = z.cwiseAbs().maxCoeff();
    if (zmax < 1e-12) continue;
    int pick = -1;
    bool pick_first = false;
    for (int p = 0; p < k; ++p) {
      if (std::abs(z(p)) <= 0.1 * zmax) continue;
      const int slot =
          static_cast<int>(*mapping_.members_begin(shared[p]) % num_slots_);
      const bool first = specs_[slot].hold_first;
      if (pick < 0 || first == pick_first || (first && !pick_first)) {
        pick = p;
        pick_first = first;
      }
    }
    chosen.push_back(pick);
    const int32_t u = shared[pick];
    removal_[u] = Removal::kHeld;
    Hold hold{u, {}};
    for (int p = 0; p < k; ++p) {
      if (std::abs(z(p)) >= 1e-9 * zmax) {
        hold.null_direction.emplace_back(shared[p], z(p));
      }
    }
    std::string example;
    for (const Part& part : parts) {
      const Eigen::VectorXd y = -part.solve * z;
      for (size_t a = 0; a < part.unknowns.size(); ++a) {
        if (std::abs(y(static_cast<Eigen::Index>(a))) < 1e-9 * zmax) continue;
        const int32_t v = part.unknowns[a];
        hold.null_direction.emplace_back(v, y(static_cast<Eigen::Index>(a)));
        if (example.empty()) {
          example =
              " (for example, changing it by 1 and " + UnknownName(v) + " by " +
              FormatSignificant((y(static_cast<Eigen::Index>(a)) / norm_[v]) /
                                    (z(pick) / norm_[u]),
                                6) +
              ", with the other devices' parameters moved alike, "
              "leaves every prediction unchanged)";
        }
      }
    }
    holds_.push_back(std::move(hold));
    hold_notes->push_back("the data cannot separate " + UnknownName(u) +
                          " from the parameters of the individual devices" +
                          example + "; " + UnknownName(u) + " is held at " +
                          FormatSignificant(CurrentValue(u), 6));
  }
}

}  // namespace macrocal::calibration_internal
