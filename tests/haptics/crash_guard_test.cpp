// The crash guard: which devices it holds, that a fatal signal in the process zeroes them
// before it dies, and that the --record wrapper records the zero it passes on.
#include "haptics/crash_guard.h"

#include <signal.h>
#include <sys/wait.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/emergency_stop.h>

#include "plugin_fixture.h"
#include "trace.h"

namespace {

using namespace sb;
using namespace sb::test;
namespace fs = std::filesystem;

// A device that has only the emergency stop worth looking at.
class StoppableDevice final : public IDevice, public IEmergencyStop {
 public:
  explicit StoppableDevice(bool offers) : offers_(offers) {}
  std::atomic<int> stops{0};
  void emergency_stop() noexcept override { stops.fetch_add(1); }
  void destroy() noexcept override {}
  void* query_interface(const char* id) noexcept override {
    return offers_ && std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0 ? static_cast<IEmergencyStop*>(this) : nullptr;
  }
  IParameters* parameters() noexcept override { return nullptr; }
  int32_t capabilities(SbDeviceCaps*) noexcept override { return SB_ERR_UNSUPPORTED; }
  int32_t open() noexcept override { return SB_OK; }
  void close() noexcept override {}
  void set_output_enabled(uint32_t) noexcept override {}
  int32_t read_state(double, SbDeviceState*) noexcept override { return SB_ERR_STATE; }
  int32_t write_force(const SbForce*) noexcept override { return SB_OK; }
  int32_t start_servo(IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}

 private:
  bool offers_;
};

TEST(CrashGuard, HoldsTheDevicesThatOfferAnEmergencyStopUntilUnguarded) {
  StoppableDevice a(true), b(true), none(false);
  EXPECT_TRUE(haptics::guard_device(&a));
  EXPECT_TRUE(haptics::guard_device(&b));
  EXPECT_TRUE(haptics::guard_device(&a));  // twice is once
  EXPECT_FALSE(haptics::guard_device(&none));
  EXPECT_FALSE(haptics::guard_device(nullptr));
  EXPECT_EQ(haptics::emergency_stop_all(), 2);
  EXPECT_EQ(a.stops.load(), 1);
  EXPECT_EQ(b.stops.load(), 1);
  haptics::unguard_device(&a);
  EXPECT_EQ(haptics::emergency_stop_all(), 1);
  EXPECT_EQ(a.stops.load(), 1);
  haptics::unguard_device(&b);
  EXPECT_EQ(haptics::emergency_stop_all(), 0);
  // The table is fixed: past its size guarding fails instead of allocating.
  std::vector<std::unique_ptr<StoppableDevice>> many;
  int taken = 0;
  for (int i = 0; i < haptics::MAX_GUARDED_DEVICES + 2; ++i) {
    many.push_back(std::make_unique<StoppableDevice>(true));
    taken += haptics::guard_device(many.back().get());
  }
  EXPECT_EQ(taken, haptics::MAX_GUARDED_DEVICES);
  for (auto& d : many) haptics::unguard_device(d.get());
  EXPECT_EQ(haptics::emergency_stop_all(), 0);
}

std::array<double, 3> last_force_in(const std::string& file, uint64_t* stopped) {
  uint64_t w[7] = {};
  std::ifstream in(file, std::ios::binary);
  in.read(reinterpret_cast<char*>(w), sizeof w);
  std::array<double, 3> f{};
  std::memcpy(f.data(), &w[4], 24);
  *stopped = w[2];
  return f;
}

TEST(CrashGuard, TheRecordingWrapperRecordsTheZeroAndPassesTheStopOn) {
  const std::string file = (fs::temp_directory_path() / ("sb_crash_guard_" + std::to_string(::getpid()))).string();
  TestHost host;
  IDevice* sim = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &host, SB_KIND_DEVICE);
  ASSERT_TRUE(sim);
  set_string_param(sim->parameters(), "last_force_file", file.c_str());
  trace::TraceRecorder rec(sim, "simulated", 16);
  ASSERT_EQ(rec.open(), SB_OK);
  rec.set_output_enabled(1);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  SbForce f{};
  f.struct_size = sizeof f;
  f.force_n[0] = 1.5;
  ASSERT_EQ(rec.read_state(0.001, &st), SB_OK);
  ASSERT_EQ(rec.write_force(&f), SB_OK);
  uint64_t stopped = 0;
  EXPECT_EQ(last_force_in(file, &stopped)[0], 1.5);
  ASSERT_TRUE(haptics::guard_device(&rec));
  EXPECT_EQ(haptics::emergency_stop_all(), 1);
  EXPECT_EQ(rec.trace().rows.back().force_n[0], 0.0);  // the row the device was holding
  EXPECT_EQ(last_force_in(file, &stopped)[0], 0.0);    // passed on to the device
  EXPECT_EQ(stopped, 1u);
  // Latched: whatever the haptic thread still sends is recorded and rendered as zero.
  ASSERT_EQ(rec.read_state(0.002, &st), SB_OK);
  ASSERT_EQ(rec.write_force(&f), SB_OK);
  EXPECT_EQ(rec.trace().rows.back().force_n[0], 0.0);
  EXPECT_EQ(last_force_in(file, &stopped)[0], 0.0);
  const auto forces = recorded(sim);
  ASSERT_FALSE(forces.empty());
  EXPECT_EQ(forces.back().length(), 0.0);
  haptics::unguard_device(&rec);
  rec.set_output_enabled(0);
  rec.close();
  // Reopened, the stop is over.
  ASSERT_EQ(rec.open(), SB_OK);
  rec.set_output_enabled(1);
  ASSERT_EQ(rec.read_state(0.001, &st), SB_OK);
  ASSERT_EQ(rec.write_force(&f), SB_OK);
  EXPECT_EQ(rec.trace().rows.back().force_n[0], 1.5);
  rec.close();
  sim->destroy();
  fs::remove(file);
}

