// The undo history as a user meets it: any mix of drags, whole-surface edits, topology
// changes, removals and additions, undone and redone in any order, gives back every
// state bit for bit with its ids; and a long drag session keeps about what moved, not a
// copy of the surface per step.
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include <scene_edit_service.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

// One part as the scene has it, every array the renderer, the index and a save read.
struct Part {
  uint64_t id = 0;
  bool surface = false;
  std::vector<glm::dvec4> p, tu, tv;
  std::vector<glm::u32vec3> t;
  std::vector<glm::dvec2> uv;
  std::vector<double> arc;
};
using State = std::vector<Part>;

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

State snapshot(const SceneModel& scene) {
  State st;
  for (const SceneItem& it : scene.items()) {
    for (size_t k = 0; k < it.surfaces.size(); ++k) {
      const core::Surface& s = *it.surfaces[k];
      st.push_back({it.surface_meta[k].id, true, s.positions, s.tangent_u, s.tangent_v, s.triangles, s.uv, {}});
    }
    for (size_t k = 0; k < it.curves.size(); ++k) {
      const core::Curve& c = *it.curves[k];
      st.push_back({it.curve_meta[k].id, false, c.positions, {}, {}, {}, {}, c.arc_length});
    }
  }
  return st;
}

bool same_part(const Part& a, const Part& b) {
  return a.id == b.id && a.surface == b.surface && same_bits(a.p, b.p) && same_bits(a.tu, b.tu) &&
         same_bits(a.tv, b.tv) && same_bits(a.t, b.t) && same_bits(a.uv, b.uv) && same_bits(a.arc, b.arc);
}

bool same_state(const State& a, const State& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!same_part(a[i], b[i])) return false;
  return true;
}

struct Rig : SceneHarness {
  std::vector<std::string> lines;
  SceneEditService service{scene, [this](const std::string& l) { lines.push_back(l); }};
  sb::ISceneEdit& abi() { return service; }
  explicit Rig(const char* resolution_u = "24", const char* resolution_v = "12", bool knot = true) {
    std::string error;
    if (knot) {
      EXPECT_TRUE(scene.add_item(host, {"torus_knot", {}}, &error)) << error;
    }
    EXPECT_TRUE(scene.add_item(host, {"flat_torus", {{"resolution_u", resolution_u}, {"resolution_v", resolution_v}}},
                               &error))
        << error;
  }
  // The first surface's and the first curve's ids (0: none).
  uint64_t first(bool surface) const {
    for (const SceneItem& it : scene.items()) {
      if (surface && !it.surface_meta.empty()) return it.surface_meta[0].id;
      if (!surface && !it.curve_meta.empty()) return it.curve_meta[0].id;
    }
    return 0;
  }
  std::vector<double> positions(uint64_t id) {
    uint32_t n = 0;
    abi().read_positions(id, nullptr, 0, &n);
    std::vector<double> p(size_t(n) * 4);
    abi().read_positions(id, p.data(), n, &n);
    return p;
  }
};

// A small random grid surface: another vertex count and other triangles (a topology change).
int32_t replace_with_grid(Rig& rig, uint64_t id, std::mt19937& rng) {
  std::uniform_int_distribution<uint32_t> size(3, 9);
  std::uniform_real_distribution<double> u(-1, 1);
  const uint32_t nu = size(rng), nv = size(rng);
  std::vector<double> p;
  for (uint32_t j = 0; j < nv; ++j)
    for (uint32_t i = 0; i < nu; ++i) p.insert(p.end(), {double(i) / nu + 0.01 * u(rng), double(j) / nv, u(rng) * 0.1, u(rng) * 0.1});
  std::vector<uint32_t> t;
  for (uint32_t j = 0; j + 1 < nv; ++j)
    for (uint32_t i = 0; i + 1 < nu; ++i) {
      const uint32_t a = j * nu + i;
      t.insert(t.end(), {a, a + 1, a + nu, a + 1, a + nu + 1, a + nu});
    }
  SbSurface s{};
  s.struct_size = sizeof s, s.dim = 4, s.vertex_count = nu * nv, s.positions = p.data();
  s.triangle_count = uint32_t(t.size() / 3), s.triangles = t.data();
  return rig.abi().replace_surface(id, &s);
}

