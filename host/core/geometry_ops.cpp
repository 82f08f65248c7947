// Tangents, arc length, bounding boxes and topology checks on host geometry.
#include "geometry_ops.h"
#include "union_find.h"

#include <algorithm>
#include <cstdint>
#include <numeric>

namespace sb::core {

namespace {

// [SECTION] Tangents

bool has_uv(const Surface& s) { return !s.uv.empty() && s.uv.size() == s.positions.size(); }

// Central differences on a (u,v) grid; see estimate_tangents() for the conventions.
// only: the vertices to estimate (the rest of tu, tv untouched), or null for all.
void grid_tangents(const Surface& s, std::vector<glm::dvec4>& tu, std::vector<glm::dvec4>& tv,
                   const std::vector<uint32_t>* only = nullptr) {
  const size_t nu = s.grid_u, nv = s.grid_v;
  const auto& p = s.positions;
  auto at = [&](size_t i, size_t j) { return p[i + nu * j]; };
  // Parameter step between grid samples, from uv when present (uniform grids).
  auto step = [&](size_t n, bool wrap, double uv_span) {
    const double h = uv_span / double(n - 1);
    if (std::abs(h) > 1e-300 && std::isfinite(h)) return h;
    return 1.0 / double(wrap ? n : n - 1);
  };
  const bool uv = has_uv(s);
  const double hu = step(nu, s.wrap_u, uv ? s.uv[nu - 1].x - s.uv[0].x : 0.0);
  const double hv = step(nv, s.wrap_v, uv ? s.uv[nu * (nv - 1)].y - s.uv[0].y : 0.0);
  // d/dt along one direction at index k of n, given the sample at an index.
  auto diff = [](size_t k, size_t n, bool wrap, double h, auto sample) {
    if (wrap) return (sample((k + 1) % n) - sample((k + n - 1) % n)) / (2.0 * h);
    if (k == 0) return (sample(1) - sample(0)) / h;
    if (k == n - 1) return (sample(n - 1) - sample(n - 2)) / h;
    return (sample(k + 1) - sample(k - 1)) / (2.0 * h);
  };
  tu.resize(p.size());
  tv.resize(p.size());
  auto one = [&](size_t i, size_t j) {
    tu[i + nu * j] = diff(i, nu, s.wrap_u, hu, [&](size_t k) { return at(k, j); });
    tv[i + nu * j] = diff(j, nv, s.wrap_v, hv, [&](size_t k) { return at(i, k); });
  };
  if (only) {
    for (uint32_t v : *only) one(v % nu, v / nu);
    return;
  }
  for (size_t j = 0; j < nv; ++j)
    for (size_t i = 0; i < nu; ++i) one(i, j);
}

bool valid_triangle(const glm::u32vec3& t, size_t vertex_count) {
  return t.x < vertex_count && t.y < vertex_count && t.z < vertex_count && t.x != t.y &&
         t.y != t.z && t.z != t.x;
}

// Per vertex least squares p_j - p_i ~ T_u du + T_v dv over incident triangle edges.
// Returns, per vertex, whether the fit was well posed.
std::vector<bool> uv_fit_tangents(const Surface& s, std::vector<glm::dvec4>& tu,
                                  std::vector<glm::dvec4>& tv) {
  const size_t n = s.positions.size();
  struct Acc {
    double suu = 0, suv = 0, svv = 0;
    glm::dvec4 bu{0.0}, bv{0.0};
  };
  std::vector<Acc> acc(n);
  for (const glm::u32vec3& t : s.triangles) {
    if (!valid_triangle(t, n)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = t[k];
      for (int o = 1; o < 3; ++o) {
        const uint32_t j = t[(k + o) % 3];
        const glm::dvec4 dp = s.positions[j] - s.positions[i];
        const glm::dvec2 d = s.uv[j] - s.uv[i];
        Acc& a = acc[i];
        a.suu += d.x * d.x;
        a.suv += d.x * d.y;
        a.svv += d.y * d.y;
        a.bu += dp * d.x;
        a.bv += dp * d.y;
      }
    }
  }
  std::vector<bool> ok(n, false);
  tu.assign(n, glm::dvec4(0.0));
  tv.assign(n, glm::dvec4(0.0));
  for (size_t i = 0; i < n; ++i) {
    const Acc& a = acc[i];
    const double det = a.suu * a.svv - a.suv * a.suv;
    const double scale = a.suu + a.svv;
    if (!(det > 1e-12 * scale * scale)) continue;  // also rejects NaN
    tu[i] = (a.bu * a.svv - a.bv * a.suv) / det;
    tv[i] = (a.bv * a.suu - a.bu * a.suv) / det;
    ok[i] = true;
  }
  return ok;
}

// Orthonormal directions along the two edges leaving each vertex in its largest incident
// triangle, in winding order (so T_u ^ T_v follows the face orientation).
void edge_frame_tangents(const Surface& s, const std::vector<bool>& done,
                         std::vector<glm::dvec4>& tu, std::vector<glm::dvec4>& tv) {
  const size_t n = s.positions.size();
  std::vector<double> best(n, 0.0);
  for (const glm::u32vec3& t : s.triangles) {
    if (!valid_triangle(t, n)) continue;
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = t[k];
      if (done[i]) continue;
      const glm::dvec4 e1 = s.positions[t[(k + 1) % 3]] - s.positions[i];
      const glm::dvec4 e2 = s.positions[t[(k + 2) % 3]] - s.positions[i];
      // Squared area (times 4) of the triangle in R^4: the Gram determinant.
      const double area2 = glm::dot(e1, e1) * glm::dot(e2, e2) - glm::dot(e1, e2) * glm::dot(e1, e2);
      if (!(area2 > best[i])) continue;
      best[i] = area2;
      const glm::dvec4 a = glm::normalize(e1);
      const glm::dvec4 b = e2 - glm::dot(e2, a) * a;
      tu[i] = a;
      tv[i] = glm::normalize(b);
    }
  }
}

// The uv fit and edge frame of vertex i alone, over its incident triangles tris[b, e) in
// ascending order: the same sums in the same order as the whole-mesh passes above.
void vertex_tangents(const Surface& s, uint32_t i, const uint32_t* tris, size_t count, glm::dvec4* tu,
                     glm::dvec4* tv) {
  const size_t n = s.positions.size();
  *tu = *tv = glm::dvec4(0.0);
  if (has_uv(s)) {
    double suu = 0, suv = 0, svv = 0;
    glm::dvec4 bu(0.0), bv(0.0);
    for (size_t f = 0; f < count; ++f) {
      const glm::u32vec3& t = s.triangles[tris[f]];
      if (!valid_triangle(t, n)) continue;
      for (int k = 0; k < 3; ++k) {
        if (t[k] != i) continue;
        for (int o = 1; o < 3; ++o) {
          const uint32_t j = t[(k + o) % 3];
          const glm::dvec4 dp = s.positions[j] - s.positions[i];
          const glm::dvec2 d = s.uv[j] - s.uv[i];
          suu += d.x * d.x;
          suv += d.x * d.y;
          svv += d.y * d.y;
          bu += dp * d.x;
          bv += dp * d.y;
        }
      }
    }
    const double det = suu * svv - suv * suv;
    const double scale = suu + svv;
    if (det > 1e-12 * scale * scale) {
      *tu = (bu * svv - bv * suv) / det;
      *tv = (bv * suu - bu * suv) / det;
      return;
    }
  }
  double best = 0.0;
  for (size_t f = 0; f < count; ++f) {
    const glm::u32vec3& t = s.triangles[tris[f]];
    if (!valid_triangle(t, n)) continue;
    for (int k = 0; k < 3; ++k) {
      if (t[k] != i) continue;
      const glm::dvec4 e1 = s.positions[t[(k + 1) % 3]] - s.positions[i];
      const glm::dvec4 e2 = s.positions[t[(k + 2) % 3]] - s.positions[i];
      const double area2 = glm::dot(e1, e1) * glm::dot(e2, e2) - glm::dot(e1, e2) * glm::dot(e1, e2);
      if (!(area2 > best)) continue;
      best = area2;
      const glm::dvec4 a = glm::normalize(e1);
      const glm::dvec4 b = e2 - glm::dot(e2, a) * a;
      *tu = a;
      *tv = glm::normalize(b);
    }
  }
}

// [SECTION] Mesh checks

void add_problem(std::string& out, const std::string& sentence) {
  if (!out.empty()) out += ' ';
  out += sentence;
}

}  // namespace

