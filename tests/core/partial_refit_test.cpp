// refit_surface_index_partial against brute force: after random drags of a few vertices
// (repeated, as a drag does frame after frame) every node's box holds every triangle under
// it, and the nearest-triangle query answers as a fresh build does, at random points and
// views.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <core/shadow_index.h>
#include <core/so4.h>

#include "clifford_torus.h"

namespace sb::core {
namespace {

// Every triangle of every node's subtree lies in the node's box.
void expect_bounds_hold(const SurfaceIndex& idx, const Surface& s) {
  const Bvh4& b = idx.bvh;
  for (size_t i = 0; i < b.nodes.size(); ++i) {
    // The leaves under node i: a preorder subtree is contiguous; walk it by recursion.
    std::vector<uint32_t> stack{uint32_t(i)};
    while (!stack.empty()) {
      const BvhNode& n = b.nodes[stack.back()];
      stack.pop_back();
      if (!n.count) {
        stack.push_back(uint32_t(&n - b.nodes.data()) + 1);
        stack.push_back(n.first);
        continue;
      }
      for (uint32_t k = n.first; k < n.first + n.count; ++k)
        for (int c = 0; c < 3; ++c) {
          const glm::dvec4& p = s.positions[s.triangles[b.order[k]][c]];
          for (int a = 0; a < 4; ++a)
            ASSERT_LE(std::abs(p[a] - b.nodes[i].centre[a]), b.nodes[i].half[a]) << "node " << i << " misses a vertex";
        }
    }
    if (i > 64) i += b.nodes.size() / 97;  // a spread of nodes, the root's levels all
  }
}

TEST(partial_refit, repeated_drags_keep_every_box_conservative_and_queries_as_a_fresh_build) {
  auto torus = clifford_torus(40);
  Surface s = *torus;
  SurfaceIndex idx = build_surface_index(s);
  const auto links = bvh_links(idx.bvh);
  const auto vt = vertex_triangle_lists(s);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int drag = 0; drag < 30; ++drag) {
    std::vector<uint32_t> moved;
    const uint32_t centre = uint32_t(rng() % s.positions.size());
    for (uint32_t k = 0; k < 12; ++k) moved.push_back((centre + k * 41) % uint32_t(s.positions.size()));
    for (uint32_t v : moved) s.positions[v] += glm::dvec4(u(rng), u(rng), u(rng), u(rng)) * 0.2;
    ASSERT_TRUE(refit_surface_index_partial(idx, s, *links, *vt, moved.data(), moved.size()));
  }
  expect_bounds_hold(idx, s);
  const SurfaceIndex fresh = build_surface_index(s);
  for (int q = 0; q < 300; ++q) {
    View4 view;
    view.rotation = so4_from_angles({u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3});
    const QueryView qv = make_query_view(view);
    const double p[3] = {u(rng) * 1.5, u(rng) * 1.5, u(rng) * 1.5};
    IndexHit a, b;
    const bool ha = surface_closest(s, idx, qv, p, 10.0, &a), hb = surface_closest(s, fresh, qv, p, 10.0, &b);
    ASSERT_EQ(ha, hb);
    if (ha) {
      EXPECT_NEAR(a.distance, b.distance, 1e-12) << "query " << q;
    }
  }
}

TEST(partial_refit, refuses_another_topology_and_out_of_range_vertices_leaving_the_index) {
  auto torus = clifford_torus(10);
  SurfaceIndex idx = build_surface_index(*torus);
  const auto links = bvh_links(idx.bvh);
  const auto vt = vertex_triangle_lists(*torus);
  const std::vector<BvhNode> before = idx.bvh.nodes;
  const uint32_t bad = uint32_t(torus->positions.size());
  EXPECT_FALSE(refit_surface_index_partial(idx, *torus, *links, *vt, &bad, 1));
  Surface fewer = *torus;
  fewer.triangles.pop_back();
  const uint32_t one = 0;
  EXPECT_FALSE(refit_surface_index_partial(idx, fewer, *links, *vt, &one, 1));
  ASSERT_EQ(idx.bvh.nodes.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(0, std::memcmp(&before[i], &idx.bvh.nodes[i], sizeof(BvhNode)));
}

TEST(partial_refit, equals_a_full_refit_bit_for_bit_drag_after_drag) {
  auto torus = clifford_torus(36);
  Surface s = *torus;
  SurfaceIndex partial = build_surface_index(s);
  ASSERT_TRUE(refit_surface_index(partial, s));  // every box a refit's (a build's are a hair tighter)
  SurfaceIndex full = partial;
  full.bvh = copy_bvh4(partial.bvh);
  const auto links = bvh_links(partial.bvh);
  const auto vt = vertex_triangle_lists(s);
  RefitScratch scratch;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int drag = 0; drag < 40; ++drag) {
    std::vector<uint32_t> moved;
    const uint32_t centre = uint32_t(rng() % s.positions.size());
    for (uint32_t k = 0; k < 1 + rng() % 20; ++k) moved.push_back((centre + k * 37) % uint32_t(s.positions.size()));
    for (uint32_t v : moved) s.positions[v] += glm::dvec4(u(rng), u(rng), u(rng), u(rng)) * 0.1;
    ASSERT_TRUE(refit_surface_index_partial(partial, s, *links, *vt, moved.data(), moved.size(), scratch));
    ASSERT_TRUE(refit_surface_index(full, s));
    ASSERT_EQ(partial.bvh.nodes.size(), full.bvh.nodes.size());
    ASSERT_EQ(0, std::memcmp(partial.bvh.nodes.data(), full.bvh.nodes.data(), sizeof(BvhNode) * full.bvh.nodes.size()))
        << "drag " << drag;
    ASSERT_EQ(0, std::memcmp(partial.bvh.boxf.get(), full.bvh.boxf.get(), sizeof(float) * 8 * full.bvh.nodes.size()));
  }
  expect_bounds_hold(partial, s);
}

// A refit boxes a leaf as the build does (the same bits, float copy included) and an
// internal node from its children's slack-widened boxes (so it holds the build's box);
// every float copy holds its double box.
TEST(partial_refit, a_refit_of_unmoved_vertices_keeps_the_leaf_boxes_and_holds_the_internal_ones) {
  Surface s = *clifford_torus(40);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (glm::dvec4& p : s.positions) p += glm::dvec4(u(rng), u(rng), u(rng), u(rng)) * 0.01;
  s.positions[0] = glm::dvec4(-0.0, 0.0, 1e-300, -1e-300);  // signed zeros and tiny extents
  const SurfaceIndex built = build_surface_index(s);
  SurfaceIndex refit = built;
  refit.bvh = copy_bvh4(built.bvh);
  ASSERT_TRUE(refit_surface_index(refit, s));
  const Bvh4 &a = built.bvh, &b = refit.bvh;
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  size_t leaves = 0;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    const BvhNode &x = a.nodes[i], &y = b.nodes[i];
    ASSERT_EQ(x.first, y.first);
    ASSERT_EQ(x.count, y.count);
    if (x.count) {
      ++leaves;
      ASSERT_EQ(0, std::memcmp(&x, &y, sizeof(BvhNode))) << "leaf " << i;
      ASSERT_EQ(0, std::memcmp(a.boxf.get() + 8 * i, b.boxf.get() + 8 * i, 8 * sizeof(float))) << "leaf " << i;
    }
    for (int k = 0; k < 4; ++k) {
      ASSERT_LE(y.centre[k] - y.half[k], x.centre[k] - x.half[k]) << "node " << i;
      ASSERT_GE(y.centre[k] + y.half[k], x.centre[k] + x.half[k]) << "node " << i;
      const float* f = b.boxf.get() + 8 * i;
      ASSERT_LE(double(f[k]) - double(f[4 + k]), y.centre[k] - y.half[k]) << "node " << i;
      ASSERT_GE(double(f[k]) + double(f[4 + k]), y.centre[k] + y.half[k]) << "node " << i;
    }
  }
  EXPECT_GT(leaves, 0u);
  expect_bounds_hold(refit, s);
}

