#include "macrocal/sparse_least_squares.h"

#include <cholmod.h>
#include <dlfcn.h>
#include <metis.h>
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

// --- Transparent huge pages for CHOLMOD's large blocks ----------------------
//
// CHOLMOD writes its large blocks (the factor, the permuted copies of the
// system) right after allocating them, so a large solve spends much of its
// time in page faults (huge_pages.h). The allocator stays malloc; only the
// advice is added.

#if defined(SUITESPARSE_MAIN_VERSION) && SUITESPARSE_MAIN_VERSION < 7
void* (*previous_malloc)(size_t) = nullptr;
void* (*previous_calloc)(size_t, size_t) = nullptr;
void* (*previous_realloc)(void*, size_t) = nullptr;

void* AdvisedMalloc(size_t bytes) {
  void* p = previous_malloc(bytes);
  AdviseHugePages(p, bytes);
  return p;
}
void* AdvisedCalloc(size_t count, size_t size) {
  void* p = previous_calloc(count, size);
  size_t bytes = 0;
  if (!__builtin_mul_overflow(count, size, &bytes)) AdviseHugePages(p, bytes);
  return p;
}
void* AdvisedRealloc(void* old, size_t bytes) {
  void* p = previous_realloc(old, bytes);
  AdviseHugePages(p, bytes);
  return p;
}
#endif

// Wraps SuiteSparse's allocation functions (process-wide) once, before the
// first solve; free is untouched, so blocks from before stay valid.
void UseHugePagesForLargeBlocks() {
#if defined(SUITESPARSE_MAIN_VERSION) && SUITESPARSE_MAIN_VERSION < 7
  static std::once_flag once;
  std::call_once(once, [] {
    previous_malloc = SuiteSparse_config.malloc_func;
    previous_calloc = SuiteSparse_config.calloc_func;
    previous_realloc = SuiteSparse_config.realloc_func;
    if (previous_malloc == nullptr || previous_calloc == nullptr ||
        previous_realloc == nullptr) {
      return;
    }
    SuiteSparse_config.malloc_func = AdvisedMalloc;
    SuiteSparse_config.calloc_func = AdvisedCalloc;
    SuiteSparse_config.realloc_func = AdvisedRealloc;
  });
#endif
}

