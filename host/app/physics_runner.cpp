#include "physics_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "json_text.h"

namespace sb::app {

namespace physics = core::physics;

static_assert(sizeof(SbPhysicsHand) == SB_PHYSICS_HAND_SIZE_1_1, "SbPhysicsHand's 1.1 layout");

physics::Material default_material(const std::string& object_id) {
  return object_id == "cloth" ? physics::Material::Cloth : physics::Material::Fixed;
}

physics::BodyParams body_params(const MaterialSpec& m, const std::string& object_id) {
  physics::BodyParams p;
  const auto named = physics::material_from_name(m.name);
  p.material = named ? *named : default_material(object_id);
  if (m.density) p.density = *m.density;
  if (m.stiffness) {
    // The shear and bending springs scale with it (the defaults' ratios): a softer cloth
    // is softer throughout, so its stable step grows with it (a stiffness alone would
    // leave the default shear springs bounding the step).
    const physics::BodyParams d;
    p.shear_stiffness = d.shear_stiffness * (*m.stiffness / d.stiffness);
    p.bend_stiffness = d.bend_stiffness * (*m.stiffness / d.stiffness);
    p.stiffness = *m.stiffness;
  }
  if (m.damping) p.damping = *m.damping;
  if (m.friction) p.friction = *m.friction;
  return p;
}

physics::WorldParams world_params(const PhysicsSpec& s, const glm::dmat4& rotation) {
  physics::WorldParams p;
  const double g = s.gravity.value_or(9.81);
  // The view maps object space to view space by `rotation` (orthonormal): the shadow's
  // -y in object space is its transpose applied to -e_y.
  p.gravity = glm::transpose(rotation) * glm::dvec4(0, -g, 0, 0);
  if (s.dt) p.dt = *s.dt;
  if (s.thickness) p.thickness = *s.thickness;
  if (const auto i = physics::integrator_from_name(s.integrator)) p.integrator = *i;
  return p;
}

PhysicsRunner::PhysicsRunner(SceneModel& scene, std::function<void(const std::string&)> log)
    : scene_(scene), log_(std::move(log)) {}

PhysicsRunner::~PhysicsRunner() { stop(); }

void PhysicsRunner::set_spec(const PhysicsSpec& spec) {
  spec_ = spec;
  rebuild();
}

void PhysicsRunner::rebuild() {
  auto world = std::make_unique<physics::World>(world_params(spec_, scene_.view().rotation));
  std::vector<Body> bodies;
  bool any_moves = false;
  for (const SceneItem& it : scene_.items()) {
    const physics::BodyParams p = body_params(it.material, it.object_id());
    any_moves = any_moves || p.material != physics::Material::Fixed;
  }
  if (any_moves) {
    for (const SceneItem& it : scene_.items()) {
      if (!it.visible) continue;  // a hidden item is out of the world as out of the picture
      const physics::BodyParams p = body_params(it.material, it.object_id());
      const bool moves = p.material != physics::Material::Fixed;
      try {
        for (size_t k = 0; k < it.surfaces.size(); ++k) {
          const core::Surface& s = *it.surfaces[k];
          bodies.push_back({it.surface_meta[k].id, true, world->add_surface(s, p), moves, uint32_t(s.positions.size()),
                            it.surface_meta[k].version});
        }
        for (size_t k = 0; k < it.curves.size(); ++k) {
          const core::Curve& c = *it.curves[k];
          bodies.push_back({it.curve_meta[k].id, false, world->add_curve(c, p), moves, uint32_t(c.positions.size()),
                            it.curve_meta[k].version});
        }
      } catch (const std::exception& e) {
        if (log_) log_("physics: item '" + it.object_id() + "' left out of the simulation: " + e.what());
      }
    }
  }
  // The old world's thread may be in a step of any length: it is told to stop after it
  // and left to finish unseen (its publishes go nowhere), so the frame side never waits.
  if (sim_) {
    steps_kept_ = sim_->steps.load(std::memory_order_acquire);
    if (sim_->thread.joinable()) {
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - thread_t0_).count();
      run_wall_s_ += wall, run_steps_ += steps_kept_ - thread_steps0_;
      sim_->stop.store(true, std::memory_order_release);
      retired_.push_back(std::move(sim_));
    }
    sim_.reset();
  }
  reap_retired();
  scene_items_ = scene_.items().size();
  gravity_view_ = scene_.view().rotation;
  mail_ = Mail{};
  // The step count runs on: in lockstep it is the servo's clock (t_s / dt), kept across
  // rebuilds so a rebuilt world does not replay the time already simulated.
  if (!any_moves || bodies.empty()) {
    bodies_.clear();
    stable_step_ = 0;
  } else {
    auto sim = std::make_unique<Sim>();
    sim->world = std::move(world);
    sim->bodies = bodies;
    sim->generation = ++generations_;
    sim->steps.store(steps_kept_, std::memory_order_relaxed);
    for (Snapshot& snap : sim->slots) snap.x.resize(bodies.size());
    mail_.gravity = sim->world->params().gravity;
    sim->mail = sim->applied = mail_;
    dt_ = sim->world->params().dt;
    stable_step_ = sim->world->stable_step();
    bodies_ = std::move(bodies);
    sim_ = std::move(sim);
  }
  {
    std::lock_guard<std::mutex> lock(hand_write_m_);
    hand_generation_ = sim_ ? sim_->generation : 0;
  }
  publish_hand(sim_.get());
  if (started_ && sim_ && clock_ == Clock::RealTime) start_thread();
}

