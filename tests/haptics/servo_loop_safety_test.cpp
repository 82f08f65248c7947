// The servo loop's safety rules that hold whatever a plugin declares or does: declared
// limits checked and capped, nonsense heat taken as hot, a latched fault that only a new
// start, device, mode or the user's re-arm clears, and a mode hand-over that never lets
// go of anything the haptic thread may still use. In-process devices and modes, so each
// test sets exactly the misbehaviour it checks.
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <thread>
#include <vector>

#include <shadowbench/emergency_stop.h>

#include "haptics/calibration.h"
#include "haptics/crash_guard.h"
#include "plugin_fixture.h"

namespace {

using namespace sb;
using namespace sb::test;
using haptics::RunKind;
using haptics::ServoConfig;

constexpr double NAN_ = std::numeric_limits<double>::quiet_NaN();
constexpr double INF = std::numeric_limits<double>::infinity();

// A force device whose caps, validity and heat the test sets; keeps every force written.
class ScriptedDevice final : public IDevice {
 public:
  ScriptedDevice() {
    caps.struct_size = sizeof caps;
    caps.flags = SB_DEVICE_FORCE_OUTPUT;
    caps.dof_in = caps.dof_out = 3;
    caps.max_force_n = 3.3;
    caps.continuous_force_n = 0.88;
    for (int i = 0; i < 3; ++i) {
      caps.workspace_min_m[i] = -0.1;
      caps.workspace_max_m[i] = 0.1;
    }
    caps.servo_rate_hz = 1000;
    forces.reserve(100000);
  }
  SbDeviceCaps caps{};
  std::atomic<bool> valid{true};
  std::function<void(double t, double* p)> position_at = [](double, double* p) { p[0] = p[1] = p[2] = 0; };
  std::atomic<uint32_t> write_past_bytes{0};  // read_state writes this many bytes past its struct
  std::function<double(double)> heat_at = [](double) { return -1.0; };  // heat at servo time t
  std::vector<std::array<double, 3>> forces;  // haptic thread; read after run_ticks/stop

  void destroy() noexcept override {}
  void* query_interface(const char*) noexcept override { return nullptr; }
  IParameters* parameters() noexcept override { return nullptr; }
  int32_t capabilities(SbDeviceCaps* out) noexcept override {
    *out = caps;
    return SB_OK;
  }
  int32_t open() noexcept override { return SB_OK; }
  void close() noexcept override {}
  void set_output_enabled(uint32_t) noexcept override {}
  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    *out = SbDeviceState{};
    out->struct_size = sizeof *out;
    out->flags = valid.load() ? uint32_t(SB_STATE_VALID) : 0u;
    out->t_s = t_s;
    out->heat = heat_at(t_s);
    position_at(t_s, out->position_m);
    // What a plugin built against a longer SbDeviceState, or a careless one, would do.
    if (const uint32_t n = write_past_bytes.load()) std::memset(reinterpret_cast<char*>(out) + sizeof *out, 0x5a, n);
    return SB_OK;
  }
  int32_t write_force(const SbForce* f) noexcept override {
    if (forces.size() < forces.capacity()) forces.push_back({f->force_n[0], f->force_n[1], f->force_n[2]});
    return SB_OK;
  }
  int32_t start_servo(IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}
};

// An emergency stop that counts its calls (any thread).
struct CountingStop final : IEmergencyStop {
  std::atomic<int> calls{0};
  void emergency_stop() noexcept override { calls.fetch_add(1); }
};

// A ScriptedDevice that offers the emergency stop.
class StoppableDevice final : public IDevice {
 public:
  ScriptedDevice inner;
  CountingStop stop;
  void destroy() noexcept override {}
  void* query_interface(const char* id) noexcept override {
    return id && std::strcmp(id, SB_INTERFACE_EMERGENCY_STOP) == 0 ? static_cast<IEmergencyStop*>(&stop) : nullptr;
  }
  IParameters* parameters() noexcept override { return nullptr; }
  int32_t capabilities(SbDeviceCaps* out) noexcept override { return inner.capabilities(out); }
  int32_t open() noexcept override { return SB_OK; }
  void close() noexcept override {}
  void set_output_enabled(uint32_t on) noexcept override { inner.set_output_enabled(on); }
  int32_t read_state(double t_s, SbDeviceState* out) noexcept override { return inner.read_state(t_s, out); }
  int32_t write_force(const SbForce* f) noexcept override { return inner.write_force(f); }
  int32_t start_servo(IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}
};

