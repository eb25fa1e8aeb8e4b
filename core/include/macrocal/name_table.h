// NameTable: the one place an enum's values meet their names, in both
// directions. Each enum that is read from or written to text (methods,
// gauges, losses, statuses, ...) defines one table; ToString and Parse
// functions are one line each over it, and an unknown name is an error
// listing every allowed one, in the table's order.
#ifndef MACROCAL_NAME_TABLE_H_
#define MACROCAL_NAME_TABLE_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>

#include "macrocal/status.h"

namespace macrocal {

template <typename Enum, size_t N>
struct NameTable {
  std::pair<Enum, const char*> entries[N];
  const char* what;  // what the names name, for messages: "method"

  // The name of `value`; "unknown" for a value not in the table.
  const char* Name(Enum value) const {
    for (const auto& [v, name] : entries) {
      if (v == value) return name;
    }
    return "unknown";
  }

  // "a, b or c".
  std::string Choices() const {
    std::string text;
    for (size_t i = 0; i < N; ++i) {
      if (i > 0) text += i + 1 == N ? " or " : ", ";
      text += entries[i].second;
    }
    return text;
  }

  // The value named `name`, or kInvalidArgument "unknown method 'x'
  // (choose a, b or c)".
  Result<Enum> Parse(std::string_view name) const {
    for (const auto& [v, n] : entries) {
      if (name == n) return v;
    }
    return InvalidArgument("unknown " + std::string(what) + " '" +
                           std::string(name) + "' (choose " + Choices() + ")");
  }
};

template <typename Enum, size_t N>
NameTable(const std::pair<Enum, const char*> (&)[N], const char*)
    -> NameTable<Enum, N>;

}  // namespace macrocal

#endif  // MACROCAL_NAME_TABLE_H_
