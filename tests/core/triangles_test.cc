#include "macrocal/triangles.h"

#include <gtest/gtest.h>

#include <random>
#include <set>

namespace macrocal {
namespace {

TEST(Triangles, MatchBruteForceOnRandomGraphs) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int32_t n = 1 + static_cast<int32_t>(rng() % 12);
    std::uniform_real_distribution<double> u(0, 1);
    const double density = u(rng);
    std::vector<std::vector<bool>> adjacent(n, std::vector<bool>(n, false));
    std::vector<std::pair<int32_t, int32_t>> edges;
    for (int32_t a = 0; a < n; ++a) {
      for (int32_t b = 0; b < n; ++b) {
        if (a == b || u(rng) > density) continue;
        adjacent[a][b] = adjacent[b][a] = true;
        edges.emplace_back(a, b);  // both orientations and repeats occur
        if (u(rng) < 0.2) edges.emplace_back(a, b);
      }
    }
    if (n > 0 && u(rng) < 0.3) edges.emplace_back(0, 0);  // ignored
    std::set<std::array<int32_t, 3>> expected;
    for (int32_t a = 0; a < n; ++a) {
      for (int32_t b = a + 1; b < n; ++b) {
        for (int32_t c = b + 1; c < n; ++c) {
          if (adjacent[a][b] && adjacent[b][c] && adjacent[a][c]) {
            expected.insert({a, b, c});
          }
        }
      }
    }
    const std::vector<std::array<int32_t, 3>> found = Triangles(n, edges);
    const std::set<std::array<int32_t, 3>> unique(found.begin(), found.end());
    EXPECT_EQ(unique.size(), found.size()) << "a triangle listed twice";
    EXPECT_EQ(unique, expected) << "trial " << trial << ", n " << n;
  }
}

TEST(Triangles, CliqueHasEveryTriple) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  const int32_t n = 32;  // the paper's testbed: all ordered pairs
  for (int32_t a = 0; a < n; ++a) {
    for (int32_t b = 0; b < n; ++b) {
      if (a != b) edges.emplace_back(a, b);
    }
  }
  EXPECT_EQ(Triangles(n, edges).size(), 4960u);  // C(32, 3)
}

}  // namespace
}  // namespace macrocal
