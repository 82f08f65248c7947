// Parametric (u,v) grid meshes for object plugins, with seams welded.
//
// Header only: a surface plugin links the interface target sb_surface_grid for its path.
//
// The logical grid is (i, j), i in [0, nu], j in [0, nv], u = u0 + (u1-u0) i/nu and
// v = v0 + (v1-v0) j/nv. An identify(i, j) rule maps each logical sample to its canonical
// one, so seams (wraps, flips, poles, antipodal edges) share one vertex and the mesh is
// a closed manifold where the surface is. Quads are split into two triangles,
// counter-clockwise in (u,v); a quad edge collapsed to a point gives one triangle.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "sb_math.h"

namespace sg {

using Vec4 = std::array<double, 4>;

inline Vec4 add(const Vec4& a, const Vec4& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]}; }
inline Vec4 sub(const Vec4& a, const Vec4& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]}; }
inline Vec4 scale(const Vec4& a, double s) { return {a[0] * s, a[1] * s, a[2] * s, a[3] * s}; }
inline double dot(const Vec4& a, const Vec4& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]; }
inline double norm(const Vec4& a) { return std::sqrt(dot(a, a)); }

// A point of the surface with its partial derivatives d/du, d/dv.
struct Sample {
  Vec4 p{}, du{}, dv{};
};
using SurfaceFn = std::function<Sample(double u, double v)>;

// Vertex and triangle arrays as SbSurface wants them (row-major, dim 4).
struct Mesh {
  std::vector<double> pos, uv, tu, tv;
  std::vector<uint32_t> tri;
  uint32_t grid_u = 0, grid_v = 0;

  uint32_t vertex_count() const { return uint32_t(pos.size() / 4); }
  uint32_t add_vertex(const Sample& s, double u, double v) {
    pos.insert(pos.end(), s.p.begin(), s.p.end());
    tu.insert(tu.end(), s.du.begin(), s.du.end());
    tv.insert(tv.end(), s.dv.begin(), s.dv.end());
    uv.insert(uv.end(), {u, v});
    return vertex_count() - 1;
  }
  void add_triangle(uint32_t a, uint32_t b, uint32_t c) {
    if (a == b || b == c || a == c) return;  // a collapsed quad edge
    tri.insert(tri.end(), {a, b, c});
  }
  // The view of this mesh the sink copies; valid while the mesh lives.
  SbSurface surface(const char* name, uint32_t flags, int32_t euler) const {
    SbSurface s{};
    s.struct_size = sizeof s;
    s.name = name;
    s.dim = 4;
    s.vertex_count = vertex_count();
    s.positions = pos.data();
    s.uv = uv.data();
    s.tangent_u = tu.data();
    s.tangent_v = tv.data();
    s.triangle_count = uint32_t(tri.size() / 3);
    s.triangles = tri.data();
    s.grid_u = grid_u;
    s.grid_v = grid_v;
    s.flags = flags;
    s.euler_characteristic = euler;
    return s;
  }
};

using Identify = std::function<std::pair<uint32_t, uint32_t>(uint32_t i, uint32_t j)>;

struct GridSpec {
  uint32_t nu = 0, nv = 0;  // quads in u and in v
  double u0 = 0, u1 = 1, v0 = 0, v1 = 1;
  Identify identify;  // null: every logical sample is its own vertex (an open patch)
  // Rows j = 0 / j = nv collapsed to a point (identify must map them to (0, 0) / (0, nv)):
  // the vertex there gets an oriented tangent frame from the limit along u = u0.
  bool pole_v0 = false, pole_v1 = false;
};

