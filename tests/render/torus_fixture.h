// The Clifford torus (core/clifford_torus.h) and a plane rotation for the render tests,
// which depend on no object plugin.
#pragma once

#include <cmath>
#include <numbers>

#include "core/clifford_torus.h"
#include "core/geometry.h"

namespace sb::render::test {

inline core::Surface clifford_torus(uint32_t nu, uint32_t nv) { return core::clifford_torus(nu, nv); }

// A plane rotation (a, b) by theta, e_a -> cos e_a + sin e_b (so4.h's convention), written
// out so these tests do not depend on so4.cpp.
inline glm::dmat4 plane_rot(int a, int b, double theta) {
  glm::dmat4 r(1.0);
  r[a][a] = std::cos(theta), r[a][b] = std::sin(theta);
  r[b][a] = -std::sin(theta), r[b][b] = std::cos(theta);
  return r;
}

}  // namespace sb::render::test
