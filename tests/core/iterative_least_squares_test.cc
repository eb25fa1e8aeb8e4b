// The iterative solvers of SolveSparseLeastSquares (AMG-preconditioned and
// Jacobi-preconditioned conjugate gradients) against the direct sparse
// Cholesky on network-shaped systems and on generic random ones, the
// automatic choice between them and its reasons, and the failure to
// converge.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "macrocal/sparse_least_squares.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;
using ::testing::IsEmpty;

// A transmitter/receiver network as the ranging model linearises it:
// truth = b_t[s] + g_t[s]·d + b_r[r] + g_r[r]·d, unknowns (b_t, g_t, b_r,
// g_r) per device; device 0's transmitter pair is dropped (the gauge). Pairs
// are geometric neighbours on a square (about `neighbours` each) or, with
// neighbours ≥ devices, all pairs.
SparseRows Network(int32_t devices, int neighbours, uint64_t seed,
                   bool weighted) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 3.0);
  const double side =
      std::sqrt(devices * 3.14159 * (300.0 * 300.0) / neighbours);
  std::vector<double> x(devices), y(devices), bt(devices), gt(devices),
      br(devices), gr(devices);
  for (int32_t d = 0; d < devices; ++d) {
    x[d] = uniform(rng) * side;
    y[d] = uniform(rng) * side;
    bt[d] = -32 + 5 * uniform(rng);
    br[d] = -32 + 5 * uniform(rng);
    gt[d] = 0.3 + 0.2 * uniform(rng);
    gr[d] = 0.3 + 0.2 * uniform(rng);
  }
  // Column of (device, slot), −1 for the gauge-fixed pair of device 0.
  auto column = [](int32_t d, int slot) -> int32_t {
    if (d == 0) return slot < 2 ? -1 : slot - 2;
    return 2 + (d - 1) * 4 + slot;
  };
  SparseRows rows;
  rows.width = 4;
  rows.num_columns = 2 + (devices - 1) * 4;
  for (int32_t s = 0; s < devices; ++s) {
    for (int32_t r = 0; r < devices; ++r) {
      if (s == r) continue;
      const double dist = std::hypot(x[s] - x[r], y[s] - y[r]);
      if (neighbours < devices && (dist < 30 || dist > 300)) continue;
      const double truth = std::max(dist, 30.0);
      const double measured =
          (truth - bt[s] - br[r] + noise(rng)) / (gt[s] + gr[r]);
      rows.column.insert(rows.column.end(), {column(s, 0), column(s, 1),
                                             column(r, 2), column(r, 3)});
      rows.value.insert(rows.value.end(), {1.0, measured, 1.0, measured});
      rows.rhs.push_back(truth);
      if (weighted) rows.weight.push_back(0.5 + uniform(rng));
      ++rows.num_rows;
    }
  }
  return rows;
}

// Devices `weak` (not 0) keep two of their transmitter rows, with readings
// `spread` apart: their transmitter bias and gain columns are nearly
// parallel, the way a device on the edge of a deployment sees two
// neighbours at almost the same range.
SparseRows WeakenTransmitters(const SparseRows& rows,
                              const std::vector<int32_t>& weak, double spread) {
  SparseRows out;
  out.width = rows.width;
  out.num_columns = rows.num_columns;
  std::vector<int> kept(weak.size(), 0);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const int32_t* c = &rows.column[i * 4];
    const double* v = &rows.value[i * 4];
    double measured = v[1];
    bool keep = true;
    for (size_t w = 0; w < weak.size(); ++w) {
      if (c[0] != 2 + (weak[w] - 1) * 4) continue;
      keep = kept[w] < 2;
      measured = 150 + spread * kept[w]++;
    }
    if (!keep) continue;
    out.column.insert(out.column.end(), c, c + 4);
    out.value.insert(out.value.end(), {v[0], measured, v[2], measured});
    out.rhs.push_back(rows.rhs[i]);
    if (!rows.weight.empty()) out.weight.push_back(rows.weight[i]);
    ++out.num_rows;
  }
  return out;
}

// Every column must be observed (the caller's contract): true if so.
bool EveryColumnObserved(const SparseRows& rows) {
  std::vector<int> seen(rows.num_columns, 0);
  int64_t unseen = rows.num_columns;
  for (int32_t c : rows.column) {
    if (c >= 0 && seen[c]++ == 0) --unseen;
  }
  return unseen == 0;
}

