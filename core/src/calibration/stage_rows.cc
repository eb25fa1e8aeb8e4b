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

std::string StageSolver::DeviceOf(int32_t u) const {
  const int32_t owner = mapping_.owner(u);
  return owner >= 0 ? obs_.devices.name(owner) : std::string("all devices");
}

std::string StageSolver::UnknownName(int32_t u) const {
  std::vector<int> slots;
  for (const int64_t* k = mapping_.members_begin(u);
       k != mapping_.members_end(u); ++k) {
    const int s = static_cast<int>(*k % num_slots_);
    if (std::find(slots.begin(), slots.end(), s) == slots.end()) {
      slots.push_back(s);
    }
  }
  std::string name;
  for (size_t i = 0; i < slots.size(); ++i) {
    if (i > 0) name += "=";
    name += specs_[slots[i]].name;
  }
  return name + "[" + DeviceOf(u) + "]";
}

void StageSolver::BuildMapping(const Stage& stage) {
  const ParameterConstraints constraints = model_.constraints();
  for (int32_t d = 0; d < num_devices_; ++d) {
    for (int s : constraints.fixed_slots) mapping_.Fix(d, s, FixReason::kModel);
    for (const auto& group : constraints.tied_slots) {
      for (size_t i = 1; i < group.size(); ++i) {
        mapping_.Tie(d, group[0], d, group[i]);
      }
    }
    for (int s : constraints.shared_slots) mapping_.Tie(0, s, d, s);
    for (int s = 0; s < num_slots_; ++s) {
      switch (stage.role[specs_[s].role]) {
        case RoleTreatment::kFree:
          break;
        case RoleTreatment::kFixed:
          mapping_.Fix(d, s, FixReason::kMethod);
          break;
        case RoleTreatment::kShared:
          mapping_.Tie(0, s, d, s);
          break;
      }
    }
  }
  for (int32_t d : stage.fixed_devices) {
    for (int s = 0; s < num_slots_; ++s) mapping_.Fix(d, s, FixReason::kMethod);
  }
  if (!user_.held.empty()) {
    for (int32_t d = 0; d < num_devices_; ++d) {
      for (int s = 0; s < num_slots_; ++s) {
        if (user_.held[static_cast<size_t>(d) * num_slots_ + s]) {
          mapping_.Fix(d, s, FixReason::kModel);
        }
      }
    }
  }
  mapping_.Finalize();
}

