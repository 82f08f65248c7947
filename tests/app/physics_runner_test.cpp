// The host's simulation plumbing (physics_runner.h) and the scene file's materials: the
// names and values a file may give (errors with file, line and reason, the item still
// loading fixed), the object defaults, physics off changing nothing, lockstep steps
// counted from servo time, the same inputs giving the same bits, the hand's service
// refusing what it cannot do, and the frame side never waiting for a step in real time.
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include <core/so4.h>
#include <core/geometry_ops.h>
#include <core/surface_versions.h>
#include <physics_runner.h>
#include <workshop_files.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

std::string scene_text(const std::string& item_material, const std::string& physics = "") {
  return std::string("{\n  \"shadowbench_scene\": 1,\n  \"items\": [\n") +
         "    {\"object\": \"sphere\"},\n" +
         "    {\"object\": \"cloth\"" + (item_material.empty() ? "" : ",\n     \"material\": " + item_material) + "}\n  ]" +
         (physics.empty() ? "" : ",\n  \"physics\": " + physics) + "\n}\n";
}

TEST(PhysicsFiles, MaterialNamesAndParametersAreRead) {
  std::string error;
  auto s = parse_scene_text(scene_text("\"rigid\""), "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->items[1].material.name, "rigid");
  EXPECT_TRUE(s->items[0].material.name.empty());  // the object's default
  s = parse_scene_text(scene_text(R"({"name": "cloth", "density": 0.5, "stiffness": 800, "damping": 2, "friction": 0.1})"),
                       "s.json", &error);
  ASSERT_TRUE(s) << error;
  const MaterialSpec& m = s->items[1].material;
  EXPECT_EQ(m.name, "cloth");
  EXPECT_DOUBLE_EQ(*m.density, 0.5);
  EXPECT_DOUBLE_EQ(*m.stiffness, 800);
  EXPECT_DOUBLE_EQ(*m.damping, 2);
  EXPECT_DOUBLE_EQ(*m.friction, 0.1);
  EXPECT_TRUE(s->items[1].material_error.empty());
}

TEST(PhysicsFiles, BadMaterialNamesTheFileLineAndReasonAndTheItemStaysFixed) {
  std::string error;
  auto s = parse_scene_text(scene_text("\"jelly\""), "dir/s.json", &error);
  ASSERT_TRUE(s) << error;  // the rest loads
  ASSERT_EQ(s->items.size(), 2u);
  EXPECT_EQ(s->items[1].material.name, "fixed");
  EXPECT_EQ(s->items[1].material_source, "dir/s.json:6");  // the line of "material"
  EXPECT_NE(s->items[1].material_error.find("unknown material \"jelly\""), std::string::npos) << s->items[1].material_error;
  EXPECT_TRUE(s->items[0].material_error.empty());

  s = parse_scene_text(scene_text(R"({"name": "cloth", "density": -1})"), "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->items[1].material.name, "fixed");
  EXPECT_EQ(s->items[1].material_source, "s.json:6");
  EXPECT_NE(s->items[1].material_error.find("density must be at least 1e-06"), std::string::npos) << s->items[1].material_error;
  EXPECT_NE(s->items[1].material_error.find("kg/su^2"), std::string::npos);
  // The world's ranges, named: beyond them a step could overflow (a stiffness of 1e200
  // made a cloth's positions NaN in one step).
  s = parse_scene_text(scene_text(R"({"name": "cloth", "stiffness": 1e200})"), "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->items[1].material.name, "fixed");
  EXPECT_NE(s->items[1].material_error.find("stiffness must be at most 1000000000"), std::string::npos)
      << s->items[1].material_error;

  for (const char* bad : {R"({"name": "cloth", "stiffness": "hard"})", R"({"density": 1})", "3",
                          R"({"name": "cloth", "springiness": 1})"}) {
    s = parse_scene_text(scene_text(bad), "s.json", &error);
    ASSERT_TRUE(s) << error;
    EXPECT_FALSE(s->items[1].material_error.empty()) << bad;
    EXPECT_EQ(s->items[1].material.name, "fixed") << bad;
  }
}

TEST(PhysicsFiles, WorldParametersAreReadAndBadOnesKeepTheDefaults) {
  std::string error;
  auto s = parse_scene_text(scene_text("", R"({"gravity": 3, "dt": 0.002, "thickness": 0.02, "integrator": "explicit_euler"})"),
                            "s.json", &error);
  ASSERT_TRUE(s) << error;
  EXPECT_DOUBLE_EQ(*s->physics.gravity, 3);
  EXPECT_DOUBLE_EQ(*s->physics.dt, 0.002);
  EXPECT_DOUBLE_EQ(*s->physics.thickness, 0.02);
  EXPECT_EQ(s->physics.integrator, "explicit_euler");
  for (const char* bad : {R"({"dt": 0})", R"({"dt": -1})", R"({"gravity": -9.81})", R"({"integrator": "rk4"})",
                          R"({"thickness": 0})", R"({"tide": 1})", "[]", R"({"dt": 1e-300})", R"({"dt": 0.5})",
                          R"({"gravity": 1e300})", R"({"thickness": 1e9})"}) {
    s = parse_scene_text(scene_text("", bad), "s.json", &error);
    ASSERT_TRUE(s) << error << " for " << bad;
    EXPECT_FALSE(s->physics_error.empty()) << bad;
    EXPECT_EQ(s->physics_source.rfind("s.json:", 0), 0u) << s->physics_source;
    EXPECT_FALSE(s->physics.dt && *s->physics.dt <= 0) << bad;
  }
}

TEST(PhysicsFiles, MaterialsAndWorldRoundTrip) {
  std::string error;
  auto s = parse_scene_text(
      scene_text(R"({"name": "immersion", "density": 0.25, "friction": 0})", R"({"gravity": 1.5, "integrator": "explicit_euler"})"),
      "s.json", &error);
  ASSERT_TRUE(s) << error;
  auto back = parse_scene_text(scene_to_json(*s), "t.json", &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->items[1].material, s->items[1].material);
  EXPECT_TRUE(back->items[0].material.name.empty());
  EXPECT_EQ(back->physics.gravity, s->physics.gravity);
  EXPECT_EQ(back->physics.integrator, "explicit_euler");
}

TEST(PhysicsDefaults, ClothIsClothEverythingElseFixed) {
  using core::physics::Material;
  EXPECT_EQ(default_material("cloth"), Material::Cloth);
  for (const char* id : {"sphere", "ribbon", "chain", "knot", "sketch", ""}) EXPECT_EQ(default_material(id), Material::Fixed) << id;
  EXPECT_EQ(body_params(MaterialSpec{}, "cloth").material, Material::Cloth);
  EXPECT_EQ(body_params(MaterialSpec{"rigid"}, "cloth").material, Material::Rigid);
  MaterialSpec m{"cloth"};
  m.density = 3;
  EXPECT_DOUBLE_EQ(body_params(m, "sphere").density, 3);
  EXPECT_DOUBLE_EQ(body_params(m, "sphere").friction, core::physics::BodyParams{}.friction);
}

// A scene's stiffness scales the shear and bending springs with the structural ones, so a
// softer cloth is softer throughout (and its stable step longer).
TEST(PhysicsDefaults, StiffnessScalesShearAndBendingSprings) {
  const core::physics::BodyParams d;
  MaterialSpec m{"cloth"};
  EXPECT_DOUBLE_EQ(body_params(m, "cloth").shear_stiffness, d.shear_stiffness);
  m.stiffness = d.stiffness / 10;
  const core::physics::BodyParams p = body_params(m, "cloth");
  EXPECT_DOUBLE_EQ(p.stiffness, d.stiffness / 10);
  EXPECT_DOUBLE_EQ(p.shear_stiffness, d.shear_stiffness / 10);
  EXPECT_DOUBLE_EQ(p.bend_stiffness, d.bend_stiffness / 10);
}

TEST(PhysicsDefaults, GravityIsTheShadowsDownInObjectSpace) {
  std::string error;
  const auto r = core::parse_view("yw=0.5", &error);
  ASSERT_TRUE(r) << error;
  const core::physics::WorldParams p = world_params(PhysicsSpec{}, *r);
  // Turned back by the view, gravity points along the shadow's -y with its magnitude.
  const glm::dvec4 in_view = *r * p.gravity;
  EXPECT_NEAR(in_view.y, -9.81, 1e-12);
  EXPECT_NEAR(glm::length(glm::dvec3(in_view.x, in_view.z, in_view.w)), 0, 1e-12);
  EXPECT_GT(std::abs(p.gravity.w), 1.0);  // the view's tilt gives it a w part in object space
}

struct Runner : SceneHarness {
  void add(const std::string& object, const std::string& material,
           std::vector<std::pair<std::string, std::string>> params = {}) {
    SceneItemSpec spec{object, std::move(params)};
    spec.material.name = material;
    std::string error;
    ASSERT_TRUE(scene.add_item(host, spec, &error)) << error;
  }
};

TEST(PhysicsRunner, OffBuildsNothingAndChangesNothing) {
  Runner r;
  r.add("sphere", "");
  r.add("ribbon", "fixed");
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  EXPECT_FALSE(physics.simulating());
  EXPECT_EQ(physics.active(), 0u);
  const uint64_t published = r.scene.publish_count(), generation = r.scene.geometry_generation();
  for (int k = 1; k <= 20; ++k) physics.control_step(k / 60.0);
  EXPECT_EQ(r.scene.publish_count(), published);
  EXPECT_EQ(r.scene.geometry_generation(), generation);
  EXPECT_EQ(physics.steps(), 0u);
  EXPECT_EQ(physics.report_json(), "");
  const double target[4] = {0, 0, 0, 0};
  EXPECT_EQ(physics.grab(r.scene.items()[0].surface_meta[0].id, 0, target, 10), SB_ERR_INVALID_ARGUMENT);
}

TEST(PhysicsRunner, LockstepStepsFollowServoTime) {
  Runner r;
  r.add("sphere", "");
  r.add("cloth", "", {{"resolution_u", "4"}, {"resolution_v", "4"}});
  PhysicsRunner physics(r.scene);
  physics.set_spec(PhysicsSpec{std::nullopt, 0.002, std::nullopt, ""});
  ASSERT_TRUE(physics.simulating());
  EXPECT_EQ(physics.body_count(), 2u);  // the fixed sphere is an obstacle
  physics.control_step(17 / 1000.0);
  EXPECT_EQ(physics.steps(), 8u);  // floor(0.017 / 0.002)
  physics.control_step(34 / 1000.0);
  EXPECT_EQ(physics.steps(), 17u);
  EXPECT_NE(physics.report_json().find("\"material\":\"cloth\""), std::string::npos) << physics.report_json();
}

TEST(PhysicsRunner, TheHandServiceRefusesWhatItCannotHold) {
  Runner r;
  r.add("sphere", "");
  r.add("cloth", "", {{"resolution_u", "4"}, {"resolution_v", "4"}});
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  sb::IPhysics& service = physics;
  const uint64_t sphere = r.scene.items()[0].surface_meta[0].id, cloth = r.scene.items()[1].surface_meta[0].id;
  EXPECT_EQ(service.simulated(sphere), 0u);
  EXPECT_EQ(service.simulated(cloth), 1u);
  const double ok[4] = {0, 0, 0, 0}, bad[4] = {0, NAN, 0, 0};
  EXPECT_EQ(service.grab(sphere, 0, ok, 10), SB_ERR_INVALID_ARGUMENT);   // fixed
  EXPECT_EQ(service.grab(cloth, 25, ok, 10), SB_ERR_INVALID_ARGUMENT);   // 5 x 5 vertices
  EXPECT_EQ(service.grab(cloth, 0, bad, 10), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(service.grab(cloth, 0, ok, -1), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(service.move_grab(ok), SB_ERR_STATE);
  SbPhysicsHand h{};
  h.struct_size = 8;
  EXPECT_EQ(service.read_hand(&h), SB_ERR_SIZE);
  EXPECT_EQ(service.read_hand(nullptr), SB_ERR_INVALID_ARGUMENT);
  ASSERT_EQ(service.grab(cloth, 24, ok, 10), SB_OK);
  h.struct_size = sizeof h;
  ASSERT_EQ(service.read_hand(&h), SB_OK);
  EXPECT_EQ(h.grabbing, 1u);
  EXPECT_EQ(h.item_id, cloth);
  EXPECT_EQ(h.vertex, 24u);
  EXPECT_EQ(service.move_grab(bad), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(service.move_grab(ok), SB_OK);
  service.release();
  ASSERT_EQ(service.read_hand(&h), SB_OK);
  EXPECT_EQ(h.grabbing, 0u);
}

TEST(PhysicsRunner, TheSameInputsGiveTheSameBits) {
  auto run = [](std::vector<glm::dvec4>* out) {
    Runner r;
    r.add("cloth", "", {{"resolution_u", "6"}, {"resolution_v", "6"}});
    PhysicsRunner physics(r.scene);
    physics.rebuild();
    const uint64_t cloth = r.scene.items()[0].surface_meta[0].id;
    const double target[4] = {1, 1, 0.5, 0};
    physics.grab(cloth, 48, target, 50);
    for (int k = 1; k <= 10; ++k) {
      const double t[4] = {1, 1 + 0.01 * k, 0.5, 0};
      physics.move_grab(t);
      physics.control_step(k * 17 / 1000.0);
    }
    *out = r.scene.items()[0].surfaces[0]->positions;
    return physics.report_json();
  };
  std::vector<glm::dvec4> a, b;
  const std::string ra = run(&a), rb = run(&b);
  EXPECT_EQ(ra, rb);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::dvec4)));
}

TEST(PhysicsRunner, AnotherEditRebuildsTheWorldFromTheScene) {
  Runner r;
  r.add("cloth", "", {{"resolution_u", "3"}, {"resolution_v", "3"}});
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  physics.control_step(0.1);
  ASSERT_EQ(physics.steps(), 100u);
  // Someone else (a mode's edit) moves the cloth: the world starts again from it.
  auto moved = std::make_shared<core::Surface>(*r.scene.items()[0].surfaces[0]);
  for (glm::dvec4& p : moved->positions) p.z += 1;
  ASSERT_TRUE(r.scene.replace_part(r.scene.items()[0].surface_meta[0].id, moved, nullptr, true));
  physics.control_step(0.2);
  EXPECT_EQ(physics.steps(), 200u);  // the step count runs on servo time
  EXPECT_GT(r.scene.items()[0].surfaces[0]->positions[0].z, 0.5);  // built from the moved cloth
}

// Turning the 4D view turns gravity with it (the shadow's -y stays down) without starting
// the simulation again: a falling rigid sphere keeps its velocity, and from the next step
// its centre accelerates along the new view's -y.
TEST(PhysicsRunner, TurningTheViewTurnsGravityAndKeepsTheMotion) {
  Runner r;
  r.add("sphere", "rigid", {{"resolution_u", "6"}, {"resolution_v", "3"}, {"radius", "0.3"}});
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  ASSERT_TRUE(physics.simulating());
  const double dt = physics.dt();
  auto centre = [&] {
    glm::dvec4 c(0.0);
    const auto& x = r.scene.items()[0].surfaces[0]->positions;
    for (const glm::dvec4& p : x) c += p / double(x.size());
    return c;
  };
  physics.control_step(0.099);
  const glm::dvec4 c0 = centre();
  physics.control_step(0.100);
  const glm::dvec4 c1 = centre();
  std::string error;
  const auto turned = core::parse_view("yw=0.6,xy=0.4", &error);
  ASSERT_TRUE(turned) << error;
  r.scene.set_rotation(*turned);
  physics.control_step(0.101);
  const glm::dvec4 c2 = centre();
  physics.control_step(0.102);
  const glm::dvec4 c3 = centre();
  EXPECT_EQ(physics.steps(), 102u);
  // The acceleration after the turn, seen through the new view: the shadow's down.
  const glm::dvec4 a = r.scene.view().rotation * ((c3 - 2.0 * c2 + c1) / (dt * dt));
  EXPECT_NEAR(a.x, 0, 1e-5);
  EXPECT_NEAR(a.y, -9.81, 1e-5);
  EXPECT_NEAR(a.z, 0, 1e-5);
  EXPECT_NEAR(a.w, 0, 1e-5);
  // The motion carried on (a restart from the scene would start from rest).
  const glm::dvec4 v_before = (c1 - c0) / dt, v_after = (c2 - c1) / dt;
  EXPECT_GT(glm::length(v_before), 0.9);
  EXPECT_LT(glm::length(v_after - v_before), 0.02);
}

// A grabbed cloth falling for a few frames: each publish is the part's next
// version in one of a few recycled buffers (a new surface per frame would show as a new
// positions array each time), with the tangents a fresh estimate gives; a frame held
// meanwhile (as the haptic thread holds one) never changes.
TEST(PhysicsRunner, PublishesRecycleTheSurfaceBuffersAndHeldFramesStayWhole) {
  Runner r;
  r.add("cloth", "", {{"resolution_u", "6"}, {"resolution_v", "6"}});
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  const uint64_t cloth = r.scene.items()[0].surface_meta[0].id;
  const double target[4] = {-1, -1, 0, 0};
  ASSERT_EQ(physics.grab(cloth, 0, target, 50), SB_OK);
  std::set<const glm::dvec4*> arrays;
  struct Held {
    std::shared_ptr<const core::Surface> s;
    std::vector<glm::dvec4> positions;
  };
  std::deque<Held> held;
  const uint64_t frames = 24;
  for (uint64_t k = 1; k <= frames; ++k) {
    const double t[4] = {-1, -1 + 0.01 * double(k), 0.2, 0};
    ASSERT_EQ(physics.move_grab(t), SB_OK);
    const uint64_t published = r.scene.publish_count();
    physics.control_step(double(k) * 0.004);  // 4 steps a frame
    ASSERT_EQ(r.scene.publish_count(), published + 1) << "frame " << k;
    const core::ShadowFrame* f = r.frames.latest();
    const std::shared_ptr<const core::Surface> s = f->items()[0].surface;
    ASSERT_EQ(s, r.scene.items()[0].surfaces[0]);
    EXPECT_EQ(f->items()[0].surface_index, core::surface_index_for(s));
    arrays.insert(s->positions.data());
    ASSERT_EQ(s->tangent_u.size(), s->positions.size());
    ASSERT_EQ(s->tangent_v.size(), s->positions.size());
    core::Surface fresh = *s;
    fresh.tangent_u.clear(), fresh.tangent_v.clear();
    core::estimate_tangents(fresh);
    ASSERT_EQ(0, std::memcmp(fresh.tangent_u.data(), s->tangent_u.data(), s->tangent_u.size() * sizeof(glm::dvec4)));
    ASSERT_EQ(0, std::memcmp(fresh.tangent_v.data(), s->tangent_v.data(), s->tangent_v.size() * sizeof(glm::dvec4)));
    held.push_back({s, s->positions});
    if (held.size() > 2) held.pop_front();
    for (const Held& h : held)
      ASSERT_EQ(0, std::memcmp(h.s->positions.data(), h.positions.data(), h.positions.size() * sizeof(glm::dvec4)))
          << "a held frame changed at frame " << k;
  }
  const core::SurfaceVersions::Counts c = r.scene.surface_version_counts(cloth);
  EXPECT_EQ(c.versions, frames);
  EXPECT_GE(c.recycled + core::SurfaceVersions::kMaxBuffers, frames) << "released buffers were not reused";
  EXPECT_LE(arrays.size(), core::SurfaceVersions::kMaxBuffers) << "publishes made new surfaces";
}


// A latch the world's thread meets before chosen steps (PhysicsRunner::set_before_step):
// hold(n) makes the thread wait inside step n's start until let_go(n). Progress, not
// time: the test's waits end when the other side arrives. The bound on each wait only
// turns a frame side that would wait for the step (a deadlock) into a failure.
struct StepLatch {
  std::mutex m;
  std::condition_variable cv;
  std::set<uint64_t> holds;  // steps to hold
  std::vector<std::thread::id> arrived;  // the threads held, in order
  std::set<std::thread::id> freed;       // let go whatever their step
  uint64_t let_go_to = 0;
  static constexpr std::chrono::seconds kBound{60};
  void before_step(uint64_t step) {
    std::unique_lock<std::mutex> lock(m);
    if (!holds.count(step)) return;
    holds.erase(step);
    const std::thread::id self = std::this_thread::get_id();
    arrived.push_back(self);
    cv.notify_all();
    cv.wait_for(lock, kBound, [&] { return let_go_to >= step || freed.count(self) > 0; });
  }
  bool wait_arrived(size_t count) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, kBound, [&] { return arrived.size() >= count; });
  }
  void let_go(uint64_t step) {
    std::lock_guard<std::mutex> lock(m);
    let_go_to = step;
    cv.notify_all();
  }
  void free(size_t arrival) {
    std::lock_guard<std::mutex> lock(m);
    freed.insert(arrived.at(arrival));
    cv.notify_all();
  }
};

// The frame side never waits for a step in progress: while the world's thread is held
// inside step 3, twenty frames (the hand's target, control_step, read_hand) complete and
// the step count stays at 2; the first of them publishes the state of step 2 and the
// others nothing (nothing newer was finished). The target posted meanwhile is not the one
// step 3 took (it took its requests before) but the one step 4 uses.
TEST(PhysicsRunner, TheFrameSideNeverWaitsForAStepInProgress) {
  Runner r;
  r.add("cloth", "", {{"resolution_u", "6"}, {"resolution_v", "6"}});
  StepLatch latch;
  latch.holds = {3, 4, 5};
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  physics.set_before_step([&](uint64_t step) { latch.before_step(step); });
  const uint64_t cloth = r.scene.items()[0].surface_meta[0].id;
  const glm::dvec4 first(1, 1, 0.5, 0), last(1, 2, 0.5, 0);
  ASSERT_EQ(physics.grab(cloth, 48, &first[0], 50), SB_OK);
  physics.start(PhysicsRunner::Clock::RealTime);
  ASSERT_TRUE(physics.real_time());
  ASSERT_TRUE(latch.wait_arrived(1)) << "the world's thread never reached step 3";
  EXPECT_EQ(physics.steps(), 2u);
  const std::vector<glm::dvec4> before = r.scene.items()[0].surfaces[0]->positions;
  const uint64_t published = r.scene.publish_count();
  SbPhysicsHand h{};
  h.struct_size = sizeof h;
  for (int k = 1; k <= 20; ++k) {
    const glm::dvec4 t(1, 1 + 0.01 * k, 0.5, 0);
    ASSERT_EQ(physics.move_grab(&t[0]), SB_OK);
    physics.control_step(k / 60.0);
    ASSERT_EQ(physics.read_hand(&h), SB_OK);
    EXPECT_EQ(h.steps, 2u);
    EXPECT_EQ(r.scene.publish_count(), published + 1) << "frame " << k;
  }
  EXPECT_EQ(physics.steps(), 2u) << "the frames waited for step 3";
  EXPECT_NE(r.scene.items()[0].surfaces[0]->positions, before);  // step 2's state, published
  ASSERT_EQ(physics.move_grab(&last[0]), SB_OK);
  latch.let_go(3);
  ASSERT_TRUE(latch.wait_arrived(2));  // held at step 4: step 3 done, published
  ASSERT_EQ(physics.read_hand(&h), SB_OK);
  EXPECT_EQ(h.steps, 3u);
  EXPECT_EQ(glm::dvec4(h.target[0], h.target[1], h.target[2], h.target[3]), first);
  latch.let_go(4);
  ASSERT_TRUE(latch.wait_arrived(3));  // held at step 5: step 4 done, published
  ASSERT_EQ(physics.read_hand(&h), SB_OK);
  EXPECT_EQ(h.steps, 4u);
  EXPECT_EQ(h.grabbing, 1u);
  EXPECT_EQ(glm::dvec4(h.target[0], h.target[1], h.target[2], h.target[3]), last);
  physics.control_step(1.0);
  EXPECT_EQ(r.scene.publish_count(), published + 2);  // step 4's state
  latch.let_go(UINT64_MAX);
  physics.stop();
  EXPECT_FALSE(physics.real_time());
}

// Another edit while the world's thread is inside a step rebuilds the world at once: the
// old thread is left to finish that step unseen (the hand it would publish, still
// grabbing at step 3, never shows), and the new world starts from the edited scene.
TEST(PhysicsRunner, ARebuildDoesNotWaitForTheOldWorldsStep) {
  Runner r;
  r.add("cloth", "", {{"resolution_u", "4"}, {"resolution_v", "4"}});
  StepLatch latch;
  latch.holds = {3};
  PhysicsRunner physics(r.scene);
  physics.rebuild();
  physics.set_before_step([&](uint64_t step) { latch.before_step(step); });
  const uint64_t cloth = r.scene.items()[0].surface_meta[0].id;
  const double target[4] = {0, 0, 0, 0};
  ASSERT_EQ(physics.grab(cloth, 0, target, 50), SB_OK);
  physics.start(PhysicsRunner::Clock::RealTime);
  ASSERT_TRUE(latch.wait_arrived(1));
  {
    std::lock_guard<std::mutex> lock(latch.m);
    latch.holds = {3};  // the new world's first step is 3 too (the count runs on): held
  }
  auto moved = std::make_shared<core::Surface>(*r.scene.items()[0].surfaces[0]);
  for (glm::dvec4& p : moved->positions) p.z += 1;
  ASSERT_TRUE(r.scene.replace_part(cloth, moved, nullptr, true));
  physics.control_step(0.5);  // rebuilds: returns with the old thread still held
  EXPECT_EQ(physics.retired_threads(), 1u);
  EXPECT_TRUE(physics.real_time());
  SbPhysicsHand h{};
  h.struct_size = sizeof h;
  ASSERT_EQ(physics.read_hand(&h), SB_OK);
  EXPECT_EQ(h.grabbing, 0u);  // a rebuild lets go
  ASSERT_TRUE(latch.wait_arrived(2)) << "the new world's thread never reached its first step";
  latch.free(0);  // the old thread finishes its step 3 and stops; the new one stays held
  for (int k = 0; k < 6000 && physics.retired_threads() > 0; ++k) {
    physics.control_step(0.5);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(physics.retired_threads(), 0u) << "the old world's thread did not stop after its step";
  ASSERT_EQ(physics.read_hand(&h), SB_OK);
  EXPECT_EQ(h.grabbing, 0u);  // not the old world's hand after its step 3
  EXPECT_EQ(h.steps, 2u);
  latch.let_go(UINT64_MAX);
  physics.stop();
  physics.control_step(0.5);
  EXPECT_GT(r.scene.items()[0].surfaces[0]->positions[0].z, 0.5);  // built from the moved cloth
}

}  // namespace
}  // namespace sb::app
