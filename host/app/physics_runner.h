// The host's 4D simulation of the scene (core/physics/world.h) and the hand in it: which
// items move (their materials), when the world steps (its own thread in real time, or in
// lockstep with the servo ticks of a scripted run), and how positions reach the scene
// (one positions-only change per frame: BVH refit, positions-only upload, the background
// analysis following). The servo tick reads only the hand state published after each
// step (read_hand: a seqlock over atomics, no lock, no allocation).
//
// Nothing on the frame side waits for a step, however long one takes: while the world
// steps on its own thread only that thread touches it; it takes the hand's requests (grab,
// target, release, gravity) from a mailbox at the start of each step and publishes each
// finished state into a triple buffer, from which control_step publishes the latest to
// the scene. A rebuild retires a thread still in its step (it stops after that step,
// unseen) instead of waiting for it.
//
// Physics off (every item fixed) builds no world, starts no thread and changes nothing.
#pragma once

#include <atomic>
#include <chrono>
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
  // A thread in the middle of a step of the old world is left to finish it, unseen.
  void rebuild();
  // [main] How the world steps from now on; RealTime starts its thread when active.
  // Waits for a step in progress (a run's start and end, never a frame).
  void start(Clock clock);
  // [main] Stops the thread (the world stays as it is); waits for a step in progress.
  void stop();
  // [main] Once per control step: in lockstep, steps the world to simulated time t_s
  // (floor(t_s / dt) steps in all, so the same ticks give the same steps); then hands the
  // latest positions to the scene (in real time: the latest state the thread published,
  // nothing when it published none since). A change to the scene made by anyone else (an
  // edit, undo, a rebuild, an added or removed item) rebuilds the world from it first; a
  // turn of the view only turns gravity (the shadow's -y stays down), the motion carrying on.
  void control_step(double t_s);
  bool simulating() const { return sim_ != nullptr; }
  // [main] The world steps on its own thread now.
  bool real_time() const;

  // [main] What the UI shows: dt and the stable step T0 [s] (+inf when no body deforms).
  double dt() const;
  double stable_step() const { return stable_step_; }
  uint64_t steps() const;
  size_t body_count() const;
  // [main] While the world steps on its own thread: simulated seconds per wall second over
  // the last second or so. Below 1 the steps take longer than dt and the simulation
  // runs slow (it never catches up in a burst). 0 in lockstep or stopped.
  double speed() const { return real_time() ? speed_ : 0.0; }
  // [main] For the report: steps, dt, T0, and per item its material, its centre (object
  // space) and the extent of its shadow's y (under the current view) [su]; after a run in
  // real time also its speed (simulated s per wall s over the run); "" when off.
  std::string report_json() const;
  // [main] Threads of replaced worlds still finishing the step they were in.
  size_t retired_threads() const { return retired_.size(); }
  // [main, tests] Called on the world's thread before each of its steps with the step's
  // number (the first is 1), after that step took its requests: a test holds a step there.
  // Applies to threads started from now on.
  void set_before_step(std::function<void(uint64_t)> hook) { before_step_ = std::move(hook); }

  // sb::IPhysics (sb.physics.v1)
  uint32_t active() noexcept override { return sim_ ? 1u : 0u; }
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
    uint32_t vertices = 0;
    uint64_t version = 0;  // the part's version we last saw or published
  };
  // The hand's requests, as main last posted them; the stepping side applies what
  // changed at the start of a step.
  struct Mail {
    uint64_t grab_serial = 0;  // one more per grab and release
    bool grabbing = false;
    size_t body = 0;  // in bodies
    uint64_t item = 0;
    uint32_t vertex = 0;
    double stiffness = 0;
    glm::dvec4 target{0.0};
    uint64_t gravity_serial = 0;
    glm::dvec4 gravity{0.0};
  };
  // One finished step's state, for the frame side.
  struct Snapshot {
    std::vector<std::vector<glm::dvec4>> x;  // per body (empty for fixed ones)
    uint64_t steps = 0;
    core::physics::World::Stats stats;
  };
  // A world and what steps it. While its thread runs only that thread touches `world`
  // and `applied`; main reads `slots[front]` and writes `mail` (under mail_m, held for
  // a copy only).
  struct Sim {
    std::unique_ptr<core::physics::World> world;
    std::vector<Body> bodies;  // as the runner's at the build (fixed from then on)
    uint64_t generation = 0;  // the hand's publisher while it is current
    std::atomic<uint64_t> steps{0};
    std::mutex mail_m;
    Mail mail;
    Mail applied;  // [stepping side] what the world has
    // Triple buffer: the thread fills slots[back] and swaps it with `latest` (kFresh
    // set); main swaps `latest` with slots[front] when it is fresh. Neither waits.
    Snapshot slots[3];
    uint32_t back = 0, front = 2;
    std::atomic<uint32_t> latest{1};
    std::thread thread;
    std::atomic<bool> stop{false}, done{false};
    std::function<void(uint64_t)> before_step;
  };
  static constexpr uint32_t kFresh = 4;
  void thread_main(Sim* s);
  void start_thread();
  void halt_threads();  // the current and the retired ones, joined
  void reap_retired();  // joins those that finished their step
  void step_sim(Sim& s, bool publish_snapshot);  // the stepping side's one step
  void apply_mail(Sim& s);                        // the stepping side: the requests that changed
  void post(const Mail& m);                       // [main] to the stepping side
  void publish_hand(const Sim* s);                // the stepping side (s null: nothing simulated)
  bool scene_changed() const;  // by someone other than us
  void publish_positions();
  void measure_speed();

  SceneModel& scene_;
  std::function<void(const std::string&)> log_;
  PhysicsSpec spec_;
  Clock clock_ = Clock::Lockstep;
  bool started_ = false;  // start() was called (and stop() not since)
  std::unique_ptr<Sim> sim_;
  std::vector<std::unique_ptr<Sim>> retired_;  // threads finishing a step of an old world
  std::vector<Body> bodies_;
  Mail mail_;  // [main] what was last posted to sim_
  size_t scene_items_ = 0;  // the item count the world was built from
  glm::dmat4 gravity_view_{1.0};  // the view rotation the world's gravity was turned by
  double stable_step_ = 0, dt_ = 1e-3;
  uint64_t steps_kept_ = 0;  // the step count with no world (it runs on across rebuilds)
  uint64_t generations_ = 0;
  std::function<void(uint64_t)> before_step_;
  // speed(): main's samples of the step count on the wall clock.
  double speed_ = 0;
  std::chrono::steady_clock::time_point speed_t0_{};
  uint64_t speed_steps0_ = 0;
  // The report's speed over the run in real time: wall seconds and steps of finished threads.
  double run_wall_s_ = 0;
  uint64_t run_steps_ = 0;
  std::chrono::steady_clock::time_point thread_t0_{};
  uint64_t thread_steps0_ = 0;
  // The hand as last published: a seqlock (odd while the writer writes). Writers take
  // hand_write_m_ for the stores only, and only the current world's publishes.
  std::mutex hand_write_m_;
  uint64_t hand_generation_ = 0;  // hand_write_m_
  std::atomic<uint32_t> hand_seq_{0};
  std::atomic<uint32_t> hand_grabbing_{0}, hand_vertex_{0}, hand_contacts_{0};
  std::atomic<uint64_t> hand_item_{0}, hand_steps_{0};
  std::atomic<double> hand_point_[4] = {}, hand_target_[4] = {}, hand_force_[4] = {};
  std::atomic<double> hand_t_{0};
  // publish_positions' list, kept between publishes.
  std::vector<SceneModel::PartPositions> publish_parts_;
};

}  // namespace sb::app
