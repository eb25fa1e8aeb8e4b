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

void StageSolver::AnalyseLocalIdentifiability() {
  const int32_t n = mapping_.num_unknowns();
  std::vector<std::string> hold_notes;
  // Group unknowns by owning device (shared unknowns form one extra group).
  std::vector<int32_t> group_of(n, -1), position(n, -1);
  std::vector<int32_t> device_group(num_devices_, -1);
  std::vector<std::vector<int32_t>> members;
  int32_t shared_group = -1;
  for (int32_t u = 0; u < n; ++u) {
    if (removal_[u] != Removal::kNone) continue;
    const int32_t owner = mapping_.owner(u);
    int32_t g;
    if (owner < 0) {
      if (shared_group < 0) {
        shared_group = static_cast<int32_t>(members.size());
        members.emplace_back();
      }
      g = shared_group;
    } else {
      if (device_group[owner] < 0) {
        device_group[owner] = static_cast<int32_t>(members.size());
        members.emplace_back();
      }
      g = device_group[owner];
    }
    group_of[u] = g;
    position[u] = static_cast<int32_t>(members[g].size());
    members[g].push_back(u);
  }
  int max_size = 0;
  for (const auto& m : members) {
    max_size = std::max(max_size, static_cast<int>(m.size()));
  }
  const size_t block = static_cast<size_t>(max_size) * max_size;
  std::vector<double> gram(members.size() * block, 0.0);
  const int width = system_.width;
  for (int64_t r = 0; r < system_.num_rows; ++r) {
    const double w = system_.weight.empty() ? 1.0 : system_.weight[r];
    for (int a = 0; a < width; ++a) {
      const int32_t ua = system_.column[r * width + a];
      if (ua < 0 || group_of[ua] < 0) continue;
      const double va = system_.value[r * width + a] / norm_[ua];
      for (int b = 0; b < width; ++b) {
        const int32_t ub = system_.column[r * width + b];
        if (ub < 0 || group_of[ub] != group_of[ua]) continue;
        const double vb = system_.value[r * width + b] / norm_[ub];
        gram[group_of[ua] * block + position[ua] * max_size + position[ub]] +=
            w * va * vb;
      }
    }
  }
  for (size_t g = 0; g < members.size(); ++g) {
    const int size = static_cast<int>(members[g].size());
    if (size < 2) continue;  // a single unknown with information is fine
    Eigen::MatrixXd m(size, size);
    for (int a = 0; a < size; ++a) {
      for (int b = 0; b < size; ++b)
        m(a, b) = gram[g * block + a * max_size + b];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
    const double top = std::max(1.0, eig.eigenvalues().maxCoeff());
    std::vector<Eigen::VectorXd> nulls;
    for (int e = 0; e < size; ++e) {
      if (eig.eigenvalues()(e) < kLocalRankTolerance * top) {
        nulls.push_back(eig.eigenvectors().col(e));
      }
    }
    if (nulls.empty()) continue;
    // One parameter to hold per null direction: in order of preference
    // (those the model marks to hold first, then the later-declared), each
    // one the null space moves substantially and independently of those
    // already picked. The null space is then written in the basis that moves
    // exactly one picked parameter each, so the choice does not depend on
    // the eigen solver's basis (nor on the data's units).
    const int k = static_cast<int>(nulls.size());
    Eigen::MatrixXd basis(size, k);
    for (int j = 0; j < k; ++j) basis.col(j) = nulls[j];
    std::vector<int> order(size);
    for (int p = 0; p < size; ++p) order[p] = size - 1 - p;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      const auto first = [&](int p) {
        return specs_[*mapping_.members_begin(members[g][p]) % num_slots_]
            .hold_first;
      };
      return first(a) && !first(b);
    });
    double largest_row = 0;
    for (int p = 0; p < size; ++p) {
      largest_row = std::max(largest_row, basis.row(p).norm());
    }
    std::vector<int> pivots;
    std::vector<Eigen::VectorXd> accepted;  // orthonormal, in R^k
    for (int p : order) {
      if (static_cast<int>(pivots.size()) == k) break;
      Eigen::VectorXd r = basis.row(p).transpose();
      for (const Eigen::VectorXd& q : accepted) r -= q.dot(r) * q;
      if (r.norm() <= 0.1 * largest_row) continue;
      pivots.push_back(p);
      accepted.push_back(r / r.norm());
    }
    std::sort(pivots.begin(), pivots.end());
    Eigen::MatrixXd at_pivots(pivots.size(), k);
    for (size_t i = 0; i < pivots.size(); ++i) {
      at_pivots.row(static_cast<Eigen::Index>(i)) = basis.row(pivots[i]);
    }
    // Columns moving one pivot each (a least-squares inverse when fewer
    // pivots than directions were found: then the rest is left to the
    // solver's rank check).
    const Eigen::MatrixXd directions =
        basis * at_pivots.completeOrthogonalDecomposition().pseudoInverse();
    for (size_t j = 0; j < pivots.size(); ++j) {
      const Eigen::VectorXd z = directions.col(static_cast<Eigen::Index>(j));
      const double zmax = z.cwiseAbs().maxCoeff();
      const int pick = pivots[j];
      const int32_t u = members[g][pick];
      removal_[u] = Removal::kHeld;
      Hold hold{u, {}};
      std::string combination;
      for (int p = 0; p < size; ++p) {
        if (std::abs(z(p)) < 1e-9 * zmax) continue;
        hold.null_direction.emplace_back(members[g][p], z(p));
        // Change in the unscaled parameter per unit change of the held one.
        const double ratio =
            (z(p) / norm_[members[g][p]]) / (z(pick) / norm_[u]);
        if (p != pick) {
          combination += " and " + UnknownName(members[g][p]) + " by " +
                         FormatSignificant(ratio, 6);
        }
      }
      holds_.push_back(std::move(hold));
      hold_notes.push_back("the data cannot separate " + UnknownName(u) +
                           " from the other "
                           "parameters of " +
                           DeviceOf(u) + ": changing it by 1" + combination +
                           " leaves every prediction unchanged; " +
                           UnknownName(u) + " is held at " +
                           FormatSignificant(CurrentValue(u), 6));
    }
  }
  HoldSharedAgainstDevices(members, shared_group, group_of, position, gram,
                           max_size, &hold_notes);
  // Many devices in the same situation (a role-wise stage where every
  // device sees one distance): one note with the first example.
  if (hold_notes.size() <= 3) {
    for (std::string& note : hold_notes) notes_.push_back(std::move(note));
  } else {
    std::string devices;
    for (size_t h = 0; h < holds_.size() && h < 8; ++h) {
      devices += (h ? ", " : "") + UnknownName(holds_[h].unknown);
    }
    notes_.push_back(std::to_string(hold_notes.size()) +
                     " parameters are held because the data cannot separate "
                     "them from another parameter of the same device (" +
                     devices + (holds_.size() > 8 ? ", ..." : "") +
                     "); for example, " + hold_notes.front());
  }
}

