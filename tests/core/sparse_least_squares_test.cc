// SolveSparseLeastSquares against an independent dense solve in long double,
// rank deficiency, the empty problem and a large supernodal problem.
#include "macrocal/sparse_least_squares.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace macrocal {
namespace {

using ::testing::AnyOf;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::Not;

using DenseMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using DenseVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

double WeightOf(const SparseRows& rows, int64_t i) {
  return rows.weight.empty() ? 1.0 : rows.weight[i];
}

// A as a dense matrix, repeated columns within a row summed.
DenseMatrix Dense(const SparseRows& rows) {
  DenseMatrix a = DenseMatrix::Zero(rows.num_rows, rows.num_columns);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    for (int k = 0; k < rows.width; ++k) {
      const int32_t c = rows.column[i * rows.width + k];
      if (c >= 0) a(i, c) += rows.value[i * rows.width + k];
    }
  }
  return a;
}

// The weighted least-squares solution by column-pivoted QR of √W A, in long
// double: an independent reference that never forms AᵀA.
DenseVector DenseSolve(const SparseRows& rows) {
  DenseMatrix a = Dense(rows);
  DenseVector b(rows.num_rows);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const long double sw =
        std::sqrt(static_cast<long double>(WeightOf(rows, i)));
    a.row(i) *= sw;
    b(i) = sw * rows.rhs[i];
  }
  return a.colPivHouseholderQr().solve(b);
}

// Σ w (a x − b)² in long double.
long double WeightedRss(const SparseRows& rows, const DenseVector& x) {
  const DenseVector r = Dense(rows) * x;
  long double rss = 0;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const long double e = r(i) - rows.rhs[i];
    rss += WeightOf(rows, i) * e * e;
  }
  return rss;
}

// √W-weighted gradient Aᵀ W (b − A x), accumulated in long double.
std::vector<long double> Gradient(const SparseRows& rows,
                                  const std::vector<double>& x) {
  std::vector<long double> g(rows.num_columns, 0.0L);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    long double r = rows.rhs[i];
    for (int k = 0; k < rows.width; ++k) {
      const int32_t c = rows.column[i * rows.width + k];
      if (c >= 0)
        r -= static_cast<long double>(rows.value[i * rows.width + k]) * x[c];
    }
    r *= WeightOf(rows, i);
    for (int k = 0; k < rows.width; ++k) {
      const int32_t c = rows.column[i * rows.width + k];
      if (c >= 0) g[c] += rows.value[i * rows.width + k] * r;
    }
  }
  return g;
}

void AddRow(SparseRows* rows, const std::vector<int32_t>& columns,
            const std::vector<double>& values, double rhs, double weight) {
  rows->column.insert(rows->column.end(), columns.begin(), columns.end());
  rows->value.insert(rows->value.end(), values.begin(), values.end());
  rows->rhs.push_back(rhs);
  if (weight != 1.0 || !rows->weight.empty()) {
    rows->weight.resize(rows->rhs.size() - 1, 1.0);
    rows->weight.push_back(weight);
  }
  ++rows->num_rows;
}

// A random weighted problem: n columns, m = ratio·n rows of 4 slots. Every
// column appears in at least `ratio` rows (row i starts with column i mod
// n); some slots repeat a column of the same row (the entries must be
// summed) and some are empty (−1).
SparseRows RandomProblem(int32_t n, int ratio, uint64_t seed,
                         bool weighted = true) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int32_t> column(0, n - 1);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  SparseRows rows;
  rows.num_columns = n;
  rows.width = 4;
  const int64_t m = static_cast<int64_t>(ratio) * n;
  for (int64_t i = 0; i < m; ++i) {
    std::vector<int32_t> cols(4);
    std::vector<double> vals(4);
    cols[0] = static_cast<int32_t>(i % n);
    for (int k = 1; k < 4; ++k) {
      const double u = uniform(rng);
      if (u < 0.15) {
        cols[k] = cols[std::uniform_int_distribution<int>(0, k - 1)(rng)];
      } else if (u < 0.25) {
        cols[k] = -1;
      } else {
        cols[k] = column(rng);
      }
    }
    for (int k = 0; k < 4; ++k) vals[k] = cols[k] < 0 ? 0.0 : normal(rng);
    const double w = weighted ? std::exp(2.0 * normal(rng)) : 1.0;
    AddRow(&rows, cols, vals, 10.0 * normal(rng), w);
  }
  return rows;
}