// [SECTION] Public functions

void estimate_tangents(Surface& s) {
  if (!s.tangent_u.empty() && !s.tangent_v.empty()) return;
  std::vector<glm::dvec4> tu, tv;
  const size_t n = s.positions.size();
  if (s.grid_u >= 2 && s.grid_v >= 2 && size_t(s.grid_u) * s.grid_v == n) {
    grid_tangents(s, tu, tv);
  } else {
    std::vector<bool> done(n, false);
    if (has_uv(s)) {
      done = uv_fit_tangents(s, tu, tv);
    } else {
      tu.assign(n, glm::dvec4(0.0));
      tv.assign(n, glm::dvec4(0.0));
    }
    edge_frame_tangents(s, done, tu, tv);
  }
  if (s.tangent_u.empty()) s.tangent_u = std::move(tu);
  if (s.tangent_v.empty()) s.tangent_v = std::move(tv);
}

void estimate_tangents_near(Surface& s, const std::vector<uint32_t>& offsets, const std::vector<uint32_t>& tris,
                            const uint32_t* moved, size_t count, std::vector<uint32_t>* changed,
                            std::vector<uint8_t>* mark) {
  changed->clear();
  const size_t n = s.positions.size();
  if (s.tangent_u.size() != n || s.tangent_v.size() != n || offsets.size() != n + 1) return;
  if (mark->size() != n) mark->assign(n, 0);
  auto add = [&](uint32_t v) {
    if (v < n && !(*mark)[v]) (*mark)[v] = 1, changed->push_back(v);
  };
  const bool grid = s.grid_u >= 2 && s.grid_v >= 2 && size_t(s.grid_u) * s.grid_v == n;
  for (size_t m = 0; m < count; ++m) {
    const uint32_t v = moved[m];
    if (v >= n) continue;
    if (grid) {
      // Central differences read the grid neighbours (one-sided ones at an open edge read
      // the next one in, which is a neighbour too).
      const uint32_t nu = s.grid_u, nv = s.grid_v, i = v % nu, j = v / nu;
      add(v);
      if (i > 0 || s.wrap_u) add((i + nu - 1) % nu + nu * j);
      if (i + 1 < nu || s.wrap_u) add((i + 1) % nu + nu * j);
      if (j > 0 || s.wrap_v) add(i + nu * ((j + nv - 1) % nv));
      if (j + 1 < nv || s.wrap_v) add(i + nu * ((j + 1) % nv));
    } else {
      add(v);
      for (uint32_t k = offsets[v]; k < offsets[v + 1]; ++k)
        for (int c = 0; c < 3; ++c) add(s.triangles[tris[k]][c]);
    }
  }
  for (uint32_t v : *changed) (*mark)[v] = 0;
  if (grid) {
    grid_tangents(s, s.tangent_u, s.tangent_v, changed);
    return;
  }
  for (uint32_t v : *changed)
    vertex_tangents(s, v, tris.data() + offsets[v], offsets[v + 1] - offsets[v], &s.tangent_u[v], &s.tangent_v[v]);
}