void StageSolver::NoteRolesNeverPlayed(const Stage& stage) {
  if (stage.unreached_keep_default) return;
  const std::vector<std::string> roles = model_.roles();
  for (int role = 0; role < 2; ++role) {
    if (stage.role[role] != RoleTreatment::kFree) continue;
    std::vector<std::string> names;
    std::string parameters;
    for (int s = 0; s < num_slots_; ++s) {
      if (specs_[s].role != role) continue;
      parameters += (parameters.empty() ? "" : ", ") + specs_[s].name;
    }
    int64_t count = 0;
    for (int32_t d = 0; d < num_devices_; ++d) {
      bool any = false, all_empty = true;
      for (int s = 0; s < num_slots_; ++s) {
        if (specs_[s].role != role) continue;
        const int32_t u = mapping_.unknown(d, s);
        if (u < 0 || mapping_.owner(u) != d) continue;
        any = true;
        all_empty &= removal_[u] == Removal::kUnidentified;
      }
      if (any && all_empty) {
        if (++count <= 5) names.push_back(obs_.devices.name(d));
      }
    }
    if (count == 0) continue;
    std::string list;
    for (size_t i = 0; i < names.size(); ++i)
      list += (i ? ", " : "") + names[i];
    if (count > 5) list += " and " + std::to_string(count - 5) + " more";
    notes_.push_back(
        std::to_string(count) + " device(s) never act as " + roles[role] +
        " in these observations (" + list + "): their " + roles[role] +
        " parameters (" + parameters +
        ") cannot be determined and are reported unidentified; observations "
        "with these devices as " +
        roles[role] + " would determine them");
  }
}

