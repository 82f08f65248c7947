// Real-time scheduling for the servo thread, asked for and recorded, never required.
//
//   Supports:
//     - SCHED_FIFO at a moderate priority where permitted (root, CAP_SYS_NICE or
//       RLIMIT_RTPRIO), else the best nice value setpriority allows (-20 .. 0)
//     - mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) where it cannot starve the process:
//       with CAP_IPC_LOCK (root) or an unlimited RLIMIT_MEMLOCK (a limited one would make
//       later allocations fail once it is reached); not under AddressSanitizer, whose
//       terabytes of shadow mappings cannot be locked
//     - pinning, with 3 or more cores: the servo thread alone on the last core it may use,
//       every other thread of the process (main and render, OpenAL's mixer, Mesa's, the
//       sheet-crossings worker) moved off it; threads made later inherit that from their
//       creator. With 2 cores nothing is pinned: one core for everything else is too few
//   Limits:
//     - isolating the core from other processes (isolcpus, cpusets): the system's business
#pragma once

#include <sched.h>

#include <string>

namespace sb::haptics {

struct RealtimeRequest {
  bool enabled = true;        // false: leave the thread as it is (and say so)
  int fifo_priority = 80;     // SCHED_FIFO priority asked for (clamped to the system's range)
  bool lock_memory = true;
  bool pin = true;            // with >= 3 usable cores
};

// What the servo thread got, for the UI and the report.
struct RealtimeGrant {
  bool fifo = false;
  int priority = 0;           // SCHED_FIFO priority, when fifo
  int nice = 0;               // the thread's nice value, when not fifo
  bool memory_locked = false;
  int core = -1;              // the core it is pinned to, or -1
  cpu_set_t others_mask{};    // what the other threads were allowed before (when pinned)
  std::string text;           // "SCHED_FIFO 80, memory locked, core 3"
};

// [the servo thread, before its first tick] Asks for what request says, for the calling
// thread; allocates (the text, /proc reads), so never call it from a tick.
RealtimeGrant make_this_thread_realtime(const RealtimeRequest& request);
// [main, after the servo thread ended] Gives every thread of the process (the caller
// too) the cores it had before grant pinned the servo thread (no-op when none was).
void release_pinning(const RealtimeGrant& grant);

}  // namespace sb::haptics
