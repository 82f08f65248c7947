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
  // density, when given, replace the file's step and every rigid item's density.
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
      for (SceneItemSpec& item : spec->items)
        if (item.material.name == "rigid") item.material.density = density;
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
    // The servo's one wall-clock rule (a mode call or device read longer than the tick
    // budget zeroes the force, so that a mode too slow for real use shows it) set aside
    // with an unbounded budget: a loaded machine cannot change what these runs do.
    if (rig.servo) rig.servo->set_tick_budget_us(0);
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
#define REQUIRE_SIMULATION()                                                                        \
  if (!simulation_moves_bodies()) GTEST_SKIP() << "sb_physics does not step bodies in this build yet"

// One frame at a time (as the rig's run), keeping each chain part's lowest shadow centre
// and the frame at which it was there, and the grabbed point (object space) per frame.
struct Track {
  std::vector<double> low;
  std::vector<size_t> low_frame;
  std::vector<glm::dvec4> grabbed;
};
Track run_tracking(SceneRun& run, double seconds) {
  const size_t parts = run.rig.scene.items()[0].surfaces.size();
  Track t{std::vector<double>(parts, 1e300), std::vector<size_t>(parts, 0), {}};
  const size_t frames = size_t(seconds * 1000.0 / 17) + 1;
  for (size_t f = 0; f < frames; ++f) {
    run.rig.run(1.0 / 60);  // one frame
    SbPhysicsHand h{};
    h.struct_size = sizeof h;
    EXPECT_EQ(run.physics.read_hand(&h), SB_OK);
    t.grabbed.push_back(h.grabbing ? glm::dvec4(h.point[0], h.point[1], h.point[2], h.point[3]) : glm::dvec4(NAN));
    for (size_t k = 0; k < parts; ++k) {
      const double y = run.shadow(0, true, k).centre.y;
      if (y < t.low[k]) t.low[k] = y, t.low_frame[k] = f;
    }
  }
  return t;
}
double shadow_y(const SceneRun& run, const glm::dvec4& p) { return core::project(run.rig.scene.view(), p).position.y; }

// The cloth lies in the bottom of the ribbon's loop; the hand lifts the ribbon by its top.
// In the shadow the cloth is threaded through the loop, but the view's yw turn gives
// gravity a w part: the cloth is carried up, slides off the ribbon's 0.4 su of width in w
// and falls, ending all below the ribbon.
TEST(PhysicsScenes, ClothOverRibbonSlidesOffWhenLifted) {
  REQUIRE_SIMULATION();
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("cloth_over_ribbon", {{0, "resolution_u", "16"}}));
  // The ribbon's top vertex: the ribbon object's loop, radius 1, through (0, 1, 0, 0).
  const glm::dvec3 top = core::project(run.rig.scene.view(), {0, 1, 0, 0}).position;
  constexpr double kEnd = 1.2;  // [s] the lift ends at 0.6 s; the rest is sliding off
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("cloth_over_ribbon", top, 1.0, 0.5, kEnd)));
  const double ribbon_top0 = run.shadow(0, true, 0).y_max;
  auto cloth_w = [&] {
    double w = 0;
    const auto& x = run.rig.scene.items()[1].surfaces[0]->positions;
    for (const glm::dvec4& p : x) w += p.w / double(x.size());
    return w;
  };
  const double cloth_y0 = run.shadow(1, true, 0).centre.y, cloth_w0 = cloth_w();
  double cloth_high = -1e300;  // the cloth's centre at its highest
  uint32_t touched = 0;        // frames whose last step pushed a pair apart
  const size_t frames = size_t(kEnd * 1000.0 / 17) + 1;
  for (size_t f = 0; f < frames; ++f) {
    ASSERT_NO_FATAL_FAILURE(run.rig.run(1.0 / 60));
    cloth_high = std::max(cloth_high, run.shadow(1, true, 0).centre.y);
    SbPhysicsHand h{};
    h.struct_size = sizeof h;
    ASSERT_EQ(run.physics.read_hand(&h), SB_OK);
    touched += h.contacts > 0 ? 1u : 0u;
  }
  const auto ribbon = run.shadow(0, true, 0), cloth = run.shadow(1, true, 0);
  EXPECT_GT(ribbon.y_max, ribbon_top0 + 0.5) << "the ribbon was lifted";
  EXPECT_GT(touched, 0u) << "the lifted ribbon met the cloth";
  EXPECT_GT(cloth_high, cloth_y0) << "the ribbon carried the cloth up before it slid off";
  EXPECT_GT(std::abs(cloth_w() - cloth_w0), 0.2) << "the cloth moved in w by more than the ribbon's half width";
  EXPECT_LT(cloth.y_min, ribbon.y_min) << "the cloth's lowest point is below the ribbon";
  EXPECT_LT(cloth.y_max, ribbon.y_min) << "all of the cloth fell below the ribbon";
  EXPECT_LT(cloth.centre.y, cloth_high - 0.3) << "the cloth fell after sliding off";
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

