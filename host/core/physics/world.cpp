// The 4D world: first cut, bodies are stored and returned; stepping comes next.
#include "core/physics/world.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace sb::core::physics {

std::optional<Material> material_from_name(std::string_view n) {
  if (n == "fixed") return Material::Fixed;
  if (n == "rigid") return Material::Rigid;
  if (n == "cloth") return Material::Cloth;
  if (n == "immersion") return Material::Immersion;
  return std::nullopt;
}
const char* material_name(Material m) {
  switch (m) {
    case Material::Fixed: return "fixed";
    case Material::Rigid: return "rigid";
    case Material::Cloth: return "cloth";
    case Material::Immersion: return "immersion";
  }
  return "fixed";
}
std::optional<Integrator> integrator_from_name(std::string_view n) {
  if (n == "explicit_euler") return Integrator::ExplicitEuler;
  if (n == "semi_implicit_euler") return Integrator::SemiImplicitEuler;
  return std::nullopt;
}
const char* integrator_name(Integrator i) {
  return i == Integrator::ExplicitEuler ? "explicit_euler" : "semi_implicit_euler";
}

double stable_step_t0(double mass, double stiffness) {
  if (!(stiffness > 0)) return std::numeric_limits<double>::infinity();
  return 2.0 * std::sqrt(mass / stiffness);
}

struct World::Impl {
  WorldParams params;
  struct Body {
    BodyParams p;
    std::vector<glm::dvec4> x;
  };
  std::vector<Body> bodies;
  Stats stats;
};

World::World(const WorldParams& p) : impl_(std::make_unique<Impl>()) { impl_->params = p; }
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

size_t World::add_surface(const Surface& s, const BodyParams& p) {
  impl_->bodies.push_back({p, s.positions});
  return impl_->bodies.size() - 1;
}
size_t World::add_curve(const Curve& c, const BodyParams& p) {
  impl_->bodies.push_back({p, c.positions});
  return impl_->bodies.size() - 1;
}
size_t World::body_count() const { return impl_->bodies.size(); }
Material World::material(size_t b) const { return impl_->bodies.at(b).p.material; }
const BodyParams& World::body_params(size_t b) const { return impl_->bodies.at(b).p; }
void World::step() { ++impl_->stats.steps; }
void World::step_for(double seconds) {
  const auto n = uint64_t(std::floor(seconds / impl_->params.dt));
  for (uint64_t i = 0; i < n; ++i) step();
}
const std::vector<glm::dvec4>& World::positions(size_t b) const { return impl_->bodies.at(b).x; }
glm::dvec4 World::center(size_t b) const {
  glm::dvec4 c(0);
  const auto& x = impl_->bodies.at(b).x;
  for (const auto& v : x) c += v;
  return x.empty() ? c : c / double(x.size());
}
void World::grab(size_t, uint32_t, const glm::dvec4&, double) {}
void World::move_grab(const glm::dvec4&) {}
void World::release() {}
bool World::grabbing() const { return false; }
glm::dvec4 World::grab_force() const { return glm::dvec4(0); }
World::Energy World::energy() const { return {}; }
World::Stats World::stats() const { return impl_->stats; }
const WorldParams& World::params() const { return impl_->params; }
double World::stable_step(size_t) const { return std::numeric_limits<double>::infinity(); }
double World::stable_step() const { return std::numeric_limits<double>::infinity(); }

}  // namespace sb::core::physics
