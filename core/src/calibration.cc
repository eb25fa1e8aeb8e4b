#include "macrocal/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal {
namespace {

// Relative eigenvalue under which a device's own parameters are taken to be
// inseparable (the block is scaled to a unit diagonal first).
constexpr double kLocalRankTolerance = 1e-10;
// A declared gauge direction must change predictions by less than this
// (relative to the unit-scaled columns it moves) or the model is wrong.
constexpr double kGaugeCheckTolerance = 1e-6;

enum class RoleTreatment { kFree, kFixed, kShared };

struct Stage {
  std::string description;
  std::vector<uint8_t> mask;  // empty: every row
  RoleTreatment role[2] = {RoleTreatment::kFree, RoleTreatment::kFree};
  std::vector<int32_t> fixed_devices;
  // Role-wise methods leave what a stage cannot reach uncalibrated (status
  // default) instead of unidentified.
  bool unreached_keep_default = false;
};

struct StageOutcome {
  std::vector<ComponentGauge> gauge;
  FitStatistics statistics;
  std::vector<double> robust_weight;  // per observation row, NaN if unused
};

enum class Removal : uint8_t { kNone, kUnidentified, kHeld, kPinned };

// Holds and priors resolved to (device, slot) keys = device · slots + slot.
struct UserConstraints {
  std::vector<uint8_t> held;         // per key
  std::vector<double> prior_mean;    // per key, NaN: no prior
  std::vector<double> prior_weight;  // per key: 1/σ²
  bool any_prior = false;
  std::vector<std::string> notes;
};

// A direction over unknowns, sparse.
using SparseVector = std::vector<std::pair<int32_t, double>>;

// A sparse vector being edited, with O(1) lookup through a position table
// shared by the caller (size: number of unknowns, −1 everywhere when idle).
class IndexedVector {
 public:
  IndexedVector(SparseVector entries, std::vector<int32_t>* position)
      : entries_(std::move(entries)), position_(*position) {
    for (size_t i = 0; i < entries_.size(); ++i) {
      position_[entries_[i].first] = static_cast<int32_t>(i);
    }
  }
  ~IndexedVector() {
    for (const auto& [u, x] : entries_) position_[u] = -1;
  }
  IndexedVector(const IndexedVector&) = delete;
  IndexedVector& operator=(const IndexedVector&) = delete;
  double Get(int32_t u) const {
    const int32_t p = position_[u];
    return p < 0 ? 0.0 : entries_[p].second;
  }
  void Add(int32_t u, double x) {
    int32_t& p = position_[u];
    if (p < 0) {
      p = static_cast<int32_t>(entries_.size());
      entries_.emplace_back(u, x);
    } else {
      entries_[p].second += x;
    }
  }
  void Set(int32_t u, double x) { Add(u, x - Get(u)); }
  // v += f·w
  void AddScaled(double f, const SparseVector& w) {
    for (const auto& [u, x] : w) Add(u, f * x);
  }
  double Dot(const SparseVector& w) const {
    double s = 0;
    for (const auto& [u, x] : w) s += x * Get(u);
    return s;
  }
  const SparseVector& entries() const { return entries_; }

 private:
  SparseVector entries_;
  std::vector<int32_t>& position_;
};

double Dot(const SparseVector& a, const std::vector<double>& dense) {
  double s = 0;
  for (const auto& [u, v] : a) s += v * dense[u];
  return s;
}

class StageSolver {
 public:
  StageSolver(const Model& model, const PairObservations& observations,
              const DesignRows& rows, const CalibrationOptions& options,
              ParameterValues* values, std::vector<std::string>* notes,
              ParameterUncertainty* uncertainty, const UserConstraints& user)
      : model_(model),
        obs_(observations),
        rows_(rows),
        options_(options),
        values_(*values),
        notes_(*notes),
        uncertainty_(*uncertainty),
        user_(user),
        specs_(model.parameters()),
        num_slots_(model.num_parameters()),
        num_devices_(observations.devices.size()),
        mapping_(num_devices_, num_slots_) {}

  Result<StageOutcome> Solve(const Stage& stage);

 private:
  void BuildMapping(const Stage& stage);
  void BuildRows(const Stage& stage);
  void AnalyseLocalIdentifiability();
  // A device that never plays a role (a transmitter nobody hears) cannot
  // have that role's parameters determined: one note per role.
  void NoteRolesNeverPlayed(const Stage& stage);
  // The directions behind a rank deficiency, in parameter terms.
  std::string DescribeNullDirections(const SparseRows& reduced,
                                     const std::vector<int32_t>& dependent,
                                     const std::vector<int32_t>& expand) const;
  void HoldSharedAgainstDevices(
      const std::vector<std::vector<int32_t>>& members, int32_t shared_group,
      const std::vector<int32_t>& group_of,
      const std::vector<int32_t>& position, const std::vector<double>& gram,
      int max_size, std::vector<std::string>* hold_notes);
  Status ApplyGauge(std::vector<ComponentGauge>* gauge);
  // The covariance request for the solve: one block per device, and for the
  // sum-to-zero gauge one product per direction index.
  CovarianceRequest UncertaintyRequest(const std::vector<int32_t>& compact,
                                       std::vector<int32_t>* device_block);
  // Standard errors of a component whose gauge is a scale (the model's
  // NormalizeGauge): J Σ Jᵀ with J the numerical Jacobian of the map.
  void StoreScaleGaugeUncertainty(const CovarianceResult& cofactor, double s2);
  void StoreUncertainty(const CovarianceResult& cofactor,
                        const CovarianceRequest& request,
                        const std::vector<int32_t>& device_block,
                        const std::vector<int32_t>& compact,
                        const FitStatistics& statistics);
  std::string UnknownName(int32_t u) const;
  std::string DeviceOf(int32_t u) const;
  double CurrentValue(int32_t u) const {
    const int64_t key = *mapping_.members_begin(u);
    return values_.value(static_cast<int32_t>(key / num_slots_),
                         static_cast<int>(key % num_slots_));
  }
  double DefaultValue(int32_t u) const {
    const int64_t key = *mapping_.members_begin(u);
    return specs_[key % num_slots_].default_value;
  }
  void SetValue(int32_t u, double v, ParameterStatus status) {
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      const int32_t d = static_cast<int32_t>(*k / num_slots_);
      const int s = static_cast<int>(*k % num_slots_);
      values_.value(d, s) = v;
      values_.set_status(d, s, status);
    }
  }

  const Model& model_;
  const PairObservations& obs_;
  const DesignRows& rows_;
  const CalibrationOptions& options_;
  ParameterValues& values_;
  std::vector<std::string>& notes_;
  ParameterUncertainty& uncertainty_;
  const UserConstraints& user_;
  const std::vector<ParameterSpec>& specs_;
  const int num_slots_;
  const int32_t num_devices_;