// A large mesh's full refit reads ahead of the leaf it boxes (prefetching): the boxes are
// still a partial refit's of every vertex, bit for bit.
TEST(partial_refit, a_large_full_refit_equals_a_partial_refit_of_every_vertex) {
  Surface s = clifford_torus(256, 520);  // 266k triangles: past where the full refit reads ahead
  SurfaceIndex full = build_surface_index(s);
  ASSERT_TRUE(refit_surface_index(full, s));
  SurfaceIndex partial = full;
  partial.bvh = copy_bvh4(full.bvh);
  for (size_t i = 0; i < s.positions.size(); ++i) s.positions[i] *= 1 + 1e-3 * std::sin(double(i));
  std::vector<uint32_t> every(s.positions.size());
  for (uint32_t i = 0; i < every.size(); ++i) every[i] = i;
  ASSERT_TRUE(refit_surface_index(full, s));
  ASSERT_TRUE(refit_surface_index_partial(partial, s, *bvh_links(partial.bvh), *vertex_triangle_lists(s), every.data(),
                                          every.size()));
  ASSERT_EQ(0, std::memcmp(partial.bvh.nodes.data(), full.bvh.nodes.data(), sizeof(BvhNode) * full.bvh.nodes.size()));
  ASSERT_EQ(0, std::memcmp(partial.bvh.boxf.get(), full.bvh.boxf.get(), sizeof(float) * 8 * full.bvh.nodes.size()));
  expect_bounds_hold(full, s);
}

}  // namespace
}  // namespace sb::core

