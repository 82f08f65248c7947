// Small meshes for the physics tests and benchmark: a flat cloth grid, a 3D sphere (w
// fixed) and a ribbon (a band along a circle in a coordinate plane), all in R^4.
#pragma once

#include <cmath>

#include "core/geometry.h"

namespace sb::core::physics::test {

// n x n vertices over [x0, x0 + size] x [z0, z0 + size] at height y, w = 0.
inline Surface cloth_grid(int n, double size, glm::dvec4 corner) {
  Surface s;
  s.grid_u = s.grid_v = uint32_t(n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      s.positions.push_back(corner + glm::dvec4(size * i / (n - 1), 0, size * j / (n - 1), 0));
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = uint32_t(j * n + i), b = a + 1, c = a + uint32_t(n), d = c + 1;
      s.triangles.push_back({a, b, d});
      s.triangles.push_back({a, d, c});
    }
  return s;
}

// A UV sphere of radius r about c in the hyperplane w = c.w: `rings` latitude rings of
// `seg` vertices and two poles.
inline Surface sphere(int rings, int seg, double r, glm::dvec4 c) {
  Surface s;
  s.closed = true;
  s.positions.push_back(c + glm::dvec4(0, r, 0, 0));
  for (int i = 1; i <= rings; ++i) {
    const double th = M_PI * i / (rings + 1);
    for (int j = 0; j < seg; ++j) {
      const double ph = 2 * M_PI * j / seg;
      s.positions.push_back(c + r * glm::dvec4(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph), 0));
    }
  }
  s.positions.push_back(c + glm::dvec4(0, -r, 0, 0));
  const uint32_t south = uint32_t(s.positions.size() - 1);
  auto at = [&](int i, int j) { return uint32_t(1 + (i - 1) * seg + ((j % seg) + seg) % seg); };
  for (int j = 0; j < seg; ++j) s.triangles.push_back({0, at(1, j + 1), at(1, j)});
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < seg; ++j) {
      s.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      s.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  for (int j = 0; j < seg; ++j) s.triangles.push_back({south, at(rings, j), at(rings, j + 1)});
  return s;
}

// A closed band: the circle c + radius (cos t e_a + sin t e_b), thickened by +-width/2
// along e_across; `seg` segments around, `rows` + 1 vertices across.
inline Surface ribbon(int seg, int rows, double radius, double width, glm::dvec4 c, glm::dvec4 ea, glm::dvec4 eb,
                      glm::dvec4 across) {
  Surface s;
  s.grid_u = uint32_t(seg);
  s.grid_v = uint32_t(rows + 1);
  s.wrap_u = true;
  for (int j = 0; j <= rows; ++j)
    for (int i = 0; i < seg; ++i) {
      const double t = 2 * M_PI * i / seg;
      s.positions.push_back(c + radius * (std::cos(t) * ea + std::sin(t) * eb) + width * (double(j) / rows - 0.5) * across);
    }
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < seg; ++i) {
      const uint32_t a = uint32_t(j * seg + i), b = uint32_t(j * seg + (i + 1) % seg);
      const uint32_t c2 = a + uint32_t(seg), d = b + uint32_t(seg);
      s.triangles.push_back({a, b, d});
      s.triangles.push_back({a, d, c2});
    }
  return s;
}

}  // namespace sb::core::physics::test
