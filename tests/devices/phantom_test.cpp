// The phantom driver against the fake libHD (tests/devices/fake_hd): init failure, the
// workspace and limits read at open, a communication error mid-run, shutdown order.
#include <dlfcn.h>

#include <chrono>
#include <string>
#include <thread>

#include <shadowbench/emergency_stop.h>

#include "haptics/calibration.h"
#include "plugin_fixture.h"

namespace {

using namespace sb;
using namespace sb::test;

// The fake's controls, from the same loaded copy the driver uses (same path, same handle).
struct Fake {
  void (*set)(const char*, double) = nullptr;
  size_t (*log)(char*, size_t) = nullptr;
  long (*frames)() = nullptr;
  Fake() {
    void* h = dlopen(SB_TEST_FAKE_HD_SO, RTLD_NOW | RTLD_LOCAL);
    EXPECT_TRUE(h) << dlerror();
    if (!h) return;
    set = reinterpret_cast<void (*)(const char*, double)>(dlsym(h, "fake_hd_set"));
    log = reinterpret_cast<size_t (*)(char*, size_t)>(dlsym(h, "fake_hd_log"));
    frames = reinterpret_cast<long (*)()>(dlsym(h, "fake_hd_frames"));
    set("reset", 0);
    set("fail_init", 0);
    set("comm_error_at_frame", -1);
    set("temperature", 0.25);
    set("x_mm", 10);
    set("y_mm", -20);
    set("z_mm", 5);
  }
  std::string calls() const {
    std::string s(log(nullptr, 0), '\0');
    log(s.data(), s.size());
    s.resize(s.size() - 1);
    return s;
  }
  void wait_frames(long n) const {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (frames() < n && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    ASSERT_GE(frames(), n) << "the fake scheduler did not run";
  }
};

struct Phantom {
  TestHost host;
  IDevice* dev = nullptr;
  explicit Phantom(const char* library = SB_TEST_FAKE_HD_SO) {
    dev = create_instance<IDevice>(SB_TEST_PHANTOM_SO, &host, SB_KIND_DEVICE);
    if (dev) set_string_param(dev->parameters(), "library", library);
  }
  ~Phantom() {
    if (dev) {
      dev->close();
      dev->destroy();
    }
  }
};

size_t pos(const std::string& s, const char* what, size_t from = 0) { return s.find(what, from); }

TEST(Phantom, MissingLibraryIsAClearError) {
  Phantom p("/nonexistent/libHD.so");
  ASSERT_TRUE(p.dev);
  EXPECT_EQ(p.dev->open(), SB_ERR_DEVICE);
  EXPECT_TRUE(p.host.logged("/nonexistent/libHD.so")) << p.host.lines.at(0);
  EXPECT_TRUE(p.host.logged("dlerror"));
  EXPECT_TRUE(p.host.logged("OpenHaptics"));
}

TEST(Phantom, InitFailureNamesTheHdError) {
  Fake fake;
  fake.set("fail_init", 1);
  Phantom p;
  ASSERT_TRUE(p.dev);
  EXPECT_EQ(p.dev->open(), SB_ERR_DEVICE);
  EXPECT_TRUE(p.host.logged("could not initialise")) << (p.host.lines.empty() ? "" : p.host.lines[0]);
  EXPECT_TRUE(p.host.logged("HD_COMM_CONFIG_ERROR"));
  EXPECT_TRUE(p.host.logged("fake: no device configured"));  // hdGetErrorString
  EXPECT_EQ(pos(fake.calls(), "hdStartScheduler"), std::string::npos);
}

TEST(Phantom, ReadsWorkspaceAndLimitsInSiUnits) {
  Fake fake;
  Phantom p;
  ASSERT_EQ(p.dev->open(), SB_OK);
  SbDeviceCaps c{};
  c.struct_size = sizeof c;
  ASSERT_EQ(p.dev->capabilities(&c), SB_OK);
  const double lo[3] = {-0.080, -0.060, -0.035}, hi[3] = {0.080, 0.060, 0.035};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(c.workspace_min_m[i], lo[i], 1e-12);
    EXPECT_NEAR(c.workspace_max_m[i], hi[i], 1e-12);
  }
  EXPECT_DOUBLE_EQ(c.max_force_n, 3.3);
  EXPECT_DOUBLE_EQ(c.continuous_force_n, 0.88);
  EXPECT_NEAR(c.max_stiffness_n_per_m, 1260, 1e-9);  // 1.26 N/mm
  EXPECT_NEAR(c.max_damping_n_s_per_m, 2, 1e-12);     // 0.002 N s/mm
  EXPECT_TRUE(c.flags & SB_DEVICE_OWNS_SERVO_THREAD);
  EXPECT_TRUE(c.flags & SB_DEVICE_FORCE_OUTPUT);
  EXPECT_TRUE(c.flags & SB_DEVICE_REPORTS_HEAT);
  // The workspace maps onto shadow space: its centre to the origin, the smallest
  // half-extent (35 mm) to 1 su.
  const haptics::Calibration cal = haptics::calibration_for_workspace(c, 1.0);
  ASSERT_TRUE(haptics::calibration_valid(cal));
  const double corner[3] = {0.080, 0.060, 0.035};
  double su[3];
  haptics::device_to_shadow_position(cal, corner, su);
  EXPECT_NEAR(su[2], 1.0, 1e-9);
  EXPECT_NEAR(su[0], 0.080 / 0.035, 1e-9);
  const std::string calls = fake.calls();
  EXPECT_NE(pos(calls, "hdDisable 0x4000"), std::string::npos) << "output must start disabled";
  EXPECT_EQ(pos(calls, "hdEnable 0x4000"), std::string::npos);
}

// The servo loop drives the fake through the driver's scheduler callback.
struct LoopRig {
  core::ShadowFrameExchange frames;
  Fake fake;
  Phantom p;
  IMode* mode = nullptr;
  std::unique_ptr<haptics::ServoLoop> loop;
  LoopRig() {
    haptics::ServoConfig cfg;
    cfg.tick_budget_us = 1e9;
    loop = std::make_unique<haptics::ServoLoop>(frames, cfg);
  }
  void start(long comm_error_at = -1) {
    fake.set("comm_error_at_frame", double(comm_error_at));
    ASSERT_EQ(p.dev->open(), SB_OK);
    ASSERT_EQ(loop->set_device(p.dev), SB_OK);
    mode = create_instance<IMode>(SB_TEST_HUGE_FORCE_SO, &p.host, SB_KIND_MODE);
    ASSERT_TRUE(mode);
    // Small enough (below the filter's engage threshold, 2% of 3.3 N) that the filter
    // re-engages after a scheduling stall on a loaded machine; nonzero all the same.
    set_param(mode->parameters(), "amplitude_n", 0.05);
    ASSERT_EQ(mode->activate(), SB_OK);
    ASSERT_TRUE(loop->set_mode(mode));
    ASSERT_EQ(loop->start(haptics::RunKind::RealTime), SB_OK);
  }
  ~LoopRig() {
    loop->stop();
    loop->set_mode(nullptr);
    loop.reset();
    if (mode) {
      mode->deactivate();
      mode->destroy();
    }
  }
};

TEST(Phantom, StateArrivesInMetresWithButtonsAndHeat) {
  LoopRig r;
  r.start();
  r.fake.wait_frames(100);
  const haptics::ProbeSnapshot s = r.loop->latest_probe();
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.buttons, 2u);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  // read_state outside a frame returns the latched state of the latest frame.
  ASSERT_EQ(r.p.dev->read_state(0, &st), SB_OK);
  EXPECT_NEAR(st.position_m[0], 0.010, 1e-12);
  EXPECT_NEAR(st.position_m[1], -0.020, 1e-12);
  EXPECT_NEAR(st.velocity_m_per_s[2], 0.030, 1e-12);
  EXPECT_DOUBLE_EQ(st.heat, 0.25);  // the hottest motor
  EXPECT_TRUE(st.flags & SB_STATE_VALID);
  EXPECT_NE(pos(r.fake.calls(), "force nonzero"), std::string::npos) << r.fake.calls();
}

