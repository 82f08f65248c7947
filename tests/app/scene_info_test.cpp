// --info and the UI's item summaries take every derived fact from core::derived_data():
// asked about one scene and view by the frame, scene_info and item_summary alike, each
// fact is computed once, and says what the direct computation says. Counted, not timed.
#include <array>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <core/derived_data.h>
#include <core/knots/knot_diagram.h>
#include <scene_info.h>
#include <scene_model.h>
#include <core/so4.h>

#include "scene_harness.h"
#include "workshop_files.h"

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

// --info and the panel list a curve's Fox colourings as they do a surface's: the
// figure-eight's 5^2 5-colourings (its determinant is 5) and only the trivial 3- and
// 7-colourings, computed once for the view.
TEST(scene_info, a_knot_lists_its_colourings_as_surfaces_do) {
  core::DerivedData& d = core::derived_data();
  Harness h({"knot", {{"name", "4_1"}}});
  ASSERT_EQ(h.scene.items().size(), 1u);
  h.scene.set_rotation(core::so4_from_angles({0.3, 0.4, -0.2, 0.0, 0.0, 0.0}));
  const auto before = d.counts();
  const std::string info = scene_info(h.scene, false, SB_KNOTS_TABLE);
  EXPECT_NE(info.find("  3-colourings 3, 5-colourings 25 (5^2), 7-colourings 7\n"), std::string::npos) << info;
  const std::string summary = item_summary(h.scene.items()[0], 0, h.scene.view(), SB_KNOTS_TABLE, true);
  EXPECT_NE(summary.find("\n3-colourings 3, 5-colourings 25 (5^2), 7-colourings 7"), std::string::npos) << summary;
  const std::string js = scene_info(h.scene, true, SB_KNOTS_TABLE);
  EXPECT_NE(js.find("\"5\": 25"), std::string::npos) << js;
  EXPECT_EQ(d.counts().knot_colourings - before.knot_colourings, 1u);
}

// A 4D view that flattens a knot's 3-space (xw by a right angle) leaves no diagram: the
// shadow crosses itself in this view only. The curve itself is still embedded, and --info
// says so (the note says why there is no diagram).
TEST(scene_info, a_knot_seen_flattened_by_a_4d_view_has_no_diagram_and_is_still_embedded) {
  Harness h({"knot", {{"name", "3_1"}}});
  ASSERT_EQ(h.scene.items().size(), 1u);
  h.scene.set_rotation(core::plane_rotation(core::Plane::XW, 1.5707963267948966));
  const nlohmann::json item = nlohmann::json::parse(scene_info(h.scene, true, SB_KNOTS_TABLE))["items"][0];
  EXPECT_TRUE(item["crossings"].is_null()) << item.dump();
  EXPECT_EQ(item["embedded"], true) << item.dump();
  EXPECT_NE(item.value("note", "").find("shadow space"), std::string::npos) << item.dump();
  const std::string text = scene_info(h.scene, false, SB_KNOTS_TABLE);
  EXPECT_NE(text.find("  embedded yes\n"), std::string::npos) << text;
}

// A scene whose knot codes are malformed or not a planar diagram: each such item is refused
// with its file, line, the code and the reason, and the rest of the scene loads.
TEST(scene_info, a_scene_with_bad_knot_codes_names_each_code_and_reason_and_loads_the_rest) {
  const std::string text = R"({"shadowbench_scene": 1, "items": [
  {"object": "knot", "params": {"code": "PD[X[1, 2, 3]]"}},
  {"object": "knot", "params": {"name": "5_2"}},
  {"object": "knot", "params": {"code": "8 10 2 4 6"}},
  {"object": "knot", "params": {"code": "1 -2 3 -1 2 4"}},
  {"object": "knot", "params": {"code": "PD[X[1, 3, 2, 4], X[3, 1, 4, 2]]"}},
  {"object": "torus_knot"}
]})";
  std::string error;
  const auto spec = parse_scene_text(text, "codes.json", &error);
  ASSERT_TRUE(spec) << error;
  SceneHarness h;
  std::vector<std::pair<size_t, std::string>> errors;
  ASSERT_TRUE(h.scene.add_items(h.host, spec->items, [&](size_t i, const std::string& e) { errors.emplace_back(i, e); }));
  ASSERT_EQ(errors.size(), 4u);
  const std::vector<std::pair<size_t, std::string>> want{
      {0, "PD[X[1, 2, 3]]"}, {2, "8 10 2 4 6"}, {3, "1 -2 3 -1 2 4"}, {4, "PD[X[1, 3, 2, 4], X[3, 1, 4, 2]]"}};
  for (size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(errors[k].first, want[k].first);
    const std::string& e = errors[k].second;
    EXPECT_NE(e.find("codes.json:"), std::string::npos) << e;   // the file and line
    EXPECT_NE(e.find(want[k].second), std::string::npos) << e;  // the code
    EXPECT_GT(e.size(), want[k].second.size() + 30) << e;       // and a reason beside it
  }
  EXPECT_NE(errors[3].second.find("link of 2 components"), std::string::npos) << errors[3].second;
  ASSERT_EQ(h.scene.items().size(), 2u);  // 5_2 and the torus knot
  const std::string summary = item_summary(h.scene.items()[0], 0, h.scene.view(), SB_KNOTS_TABLE, false);
  EXPECT_NE(summary.find("5_2"), std::string::npos) << summary;
}

}  // namespace
}  // namespace sb::app
