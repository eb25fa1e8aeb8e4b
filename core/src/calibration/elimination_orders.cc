// The elimination orders a fit remembers for the next fit of the same
// network (EliminationOrders, calibration.h). A rank is stored per
// parameter (device · slots + slot, the first member of each unknown), so
// that it carries over to a fold whose stage keeps a different subset of
// the unknowns.
#include <cstdint>
#include <limits>
#include <vector>

#include "calibration/stage_solver.h"

namespace macrocal::calibration_internal {

std::vector<int64_t> StageSolver::RememberedOrder(
    const Stage& stage, const std::vector<int32_t>& expand) const {
  if (options_.elimination_orders == nullptr) return {};
  const auto& remembered = options_.elimination_orders->rank;
  const auto it = remembered.find(stage.description);
  if (it == remembered.end()) return {};
  const std::vector<int64_t>& rank_of_key = it->second;
  // Columns the remembered order does not know go last, in index order.
  constexpr int64_t kUnranked = std::numeric_limits<int64_t>::max() / 2;
  std::vector<int64_t> rank(expand.size());
  size_t known = 0;
  for (size_t c = 0; c < expand.size(); ++c) {
    const int64_t key = *mapping_.members_begin(expand[c]);
    const int64_t r =
        key < static_cast<int64_t>(rank_of_key.size()) ? rank_of_key[key] : -1;
    if (r >= 0) {
      rank[c] = r;
      ++known;
    } else {
      rank[c] = kUnranked + static_cast<int64_t>(c);
    }
  }
  if (10 * known < 9 * expand.size()) return {};
  return rank;
}

void StageSolver::RememberOrder(const Stage& stage,
                                const std::vector<int32_t>& expand,
                                const std::vector<int32_t>& order) const {
  if (options_.elimination_orders == nullptr || order.empty() ||
      order.size() != expand.size()) {
    return;
  }
  auto& remembered = options_.elimination_orders->rank;
  if (remembered.count(stage.description) > 0) return;
  std::vector<int64_t>& rank_of_key = remembered[stage.description];
  rank_of_key.assign(static_cast<size_t>(num_devices_) * num_slots_, -1);
  for (size_t k = 0; k < order.size(); ++k) {
    rank_of_key[*mapping_.members_begin(expand[order[k]])] =
        static_cast<int64_t>(k);
  }
}

}  // namespace macrocal::calibration_internal