  ParameterMapping mapping_;
  SparseRows system_;             // over all unknowns of the mapping
  std::vector<int64_t> row_of_;   // system row -> observation row (−1: prior)
  int64_t observation_rows_ = 0;  // system rows from observations (first)
  std::vector<uint8_t> has_prior_;  // per unknown
  std::vector<uint8_t> row_used_;   // per observation row
  std::vector<double> norm_;        // weighted column norms
  std::vector<Removal> removal_;
  struct Hold {
    int32_t unknown;
    SparseVector null_direction;  // in unit-scaled coordinates
  };
  std::vector<Hold> holds_;
  // Per component, for the sum-to-zero shift x' = x − V G⁻¹ Bᵀ(x − x₀),
  // G = BᵀV: the columns of V, the declared directions after the
  // corrections for held parameters, in x coordinates; and the columns of
  // B, the declared directions themselves (their coefficients on the
  // unknowns neither held nor unidentified), the sums that the shift sets
  // to zero. Each column is divided by its norm in unit-scaled coordinates,
  // so that G, the shift and the projected covariance are computed among
  // numbers of one size, whatever the units of the parameters.
  std::vector<std::vector<SparseVector>> component_directions_;
  std::vector<std::vector<SparseVector>> component_conditions_;
  std::vector<std::vector<int32_t>> component_unknowns_;
  std::vector<int32_t> component_first_device_;  // per stage component
  // [scale-gauge] Per pinned scale direction: its component's devices and
  // the pinned unknown (released to the model's NormalizeGauge under
  // sum-to-zero, unless the component holds values the map would move).
  struct ScalePin {
    std::vector<int32_t> devices;
    int32_t unknown;
    int32_t component;
    bool normalize;  // under sum-to-zero: no user hold or prior in it
    std::vector<size_t> holds;  // indices into holds_ of its parameters
  };
  // [scale-gauge] The model's NormalizeGauge on one component, then every
  // parameter held there (Removal::kHeld) moved back to its held value along
  // its null direction, so that a held value is the value reported and no
  // prediction changes.
  void MapToCanonicalGauge(const ScalePin& pin, ParameterValues* values) const;
  std::vector<ScalePin> scale_pins_;
  // Per scale pin under sum-to-zero: its component's estimated unknowns
  // (ordered by compact index) and the covariance block requested over them
  // (−1: too large for a dense covariance).
  struct ScaleCovariance {
    size_t pin;
    std::vector<int32_t> unknowns;  // estimated unknowns of the component
    std::vector<int32_t> columns;   // their compact indices, increasing
    int64_t block = -1;
  };
  std::vector<ScaleCovariance> scale_covariance_;
  size_t direction_products_ = 0;  // products for the linear directions
};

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
      system_.weight.assign(static_cast<size_t>(observation_rows_), 1.0);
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

