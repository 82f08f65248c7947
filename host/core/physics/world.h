// A 4D physical world (thesis 5.3, 6.2, appendix 7): rigid bodies in R^4 x SO(4), mass-
// spring cloth, collision avoidance with thickness delta and a final continuous safety
// pass, and the hand as a spring. Units: su (scene units, treated as metres), s, kg, N.
//
// [owner thread] A World is self-contained (no globals, no threads): the thread that
// steps it owns it; another thread reads it only through copies the owner publishes.
// step() allocates nothing after the first step (warm-up).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "core/geometry.h"
#include "core/physics/materials.h"

namespace sb::core::physics {

struct WorldParams {                   // units: su (scene units, treated as metres), s, kg, N
  glm::dvec4 gravity{0, -9.81, 0, 0};  // [su/s^2] along the shadow's -y (the host rotates it into object space)
  double dt = 1e-3;                    // [s] one step
  double thickness = 0.01;             // [su] delta: collision avoidance distance (6.2.1.2)
  Integrator integrator = Integrator::SemiImplicitEuler;
};

struct BodyParams {
  Material material = Material::Fixed;
  double density = 1.0;                                   // [kg/su^2] areal (surfaces), [kg/su] (curves)
  double stiffness = 2000.0;                              // [N/su] structural springs (cloth)
  double shear_stiffness = 500.0, bend_stiffness = 50.0;  // [N/su]
  double damping = 0.0;                                   // [1/s] viscous damping (7.3)
  double friction = 0.3;                                  // Coulomb coefficient
  double tau_c = 0.1;                                     // Provot: max relative deformation per step
};

// [7.5] The thesis' stability limit of a mass-spring system, T0 ~ pi sqrt(mu / K) [s] for
// particle mass `mass` [kg] and stiffness `stiffness` [N/su]: the natural half period, an
// estimate (the thesis says so) of the step above which the integration diverges.
double stable_step_t0(double mass, double stiffness);
// A step [s] below which semi-implicit Euler on linear springs is provably stable, for the
// particle with the largest (sum of its springs' stiffness) / mass: sqrt(2 m / K_sum).
// Forward (explicit) Euler has no such step without damping: its energy grows each step.
double semi_implicit_step_bound(double mass, double stiffness_sum);

class World {
 public:
  explicit World(const WorldParams& p = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // A body from a part's geometry (positions in the scene's object space, R^4). Returns
  // its index. Fixed bodies never move but others collide with them. Non-finite positions
  // or out-of-range triangle indices throw std::invalid_argument (nothing is added).
  size_t add_surface(const Surface& s, const BodyParams& p);
  size_t add_curve(const Curve& c, const BodyParams& p);
  size_t body_count() const;
  Material material(size_t body) const;
  const BodyParams& body_params(size_t body) const;

  // Initial velocities [su/s]: per vertex for cloth and immersion (#V), and for a rigid
  // body the velocity of its centre and its angular velocity (antisymmetric, world frame).
  // Wrong sizes, non-finite values or the wrong material throw std::invalid_argument.
  void set_velocities(size_t body, const std::vector<glm::dvec4>& v);
  void set_rigid_velocity(size_t body, const glm::dvec4& linear, const glm::dmat4& angular);

  void step();                    // one dt; deterministic (same inputs, same bits)
  void step_for(double seconds);  // floor(seconds/dt) steps, remainder carried
  const std::vector<glm::dvec4>& positions(size_t body) const;  // current vertex positions
  // Rigid bodies: the centre of mass [su] (the mean of the vertices for other bodies).
  glm::dvec4 center(size_t body) const;

  // The hand: a spring (stiffness [N/su], damping) from target to body vertex `vertex`.
  void grab(size_t body, uint32_t vertex, const glm::dvec4& target, double stiffness);
  void move_grab(const glm::dvec4& target);
  void release();
  bool grabbing() const;
  glm::dvec4 grab_force() const;  // [N] on the hand: minus the spring's pull on the body

  struct Energy {
    double kinetic = 0, gravity = 0, elastic = 0;
    double total() const { return kinetic + gravity + elastic; }
  };
  Energy energy() const;
  struct Stats {
    uint64_t steps = 0;
    uint32_t contacts = 0;  // pairs closer than delta pushed apart in the last step
    uint32_t clamped = 0;   // vertices whose motion the safety pass cut back in the last step
    double last_step_s = 0;
    // Pair work since the start (benchmarks): pairs the kept list's budgets did not certify
    // and that were looked at, exact distances those looks took, pairs handed to the contact
    // sweep, to the safety pass, the safety pass's exact tests, and rebuilds of the list.
    uint64_t pairs_visited = 0, pairs_tightened = 0, pairs_candidates = 0, pairs_uncertified = 0;
    uint64_t safety_exact = 0, list_rebuilds = 0;
    // Pairs with a rigid or fixed body (kept lists per pair of bodies): rebuilds of a list,
    // the contact sweep's exact distances of kept pairs, the safety pass's bounds computed.
    uint64_t solid_rebuilds = 0, solid_exact = 0, solid_looked = 0;
    // A deformable body's list with a solid one: its local re-listings, and the elements
    // they re-listed.
    uint64_t solid_relists = 0, solid_relisted = 0;
  };
  Stats stats() const;
  const WorldParams& params() const;
  // Gravity [su/s^2] from the next step on, the state carrying on: the host turns the
  // shadow's -y into object space again when the view turns. Non-finite: invalid_argument.
  void set_gravity(const glm::dvec4& g);
  // [7.5] T0 of each deformable body at its particle with the largest K_sum / m (K_sum: the
  // sum of that particle's springs), and the least over all bodies (+infinity for rigid
  // and fixed bodies): shown against dt. step_bound: semi_implicit_step_bound there.
  double stable_step(size_t body) const;
  double stable_step() const;
  double step_bound(size_t body) const;
  // The lower bound of two elements' distance (a, b: 2 or 3 points, a segment or a
  // triangle) that the contact sweep, the safety pass and the kept pairs judge pairs by:
  // the boxes' gap, the gap of the projections on the centroids' line, each triangle's
  // plane gap. Never above the exact distance (tests).
  static double element_lower_bound(const glm::dvec4* a, uint8_t na, const glm::dvec4* b, uint8_t nb);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sb::core::physics
