#include "faults/leverage.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "macrocal/parameter_mapping.h"
#include "macrocal/sparse_least_squares.h"

namespace macrocal::faults_internal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The unknowns of the fit: every estimated (device, slot), with the model's
// tied slots (within a device) and shared slots (across devices) as one.
ParameterMapping EstimatedUnknowns(const std::vector<ParameterSpec>& specs,
                                   const ParameterConstraints& constraints,
                                   const ParameterValues& values) {
  const int slots = static_cast<int>(specs.size());
  const int32_t n = values.num_devices();
  ParameterMapping mapping(n, slots);
  for (int32_t d = 0; d < n; ++d) {
    for (int s = 0; s < slots; ++s) {
      if (values.status(d, s) != ParameterStatus::kEstimated) {
        mapping.Fix(d, s, FixReason::kMethod);
      }
    }
    for (const std::vector<int>& group : constraints.tied_slots) {
      for (size_t k = 1; k < group.size(); ++k) {
        mapping.Tie(d, group[0], d, group[k]);
      }
    }
  }
  for (int s : constraints.shared_slots) {
    for (int32_t d = 1; d < n; ++d) mapping.Tie(0, s, d, s);
  }
  mapping.Finalize();
  return mapping;
}

// Sparse rows with their covariance blocks: h_i = w_i a_iᵀ C_b(i) a_i.
struct HatProblem {
  SparseRows rows;
  std::vector<int64_t> observation;   // per row
  std::vector<int32_t> block_of_row;  // per row
  std::vector<std::vector<int32_t>> blocks;
};

// Adds a row (unknown, coefficient), merging repeated unknowns.
void AddRow(std::vector<std::pair<int32_t, double>> entries, double weight,
            int64_t observation, HatProblem* p,
            std::map<std::vector<int32_t>, int32_t>* block_index) {
  std::sort(entries.begin(), entries.end());
  std::vector<std::pair<int32_t, double>> merged;
  for (const auto& [u, a] : entries) {
    if (!merged.empty() && merged.back().first == u) {
      merged.back().second += a;
    } else {
      merged.emplace_back(u, a);
    }
  }
  std::vector<int32_t> cols;
  for (const auto& [u, a] : merged) cols.push_back(u);
  auto [it, inserted] =
      block_index->emplace(cols, static_cast<int32_t>(p->blocks.size()));
  if (inserted) p->blocks.push_back(cols);
  p->block_of_row.push_back(it->second);
  p->observation.push_back(observation);
  SparseRows& r = p->rows;
  for (int k = 0; k < r.width; ++k) {
    const bool here = k < static_cast<int>(merged.size());
    r.column.push_back(here ? merged[k].first : -1);
    r.value.push_back(here ? merged[k].second : 0.0);
  }
  r.rhs.push_back(0.0);
  r.weight.push_back(weight);
  ++r.num_rows;
}

Result<std::vector<double>> HatDiagonalOfUsed(const HatProblem& p);

// h of every row of `p` (its quadratic form with the row's block of C).
Result<std::vector<double>> HatDiagonal(const HatProblem& p) {
  std::vector<double> h(p.rows.num_rows, kNan);
  if (p.rows.num_rows == 0 || p.rows.num_columns == 0) {
    std::fill(h.begin(), h.end(), 0.0);
    return h;
  }
  // Only the unknowns some row touches: one no row sees (a coefficient
  // that is zero in every row) changes no leverage.
  HatProblem compact = p;
  std::vector<int32_t> index(p.rows.num_columns, -1);
  int32_t used = 0;
  for (int32_t& c : compact.rows.column) {
    if (c < 0) continue;
    if (index[c] < 0) index[c] = used++;
    c = index[c];
  }
  for (std::vector<int32_t>& block : compact.blocks) {
    for (int32_t& c : block) c = index[c];
  }
  compact.rows.num_columns = used;
  return HatDiagonalOfUsed(compact);
}

Result<std::vector<double>> HatDiagonalOfUsed(const HatProblem& p) {
  std::vector<double> h(p.rows.num_rows, kNan);
  CovarianceRequest request;
  request.blocks = p.blocks;
  request.max_factor_nonzeros = std::numeric_limits<double>::infinity();
  LeastSquaresOptions options;
  options.covariance = &request;
  Result<LeastSquaresSolution> solved =
      SolveSparseLeastSquares(p.rows, options);
  if (!solved.ok()) return solved.status();
  if (!solved->dependent.empty() || !solved->covariance.computed) {
    return Status(StatusCode::kNumerical,
                  "leverages: the fit's unknowns are not all determined; "
                  "fault detection needs a fit without free gauge directions");
  }
  const int w = p.rows.width;
  for (int64_t i = 0; i < p.rows.num_rows; ++i) {
    const std::vector<int32_t>& cols = p.blocks[p.block_of_row[i]];
    const std::vector<double>& c = solved->covariance.block[p.block_of_row[i]];
    const size_t m = cols.size();
    double q = 0;
    for (size_t a = 0; a < m; ++a) {
      const double xa = p.rows.value[static_cast<size_t>(i) * w + a];
      for (size_t b = 0; b < m; ++b) {
        q += xa * c[a * m + b] * p.rows.value[static_cast<size_t>(i) * w + b];
      }
    }
    h[i] = p.rows.weight[i] * q;
  }
  return h;
}

}  // namespace