// The sphere and the ribbon of a 2-link chain, linked in R^4 (the ribbon's crossing of
// w = 0 lies inside the sphere's ball). The hand takes the ribbon at that crossing (the
// ribbon swings to hang from it) and lifts it by 1 su: the sphere drops onto the ribbon,
// then rises with the grabbed point and is still threaded on it at the end.
TEST(PhysicsScenes, SphereOnARibbonIsLiftedAndCannotSlideOff) {
  REQUIRE_SIMULATION();
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("ribbon_through_sphere", kCoarseChain));
  // chain: sphere 1 (part 0) round the origin, ribbon 1 (part 1) through (0.25, 0, 0, 0).
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("ribbon_through_sphere", {0.25, 0, 0}, 1.0, 0.6, 1.0)));
  const Track t = run_tracking(run, 1.0);
  const glm::dvec4 grabbed = t.grabbed.back();
  ASSERT_TRUE(std::isfinite(grabbed.y)) << "the ribbon is held to the end";
  const size_t low = t.low_frame[0];
  const double hand_rise = shadow_y(run, grabbed) - shadow_y(run, t.grabbed[low]);
  const double sphere_rise = run.shadow(0, true, 0).centre.y - t.low[0];
  EXPECT_GT(shadow_y(run, grabbed), 0.5) << "the ribbon was lifted where it passes through the sphere";
  EXPECT_GT(hand_rise, 0.4) << "the grabbed point rose after the sphere came to rest on the ribbon";
  EXPECT_GT(sphere_rise, 0.8 * hand_rise) << "the sphere's centre rose with the ribbon";
  // Still threaded: the grabbed point of the ribbon is inside the sphere's ball in R^4.
  glm::dvec4 c(0.0);
  const auto& x = run.rig.scene.items()[0].surfaces[0]->positions;
  for (const glm::dvec4& p : x) c += p / double(x.size());
  EXPECT_LT(glm::length(grabbed - c), 1.0) << "the sphere cannot slide off the ribbon";
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

