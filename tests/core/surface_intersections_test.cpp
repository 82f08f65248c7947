// Tests of host/core/surface_intersections.h: triangle-triangle in R^4, the embedding
// check and the shadow's self-intersection curves with their depth labels.
//
// Index:
//   [SECTION] Reference: the first implementation, verbatim
//   [SECTION] Triangle-triangle and the embedding check
//   [SECTION] Shadow curves
//   [SECTION] Optimised against reference
#include "core/surface_intersections.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <gtest/gtest.h>

namespace sb::core {
namespace {

using glm::dvec4;
constexpr double PI = std::numbers::pi;

// [SECTION] Reference: the first implementation, verbatim

// shadow_self_intersections as first written (a uniform grid whose pairs are visited in
// cell order, no early rejections, no threads), kept to check that the optimised one finds
// the same curves. Only names and this banner changed.
namespace reference_v1 {

using glm::dvec3;
using glm::dvec4;


// Calls pair(i, j) (i < j) once for every two items whose closed D-dimensional boxes
// overlap. The grid's cell is about twice the typical box, so a box covers few cells; a
// pair is reported only from the cell holding the low corner of the boxes' overlap.
template <int D, class Pair>
void overlapping_boxes(const std::vector<std::array<double, 2 * D>>& boxes, Pair&& pair) {
  const size_t n = boxes.size();
  if (n < 2) return;
  std::array<double, D> lo, hi;
  lo.fill(HUGE_VAL);
  hi.fill(-HUGE_VAL);
  std::vector<double> extents;
  extents.reserve(n);
  for (const auto& b : boxes) {
    double e = 0;
    for (int k = 0; k < D; ++k) {
      lo[k] = std::min(lo[k], b[k]);
      hi[k] = std::max(hi[k], b[D + k]);
      e = std::max(e, b[D + k] - b[k]);
    }
    extents.push_back(e);
  }
  std::nth_element(extents.begin(), extents.begin() + n / 2, extents.end());
  double cell = 2 * extents[n / 2];
  double span = 0;
  for (int k = 0; k < D; ++k) span = std::max(span, hi[k] - lo[k]);
  constexpr double MAX_CELLS = 1000;  // per axis; keys pack 16 bits per axis
  if (!(cell > span / MAX_CELLS)) cell = span / MAX_CELLS;
  if (!(cell > 0)) cell = 1;
  auto cell_of = [&](double v, int k) {
    return uint64_t(std::clamp(std::floor((v - lo[k]) / cell), 0.0, MAX_CELLS + 1));
  };
  struct Entry {
    uint64_t key;
    uint32_t item;
  };
  std::vector<Entry> entries;
  entries.reserve(n * 2);
  for (uint32_t i = 0; i < n; ++i) {
    std::array<uint64_t, D> c0, c1, c;
    for (int k = 0; k < D; ++k) {
      c0[k] = cell_of(boxes[i][k], k);
      c1[k] = cell_of(boxes[i][D + k], k);
    }
    c = c0;
    for (;;) {
      uint64_t key = 0;
      for (int k = 0; k < D; ++k) key = (key << 16) | c[k];
      entries.push_back({key, i});
      int k = 0;
      for (; k < D; ++k) {
        if (++c[k] <= c1[k]) break;
        c[k] = c0[k];
      }
      if (k == D) break;
    }
  }
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.key < b.key || (a.key == b.key && a.item < b.item); });
  for (size_t s = 0; s < entries.size();) {
    size_t e = s;
    while (e < entries.size() && entries[e].key == entries[s].key) ++e;
    for (size_t p = s; p < e; ++p)
      for (size_t q = p + 1; q < e; ++q) {
        const auto& A = boxes[entries[p].item];
        const auto& B = boxes[entries[q].item];
        bool overlap = true;
        uint64_t owner = 0;
        for (int k = 0; k < D && overlap; ++k) {
          overlap = A[k] <= B[D + k] && B[k] <= A[D + k];
          owner = (owner << 16) | cell_of(std::max(A[k], B[k]), k);
        }
        if (overlap && owner == entries[s].key) pair(entries[p].item, entries[q].item);
      }
    s = e;
  }
}

bool share_vertex(const glm::u32vec3& a, const glm::u32vec3& b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) return true;
  return false;
}

// Shadow curves: triangle-triangle segments in 3D

// An end of an intersection segment: where mesh edge (lo, hi) crosses triangle `face`.
// The next segment along the curve has the same end (the other triangle on that edge
// against the same face), which is how segments chain without comparing positions.
struct EndKey {
  uint32_t lo, hi, face;
  bool operator==(const EndKey& o) const { return lo == o.lo && hi == o.hi && face == o.face; }
};
struct EndKeyHash {
  size_t operator()(const EndKey& k) const {
    uint64_t h = (uint64_t(k.lo) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(k.hi) * 0xC2B2AE3D27D4EB4Full) ^
                 (uint64_t(k.face) * 0x165667B19E3779F9ull);
    return size_t(h ^ (h >> 29));
  }
};

