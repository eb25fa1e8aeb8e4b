// Weak corners: the parts of a stage's network that the observations do not
// determine beyond the declared gauge and the per-device holds (two devices
// hanging off the network by one link, a two-coloured network). The solve
// reports some columns as dependent; here the invisible directions behind
// them are found, in parameter terms, and the unknowns they move (their
// support) are marked invisible: those get status unidentified and no value.
// Every unknown outside the support has one value over all least-squares
// solutions, which the solve without the dependent columns gives.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/sparse_least_squares.h"

namespace macrocal::calibration_internal {
namespace {

// Parts whose first direction is solved for on its own to describe it (one
// factorisation each); the support of all comes from one solve with a
// combination of the dependent columns.
constexpr size_t kDescribedParts = 5;
// Unknowns whose move changes predictions by less than this, relative to
// what the dependent column does, are rounding, not part of a direction.
// The direct solver gives those moves to rounding; the iterative one to its
// tolerance times the conditioning (about 1e-8 at a relative residual of
// 1e-10 on large networks), so its threshold is wider.
constexpr double kSupportTolerance = 1e-8;
constexpr double kIterativeSupportTolerance = 1e-4;
double SupportTolerance(const LeastSquaresSolution& s) {
  return s.iterations > 0 ? kIterativeSupportTolerance : kSupportTolerance;
}
constexpr size_t kNamesInNote = 8;
constexpr size_t kPartsInNotes = 5;

int32_t Find(std::vector<int32_t>& parent, int32_t a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

std::string List(const std::vector<std::string>& names, size_t shown) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < shown; ++i) {
    s += (i ? ", " : "") + names[i];
  }
  if (names.size() > shown) {
    s += " and " + std::to_string(names.size() - shown) + " more";
  }
  return s;
}

}  // namespace

std::string StageSolver::RankCheckFinding(
    const std::vector<int32_t>& dependent,
    const std::vector<int32_t>& expand) const {
  std::vector<std::string> names;
  for (size_t i = 0; i < dependent.size() && i < kNamesInNote; ++i) {
    names.push_back(UnknownName(expand[dependent[i]]));
  }
  return "the iterative solver's rank check found " +
         std::to_string(dependent.size()) +
         " unknown(s) whose values depend on its starting point (a weak "
         "corner: " +
         List(names, kNamesInNote) +
         (dependent.size() > kNamesInNote ? ", …)" : ")");
}

Status StageSolver::CornerNeedsDirect(const std::string& finding,
                                      const Status& failed) {
  std::string why = failed.message();
  const size_t advice = why.find(": use the iterative solver");
  if (advice != std::string::npos) {
    why.resize(advice);
    why +=
        ": hold those parameters or give them priors, or fit where more "
        "memory is available";
  }
  return Status(failed.code(),
                finding + "; isolating it takes the direct solver, and " + why);
}

