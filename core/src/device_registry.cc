#include "macrocal/device_registry.h"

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
