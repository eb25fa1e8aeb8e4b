// SelectedInverse::ComputeSupernodal: the block recurrence of
// selected_inverse.h on CHOLMOD's supernodal factor, with BLAS and LAPACK.
//
// CHOLMOD's supernode s holds columns super[s] .. super[s+1]−1 as a dense
// column-major block of nrows = pi[s+1] − pi[s] rows (leading dimension
// nrows) at x[px[s]]; its row indices s[pi[s] ...] start with its own
// columns, in order. Z overwrites L in place: supernode J needs its own L
// and the Z of the supernodes above it, done before it, and nothing reads
// its L afterwards.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "selected_inverse.h"

extern "C" {
// Fortran BLAS and LAPACK (LP64), as libblas.so.3 and liblapack.so.3 export
// them; the trailing arguments are the lengths of the character arguments.
void dtrsm_(const char* side, const char* uplo, const char* transa,
            const char* diag, const int* m, const int* n, const double* alpha,
            const double* a, const int* lda, double* b, const int* ldb, size_t,
            size_t, size_t, size_t);
void dsymm_(const char* side, const char* uplo, const int* m, const int* n,
            const double* alpha, const double* a, const int* lda,
            const double* b, const int* ldb, const double* beta, double* c,
            const int* ldc, size_t, size_t);
void dgemm_(const char* transa, const char* transb, const int* m, const int* n,
            const int* k, const double* alpha, const double* a, const int* lda,
            const double* b, const int* ldb, const double* beta, double* c,
            const int* ldc, size_t, size_t);
void dpotri_(const char* uplo, const int* n, double* a, const int* lda,
             int* info, size_t);
}

namespace macrocal {

using Index = SelectedInverse::Index;

bool SelectedInverse::ComputeSupernodal() {
  cholmod_factor& factor = *factor_;
  const Index n = static_cast<Index>(factor.n);
  const Index nsuper = static_cast<Index>(factor.nsuper);
  const Index* super = static_cast<const Index*>(factor.super);
  const Index* pi = static_cast<const Index*>(factor.pi);
  const Index* px = static_cast<const Index*>(factor.px);
  const Index* rows = static_cast<const Index*>(factor.s);
  double* zx = static_cast<double*>(factor.x);  // L, then Z
  constexpr Index kMaxBlas = 2147483647;
  super_of_.assign(static_cast<size_t>(n), -1);
  for (Index s = 0; s < nsuper; ++s) {
    const Index ncols = super[s + 1] - super[s];
    const Index nrows = pi[s + 1] - pi[s];
    if (ncols < 1 || nrows < ncols || nrows > kMaxBlas) return false;
    for (Index c = super[s]; c < super[s + 1]; ++c) super_of_[c] = s;
    for (Index k = 0; k < ncols; ++k) {
      if (rows[pi[s] + k] != super[s] + k) return false;
    }
    // CHOLMOD keeps every supernode's rows increasing; Entry relies on it.
    for (Index k = 1; k < nrows; ++k) {
      if (rows[pi[s] + k - 1] >= rows[pi[s] + k]) return false;
    }
  }
  std::vector<double> z_rr;  // Z_RR, dense, lower triangle
  std::vector<double> w;     // Z_RR Y
  std::vector<double> t;     // Z_JJ
  // Where each row index sits in the supernode last scattered (`owner`).
  std::vector<Index> position(static_cast<size_t>(n), -1);
  std::vector<Index> owner(static_cast<size_t>(n), -1);
  const double one = 1.0, zero = 0.0;
  for (Index s = nsuper - 1; s >= 0; --s) {
    const Index first_col = super[s];
    const int ncols = static_cast<int>(super[s + 1] - first_col);
    const int nrows = static_cast<int>(pi[s + 1] - pi[s]);
    const int m = nrows - ncols;  // |R|
    const Index* r = rows + pi[s] + ncols;
    double* z_j = zx + px[s];
    const double* l_jj = z_j;
    t.assign(static_cast<size_t>(ncols) * ncols, 0.0);
    for (int j = 0; j < ncols; ++j) {
      for (int i = j; i < ncols; ++i) {
        t[i + static_cast<size_t>(j) * ncols] =
            l_jj[i + static_cast<size_t>(j) * nrows];
      }
    }
    int info = 0;
    dpotri_("L", &ncols, t.data(), &ncols, &info, 1);  // (L_JJ L_JJᵀ)⁻¹
    if (info != 0) return false;
    if (m > 0) {
      // Y = L_RJ L_JJ⁻¹ in place of L_RJ (Z_RJ replaces it below).
      double* y = z_j + ncols;
      dtrsm_("R", "L", "N", "N", &m, &ncols, &one, l_jj, &nrows, y, &nrows, 1,
             1, 1, 1);
      // Gather Z_RR from the supernodes of R's columns, done already.
      // Grown, never shrunk: resize would zero the regrown part each time.
      if (z_rr.size() < static_cast<size_t>(m) * m) {
        z_rr.resize(static_cast<size_t>(m) * m);
      }
      Index scattered = -1;
      for (int q = 0; q < m; ++q) {
        const Index c = r[q];
        const Index k = super_of_[c];
        if (k <= s) return false;
        if (k != scattered) {
          for (Index e = pi[k]; e < pi[k + 1]; ++e) {
            position[rows[e]] = e - pi[k];
            owner[rows[e]] = k;
          }
          scattered = k;
        }
        const Index k_rows = pi[k + 1] - pi[k];
        const double* z_c = zx + px[k] + (c - super[k]) * k_rows;
        double* out = z_rr.data() + static_cast<size_t>(q) * m;
        for (int q2 = q; q2 < m; ++q2) {
          if (owner[r[q2]] != k) return false;  // pattern not closed
          out[q2] = z_c[position[r[q2]]];
        }
      }
      if (w.size() < static_cast<size_t>(m) * ncols) {
        w.resize(static_cast<size_t>(m) * ncols);
      }
      dsymm_("L", "L", &m, &ncols, &one, z_rr.data(), &m, y, &nrows, &zero,
             w.data(), &m, 1, 1);
      // Z_JJ = (L_JJ L_JJᵀ)⁻¹ + Yᵀ Z_RR Y.
      dgemm_("T", "N", &ncols, &ncols, &m, &one, y, &nrows, w.data(), &m, &one,
             t.data(), &ncols, 1, 1);
      for (int j = 0; j < ncols; ++j) {
        double* z_rj = y + static_cast<size_t>(j) * nrows;
        const double* w_j = w.data() + static_cast<size_t>(j) * m;
        for (int q = 0; q < m; ++q) z_rj[q] = -w_j[q];
      }
    }
    for (int j = 0; j < ncols; ++j) {
      for (int i = j; i < ncols; ++i) {
        const double v = t[i + static_cast<size_t>(j) * ncols];
        z_j[i + static_cast<size_t>(j) * nrows] = v;
        z_j[j + static_cast<size_t>(i) * nrows] = v;
      }
    }
  }
  return true;
}

}  // namespace macrocal