struct EndPoint {
  dvec3 p;
  double w_a, w_b;  // depth of sheet a and sheet b at p
  EndKey key;
};

struct Segment {
  uint32_t face_a, face_b;
  EndPoint end[2];
};

struct Shadow {
  std::vector<dvec3> p;
  std::vector<double> w;
};

// Barycentric interpolation of w over triangle t at a point x on its plane.
double depth_at(const Shadow& sh, const glm::u32vec3& t, const dvec3& x) {
  const dvec3 a = sh.p[t.x], e1 = sh.p[t.y] - a, e2 = sh.p[t.z] - a, r = x - a;
  const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
  const double r1 = glm::dot(r, e1), r2 = glm::dot(r, e2), den = d11 * d22 - d12 * d12;
  if (!(std::abs(den) > 0)) return (sh.w[t.x] + sh.w[t.y] + sh.w[t.z]) / 3;
  const double s = (d22 * r1 - d12 * r2) / den, u = (d11 * r2 - d12 * r1) / den;
  return sh.w[t.x] + s * (sh.w[t.y] - sh.w[t.x]) + u * (sh.w[t.z] - sh.w[t.x]);
}

struct PlaneOf {
  dvec3 n, a;  // normal (unnormalised) and a point
  bool ok;
};

// Signed side of vertex v against a plane, with 0 treated as positive (a symbolic
// perturbation), so an edge straddles a plane the same way in every pair it is in.
double side(const PlaneOf& pl, const dvec3& v) { return glm::dot(pl.n, v - pl.a); }
bool positive(double d) { return d >= 0; }

// The crossings of triangle t's edges with the plane: exactly two when it straddles.
// Computed from the edge in canonical order (lower vertex index first) so that the two
// triangles sharing an edge produce bit-identical points.
int crossings(const Shadow& sh, const glm::u32vec3& t, const PlaneOf& pl, uint32_t other_face, EndPoint out[2],
              double out_w[2]) {
  double d[3];
  for (int i = 0; i < 3; ++i) d[i] = side(pl, sh.p[t[i]]);
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    uint32_t va = t[i], vb = t[(i + 1) % 3];
    double da = d[i], db = d[(i + 1) % 3];
    if (positive(da) == positive(db)) continue;
    if (va > vb) {
      std::swap(va, vb);
      std::swap(da, db);
    }
    const double s = da / (da - db);
    if (n == 2) return 3;  // cannot happen with a consistent sign rule
    out[n].p = sh.p[va] + s * (sh.p[vb] - sh.p[va]);
    out_w[n] = sh.w[va] + s * (sh.w[vb] - sh.w[va]);
    out[n].key = {va, vb, other_face};
    ++n;
  }
  return n;
}

PlaneOf plane_of(const Shadow& sh, const glm::u32vec3& t) {
  const dvec3 a = sh.p[t.x];
  const dvec3 n = glm::cross(sh.p[t.y] - a, sh.p[t.z] - a);
  const double l1 = glm::length(sh.p[t.y] - a), l2 = glm::length(sh.p[t.z] - a);
  return {n, a, glm::length(n) > 1e-12 * l1 * l2};
}

// The intersection segment of two shadow triangles, if any (transverse case only).
bool triangle_segment(const Shadow& sh, const std::vector<glm::u32vec3>& tris, const std::vector<PlaneOf>& planes,
                      uint32_t fa, uint32_t fb, Segment* seg) {
  const PlaneOf &pa = planes[fa], &pb = planes[fb];
  if (!pa.ok || !pb.ok) return false;
  const glm::u32vec3 &ta = tris[fa], &tb = tris[fb];
  // Quick rejection: all of one triangle on one side of the other's plane.
  EndPoint ea[2], eb[2];
  double wa[2], wb[2];
  if (crossings(sh, ta, pb, fb, ea, wa) != 2) return false;
  if (crossings(sh, tb, pa, fa, eb, wb) != 2) return false;
  const dvec3 dir = glm::cross(pa.n, pb.n);
  if (!(glm::dot(dir, dir) > 1e-24 * glm::dot(pa.n, pa.n) * glm::dot(pb.n, pb.n))) return false;  // coplanar
  double ta_[2] = {glm::dot(ea[0].p, dir), glm::dot(ea[1].p, dir)};
  double tb_[2] = {glm::dot(eb[0].p, dir), glm::dot(eb[1].p, dir)};
  if (ta_[0] > ta_[1]) {
    std::swap(ta_[0], ta_[1]);
    std::swap(ea[0], ea[1]);
    std::swap(wa[0], wa[1]);
  }
  if (tb_[0] > tb_[1]) {
    std::swap(tb_[0], tb_[1]);
    std::swap(eb[0], eb[1]);
    std::swap(wb[0], wb[1]);
  }
  const double lo = std::max(ta_[0], tb_[0]), hi = std::min(ta_[1], tb_[1]);
  if (!(lo < hi)) return false;
  seg->face_a = fa;
  seg->face_b = fb;
  // Each end comes from the triangle whose interval ends first; its w on that triangle is
  // the edge interpolation, on the other the barycentric one.
  if (ta_[0] >= tb_[0]) {
    seg->end[0] = ea[0];
    seg->end[0].w_a = wa[0];
    seg->end[0].w_b = depth_at(sh, tb, ea[0].p);
  } else {
    seg->end[0] = eb[0];
    seg->end[0].w_b = wb[0];
    seg->end[0].w_a = depth_at(sh, ta, eb[0].p);
  }
  if (ta_[1] <= tb_[1]) {
    seg->end[1] = ea[1];
    seg->end[1].w_a = wa[1];
    seg->end[1].w_b = depth_at(sh, tb, ea[1].p);
  } else {
    seg->end[1] = eb[1];
    seg->end[1].w_b = wb[1];
    seg->end[1].w_a = depth_at(sh, ta, eb[1].p);
  }
  return true;
}

