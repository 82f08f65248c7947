// The scene-editing service as a mode calls it: ids, checked changes that leave the scene
// as it was when refused, transactions and undo bit for bit, the grab channel from the
// haptic thread, and refits that answer queries as a fresh build does.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <thread>

#include <core/shadow_index.h>
#include <scene_edit_service.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

struct Rig : SceneHarness {
  std::vector<std::string> lines;
  SceneEditService service{scene, [this](const std::string& l) { lines.push_back(l); }};
  sb::ISceneEdit& abi() { return service; }
  Rig() {
    std::string error;
    EXPECT_TRUE(scene.add_item(host, {"torus_knot", {}}, &error)) << error;
    EXPECT_TRUE(scene.add_item(host, {"flat_torus", {{"resolution_u", "24"}, {"resolution_v", "12"}}}, &error)) << error;
  }
  // Every part's positions, bit for bit.
  std::vector<std::vector<glm::dvec4>> geometry() const {
    std::vector<std::vector<glm::dvec4>> g;
    for (const SceneItem& it : scene.items()) {
      for (const auto& s : it.surfaces) g.push_back(s->positions);
      for (const auto& c : it.curves) g.push_back(c->positions);
    }
    return g;
  }
  uint64_t id_of(bool surface) {
    for (uint32_t i = 0; i < abi().item_count(); ++i) {
      SbItemInfo info{};
      info.struct_size = sizeof info;
      const uint64_t id = abi().item_id_at(i);
      if (abi().item_info(id, &info) == SB_OK && (info.kind == SB_ITEM_SURFACE) == surface) return id;
    }
    return 0;
  }
};

bool same_bits(const std::vector<std::vector<glm::dvec4>>& a, const std::vector<std::vector<glm::dvec4>>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() || std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(glm::dvec4)) != 0)
      return false;
  return true;
}

TEST(scene_edit, items_have_distinct_ids_in_the_frame_and_keep_them_over_a_rebuild) {
  Rig rig;
  const SbShadowView& v = rig.frames.latest()->abi();
  ASSERT_GE(v.item_count, 2u);
  ASSERT_EQ(v.item_stride, sizeof(SbShadowItem));
  std::set<uint64_t> ids;
  for (uint32_t i = 0; i < v.item_count; ++i) {
    const uint64_t id = sb::shadow_item_id(v, i);
    EXPECT_NE(id, 0u);
    EXPECT_EQ(id, rig.abi().item_id_at(i));
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), v.item_count);
  const uint64_t before = sb::shadow_item_id(v, 0);
  std::string error;
  ASSERT_TRUE(rig.scene.rebuild(0, &error)) << error;
  EXPECT_EQ(sb::shadow_item_id(rig.frames.latest()->abi(), 0), before);
  // The 1.0 view carries the same items at the 1.0 stride.
  const SbShadowView& old = rig.frames.latest()->abi_for_minor(0);
  EXPECT_EQ(old.item_stride, SB_SHADOW_ITEM_SIZE_1_0);
  const auto* second = reinterpret_cast<const SbShadowItem*>(reinterpret_cast<const char*>(old.items) + SB_SHADOW_ITEM_SIZE_1_0);
  EXPECT_EQ(second->vertex_count, rig.frames.latest()->abi().items[1].vertex_count);
  EXPECT_EQ(second->positions, rig.frames.latest()->abi().items[1].positions);
}