double len(const std::array<double, 3>& f) { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]); }

// A mode asking for `amplitude` N along x (NaN for one tick when nan_next is set).
struct AmplitudeMode {
  std::atomic<double> amplitude{0.0};
  std::atomic<bool> nan_next{false};
  FnMode mode{[this](const SbTickInput*, SbTickOutput* out) {
    out->force_n[0] = nan_next.exchange(false) ? NAN_ : amplitude.load();
    return SB_OK;
  }};
};

struct LoopRig {
  core::ShadowFrameExchange frames;
  ScriptedDevice device;
  std::unique_ptr<haptics::ServoLoop> loop;
  explicit LoopRig(ServoConfig cfg = Rig::quiet_config()) { loop = std::make_unique<haptics::ServoLoop>(frames, cfg); }
  ~LoopRig() {
    loop->stop();
    loop->set_mode(nullptr);
  }
  // Engages the filter (small request), then pushes `a` N for n ticks.
  void push(AmplitudeMode& m, double a, uint64_t n) {
    m.amplitude = 0.0;
    loop->run_ticks(10);
    m.amplitude = a;
    loop->run_ticks(n);
  }
};

TEST(ServoLoopSafety, DeclaredLimitsThatMeanNothingRefuseTheDevice) {
  for (double bad : {NAN_, INF, -INF, -1.0, 0.0}) {
    for (int which = 0; which < 2; ++which) {
      LoopRig r;
      r.device.caps.max_force_n = which == 0 ? bad : 3.3;
      r.device.caps.continuous_force_n = which == 1 ? bad : 0.88;
      EXPECT_EQ(r.loop->set_device(&r.device), SB_ERR_INVALID_ARGUMENT) << bad << " in field " << which;
      // Nothing was taken: the loop runs without a device, nothing is written to it.
      ASSERT_EQ(r.loop->start(RunKind::Lockstep), SB_OK);
      r.loop->run_ticks(10);
      r.loop->stop();
      EXPECT_TRUE(r.device.forces.empty());
    }
  }
  LoopRig r;  // a device without force output never uses its limits
  r.device.caps.flags = 0;
  r.device.caps.max_force_n = NAN_;
  EXPECT_EQ(r.loop->set_device(&r.device), SB_OK);
}

double peak_for(double declared_n, double cap_n) {
  ServoConfig cfg = Rig::quiet_config();
  cfg.force_cap_n = cap_n;
  LoopRig r(cfg);
  r.device.caps.max_force_n = r.device.caps.continuous_force_n = declared_n;
  EXPECT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  EXPECT_TRUE(r.loop->set_mode(&m.mode));
  r.loop->start(RunKind::Lockstep);
  r.push(m, 1e6, 2500);
  r.loop->stop();
  double peak = 0;
  for (const auto& f : r.device.forces) peak = std::max(peak, len(f));
  return peak;
}

TEST(ServoLoopSafety, AHugeDeclaredMaximumIsSentAtMostTheHostCap) {
  EXPECT_NEAR(peak_for(1e30, haptics::DEFAULT_FORCE_CAP_N), haptics::DEFAULT_FORCE_CAP_N, 1e-9);
  EXPECT_NEAR(peak_for(1e30, 2.0), 2.0, 1e-9);                               // the profile lowers it
  EXPECT_NEAR(peak_for(1e30, 1e9), haptics::ABSOLUTE_FORCE_CAP_N, 1e-9);     // never above the absolute cap
  EXPECT_NEAR(peak_for(1.5, haptics::DEFAULT_FORCE_CAP_N), 1.5, 1e-9);       // a smaller device limit wins
  LoopRig r;
  EXPECT_EQ(r.loop->force_cap_n(), haptics::DEFAULT_FORCE_CAP_N);
}