// Shadow curves: chaining

void append_point(ShadowCurve& c, const EndPoint& e) {
  c.points.push_back(e.p);
  c.near_w.push_back(std::max(e.w_a, e.w_b));
  c.far_w.push_back(std::min(e.w_a, e.w_b));
}

void append_segment_faces(ShadowCurve& c, const Segment& s) {
  // Nearer = larger w (the 4D eye is at +w), judged at the segment's midpoint.
  const double wa = s.end[0].w_a + s.end[1].w_a, wb = s.end[0].w_b + s.end[1].w_b;
  c.near_face.push_back(wa >= wb ? s.face_a : s.face_b);
  c.far_face.push_back(wa >= wb ? s.face_b : s.face_a);
}

std::vector<ShadowCurve> chain(const std::vector<Segment>& segs, double weld) {
  // Each end's partner: the other segment end with the same key, else (a vertex hit
  // exactly, numerical ties) the nearest unpaired end within the weld distance.
  const size_t ne = segs.size() * 2;
  std::vector<int64_t> partner(ne, -1);
  std::unordered_map<EndKey, uint32_t, EndKeyHash> first;
  first.reserve(ne);
  for (uint32_t e = 0; e < ne; ++e) {
    const EndKey& k = segs[e / 2].end[e % 2].key;
    auto [it, fresh] = first.try_emplace(k, e);
    if (!fresh && partner[it->second] < 0) {
      partner[it->second] = e;
      partner[e] = it->second;
    }
  }
  {
    // Weld the loose ends by position: a hash grid with cell = weld distance.
    std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
    const double cell = weld > 0 ? weld : 1e-300;
    auto key_of = [&](const dvec3& p, int dx, int dy, int dz) {
      const int64_t x = int64_t(std::floor(p.x / cell)) + dx, y = int64_t(std::floor(p.y / cell)) + dy,
                    z = int64_t(std::floor(p.z / cell)) + dz;
      return uint64_t(x * 73856093) ^ uint64_t(y * 19349663) ^ uint64_t(z * 83492791);
    };
    for (uint32_t e = 0; e < ne; ++e)
      if (partner[e] < 0) grid[key_of(segs[e / 2].end[e % 2].p, 0, 0, 0)].push_back(e);
    for (uint32_t e = 0; e < ne; ++e) {
      if (partner[e] >= 0) continue;
      const dvec3 p = segs[e / 2].end[e % 2].p;
      int64_t best = -1;
      double best_d = weld;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find(key_of(p, dx, dy, dz));
            if (it == grid.end()) continue;
            for (uint32_t o : it->second) {
              if (o == e || o / 2 == e / 2 || partner[o] >= 0) continue;
              const double d = glm::length(segs[o / 2].end[o % 2].p - p);
              if (d <= best_d) {
                best_d = d;
                best = o;
              }
            }
          }
      if (best >= 0) {
        partner[e] = best;
        partner[best] = e;
      }
    }
  }
  std::vector<char> used(segs.size(), 0);
  std::vector<ShadowCurve> curves;
  // Walks from end `e` of segment e/2 out through its other end, appending as it goes.
  auto walk = [&](ShadowCurve& c, uint32_t start_end) {
    uint32_t e = start_end;
    for (;;) {
      const Segment& s = segs[e / 2];
      used[e / 2] = 1;
      append_segment_faces(c, s);
      const uint32_t out = e ^ 1u;
      const int64_t nxt = partner[out];
      if (nxt < 0) {
        append_point(c, s.end[out % 2]);
        return false;  // open end
      }
      if (used[nxt / 2]) return true;  // back at the start: closed
      append_point(c, s.end[out % 2]);
      e = uint32_t(nxt);
    }
  };
  // Open curves first, from their loose ends, so each is walked whole.
  for (uint32_t e = 0; e < ne; ++e) {
    if (partner[e] >= 0 || used[e / 2]) continue;
    ShadowCurve c;
    append_point(c, segs[e / 2].end[e % 2]);
    walk(c, e);
    curves.push_back(std::move(c));
  }
  for (uint32_t s = 0; s < segs.size(); ++s) {
    if (used[s]) continue;
    ShadowCurve c;
    append_point(c, segs[s].end[0]);
    c.closed = walk(c, 2 * s);
    curves.push_back(std::move(c));
  }
  return curves;
}