void PhysicsRunner::start(Clock clock) {
  halt_threads();
  clock_ = clock;
  started_ = true;
  if (clock_ == Clock::RealTime && sim_) start_thread();
}

void PhysicsRunner::stop() {
  started_ = false;
  halt_threads();
}

void PhysicsRunner::start_thread() {
  sim_->stop.store(false);
  sim_->done.store(false);
  sim_->before_step = before_step_;
  // A state published before a stop is older than the world main read since: not fresh.
  sim_->latest.store(sim_->latest.load() & 3u);
  thread_t0_ = speed_t0_ = std::chrono::steady_clock::now();
  thread_steps0_ = speed_steps0_ = sim_->steps.load(std::memory_order_acquire);
  speed_ = 1.0;
  Sim* s = sim_.get();
  sim_->thread = std::thread([this, s] { thread_main(s); });
}

void PhysicsRunner::halt_threads() {
  if (sim_ && sim_->thread.joinable()) {
    sim_->stop.store(true, std::memory_order_release);
    sim_->thread.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - thread_t0_).count();
    run_wall_s_ += wall, run_steps_ += sim_->steps.load(std::memory_order_acquire) - thread_steps0_;
    // The thread's last state is the world's now: the steps it made after main's last
    // look at it show at the next publish, as in lockstep.
  }
  for (auto& r : retired_) r->thread.join();
  retired_.clear();
}

void PhysicsRunner::reap_retired() {
  for (size_t k = 0; k < retired_.size();) {
    if (retired_[k]->done.load(std::memory_order_acquire)) {
      retired_[k]->thread.join();
      retired_.erase(retired_.begin() + std::ptrdiff_t(k));
    } else {
      ++k;
    }
  }
}

bool PhysicsRunner::real_time() const { return sim_ && sim_->thread.joinable(); }

double PhysicsRunner::dt() const { return world_params(spec_, glm::dmat4(1.0)).dt; }

uint64_t PhysicsRunner::steps() const {
  return sim_ ? sim_->steps.load(std::memory_order_acquire) : steps_kept_;
}

size_t PhysicsRunner::body_count() const { return bodies_.size(); }