TEST(ServoLoopSafety, NonsenseHeatCountsAsHot) {
  for (double heat : {NAN_, 5.0, -INF}) {
    LoopRig r;
    r.device.caps.flags |= SB_DEVICE_REPORTS_HEAT;
    r.device.heat_at = [heat](double) { return heat; };
    ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
    AmplitudeMode m;
    r.loop->set_mode(&m.mode);
    r.loop->start(RunKind::Lockstep);
    r.push(m, 10.0, 2500);
    r.loop->stop();
    double peak = 0;
    for (const auto& f : r.device.forces) peak = std::max(peak, len(f));
    EXPECT_NEAR(peak, 0.88, 1e-9) << heat;  // the continuous limit, not the peak
    EXPECT_GE(r.loop->safety_counters().heat_invalid, 2500u) << heat;
  }
}

TEST(ServoLoopSafety, HeatTogglingNeverStepsMoreThanTheSlewLimit) {
  LoopRig r;
  r.device.caps.flags |= SB_DEVICE_REPORTS_HEAT;
  r.device.heat_at = [](double t) { return std::fmod(t, 0.01) < 0.005 ? 0.0 : 1.0; };  // hot and cool every 5 ms
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  r.loop->set_mode(&m.mode);
  r.loop->start(RunKind::Lockstep);
  r.push(m, 10.0, 3000);
  r.loop->stop();
  const auto& fs = r.device.forces;
  ASSERT_GE(fs.size(), 3000u);
  double max_step = 0;
  for (size_t i = 1; i < fs.size(); ++i) {
    const std::array<double, 3> d = {fs[i][0] - fs[i - 1][0], fs[i][1] - fs[i - 1][1], fs[i][2] - fs[i - 1][2]};
    if (len(fs[i]) > 0) max_step = std::max(max_step, len(d));  // drops to zero (stop) are allowed
  }
  EXPECT_LE(max_step, 3.3 / 20 + 1e-9);
  EXPECT_EQ(r.loop->safety_counters().heat_invalid, 0u);
}

TEST(ServoLoopSafety, AnInvalidDeviceSampleDoesNotReleaseALatchedFault) {
  LoopRig r;
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  r.loop->set_mode(&m.mode);
  r.loop->start(RunKind::Lockstep);
  r.push(m, 1.0, 2500);
  ASSERT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
  m.nan_next = true;
  r.loop->run_ticks(1);
  const size_t fault_at = r.device.forces.size() - 1;
  EXPECT_TRUE(r.loop->fault_latched());
  r.device.valid = false;  // e.g. the cursor left the window: the filter re-engages
  r.loop->run_ticks(3);
  r.device.valid = true;
  r.push(m, 1.0, 3000);  // a small request, then a push: would engage a released filter
  for (size_t i = fault_at; i < r.device.forces.size(); ++i)
    ASSERT_EQ(len(r.device.forces[i]), 0.0) << "tick " << i << ": force came back without a re-arm";
  EXPECT_TRUE(r.loop->fault_latched());

  // The same mode handed over again (focus regained) does not release it either.
  ASSERT_TRUE(r.loop->set_mode(&m.mode));
  r.push(m, 1.0, 100);
  EXPECT_EQ(len(r.device.forces.back()), 0.0);
  EXPECT_TRUE(r.loop->fault_latched());

  // The user re-arms: gate, ramp, force.
  EXPECT_EQ(r.loop->safety_counters().rearms, 0u);
  ASSERT_TRUE(r.loop->rearm());
  r.push(m, 1.0, 2500);
  EXPECT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
  EXPECT_FALSE(r.loop->fault_latched());
  EXPECT_EQ(r.loop->safety_counters().rearms, 1u);
}

TEST(ServoLoopSafety, ANewModeClearsALatchedFault) {
  LoopRig r;
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode a, b;
  r.loop->set_mode(&a.mode);
  r.loop->start(RunKind::Lockstep);
  r.push(a, 1.0, 100);
  a.nan_next = true;
  r.loop->run_ticks(1);
  ASSERT_TRUE(r.loop->fault_latched());
  ASSERT_TRUE(r.loop->set_mode(&b.mode));
  r.push(b, 1.0, 2500);
  EXPECT_FALSE(r.loop->fault_latched());
  EXPECT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
}

