// Selected inversion of a sparse Cholesky factor: the entries of
// Z = (L Lᵀ)⁻¹ on the pattern of L, without forming the dense inverse.
//
// Simplicial factors (Takahashi, Fagan & Chen 1973; Erisman & Tinney 1975),
// column by column from the last:
//   Z_ij = −(1/L_jj) Σ_{k>j, L_kj≠0} Z_ik L_kj                 (i > j)
//   Z_jj = 1/L_jj² − (1/L_jj) Σ_{k>j, L_kj≠0} Z_kj L_kj.
// Supernodal factors, block by block from the last supernode, with dense
// BLAS and LAPACK kernels (the block form of the same recurrence, as in Lin
// Lin et al.'s SelInv, ACM TOMS 37, 2011): for the supernode's columns J and
// the rows R below them,
//   Y    = L_RJ L_JJ⁻¹
//   Z_RJ = −Z_RR Y
//   Z_JJ = (L_JJ L_JJᵀ)⁻¹ + Yᵀ Z_RR Y.
// Every entry the recurrences need lies in the pattern of L (elimination
// fills (i, k) whenever L_ij and L_kj are structurally nonzero), so the cost
// is of the order of the factorisation.
#ifndef MACROCAL_CORE_SRC_SELECTED_INVERSE_H_
#define MACROCAL_CORE_SRC_SELECTED_INVERSE_H_

#include <cholmod.h>

#include <vector>

namespace macrocal {

class SelectedInverse {
 public:
  using Index = SuiteSparse_long;

  // Z on the pattern of `factor`: a supernodal factor, whose values Z
  // overwrites (it is no longer a factor afterwards: no memory is added), or
  // a simplicial LLᵀ with the diagonal first in every column
  // (cholmod_l_change_factor to_ll, simplicial), kept as it is. False, with
  // nothing usable, when the pattern is not closed under elimination or a
  // diagonal block is not positive definite. `factor` must outlive this
  // object and not change.
  bool Compute(cholmod_factor* factor);

  // Z_ab in the factor's (permuted) numbering; NaN if (a, b) is not in the
  // pattern.
  double Entry(Index a, Index b) const;

 private:
  bool ComputeSimplicial();
  bool ComputeSupernodal();
  cholmod_factor* factor_ = nullptr;
  const double* z_ = nullptr;  // Z in the layout of factor->x
  std::vector<double> simplicial_z_;
  std::vector<Index> super_of_;  // supernodal: the supernode of each column
};

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_SELECTED_INVERSE_H_