std::string PhysicsRunner::report_json() const {
  if (!sim_) return "";
  using nlohmann::json;
  json items = json::array();
  const glm::dmat4& r = scene_.view().rotation;
  for (const SceneItem& it : scene_.items()) {
    glm::dvec4 sum(0.0);
    size_t n = 0;
    double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
    auto add = [&](const std::vector<glm::dvec4>& x) {
      for (const glm::dvec4& p : x) {
        sum += p, ++n;
        const double y = (r * p).y;
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    };
    for (const auto& s : it.surfaces) add(s->positions);
    for (const auto& c : it.curves) add(c->positions);
    const glm::dvec4 c = n ? sum / double(n) : sum;
    items.push_back({{"object", it.object_id()},
                     {"material", physics::material_name(body_params(it.material, it.object_id()).material)},
                     {"centre", {c.x, c.y, c.z, c.w}},
                     {"shadow_y", {n ? y0 : 0.0, n ? y1 : 0.0}}});
  }
  // While the thread runs the world is its own: the stats of the state main last took.
  const physics::World::Stats st = real_time() ? sim_->slots[sim_->front].stats : sim_->world->stats();
  json j{{"steps", steps()},
         {"dt_s", dt_},
         {"stable_step_s", std::isfinite(stable_step_) ? json(stable_step_) : json(nullptr)},
         {"bodies", bodies_.size()},
         {"contacts", st.contacts},
         {"clamped", st.clamped},
         {"items", items}};
  // Only a run in real time has it (a scripted run's report depends on its inputs only).
  if (run_wall_s_ > 0) j["real_time_speed"] = double(run_steps_) * dt_ / run_wall_s_;
  return json_text(j);
}

void PhysicsRunner::thread_main(Sim* s) {
  using C = std::chrono::steady_clock;
  const double dt = s->world->params().dt;
  auto t0 = C::now();
  uint64_t n = 0;
  while (!s->stop.load(std::memory_order_acquire)) {
    step_sim(*s, true);
    ++n;
    const auto due = t0 + std::chrono::duration_cast<C::duration>(std::chrono::duration<double>(double(n) * dt));
    const auto now = C::now();
    if (now > due + std::chrono::milliseconds(100)) {
      t0 = now, n = 0;  // too slow for real time: simulated time falls behind, no catch-up burst
    } else {
      std::this_thread::sleep_until(due);
    }
  }
  s->done.store(true, std::memory_order_release);
}

void PhysicsRunner::post(const Mail& m) {
  if (!sim_) return;
  {
    std::lock_guard<std::mutex> lock(sim_->mail_m);
    sim_->mail = m;
  }
  // No thread: main is the stepping side, and the request holds at once (as it did in
  // every lockstep run: the same calls give the same world).
  if (!sim_->thread.joinable()) {
    apply_mail(*sim_);
    publish_hand(sim_.get());
  }
}

void PhysicsRunner::apply_mail(Sim& s) {
  Mail m;
  {
    std::lock_guard<std::mutex> lock(s.mail_m);
    m = s.mail;
  }
  physics::World& w = *s.world;
  if (m.grab_serial != s.applied.grab_serial) {
    if (m.grabbing) {
      try {
        w.grab(s.bodies[m.body].index, m.vertex, m.target, m.stiffness);  // checked by grab()
      } catch (const std::exception&) {
        m.grabbing = false;
        w.release();
      }
    } else {
      w.release();
    }
  } else if (m.grabbing && m.target != s.applied.target) {
    w.move_grab(m.target);
  }
  if (m.gravity_serial != s.applied.gravity_serial) w.set_gravity(m.gravity);  // finite: world_params
  s.applied = m;
}

void PhysicsRunner::step_sim(Sim& s, bool publish_snapshot) {
  apply_mail(s);
  const uint64_t step = s.steps.load(std::memory_order_relaxed) + 1;
  if (s.before_step) s.before_step(step);
  s.world->step();
  s.steps.store(step, std::memory_order_release);
  if (publish_snapshot) {
    Snapshot& snap = s.slots[s.back];
    for (size_t k = 0; k < s.bodies.size(); ++k)
      if (s.bodies[k].moves) {
        const std::vector<glm::dvec4>& x = s.world->positions(s.bodies[k].index);
        snap.x[k].assign(x.begin(), x.end());  // the slot's storage is kept: no allocation after the first
      }
    snap.steps = step;
    snap.stats = s.world->stats();
    s.back = s.latest.exchange(s.back | kFresh, std::memory_order_acq_rel) & 3u;
  }
  publish_hand(&s);
}

void PhysicsRunner::publish_hand(const Sim* sim) {
  glm::dvec4 point(0.0), force(0.0), target(0.0);
  uint32_t contacts = 0, vertex = 0;
  uint64_t item = 0, steps = sim ? 0 : steps_kept_;  // steps_kept_ is main's: read only by main (sim null)
  double t = 0;
  const bool grabbing = sim && sim->applied.grabbing;
  if (sim) {
    const physics::World& w = *sim->world;
    if (grabbing) {
      const auto& x = w.positions(sim->bodies[sim->applied.body].index);
      vertex = sim->applied.vertex;
      if (vertex < x.size()) point = x[vertex];
      force = w.grab_force();
      item = sim->applied.item;
      target = sim->applied.target;
    }
    contacts = w.stats().contacts;
    steps = sim->steps.load(std::memory_order_relaxed);
    t = double(steps) * w.params().dt;
  }
  std::lock_guard<std::mutex> lock(hand_write_m_);
  if ((sim ? sim->generation : 0) != hand_generation_) return;  // a retired world's
  const uint32_t s = hand_seq_.load(std::memory_order_relaxed);
  hand_seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  hand_grabbing_.store(grabbing ? 1u : 0u, std::memory_order_relaxed);
  hand_item_.store(item, std::memory_order_relaxed);
  hand_vertex_.store(vertex, std::memory_order_relaxed);
  hand_contacts_.store(contacts, std::memory_order_relaxed);
  for (int i = 0; i < 4; ++i) {
    hand_point_[i].store(point[i], std::memory_order_relaxed);
    hand_target_[i].store(target[i], std::memory_order_relaxed);
    hand_force_[i].store(force[i], std::memory_order_relaxed);
  }
  hand_t_.store(t, std::memory_order_relaxed);
  hand_steps_.store(steps, std::memory_order_relaxed);
  hand_seq_.store(s + 2, std::memory_order_release);
}

bool PhysicsRunner::scene_changed() const {
  if (scene_.items().size() != scene_items_) return true;
  for (const Body& b : bodies_) {
    const PartMeta* m = scene_.part_meta(b.part);
    if (!m || m->version != b.version) return true;
  }
  return false;
}

void PhysicsRunner::control_step(double t_s) {
  reap_retired();
  if (!sim_) {
    // Off costs a size comparison: only a new item may bring a moving material.
    if (scene_.items().size() != scene_items_) rebuild();
    if (!sim_) return;
  }
  if (scene_.edit_open()) return;  // a mode's transaction holds the scene: its commit comes first
  if (scene_changed()) rebuild();
  if (!sim_) return;
  if (scene_.view().rotation != gravity_view_) {
    // The view turned: gravity follows the shadow's -y from the next step on, without a
    // restart (a restart would drop every velocity and the hand's grab).
    gravity_view_ = scene_.view().rotation;
    mail_.gravity = world_params(spec_, gravity_view_).gravity;
    ++mail_.gravity_serial;
    post(mail_);
  }
  if (real_time()) {
    measure_speed();
  } else if (clock_ == Clock::Lockstep) {
    const uint64_t target = uint64_t(std::floor(t_s / dt_ + 1e-9));
    while (sim_->steps.load(std::memory_order_relaxed) < target) step_sim(*sim_, false);
  }
  publish_positions();
}

void PhysicsRunner::measure_speed() {
  const auto now = std::chrono::steady_clock::now();
  const double wall = std::chrono::duration<double>(now - speed_t0_).count();
  if (wall < 1.0) return;
  const uint64_t n = sim_->steps.load(std::memory_order_acquire);
  speed_ = double(n - speed_steps0_) * dt_ / wall;
  speed_t0_ = now, speed_steps0_ = n;
}

void PhysicsRunner::publish_positions() {
  // In real time: the state the thread published last, if main has not taken it yet
  // (then nothing is new). Otherwise main steps the world and reads it.
  const Snapshot* snap = nullptr;
  if (real_time()) {
    if (!(sim_->latest.load(std::memory_order_acquire) & kFresh)) return;
    sim_->front = sim_->latest.exchange(sim_->front, std::memory_order_acq_rel) & 3u;
    snap = &sim_->slots[sim_->front];
  }
  // Surfaces travel as bare positions, read during move_parts into the scene's recycled
  // buffers: in steady state a publish allocates no geometry. Curves (a few hundred
  // points) are copied whole.
  publish_parts_.clear();
  for (size_t k = 0; k < bodies_.size(); ++k) {
    const Body& b = bodies_[k];
    if (!b.moves) continue;
    PartRef r;
    if (!scene_.find_part(b.part, &r)) continue;
    const SceneItem& it = scene_.items()[r.item];
    const std::vector<glm::dvec4>& x = snap ? snap->x[k] : sim_->world->positions(b.index);
    SceneModel::PartPositions p{b.part, nullptr, nullptr};
    if (b.surface) {
      p.positions = x.data();
      p.count = x.size();
    } else {
      const core::Curve& old = *it.curves[r.part];
      if (old.positions == x) continue;
      auto c = std::make_shared<core::Curve>(old);
      c->positions = x;
      c->arc_length.clear();
      double a = 0;
      for (size_t i = 0; i < x.size(); ++i) {
        if (i > 0) a += glm::length(x[i] - x[i - 1]);
        c->arc_length.push_back(a);
      }
      p.curve = std::move(c);
    }
    publish_parts_.push_back(std::move(p));
  }
  // A surface whose positions did not change is left as it is (no new version).
  if (!publish_parts_.empty()) scene_.move_parts(publish_parts_);
  publish_parts_.clear();  // the curves' copies go now, not at the next publish
  for (Body& b : bodies_)
    if (const PartMeta* m = scene_.part_meta(b.part)) b.version = m->version;
}

// [SECTION] sb.physics.v1

namespace {
// A target the world takes: 4 finite coordinates within its range (false for null).
bool in_range4(const double* v) {
  const double m = physics::Limits::max_coordinate;
  return v && std::abs(v[0]) <= m && std::abs(v[1]) <= m && std::abs(v[2]) <= m && std::abs(v[3]) <= m;
}
}  // namespace

uint32_t PhysicsRunner::simulated(uint64_t id) noexcept {
  for (const Body& b : bodies_)
    if (b.part == id) return b.moves ? 1u : 0u;
  return 0;
}

// The hand's calls only post a request (the world takes it at its next step): they never
// wait for a step in progress.
int32_t PhysicsRunner::grab(uint64_t id, uint32_t vertex, const double* target4, double stiffness) noexcept {
  if (!sim_ || !in_range4(target4) || !(stiffness > 0 && stiffness <= physics::Limits::max_stiffness))
    return SB_ERR_INVALID_ARGUMENT;
  for (size_t k = 0; k < bodies_.size(); ++k) {
    const Body& b = bodies_[k];
    if (b.part != id) continue;
    if (!b.moves || vertex >= b.vertices) return SB_ERR_INVALID_ARGUMENT;
    ++mail_.grab_serial;
    mail_.grabbing = true;
    mail_.body = k, mail_.item = id, mail_.vertex = vertex, mail_.stiffness = stiffness;
    mail_.target = glm::dvec4(target4[0], target4[1], target4[2], target4[3]);
    post(mail_);
    return SB_OK;
  }
  return SB_ERR_INVALID_ARGUMENT;
}

int32_t PhysicsRunner::move_grab(const double* target4) noexcept {
  if (!in_range4(target4)) return SB_ERR_INVALID_ARGUMENT;
  if (!sim_ || !mail_.grabbing) return SB_ERR_STATE;
  mail_.target = glm::dvec4(target4[0], target4[1], target4[2], target4[3]);
  post(mail_);
  return SB_OK;
}

void PhysicsRunner::release() noexcept {
  if (!sim_) return;
  if (mail_.grabbing) ++mail_.grab_serial;
  mail_.grabbing = false;
  post(mail_);
}

int32_t PhysicsRunner::read_hand(SbPhysicsHand* out) noexcept {
  if (!out) return SB_ERR_INVALID_ARGUMENT;
  if (out->struct_size < SB_PHYSICS_HAND_SIZE_1_1) return SB_ERR_SIZE;
  SbPhysicsHand h{};
  h.struct_size = SB_PHYSICS_HAND_SIZE_1_1;
  // A few tries at most: the writer holds the sequence odd for a few stores only. The
  // tick never waits; a run of torn reads (not seen in practice) says SB_ERR_STATE.
  for (int attempt = 0; attempt < 8; ++attempt) {
    const uint32_t s1 = hand_seq_.load(std::memory_order_acquire);
    if (s1 & 1u) continue;
    h.grabbing = hand_grabbing_.load(std::memory_order_relaxed);
    h.item_id = hand_item_.load(std::memory_order_relaxed);
    h.vertex = hand_vertex_.load(std::memory_order_relaxed);
    h.contacts = hand_contacts_.load(std::memory_order_relaxed);
    for (int i = 0; i < 4; ++i) {
      h.point[i] = hand_point_[i].load(std::memory_order_relaxed);
      h.target[i] = hand_target_[i].load(std::memory_order_relaxed);
      h.force_n[i] = hand_force_[i].load(std::memory_order_relaxed);
    }
    h.t_s = hand_t_.load(std::memory_order_relaxed);
    h.steps = hand_steps_.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (hand_seq_.load(std::memory_order_relaxed) != s1) continue;
    const uint32_t size = out->struct_size < sizeof h ? out->struct_size : uint32_t(sizeof h);
    std::memcpy(out, &h, size);
    out->struct_size = size;
    return SB_OK;
  }
  return SB_ERR_STATE;
}

}  // namespace sb::app
