// Internal to the sparse solver (sparse_least_squares.cc): a CHOLMOD
// session, the fill-reducing ordering on the compressed column graph, the
// selected covariance entries from a factor, and the process settings the
// solve uses (huge pages, serial OpenMP regions). Not installed.
#ifndef MACROCAL_SOLVER_CHOLMOD_SUPPORT_H_
#define MACROCAL_SOLVER_CHOLMOD_SUPPORT_H_

#include <cholmod.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "macrocal/sparse_least_squares.h"
#include "macrocal/status.h"

namespace macrocal::solver_internal {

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

}  // namespace macrocal::solver_internal

namespace macrocal {

// What a SymbolicReuse keeps: the session its factor was made in, the
// factor (symbolic, or numeric from the last solve: refactorised in place),
// and the pattern it was analysed for (M's column pointers and row indices,
// compared exactly: a supernodal refactorisation needs the same pattern).
struct SymbolicReuse::State {
  solver_internal::CholmodSession session;
  cholmod_factor* factor = nullptr;
  SuiteSparse_long rows = 0;  // M's rows: the unknowns
  std::vector<SuiteSparse_long> column_start, row_index;
  double factor_nonzeros = 0;
  std::string ordering_name;
  int reuses = 0;
  bool Matches(const cholmod_sparse& mt) const {
    if (factor == nullptr || static_cast<SuiteSparse_long>(mt.nrow) != rows ||
        mt.ncol + 1 != column_start.size()) {
      return false;
    }
    const auto* p = static_cast<const SuiteSparse_long*>(mt.p);
    const auto* i = static_cast<const SuiteSparse_long*>(mt.i);
    return std::equal(column_start.begin(), column_start.end(), p) &&
           static_cast<size_t>(p[mt.ncol]) == row_index.size() &&
           std::equal(row_index.begin(), row_index.end(), i);
  }
  // Keeps `f`, analysed for `mt`'s pattern (or nothing: f null).
  void Keep(cholmod_factor* f, const cholmod_sparse* mt = nullptr) {
    if (factor != nullptr) cholmod_l_free_factor(&factor, session.get());
    factor = f;
    std::vector<SuiteSparse_long>().swap(column_start);
    std::vector<SuiteSparse_long>().swap(row_index);
    rows = 0;
    if (f == nullptr || mt == nullptr) return;
    const auto* p = static_cast<const SuiteSparse_long*>(mt->p);
    const auto* i = static_cast<const SuiteSparse_long*>(mt->i);
    rows = static_cast<SuiteSparse_long>(mt->nrow);
    column_start.assign(p, p + mt->ncol + 1);
    row_index.assign(i, i + p[mt->ncol]);
  }
  ~State() { Keep(nullptr); }
};

}  // namespace macrocal

namespace macrocal::solver_internal {

// CHOLMOD's name of an ordering method (CHOLMOD_AMD: "AMD").
const char* OrderingName(int ordering);

// Bytes of memory the system can give this process now without swapping
// (Linux: MemAvailable of /proc/meminfo, or less if a cgroup v2 limit binds
// first; elsewhere the physical memory).
double AvailableMemoryBytes();

// Wraps SuiteSparse's allocation functions (process-wide) once, before the
// first solve, so that large blocks get transparent huge pages.
void UseHugePagesForLargeBlocks();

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

// A fill-reducing ordering of the columns of A for AᵀA by METIS nested
// dissection on the compressed column graph (nested_dissection.cc); false
// when METIS cannot be used and CHOLMOD's own orderings should be.
bool CompressedNestedDissection(const cholmod_sparse& mt,
                                std::vector<Index>* perm, Index* num_groups);

// The symbolic analysis of M Mᵀ for M's first `columns` columns (M = mt,
// unknowns × rows) with its fill-reducing ordering (fill_ordering.cc):
// the caller's ranks (options.column_rank), nested dissection on the
// compressed column graph from options.nested_dissection_min_columns
// unknowns, or AMD below. Names the ordering in `ordering_name`.
cholmod_factor* AnalyseWithOrdering(const cholmod_sparse& mt, Index columns,
                                    const LeastSquaresOptions& options,
                                    cholmod_common* cc,
                                    std::string* ordering_name);

// Pivot (as a fraction of the unit diagonal) of every column of L, indexed
// by the original (unpermuted) column.
std::vector<double> RelativePivots(const cholmod_factor* factor);

// Why the covariance is skipped: the factor is larger than the limit.
std::string FactorTooLargeForCovariance(double nonzeros, double limit);

// Entries of C = D N⁻¹ D, N = L Lᵀ the factorised scaled normal matrix
// (sparse_covariance.cc). The factor is spent: a supernodal one holds the
// selected inverse afterwards, a simplicial one may have been converted.
Status ComputeCovariance(const CovarianceRequest& request,
                         const std::vector<double>& scale,
                         cholmod_factor* factor, cholmod_common* cc,
                         CovarianceResult* out);

}  // namespace macrocal::solver_internal

#endif  // MACROCAL_SOLVER_CHOLMOD_SUPPORT_H_