TEST(Phantom, CommunicationErrorFlagsFaultAndCutsForce) {
  LoopRig r;
  r.start(300);  // after the filter's ramp, while force flows
  r.fake.wait_frames(500);
  SbDeviceState st{};
  st.struct_size = sizeof st;
  ASSERT_EQ(r.p.dev->read_state(0, &st), SB_OK);
  EXPECT_TRUE(st.flags & SB_STATE_FAULT);
  EXPECT_FALSE(st.flags & SB_STATE_VALID);
  EXPECT_FALSE(r.loop->latest_probe().valid);
  const std::string calls = r.fake.calls();
  const size_t err = pos(calls, "comm error injected");
  ASSERT_NE(err, std::string::npos) << calls;
  const size_t before = calls.rfind("force nonzero", err);
  EXPECT_NE(before, std::string::npos) << "force was flowing before the error:\n" << calls;
  EXPECT_EQ(calls.rfind("force "), calls.rfind("force zero")) << "the last force sent is zero:\n" << calls;
  EXPECT_EQ(pos(calls, "force nonzero", err), std::string::npos) << "no force after the fault:\n" << calls;
  r.loop->stop();
  r.p.dev->close();
  EXPECT_TRUE(r.p.host.logged("HD_COMM_ERROR"));
}

TEST(Phantom, EmergencyStopZeroesTheNextFramesWithoutCallingLibHd) {
  LoopRig r;
  r.start();
  r.fake.wait_frames(400);
  ASSERT_NE(pos(r.fake.calls(), "force nonzero"), std::string::npos) << r.fake.calls();
  auto* stop = static_cast<IEmergencyStop*>(r.p.dev->query_interface(SB_INTERFACE_EMERGENCY_STOP));
  ASSERT_TRUE(stop);
  const size_t before = r.fake.calls().size();
  stop->emergency_stop();
  const std::string during = r.fake.calls().substr(before);
  r.fake.wait_frames(r.fake.frames() + 50);
  // Once the stop has returned, at most the frame in flight may still send its force;
  // every one after it is zero. (Before it returned, a stall on a loaded machine may have
  // zeroed a frame and the filter re-engaged: only what follows the stop is asserted.) The
  // fake logs a force only when it changes: where the force was already zero when the stop
  // came, nothing follows it, and the last force logged is that zero.
  const std::string all = r.fake.calls();
  const std::string after = all.substr(before + during.size());
  EXPECT_NE(all.rfind("force zero"), std::string::npos) << all;
  EXPECT_EQ(all.rfind("force "), all.rfind("force zero")) << "the force now is zero:\n" << after;
  const size_t in_flight = pos(after, "force nonzero");
  if (in_flight != std::string::npos) {
    EXPECT_EQ(pos(after, "force nonzero", in_flight + 1), std::string::npos)
        << "more than the frame in flight sent a force after the stop:\n" << after;
  }
  EXPECT_EQ(pos(during, "hdDisable"), std::string::npos) << "the stop itself made no libHD call";
}