// Builds the grid into mesh (appending). Vertices are made in canonical (j, i) order.
inline void build_grid(const GridSpec& g, const SurfaceFn& f, Mesh* mesh) {
  auto canon = [&](uint32_t i, uint32_t j) {
    return g.identify ? g.identify(i, j) : std::make_pair(i, j);
  };
  // Pass 1: the canonical samples, ordered by (j, i) so a plain grid is u fastest.
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> index;  // canonical (j, i) -> vertex
  for (uint32_t j = 0; j <= g.nv; ++j)
    for (uint32_t i = 0; i <= g.nu; ++i) {
      const auto c = canon(i, j);
      index.emplace(std::make_pair(c.second, c.first), 0u);
    }
  const double hu = (g.u1 - g.u0) / g.nu, hv = (g.v1 - g.v0) / g.nv;
  for (auto& [key, vertex] : index) {
    const uint32_t ci = key.second, cj = key.first;
    const double u = g.u0 + hu * ci, v = g.v0 + hv * cj;
    Sample s = f(u, v);
    if ((cj == 0 && g.pole_v0) || (cj == g.nv && g.pole_v1)) {
      // The frame of the nearby meridian point, d/du rescaled: the limit of an oriented
      // tangent frame at the pole (d/du itself vanishes there).
      const double h = 1e-6 * (cj == 0 ? hv : -hv);
      const Sample n = f(u, v + h);
      const double lu = norm(n.du), lv = norm(n.dv);
      s.du = lu > 0 ? scale(n.du, lv / lu) : n.du;
      s.dv = n.dv;
    }
    vertex = mesh->add_vertex(s, u, v);
  }
  // Pass 2: every logical sample's vertex.
  std::vector<uint32_t> logical(size_t(g.nu + 1) * (g.nv + 1));
  for (uint32_t j = 0; j <= g.nv; ++j)
    for (uint32_t i = 0; i <= g.nu; ++i) {
      const auto c = canon(i, j);
      logical[size_t(j) * (g.nu + 1) + i] = index.at(std::make_pair(c.second, c.first));
    }
  auto at = [&](uint32_t i, uint32_t j) { return logical[size_t(j) * (g.nu + 1) + i]; };
  for (uint32_t j = 0; j < g.nv; ++j)
    for (uint32_t i = 0; i < g.nu; ++i) {
      const uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      mesh->add_triangle(a, b, c);
      mesh->add_triangle(a, c, d);
    }
}

// identify rules
inline Identify wrap_u_rule(uint32_t nu) {
  return [nu](uint32_t i, uint32_t j) { return std::make_pair(i % nu, j); };
}
inline Identify torus_rule(uint32_t nu, uint32_t nv) {
  return [nu, nv](uint32_t i, uint32_t j) { return std::make_pair(i % nu, j % nv); };
}
// u wraps; rows j = 0 and j = nv are poles.
inline Identify sphere_rule(uint32_t nu, uint32_t nv) {
  return [nu, nv](uint32_t i, uint32_t j) {
    if (j == 0 || j == nv) return std::make_pair(0u, j);
    return std::make_pair(i % nu, j);
  };
}

// A hemisphere (u around, v from the pole v0 to the equator v1) with antipodal points of
// the equator identified: the real projective plane. nu must be even.
inline Identify rp2_rule(uint32_t nu, uint32_t nv) {
  return [nu, nv](uint32_t i, uint32_t j) {
    if (j == 0) return std::make_pair(0u, 0u);
    i %= nu;
    if (j == nv && i >= nu / 2) i -= nu / 2;
    return std::make_pair(i, j);
  };
}
// The grid of RP^2 as the upper unit hemisphere: u in [0, 2 pi) around, v from the pole
// (0) to the equator (pi/2), antipodal equator points identified. For maps of the sphere
// that are even (f(-x) = f(x)), such as the Roman surface and the Veronese embedding.
inline GridSpec rp2_hemisphere_grid(uint32_t nu, uint32_t nv) {
  GridSpec g;
  g.nu = nu;
  g.nv = nv;
  g.u1 = sb::math::TAU;
  g.v1 = sb::math::PI / 2;
  g.identify = rp2_rule(nu, nv);
  g.pole_v0 = true;
  return g;
}

// u closes with a flip of v: (nu, j) ~ (0, nv - j), and v wraps: the Klein bottle.
inline Identify klein_rule(uint32_t nu, uint32_t nv) {
  return [nu, nv](uint32_t i, uint32_t j) {
    if (i == nu) return std::make_pair(0u, (nv - j % nv) % nv);
    return std::make_pair(i, j % nv);
  };
}

// Plane rotation of coordinates a, b by angle t (e_a -> cos e_a + sin e_b), as so4.h.
inline Vec4 rotate(const Vec4& p, int a, int b, double t) {
  Vec4 q = p;
  const double c = std::cos(t), s = std::sin(t);
  q[a] = c * p[a] - s * p[b];
  q[b] = s * p[a] + c * p[b];
  return q;
}

}  // namespace sg
