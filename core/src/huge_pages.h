// Transparent huge pages for large buffers (internal to core).
//
// Large blocks are touched page by page right after they are allocated, so
// filling them costs one page fault per 4 KiB: ~500 000 faults for a 2 GB
// buffer, each costly on a virtual machine. Where transparent huge pages are
// on request ("madvise", Debian's default) asking for them cuts the faults
// ~100-fold. Advice only: without THP in the kernel nothing changes.
#ifndef MACROCAL_CORE_SRC_HUGE_PAGES_H_
#define MACROCAL_CORE_SRC_HUGE_PAGES_H_

#include <cstddef>

namespace macrocal {

// Advises huge pages for the whole 2 MiB pages inside [p, p + bytes) when the
// block is at least 4 MiB.
void AdviseHugePages(const void* p, size_t bytes);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_HUGE_PAGES_H_