// Same triangles, new positions, through the whole-surface call (not the drag path).
int32_t replace_same_topology(Rig& rig, uint64_t id, std::mt19937& rng) {
  std::vector<double> p = rig.positions(id);
  uint32_t nt = 0;
  rig.abi().read_triangles(id, nullptr, 0, &nt);
  std::vector<uint32_t> t(size_t(nt) * 3);
  rig.abi().read_triangles(id, t.data(), nt, &nt);
  std::normal_distribution<double> d(0, 0.02);
  for (size_t i = 0; i < p.size(); i += 4 * 3) p[i] += d(rng);  // every third vertex
  SbSurface s{};
  s.struct_size = sizeof s, s.dim = 4, s.vertex_count = uint32_t(p.size() / 4), s.positions = p.data();
  s.triangle_count = nt, s.triangles = t.data();
  return rig.abi().replace_surface(id, &s);
}

// k random vertices of part id moved a little, in one call.
int32_t move_some(Rig& rig, uint64_t id, std::mt19937& rng, uint32_t k) {
  const std::vector<double> p = rig.positions(id);
  const uint32_t n = uint32_t(p.size() / 4);
  std::uniform_int_distribution<uint32_t> pick(0, n - 1);
  std::normal_distribution<double> d(0, 0.03);
  std::vector<uint32_t> idx(k);
  std::vector<double> q(size_t(k) * 4);
  for (uint32_t i = 0; i < k; ++i) {
    idx[i] = pick(rng);
    for (int c = 0; c < 4; ++c) q[4 * i + c] = p[4 * idx[i] + c] + d(rng);
  }
  return rig.abi().move_vertices(id, idx.data(), q.data(), k, 4);
}

