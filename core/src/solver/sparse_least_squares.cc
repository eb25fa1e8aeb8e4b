#include "macrocal/sparse_least_squares.h"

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

#include "huge_pages.h"
#include "macrocal/number_format.h"
#include "selected_inverse.h"
#include "solver/cholmod_support.h"
#include "solver/conjugate_gradients.h"
#include "solver/solver_choice.h"

namespace macrocal {

using solver_internal::AnalyseWithOrdering;
using solver_internal::Choice;
using solver_internal::CholmodSession;
using solver_internal::ChooseSolver;
using solver_internal::ComputeCovariance;
using solver_internal::FactorTooLargeForCovariance;
using solver_internal::Index;
using solver_internal::OrderingName;
using solver_internal::RelativePivots;
using solver_internal::SerialOpenMpRegions;
using solver_internal::UseHugePagesForLargeBlocks;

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
  // Squares near the ends of the double range lose the norm (w a² under- or
  // overflows): those columns are summed again relative to their largest
  // entry, so the norm is right for data and weights of any scale.
  constexpr double kSafeLow = 1e-280, kSafeHigh = 1e280;
  std::vector<double> largest;
  for (int32_t c = 0; c < rows.num_columns; ++c) {
    if (norm2[c] < kSafeLow || !(norm2[c] <= kSafeHigh)) {
      largest.assign(rows.num_columns, 0.0);
      break;
    }
  }
  if (!largest.empty()) {
    std::vector<uint8_t> redo(rows.num_columns, 0);
    for (int32_t c = 0; c < rows.num_columns; ++c) {
      redo[c] = norm2[c] < kSafeLow || !(norm2[c] <= kSafeHigh);
    }
    for (int pass = 0; pass < 2; ++pass) {
      for (int64_t i = 0; i < rows.num_rows; ++i) {
        const double root =
            rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]);
        for (int k = 0; k < rows.width; ++k) {
          const int32_t c = rows.column[i * rows.width + k];
          if (c < 0 || !redo[c]) continue;
          const double a = std::abs(rows.value[i * rows.width + k]) * root;
          if (pass == 0) {
            largest[c] = std::max(largest[c], a);
          } else if (largest[c] > 0) {
            const double t = a / largest[c];
            norm2[c] += t * t;
          }
        }
      }
      if (pass == 0) {
        for (int32_t c = 0; c < rows.num_columns; ++c) {
          if (redo[c]) norm2[c] = 0;
        }
      }
    }
    std::vector<double> norm(rows.num_columns);
    for (int32_t c = 0; c < rows.num_columns; ++c) {
      norm[c] =
          redo[c] ? largest[c] * std::sqrt(norm2[c]) : std::sqrt(norm2[c]);
    }
    return norm;
  }
  for (double& v : norm2) v = std::sqrt(v);
  return norm2;
}

