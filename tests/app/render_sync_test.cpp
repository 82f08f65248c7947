// Which parts the frame loop uploads after an edit: a drag of one item (or its undo)
// uploads that item's positions only; anything that changes the parts or their topology
// uploads them all again.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include <frame_loop.h>
#include <scene_edit_service.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

TEST(render_sync, a_drag_uploads_the_moved_part_only_and_a_new_part_uploads_everything) {
  SceneHarness h;
  SceneEditService edit{h.scene};
  std::string error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"torus_knot", {}}, &error)) << error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"flat_torus", {{"resolution_u", "12"}, {"resolution_v", "8"}}}, &error)) << error;
  const auto uploaded = upload_order(h.scene.items());
  ASSERT_EQ(uploaded.size(), 2u);
  EXPECT_EQ(positions_only_uploads(uploaded, upload_order(h.scene.items())), std::vector<size_t>{});
  // Move three vertices of the torus (the second part in upload order).
  const uint64_t torus = uploaded[1].id;
  const uint32_t idx[] = {0, 5, 9};
  const double p[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2};
  ASSERT_EQ(SB_OK, edit.move_vertices(torus, idx, p, 3, 4));
  EXPECT_EQ(positions_only_uploads(uploaded, upload_order(h.scene.items())), std::vector<size_t>{1});
  ASSERT_TRUE(h.scene.undo());
  EXPECT_EQ(positions_only_uploads(uploaded, upload_order(h.scene.items())), std::vector<size_t>{1})
      << "an undo of a drag is a positions change too";
  // A curve with another point count is a new topology; an added part changes the list.
  const auto before_replace = upload_order(h.scene.items());
  const double pts[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
  SbCurve c{};
  c.struct_size = sizeof c;
  c.dim = 3;
  c.point_count = 4;
  c.positions = pts;
  c.closed = 1;
  ASSERT_EQ(SB_OK, edit.replace_curve(uploaded[0].id, &c));
  EXPECT_EQ(positions_only_uploads(before_replace, upload_order(h.scene.items())), std::nullopt);
  const auto before_add = upload_order(h.scene.items());
  ASSERT_EQ(SB_OK, edit.add_curve(&c, nullptr));
  EXPECT_EQ(positions_only_uploads(before_add, upload_order(h.scene.items())), std::nullopt);
  // Hidden items are not uploaded: hiding one uploads everything again.
  const auto before_hide = upload_order(h.scene.items());
  h.scene.items()[0].visible = false;
  EXPECT_EQ(positions_only_uploads(before_hide, upload_order(h.scene.items())), std::nullopt);
}

// The renderer holds a version; after drags the scene names the vertices that differ from
// it (the moved ones and their tangent neighbours), so only those go up; an undo of a drag
// likewise. After a move of every vertex the whole part's positions go up.
TEST(render_sync, after_drags_the_scene_names_the_vertices_the_gpu_copy_lacks) {
  SceneHarness h;
  SceneEditService edit{h.scene};
  std::string error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"flat_torus", {{"resolution_u", "24"}, {"resolution_v", "12"}}}, &error)) << error;
  const auto gpu = upload_order(h.scene.items());
  ASSERT_EQ(gpu.size(), 1u);
  const uint64_t id = gpu[0].id;
  const std::shared_ptr<const core::Surface> held = h.scene.items()[0].surfaces[0];  // what the GPU has
  const uint32_t a[] = {3, 40, 41}, b[] = {200, 3};
  const double pa[] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2};
  const double pb[] = {-0.1, 0.2, 0.3, 0.0, 0.5, -0.6, 0.7, 0.1};
  ASSERT_EQ(SB_OK, edit.move_vertices(id, a, pa, 3, 4));
  ASSERT_EQ(SB_OK, edit.move_vertices(id, b, pb, 2, 4));
  const auto now = upload_order(h.scene.items());
  std::vector<uint32_t> changed;
  ASSERT_TRUE(h.scene.surface_changed_between(id, gpu[0].version, now[0].version, &changed));
  for (uint32_t v : {3u, 40u, 41u, 200u}) EXPECT_TRUE(std::binary_search(changed.begin(), changed.end(), v)) << v;
  EXPECT_LE(changed.size(), 4u * 7u) << "more than the moved vertices and their neighbours";
  // Outside the named vertices the GPU's copy is the scene's, bit for bit.
  const core::Surface& s = *h.scene.items()[0].surfaces[0];
  for (uint32_t v = 0; v < s.positions.size(); ++v) {
    if (std::binary_search(changed.begin(), changed.end(), v)) continue;
    ASSERT_EQ(0, std::memcmp(&s.positions[v], &held->positions[v], sizeof(glm::dvec4))) << v;
    ASSERT_EQ(0, std::memcmp(&s.tangent_u[v], &held->tangent_u[v], sizeof(glm::dvec4))) << v;
    ASSERT_EQ(0, std::memcmp(&s.tangent_v[v], &held->tangent_v[v], sizeof(glm::dvec4))) << v;
  }
  // An undo of a drag puts back a few vertices: named the same way.
  ASSERT_TRUE(h.scene.undo());
  const auto undone = upload_order(h.scene.items());
  ASSERT_TRUE(h.scene.surface_changed_between(id, now[0].version, undone[0].version, &changed));
  for (uint32_t v : {3u, 200u}) EXPECT_TRUE(std::binary_search(changed.begin(), changed.end(), v)) << v;
  EXPECT_LE(changed.size(), 2u * 7u);
  // Every vertex moved: nothing to name, the whole part goes up.
  std::vector<double> p(held->positions.size() * 4, 0.25);
  ASSERT_EQ(SB_OK, edit.replace_positions(id, p.data(), uint32_t(held->positions.size()), 4));
  EXPECT_FALSE(h.scene.surface_changed_between(id, undone[0].version, upload_order(h.scene.items())[0].version, &changed));
}

}  // namespace
}  // namespace sb::app
