// Removing AtomicFileWriter's temporary files when the program is stopped by
// a signal.
//
// InstallSignalCleanup() sets a handler for SIGINT, SIGTERM and SIGHUP (a
// signal the process inherited as ignored stays ignored). The handler
// unlinks every temporary file currently registered, restores the signal's
// default action and raises it again, so the process still dies of the
// signal (a shell reports 128 + its number) and the destination keeps its
// old content. The handler is async-signal-safe: the registry is a fixed
// table of kMaxTempFiles paths of at most kMaxTempPathBytes bytes each, slots
// are claimed and released with lock-free atomics, and the handler calls
// only unlink(2), sigaction(2) and raise(3).
//
// AtomicFileWriter registers its temporary before creating it and releases
// the slot once the temporary is renamed or removed. A temporary that does
// not fit the table (path too long, table full) is not registered: a signal
// leaves it behind, as SIGKILL leaves every temporary behind; the next write
// to the same destination removes such stale files (atomic_file.h).
#ifndef MACROCAL_SIGNAL_CLEANUP_H_
#define MACROCAL_SIGNAL_CLEANUP_H_

#include <cstddef>
#include <string>

namespace macrocal {

inline constexpr int kMaxTempFiles = 16;
inline constexpr size_t kMaxTempPathBytes = 4096;  // including the NUL

// Installs the handlers (see above); calling it again is harmless.
void InstallSignalCleanup();

// Registers `path` for removal by the handler; returns the slot, or -1 when
// the path is empty, too long or the table is full.
int RegisterTempFile(const std::string& path);
// Releases a slot from RegisterTempFile; -1 is ignored.
void UnregisterTempFile(int slot);
// Number of slots in use (for tests).
int RegisteredTempFiles();

}  // namespace macrocal

#endif  // MACROCAL_SIGNAL_CLEANUP_H_