SymbolicReuse::SymbolicReuse() : state_(std::make_unique<State>()) {}
SymbolicReuse::~SymbolicReuse() = default;
int SymbolicReuse::reuses() const { return state_->reuses; }
void SymbolicReuse::Release() { state_->Keep(nullptr); }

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
    if (!std::isfinite(norm[j])) {
      return Status(StatusCode::kNumerical,
                    "the least-squares system has coefficients or weights "
                    "that are not finite numbers (unknown " +
                        std::to_string(j) +
                        "): the data span a range the solver cannot "
                        "represent");
    }
    if (!(norm[j] > 0)) {
      return Status(StatusCode::kNumerical,
                    "internal: unknown " + std::to_string(j) +
                        " of the least-squares system appears in no "
                        "observation (the caller must remove it)");
    }
    scale[j] = 1.0 / norm[j];
  }
  const Choice choice = ChooseSolver(rows, options);
  if (choice.solver == LinearSolver::kIterative) {
    Result<LeastSquaresSolution> iterative =
        solver_internal::SolveByConjugateGradients(rows, norm, options,
                                                   choice.preconditioner);
    if (iterative.ok()) iterative->backend_reason = choice.reason;
    return iterative;
  }
  solution.backend_reason = choice.reason;

  UseHugePagesForLargeBlocks();
  const SerialOpenMpRegions serial_cholmod_loops;
  SymbolicReuse::State* reuse =
      options.symbolic_reuse != nullptr && options.covariance == nullptr
          ? options.symbolic_reuse->state()
          : nullptr;
  CholmodSession local_session;
  cholmod_common* cc =
      reuse != nullptr ? reuse->session.get() : local_session.get();

  // M = (A D)ᵀ √W, an n × m matrix whose column i is row i of A. For a
  // covariance request, every block adds a column of explicit zeros: it
  // changes no value of M Mᵀ but puts the block into the factor's pattern,
  // where the selected inversion computes it.
  std::vector<std::vector<Index>> block_columns;
  if (options.covariance != nullptr) {
    for (const auto& block : options.covariance->blocks) {
      std::vector<Index> cols(block.begin(), block.end());
      std::sort(cols.begin(), cols.end());
      cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
      if (cols.size() >= 2) block_columns.push_back(std::move(cols));
    }
  }
  Index nnz = 0;
  for (Index i = 0; i < m * width; ++i) nnz += rows.column[i] >= 0;
  for (const auto& cols : block_columns) nnz += static_cast<Index>(cols.size());
  const Index extra = static_cast<Index>(block_columns.size());
  cholmod_sparse* mt = cholmod_l_allocate_sparse(
      static_cast<size_t>(n), static_cast<size_t>(m + extra),
      static_cast<size_t>(nnz),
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
    for (Index b = 0; b < extra; ++b) {
      p[m + b] = at;
      for (Index c : block_columns[b]) {
        ri[at] = c;
        x[at] = 0.0;
        ++at;
      }
    }
    p[m + extra] = at;
  }
  // (mt->ncol may be narrowed below; it is freed at its allocated width.)
  auto free_sparse =
      [cc, width = static_cast<size_t>(m + extra)](cholmod_sparse* s) {
        s->ncol = width;
        cholmod_l_free_sparse(&s, cc);
      };
  std::unique_ptr<cholmod_sparse, decltype(free_sparse)> mt_owner(mt,
                                                                  free_sparse);

  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point t0 = Clock::now();
  std::string ordering_name;
  auto analyse = [&](Index columns) {
    return AnalyseWithOrdering(*mt, columns, options, cc, &ordering_name);
  };
  // The covariance blocks enlarge the factor's pattern: analyse with them,
  // and again without them when the covariance is skipped.
  bool with_covariance = options.covariance != nullptr;
  cholmod_factor* factor = nullptr;
  const bool reused = reuse != nullptr && reuse->Matches(*mt);
  if (reused) {
    factor = reuse->factor;
    ordering_name = reuse->ordering_name;
    cc->lnz = reuse->factor_nonzeros;
    ++reuse->reuses;
  } else {
    factor = analyse(with_covariance ? m + extra : m);
  }
  if (factor != nullptr && with_covariance &&
      cc->lnz > options.covariance->max_factor_nonzeros) {
    solution.covariance.skipped_because = FactorTooLargeForCovariance(
        cc->lnz, options.covariance->max_factor_nonzeros);
    with_covariance = false;
    if (extra > 0) {
      cholmod_l_free_factor(&factor, cc);
      factor = analyse(m);
    }
  }
  mt->ncol = static_cast<size_t>(with_covariance ? m + extra : m);
  solution.analyse_seconds = seconds_since(t0);
  if (factor == nullptr) {
    return Status(StatusCode::kNumerical, "CHOLMOD analysis failed (status " +
                                              std::to_string(cc->status) +
                                              ", out of memory?)");
  }
  auto free_factor = [cc](cholmod_factor* f) { cholmod_l_free_factor(&f, cc); };
  // A kept analysis belongs to the SymbolicReuse; one made here is kept
  // there, or freed on return.
  std::unique_ptr<cholmod_factor, decltype(free_factor)> factor_owner(
      reuse != nullptr ? nullptr : factor, free_factor);
  if (reuse != nullptr && !reused) {
    reuse->Keep(factor, mt);
    reuse->factor_nonzeros = cc->lnz;
    reuse->ordering_name = ordering_name;
  }
  // The numeric factor's values (a supernodal factor stores its supernodes
  // as dense blocks, xsize ≥ lnz) must fit in memory: past it the system
  // kills the process rather than refusing an allocation.
  const double factor_bytes =
      std::max(cc->lnz, static_cast<double>(factor->xsize)) * sizeof(double);
  const double limit = options.max_factor_bytes > 0
                           ? options.max_factor_bytes
                           : solver_internal::AvailableMemoryBytes();
  // A kept factor that holds values already has its memory.
  const bool allocated = reused && factor->xtype != CHOLMOD_PATTERN;
  if (!allocated && limit > 0 && factor_bytes > limit) {
    const auto gib = [](double bytes) {
      return FormatSignificant(bytes / (1024.0 * 1024 * 1024), 3) + " GiB";
    };
    return Status(StatusCode::kNumerical,
                  "the direct solver's Cholesky factor would need " +
                      gib(factor_bytes) + " (" + FormatSignificant(cc->lnz, 3) +
                      " entries) and " +
                      (options.max_factor_bytes > 0
                           ? "the limit (max_factor_bytes) is " + gib(limit)
                           : gib(limit) + " of memory is available") +
                      ": use the iterative solver (--solver iterative), "
                      "whose memory grows linearly");
  }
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
  if (n >= options.nested_dissection_min_columns) {
    const Index* perm = static_cast<const Index*>(factor->Perm);
    solution.elimination_order.assign(perm, perm + n);
  }
  const std::vector<double> pivot = RelativePivots(factor);
  for (Index j = 0; j < n; ++j) {
    if (!(pivot[j] > options.pivot_tolerance)) {
      solution.dependent.push_back(static_cast<int32_t>(j));
    }
  }
  solution.backend =
      std::string("CHOLMOD ") +
      (factor->is_super ? "supernodal" : "simplicial") +
      (factor->is_ll ? " LLt" : " LDLt") + ", ordering " +
      (ordering_name.empty() ? OrderingName(factor->ordering) : ordering_name);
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
  if (with_covariance) {
    t0 = Clock::now();
    if (Status s = ComputeCovariance(*options.covariance, scale, factor, cc,
                                     &solution.covariance);
        !s.ok()) {
      return s;
    }
    solution.covariance.seconds = seconds_since(t0);
  }
  return solution;
}

}  // namespace macrocal
