#include "solver/column_functions.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <tuple>

namespace macrocal::solver_internal {

namespace {

// Two independent 64-bit mixes of a row number: a column's row set is
// summarised by their sums (equal sets, equal sums; different sets collide
// with negligible probability, and a collision only weakens the
// preconditioner).
uint64_t Mix(uint64_t x, uint64_t salt) {
  x += salt + 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Per standard group of `f`: Σ over its rows of w a_g a_gᵀ, k × k row-major
// (a_g: the row's coefficients of the group's columns, by function).
std::vector<double> GroupGrams(const SparseRows& rows,
                               const ColumnFunctions& f) {
  const int width = rows.width;
  const int k = f.num_functions;
  std::vector<double> gram(static_cast<size_t>(f.num_groups) * k * k, 0.0);
  std::vector<double> a(k);
  std::vector<int32_t> done;
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const double w = rows.weight.empty() ? 1.0 : rows.weight[i];
    done.clear();
    for (int e = 0; e < width; ++e) {
      const int32_t c = rows.column[i * width + e];
      if (c < 0 || !f.standard[f.group[c]]) continue;
      const int32_t g = f.group[c];
      if (std::find(done.begin(), done.end(), g) != done.end()) continue;
      done.push_back(g);
      std::fill(a.begin(), a.end(), 0.0);
      for (int q = 0; q < width; ++q) {
        const int32_t d = rows.column[i * width + q];
        if (d >= 0 && f.group[d] == g) {
          a[f.function[d]] += rows.value[i * width + q];
        }
      }
      double* gg = &gram[static_cast<size_t>(g) * k * k];
      for (int x = 0; x < k; ++x) {
        for (int y = 0; y < k; ++y) gg[x * k + y] += w * a[x] * a[y];
      }
    }
  }
  return gram;
}

// In place: the lower Cholesky factor of a k × k row-major matrix; false
// when it is not positive definite.
bool SmallCholesky(int k, double* a) {
  for (int j = 0; j < k; ++j) {
    double d = a[j * k + j];
    for (int p = 0; p < j; ++p) d -= a[j * k + p] * a[j * k + p];
    if (!(d > 0) || !std::isfinite(d)) return false;
    d = std::sqrt(d);
    a[j * k + j] = d;
    for (int i = j + 1; i < k; ++i) {
      double s = a[i * k + j];
      for (int p = 0; p < j; ++p) s -= a[i * k + p] * a[j * k + p];
      a[i * k + j] = s / d;
    }
  }
  return true;
}

// Below this ratio of the smallest Cholesky pivot to the largest diagonal
// entry of its block, a group is whitened on its own (about a hundredfold
// weaker separation than a typical group's).
constexpr double kSeparationFloor = 1e-2;
constexpr double kSingularFloor = 1e-12;

// A group whose own rows barely separate its functions (a device with two
// nearly equal readings: its bias and gain columns almost parallel) keeps a
// nearly singular diagonal block under the shared whitening. Neither the
// smoother (pointwise Gauss–Seidel contracts such a pair by ρ² per sweep,
// ρ the cosine between the columns) nor the coarse grids (the mode is not
// smooth) reduce it, and conjugate gradients stall on every such group.
// Those groups are whitened by their own Gram, M_g = L_g⁻ᵀ, which makes
// their block the identity; only they lose the per-function constants.
void WhitenPoorlySeparatedGroups(const std::vector<double>& group_gram,
                                 ColumnFunctions* f) {
  const int k = f->num_functions;
  f->own.assign(f->num_groups, -1);
  f->own_whitening.clear();
  constexpr int kMaxFunctions = 16;
  if (k < 2 || k > kMaxFunctions) return;
  const double* m = f->whitening.data();
  double shared[kMaxFunctions * kMaxFunctions];
  double t[kMaxFunctions * kMaxFunctions];
  for (int32_t g = 0; g < f->num_groups; ++g) {
    if (!f->standard[g]) continue;
    const double* gg = &group_gram[static_cast<size_t>(g) * k * k];
    // Ĝ = Mᵀ G M: the group's block under the shared whitening.
    for (int x = 0; x < k; ++x) {
      for (int y = 0; y < k; ++y) {
        double v = 0;
        for (int p = 0; p < k; ++p) v += gg[x * k + p] * m[p * k + y];
        t[x * k + y] = v;
      }
    }
    double largest = 0;
    for (int x = 0; x < k; ++x) {
      for (int y = 0; y < k; ++y) {
        double v = 0;
        for (int p = 0; p < k; ++p) v += m[p * k + x] * t[p * k + y];
        shared[x * k + y] = v;
      }
      largest = std::max(largest, shared[x * k + x]);
    }
    if (!SmallCholesky(k, shared)) continue;
    double smallest = std::numeric_limits<double>::infinity();
    for (int x = 0; x < k; ++x) {
      smallest = std::min(smallest, shared[x * k + x] * shared[x * k + x]);
    }
    // Far below the floor the block is singular up to rounding (identical
    // readings): its own whitening would blow the null direction up by
    // 1/√ε; it stays with the shared one and the rank check names it.
    if (smallest >= kSeparationFloor * largest ||
        smallest < kSingularFloor * largest) {
      continue;
    }
    std::copy(gg, gg + k * k, t);
    if (!SmallCholesky(k, t)) continue;
    // M_g = L⁻ᵀ: solve L Y = I column by column, then M_g = Yᵀ.
    const size_t at = f->own_whitening.size();
    f->own_whitening.resize(at + static_cast<size_t>(k) * k, 0.0);
    double* mg = &f->own_whitening[at];
    for (int col = 0; col < k; ++col) {
      for (int row = 0; row < k; ++row) {
        double s = row == col ? 1.0 : 0.0;
        for (int p = 0; p < row; ++p) s -= t[row * k + p] * mg[col * k + p];
        mg[col * k + row] =
            s / t[row * k + row];  // Y(row, col) = M_g(col, row)
      }
    }
    f->own[g] = static_cast<int32_t>(at / (static_cast<size_t>(k) * k));
  }
}

}  // namespace

ColumnFunctions FindColumnFunctions(const SparseRows& rows,
                                    const std::vector<double>& norm) {
  const int32_t n = rows.num_columns;
  const int width = rows.width;
  ColumnFunctions f;
  std::vector<int64_t> count(n, 0);
  std::vector<uint64_t> h1(n, 0), h2(n, 0);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const uint64_t a = Mix(static_cast<uint64_t>(i), 1);
    const uint64_t b = Mix(static_cast<uint64_t>(i), 2);
    for (int k = 0; k < width; ++k) {
      const int32_t c = rows.column[i * width + k];
      if (c < 0) continue;
      // A column twice in one row counts once (the sets must match).
      bool seen = false;
      for (int e = 0; e < k; ++e) seen |= rows.column[i * width + e] == c;
      if (seen) continue;
      ++count[c];
      h1[c] += a;
      h2[c] += b;
    }
  }
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t x, int32_t y) {
    return std::tie(count[x], h1[x], h2[x], x) <
           std::tie(count[y], h1[y], h2[y], y);
  });
  f.group.assign(n, -1);
  f.function.assign(n, 0);
  std::vector<int32_t> size;
  for (int32_t k = 0; k < n; ++k) {
    const int32_t j = order[k];
    const int32_t prev = k > 0 ? order[k - 1] : 0;
    if (k == 0 || count[j] != count[prev] || h1[j] != h1[prev] ||
        h2[j] != h2[prev]) {
      size.push_back(0);
    }
    f.group[j] = static_cast<int32_t>(size.size()) - 1;
    // Columns of a group come in increasing order here (ties break on x).
    f.function[j] = size.back()++;
  }
  f.num_groups = static_cast<int32_t>(size.size());
  // The most common group size (the smallest among equals).
  std::map<int32_t, int64_t> frequency;
  for (int32_t s : size) ++frequency[s];
  int32_t common = 1;
  int64_t best = -1;
  for (const auto& [s, times] : frequency) {
    if (times > best) {
      best = times;
      common = s;
    }
  }
  f.num_functions = std::max(1, common);
  const int k = f.num_functions;
  f.standard.assign(f.num_groups, 0);
  for (int32_t g = 0; g < f.num_groups; ++g) f.standard[g] = size[g] == k;
  f.first.assign(f.num_groups, -1);
  for (int32_t j = 0; j < n; ++j) {
    if (f.function[j] == 0) f.first[f.group[j]] = j;
    // Functions of a non-standard group beyond the common count fold onto
    // the last one (they only label unknowns for the preconditioner).
    f.function[j] = std::min(f.function[j], k - 1);
  }
  f.scale.assign(n, 0.0);
  for (int32_t j = 0; j < n; ++j) {
    if (!f.standard[f.group[j]]) f.scale[j] = norm[j] > 0 ? 1 / norm[j] : 1;
  }
  // Σ w a_g a_gᵀ over the rows of each standard group, in function order;
  // their sum is the Gram matrix of the shared whitening.
  const std::vector<double> group_gram = GroupGrams(rows, f);
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(k, k);
  for (int32_t g = 0; g < f.num_groups; ++g) {
    if (!f.standard[g]) continue;
    const double* gg = &group_gram[static_cast<size_t>(g) * k * k];
    for (int x = 0; x < k; ++x) {
      for (int y = 0; y < k; ++y) gram(x, y) += gg[x * k + y];
    }
  }
  // M = L⁻ᵀ; a Gram matrix that is not positive definite (a function never
  // varies independently) falls back to scaling each function.
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(k, k);
  Eigen::LLT<Eigen::MatrixXd> llt(gram);
  if (llt.info() == Eigen::Success && gram.allFinite()) {
    m = llt.matrixL().solve(Eigen::MatrixXd::Identity(k, k)).transpose();
  } else {
    for (int x = 0; x < k; ++x) {
      m(x, x) = gram(x, x) > 0 ? 1 / std::sqrt(gram(x, x)) : 1.0;
    }
  }
  if (!m.allFinite()) m = Eigen::MatrixXd::Identity(k, k);
  f.whitening.resize(static_cast<size_t>(k) * k);
  for (int x = 0; x < k; ++x) {
    for (int y = 0; y < k; ++y) f.whitening[x * k + y] = m(x, y);
  }
  WhitenPoorlySeparatedGroups(group_gram, &f);
  return f;
}

