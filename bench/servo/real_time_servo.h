// What the benchmarks of the tick under load share: the servo loop run in real time (its
// own thread at the servo rate) while a second thread does the frame loop's work every
// 16 ms by the clock, the whole tick's statistics as the haptic thread measures them
// (haptics::TickStats: median, p99, p99.9, max), and the bare tick to compare with (a
// trivial mode, the same loop and device).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>

#include <shadowbench/mode.h>

#include "core/shadow_frame.h"
#include "haptics/servo_loop.h"

namespace sb::bench {

// A mode that asks for nothing: the bare servo path (device -> mode -> filter -> device).
class BareMode final : public sb::IMode {
 public:
  void destroy() noexcept override {}
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return nullptr; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    for (int i = 0; i < 3; ++i) out->force_n[i] = -0.1 * in->probe.velocity[i];
    return SB_OK;
  }
  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }
};

// The servo loop in real time for `seconds`, while during(loop) runs on a second thread
// every 16 ms by the clock (sleep_until a deadline, so a slow call does not stretch the
// cadence; a late one runs at once). The stats cover every tick, the first second's
// (before during() starts) too; *calls says how often during() ran; *scheduling what the
// servo thread got from the system.
inline haptics::TickStats run_real_time(core::ShadowFrameExchange& frames, sb::IMode* mode, sb::IDevice* dev,
                                        double seconds, const std::function<void(haptics::ServoLoop&)>& during,
                                        uint64_t* calls, std::string* scheduling) {
  using Clock = std::chrono::steady_clock;
  haptics::ServoConfig cfg;
  cfg.tick_budget_us = 1e9;
  // SB_BENCH_SPIN_US: how long the servo thread busy-waits before each deadline (the
  // loop's default 50 us; 1100 never sleeps): shows what the caches lose in each sleep.
  if (const char* spin = std::getenv("SB_BENCH_SPIN_US")) cfg.spin_us = std::atof(spin);
  haptics::ServoLoop loop(frames, cfg);
  loop.set_device(dev);
  loop.set_mode(mode);
  loop.start(haptics::RunKind::RealTime);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  std::atomic<bool> stop{false};
  uint64_t n = 0;
  std::thread side;
  if (during) side = std::thread([&] {
      auto next = Clock::now();
      while (!stop.load()) {
        next += std::chrono::milliseconds(16);
        std::this_thread::sleep_until(next);
        if (Clock::now() > next + std::chrono::milliseconds(16)) next = Clock::now();  // fell behind: no burst
        during(loop);
        ++n;
      }
    });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  if (side.joinable()) side.join();
  haptics::TickStats ts = loop.stats();
  if (scheduling) *scheduling = loop.servo_scheduling();
  loop.stop();
  if (calls) *calls = n;
  return ts;
}

}  // namespace sb::bench
