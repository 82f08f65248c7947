// The shadow index answers like brute force under any view (orthographic and perspective),
// and its adjacency is the mesh's.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include <core/clifford_torus.h>
#include <core/shadow_index.h>

#include "plugin_geometry.h"

namespace sb::test {
namespace {

core::IndexHit brute(const core::Surface& s, const core::QueryView& v, const double* p) {
  core::IndexHit best;
  best.distance = 1e300;
  for (uint32_t f = 0; f < s.triangles.size(); ++f) {
    core::IndexHit h = core::triangle_hit(s, f, v, p);
    if (h.distance < best.distance) best = h;
  }
  return best;
}

TEST(shadow_index, closest_point_equals_brute_force_under_random_views_within_1e_12) {
  auto s = spun_trefoil();
  const core::SurfaceIndex idx = core::build_surface_index(*s);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int view = 0; view < 8; ++view) {
    core::View4 v4;
    v4.rotation = random_rotation(rng);
    if (view % 2) v4.projection = core::Projection::Perspective, v4.eye_distance = 3.0;
    const core::QueryView qv = core::make_query_view(v4);
    for (int k = 0; k < 40; ++k) {
      const double p[3] = {u(rng), u(rng), u(rng)};
      const core::IndexHit b = brute(*s, qv, p);
      core::IndexHit h;
      ASSERT_TRUE(core::surface_closest(*s, idx, qv, p, 1e9, &h));
      EXPECT_NEAR(h.distance, b.distance, 1e-12) << "view " << view << " point " << k;
      // Within a radius: the same count as brute force.
      uint32_t n_brute = 0;
      const double r = b.distance + 0.1;
      for (uint32_t f = 0; f < s->triangles.size(); ++f) n_brute += core::triangle_hit(*s, f, qv, p).distance <= r;
      EXPECT_EQ(core::surface_within(*s, idx, qv, p, r, nullptr, nullptr), n_brute);
    }
  }
}

// points_within culls orthographic nodes in float with a rounding margin: it must never
// drop a hit, also far from the origin and at small radii, where float error is largest
// relative to the radius. Every triangle within r (brute force, in double) is found.
TEST(shadow_index, within_finds_every_hit_of_brute_force_on_a_far_offset_surface_at_small_radii) {
  auto base = spun_trefoil(10, 30);
  core::Surface s = *base;
  for (auto& p : s.positions) p = p * 3.0 + glm::dvec4(4000.0, -2500.0, 1000.0, 500.0);
  const core::SurfaceIndex idx = core::build_surface_index(s);
  std::mt19937 rng(11);
  std::uniform_int_distribution<uint32_t> tri(0, uint32_t(s.triangles.size() - 1));
  std::uniform_real_distribution<double> b(0.0, 1.0);
  size_t queries_with_hits = 0;
  for (int view = 0; view < 6; ++view) {
    core::View4 v4;
    v4.rotation = random_rotation(rng);
    const core::QueryView qv = core::make_query_view(v4);
    for (int k = 0; k < 60; ++k) {
      // A point on a triangle's shadow (every other one a vertex), then a radius from 1e-6 to 0.3 su.
      const auto& t = s.triangles[tri(rng)];
      double u = b(rng), w = b(rng);
      if (u + w > 1) u = 1 - u, w = 1 - w;
      if (k % 2 == 0) u = 0, w = 0;  // a vertex: on the boundary of its leaves' boxes
      const glm::dvec4 x = s.positions[t[0]] + u * (s.positions[t[1]] - s.positions[t[0]]) +
                           w * (s.positions[t[2]] - s.positions[t[0]]);
      double p[3], pw;
      core::project_q(qv, &x.x, p, &pw);
      const double r = 1e-6 * std::pow(3e5, b(rng));
      uint32_t n_brute = 0;
      for (uint32_t f = 0; f < s.triangles.size(); ++f) n_brute += core::triangle_hit(s, f, qv, p).distance <= r;
      EXPECT_EQ(core::surface_within(s, idx, qv, p, r, nullptr, nullptr), n_brute) << "view " << view << " r " << r;
      queries_with_hits += n_brute > 0;
    }
  }
  EXPECT_EQ(queries_with_hits, 360u) << "every query point lies on the surface";
}

// The other-sheet search: exactly the brute-force hits within r whose w is outside the
// window (the own sheet's subtrees are skipped, never a hit outside it), and with a limit
// it stops at that many, each a real outside hit. The same with a frame's exact shadow
// boxes of the nodes (view_shadow) in place of the 4D boxes, in both projections.
TEST(shadow_index, within_outside_depth_equals_brute_force_and_stops_at_its_limit) {
  auto s = spun_trefoil();
  const core::SurfaceIndex idx = core::build_surface_index(*s);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  struct Seen {
    std::vector<core::IndexHit> hits;
    static void add(void* ctx, const core::IndexHit& h) { static_cast<Seen*>(ctx)->hits.push_back(h); }
  };
  size_t outside_total = 0, inside_total = 0;
  for (int view = 0; view < 8; ++view) {
    core::View4 v4;
    v4.rotation = random_rotation(rng);
    if (view % 2) v4.projection = core::Projection::Perspective, v4.eye_distance = 3.0;
    const core::QueryView qv = core::make_query_view(v4);
    const core::ViewShadow vs = core::view_shadow(*s, idx, qv);
    ASSERT_EQ(vs.node_boxes.size(), 8 * idx.bvh.nodes.size());
    for (int k = 0; k < 40; ++k) {
      const double p[3] = {u(rng), u(rng), u(rng)};
      const core::IndexHit nearest = brute(*s, qv, p);
      const double r = nearest.distance + 0.15;
      const double w_lo = nearest.w - 0.05, w_hi = nearest.w + 0.05;  // the nearest point's sheet
      uint32_t n_brute = 0;
      for (uint32_t f = 0; f < s->triangles.size(); ++f) {
        const core::IndexHit h = core::triangle_hit(*s, f, qv, p);
        if (h.distance > r) continue;
        const bool inside = h.w >= w_lo && h.w <= w_hi;
        n_brute += !inside, inside_total += inside;
      }
      outside_total += n_brute;
      Seen all;
      EXPECT_EQ(core::surface_within_outside_depth(*s, idx, qv, p, r, w_lo, w_hi, UINT32_MAX, &Seen::add, &all),
                n_brute)
          << "view " << view << " point " << k;
      for (const core::IndexHit& h : all.hits) EXPECT_TRUE(h.distance <= r && (h.w < w_lo || h.w > w_hi));
      Seen two;
      EXPECT_EQ(core::surface_within_outside_depth(*s, idx, qv, p, r, w_lo, w_hi, 2, &Seen::add, &two),
                std::min<uint32_t>(n_brute, 2));
      for (const core::IndexHit& h : two.hits) EXPECT_TRUE(h.distance <= r && (h.w < w_lo || h.w > w_hi));
      EXPECT_EQ(core::surface_within_outside_depth(*s, idx, qv, p, r, w_lo, w_hi, UINT32_MAX, nullptr, nullptr,
                                                   &vs),
                n_brute);
      uint32_t n_all = 0;
      for (uint32_t f = 0; f < s->triangles.size(); ++f) n_all += core::triangle_hit(*s, f, qv, p).distance <= r;
      EXPECT_EQ(core::surface_within(*s, idx, qv, p, r, nullptr, nullptr, &vs), n_all);
    }
  }
  // A perspective eye inside the object: no finite shadow box, the 4D boxes stay in use.
  core::View4 close;
  close.projection = core::Projection::Perspective, close.eye_distance = 0.2;
  EXPECT_TRUE(core::view_shadow(*s, idx, core::make_query_view(close)).empty());
  // The case is not vacuous: both kinds of hit occur.
  EXPECT_GT(outside_total, 100u);
  EXPECT_GT(inside_total, 100u);
}

TEST(shadow_index, adjacency_is_symmetric_and_complete_on_a_closed_torus) {
  core::Geometry g = build("flat_torus", {});
  const core::Surface& s = g.surfaces.at(0);
  const auto nb = core::triangle_adjacency(s);
  ASSERT_EQ(nb.size(), s.triangles.size());
  for (uint32_t f = 0; f < nb.size(); ++f)
    for (int e = 0; e < 3; ++e) {
      const uint32_t g2 = nb[f][e];
      ASSERT_NE(g2, core::kNoNeighbor) << "closed torus has no boundary";
      // g2 lists f back, across the same two vertices.
      bool back = false;
      for (int e2 = 0; e2 < 3; ++e2) back |= nb[g2][e2] == f;
      EXPECT_TRUE(back) << f << " -> " << g2;
      const uint32_t a = s.triangles[f][e], b = s.triangles[f][(e + 1) % 3];
      int shared = 0;
      for (int k = 0; k < 3; ++k) shared += (s.triangles[g2][k] == a) + (s.triangles[g2][k] == b);
      EXPECT_EQ(shared, 2);
    }
}

// The adjacency rule by brute force: triangles in order, each edge (a, b) not yet paired
// takes the first other triangle (in order) with that edge whose slot for it (the last of
// its edges that is {a, b}) is free; degenerate edges and indices out of range stay boundary.
std::vector<glm::u32vec3> adjacency_by_brute_force(const core::Surface& s) {
  const size_t f = s.triangles.size(), nv = s.positions.size();
  std::vector<glm::u32vec3> nb(f, glm::u32vec3(core::kNoNeighbor));
  for (size_t t = 0; t < f; ++t)
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = s.triangles[t][e], b = s.triangles[t][(e + 1) % 3];
      if (nb[t][e] != core::kNoNeighbor || a >= nv || b >= nv || a == b) continue;
      for (size_t g = 0; g < f; ++g) {
        int slot = -1;
        for (int k = 0; k < 3; ++k) {
          const uint32_t x = s.triangles[g][k], y = s.triangles[g][(k + 1) % 3];
          if ((x == a && y == b) || (x == b && y == a)) slot = k;
        }
        if (g == t || slot < 0 || nb[g][slot] != core::kNoNeighbor) continue;
        nb[t][e] = uint32_t(g), nb[g][slot] = uint32_t(t);
        break;
      }
    }
  return nb;
}

