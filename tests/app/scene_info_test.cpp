// --info and the UI's item summaries take every derived fact from core::derived_data():
// asked about one scene and view by the frame, scene_info and item_summary alike, each
// fact is computed once, and says what the direct computation says. Counted, not timed.
#include <array>
#include <random>

#include <gtest/gtest.h>

#include <core/derived_data.h>
#include <core/knots/knot_diagram.h>
#include <scene_info.h>
#include <scene_model.h>
#include <core/so4.h>

#include "scene_harness.h"

namespace sb::app {
namespace {

struct Harness : SceneHarness {
  explicit Harness(const SceneItemSpec& spec) {
    std::string error;
    EXPECT_TRUE(scene.add_item(host, spec, &error)) << error;
  }
};

TEST(scene_info, a_knot_is_analysed_once_for_the_frame_info_and_summaries) {
  core::DerivedData& d = core::derived_data();
  const auto before = d.counts();
  const size_t parses = core::knots::knot_table_parses();
  Harness h({"torus_knot", {}});
  ASSERT_EQ(h.scene.items().size(), 1u);
  const std::string info = scene_info(h.scene, true, SB_KNOTS_TABLE);
  scene_info(h.scene, false, SB_KNOTS_TABLE);
  std::string summary;
  for (int k = 0; k < 5; ++k) summary = item_summary(h.scene.items()[0], 0, h.scene.view(), SB_KNOTS_TABLE, k % 2);
  EXPECT_EQ(d.counts().knot_analyses - before.knot_analyses, 1u);  // the frame's, shared
  EXPECT_EQ(d.counts().knot_invariants - before.knot_invariants, 1u);
  EXPECT_LE(core::knots::knot_table_parses() - parses, 1u);

  // What the direct computation says.
  std::vector<const core::Curve*> curves;
  for (const auto& c : h.scene.items()[0].curves) curves.push_back(c.get());
  std::string error;
  const auto direct = core::knots::analyse(curves, h.scene.view(), &error);
  ASSERT_TRUE(direct) << error;
  EXPECT_NE(info.find("\"pd\": \"" + direct->pd + "\""), std::string::npos) << info;
  EXPECT_NE(summary.find(std::to_string(direct->crossings.size()) + " crossings"), std::string::npos) << summary;
  EXPECT_NE(summary.find("Jones " + core::knots::to_string(core::knots::jones(*direct), "x")), std::string::npos)
      << summary;
  bool mirror = false;
  const auto name = core::knots::identify(core::knots::jones(*direct), core::knots::alexander(*direct), SB_KNOTS_TABLE,
                                          &mirror);
  ASSERT_TRUE(name);
  EXPECT_NE(summary.find("this is " + *name), std::string::npos) << summary;
}

TEST(scene_info, a_surface_is_checked_once_however_many_views_rest_and_its_curves_are_the_frames) {
  core::DerivedData& d = core::derived_data();
  Harness h({"flat_torus", {{"resolution_u", "12"}, {"resolution_v", "12"}}});
  ASSERT_EQ(h.scene.items().size(), 1u);
  const auto before = d.counts();
  const int views = 6;
  for (int k = 0; k < views; ++k) {
    h.scene.set_rotation(core::so4_from_angles({0.3 + 0.1 * k, 0.7, -0.4, 1.1, 0.2, -0.9}));  // publishes
    const std::string s = item_summary(h.scene.items()[0], 0, h.scene.view(), SB_KNOTS_TABLE, true);
    const auto direct = core::shadow_self_intersections(*h.scene.items()[0].surfaces[0], h.scene.view());
    EXPECT_NE(s.find(std::to_string(direct.size()) + " shadow self-intersection curves"), std::string::npos) << s;
    EXPECT_NE(s.find(core::check_embedded_r4(*h.scene.items()[0].surfaces[0]).embedded ? "embedded" : "NOT embedded"),
              std::string::npos)
        << s;
  }
  EXPECT_EQ(d.counts().embedding_checks - before.embedding_checks, 1u);
  EXPECT_EQ(d.counts().shadow_curves - before.shadow_curves, size_t(views));  // the frame's, one per view
}

// --info and the panel give the spun trefoil's broken surface diagram and its invariants:
// the trefoil's 3^2 3-colourings and Alexander polynomial, in a generic view.
TEST(scene_info, a_spun_trefoil_is_shown_knotted_by_its_colourings) {
  Harness h({"spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}}});
  ASSERT_EQ(h.scene.items().size(), 1u);
  std::mt19937 rng(7);  // the first of the seeded views the surface diagram tests draw
  std::uniform_real_distribution<double> a(-3.14159, 3.14159);
  std::array<double, 6> angles;
  for (double& x : angles) x = a(rng);
  h.scene.set_rotation(core::so4_from_angles(angles));
  const std::string info = scene_info(h.scene, false, SB_KNOTS_TABLE);
  EXPECT_NE(info.find("double curves: 3 closed double curves"), std::string::npos) << info;
  EXPECT_NE(info.find("3-colourings 9 (3^2)"), std::string::npos) << info;
  EXPECT_NE(info.find("Alexander t^2 - t + 1"), std::string::npos) << info;
  const std::string summary = item_summary(h.scene.items()[0], 0, h.scene.view(), SB_KNOTS_TABLE, true);
  EXPECT_NE(summary.find("3-colourings 9 (3^2)"), std::string::npos) << summary;
  const std::string js = scene_info(h.scene, true, SB_KNOTS_TABLE);
  EXPECT_NE(js.find("\"surface_diagrams\""), std::string::npos);
}

}  // namespace
}  // namespace sb::app
