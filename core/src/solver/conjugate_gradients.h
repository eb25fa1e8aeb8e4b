// Internal to the sparse solver: weighted linear least squares by
// preconditioned conjugate gradients on the normal equations, for systems
// too large to factorise (algebraic multigrid) or too dense to factorise
// cheaply (Jacobi).
//
// The system is first put in the variables the preconditioners handle best
// (column_functions.h): groups of columns with a shared row pattern, one
// whitening per function, signs that make the normal matrix a Laplacian.
// N is assembled once, straight into the solver's matrix (normal_matrix.h).
//
// - kAmg: hypre's PCG with one BoomerAMG V-cycle per iteration, on one
//   process (MPI_COMM_SELF; MPI is started on first use unless the program
//   has started it). The same calls run on several processes once the rows
//   are distributed.
// - kJacobi: Eigen's conjugate gradients with the diagonal of N, for dense
//   normal matrices (every device observed with a large share of the
//   others), where the system is well conditioned and multigrid has nothing
//   to coarsen.
//
// Stops when ‖g − N z‖ ≤ tolerance · ‖g‖ for the transformed normal
// equations (g = Bᵀc) and fails when the iteration limit comes first. The
// solution reports the iterations and the achieved optimality
// ‖Aᵀ W (b − A x)‖ / ‖Aᵀ W b‖ in the original variables. There are no
// pivots: dependent columns are found by a second solve from another start
// (LeastSquaresOptions::iterative_rank_check), and the whole support of an
// invisible direction is named, not one column of it.
#ifndef MACROCAL_SOLVER_CONJUGATE_GRADIENTS_H_
#define MACROCAL_SOLVER_CONJUGATE_GRADIENTS_H_

#include <vector>

#include "macrocal/sparse_least_squares.h"
#include "macrocal/status.h"

namespace macrocal::solver_internal {

enum class Preconditioner { kAmg, kJacobi };

Result<LeastSquaresSolution> SolveByConjugateGradients(
    const SparseRows& rows, const std::vector<double>& norm,
    const LeastSquaresOptions& options, Preconditioner preconditioner);

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_CONJUGATE_GRADIENTS_H_
