// Internal to core/src/calibration: the solver of one stage of a
// calibration (a pair system with a mapping of parameters to unknowns,
// holds, gauge, robust weights and uncertainty) and the helpers the
// stages share. Not installed; see calibration.h for the public API.
#ifndef MACROCAL_CALIBRATION_STAGE_SOLVER_H_
#define MACROCAL_CALIBRATION_STAGE_SOLVER_H_

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal::calibration_internal {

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
  std::vector<UnidentifiedPart> unidentified_parts;  // weak corners
};

// A weak corner as the stage sees it (weak_parts.cc).
struct WeakPart {
  std::vector<int32_t> devices;
  int32_t stage_component = -1;  // index into the stage's components
  UnidentifiedPart public_part;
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

inline double Dot(const SparseVector& a, const std::vector<double>& dense) {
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

  // The linear solver settings of the calibration options.
  LeastSquaresOptions SolveOptions() const;
  Result<StageOutcome> Solve(const Stage& stage);

 private:
  void BuildMapping(const Stage& stage);
  void BuildRows(const Stage& stage);
  // The system over the unknowns still solved for (removal_ kNone): compact
  // maps unknowns to its columns (−1: removed, their current values moved
  // to the right-hand side), expand the columns back. The first call takes
  // system_'s values.
  void ReduceRows(std::vector<int32_t>* compact, std::vector<int32_t>* expand,
                  SparseRows* reduced);
  void AnalyseLocalIdentifiability();
  // A device that never plays a role (a transmitter nobody hears) cannot
  // have that role's parameters determined: one note per role.
  void NoteRolesNeverPlayed(const Stage& stage);
  // The directions behind a rank deficiency, in parameter terms.
  std::string DescribeNullDirections(const SparseRows& reduced,
                                     const std::vector<int32_t>& dependent,
                                     const std::vector<int32_t>& expand) const;
  // [weak-parts] The invisible directions behind the `dependent` columns of
  // `reduced` (compact indices, `expand` maps them to unknowns): dependent
  // columns get Removal::kUnidentified (they leave the solve), their support
  // is marked in invisible_, and the parts are described with notes.
  Status FindWeakParts(const SparseRows& reduced,
                       std::vector<int32_t> dependent,
                       const std::vector<int32_t>& expand,
                       std::vector<WeakPart>* parts);
  // [weak-parts] The sum-to-zero conditions without the invisible unknowns
  // (they have no value to sum).
  void DropInvisibleFromConditions();
  // The elimination order remembered for this stage (EliminationOrders), as
  // a rank per reduced column (`expand` maps them to unknowns); empty when
  // none is remembered or it covers less than 9/10 of the columns.
  std::vector<int64_t> RememberedOrder(
      const Stage& stage, const std::vector<int32_t>& expand) const;
  // Records `order` (reduced columns, as eliminated) for this stage unless
  // one is remembered already.
  void RememberOrder(const Stage& stage, const std::vector<int32_t>& expand,
                     const std::vector<int32_t>& order) const;
  // The kUnidentifiable status of the old (strict) behaviour.
  // What the iterative rank check found: the count and the first names of
  // `dependent` (compact indices, `expand` maps them to unknowns).
  std::string RankCheckFinding(const std::vector<int32_t>& dependent,
                               const std::vector<int32_t>& expand) const;
  // The error when the direct re-solve that isolates that corner fails;
  // advice to use the iterative solver is replaced by what applies.
  static Status CornerNeedsDirect(const std::string& finding,
                                  const Status& failed);
  Status UnidentifiableError(const SparseRows& reduced,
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
  // Over all unknowns of the mapping; its values move into the reduced
  // system at the first ReduceRows.
  SparseRows system_;
  std::vector<int64_t> row_of_;   // system row -> observation row (−1: prior)
  int64_t observation_rows_ = 0;  // system rows from observations (first)
  std::vector<uint8_t> has_prior_;  // per unknown
  std::vector<uint8_t> row_used_;   // per observation row
  std::vector<double> norm_;        // weighted column norms
  std::vector<Removal> removal_;
  // Set when the iterative solver found a weak corner: the direct solver
  // isolates it (stage_solve.cc).
  bool force_direct_ = false;
  std::vector<uint8_t> invisible_;  // per unknown: moved by a weak corner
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

// The device with the most observations in `role` (0: source, 1: target)
// among those with among[d] != 0 (empty: all); ties to the smallest id.
int32_t MostObserved(const PairObservations& obs, int role,
                     const std::vector<uint8_t>& among);

// Residual of every observation under the final values and the RMS over
// them (user_constraints.cc).
void FinishResiduals(const PairObservations& obs, const DesignRows& rows,
                     CalibrationResult* result);

// Holds and priors of `options` resolved to (device, slot) keys; held
// values written into `values`.
Result<UserConstraints> ResolveUserConstraints(
    const Model& model, const PairObservations& obs,
    const CalibrationOptions& options, ParameterValues* values);

// One stage of a nonlinear model by Gauss–Newton (nonlinear_stage.cc).
Result<StageOutcome> SolveNonlinearStage(
    const Model& model, const PairObservations& obs, const Stage& stage,
    const CalibrationOptions& options, const UserConstraints& user,
    ParameterValues* values, std::vector<std::string>* notes,
    ParameterUncertainty* uncertainty, std::string* summary);

}  // namespace macrocal::calibration_internal

#endif  // MACROCAL_CALIBRATION_STAGE_SOLVER_H_
