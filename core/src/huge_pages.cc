#include "huge_pages.h"

#include <sys/mman.h>

#include <cstdint>

namespace macrocal {

void AdviseHugePages([[maybe_unused]] const void* p,
                     [[maybe_unused]] size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr uintptr_t kHugePage = uintptr_t{2} << 20;
  constexpr size_t kMinBytes = size_t{4} << 20;
  if (p == nullptr || bytes < kMinBytes) return;
  const uintptr_t address = reinterpret_cast<uintptr_t>(p);
  const uintptr_t first = (address + kHugePage - 1) & ~(kHugePage - 1);
  const uintptr_t last = (address + bytes) & ~(kHugePage - 1);
  if (last > first) {
    ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#endif
}

}  // namespace macrocal
