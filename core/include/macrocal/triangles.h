// Triangles of an undirected graph: every set of three vertices joined
// pairwise by edges. Auto-calibration constrains the calibrated distances
// of each one by the triangle inequality.
#ifndef MACROCAL_TRIANGLES_H_
#define MACROCAL_TRIANGLES_H_

#include <array>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace macrocal {

// Every triangle once, as vertices a < b < c, sorted. `edges` may hold
// duplicates and both orientations of an edge; self-loops are ignored.
// Stops after limit + 1 triangles (so that a caller with a limit learns it
// is exceeded without listing them all). Cost O(Σ_edges min-degree)
// (forward adjacency, sorted intersections).
std::vector<std::array<int32_t, 3>> Triangles(
    int32_t num_vertices, const std::vector<std::pair<int32_t, int32_t>>& edges,
    int64_t limit = std::numeric_limits<int64_t>::max() - 1);

}  // namespace macrocal

#endif  // MACROCAL_TRIANGLES_H_