void StageSolver::BuildRows(const Stage& stage) {
  const int width = rows_.num_terms();
  system_ = SparseRows();
  system_.num_columns = mapping_.num_unknowns();
  system_.width = width;
  row_used_.assign(obs_.size(), 0);
  const bool weighted = !obs_.weight.empty();
  // Room for every row up front: growing by doubling would hold up to three
  // times the final system at once.
  int64_t rows_wanted = 0;
  for (int64_t i = 0; i < obs_.size(); ++i) {
    rows_wanted += stage.mask.empty() || stage.mask[i];
  }
  if (user_.any_prior) {
    for (int32_t d = 0; d < num_devices_; ++d) {
      for (int s = 0; s < num_slots_; ++s) {
        const size_t key = static_cast<size_t>(d) * num_slots_ + s;
        rows_wanted +=
            mapping_.unknown(d, s) >= 0 && !std::isnan(user_.prior_mean[key]);
      }
    }
  }
  system_.column.reserve(static_cast<size_t>(rows_wanted) * width);
  system_.value.reserve(static_cast<size_t>(rows_wanted) * width);
  system_.rhs.reserve(static_cast<size_t>(rows_wanted));
  if (weighted || user_.any_prior) {
    system_.weight.reserve(static_cast<size_t>(rows_wanted));
  }
  row_of_.clear();
  row_of_.reserve(static_cast<size_t>(rows_wanted));
  std::vector<int32_t> cols(width);
  std::vector<double> vals(width);
  for (int64_t i = 0; i < obs_.size(); ++i) {
    if (!stage.mask.empty() && !stage.mask[i]) continue;
    double rhs = rows_.target[i] - rows_.offset[i];
    bool usable = true;
    bool any_free = false;
    for (int k = 0; k < width; ++k) {
      const Term& term = rows_.terms[k];
      const int32_t d = term.endpoint == 0 ? obs_.source[i] : obs_.target[i];
      const double a = rows_.coefficients[i * width + k];
      const int32_t u = mapping_.unknown(d, term.slot);
      cols[k] = u;
      vals[k] = a;
      if (u < 0) {
        if (!values_.usable(d, term.slot)) {
          usable = false;
          break;
        }
        rhs -= a * values_.value(d, term.slot);
      } else {
        any_free = true;
      }
    }
    if (!usable || !any_free) continue;
    row_used_[i] = 1;
    row_of_.push_back(i);
    system_.column.insert(system_.column.end(), cols.begin(), cols.end());
    system_.value.insert(system_.value.end(), vals.begin(), vals.end());
    system_.rhs.push_back(rhs);
    if (weighted) system_.weight.push_back(obs_.weight[i]);
  }
  observation_rows_ = static_cast<int64_t>(row_of_.size());
  // Priors: one row θ = mean with weight 1/σ² per prior on a free unknown.
  has_prior_.assign(mapping_.num_unknowns(), 0);
  if (user_.any_prior) {
    if (system_.weight.empty()) {
      system_.weight.resize(static_cast<size_t>(observation_rows_), 1.0);
    }
    for (int32_t d = 0; d < num_devices_; ++d) {
      for (int s = 0; s < num_slots_; ++s) {
        const size_t key = static_cast<size_t>(d) * num_slots_ + s;
        const int32_t u = mapping_.unknown(d, s);
        if (u < 0 || std::isnan(user_.prior_mean[key])) continue;
        has_prior_[u] = 1;
        row_of_.push_back(-1);
        for (int k = 0; k < width; ++k) {
          system_.column.push_back(k == 0 ? u : -1);
          system_.value.push_back(k == 0 ? 1.0 : 0.0);
        }
        system_.rhs.push_back(user_.prior_mean[key]);
        system_.weight.push_back(user_.prior_weight[key]);
      }
    }
  }
  system_.num_rows = static_cast<int64_t>(row_of_.size());
}

void StageSolver::ReduceRows(std::vector<int32_t>* compact,
                             std::vector<int32_t>* expand,
                             SparseRows* reduced) {
  const int32_t n = mapping_.num_unknowns();
  compact->assign(n, -1);
  expand->clear();
  for (int32_t u = 0; u < n; ++u) {
    if (removal_[u] == Removal::kNone) {
      (*compact)[u] = static_cast<int32_t>(expand->size());
      expand->push_back(u);
    }
  }
  // Only the columns, the right-hand side and the weights (reweighted by a
  // robust loss) differ from system_'s: its values move over once instead
  // of being copied. From then on system_.value is empty; later calls and
  // the statistics read only its columns, right-hand side, weights and
  // sizes.
  if (reduced->value.empty()) reduced->value = std::move(system_.value);
  reduced->num_rows = system_.num_rows;
  reduced->width = system_.width;
  reduced->column = system_.column;
  reduced->rhs = system_.rhs;
  reduced->weight = system_.weight;
  reduced->num_columns = static_cast<int32_t>(expand->size());
  const int width = system_.width;
  for (int64_t r = 0; r < reduced->num_rows; ++r) {
    for (int k = 0; k < width; ++k) {
      int32_t& u = reduced->column[r * width + k];
      if (u < 0) continue;
      if ((*compact)[u] < 0) {
        reduced->rhs[r] -= reduced->value[r * width + k] * CurrentValue(u);
        u = -1;
      } else {
        u = (*compact)[u];
      }
    }
  }
}

}  // namespace macrocal::calibration_internal
