// DeviceRegistry: device ids (opaque strings from the input) <-> dense indices.
//
// Indices are assigned in first-seen order, so results are reproducible for a
// given file. Everything below the I/O layer works with indices.
#ifndef MACROCAL_DEVICE_REGISTRY_H_
#define MACROCAL_DEVICE_REGISTRY_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace macrocal {

class DeviceRegistry {
 public:
  // Index of `id`, adding it if new.
  int32_t Intern(std::string_view id);
  // Index of `id`, or -1 when unknown.
  int32_t Find(std::string_view id) const;
  const std::string& name(int32_t index) const { return names_[index]; }
  int32_t size() const { return static_cast<int32_t>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  void Reserve(size_t n);

 private:
  struct Hash {
    using is_transparent = void;
    size_t operator()(std::string_view s) const {
      return std::hash<std::string_view>()(s);
    }
  };
  std::vector<std::string> names_;
  std::unordered_map<std::string, int32_t, Hash, std::equal_to<>> index_;
};

}  // namespace macrocal

#endif  // MACROCAL_DEVICE_REGISTRY_H_
