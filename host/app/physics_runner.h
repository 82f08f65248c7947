// The host's 4D simulation of the scene (core/physics/world.h) and the hand in it: which
// items move (their materials), when the world steps (its own thread in real time, or in
// lockstep with the servo ticks of a scripted run), and how positions reach the scene
// (one positions-only change per frame: BVH refit, positions-only upload, the background
// analysis following). The servo tick reads only the hand state published after each
// step (read_hand: a seqlock over atomics, no lock, no allocation).
//
// Physics off (every item fixed) builds no world, starts no thread and changes nothing.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <shadowbench/physics.h>

#include <core/physics/world.h>

#include "scene_model.h"
#include "workshop_files.h"

namespace sb::app {

// The material an object's items get when the scene names none: cloth for `cloth`,
// fixed for every other object (their geometry is a mathematical object, not a thing to
// drop). Kept by the host, so no plugin ABI changes for it.
core::physics::Material default_material(const std::string& object_id);
// An item's material with the scene's overrides on the material's defaults.
core::physics::BodyParams body_params(const MaterialSpec& m, const std::string& object_id);
// The world's parameters: the scene's overrides, gravity along the shadow's -y of the
// view `rotation` (object -> view), turned into object space.
core::physics::WorldParams world_params(const PhysicsSpec& p, const glm::dmat4& rotation);

class PhysicsRunner final : public sb::IPhysics {
 public:
  enum class Clock { Lockstep, RealTime };
  // log receives one sentence per problem (a body the world refused).
  explicit PhysicsRunner(SceneModel& scene, std::function<void(const std::string&)> log = {});
  ~PhysicsRunner();
  PhysicsRunner(const PhysicsRunner&) = delete;
  PhysicsRunner& operator=(const PhysicsRunner&) = delete;
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }

  // [main] The world's parameters (the scene file's "physics"); rebuilds the world.
  void set_spec(const PhysicsSpec& spec);
  const PhysicsSpec& spec() const { return spec_; }
  // [main] Builds the world from the scene's items as they are now (their materials and
  // geometry; velocities start at zero) and the view's gravity; none simulated: no world.
  void rebuild();
  // [main] How the world steps from now on; RealTime starts its thread when active.
  void start(Clock clock);
  // [main] Stops the thread (the world stays as it is).
  void stop();
  // [main] Once per control step: in lockstep, steps the world to simulated time t_s
  // (floor(t_s / dt) steps in all, so the same ticks give the same steps); then hands the
  // latest positions to the scene. A change to the scene made by anyone else (an edit,
  // undo, a rebuild, an added or removed item) rebuilds the world from it first; a turn
  // of the view only turns gravity (the shadow's -y stays down), the motion carrying on.
  void control_step(double t_s);
  bool simulating() const { return world_ != nullptr; }

  // [main] What the UI shows: dt and the stable step T0 [s] (+inf when no body deforms).
  double dt() const;
  double stable_step() const { return stable_step_; }
  uint64_t steps() const { return steps_done_.load(std::memory_order_acquire); }
  size_t body_count() const { return bodies_.size(); }
  core::physics::World::Energy energy() const;
  // [main] For the report: steps, dt, T0, and per item its material, its centre (object
  // space) and the extent of its shadow's y (under the current view) [su]; "" when off.
  std::string report_json() const;

  // sb::IPhysics (sb.physics.v1)
  uint32_t active() noexcept override { return world_ ? 1u : 0u; }
  uint32_t simulated(uint64_t id) noexcept override;
  int32_t grab(uint64_t id, uint32_t vertex, const double* target4, double stiffness) noexcept override;
  int32_t move_grab(const double* target4) noexcept override;
  void release() noexcept override;
  int32_t read_hand(SbPhysicsHand* out) noexcept override;

 private:
  struct Body {
    uint64_t part = 0;     // the scene part's id
    bool surface = false;
    size_t index = 0;      // in the world
    bool moves = false;    // not fixed
    uint64_t version = 0;  // the part's version we last saw or published
  };
  void thread_main();
  void halt_thread();
  void step_locked();          // one step and the hand's publication; m_ held
  void publish_hand_locked();  // m_ held (or no thread)
  bool scene_changed() const;  // by someone other than us
  void publish_positions();

  SceneModel& scene_;
  std::function<void(const std::string&)> log_;
  PhysicsSpec spec_;
  Clock clock_ = Clock::Lockstep;
  bool started_ = false;  // start() was called (and stop() not since)
  // The world and what the physics thread touches: m_ guards them while the thread runs
  // (main holds it only to copy positions or change the grab; never the haptic thread).
  mutable std::mutex m_;
  // [main] m_, taken between two steps of the physics thread (which waits for main there).
  std::unique_lock<std::mutex> main_lock() const;
  mutable std::atomic<int> main_waiting_{0};
  std::unique_ptr<core::physics::World> world_;
  std::vector<Body> bodies_;
  size_t scene_items_ = 0;  // the item count the world was built from
  glm::dmat4 gravity_view_{1.0};  // the view rotation the world's gravity was turned by
  double stable_step_ = 0;
  uint64_t steps_target_ = 0;  // lockstep
  std::atomic<uint64_t> steps_done_{0};
  std::optional<size_t> grab_body_;
  uint64_t grab_item_ = 0;
  uint32_t grab_vertex_ = 0;
  glm::dvec4 grab_target_{0.0};
  // The real-time thread.
  std::thread thread_;
  std::atomic<bool> stop_{false};
  // The hand as last published: a seqlock (odd while the writer writes).
  std::atomic<uint32_t> hand_seq_{0};
  std::atomic<uint32_t> hand_grabbing_{0}, hand_vertex_{0}, hand_contacts_{0};
  std::atomic<uint64_t> hand_item_{0}, hand_steps_{0};
  std::atomic<double> hand_point_[4] = {}, hand_target_[4] = {}, hand_force_[4] = {};
  std::atomic<double> hand_t_{0};
  // publish_positions' buffers, kept between publishes (per body: its positions).
  std::vector<SceneModel::PartPositions> publish_parts_;
  std::vector<std::vector<glm::dvec4>> publish_x_;
};

}  // namespace sb::app