TEST(undo_history, a_seeded_random_mix_of_200_edits_undos_and_redos_gives_back_every_state_bit_for_bit) {
  Rig rig;
  const uint64_t surface = rig.first(true);
  uint64_t curve = rig.first(false);
  ASSERT_NE(surface, 0u);
  ASSERT_NE(curve, 0u);
  std::vector<State> history{snapshot(rig.scene)};  // the states undo and redo walk through
  size_t at = 0;
  uint64_t newest_version = 0;
  auto versions = [&] {
    uint64_t v = 0;
    for (const Part& p : snapshot(rig.scene))
      if (const PartMeta* m = rig.scene.part_meta(p.id)) v = std::max(v, m->version);
    return v;
  };
  newest_version = versions();
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> op(0, 13);
  int undos = 0, redos = 0, topology_changes = 0, removals = 0, undone_removals = 0;
  for (int step = 0; step < 200; ++step) {
    const State before = snapshot(rig.scene);
    const int o = op(rng);
    bool edit = true;
    std::string what;
    if (o <= 3) {
      what = "undo";
      edit = false;
      const bool can = at > 0;
      ASSERT_EQ(rig.scene.undo(), can) << "step " << step;
      if (can) {
        --at, ++undos;
        // Undoing a removal brings the part back with its id.
        if (history[at + 1].size() < history[at].size()) ++undone_removals;
      }
    } else if (o <= 5) {
      what = "redo";
      edit = false;
      const bool can = at + 1 < history.size();
      ASSERT_EQ(rig.scene.redo(), can) << "step " << step;
      if (can) ++at, ++redos;
    } else if (o == 6) {
      what = "a drag of several moves in one step";
      ASSERT_EQ(rig.abi().begin_edit("drag"), SB_OK);
      std::uniform_int_distribution<int> moves(1, 4);
      for (int m = moves(rng); m > 0; --m) ASSERT_EQ(move_some(rig, surface, rng, 1 + rng() % 20), SB_OK);
      ASSERT_EQ(rig.abi().commit_edit(), SB_OK);
    } else if (o == 7) {
      what = "one move, its own step";
      ASSERT_EQ(move_some(rig, surface, rng, 1 + rng() % 5), SB_OK);
    } else if (o == 8) {
      what = "every position";
      std::vector<double> p = rig.positions(surface);
      std::normal_distribution<double> d(0, 0.01);
      for (double& x : p) x += d(rng);
      ASSERT_EQ(rig.abi().replace_positions(surface, p.data(), uint32_t(p.size() / 4), 4), SB_OK);
    } else if (o == 9) {
      what = "a new topology";
      ASSERT_EQ(replace_with_grid(rig, surface, rng), SB_OK);
      ++topology_changes;
    } else if (o == 10) {
      what = "the same triangles through replace_surface";
      ASSERT_EQ(replace_same_topology(rig, surface, rng), SB_OK);
    } else if (o == 11) {
      what = "a curve edit, or a removal, or an added curve";
      const PartMeta* cm = rig.scene.part_meta(curve);
      if (cm && rng() % 3 != 0) {
        ASSERT_EQ(move_some(rig, curve, rng, 1 + rng() % 4), SB_OK);
      } else if (cm) {
        ASSERT_EQ(rig.abi().remove_item(curve), SB_OK);
        ++removals;
      } else {
        const double pts[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0.5, 0.5, 0.5};
        SbCurve c{};
        c.struct_size = sizeof c, c.dim = 3, c.point_count = 4, c.positions = pts, c.closed = 1;
        ASSERT_EQ(rig.abi().add_curve(&c, &curve), SB_OK);
      }
    } else if (o == 12) {
      what = "moves and a whole-positions change in one step";
      ASSERT_EQ(rig.abi().begin_edit("mixed"), SB_OK);
      ASSERT_EQ(move_some(rig, surface, rng, 3), SB_OK);
      std::vector<double> p = rig.positions(surface);
      p[1] += 0.125;
      ASSERT_EQ(rig.abi().replace_positions(surface, p.data(), uint32_t(p.size() / 4), 4), SB_OK);
      ASSERT_EQ(move_some(rig, surface, rng, 2), SB_OK);
      ASSERT_EQ(rig.abi().commit_edit(), SB_OK);
    } else {
      what = "a cancelled drag";
      edit = false;
      ASSERT_EQ(rig.abi().begin_edit("cancelled"), SB_OK);
      ASSERT_EQ(move_some(rig, surface, rng, 7), SB_OK);
      ASSERT_EQ(rig.abi().cancel_edit(), SB_OK);
    }
    if (edit) {
      history.resize(at + 1);
      history.push_back(snapshot(rig.scene));
      ++at;
      ASSERT_FALSE(same_state(history[at], history[at - 1])) << "step " << step << " (" << what << ") changed nothing";
    }
    ASSERT_TRUE(same_state(snapshot(rig.scene), history[at])) << "step " << step << ": " << what;
    ASSERT_EQ(rig.scene.undo_count(), at) << "step " << step;
    ASSERT_EQ(rig.scene.redo_count(), history.size() - 1 - at) << "step " << step;
    // A part whose geometry changed (undo and redo too) has a version no state had before.
    const State now = snapshot(rig.scene);
    for (const Part& p : now)
      for (const Part& q : before)
        if (p.id == q.id && !same_part(p, q)) {
          ASSERT_GT(rig.scene.part_meta(p.id)->version, newest_version) << "step " << step << ": " << what;
        }
    newest_version = std::max(newest_version, versions());
    // The frame shows what the scene has.
    const SbShadowView& v = rig.frames.latest()->abi();
    size_t k = 0;
    for (uint32_t i = 0; i < v.item_count; ++i) {
      const SbShadowItem& it = v.items[i];
      ASSERT_LT(k, now.size());
      ASSERT_EQ(it.item_id, now[k].id);
      ASSERT_EQ(0, std::memcmp(it.positions, now[k].p.data(), now[k].p.size() * sizeof(glm::dvec4)));
      ++k;
    }
  }
  // The mix did what it says (the seed is fixed; these guard the test's own coverage).
  EXPECT_GT(undos, 20);
  EXPECT_GT(redos, 5);
  EXPECT_GT(topology_changes, 3);
  EXPECT_GT(removals, 1);
  EXPECT_GT(undone_removals, 0);
  // Every state back to the first, and forward to the last.
  while (at > 0) {
    ASSERT_TRUE(rig.scene.undo());
    --at;
    ASSERT_TRUE(same_state(snapshot(rig.scene), history[at])) << "undoing to state " << at;
  }
  EXPECT_FALSE(rig.scene.undo());
  while (at + 1 < history.size()) {
    ASSERT_TRUE(rig.scene.redo());
    ++at;
    ASSERT_TRUE(same_state(snapshot(rig.scene), history[at])) << "redoing to state " << at;
  }
}

