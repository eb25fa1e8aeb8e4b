// Internal to the calibration: a convex quadratic program with linear
// inequality constraints, solved by Ipopt's interior-point method (Debian's
// coinor-libipopt, with MUMPS for the linear algebra):
//
//   minimise   Σ_r w_r (a_rᵀ x − b_r)²  +  Σ_c p_c (x_c − μ_c)²
//   subject to c_kᵀ x ≥ l_k   for every inequality k,
//              e_jᵀ x = m_j   for every equality j.
//
// Rows a_r and c_k are sparse. The Hessian 2(AᵀWA + P) is constant and
// given to Ipopt exactly. The inequalities enter by constraint generation:
// a solve with a working set, then every violated one added, until none is.
#ifndef MACROCAL_SOLVER_QUADRATIC_PROGRAM_H_
#define MACROCAL_SOLVER_QUADRATIC_PROGRAM_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/status.h"

namespace macrocal::solver_internal {

// Sparse rows: row r holds entries [start[r], start[r + 1]).
struct SparseLinearRows {
  std::vector<int64_t> start{0};
  std::vector<int32_t> column;
  std::vector<double> value;
  std::vector<double> rhs;     // b_r (objective) or l_k (constraints)
  std::vector<double> weight;  // objective only; empty: all 1
  int64_t size() const { return static_cast<int64_t>(rhs.size()); }
  // Appends one row.
  void Add(const std::vector<std::pair<int32_t, double>>& entries, double b,
           double w = 1.0);
};

struct QuadraticProgram {
  int32_t num_columns = 0;
  SparseLinearRows objective;
  std::vector<double> pull_weight;  // p_c ≥ 0, per column
  std::vector<double> pull_mean;    // μ_c, per column
  SparseLinearRows constraints;     // c_kᵀ x ≥ rhs_k
  SparseLinearRows equalities;      // e_jᵀ x = rhs_j
  std::vector<double> start;        // the starting point, per column
};

struct QuadraticProgramSolution {
  std::vector<double> x;
  int iterations = 0;
  double objective = 0;
  // Constraints within `tolerance` of their bound at the solution, and the
  // largest violation (0 when every constraint holds).
  int64_t active = 0;
  double worst_violation = 0;
  // Constraint generation (quadratic_program.cc): Ipopt solves, and the
  // inequalities in the last one's working set.
  int rounds = 0;
  int64_t working_set = 0;
  std::string status;  // Ipopt's return status, in words
};

// Fails (kNumerical) when Ipopt does not reach an optimum: infeasible
// constraints, an iteration limit, or a failure of its linear algebra.
Result<QuadraticProgramSolution> SolveQuadraticProgram(
    const QuadraticProgram& program, double tolerance, int max_iterations);

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_QUADRATIC_PROGRAM_H_
