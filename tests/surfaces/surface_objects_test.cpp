// The surface objects through the ABI: topology, Euler characteristic,
// tangents, embedding in R^4 and the self-intersections of their 3D shadows, at the
// default resolution and at 4x each resolution parameter.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <core/geometry_ops.h>
#include <core/so4.h>
#include <core/surface_intersections.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::loader {
namespace {

using core::Surface;

struct Harness {
  PluginRegistry registry;
  HostLog log;
  ServiceTable services;
  PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() {
    log.set_echo(false);
    registry.scan({SB_TEST_PLUGIN_DIR});
  }
};

Harness& harness() {
  static Harness h;
  return h;
}

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Builds object `id` with the given parameter texts; `scale` multiplies every parameter
// whose id starts with "resolution".
core::Geometry build(const std::string& id, const std::map<std::string, std::string>& params, int scale = 1) {
  std::string error;
  auto obj = harness().host.create_object(id, &error);
  EXPECT_TRUE(obj) << id << ": " << error;
  core::Geometry g;
  if (!obj) return g;
  for (const auto& [k, v] : params) EXPECT_TRUE(set_param_text(obj->get()->parameters(), k, v, &error)) << error;
  if (scale != 1)
    for (const ParamValue& p : read_params(obj->get()->parameters()))
      if (p.id.rfind("resolution", 0) == 0) {
        EXPECT_TRUE(set_param_text(obj->get()->parameters(), p.id, std::to_string(int(p.number) * scale), &error))
            << error;
      }
  EXPECT_TRUE(build_geometry(*obj, &g, &error)) << id << ": " << error;
  return g;
}

struct Expect {
  bool closed, orientable, embedded;
  int euler;
  size_t min_triangles = 0;  // thesis Table 4.1, where it names the object
};

// Largest distance of a unit edge direction from the span of the vertex's tangents (0
// when the tangents span the mesh's tangent plane), and whether every triangle winds
// positively in the vertex's (tangent_u, tangent_v) frame.
struct TangentFit {
  double worst_residual = 0;
  size_t negative_corners = 0;
};
TangentFit fit_tangents(const Surface& s) {
  TangentFit fit;
  for (const auto& t : s.triangles)
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = t[c], b = t[(c + 1) % 3], d = t[(c + 2) % 3];
      const glm::dvec4 tu = s.tangent_u[a], tv = s.tangent_v[a];
      // Orthonormal basis of span(tu, tv).
      const glm::dvec4 q1 = glm::normalize(tu);
      const glm::dvec4 q2 = glm::normalize(tv - glm::dot(tv, q1) * q1);
      double coords[2][2];
      const glm::dvec4 edges[2] = {s.positions[b] - s.positions[a], s.positions[d] - s.positions[a]};
      for (int k = 0; k < 2; ++k) {
        const glm::dvec4 e = glm::normalize(edges[k]);
        const glm::dvec4 r = e - glm::dot(e, q1) * q1 - glm::dot(e, q2) * q2;
        fit.worst_residual = std::max(fit.worst_residual, glm::length(r));
        coords[k][0] = glm::dot(e, q1);
        coords[k][1] = glm::dot(e, q2);
      }
      // (q1, q2) has the orientation of (tu, tv) since q2 . tv > 0.
      if (coords[0][0] * coords[1][1] - coords[0][1] * coords[1][0] <= 0) ++fit.negative_corners;
    }
  return fit;
}

void check_surface(const Surface& s, const Expect& e, const std::string& what, double residual_limit) {
  SCOPED_TRACE(what + " (" + s.name + ")");
  const core::MeshCheck m = core::check_mesh(s);
  EXPECT_TRUE(m.manifold) << m.problem;
  EXPECT_EQ(m.closed, e.closed) << m.boundary_edges << " boundary edges; " << m.problem;
  EXPECT_EQ(m.orientable, e.orientable) << m.problem;
  EXPECT_EQ(m.consistently_oriented, e.orientable) << m.problem;
  EXPECT_EQ(m.euler_characteristic, e.euler);
  // What the object declared agrees with what the mesh is.
  EXPECT_EQ(s.euler_characteristic, e.euler);
  EXPECT_EQ(s.closed, e.closed);
  EXPECT_EQ(s.orientable, e.orientable);
  EXPECT_EQ(s.embedded, e.embedded);
  EXPECT_GE(s.triangles.size(), e.min_triangles);
  // (u,v) and 4D tangents on every vertex, the tangents spanning the surface's plane.
  ASSERT_EQ(s.uv.size(), s.positions.size());
  ASSERT_EQ(s.tangent_u.size(), s.positions.size());
  ASSERT_EQ(s.tangent_v.size(), s.positions.size());
  if (s.grid_u) {
    EXPECT_EQ(size_t(s.grid_u) * s.grid_v, s.positions.size());
  }
  for (size_t i = 0; i < s.positions.size(); ++i) {
    ASSERT_GT(glm::length(s.tangent_u[i]), 0) << "vertex " << i;
    ASSERT_GT(glm::length(s.tangent_v[i] - glm::dot(s.tangent_v[i], glm::normalize(s.tangent_u[i])) *
                                              glm::normalize(s.tangent_u[i])),
              0)
        << "vertex " << i << ": tangents parallel";
  }
  const TangentFit fit = fit_tangents(s);
  EXPECT_LT(fit.worst_residual, residual_limit);
  if (e.orientable) {
    EXPECT_EQ(fit.negative_corners, 0u) << "triangles winding against the tangent frame";
  }
  std::printf("  %-16s %-22s V=%6zu F=%6zu chi=%3d tangent residual %.3f\n", what.c_str(), s.name.c_str(),
              s.positions.size(), s.triangles.size(), m.euler_characteristic, fit.worst_residual);
}