std::vector<ShadowCurve> shadow_self_intersections(const Surface& s, const View4& view, const ShadowOptions& options = {}) {
  Shadow sh;
  sh.p.reserve(s.positions.size());
  sh.w.reserve(s.positions.size());
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const dvec4& q : s.positions) {
    const ShadowPoint sp = project(view, q);
    sh.p.push_back(sp.position);
    sh.w.push_back(sp.w);
    lo = glm::min(lo, sp.position);
    hi = glm::max(hi, sp.position);
  }
  std::vector<glm::u32vec3> tris;
  tris.reserve(s.triangles.size());
  for (const glm::u32vec3& t : s.triangles)
    if (t.x < sh.p.size() && t.y < sh.p.size() && t.z < sh.p.size()) tris.push_back(t);
  std::vector<PlaneOf> planes(tris.size());
  std::vector<std::array<double, 6>> boxes(tris.size());
  for (size_t i = 0; i < tris.size(); ++i) {
    planes[i] = plane_of(sh, tris[i]);
    const dvec3 &a = sh.p[tris[i].x], &b = sh.p[tris[i].y], &c = sh.p[tris[i].z];
    const dvec3 mn = glm::min(a, glm::min(b, c)), mx = glm::max(a, glm::max(b, c));
    boxes[i] = {mn.x, mn.y, mn.z, mx.x, mx.y, mx.z};
  }
  std::vector<Segment> segs;
  overlapping_boxes<3>(boxes, [&](uint32_t i, uint32_t j) {
    if (share_vertex(tris[i], tris[j])) return;
    Segment seg;
    if (triangle_segment(sh, tris, planes, i, j, &seg)) segs.push_back(seg);
  });
  // Map back to the surface's face indices (tris skipped none unless indices were bad).
  if (tris.size() != s.triangles.size()) {
    std::vector<uint32_t> face_of;
    for (uint32_t f = 0; f < s.triangles.size(); ++f) {
      const glm::u32vec3 t = s.triangles[f];
      if (t.x < sh.p.size() && t.y < sh.p.size() && t.z < sh.p.size()) face_of.push_back(f);
    }
    for (Segment& g : segs) {
      g.face_a = face_of[g.face_a];
      g.face_b = face_of[g.face_b];
    }
  }
  const double diag = sh.p.empty() ? 0 : glm::length(hi - lo);
  const double weld = options.weld_tolerance >= 0 ? options.weld_tolerance : 1e-9 * diag;
  return chain(segs, weld);
}

}  // namespace reference_v1

// [SECTION] Triangle-triangle and the embedding check

// Triangle A in the xy-plane (z = w = 0); B in the zw-plane through the origin: they
// meet transversally at one interior point of both, the generic case in R^4.
const dvec4 A0{-1, -1, 0, 0}, A1{2, -1, 0, 0}, A2{-1, 2, 0, 0};
const dvec4 B0{0, 0, -1, -1}, B1{0, 0, 2, -1}, B2{0, 0, -1, 2};

TEST(triangles_intersect_r4, transverse_triangles_meet_in_a_point) {
  EXPECT_TRUE(triangles_intersect_r4(A0, A1, A2, B0, B1, B2, 1e-12));
  EXPECT_NEAR(triangle_distance_r4(A0, A1, A2, B0, B1, B2), 0.0, 1e-12);
}

TEST(triangles_intersect_r4, triangles_apart_in_w_do_not_meet_and_distance_is_the_gap) {
  // A copy of A moved in w: the xyz-shadows coincide, the 4D distance is the shift.
  const dvec4 dw{0, 0, 0, 0.3};
  EXPECT_FALSE(triangles_intersect_r4(A0, A1, A2, A0 + dw, A1 + dw, A2 + dw, 1e-9));
  EXPECT_NEAR(triangle_distance_r4(A0, A1, A2, A0 + dw, A1 + dw, A2 + dw), 0.3, 1e-12);  // coplanar-parallel case
  const dvec4 dx{5, 0, 0, 0};
  EXPECT_FALSE(triangles_intersect_r4(A0, A1, A2, B0 + dx, B1 + dx, B2 + dx, 1e-9));
  // B+dx is {(5, 0, z, w)}, z, w in B's triangle (which holds z = w = 0); the nearest
  // point of A to (5, 0) in the xy-plane is its vertex (2, -1): distance sqrt(10).
  EXPECT_NEAR(triangle_distance_r4(A0, A1, A2, B0 + dx, B1 + dx, B2 + dx), std::sqrt(10.0), 1e-12);
}

