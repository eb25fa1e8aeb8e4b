#include "macrocal/parameter_mapping.h"

#include <cstddef>
#include <numeric>

namespace macrocal {

ParameterMapping::ParameterMapping(int32_t num_devices, int num_slots)
    : num_devices_(num_devices),
      num_slots_(num_slots),
      parent_(static_cast<size_t>(num_devices) * num_slots),
      fixed_(parent_.size(), FixReason::kNone) {
  std::iota(parent_.begin(), parent_.end(), int64_t{0});
}

int64_t ParameterMapping::Root(int64_t key) {
  while (parent_[key] != key) {
    parent_[key] = parent_[parent_[key]];
    key = parent_[key];
  }
  return key;
}

void ParameterMapping::Fix(int32_t device, int slot, FixReason reason) {
  FixReason& f = fixed_[Key(device, slot)];
  if (f == FixReason::kNone || reason == FixReason::kModel) f = reason;
}

void ParameterMapping::Tie(int32_t device_a, int slot_a, int32_t device_b,
                           int slot_b) {
  const int64_t a = Root(Key(device_a, slot_a));
  const int64_t b = Root(Key(device_b, slot_b));
  if (a != b) parent_[b] = a;
}

FixReason ParameterMapping::fix_reason(int32_t device, int slot) const {
  return fixed_[Key(device, slot)];
}

void ParameterMapping::Finalize() {
  const int64_t n = static_cast<int64_t>(parent_.size());
  std::vector<uint8_t> root_fixed(n, 0);
  for (int64_t k = 0; k < n; ++k) {
    if (fixed_[k] != FixReason::kNone) root_fixed[Root(k)] = 1;
  }
  std::vector<int32_t> root_unknown(n, -1);
  unknown_.assign(n, -1);
  num_unknowns_ = 0;
  for (int64_t k = 0; k < n; ++k) {
    const int64_t r = Root(k);
    if (root_fixed[r]) continue;
    if (root_unknown[r] < 0) root_unknown[r] = num_unknowns_++;
    unknown_[k] = root_unknown[r];
  }
  // Members per unknown (counting sort by unknown).
  member_start_.assign(num_unknowns_ + 1, 0);
  for (int64_t k = 0; k < n; ++k) {
    if (unknown_[k] >= 0) ++member_start_[unknown_[k] + 1];
  }
  for (int32_t u = 0; u < num_unknowns_; ++u) {
    member_start_[u + 1] += member_start_[u];
  }
  members_.assign(member_start_[num_unknowns_], 0);
  std::vector<int64_t> at(member_start_.begin(), member_start_.end() - 1);
  owner_.assign(num_unknowns_, -2);
  for (int64_t k = 0; k < n; ++k) {
    const int32_t u = unknown_[k];
    if (u < 0) continue;
    members_[at[u]++] = k;
    const int32_t device = static_cast<int32_t>(k / num_slots_);
    if (owner_[u] == -2) {
      owner_[u] = device;
    } else if (owner_[u] != device) {
      owner_[u] = -1;
    }
  }
}

}  // namespace macrocal
