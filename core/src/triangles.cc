#include "macrocal/triangles.h"

#include <algorithm>

namespace macrocal {

std::vector<std::array<int32_t, 3>> Triangles(
    int32_t num_vertices, const std::vector<std::pair<int32_t, int32_t>>& edges,
    int64_t limit) {
  // Forward adjacency: each edge stored once, at its smaller vertex.
  std::vector<std::vector<int32_t>> higher(static_cast<size_t>(num_vertices));
  for (auto [a, b] : edges) {
    if (a == b) continue;
    if (a > b) std::swap(a, b);
    higher[a].push_back(b);
  }
  for (auto& list : higher) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  std::vector<std::array<int32_t, 3>> out;
  for (int32_t a = 0; a < num_vertices; ++a) {
    const std::vector<int32_t>& na = higher[a];
    for (size_t i = 0; i < na.size(); ++i) {
      const int32_t b = na[i];
      const std::vector<int32_t>& nb = higher[b];
      // c > b, adjacent to both: the tail of na after b against nb.
      auto x = na.begin() + static_cast<std::ptrdiff_t>(i) + 1;
      auto y = nb.begin();
      while (x != na.end() && y != nb.end()) {
        if (*x < *y) {
          ++x;
        } else if (*y < *x) {
          ++y;
        } else {
          out.push_back({a, b, *x});
          if (static_cast<int64_t>(out.size()) > limit) return out;
          ++x;
          ++y;
        }
      }
    }
  }
  return out;
}

}  // namespace macrocal
