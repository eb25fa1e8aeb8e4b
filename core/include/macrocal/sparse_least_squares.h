// Sparse weighted linear least squares: minimise Σ_i w_i (a_iᵀ x − b_i)².
//
// A is given row by row with at most `width` nonzeros a row (column −1 marks
// an unused slot). The solve scales every column to unit weighted norm, hands
// Aᵀ to CHOLMOD, which factorises AᵀA (fill-reducing ordering: AMD for small
// problems, METIS nested dissection for large ones) without forming it, and
// applies one step of iterative refinement on the least-squares residual to
// win back the accuracy the normal equations lose.
//
// Covariance. On request the solve also returns entries of the cofactor
// matrix C = (AᵀWA)⁻¹ (the covariance of x when the weights are inverse
// variances): its diagonal, the full blocks over given sets of columns, and
// products C·b for given vectors. The entries come from a selected inversion
// of the Cholesky factor on its own pattern (every requested block is added
// to the pattern beforehand), so no dense inverse is ever formed.
//
// A must have full column rank: the caller removes gauge freedom and
// unobserved unknowns first. Columns whose pivot collapses anyway are
// reported as `dependent` (indices into x) instead of returning garbage.
#ifndef MACROCAL_SPARSE_LEAST_SQUARES_H_
#define MACROCAL_SPARSE_LEAST_SQUARES_H_

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "macrocal/status.h"

namespace macrocal {

struct SparseRows {
  int64_t num_rows = 0;
  int32_t num_columns = 0;
  int width = 0;
  std::vector<int32_t> column;  // num_rows × width, −1 = empty
  std::vector<double> value;    // num_rows × width
  std::vector<double> rhs;      // num_rows
  std::vector<double> weight;   // num_rows, or empty for unit weights
};

struct CovarianceRequest {
  // Sets of columns whose mutual entries of C are wanted (e.g. the unknowns
  // of one device). The diagonal of C is always returned.
  std::vector<std::vector<int32_t>> blocks;
  // Vectors b (sparse: column, value) for which C·b is wanted.
  std::vector<std::vector<std::pair<int32_t, double>>> products;
  // Skip (and say so) when the Cholesky factor has more entries than this.
  // The selected inversion overwrites the factor (only workspace added) and
  // costs about one more factorisation (dense BLAS kernels on supernodal
  // factors: 1.1·10⁸ entries, 100 000 ranging devices, take about 6 s on one
  // core).
  double max_factor_nonzeros = 2e8;
};

struct CovarianceResult {
  bool computed = false;
  std::string skipped_because;               // when not computed
  std::vector<double> variance;              // C_jj, one per column
  std::vector<std::vector<double>> block;    // row-major |block|², per block
  std::vector<std::vector<double>> product;  // C·b, dense, per product
  double seconds = 0;
};

// Which linear solver runs: the direct sparse Cholesky (exact, names
// dependent columns, computes covariances) or AMG-preconditioned conjugate
// gradients (hypre), whose memory and time grow about linearly with size.
enum class LinearSolver { kAuto, kDirect, kIterative };
const char* ToString(LinearSolver solver);
// "auto", "direct" or "iterative"; kInvalidArgument otherwise.
Result<LinearSolver> ParseLinearSolver(std::string_view name);

struct LeastSquaresSolution {
  std::vector<double> x;
  std::vector<int32_t> dependent;  // columns found linearly dependent
  double weighted_rss = 0;         // Σ w r² at the solution
  std::string backend;             // e.g. "CHOLMOD supernodal, METIS"
  std::string backend_reason;      // why this solver ran
  // Iterative solver: iterations, the relative residual of its normal
  // equations at the end, and the achieved optimality ‖Aᵀ W r‖ / ‖Aᵀ W b‖
  // (columns at unit norm). The direct solver leaves them at 0.
  int iterations = 0;
  double iterative_residual = 0;
  double relative_gradient = 0;
  double analyse_seconds = 0;  // fill-reducing ordering, symbolic
  double factor_seconds = 0;   // numeric factorisation of AᵀA
  double solve_seconds = 0;    // triangular solves and refinement
  double factor_nonzeros = 0;  // entries of the Cholesky factor
  // The direct solver, from nested_dissection_min_columns columns on: the
  // columns in the order the factor eliminated them.
  std::vector<int32_t> elimination_order;
  CovarianceResult covariance;  // when requested
};

// Keeps the direct solver's fill-reducing ordering, symbolic analysis and
// factor memory between solves whose systems have the same columns and the
// same row pattern, such as the reweighted solves of a robust fit, where
// only the weights change: each such solve after the first refactorises
// without analysing. A solve whose pattern differs analyses and keeps its
// own. Solves that compute a covariance neither use nor keep it (the
// selected inversion spends the factor). Not shared between threads.
class SymbolicReuse {
 public:
  SymbolicReuse();
  ~SymbolicReuse();
  SymbolicReuse(const SymbolicReuse&) = delete;
  SymbolicReuse& operator=(const SymbolicReuse&) = delete;
  // Solves that refactorised with the kept analysis.
  int reuses() const;
  // Frees what is kept (the factor's memory) now.
  void Release();
  struct State;  // internal (solver/cholmod_support.h)
  State* state() { return state_.get(); }

