// Selected inversion of a sparse Cholesky factor (Takahashi, Fagan & Chen
// 1973; Erisman & Tinney 1975): the entries of Z = (L Lᵀ)⁻¹ on the pattern of
// L, from
//   Z_ij = −(1/L_jj) Σ_{k>j, L_kj≠0} Z_ik L_kj                 (i > j)
//   Z_jj = 1/L_jj² − (1/L_jj) Σ_{k>j, L_kj≠0} Z_kj L_kj,
// taken column by column from the last. Every Z_ik the sums need lies in the
// pattern of L (elimination fills (i, k) whenever L_ij and L_kj are
// structurally nonzero), so the cost is of the order of the factorisation
// and no dense inverse is formed.
#ifndef MACROCAL_CORE_SRC_SELECTED_INVERSE_H_
#define MACROCAL_CORE_SRC_SELECTED_INVERSE_H_

#include <cholmod.h>

#include <vector>

namespace macrocal {

// `factor` must be simplicial LLᵀ with the diagonal first in every column
// (cholmod_l_change_factor to_ll, simplicial). On return `z` has the layout
// of factor->x. False if the pattern is not closed under elimination (then z
// is incomplete and must not be used).
bool SelectedInverse(const cholmod_factor& factor, std::vector<double>* z);

// Z_ab in the factor's (permuted) numbering; NaN if (a, b) is not in the
// pattern.
double SelectedEntry(const cholmod_factor& factor, const std::vector<double>& z,
                     SuiteSparse_long a, SuiteSparse_long b);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_SELECTED_INVERSE_H_
