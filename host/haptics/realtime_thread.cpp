#include "realtime_thread.h"

#include <dirent.h>
#include <pthread.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace sb::haptics {
namespace {

pid_t this_tid() { return pid_t(syscall(SYS_gettid)); }

// Every thread of this process (but the caller, unless include_self).
std::vector<pid_t> threads(bool include_self) {
  std::vector<pid_t> tids;
  DIR* d = opendir("/proc/self/task");
  if (!d) return tids;
  const pid_t self = this_tid();
  while (dirent* e = readdir(d)) {
    const long tid = std::strtol(e->d_name, nullptr, 10);
    if (tid > 0 && (include_self || pid_t(tid) != self)) tids.push_back(pid_t(tid));
  }
  closedir(d);
  return tids;
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool SANITIZER_MAPPINGS = true;
#else
constexpr bool SANITIZER_MAPPINGS = false;
#endif

std::string lock_memory(bool* locked) {
  *locked = false;
  if (SANITIZER_MAPPINGS) return "memory not locked (sanitizer build)";
  rlimit lim{};
  getrlimit(RLIMIT_MEMLOCK, &lim);
  if (geteuid() != 0 && lim.rlim_cur != RLIM_INFINITY)
    return "memory not locked (RLIMIT_MEMLOCK " + std::to_string(lim.rlim_cur / 1024) + " KiB)";
  // ONFAULT: lock pages as they are touched, not every reserved page (thread stacks, GL
  // heaps) at once; what the servo loop uses was preallocated and touched already.
#ifdef MCL_ONFAULT
  int rc = mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT);
  if (rc != 0 && errno == EINVAL) rc = mlockall(MCL_CURRENT | MCL_FUTURE);
#else
  const int rc = mlockall(MCL_CURRENT | MCL_FUTURE);
#endif
  if (rc != 0) return std::string("memory not locked (") + std::strerror(errno) + ")";
  *locked = true;
  return "memory locked";
}

// The nice value the thread can get, best first: RLIMIT_NICE (or CAP_SYS_NICE) decides.
int best_nice() {
  const pid_t tid = this_tid();
  errno = 0;
  const int current = getpriority(PRIO_PROCESS, id_t(tid));
  if (errno != 0) return 0;
  for (int n = -20; n < current; ++n)
    if (setpriority(PRIO_PROCESS, id_t(tid), n) == 0) return n;
  return current;
}

}  // namespace

RealtimeGrant make_this_thread_realtime(const RealtimeRequest& request) {
  RealtimeGrant g;
  if (!request.enabled) {
    g.text = "SCHED_OTHER (real-time scheduling not asked for)";
    return g;
  }
  std::string sched;
  const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
  sched_param sp{};
  sp.sched_priority = std::clamp(request.fifo_priority, lo, hi);
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    g.fifo = true;
    g.priority = sp.sched_priority;
    sched = "SCHED_FIFO " + std::to_string(g.priority);
  } else {
    g.nice = best_nice();
    sched = "SCHED_OTHER nice " + std::to_string(g.nice) + " (SCHED_FIFO " +
            (rc == EPERM ? std::string("not permitted") : std::strerror(rc)) + ")";
  }
  std::string memory = request.lock_memory ? lock_memory(&g.memory_locked) : "memory not locked (not asked for)";

  std::string pin = "not pinned";
  cpu_set_t mine;
  CPU_ZERO(&mine);
  if (request.pin && sched_getaffinity(0, sizeof mine, &mine) == 0) {
    const int usable = CPU_COUNT(&mine);
    if (usable >= 3) {
      int core = -1;
      for (int c = CPU_SETSIZE - 1; c >= 0 && core < 0; --c)
        if (CPU_ISSET(c, &mine)) core = c;
      cpu_set_t one, rest = mine;
      CPU_ZERO(&one);
      CPU_SET(core, &one);
      CPU_CLR(core, &rest);
      if (sched_setaffinity(0, sizeof one, &one) == 0) {
        g.core = core;
        g.others_mask = mine;
        for (pid_t tid : threads(false)) sched_setaffinity(tid, sizeof rest, &rest);  // a thread may have ended
        pin = "core " + std::to_string(core);
      } else {
        pin = std::string("not pinned (") + std::strerror(errno) + ")";
      }
    } else {
      pin = "not pinned (" + std::to_string(usable) + " cores)";
    }
  } else if (!request.pin) {
    pin = "not pinned (not asked for)";
  }
  g.text = sched + ", " + memory + ", " + pin;
  return g;
}

void release_pinning(const RealtimeGrant& grant) {
  if (grant.core < 0) return;
  for (pid_t tid : threads(true)) sched_setaffinity(tid, sizeof grant.others_mask, &grant.others_mask);
}

}  // namespace sb::haptics