// Random triangles over few vertices: fans of three and more triangles on an edge, both
// orientations, repeated vertices and indices past the end.
TEST(shadow_index, adjacency_of_non_manifold_and_degenerate_meshes_follows_its_rule) {
  std::mt19937 rng(17);
  for (int mesh = 0; mesh < 40; ++mesh) {
    core::Surface s;
    const uint32_t nv = 4 + uint32_t(rng() % 12);
    s.positions.assign(nv, glm::dvec4(0));
    const size_t f = 1 + rng() % 60;
    for (size_t t = 0; t < f; ++t) {
      glm::u32vec3 tri(uint32_t(rng() % nv), uint32_t(rng() % nv), uint32_t(rng() % nv));
      if (rng() % 20 == 0) tri[rng() % 3] = nv + uint32_t(rng() % 3);
      s.triangles.push_back(tri);
    }
    ASSERT_EQ(core::triangle_adjacency(s), adjacency_by_brute_force(s)) << "mesh " << mesh;
  }
}

TEST(shadow_index, curve_closest_equals_brute_force) {
  core::Geometry g = build("knot", {{"name", "3_1"}});
  const core::Curve& c = g.curves.at(0);
  const core::CurveIndex idx = core::build_curve_index(c);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const core::QueryView qv = core::make_query_view(core::View4{});
  for (int k = 0; k < 100; ++k) {
    const double p[3] = {u(rng), u(rng), u(rng)};
    double best = 1e300;
    for (uint32_t i = 0; i < idx.segment_count; ++i) best = std::min(best, core::segment_hit(c, i, qv, p).distance);
    core::IndexHit h;
    ASSERT_TRUE(core::curve_closest(c, idx, qv, p, 1e9, &h));
    EXPECT_NEAR(h.distance, best, 1e-12);
  }
}

