// A device whose read_state blocks or keeps failing, in lockstep runs: the block counts as
// a stall with zero force, and a device that fails for ServoConfig::device_fail_s is
// dropped (force zero, output off) while the loop goes on ticking without it.
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include "plugin_fixture.h"

namespace sb::test {
namespace {

using haptics::RunKind;
using haptics::ServoConfig;

// A device in front of the simulated one whose read_state does what `read` says for a
// given call number (0-based); everything else goes straight through.
class FlakyDevice final : public IDevice {
 public:
  IDevice* inner = nullptr;
  // Returns the status; may change the state the inner device wrote, or block.
  std::function<int32_t(uint64_t call, int32_t rc, SbDeviceState* st)> read;
  std::atomic<uint64_t> reads{0}, writes{0};
  std::atomic<bool> output{false};

  void destroy() noexcept override {}
  void* query_interface(const char* id) noexcept override { return inner->query_interface(id); }
  IParameters* parameters() noexcept override { return inner->parameters(); }
  int32_t capabilities(SbDeviceCaps* caps) noexcept override { return inner->capabilities(caps); }
  int32_t open() noexcept override { return SB_OK; }
  void close() noexcept override {}
  void set_output_enabled(uint32_t on) noexcept override {
    output = on != 0;
    inner->set_output_enabled(on);
  }
  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    const int32_t rc = inner->read_state(t_s, out);
    return read ? read(reads++, rc, out) : (reads++, rc);
  }
  int32_t write_force(const SbForce* f) noexcept override {
    ++writes;
    return inner->write_force(f);
  }
  int32_t start_servo(IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}
};

void block_for_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

size_t count_named(haptics::ServoLoop& loop, const char* name) {
  size_t n = 0;
  loop.drain_events([&](const SbEvent& e) { n += e.type == SB_EVENT_CUSTOM && e.name && std::string(e.name) == name; });
  return n;
}

TEST(DeviceFailure, BlockingReadIsAStallWithZeroForceInLockstep) {
  FlakyDevice flaky;
  ServoConfig cfg;
  cfg.tick_budget_us = 5000;  // well above a loaded machine's hiccups; the read blocks 10 ms
  Rig rig(cfg);
  ASSERT_TRUE(rig.device);
  flaky.inner = rig.device;
  // Reads 2500..2504 block: the force has ramped in by then (2 s ramp, 1 kHz).
  flaky.read = [](uint64_t call, int32_t rc, SbDeviceState*) {
    if (call >= 2500 && call < 2505) block_for_ms(10);
    return rc;
  };
  ASSERT_EQ(rig.loop->set_device(&flaky), SB_OK);
  IMode* m = rig.mode(SB_TEST_HUGE_FORCE_SO);
  ASSERT_TRUE(m);
  rig.loop->set_mode(m);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(3000);
  const auto rec = recorded(rig.device);
  // The first record is the zero the loop wrote when the wrapper took the device over.
  ASSERT_EQ(rec.size(), 3001u);
  const size_t first = 1;
  for (size_t k = 2500; k < 2505; ++k) EXPECT_EQ(rec[first + k].length(), 0.0) << "blocked read " << k;
  // Each blocked tick counts (a loaded machine may add others, never fewer).
  EXPECT_GE(rig.loop->device_stalls(), 5u);
  if (rig.loop->device_stalls() == 5 && rig.loop->safety_counters().overruns == 0)
    EXPECT_GT(rec[first + 2499].length(), 1.0);  // full force just before: the zeros are the stalls'
  else
    GTEST_LOG_(INFO) << "this machine stalled elsewhere too: not checking the force before";
  EXPECT_GE(rig.loop->safety_counters().stalls, 5u);
  EXPECT_GE(count_named(*rig.loop, "device_stall"), 5u);
  EXPECT_EQ(rig.loop->take_failed_device(), nullptr);  // 15 ms of blocking is no failure
  rig.loop->stop();
}

TEST(DeviceFailure, DeviceFailingForOneSecondIsDroppedAndTheRunGoesOn) {
  FlakyDevice flaky;
  Rig rig;
  ASSERT_TRUE(rig.device);
  flaky.inner = rig.device;
  flaky.read = [](uint64_t call, int32_t rc, SbDeviceState*) { return call >= 500 ? SB_ERR_DEVICE : rc; };
  ASSERT_EQ(rig.loop->set_device(&flaky), SB_OK);
  IMode* m = rig.mode(SB_TEST_HUGE_FORCE_SO);
  rig.loop->set_mode(m);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(1400);
  EXPECT_EQ(rig.loop->take_failed_device(), nullptr);  // 0.9 s of failures: not yet
  rig.loop->run_ticks(1600);
  std::string why;
  EXPECT_EQ(rig.loop->take_failed_device(&why), &flaky);
  EXPECT_NE(why.find("read_state returned status -4"), std::string::npos) << why;
  EXPECT_EQ(rig.loop->take_failed_device(), nullptr);  // told once
  // Dropped after 1 s of servo time: no call after that, the last force zero, output off.
  EXPECT_EQ(flaky.reads.load(), 1501u);
  EXPECT_FALSE(flaky.output.load());
  const auto rec = recorded(rig.device);
  ASSERT_FALSE(rec.empty());
  EXPECT_EQ(rec.back().length(), 0.0);
  EXPECT_EQ(rig.loop->tick_count(), 3000u);  // the loop went on without the device
  EXPECT_FALSE(rig.loop->latest_probe().valid);
  rig.loop->run_ticks(10);
  EXPECT_EQ(flaky.reads.load(), 1501u);
  rig.loop->set_device(nullptr);  // as the app does when it hears of it
  rig.loop->stop();
}

TEST(DeviceFailure, FaultFlagsAndNonFiniteStatesFailButAnInvalidStateDoesNot) {
  struct Case {
    const char* name;
    std::function<void(SbDeviceState*)> spoil;
    bool dropped;
    const char* why;
  };
  const Case cases[] = {
      {"fault", [](SbDeviceState* s) { s->flags = SB_STATE_FAULT; }, true, "device fault"},
      {"nan", [](SbDeviceState* s) { s->position_m[1] = std::nan(""); }, true, "non-finite"},
      // The mouse outside the window: no position, no failure.
      {"not valid", [](SbDeviceState* s) { s->flags = 0; }, false, ""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    FlakyDevice flaky;
    Rig rig;
    ASSERT_TRUE(rig.device);
    flaky.inner = rig.device;
    flaky.read = [&](uint64_t, int32_t rc, SbDeviceState* st) {
      c.spoil(st);
      return rc;
    };
    ASSERT_EQ(rig.loop->set_device(&flaky), SB_OK);
    rig.loop->start(RunKind::Lockstep);
    rig.loop->run_ticks(2000);
    std::string why;
    EXPECT_EQ(rig.loop->take_failed_device(&why) != nullptr, c.dropped);
    EXPECT_NE(why.find(c.why), std::string::npos) << why;
    EXPECT_EQ(flaky.reads.load(), c.dropped ? 1001u : 2000u);
    rig.loop->set_device(nullptr);
    rig.loop->stop();
  }
}

TEST(DeviceFailure, ReadThatAlwaysBlocksIsDroppedAfterTheWallTimeLimitInLockstep) {
  FlakyDevice flaky;
  ServoConfig cfg;
  cfg.tick_budget_us = 1000;
  cfg.device_fail_s = 0.03;  // 30 ms of blocked reads, to keep the test short
  Rig rig(cfg);
  ASSERT_TRUE(rig.device);
  flaky.inner = rig.device;
  flaky.read = [](uint64_t, int32_t rc, SbDeviceState*) {
    block_for_ms(10);
    return rc;
  };
  ASSERT_EQ(rig.loop->set_device(&flaky), SB_OK);
  rig.loop->start(RunKind::Lockstep);
  rig.loop->run_ticks(10);
  std::string why;
  EXPECT_EQ(rig.loop->take_failed_device(&why), &flaky);
  EXPECT_NE(why.find("longer than the tick budget"), std::string::npos) << why;
  EXPECT_LE(flaky.reads.load(), 3u);  // 30 ms of servo time would have been 30 ticks
  EXPECT_EQ(rig.loop->tick_count(), 10u);
  rig.loop->set_device(nullptr);
  rig.loop->stop();
}

}  // namespace
}  // namespace sb::test