std::string StageSolver::DescribeNullDirections(
    const SparseRows& reduced, const std::vector<int32_t>& dependent,
    const std::vector<int32_t>& expand) const {
  // For a dependent column j: least squares of a_j on the remaining
  // columns, z = argmin ‖A' z − a_j‖; if a_j = A' z (to rounding), e_j − z
  // is a direction no prediction sees.
  std::vector<int32_t> remap(reduced.num_columns, 0);
  std::vector<uint8_t> is_dependent(reduced.num_columns, 0);
  for (int32_t j : dependent) is_dependent[j] = 1;
  int32_t next = 0;
  for (int32_t j = 0; j < reduced.num_columns; ++j) {
    remap[j] = is_dependent[j] ? -1 : next++;
  }
  std::string text;
  const int width = reduced.width;
  const std::vector<double> norm = ColumnNorms(reduced);
  const size_t shown = std::min<size_t>(dependent.size(), 2);
  for (size_t t = 0; t < shown; ++t) {
    const int32_t j = dependent[t];
    SparseRows rest = reduced;
    rest.num_columns = next;
    double target2 = 0;
    for (int64_t r = 0; r < rest.num_rows; ++r) {
      double a = 0;
      for (int k = 0; k < width; ++k) {
        int32_t& c = rest.column[r * width + k];
        if (c == j) a += rest.value[r * width + k];
        c = c < 0 ? -1 : remap[c];
      }
      rest.rhs[r] = a;
      target2 += (rest.weight.empty() ? 1.0 : rest.weight[r]) * a * a;
    }
    Result<LeastSquaresSolution> z = SolveSparseLeastSquares(rest);
    if (!z.ok() || !z->dependent.empty() || z->weighted_rss > 1e-12 * target2) {
      continue;
    }
    // The direction in parameter terms, largest moves first.
    std::vector<std::pair<double, int32_t>> moves = {{1.0, j}};
    for (int32_t c = 0; c < reduced.num_columns; ++c) {
      // Moves too small to change a prediction by 1e-8 of what column j
      // does are rounding.
      if (remap[c] >= 0 &&
          std::abs(z->x[remap[c]]) * norm[c] > 1e-8 * norm[j]) {
        moves.emplace_back(-z->x[remap[c]], c);
      }
    }
    std::sort(moves.begin(), moves.end(), [](const auto& a, const auto& b) {
      return std::abs(a.first) > std::abs(b.first);
    });
    std::string d;
    const size_t listed = std::min<size_t>(moves.size(), 6);
    for (size_t i = 0; i < listed; ++i) {
      d += (i ? ", " : "") + UnknownName(expand[moves[i].second]) + " by " +
           FormatSignificant(moves[i].first, 6);
    }
    if (moves.size() > listed) {
      d += " and " + std::to_string(moves.size() - listed) + " more";
    }
    text += (text.empty() ? "" : "; ") + std::string("changing ") + d +
            " together leaves every prediction unchanged";
  }
  return text;
}

}  // namespace macrocal::calibration_internal