TEST(triangles_intersect_r4, coplanar_overlapping_and_edge_touching_triangles_meet) {
  const dvec4 s{0.5, 0.5, 0, 0};
  EXPECT_TRUE(triangles_intersect_r4(A0, A1, A2, A0 + s, A1 + s, A2 + s, 1e-12));
  // Touching at a vertex against an interior point (degenerate: the planes share a line).
  const dvec4 c{0, 0, 0, 0};
  EXPECT_TRUE(triangles_intersect_r4(A0, A1, A2, c, dvec4{0, 0, 1, 0}, dvec4{0, 0, 0, 1}, 1e-12));
  EXPECT_FALSE(triangles_intersect_r4(A0, A1, A2, c + dvec4{0, 0, 1e-3, 0}, dvec4{0, 0, 1, 0}, dvec4{0, 0, 0, 1}, 1e-9));
}

// Two disjoint triangles as one surface.
Surface two_triangles(const dvec4& a0, const dvec4& a1, const dvec4& a2, const dvec4& b0, const dvec4& b1,
                      const dvec4& b2) {
  Surface s;
  s.positions = {a0, a1, a2, b0, b1, b2};
  s.triangles = {{0, 1, 2}, {3, 4, 5}};
  return s;
}

TEST(check_embedded_r4, reports_the_crossing_pair_and_passes_the_disjoint_one) {
  const EmbeddingCheck bad = check_embedded_r4(two_triangles(A0, A1, A2, B0, B1, B2));
  EXPECT_FALSE(bad.embedded);
  ASSERT_EQ(bad.pairs.size(), 1u);
  EXPECT_EQ(bad.pairs[0].face_a, 0u);
  EXPECT_EQ(bad.pairs[0].face_b, 1u);
  EXPECT_NE(bad.problem.find("triangle 0"), std::string::npos) << bad.problem;
  const dvec4 dw{0, 0, 0, 0.5};
  const EmbeddingCheck good = check_embedded_r4(two_triangles(A0, A1, A2, A0 + dw, A1 + dw, A2 + dw));
  EXPECT_TRUE(good.embedded) << good.problem;
  EXPECT_EQ(good.intersecting_pairs, 0u);
}

TEST(check_embedded_r4, adjacent_triangles_are_not_intersections_and_parts_are_checked_against_each_other) {
  Surface fan;
  fan.positions = {{0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {-1, 0, 0, 0}};
  fan.triangles = {{0, 1, 2}, {0, 2, 3}};
  EXPECT_TRUE(check_embedded_r4(fan).embedded);
  Surface other = fan;
  for (auto& p : other.positions) p += dvec4{0.1, 0.1, 0, 0};  // overlaps fan in its plane
  const EmbeddingCheck two = check_embedded_r4(std::vector<Surface>{fan, other});
  EXPECT_FALSE(two.embedded);
  ASSERT_FALSE(two.pairs.empty());
  EXPECT_EQ(two.pairs[0].part_a, 0u);
  EXPECT_EQ(two.pairs[0].part_b, 1u);
  for (auto& p : other.positions) p.w = 0.01;  // now apart in w
  EXPECT_TRUE(check_embedded_r4(std::vector<Surface>{fan, other}).embedded);
}

TEST(check_embedded_r4, bad_indices_are_reported_not_read) {
  Surface s = two_triangles(A0, A1, A2, B0, B1, B2);
  s.triangles.push_back({0, 1, 99});
  const EmbeddingCheck c = check_embedded_r4(s);
  EXPECT_FALSE(c.embedded);
  EXPECT_NE(c.problem.find("triangle 2"), std::string::npos) << c.problem;
}

// [SECTION] Shadow curves

// A: the unit square in the xy-plane at w = 0. B: a square in the xz-plane (y = 0.5)
// at w = 1. Their shadows cross along the segment x in [0,1], y = 0.5, z = 0, but
// they are 1 apart in w: an illusory intersection, with B nearer (larger w).
Surface crossing_squares(double w_b) {
  Surface s;
  s.positions = {{-0.5, -0.5, 0, 0}, {1.5, -0.5, 0, 0}, {1.5, 1.5, 0, 0}, {-0.5, 1.5, 0, 0},
                 {0, 0.5, -1, w_b},  {1, 0.5, -1, w_b},  {1, 0.5, 1, w_b},  {0, 0.5, 1, w_b}};
  s.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 5, 6}, {4, 6, 7}};
  return s;
}