void compute_arc_length(Curve& c) {
  c.arc_length.resize(c.positions.size());
  double total = 0.0;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    if (i > 0) total += glm::distance(c.positions[i - 1], c.positions[i]);
    c.arc_length[i] = total;
  }
}

double curve_length(const Curve& c) {
  double total = 0.0;
  for (size_t i = 1; i < c.positions.size(); ++i)
    total += glm::distance(c.positions[i - 1], c.positions[i]);
  if (c.closed && c.positions.size() > 1)
    total += glm::distance(c.positions.back(), c.positions.front());
  return total;
}

Box4 bounding_box4(const Surface& s) {
  Box4 b;
  for (const glm::dvec4& p : s.positions) b.add(p);
  return b;
}

Box4 bounding_box4(const Curve& c) {
  Box4 b;
  for (const glm::dvec4& p : c.positions) b.add(p);
  return b;
}

Mesh4 to_openmesh(const Surface& s, size_t* refused) {
  Mesh4 mesh;
  std::vector<Mesh4::VertexHandle> vh;
  vh.reserve(s.positions.size());
  for (const glm::dvec4& p : s.positions) vh.push_back(mesh.add_vertex(Mesh4::Point(p.x, p.y, p.z, p.w)));
  size_t bad = 0;
  for (const glm::u32vec3& t : s.triangles) {
    // OpenMesh asserts on bad handles; skip those faces ourselves.
    if (!valid_triangle(t, s.positions.size())) {
      ++bad;
      continue;
    }
    if (!mesh.add_face(vh[t.x], vh[t.y], vh[t.z]).is_valid()) ++bad;
  }
  if (refused) *refused = bad;
  return mesh;
}

