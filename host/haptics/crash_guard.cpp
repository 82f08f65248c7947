#include "crash_guard.h"

#include <sched.h>
#include <signal.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <exception>

#include <shadowbench/emergency_stop.h>

namespace sb::haptics {

namespace {

struct Slot {
  std::atomic<IDevice*> device{nullptr};
  std::atomic<IEmergencyStop*> stop{nullptr};
};

static_assert(std::atomic<IEmergencyStop*>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the handlers may only touch lock-free atomics");
Slot g_slots[MAX_GUARDED_DEVICES];
// Handlers inside emergency_stop_all. unguard_device does not return while one might
// still call the device it removes (see there).
std::atomic<int> g_stopping{0};

constexpr int FATAL_SIGNALS[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
constexpr int SIGNAL_COUNT = int(sizeof FATAL_SIGNALS / sizeof FATAL_SIGNALS[0]);
struct sigaction g_previous[SIGNAL_COUNT];
std::terminate_handler g_previous_terminate = nullptr;
bool g_installed = false;  // main only
// A fixed alternate stack: SIGSTKSZ is not a constant in every libc.
constexpr size_t ALT_STACK_BYTES = 64 * 1024;
alignas(64) char g_alt_stack[ALT_STACK_BYTES];

// Alternate stacks for servo threads, claimed without allocation (a device's own servo
// thread claims one inside its first tick). owner: the kernel thread id, 0 when free.
constexpr int THREAD_STACKS = 8;
struct ThreadStack {
  std::atomic<pid_t> owner{0};
  alignas(64) char bytes[ALT_STACK_BYTES];
};
ThreadStack g_thread_stacks[THREAD_STACKS];

pid_t this_tid() { return pid_t(::syscall(SYS_gettid)); }
bool thread_alive(pid_t tid) { return ::syscall(SYS_tgkill, ::getpid(), tid, 0) == 0 || errno != ESRCH; }

// [SECTION] async-signal-safe output (write(2) only)

void put(const char* s) {
  const ssize_t r = ::write(STDERR_FILENO, s, std::strlen(s));
  (void)r;  // nothing to do about a failed write while dying
}

void put_int(int v) {
  char b[16];
  int n = 0;
  unsigned u = v < 0 ? 0u - unsigned(v) : unsigned(v);
  do {
    b[n++] = char('0' + u % 10);
    u /= 10;
  } while (u && n < 15);
  if (v < 0) put("-");
  char out[16];
  for (int i = 0; i < n; ++i) out[i] = b[n - 1 - i];
  out[n] = '\0';
  put(out);
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGABRT: return "SIGABRT";
    default: return "signal";
  }
}

// [SECTION] handlers

extern "C" void on_fatal_signal(int sig) {
  const int n = emergency_stop_all();
  put("shadowbench: fatal ");
  put(signal_name(sig));
  put(": zero force commanded to ");
  put_int(n);
  put(" device(s)\n");
  // Die as the process would have without us: the previous disposition (the default
  // action, or a sanitizer's reporter), raised again. The signal is blocked while this
  // handler runs, so it is delivered with that disposition as soon as we return; a real
  // fault (SIGSEGV) would re-fault anyway.
  for (int i = 0; i < SIGNAL_COUNT; ++i) {
    if (FATAL_SIGNALS[i] != sig) continue;
    struct sigaction prev = g_previous[i];
    if (!(prev.sa_flags & SA_SIGINFO) && prev.sa_handler == SIG_IGN) prev.sa_handler = SIG_DFL;  // never survive
    ::sigaction(sig, &prev, nullptr);
  }
  ::raise(sig);
}

void on_terminate() {
  const int n = emergency_stop_all();
  put("shadowbench: fatal: std::terminate (an exception escaped, or a noexcept call threw): zero force commanded to ");
  put_int(n);
  put(" device(s)\n");
  if (g_previous_terminate) g_previous_terminate();  // the runtime's prints the exception, then aborts
  std::abort();
}

}  // namespace

void install_crash_handlers() {
  if (g_installed) return;
  g_installed = true;
  stack_t current{};
  if (::sigaltstack(nullptr, &current) == 0 && (current.ss_flags & SS_DISABLE)) {
    stack_t alt{};
    alt.ss_sp = g_alt_stack;
    alt.ss_size = sizeof g_alt_stack;
    ::sigaltstack(&alt, nullptr);
  }
  for (int i = 0; i < SIGNAL_COUNT; ++i) {
    struct sigaction sa {};
    sa.sa_handler = on_fatal_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_ONSTACK;
    ::sigaction(FATAL_SIGNALS[i], &sa, &g_previous[i]);
  }
  g_previous_terminate = std::set_terminate(on_terminate);
}

bool ensure_alt_signal_stack() noexcept {
  const int saved_errno = errno;
  stack_t current{};
  if (::sigaltstack(nullptr, &current) != 0) return false;
  if (!(current.ss_flags & SS_DISABLE)) return true;  // one already (ours, or a sanitizer's)
  const pid_t tid = this_tid();
  // A free slot first; else one whose thread has exited (a device's servo thread that a
  // stop ended without telling us).
  for (int pass = 0; pass < 2; ++pass) {
    for (ThreadStack& t : g_thread_stacks) {
      pid_t expected = t.owner.load();
      if (expected != 0 && (pass == 0 || thread_alive(expected))) continue;
      if (!t.owner.compare_exchange_strong(expected, tid)) continue;
      stack_t alt{};
      alt.ss_sp = t.bytes;
      alt.ss_size = sizeof t.bytes;
      const bool ok = ::sigaltstack(&alt, nullptr) == 0;
      if (!ok) t.owner.store(0);
      errno = saved_errno;
      return ok;
    }
  }
  errno = saved_errno;
  return false;
}

void release_alt_signal_stack() noexcept {
  const int saved_errno = errno;
  const pid_t tid = this_tid();
  for (ThreadStack& t : g_thread_stacks) {
    if (t.owner.load() != tid) continue;
    stack_t off{};
    off.ss_flags = SS_DISABLE;
    ::sigaltstack(&off, nullptr);
    t.owner.store(0);
  }
  errno = saved_errno;
}

bool guard_device(IDevice* device) {
  if (!device) return false;
  auto* stop = static_cast<IEmergencyStop*>(device->query_interface(SB_INTERFACE_EMERGENCY_STOP));
  if (!stop) return false;
  for (Slot& s : g_slots)
    if (s.device.load() == device) {
      s.stop.store(stop);
      return true;
    }
  for (Slot& s : g_slots) {
    IDevice* expected = nullptr;
    if (s.device.compare_exchange_strong(expected, device)) {
      s.stop.store(stop);
      return true;
    }
  }
  return false;
}

void unguard_device(IDevice* device) {
  if (!device) return;
  for (Slot& s : g_slots) {
    if (s.device.load() != device) continue;
    s.stop.store(nullptr);
    s.device.store(nullptr);
  }
  // All seq_cst: a handler increments g_stopping before it loads a slot, and we clear the
  // slot before we read g_stopping. If a handler loaded the old pointer, we see it
  // running and wait until it is done (it then kills the process), so the caller never
  // closes a device under a handler's feet. A handler on this very thread interrupts us
  // and never returns here, so this cannot wait for itself.
  while (g_stopping.load() > 0) sched_yield();
}

int emergency_stop_all() noexcept {
  g_stopping.fetch_add(1);
  int n = 0;
  for (Slot& s : g_slots) {
    if (IEmergencyStop* stop = s.stop.load()) {
      stop->emergency_stop();
      ++n;
    }
  }
  g_stopping.fetch_sub(1);
  return n;
}

}  // namespace sb::haptics
