// The demonstrations of shadow editing in R^4 (thesis 6.2.3.1-6.2.3.3), each from its
// scene in assets/scenes, checked from the final geometry with the host's own analyses:
//   - untie_string4d: string4d's trefoil shadow, dragged in shadow_edit by the simulated
//     hand (a path file of tests/data/demos) through the shadow where the strands' w
//     differ, with preserve_embedding: the shadow diagram ends as 0_1 and the curve never
//     met itself in R^4 (checked after every frame). The same push on the string with
//     w = 0 (a knot in R^3) is stopped and it stays 3_1.
//   - untie_spun_trefoil: the spun trefoil pulled through its shadow the same way stays
//     embedded and knotted (its Fox 3-colourings stay 9); without preserve_embedding the
//     same pulls make it meet itself.
//   - deform_torus: the flat torus, each vertex dragged in its shadow with w held (the
//     editing core of shadow_edit, preserve_embedding on) in eight rounds, ends with a
//     shadow without self-intersection curves, still embedded in R^4 and w unchanged.
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <core/proximity.h>
#include <core/surface_diagram.h>
#include <core/surface_intersections.h>

#include "edit_core.h"
#include "knot_name.h"
#include "scripted_mode_rig.h"

namespace sb::modes_test {
namespace {

std::string scene(const char* name) { return std::string(SB_SCENES_DIR) + "/" + name; }
std::string path_file(const char* name) { return std::string(SB_TEST_DATA) + "/demos/" + name; }

// [SECTION] untying a string in R^4 (6.2.3.1)

std::vector<double> points4(const core::Curve& c) {
  std::vector<double> p;
  for (const glm::dvec4& q : c.positions) p.insert(p.end(), {q.x, q.y, q.z, q.w});
  return p;
}

// Brute force, independently of the editor's grid: between two states of a closed curve
// in R^4 (#V by 4) no two non-adjacent segments came closer than 0 (their distance after
// is positive), and none passed through another on the way: every point of a segment
// moved at most its larger bead move M, so a pair with d_before + d_after > M_a + M_b
// never met while the beads moved linearly.
// all: every pair (the first state); else only pairs with a segment that moved.
::testing::AssertionResult stayed_embedded(const std::vector<double>& before, const std::vector<double>& after,
                                           bool all = false) {
  const size_t n = before.size() / 4;
  std::vector<double> move(n);
  for (size_t v = 0; v < n; ++v) {
    double d2 = 0;
    for (int i = 0; i < 4; ++i) d2 += (after[4 * v + i] - before[4 * v + i]) * (after[4 * v + i] - before[4 * v + i]);
    move[v] = std::sqrt(d2);
  }
  auto seg_move = [&](size_t s) { return std::max(move[s], move[(s + 1) % n]); };
  for (size_t a = 0; a < n; ++a)
    for (size_t b = a + 2; b < n; ++b) {
      if (a == 0 && b == n - 1) continue;  // adjacent across the closing point
      if (!all && seg_move(a) == 0 && seg_move(b) == 0) continue;  // as they were, already checked
      const size_t a1 = (a + 1) % n, b1 = (b + 1) % n;
      const double d0 = core::closest_points_segment_segment(&before[4 * a], &before[4 * a1], &before[4 * b],
                                                             &before[4 * b1], 4).distance;
      const double d1 = core::closest_points_segment_segment(&after[4 * a], &after[4 * a1], &after[4 * b],
                                                             &after[4 * b1], 4).distance;
      if (!(d1 > 0)) return ::testing::AssertionFailure() << "segments " << a << " and " << b << " meet in R^4";
      if (!(d0 + d1 > seg_move(a) + seg_move(b)))
        return ::testing::AssertionFailure() << "segments " << a << " and " << b << " may have passed through each other";
    }
  return ::testing::AssertionSuccess();
}

struct StringRun {
  std::string before, after;  // the shadow's knot name
  bool embedded = true;
  std::string why;
  double moved = 0;  // the largest vertex move [su]
};

// The untie drag (tests/data/demos/untie_string4d.csv) on the scene's string, w scaled by
// amplitude (0: the string lies in R^3 and its strands meet in R^4 where they cross).
void untie(StringRun& out, double amplitude) {
  ScriptedModeRig rig;
  rig.load_scene(scene("untie_string4d.json"));
  std::string error;
  if (amplitude != 0.5) {
    ASSERT_TRUE(loader::set_param_text(rig.scene.items()[0].object->get()->parameters(), "amplitude",
                                       std::to_string(amplitude), &error)) << error;
    ASSERT_TRUE(rig.scene.rebuild(0, &error)) << error;
  }
  std::vector<double> last = points4(*rig.scene.items().at(0).curves.at(0));
  const std::vector<double> first = last;
  out.before = test::knot_type(first, 4, rig.scene.view()).name;
  ASSERT_TRUE(stayed_embedded(first, first, true));
  rig.host_calibration = true;
  rig.start("shadow_edit", {{"preserve_type", "off"}, {"preserve_embedding", "on"}, {"radius", "0.3"}},
            path_file("untie_string4d.csv"));
  ASSERT_NEAR(rig.su_per_m, 16.5, 0.05) << "the path file's metres are for this calibration";
  for (int f = 0; f < 170; ++f) {  // 2.8 s, a frame at a time
    rig.run(1.0 / 60);
    const std::vector<double> now = points4(*rig.scene.items().at(0).curves.at(0));
    if (out.embedded) {
      const ::testing::AssertionResult r = stayed_embedded(last, now);
      if (!r) out.embedded = false, out.why = r.message();
    }
    last = now;
  }
  for (size_t v = 0; v < first.size() / 4; ++v) {
    double d2 = 0;
    for (int i = 0; i < 4; ++i) d2 += (last[4 * v + i] - first[4 * v + i]) * (last[4 * v + i] - first[4 * v + i]);
    out.moved = std::max(out.moved, std::sqrt(d2));
  }
  out.after = test::knot_type(last, 4, rig.scene.view()).name;
  EXPECT_EQ(rig.scene.undo_count(), 1u) << "one grab";
  EXPECT_TRUE(rig.refusals.empty()) << rig.refusals.front();
}

TEST(demonstrations, untie_string4d_its_trefoil_shadow_becomes_0_1_and_the_string_never_meets_itself) {
  StringRun r;
  untie(r, 0.5);
  EXPECT_EQ(r.before, "3_1");
  EXPECT_EQ(r.after, "0_1");
  EXPECT_TRUE(r.embedded) << r.why;
  EXPECT_GT(r.moved, 0.3);
}

// Figure 6.6 (a): in R^3 (w = 0 everywhere) the same push is stopped at the lower strand.
TEST(demonstrations, untie_string4d_the_same_push_on_a_string_in_r3_is_stopped_and_it_stays_3_1) {
  StringRun r;
  untie(r, 0.0);
  EXPECT_EQ(r.before, "3_1");
  EXPECT_EQ(r.after, "3_1");
  EXPECT_TRUE(r.embedded) << r.why;
  EXPECT_GT(r.moved, 0.05) << "the strand should have moved up to the obstacle";
}


// [SECTION] the spun trefoil cannot be untied (6.2.3.2)

struct SpunRun {
  bool embedded_before = false, embedded_after = false;
  std::string problem;
  unsigned long long colourings_before = 0, colourings_after = 0;  // Fox 3-colourings
  std::string diagram_after;  // the after diagram's curves, for messages
  double moved = 0;           // the largest vertex move [su]
  double refused = 0;         // the mode's refused_moves
};

unsigned long long three_colourings(const core::SurfaceDiagram& d) {
  for (const core::FoxColourings& c : d.colourings)
    if (c.n == 3) return c.count;
  return 0;
}

// The two pulls of tests/data/demos/untie_spun_trefoil.csv through shadow_edit.
void pull_spun_trefoil(SpunRun& out, bool preserve_embedding) {
  ScriptedModeRig rig;
  rig.load_scene(scene("untie_spun_trefoil.json"));
  const auto before = rig.scene.items().at(0).surfaces.at(0);
  const core::View4 view = rig.scene.view();
  out.embedded_before = core::check_embedded_r4(*before).embedded;
  out.colourings_before = three_colourings(core::surface_diagram(*before, view));
  rig.host_calibration = true;
  rig.start("shadow_edit", {{"preserve_embedding", preserve_embedding ? "on" : "off"}}, path_file("untie_spun_trefoil.csv"));
  ASSERT_NEAR(rig.su_per_m, 35.36, 0.05) << "the path file's metres are for this calibration";
  rig.run(5.3);
  const auto after = rig.scene.items().at(0).surfaces.at(0);
  for (size_t v = 0; v < before->positions.size(); ++v)
    out.moved = std::max(out.moved, glm::length(after->positions[v] - before->positions[v]));
  const core::EmbeddingCheck e = core::check_embedded_r4(*after);
  out.embedded_after = e.embedded;
  out.problem = e.problem;
  const core::SurfaceDiagram d = core::surface_diagram(*after, view);
  out.colourings_after = three_colourings(d);
  out.diagram_after = d.curves_summary() + (d.problem.empty() ? "" : "; " + d.problem);
  sb::IParameters* p = rig.mode->get()->parameters();
  for (uint32_t i = 0; i < p->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (p->info(i, &info) == SB_OK && std::strcmp(info.id, "refused_moves") == 0) p->get(i, &out.refused);
  }
  EXPECT_EQ(rig.scene.undo_count(), 2u) << "two grabs";
  EXPECT_TRUE(rig.refusals.empty()) << rig.refusals.front();
}

TEST(demonstrations, untie_spun_trefoil_pulls_leave_it_embedded_and_knotted_with_9_three_colourings) {
  SpunRun r;
  pull_spun_trefoil(r, true);
  ASSERT_TRUE(r.embedded_before);
  ASSERT_EQ(r.colourings_before, 9u);
  EXPECT_TRUE(r.embedded_after) << r.problem;
  EXPECT_EQ(r.colourings_after, 9u) << r.diagram_after;
  EXPECT_GT(r.moved, 2.0) << "the second pull should have gone through the shadow";
  EXPECT_GT(r.refused, 0.0) << "the first pull should have run into the surface";
}

// Without preserve_embedding the first pull goes on through the surface in R^4.
TEST(demonstrations, untie_spun_trefoil_the_same_pulls_without_preserve_embedding_make_it_meet_itself) {
  SpunRun r;
  pull_spun_trefoil(r, false);
  EXPECT_FALSE(r.embedded_after);
  EXPECT_EQ(r.refused, 0.0);
}

// [SECTION] deforming the flat torus (6.2.3.3)

// The flat torus x(u, v) = (cos u, sin u, cos v, sin v) seen with the x-w plane turned:
// its shadow is a tube around the (x, y) circle whose cross-section, an ellipse from
// (cos v, sin v), keeps one direction in the screen. Where the circle runs along that
// direction the tube folds over itself: two double curves, each between two pinch
// points. The target turns the cross-section with the circle (its sin v part along the
// radial direction, length kRadial), an embedded torus in the shadow; w is never touched.
constexpr double kRadial = 0.4;  // [su]: below the centre ellipse's smallest curvature radius
constexpr int kRounds = 8;

struct TorusTargets {
  std::vector<double> from, to;  // per vertex: start and target shadow, #V by 3
  std::vector<double> w;         // per vertex: its w (held)
};

TorusTargets torus_targets(const core::Surface& s, const core::View4& view) {
  TorusTargets t;
  auto shadow = [&](const glm::dvec4& p) { return core::project(view, p).position; };
  const glm::dvec3 z_dir = glm::normalize(shadow({0, 0, 1, 0}));
  const glm::dvec3 offset = shadow({0, 0, 0, 1});  // where sin v points in the shadow
  auto radial = [&](double u) {
    glm::dvec3 c = shadow({std::cos(u), std::sin(u), 0, 0});
    return glm::normalize(c - glm::dot(c, z_dir) * z_dir);
  };
  const double sign = glm::dot(offset, radial(0)) >= 0 ? 1.0 : -1.0;  // the side at u = 0 keeps its direction
  for (const glm::dvec4& p : s.positions) {
    const double u = std::atan2(p.y, p.x), v = std::atan2(p.w, p.z);
    const glm::dvec3 a = shadow(p);
    const glm::dvec3 b = a - std::sin(v) * offset + std::sin(v) * kRadial * sign * radial(u);
    t.from.insert(t.from.end(), {a.x, a.y, a.z});
    t.to.insert(t.to.end(), {b.x, b.y, b.z});
    t.w.push_back(core::project(view, p).w);
  }
  return t;
}

TEST(demonstrations, deform_torus_until_its_shadow_has_no_self_intersections_and_stays_embedded) {
  ScriptedModeRig rig;
  rig.load_scene(scene("deform_torus.json"));
  const auto surface0 = rig.scene.items().at(0).surfaces.at(0);
  const core::View4 view = rig.scene.view();
  // Two double curves, each an arc between two pinch points (branch points).
  ASSERT_EQ(core::shadow_self_intersections(*surface0, view).size(), 2u);
  const core::SurfaceDiagram d0 = core::surface_diagram(*surface0, view);
  ASSERT_EQ(d0.arcs, 2u) << d0.curves_summary();
  ASSERT_EQ(d0.branch_points, 4u) << d0.curves_summary();
  ASSERT_TRUE(core::check_embedded_r4(*surface0).embedded);

  const TorusTargets t = torus_targets(*surface0, view);
  std::vector<double> p4;
  for (const glm::dvec4& p : surface0->positions) p4.insert(p4.end(), {p.x, p.y, p.z, p.w});
  std::vector<uint32_t> tris;
  for (const auto& f : surface0->triangles) tris.insert(tris.end(), {f.x, f.y, f.z});
  shadow_edit::SurfaceEditor editor(p4, tris, 1e-3);
  const glm::dmat4 back = glm::transpose(view.rotation);  // orthographic: R^-1 = R^T
  const size_t n = surface0->positions.size();
  uint32_t refused = 0;
  // Round k drags every vertex (alone: no falloff) to k/kRounds of the way, its w held.
  for (int k = 1; k <= kRounds; ++k) {
    const double f = double(k) / kRounds;
    for (size_t v = 0; v < n; ++v) {
      glm::dvec3 s;
      for (int i = 0; i < 3; ++i) s[i] = t.from[3 * v + i] + f * (t.to[3 * v + i] - t.from[3 * v + i]);
      const glm::dvec4 target = back * glm::dvec4(s, t.w[v]);
      const double* now = &editor.positions()[4 * v];
      const double delta[4] = {target.x - now[0], target.y - now[1], target.z - now[2], target.w - now[3]};
      if (!editor.drag(uint32_t(v), delta, 0, true)) ++refused;
    }
  }
  // Through the scene-editing service, as the mode hands its drags to the host.
  const uint64_t id = rig.scene.items().at(0).surface_meta.at(0).id;
  ASSERT_EQ(rig.edit.begin_edit("deform"), SB_OK);
  ASSERT_EQ(rig.edit.replace_positions(id, editor.positions().data(), uint32_t(n), 4), SB_OK);
  ASSERT_EQ(rig.edit.commit_edit(), SB_OK);
  const auto surface1 = rig.scene.items().at(0).surfaces.at(0);
  ASSERT_NE(surface1, surface0);

  EXPECT_EQ(refused, 0u) << "the deformation is an isotopy with room to spare: no drag should meet the surface";
  for (size_t v = 0; v < n; ++v)
    EXPECT_NEAR(core::project(view, surface1->positions[v]).w, t.w[v], 1e-9) << "vertex " << v << ": its w moved";
  EXPECT_TRUE(core::shadow_self_intersections(*surface1, view).empty()) << "the shadow still meets itself";
  const core::EmbeddingCheck e = core::check_embedded_r4(*surface1);
  EXPECT_TRUE(e.embedded) << e.problem;
  EXPECT_TRUE(rig.refusals.empty()) << rig.refusals.front();
}


}  // namespace
}  // namespace sb::modes_test
