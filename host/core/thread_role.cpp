#include "thread_role.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>

#if defined(__linux__)
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace sb::core {
namespace {

// One slot per refused method, claimed by the first refusal. The service methods
// documented [main] are a few dozen at most; a call beyond the table is still refused.
struct Refusals {
  struct Slot {
    std::atomic<const char*> method{nullptr};
    std::atomic<uint64_t> calls{0};
    std::atomic<bool> reported{false};
  };
  std::array<Slot, 64> slots;
};

Refusals& refusals() {
  static Refusals r;  // constant-initialised: no allocation, safe from any thread
  return r;
}

bool same(const char* a, const char* b) { return a == b || (a && b && std::strcmp(a, b) == 0); }

Refusals::Slot* find_or_claim(const char* method) {
  for (Refusals::Slot& s : refusals().slots) {
    const char* m = s.method.load(std::memory_order_acquire);
    if (!m) {
      if (s.method.compare_exchange_strong(m, method, std::memory_order_acq_rel)) return &s;
      // Another thread claimed it: m is now its method.
    }
    if (same(m, method)) return &s;
  }
  return nullptr;
}

}  // namespace

bool refuse_on_haptic(const char* method) noexcept {
  if (this_thread_role() != ThreadRole::Haptic) return false;
  if (Refusals::Slot* s = find_or_claim(method ? method : "(unnamed)")) s->calls.fetch_add(1, std::memory_order_release);
  return true;
}

uint64_t haptic_refusals(const char* method) noexcept {
  for (Refusals::Slot& s : refusals().slots) {
    const char* m = s.method.load(std::memory_order_acquire);
    if (!m) break;
    if (same(m, method)) return s.calls.load(std::memory_order_acquire);
  }
  return 0;
}

void report_new_haptic_refusals(const std::function<void(const char*, uint64_t)>& fn) {
  for (Refusals::Slot& s : refusals().slots) {
    const char* m = s.method.load(std::memory_order_acquire);
    if (!m) break;
    const uint64_t calls = s.calls.load(std::memory_order_acquire);
    if (calls == 0 || s.reported.exchange(true, std::memory_order_acq_rel)) continue;
    fn(m, calls);
  }
}

const char* make_this_thread_background() noexcept {
#if defined(__linux__)
  // A thread's own nice value on Linux (the tid, not the process); never raise a lower one.
  const id_t tid = id_t(syscall(SYS_gettid));
  errno = 0;
  const int now = getpriority(PRIO_PROCESS, tid);
  if (errno == 0 && now >= 10) return "unchanged";
  if (setpriority(PRIO_PROCESS, tid, 10) == 0) return "nice 10";
#endif
  return "unchanged";
}

bool this_thread_is_background() noexcept {
#if defined(__linux__)
  int policy = 0;
  sched_param sp{};
  if (pthread_getschedparam(pthread_self(), &policy, &sp) == 0 && policy == SCHED_IDLE) return true;
  errno = 0;
  const int nice = getpriority(PRIO_PROCESS, id_t(syscall(SYS_gettid)));
  return errno == 0 && nice >= 10;
#else
  return false;
#endif
}

}  // namespace sb::core
