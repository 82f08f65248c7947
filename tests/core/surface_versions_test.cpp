// SurfaceVersions against brute force: after many random drags (and a move of every
// vertex), each version's positions are the reference's bit for bit, its tangents equal a
// fresh estimate of the whole surface bit for bit, its index bounds every triangle and
// answers as a fresh build does; a version still held (as a frame in flight holds it,
// here read by another thread the whole time) never changes while later versions reuse
// the buffers of the released ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <deque>
#include <random>
#include <thread>

#include <core/geometry_ops.h>
#include <core/shadow_index.h>
#include <core/so4.h>
#include <core/surface_versions.h>

#include "clifford_torus.h"

namespace sb::core {
namespace {

// What a version looked like when it was made: its bits, to compare with later.
struct Snapshot {
  std::shared_ptr<const Surface> held;
  std::vector<glm::dvec4> positions, tangent_u, tangent_v;
  std::vector<BvhNode> nodes;
};
Snapshot snapshot(std::shared_ptr<const Surface> s) {
  const auto idx = surface_index_for(s);
  return {s, s->positions, s->tangent_u, s->tangent_v, idx->bvh.nodes};
}
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_bounds_hold(const SurfaceIndex& idx, const Surface& s) {
  const Bvh4& b = idx.bvh;
  // Every leaf holds its triangles, every internal node its children's boxes.
  for (size_t i = 0; i < b.nodes.size(); ++i) {
    const BvhNode& n = b.nodes[i];
    auto inside = [&](const glm::dvec4& p) {
      for (int a = 0; a < 4; ++a)
        if (!(std::abs(p[a] - n.centre[a]) <= n.half[a])) return false;
      return true;
    };
    if (n.count) {
      for (uint32_t k = n.first; k < n.first + n.count; ++k)
        for (int c = 0; c < 3; ++c) ASSERT_TRUE(inside(s.positions[s.triangles[b.order[k]][c]])) << "leaf " << i;
    } else {
      for (uint32_t child : {uint32_t(i + 1), n.first})
        for (int a = 0; a < 4; ++a) {
          const BvhNode& m = b.nodes[child];
          ASSERT_LE(m.centre[a] + m.half[a], n.centre[a] + n.half[a] * (1 + 1e-9)) << "node " << i;
          ASSERT_GE(m.centre[a] - m.half[a], n.centre[a] - n.half[a] * (1 + 1e-9)) << "node " << i;
        }
    }
  }
}

// The torus as a grid (grid tangents), as a mesh with uv (least-squares tangents) or as a
// bare mesh (edge frames): estimate_tangents_near must agree with each rule.
std::shared_ptr<const Surface> torus(int n, int kind) {
  auto s = std::make_shared<Surface>(*clifford_torus(n));
  // The torus comes with analytic tangents, uv and its grid: each kind starts bare.
  s->tangent_u.clear(), s->tangent_v.clear(), s->uv.clear();
  s->grid_u = s->grid_v = 0, s->wrap_u = s->wrap_v = false;
  if (kind == 0) s->grid_u = s->grid_v = uint32_t(n), s->wrap_u = s->wrap_v = true;
  if (kind == 1)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) s->uv.push_back({double(i) / n + 1e-3 * std::sin(j), double(j) / n});
  estimate_tangents(*s);
  return s;
}

class SurfaceVersionsKinds : public ::testing::TestWithParam<int> {};

TEST_P(SurfaceVersionsKinds, random_drags_match_brute_force_and_held_versions_never_change) {
  std::shared_ptr<const Surface> current = torus(20, GetParam());
  Surface reference = *current;
  SurfaceVersions versions;
  std::mt19937 rng(5 + GetParam());
  std::uniform_real_distribution<double> u(-1, 1);
  std::deque<Snapshot> held;  // versions kept a while, as frames in flight and undo steps keep them
  for (int step = 0; step < 80; ++step) {
    std::vector<uint32_t> moved;
    std::vector<glm::dvec4> p;
    const bool all = step % 27 == 26;  // now and then every vertex (a physics step)
    if (all) {
      for (const glm::dvec4& x : reference.positions) p.push_back(x + 0.01 * glm::dvec4(u(rng), u(rng), u(rng), u(rng)));
    } else {
      const uint32_t centre = uint32_t(rng() % reference.positions.size());
      for (uint32_t k = 0; k < 1 + rng() % 12; ++k) {
        moved.push_back((centre + k * 31) % uint32_t(reference.positions.size()));
        p.push_back(reference.positions[moved.back()] + 0.05 * glm::dvec4(u(rng), u(rng), u(rng), u(rng)));
      }
    }
    current = versions.next(current, all ? nullptr : moved.data(), p.data(), p.size());
    ASSERT_TRUE(current);
    if (all) reference.positions = p;
    else
      for (size_t i = 0; i < moved.size(); ++i) reference.positions[moved[i]] = p[i];
    ASSERT_TRUE(same_bits(current->positions, reference.positions)) << "step " << step;
    Surface fresh = reference;
    fresh.tangent_u.clear(), fresh.tangent_v.clear();
    estimate_tangents(fresh);
    ASSERT_TRUE(same_bits(current->tangent_u, fresh.tangent_u)) << "step " << step;
    ASSERT_TRUE(same_bits(current->tangent_v, fresh.tangent_v)) << "step " << step;
    ASSERT_EQ(current->triangles, reference.triangles);
    const auto idx = surface_index_for(current);
    expect_bounds_hold(*idx, *current);
    held.push_back(snapshot(current));
    if (held.size() > 1 + rng() % 3) held.pop_front();  // at most 3 held: a buffer is free
    for (const Snapshot& h : held) {
      ASSERT_TRUE(same_bits(h.held->positions, h.positions)) << "a held version changed at step " << step;
      ASSERT_TRUE(same_bits(h.held->tangent_u, h.tangent_u));
      ASSERT_TRUE(same_bits(surface_index_for(h.held)->bvh.nodes, h.nodes));
    }
  }
  const SurfaceVersions::Counts c = versions.counts();
  EXPECT_EQ(c.versions, 80u);
  EXPECT_GT(c.recycled, 65u) << "released buffers were not reused";
  EXPECT_LE(c.buffers, SurfaceVersions::kMaxBuffers);
  // The last version's index answers as a fresh build.
  const auto idx = surface_index_for(current);
  const SurfaceIndex fresh = build_surface_index(*current);
  EXPECT_EQ(idx->neighbors, fresh.neighbors);
  for (int q = 0; q < 200; ++q) {
    View4 view;
    view.rotation = so4_from_angles({u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3, u(rng) * 3});
    const QueryView qv = make_query_view(view);
    const double x[3] = {u(rng) * 1.5, u(rng) * 1.5, u(rng) * 1.5};
    IndexHit a, b;
    const bool ha = surface_closest(*current, *idx, qv, x, 10.0, &a), hb = surface_closest(*current, fresh, qv, x, 10.0, &b);
    ASSERT_EQ(ha, hb);
    if (ha) {
      EXPECT_NEAR(a.distance, b.distance, 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(surface_versions, SurfaceVersionsKinds, ::testing::Values(0, 1, 2),
                         [](const auto& info) { return std::string(info.param == 0 ? "grid" : info.param == 1 ? "uv_mesh" : "bare_mesh"); });

TEST(surface_versions, a_version_another_thread_reads_stays_whole_while_later_versions_are_made) {
  std::shared_ptr<const Surface> current = torus(40, 0);
  SurfaceVersions versions;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int round = 0; round < 6; ++round) {
    // The reader (the haptic thread's frame) takes this version and reads it throughout.
    const Snapshot s = snapshot(current);
    std::atomic<bool> stop{false}, torn{false};
    std::shared_ptr<const Surface> lent = current;
    std::thread reader([&, held = std::move(lent)]() mutable {
      while (!stop.load())
        if (!same_bits(held->positions, s.positions)) torn = true;
      held.reset();  // dropped on this thread, as a frame freed after the reader let go
    });
    for (int k = 0; k < 25; ++k) {
      const uint32_t v = uint32_t(rng() % current->positions.size());
      const glm::dvec4 p = current->positions[v] + 0.1 * glm::dvec4(u(rng), u(rng), u(rng), u(rng));
      current = versions.next(current, &v, &p, 1);
      ASSERT_TRUE(current);
    }
    stop = true;
    reader.join();
    EXPECT_FALSE(torn) << "round " << round;
  }
  EXPECT_GT(versions.counts().recycled, 0u);
}

TEST(surface_versions, refuses_an_index_past_the_end_and_starts_a_lineage_from_any_version) {
  std::shared_ptr<const Surface> base = torus(10, 2);
  SurfaceVersions versions;
  const uint32_t bad = uint32_t(base->positions.size());
  const glm::dvec4 p(1, 2, 3, 4);
  EXPECT_FALSE(versions.next(base, &bad, &p, 1));
  EXPECT_FALSE(versions.next(base, nullptr, &p, 1));  // "every vertex" needs #V positions
  const uint32_t v = 3;
  const auto a = versions.next(base, &v, &p, 1);
  ASSERT_TRUE(a);
  const glm::dvec4 q(-1, 0, 0, 0);
  const auto b = versions.next(a, &v, &q, 1);
  // An undo goes back to base: the next version starts from it, not from b.
  const uint32_t w = 5;
  const auto c = versions.next(base, &w, &q, 1);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->positions[v], base->positions[v]);
  EXPECT_EQ(c->positions[w], q);
  EXPECT_EQ(b->positions[v], q);  // b, still held, as it was
  EXPECT_EQ(a->positions[v], p);
}

// changed_between against brute force: between any two named versions still in the log,
// every vertex whose position or tangents differ is named, and nothing else is, since only
// moved vertices and their tangent neighbours are reported (a superset only by vertices
// moved back to where they were). What it cannot know, it says.
TEST(surface_versions, changed_between_names_every_vertex_that_differs_between_two_versions) {
  std::shared_ptr<const Surface> current = torus(16, 0);
  SurfaceVersions versions;
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::shared_ptr<const Surface>> kept{current};  // version k has name 100 + k
  std::vector<std::vector<uint32_t>> touched{{}};            // what next() could have changed
  for (int k = 1; k <= 30; ++k) {
    std::vector<uint32_t> moved;
    std::vector<glm::dvec4> p;
    for (uint32_t i = 0; i < 1 + rng() % 6; ++i) {
      moved.push_back(uint32_t(rng() % current->positions.size()));
      p.push_back(current->positions[moved.back()] + 0.05 * glm::dvec4(u(rng), u(rng), u(rng), u(rng)));
    }
    current = versions.next(current, moved.data(), p.data(), p.size());
    ASSERT_TRUE(current);
    versions.name_last(100 + k - 1, 100 + k);
    // A deep copy: the buffers are recycled, the test compares with what each version was.
    kept.push_back(std::make_shared<const Surface>(*current));
  }
  auto differ = [](const Surface& a, const Surface& b, uint32_t v) {
    return std::memcmp(&a.positions[v], &b.positions[v], sizeof(glm::dvec4)) != 0 ||
           std::memcmp(&a.tangent_u[v], &b.tangent_u[v], sizeof(glm::dvec4)) != 0 ||
           std::memcmp(&a.tangent_v[v], &b.tangent_v[v], sizeof(glm::dvec4)) != 0;
  };
  std::vector<uint32_t> out;
  size_t answered = 0;
  for (int from = 0; from <= 30; ++from)
    for (int to = from; to <= 30; ++to) {
      if (!versions.changed_between(100 + from, 100 + to, &out)) continue;
      ++answered;
      ASSERT_TRUE(std::is_sorted(out.begin(), out.end()));
      ASSERT_EQ(std::adjacent_find(out.begin(), out.end()), out.end()) << "a vertex named twice";
      for (uint32_t v = 0; v < kept[from]->positions.size(); ++v) {
        if (differ(*kept[from], *kept[to], v)) {
          ASSERT_TRUE(std::binary_search(out.begin(), out.end(), v)) << from << " -> " << to << ": vertex " << v;
        }
      }
      // Nothing else: each named vertex was moved, or is a tangent neighbour of one.
      for (uint32_t v : out) {
        bool near = false;
        for (int k = from + 1; k <= to && !near; ++k) near = differ(*kept[k - 1], *kept[k], v);
        EXPECT_TRUE(near) << from << " -> " << to << ": vertex " << v << " changed in no version between";
      }
      if (from == to) {
        EXPECT_TRUE(out.empty());
      }
    }
  // The log keeps its recent moves: the pairs within them are all answered.
  EXPECT_GE(answered, 31u * 32u / 2u);
  EXPECT_FALSE(versions.changed_between(7, 100 + 30, &out)) << "a name it never had";
  EXPECT_FALSE(versions.changed_between(100 + 30, 100 + 10, &out)) << "backwards";
  // A move of every vertex, or one left unnamed, breaks the chain there.
  std::vector<glm::dvec4> all = current->positions;
  for (glm::dvec4& x : all) x.w += 1e-3;
  current = versions.next(current, nullptr, all.data(), all.size());
  versions.name_last(130, 131);
  EXPECT_FALSE(versions.changed_between(130, 131, &out));
  EXPECT_FALSE(versions.changed_between(120, 131, &out));
  const uint32_t v = 0;
  current = versions.next(current, &v, &all[0], 1);
  EXPECT_FALSE(versions.changed_between(131, 132, &out));  // not named
  current = versions.next(current, &v, &all[1], 1);
  versions.name_last(132, 133);
  EXPECT_TRUE(versions.changed_between(132, 133, &out));
  EXPECT_FALSE(versions.changed_between(131, 133, &out));
}

// next_exact puts back given bits: the moved vertices' positions and tangents as given,
// every other vertex as current had it (no tangent estimated), and the log names only the
// moved ones.
TEST(surface_versions, next_exact_writes_the_given_tangents_and_leaves_every_other_vertex_as_it_was) {
  std::shared_ptr<const Surface> current = torus(12, 1);
  SurfaceVersions versions;
  const uint32_t v = 7;
  const glm::dvec4 p = current->positions[v] + glm::dvec4(0.1, 0, 0, 0);
  current = versions.next(current, &v, &p, 1);  // tangents near 7 re-estimated
  versions.name_last(1, 2);
  const Surface before = *current;
  const uint32_t moved[2] = {7, 30};
  const glm::dvec4 q[2] = {{1, 2, 3, 4}, {-1, 0, 0.5, 0}};
  const glm::dvec4 tu[2] = {{0, 1, 0, 0}, {0.5, 0.5, 0, 0}}, tv[2] = {{0, 0, 1, 0}, {0, 0, 0, -1}};
  const auto exact = versions.next_exact(current, moved, q, tu, tv, 2);
  ASSERT_TRUE(exact);
  versions.name_last(2, 3);
  for (uint32_t x = 0; x < before.positions.size(); ++x) {
    const int k = x == 7 ? 0 : x == 30 ? 1 : -1;
    EXPECT_EQ(exact->positions[x], k < 0 ? before.positions[x] : q[k]) << x;
    EXPECT_EQ(exact->tangent_u[x], k < 0 ? before.tangent_u[x] : tu[k]) << x;
    EXPECT_EQ(exact->tangent_v[x], k < 0 ? before.tangent_v[x] : tv[k]) << x;
  }
  std::vector<uint32_t> out;
  ASSERT_TRUE(versions.changed_between(2, 3, &out));
  EXPECT_EQ(out, (std::vector<uint32_t>{7, 30}));
  // A surface without tangents of #V each: refused, nothing made.
  auto bare = std::make_shared<Surface>(*current);
  bare->tangent_u.clear(), bare->tangent_v.clear();
  EXPECT_FALSE(versions.next_exact(bare, moved, q, tu, tv, 2));
}

}  // namespace
}  // namespace sb::core
