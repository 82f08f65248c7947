// SceneModel's positions-only publish (move_parts with bare positions, as the physics
// runner publishes; replace_part with a surface that differs in its positions only)
// against brute force: after every publish the part's positions are the reference's bit
// for bit, its tangents a fresh estimate of the whole surface bit for bit, its index
// bounds every triangle and answers closest-point queries as a fresh build does; the
// frame shows that version; a version a frame still holds never changes; the versions
// come from a few recycled buffers; nothing enters the undo history.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <deque>
#include <random>
#include <set>

#include <core/geometry_ops.h>
#include <core/shadow_frame.h>
#include <core/shadow_index.h>
#include <core/so4.h>
#include <core/surface_versions.h>
#include <core/thread_role.h>
#include <scene_model.h>

namespace sb::app {
namespace {

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// An n x n patch bent through R^4: a grid (grid tangents) or the same triangles as a bare
// mesh (edge-frame tangents).
std::shared_ptr<const core::Surface> patch(int n, bool grid) {
  auto s = std::make_shared<core::Surface>();
  s->name = "patch";
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double u = double(i) / (n - 1), v = double(j) / (n - 1);
      s->positions.push_back({u, v, 0.3 * std::sin(3 * u + v), 0.2 * std::cos(2 * v - u)});
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = uint32_t(j * n + i), b = a + 1, c = a + uint32_t(n), d = c + 1;
      s->triangles.push_back({a, b, d});
      s->triangles.push_back({a, d, c});
    }
  if (grid) s->grid_u = s->grid_v = uint32_t(n);
  core::estimate_tangents(*s);
  return s;
}

void expect_bounds_hold(const core::SurfaceIndex& idx, const core::Surface& s) {
  const core::Bvh4& b = idx.bvh;
  for (size_t i = 0; i < b.nodes.size(); ++i) {
    const core::BvhNode& n = b.nodes[i];
    if (!n.count) continue;
    for (uint32_t k = n.first; k < n.first + n.count; ++k)
      for (int c = 0; c < 3; ++c) {
        const glm::dvec4& p = s.positions[s.triangles[b.order[k]][c]];
        for (int a = 0; a < 4; ++a) ASSERT_LE(std::abs(p[a] - n.centre[a]), n.half[a]) << "leaf " << i;
      }
  }
}

// The part as published equals a fresh build from the reference positions.
void expect_fresh(const std::shared_ptr<const core::Surface>& got, const core::Surface& base,
                  const std::vector<glm::dvec4>& reference, std::mt19937& rng) {
  ASSERT_TRUE(same_bits(got->positions, reference));
  core::Surface fresh = base;
  fresh.positions = reference;
  fresh.tangent_u.clear(), fresh.tangent_v.clear();
  core::estimate_tangents(fresh);
  ASSERT_TRUE(same_bits(got->tangent_u, fresh.tangent_u));
  ASSERT_TRUE(same_bits(got->tangent_v, fresh.tangent_v));
  ASSERT_EQ(got->triangles, base.triangles);
  const auto idx = core::surface_index_for(got);
  ASSERT_TRUE(idx);
  expect_bounds_hold(*idx, *got);
  const core::SurfaceIndex built = core::build_surface_index(fresh);
  ASSERT_EQ(idx->neighbors, built.neighbors);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int q = 0; q < 40; ++q) {
    core::View4 view;
    view.rotation = core::so4_from_angles({u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3});
    const core::QueryView qv = core::make_query_view(view);
    const double x[3] = {u(rng), u(rng), u(rng)};
    core::IndexHit a, b;
    const bool ha = core::surface_closest(*got, *idx, qv, x, 10.0, &a);
    const bool hb = core::surface_closest(fresh, built, qv, x, 10.0, &b);
    ASSERT_EQ(ha, hb);
    if (ha) {
      ASSERT_NEAR(a.distance, b.distance, 1e-12);
    }
  }
}

class ScenePositions : public ::testing::TestWithParam<bool> {};