Status StageSolver::ApplyGauge(std::vector<ComponentGauge>* gauge) {
  const int32_t n = mapping_.num_unknowns();
  const std::vector<GaugeDirection> declared = model_.declared_gauge();
  // A shared unknown joins its devices into one component only if a declared
  // direction moves it: a shared slot no direction touches (a network-wide
  // constant) leaves each piece of the network its own gauge.
  std::vector<uint8_t> slot_in_gauge(num_slots_, 0);
  for (const GaugeDirection& g : declared) {
    for (int s = 0; s < num_slots_; ++s)
      slot_in_gauge[s] |= g.coefficients[s] != 0.0;
  }
  std::vector<std::pair<int32_t, int32_t>> extra;
  for (int32_t u = 0; u < n; ++u) {
    if (mapping_.owner(u) >= 0) continue;
    bool moved = false;
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      moved |= slot_in_gauge[*k % num_slots_] != 0;
    }
    if (!moved) continue;
    const int32_t first =
        static_cast<int32_t>(*mapping_.members_begin(u) / num_slots_);
    for (const int64_t* k = mapping_.members_begin(u);
         k != mapping_.members_end(u); ++k) {
      const int32_t d = static_cast<int32_t>(*k / num_slots_);
      if (d != first) extra.emplace_back(first, d);
    }
  }
  std::sort(extra.begin(), extra.end());
  extra.erase(std::unique(extra.begin(), extra.end()), extra.end());
  const ObservationGraph graph(obs_, row_used_, extra);
  const auto components = graph.Components();
  component_first_device_.clear();
  for (const auto& devices : components) {
    component_first_device_.push_back(devices.front());
  }

  // Holds per device, to correct directions through held parameters.
  std::vector<std::vector<const Hold*>> holds_of(num_devices_ + 1);
  for (const Hold& h : holds_) {
    const int32_t owner = mapping_.owner(h.unknown);
    holds_of[owner >= 0 ? owner : num_devices_].push_back(&h);
  }

  std::vector<double> coefficient(n, 0.0);
  std::vector<uint8_t> seen(n, 0);
  std::vector<int32_t> position(n, -1);
  component_directions_.assign(components.size(), {});
  component_conditions_.assign(components.size(), {});
  component_unknowns_.assign(components.size(), {});
  std::vector<SparseVector> all_directions;  // scaled, for the numeric check
  std::vector<int32_t> direction_component;

  for (size_t c = 0; c < components.size(); ++c) {
    const auto& devices = components[c];
    std::vector<int32_t> unknowns;
    for (int32_t d : devices) {
      for (int s = 0; s < num_slots_; ++s) {
        const int32_t u = mapping_.unknown(d, s);
        if (u >= 0 && !seen[u]) {
          seen[u] = 1;
          unknowns.push_back(u);
        }
      }
    }
    bool has_shared = false;
    for (int32_t u : unknowns) has_shared |= mapping_.owner(u) < 0;
    std::vector<SparseVector> directions;           // scaled coordinates
    std::vector<SparseVector> conditions;           // declared, x coordinates
    std::vector<SparseVector> declared_directions;  // scaled, for the check
    std::vector<std::string> names;
    std::vector<std::string> determined;
    for (const GaugeDirection& g : declared) {
      if (g.scale) continue;  // pinned below, at the reference device
      bool valid = true;
      bool by_hold = false;
      std::vector<int32_t> touched;
      for (int32_t d : devices) {
        for (int s = 0; s < num_slots_ && valid; ++s) {
          const int32_t u = mapping_.unknown(d, s);
          const double gs = g.coefficients[s];
          if (u < 0) {
            valid = gs == 0.0;
            by_hold = !valid && !user_.held.empty() &&
                      user_.held[static_cast<size_t>(d) * num_slots_ + s];
            continue;
          }
          if (seen[u] == 1) {
            seen[u] = 2;
            coefficient[u] = gs;
            touched.push_back(u);
          } else if (coefficient[u] != gs) {
            valid = false;
          }
        }
        if (!valid) break;
      }
      SparseVector v, condition;
      bool by_prior = false;
      for (int32_t u : touched) {
        if (valid && coefficient[u] != 0.0 &&
            removal_[u] != Removal::kUnidentified) {
          v.emplace_back(u, coefficient[u] * norm_[u]);
          by_prior |= has_prior_[u] != 0;
          if (removal_[u] != Removal::kHeld) {
            condition.emplace_back(u, coefficient[u]);
          }
        }
        coefficient[u] = 0.0;
        seen[u] = 1;
      }
      if (by_hold) {
        determined.push_back("[" + g.description +
                             "] fixed by held parameters");
      }
      if (valid && by_prior) {
        determined.push_back("[" + g.description + "] fixed by priors");
        continue;
      }
      if (!valid || v.empty()) continue;
      // The declaration itself is what the check below verifies (the
      // corrections for held parameters use null directions that are only
      // null to the rank tolerance).
      declared_directions.push_back(v);
      double original2 = 0;
      for (const auto& [u, x] : v) original2 += x * x;
      // Correct for held parameters: move along their null directions so
      // the held coordinate stays put.
      IndexedVector iv(std::move(v), &position);
      std::vector<const Hold*> relevant;
      for (int32_t d : devices) {
        for (const Hold* h : holds_of[d]) relevant.push_back(h);
      }
      if (has_shared) {
        for (const Hold* h : holds_of[num_devices_]) relevant.push_back(h);
      }
      for (const Hold* h : relevant) {
        const double vp = iv.Get(h->unknown);
        if (vp == 0.0) continue;
        double zp = 0;
        for (const auto& [u, z] : h->null_direction) {
          if (u == h->unknown) zp = z;
        }
        iv.AddScaled(-vp / zp, h->null_direction);
        iv.Set(h->unknown, 0.0);
      }
      // Keep only directions independent of those already taken.
      for (const SparseVector& prev : directions) {
        double pp = 0;
        for (const auto& [u, x] : prev) pp += x * x;
        iv.AddScaled(-iv.Dot(prev) / pp, prev);
      }
      v = iv.entries();
      // What is left of it after the corrections, relative to its size: the
      // columns' scale (the data's units) must not matter.
      double norm2 = 0;
      for (const auto& [u, x] : v) norm2 += x * x;
      if (!(norm2 >= 1e-20 * original2)) continue;
      std::sort(v.begin(), v.end());
      directions.push_back(v);
      conditions.push_back(std::move(condition));
      names.push_back(g.description);
    }
    for (int32_t u : unknowns) seen[u] = 0;
    component_unknowns_[c] = unknowns;
    // [scale-gauge] The declared scale directions that are a gauge here:
    // like the linear ones, not if a slot they move is fixed (a hold) or
    // has a prior, which then fixes the scale.
    std::vector<const GaugeDirection*> scales;
    for (const GaugeDirection& g : declared) {
      if (!g.scale) continue;
      bool moves = false, valid = true, by_hold = false, by_prior = false;
      for (int32_t d : devices) {
        for (int s = 0; s < num_slots_; ++s) {
          if (g.coefficients[s] == 0.0) continue;
          moves = true;
          const int32_t u = mapping_.unknown(d, s);
          if (u < 0) {
            valid = false;
            by_hold |= !user_.held.empty() &&
                       user_.held[static_cast<size_t>(d) * num_slots_ + s];
          } else {
            by_prior |= has_prior_[u] != 0;
          }
        }
      }
      if (!moves) continue;
      if (by_hold) {
        determined.push_back("[" + g.description +
                             "] fixed by held parameters");
      } else if (valid && by_prior) {
        determined.push_back("[" + g.description + "] fixed by priors");
      }
      if (valid && !by_prior) scales.push_back(&g);
    }
    for (SparseVector& v : declared_directions) {
      all_directions.push_back(std::move(v));
      direction_component.push_back(static_cast<int32_t>(c));
    }
    const bool has_scale = !scales.empty();
    if (directions.empty() && !has_scale) {
      const bool informative = std::any_of(
          unknowns.begin(), unknowns.end(),
          [&](int32_t u) { return removal_[u] != Removal::kUnidentified; });
      if (!informative) continue;
      ComponentGauge cg;
      cg.component = static_cast<int32_t>(c);
      cg.num_devices = static_cast<int32_t>(devices.size());
      cg.determined = std::move(determined);
      gauge->push_back(std::move(cg));
      continue;
    }

    // Reference device: the given one if it is in this component, otherwise
    // the device with the most observations and no held parameter.
    int32_t reference = -1;
    const int32_t wanted =
        options_.reference.empty() ? -1 : obs_.devices.Find(options_.reference);
    for (int32_t d : devices) {
      if (d == wanted) reference = d;
    }
    if (reference < 0) {
      int64_t best = -1;
      for (int32_t d : devices) {
        bool clean = true;
        for (int s = 0; s < num_slots_; ++s) {
          const int32_t u = mapping_.unknown(d, s);
          if (u >= 0 && mapping_.owner(u) == d &&
              removal_[u] != Removal::kNone) {
            clean = false;
          }
        }
        const int64_t deg = graph.degree(d, 0) + graph.degree(d, 1);
        // Ties go to the smallest id (independent of the row order).
        if (clean && (deg > best ||
                      (deg == best && reference >= 0 &&
                       obs_.devices.name(d) < obs_.devices.name(reference)))) {
          best = deg;
          reference = d;
        }
      }
      if (reference < 0) reference = devices.front();
    }

    ComponentGauge cg;
    cg.component = static_cast<int32_t>(c);
    cg.num_devices = static_cast<int32_t>(devices.size());
    cg.reference = obs_.devices.name(reference);
    cg.directions = names;
    cg.determined = std::move(determined);

    // Pin one unknown per direction, preferring the reference device's,
    // eliminating each pinned coordinate from the remaining directions.
    std::vector<SparseVector> work = directions;
    for (size_t i = 0; i < work.size(); ++i) {
      int32_t pick = -1;
      double best = 0;
      double total = 0;
      for (const auto& [u, x] : work[i]) total = std::max(total, std::abs(x));
      // First choice: the reference device's first-declared parameter that
      // the direction moves (the paper's convention: B_T = 0, G_T = ½ of
      // the reference transmitter). Fallback: the largest coefficient.
      int best_slot = num_slots_;
      for (const auto& [u, x] : work[i]) {
        if (removal_[u] != Removal::kNone || std::abs(x) <= 1e-6 * total)
          continue;
        for (const int64_t* k = mapping_.members_begin(u);
             k != mapping_.members_end(u); ++k) {
          const int slot = static_cast<int>(*k % num_slots_);
          if (*k / num_slots_ == reference && slot < best_slot) {
            best_slot = slot;
            pick = u;
          }
        }
      }
      for (const auto& [u, x] : work[i]) {
        if (pick >= 0) break;
        if (removal_[u] != Removal::kNone) continue;
        if (std::abs(x) > best && std::abs(x) > 1e-8 * total) {
          best = std::abs(x);
        }
      }
      if (pick < 0) {
        for (const auto& [u, x] : work[i]) {
          if (removal_[u] == Removal::kNone && std::abs(x) == best &&
              best > 0) {
            pick = u;
            break;
          }
        }
      }
      if (pick < 0) continue;
      removal_[pick] = Removal::kPinned;
      cg.pinned.push_back(UnknownName(pick) + " = " +
                          FormatSignificant(CurrentValue(pick), 6));
      double xp = 0;
      for (const auto& [u, x] : work[i]) {
        if (u == pick) xp = x;
      }
      for (size_t j = i + 1; j < work.size(); ++j) {
        IndexedVector wj(std::move(work[j]), &position);
        const double yp = wj.Get(pick);
        if (yp != 0.0) wj.AddScaled(-yp / xp, work[i]);
        work[j] = wj.entries();
      }
    }
    // [scale-gauge] Scale directions: always pin the reference device's
    // first slot the direction moves, at its current value (model.h). The
    // model's map under sum-to-zero moves any parameter of the component,
    // so it is not applied where the user holds a value or gives a prior.
    bool user_fixed = false;
    for (int32_t d : devices) {
      for (int s = 0; s < num_slots_; ++s) {
        const int32_t u = mapping_.unknown(d, s);
        user_fixed |= u < 0 && !user_.held.empty() &&
                      user_.held[static_cast<size_t>(d) * num_slots_ + s];
        user_fixed |= u >= 0 && has_prior_[u] != 0;
      }
    }
    for (const GaugeDirection* g : scales) {
      for (int s = 0; s < num_slots_; ++s) {
        if (g->coefficients[s] == 0.0) continue;
        const int32_t u = mapping_.unknown(reference, s);
        if (u < 0 || removal_[u] != Removal::kNone) continue;
        removal_[u] = Removal::kPinned;
        cg.directions.push_back(g->description);
        cg.pinned.push_back(UnknownName(u) + " = " +
                            FormatSignificant(CurrentValue(u), 6));
        ScalePin pin{devices, u, static_cast<int32_t>(c), !user_fixed, {}};
        for (int32_t d : devices) {
          for (const Hold* h : holds_of[d])
            pin.holds.push_back(h - holds_.data());
        }
        if (has_shared) {
          for (const Hold* h : holds_of[num_devices_]) {
            pin.holds.push_back(h - holds_.data());
          }
        }
        std::sort(pin.holds.begin(), pin.holds.end());
        scale_pins_.push_back(std::move(pin));
        break;
      }
    }
    // V and B for the sum-to-zero shift (see their declaration).
    for (size_t i = 0; i < directions.size(); ++i) {
      double y2 = 0, w2 = 0;
      for (const auto& [u, y] : directions[i]) y2 += y * y;
      for (const auto& [u, w] : conditions[i]) {
        w2 += (w / norm_[u]) * (w / norm_[u]);
      }
      const double y_norm = std::sqrt(y2), w_norm = std::sqrt(w2);
      SparseVector x, b;
      for (const auto& [u, y] : directions[i]) {
        x.emplace_back(u, (y / norm_[u]) / y_norm);
      }
      if (w_norm > 0) {
        for (const auto& [u, w] : conditions[i]) b.emplace_back(u, w / w_norm);
      }
      component_directions_[c].push_back(std::move(x));
      component_conditions_[c].push_back(std::move(b));
    }
    gauge->push_back(std::move(cg));
  }
  // Several groups, each with a gauge of its own: their parameters are not
  // on a common reference.
  std::vector<int32_t> gauged_sizes;
  for (const ComponentGauge& g : *gauge) {
    if (!g.directions.empty()) gauged_sizes.push_back(g.num_devices);
  }
  if (gauged_sizes.size() > 1) {
    std::string sizes;
    for (size_t c = 0; c < gauged_sizes.size() && c < 6; ++c) {
      sizes += (c ? ", " : "") + std::to_string(gauged_sizes[c]);
    }
    if (gauged_sizes.size() > 6) sizes += ", ...";
    notes_.push_back(
        "the observations form " + std::to_string(gauged_sizes.size()) +
        " separate groups of devices (sizes " + sizes +
        ") that share no observation: each group has its own gauge, so "
        "parameters of different groups are relative to different "
        "references and must not be compared; observations between devices "
        "of different groups (or an anchored device in each) would join them");
  }

  // Check the declarations: moving along a direction must not change any
  // prediction. Directions of different components have disjoint supports
  // and every row lies in one component, so one pass over the rows checks
  // the i-th direction of every component at once.
  if (!all_directions.empty()) {
    const int width = system_.width;
    size_t max_per_component = 0;
    std::vector<size_t> first_of(components.size() + 1, 0);
    for (int32_t c : direction_component) ++first_of[c + 1];
    for (size_t c = 0; c < components.size(); ++c) {
      max_per_component = std::max(max_per_component, first_of[c + 1]);
      first_of[c + 1] += first_of[c];
    }
    std::vector<int32_t> component_of(n, -1);
    for (size_t i = 0; i < all_directions.size(); ++i) {
      for (const auto& [u, y] : all_directions[i]) {
        component_of[u] = direction_component[i];
      }
    }
    std::vector<double> change2(all_directions.size(), 0.0);
    std::vector<double> dense(n, 0.0);
    for (size_t index = 0; index < max_per_component; ++index) {
      for (size_t c = 0; c < components.size(); ++c) {
        if (first_of[c] + index >= first_of[c + 1]) continue;
        for (const auto& [u, y] : all_directions[first_of[c] + index]) {
          dense[u] = y / norm_[u];
        }
      }
      for (int64_t r = 0; r < system_.num_rows; ++r) {
        double change = 0;
        int32_t component = -1;
        for (int k = 0; k < width; ++k) {
          const int32_t u = system_.column[r * width + k];
          if (u < 0) continue;
          change += system_.value[r * width + k] * dense[u];
          if (component_of[u] >= 0) component = component_of[u];
        }
        if (component < 0 ||
            first_of[component] + index >= first_of[component + 1]) {
          continue;
        }
        const double w = system_.weight.empty() ? 1.0 : system_.weight[r];
        change2[first_of[component] + index] += w * change * change;
      }
      std::fill(dense.begin(), dense.end(), 0.0);
    }
    for (size_t i = 0; i < all_directions.size(); ++i) {
      double size2 = 0;
      for (const auto& [u, y] : all_directions[i]) size2 += y * y;
      if (std::sqrt(change2[i]) > kGaugeCheckTolerance * std::sqrt(size2)) {
        return Status(StatusCode::kNumerical,
                      "model '" + model_.name() +
                          "' declares a gauge direction that changes its "
                          "predictions (relative change " +
                          FormatSignificant(std::sqrt(change2[i] / size2), 6) +
                          "); this is a bug in the model plugin");
      }
    }
  }
  return Status::Ok();
}