// --- CHOLMOD's own OpenMP loops ---------------------------------------------
//
// CHOLMOD runs some supernodal loops (clearing and assembling a supernode)
// with a fixed team of CHOLMOD_OMP_NUM_THREADS threads (4 in Debian's
// build). With fewer cores than that the teams oversubscribe the machine, and
// tens of thousands of small parallel regions cost more than they save
// (about a third of the factorisation time on two cores). There this thread's
// parallel regions are made inactive for the solve, so CHOLMOD's loops run
// serially; a pthreads or serial BLAS, where the flops are, is unaffected.
// The OpenMP runtime is looked up, not linked: a CHOLMOD without OpenMP has
// none, and then nothing changes.
class SerialOpenMpRegions {
 public:
  SerialOpenMpRegions() {
    if (std::thread::hardware_concurrency() >= CHOLMOD_OMP_NUM_THREADS) return;
    auto get = reinterpret_cast<int (*)()>(
        dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
    auto set = reinterpret_cast<void (*)(int)>(
        dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
    if (get == nullptr || set == nullptr) return;
    saved_ = get();
    set_ = set;
    set_(0);  // max-active-levels is per thread (OpenMP ≥ 5.0)
  }
  ~SerialOpenMpRegions() {
    if (set_ != nullptr) set_(saved_);
  }
  SerialOpenMpRegions(const SerialOpenMpRegions&) = delete;
  SerialOpenMpRegions& operator=(const SerialOpenMpRegions&) = delete;

 private:
  void (*set_)(int) = nullptr;
  int saved_ = 0;
};

// --- Fill-reducing ordering on the compressed column graph ------------------

// SplitMix64's finaliser: a well-mixed 64-bit fingerprint of v.
uint64_t Mix(uint64_t v) {
  v += 0x9E3779B97F4A7C15ull;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ull;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBull;
  return v ^ (v >> 31);
}

// A fill-reducing ordering of the columns of A for AᵀA, from METIS nested
// dissection on the graph whose vertices are groups of columns with
// identical row patterns (in calibration a device-role's bias and gain):
// such columns are indistinguishable in AᵀA, so the compressed graph orders
// them together, at a fraction of the cost of the full one. Each vertex is
// weighted by its group's size.
//
// mt is Aᵀ (column i = row i of A). On success fills *perm (perm[k] = the
// column eliminated k-th) and *num_groups; returns false if the graph does
// not fit METIS's index type or METIS fails, and the caller falls back to
// CHOLMOD's own orderings.
bool CompressedNestedDissection(const cholmod_sparse& mt,
                                std::vector<Index>* perm, Index* num_groups) {
  const Index n = static_cast<Index>(mt.nrow);
  const Index m = static_cast<Index>(mt.ncol);
  const Index* p = static_cast<const Index*>(mt.p);
  const Index* ri = static_cast<const Index*>(mt.i);
  constexpr Index kIdxMax = std::numeric_limits<idx_t>::max();
  if (n > kIdxMax) return false;

  // Group columns by their row sets: a count and two independent 64-bit
  // fingerprints (sums over the rows, so order does not matter). Two
  // different sets agreeing on all three is a ~2⁻¹²⁸ event, and would cost
  // only fill, never correctness: any permutation gives the same solution.
  std::vector<Index> count(n, 0);
  std::vector<uint64_t> h1(n, 0);
  std::vector<uint64_t> h2(n, 0);
  for (Index i = 0; i < m; ++i) {
    const uint64_t a = Mix(static_cast<uint64_t>(i));
    const uint64_t b = Mix(a ^ 0x5851F42D4C957F2Dull);
    for (Index e = p[i]; e < p[i + 1]; ++e) {
      ++count[ri[e]];
      h1[ri[e]] += a;
      h2[ri[e]] += b;
    }
  }
  std::vector<Index> order(n);
  std::iota(order.begin(), order.end(), Index{0});
  std::sort(order.begin(), order.end(), [&](Index x, Index y) {
    return std::tie(count[x], h1[x], h2[x], x) <
           std::tie(count[y], h1[y], h2[y], y);
  });
  std::vector<Index> group(n);
  Index ng = 0;
  for (Index k = 0; k < n; ++k) {
    const Index j = order[k];
    const Index prev = k > 0 ? order[k - 1] : 0;
    if (k == 0 || count[j] != count[prev] || h1[j] != h1[prev] ||
        h2[j] != h2[prev]) {
      ++ng;
    }
    group[j] = ng - 1;
  }
  // Number the groups by their first column, keeping the caller's locality
  // (METIS's matching visits vertices in this order).
  {
    std::vector<Index> renumber(ng, -1);
    Index next = 0;
    for (Index j = 0; j < n; ++j) {
      Index& g = renumber[group[j]];
      if (g < 0) g = next++;
      group[j] = g;
    }
  }
  std::vector<Index>().swap(order);
  std::vector<uint64_t>().swap(h1);
  std::vector<uint64_t>().swap(h2);

  // The group graph: two groups are adjacent when a row touches both. One
  // pass counts, one fills (row by row, so memory is read in order), then
  // each group's list is deduplicated in place.
  std::vector<Index> in_row;
  auto groups_of_row = [&](Index i) {
    in_row.clear();
    for (Index e = p[i]; e < p[i + 1]; ++e) {
      const Index g = group[ri[e]];
      if (std::find(in_row.begin(), in_row.end(), g) == in_row.end()) {
        in_row.push_back(g);
      }
    }
  };
  std::vector<Index> start(ng + 1, 0);
  for (Index i = 0; i < m; ++i) {
    groups_of_row(i);
    const Index k = static_cast<Index>(in_row.size());
    for (Index g : in_row) start[g + 1] += k - 1;
  }
  for (Index g = 0; g < ng; ++g) start[g + 1] += start[g];
  std::vector<idx_t> adjacency(start[ng]);
  {
    std::vector<Index> at(start.begin(), start.end() - 1);
    for (Index i = 0; i < m; ++i) {
      groups_of_row(i);
      for (Index g : in_row) {
        for (Index h : in_row) {
          if (h != g) adjacency[at[g]++] = static_cast<idx_t>(h);
        }
      }
    }
  }
  std::vector<idx_t> xadj(ng + 1, 0);
  {
    std::vector<Index> mark(ng, -1);
    Index kept = 0;
    for (Index g = 0; g < ng; ++g) {
      mark[g] = g;
      for (Index e = start[g]; e < start[g + 1]; ++e) {
        const idx_t h = adjacency[e];
        if (mark[h] != g) {
          mark[h] = g;
          adjacency[kept++] = h;
        }
      }
      if (kept > kIdxMax) return false;
      xadj[g + 1] = static_cast<idx_t>(kept);
    }
    adjacency.resize(kept);
  }

  std::vector<idx_t> weight(ng, 0);
  for (Index j = 0; j < n; ++j) ++weight[group[j]];
  std::vector<idx_t> metis_perm(ng);
  if (xadj[ng] == 0) {
    // No edges (METIS rejects such graphs): no order causes fill.
    std::iota(metis_perm.begin(), metis_perm.end(), idx_t{0});
  } else {
    idx_t nvtxs = static_cast<idx_t>(ng);
    std::vector<idx_t> metis_iperm(ng);
    idx_t metis_options[METIS_NOPTIONS];
    METIS_SetDefaultOptions(metis_options);
    if (METIS_NodeND(&nvtxs, xadj.data(), adjacency.data(), weight.data(),
                     metis_options, metis_perm.data(),
                     metis_iperm.data()) != METIS_OK) {
      return false;
    }
  }

  // Expand: the groups in METIS's order, each group's columns in turn.
  std::vector<Index> first(ng + 1, 0);
  for (Index j = 0; j < n; ++j) ++first[group[j] + 1];
  for (Index g = 0; g < ng; ++g) first[g + 1] += first[g];
  std::vector<Index> members(n);
  {
    std::vector<Index> at(first.begin(), first.end() - 1);
    for (Index j = 0; j < n; ++j) members[at[group[j]]++] = j;
  }
  perm->clear();
  perm->reserve(n);
  for (Index k = 0; k < ng; ++k) {
    const Index g = metis_perm[k];
    perm->insert(perm->end(), members.begin() + first[g],
                 members.begin() + first[g + 1]);
  }
  *num_groups = ng;
  return true;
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
  if (!cholmod_l_change_factor(CHOLMOD_REAL, /*to_ll=*/1, /*to_super=*/0,
                               /*to_packed=*/1, /*to_monotonic=*/1, factor,
                               cc)) {
    return Status(StatusCode::kNumerical,
                  "CHOLMOD could not convert the factor (out of memory?)");
  }
  std::vector<double> z;
  if (!SelectedInverse(*factor, &z)) {
    out->skipped_because =
        "internal: the factor's pattern is not closed under elimination";
    return Status::Ok();
  }
  const Index* perm = static_cast<const Index*>(factor->Perm);
  std::vector<Index> where(static_cast<size_t>(n));
  for (Index k = 0; k < n; ++k) where[perm[k]] = k;
  out->variance.resize(static_cast<size_t>(n));
  for (Index j = 0; j < n; ++j) {
    out->variance[j] =
        SelectedEntry(*factor, z, where[j], where[j]) * scale[j] * scale[j];
  }
  out->block.clear();
  for (const auto& block : request.blocks) {
    const size_t size = block.size();
    std::vector<double> c(size * size);
    for (size_t a = 0; a < size; ++a) {
      for (size_t b = 0; b < size; ++b) {
        const int32_t ja = block[a], jb = block[b];
        c[a * size + b] = SelectedEntry(*factor, z, where[ja], where[jb]) *
                          scale[ja] * scale[jb];
      }
    }
    out->block.push_back(std::move(c));
  }
  out->computed = true;
  return Status::Ok();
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

  UseHugePagesForLargeBlocks();
  const SerialOpenMpRegions serial_cholmod_loops;
  CholmodSession session;
  cholmod_common* cc = session.get();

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
  // Fill-reducing ordering: AMD for small problems, where it is cheap and
  // good; nested dissection on the compressed column graph for large ones
  // (on geometric networks its factor is far smaller, and one ordering
  // instead of CHOLMOD trying several halves the analysis). The analysis
  // sees only the pattern (a view of mt without values), so the copies
  // CHOLMOD makes of it carry no values either.
  Clock::time_point t0 = Clock::now();
  std::string ordering_name;
  auto analyse = [&](Index columns) -> cholmod_factor* {
    cholmod_sparse pattern = *mt;
    pattern.ncol = static_cast<size_t>(columns);
    pattern.xtype = CHOLMOD_PATTERN;
    pattern.x = nullptr;
    if (n >= options.nested_dissection_min_columns) {
      std::vector<Index> perm;
      Index groups = 0;
      if (CompressedNestedDissection(pattern, &perm, &groups)) {
        cc->nmethods = 1;
        cc->method[0].ordering = CHOLMOD_GIVEN;
        ordering_name = "METIS on " + std::to_string(groups) + " column groups";
        return cholmod_l_analyze_p(&pattern, perm.data(), nullptr, 0, cc);
      }
      cc->nmethods = 2;
      cc->method[0].ordering = CHOLMOD_AMD;
      cc->method[1].ordering = CHOLMOD_METIS;
      return cholmod_l_analyze(&pattern, cc);
    }
    cc->nmethods = 1;
    cc->method[0].ordering = CHOLMOD_AMD;
    return cholmod_l_analyze(&pattern, cc);
  };
  // The covariance blocks enlarge the factor's pattern: analyse without them
  // first, and add them only when the covariance will be computed.
  cholmod_factor* factor = analyse(m);
  bool with_covariance = options.covariance != nullptr;
  if (factor != nullptr && with_covariance &&
      cc->lnz > options.covariance->max_factor_nonzeros) {
    solution.covariance.skipped_because = FactorTooLargeForCovariance(
        cc->lnz, options.covariance->max_factor_nonzeros);
    with_covariance = false;
  } else if (factor != nullptr && with_covariance && extra > 0) {
    cholmod_l_free_factor(&factor, cc);
    factor = analyse(m + extra);
  }
  mt->ncol = static_cast<size_t>(with_covariance ? m + extra : m);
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
