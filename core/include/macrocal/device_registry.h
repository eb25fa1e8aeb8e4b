// DeviceRegistry: device ids (opaque strings from the input) <-> dense indices.
//
// Indices are assigned in first-seen order, so results are reproducible for a
// given file. Everything below the I/O layer works with indices.
//
// Ids are bytes in, the same bytes out: every reader refuses an id that is
// empty, not valid UTF-8, or holds a NUL, CR or LF byte (InvalidDeviceId),
// so an id written to JSON or CSV reads back as the same id.
#ifndef MACROCAL_DEVICE_REGISTRY_H_
#define MACROCAL_DEVICE_REGISTRY_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace macrocal {

// Why `id` cannot be a device id ("is empty", "is not valid UTF-8", "holds a
// NUL byte", ...), or nullptr when it can.
const char* InvalidDeviceId(std::string_view id);
// `text` quoted for a message, bytes that are not printable ASCII written as
// \xNN (at most 64 bytes shown).
std::string QuotedForMessage(std::string_view text);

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
