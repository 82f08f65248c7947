// What a body is made of and how the world integrates it, with their scene-file names.
// Apart from world.h so that the scene reader (and its fuzzer) names them without the world.
#pragma once

#include <optional>
#include <string_view>

namespace sb::core::physics {

// Scene-file names: fixed rigid cloth immersion.
enum class Material { Fixed, Rigid, Cloth, Immersion };
std::optional<Material> material_from_name(std::string_view name);
const char* material_name(Material m);

enum class Integrator { ExplicitEuler, SemiImplicitEuler };
std::optional<Integrator> integrator_from_name(std::string_view name);  // explicit_euler semi_implicit_euler
const char* integrator_name(Integrator i);

}  // namespace sb::core::physics
