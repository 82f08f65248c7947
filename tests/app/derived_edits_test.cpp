// Derived facts follow edits: an edited curve's knot analysis is computed once for its
// new geometry and view (a second request is served), and an undo brings back the facts
// of the geometry it restores without computing them again.
#include <gtest/gtest.h>

#include <core/derived_data.h>
#include <scene_edit_service.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

core::CurveSet curves_of(const SceneModel& scene) {
  core::CurveSet out;
  for (const SceneItem& it : scene.items())
    for (const auto& c : it.curves) out.push_back(c);
  return out;
}

TEST(derived_edits, an_edit_is_analysed_once_per_geometry_and_view_and_undo_reuses_the_old_facts) {
  SceneHarness h;
  SceneEditService edit{h.scene};
  std::string error;
  ASSERT_TRUE(h.scene.add_item(h.host, {"torus_knot", {}}, &error)) << error;  // the trefoil
  core::DerivedData& d = core::derived_data();
  const core::View4 view = h.scene.view();
  const auto first = d.knot_analysis(curves_of(h.scene), view);
  ASSERT_TRUE(first->diagram) << first->error;
  const size_t crossings = first->diagram->crossings.size();
  const size_t n0 = d.counts().knot_analyses;
  // Flatten the knot into the plane z = 0 of a circle: the shadow has no crossings left.
  const uint64_t id = edit.item_id_at(0);
  uint32_t n = 0;
  edit.read_positions(id, nullptr, 0, &n);
  std::vector<double> p(size_t(n) * 4);
  for (uint32_t i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    p[4 * i] = std::cos(t), p[4 * i + 1] = std::sin(t), p[4 * i + 2] = 0.01 * std::sin(3 * t), p[4 * i + 3] = 0;
  }
  ASSERT_EQ(SB_OK, edit.replace_positions(id, p.data(), n, 4));
  const auto edited = d.knot_analysis(curves_of(h.scene), view);
  EXPECT_EQ(d.counts().knot_analyses, n0 + 1) << "the edit was not analysed";
  ASSERT_TRUE(edited->diagram) << edited->error;
  EXPECT_NE(edited->diagram->crossings.size(), crossings) << "the analysis did not follow the edit";
  EXPECT_EQ(d.knot_analysis(curves_of(h.scene), view), edited);
  EXPECT_EQ(d.counts().knot_analyses, n0 + 1) << "the same geometry and view were analysed twice";
  ASSERT_TRUE(h.scene.undo());
  EXPECT_EQ(d.knot_analysis(curves_of(h.scene), view), first) << "undo brings the trefoil's own analysis back";
  EXPECT_EQ(d.counts().knot_analyses, n0 + 1);
}

}  // namespace
}  // namespace sb::app
