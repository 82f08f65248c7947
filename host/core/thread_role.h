// Which host thread this is, so host services can refuse calls their ABI note forbids
// (a [main] service called from the haptic thread) in every build, and debug builds can
// assert the thread notes of host calls into plugins.
#pragma once

#include <cassert>
#include <cstdint>
#include <functional>

namespace sb::core {

enum class ThreadRole { Other, Main, Haptic };

inline ThreadRole& this_thread_role() {
  thread_local ThreadRole role = ThreadRole::Other;
  return role;
}

// [any] For a host service method documented [main]: true when the caller is the haptic
// thread, which must not touch main-thread state (the scene, the view centre, OpenAL).
// The call is then counted per method (lock-free, no allocation: a fixed table) so the
// main thread can log it once; the method refuses it (SB_ERR_STATE, or does nothing when
// it returns void). method: a string literal such as "IScene::set_view".
bool refuse_on_haptic(const char* method) noexcept;
// [any] How many calls to method were refused so far in this process.
uint64_t haptic_refusals(const char* method) noexcept;
// [main] Calls fn(method, calls) once for each method whose first refusal has not been
// reported yet; later refusals of the same method are counted but not reported again.
void report_new_haptic_refusals(const std::function<void(const char* method, uint64_t calls)>& fn);

// [any] Puts the calling thread behind the interactive ones for the CPU, for background
// analyses: nice 10 (its own nice value on Linux; needs no privilege). A servo or main
// thread at nice 0 that wakes then preempts it at once (CFS weights 1024 to 110), and it
// still gets a tenth of a busy core. The lowest class (SCHED_IDLE, or nice 19) starved
// the analysis here: with one busy thread at nice 0 beside a few compilers, a job of a
// fraction of a second took minutes. Threads it starts afterwards inherit the value.
// Returns what it got ("nice 10" or "unchanged").
const char* make_this_thread_background() noexcept;
// [any] Whether the calling thread runs at nice 10 or above (or in SCHED_IDLE).
bool this_thread_is_background() noexcept;

}  // namespace sb::core

// [main] / [haptic] checks on host calls into plugins; compiled out in release builds.
#define SB_ASSERT_THREAD(r) \
  assert(::sb::core::this_thread_role() == (r) && "ABI thread rule broken: see the method's [thread] note")
// For [main] methods that tests also call from their own threads: never the haptic thread.
#define SB_ASSERT_NOT_HAPTIC() \
  assert(::sb::core::this_thread_role() != ::sb::core::ThreadRole::Haptic && "a [main] call from the haptic thread")