void ExpectMatchesDense(const SparseRows& rows, double tolerance) {
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  ASSERT_EQ(s->x.size(), static_cast<size_t>(rows.num_columns));
  EXPECT_THAT(s->backend, HasSubstr("CHOLMOD"));
  const DenseVector ref = DenseSolve(rows);
  const long double scale = ref.cwiseAbs().maxCoeff();
  long double diff2 = 0;
  for (int32_t j = 0; j < rows.num_columns; ++j) {
    const long double d = s->x[j] - ref(j);
    diff2 += d * d;
    EXPECT_LE(std::abs(static_cast<double>(d)),
              tolerance * static_cast<double>(scale))
        << "column " << j << ": " << s->x[j] << " vs "
        << static_cast<double>(ref(j));
  }
  EXPECT_LE(static_cast<double>(std::sqrt(diff2) / ref.norm()), tolerance);
  const double rss = static_cast<double>(WeightedRss(rows, ref));
  EXPECT_NEAR(s->weighted_rss, rss, 1e-10 * rss);
}

TEST(SparseLeastSquares, MatchesDenseQrOnRandomWeightedProblems) {
  int tried = 0;
  for (int32_t n : {1, 2, 3, 5, 8, 13, 21, 34, 47, 60}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      SCOPED_TRACE("n = " + std::to_string(n) +
                   ", seed = " + std::to_string(seed));
      ExpectMatchesDense(RandomProblem(n, 5, 1000 * n + seed), 1e-10);
      ++tried;
    }
  }
  EXPECT_EQ(tried, 30);
}

TEST(SparseLeastSquares, MatchesDenseQrWithUnitWeights) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const SparseRows rows = RandomProblem(40, 4, seed, /*weighted=*/false);
    ASSERT_TRUE(rows.weight.empty());
    ExpectMatchesDense(rows, 1e-10);
  }
}

TEST(SparseLeastSquares, BarelyOverdeterminedProblemsMatchDense) {
  // m close to n makes the normal equations less forgiving.
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SparseRows rows = RandomProblem(30, 1, seed);
    // Ten more rows so the problem is (generically) of full rank.
    const SparseRows more = RandomProblem(30, 1, seed + 100);
    for (int64_t i = 0; i < 10; ++i) {
      AddRow(&rows,
             {more.column.begin() + 4 * i, more.column.begin() + 4 * i + 4},
             {more.value.begin() + 4 * i, more.value.begin() + 4 * i + 4},
             more.rhs[i], more.weight[i]);
    }
    ExpectMatchesDense(rows, 1e-10);
  }
}

TEST(SparseLeastSquares, BadlyScaledColumnsStillMatchDense) {
  // Column scales from 1e-6 to 1e6: the solver's unit-norm scaling must
  // make this as easy as the unscaled problem.
  SparseRows rows = RandomProblem(24, 5, 77);
  std::vector<double> scale(24);
  for (int32_t j = 0; j < 24; ++j) scale[j] = std::pow(10.0, (j % 13) - 6);
  for (size_t e = 0; e < rows.column.size(); ++e) {
    if (rows.column[e] >= 0) rows.value[e] *= scale[rows.column[e]];
  }
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  const DenseVector ref = DenseSolve(rows);
  // Compare x_j·scale_j (all of order one), not x_j (from 1e-6 to 1e6).
  double largest = 0;
  for (int32_t j = 0; j < 24; ++j) {
    largest =
        std::max(largest, std::abs(static_cast<double>(ref(j)) * scale[j]));
  }
  for (int32_t j = 0; j < 24; ++j) {
    EXPECT_NEAR(s->x[j] * scale[j], static_cast<double>(ref(j)) * scale[j],
                1e-10 * largest)
        << "column " << j;
  }
}

TEST(SparseLeastSquares, RepeatedColumnsInARowAreSummed) {
  // x0 appears twice in row 0 (1 + 2 = 3·x0); rows 1..2 pin x1.
  // Rows: 3 x0 + x1 = 7, x1 = 1, x1 = 1  ->  x0 = 2, x1 = 1, rss = 0.
  SparseRows rows;
  rows.num_columns = 2;
  rows.width = 3;
  AddRow(&rows, {0, 1, 0}, {1.0, 1.0, 2.0}, 7.0, 1.0);
  AddRow(&rows, {1, -1, -1}, {1.0, 0.0, 0.0}, 1.0, 1.0);
  AddRow(&rows, {-1, 1, -1}, {0.0, 1.0, 0.0}, 1.0, 1.0);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  EXPECT_NEAR(s->x[0], 2.0, 1e-14);
  EXPECT_NEAR(s->x[1], 1.0, 1e-14);
  EXPECT_NEAR(s->weighted_rss, 0.0, 1e-24);
}

