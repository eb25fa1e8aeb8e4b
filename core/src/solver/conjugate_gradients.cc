#include "solver/conjugate_gradients.h"

#include <HYPRE.h>
#include <HYPRE_parcsr_ls.h>
#include <_hypre_parcsr_ls.h>
#include <_hypre_parcsr_mv.h>
#include <mpi.h>

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <type_traits>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include "macrocal/number_format.h"
#include "solver/column_functions.h"
#include "solver/normal_matrix.h"

namespace macrocal::solver_internal {

namespace {

static_assert(std::is_same_v<HYPRE_Int, int32_t>,
              "hypre is expected with 32-bit HYPRE_Int (Debian's build)");

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Open MPI keeps buffers of its plugins to the end of the process (and
// unloads the plugins first): under the leak checker, what its start and
// end allocate is not ours to report.
class PauseLeakCheck {
 public:
#if defined(__SANITIZE_ADDRESS__)
  PauseLeakCheck() { __lsan_disable(); }
  ~PauseLeakCheck() { __lsan_enable(); }
#else
  PauseLeakCheck() = default;
#endif
  PauseLeakCheck(const PauseLeakCheck&) = delete;
  PauseLeakCheck& operator=(const PauseLeakCheck&) = delete;
};

// MPI (and hypre) are started once per process, on first use, unless the
// program started MPI itself; what this starts it also ends at exit.
void EnsureMpi() {
  static const bool started = [] {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (!initialised) {
      int provided = 0;
      {
        [[maybe_unused]] const PauseLeakCheck pause;
        MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      }
      HYPRE_Init();
      std::atexit([] {
        int finalised = 0;
        MPI_Finalized(&finalised);
        if (!finalised) {
          [[maybe_unused]] const PauseLeakCheck pause;
          HYPRE_Finalize();
          MPI_Finalize();
        }
      });
    } else {
      HYPRE_Init();
    }
    return true;
  }();
  (void)started;
}

struct HypreDeleter {
  void operator()(hypre_ParCSRMatrix* m) const { hypre_ParCSRMatrixDestroy(m); }
  void operator()(hypre_ParVector* v) const { hypre_ParVectorDestroy(v); }
};

// The transformed normal matrix in compressed rows, in storage the caller
// allocates once its size is known.
struct CsrView {
  int32_t* row = nullptr;  // n + 1
  int32_t* column = nullptr;
  double* value = nullptr;
};
using Allocate = std::function<Result<CsrView>(int64_t nnz)>;

// Builds N and g in the transformed variables, with the group signs applied;
// returns the signs per group.
Result<std::vector<double>> BuildTransformedSystem(
    const SparseRows& rows, const ColumnFunctions& functions,
    const Allocate& allocate, CsrView* out, std::vector<double>* g) {
  const int32_t n = rows.num_columns;
  const int64_t m = rows.num_rows;
  const int threads =
      static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  {
    std::vector<double> coefficient = TransformedCoefficients(rows, functions);
    std::vector<double> rhs(m);
    for (int64_t i = 0; i < m; ++i) {
      rhs[i] =
          rows.rhs[i] * (rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]));
    }
    const RowSystem system{
        m, n, rows.width, rows.column.data(), coefficient.data(), rhs.data()};
    const NormalMatrixBuilder builder(system, threads);
    const std::vector<int64_t> size = builder.RowSizes();
    std::vector<int64_t> row_start(static_cast<size_t>(n) + 1, 0);
    for (int32_t c = 0; c < n; ++c) row_start[c + 1] = row_start[c] + size[c];
    const int64_t nnz = row_start.back();
    if (nnz > std::numeric_limits<int32_t>::max()) {
      return Status(StatusCode::kNumerical,
                    "the normal matrix has " + std::to_string(nnz) +
                        " entries, more than 32-bit indices address on one "
                        "process");
    }
    Result<CsrView> view = allocate(nnz);
    if (!view.ok()) return view.status();
    *out = *view;
    for (int32_t c = 0; c <= n; ++c) {
      out->row[c] = static_cast<int32_t>(row_start[c]);
    }
    builder.Fill(row_start.data(), out->column, out->value);
    *g = builder.Rhs();
  }
  // Group signs: a breadth-first walk over the couplings of the groups'
  // first functions, choosing each new group's sign so that its coupling to
  // the group it was reached from is negative.
  std::vector<double> sign(functions.num_groups, 0.0);
  std::deque<int32_t> queue;
  for (int32_t seed = 0; seed < functions.num_groups; ++seed) {
    if (sign[seed] != 0) continue;
    sign[seed] = 1;
    queue.push_back(seed);
    while (!queue.empty()) {
      const int32_t grp = queue.front();
      queue.pop_front();
      const int32_t c = functions.first[grp];
      if (c < 0) continue;
      for (int32_t e = out->row[c]; e < out->row[c + 1]; ++e) {
        const int32_t d = out->column[e];
        const int32_t h = functions.group[d];
        if (h == grp || functions.first[h] != d || sign[h] != 0 ||
            out->value[e] == 0) {
          continue;
        }
        sign[h] = out->value[e] > 0 ? -sign[grp] : sign[grp];
        queue.push_back(h);
      }
    }
  }
  for (int32_t c = 0; c < n; ++c) {
    const double s = sign[functions.group[c]];
    (*g)[c] *= s;
    for (int32_t e = out->row[c]; e < out->row[c + 1]; ++e) {
      out->value[e] *= s * sign[functions.group[out->column[e]]];
    }
  }
  return sign;
}

struct IterationOutcome {
  int iterations = 0;
  double relative_residual = 0;
  std::string description;
  // The rank check: transformed unknowns whose value depends on the start.
  std::vector<int32_t> start_dependent;
};

// The rank check. Conjugate gradients on a singular (consistent) system
// still converge, but leave the null-space part of the start, moved by the
// preconditioner, in the answer. A second solve from a pseudo-random start
// (entries in [−1, 1], in the whitened variables whose scale is 1) agrees
// with the first on every unknown the data determine, to about the
// tolerance times the condition; unknowns that differ by more than
// kStartDependence are moved by an invisible direction.
constexpr double kStartDependence = 1e-3;

double StartValue(int32_t c) {
  uint64_t x = static_cast<uint64_t>(c) * 0x9e3779b97f4a7c15ULL + 1;
  x = (x ^ (x >> 31)) * 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 29;
  return static_cast<double>(x >> 11) * 0x1.0p-52 - 1.0;
}

std::vector<int32_t> StartDependent(const double* first, const double* second,
                                    int32_t n) {
  std::vector<int32_t> out;
  for (int32_t c = 0; c < n; ++c) {
    if (!(std::abs(first[c] - second[c]) <= kStartDependence)) {
      out.push_back(c);
    }
  }
  return out;
}

// hypre: PCG with one V-cycle of BoomerAMG per iteration. PMIS coarsening
// with one level of aggressive coarsening (multipass interpolation there),
// extended+i interpolation below, hybrid symmetric Gauss–Seidel, the
// unknown-based variant over the functions.
Result<IterationOutcome> RunAmgPcg(const SparseRows& rows,
                                   const ColumnFunctions& functions,
                                   const LeastSquaresOptions& options,
                                   std::vector<double>* z,
                                   LeastSquaresSolution* solution) {
  const int32_t n = rows.num_columns;
  Clock::time_point t0 = Clock::now();
  EnsureMpi();
  const MPI_Comm comm = MPI_COMM_SELF;
  HYPRE_BigInt starts[2] = {0, n};
  std::unique_ptr<hypre_ParCSRMatrix, HypreDeleter> matrix;
  const Allocate allocate = [&](int64_t nnz) -> Result<CsrView> {
    matrix.reset(hypre_ParCSRMatrixCreate(comm, n, n, starts, starts, 0,
                                          static_cast<HYPRE_Int>(nnz), 0));
    hypre_ParCSRMatrixInitialize(matrix.get());
    hypre_CSRMatrix* diag = hypre_ParCSRMatrixDiag(matrix.get());
    return CsrView{hypre_CSRMatrixI(diag), hypre_CSRMatrixJ(diag),
                   hypre_CSRMatrixData(diag)};
  };
  CsrView view;
  std::vector<double> g;
  Result<std::vector<double>> sign =
      BuildTransformedSystem(rows, functions, allocate, &view, &g);
  if (!sign.ok()) return sign.status();
  hypre_ParCSRMatrixSetNumNonzeros(matrix.get());
  hypre_MatvecCommPkgCreate(matrix.get());
  std::unique_ptr<hypre_ParVector, HypreDeleter> b(
      hypre_ParVectorCreate(comm, n, starts));
  std::unique_ptr<hypre_ParVector, HypreDeleter> x(
      hypre_ParVectorCreate(comm, n, starts));
  hypre_ParVectorInitialize(b.get());
  hypre_ParVectorInitialize(x.get());
  double* bd = hypre_VectorData(hypre_ParVectorLocalVector(b.get()));
  double* xd = hypre_VectorData(hypre_ParVectorLocalVector(x.get()));
  for (int32_t c = 0; c < n; ++c) {
    bd[c] = g[c];
    xd[c] = 0;
  }
  std::vector<double>().swap(g);
  solution->analyse_seconds = SecondsSince(t0);

  t0 = Clock::now();
  HYPRE_Solver pcg = nullptr, amg = nullptr;
  HYPRE_ParCSRPCGCreate(comm, &pcg);
  HYPRE_BoomerAMGCreate(&amg);
  HYPRE_PCGSetTol(pcg, options.iterative_tolerance);
  HYPRE_PCGSetMaxIter(pcg, options.iterative_max_iterations);
  HYPRE_PCGSetTwoNorm(pcg, 1);
  HYPRE_PCGSetPrintLevel(pcg, 0);
  HYPRE_BoomerAMGSetPrintLevel(amg, 0);
  HYPRE_BoomerAMGSetCoarsenType(amg, 8);
  HYPRE_BoomerAMGSetAggNumLevels(amg, 1);
  HYPRE_BoomerAMGSetAggInterpType(amg, 4);
  HYPRE_BoomerAMGSetInterpType(amg, 6);
  HYPRE_BoomerAMGSetPMaxElmts(amg, 4);
  HYPRE_BoomerAMGSetRelaxType(amg, 6);
  HYPRE_BoomerAMGSetNumSweeps(amg, 1);
  HYPRE_BoomerAMGSetStrongThreshold(amg, 0.25);
  HYPRE_BoomerAMGSetTol(amg, 0.0);
  HYPRE_BoomerAMGSetMaxIter(amg, 1);
  if (functions.num_functions > 1) {
    HYPRE_BoomerAMGSetNumFunctions(amg, functions.num_functions);
    // hypre owns (and frees) the array.
    HYPRE_Int* dof = hypre_CTAlloc(HYPRE_Int, n, HYPRE_MEMORY_HOST);
    for (int32_t c = 0; c < n; ++c) dof[c] = functions.function[c];
    HYPRE_BoomerAMGSetDofFunc(amg, dof);
  }
  HYPRE_PCGSetPrecond(pcg, (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSolve,
                      (HYPRE_PtrToSolverFcn)HYPRE_BoomerAMGSetup, amg);
  auto* par_matrix = reinterpret_cast<HYPRE_ParCSRMatrix>(matrix.get());
  auto* par_b = reinterpret_cast<HYPRE_ParVector>(b.get());
  auto* par_x = reinterpret_cast<HYPRE_ParVector>(x.get());
  HYPRE_ParCSRPCGSetup(pcg, par_matrix, par_b, par_x);
  solution->factor_seconds = SecondsSince(t0);
  t0 = Clock::now();
  HYPRE_ParCSRPCGSolve(pcg, par_matrix, par_b, par_x);
  IterationOutcome outcome;
  HYPRE_Int iterations = 0;
  HYPRE_PCGGetNumIterations(pcg, &iterations);
  HYPRE_PCGGetFinalRelativeResidualNorm(pcg, &outcome.relative_residual);
  outcome.iterations = iterations;
  if (options.iterative_rank_check &&
      outcome.relative_residual <= options.iterative_tolerance) {
    std::vector<double> first(xd, xd + n);
    for (int32_t c = 0; c < n; ++c) xd[c] = StartValue(c);
    HYPRE_ParCSRPCGSolve(pcg, par_matrix, par_b, par_x);
    outcome.start_dependent = StartDependent(first.data(), xd, n);
    std::copy(first.begin(), first.end(), xd);
  }
  const HYPRE_Int levels =
      hypre_ParAMGDataNumLevels(reinterpret_cast<hypre_ParAMGData*>(amg));
  HYPRE_BoomerAMGDestroy(amg);
  HYPRE_ParCSRPCGDestroy(pcg);
  HYPRE_ClearAllErrors();
  z->resize(n);
  for (int32_t c = 0; c < n; ++c) {
    (*z)[c] = xd[c] * (*sign)[functions.group[c]];
  }
  solution->solve_seconds = SecondsSince(t0);
  outcome.description = "hypre BoomerAMG-preconditioned conjugate gradients (" +
                        std::to_string(functions.num_functions) + " function" +
                        (functions.num_functions == 1 ? "" : "s") + ", " +
                        std::to_string(levels) + " levels)";
  return outcome;
}

// Eigen: conjugate gradients with the diagonal of N.
Result<IterationOutcome> RunJacobiPcg(const SparseRows& rows,
                                      const ColumnFunctions& functions,
                                      const LeastSquaresOptions& options,
                                      std::vector<double>* z,
                                      LeastSquaresSolution* solution) {
  const int32_t n = rows.num_columns;
  Clock::time_point t0 = Clock::now();
  // Uninitialised storage: the builder writes every entry.
  std::unique_ptr<int32_t[]> row, column;
  std::unique_ptr<double[]> value;
  int64_t entries = 0;
  const Allocate allocate = [&](int64_t nnz) -> Result<CsrView> {
    row.reset(new int32_t[static_cast<size_t>(n) + 1]);
    column.reset(new int32_t[static_cast<size_t>(nnz)]);
    value.reset(new double[static_cast<size_t>(nnz)]);
    entries = nnz;
    return CsrView{row.get(), column.get(), value.get()};
  };
  CsrView view;
  std::vector<double> g;
  Result<std::vector<double>> sign =
      BuildTransformedSystem(rows, functions, allocate, &view, &g);
  if (!sign.ok()) return sign.status();
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int32_t>;
  const Eigen::Map<const Matrix> normal(n, n, static_cast<int32_t>(entries),
                                        row.get(), column.get(), value.get());
  solution->analyse_seconds = SecondsSince(t0);
  t0 = Clock::now();
  Eigen::ConjugateGradient<Matrix, Eigen::Lower | Eigen::Upper,
                           Eigen::DiagonalPreconditioner<double>>
      cg;
  cg.setTolerance(options.iterative_tolerance);
  cg.setMaxIterations(options.iterative_max_iterations);
  cg.compute(normal);
  solution->factor_seconds = SecondsSince(t0);
  t0 = Clock::now();
  const Eigen::Map<const Eigen::VectorXd> rhs(g.data(), n);
  const Eigen::VectorXd solved = cg.solve(rhs);
  IterationOutcome outcome;
  outcome.iterations = static_cast<int>(cg.iterations());
  outcome.relative_residual = cg.error();
  if (options.iterative_rank_check &&
      outcome.relative_residual <= options.iterative_tolerance) {
    Eigen::VectorXd start(n);
    for (int32_t c = 0; c < n; ++c) start[c] = StartValue(c);
    const Eigen::VectorXd second = cg.solveWithGuess(rhs, start);
    outcome.start_dependent = StartDependent(solved.data(), second.data(), n);
  }
  z->resize(n);
  for (int32_t c = 0; c < n; ++c) {
    (*z)[c] = solved[c] * (*sign)[functions.group[c]];
  }
  solution->solve_seconds = SecondsSince(t0);
  outcome.description = "Eigen conjugate gradients, Jacobi-preconditioned";
  return outcome;
}

}  // namespace

Result<LeastSquaresSolution> SolveByConjugateGradients(
    const SparseRows& rows, const std::vector<double>& norm,
    const LeastSquaresOptions& options, Preconditioner preconditioner) {
  const int32_t n = rows.num_columns;
  const int64_t m = rows.num_rows;
  const int width = rows.width;
  LeastSquaresSolution solution;
  const ColumnFunctions functions = FindColumnFunctions(rows, norm);
  std::vector<double> z;
  Result<IterationOutcome> outcome =
      preconditioner == Preconditioner::kAmg
          ? RunAmgPcg(rows, functions, options, &z, &solution)
          : RunJacobiPcg(rows, functions, options, &z, &solution);
  if (!outcome.ok()) return outcome.status();
  solution.iterations = outcome->iterations;
  solution.iterative_residual = outcome->relative_residual;
  if (!(outcome->relative_residual <= options.iterative_tolerance)) {
    return Status(
        StatusCode::kNumerical,
        outcome->description + " did not reach the relative residual " +
            FormatSignificant(options.iterative_tolerance, 3) + " within " +
            std::to_string(outcome->iterations) + " iterations (reached " +
            FormatSignificant(outcome->relative_residual, 3) +
            "); the system may be nearly singular: the direct solver "
            "(--solver direct) names what the data cannot determine");
  }
  if (!outcome->start_dependent.empty()) {
    // Every column of a group a dependent unknown belongs to (the whitening
    // mixes a group's columns).
    std::vector<uint8_t> group_hit(functions.num_groups, 0);
    for (int32_t c : outcome->start_dependent) {
      group_hit[functions.group[c]] = 1;
    }
    for (int32_t c = 0; c < n; ++c) {
      if (group_hit[functions.group[c]]) solution.dependent.push_back(c);
    }
  }
  const Clock::time_point t0 = Clock::now();
  solution.x = OriginalVariables(functions, z);
  // Residuals and the achieved optimality in the original variables,
  // measured column by column at unit norm so that units do not matter.
  std::vector<double> gradient(n, 0.0), gradient0(n, 0.0);
  double rss = 0;
  for (int64_t i = 0; i < m; ++i) {
    const double w = rows.weight.empty() ? 1.0 : rows.weight[i];
    double r = rows.rhs[i];
    for (int k = 0; k < width; ++k) {
      const int32_t c = rows.column[i * width + k];
      if (c >= 0) r -= rows.value[i * width + k] * solution.x[c];
    }
    rss += w * r * r;
    for (int k = 0; k < width; ++k) {
      const int32_t c = rows.column[i * width + k];
      if (c < 0) continue;
      gradient[c] += w * rows.value[i * width + k] * r;
      gradient0[c] += w * rows.value[i * width + k] * rows.rhs[i];
    }
  }
  double num = 0, den = 0;
  for (int32_t c = 0; c < n; ++c) {
    num += gradient[c] * gradient[c] / (norm[c] * norm[c]);
    den += gradient0[c] * gradient0[c] / (norm[c] * norm[c]);
  }
  solution.weighted_rss = rss;
  solution.relative_gradient = den > 0 ? std::sqrt(num / den) : 0;
  solution.solve_seconds += SecondsSince(t0);
  solution.backend = outcome->description + ", " +
                     std::to_string(outcome->iterations) +
                     " iterations to relative residual " +
                     FormatSignificant(options.iterative_tolerance, 3);
  solution.covariance.skipped_because =
      "the iterative solver computes no covariance (--solver direct does)";
  return solution;
}

}  // namespace macrocal::solver_internal
