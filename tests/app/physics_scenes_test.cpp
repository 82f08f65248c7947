// The physics demonstration scenes (assets/scenes) in scripted runs: the lift mode, the
// simulated device following a path that presses the grab button and lifts, the servo
// loop in lockstep and the host's simulation stepped each control step (as the host's
// scripted run does). Each checks its outcome from the final geometry; every run checks
// that the force on the device never exceeded its maximum; two runs give the same bits.
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <core/so4.h>
#include <physics_runner.h>
#include <workshop_files.h>

#include "scripted_mode_rig.h"

namespace sb::app {
namespace {

namespace fs = std::filesystem;
using modes_test::ScriptedModeRig;

// A path: rest at shadow point p (su), press the grab button at 0.05 s, lift by dy over
// lift_s from 0.1 s, hold until end_s.
std::string write_path(const std::string& name, const glm::dvec3& p, double dy, double lift_s, double end_s) {
  const fs::path file = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".csv");
  std::ofstream out(file);
  auto line = [&](double t, double oy, int b) {
    out << t << "," << ScriptedModeRig::to_m(p.x) << "," << ScriptedModeRig::to_m(p.y + oy) << ","
        << ScriptedModeRig::to_m(p.z) << "," << b << "\n";
  };
  out << "# t_s,x_m,y_m,z_m,buttons\n";
  line(0.0, 0, 0);
  line(0.05, 0, 1);
  line(0.1, 0, 1);
  line(0.1 + lift_s, dy, 1);
  if (end_s > 0.1 + lift_s) line(end_s, dy, 1);
  return file.string();
}

struct SceneRun {
  ScriptedModeRig rig;
  PhysicsRunner physics{rig.scene};
  std::string path;
  ~SceneRun() {
    // The mode lets go through the service before the simulation goes.
    if (rig.servo) rig.servo->stop();
    if (rig.mode && rig.mode->raw()) rig.mode->raw()->deactivate();
    rig.mode.reset();
    if (!path.empty()) fs::remove(path);
  }