Result<StageOutcome> StageSolver::Solve(const Stage& stage) {
  BuildMapping(stage);
  BuildRows(stage);
  const int32_t n = mapping_.num_unknowns();
  norm_ = ColumnNorms(system_);
  removal_.assign(n, Removal::kNone);
  for (int32_t u = 0; u < n; ++u) {
    if (!(norm_[u] > 0)) removal_[u] = Removal::kUnidentified;
  }
  AnalyseLocalIdentifiability();
  StageOutcome outcome;
  if (Status s = ApplyGauge(&outcome.gauge); !s.ok()) return s;
  for (ComponentGauge& g : outcome.gauge) {
    for (int32_t u : component_unknowns_[g.component]) {
      ++g.unknowns;
      g.rank += removal_[u] == Removal::kNone;
      g.held += removal_[u] == Removal::kHeld;
      g.unidentified += removal_[u] == Removal::kUnidentified;
    }
  }
  NoteRolesNeverPlayed(stage);

  // Compact the system to the unknowns that are solved for.
  std::vector<int32_t> compact(n, -1);
  std::vector<int32_t> expand;
  for (int32_t u = 0; u < n; ++u) {
    if (removal_[u] == Removal::kNone) {
      compact[u] = static_cast<int32_t>(expand.size());
      expand.push_back(u);
    }
  }
  SparseRows reduced = system_;
  reduced.num_columns = static_cast<int32_t>(expand.size());
  const int width = system_.width;
  for (int64_t r = 0; r < reduced.num_rows; ++r) {
    for (int k = 0; k < width; ++k) {
      int32_t& u = reduced.column[r * width + k];
      if (u < 0) continue;
      if (compact[u] < 0) {
        reduced.rhs[r] -= reduced.value[r * width + k] * CurrentValue(u);
        u = -1;
      } else {
        u = compact[u];
      }
    }
  }
  const bool want_uncertainty = options_.uncertainty != UncertaintyMode::kOff;
  std::vector<int32_t> device_block;
  const CovarianceRequest request =
      want_uncertainty ? UncertaintyRequest(compact, &device_block)
                       : CovarianceRequest();
  LeastSquaresOptions solve_options;
  const bool robust_loss = options_.loss != Loss::kSquared;
  if (want_uncertainty && !robust_loss) solve_options.covariance = &request;
  Result<LeastSquaresSolution> solved =
      SolveSparseLeastSquares(reduced, solve_options);
  if (!solved.ok()) return solved.status();
  // Robust loss: iteratively reweighted least squares on the same system.
  std::vector<double> robust(reduced.num_rows, 1.0);
  int irls_iterations = 0;
  bool irls_converged = false;
  double robust_scale = 0;
  if (options_.loss != Loss::kSquared && solved->dependent.empty()) {
    const std::vector<double> prior = reduced.weight;
    std::vector<double> residual(reduced.num_rows);
    auto residuals = [&](const std::vector<double>& x) {
      for (int64_t r = 0; r < reduced.num_rows; ++r) {
        double v = -reduced.rhs[r];
        for (int k = 0; k < width; ++k) {
          const int32_t c = reduced.column[r * width + k];
          if (c >= 0) v += reduced.value[r * width + k] * x[c];
        }
        residual[r] = v;
      }
    };
    for (int it = 0; it < options_.max_irls_iterations; ++it) {
      residuals(solved->x);
      // Priors are not reweighted and do not enter the robust scale.
      robust_scale = RobustScale(std::vector<double>(
          residual.begin(), residual.begin() + observation_rows_));
      if (!(robust_scale > 0)) break;
      // Non-convex losses start from a few Huber iterations.
      const bool warmup = options_.loss == Loss::kTukey && it < 3;
      const Loss loss = warmup ? Loss::kHuber : options_.loss;
      const double tuning = (warmup || options_.loss_tuning <= 0)
                                ? DefaultTuning(loss)
                                : options_.loss_tuning;
      reduced.weight.assign(reduced.num_rows, 1.0);
      for (int64_t r = 0; r < reduced.num_rows; ++r) {
        robust[r] = r < observation_rows_
                        ? RobustWeight(loss, residual[r] / robust_scale, tuning)
                        : 1.0;
        // A zero weight would empty columns; a tiny one keeps them defined
        // and lets the pivot check report what the data no longer support.
        reduced.weight[r] =
            std::max(robust[r], 1e-12) * (prior.empty() ? 1.0 : prior[r]);
      }
      Result<LeastSquaresSolution> next = SolveSparseLeastSquares(reduced);
      if (!next.ok()) return next.status();
      ++irls_iterations;
      // The step and the solution measured by what they do to the
      // predictions (each unknown times its column's norm), so the test
      // does not depend on the units of the data.
      double change = 0, size = 0;
      if (next->dependent.empty()) {
        for (size_t j = 0; j < next->x.size(); ++j) {
          const double scale = norm_[expand[j]];
          change =
              std::max(change, std::abs(next->x[j] - solved->x[j]) * scale);
          size = std::max(size, std::abs(solved->x[j]) * scale);
        }
      }
      solved = std::move(next);
      if (!solved->dependent.empty()) break;
      if (!warmup && change <= 1e-10 * size) {
        irls_converged = true;
        break;
      }
    }
    if (want_uncertainty && solved->dependent.empty()) {
      // The covariance at the final weights (one more solve).
      solve_options.covariance = &request;
      Result<LeastSquaresSolution> last =
          SolveSparseLeastSquares(reduced, solve_options);
      if (!last.ok()) return last.status();
      solved = std::move(last);
    }
    if (!irls_converged && solved->dependent.empty() && robust_scale > 0) {
      notes_.push_back(std::string("robust loss ") + ToString(options_.loss) +
                       ": the reweighting did not settle within " +
                       std::to_string(options_.max_irls_iterations) +
                       " iterations; the last iterate is reported");
    }
  }
  if (!solved->dependent.empty()) {
    std::vector<std::string> devices;
    std::string names;
    const size_t shown = std::min<size_t>(solved->dependent.size(), 5);
    for (size_t i = 0; i < shown; ++i) {
      const int32_t u = expand[solved->dependent[i]];
      names += (i ? ", " : "") + UnknownName(u);
      devices.push_back(DeviceOf(u));
    }
    if (solved->dependent.size() > shown) {
      names +=
          " and " + std::to_string(solved->dependent.size() - shown) + " more";
    }
    const std::string directions =
        DescribeNullDirections(reduced, solved->dependent, expand);
    return Status(
        StatusCode::kUnidentifiable,
        "the observations do not determine " + names +
            " beyond the model's declared gauge" +
            (directions.empty() ? std::string() : " (" + directions + ")") +
            ". Typical causes: a device seen by a single "
            "partner, a network that splits into groups linked by one pair, "
            "or a two-coloured (bipartite) network, where devices of one "
            "group only ever pair with devices of the other (an even ring, "
            "two rows facing each other). Add observations of these devices "
            "(a pair within one group), hold one of the parameters named "
            "(--hold DEVICE:PARAMETER), or give it a prior (--prior).",
        devices);
  }
  for (size_t j = 0; j < expand.size(); ++j) {
    SetValue(expand[j], solved->x[j], ParameterStatus::kEstimated);
  }
  int64_t unreached = 0;
  std::string unreached_names;
  for (int32_t u = 0; u < n; ++u) {
    switch (removal_[u]) {
      case Removal::kNone:
        break;
      case Removal::kUnidentified:
        if (stage.unreached_keep_default) {
          if (++unreached <= 5) {
            unreached_names += (unreached > 1 ? ", " : "") + UnknownName(u);
          }
        } else {
          SetValue(u, CurrentValue(u), ParameterStatus::kUnidentified);
        }
        break;
      case Removal::kHeld:
        SetValue(u, CurrentValue(u), ParameterStatus::kHeld);
        break;
      case Removal::kPinned:
        SetValue(u, CurrentValue(u), ParameterStatus::kGaugeFixed);
        break;
    }
  }
  if (unreached > 0) {
    notes_.push_back(stage.description + ": " + std::to_string(unreached) +
                     " parameter(s) appear in none of this stage's "
                     "observations and stay uncalibrated (default): " +
                     unreached_names + (unreached > 5 ? ", ..." : ""));
  }
  if (options_.gauge == GaugePolicy::kSumToZero) {
    // Per component: the shift along its directions that makes the
    // deviation from the defaults, projected on each direction, zero.
    std::vector<double> dense(n, 0.0);  // scratch, zero between uses
    for (size_t c = 0; c < component_directions_.size(); ++c) {
      const auto& dirs = component_directions_[c];
      const auto& conds = component_conditions_[c];
      if (dirs.empty()) continue;
      const int k = static_cast<int>(dirs.size());
      Eigen::MatrixXd gram(k, k);  // G = BᵀV
      Eigen::VectorXd rhs(k);      // Bᵀ(x − x₀)
      for (int a = 0; a < k; ++a) {
        rhs(a) = 0;
        for (const auto& [u, b] : conds[a]) {
          rhs(a) += b * (CurrentValue(u) - DefaultValue(u));
        }
      }
      for (int b = 0; b < k; ++b) {
        for (const auto& [u, x] : dirs[b]) dense[u] = x;
        for (int a = 0; a < k; ++a) gram(a, b) = Dot(conds[a], dense);
        for (const auto& [u, x] : dirs[b]) dense[u] = 0.0;
      }
      const Eigen::VectorXd shift =
          gram.completeOrthogonalDecomposition().solve(rhs);
      for (int a = 0; a < k; ++a) {
        for (const auto& [u, x] : dirs[a]) {
          if (removal_[u] == Removal::kHeld ||
              removal_[u] == Removal::kUnidentified) {
            continue;
          }
          SetValue(u, CurrentValue(u) - shift(a) * x,
                   ParameterStatus::kEstimated);
        }
      }
    }
    // [scale-gauge] The model maps each component to its canonical point
    // of the gauge orbit; the pinned value is then an estimate like any.
    // Where the user holds values or gives priors the map would move them:
    // the scale stays pinned at the reference device, and a note says so.
    std::vector<std::string> kept_pin(outcome.gauge.size());
    for (const ScalePin& pin : scale_pins_) {
      if (!pin.normalize) {
        for (size_t g = 0; g < outcome.gauge.size(); ++g) {
          if (outcome.gauge[g].component == pin.component) {
            kept_pin[g] = UnknownName(pin.unknown) + " = " +
                          FormatSignificant(CurrentValue(pin.unknown), 6);
            notes_.push_back(
                "component " + std::to_string(pin.component) +
                ": the scale gauge stays at the reference device (" +
                kept_pin[g] +
                "): its sum-to-zero normalisation would move the values "
                "held or given a prior there");
          }
        }
        continue;
      }
      SetValue(pin.unknown, CurrentValue(pin.unknown),
               ParameterStatus::kEstimated);
      MapToCanonicalGauge(pin, &values_);
    }
    for (size_t g = 0; g < outcome.gauge.size(); ++g) {
      ComponentGauge& cg = outcome.gauge[g];
      cg.pinned.clear();
      if (kept_pin[g].empty()) {
        cg.reference.clear();
      } else {
        cg.pinned.push_back(kept_pin[g]);
      }
    }
  }
  FitStatistics& st = outcome.statistics;
  st.observations = system_.num_rows;
  st.priors = system_.num_rows - observation_rows_;
  st.unknowns = static_cast<int64_t>(expand.size());
  st.gauge_constraints = 0;
  for (const auto& dirs : component_directions_) {
    st.gauge_constraints += static_cast<int64_t>(dirs.size());
  }
  st.gauge_constraints += static_cast<int64_t>(scale_pins_.size());
  st.degrees_of_freedom = st.observations - st.unknowns;
  st.weighted_rss = solved->weighted_rss;
  st.chi2 = solved->weighted_rss;
  st.reduced_chi2 = st.degrees_of_freedom > 0
                        ? st.chi2 / static_cast<double>(st.degrees_of_freedom)
                        : 0.0;
  st.irls_iterations = irls_iterations;
  st.robust_scale = robust_scale;
  outcome.robust_weight.assign(obs_.size(),
                               std::numeric_limits<double>::quiet_NaN());
  for (int64_t r = 0; r < observation_rows_; ++r) {
    outcome.robust_weight[row_of_[r]] = robust[r];
    st.downweighted += robust[r] < 0.5;
  }
  double weight_sum = 0;
  for (int64_t r = 0; r < reduced.num_rows; ++r) {
    weight_sum += reduced.weight.empty() ? 1.0 : reduced.weight[r];
  }
  st.rms_residual =
      weight_sum > 0 ? std::sqrt(st.weighted_rss / weight_sum) : 0;
  st.backend = solved->backend;
  st.factor_nonzeros = solved->factor_nonzeros;
  st.analyse_seconds = solved->analyse_seconds;
  st.factor_seconds = solved->factor_seconds;
  st.solve_seconds = solved->solve_seconds;
  if (want_uncertainty) {
    StoreUncertainty(solved->covariance, request, device_block, compact, st);
  }
  // Report components by their number in the whole observation graph. A
  // masked (role-wise) stage sees only part of it and shared unknowns join
  // components; otherwise the stage's numbering is already the whole graph's.
  bool renumber = !stage.mask.empty();
  for (int32_t u = 0; u < n && !renumber; ++u) renumber = mapping_.owner(u) < 0;
  if (renumber) {
    const ObservationGraph whole(obs_);
    for (ComponentGauge& g : outcome.gauge) {
      g.component = whole.component()[component_first_device_[g.component]];
    }
  }
  return outcome;
}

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
          "standard errors there with --gauge reference");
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