// Meshes of 100k+ triangles build the root's two subtrees on two threads and splice them:
// the tree must still be a tree over every triangle once, each box holding its children,
// and answer like brute force.
TEST(shadow_index, a_large_mesh_built_on_two_threads_is_a_whole_tree_that_answers_like_brute_force) {
  core::Geometry g = build("flat_torus", {{"resolution_u", "200"}, {"resolution_v", "300"}});
  const core::Surface& s = g.surfaces.at(0);
  ASSERT_EQ(s.triangles.size(), 120000u);
  const core::SurfaceIndex idx = core::build_surface_index(s);
  const auto& nodes = idx.bvh.nodes;
  std::vector<int> seen(s.triangles.size(), 0);
  auto contains = [](const core::BvhNode& outer, const core::BvhNode& inner) {
    for (int k = 0; k < 4; ++k)
      if (inner.centre[k] - inner.half[k] < outer.centre[k] - outer.half[k] - 1e-9 ||
          inner.centre[k] + inner.half[k] > outer.centre[k] + outer.half[k] + 1e-9)
        return false;
    return true;
  };
  size_t visited = 0, bad_boxes = 0;
  std::vector<uint32_t> stack{0};
  while (!stack.empty()) {
    const uint32_t at = stack.back();
    stack.pop_back();
    ASSERT_LT(at, nodes.size());
    ++visited;
    const core::BvhNode& n = nodes[at];
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) ++seen[idx.bvh.order[i]];
      continue;
    }
    bad_boxes += !contains(n, nodes[at + 1]) + !contains(n, nodes[n.first]);
    stack.push_back(at + 1);
    stack.push_back(n.first);
  }
  EXPECT_EQ(visited, nodes.size()) << "every node reachable exactly once";
  EXPECT_EQ(bad_boxes, 0u);
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), std::ptrdiff_t(seen.size())) << "every triangle in one leaf";
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  core::View4 v4;
  v4.rotation = random_rotation(rng);
  const core::QueryView qv = core::make_query_view(v4);
  for (int k = 0; k < 4; ++k) {
    const double p[3] = {u(rng), u(rng), u(rng)};
    const core::IndexHit b = brute(s, qv, p);
    core::IndexHit h;
    ASSERT_TRUE(core::surface_closest(s, idx, qv, p, 1e9, &h));
    EXPECT_NEAR(h.distance, b.distance, 1e-12) << "point " << k;
  }
}

