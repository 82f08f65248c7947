// bench_physics_tick: the haptic tick while the host simulates what the hand holds
// (printed; docs/BENCHMARKS.md, "Physics").
//   A 64x64 cloth (8k triangles) simulated by the physics runner on its own thread in
//   real time, falling under gravity; the lift mode holds it by the vertex nearest the
//   probe (its real tick in the real-time servo loop: the published hand read through
//   IPhysics, the picked point projected, the band's force through the safety filter)
//   while a second thread, paced at 16 ms by the clock as the frame loop is, calls the
//   mode's frame() with the grab button down (the grab follows the simulated device's
//   circle: the cloth is dragged) and publishes the cloth's positions
//   (PhysicsRunner::control_step). Printed: the tick's median, p99, p99.9 and max, and
//   the bare servo tick's (a trivial mode, the same loop and device, no simulation) in
//   the same run; the frame side's frames per second (62.5 when nothing makes it wait)
//   and the median and max of one frame's call (the mode's frame and the publish); the
//   simulation's steps per second and its speed against real time; the load average
//   before and after.
// Usage: bench_physics_tick [seconds per run, default 10]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/physics.h>

#include "core/shadow_frame.h"
#include "core/thread_role.h"
#include "haptics/servo_loop.h"
#include "physics_runner.h"
#include "real_time_servo.h"
#include "scene_model.h"
#include "sticky_harness.h"

namespace {

using namespace sb;
using namespace sb::bench;

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// The scene, its frames and the simulation, as the app has them (no window).
struct PhysicsRig {
  core::ShadowFrameExchange frames{true};
  app::SceneModel scene{frames};
  app::PhysicsRunner physics{scene};
};

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 10.0;
  if (!(seconds > 0)) {
    std::fprintf(stderr, "usage: bench_physics_tick [seconds per run > 0]\n");
    return 2;
  }
  const std::string load_before = load_average();
  std::unique_ptr<loader::DeviceInstance> dev_keep;
  std::string error;
  // A moving hand: the simulated device's circle (the grab follows it).
  dev_keep = harness().host.create_device("simulated", &error);
  if (!dev_keep) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  sb::IDevice* dev = dev_keep->get();
  loader::set_param_text(dev->parameters(), "record_capacity", "1000", &error);
  loader::set_param_text(dev->parameters(), "figure", "circle", &error);
  if (dev->open() != SB_OK) return 1;

