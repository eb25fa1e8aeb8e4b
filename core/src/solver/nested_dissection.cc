#include <metis.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>

#include "solver/cholmod_support.h"

namespace macrocal::solver_internal {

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

}  // namespace macrocal::solver_internal
