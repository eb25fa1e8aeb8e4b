// Choosing the linear solver (solver_choice.h) and the solvers' names.
#include "solver/solver_choice.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "macrocal/number_format.h"

namespace macrocal {

const char* ToString(LinearSolver solver) {
  switch (solver) {
    case LinearSolver::kAuto:
      return "auto";
    case LinearSolver::kDirect:
      return "direct";
    case LinearSolver::kIterative:
      return "iterative";
  }
  return "auto";
}

Result<LinearSolver> ParseLinearSolver(std::string_view name) {
  for (LinearSolver s :
       {LinearSolver::kAuto, LinearSolver::kDirect, LinearSolver::kIterative}) {
    if (name == ToString(s)) return s;
  }
  return Status(
      StatusCode::kInvalidArgument,
      "unknown solver '" + std::string(name) + "' (auto, direct or iterative)");
}

namespace solver_internal {

// Columns from which a normal matrix that is dense (each unknown coupled
// with a quarter of the others or more) is solved iteratively: a dense
// Cholesky factor costs n³/3 flops where a well-conditioned dense system
// needs a few dozen products with N.
constexpr int64_t kDenseIterativeMinColumns = 2000;

// The density of N is bounded from above by the rows per unknown: each row
// couples its (at most `width`) unknowns.
Choice ChooseSolver(const SparseRows& rows,
                    const LeastSquaresOptions& options) {
  const int64_t columns = rows.num_columns;
  const double coupled = std::min<double>(
      static_cast<double>(columns),
      static_cast<double>(rows.num_rows) * rows.width * rows.width /
          static_cast<double>(std::max<int64_t>(columns, 1)));
  const bool dense = coupled >= 0.25 * static_cast<double>(columns);
  const Preconditioner preconditioner =
      dense ? Preconditioner::kJacobi : Preconditioner::kAmg;
  if (options.solver == LinearSolver::kDirect) {
    return {LinearSolver::kDirect, preconditioner, "direct solver requested"};
  }
  if (options.solver == LinearSolver::kIterative) {
    return {LinearSolver::kIterative, preconditioner,
            std::string("iterative solver requested; ") +
                (dense ? "dense normal matrix: Jacobi preconditioner"
                       : "sparse normal matrix: multigrid preconditioner")};
  }
  const bool wants_factor =
      options.covariance != nullptr &&
      !std::isfinite(options.covariance->max_factor_nonzeros);
  if (dense && columns >= kDenseIterativeMinColumns && !wants_factor) {
    return {LinearSolver::kIterative, preconditioner,
            std::to_string(columns) +
                " unknowns with a dense normal matrix (up to " +
                FormatSignificant(coupled, 3) +
                " couplings per unknown): conjugate gradients need a few "
                "products with it where a factor costs n^3/3 flops"};
  }
  if (columns < options.iterative_min_columns) {
    return {LinearSolver::kDirect, preconditioner,
            std::to_string(columns) + " unknowns, below " +
                std::to_string(options.iterative_min_columns) +
                ": a sparse Cholesky factor is affordable"};
  }
  if (wants_factor) {
    return {LinearSolver::kDirect, preconditioner,
            "standard errors requested at any size: they need the factor"};
  }
  return {LinearSolver::kIterative, preconditioner,
          std::to_string(columns) + " unknowns, at least " +
              std::to_string(options.iterative_min_columns) +
              ": a Cholesky factor would grow faster than the problem"};
}

}  // namespace solver_internal
}  // namespace macrocal
