#include "host_log.h"

#include <cstdio>

#include <shadowbench/abi.h>

#include <core/thread_role.h>

namespace sb::loader {

void HostLog::write(int32_t level, const char* prefix, const char* message) {
  if (!message) message = "(null)";
  if (core::this_thread_role() == core::ThreadRole::Haptic) {
    uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= RING) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    Slot& s = ring_[head % RING];
    s.level = level;
    std::snprintf(s.text, sizeof s.text, "[%s] %s", prefix, message);
    head_.store(head + 1, std::memory_order_release);
    return;
  }
  std::string line = std::string("[") + prefix + "] " + message;
  std::lock_guard<std::mutex> lock(mutex_);
  pending_.push_back({level, std::move(line)});
}

void HostLog::drain(const std::function<void(const LogLine&)>& sink) {
  std::vector<LogLine> lines;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    lines.swap(pending_);
  }
  uint64_t tail = tail_.load(std::memory_order_relaxed);
  const uint64_t head = head_.load(std::memory_order_acquire);
  for (; tail != head; ++tail) {
    const Slot& s = ring_[tail % RING];
    lines.push_back({s.level, s.text});
  }
  tail_.store(tail, std::memory_order_release);
  // After the ring's lines: the loss is noticed once the lines before it are shown.
  const uint64_t dropped = dropped_.load(std::memory_order_relaxed);
  if (dropped > dropped_reported_) {
    lines.push_back({SB_LOG_WARN, "[host] " + std::to_string(dropped - dropped_reported_) +
                                      " log lines dropped (the haptic thread logged faster than the log is read)"});
    dropped_reported_ = dropped;
  }
  core::report_new_haptic_refusals([&](const char* method, uint64_t calls) {
    lines.push_back({SB_LOG_ERROR, std::string("[host] ") + method +
                                       " is main-thread only and was called from the haptic thread (a tick): refused "
                                       "with SB_ERR_STATE (" + std::to_string(calls) +
                                       (calls == 1 ? " call" : " calls") + " so far; later ones are refused silently)"});
  });
  static const char* const names[] = {"debug", "info", "warning", "error"};
  for (const LogLine& l : lines) {
    if (echo_ && l.level >= 1) {
      int lv = l.level < 0 ? 0 : (l.level > 3 ? 3 : l.level);
      std::fprintf(stderr, "shadowbench: %s: %s\n", names[lv], l.text.c_str());
    }
    sink(l);
  }
}

}  // namespace sb::loader