TEST(SparseLeastSquares, HandComputedWeightedMean) {
  // One unknown, three rows x = 1, 2, 4 with weights 1, 1, 2: x = 11/4,
  // rss = (1.75² + 0.75²) + 2·1.25² = 6.75.
  SparseRows rows;
  rows.num_columns = 1;
  rows.width = 1;
  AddRow(&rows, {0}, {1.0}, 1.0, 1.0);
  AddRow(&rows, {0}, {1.0}, 2.0, 1.0);
  AddRow(&rows, {0}, {1.0}, 4.0, 2.0);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_EQ(s->x.size(), 1u);
  EXPECT_NEAR(s->x[0], 2.75, 1e-14);
  EXPECT_NEAR(s->weighted_rss, 6.75, 1e-13);
}

TEST(SparseLeastSquares, IdenticalColumnsAreReportedDependent) {
  // Columns 2 and 5 are equal in every row; the rest is random.
  SparseRows rows = RandomProblem(8, 5, 3);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    for (int k = 0; k < 4; ++k) {
      int32_t& c = rows.column[i * 4 + k];
      if (c == 5) c = 2;  // column 5 disappears ...
    }
  }
  // ... and is re-created as a copy of column 2 in a fifth slot.
  SparseRows copy;
  copy.num_columns = 8;
  copy.width = 5;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    std::vector<int32_t> cols(rows.column.begin() + 4 * i,
                              rows.column.begin() + 4 * i + 4);
    std::vector<double> vals(rows.value.begin() + 4 * i,
                             rows.value.begin() + 4 * i + 4);
    double a2 = 0;
    for (int k = 0; k < 4; ++k) {
      if (cols[k] == 2) a2 += vals[k];
    }
    cols.push_back(a2 != 0 ? 5 : -1);
    vals.push_back(a2);
    AddRow(&copy, cols, vals, rows.rhs[i], rows.weight[i]);
  }
  const DenseMatrix a = Dense(copy);
  // Equal in double (the solver sums in double, as a2 was).
  ASSERT_LT((a.col(2) - a.col(5)).cwiseAbs().maxCoeff(), 1e-15L);
  ASSERT_GT(a.col(2).norm(), 0);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(copy);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_THAT(s->dependent, Not(IsEmpty()));
  EXPECT_THAT(s->dependent, AnyOf(Contains(2), Contains(5)));
  for (int32_t j : s->dependent) {
    EXPECT_GE(j, 0);
    EXPECT_LT(j, 8);
  }
}

TEST(SparseLeastSquares, ProportionalColumnsAreReportedDependent) {
  // x1 only ever appears as 1000·(coefficient of x0): scaling each column
  // to unit norm must not hide the dependence.
  SparseRows rows;
  rows.num_columns = 3;
  rows.width = 3;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const double a = normal(rng);
    AddRow(&rows, {0, 1, 2}, {a, 1000.0 * a, normal(rng)}, normal(rng), 1.0);
  }
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_THAT(s->dependent, Not(IsEmpty()));
  EXPECT_THAT(s->dependent, Not(Contains(2)));
}

TEST(SparseLeastSquares, ThreeColumnDependenceIsReported) {
  // Column 2 = column 0 + column 1 exactly (no pair is proportional).
  SparseRows rows;
  rows.num_columns = 4;
  rows.width = 4;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 30; ++i) {
    const double a = std::round(8 * normal(rng)) / 8;  // exact sums
    const double b = std::round(8 * normal(rng)) / 8;
    AddRow(&rows, {0, 1, 2, 3}, {a, b, a + b, normal(rng)}, normal(rng), 1.0);
  }
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_THAT(s->dependent, Not(IsEmpty()));
}