TEST(shadow_self_intersections, a_crossing_apart_in_w_gives_one_labelled_curve_and_passes_the_r4_check) {
  const Surface s = crossing_squares(1.0);
  EXPECT_TRUE(check_embedded_r4(s).embedded);
  const auto curves = shadow_self_intersections(s, View4{});
  ASSERT_EQ(curves.size(), 1u);
  const ShadowCurve& c = curves[0];
  EXPECT_FALSE(c.closed);
  ASSERT_GE(c.points.size(), 2u);
  ASSERT_EQ(c.near_face.size(), c.points.size() - 1);
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (size_t i = 0; i < c.points.size(); ++i) {
    EXPECT_NEAR(c.points[i].y, 0.5, 1e-12);
    EXPECT_NEAR(c.points[i].z, 0.0, 1e-12);
    lo = std::min(lo, c.points[i].x);
    hi = std::max(hi, c.points[i].x);
    EXPECT_NEAR(c.near_w[i], 1.0, 1e-12);
    EXPECT_NEAR(c.far_w[i], 0.0, 1e-12);
  }
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  for (size_t k = 0; k < c.near_face.size(); ++k) {
    EXPECT_GE(c.near_face[k], 2u);  // B's triangles (larger w) are nearer
    EXPECT_LT(c.far_face[k], 2u);
  }
  EXPECT_NEAR(c.min_depth_gap(), 1.0, 1e-12);
  // The same squares at w_b = -1: labels swap, B is now farther.
  const auto swapped = shadow_self_intersections(crossing_squares(-1.0), View4{});
  ASSERT_EQ(swapped.size(), 1u);
  for (size_t k = 0; k < swapped[0].near_face.size(); ++k) EXPECT_LT(swapped[0].near_face[k], 2u);
  // At w_b = 0 they really meet: the R^4 check fails and the curve's depth gap is 0.
  const Surface meet = crossing_squares(0.0);
  EXPECT_FALSE(check_embedded_r4(meet).embedded);
  const auto met = shadow_self_intersections(meet, View4{});
  ASSERT_EQ(met.size(), 1u);
  EXPECT_NEAR(met[0].min_depth_gap(), 0.0, 1e-12);
}

TEST(shadow_self_intersections, a_view_that_separates_the_shadows_gives_no_curve) {
  // Rotating by 90 degrees in the YW plane swaps y and w (up to sign): B's shadow moves to
  // y = -1 while A's collapses into the plane y = 0 with zero area: nothing crosses.
  View4 v;
  v.rotation = plane_rotation(Plane::YW, PI / 2);
  EXPECT_TRUE(shadow_self_intersections(crossing_squares(1.0), v).empty());
}

// A Clifford torus grid (the flat_torus plugin's mesh), n by n.
Surface clifford(uint32_t n) {
  Surface s;
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      const double u = 2 * PI * i / n, v = 2 * PI * j / n;
      s.positions.push_back({std::cos(u), std::sin(u), std::cos(v), std::sin(v)});
    }
  auto at = [&](uint32_t i, uint32_t j) { return (j % n) * n + (i % n); };
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      s.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return s;
}

TEST(shadow_self_intersections, clifford_torus_shadow_curves_are_illusory_away_from_branch_points) {
  // Under a generic rotation the shadow of the flat torus self-intersects (thesis 6.2.3.3)
  // though the torus is embedded. A generic projection R^4 -> R^3 of a surface has
  // isolated branch points (Whitney umbrellas) where a double curve ends and its two
  // sheets merge (gap -> 0); elsewhere the sheets are apart in w.
  const Surface s = clifford(40);
  EXPECT_TRUE(check_embedded_r4(s).embedded);
  View4 v;
  v.rotation = so4_from_angles({0.3, 0.2, 0.1, 0.7, 0.4, 0.2});
  const auto curves = shadow_self_intersections(s, v);
  ASSERT_FALSE(curves.empty());
  for (const ShadowCurve& c : curves) {
    ASSERT_GE(c.points.size(), 2u);
    EXPECT_EQ(c.near_face.size(), c.closed ? c.points.size() : c.points.size() - 1);
    EXPECT_EQ(c.near_w.size(), c.points.size());
    const size_t n = c.points.size(), from = c.closed ? 0 : n / 4, to = c.closed ? n : n - n / 4;
    for (size_t i = from; i < to; ++i) EXPECT_GT(c.near_w[i] - c.far_w[i], 1e-3) << i << " of " << n;
    // Consecutive points are near each other: the chain follows the curve.
    for (size_t i = 0; i + 1 < n; ++i) EXPECT_LT(glm::length(c.points[i + 1] - c.points[i]), 0.3);
  }
}

TEST(shadow_self_intersections, timing_scales_to_large_meshes) {
  // 2.8k triangles in a few ms, 100k in well under a second (Release; generous here for
  // Debug and sanitizer builds).
  const Surface big = clifford(224);  // 100352 triangles
  View4 v;
  v.rotation = so4_from_angles({0.3, 0.2, 0.1, 0.7, 0.4, 0.2});
  const auto t0 = std::chrono::steady_clock::now();
  const auto curves = shadow_self_intersections(big, v);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(curves.empty());
  EXPECT_LT(ms, 20000.0);
  RecordProperty("shadow_100k_ms", std::to_string(ms));
  std::printf("shadow_self_intersections on %zu triangles: %.1f ms, %zu curves\n", big.triangles.size(), ms,
              curves.size());
}