// A mode whose tick can be held (a stalled plugin) and that counts its ticks.
struct StallableMode {
  std::atomic<bool> hold{false}, held{false};
  std::atomic<uint64_t> ticks{0};
  FnMode mode{[this](const SbTickInput*, SbTickOutput*) {
    ticks.fetch_add(1);
    while (hold.load()) {
      held.store(true);
      std::this_thread::yield();
    }
    return SB_OK;
  }};
};

template <class Pred>
void spin_until(Pred p) {
  while (!p()) std::this_thread::yield();
}

TEST(ServoLoopHandOver, ATimedOutSetModeIsKeptAndNeverOverwritten) {
  ServoConfig cfg = Rig::quiet_config();
  cfg.request_timeout_ms = 30;
  LoopRig r(cfg);
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  StallableMode a, b, c;
  ASSERT_TRUE(r.loop->set_mode(&a.mode));
  ASSERT_EQ(r.loop->start(RunKind::RealTime), SB_OK);
  spin_until([&] { return a.ticks.load() > 5; });
  a.hold = true;  // the haptic thread is now stuck inside a's tick
  spin_until([&] { return a.held.load(); });

  EXPECT_FALSE(r.loop->set_mode(&b.mode));  // timed out: b is promised to the loop
  EXPECT_EQ(r.loop->requested_mode(), &b.mode);
  EXPECT_TRUE(r.loop->request_pending());
  // Later requests are refused, not written over the pending one.
  EXPECT_FALSE(r.loop->set_mode(&c.mode));
  EXPECT_EQ(r.loop->requested_mode(), &b.mode);
  EXPECT_FALSE(r.loop->rearm());
  EXPECT_FALSE(r.loop->set_calibration(haptics::calibration_for_workspace(r.device.caps, 1.0)));
  ScriptedDevice other;
  EXPECT_EQ(r.loop->set_device(&other), SB_ERR_STATE);

  a.hold = false;  // the plugin comes back: the pending request lands, b is ticked
  spin_until([&] { return !r.loop->request_pending(); });
  spin_until([&] { return b.ticks.load() > 5; });
  EXPECT_EQ(c.ticks.load(), 0u);
  const uint64_t a_ticks = a.ticks.load();
  ASSERT_TRUE(r.loop->set_mode(nullptr));
  EXPECT_EQ(a.ticks.load(), a_ticks);  // a was let go of with the hand-over
  r.loop->stop();
}

TEST(ServoLoopHandOver, ATimedOutSetDeviceIsReportedAndTheOldDeviceStaysInUseUntilApplied) {
  ServoConfig cfg = Rig::quiet_config();
  cfg.request_timeout_ms = 30;
  LoopRig r(cfg);
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  StallableMode a;
  ASSERT_TRUE(r.loop->set_mode(&a.mode));
  ASSERT_EQ(r.loop->start(RunKind::RealTime), SB_OK);
  spin_until([&] { return a.ticks.load() > 5; });
  a.hold = true;  // the haptic thread is stuck inside a tick that will write to r.device
  spin_until([&] { return a.held.load(); });

  ScriptedDevice next;
  // Timed out: not OK, and told apart from a refusal by requested_device().
  EXPECT_EQ(r.loop->set_device(&next), SB_ERR_STATE);
  EXPECT_EQ(r.loop->requested_device(), &next);
  EXPECT_TRUE(r.loop->request_pending());  // the old device must stay open and alive
  ScriptedDevice third;
  EXPECT_EQ(r.loop->set_device(&third), SB_ERR_STATE);  // refused, never overwritten
  EXPECT_EQ(r.loop->requested_device(), &next);

  const size_t old_before = r.device.forces.size();
  a.hold = false;  // the stalled tick ends: it still writes its force to the old device
  spin_until([&] { return !r.loop->request_pending(); });
  spin_until([&] { return a.ticks.load() > 20; });
  r.loop->stop();
  // Only now may the caller close the old device: it was written to after the timeout.
  EXPECT_GT(r.device.forces.size(), old_before);
  EXPECT_FALSE(next.forces.empty());  // the request landed
  EXPECT_TRUE(third.forces.empty());
}

// [SECTION] devices and modes that misbehave