TEST(SparseLeastSquares, ColumnWithoutEntriesIsNotSilentlySolved) {
  SparseRows rows;
  rows.num_columns = 2;
  rows.width = 1;
  AddRow(&rows, {0}, {1.0}, 1.0, 1.0);
  AddRow(&rows, {0}, {2.0}, 1.0, 1.0);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  // Either an error or column 1 reported dependent; never a silent value.
  if (s.ok()) {
    EXPECT_THAT(s->dependent, Contains(1));
  } else {
    EXPECT_EQ(s.status().code(), StatusCode::kNumerical);
  }
}

TEST(SparseLeastSquares, NoUnknownsGivesTheWeightedRssOfTheRightHandSide) {
  SparseRows rows;
  rows.num_columns = 0;
  rows.width = 2;
  AddRow(&rows, {-1, -1}, {0.0, 0.0}, 1.0, 1.0);
  AddRow(&rows, {-1, -1}, {0.0, 0.0}, 2.0, 2.0);
  AddRow(&rows, {-1, -1}, {0.0, 0.0}, 3.0, 0.5);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_THAT(s->x, IsEmpty());
  EXPECT_THAT(s->dependent, IsEmpty());
  EXPECT_DOUBLE_EQ(s->weighted_rss, 1.0 + 8.0 + 4.5);

  const Result<LeastSquaresSolution> empty = SolveSparseLeastSquares({});
  ASSERT_TRUE(empty.ok()) << empty.status().message();
  EXPECT_THAT(empty->x, IsEmpty());
  EXPECT_EQ(empty->weighted_rss, 0.0);
}

TEST(SparseLeastSquares, ColumnNormsAreWeightedAndSumRepeatedSquares) {
  SparseRows rows;
  rows.num_columns = 3;
  rows.width = 2;
  AddRow(&rows, {0, 1}, {3.0, 1.0}, 0.0, 1.0);
  AddRow(&rows, {0, -1}, {1.0, 9.0}, 0.0, 4.0);  // the −1 slot is ignored
  const std::vector<double> norms = ColumnNorms(rows);
  ASSERT_EQ(norms.size(), 3u);
  EXPECT_DOUBLE_EQ(norms[0], std::sqrt(9.0 + 4.0));
  EXPECT_DOUBLE_EQ(norms[1], 1.0);
  EXPECT_EQ(norms[2], 0.0);
}

TEST(SparseLeastSquares, WideRowsMatchDense) {
  // 40 columns, rows of 20 distinct columns each.
  SparseRows rows;
  rows.num_columns = 40;
  rows.width = 20;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    std::vector<int32_t> cols(20);
    std::vector<double> vals(20);
    for (int k = 0; k < 20; ++k) {
      cols[k] = (i + 2 * k) % 40;
      vals[k] = normal(rng);
    }
    AddRow(&rows, cols, vals, normal(rng), 1.0);
  }
  ExpectMatchesDense(rows, 1e-10);
}

// A 2-D grid of unknowns (173 × 173 ≈ 30000), each row coupling a node with
// its right, lower and diagonal neighbours: a geometric problem whose
// factor CHOLMOD computes supernodally. Checked without a dense solve: a
// consistent right-hand side must give back the generating x, and an
// inconsistent one must leave a residual orthogonal to every column.
SparseRows GridProblem(int side, std::vector<double>* x_true, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int32_t n = side * side;
  x_true->resize(n);
  for (double& v : *x_true) v = normal(rng);
  SparseRows rows;
  rows.num_columns = n;
  rows.width = 4;
  auto id = [side](int i, int j) {
    return (i < side && j < side) ? i * side + j : -1;
  };
  for (int i = 0; i < side; ++i) {
    for (int j = 0; j < side; ++j) {
      for (int rep = 0; rep < 2; ++rep) {
        std::vector<int32_t> cols = {id(i, j), id(i + 1, j), id(i, j + 1),
                                     id(i + 1, j + 1)};
        std::vector<double> vals(4, 0.0);
        double b = 0;
        for (int k = 0; k < 4; ++k) {
          if (cols[k] < 0) continue;
          vals[k] = k == 0 ? 2.0 + normal(rng) : normal(rng);
          b += vals[k] * (*x_true)[cols[k]];
        }
        AddRow(&rows, cols, vals, b, 0.5 + (i + j + rep) % 3);
      }
    }
  }
  return rows;
}