// The checks run on the index arrays (OpenMesh cannot hold an inconsistently oriented
// or non-manifold mesh, so it cannot say what is wrong with one); a mesh that passes is
// then built in OpenMesh, re-oriented, as a cross-check.
MeshCheck check_mesh(const Surface& s) {
  MeshCheck r;
  const size_t nv = s.positions.size();

  // Valid triangles only; the rest are reported.
  std::vector<glm::u32vec3> tris;
  tris.reserve(s.triangles.size());
  size_t out_of_range = 0, degenerate = 0;
  for (const glm::u32vec3& t : s.triangles) {
    if (t.x >= nv || t.y >= nv || t.z >= nv) ++out_of_range;
    else if (!valid_triangle(t, nv)) ++degenerate;
    else tris.push_back(t);
  }
  if (out_of_range)
    add_problem(r.problem, std::to_string(out_of_range) + " triangle(s) index a vertex past the " +
                               std::to_string(nv) + " positions.");
  if (degenerate)
    add_problem(r.problem, std::to_string(degenerate) + " triangle(s) repeat a vertex.");
  const size_t nf = tris.size();

  // Half-edges, grouped by undirected edge.
  struct HalfEdge {
    uint64_t key;  // min << 32 | max
    uint32_t face;
    bool forward;  // traversed from the smaller index to the larger
  };
  std::vector<HalfEdge> he;
  he.reserve(3 * nf);
  for (uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tris[f][k], b = tris[f][(k + 1) % 3];
      he.push_back({uint64_t(std::min(a, b)) << 32 | std::max(a, b), f, a < b});
    }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });

  // Corners (face, slot) around a vertex join into fans across interior edges.
  UnionFind corners(3 * nf);
  auto corner = [&](uint32_t f, uint32_t v) {
    const glm::u32vec3& t = tris[f];
    return 3 * f + (t.x == v ? 0u : t.y == v ? 1u : 2u);
  };
  // Face adjacency across interior edges: flip[g] must be flip[f] ^ same_direction.
  struct Adjacent {
    uint32_t other;
    bool same_direction;
  };
  std::vector<std::vector<Adjacent>> adjacent(nf);
  size_t edges = 0, nonmanifold_edges = 0, inconsistent_edges = 0;
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    const size_t count = j - i;
    ++edges;
    if (count == 1) {
      ++r.boundary_edges;
    } else if (count == 2) {
      const HalfEdge &x = he[i], &y = he[i + 1];
      const bool same = x.forward == y.forward;
      if (same) ++inconsistent_edges;
      adjacent[x.face].push_back({y.face, same});
      adjacent[y.face].push_back({x.face, same});
      const uint32_t a = uint32_t(x.key >> 32), b = uint32_t(x.key);
      corners.unite(corner(x.face, a), corner(y.face, a));
      corners.unite(corner(x.face, b), corner(y.face, b));
    } else {
      ++nonmanifold_edges;
    }
    i = j;
  }

  // A vertex is manifold when all its corners form one fan.
  std::vector<int64_t> fan(nv, -1);  // the first fan root seen, or -2 once a second shows
  size_t used = 0, nonmanifold_vertices = 0;
  for (uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[f][k];
      const int64_t root = corners.find(3 * f + uint32_t(k));
      if (fan[v] == -1) {
        fan[v] = root;
        ++used;
      } else if (fan[v] >= 0 && fan[v] != root) {
        fan[v] = -2;
        ++nonmanifold_vertices;
      }
    }

  // Orientability: 2-colour the faces by "flipped"; a conflict is a Moebius-like loop.
  std::vector<int8_t> flip(nf, -1);
  bool orientable = true;
  std::vector<uint32_t> queue;
  for (uint32_t seed = 0; seed < nf; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    queue.assign(1, seed);
    while (!queue.empty()) {
      const uint32_t f = queue.back();
      queue.pop_back();
      for (const Adjacent& a : adjacent[f]) {
        const int8_t want = int8_t(flip[f] ^ (a.same_direction ? 1 : 0));
        if (flip[a.other] < 0) {
          flip[a.other] = want;
          queue.push_back(a.other);
        } else if (flip[a.other] != want) {
          orientable = false;
        }
      }
    }
  }

  if (nonmanifold_edges)
    add_problem(r.problem, std::to_string(nonmanifold_edges) + " edge(s) lie in more than two triangles.");
  if (nonmanifold_vertices)
    add_problem(r.problem, std::to_string(nonmanifold_vertices) +
                               " vertex(es) join separate fans of triangles (pinch points).");
  if (used < nv)
    add_problem(r.problem, std::to_string(nv - used) + " position(s) are in no triangle.");
  if (inconsistent_edges)
    add_problem(r.problem, std::to_string(inconsistent_edges) +
                               " edge(s) are traversed the same way by both their triangles"
                               " (flipped triangles).");

  r.manifold = out_of_range == 0 && degenerate == 0 && nonmanifold_edges == 0 &&
               nonmanifold_vertices == 0;
  r.closed = r.manifold && nf > 0 && r.boundary_edges == 0;
  r.consistently_oriented = nonmanifold_edges == 0 && inconsistent_edges == 0;
  r.orientable = nonmanifold_edges == 0 && orientable;
  r.euler_characteristic = int(used) - int(edges) + int(nf);

  // Cross-check in OpenMesh: with the flips applied it must take every triangle and
  // agree on the boundary.
  if (r.manifold && r.orientable) {
    Surface oriented;
    oriented.positions = s.positions;
    oriented.triangles = tris;
    for (uint32_t f = 0; f < nf; ++f)
      if (flip[f] == 1) std::swap(oriented.triangles[f].y, oriented.triangles[f].z);
    size_t refused = 0;
    const Mesh4 mesh = to_openmesh(oriented, &refused);
    size_t boundary = 0;
    for (const auto e : mesh.edges()) boundary += mesh.is_boundary(e) ? 1 : 0;
    if (refused)
      add_problem(r.problem, "OpenMesh refused " + std::to_string(refused) + " triangle(s).");
    else if (boundary != r.boundary_edges)
      add_problem(r.problem, "OpenMesh counts " + std::to_string(boundary) + " boundary edges, not " +
                                 std::to_string(r.boundary_edges) + ".");
  }
  return r;
}

}  // namespace sb::core