// A random generic problem (no column groups to speak of).
SparseRows Random(int32_t n, int ratio, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int32_t> pick(0, n - 1);
  std::normal_distribution<double> normal(0.0, 1.0);
  SparseRows rows;
  rows.width = 3;
  rows.num_columns = n;
  for (int64_t i = 0; i < static_cast<int64_t>(ratio) * n; ++i) {
    rows.column.insert(rows.column.end(),
                       {static_cast<int32_t>(i % n), pick(rng), pick(rng)});
    rows.value.insert(rows.value.end(),
                      {normal(rng) + 3, normal(rng), normal(rng)});
    rows.rhs.push_back(10 * normal(rng));
    rows.weight.push_back(std::exp(normal(rng)));
    ++rows.num_rows;
  }
  return rows;
}

// Relative difference of two solutions measured by their predictions.
double PredictionDifference(const SparseRows& rows,
                            const std::vector<double>& a,
                            const std::vector<double>& b) {
  double diff = 0, size = 0;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    double pa = 0, pb = 0;
    for (int k = 0; k < rows.width; ++k) {
      const int32_t c = rows.column[i * rows.width + k];
      if (c < 0) continue;
      pa += rows.value[i * rows.width + k] * a[c];
      pb += rows.value[i * rows.width + k] * b[c];
    }
    diff = std::max(diff, std::abs(pa - pb));
    size = std::max(size, std::abs(pa));
  }
  return diff / size;
}

LeastSquaresSolution Solve(const SparseRows& rows, LinearSolver solver,
                           double tolerance = 1e-10) {
  LeastSquaresOptions options;
  options.solver = solver;
  options.iterative_tolerance = tolerance;
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows, options);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : LeastSquaresSolution();
}

TEST(IterativeLeastSquares, MultigridMatchesTheDirectSolveOnANetwork) {
  for (bool weighted : {false, true}) {
    const SparseRows rows = Network(1500, 20, 7 + weighted, weighted);
    ASSERT_TRUE(EveryColumnObserved(rows));
    const LeastSquaresSolution direct = Solve(rows, LinearSolver::kDirect);
    const LeastSquaresSolution amg = Solve(rows, LinearSolver::kIterative);
    EXPECT_THAT(amg.backend, HasSubstr("BoomerAMG"));
    // Two functions (bias, gain) per group were found.
    EXPECT_THAT(amg.backend, HasSubstr("2 functions"));
    EXPECT_THAT(amg.dependent, IsEmpty());
    EXPECT_GT(amg.iterations, 0);
    // Multigrid: iterations do not grow like √(size) (hundreds here).
    EXPECT_LT(amg.iterations, 80);
    EXPECT_LE(amg.iterative_residual, 1e-10);
    EXPECT_LT(amg.relative_gradient, 1e-8);
    EXPECT_LT(PredictionDifference(rows, direct.x, amg.x), 1e-8);
    EXPECT_NEAR(amg.weighted_rss, direct.weighted_rss,
                1e-9 * direct.weighted_rss);
    EXPECT_THAT(amg.covariance.skipped_because, HasSubstr("iterative"));
  }
}

// A few devices whose own readings barely separate bias from gain would
// each leave a nearly singular block that stalls conjugate gradients (at
// 100 000 devices, five such devices doubled the iterations); they are
// whitened on their own, and the iterations stay those of the clean network.
TEST(IterativeLeastSquares, PoorlySeparatedDevicesDoNotStallMultigrid) {
  const SparseRows clean = Network(3000, 20, 11, false);
  const SparseRows rows =
      WeakenTransmitters(clean, {100, 200, 300, 400, 500}, 0.5);
  ASSERT_TRUE(EveryColumnObserved(rows));
  const LeastSquaresSolution base = Solve(clean, LinearSolver::kIterative);
  const LeastSquaresSolution direct = Solve(rows, LinearSolver::kDirect);
  const LeastSquaresSolution amg = Solve(rows, LinearSolver::kIterative);
  EXPECT_THAT(amg.dependent, IsEmpty());
  EXPECT_LE(amg.iterations, base.iterations + 8);
  EXPECT_LT(PredictionDifference(rows, direct.x, amg.x), 1e-8);
}

