#include "macrocal/signal_cleanup.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstring>

namespace macrocal {
namespace {

enum SlotState : int { kFree = 0, kFilling = 1, kArmed = 2 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[kMaxTempPathBytes];
};

static_assert(std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

Slot slots[kMaxTempFiles];

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void RemoveTempFilesAndDie(int signal_number) {
  for (Slot& slot : slots) {
    if (slot.state.load(std::memory_order_acquire) == kArmed) {
      ::unlink(slot.path);
    }
  }
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  ::sigaction(signal_number, &default_action, nullptr);
  // Blocked while this handler runs; delivered, with the default action,
  // as soon as it returns.
  ::raise(signal_number);
}

}  // namespace

void InstallSignalCleanup() {
  for (int signal_number : kSignals) {
    struct sigaction previous {};
    if (::sigaction(signal_number, nullptr, &previous) != 0) continue;
    if (previous.sa_handler == SIG_IGN) continue;  // e.g. under nohup
    struct sigaction action {};
    action.sa_handler = &RemoveTempFilesAndDie;
    sigfillset(&action.sa_mask);  // no other signal interrupts the cleanup
    action.sa_flags = 0;
    ::sigaction(signal_number, &action, nullptr);
  }
}

int RegisterTempFile(const std::string& path) {
  if (path.empty() || path.size() >= kMaxTempPathBytes ||
      path.find('\0') != std::string::npos) {
    return -1;
  }
  for (int i = 0; i < kMaxTempFiles; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kFilling,
                                                std::memory_order_acquire)) {
      continue;
    }
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(kArmed, std::memory_order_release);
    return i;
  }
  return -1;
}

void UnregisterTempFile(int slot) {
  if (slot < 0 || slot >= kMaxTempFiles) return;
  slots[slot].state.store(kFree, std::memory_order_release);
}

int RegisteredTempFiles() {
  int n = 0;
  for (const Slot& slot : slots) {
    if (slot.state.load(std::memory_order_acquire) != kFree) ++n;
  }
  return n;
}

}  // namespace macrocal