void check_embedding(const std::vector<Surface>& parts, const std::string& what) {
  const auto t0 = std::chrono::steady_clock::now();
  const core::EmbeddingCheck c = core::check_embedded_r4(parts);
  EXPECT_TRUE(c.embedded) << what << ": " << c.problem;
  size_t f = 0;
  for (const auto& s : parts) f += s.triangles.size();
  std::printf("  %-16s R^4 check: %zu triangles, %zu candidate pairs, %.1f ms\n", what.c_str(), f, c.candidate_pairs,
              elapsed_ms(t0));
}

struct Case {
  std::string id;
  std::map<std::string, std::string> params;
  Expect expect;
  bool r4_at_4x = true;  // the R^4 check at 4x (all run it at the default resolution)
  // Tangent-plane residual limits at 1x and 4x. Twist-spun knots turn fast in u (k times
  // the spin), so the coarse default mesh of 4_1 k=3 sits near 0.57; at 4x all spun knots
  // converge (0.05-0.16) and get 0.2.
  double residual_1x = 0.45, residual_4x = 0.15;
};

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      {"flat_torus", {}, {true, true, true, 0, 900}},  // Table 4.1: the 4D torus, 900 polygons
      {"sphere", {{"rotate_xw", "30"}, {"centre_w", "0.5"}}, {true, true, true, 2}, false},
      {"spun_knot", {}, {true, true, true, 2, 2800}, true, 0.45, 0.2},
      {"spun_knot", {{"twist", "1"}}, {true, true, true, 2, 2800}, false, 0.45, 0.2},
      {"spun_knot", {{"twist", "2"}}, {true, true, true, 2, 2800}, false, 0.45, 0.2},
      {"spun_knot", {{"knot", "4_1"}, {"twist", "3"}}, {true, true, true, 2, 2800}, false, 0.6, 0.2},
      {"roman_surface", {}, {true, false, true, 1, 1600}},
      {"veronese_rp2", {}, {true, false, true, 1}, false},
      {"klein_bottle", {}, {true, false, true, 0}},
      {"ribbon", {}, {false, true, true, 0}},
      {"cloth", {}, {false, true, true, 1}, false},
      {"fermat", {}, {false, true, true, -3}},
      {"fermat", {{"n", "2"}}, {false, true, true, 0}, false},
      {"fermat", {{"n", "4"}}, {false, true, true, -8}, false},
  };
  return c;
}

std::string label(const Case& c) {
  std::string s = c.id;
  for (const auto& [k, v] : c.params) s += " " + k + "=" + v;
  return s;
}

class SurfaceObject : public ::testing::TestWithParam<size_t> {};

TEST_P(SurfaceObject, manifold_closed_oriented_euler_tangents_and_embedded_at_default_and_4x) {
  const Case& c = cases()[GetParam()];
  for (int scale : {1, 4}) {
    const core::Geometry g = build(c.id, c.params, scale);
    ASSERT_EQ(g.surfaces.size(), 1u) << label(c);
    const std::string what = label(c) + (scale == 1 ? "" : " 4x");
    // Tangent-plane error shrinks with the mesh: O(edge x curvature).
    check_surface(g.surfaces[0], c.expect, what, scale == 1 ? c.residual_1x : c.residual_4x);
    if (c.expect.embedded && (scale == 1 || c.r4_at_4x)) check_embedding(g.surfaces, what);
  }
}

INSTANTIATE_TEST_SUITE_P(objects, SurfaceObject, ::testing::Range(size_t(0), cases().size()),
                         [](const ::testing::TestParamInfo<size_t>& i) {
                           std::string s = label(cases()[i.param]);
                           for (char& ch : s)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return s;
                         });

