#include "selected_inverse.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <utility>

namespace macrocal {

using Index = SelectedInverse::Index;

bool SelectedInverse::Compute(cholmod_factor* factor) {
  factor_ = factor;
  z_ = nullptr;
  std::vector<double>().swap(simplicial_z_);
  super_of_.clear();
  const bool ok = factor->is_super ? ComputeSupernodal() : ComputeSimplicial();
  if (ok) {
    z_ = factor->is_super ? static_cast<const double*>(factor->x)
                          : simplicial_z_.data();
  } else {
    std::vector<double>().swap(simplicial_z_);
  }
  return ok;
}

bool SelectedInverse::ComputeSimplicial() {
  const cholmod_factor& factor = *factor_;
  if (!factor.is_ll) return false;
  const Index n = static_cast<Index>(factor.n);
  const Index* p = static_cast<const Index*>(factor.p);
  const Index* nz = static_cast<const Index*>(factor.nz);
  const Index* ri = static_cast<const Index*>(factor.i);
  const double* lx = static_cast<const double*>(factor.x);
  simplicial_z_.assign(static_cast<size_t>(p[n]), 0.0);
  double* zx = simplicial_z_.data();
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

double SelectedInverse::Entry(Index a, Index b) const {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const cholmod_factor& factor = *factor_;
  const Index column = std::min(a, b), row = std::max(a, b);
  if (z_ == nullptr || column < 0 || row >= static_cast<Index>(factor.n)) {
    return kNaN;
  }
  if (!factor.is_super) {
    const Index* p = static_cast<const Index*>(factor.p);
    const Index* nz = static_cast<const Index*>(factor.nz);
    const Index* ri = static_cast<const Index*>(factor.i);
    for (Index e = p[column]; e < p[column] + nz[column]; ++e) {
      if (ri[e] == row) return z_[static_cast<size_t>(e)];
    }
    return kNaN;
  }
  const Index* super = static_cast<const Index*>(factor.super);
  const Index* pi = static_cast<const Index*>(factor.pi);
  const Index* px = static_cast<const Index*>(factor.px);
  const Index* rows = static_cast<const Index*>(factor.s);
  const Index s = super_of_[column];
  const Index ncols = super[s + 1] - super[s];
  const Index nrows = pi[s + 1] - pi[s];
  const Index at = px[s] + (column - super[s]) * nrows;
  // The first ncols rows of a supernode are its own columns, in order.
  if (row < super[s + 1]) return z_[static_cast<size_t>(at + row - super[s])];
  const Index* first = rows + pi[s] + ncols;
  const Index* last = rows + pi[s + 1];
  const Index* hit = std::lower_bound(first, last, row);
  if (hit == last || *hit != row) return kNaN;
  return z_[static_cast<size_t>(at + (hit - (rows + pi[s])))];
}

}  // namespace macrocal