Status StageSolver::FindWeakParts(const SparseRows& reduced,
                                  std::vector<int32_t> dependent,
                                  const std::vector<int32_t>& expand,
                                  std::vector<WeakPart>* parts) {
  const int32_t m = reduced.num_columns;
  const int width = reduced.width;
  const std::vector<double> norm = ColumnNorms(reduced);
  std::vector<uint8_t> in_support(m, 0);
  struct Direction {
    int32_t column;  // the dependent column (reduced index)
    std::vector<std::pair<double, int32_t>> moves;  // (move, column)
  };
  std::vector<Direction> described;
  // The rest: `reduced` without the dependent columns, whose right-hand side
  // is set to a combination of the dependent columns before each solve.
  std::vector<uint8_t> is_dependent(m, 0);
  std::vector<int32_t> remap(m, 0), back;
  SparseRows rest;
  std::vector<double> coefficient(m, 0.0);
  auto build_rest = [&] {
    std::sort(dependent.begin(), dependent.end());
    dependent.erase(std::unique(dependent.begin(), dependent.end()),
                    dependent.end());
    std::fill(is_dependent.begin(), is_dependent.end(), 0);
    for (int32_t j : dependent) is_dependent[j] = 1;
    back.clear();
    for (int32_t j = 0; j < m; ++j) {
      remap[j] = is_dependent[j] ? -1 : static_cast<int32_t>(back.size());
      if (!is_dependent[j]) back.push_back(j);
    }
    rest = reduced;
    rest.num_columns = static_cast<int32_t>(back.size());
    for (int64_t r = 0; r < rest.num_rows; ++r) {
      for (int k = 0; k < width; ++k) {
        int32_t& c = rest.column[r * width + k];
        c = c < 0 ? -1 : remap[c];
      }
    }
  };
  // Solves Σ f_j a_j ≈ A' z over the columns that are not dependent.
  auto solve_for = [&](const std::vector<std::pair<int32_t, double>>& mix)
      -> Result<LeastSquaresSolution> {
    for (const auto& [j, f] : mix) coefficient[j] = f;
    for (int64_t r = 0; r < rest.num_rows; ++r) {
      double a = 0;
      for (int k = 0; k < width; ++k) {
        const int32_t c = reduced.column[r * width + k];
        if (c >= 0 && is_dependent[c]) {
          a += coefficient[c] * reduced.value[r * width + k];
        }
      }
      rest.rhs[r] = a;
    }
    for (const auto& [j, f] : mix) coefficient[j] = 0.0;
    return SolveSparseLeastSquares(rest, SolveOptions());
  };
  // Every dependent column at once, with unequal coefficients (so that no
  // two directions cancel where both move an unknown), each column scaled
  // to unit norm; `scale` is what the combination does to the predictions.
  auto combination = [&](double* scale) {
    std::vector<std::pair<int32_t, double>> mix;
    *scale = 0;
    for (size_t i = 0; i < dependent.size(); ++i) {
      const double f =
          1.0 + std::fmod(static_cast<double>(i) * 0.6180339887, 1.0);
      mix.emplace_back(dependent[i], f / norm[dependent[i]]);
      *scale += f;
    }
    *scale /= static_cast<double>(std::max<size_t>(1, mix.size()));
    return mix;
  };
  // 1. The whole dependent set: the solver names one dependent column per
  // failed factorisation, so solve until the rest has full rank (each round
  // adds at least one column; at most m rounds). The last solve gives the
  // support of every invisible direction at once.
  LeastSquaresSolution all;
  double all_scale = 0;
  build_rest();
  for (;;) {
    Result<LeastSquaresSolution> z = solve_for(combination(&all_scale));
    if (!z.ok()) return z.status();
    if (z->dependent.empty()) {
      all = std::move(z).value();
      break;
    }
    const size_t before = dependent.size();
    for (int32_t c : z->dependent) dependent.push_back(back[c]);
    build_rest();
    if (dependent.size() == before || back.empty()) {
      return Status(StatusCode::kNumerical,
                    "the rank deficiency of the stage could not be isolated: "
                    "the solve without the dependent columns found no new "
                    "one");
    }
  }
  for (int32_t j : dependent) in_support[j] = 1;
  for (size_t c = 0; c < back.size(); ++c) {
    if (std::abs(all.x[c]) * norm[back[c]] >
        SupportTolerance(all) * all_scale) {
      in_support[back[c]] = 1;
    }
  }
  // Mark the stage's unknowns: dependent ones leave the solve, the whole
  // support is reported unidentified.
  const int32_t n = mapping_.num_unknowns();
  invisible_.assign(n, 0);
  for (int32_t j : dependent) removal_[expand[j]] = Removal::kUnidentified;
  for (int32_t j = 0; j < m; ++j) {
    if (in_support[j]) invisible_[expand[j]] = 1;
  }

  // Parts: the support's devices joined by their observations (a direction
  // whose support falls apart into pieces no row joins is one direction per
  // piece, so a part is where directions live).
  std::vector<int32_t> parent(num_devices_);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<uint8_t> device_invisible(num_devices_, 0);
  for (int32_t u = 0; u < n; ++u) {
    if (invisible_[u] && mapping_.owner(u) >= 0) {
      device_invisible[mapping_.owner(u)] = 1;
    }
  }
  std::vector<int64_t> touching(num_devices_, 0);
  for (int64_t r = 0; r < observation_rows_; ++r) {
    const int32_t a = obs_.source[row_of_[r]], b = obs_.target[row_of_[r]];
    if (device_invisible[a] && device_invisible[b]) {
      parent[Find(parent, a)] = Find(parent, b);
    }
    touching[a] += device_invisible[a];
    if (b != a) touching[b] += device_invisible[b];
  }
  std::vector<int32_t> component_of_unknown(n, -1);
  for (size_t c = 0; c < component_unknowns_.size(); ++c) {
    for (int32_t u : component_unknowns_[c]) {
      component_of_unknown[u] = static_cast<int32_t>(c);
    }
  }
  std::vector<int32_t> part_of(num_devices_, -1);
  parts->clear();
  for (int32_t d = 0; d < num_devices_; ++d) {
    if (!device_invisible[d]) continue;
    const int32_t root = Find(parent, d);
    if (part_of[root] < 0) {
      part_of[root] = static_cast<int32_t>(parts->size());
      parts->emplace_back();
    }
    WeakPart& part = (*parts)[part_of[root]];
    part.devices.push_back(d);
    part.public_part.devices.push_back(obs_.devices.name(d));
    part.public_part.observations += touching[d];
  }
  // A row between two devices of the part was counted twice.
  for (int64_t r = 0; r < observation_rows_; ++r) {
    const int32_t a = obs_.source[row_of_[r]], b = obs_.target[row_of_[r]];
    if (a != b && device_invisible[a] && device_invisible[b] &&
        Find(parent, a) == Find(parent, b)) {
      --(*parts)[part_of[Find(parent, a)]].public_part.observations;
    }
  }
  for (int32_t u = 0; u < n; ++u) {
    const int32_t owner = mapping_.owner(u);
    // A shared unknown in the support goes with the first part.
    const int32_t p =
        owner >= 0
            ? (device_invisible[owner] ? part_of[Find(parent, owner)] : -1)
            : (invisible_[u] && !parts->empty() ? 0 : -1);
    if (p < 0) continue;
    UnidentifiedPart& pub = (*parts)[p].public_part;
    if (removal_[u] == Removal::kNone || invisible_[u]) ++pub.unknowns;
    if (invisible_[u]) {
      pub.parameters.push_back(UnknownName(u));
      if ((*parts)[p].stage_component < 0) {
        (*parts)[p].stage_component = component_of_unknown[u];
      }
    }
  }
  for (int32_t j : dependent) {
    const int32_t owner = mapping_.owner(expand[j]);
    const int32_t p =
        owner >= 0 ? part_of[Find(parent, owner)] : (parts->empty() ? -1 : 0);
    if (p >= 0) ++(*parts)[p].public_part.invisible_directions;
  }
  // 2. One direction per part (the first parts), solved for on its own to
  // describe it (a single one is the combination already).
  std::vector<uint8_t> part_described(parts->size(), 0);
  for (int32_t j : dependent) {
    const int32_t owner = mapping_.owner(expand[j]);
    const int32_t p =
        owner >= 0 ? part_of[Find(parent, owner)] : (parts->empty() ? -1 : 0);
    if (p < 0 || static_cast<size_t>(p) >= kDescribedParts ||
        part_described[p]) {
      continue;
    }
    part_described[p] = 1;
    LeastSquaresSolution single;
    if (dependent.size() == 1) {
      single = all;
      // The combination was a_j / norm_j (coefficient 1): z for a_j itself.
      for (double& x : single.x) x *= norm[j];
    } else {
      Result<LeastSquaresSolution> z = solve_for({{j, 1.0}});
      if (!z.ok()) return z.status();
      if (!z->dependent.empty()) continue;  // A' has full rank: not expected
      single = std::move(z).value();
    }
    Direction dir{j, {{1.0, j}}};
    for (size_t c = 0; c < back.size(); ++c) {
      const double move = -single.x[c];
      if (std::abs(move) * norm[back[c]] > SupportTolerance(single) * norm[j]) {
        dir.moves.emplace_back(move, back[c]);
      }
    }
    described.push_back(std::move(dir));
  }
  for (Direction& dir : described) {
    const int32_t owner = mapping_.owner(expand[dir.column]);
    const int32_t p =
        owner >= 0 ? part_of[Find(parent, owner)] : (parts->empty() ? -1 : 0);
    if (p < 0) continue;
    std::stable_sort(dir.moves.begin(), dir.moves.end(),
                     [](const auto& a, const auto& b) {
                       return std::abs(a.first) > std::abs(b.first);
                     });
    std::string text;
    const size_t listed = std::min<size_t>(dir.moves.size(), 6);
    for (size_t i = 0; i < listed; ++i) {
      text += (i ? ", " : "") + UnknownName(expand[dir.moves[i].second]) +
              " by " + FormatSignificant(dir.moves[i].first, 6);
    }
    if (dir.moves.size() > listed) {
      text += " and " + std::to_string(dir.moves.size() - listed) + " more";
    }
    (*parts)[p].public_part.directions.push_back(
        "changing " + text + " together leaves every prediction unchanged");
  }

  // Notes: one per part (the first few), then one for the rest.
  for (size_t p = 0; p < parts->size() && p < kPartsInNotes; ++p) {
    const UnidentifiedPart& pub = (*parts)[p].public_part;
    std::string note =
        "weak corner: the observations do not determine " +
        std::to_string(pub.parameters.size()) + " parameter(s) of " +
        std::to_string(pub.devices.size()) + " device(s) (" +
        List(pub.devices, kNamesInNote) +
        ") beyond the model's declared gauge: " +
        std::to_string(pub.observations) + " observation(s) touch them for " +
        std::to_string(pub.unknowns) + " unknown(s), " +
        std::to_string(pub.invisible_directions) +
        " direction(s) of them invisible";
    if (!pub.directions.empty()) note += " (" + pub.directions.front() + ")";
    note += ". " + List(pub.parameters, kNamesInNote) +
            " are reported unidentified (no value); the other devices' "
            "values do not depend on them. Observations of these devices with "
            "more partners, a held value or a prior on one of them would "
            "determine them";
    notes_.push_back(std::move(note));
  }
  if (parts->size() > kPartsInNotes) {
    notes_.push_back(
        "weak corner: " + std::to_string(parts->size() - kPartsInNotes) +
        " more part(s) of the network are not determined; the "
        "parameter file lists every part");
  }
  return Status::Ok();
}

void StageSolver::DropInvisibleFromConditions() {
  for (auto& conds : component_conditions_) {
    for (SparseVector& b : conds) {
      b.erase(
          std::remove_if(b.begin(), b.end(),
                         [&](const auto& e) { return invisible_[e.first]; }),
          b.end());
    }
  }
}

}  // namespace macrocal::calibration_internal