TEST(chain, parts_are_spheres_and_ribbons_each_embedded_and_pairwise_disjoint_in_r4) {
  for (int scale : {1, 4}) {
    const core::Geometry g = build("chain", {{"links", "5"}}, scale);
    ASSERT_EQ(g.surfaces.size(), 5u);
    for (size_t i = 0; i < g.surfaces.size(); ++i)
      check_surface(g.surfaces[i], i % 2 == 0 ? Expect{true, true, true, 2} : Expect{false, true, true, 0},
                    std::string("chain") + (scale == 1 ? "" : " 4x"), scale == 1 ? 0.45 : 0.15);
    check_embedding(g.surfaces, std::string("chain") + (scale == 1 ? "" : " 4x"));
  }
  // The links really link: each ribbon meets the hyperplane w = 0 of the spheres inside
  // the balls of its two neighbours only (a sphere and a circle in R^4 link iff the
  // circle crosses the sphere's 3-ball an odd number of times).
  const core::Geometry g = build("chain", {{"links", "3"}}, 1);
  ASSERT_EQ(g.surfaces.size(), 3u);
  const Surface& ribbon = g.surfaces[1];
  int inside_first = 0, inside_second = 0;
  for (const auto& t : ribbon.triangles)
    for (int k = 0; k < 3; ++k) {
      const glm::dvec4 a = ribbon.positions[t[k]], b = ribbon.positions[t[(k + 1) % 3]];
      if (t[k] > t[(k + 1) % 3] || (a.w > 0) == (b.w > 0)) continue;
      const glm::dvec4 p = a + (b - a) * (a.w / (a.w - b.w));
      // Only the core row (v = 0) of the ribbon: uv.y == 0 at both ends.
      if (ribbon.uv[t[k]].y != 0 || ribbon.uv[t[(k + 1) % 3]].y != 0) continue;
      if (glm::length(glm::dvec3(p) - glm::dvec3(0, 0, 0)) < 1) ++inside_first;
      if (glm::length(glm::dvec3(p) - glm::dvec3(3, 0, 0)) < 1) ++inside_second;
    }
  EXPECT_EQ(inside_first, 1);
  EXPECT_EQ(inside_second, 1);
}

core::View4 generic_view() {
  core::View4 v;
  v.rotation = core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  return v;
}

size_t total_points(const std::vector<core::ShadowCurve>& cs) {
  size_t n = 0;
  for (const auto& c : cs) n += c.points.size();
  return n;
}

TEST(spun_trefoil, shadow_self_intersects_while_embedded_and_xw_rotation_changes_only_the_shadow) {
  for (int scale : {1, 4}) {
    const core::Geometry g = build("spun_knot", {}, scale);
    ASSERT_EQ(g.surfaces.size(), 1u);
    Surface s = g.surfaces[0];
    const core::View4 base = generic_view();
    const auto t0 = std::chrono::steady_clock::now();
    const auto curves = core::shadow_self_intersections(s, base);
    const double ms = elapsed_ms(t0);
    ASSERT_FALSE(curves.empty());
    size_t closed = 0;
    for (const auto& c : curves) {
      closed += c.closed;
      EXPECT_EQ(c.near_face.size(), c.closed ? c.points.size() : c.points.size() - 1);
    }
    std::printf("  spun trefoil%s: %zu triangles, %zu shadow curves (%zu closed, %zu points) in %.1f ms\n",
                scale == 1 ? "" : " 4x", s.triangles.size(), curves.size(), closed, total_points(curves), ms);
    // Illusory: the sheets are apart in w at the middle of every long curve.
    for (const auto& c : curves)
      if (c.points.size() > 8) {
        EXPECT_GT(c.near_w[c.points.size() / 2] - c.far_w[c.points.size() / 2], 1e-4);
      }
    const core::EmbeddingCheck base_check = core::check_embedded_r4(s);
    EXPECT_TRUE(base_check.embedded) << base_check.problem;
    if (scale != 1) continue;
    // XW rotations: the object itself rotated (R^4 check) and the view rotated (shadow).
    std::vector<size_t> signatures;
    for (double angle : {0.4, 0.9, 1.6}) {
      Surface r = s;
      const glm::dmat4 rot = core::plane_rotation(core::Plane::XW, angle);
      for (auto& p : r.positions) p = rot * p;
      const core::EmbeddingCheck c = core::check_embedded_r4(r);
      EXPECT_TRUE(c.embedded) << "xw " << angle << ": " << c.problem;
      core::View4 v = base;
      v.rotation = rot * base.rotation;
      const auto rc = core::shadow_self_intersections(s, v);
      signatures.push_back(total_points(rc) * 1000 + rc.size());
    }
    signatures.push_back(total_points(curves) * 1000 + curves.size());
    for (size_t i = 0; i + 1 < signatures.size(); ++i) EXPECT_NE(signatures[i], signatures[i + 1]);
  }
}