int32_t MostObserved(const PairObservations& obs, int role,
                     const std::vector<uint8_t>& among) {
  std::vector<int64_t> count(obs.devices.size(), 0);
  for (int64_t i = 0; i < obs.size(); ++i) {
    ++count[role == 0 ? obs.source[i] : obs.target[i]];
  }
  int32_t best = -1;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    if (!among.empty() && !among[d]) continue;
    // Ties go to the smallest id, so the choice does not depend on the
    // order of the rows.
    if (count[d] > 0 && (best < 0 || count[d] > count[best] ||
                         (count[d] == count[best] &&
                          obs.devices.name(d) < obs.devices.name(best)))) {
      best = d;
    }
  }
  return best;
}

// Residual of every observation under the final values (NaN where a
// parameter it needs is unidentified), and the RMS over those, so that
// multi-stage methods and `none` report the fit of the whole data set.
void FinishResiduals(const PairObservations& obs, const DesignRows& rows,
                     CalibrationResult* result) {
  const int width = rows.num_terms();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  result->residual.assign(obs.size(), nan);
  if (result->robust_weight.empty())
    result->robust_weight.assign(obs.size(), nan);
  if (rows.target.empty()) return;
  const ParameterValues& v = result->values;
  // The RMS residual uses the weights relative to the largest, so that
  // weights of any scale give the same (representable) value.
  double largest_weight = 1;
  if (!obs.weight.empty()) {
    largest_weight = *std::max_element(obs.weight.begin(), obs.weight.end());
  }
  double sum = 0, relative_sum = 0, relative_weights = 0;
  int64_t count = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    double prediction = rows.offset[i];
    bool usable = true;
    for (int k = 0; k < width && usable; ++k) {
      const Term& term = rows.terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      usable = v.usable(d, term.slot);
      prediction += rows.coefficients[i * width + k] * v.value(d, term.slot);
    }
    if (!usable) continue;
    const double r = prediction - rows.target[i];
    result->residual[i] = r;
    const double w = obs.weight_of(i);
    sum += w * r * r;
    relative_sum += (w / largest_weight) * r * r;
    relative_weights += w / largest_weight;
    ++count;
  }
  FitStatistics& st = result->statistics;
  st.rms_residual =
      relative_weights > 0 ? std::sqrt(relative_sum / relative_weights) : 0.0;
  if (result->method == Method::kNone) {
    st.observations = count;
    st.degrees_of_freedom = count;
    st.weighted_rss = st.chi2 = sum;
    st.reduced_chi2 = count > 0 ? sum / static_cast<double>(count) : 0.0;
  }
}

