#include "stop_signals.h"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <thread>

#include <haptics/crash_guard.h>

namespace sb::app {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
std::atomic<const char*> g_exit_safe{nullptr};  // what the open ExitSafeSection is doing
int g_wake[2] = {-1, -1};                       // handler -> watchdog
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free &&
              std::atomic<const char*>::is_always_lock_free, "the handler needs lock-free atomics");

extern "C" void on_stop_signal(int sig) {
  const int saved = errno;
  g_signal.store(sig);
  g_stop.store(true);
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = ::write(g_wake[1], &byte, 1);  // non-blocking: a full pipe is awake anyway
  errno = saved;
}

void put(const char* s) { [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, s, std::strlen(s)); }

// Sleeps on the pipe; after a stop, gives the app kStopGraceS to notice, then ends the
// process if it is still inside an ExitSafeSection.
void watchdog() {
  for (;;) {
    char buf[16];
    const ssize_t n = ::read(g_wake[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    ::poll(nullptr, 0, int(kStopGraceS * 1000));
    const char* doing = g_exit_safe.load();
    if (!g_stop.load()) continue;
    const int sig = g_signal.load();
    if (!doing) {
      // A device may be open: the ordered shutdown zeroes force first. Devices leave the
      // crash guard's table as they close, so one still there after kStuckShutdownS means
      // the shutdown is stuck, and the emergency stop is the only zero left to command.
      ::poll(nullptr, 0, int((kStuckShutdownS - kStopGraceS) * 1000));
      if (haptics::emergency_stop_all() == 0) continue;  // closed: the shutdown goes on
      put("shadowbench: the shutdown did not finish; zero force commanded through the emergency stop\n");
      ::_exit(stopped_status());
    }
    put("shadowbench: stopped by ");
    put(sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a stop request");
    put(" while ");
    put(doing);
    put("\n");
    ::_exit(stopped_status());
  }
}

}  // namespace

void install_stop_signals() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  if (::pipe2(g_wake, O_CLOEXEC) == 0) {
    ::fcntl(g_wake[1], F_SETFL, O_NONBLOCK);
    std::thread(watchdog).detach();
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;  // reads and waits elsewhere go on; the flag is checked
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

bool stop_requested() noexcept { return g_stop.load(std::memory_order_relaxed); }
int stop_signal() noexcept { return g_signal.load(std::memory_order_relaxed); }

void request_stop() noexcept {
  g_stop.store(true);
  if (g_wake[1] >= 0) {
    const char byte = 1;
    [[maybe_unused]] const ssize_t n = ::write(g_wake[1], &byte, 1);
  }
}

int stopped_status() noexcept {
  const int sig = g_signal.load(std::memory_order_relaxed);
  return 128 + (sig > 0 ? sig : SIGTERM);
}

ExitSafeSection::ExitSafeSection(const char* doing) noexcept : previous_(g_exit_safe.exchange(doing)) {}
ExitSafeSection::~ExitSafeSection() { g_exit_safe.store(previous_); }

}  // namespace sb::app
