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
  halt_thread();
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
        for (size_t k = 0; k < it.surfaces.size(); ++k)
          bodies.push_back({it.surface_meta[k].id, true, world->add_surface(*it.surfaces[k], p), moves,
                            it.surface_meta[k].version});
        for (size_t k = 0; k < it.curves.size(); ++k)
          bodies.push_back({it.curve_meta[k].id, false, world->add_curve(*it.curves[k], p), moves,
                            it.curve_meta[k].version});
      } catch (const std::exception& e) {
        if (log_) log_("physics: item '" + it.object_id() + "' left out of the simulation: " + e.what());
      }
    }
  }
  std::lock_guard<std::mutex> lock(m_);
  grab_body_.reset();
  scene_items_ = scene_.items().size();
  gravity_view_ = scene_.view().rotation;
  // The step count runs on: in lockstep it is the servo's clock (t_s / dt), kept across
  // rebuilds so a rebuilt world does not replay the time already simulated.
  if (!any_moves || bodies.empty()) {
    world_.reset();
    bodies_.clear();
    stable_step_ = 0;
  } else {
    world_ = std::move(world);
    bodies_ = std::move(bodies);
    stable_step_ = world_->stable_step();
  }
  publish_hand_locked();
  if (started_ && world_ && clock_ == Clock::RealTime) {
    stop_.store(false);
    thread_ = std::thread([this] { thread_main(); });
  }
}

void PhysicsRunner::start(Clock clock) {
  halt_thread();
  clock_ = clock;
  started_ = true;
  if (clock_ == Clock::RealTime && world_) {
    stop_.store(false);
    thread_ = std::thread([this] { thread_main(); });
  }
}

void PhysicsRunner::stop() {
  started_ = false;
  halt_thread();
}

void PhysicsRunner::halt_thread() {
  if (!thread_.joinable()) return;
  stop_.store(true);
  thread_.join();
}

double PhysicsRunner::dt() const { return world_params(spec_, glm::dmat4(1.0)).dt; }

physics::World::Energy PhysicsRunner::energy() const {
  const auto lock = main_lock();
  return world_ ? world_->energy() : physics::World::Energy{};
}

std::string PhysicsRunner::report_json() const {
  if (!world_) return "";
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
  const physics::World::Stats st = world_->stats();
  json j{{"steps", steps_done_.load()},
         {"dt_s", world_->params().dt},
         {"stable_step_s", std::isfinite(stable_step_) ? json(stable_step_) : json(nullptr)},
         {"bodies", bodies_.size()},
         {"contacts", st.contacts},
         {"clamped", st.clamped},
         {"items", items}};
  return json_text(j);
}

void PhysicsRunner::thread_main() {
  using C = std::chrono::steady_clock;
  const double dt = world_->params().dt;
  auto t0 = C::now();
  uint64_t n = 0;
  while (!stop_.load(std::memory_order_acquire)) {
    {
      std::lock_guard<std::mutex> lock(m_);
      step_locked();
    }
    // Behind real time this loop steps without sleeping, and a mutex is not fair: main
    // (a publish, the grab's target) gets its turn between two steps.
    while (main_waiting_.load(std::memory_order_acquire) > 0 && !stop_.load(std::memory_order_acquire))
      std::this_thread::yield();
    ++n;
    const auto due = t0 + std::chrono::duration_cast<C::duration>(std::chrono::duration<double>(double(n) * dt));
    const auto now = C::now();
    if (now > due + std::chrono::milliseconds(100)) {
      t0 = now, n = 0;  // too slow for real time: simulated time falls behind, no catch-up burst
    } else {
      std::this_thread::sleep_until(due);
    }
  }
}

std::unique_lock<std::mutex> PhysicsRunner::main_lock() const {
  main_waiting_.fetch_add(1, std::memory_order_acq_rel);
  std::unique_lock<std::mutex> lock(m_);
  main_waiting_.fetch_sub(1, std::memory_order_acq_rel);
  return lock;
}

void PhysicsRunner::step_locked() {
  world_->step();
  steps_done_.fetch_add(1, std::memory_order_acq_rel);
  publish_hand_locked();
}