// Resolves the options' holds and priors to (device, slot) keys and puts
// the held values into `values`.
Result<UserConstraints> ResolveUserConstraints(
    const Model& model, const PairObservations& obs,
    const CalibrationOptions& options, ParameterValues* values) {
  UserConstraints user;
  const int slots = model.num_parameters();
  const int32_t n = obs.devices.size();
  const auto& specs = model.parameters();
  auto select = [&](const std::string& device, const std::string& parameter,
                    const char* what, std::vector<int32_t>* devices,
                    std::vector<int>* slot_list) -> Status {
    devices->clear();
    slot_list->clear();
    if (device.empty()) {
      for (int32_t d = 0; d < n; ++d) devices->push_back(d);
    } else {
      const int32_t d = obs.devices.Find(device);
      if (d < 0) {
        return Status(StatusCode::kNotFound,
                      std::string(what) + ": device '" + device +
                          "' is not in the observations");
      }
      devices->push_back(d);
    }
    if (parameter.empty()) {
      for (int s = 0; s < slots; ++s) slot_list->push_back(s);
    } else {
      const int s = model.SlotIndex(parameter);
      if (s < 0) {
        std::string names;
        for (const auto& spec : specs) {
          names += (names.empty() ? "" : ", ") + spec.name;
        }
        return InvalidArgument(std::string(what) + ": model '" + model.name() +
                               "' has no parameter '" + parameter + "' (" +
                               names + ")");
      }
      slot_list->push_back(s);
    }
    return Status::Ok();
  };
  std::vector<int32_t> devices;
  std::vector<int> slot_list;
  const ParameterConstraints constraints = model.constraints();
  if (!options.hold.empty()) {
    user.held.assign(static_cast<size_t>(n) * slots, 0);
    for (const HeldParameter& h : options.hold) {
      if (Status st =
              select(h.device, h.parameter, "hold", &devices, &slot_list);
          !st.ok()) {
        return st;
      }
      if (std::isinf(h.value)) {
        return InvalidArgument("hold: the value of " + h.parameter +
                               " must be finite");
      }
      for (int32_t d : devices) {
        for (int s : slot_list) {
          if (std::find(constraints.fixed_slots.begin(),
                        constraints.fixed_slots.end(),
                        s) != constraints.fixed_slots.end()) {
            if (h.parameter.empty()) continue;  // a whole device: skip it
            return InvalidArgument(
                "hold: " + specs[s].name + " of '" + obs.devices.name(d) +
                "' is already fixed by an option of model '" + model.name() +
                "' (" + model.options().dump() + ")");
          }
          // Slots the model ties to s take the same value.
          std::vector<int> group = {s};
          for (const auto& tie : constraints.tied_slots) {
            if (std::find(tie.begin(), tie.end(), s) != tie.end()) group = tie;
          }
          for (int t : group) {
            const size_t key = static_cast<size_t>(d) * slots + t;
            const double v =
                std::isnan(h.value) ? specs[t].default_value : h.value;
            if (user.held[key] && values->value(d, t) != v) {
              return InvalidArgument(
                  "hold: conflicting values for " + specs[t].name + " of '" +
                  obs.devices.name(d) + "' (" +
                  FormatSignificant(values->value(d, t), 6) + " and " +
                  FormatSignificant(v, 6) + ")" +
                  (group.size() > 1
                       ? "; the model ties it to " +
                             specs[group[0] == t ? group[1] : group[0]].name
                       : std::string()));
            }
            user.held[key] = 1;
            values->value(d, t) = v;
            values->set_status(d, t, ParameterStatus::kAnchored);
          }
        }
      }
    }
  }
  if (!options.priors.empty()) {
    user.any_prior = true;
    user.prior_mean.assign(static_cast<size_t>(n) * slots,
                           std::numeric_limits<double>::quiet_NaN());
    user.prior_weight.assign(static_cast<size_t>(n) * slots, 0.0);
    for (const ParameterPrior& p : options.priors) {
      if (Status st =
              select(p.device, p.parameter, "prior", &devices, &slot_list);
          !st.ok()) {
        return st;
      }
      if (!std::isfinite(p.mean) || !(p.sigma > 0) || !std::isfinite(p.sigma)) {
        return InvalidArgument("prior on " + p.parameter +
                               ": the mean must be finite and sigma a "
                               "positive finite number");
      }
      int64_t on_held = 0;
      for (int32_t d : devices) {
        for (int s : slot_list) {
          const size_t key = static_cast<size_t>(d) * slots + s;
          if (!user.held.empty() && user.held[key]) {
            ++on_held;
            continue;
          }
          user.prior_mean[key] = p.mean;
          user.prior_weight[key] = 1.0 / (p.sigma * p.sigma);
        }
      }
      if (on_held > 0) {
        user.notes.push_back(
            "prior on " + (p.device.empty() ? std::string("*") : p.device) +
            ":" + p.parameter + ": ignored for " + std::to_string(on_held) +
            " held parameter(s) (a hold wins over a prior)");
      }
    }
  }
  return user;
}

