#include "macrocal/device_registry.h"

namespace macrocal {

int32_t DeviceRegistry::Intern(std::string_view id) {
  auto it = index_.find(id);
  if (it != index_.end()) return it->second;
  const int32_t index = size();
  names_.emplace_back(id);
  index_.emplace(names_.back(), index);
  return index;
}

int32_t DeviceRegistry::Find(std::string_view id) const {
  auto it = index_.find(id);
  return it == index_.end() ? -1 : it->second;
}

void DeviceRegistry::Reserve(size_t n) {
  names_.reserve(n);
  index_.reserve(n);
}

}  // namespace macrocal
