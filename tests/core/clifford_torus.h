// The Clifford torus (cos u, sin u, cos v, sin v) on an n x n grid, 2 n^2 triangles: its
// shadow passes through itself under a generic view. Shared by the core tests.
#pragma once

#include <cmath>
#include <memory>

#include "core/geometry.h"

namespace sb::core {

inline std::shared_ptr<const Surface> clifford_torus(int n) {
  auto s = std::make_shared<Surface>();
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / n;
      s->positions.push_back({std::cos(u), std::sin(u), std::cos(v), std::sin(v)});
    }
  auto at = [n](int i, int j) { return uint32_t((j % n) * n + (i % n)); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s->triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s->triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return s;
}

}  // namespace sb::core