Result<std::vector<double>> PairLeverages(const Model& model,
                                          const PairObservations& obs,
                                          const CalibrationResult& fit) {
  DesignRows design;
  if (Status s = model.Linearize(obs, fit.values, &design); !s.ok()) return s;
  const ParameterMapping mapping =
      EstimatedUnknowns(model.parameters(), model.constraints(), fit.values);
  HatProblem p;
  p.rows.width = design.num_terms();
  p.rows.num_columns = mapping.num_unknowns();
  std::map<std::vector<int32_t>, int32_t> block_index;
  const int k = design.num_terms();
  std::vector<int64_t> empty;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(fit.residual[i])) continue;
    std::vector<std::pair<int32_t, double>> entries;
    for (int t = 0; t < k; ++t) {
      const Term& term = design.terms[t];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      const int32_t u = mapping.unknown(d, term.slot);
      const double a = design.coefficients[static_cast<size_t>(i) * k + t];
      if (u >= 0 && a != 0) entries.emplace_back(u, a);
    }
    double weight = obs.weight_of(i);
    if (!fit.robust_weight.empty() && std::isfinite(fit.robust_weight[i])) {
      weight *= fit.robust_weight[i];
    }
    if (entries.empty()) {  // no estimated parameter: no leverage
      empty.push_back(i);
      continue;
    }
    AddRow(std::move(entries), weight, i, &p, &block_index);
  }
  Result<std::vector<double>> h = HatDiagonal(p);
  if (!h.ok()) return h.status();
  std::vector<double> out(obs.size(), kNan);
  for (int64_t r = 0; r < p.rows.num_rows; ++r) out[p.observation[r]] = (*h)[r];
  for (int64_t i : empty) out[i] = 0.0;
  return out;
}

Result<std::vector<double>> EventLeverages(
    const EventModel& model, const EventObservations& obs,
    const CalibrationResult& fit, const std::vector<double>& residual) {
  ReadingRows rows;
  if (Status s = model.LinearizeReadings(obs, fit.values, &rows); !s.ok()) {
    return s;
  }
  const ParameterMapping mapping =
      EstimatedUnknowns(model.parameters(), model.constraints(), fit.values);
  const int k = rows.num_slots();
  const std::vector<std::vector<int64_t>> by_event = obs.ByEvent();
  // Width: the most unknowns any event touches.
  int width = 0;
  for (const std::vector<int64_t>& event : by_event) {
    int count = 0;
    for (int64_t i : event) count += std::isfinite(residual[i]) ? k : 0;
    width = std::max(width, count);
  }
  HatProblem p;
  p.rows.width = std::max(width, 1);
  p.rows.num_columns = mapping.num_unknowns();
  std::map<std::vector<int32_t>, int32_t> block_index;
  std::vector<double> stimulus_share(obs.size(), kNan);
  for (const std::vector<int64_t>& event : by_event) {
    double total = 0;
    std::map<int32_t, double> mean;  // Σ_j (w_j / W) a_j over unknowns
    for (int64_t i : event) {
      if (std::isfinite(residual[i])) total += obs.weight_of(i);
    }
    if (!(total > 0)) continue;
    for (int64_t i : event) {
      if (!std::isfinite(residual[i])) continue;
      for (int t = 0; t < k; ++t) {
        const int32_t u = mapping.unknown(obs.device[i], rows.slots[t]);
        const double a = rows.coefficients[static_cast<size_t>(i) * k + t];
        if (u >= 0 && a != 0) mean[u] += obs.weight_of(i) / total * a;
      }
    }
    for (int64_t i : event) {
      if (!std::isfinite(residual[i])) continue;
      std::map<int32_t, double> row;
      for (const auto& [u, a] : mean) row[u] = -a;
      for (int t = 0; t < k; ++t) {
        const int32_t u = mapping.unknown(obs.device[i], rows.slots[t]);
        const double a = rows.coefficients[static_cast<size_t>(i) * k + t];
        if (u >= 0 && a != 0) row[u] += a;
      }
      std::vector<std::pair<int32_t, double>> entries;
      for (const auto& [u, a] : row) {
        if (a != 0) entries.emplace_back(u, a);
      }
      stimulus_share[i] = obs.weight_of(i) / total;
      if (entries.empty()) continue;  // only the stimulus share
      AddRow(std::move(entries), obs.weight_of(i), i, &p, &block_index);
    }
  }
  Result<std::vector<double>> h = HatDiagonal(p);
  if (!h.ok()) return h.status();
  std::vector<double> out = stimulus_share;
  for (int64_t r = 0; r < p.rows.num_rows; ++r) {
    const int64_t i = p.observation[r];
    out[i] = stimulus_share[i] + (*h)[r];
  }
  return out;
}

}  // namespace macrocal::faults_internal