// Three links, sphere - ribbon - sphere, the view turned so that the chain runs down the
// shadow (gravity along the chain). The hand takes the first sphere by its top and lifts
// it: the ribbon drops onto the inside of the first sphere, the second sphere onto the
// ribbon, and then all three rise with the hand, each hanging below the one above, no
// further from it than the links allow (nothing passed through anything).
TEST(PhysicsScenes, LiftedChainLinksHang) {
  REQUIRE_SIMULATION();
  SceneRun run;
  std::vector<SceneRun::Override> three = kCoarseChain;
  three.push_back({0, "links", "3"});
  ASSERT_NO_FATAL_FAILURE(run.load("chain_lift", three));
  // The first sphere's end, (-1, 0, 0, 0): the top of the chain in the shadow.
  const glm::dvec3 end = core::project(run.rig.scene.view(), {-1, 0, 0, 0}).position;
  ASSERT_GT(end.y, 0.9) << "the scene's view hangs the chain down the shadow";
  constexpr double kEnd = 1.2;
  ASSERT_NO_FATAL_FAILURE(run.start(write_path("chain_lift", end, 1.5, 0.6, kEnd)));
  const double first0 = run.shadow(0, true, 0).centre.y;
  const Track t = run_tracking(run, kEnd);
  const SceneItem& chain = run.rig.scene.items()[0];
  ASSERT_EQ(chain.surfaces.size(), 3u);
  const glm::dvec4 grabbed = t.grabbed.back();
  ASSERT_TRUE(std::isfinite(grabbed.y)) << "the first sphere is held to the end";
  EXPECT_GT(run.shadow(0, true, 0).centre.y, first0 + 0.5) << "the first link was lifted";
  for (size_t k = 0; k < chain.surfaces.size(); ++k) {
    // From the frame the link was lowest (it had dropped onto the link above) to the end.
    const double hand_rise = shadow_y(run, grabbed) - shadow_y(run, t.grabbed[t.low_frame[k]]);
    const double rise = run.shadow(0, true, k).centre.y - t.low[k];
    EXPECT_GT(hand_rise, 0.3) << "link " << k;
    EXPECT_GT(rise, 0.6 * hand_rise) << "link " << k << " rose with the hand";
  }
  // A sphere's centre and a ribbon's centre linked through it are at most 1 + 1.25 apart.
  for (size_t k = 0; k + 1 < chain.surfaces.size(); ++k) {
    const double above = run.shadow(0, true, k).centre.y, below = run.shadow(0, true, k + 1).centre.y;
    EXPECT_LT(below, above) << "link " << k + 1 << " hangs below link " << k;
    EXPECT_LT(above - below, 2.25 + 0.05) << "link " << k + 1 << " is still linked with link " << k;
  }
  EXPECT_LE(run.rig.servo->force_max_n(), run.device_max_force() + 1e-9);
}

// The cloth scene's cloth, with the file's own density and springs, is stable at the file's
// dt: below the proven bound of semi-implicit Euler (an unstable cloth jitters at the
// motion clamp and stops falling, which would hide the outcome above).
TEST(PhysicsScenes, TheClothScenesClothIsStableAtItsStep) {
  std::string error;
  const auto spec = read_scene(std::string(SB_ASSETS) + "/scenes/cloth_over_ribbon.json", &error);
  ASSERT_TRUE(spec) << error;
  SceneRun run;
  ASSERT_NO_FATAL_FAILURE(run.load("cloth_over_ribbon"));
  const SceneItem& cloth = run.rig.scene.items()[1];
  ASSERT_EQ(cloth.object_id(), "cloth");
  core::physics::World w;
  const size_t b = w.add_surface(*cloth.surfaces[0], body_params(cloth.material, cloth.object_id()));
  ASSERT_TRUE(spec->physics.dt);
  EXPECT_GT(w.step_bound(b), *spec->physics.dt);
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
// With the servo's wall-clock rule set aside (SceneRun::start), what is left of a lockstep
// run (servo ticks, the lift mode, the simulation stepped to servo time, the published
// positions) depends on the inputs only, so the test runs on any machine, however loaded,
// and fails if anything else leaks in.
TEST(PhysicsScenes, TwoLockstepRunsGiveTheSameBits) {
  auto once = [&](std::vector<glm::dvec4>* x, double* force_max) {
    SceneRun run;
    run.load("ribbon_through_sphere");
    run.start(write_path("determinism", {0.25, 0, 0}, 0.2, 0.1, 0.25));
    run.rig.run(0.25);
    const SceneItem& it = run.rig.scene.items()[0];
    for (const auto& s : it.surfaces) x->insert(x->end(), s->positions.begin(), s->positions.end());
    *force_max = run.rig.servo->force_max_n();
    const haptics::SafetyCounters c = run.rig.servo->safety_counters();
    EXPECT_EQ(c.overruns + c.stalls + run.rig.servo->device_stalls(), 0u) << "no tick was judged by the wall clock";
    SbPhysicsHand h{};
    h.struct_size = sizeof h;
    EXPECT_EQ(run.physics.read_hand(&h), SB_OK);
    EXPECT_EQ(h.grabbing, 1u) << "the run grabbed and lifted the ribbon";
    return run.physics.report_json();
  };
  std::vector<glm::dvec4> a, b;
  double fa = 0, fb = 0;
  const std::string ra = once(&a, &fa), rb = once(&b, &fb);
  ASSERT_FALSE(ra.empty());
  EXPECT_GT(fa, 0.0) << "the band pulled on the device";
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
