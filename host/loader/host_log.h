// The host log. Lines from the haptic thread go into a fixed ring (no allocation, no
// lock); other threads take a mutex. The main thread drains both each frame. A line the
// full ring could not take is counted, and the next drain says how many were lost
// ("N log lines dropped"), as it says once which [main] service the haptic thread
// called and was refused (core::refuse_on_haptic).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace sb::loader {

struct LogLine {
  int32_t level;
  std::string text;  // "[plugin_id] message"
};

class HostLog {
 public:
  // [any] Never blocks on the haptic thread.
  void write(int32_t level, const char* prefix, const char* message);
  // [main] Hands every pending line to sink in order of arrival per source, then a
  // warning for lines dropped since the last drain and an error for each newly refused
  // haptic-thread call.
  void drain(const std::function<void(const LogLine&)>& sink);
  // [any] Lines dropped because the haptic ring was full, since construction.
  uint64_t dropped() const { return dropped_.load(); }
  // [any] Lines the haptic ring holds at most between two drains.
  static constexpr size_t ring_capacity() { return RING; }
  // Print drained lines to stderr as they come (default on).
  void set_echo(bool echo) { echo_ = echo; }
  bool echo() const { return echo_; }

 private:
  static constexpr size_t RING = 256;
  struct Slot {
    int32_t level;
    char text[256];
  };
  std::array<Slot, RING> ring_{};
  std::atomic<uint64_t> head_{0}, tail_{0};  // single producer (haptic), single consumer (main)
  std::atomic<uint64_t> dropped_{0};
  uint64_t dropped_reported_ = 0;  // main only
  std::mutex mutex_;
  std::vector<LogLine> pending_;
  bool echo_ = true;
};

}  // namespace sb::loader