TEST(SparseLeastSquares, LargeGridProblemUsesSupernodalAndIsExact) {
  std::vector<double> x_true;
  const SparseRows rows = GridProblem(173, &x_true, 21);
  ASSERT_GE(rows.num_columns, 29000);
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  EXPECT_THAT(s->backend, HasSubstr("supernodal"));
  double worst = 0;
  for (int32_t j = 0; j < rows.num_columns; ++j) {
    worst = std::max(worst, std::abs(s->x[j] - x_true[j]));
  }
  EXPECT_LT(worst, 1e-8);
  double b2 = 0;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    b2 += WeightOf(rows, i) * rows.rhs[i] * rows.rhs[i];
  }
  EXPECT_LT(s->weighted_rss, 1e-18 * b2);
}

TEST(SparseLeastSquares, ReweightedSolvesReuseTheAnalysisAndMatchFreshOnes) {
  // The reweighted solves of a robust fit: same pattern, new weights. With
  // a SymbolicReuse the second and third refactorise without analysing and
  // give the answer of a fresh solve, bit for bit; a different pattern is
  // analysed afresh, and a covariance solve neither uses nor keeps it.
  std::vector<double> x_true;
  SparseRows rows = GridProblem(60, &x_true, 7);
  SymbolicReuse reuse;
  LeastSquaresOptions with_reuse;
  with_reuse.symbolic_reuse = &reuse;
  for (int pass = 0; pass < 3; ++pass) {
    for (int64_t i = 0; i < rows.num_rows; ++i) {
      rows.weight[i] = 0.5 + static_cast<double>((i * (pass + 3)) % 7);
    }
    Result<LeastSquaresSolution> reused =
        SolveSparseLeastSquares(rows, with_reuse);
    Result<LeastSquaresSolution> fresh = SolveSparseLeastSquares(rows);
    ASSERT_TRUE(reused.ok() && fresh.ok());
    EXPECT_EQ(reuse.reuses(), pass);
    EXPECT_EQ(reused->x, fresh->x);
    EXPECT_EQ(reused->weighted_rss, fresh->weighted_rss);
    EXPECT_EQ(reused->factor_nonzeros, fresh->factor_nonzeros);
    EXPECT_EQ(reused->backend, fresh->backend);
  }
  // Another pattern: one row fewer.
  SparseRows fewer = rows;
  fewer.num_rows -= 1;
  fewer.column.resize(fewer.num_rows * fewer.width);
  fewer.value.resize(fewer.num_rows * fewer.width);
  fewer.rhs.resize(fewer.num_rows);
  fewer.weight.resize(fewer.num_rows);
  Result<LeastSquaresSolution> other =
      SolveSparseLeastSquares(fewer, with_reuse);
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(reuse.reuses(), 2);
  EXPECT_EQ(other->x, SolveSparseLeastSquares(fewer)->x);
  CovarianceRequest request;
  with_reuse.covariance = &request;
  Result<LeastSquaresSolution> with_sigma =
      SolveSparseLeastSquares(fewer, with_reuse);
  ASSERT_TRUE(with_sigma.ok());
  EXPECT_TRUE(with_sigma->covariance.computed);
  EXPECT_EQ(reuse.reuses(), 2);
  with_reuse.covariance = nullptr;
  ASSERT_TRUE(SolveSparseLeastSquares(fewer, with_reuse).ok());
  EXPECT_EQ(reuse.reuses(), 3);
}

TEST(SparseLeastSquares, AFactorThatDoesNotFitIsRefusedNotAllocated) {
  // A factor larger than the memory allowed is an error that says how
  // large and names the iterative solver, before the factorisation
  // allocates it (by default the limit is the memory available).
  std::vector<double> x_true;
  const SparseRows rows = GridProblem(60, &x_true, 5);
  LeastSquaresOptions options;
  options.solver = LinearSolver::kDirect;
  options.max_factor_bytes = 1e4;
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows, options);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.status().code(), StatusCode::kNumerical);
  EXPECT_THAT(s.status().message(), HasSubstr("GiB"));
  EXPECT_THAT(s.status().message(), HasSubstr("--solver iterative"));
  options.max_factor_bytes = 0;  // the memory available: plenty here
  EXPECT_TRUE(SolveSparseLeastSquares(rows, options).ok());
}