TEST(Phantom, ShutdownZeroesThenDisablesOutputThenStopsThenDisablesDevice) {
  LoopRig r;
  r.start();
  r.fake.wait_frames(400);
  r.loop->stop();
  r.p.dev->close();
  const std::string calls = r.fake.calls();
  const size_t enable = pos(calls, "hdEnable 0x4000");
  const size_t nonzero = calls.rfind("force nonzero");
  const size_t zero = pos(calls, "force zero", nonzero == std::string::npos ? 0 : nonzero);
  const size_t disable = pos(calls, "hdDisable 0x4000", enable);
  const size_t stop = pos(calls, "hdStopScheduler");
  const size_t unsched = pos(calls, "hdUnschedule");
  const size_t off = pos(calls, "hdDisableDevice");
  ASSERT_NE(enable, std::string::npos) << calls;
  ASSERT_NE(nonzero, std::string::npos) << calls;
  ASSERT_NE(zero, std::string::npos) << calls;
  ASSERT_NE(disable, std::string::npos) << calls;
  ASSERT_NE(stop, std::string::npos) << calls;
  ASSERT_NE(unsched, std::string::npos) << calls;
  ASSERT_NE(off, std::string::npos) << calls;
  EXPECT_LT(enable, nonzero);
  EXPECT_LT(zero, disable) << calls;
  EXPECT_LT(disable, stop) << calls;
  EXPECT_LT(stop, unsched) << calls;
  EXPECT_LT(unsched, off) << calls;
}

}  // namespace
