#include "macrocal/sparse_least_squares.h"

#include <cholmod.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <utility>

namespace macrocal {
namespace {

using Index = SuiteSparse_long;

// Owns a cholmod_common for the duration of one solve.
class CholmodSession {
 public:
  CholmodSession() {
    cholmod_l_start(&common_);
    common_.print = 0;
    common_.error_handler = nullptr;  // errors come back through status
    // Try AMD and METIS and keep the ordering with the smaller factor: on
    // geometric networks nested dissection is much better, on small or
    // dense problems AMD is cheaper to compute.
    common_.nmethods = 2;
    common_.method[0].ordering = CHOLMOD_AMD;
    common_.method[1].ordering = CHOLMOD_METIS;
    common_.postorder = true;
  }
  ~CholmodSession() { cholmod_l_finish(&common_); }
  CholmodSession(const CholmodSession&) = delete;
  CholmodSession& operator=(const CholmodSession&) = delete;
  cholmod_common* get() { return &common_; }

 private:
  cholmod_common common_;
};

const char* OrderingName(int ordering) {
  switch (ordering) {
    case CHOLMOD_NATURAL:
      return "natural";
    case CHOLMOD_GIVEN:
      return "given";
    case CHOLMOD_AMD:
      return "AMD";
    case CHOLMOD_METIS:
      return "METIS";
    case CHOLMOD_NESDIS:
      return "NESDIS";
    case CHOLMOD_COLAMD:
      return "COLAMD";
    case CHOLMOD_POSTORDERED:
      return "postordered";
    default:
      return "unknown";
  }
}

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

}  // namespace

std::vector<double> ColumnNorms(const SparseRows& rows) {
  std::vector<double> norm2(rows.num_columns, 0.0);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const double w = rows.weight.empty() ? 1.0 : rows.weight[i];
    for (int k = 0; k < rows.width; ++k) {
      const int32_t c = rows.column[i * rows.width + k];
      if (c < 0) continue;
      const double a = rows.value[i * rows.width + k];
      norm2[c] += w * a * a;
    }
  }
  for (double& v : norm2) v = std::sqrt(v);
  return norm2;
}