// [SECTION] Optimised against reference

// One segment of a curve, direction-free: its ends in lexicographic order with their
// depths, and the faces of its two sheets. A pair of faces gives at most one segment, so
// (near, far) names it.
struct SegmentRecord {
  glm::dvec3 p0, p1;
  double near0, far0, near1, far1;
  uint32_t near_face, far_face;
};

std::map<std::pair<uint32_t, uint32_t>, SegmentRecord> segments_of(const std::vector<ShadowCurve>& curves,
                                                                   size_t* duplicates) {
  std::map<std::pair<uint32_t, uint32_t>, SegmentRecord> out;
  *duplicates = 0;
  for (const ShadowCurve& c : curves) {
    const size_t n = c.points.size();
    for (size_t k = 0; k < c.near_face.size(); ++k) {
      const size_t i0 = k, i1 = (k + 1) % n;
      SegmentRecord r{c.points[i0], c.points[i1], c.near_w[i0], c.far_w[i0], c.near_w[i1], c.far_w[i1],
                      c.near_face[k], c.far_face[k]};
      if (std::tie(r.p1.x, r.p1.y, r.p1.z) < std::tie(r.p0.x, r.p0.y, r.p0.z)) {
        std::swap(r.p0, r.p1);
        std::swap(r.near0, r.near1);
        std::swap(r.far0, r.far1);
      }
      const auto key = std::minmax(r.near_face, r.far_face);
      if (!out.emplace(std::make_pair(key.first, key.second), r).second) ++*duplicates;
    }
  }
  return out;
}

// The optimised curves are the reference's: the same number of curves, closed ones and
// points per curve, and the same segments with the same ends (to tol), depths and labels;
// only the order of the curves and where a closed one starts may differ.
void expect_same_curves(const std::vector<ShadowCurve>& got, const std::vector<ShadowCurve>& want, double tol,
                        const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(got.size(), want.size());
  auto shape = [](const std::vector<ShadowCurve>& cs) {
    std::vector<std::pair<size_t, bool>> v;
    for (const ShadowCurve& c : cs) v.push_back({c.points.size(), c.closed});
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(shape(got), shape(want));
  size_t dup_got = 0, dup_want = 0;
  const auto g = segments_of(got, &dup_got), w = segments_of(want, &dup_want);
  EXPECT_EQ(dup_got, 0u);
  EXPECT_EQ(dup_want, 0u);
  ASSERT_EQ(g.size(), w.size());
  for (const auto& [key, ws] : w) {
    const auto it = g.find(key);
    ASSERT_NE(it, g.end()) << "faces " << key.first << ", " << key.second << " missing";
    const SegmentRecord& gs = it->second;
    EXPECT_EQ(gs.near_face, ws.near_face);
    EXPECT_EQ(gs.far_face, ws.far_face);
    EXPECT_LT(glm::length(gs.p0 - ws.p0), tol);
    EXPECT_LT(glm::length(gs.p1 - ws.p1), tol);
    EXPECT_NEAR(gs.near0, ws.near0, tol);
    EXPECT_NEAR(gs.far0, ws.far0, tol);
    EXPECT_NEAR(gs.near1, ws.near1, tol);
    EXPECT_NEAR(gs.far1, ws.far1, tol);
  }
}

// The Clifford torus with its vertices pushed about in all four coordinates by a fixed
// pseudo-random amount, so no symmetry of the grid hides a missed pair.
Surface wobbly_clifford(uint32_t n, double amount) {
  Surface s = clifford(n);
  for (size_t i = 0; i < s.positions.size(); ++i) {
    const double t = double(i);
    s.positions[i] += amount * dvec4{std::sin(12.9898 * t), std::sin(78.233 * t + 1), std::sin(37.719 * t + 2),
                                     std::sin(4.581 * t + 3)};
  }
  return s;
}

std::vector<View4> test_views() {
  std::vector<View4> views;
  for (const auto& a : {std::array<double, 6>{0.3, 0.2, 0.1, 0.7, 0.4, 0.2}, std::array<double, 6>{1.1, -0.4, 0.9, 0.2, -1.3, 0.6},
                        std::array<double, 6>{-0.2, 0.8, 0.5, -0.9, 0.3, 1.4}}) {
    View4 v;
    v.rotation = so4_from_angles(a);
    views.push_back(v);
    v.projection = Projection::Perspective;
    v.eye_distance = 3.0;
    views.push_back(v);
  }
  return views;
}

TEST(shadow_self_intersections, finds_the_same_curves_and_labels_as_the_reference_implementation) {
  // 3200 and 7200 triangles: above the threshold where the pair tests go to threads.
  const std::vector<std::pair<std::string, Surface>> surfaces = {
      {"clifford(40)", clifford(40)}, {"wobbly_clifford(60)", wobbly_clifford(60, 0.01)},
      {"crossing_squares", crossing_squares(1.0)}};
  size_t total_segments = 0;
  for (const auto& [name, s] : surfaces) {
    const std::vector<View4> views = test_views();
    for (size_t vi = 0; vi < views.size(); ++vi) {
      const auto want = reference_v1::shadow_self_intersections(s, views[vi]);
      for (unsigned threads : {1u, 2u, 3u}) {
        ShadowOptions o;
        o.threads = threads;
        const auto got = shadow_self_intersections(s, views[vi], o);
        expect_same_curves(got, want, 1e-12,
                           name + " view " + std::to_string(vi) + " threads " + std::to_string(threads));
        for (const ShadowCurve& c : got) total_segments += c.near_face.size();
      }
    }
  }
  EXPECT_GT(total_segments, 1000u);  // the comparison saw real curves, not empty sets
}

TEST(shadow_self_intersections, result_does_not_depend_on_the_thread_count) {
  // Bit for bit: the segments are put in a canonical order before chaining.
  const Surface s = wobbly_clifford(60, 0.01);
  const View4 v = test_views()[1];
  ShadowOptions one, four;
  one.threads = 1;
  four.threads = 4;
  const auto a = shadow_self_intersections(s, v, one), b = shadow_self_intersections(s, v, four);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].closed, b[i].closed);
    ASSERT_EQ(a[i].points.size(), b[i].points.size());
    for (size_t k = 0; k < a[i].points.size(); ++k) {
      EXPECT_EQ(a[i].points[k], b[i].points[k]);
      EXPECT_EQ(a[i].near_w[k], b[i].near_w[k]);
      EXPECT_EQ(a[i].far_w[k], b[i].far_w[k]);
    }
    EXPECT_EQ(a[i].near_face, b[i].near_face);
    EXPECT_EQ(a[i].far_face, b[i].far_face);
  }
}

