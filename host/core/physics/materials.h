// What a body is made of and how the world integrates it, with their scene-file names, and
// the ranges of the world's parameters. Apart from world.h so that the scene reader (and
// its fuzzer) checks them without the world.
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

// The ranges the world takes: World throws std::invalid_argument outside them, and the scene
// reader refuses a value outside them, naming the range. Wide enough for any scene in su,
// s and kg; narrow enough that no force, velocity or energy in a step overflows a double,
// whatever the integrator (a stiffness of 1e200 made a cloth's positions NaN in one step).
struct Limits {
  static constexpr double max_stiffness = 1e9;                    // [N/su] each kind of spring, and the hand's
  static constexpr double min_density = 1e-6, max_density = 1e6;  // [kg/su^2] surfaces, [kg/su] curves
  static constexpr double max_damping = 1e6;                      // [1/s]
  static constexpr double max_friction = 1e3;                     // Coulomb coefficient
  static constexpr double max_tau_c = 10;                         // Provot's rate (0: off)
  static constexpr double max_gravity = 1e4;                      // [su/s^2] each component
  static constexpr double min_dt = 1e-6, max_dt = 0.1;            // [s]
  static constexpr double max_thickness = 1e3;                    // [su] delta, above 0
  static constexpr double max_coordinate = 1e6;                   // [su] each coordinate of a vertex or a target
  static constexpr double max_speed = 1e6;                        // [su/s] each component of a velocity
};

}  // namespace sb::core::physics