TEST(IterativeLeastSquares, JacobiMatchesTheDirectSolveOnAllPairs) {
  const SparseRows rows = Network(60, 1000, 3, true);
  const LeastSquaresSolution direct = Solve(rows, LinearSolver::kDirect);
  const LeastSquaresSolution cg = Solve(rows, LinearSolver::kIterative);
  EXPECT_THAT(cg.backend, HasSubstr("Jacobi"));
  EXPECT_THAT(cg.backend_reason, HasSubstr("dense"));
  EXPECT_LT(PredictionDifference(rows, direct.x, cg.x), 1e-8);
  EXPECT_LT(cg.relative_gradient, 1e-8);
}

TEST(IterativeLeastSquares, GenericRandomSystemsMatchTheDirectSolve) {
  const SparseRows rows = Random(3000, 4, 11);
  const LeastSquaresSolution direct = Solve(rows, LinearSolver::kDirect);
  const LeastSquaresSolution cg = Solve(rows, LinearSolver::kIterative);
  EXPECT_LT(PredictionDifference(rows, direct.x, cg.x), 1e-7);
  EXPECT_NEAR(cg.weighted_rss, direct.weighted_rss, 1e-8 * direct.weighted_rss);
}

TEST(IterativeLeastSquares, AutoChoosesBySizeAndDensityAndSaysWhy) {
  const SparseRows sparse = Network(600, 20, 5, false);
  LeastSquaresOptions options;
  Result<LeastSquaresSolution> small = SolveSparseLeastSquares(sparse, options);
  ASSERT_TRUE(small.ok());
  EXPECT_THAT(small->backend, HasSubstr("CHOLMOD"));
  EXPECT_THAT(small->backend_reason, HasSubstr("below"));
  options.iterative_min_columns = 1000;
  Result<LeastSquaresSolution> large = SolveSparseLeastSquares(sparse, options);
  ASSERT_TRUE(large.ok());
  EXPECT_THAT(large->backend, HasSubstr("BoomerAMG"));
  EXPECT_THAT(large->backend_reason, HasSubstr("at least 1000"));
  // Standard errors at any size need the factor: the direct solver runs.
  CovarianceRequest every;
  every.max_factor_nonzeros = std::numeric_limits<double>::infinity();
  options.covariance = &every;
  Result<LeastSquaresSolution> with_sigma =
      SolveSparseLeastSquares(sparse, options);
  ASSERT_TRUE(with_sigma.ok());
  EXPECT_THAT(with_sigma->backend, HasSubstr("CHOLMOD"));
  EXPECT_TRUE(with_sigma->covariance.computed);
  // All pairs of 600 devices: dense, solved by Jacobi-CG automatically.
  const SparseRows dense = Network(600, 1000, 5, false);
  Result<LeastSquaresSolution> all_pairs =
      SolveSparseLeastSquares(dense, LeastSquaresOptions());
  ASSERT_TRUE(all_pairs.ok());
  EXPECT_THAT(all_pairs->backend, HasSubstr("Jacobi"));
  EXPECT_THAT(all_pairs->backend_reason, HasSubstr("dense normal matrix"));
}

TEST(IterativeLeastSquares, TooFewIterationsIsAnErrorNotAnAnswer) {
  const SparseRows rows = Network(800, 20, 9, false);
  LeastSquaresOptions options;
  options.solver = LinearSolver::kIterative;
  options.iterative_max_iterations = 2;
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kNumerical);
  EXPECT_THAT(s.status().message(), HasSubstr("did not reach"));
  EXPECT_THAT(s.status().message(), HasSubstr("--solver direct"));
}

TEST(IterativeLeastSquares, TheSameInputGivesTheSameBits) {
  const SparseRows rows = Network(1000, 20, 13, true);
  const LeastSquaresSolution a = Solve(rows, LinearSolver::kIterative);
  const LeastSquaresSolution b = Solve(rows, LinearSolver::kIterative);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.iterations, b.iterations);
}

TEST(IterativeLeastSquares, ParsesSolverNames) {
  EXPECT_EQ(*ParseLinearSolver("auto"), LinearSolver::kAuto);
  EXPECT_EQ(*ParseLinearSolver("direct"), LinearSolver::kDirect);
  EXPECT_EQ(*ParseLinearSolver("iterative"), LinearSolver::kIterative);
  Result<LinearSolver> bad = ParseLinearSolver("amg");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("auto, direct or iterative"));
}

}  // namespace
}  // namespace macrocal