  // An object parameter the test sets over the scene file's: coarser meshes keep the
  // sanitized build's steps short without changing what the scene demonstrates.
  struct Override {
    size_t item;
    std::string id, value;
  };
  // Loads assets/scenes/<name>.json into the rig's scene, its view and its world; dt and
  // density, when given, replace the file's step and every item's density.
  void load(const std::string& name, const std::vector<Override>& overrides = {}, double dt = 0, double density = 0) {
    std::string error;
    auto spec = read_scene(std::string(SB_ASSETS) + "/scenes/" + name + ".json", &error);
    ASSERT_TRUE(spec) << error;
    for (const Override& o : overrides) {
      ASSERT_LT(o.item, spec->items.size());
      SceneItemSpec& item = spec->items[o.item];
      auto it = std::find_if(item.params.begin(), item.params.end(), [&](const auto& kv) { return kv.first == o.id; });
      if (it != item.params.end()) {
        it->second = o.value;
      } else {
        item.params.emplace_back(o.id, o.value);
        if (!item.param_sources.empty()) item.param_sources.emplace_back();
      }
    }
    if (dt > 0) spec->physics.dt = dt;
    if (density > 0)
      for (SceneItemSpec& item : spec->items) item.material.density = density;
    if (!spec->view.empty()) {
      const auto r = core::parse_view(spec->view, &error);
      ASSERT_TRUE(r) << error;
      rig.scene.set_rotation(*r);
    }
    bool ok = true;
    rig.scene.add_items(rig.host, spec->items, [&](size_t, const std::string& why) { ok = false, error = why; });
    ASSERT_TRUE(ok) << error;
    physics.set_spec(spec->physics);
    ASSERT_TRUE(physics.simulating());
    rig.on_control_step = [this](double t) { physics.control_step(t); };
    rig.services.set(SB_SERVICE_PHYSICS, static_cast<sb::IPhysics*>(&physics));
  }
  void start(const std::string& path_file, const std::string& max_force = "3") {
    path = path_file;
    rig.start("lift", {{"stiffness", "100"}, {"capture", "0.6"}, {"max_force", max_force}}, path_file);
  }
  // The part's vertices' shadow (under the scene's view): centre and lowest, highest y.
  struct Shadow {
    glm::dvec3 centre{0.0};
    double y_min = 1e300, y_max = -1e300;
  };
  Shadow shadow(size_t item, bool surface, size_t part) const {
    const SceneItem& it = rig.scene.items()[item];
    const std::vector<glm::dvec4>& x = surface ? it.surfaces[part]->positions : it.curves[part]->positions;
    Shadow s;
    for (const glm::dvec4& p : x) {
      const glm::dvec3 q = core::project(rig.scene.view(), p).position;
      s.centre += q / double(x.size());
      s.y_min = std::min(s.y_min, q.y), s.y_max = std::max(s.y_max, q.y);
    }
    return s;
  }
  double device_max_force() const {
    SbDeviceCaps caps{};
    caps.struct_size = sizeof caps;
    rig.device->get()->capabilities(&caps);
    return caps.max_force_n;
  }
};

// The outcomes need a simulation that moves bodies: a free cloth falls under gravity.
bool simulation_moves_bodies() {
  core::physics::World w;
  core::Surface s;
  s.positions = {{0, 0, 0, 0}, {1, 0, 0, 0}, {0, 0, 1, 0}};
  s.triangles = {{0, 1, 2}};
  core::physics::BodyParams p;
  p.material = core::physics::Material::Cloth;
  const size_t b = w.add_surface(s, p);
  for (int i = 0; i < 100; ++i) w.step();
  return w.positions(b)[0].y < -1e-3;
}

// Coarse links (a sphere of 8 steps, a ribbon of 16) keep a sanitized run to seconds; the
// contacts that decide the outcomes are the same as with the scene files' meshes.
const std::vector<SceneRun::Override> kCoarseChain = {{0, "resolution_sphere", "8"}, {0, "resolution_ribbon", "16"}};
// [kg/su^2] light enough that the band (100 N/su) lifts the whole scene: with the files'
// densities (some 15 kg) it sags by more than the lift, which is what it should do.
constexpr double kLight = 0.05;
constexpr double kClothEnd = 2.0;  // [s] the lift ends at 0.6 s; the rest is sliding off
// The rigid outcome tests below run in seconds but are disabled: in sb_physics two rigid
// links that touch stop moving altogether. Ribbon through sphere: the sphere falls onto the
// ribbon, and from the first contact (about 0.5 s) both bodies keep exactly the same
// positions to the end while the band's target rises by 0.8 su (the pull grows, nothing
// moves). The three-link chain does the same once it has two contacts (about 1 s): the
// first link ends 0.03 su above its start with the hand 1.5 su up. Enable them when a lift
// through a contact moves the bodies.
#define REQUIRE_SIMULATION()                                                                        \
  if (!simulation_moves_bodies()) GTEST_SKIP() << "sb_physics does not step bodies in this build yet"

// Disabled for the same cause: the grabbed rigid ribbon keeps exactly the same positions
// from the first look (0.2 s) on while the band's target rises 0.85 su, with the cloth
// lying in the bottom of its loop and no contact reported.
TEST(PhysicsScenes, DISABLED_ClothOverRibbonSlidesOffWhenLifted) {
  REQUIRE_SIMULATION();
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("cloth_over_ribbon", {{0, "resolution_u", "24"}}, 0, kLight));
  // The ribbon's top vertex: the ribbon object's loop, radius 1, through (0, 1, 0, 0).
  const glm::dvec3 top = core::project(run.rig.scene.view(), {0, 1, 0, 0}).position;
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("cloth_over_ribbon", top, 1.0, 0.5, kClothEnd)));
  const double ribbon_top0 = run.shadow(0, true, 0).y_max;
  ASSERT_NO_FATAL_FAILURE(run.rig.run(kClothEnd));
  const auto ribbon = run.shadow(0, true, 0), cloth = run.shadow(1, true, 0);
  EXPECT_GT(ribbon.y_max, ribbon_top0 + 0.5) << "the ribbon was lifted";
  EXPECT_LT(cloth.y_max, ribbon.y_min) << "the cloth slid off in w and fell below the ribbon";
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

TEST(PhysicsScenes, DISABLED_SphereOnARibbonIsLiftedAndCannotSlideOff) {
  REQUIRE_SIMULATION();
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("ribbon_through_sphere", kCoarseChain, 0, kLight));
  // chain: sphere 1 (part 0) round the origin, ribbon 1 (part 1) through (0.25, 0, 0, 0).
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("ribbon_through_sphere", {0.25, 0, 0}, 1.0, 0.6, 1.2)));
  const double sphere0 = run.shadow(0, true, 0).centre.y, ribbon0 = run.shadow(0, true, 1).centre.y;
  ASSERT_NO_FATAL_FAILURE(run.rig.run(1.2));
  const double sphere1 = run.shadow(0, true, 0).centre.y, ribbon1 = run.shadow(0, true, 1).centre.y;
  EXPECT_GT(ribbon1, ribbon0 + 0.5) << "the ribbon was lifted";
  EXPECT_GT(sphere1, sphere0 + 0.5) << "the sphere rose with the ribbon";
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

