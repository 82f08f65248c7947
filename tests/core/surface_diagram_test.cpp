// The broken surface diagram of knotted surfaces: double curves that are the view's, not
// the mesh's, and the Fox colourings and Alexander polynomial read from it, checked
// against the known values in 5 seeded random views and at two mesh resolutions each.
#include <core/surface_diagram.h>

#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "clifford_torus.h"
#include "plugin_geometry.h"

namespace sb::core {
namespace {

using Params = std::map<std::string, std::string>;

std::shared_ptr<const Surface> surface(const std::string& id, const Params& params) {
  Geometry g = test::build(id, params);
  EXPECT_EQ(g.surfaces.size(), 1u) << id;
  if (g.surfaces.empty()) return std::make_shared<Surface>();
  return std::make_shared<const Surface>(std::move(g.surfaces.at(0)));
}

std::vector<View4> random_views(uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<View4> views;
  for (int i = 0; i < 5; ++i) {
    View4 v;
    v.rotation = test::random_rotation(rng);
    views.push_back(v);
  }
  return views;
}

unsigned long long count_for(const SurfaceDiagram& d, int n) {
  for (const FoxColourings& f : d.colourings)
    if (f.n == n) return f.count;
  return 0;
}

std::string text(const SurfaceDiagram& d) { return d.curves_summary() + " | " + d.invariants_summary(); }

struct Known {
  std::string id;
  Params coarse, fine;
  unsigned long long c3, c5, c7;
  std::vector<long long> alexander;  // empty: not checked
};

// In every view the diagram either says why it has no invariants or has the known ones;
// most (at least 6 of the 10 views x resolutions) have them.
void expect_known(const Known& k, uint32_t seed) {
  const auto coarse = surface(k.id, k.coarse), fine = surface(k.id, k.fine);
  int with_invariants = 0;
  const auto views = random_views(seed);
  for (size_t vi = 0; vi < views.size(); ++vi)
    for (const auto* s : {&coarse, &fine}) {
      const SurfaceDiagram d = surface_diagram(**s, views[vi]);
      SCOPED_TRACE("view " + std::to_string(vi) + ", " + std::to_string((*s)->triangles.size()) +
                   " triangles: " + text(d));
      if (!d.has_invariants()) {
        EXPECT_FALSE(d.problem.empty());
        continue;
      }
      ++with_invariants;
      EXPECT_EQ(count_for(d, 3), k.c3);
      EXPECT_EQ(count_for(d, 5), k.c5);
      EXPECT_EQ(count_for(d, 7), k.c7);
      if (!k.alexander.empty()) {
        ASSERT_TRUE(d.alexander.has_value());
        EXPECT_EQ(d.alexander->coeffs, k.alexander);
      }
      // A non-trivial colouring, where there is one, uses at least three colours.
      for (const FoxColourings& f : d.colourings) {
        if (f.dimension <= 1) {
          EXPECT_TRUE(f.example.empty());
          continue;
        }
        ASSERT_EQ(f.example.size(), d.sheets);
        EXPECT_GE(std::set<int>(f.example.begin(), f.example.end()).size(), 3u);
      }
    }
  EXPECT_GE(with_invariants, 6) << "of 10 views x resolutions";
}

Params res(int u, int v, Params p = {}) {
  p["resolution_u"] = std::to_string(u);
  p["resolution_v"] = std::to_string(v);
  return p;
}

// Artin's spun trefoil has the trefoil's group: 3^2 3-colourings, Delta = t^2 - t + 1.
TEST(surface_diagram, spun_trefoil_has_the_trefoils_colourings_and_alexander_polynomial) {
  expect_known({"spun_knot", res(20, 70), res(28, 100), 9, 5, 7, {1, -1, 1}}, 11);
}

// Zeeman: the 1-twist-spun trefoil is unknotted.
TEST(surface_diagram, one_twist_spun_trefoil_is_unknotted) {
  expect_known({"spun_knot", res(20, 70, {{"twist", "1"}}), res(28, 100, {{"twist", "1"}}), 3, 5, 7, {1}}, 12);
}

// The meridian's k-th power is central: for even k the 3-colourings survive (Delta of the
// 2-twist-spun trefoil is 1 all the same: its Alexander module is Z[t]/(3, t + 1)).
TEST(surface_diagram, two_twist_spun_trefoil_keeps_its_3_colourings) {
  expect_known({"spun_knot", res(20, 70, {{"twist", "2"}}), res(28, 100, {{"twist", "2"}}), 9, 5, 7, {}}, 13);
}

// For even k the figure-eight's 5-colourings survive twist spinning; Zeeman: k = 1 unknots.
TEST(surface_diagram, two_twist_spun_figure_eight_keeps_its_5_colourings_and_one_twist_loses_them) {
  expect_known({"spun_knot", res(20, 70, {{"twist", "2"}, {"knot", "4_1"}}),
                res(28, 100, {{"twist", "2"}, {"knot", "4_1"}}), 3, 25, 7, {}},
               14);
  expect_known({"spun_knot", res(20, 70, {{"twist", "1"}, {"knot", "4_1"}}),
                res(28, 100, {{"twist", "1"}, {"knot", "4_1"}}), 3, 5, 7, {1}},
               15);
}

TEST(surface_diagram, clifford_torus_and_round_sphere_have_only_trivial_colourings) {
  expect_known({"flat_torus", res(30, 30), res(45, 45), 3, 5, 7, {1}}, 16);
  expect_known({"sphere", res(40, 20), res(60, 30), 3, 5, 7, {1}}, 17);
}

// What the colouring mode paints: the spun trefoil's sheets in at least three colours of a
// non-trivial 3-colouring; nothing for the unknotted 1-twist-spun trefoil.
TEST(surface_diagram, a_knotted_sphere_is_painted_in_three_colours) {
  const auto knotted = surface("spun_knot", res(20, 70)), unknotted = surface("spun_knot", res(20, 70, {{"twist", "1"}}));
  int painted = 0;
  for (const View4& v : random_views(11)) {
    const SurfaceDiagram d = surface_diagram(*knotted, v);
    if (!d.has_invariants()) continue;
    ++painted;
    int n = 0;
    const auto colours = colouring_triangle_colours(d, &n);
    ASSERT_EQ(colours.size(), knotted->triangles.size());
    EXPECT_EQ(n, 3);
    std::set<std::tuple<float, float, float>> distinct;
    for (const glm::vec3& c : colours) distinct.insert({c.r, c.g, c.b});
    EXPECT_GE(distinct.size(), 3u);
    const SurfaceDiagram u = surface_diagram(*unknotted, v);
    if (u.has_invariants()) {
      EXPECT_TRUE(colouring_triangle_colours(u).empty());
    }
  }
  EXPECT_GE(painted, 3);
}

// The double curves are the view's: closed curves, arcs and branch points agree between
// resolutions wherever both views are generic (exact predicates chain every segment).
TEST(surface_diagram, double_curve_counts_agree_across_resolutions) {
  struct Case {
    std::string id;
    Params coarse, fine;
  };
  const std::vector<Case> cases = {{"flat_torus", res(30, 30), res(45, 45)},
                                   {"spun_knot", res(20, 70), res(28, 100)},
                                   {"sphere", res(40, 20), res(60, 30)}};
  int compared = 0;
  for (const Case& c : cases) {
    const auto a = surface(c.id, c.coarse), b = surface(c.id, c.fine);
    for (const View4& v : random_views(21)) {
      const SurfaceDiagram da = surface_diagram(*a, v), db = surface_diagram(*b, v);
      SCOPED_TRACE(c.id + ": " + text(da) + " / " + text(db));
      EXPECT_EQ(da.boundary_ends, 0u);  // closed surfaces: every arc ends at branch points
      if (!da.generic || !db.generic) continue;
      ++compared;
      EXPECT_EQ(da.closed_curves, db.closed_curves);
      EXPECT_EQ(da.arcs, db.arcs);
      EXPECT_EQ(da.branch_points, db.branch_points);
      EXPECT_EQ(da.branch_points, 2 * da.arcs);
    }
  }
  EXPECT_GE(compared, 10);
}

// Views near the axes (right angles in several planes, nudged by 1e-4), and the untying
// demonstration's: one piece of a double curve of the spun trefoil read its sheets' sides
// swapped, and the Alexander polynomial came out 1 while the 3-colourings (blind to that
// order) were the trefoil's. Any invariants such a view gives are the spun trefoil's.
TEST(surface_diagram, a_view_near_the_axes_gives_the_spun_trefoils_invariants_or_none) {
  std::string err;
  const auto r = parse_view("xy=0.01,yz=-3.141492653589793,zx=-1.5707963267948966,xw=-1.5707963267948966,"
                            "yw=0.0001,zw=-1.5706963267948966",
                            &err);
  ASSERT_TRUE(r) << err;
  View4 v;
  v.rotation = *r;
  for (const Params& p : {res(20, 70), res(28, 100)}) {
    const SurfaceDiagram d = surface_diagram(*surface("spun_knot", p), v);
    SCOPED_TRACE(text(d));
    if (!d.has_invariants()) {
      EXPECT_NE(d.problem.find("not a generic view"), std::string::npos);
      continue;
    }
    EXPECT_EQ(count_for(d, 3), 9u);
    ASSERT_TRUE(d.alexander);
    EXPECT_EQ(d.alexander->coeffs, (std::vector<long long>{1, -1, 1}));
  }
  // The untying demonstration's scene (16 x 80, xw = 0.6, yz = 0.4): a double curve steps
  // back along one short segment there; the chord it lies in decides the side, and the
  // view is generic with the spun trefoil's polynomial (it read 1).
  const auto r2 = parse_view("xw=0.6,yz=0.4", &err);
  ASSERT_TRUE(r2) << err;
  v.rotation = *r2;
  const SurfaceDiagram demo = surface_diagram(*surface("spun_knot", res(16, 80)), v);
  ASSERT_TRUE(demo.has_invariants()) << text(demo);
  EXPECT_EQ(count_for(demo, 3), 9u);
  ASSERT_TRUE(demo.alexander);
  EXPECT_EQ(demo.alexander->coeffs, (std::vector<long long>{1, -1, 1})) << text(demo);
}

// Perspective with the 4D eye inside the surface: vertices behind the eye are sent through
// infinity and the projected mesh is no shadow, so no invariants, and the reason is the eye
// (not the folds or overlaps the broken projection shows).
TEST(surface_diagram, a_perspective_view_with_the_surface_reaching_the_eye_has_no_invariants) {
  const auto spun = surface("spun_knot", res(20, 70));
  std::mt19937 rng(41);
  for (double eye : {1.0, 0.5}) {
    View4 v;
    v.rotation = test::random_rotation(rng);
    v.projection = Projection::Perspective;
    v.eye_distance = eye;
    const SurfaceDiagram d = surface_diagram(*spun, v);
    SCOPED_TRACE(text(d));
    EXPECT_FALSE(d.generic);
    EXPECT_FALSE(d.has_invariants());
    EXPECT_NE(d.problem.find("4D eye"), std::string::npos);
  }
}

// The Clifford torus (cos u, sin u, cos v, sin v) seen along w: its shadow is an annulus
// covered twice, folded along two circles. No curve count is given as if it were generic.
TEST(surface_diagram, identity_view_of_the_clifford_torus_is_not_generic) {
  for (int n : {24, 36}) {
    const SurfaceDiagram d = surface_diagram(*clifford_torus(n), View4{});
    SCOPED_TRACE(text(d));
    EXPECT_FALSE(d.generic);
    EXPECT_GT(d.coincident_pairs, 0u);
    EXPECT_NE(d.problem.find("not a generic view"), std::string::npos);
    EXPECT_FALSE(d.has_invariants());
  }
  const SurfaceDiagram plugin = surface_diagram(*surface("flat_torus", {}), View4{});
  EXPECT_FALSE(plugin.generic) << text(plugin);
}

}  // namespace
}  // namespace sb::core