TEST(SparseLeastSquares, LargeGridResidualIsOrthogonalToTheColumns) {
  std::vector<double> x_true;
  SparseRows rows = GridProblem(173, &x_true, 22);
  std::mt19937_64 rng(23);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (double& b : rows.rhs) b += normal(rng);  // inconsistent now
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  EXPECT_THAT(s->backend, HasSubstr("supernodal"));
  // Optimality: Aᵀ W r = 0, relative to ‖√W a_j‖ · ‖√W r‖ per column.
  const std::vector<long double> g = Gradient(rows, s->x);
  const std::vector<double> norms = ColumnNorms(rows);
  long double rss = 0;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    long double r = rows.rhs[i];
    for (int k = 0; k < 4; ++k) {
      const int32_t c = rows.column[i * 4 + k];
      if (c >= 0)
        r -= static_cast<long double>(rows.value[i * 4 + k]) * s->x[c];
    }
    rss += WeightOf(rows, i) * r * r;
  }
  const double r_norm = static_cast<double>(std::sqrt(rss));
  double worst = 0;
  for (int32_t j = 0; j < rows.num_columns; ++j) {
    worst = std::max(worst,
                     std::abs(static_cast<double>(g[j])) / (norms[j] * r_norm));
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_NEAR(s->weighted_rss, static_cast<double>(rss),
              1e-10 * static_cast<double>(rss));
  // Not a trivial fit: the noise cannot be explained away.
  EXPECT_GT(s->weighted_rss, 0.1 * static_cast<double>(rows.num_rows));
}

}  // namespace
}  // namespace macrocal

namespace macrocal {
namespace {

// (AᵀWA)⁻¹ by a dense LDLᵀ, for the covariance checks.
DenseMatrix DenseCofactor(const SparseRows& rows) {
  Eigen::MatrixXd a = Dense(rows).cast<double>();
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    a.row(i) *= std::sqrt(WeightOf(rows, i));
  }
  const Eigen::MatrixXd normal = a.transpose() * a;
  const Eigen::MatrixXd inverse = normal.ldlt().solve(
      Eigen::MatrixXd::Identity(rows.num_columns, rows.num_columns));
  return inverse.cast<long double>();
}

void ExpectCovarianceMatchesDense(const SparseRows& rows, double tolerance,
                                  const char* backend) {
  CovarianceRequest request;
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int32_t> column(0, rows.num_columns - 1);
  for (int b = 0; b < 6; ++b) {
    request.blocks.push_back({column(rng), column(rng), column(rng)});
  }
  request.products.push_back({{0, 1.0}, {rows.num_columns - 1, -2.0}});
  request.products.push_back({{column(rng), 0.5}});
  LeastSquaresOptions options;
  options.covariance = &request;
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows, options);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_THAT(s->dependent, IsEmpty());
  EXPECT_THAT(s->backend, HasSubstr(backend));
  const CovarianceResult& c = s->covariance;
  ASSERT_TRUE(c.computed) << c.skipped_because;
  const DenseMatrix ref = DenseCofactor(rows);
  const double top = static_cast<double>(ref.diagonal().maxCoeff());
  for (int32_t j = 0; j < rows.num_columns; ++j) {
    EXPECT_NEAR(c.variance[j], static_cast<double>(ref(j, j)), tolerance * top)
        << "variance of column " << j;
  }
  ASSERT_EQ(c.block.size(), request.blocks.size());
  for (size_t b = 0; b < request.blocks.size(); ++b) {
    const auto& cols = request.blocks[b];
    for (size_t i = 0; i < cols.size(); ++i) {
      for (size_t k = 0; k < cols.size(); ++k) {
        EXPECT_NEAR(c.block[b][i * cols.size() + k],
                    static_cast<double>(ref(cols[i], cols[k])), tolerance * top)
            << "block " << b << " entry " << i << "," << k;
      }
    }
  }
  ASSERT_EQ(c.product.size(), request.products.size());
  for (size_t p = 0; p < request.products.size(); ++p) {
    DenseVector v = DenseVector::Zero(rows.num_columns);
    for (const auto& [j, x] : request.products[p]) v(j) += x;
    const DenseVector expected = ref * v;
    for (int32_t j = 0; j < rows.num_columns; ++j) {
      EXPECT_NEAR(c.product[p][j], static_cast<double>(expected(j)),
                  tolerance * top * 3);
    }
  }
}

TEST(SparseLeastSquaresCovariance, MatchesDenseInverseOnSmallProblems) {
  for (int32_t n : {1, 3, 8, 21, 60}) {
    for (uint64_t seed = 1; seed <= 2; ++seed) {
      SCOPED_TRACE("n=" + std::to_string(n) + " seed=" + std::to_string(seed));
      ExpectCovarianceMatchesDense(RandomProblem(n, 3, seed), 1e-9, "CHOLMOD");
    }
  }
}

