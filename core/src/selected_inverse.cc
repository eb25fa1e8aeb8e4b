#include "selected_inverse.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>

namespace macrocal {

using Index = SuiteSparse_long;

bool SelectedInverse(const cholmod_factor& factor, std::vector<double>* z) {
  const Index n = static_cast<Index>(factor.n);
  const Index* p = static_cast<const Index*>(factor.p);
  const Index* nz = static_cast<const Index*>(factor.nz);
  const Index* ri = static_cast<const Index*>(factor.i);
  const double* lx = static_cast<const double*>(factor.x);
  z->assign(static_cast<size_t>(p[n]), 0.0);
  double* zx = z->data();
  std::vector<Index> position(static_cast<size_t>(n), -1);
  std::vector<double> acc(static_cast<size_t>(n), 0.0);
  for (Index j = n - 1; j >= 0; --j) {
    const Index start = p[j];
    const Index count = nz[j];
    if (count < 1 || ri[start] != j) return false;
    const double d = lx[start];
    for (Index t = 1; t < count; ++t) {
      position[ri[start + t]] = t;
      acc[ri[start + t]] = 0.0;
    }
    // acc_i = Σ_k Z_ik L_kj over k in the pattern S of column j, read from
    // the columns c ∈ S of Z: Z_rc (r > c) serves both (i=r, k=c) and
    // (i=c, k=r).
    int64_t found = 0;
    for (Index t = 1; t < count; ++t) {
      const Index c = ri[start + t];
      const double l_cj = lx[start + t];
      acc[c] += zx[p[c]] * l_cj;
      for (Index e = p[c] + 1; e < p[c] + nz[c]; ++e) {
        const Index at = position[ri[e]];
        if (at < 0) continue;
        ++found;
        acc[ri[e]] += zx[e] * l_cj;
        acc[c] += zx[e] * lx[start + at];
      }
    }
    const int64_t s = count - 1;
    if (found != s * (s - 1) / 2) return false;
    double diagonal = 0;
    for (Index t = 1; t < count; ++t) {
      const double z_ij = -acc[ri[start + t]] / d;
      zx[start + t] = z_ij;
      diagonal += lx[start + t] * z_ij;
      position[ri[start + t]] = -1;
    }
    zx[start] = 1.0 / (d * d) - diagonal / d;
  }
  return true;
}

double SelectedEntry(const cholmod_factor& factor, const std::vector<double>& z,
                     Index a, Index b) {
  const Index column = std::min(a, b), row = std::max(a, b);
  const Index* p = static_cast<const Index*>(factor.p);
  const Index* nz = static_cast<const Index*>(factor.nz);
  const Index* ri = static_cast<const Index*>(factor.i);
  for (Index e = p[column]; e < p[column] + nz[column]; ++e) {
    if (ri[e] == row) return z[static_cast<size_t>(e)];
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace macrocal