// χ² of the model at `values`: Σ w·ρ·r² over the rows whose weight ρ in
// `row_weight` is finite (the rows the stage used, ρ its robust weight) and
// whose parameters are usable. The linearisation at `values` is exact there.
Result<double> NonlinearChi2(const Model& model, const PairObservations& obs,
                             const std::vector<double>& row_weight,
                             const ParameterValues& values,
                             DesignRows* scratch) {
  if (Status s = model.Linearize(obs, values, scratch); !s.ok()) return s;
  const int width = scratch->num_terms();
  double chi2 = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(row_weight[i])) continue;
    double prediction = scratch->offset[i];
    bool usable = true;
    for (int k = 0; k < width && usable; ++k) {
      const Term& term = scratch->terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      usable = values.usable(d, term.slot);
      prediction +=
          scratch->coefficients[i * width + k] * values.value(d, term.slot);
    }
    if (!usable) continue;
    const double r = prediction - scratch->target[i];
    chi2 += obs.weight_of(i) * row_weight[i] * r * r;
  }
  return chi2;
}

// One stage of a nonlinear model: Gauss–Newton with step halving on χ²
// (calibration.h). Each iteration linearises at the current values and lets
// StageSolver solve the stage (mapping, holds, gauge, IRLS) for new values;
// the step from the current to the new values is accepted when χ² of the
// nonlinear model does not grow, else halved. Notes are those of the last
// accepted linear solve; `summary` says how the iteration ended.
Result<StageOutcome> SolveNonlinearStage(
    const Model& model, const PairObservations& obs, const Stage& stage,
    const CalibrationOptions& options, const UserConstraints& user,
    ParameterValues* values, std::vector<std::string>* notes,
    ParameterUncertainty* uncertainty, std::string* summary) {
  constexpr int kMaxHalvings = 30;
  constexpr double kChi2Tolerance = 1e-10;
  constexpr double kStepTolerance = 1e-9;
  ParameterValues current = *values;
  StageOutcome accepted;
  std::vector<std::string> accepted_notes;
  ParameterUncertainty accepted_uncertainty;
  int iterations = 0, halvings = 0;
  std::string criterion, stopped;
  double chi2 = 0;
  DesignRows rows, scratch;
  for (int it = 0; it < std::max(1, options.max_nonlinear_iterations); ++it) {
    if (Status s = model.Linearize(obs, current, &rows); !s.ok()) return s;
    ParameterValues trial = current;
    std::vector<std::string> trial_notes;
    // The covariance of the linearisation at the accepted iterate is the
    // Gauss-Newton covariance once the steps have converged.
    ParameterUncertainty trial_uncertainty = *uncertainty;
    StageSolver solver(model, obs, rows, options, &trial, &trial_notes,
                       &trial_uncertainty, user);
    Result<StageOutcome> outcome = solver.Solve(stage);
    if (!outcome.ok()) {
      // A linearisation can be singular where the optimum is not (a kink
      // of a piecewise model): keep the last accepted iterate, say why.
      if (iterations == 0 ||
          outcome.status().code() != StatusCode::kUnidentifiable) {
        return outcome.status();
      }
      stopped = "the linearisation at iterate " + std::to_string(iterations) +
                " is rank-deficient beyond the declared gauge (" +
                outcome.status().message() + ")";
      break;
    }
    ++iterations;
    const std::vector<double>& row_weight = outcome->robust_weight;
    Result<double> before =
        NonlinearChi2(model, obs, row_weight, current, &scratch);
    if (!before.ok()) return before.status();
    ParameterValues candidate = trial;
    double after = *before;
    double alpha = 1;
    bool reduced = false;
    for (int h = 0; h <= kMaxHalvings; ++h) {
      for (int32_t d = 0; d < current.num_devices(); ++d) {
        for (int s = 0; s < current.num_slots(); ++s) {
          candidate.value(d, s) =
              current.value(d, s) +
              alpha * (trial.value(d, s) - current.value(d, s));
        }
      }
      Result<double> c =
          NonlinearChi2(model, obs, row_weight, candidate, &scratch);
      if (!c.ok()) return c.status();
      if (*c <= *before) {
        after = *c;
        reduced = true;
        break;
      }
      alpha /= 2;
      ++halvings;
    }
    if (!reduced) {
      // Keep the current values (with the statuses of this solve).
      for (int32_t d = 0; d < current.num_devices(); ++d) {
        for (int s = 0; s < current.num_slots(); ++s) {
          candidate.value(d, s) = current.value(d, s);
        }
      }
    }
    double step = 0;
    for (int32_t d = 0; d < current.num_devices(); ++d) {
      for (int s = 0; s < current.num_slots(); ++s) {
        step = std::max(step,
                        std::abs(candidate.value(d, s) - current.value(d, s)) /
                            (1 + std::abs(current.value(d, s))));
      }
    }
    current = std::move(candidate);
    accepted = std::move(outcome).value();
    accepted_notes = std::move(trial_notes);
    accepted_uncertainty = std::move(trial_uncertainty);
    chi2 = after;
    if (!reduced) {
      criterion = "no step along the Gauss-Newton direction reduces chi2";
      break;
    }
    if (*before - after <= kChi2Tolerance * *before) {
      criterion = "chi2 changed by less than 1e-10 relative";
      break;
    }
    if (step <= kStepTolerance) {
      criterion = "no parameter moved by more than 1e-9 (1 + |value|)";
      break;
    }
  }
  *values = std::move(current);
  if (iterations > 0) *uncertainty = std::move(accepted_uncertainty);
  for (std::string& note : accepted_notes) notes->push_back(std::move(note));
  FitStatistics& st = accepted.statistics;
  st.nonlinear_iterations = iterations;
  st.step_halvings = halvings;
  st.nonlinear_converged = !criterion.empty();
  st.weighted_rss = st.chi2 = chi2;
  st.reduced_chi2 = st.degrees_of_freedom > 0
                        ? chi2 / static_cast<double>(st.degrees_of_freedom)
                        : 0.0;
  *summary = " (Gauss-Newton: " + std::to_string(iterations) + " iterations, " +
             std::to_string(halvings) + " step halvings; " +
             (criterion.empty()
                  ? "not converged within " + std::to_string(iterations) +
                        " iterations, the last iterate is reported"
                  : "converged: " + criterion) +
             ")";
  if (!stopped.empty()) {
    *summary = " (Gauss-Newton: " + std::to_string(iterations) +
               " iterations, " + std::to_string(halvings) +
               " step halvings; stopped: the linearisation became singular)";
    notes->push_back(stage.description + ": Gauss-Newton stopped: " + stopped +
                     "; the last accepted iterate is reported");
  } else if (criterion.empty()) {
    notes->push_back(stage.description +
                     ": Gauss-Newton did not converge "
                     "within " +
                     std::to_string(iterations) +
                     " iterations; the last iterate is reported");
  }
  return accepted;
}

}  // namespace

ParameterValues DefaultValues(const Model& model, int32_t num_devices) {
  std::vector<double> defaults;
  for (const auto& spec : model.parameters()) {
    defaults.push_back(spec.default_value);
  }
  ParameterValues values(num_devices, defaults);
  for (int s : model.constraints().fixed_slots) {
    for (int32_t d = 0; d < num_devices; ++d) {
      values.set_status(d, s, ParameterStatus::kFixed);
    }
  }
  return values;
}

