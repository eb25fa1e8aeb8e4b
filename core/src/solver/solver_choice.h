// Internal to the sparse solver: which linear solver runs for a system and
// why (sparse_least_squares.cc asks; the reason goes into the report).
// Direct below LeastSquaresOptions::iterative_min_columns unknowns or when
// a covariance is wanted without a size limit; conjugate gradients above,
// and for dense normal matrices (all-pairs networks) from 2 000 unknowns,
// with the Jacobi preconditioner instead of multigrid.
#ifndef MACROCAL_SOLVER_SOLVER_CHOICE_H_
#define MACROCAL_SOLVER_SOLVER_CHOICE_H_

#include <string>

#include "macrocal/sparse_least_squares.h"
#include "solver/conjugate_gradients.h"

namespace macrocal::solver_internal {

struct Choice {
  LinearSolver solver;
  Preconditioner preconditioner;
  std::string reason;
};

Choice ChooseSolver(const SparseRows& rows, const LeastSquaresOptions& options);

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_SOLVER_CHOICE_H_