// A 10 by 10 patch of a grid_u-wide grid at (i, j), moved by d.
void drag_patch(Rig& rig, uint64_t id, uint32_t grid_u, uint32_t i, uint32_t j, const glm::dvec4& d,
                const std::vector<glm::dvec4>& p) {
  uint32_t idx[100];
  double q[400];
  for (uint32_t b = 0; b < 10; ++b)
    for (uint32_t a = 0; a < 10; ++a) {
      const uint32_t v = (j + b) * grid_u + i + a, k = b * 10 + a;
      idx[k] = v;
      for (int c = 0; c < 4; ++c) q[4 * k + c] = p[v][c] + d[c];
    }
  ASSERT_EQ(rig.abi().begin_edit("drag"), SB_OK);
  ASSERT_EQ(rig.abi().move_vertices(id, idx, q, 100, 4), SB_OK);
  ASSERT_EQ(rig.abi().commit_edit(), SB_OK);
}

TEST(undo_history, a_thousand_100_vertex_drags_on_a_big_surface_keep_about_what_moved) {
  Rig rig("400", "250", false);  // 100,000 vertices, 200,000 triangles
  const uint64_t id = rig.first(true);
  PartRef r;
  ASSERT_TRUE(rig.scene.find_part(id, &r));
  const core::Surface& s0 = *rig.scene.items()[r.item].surfaces[r.part];
  const uint32_t gu = s0.grid_u ? s0.grid_u : 400, nv = uint32_t(s0.positions.size());
  ASSERT_GE(nv, 100000u);
  ASSERT_EQ(nv % gu, 0u);
  // What one vertex of the surface holds: its position and two tangents.
  const size_t vertex_bytes = 3 * sizeof(glm::dvec4);
  const size_t moved_bytes = 100 * vertex_bytes;  // per drag
  // A whole copy of the surface, which a step must not cost.
  const size_t surface_bytes = geometry_bytes(s0);
  ASSERT_GT(surface_bytes, 100 * moved_bytes);
  std::mt19937 rng(5);
  std::uniform_int_distribution<uint32_t> ui(0, gu - 10), vj(0, nv / gu - 10);
  std::normal_distribution<double> d(0, 1e-3);
  State last_before;
  for (int k = 0; k < 1000; ++k) {
    if (k == 999) last_before = snapshot(rig.scene);
    const std::shared_ptr<const core::Surface> now = rig.scene.items()[r.item].surfaces[r.part];
    drag_patch(rig, id, gu, ui(rng), vj(rng), {d(rng), d(rng), d(rng), d(rng)}, now->positions);
    // Checked as it grows, so a history that keeps surfaces fails here, not out of memory.
    ASSERT_LE(rig.scene.history_bytes(), size_t(k + 1) * 4 * moved_bytes)
        << "after " << k + 1 << " drags the history holds " << rig.scene.history_bytes() << " bytes; a surface is "
        << surface_bytes;
  }
  EXPECT_EQ(rig.scene.undo_count(), 1000u) << "steps were dropped under the cap";
  EXPECT_GE(rig.scene.history_bytes(), 1000 * 100 * 2 * sizeof(glm::dvec4)) << "the history does not count what it keeps";
  std::printf("history after 1000 drags of 100 vertices: %zu bytes (%.2f x 1000 x 100 x %zu), a surface %zu bytes\n",
              rig.scene.history_bytes(), double(rig.scene.history_bytes()) / double(1000 * moved_bytes), vertex_bytes,
              surface_bytes);
  // No version cost a copy of the surface: the buffers were recycled.
  const core::SurfaceVersions::Counts c = rig.scene.surface_version_counts(id);
  EXPECT_EQ(c.versions, 1000u);
  EXPECT_LE(c.full_copies, 2 * core::SurfaceVersions::kMaxBuffers);
  // And the last drag undoes and redoes bit for bit.
  const State last = snapshot(rig.scene);
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_TRUE(same_state(snapshot(rig.scene), last_before));
  ASSERT_TRUE(rig.scene.redo());
  EXPECT_TRUE(same_state(snapshot(rig.scene), last));
}

