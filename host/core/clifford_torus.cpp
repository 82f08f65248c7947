#include "clifford_torus.h"

#include <cmath>
#include <numbers>

namespace sb::core {

Surface clifford_torus(uint32_t nu, uint32_t nv) {
  Surface s;
  s.name = "clifford_torus";
  s.grid_u = nu, s.grid_v = nv;
  s.wrap_u = s.wrap_v = true;
  s.closed = s.orientable = s.embedded = true;
  s.euler_characteristic = 0;
  const double two_pi = 2.0 * std::numbers::pi;
  for (uint32_t j = 0; j < nv; ++j)
    for (uint32_t i = 0; i < nu; ++i) {
      const double u = two_pi * i / nu, v = two_pi * j / nv;
      s.positions.push_back({std::cos(u), std::sin(u), std::cos(v), std::sin(v)});
      s.uv.push_back({u, v});
      s.tangent_u.push_back({-std::sin(u), std::cos(u), 0.0, 0.0});
      s.tangent_v.push_back({0.0, 0.0, -std::sin(v), std::cos(v)});
    }
  for (uint32_t j = 0; j < nv; ++j)
    for (uint32_t i = 0; i < nu; ++i) {
      const uint32_t a = j * nu + i, b = j * nu + (i + 1) % nu;
      const uint32_t c = ((j + 1) % nv) * nu + i, d = ((j + 1) % nv) * nu + (i + 1) % nu;
      s.triangles.push_back({a, b, d});
      s.triangles.push_back({a, d, c});
    }
  return s;
}

}  // namespace sb::core