namespace sb::core {
namespace {

// A refit boxes a leaf from the build's list of its vertices: each leaf lists every vertex
// of its triangles exactly once (kNoVertex after the last), so the refit's boxes are its
// triangles' boxes, no vertex left out and none of another leaf let in.
TEST(partial_refit, each_leaf_lists_every_vertex_of_its_triangles_once) {
  Surface s = *clifford_torus(23);
  // Degenerate triangles repeat a vertex within one triangle.
  s.triangles[7] = glm::u32vec3(s.triangles[7].x, s.triangles[7].x, s.triangles[7].y);
  s.triangles[40] = glm::u32vec3(s.triangles[40].z, s.triangles[40].z, s.triangles[40].z);
  const SurfaceIndex idx = build_surface_index(s);
  ASSERT_TRUE(idx.bvh.leaf_vertices);
  const LeafVertices& lv = *idx.bvh.leaf_vertices;
  ASSERT_EQ(lv.ids.size(), 3 * s.triangles.size());
  uint32_t top = 0, leaves = 0;
  for (const BvhNode& n : idx.bvh.nodes) {
    if (!n.count) continue;
    ++leaves;
    std::vector<uint32_t> want;
    for (uint32_t k = n.first; k < n.first + n.count; ++k)
      for (int c = 0; c < 3; ++c) want.push_back(s.triangles[idx.bvh.order[k]][c]);
    std::sort(want.begin(), want.end());
    want.erase(std::unique(want.begin(), want.end()), want.end());
    std::vector<uint32_t> got;
    size_t k = 3 * size_t(n.first);
    for (; k < 3 * size_t(n.first + n.count) && lv.ids[k] != kNoVertex; ++k) got.push_back(lv.ids[k]);
    for (; k < 3 * size_t(n.first + n.count); ++k) ASSERT_EQ(lv.ids[k], kNoVertex) << "an id after the end mark";
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, want) << "leaf at " << n.first;
    top = std::max(top, want.back());
  }
  EXPECT_GT(leaves, 1u);
  EXPECT_EQ(lv.top, top);
  // A copy of the tree shares the lists, and refits from them.
  SurfaceIndex copy = idx;
  copy.bvh = copy_bvh4(idx.bvh);
  EXPECT_EQ(copy.bvh.leaf_vertices, idx.bvh.leaf_vertices);
  for (glm::dvec4& p : s.positions) p *= 1.5;
  ASSERT_TRUE(refit_surface_index(copy, s));
  expect_bounds_hold(copy, s);
}

// A mesh with a vertex index past its vertices (a build never reads there): the leaf
// holding it keeps the origin, as that triangle's box is the origin's, every other vertex
// stays in its leaf's box, and no refit runs on it (false, the index as it was).
TEST(partial_refit, an_index_past_the_vertices_is_boxed_as_the_origin_and_refused_by_every_refit) {
  Surface s = *clifford_torus(12);
  for (glm::dvec4& p : s.positions) p += glm::dvec4(3, 3, 3, 3);  // the origin outside the mesh's box
  const uint32_t nv = uint32_t(s.positions.size());
  s.triangles[17].y = nv + 5;
  SurfaceIndex idx = build_surface_index(s);
  const auto links = bvh_links(idx.bvh);
  uint32_t leaf = 0;
  for (uint32_t i = 0; i < idx.bvh.nodes.size(); ++i) {
    const BvhNode& n = idx.bvh.nodes[i];
    for (uint32_t k = n.first; n.count && k < n.first + n.count; ++k)
      if (idx.bvh.order[k] == 17) leaf = i;
  }
  const BvhNode& n = idx.bvh.nodes[leaf];
  for (int a = 0; a < 4; ++a) EXPECT_LE(std::abs(n.centre[a]), n.half[a]) << "the origin in the leaf's box";
  Surface good = s;  // expect_bounds_hold reads every triangle's vertices
  good.triangles[17].y = s.triangles[17].x;
  expect_bounds_hold(idx, good);
  const std::vector<BvhNode> before = idx.bvh.nodes;
  const auto vt = vertex_triangle_lists(s);
  const uint32_t one = 3;
  EXPECT_FALSE(refit_surface_index(idx, s));
  EXPECT_FALSE(refit_surface_index_partial(idx, s, *links, *vt, &one, 1));
  ASSERT_EQ(idx.bvh.nodes.size(), before.size());
  EXPECT_EQ(0, std::memcmp(before.data(), idx.bvh.nodes.data(), sizeof(BvhNode) * before.size()));
}

}  // namespace
}  // namespace sb::core