void PhysicsRunner::publish_hand_locked() {
  glm::dvec4 point(0.0), force(0.0);
  uint32_t contacts = 0;
  const bool grabbing = world_ && grab_body_;
  if (grabbing) {
    const auto& x = world_->positions(bodies_[*grab_body_].index);
    if (grab_vertex_ < x.size()) point = x[grab_vertex_];
    force = world_->grab_force();
  }
  if (world_) contacts = world_->stats().contacts;
  const uint64_t steps = steps_done_.load(std::memory_order_relaxed);
  const uint32_t s = hand_seq_.load(std::memory_order_relaxed);
  hand_seq_.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  hand_grabbing_.store(grabbing ? 1u : 0u, std::memory_order_relaxed);
  hand_item_.store(grabbing ? grab_item_ : 0, std::memory_order_relaxed);
  hand_vertex_.store(grab_vertex_, std::memory_order_relaxed);
  hand_contacts_.store(contacts, std::memory_order_relaxed);
  for (int i = 0; i < 4; ++i) {
    hand_point_[i].store(point[i], std::memory_order_relaxed);
    hand_target_[i].store(grab_target_[i], std::memory_order_relaxed);
    hand_force_[i].store(force[i], std::memory_order_relaxed);
  }
  hand_t_.store(world_ ? double(steps) * world_->params().dt : 0.0, std::memory_order_relaxed);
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
  if (!world_) {
    // Off costs a size comparison: only a new item may bring a moving material.
    if (scene_.items().size() != scene_items_) rebuild();
    if (!world_) return;
  }
  if (scene_.edit_open()) return;  // a mode's transaction holds the scene: its commit comes first
  if (scene_changed()) rebuild();
  if (!world_) return;
  if (scene_.view().rotation != gravity_view_) {
    // The view turned: gravity follows the shadow's -y from the next step on, without a
    // restart (a restart would drop every velocity and the hand's grab).
    const glm::dmat4 r = scene_.view().rotation;
    std::lock_guard<std::mutex> lock(m_);
    world_->set_gravity(world_params(spec_, r).gravity);
    gravity_view_ = r;
  }
  if (clock_ == Clock::Lockstep) {
    const double dt = world_->params().dt;
    steps_target_ = uint64_t(std::floor(t_s / dt + 1e-9));
    while (steps_done_.load(std::memory_order_relaxed) < steps_target_) step_locked();
  }
  publish_positions();
}

void PhysicsRunner::publish_positions() {
  // Surfaces travel as bare positions copied into per-body buffers that keep their storage
  // (the scene makes each next version in a recycled buffer of its own): in steady state a
  // publish allocates no geometry. Curves (a few hundred points) are copied whole.
  publish_parts_.clear();
  if (publish_x_.size() < bodies_.size()) publish_x_.resize(bodies_.size());
  {
    const auto lock = main_lock();
    for (size_t k = 0; k < bodies_.size(); ++k) {
      const Body& b = bodies_[k];
      if (!b.moves) continue;
      PartRef r;
      if (!scene_.find_part(b.part, &r)) continue;
      const SceneItem& it = scene_.items()[r.item];
      const std::vector<glm::dvec4>& x = world_->positions(b.index);
      SceneModel::PartPositions p{b.part, nullptr, nullptr};
      if (b.surface) {
        publish_x_[k].assign(x.begin(), x.end());
        p.positions = publish_x_[k].data();
        p.count = publish_x_[k].size();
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
  }
  // A surface whose positions did not change is left as it is (no new version).
  if (!publish_parts_.empty()) scene_.move_parts(publish_parts_);
  publish_parts_.clear();  // the curves' copies go now, not at the next publish
  for (Body& b : bodies_)
    if (const PartMeta* m = scene_.part_meta(b.part)) b.version = m->version;
}

// [SECTION] sb.physics.v1

namespace {
bool finite4(const double* v) {
  return v && std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) && std::isfinite(v[3]);
}
}  // namespace

uint32_t PhysicsRunner::simulated(uint64_t id) noexcept {
  for (const Body& b : bodies_)
    if (b.part == id) return b.moves ? 1u : 0u;
  return 0;
}

int32_t PhysicsRunner::grab(uint64_t id, uint32_t vertex, const double* target4, double stiffness) noexcept {
  if (!world_ || !finite4(target4) || !std::isfinite(stiffness) || !(stiffness > 0)) return SB_ERR_INVALID_ARGUMENT;
  const auto lock = main_lock();
  for (size_t k = 0; k < bodies_.size(); ++k) {
    const Body& b = bodies_[k];
    if (b.part != id) continue;
    if (!b.moves || vertex >= world_->positions(b.index).size()) return SB_ERR_INVALID_ARGUMENT;
    grab_target_ = glm::dvec4(target4[0], target4[1], target4[2], target4[3]);
    try {
      world_->grab(b.index, vertex, grab_target_, stiffness);
    } catch (const std::exception&) {
      return SB_ERR_INVALID_ARGUMENT;
    }
    grab_body_ = k, grab_item_ = id, grab_vertex_ = vertex;
    publish_hand_locked();
    return SB_OK;
  }
  return SB_ERR_INVALID_ARGUMENT;
}

int32_t PhysicsRunner::move_grab(const double* target4) noexcept {
  if (!finite4(target4)) return SB_ERR_INVALID_ARGUMENT;
  const auto lock = main_lock();
  if (!world_ || !grab_body_) return SB_ERR_STATE;
  grab_target_ = glm::dvec4(target4[0], target4[1], target4[2], target4[3]);
  world_->move_grab(grab_target_);
  return SB_OK;
}

void PhysicsRunner::release() noexcept {
  const auto lock = main_lock();
  if (world_ && grab_body_) world_->release();
  grab_body_.reset();
  publish_hand_locked();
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
