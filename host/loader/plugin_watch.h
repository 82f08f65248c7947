// --watch: notices that a plugin file changed on disk, once the change has settled (a
// compiler or a copy writing it is done), so the registry can reload it.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

namespace sb::loader {

class PluginWatcher {
 public:
  using Clock = std::chrono::steady_clock;
  // settle: how long a changed file must stay the same before it is reported.
  explicit PluginWatcher(double settle_s = 0.3) : settle_s_(settle_s) {}

  // [main] Watches path from its current state on (again: re-armed at its current state).
  void watch(const std::string& path);
  // [main] The watched files that changed (size, time or inode) and then stayed the same
  // for the settle time. Each change is reported once.
  std::vector<std::string> poll(Clock::time_point now = Clock::now());

 private:
  struct Signature {
    int64_t mtime_ns = -1;
    int64_t size = -1;
    uint64_t inode = 0;
    bool operator==(const Signature&) const = default;
  };
  struct File {
    std::string path;
    Signature known;    // what was loaded
    Signature pending;  // a change seen, not yet settled
    Clock::time_point pending_since;
    bool has_pending = false;
  };
  static Signature signature(const std::string& path);
  double settle_s_;
  std::vector<File> files_;
};

}  // namespace sb::loader
