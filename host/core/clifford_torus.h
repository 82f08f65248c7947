// The Clifford torus x(u, v) = (cos u, sin u, cos v, sin v) (thesis 6.2.3.3) on a wrapped
// nu x nv grid: 2 nu nv triangles, vertex (i, j) = j nu + i (u fastest), analytic tangents
// and uv. Its shadow passes through itself under a generic view and covers an annulus
// twice under the identity view, so tests, benches and the plugin validator use it as a
// surface with sheets, crossings and depth that depends on no object plugin.
#pragma once

#include <cstdint>

#include "geometry.h"

namespace sb::core {

Surface clifford_torus(uint32_t nu, uint32_t nv);

}  // namespace sb::core