TEST(SparseLeastSquaresCovariance, MatchesDenseInverseOnASupernodalFactor) {
  // 300 unknowns in rows of 30: dense enough for CHOLMOD's supernodal path.
  SparseRows rows;
  rows.num_columns = 300;
  rows.width = 30;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 900; ++i) {
    std::vector<int32_t> cols(30);
    std::vector<double> vals(30);
    for (int k = 0; k < 30; ++k) {
      cols[k] = (i + 7 * k) % 300;
      vals[k] = normal(rng);
    }
    AddRow(&rows, cols, vals, normal(rng), 1.0 + (i % 3));
  }
  ExpectCovarianceMatchesDense(rows, 1e-9, "supernodal");
}

TEST(SparseLeastSquaresCovariance, LargeSupernodalFactorMatchesSolves) {
  // 30 000 unknowns on a grid: many supernodes, each with rows below it,
  // inverted block by block. Checked against columns of C computed by
  // solves with the factor (C·e_j), which do not go through the selected
  // inversion.
  std::vector<double> x_true;
  const SparseRows rows = GridProblem(173, &x_true, 23);
  const int32_t n = rows.num_columns;
  CovarianceRequest request;
  std::vector<int32_t> probe;
  std::mt19937_64 rng(8);
  std::uniform_int_distribution<int32_t> column(0, n - 1);
  for (int k = 0; k < 12; ++k) probe.push_back(column(rng));
  probe.push_back(0);
  probe.push_back(n - 1);
  for (int32_t j : probe) {
    request.products.push_back({{j, 1.0}});
    // The device-like block of j: a neighbour, one row down, and one far.
    request.blocks.push_back({j, (j + 1) % n, (j + 173) % n, (j + n / 2) % n});
  }
  LeastSquaresOptions options;
  options.covariance = &request;
  Result<LeastSquaresSolution> s = SolveSparseLeastSquares(rows, options);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_THAT(s->backend, HasSubstr("supernodal"));
  const CovarianceResult& c = s->covariance;
  ASSERT_TRUE(c.computed) << c.skipped_because;
  for (size_t k = 0; k < probe.size(); ++k) {
    const std::vector<double>& column_of_c = c.product[k];
    const int32_t j = probe[k];
    const double scale = std::abs(column_of_c[j]);
    ASSERT_GT(scale, 0);
    EXPECT_NEAR(c.variance[j], column_of_c[j], 1e-10 * scale) << "column " << j;
    const std::vector<int32_t>& block = request.blocks[k];
    for (size_t i = 0; i < block.size(); ++i) {
      // Row i of the block's first column is C(block[i], j).
      EXPECT_NEAR(c.block[k][i * block.size()], column_of_c[block[i]],
                  1e-10 * scale)
          << "C(" << block[i] << ", " << j << ")";
    }
  }
}

TEST(SparseLeastSquaresCovariance, SkipsWithAReasonAboveTheSizeLimit) {
  CovarianceRequest request;
  request.max_factor_nonzeros = 1;
  LeastSquaresOptions options;
  options.covariance = &request;
  Result<LeastSquaresSolution> s =
      SolveSparseLeastSquares(RandomProblem(20, 3, 9), options);
  ASSERT_TRUE(s.ok());
  EXPECT_FALSE(s->covariance.computed);
  EXPECT_THAT(s->covariance.skipped_because, HasSubstr("limit"));
}

TEST(SparseLeastSquaresCovariance, BlocksDoNotChangeTheSolution) {
  const SparseRows rows = RandomProblem(40, 3, 12);
  Result<LeastSquaresSolution> plain = SolveSparseLeastSquares(rows);
  CovarianceRequest request;
  for (int32_t j = 0; j + 3 < 40; j += 4) request.blocks.push_back({j, j + 3});
  LeastSquaresOptions options;
  options.covariance = &request;
  Result<LeastSquaresSolution> with = SolveSparseLeastSquares(rows, options);
  ASSERT_TRUE(plain.ok() && with.ok());
  for (int32_t j = 0; j < 40; ++j) {
    EXPECT_NEAR(plain->x[j], with->x[j], 1e-12 * (1 + std::abs(plain->x[j])));
  }
}

}  // namespace
}  // namespace macrocal