// Largest turning angle between consecutive segments of the grid line at spin angle 0
// (u = 0), walked in v: the spun knot's generating arc.
double max_turning_at_spin_zero(const Surface& s, size_t* points) {
  std::vector<std::pair<double, glm::dvec4>> line;
  for (size_t i = 0; i < s.positions.size(); ++i)
    if (s.uv[i].x == 0) line.push_back({s.uv[i].y, s.positions[i]});
  std::sort(line.begin(), line.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  *points = line.size();
  double worst = 0;
  for (size_t i = 1; i + 1 < line.size(); ++i) {
    const glm::dvec4 a = glm::normalize(line[i].second - line[i - 1].second);
    const glm::dvec4 b = glm::normalize(line[i + 1].second - line[i].second);
    worst = std::max(worst, std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)));
  }
  return worst;
}

// A smooth arc's sampled turning falls like 1/N; a corner or an under-resolved bend
// (the old hairpin out of the knot's window) keeps it from falling.
TEST(spun_knot, generating_arc_turning_falls_like_a_smooth_curve_for_k0_and_k2) {
  for (const char* k : {"0", "2"}) {
    double turn[2];
    for (int i = 0; i < 2; ++i) {
      const int nv = i == 0 ? 120 : 480;
      const core::Geometry g = build("spun_knot", {{"twist", k}, {"resolution_u", "8"}, {"resolution_v", std::to_string(nv)}});
      ASSERT_EQ(g.surfaces.size(), 1u);
      size_t points = 0;
      turn[i] = max_turning_at_spin_zero(g.surfaces[0], &points);
      EXPECT_GE(points, size_t(nv)) << "k=" << k;
    }
    std::printf("  spun knot k=%s: arc max turning %.4f at 120, %.4f at 480\n", k, turn[0], turn[1]);
    EXPECT_LT(turn[0], 0.5) << "k=" << k;
    EXPECT_LT(turn[1], 0.4 * turn[0]) << "k=" << k;
  }
}

TEST(roman_surface, steiner_shadow_self_intersects_but_the_r4_lift_is_embedded) {
  const core::Geometry g = build("roman_surface", {});
  ASSERT_EQ(g.surfaces.size(), 1u);
  core::View4 v;  // nearly Steiner's view: a small tilt keeps the view generic
  v.rotation = core::so4_from_angles({0.05, 0.03, 0.02, 0, 0, 0});
  const auto curves = core::shadow_self_intersections(g.surfaces[0], v);
  EXPECT_GE(curves.size(), 3u);  // the three double segments
  std::printf("  roman surface: %zu shadow curves, %zu points\n", curves.size(), total_points(curves));
  EXPECT_TRUE(core::check_embedded_r4(g.surfaces[0]).embedded);
  // Without the fourth coordinate the surface is Steiner's immersion, which does meet
  // itself: the R^4 check must see that.
  Surface flat = g.surfaces[0];
  for (auto& p : flat.positions) p.w = 0;
  EXPECT_FALSE(core::check_embedded_r4(flat).embedded);
}

TEST(string4d, a_closed_4d_curve_with_a_trefoil_shadow_and_arc_length) {
  const core::Geometry g = build("string4d", {});
  ASSERT_EQ(g.curves.size(), 1u);
  const core::Curve& c = g.curves[0];
  EXPECT_TRUE(c.closed);
  EXPECT_EQ(c.source_dim, 4u);
  ASSERT_EQ(c.arc_length.size(), c.positions.size());
  double wmin = HUGE_VAL, wmax = -HUGE_VAL;
  for (size_t i = 0; i < c.positions.size(); ++i) {
    wmin = std::min(wmin, c.positions[i].w);
    wmax = std::max(wmax, c.positions[i].w);
    if (i) {
      EXPECT_NEAR(c.arc_length[i] - c.arc_length[i - 1], glm::length(c.positions[i] - c.positions[i - 1]), 1e-9);
    }
  }
  EXPECT_NEAR(wmax - wmin, 1.0, 0.05);  // amplitude 0.5
}

TEST(objects, bad_parameters_fail_with_a_message_not_a_crash) {
  std::string error;
  auto obj = harness().host.create_object("spun_knot", &error);
  ASSERT_TRUE(obj) << error;
  ASSERT_TRUE(set_param_text(obj->get()->parameters(), "knot", "no_such_knot", &error)) << error;
  core::Geometry g;
  EXPECT_FALSE(build_geometry(*obj, &g, &error));
  auto kb = harness().host.create_object("klein_bottle", &error);
  ASSERT_TRUE(kb) << error;
  ASSERT_TRUE(set_param_text(kb->get()->parameters(), "tube_radius", "5", &error)) << error;
  EXPECT_FALSE(build_geometry(*kb, &g, &error));
}

}  // namespace
}  // namespace sb::loader
