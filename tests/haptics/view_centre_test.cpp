// The view centre in the servo loop (thesis 4.5.1: translation applied in tandem
// to graphics and haptics): the probe's shadow position is the calibrated device position
// plus the centre, from the next tick on, never torn between ticks; forces are unchanged by
// it; and the app's sb.view_centre.v1 service refuses bad input and reaches the loop.
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <thread>

#include "core/thread_role.h"
#include "plugin_fixture.h"
#include "view_centre_service.h"

namespace {

using namespace sb;
using namespace sb::test;
using haptics::RunKind;

// A still hand at device (0.03, -0.02, 0) m; calibration 10 su/m, shadow x = -device y.
Rig still_rig() {
  return Rig(Rig::quiet_config(), [](IParameters* p) {
    set_param(p, "centre_x_m", 0.03);
    set_param(p, "centre_y_m", -0.02);
  });
}

haptics::Calibration test_calibration() {
  haptics::Calibration c;
  c.su_per_m = 10;
  c.axis[0] = 1, c.axis[1] = 0;
  c.sign[0] = -1;
  return c;
}

TEST(ViewCentre, servo_probe_is_calibrated_position_plus_centre_within_1e_12) {
  Rig rig = still_rig();
  ASSERT_TRUE(rig.device);
  ASSERT_TRUE(rig.loop->set_calibration(test_calibration()));
  SbProbe seen{};
  FnMode mode([&](const SbTickInput* in, SbTickOutput*) -> int32_t {
    seen = in->probe;
    return SB_OK;
  });
  rig.loop->set_mode(&mode);
  ASSERT_EQ(rig.loop->start(RunKind::Lockstep), SB_OK);
  rig.loop->run_ticks(10);
  // Calibrated: (0.2, 0.3, 0) su (servo_loop_test's ProbeIsCalibratedDevicePosition).
  EXPECT_NEAR(seen.position[0], 0.2, 1e-12);
  EXPECT_NEAR(seen.position[1], 0.3, 1e-12);
  const double centre[3] = {1.5, -0.25, 0.75};
  ASSERT_TRUE(rig.loop->set_view_centre(centre));
  rig.loop->run_ticks(1);  // the very next tick adds it
  EXPECT_NEAR(seen.position[0], 0.2 + 1.5, 1e-12);
  EXPECT_NEAR(seen.position[1], 0.3 - 0.25, 1e-12);
  EXPECT_NEAR(seen.position[2], 0.0 + 0.75, 1e-12);
  // Every consumer of latest_probe (probe drawing, trail, tunnel, sonifier depth, best view)
  // sees the same centred position the mode saw.
  const haptics::ProbeSnapshot p = rig.loop->latest_probe();
  for (int i = 0; i < 3; ++i) EXPECT_EQ(p.position[i], seen.position[i]);
  // A translation moves no velocity: the still hand stays still.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(seen.velocity[i], 0.0, 1e-9);
  double back[3];
  rig.loop->view_centre(back);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(back[i], centre[i]);
  // Bad input leaves the centre as it was.
  const double bad[3] = {0, NAN, 0};
  EXPECT_FALSE(rig.loop->set_view_centre(bad));
  EXPECT_FALSE(rig.loop->set_view_centre(nullptr));
  rig.loop->run_ticks(1);
  EXPECT_NEAR(seen.position[0], 1.7, 1e-12);
  rig.loop->stop();
}

TEST(ViewCentre, servo_forces_are_unchanged_by_the_centre_exactly) {
  // The same constant shadow force with and without a centre reaches the device unchanged
  // (a translation has no effect on directions).
  std::vector<Sample> runs[2];
  for (int k = 0; k < 2; ++k) {
    Rig rig = still_rig();
    ASSERT_TRUE(rig.device);
    ASSERT_TRUE(rig.loop->set_calibration(test_calibration()));
    if (k == 1) {
      const double centre[3] = {3, -2, 1};
      ASSERT_TRUE(rig.loop->set_view_centre(centre));
    }
    FnMode mode([](const SbTickInput* in, SbTickOutput* out) -> int32_t {
      if (in->tick_index < 100) return SB_OK;  // small first, so the filter engages
      out->force_n[0] = 0.5, out->force_n[1] = -0.25, out->force_n[2] = 0.125;
      return SB_OK;
    });
    rig.loop->set_mode(&mode);
    ASSERT_EQ(rig.loop->start(RunKind::Lockstep), SB_OK);
    rig.loop->run_ticks(3000);  // past the engage gate and into the ramp
    rig.loop->stop();
    runs[k] = recorded(rig.device);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  ASSERT_GT(runs[0].size(), 2900u);
  double peak = 0;
  for (size_t i = 0; i < runs[0].size(); ++i) {
    for (int a = 0; a < 3; ++a) ASSERT_EQ(runs[0][i].f[a], runs[1][i].f[a]) << "sample " << i;
    peak = std::max(peak, runs[0][i].length());
  }
  EXPECT_GT(peak, 0.1);  // the force did reach the device
}

TEST(ViewCentre, servo_never_sees_a_torn_centre_while_main_writes_in_real_time) {
  // Main writes (k, k, k) as fast as it can while the loop ticks on its own thread; every
  // tick must see the three components of one write, never a mix.
  Rig rig;  // figure "still" at the device origin: calibrated position 0
  ASSERT_TRUE(rig.device);
  haptics::Calibration cal;  // centre 0, identity axes
  ASSERT_TRUE(rig.loop->set_calibration(cal));
  std::atomic<uint64_t> ticks{0}, torn{0};
  FnMode mode([&](const SbTickInput* in, SbTickOutput*) -> int32_t {
    const double* p = in->probe.position;
    if (p[0] != p[1] || p[1] != p[2]) torn.fetch_add(1, std::memory_order_relaxed);
    ticks.fetch_add(1, std::memory_order_relaxed);
    return SB_OK;
  });
  rig.loop->set_mode(&mode);
  ASSERT_EQ(rig.loop->start(RunKind::RealTime), SB_OK);
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
  double k = 0;
  while (std::chrono::steady_clock::now() < until || ticks.load() < 50) {
    k += 1;
    const double c[3] = {k, k, k};
    rig.loop->set_view_centre(c);
    if (k > 1e7) break;
  }
  rig.loop->stop();
  EXPECT_GE(ticks.load(), 50u);
  EXPECT_EQ(torn.load(), 0u);
}

TEST(ViewCentre, service_refuses_bad_input_resets_and_reaches_the_loop) {
  Rig rig = still_rig();
  ASSERT_TRUE(rig.device);
  app::ViewCentreService service;
  const double early[3] = {0.5, 0, 0};
  ASSERT_EQ(service.set_centre(early), SB_OK);  // before a loop exists: kept
  service.attach(rig.loop.get());               // ... and handed over on attach
  double c[3];
  rig.loop->view_centre(c);
  EXPECT_EQ(c[0], 0.5);
  const double at[3] = {1, 2, 3};
  ASSERT_EQ(service.set_centre(at), SB_OK);
  rig.loop->view_centre(c);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(c[i], at[i]);
  double got[3] = {};
  service.get_centre(got);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(got[i], at[i]);
  const double bad[3] = {INFINITY, 0, 0};
  EXPECT_EQ(service.set_centre(bad), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(service.set_centre(nullptr), SB_ERR_INVALID_ARGUMENT);
  service.get_centre(got);
  EXPECT_EQ(got[0], 1.0);  // unchanged
  service.get_centre(nullptr);  // ignored, no crash
  service.reset();
  rig.loop->view_centre(c);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(c[i], 0.0);
  EXPECT_EQ(service.centre(), glm::dvec3(0.0));
  service.attach(nullptr);
}

// [main] only: a tick that found the service cannot move the centre under the main thread.
TEST(ViewCentre, service_refuses_the_haptic_thread) {
  app::ViewCentreService service;
  const double at[3] = {1, 2, 3};
  ASSERT_EQ(service.set_centre(at), SB_OK);
  int32_t rc = SB_OK;
  double got[3] = {-1, -1, -1};
  std::thread haptic([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    const double moved[3] = {9, 9, 9};
    rc = service.set_centre(moved);
    service.get_centre(got);
  });
  haptic.join();
  EXPECT_EQ(rc, SB_ERR_STATE);
  EXPECT_EQ(service.centre(), glm::dvec3(1, 2, 3));
  EXPECT_EQ(got[0], -1.0);  // nothing written
  EXPECT_GE(core::haptic_refusals("IViewCentre::set_centre"), 1u);
}

}  // namespace