TEST(shadow_index, build_of_a_million_triangles_is_timed) {
  // The timing goal (150 ms) is for Release builds (bench/sticky); here: it completes and
  // the tree is shallow enough for the fixed traversal stack.
  core::Geometry g = build("flat_torus", {{"resolution_u", "500"}, {"resolution_v", "1000"}});
  const core::Surface& s = g.surfaces.at(0);
  ASSERT_EQ(s.triangles.size(), 1000000u);
  const core::SurfaceIndex idx = core::build_surface_index(s);
  EXPECT_LT(idx.bvh.depth, 150u);
  RecordProperty("bvh_ms", std::to_string(idx.build_ms_bvh));
  RecordProperty("adjacency_ms", std::to_string(idx.build_ms_adjacency));
  std::printf("1M triangles: bvh %.1f ms, adjacency %.1f ms (this build type)\n", idx.build_ms_bvh, idx.build_ms_adjacency);
}

}  // namespace
}  // namespace sb::test

namespace sb::test {
namespace {

// A large mesh's rebuild takes the arrays of the index freed before it (mapped pages, no
// faults): the index it makes is the fresh one, bit for bit (a recycled array that kept
// old contents, or one too short, would show here), and what it takes is handed back.
TEST(shadow_index, a_rebuild_in_the_memory_of_a_freed_index_equals_a_fresh_build) {
  const core::Surface s = core::clifford_torus(300, 300);  // 180k triangles: every array over 1 MB
  std::vector<core::BvhNode> nodes;
  std::vector<uint32_t> order;
  std::vector<glm::u32vec3> neighbors;
  std::vector<float> boxf;
  {
    const core::SurfaceIndex fresh = core::build_surface_index(s);
    nodes = fresh.bvh.nodes, order = fresh.bvh.order, neighbors = fresh.neighbors;
    boxf.assign(fresh.bvh.boxf.get(), fresh.bvh.boxf.get() + 8 * fresh.bvh.nodes.size());
  }
  const size_t kept = core::recycled_index_bytes();
  EXPECT_GT(kept, 0u);  // the fresh index's arrays, kept for the next build
  EXPECT_LE(kept, core::kRecycledBytesMax);
  const core::SurfaceIndex again = core::build_surface_index(s);
  EXPECT_LT(core::recycled_index_bytes(), kept);  // it took some of them
  ASSERT_EQ(again.bvh.nodes.size(), nodes.size());
  EXPECT_EQ(std::memcmp(again.bvh.nodes.data(), nodes.data(), nodes.size() * sizeof(core::BvhNode)), 0);
  EXPECT_EQ(again.bvh.order, order);
  EXPECT_EQ(again.neighbors, neighbors);
  EXPECT_EQ(std::memcmp(again.bvh.boxf.get(), boxf.data(), boxf.size() * sizeof(float)), 0);
}

}  // namespace
}  // namespace sb::test