TEST_P(ScenePositions, every_publish_equals_a_fresh_build_and_held_frames_never_change) {
  core::this_thread_role() = core::ThreadRole::Main;
  core::ShadowFrameExchange frames(false);
  SceneModel scene(frames);
  const std::shared_ptr<const core::Surface> base = patch(16, GetParam());
  const uint64_t id = scene.add_part(base, nullptr);
  scene.clear_history();
  const uint64_t topology = scene.part_meta(id)->topology;
  std::vector<glm::dvec4> reference = base->positions;
  std::mt19937 rng(GetParam() ? 3 : 4);
  std::uniform_real_distribution<double> u(-1, 1);
  struct Held {
    std::shared_ptr<const core::Surface> s;
    std::vector<glm::dvec4> positions, tangent_u;
  };
  std::deque<Held> held;  // versions that frames in flight keep a while
  size_t changes = 0;
  for (int step = 0; step < 32; ++step) {
    const uint64_t publishes = scene.publish_count(), version = scene.part_meta(id)->version;
    std::vector<glm::dvec4> p = reference;
    const int kind = step % 4;
    if (kind == 0) {
      for (glm::dvec4& x : p) x += 0.01 * glm::dvec4(u(rng), u(rng), u(rng), u(rng));  // a physics step
    } else if (kind == 1 || kind == 2) {
      for (int k = 0; k < 3; ++k) p[rng() % p.size()] += 0.05 * glm::dvec4(u(rng), u(rng), u(rng), u(rng));  // a drag
    }
    if (kind == 2) {
      // A whole surface that differs in its positions only, tangents left to the scene.
      auto s = std::make_shared<core::Surface>(*scene.items()[0].surfaces[0]);
      s->positions = p;
      s->tangent_u.clear(), s->tangent_v.clear();
      ASSERT_TRUE(scene.replace_part(id, s, nullptr, true));
    } else {
      ASSERT_TRUE(scene.move_parts({{id, nullptr, nullptr, p.data(), p.size()}}));
    }
    if (kind == 3) {
      // Nothing moved: no new version, no frame.
      EXPECT_EQ(scene.part_meta(id)->version, version);
      EXPECT_EQ(scene.publish_count(), publishes);
    } else {
      ++changes;
      EXPECT_NE(scene.part_meta(id)->version, version);
      EXPECT_EQ(scene.publish_count(), publishes + 1) << "one frame per publish";
    }
    reference = p;
    const std::shared_ptr<const core::Surface> now = scene.items()[0].surfaces[0];
    expect_fresh(now, *base, reference, rng);
    ASSERT_EQ(frames.latest()->items()[0].surface, now) << "the frame shows the new version";
    EXPECT_EQ(frames.latest()->items()[0].surface_index, core::surface_index_for(now));
    EXPECT_EQ(scene.part_meta(id)->topology, topology);
    held.push_back({now, now->positions, now->tangent_u});
    if (held.size() > 1 + rng() % 3) held.pop_front();
    for (const Held& h : held) {
      ASSERT_TRUE(same_bits(h.s->positions, h.positions)) << "a held version changed at step " << step;
      ASSERT_TRUE(same_bits(h.s->tangent_u, h.tangent_u)) << "a held version changed at step " << step;
    }
  }
  EXPECT_EQ(scene.undo_count(), 0u) << "positions publishes are not undo steps";
  const core::SurfaceVersions::Counts c = scene.surface_version_counts(id);
  EXPECT_EQ(c.versions, changes);
  EXPECT_GT(c.recycled, changes * 3 / 4) << "released buffers were not reused";
  EXPECT_LE(c.buffers, core::SurfaceVersions::kMaxBuffers);
}

INSTANTIATE_TEST_SUITE_P(scene_model_positions, ScenePositions, ::testing::Values(true, false),
                         [](const auto& info) { return std::string(info.param ? "grid" : "bare_mesh"); });

TEST(scene_model_positions, a_replacement_with_its_own_tangents_keeps_them) {
  core::this_thread_role() = core::ThreadRole::Main;
  core::ShadowFrameExchange frames(false);
  SceneModel scene(frames);
  const std::shared_ptr<const core::Surface> base = patch(8, true);
  const uint64_t id = scene.add_part(base, nullptr);
  auto s = std::make_shared<core::Surface>(*base);
  s->positions[5].z += 0.1;
  for (glm::dvec4& t : s->tangent_u) t = glm::dvec4(0, 0, 0, 1);  // not what the mesh gives
  ASSERT_TRUE(scene.replace_part(id, s, nullptr, true));
  const auto& now = scene.items()[0].surfaces[0];
  EXPECT_TRUE(same_bits(now->positions, s->positions));
  EXPECT_TRUE(same_bits(now->tangent_u, s->tangent_u));
  EXPECT_TRUE(same_bits(now->tangent_v, s->tangent_v));
  expect_bounds_hold(*core::surface_index_for(now), *now);
}

TEST(scene_model_positions, bad_positions_change_nothing) {
  core::this_thread_role() = core::ThreadRole::Main;
  core::ShadowFrameExchange frames(false);
  SceneModel scene(frames);
  const std::shared_ptr<const core::Surface> base = patch(6, false);
  const uint64_t id = scene.add_part(base, nullptr);
  const uint64_t publishes = scene.publish_count();
  std::vector<glm::dvec4> p = base->positions;
  p[0].x += 1;
  EXPECT_FALSE(scene.move_parts({{id, nullptr, nullptr, p.data(), p.size() - 1}}));  // a wrong count
  EXPECT_FALSE(scene.move_parts({{id + 100, nullptr, nullptr, p.data(), p.size()}}));  // no such part
  EXPECT_EQ(scene.items()[0].surfaces[0], base);
  EXPECT_EQ(scene.publish_count(), publishes);
}

}  // namespace
}  // namespace sb::app