 private:
  std::unique_ptr<State> state_;
};

struct LeastSquaresOptions {
  // A column whose pivot², relative to its (unit, after scaling) diagonal,
  // falls below this is reported as dependent.
  double pivot_tolerance = 1e-11;
  // From this many unknowns on, the fill-reducing ordering is METIS nested
  // dissection on the graph of column groups (columns with identical row
  // patterns, such as a device's bias and gain, are one vertex); below it,
  // CHOLMOD's AMD, which is cheaper and as good on small problems.
  int64_t nested_dissection_min_columns = 20000;
  // The direct solver refuses (kNumerical, naming the iterative solver) a
  // factor whose values would need more bytes than this, instead of being
  // killed by the system while it allocates them; 0: the memory the system
  // reports available when the solve starts (MemAvailable, or a cgroup's
  // limit). Only the factor's values are counted, not its workspace.
  double max_factor_bytes = 0;
  // kAuto: the direct solver below iterative_min_columns unknowns, or when
  // a covariance is requested without a size limit; the iterative one
  // above. A covariance request with the iterative solver is skipped (and
  // says so).
  LinearSolver solver = LinearSolver::kAuto;
  int64_t iterative_min_columns = 500000;
  // Stop when ‖g − N z‖ ≤ tolerance · ‖g‖ for the (transformed) normal
  // equations N z = g; fail when max_iterations do not get there.
  double iterative_tolerance = 1e-10;
  int iterative_max_iterations = 500;
  // The iterative solvers cannot see a rank deficiency in their pivots: a
  // second solve from another start names the unknowns whose values depend
  // on the start as `dependent` (all columns of their groups). Costs one
  // more solve (no second set-up).
  bool iterative_rank_check = true;
  // Non-null: also compute entries of (AᵀWA)⁻¹ (see above).
  const CovarianceRequest* covariance = nullptr;
  // Non-null: the direct solver reuses (or keeps) its analysis there.
  SymbolicReuse* symbolic_reuse = nullptr;
  // Non-null, of size num_columns, and from nested_dissection_min_columns
  // columns on: the direct solver eliminates the columns by increasing rank
  // (ties by index) instead of computing an ordering, such as the whole
  // network's order for a fold of it. Any ranking gives the same solution;
  // a poor one costs fill.
  const std::vector<int64_t>* column_rank = nullptr;
};

Result<LeastSquaresSolution> SolveSparseLeastSquares(
    const SparseRows& rows, const LeastSquaresOptions& options = {});

// Weighted column norms sqrt(Σ w a²) of A (zero for an unused column).
std::vector<double> ColumnNorms(const SparseRows& rows);

}  // namespace macrocal

#endif  // MACROCAL_SPARSE_LEAST_SQUARES_H_
