#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <thread>
#include <tuple>
#include <utility>

#include "macrocal/number_format.h"
#include "selected_inverse.h"
#include "solver/cholmod_support.h"

namespace macrocal::solver_internal {

// Pivot (as a fraction of the unit diagonal) of every column of L, indexed by
// the original (unpermuted) column.
std::vector<double> RelativePivots(const cholmod_factor* factor) {
  const Index n = static_cast<Index>(factor->n);
  const Index* perm = static_cast<const Index*>(factor->Perm);
  std::vector<double> pivot(n, 0.0);
  if (factor->is_super) {
    const Index* super = static_cast<const Index*>(factor->super);
    const Index* pi = static_cast<const Index*>(factor->pi);
    const Index* px = static_cast<const Index*>(factor->px);
    const double* x = static_cast<const double*>(factor->x);
    for (Index s = 0; s < static_cast<Index>(factor->nsuper); ++s) {
      const Index first = super[s];
      const Index ncols = super[s + 1] - first;
      const Index nrows = pi[s + 1] - pi[s];
      for (Index k = 0; k < ncols; ++k) {
        const double d = x[px[s] + k * nrows + k];
        pivot[perm[first + k]] = d * d;
      }
    }
  } else {
    const Index* p = static_cast<const Index*>(factor->p);
    const double* x = static_cast<const double*>(factor->x);
    for (Index j = 0; j < n; ++j) {
      const double d = x[p[j]];
      pivot[perm[j]] = factor->is_ll ? d * d : d;
    }
  }
  return pivot;
}

// Why the covariance is skipped: the factor is larger than the request's
// limit.
std::string FactorTooLargeForCovariance(double nonzeros, double limit) {
  return "the Cholesky factor has " + FormatSignificant(nonzeros, 3) +
         " entries (limit " + FormatSignificant(limit, 3) +
         "; uncertainty mode on computes them anyway)";
}

// Entries of C = D N⁻¹ D, N = L Lᵀ the factorised scaled normal matrix.
Status ComputeCovariance(const CovarianceRequest& request,
                         const std::vector<double>& scale,
                         cholmod_factor* factor, cholmod_common* cc,
                         CovarianceResult* out) {
  const Index n = static_cast<Index>(factor->n);
  if (cc->lnz > request.max_factor_nonzeros) {
    out->skipped_because =
        FactorTooLargeForCovariance(cc->lnz, request.max_factor_nonzeros);
    return Status::Ok();
  }
  // Products C·b first, with the factor as it is.
  if (!request.products.empty()) {
    const size_t k = request.products.size();
    cholmod_dense* b =
        cholmod_l_zeros(static_cast<size_t>(n), k, CHOLMOD_REAL, cc);
    if (b == nullptr) return Status(StatusCode::kNumerical, "out of memory");
    double* bx = static_cast<double*>(b->x);
    for (size_t c = 0; c < k; ++c) {
      for (const auto& [j, v] : request.products[c]) {
        bx[c * static_cast<size_t>(n) + static_cast<size_t>(j)] += v * scale[j];
      }
    }
    cholmod_dense* y = cholmod_l_solve(CHOLMOD_A, factor, b, cc);
    cholmod_l_free_dense(&b, cc);
    if (y == nullptr)
      return Status(StatusCode::kNumerical, "CHOLMOD solve failed");
    const double* yx = static_cast<const double*>(y->x);
    out->product.assign(k, std::vector<double>(static_cast<size_t>(n)));
    for (size_t c = 0; c < k; ++c) {
      for (Index j = 0; j < n; ++j) {
        out->product[c][j] = yx[c * static_cast<size_t>(n) + j] * scale[j];
      }
    }
    cholmod_l_free_dense(&y, cc);
  }
  // A supernodal factor is inverted in place, block by block (it is spent
  // afterwards); a simplicial one as LLᵀ, into a copy.
  if (!factor->is_super &&
      !cholmod_l_change_factor(CHOLMOD_REAL, /*to_ll=*/1, /*to_super=*/0,
                               /*to_packed=*/1, /*to_monotonic=*/1, factor,
                               cc)) {
    return Status(StatusCode::kNumerical,
                  "CHOLMOD could not convert the factor (out of memory?)");
  }
  SelectedInverse z;
  if (!z.Compute(factor)) {
    out->skipped_because =
        "internal: the selected inversion failed (a pattern not closed under "
        "elimination, or a diagonal block not positive definite)";
    return Status::Ok();
  }
  const Index* perm = static_cast<const Index*>(factor->Perm);
  std::vector<Index> where(static_cast<size_t>(n));
  for (Index k = 0; k < n; ++k) where[perm[k]] = k;
  out->variance.resize(static_cast<size_t>(n));
  for (Index j = 0; j < n; ++j) {
    out->variance[j] = z.Entry(where[j], where[j]) * scale[j] * scale[j];
  }
  out->block.clear();
  for (const auto& block : request.blocks) {
    const size_t size = block.size();
    std::vector<double> c(size * size);
    for (size_t a = 0; a < size; ++a) {
      for (size_t b = 0; b < size; ++b) {
        const int32_t ja = block[a], jb = block[b];
        c[a * size + b] = z.Entry(where[ja], where[jb]) * scale[ja] * scale[jb];
      }
    }
    out->block.push_back(std::move(c));
  }
  out->computed = true;
  return Status::Ok();
}

}  // namespace macrocal::solver_internal
