// DeviceRegistry: device ids (opaque strings from the input) <-> dense indices.
//
// Indices are assigned in first-seen order, so results are reproducible for a
// given file. Everything below the I/O layer works with indices. Lookups go
// through a flat open-addressing table of (hash, index) slots: one probe
// sequence in one array, and a string comparison only on a full hash match.
//
// Ids are bytes in, the same bytes out: every reader refuses an id that is
// empty, not valid UTF-8, or holds a NUL, CR or LF byte (InvalidDeviceId),
// so an id written to JSON or CSV reads back as the same id.
#ifndef MACROCAL_DEVICE_REGISTRY_H_
#define MACROCAL_DEVICE_REGISTRY_H_

#include <cstdint>
#include <string>
#include <string_view>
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
  // A slot: the high 32 bits of the id's hash and index + 1 (0: empty).
  static uint64_t HashOf(std::string_view id);
  void Grow(size_t slots);
  std::vector<std::string> names_;
  std::vector<uint64_t> slots_;  // size a power of two, at most half full
};

}  // namespace macrocal

#endif  // MACROCAL_DEVICE_REGISTRY_H_