std::vector<double> TransformedCoefficients(const SparseRows& rows,
                                            const ColumnFunctions& f) {
  const int width = rows.width;
  const int k = f.num_functions;
  std::vector<double> out(rows.column.size(), 0.0);
  std::vector<double> a(k);
  for (int64_t i = 0; i < rows.num_rows; ++i) {
    const double sw = rows.weight.empty() ? 1.0 : std::sqrt(rows.weight[i]);
    const int64_t base = i * width;
    for (int e = 0; e < width; ++e) {
      const int32_t c = rows.column[base + e];
      if (c < 0) continue;
      const int32_t g = f.group[c];
      if (!f.standard[g]) {
        out[base + e] = rows.value[base + e] * f.scale[c] * sw;
        continue;
      }
      // The coefficient of z_{g,f(c)} is (Mᵀ a)_{f(c)}; the group's first
      // slot in this row carries it for the whole group, repeated slots of
      // one column keep theirs at zero.
      bool first_slot = true;
      for (int q = 0; q < e; ++q) {
        const int32_t d = rows.column[base + q];
        first_slot &=
            !(d >= 0 && f.group[d] == g && f.function[d] == f.function[c]);
      }
      if (!first_slot) continue;
      std::fill(a.begin(), a.end(), 0.0);
      for (int q = 0; q < width; ++q) {
        const int32_t d = rows.column[base + q];
        if (d >= 0 && f.group[d] == g) a[f.function[d]] += rows.value[base + q];
      }
      const double* mw = f.Whitening(g);
      double v = 0;
      for (int x = 0; x < k; ++x) v += mw[x * k + f.function[c]] * a[x];
      out[base + e] = v * sw;
    }
  }
  return out;
}

std::vector<double> OriginalVariables(const ColumnFunctions& f,
                                      const std::vector<double>& z) {
  const int32_t n = static_cast<int32_t>(z.size());
  const int k = f.num_functions;
  std::vector<double> x(n, 0.0);
  // The columns of each standard group by function.
  std::vector<int32_t> member(static_cast<size_t>(f.num_groups) * k, -1);
  for (int32_t j = 0; j < n; ++j) {
    if (f.standard[f.group[j]]) {
      member[static_cast<size_t>(f.group[j]) * k + f.function[j]] = j;
    } else {
      x[j] = z[j] * f.scale[j];
    }
  }
  for (int32_t g = 0; g < f.num_groups; ++g) {
    if (!f.standard[g]) continue;
    const int32_t* cols = &member[static_cast<size_t>(g) * k];
    const double* mw = f.Whitening(g);
    for (int a = 0; a < k; ++a) {
      double v = 0;
      for (int b = 0; b < k; ++b) v += mw[a * k + b] * z[cols[b]];
      x[cols[a]] = v;
    }
  }
  return x;
}

}  // namespace macrocal::solver_internal