Result<LeastSquaresSolution> SolveSparseLeastSquares(
    const SparseRows& rows, const LeastSquaresOptions& options) {
  const Index n = rows.num_columns;
  const Index m = rows.num_rows;
  const int width = rows.width;
  LeastSquaresSolution solution;
  solution.x.assign(n, 0.0);
  if (n == 0) {
    for (int64_t i = 0; i < m; ++i) {
      const double w = rows.weight.empty() ? 1.0 : rows.weight[i];
      solution.weighted_rss += w * rows.rhs[i] * rows.rhs[i];
    }
    solution.backend = "none (no unknowns)";
    return solution;
  }

  const std::vector<double> norm = ColumnNorms(rows);
  std::vector<double> scale(n);
  for (Index j = 0; j < n; ++j) {
    if (!(norm[j] > 0) || !std::isfinite(norm[j])) {
      return Status(StatusCode::kNumerical,
                    "internal: column " + std::to_string(j) +
                        " of the least-squares system has no information");
    }
    scale[j] = 1.0 / norm[j];
  }

  CholmodSession session;
  cholmod_common* cc = session.get();

  // M = (A D)ᵀ √W, an n × m matrix whose column i is row i of A.
  Index nnz = 0;
  for (Index i = 0; i < m * width; ++i) nnz += rows.column[i] >= 0;
  cholmod_sparse* mt = cholmod_l_allocate_sparse(
      static_cast<size_t>(n), static_cast<size_t>(m), static_cast<size_t>(nnz),
      /*sorted=*/1, /*packed=*/1, /*stype=*/0, CHOLMOD_REAL, cc);
  if (mt == nullptr) {
    return Status(StatusCode::kNumerical,
                  "CHOLMOD could not allocate the system (out of memory?)");
  }
  {
    Index* p = static_cast<Index*>(mt->p);
    Index* ri = static_cast<Index*>(mt->i);
    double* x = static_cast<double*>(mt->x);
    Index at = 0;
    std::vector<std::pair<Index, double>> entry(static_cast<size_t>(width));
    for (Index i = 0; i < m; ++i) {
      p[i] = at;
      const double sw = rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]);
      int count = 0;
      for (int k = 0; k < width; ++k) {
        const int32_t c = rows.column[i * width + k];
        if (c < 0) continue;
        const double v = rows.value[i * width + k] * scale[c] * sw;
        bool merged = false;
        for (int e = 0; e < count; ++e) {
          if (entry[e].first == c) {
            entry[e].second += v;
            merged = true;
          }
        }
        if (!merged) entry[count++] = {c, v};
      }
      std::sort(entry.begin(), entry.begin() + count);
      for (int e = 0; e < count; ++e) {
        ri[at] = entry[e].first;
        x[at] = entry[e].second;
        ++at;
      }
    }
    p[m] = at;
  }
  auto free_sparse = [cc](cholmod_sparse* s) { cholmod_l_free_sparse(&s, cc); };
  std::unique_ptr<cholmod_sparse, decltype(free_sparse)> mt_owner(mt,
                                                                  free_sparse);

  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point t0 = Clock::now();
  cholmod_factor* factor = cholmod_l_analyze(mt, cc);
  solution.analyse_seconds = seconds_since(t0);
  if (factor == nullptr) {
    return Status(StatusCode::kNumerical, "CHOLMOD analysis failed (status " +
                                              std::to_string(cc->status) +
                                              ", out of memory?)");
  }
  auto free_factor = [cc](cholmod_factor* f) { cholmod_l_free_factor(&f, cc); };
  std::unique_ptr<cholmod_factor, decltype(free_factor)> factor_owner(
      factor, free_factor);
  t0 = Clock::now();
  cholmod_l_factorize(mt, factor, cc);
  solution.factor_seconds = seconds_since(t0);
  solution.factor_nonzeros = cc->lnz;
  if (cc->status == CHOLMOD_NOT_POSDEF) {
    const Index* perm = static_cast<const Index*>(factor->Perm);
    solution.dependent.push_back(
        static_cast<int32_t>(perm[std::min<Index>(factor->minor, n - 1)]));
    solution.backend = "CHOLMOD";
    return solution;
  }
  if (cc->status < CHOLMOD_OK) {
    return Status(StatusCode::kNumerical,
                  "CHOLMOD factorisation failed (status " +
                      std::to_string(cc->status) + ")");
  }
  const std::vector<double> pivot = RelativePivots(factor);
  for (Index j = 0; j < n; ++j) {
    if (!(pivot[j] > options.pivot_tolerance)) {
      solution.dependent.push_back(static_cast<int32_t>(j));
    }
  }
  solution.backend = std::string("CHOLMOD ") +
                     (factor->is_super ? "supernodal" : "simplicial") +
                     (factor->is_ll ? " LLt" : " LDLt") + ", ordering " +
                     OrderingName(factor->ordering);
  if (!solution.dependent.empty()) return solution;

  // Normal equations on the scaled system, then one refinement step.
  t0 = Clock::now();
  cholmod_dense* rhs = cholmod_l_zeros(n, 1, CHOLMOD_REAL, cc);
  auto free_dense = [cc](cholmod_dense* d) { cholmod_l_free_dense(&d, cc); };
  std::unique_ptr<cholmod_dense, decltype(free_dense)> rhs_owner(rhs,
                                                                 free_dense);
  std::vector<double> y(n, 0.0);
  std::vector<double> residual(m);
  const Index* p = static_cast<const Index*>(mt->p);
  const Index* ri = static_cast<const Index*>(mt->i);
  const double* mx = static_cast<const double*>(mt->x);
  for (int pass = 0; pass < 2; ++pass) {
    // residual = √w (b − A D y); rhs = M residual.
    double* g = static_cast<double*>(rhs->x);
    std::fill(g, g + n, 0.0);
    for (Index i = 0; i < m; ++i) {
      const double sw = rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]);
      double r = sw * rows.rhs[i];
      for (Index e = p[i]; e < p[i + 1]; ++e) r -= mx[e] * y[ri[e]];
      residual[i] = r;
      for (Index e = p[i]; e < p[i + 1]; ++e) g[ri[e]] += mx[e] * r;
    }
    cholmod_dense* step = cholmod_l_solve(CHOLMOD_A, factor, rhs, cc);
    if (step == nullptr) {
      return Status(StatusCode::kNumerical, "CHOLMOD solve failed");
    }
    const double* dy = static_cast<const double*>(step->x);
    for (Index j = 0; j < n; ++j) y[j] += dy[j];
    cholmod_l_free_dense(&step, cc);
  }
  double rss = 0;
  for (Index i = 0; i < m; ++i) {
    const double sw = rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]);
    double r = sw * rows.rhs[i];
    for (Index e = p[i]; e < p[i + 1]; ++e) r -= mx[e] * y[ri[e]];
    rss += r * r;
  }
  solution.weighted_rss = rss;
  solution.solve_seconds = seconds_since(t0);
  for (Index j = 0; j < n; ++j) solution.x[j] = y[j] * scale[j];
  return solution;
}

}  // namespace macrocal