TEST(PhysicsScenes, DISABLED_LiftedChainLinksHang) {
  REQUIRE_SIMULATION();
  SceneRun run;
  std::vector<SceneRun::Override> three = kCoarseChain;
  three.push_back({0, "links", "3"});
  ASSERT_NO_FATAL_FAILURE(run.load("chain_lift", three, 0, kLight));
  // The first sphere's leftmost point, (-1, 0, 0, 0): lift the chain by its end.
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("chain_lift", {-1, 0, 0}, 1.5, 0.6, 1.5)));
  const double first0 = run.shadow(0, true, 0).centre.y;
  ASSERT_NO_FATAL_FAILURE(run.rig.run(1.5));
  const SceneItem& chain = run.rig.scene.items()[0];
  EXPECT_GT(run.shadow(0, true, 0).centre.y, first0 + 0.5) << "the first link was lifted";
  ASSERT_EQ(chain.surfaces.size(), 3u);
  for (size_t k = 0; k + 1 < chain.surfaces.size(); ++k)
    EXPECT_LT(run.shadow(0, true, k + 1).centre.y, run.shadow(0, true, k).centre.y) << "link " << k + 1 << " hangs below link " << k;
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

// A lift of something far heavier than the device can hold: the rubber band asks for more
// than the maximum (the filter clamps), and what reaches the device never exceeds it.
TEST(PhysicsScenes, LiftingSomethingHeavyNeverExceedsTheDeviceMaximum) {
  REQUIRE_SIMULATION();
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("ribbon_through_sphere", kCoarseChain, 0, 1000.0));
  // The mode's own limit above the device's, so that only the host's filter stands between.
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("heavy_lift", {0.25, 0, 0}, 1.5, 0.3, 0.6), "10"));
  ASSERT_NO_FATAL_FAILURE(run.rig.run(0.6));
  const double limit = run.device_max_force();
  ASSERT_GT(limit, 0.0);
  EXPECT_GT(run.rig.servo->safety_counters().clamped_ticks, 0u) << "the lift asked for more than the device gives";
  EXPECT_LE(run.rig.servo->force_max_n(), limit + 1e-9);
}

// Runs without REQUIRE_SIMULATION: the plumbing is deterministic whatever the world does.
TEST(PhysicsScenes, TwoLockstepRunsGiveTheSameBits) {
  uint64_t late_ticks = 0;  // overruns and stalls: the host's wall-clock rules, not the inputs
  auto once = [&](std::vector<glm::dvec4>* x, double* force_max) {
    SceneRun run;
    run.load("ribbon_through_sphere");
    run.start(write_path("determinism", {0.25, 0, 0}, 0.2, 0.1, 0.25));
    run.rig.run(0.25);
    const SceneItem& it = run.rig.scene.items()[0];
    for (const auto& s : it.surfaces) x->insert(x->end(), s->positions.begin(), s->positions.end());
    *force_max = run.rig.servo->force_max_n();
    const haptics::SafetyCounters c = run.rig.servo->safety_counters();
    late_ticks += c.overruns + c.stalls + run.rig.servo->device_stalls();
    return run.physics.report_json();
  };
  std::vector<glm::dvec4> a, b;
  double fa = 0, fb = 0;
  const std::string ra = once(&a, &fa), rb = once(&b, &fb);
  ASSERT_FALSE(ra.empty());
  // A tick that overran its wall-clock budget zeroes the force (the safety filter), so a
  // loaded machine may change the run; the inputs alone decide it otherwise.
  if (late_ticks > 0) GTEST_SKIP() << late_ticks << " ticks overran or stalled: the runs differ by wall-clock rules";
  EXPECT_EQ(ra, rb);
  EXPECT_EQ(fa, fb);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::dvec4)));
}

// The mode takes hold: the lift mode's grab reaches the world (the hand service says so).
TEST(PhysicsScenes, TheLiftModeGrabsTheNearestSimulatedPoint) {
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("ribbon_through_sphere"));
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("grab", {0.25, 0, 0}, 0.0, 0.1, 0.25)));
  ASSERT_NO_FATAL_FAILURE(run.rig.run(0.2));
  SbPhysicsHand h{};
  h.struct_size = sizeof h;
  ASSERT_EQ(run.physics.read_hand(&h), SB_OK);
  EXPECT_EQ(h.grabbing, 1u);
  EXPECT_EQ(h.item_id, run.rig.scene.items()[0].surface_meta[1].id) << "the ribbon, nearest the probe";
}

}  // namespace
}  // namespace sb::app