// A knot stays whole in its steps, so undo gives back the very curve (and its analyses);
// a curve past kWholeCurveBytes keeps only its moved points and their arc lengths.
TEST(undo_history, a_small_curve_comes_back_itself_and_a_huge_one_keeps_only_what_moved) {
  Rig rig("6", "4");
  const uint64_t knot = rig.first(false);
  const std::shared_ptr<const core::Curve> trefoil = rig.scene.items()[0].curves[0];
  std::mt19937 rng(7);
  ASSERT_EQ(move_some(rig, knot, rng, 3), SB_OK);
  ASSERT_NE(rig.scene.items()[0].curves[0], trefoil);
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_EQ(rig.scene.items()[0].curves[0], trefoil) << "undo made a copy of the knot";

  constexpr uint32_t kPoints = 40000;  // 40000 * (32 + 8) bytes, twice: past the whole-curve limit
  static_assert(2 * kPoints * (sizeof(glm::dvec4) + sizeof(double)) > SceneModel::kWholeCurveBytes);
  std::vector<double> pts(size_t(kPoints) * 3);
  for (uint32_t i = 0; i < kPoints; ++i) {
    const double t = 2 * M_PI * i / kPoints;
    pts[3 * i] = std::cos(t), pts[3 * i + 1] = std::sin(t), pts[3 * i + 2] = 0.1 * std::sin(3 * t);
  }
  SbCurve c{};
  c.struct_size = sizeof c, c.dim = 3, c.point_count = kPoints, c.positions = pts.data(), c.closed = 1;
  uint64_t big = 0;
  ASSERT_EQ(rig.abi().add_curve(&c, &big), SB_OK);
  const State before = snapshot(rig.scene);
  const size_t bytes0 = rig.scene.history_bytes();
  ASSERT_EQ(move_some(rig, big, rng, 10), SB_OK);
  const State after = snapshot(rig.scene);
  // Ten points and the arc lengths from the first of them on: less than one copy of the
  // curve, where whole copies would be two.
  EXPECT_LT(rig.scene.history_bytes() - bytes0, size_t(kPoints) * (sizeof(glm::dvec4) + sizeof(double)));
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_TRUE(same_state(snapshot(rig.scene), before));
  ASSERT_TRUE(rig.scene.redo());
  EXPECT_TRUE(same_state(snapshot(rig.scene), after));
}

TEST(undo_history, past_its_byte_cap_the_oldest_steps_go_first_and_the_log_says_so_once) {
  Rig rig("16", "10", false);
  std::vector<std::string> log;
  rig.scene.set_log([&](const std::string& l) { log.push_back(l); });
  const uint64_t id = rig.first(true);
  std::mt19937 rng(9);
  std::vector<State> states{snapshot(rig.scene)};
  // One drag's size, then a cap of about three of them.
  ASSERT_EQ(move_some(rig, id, rng, 10), SB_OK);
  states.push_back(snapshot(rig.scene));
  const size_t one = rig.scene.history_bytes();
  ASSERT_GT(one, 0u);
  rig.scene.set_history_cap(3 * one + one / 2);
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(move_some(rig, id, rng, 10), SB_OK);
    states.push_back(snapshot(rig.scene));
    EXPECT_LE(rig.scene.history_bytes(), rig.scene.history_cap());
  }
  const size_t kept = rig.scene.undo_count();
  EXPECT_GE(kept, 2u);
  EXPECT_LT(kept, 10u);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_NE(log[0].find("cap"), std::string::npos) << log[0];
  // What is kept is the newest steps: undoing them all walks back through those states.
  for (size_t k = 1; k <= kept; ++k) {
    ASSERT_TRUE(rig.scene.undo());
    EXPECT_TRUE(same_state(snapshot(rig.scene), states[states.size() - 1 - k])) << k;
  }
  EXPECT_FALSE(rig.scene.undo());
  // The newest step stays even when it alone is over the cap.
  rig.scene.set_history_cap(1);
  ASSERT_EQ(move_some(rig, id, rng, 10), SB_OK);
  EXPECT_EQ(rig.scene.undo_count(), 1u);
  EXPECT_EQ(log.size(), 1u);
}

}  // namespace
}  // namespace sb::app