  // The scene lives on a thread whose role is main (it publishes), as in the app.
  std::unique_ptr<PhysicsRig> rig;
  std::thread([&] {
    core::this_thread_role() = core::ThreadRole::Main;
    rig = std::make_unique<PhysicsRig>();
    if (!rig->scene.add_item(harness().host, app::SceneItemSpec{"cloth", {{"resolution_u", "64"}, {"resolution_v", "64"}}},
                             &error))
      std::fprintf(stderr, "%s\n", error.c_str());
    rig->physics.rebuild();
  }).join();
  if (!rig->physics.simulating()) {
    std::fprintf(stderr, "the cloth is not simulated\n");
    return 1;
  }
  const size_t triangles = rig->scene.triangle_count();
  harness().services.set(SB_SERVICE_PHYSICS, static_cast<sb::IPhysics*>(&rig->physics));
  auto lift = harness().host.create_mode("lift", &error);
  if (!lift) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 1;
  }
  loader::set_param_text(lift->get()->parameters(), "capture", "100", &error);  // the nearest vertex, wherever
  lift->get()->activate();

  // The bare tick first: the machine's floor, nothing simulated yet.
  BareMode bare_mode;
  const haptics::TickStats bare = run_real_time(rig->frames, &bare_mode, dev, seconds, {}, nullptr, nullptr);

  // Then the lift tick with the cloth falling and dragged.
  rig->physics.start(app::PhysicsRunner::Clock::RealTime);
  const auto t0 = std::chrono::steady_clock::now();
  bool main_role = false;
  const uint64_t published0 = rig->scene.publish_count();
  uint64_t calls = 0;
  std::string scheduling;
  std::vector<double> frame_ms;  // one frame's call, the frame side's own work
  frame_ms.reserve(size_t(seconds * 100) + 16);
  const haptics::TickStats busy = run_real_time(
      rig->frames, lift->get(), dev, seconds,
      [&](haptics::ServoLoop& loop) {
        if (!main_role) core::this_thread_role() = core::ThreadRole::Main, main_role = true;
        const auto f0 = std::chrono::steady_clock::now();
        const double t_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const haptics::ProbeSnapshot snap = loop.latest_probe();
        SbProbe probe{};
        probe.struct_size = sizeof probe;
        probe.t_s = snap.t_s;
        for (int i = 0; i < 3; ++i) probe.position[i] = snap.position[i], probe.velocity[i] = snap.velocity[i];
        probe.buttons = 1;  // the grab button held throughout
        SbFrameInput in{};
        in.struct_size = sizeof in;
        in.t_s = t_s;
        in.view = &rig->frames.latest()->abi_for_minor(lift->abi_minor());
        in.probe = &probe;
        rig->frames.pin(rig->frames.latest());
        lift->get()->frame(&in);
        rig->frames.unpin();
        rig->physics.control_step(t_s);  // the latest positions to the scene: one publish
        frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f0).count());
      },
      &calls, &scheduling);
  SbPhysicsHand hand{};
  hand.struct_size = sizeof hand;
  rig->physics.read_hand(&hand);
  const uint64_t steps = rig->physics.steps(), published = rig->scene.publish_count() - published0;
  const double sim_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double speed = double(steps) * rig->physics.dt() / sim_s;  // simulated s per wall s
  rig->physics.stop();
  std::sort(frame_ms.begin(), frame_ms.end());
  const double frame_median = frame_ms.empty() ? 0.0 : frame_ms[frame_ms.size() / 2];
  const double frame_max = frame_ms.empty() ? 0.0 : frame_ms.back();
  lift->get()->deactivate();
  dev->close();
  const uint64_t cloth_id = rig->scene.items()[0].surface_meta[0].id;
  const core::SurfaceVersions::Counts vc = rig->scene.surface_version_counts(cloth_id);
  std::printf("lift tick, %zu-triangle cloth simulated in real time (%.0f s, %s): %llu ticks, median %.3f us, p99 %.3f "
              "us, p99.9 %.3f us, max %.1f us; bare tick (same run, no simulation) median %.3f us, p99 %.3f us, p99.9 "
              "%.3f us; frame side %llu frames (%.1f frames/s; one frame's call median %.2f ms, max %.1f ms; %llu "
              "publishes: %zu versions, %zu in recycled buffers, %zu copied whole, %zu buffers), %llu physics steps "
              "(%.0f steps/s, %.3gx real time), hand %s, %u contacts; load average %s before, %s after, %u cores\n",
              triangles, seconds, scheduling.c_str(), (unsigned long long)busy.ticks, busy.median_us, busy.p99_us,
              busy.p999_us, busy.max_us, bare.median_us, bare.p99_us, bare.p999_us, (unsigned long long)calls,
              double(calls) / seconds, frame_median, frame_max, (unsigned long long)published, vc.versions,
              vc.recycled, vc.full_copies, vc.buffers, (unsigned long long)steps, double(steps) / sim_s, speed,
              hand.grabbing ? "grabbing" : "not grabbing",
              hand.contacts, load_before.c_str(), load_average().c_str(), std::thread::hardware_concurrency());
  // Destroyed on a thread whose role lets it (the frames' worker joins here).
  harness().services.set(SB_SERVICE_PHYSICS, nullptr);
  lift.reset();
  std::thread([&] {
    core::this_thread_role() = core::ThreadRole::Main;
    rig.reset();
  }).join();
  return 0;
}
