#include "core/physics/materials.h"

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

}  // namespace sb::core::physics