Result<CalibrationResult> Calibrate(const Model& model,
                                    const PairObservations& observations,
                                    const CalibrationOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  CalibrationResult result;
  result.method = options.method;
  result.gauge_policy = options.gauge;
  result.loss = options.loss;
  result.values = DefaultValues(model, observations.devices.size());
  if (options.method == Method::kNone) {
    result.stages.push_back("none: every device keeps its default parameters");
    DesignRows rows;
    if (observations.has_reference() &&
        model.Linearize(observations, result.values, &rows).ok()) {
      FinishResiduals(observations, rows, &result);
    }
    return result;
  }
  for (const std::string* id :
       {&options.reference, &options.reference_receiver}) {
    if (!id->empty() && observations.devices.Find(*id) < 0) {
      return Status(StatusCode::kNotFound, "reference device '" + *id +
                                               "' is not in the observations");
    }
  }
  if (!options.reference.empty() && options.gauge == GaugePolicy::kSumToZero &&
      options.method != Method::kIterative) {
    result.notes.push_back("the reference device '" + options.reference +
                           "' is not used: the sum-to-zero gauge has none "
                           "(use --gauge reference)");
  }
  Result<UserConstraints> resolved =
      ResolveUserConstraints(model, observations, options, &result.values);
  if (!resolved.ok()) return resolved.status();
  const UserConstraints& user = *resolved;
  for (const std::string& note : user.notes) result.notes.push_back(note);
  DesignRows rows;
  if (Status s = model.Linearize(observations, result.values, &rows); !s.ok()) {
    return s;
  }
  if (rows.target.empty()) {
    return InvalidArgument(std::string("method '") + ToString(options.method) +
                           "' needs known answers (column '" +
                           model.columns().reference +
                           "'), which these observations do not have");
  }
  if (observations.size() == 0) {
    return InvalidInput("there are no observations to calibrate from");
  }
  const auto& specs = model.parameters();
  const std::vector<std::string> roles = model.roles();
  // Role-wise methods cannot treat one role differently from the other when
  // the model ties slots of both roles together.
  if (options.method == Method::kIterative || options.method == Method::kMean) {
    for (const auto& group : model.constraints().tied_slots) {
      for (int s : group) {
        if (specs[s].role != specs[group[0]].role) {
          return InvalidArgument(
              std::string("method '") + ToString(options.method) +
              "' calibrates " + roles[1] + "s and " + roles[0] +
              "s separately; it cannot be used when " + roles[0] + " and " +
              roles[1] + " parameters are tied into one");
        }
      }
    }
  }

  std::vector<Stage> stages;
  switch (options.method) {
    case Method::kNone:
      break;
    case Method::kReference:
      return InvalidArgument(
          "method 'reference' (chained) is for event models; pair models "
          "take none, uniform, iterative, mean or joint");
    case Method::kUniform: {
      Stage s;
      s.description = "uniform: one set of parameters shared by all devices";
      s.role[0] = s.role[1] = RoleTreatment::kShared;
      stages.push_back(std::move(s));
      break;
    }
    case Method::kJoint: {
      Stage s;
      s.description = "joint: all parameters of all devices at once";
      stages.push_back(std::move(s));
      break;
    }
    case Method::kMean: {
      Stage s;
      s.description = "mean: every " + roles[1] + " against all " + roles[0] +
                      "s at their defaults";
      s.role[0] = RoleTreatment::kFixed;
      s.unreached_keep_default = true;
      stages.push_back(std::move(s));
      break;
    }
    case Method::kIterative: {
      const int32_t a = options.reference.empty()
                            ? MostObserved(observations, 0, {})
                            : observations.devices.Find(options.reference);
      std::vector<uint8_t> heard(observations.devices.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        if (observations.source[i] == a) heard[observations.target[i]] = 1;
      }
      if (a < 0 || std::count(heard.begin(), heard.end(), 1) == 0) {
        return Status(StatusCode::kUnidentifiable,
                      "iterative: the reference " + roles[0] +
                          (a < 0 ? std::string(" has no observations")
                                 : " '" + observations.devices.name(a) +
                                       "' reaches no " + roles[1]));
      }
      int32_t b = options.reference_receiver.empty()
                      ? MostObserved(observations, 1, heard)
                      : observations.devices.Find(options.reference_receiver);
      if (!heard[b]) {
        return Status(StatusCode::kInvalidArgument,
                      "iterative: the reference " + roles[1] + " '" +
                          observations.devices.name(b) +
                          "' never hears the "
                          "reference " +
                          roles[0] + " '" + observations.devices.name(a) + "'");
      }
      Stage first;
      first.description = "iterative 1/2: every " + roles[1] +
                          " against reference " + roles[0] + " " +
                          observations.devices.name(a);
      first.role[0] = RoleTreatment::kFixed;
      first.unreached_keep_default = true;
      first.mask.assign(observations.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        first.mask[i] = observations.source[i] == a;
      }
      Stage second;
      second.description = "iterative 2/2: every " + roles[0] +
                           " against reference " + roles[1] + " " +
                           observations.devices.name(b);
      second.role[1] = RoleTreatment::kFixed;
      second.unreached_keep_default = true;
      second.fixed_devices = {a};
      second.mask.assign(observations.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        second.mask[i] = observations.target[i] == b;
      }
      stages.push_back(std::move(first));
      stages.push_back(std::move(second));
      break;
    }
  }

  if (options.uncertainty != UncertaintyMode::kOff) {
    ParameterUncertainty& u = result.uncertainty;
    const size_t cells =
        static_cast<size_t>(observations.devices.size()) * specs.size();
    u.num_slots = static_cast<int>(specs.size());
    u.sigma.assign(cells, std::numeric_limits<double>::quiet_NaN());
    u.covariance.assign(cells * specs.size(),
                        std::numeric_limits<double>::quiet_NaN());
  }
  const bool initialised =
      model.nonlinear() && options.method == Method::kJoint;
  if (initialised) {
    if (Status s = model.InitialValues(observations, &result.values); !s.ok()) {
      return s;
    }
  }
  for (const Stage& stage : stages) {
    std::string summary;
    Result<StageOutcome> outcome =
        model.nonlinear()
            ? SolveNonlinearStage(model, observations, stage, options, user,
                                  &result.values, &result.notes,
                                  &result.uncertainty, &summary)
            : StageSolver(model, observations, rows, options, &result.values,
                          &result.notes, &result.uncertainty, user)
                  .Solve(stage);
    if (initialised && !outcome.ok() &&
        outcome.status().code() == StatusCode::kUnidentifiable) {
      // The model's starting values can sit where its linearisation is
      // singular; restart from the defaults and say so.
      result.notes.push_back(
          "the linearisation at the model's starting values is "
          "rank-deficient beyond the declared gauge (" +
          outcome.status().message() +
          "); the fit was restarted from the default values");
      result.values = DefaultValues(model, observations.devices.size());
      if (Result<UserConstraints> again = ResolveUserConstraints(
              model, observations, options, &result.values);
          !again.ok()) {
        return again.status();
      }
      outcome = SolveNonlinearStage(model, observations, stage, options, user,
                                    &result.values, &result.notes,
                                    &result.uncertainty, &summary);
    }
    if (!outcome.ok()) return outcome.status();
    result.stages.push_back(stage.description + summary);
    result.gauge = std::move(outcome->gauge);
    result.statistics = outcome->statistics;
    result.robust_weight = std::move(outcome->robust_weight);
  }
  if (result.uncertainty.available &&
      (stages.size() > 1 || options.method == Method::kMean)) {
    result.notes.push_back(
        std::string("uncertainty: the ") + ToString(options.method) +
        " method's standard errors are conditional on the parameters it "
        "holds at their defaults or took from an earlier stage");
  }
  if (model.nonlinear()) {
    // Residuals of the nonlinear model: exact at the final values.
    if (Status s = model.Linearize(observations, result.values, &rows);
        !s.ok()) {
      return s;
    }
  }
  FinishResiduals(observations, rows, &result);
  if (Status s = CheckFiniteResult(model, observations, result); !s.ok()) {
    return s;
  }
  AddPlausibilityNotes(model, observations, &result);
  return result;
}

}  // namespace macrocal