// In a child process: a simulated device pushing 1.5 N, guarded; then the fatal event.
// The parent reads the device's last_force_file after the child died.
void push_then(const std::string& file, void (*die)()) {
  haptics::install_crash_handlers();
  TestHost host;
  IDevice* sim = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &host, SB_KIND_DEVICE);
  if (!sim) std::_Exit(3);
  set_string_param(sim->parameters(), "last_force_file", file.c_str());
  if (sim->open() != SB_OK) std::_Exit(4);
  sim->set_output_enabled(1);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  SbForce f{};
  f.struct_size = sizeof f;
  f.force_n[1] = 1.5;
  sim->read_state(0.001, &st);
  sim->write_force(&f);
  if (!haptics::guard_device(sim)) std::_Exit(5);
  die();
  std::_Exit(6);  // not reached
}

// Killed by the signal; under a sanitizer its reporter may end the process with an exit
// code instead. Never a normal exit.
bool died(int status) { return WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) != 0); }

void expect_zero_after(void (*die)(), const char* what) {
  const std::string file =
      (fs::temp_directory_path() / ("sb_crash_child_" + std::to_string(::getpid()) + "_" + what)).string();
  EXPECT_EXIT(push_then(file, die), died, "zero force commanded to 1 device") << what;
  uint64_t stopped = 0;
  const auto f = last_force_in(file, &stopped);
  EXPECT_EQ(stopped, 1u) << what;
  EXPECT_EQ(f[1], 0.0) << what << ": the device was left pushing";
  fs::remove(file);
}

[[gnu::noinline]] void throw_out() { throw std::runtime_error("escaped"); }
void die_segv() { ::raise(SIGSEGV); }
void die_abort() { std::abort(); }
void die_bus() { ::raise(SIGBUS); }
void die_throw() noexcept { throw_out(); }  // noexcept -> std::terminate

// What a fresh thread looks like without a sanitizer: no alternate signal stack. The
// sanitizer's own (if any) goes back before the thread exits, for the sanitizer to free.
struct NoAltStack {
  stack_t saved{};
  bool ok = false;
  NoAltStack() {
    stack_t off{};
    off.ss_flags = SS_DISABLE;
    ok = ::sigaltstack(&off, &saved) == 0;
  }
  ~NoAltStack() {
    if (ok && !(saved.ss_flags & SS_DISABLE)) ::sigaltstack(&saved, nullptr);
  }
};

bool has_alt_stack() {
  stack_t cur{};
  return ::sigaltstack(nullptr, &cur) == 0 && !(cur.ss_flags & SS_DISABLE);
}

TEST(CrashGuard, ServoThreadsGetAnAlternateSignalStackFromAPoolThatTakesBackExitedThreads) {
  // More threads than slots, each holding its slot until all have tried.
  constexpr int N = 12;
  std::atomic<int> tried{0}, got{0};
  std::atomic<bool> go_on{false};
  std::vector<std::thread> threads;
  for (int i = 0; i < N; ++i) {
    threads.emplace_back([&, i] {
      NoAltStack fresh;
      const bool ok = fresh.ok && !has_alt_stack() && haptics::ensure_alt_signal_stack() && has_alt_stack();
      if (ok) got.fetch_add(1);
      tried.fetch_add(1);
      while (!go_on.load()) std::this_thread::yield();
      // A loop thread gives its slot back; odd ones exit holding it (a device's thread).
      if (ok && i % 2 == 0) {
        haptics::release_alt_signal_stack();
        EXPECT_FALSE(has_alt_stack());
      }
    });
  }
  while (tried.load() < N) std::this_thread::yield();
  EXPECT_GE(got.load(), 1);
  EXPECT_LT(got.load(), N);  // the pool is bounded (no allocation)
  go_on = true;
  for (auto& t : threads) t.join();
  // Every slot is free again or held by an exited thread: all of these get one.
  for (int round = 0; round < 2; ++round) {
    std::atomic<int> ok{0};
    std::vector<std::thread> again;
    std::atomic<int> started{0};
    for (int i = 0; i < got.load(); ++i)
      again.emplace_back([&] {
        NoAltStack fresh;
        if (fresh.ok && haptics::ensure_alt_signal_stack() && has_alt_stack()) ok.fetch_add(1);
        started.fetch_add(1);
        while (started.load() < got.load()) std::this_thread::yield();  // all alive at once
      });
    for (auto& t : again) t.join();
    EXPECT_EQ(ok.load(), got.load()) << "round " << round;
  }
  // A thread that has one (its own, or a sanitizer's) keeps it.
  std::thread([] {
    NoAltStack fresh;
    char mine[64 * 1024];
    stack_t alt{};
    alt.ss_sp = mine;
    alt.ss_size = sizeof mine;
    ASSERT_EQ(::sigaltstack(&alt, nullptr), 0);
    EXPECT_TRUE(haptics::ensure_alt_signal_stack());
    stack_t cur{};
    ::sigaltstack(nullptr, &cur);
    EXPECT_EQ(cur.ss_sp, static_cast<void*>(mine));
  }).join();
}

TEST(CrashGuardDeathTest, FatalSignalsAndTerminateZeroTheDeviceBeforeTheProcessDies) {
  // "fast" (fork) style: the child computes the same file name as the parent.
  GTEST_FLAG_SET(death_test_style, "fast");
  expect_zero_after(die_segv, "segv");
  expect_zero_after(die_abort, "abort");
  expect_zero_after(die_bus, "bus");
  expect_zero_after(die_throw, "throw");
}

}  // namespace