TEST(scene_edit, bad_input_is_refused_logged_and_leaves_the_scene_unchanged) {
  Rig rig;
  const uint64_t curve = rig.id_of(false), surface = rig.id_of(true);
  ASSERT_NE(curve, 0u);
  ASSERT_NE(surface, 0u);
  const auto before = rig.geometry();
  const uint64_t published = rig.scene.publish_count();
  uint32_t n = 0;
  ASSERT_EQ(rig.abi().read_positions(curve, nullptr, 0, &n), SB_OK);
  std::vector<double> p(size_t(n) * 4);
  ASSERT_EQ(rig.abi().read_positions(curve, p.data(), n, &n), SB_OK);
  std::vector<double> bad = p;
  bad[4 * 7 + 1] = std::nan("");
  EXPECT_EQ(rig.abi().replace_positions(curve, bad.data(), n, 4), SB_ERR_INVALID_ARGUMENT);
  bad[4 * 7 + 1] = INFINITY;
  EXPECT_EQ(rig.abi().replace_positions(curve, bad.data(), n, 4), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(rig.abi().replace_positions(curve, p.data(), n - 1, 4), SB_ERR_INVALID_ARGUMENT);  // wrong count
  EXPECT_EQ(rig.abi().replace_positions(curve, p.data(), n, 5), SB_ERR_INVALID_ARGUMENT);      // wrong dim
  EXPECT_EQ(rig.abi().replace_positions(987654321, p.data(), n, 4), SB_ERR_INVALID_ARGUMENT);  // unknown id
  EXPECT_EQ(rig.abi().replace_positions(curve, nullptr, n, 4), SB_ERR_INVALID_ARGUMENT);
  const uint32_t past[1] = {n};
  EXPECT_EQ(rig.abi().move_vertices(curve, past, p.data(), 1, 4), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(rig.abi().remove_item(0), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(rig.abi().read_triangles(curve, nullptr, 0, &n), SB_ERR_INVALID_ARGUMENT);  // a curve
  SbCurve c{};
  c.struct_size = SB_CURVE_SIZE_1_0 - 8;  // short
  EXPECT_EQ(rig.abi().add_curve(&c, nullptr), SB_ERR_INVALID_ARGUMENT);
  const double one_point[4] = {0, 0, 0, 0};
  c.struct_size = sizeof c, c.dim = 4, c.point_count = 1, c.positions = one_point;
  EXPECT_EQ(rig.abi().add_curve(&c, nullptr), SB_ERR_INVALID_ARGUMENT);
  const double pts[6] = {0, 0, 0, 1, NAN, 0};
  c.dim = 3, c.point_count = 2, c.positions = pts;
  EXPECT_EQ(rig.abi().add_curve(&c, nullptr), SB_ERR_INVALID_ARGUMENT);
  SbSurface s{};
  const uint32_t tri[3] = {0, 1, 3};  // vertex 3 of 3
  const double v3[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.struct_size = sizeof s, s.dim = 3, s.vertex_count = 3, s.positions = v3, s.triangle_count = 1, s.triangles = tri;
  EXPECT_EQ(rig.abi().replace_surface(surface, &s), SB_ERR_INVALID_ARGUMENT);
  EXPECT_EQ(rig.abi().replace_surface(curve, &s), SB_ERR_INVALID_ARGUMENT);  // kind
  EXPECT_EQ(rig.abi().commit_edit(), SB_ERR_STATE);
  SbItemInfo info{};
  info.struct_size = 16;
  EXPECT_EQ(rig.abi().item_info(curve, &info), SB_ERR_SIZE);

  // From the wrong threads: the haptic one and any other one.
  std::thread([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    EXPECT_EQ(rig.abi().replace_positions(curve, p.data(), n, 4), SB_ERR_STATE);
    EXPECT_EQ(rig.abi().begin_edit("x"), SB_ERR_STATE);
  }).join();
  std::thread([&] {
    EXPECT_EQ(rig.abi().replace_positions(curve, p.data(), n, 4), SB_ERR_STATE);
    EXPECT_EQ(rig.abi().remove_item(curve), SB_ERR_STATE);
  }).join();
  EXPECT_TRUE(same_bits(before, rig.geometry()));
  EXPECT_EQ(rig.scene.publish_count(), published);
  EXPECT_EQ(rig.scene.undo_count(), 0u);
  rig.service.apply_grabs();  // reports the calls from the other thread
  EXPECT_GE(rig.lines.size(), 14u);
  for (const std::string& l : rig.lines) EXPECT_NE(l.find("refused"), std::string::npos) << l;
  EXPECT_NE(rig.lines[0].find("not finite"), std::string::npos) << rig.lines[0];
}

TEST(scene_edit, undo_and_redo_restore_geometry_bit_for_bit) {
  Rig rig;
  const uint64_t curve = rig.id_of(false), surface = rig.id_of(true);
  const auto original = rig.geometry();
  uint32_t n = 0;
  rig.abi().read_positions(surface, nullptr, 0, &n);
  std::vector<double> p(size_t(n) * 4);
  rig.abi().read_positions(surface, p.data(), n, &n);
  std::mt19937 rng(7);
  std::normal_distribution<double> d(0, 0.05);
  for (double& x : p) x += d(rng);
  // One transaction of two changes: one undo step.
  ASSERT_EQ(rig.abi().begin_edit("two"), SB_OK);
  ASSERT_EQ(rig.abi().replace_positions(surface, p.data(), n, 4), SB_OK);
  const uint32_t idx[2] = {0, 5};
  const double q[8] = {1, 2, 3, 0.5, -1, -2, -3, 0.25};
  ASSERT_EQ(rig.abi().move_vertices(curve, idx, q, 2, 4), SB_OK);
  ASSERT_EQ(rig.abi().commit_edit(), SB_OK);
  EXPECT_EQ(rig.scene.undo_count(), 1u);
  const auto edited = rig.geometry();
  EXPECT_FALSE(same_bits(original, edited));
  // The frame shows the edit and says which version.
  SbItemInfo info{};
  info.struct_size = sizeof info;
  ASSERT_EQ(rig.abi().item_info(surface, &info), SB_OK);
  EXPECT_TRUE(info.flags & SB_ITEM_EDITED);
  const SbShadowItem* it = sb::shadow_item(rig.frames.latest()->abi(), info.index);
  ASSERT_NE(it, nullptr);
  EXPECT_EQ(it->item_id, surface);
  EXPECT_EQ(it->geometry_version, info.geometry_version);
  EXPECT_EQ(std::memcmp(it->positions, p.data(), p.size() * sizeof(double)), 0);

  const uint64_t geometry_gen = rig.frames.latest()->abi().geometry_generation;
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_TRUE(same_bits(original, rig.geometry()));
  EXPECT_GT(rig.frames.latest()->abi().geometry_generation, geometry_gen);
  ASSERT_TRUE(rig.scene.redo());
  EXPECT_TRUE(same_bits(edited, rig.geometry()));
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_FALSE(rig.scene.undo());

  // Cancel puts it back; an added curve is undone away and redone with its id.
  ASSERT_EQ(rig.abi().begin_edit("cancelled"), SB_OK);
  ASSERT_EQ(rig.abi().replace_positions(surface, p.data(), n, 4), SB_OK);
  ASSERT_EQ(rig.abi().cancel_edit(), SB_OK);
  EXPECT_TRUE(same_bits(original, rig.geometry()));
  const double pts[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  SbCurve c{};
  c.struct_size = sizeof c, c.dim = 3, c.point_count = 3, c.positions = pts, c.closed = 1;
  uint64_t added = 0;
  ASSERT_EQ(rig.abi().add_curve(&c, &added), SB_OK);
  EXPECT_GT(added, curve);
  EXPECT_EQ(rig.abi().item_count(), 3u);
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_EQ(rig.abi().item_count(), 2u);
  ASSERT_TRUE(rig.scene.redo());
  EXPECT_EQ(rig.abi().item_id_at(2), added);
  // The view changes the view generation only.
  const SbShadowView& v0 = rig.frames.latest()->abi();
  const uint64_t g0 = v0.geometry_generation, w0 = v0.view_generation;
  rig.scene.set_rotation(core::plane_rotation(core::Plane::XW, 0.3));
  EXPECT_EQ(rig.frames.latest()->abi().geometry_generation, g0);
  EXPECT_GT(rig.frames.latest()->abi().view_generation, w0);
}

TEST(scene_edit, a_tick_drags_vertices_through_the_grab_channel) {
  Rig rig;
  const uint64_t surface = rig.id_of(true);
  const auto original = rig.geometry();
  uint32_t handle = 0;
  const uint32_t idx[3] = {1, 2, 3};
  std::thread haptic([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    ASSERT_EQ(rig.abi().grab_begin(surface, idx, 3, &handle), SB_OK);
    const double p[12] = {0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0};
    EXPECT_EQ(rig.abi().grab_move(handle, p, 3), SB_OK);
    double bad[12] = {0};
    bad[5] = NAN;
    EXPECT_EQ(rig.abi().grab_move(handle, bad, 3), SB_ERR_INVALID_ARGUMENT);
    EXPECT_EQ(rig.abi().grab_move(handle, p, 2), SB_ERR_INVALID_ARGUMENT);
  });
  haptic.join();
  EXPECT_EQ(rig.abi().grab_status(handle, nullptr), uint32_t(SB_GRAB_PENDING));
  ASSERT_TRUE(rig.service.apply_grabs());
  uint64_t version = 0;
  EXPECT_EQ(rig.abi().grab_status(handle, &version), uint32_t(SB_GRAB_LIVE));
  SbItemInfo info{};
  info.struct_size = sizeof info;
  ASSERT_EQ(rig.abi().item_info(surface, &info), SB_OK);
  EXPECT_EQ(version, info.geometry_version);
  // The frame the haptic thread reads next shows the move.
  const core::ShadowFrame* f = rig.frames.acquire();
  const SbShadowItem* it = sb::shadow_item(f->abi(), info.index);
  EXPECT_EQ(it->positions[4 * 2 + 2], 2.0);
  EXPECT_EQ(it->geometry_version, version);
  rig.frames.release();
  ASSERT_EQ(rig.abi().grab_end(handle, 0), SB_OK);
  rig.service.apply_grabs();
  EXPECT_EQ(rig.abi().grab_status(handle, nullptr), uint32_t(SB_GRAB_FREE));
  EXPECT_EQ(rig.scene.undo_count(), 1u);
  ASSERT_TRUE(rig.scene.undo());
  EXPECT_TRUE(same_bits(original, rig.geometry()));

  // A grab of a vertex the item lacks is refused on main, and nothing moves.
  const uint32_t past[1] = {1u << 30};
  ASSERT_EQ(rig.abi().grab_begin(surface, past, 1, &handle), SB_OK);
  rig.service.apply_grabs();
  EXPECT_EQ(rig.abi().grab_status(handle, nullptr), uint32_t(SB_GRAB_REFUSED));
  rig.abi().grab_end(handle, 0);
  rig.service.apply_grabs();
  EXPECT_TRUE(same_bits(original, rig.geometry()));
  // Slots run out, then come back.
  std::vector<uint32_t> hs(SB_GRAB_MAX_SLOTS);
  for (uint32_t& h : hs) ASSERT_EQ(rig.abi().grab_begin(surface, idx, 1, &h), SB_OK);
  EXPECT_EQ(rig.abi().grab_begin(surface, idx, 1, &handle), SB_ERR_STATE);
  for (uint32_t h : hs) rig.abi().grab_end(h, 1);
  rig.service.apply_grabs();
  rig.service.apply_grabs();
  EXPECT_EQ(rig.abi().grab_begin(surface, idx, 1, &handle), SB_OK);
  EXPECT_TRUE(same_bits(original, rig.geometry()));
}

TEST(scene_edit, a_refitted_index_answers_as_a_fresh_build) {
  Rig rig;
  const uint64_t surface = rig.id_of(true);
  uint32_t n = 0;
  rig.abi().read_positions(surface, nullptr, 0, &n);
  std::vector<double> p(size_t(n) * 4);
  rig.abi().read_positions(surface, p.data(), n, &n);
  std::mt19937 rng(3);
  std::normal_distribution<double> d(0, 0.2);
  for (double& x : p) x += d(rng);
  ASSERT_EQ(rig.abi().replace_positions(surface, p.data(), n, 4), SB_OK);
  PartRef r;
  ASSERT_TRUE(rig.scene.find_part(surface, &r));
  const auto& s = rig.scene.items()[r.item].surfaces[r.part];
  const auto refit = core::surface_index_for(s);  // the refit the edit recorded
  const core::SurfaceIndex fresh = core::build_surface_index(*s);
  const core::QueryView v = core::make_query_view(rig.scene.view());
  std::uniform_real_distribution<double> u(-2, 2);
  for (int k = 0; k < 300; ++k) {
    const double q[3] = {u(rng), u(rng), u(rng)};
    core::IndexHit a, b;
    const bool ha = core::surface_closest(*s, *refit, v, q, 10.0, &a);
    const bool hb = core::surface_closest(*s, fresh, v, q, 10.0, &b);
    ASSERT_EQ(ha, hb);
    if (ha) {
      EXPECT_DOUBLE_EQ(a.distance, b.distance);
    }
  }
  EXPECT_EQ(refit->neighbors, fresh.neighbors);
}

TEST(scene_edit, a_frame_the_haptic_thread_holds_keeps_its_positions_while_drags_publish_into_reused_buffers) {
  Rig rig;
  const uint64_t id = rig.id_of(true);
  uint32_t n = 0;
  rig.abi().read_positions(id, nullptr, 0, &n);
  ASSERT_GT(n, 0u);
  // The haptic thread reads whatever frame is current, twice over with a pause between,
  // through the pointers the ABI hands a mode: a frame it holds must not change under it.
  std::atomic<bool> stop{false}, torn{false};
  std::atomic<uint64_t> reads{0}, versions_seen{0};
  std::thread haptic([&] {
    core::this_thread_role() = core::ThreadRole::Haptic;
    uint64_t last = 0;
    std::vector<double> first;
    while (!stop.load()) {
      const SbShadowView& v = rig.frames.acquire()->abi();
      for (uint32_t i = 0; i < v.item_count; ++i) {
        const SbShadowItem& it = v.items[i];
        if (it.item_id != id) continue;
        first.assign(it.positions, it.positions + 4 * size_t(it.vertex_count));
        for (int spin = 0; spin < 2000; ++spin) std::atomic_signal_fence(std::memory_order_seq_cst);
        if (std::memcmp(first.data(), it.positions, first.size() * sizeof(double)) != 0) torn = true;
        if (it.geometry_version != last) last = it.geometry_version, versions_seen.fetch_add(1);
      }
      reads.fetch_add(1);
    }
    rig.frames.release();
  });
  // One drag of 300 moves, each published at once (as apply_grabs publishes a grab's).
  ASSERT_EQ(rig.abi().begin_edit("drag"), SB_OK);
  std::vector<double> p(size_t(n) * 4);
  rig.abi().read_positions(id, p.data(), n, &n);
  for (uint32_t k = 0; k < 300; ++k) {
    const uint32_t v = (k * 7) % n;
    double q[4] = {p[4 * v] + 1e-3 * k, p[4 * v + 1], p[4 * v + 2], p[4 * v + 3] - 1e-3};
    ASSERT_EQ(rig.abi().move_vertices(id, &v, q, 1, 4), SB_OK);
    rig.scene.publish();
    while (reads.load() < k / 4) std::this_thread::yield();  // the reader keeps up, a little
  }
  ASSERT_EQ(rig.abi().commit_edit(), SB_OK);
  stop = true;
  haptic.join();
  EXPECT_FALSE(torn) << "a frame's positions changed while the haptic thread held it";
  EXPECT_GT(versions_seen.load(), 1u);
  const core::SurfaceVersions::Counts c = rig.scene.surface_version_counts(id);
  EXPECT_EQ(c.versions, 300u);
  EXPECT_GT(c.recycled, 250u) << "the versions' buffers were not reused";
  EXPECT_LE(c.buffers, core::SurfaceVersions::kMaxBuffers);
  // The last version is every move, bit for bit, and undo gives back the first.
  std::vector<double> now(size_t(n) * 4);
  rig.abi().read_positions(id, now.data(), n, &n);
  EXPECT_NE(0, std::memcmp(now.data(), p.data(), p.size() * sizeof(double)));
  ASSERT_TRUE(rig.scene.undo());
  std::vector<double> back(size_t(n) * 4);
  rig.abi().read_positions(id, back.data(), n, &n);
  EXPECT_EQ(0, std::memcmp(back.data(), p.data(), p.size() * sizeof(double)));
}

}  // namespace
}  // namespace sb::app
