#include "solver/cholmod_support.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <sstream>

#include "huge_pages.h"

namespace macrocal::solver_internal {

const char* OrderingName(int ordering) {
  switch (ordering) {
    case CHOLMOD_NATURAL:
      return "natural";
    case CHOLMOD_GIVEN:
      return "given";
    case CHOLMOD_AMD:
      return "AMD";
    case CHOLMOD_METIS:
      return "METIS";
    case CHOLMOD_NESDIS:
      return "NESDIS";
    case CHOLMOD_COLAMD:
      return "COLAMD";
    case CHOLMOD_POSTORDERED:
      return "postordered";
    default:
      return "unknown";
  }
}

namespace {

// The first number in a file, or 0 (a missing file, "max").
double NumberInFile(const char* path) {
  std::ifstream in(path);
  double v = 0;
  return in >> v && v > 0 ? v : 0;
}

}  // namespace

double AvailableMemoryBytes() {
  double available = 0;
  std::ifstream meminfo("/proc/meminfo");
  std::string line;
  while (std::getline(meminfo, line)) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream fields(line.substr(13));
    double kib = 0;
    if (fields >> kib && kib > 0) available = kib * 1024;
  }
  if (available == 0) {
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long page = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) {
      available = static_cast<double>(pages) * static_cast<double>(page);
    }
  }
  // In a container the cgroup's limit (v2) binds first.
  const double limit = NumberInFile("/sys/fs/cgroup/memory.max");
  if (limit > 0) {
    const double used = NumberInFile("/sys/fs/cgroup/memory.current");
    const double left = limit > used ? limit - used : 0;
    available = available > 0 ? std::min(available, left) : left;
  }
  return available;
}

namespace {

// --- Transparent huge pages for CHOLMOD's large blocks ----------------------
//
// CHOLMOD writes its large blocks (the factor, the permuted copies of the
// system) right after allocating them, so a large solve spends much of its
// time in page faults (huge_pages.h). The allocator stays malloc; only the
// advice is added.

#if defined(SUITESPARSE_MAIN_VERSION) && SUITESPARSE_MAIN_VERSION < 7
void* (*previous_malloc)(size_t) = nullptr;
void* (*previous_calloc)(size_t, size_t) = nullptr;
void* (*previous_realloc)(void*, size_t) = nullptr;

void* AdvisedMalloc(size_t bytes) {
  void* p = previous_malloc(bytes);
  AdviseHugePages(p, bytes);
  return p;
}
void* AdvisedCalloc(size_t count, size_t size) {
  void* p = previous_calloc(count, size);
  size_t bytes = 0;
  if (!__builtin_mul_overflow(count, size, &bytes)) AdviseHugePages(p, bytes);
  return p;
}
void* AdvisedRealloc(void* old, size_t bytes) {
  void* p = previous_realloc(old, bytes);
  AdviseHugePages(p, bytes);
  return p;
}
#endif

}  // namespace

// Wraps SuiteSparse's allocation functions (process-wide) once, before the
// first solve; free is untouched, so blocks from before stay valid.
void UseHugePagesForLargeBlocks() {
#if defined(SUITESPARSE_MAIN_VERSION) && SUITESPARSE_MAIN_VERSION < 7
  static std::once_flag once;
  std::call_once(once, [] {
    previous_malloc = SuiteSparse_config.malloc_func;
    previous_calloc = SuiteSparse_config.calloc_func;
    previous_realloc = SuiteSparse_config.realloc_func;
    if (previous_malloc == nullptr || previous_calloc == nullptr ||
        previous_realloc == nullptr) {
      return;
    }
    SuiteSparse_config.malloc_func = AdvisedMalloc;
    SuiteSparse_config.calloc_func = AdvisedCalloc;
    SuiteSparse_config.realloc_func = AdvisedRealloc;
  });
#endif
}

}  // namespace macrocal::solver_internal