// The hand where the device says after a long push, then one sample 1 m away (a glitch):
// that tick's force is zero and the filter starts over (gate, then ramp), so the force
// the mode asks for at the far position never reaches the hand at once.
TEST(ServoLoopSafety, ASampleThatJumpsFurtherThanTheWorkspaceGivesZeroForceAndStartsOver) {
  LoopRig r;
  std::atomic<double> offset{0.0};
  r.device.position_at = [&](double, double* p) { p[0] = offset.load(), p[1] = p[2] = 0; };
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  ASSERT_TRUE(r.loop->set_mode(&m.mode));
  ASSERT_EQ(r.loop->start(RunKind::Lockstep), SB_OK);
  r.push(m, 1.0, 2500);  // engaged and fully ramped
  ASSERT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
  offset = 1.0;
  r.loop->run_ticks(1);
  EXPECT_EQ(len(r.device.forces.back()), 0.0);
  EXPECT_EQ(r.loop->device_jumps(), 1u);
  r.loop->run_ticks(100);  // the hand stays there: no more jumps, but the gate waits for a small request
  EXPECT_EQ(r.loop->device_jumps(), 1u);
  EXPECT_EQ(len(r.device.forces.back()), 0.0);
  // A move within the box is no jump.
  offset = 1.1;
  r.loop->run_ticks(1);
  EXPECT_EQ(r.loop->device_jumps(), 1u);
  r.loop->stop();
  EXPECT_EQ(r.loop->take_failed_device(), nullptr);
}

// Garbage samples (finite, VALID, anywhere) never give force, and the device is dropped
// once they have gone on for device_fail_s, with the reason.
TEST(ServoLoopSafety, ADeviceThatReadsGarbageIsNeverObeyedAndIsDropped) {
  LoopRig r;
  uint64_t k = 0;
  r.device.position_at = [&](double, double* p) {
    const double v = (k++ % 2 ? 1.0 : -1.0) * 300.0;
    p[0] = v, p[1] = -v, p[2] = v;
  };
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  m.amplitude = 0.0;  // a calm mode: the gate would engage at once on good samples
  ASSERT_TRUE(r.loop->set_mode(&m.mode));
  ASSERT_EQ(r.loop->start(RunKind::Lockstep), SB_OK);
  r.loop->run_ticks(10);
  m.amplitude = 1.0;
  r.loop->run_ticks(1200);
  r.loop->stop();
  double peak = 0;
  for (const auto& f : r.device.forces) peak = std::max(peak, len(f));
  EXPECT_EQ(peak, 0.0);
  std::string why;
  EXPECT_EQ(r.loop->take_failed_device(&why), &r.device);
  EXPECT_NE(why.find("jump"), std::string::npos) << why;
}

// A read_state that writes past the SbDeviceState it was given: the host's memory is
// untouched (the slack took it), the sample is not used, and the device is dropped at once.
TEST(ServoLoopSafety, AReadThatWritesPastItsStateIsDroppedAtOnce) {
  LoopRig r;
  ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
  AmplitudeMode m;
  ASSERT_TRUE(r.loop->set_mode(&m.mode));
  ASSERT_EQ(r.loop->start(RunKind::Lockstep), SB_OK);
  r.push(m, 1.0, 2500);
  ASSERT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
  r.device.write_past_bytes = 64;
  const size_t before = r.device.forces.size();
  r.loop->run_ticks(10);
  r.loop->stop();
  // The tick it happened: zero, and the zero of letting go; then no more calls in 9 ticks.
  ASSERT_GT(r.device.forces.size(), before);
  EXPECT_LE(r.device.forces.size(), before + 2);
  for (size_t i = before; i < r.device.forces.size(); ++i) EXPECT_EQ(len(r.device.forces[i]), 0.0);
  std::string why;
  EXPECT_EQ(r.loop->take_failed_device(&why), &r.device);
  EXPECT_NE(why.find("read_state wrote past the SbDeviceState"), std::string::npos) << why;
}

