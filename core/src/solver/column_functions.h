// Internal to the sparse solver: the unknowns of a least-squares system
// grouped the way algebraic multigrid wants them, and the change of
// variables that makes its normal matrix look like a graph Laplacian.
//
// Columns with identical row patterns form a group (in a network model: the
// parameters of one device in one role). The k-th column of a group, in
// column order, is its function k; the most common group size is the number
// of functions. For groups of that size one change of variables, the same
// for every group, whitens the functions: x_group = M z_group with
// M = L⁻ᵀ, L Lᵀ = Σ over rows and groups of w a_g a_gᵀ (a_g: a row's
// coefficients of the group's columns). For a bias and a gain this centres
// the gain's coefficient on the mean reading and scales it to unit spread,
// which removes most of the coupling between the two within a device. A
// shift of one function across all groups (the typical gauge freedom) stays
// a combination of per-function constants, the vectors classical AMG
// interpolates exactly. A group whose own rows barely separate its
// functions (two nearly equal readings of one device) is whitened by its own
// Gram instead, so that no nearly singular block stalls the iteration. Other
// groups are only scaled to unit column norm.
// Each group then gets a sign so that couplings between groups through their
// first function are negative where the group graph allows it (a
// transmitter-receiver network: receivers flip), which turns a "signless"
// Laplacian into an ordinary one.
//
// None of this changes the solution: it is a preconditioner's view.
#ifndef MACROCAL_SOLVER_COLUMN_FUNCTIONS_H_
#define MACROCAL_SOLVER_COLUMN_FUNCTIONS_H_

#include <cstdint>
#include <vector>

#include "macrocal/sparse_least_squares.h"

namespace macrocal::solver_internal {

struct ColumnFunctions {
  int num_functions = 1;
  int32_t num_groups = 0;
  std::vector<int32_t> group;     // per column
  std::vector<int32_t> function;  // per column, 0 … num_functions − 1
  std::vector<int32_t> first;     // per group: its function-0 column
  std::vector<uint8_t> standard;  // per group: has num_functions columns
  // M, row-major num_functions²: x = M z for standard groups.
  std::vector<double> whitening;
  // Per group: −1, or the index in own_whitening of the group's own M_g
  // (standard groups whose rows barely separate their functions).
  std::vector<int32_t> own;
  std::vector<double> own_whitening;

  // The M of a standard group.
  const double* Whitening(int32_t g) const {
    return own[g] < 0 ? whitening.data()
                      : &own_whitening[static_cast<size_t>(own[g]) *
                                       num_functions * num_functions];
  }
  // Per column: 1 / column norm (non-standard groups), else 0.
  std::vector<double> scale;
};

// Groups, functions and the whitening of rows; `norm` are the weighted
// column norms (ColumnNorms).
ColumnFunctions FindColumnFunctions(const SparseRows& rows,
                                    const std::vector<double>& norm);

// The coefficients of the rows in the new variables z, times √w: one value
// per slot of rows.column (0 in empty slots).
std::vector<double> TransformedCoefficients(const SparseRows& rows,
                                            const ColumnFunctions& functions);

// x from z: x = M z per standard group, x = z · scale otherwise.
std::vector<double> OriginalVariables(const ColumnFunctions& functions,
                                      const std::vector<double>& z);

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_COLUMN_FUNCTIONS_H_
