#include "macrocal/device_registry.h"

#include <sys/mman.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

namespace macrocal {
namespace {

// Length of the well-formed UTF-8 sequence at s[0] (RFC 3629: no overlong
// forms, no surrogates, at most U+10FFFF), or 0.
size_t Utf8SequenceLength(std::string_view s) {
  const auto byte = [&](size_t i) { return static_cast<unsigned char>(s[i]); };
  const unsigned char c = byte(0);
  if (c < 0x80) return 1;
  size_t n;
  unsigned char lo = 0x80, hi = 0xBF;  // bounds of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (s.size() < n || byte(1) < lo || byte(1) > hi) return 0;
  for (size_t i = 2; i < n; ++i) {
    if (byte(i) < 0x80 || byte(i) > 0xBF) return 0;
  }
  return n;
}

}  // namespace

const char* InvalidDeviceId(std::string_view id) {
  if (id.empty()) return "is empty";
  for (size_t i = 0; i < id.size();) {
    const char c = id[i];
    if (c == '\0') return "holds a NUL byte";
    if (c == '\r' || c == '\n') return "holds a line break (CR or LF)";
    const size_t n = Utf8SequenceLength(id.substr(i));
    if (n == 0) return "is not valid UTF-8";
    i += n;
  }
  return nullptr;
}

std::string QuotedForMessage(std::string_view text) {
  constexpr size_t kMaxShown = 64;
  static const char kHex[] = "0123456789abcdef";
  std::string out = "'";
  for (size_t i = 0; i < text.size() && i < kMaxShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (text.size() > kMaxShown) out += "...";
  return out + "'";
}

uint64_t DeviceRegistry::HashOf(std::string_view id) {
  // Eight bytes at a time, each word mixed by a multiply and a shift (ids
  // are short: "n60867", "rx-12", a MAC address).
  constexpr uint64_t kMul = 0x9E3779B97F4A7C15ULL;
  uint64_t h = id.size() * kMul;
  const char* p = id.data();
  size_t n = id.size();
  const auto mix = [&](uint64_t word) {
    h = (h ^ word) * kMul;
    h ^= h >> 29;
  };
  for (; n >= 8; p += 8, n -= 8) {
    uint64_t word;
    std::memcpy(&word, p, 8);
    mix(word);
  }
  if (n > 0) {
    uint64_t word = 0;
    std::memcpy(&word, p, n);
    mix(word);
  }
  h *= 0xff51afd7ed558ccdULL;
  return h ^ (h >> 32);
}

DeviceRegistry::Slot DeviceRegistry::KeyOf(std::string_view id, uint64_t hash) {
  Slot key;
  std::memcpy(&key.prefix, id.data(), std::min<size_t>(id.size(), 8));
  key.tag = static_cast<uint32_t>(hash >> 40) << 8 |
            static_cast<uint32_t>(std::min<size_t>(id.size(), 255));
  return key;
}

DeviceRegistry::Slot& DeviceRegistry::Probe(std::string_view id,
                                            const Slot& key, uint64_t hash) {
  const size_t mask = slots_.size() - 1;
  for (size_t i = static_cast<size_t>(hash) & mask;; i = (i + 1) & mask) {
    Slot& slot = slots_[i];
    if (slot.index == 0) return slot;
    if (slot.tag == key.tag && slot.prefix == key.prefix &&
        (id.size() <= 8 || names_[static_cast<size_t>(slot.index - 1)] == id)) {
      return slot;
    }
  }
}

template <typename T>
T* DeviceRegistry::TableAllocator<T>::allocate(size_t n) {
  constexpr size_t kHuge = size_t{2} << 20;
  const size_t bytes = n * sizeof(T);
  if (bytes < kHuge) return std::allocator<T>().allocate(n);
  const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
  void* p = std::aligned_alloc(kHuge, rounded);
  if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // advice: failure changes nothing
#endif
  return static_cast<T*>(p);
}

template <typename T>
void DeviceRegistry::TableAllocator<T>::deallocate(T* p, size_t n) {
  if (n * sizeof(T) < (size_t{2} << 20)) {
    std::allocator<T>().deallocate(p, n);
  } else {
    std::free(p);
  }
}

// Every user of the table (an implicit copy in another file included).
template struct DeviceRegistry::TableAllocator<DeviceRegistry::Slot>;

void DeviceRegistry::Grow(size_t slots) {
  slots_.clear();
  slots_.shrink_to_fit();
  slots_.resize(slots);
  for (size_t k = 0; k < names_.size(); ++k) {
    const uint64_t hash = HashOf(names_[k]);
    const Slot key = KeyOf(names_[k], hash);
    Slot& slot = Probe(names_[k], key, hash);
    slot = key;
    slot.index = static_cast<int32_t>(k + 1);
  }
}

int32_t DeviceRegistry::Intern(std::string_view id) {
  if (2 * (names_.size() + 1) > slots_.size()) {
    Grow(std::max<size_t>(64, 2 * slots_.size()));
  }
  const uint64_t hash = HashOf(id);
  const Slot key = KeyOf(id, hash);
  Slot& slot = Probe(id, key, hash);
  if (slot.index != 0) return slot.index - 1;
  const int32_t index = size();
  names_.emplace_back(id);
  slot = key;
  slot.index = index + 1;
  return index;
}

void DeviceRegistry::Prefetch(std::string_view id) const {
  if (slots_.empty()) return;
  const size_t i = static_cast<size_t>(HashOf(id)) & (slots_.size() - 1);
  __builtin_prefetch(&slots_[i]);
}

int32_t DeviceRegistry::Find(std::string_view id) const {
  if (slots_.empty()) return -1;
  const uint64_t hash = HashOf(id);
  const Slot key = KeyOf(id, hash);
  const Slot& slot = const_cast<DeviceRegistry*>(this)->Probe(id, key, hash);
  return slot.index - 1;
}

void DeviceRegistry::Reserve(size_t n) {
  names_.reserve(n);
  size_t slots = 64;
  while (slots < 2 * n) slots *= 2;
  if (slots > slots_.size()) Grow(slots);
}

}  // namespace macrocal
