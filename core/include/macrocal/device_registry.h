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
// `\xNN` (at most 64 bytes shown).
std::string QuotedForMessage(std::string_view text);

class DeviceRegistry {
 public:
  // Index of `id`, adding it if new.
  int32_t Intern(std::string_view id);
  // Starts loading the table entry `id` would be found in: a batch of
  // Prefetch calls before the same Intern calls overlaps their cache misses.
  void Prefetch(std::string_view id) const;
  // Index of `id`, or -1 when unknown.
  int32_t Find(std::string_view id) const;
  const std::string& name(int32_t index) const { return names_[index]; }
  int32_t size() const { return static_cast<int32_t>(names_.size()); }
  const std::vector<std::string>& names() const { return names_; }
  void Reserve(size_t n);

 private:
  // One entry of the table. An id of at most 8 bytes is compared in the
  // slot itself (its bytes zero-padded in `prefix`), so a lookup touches
  // one cache line; a longer one is compared with names_[index - 1].
  struct Slot {
    uint64_t prefix = 0;  // the first 8 bytes of the id, zero-padded
    uint32_t tag = 0;     // hash bits 40-63 and min(length, 255)
    int32_t index = 0;    // index + 1; 0: empty
  };
  static uint64_t HashOf(std::string_view id);
  static Slot KeyOf(std::string_view id, uint64_t hash);
  // The slot holding `id`, or the empty slot where it would go.
  Slot& Probe(std::string_view id, const Slot& key, uint64_t hash);
  void Grow(size_t slots);
  std::vector<std::string> names_;
  // Memory for the table: 2 MiB aligned and on transparent huge pages when
  // it is that large (the lookups are random: with 4 KiB pages nearly each
  // one misses the TLB).
  template <typename T>
  struct TableAllocator {
    using value_type = T;
    TableAllocator() = default;
    template <typename U>
    TableAllocator(const TableAllocator<U>&) {}  // NOLINT: allocator rebind
    T* allocate(size_t n);
    void deallocate(T* p, size_t n);
    bool operator==(const TableAllocator&) const { return true; }
  };
  std::vector<Slot, TableAllocator<Slot>> slots_;  // a power of two, <= half
                                                   // full
};

}  // namespace macrocal

#endif  // MACROCAL_DEVICE_REGISTRY_H_