TEST(shadow_self_intersections, a_raised_cancel_flag_abandons_the_work_and_a_lowered_one_changes_nothing) {
  // The background worker raises it when its frame's exchange goes (exit, SIGTERM), so a
  // shutdown never waits for a job nobody will read.
  const Surface s = wobbly_clifford(60, 0.01);
  const View4 v = test_views()[1];
  std::atomic<bool> cancel{false};
  ShadowOptions plain, watched;
  watched.cancel = &cancel;
  for (unsigned threads : {1u, 4u}) {
    plain.threads = watched.threads = threads;
    const auto a = shadow_self_intersections(s, v, plain), b = shadow_self_intersections(s, v, watched);
    ASSERT_FALSE(a.empty());
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].points, b[i].points);
    cancel = true;
    EXPECT_TRUE(shadow_self_intersections(s, v, watched).empty()) << threads << " threads";
    cancel = false;
  }
}

TEST(shadow_self_intersections, result_does_not_depend_on_the_lane_width) {
  // The 4-lane box tests (CPUs without AVX2) find exactly what the 8-lane ones do.
  const Surface s = wobbly_clifford(60, 0.01);
  for (const View4& v : test_views()) {
    ShadowOptions narrow;
    narrow.wide_lanes = false;
    const auto a = shadow_self_intersections(s, v), b = shadow_self_intersections(s, v, narrow);
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].points, b[i].points);
      EXPECT_EQ(a[i].near_face, b[i].near_face);
      EXPECT_EQ(a[i].far_face, b[i].far_face);
    }
  }
}

TEST(shadow_self_intersections, skipped_bad_triangles_keep_the_surface_face_numbers) {
  // A triangle naming a missing vertex is skipped; the faces after it keep their indices.
  Surface s = clifford(40);
  s.triangles.insert(s.triangles.begin() + 100, glm::u32vec3{0, 1, 999999});
  const View4 v = test_views()[0];
  expect_same_curves(shadow_self_intersections(s, v), reference_v1::shadow_self_intersections(s, v), 1e-12,
                     "bad triangle");
}

TEST(shadow_self_intersections, non_finite_vertices_meet_nothing_and_leave_the_rest_alone) {
  // A perspective view can send a vertex to infinity (w = eye distance) and a broken file
  // can hold NaN: their triangles must not end the grid's sweeps early or read past them.
  Surface clean = clifford(40);
  Surface s = clean;
  const uint32_t inf_v = uint32_t(s.positions.size()), nan_v = inf_v + 1;
  s.positions.push_back({HUGE_VAL, 0.0, 0.0, 0.0});
  s.positions.push_back({std::nan(""), 0.0, 0.0, 0.0});
  // Appended after every real face, so the face numbers of the clean surface still hold.
  s.triangles.push_back({0, 1, inf_v});
  s.triangles.push_back({2, 3, nan_v});
  s.triangles.push_back({inf_v, nan_v, 5});
  for (const View4& v : test_views())
    expect_same_curves(shadow_self_intersections(s, v), shadow_self_intersections(clean, v), 1e-12, "non-finite");
}

}  // namespace
}  // namespace sb::core