// A tick that writes past its SbTickOutput, or returns a status that is no SbStatus:
// nothing it wrote is used, the mode is no longer ticked, and the reason says which.
TEST(ServoLoopSafety, ATickThatWritesPastItsOutputOrReturnsNonsenseFailsTheMode) {
  struct Case {
    bool write_past;
    int32_t status;
    const char* why;
  };
  for (const Case& c : {Case{true, SB_OK, "tick wrote past the SbTickOutput"},
                        Case{false, 42, "tick returned status 42, not an SbStatus"},
                        Case{false, SB_ERR_DEVICE, "tick returned status -4"}}) {
    LoopRig r;
    ASSERT_EQ(r.loop->set_device(&r.device), SB_OK);
    std::atomic<bool> misbehave{false};
    std::atomic<uint64_t> ticks{0};
    std::atomic<double> amplitude{0.0};
    FnMode mode([&](const SbTickInput*, SbTickOutput* out) -> int32_t {
      ticks.fetch_add(1);
      out->force_n[0] = amplitude.load();
      if (!misbehave.load()) return SB_OK;
      if (c.write_past) std::memset(reinterpret_cast<char*>(out) + sizeof *out, 0x5a, 32);
      return c.status;
    });
    ASSERT_TRUE(r.loop->set_mode(&mode));
    ASSERT_EQ(r.loop->start(RunKind::Lockstep), SB_OK);
    r.loop->run_ticks(10);  // engage, then push 1 N to the end of the ramp
    amplitude = 1.0;
    r.loop->run_ticks(2500);
    ASSERT_NEAR(len(r.device.forces.back()), 1.0, 1e-9);
    misbehave = true;
    r.loop->run_ticks(1);
    const uint64_t at = ticks.load();
    r.loop->run_ticks(10);
    r.loop->stop();
    EXPECT_EQ(ticks.load(), at) << c.why;  // never ticked again
    EXPECT_EQ(len(r.device.forces.back()), 0.0) << c.why;
    std::string why;
    EXPECT_EQ(r.loop->take_failed_mode(&why), &mode);
    EXPECT_NE(why.find(c.why), std::string::npos) << why;
    r.loop->set_mode(nullptr);
  }
}

// A tick that never comes back, in a real-time run: the watchdog commands zero force
// through the emergency stop while the tick is still stuck (the hand is not left with the
// last force), and the mode fails once the tick returns.
TEST(ServoLoopSafety, ATickThatHangsIsStoppedByTheWatchdogWithoutWaitingForIt) {
  ServoConfig cfg = Rig::quiet_config();
  cfg.hang_ms = 100;
  core::ShadowFrameExchange frames;
  StoppableDevice device;
  auto loop = std::make_unique<haptics::ServoLoop>(frames, cfg);
  ASSERT_EQ(loop->set_device(&device), SB_OK);
  ASSERT_TRUE(haptics::guard_device(&device));
  StallableMode a;
  ASSERT_TRUE(loop->set_mode(&a.mode));
  ASSERT_EQ(loop->start(RunKind::RealTime), SB_OK);
  spin_until([&] { return a.ticks.load() > 5; });
  EXPECT_EQ(device.stop.calls.load(), 0);  // ticks of a few microseconds: no hang
  a.hold = true;
  spin_until([&] { return a.held.load(); });
  const auto held_at = std::chrono::steady_clock::now();
  spin_until([&] { return device.stop.calls.load() > 0 || std::chrono::steady_clock::now() - held_at > std::chrono::seconds(5); });
  EXPECT_EQ(device.stop.calls.load(), 1) << "the watchdog did not fire while the tick hung";
  EXPECT_TRUE(a.held.load());
  std::string where;
  EXPECT_TRUE(loop->take_hang(&where));
  EXPECT_EQ(where, "the mode's tick");
  EXPECT_FALSE(loop->take_hang());  // once per hang
  a.hold = false;
  std::string why;
  IMode* failed = nullptr;
  spin_until([&] { return (failed = loop->take_failed_mode(&why)) != nullptr; });
  EXPECT_EQ(failed, &a.mode);
  EXPECT_NE(why.find("tick did not return for 100 ms"), std::string::npos) << why;
  loop->stop();
  haptics::unguard_device(&device);
  EXPECT_EQ(loop->hangs(), 1u);
  loop->set_mode(nullptr);
}

}  // namespace
