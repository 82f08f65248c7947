// The curve objects (torus_knot, knot, link) loaded as plugins and built through the ABI:
// closed, smooth, embedded, carrying arc length, and of the right knot or link type in
// random views (Jones polynomial via sb::core::knots, against reference.json / Regina).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <core/knots/knot_diagram.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::loader {
namespace {

using core::knots::Polynomial;

struct Harness {
  PluginRegistry registry;
  HostLog log;
  ServiceTable services;
  PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() {
    log.set_echo(false);
    registry.scan({SB_TEST_PLUGIN_DIR});
  }
  std::string drained() {
    std::string all;
    log.drain([&](const LogLine& l) { all += l.text + "\n"; });
    return all;
  }
};

// Jones polynomials in x = t^(1/2): 3_1 .. 8_19 copied from
// tests/data/knots/reference.json (Regina 7.3); 9_33 is Regina's census knot 9ah_38
// (the only 9-crossing knot of determinant 61); links from Regina's ExampleLink.
const std::map<std::string, Polynomial>& reference() {
  static const std::map<std::string, Polynomial> r = {
      {"0_1", {0, {1}}},
      {"3_1", {2, {1, 0, 0, 0, 1, 0, -1}}},
      {"4_1", {-4, {1, 0, -1, 0, 1, 0, -1, 0, 1}}},
      {"5_1", {4, {1, 0, 0, 0, 1, 0, -1, 0, 1, 0, -1}}},
      {"5_2", {2, {1, 0, -1, 0, 2, 0, -1, 0, 1, 0, -1}}},
      {"6_1", {-4, {1, 0, -1, 0, 2, 0, -2, 0, 1, 0, -1, 0, 1}}},
      {"6_2", {-2, {1, 0, -1, 0, 2, 0, -2, 0, 2, 0, -2, 0, 1}}},
      {"6_3", {-6, {-1, 0, 2, 0, -2, 0, 3, 0, -2, 0, 2, 0, -1}}},
      {"7_1", {6, {1, 0, 0, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1}}},
      {"8_18", {-8, {1, 0, -4, 0, 6, 0, -7, 0, 9, 0, -7, 0, 6, 0, -4, 0, 1}}},
      {"8_19", {6, {1, 0, 0, 0, 1, 0, 0, 0, 0, 0, -1}}},
      {"9_33", {-10, {-1, 0, 3, 0, -6, 0, 9, 0, -10, 0, 11, 0, -9, 0, 7, 0, -4, 0, 1}}},
      {"hopf", {1, {-1, 0, 0, 0, -1}}},
      {"whitehead", {-7, {1, 0, -2, 0, 1, 0, -2, 0, 1, 0, -1}}},
      {"borromean", {-6, {-1, 0, 3, 0, -2, 0, 4, 0, -2, 0, 3, 0, -1}}},
  };
  return r;
}

const std::vector<std::string> kKnots = {"0_1", "3_1", "4_1", "5_1", "5_2", "6_1", "6_2",
                                         "6_3", "7_1", "8_18", "8_19", "9_33"};

bool same(const Polynomial& a, const Polynomial& b) {
  return a.min_power == b.min_power && a.coeffs == b.coeffs;
}

std::string text(const Polynomial& p) { return core::knots::to_string(p); }

// |V(-1)| with x = i: the determinant.
long long determinant(const Polynomial& p) {
  long long re = 0, im = 0;
  for (size_t k = 0; k < p.coeffs.size(); ++k) {
    const int e = ((p.min_power + int(k)) % 4 + 4) % 4;  // i^e
    const long long c = p.coeffs[k];
    if (e == 0) re += c;
    if (e == 1) im += c;
    if (e == 2) re -= c;
    if (e == 3) im -= c;
  }
  return std::llround(std::hypot(double(re), double(im)));
}

// A uniformly random rotation of R^3 (unit quaternion), acting on x, y, z; w fixed.
core::View4 random_view(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  double q[4] = {n(rng), n(rng), n(rng), n(rng)};
  const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& v : q) v /= len;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const double m[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
  core::View4 v;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) v.rotation[c][r] = m[r][c];  // glm is column-major
  return v;
}

core::Geometry build(Harness& h, const std::string& id, const std::map<std::string, std::string>& params) {
  std::string error;
  auto obj = h.host.create_object(id, &error);
  EXPECT_TRUE(obj) << error;
  core::Geometry g;
  if (!obj) return g;
  for (const auto& [k, v] : params) EXPECT_TRUE(set_param_text(obj->get()->parameters(), k, v, &error)) << error;
  EXPECT_TRUE(build_geometry(*obj, &g, &error)) << id << ": " << error;
  return g;
}

double extent(const core::Curve& c) {
  double m = 0;
  for (const auto& p : c.positions) m = std::max({m, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
  return 2 * m;
}

// Closed, arc length consistent, smooth (max turning angle per vertex), and the largest
// segment length; returns the max turning angle [rad].
double check_curve(const core::Curve& c, size_t points) {
  EXPECT_TRUE(c.closed) << c.name;
  EXPECT_EQ(c.positions.size(), points) << c.name;
  EXPECT_EQ(c.arc_length.size(), c.positions.size()) << c.name;
  const size_t n = c.positions.size();
  double turn = 0;
  for (size_t i = 0; i < n; ++i) {
    const glm::dvec3 a(c.positions[(i + n - 1) % n]), b(c.positions[i]), d(c.positions[(i + 1) % n]);
    const glm::dvec3 u = b - a, v = d - b;
    turn = std::max(turn, std::acos(std::clamp(glm::dot(u, v) / (glm::length(u) * glm::length(v)), -1.0, 1.0)));
    if (i > 0) {
      EXPECT_NEAR(c.arc_length[i] - c.arc_length[i - 1], glm::length(glm::dvec3(c.positions[i]) - glm::dvec3(a)), 1e-9)
          << c.name << " arc length at " << i;
    }
  }
  EXPECT_EQ(c.arc_length.front(), 0.0);
  return turn;
}

// Smallest distance between points of the curves that are not neighbours along the same
// curve (arc-length gap > 4 * gap), minus the longest segment: a lower bound on the
// distance between non-adjacent segments (every point of a segment is within half a
// segment of an end).
double clearance(const std::vector<core::Curve>& curves, double gap) {
  double seg = 0;
  for (const auto& c : curves)
    for (size_t i = 0; i < c.positions.size(); ++i)
      seg = std::max(seg, glm::length(glm::dvec3(c.positions[i]) - glm::dvec3(c.positions[(i + 1) % c.positions.size()])));
  double best = 1e300;
  for (size_t ci = 0; ci < curves.size(); ++ci)
    for (size_t cj = ci; cj < curves.size(); ++cj) {
      const auto &a = curves[ci], &b = curves[cj];
      const double total = a.arc_length.back() + glm::length(glm::dvec3(a.positions.back()) - glm::dvec3(a.positions.front()));
      for (size_t i = 0; i < a.positions.size(); ++i)
        for (size_t j = (ci == cj ? i + 1 : 0); j < b.positions.size(); ++j) {
          if (ci == cj) {
            const double ds = std::abs(a.arc_length[j] - a.arc_length[i]);
            if (std::min(ds, total - ds) < 4 * gap) continue;
          }
          const glm::dvec3 d = glm::dvec3(a.positions[i]) - glm::dvec3(b.positions[j]);
          best = std::min(best, glm::dot(d, d));
        }
    }
  return std::sqrt(best) - seg;
}

TEST(knot_objects, catalogue_knots_are_closed_smooth_and_embedded_at_default_and_4x_resolution) {
  Harness h;
  for (const std::string& name : kKnots)
    for (size_t points : {size_t(400), size_t(1600)}) {
      const auto g = build(h, "knot", {{"name", name}, {"points", std::to_string(points)}});
      ASSERT_EQ(g.curves.size(), 1u) << name;
      const core::Curve& c = g.curves[0];
      const double turn = check_curve(c, points);
      // Turning per segment shrinks with the resolution: a smooth curve, not a polygon.
      EXPECT_LT(turn, points == 400 ? 0.35 : 0.1) << name << " at " << points << " points";
      const double size = extent(c);
      EXPECT_GT(clearance(g.curves, 0.05 * size), 0.02 * size) << name << " at " << points << " points";
    }
}

TEST(knot_objects, catalogue_knots_have_the_reference_jones_in_20_random_views_and_mirrors_the_mirrored) {
  Harness h;
  std::mt19937 rng(20240611);
  for (const std::string& name : kKnots)
    for (bool mirror : {false, true}) {
      const auto g = build(h, "knot", {{"name", name}, {"mirror", mirror ? "true" : "false"}});
      ASSERT_EQ(g.curves.size(), 1u);
      const Polynomial want = mirror ? core::knots::mirror(reference().at(name)) : reference().at(name);
      const int views = mirror ? 5 : 20;
      Polynomial alex0;
      for (int v = 0; v < views; ++v) {
        std::string error;
        auto d = core::knots::analyse({&g.curves[0]}, random_view(rng), &error);
        ASSERT_TRUE(d) << name << ": " << error;
        const Polynomial j = core::knots::jones(*d);
        EXPECT_TRUE(same(j, want)) << name << (mirror ? " mirror" : "") << " view " << v << ": " << text(j)
                                   << " (want " << text(want) << ", " << d->crossings.size() << " crossings)";
        const Polynomial a = core::knots::alexander(*d);
        if (v == 0) alex0 = a;
        EXPECT_TRUE(same(a, alex0)) << name << " Alexander differs between views";
        long long det = 0;
        for (size_t k = 0; k < a.coeffs.size(); ++k) det += a.coeffs[k] * (((a.min_power + int(k)) % 2 == 0) ? 1 : -1);
        EXPECT_EQ(std::llabs(det), determinant(want)) << name << ": |Alexander(-1)| is the determinant";
      }
    }
}

TEST(knot_objects, catalogue_knots_keep_their_type_at_4x_resolution) {
  Harness h;
  std::mt19937 rng(7);
  for (const std::string& name : kKnots) {
    const auto g = build(h, "knot", {{"name", name}, {"points", "1600"}});
    ASSERT_EQ(g.curves.size(), 1u);
    for (int v = 0; v < 3; ++v) {
      std::string error;
      auto d = core::knots::analyse({&g.curves[0]}, random_view(rng), &error);
      ASSERT_TRUE(d) << error;
      EXPECT_TRUE(same(core::knots::jones(*d), reference().at(name))) << name;
    }
  }
}

TEST(knot_objects, torus_knots_T23_T25_T34_are_3_1_5_1_8_19_and_embedded) {
  Harness h;
  std::mt19937 rng(11);
  const struct {
    int p, q;
    const char* knot;
  } cases[] = {{2, 3, "3_1"}, {2, 5, "5_1"}, {3, 4, "8_19"}, {3, 2, "3_1"}, {2, -3, "3_1"}};
  for (const auto& t : cases) {
    const auto g = build(h, "torus_knot", {{"p", std::to_string(t.p)}, {"q", std::to_string(t.q)}});
    ASSERT_EQ(g.curves.size(), 1u);
    const double turn = check_curve(g.curves[0], 400);
    EXPECT_LT(turn, 0.2);
    EXPECT_GT(clearance(g.curves, 0.05 * extent(g.curves[0])), 0.02 * extent(g.curves[0]));
    // p, q > 0 is the chirality of reference.json; a negative q is the mirror image.
    const Polynomial want = t.q < 0 ? core::knots::mirror(reference().at(t.knot)) : reference().at(t.knot);
    for (int v = 0; v < 5; ++v) {
      std::string error;
      auto d = core::knots::analyse({&g.curves[0]}, random_view(rng), &error);
      ASSERT_TRUE(d) << error;
      EXPECT_TRUE(same(core::knots::jones(*d), want))
          << "T(" << t.p << "," << t.q << "): " << text(core::knots::jones(*d)) << " want " << text(want);
    }
  }
}

TEST(knot_objects, bad_parameters_non_coprime_pq_and_unknown_names_are_refused_with_the_reason) {
  Harness h;
  std::string error;
  {
    auto obj = h.host.create_object("torus_knot", &error);
    ASSERT_TRUE(obj) << error;
    ASSERT_TRUE(set_param_text(obj->get()->parameters(), "p", "2", &error));
    ASSERT_TRUE(set_param_text(obj->get()->parameters(), "q", "4", &error));
    core::Geometry g;
    EXPECT_FALSE(build_geometry(*obj, &g, &error));
    const std::string log = h.drained() + error;
    EXPECT_NE(log.find("not coprime"), std::string::npos) << log;
  }
  {
    auto obj = h.host.create_object("link", &error);
    ASSERT_TRUE(obj) << error;
    ASSERT_TRUE(set_param_text(obj->get()->parameters(), "name", "10_161", &error));
    core::Geometry g;
    EXPECT_FALSE(build_geometry(*obj, &g, &error));
    const std::string log = h.drained() + error;
    EXPECT_NE(log.find("unknown"), std::string::npos) << log;
    EXPECT_NE(log.find("10_161"), std::string::npos) << log;
  }
  // The knot table ends at 10_165 (KnotInfo's numbering) and says so.
  {
    auto obj = h.host.create_object("knot", &error);
    ASSERT_TRUE(obj) << error;
    ASSERT_TRUE(set_param_text(obj->get()->parameters(), "name", "10_166", &error));
    core::Geometry g;
    EXPECT_FALSE(build_geometry(*obj, &g, &error));
    const std::string log = h.drained() + error;
    EXPECT_NE(log.find("10_166"), std::string::npos) << log;
    EXPECT_NE(log.find("10_165"), std::string::npos) << log;
  }
  // A code that is not realisable names the code and the reason.
  {
    auto obj = h.host.create_object("knot", &error);
    ASSERT_TRUE(obj) << error;
    ASSERT_TRUE(set_param_text(obj->get()->parameters(), "code", "8 10 2 4 6", &error));
    core::Geometry g;
    EXPECT_FALSE(build_geometry(*obj, &g, &error));
    const std::string log = h.drained() + error;
    EXPECT_NE(log.find("8 10 2 4 6"), std::string::npos) << log;
    EXPECT_NE(log.find("realisable"), std::string::npos) << log;
  }
}

TEST(knot_objects, a_census_knot_by_rolfsen_name_is_built_as_that_knot) {
  Harness h;
  std::string error;
  auto obj = h.host.create_object("knot", &error);
  ASSERT_TRUE(obj) << error;
  ASSERT_TRUE(set_param_text(obj->get()->parameters(), "name", "10_161", &error));
  core::Geometry g;
  ASSERT_TRUE(build_geometry(*obj, &g, &error)) << error << h.drained();
  ASSERT_EQ(g.curves.size(), 1u);
  std::string err;
  const auto d = core::knots::analyse({&g.curves[0]}, core::View4{}, &err);
  ASSERT_TRUE(d) << err;
  EXPECT_GE(d->crossings.size(), 10u);
  // 10_161 (the Perko knot): Alexander t^-3 - 2t^-1 + 3 - 2t + t^3 (determinant 5), up to sign.
  const Polynomial a = core::knots::alexander(*d);
  const std::vector<long long> want{1, 0, -2, 3, -2, 0, 1};
  std::vector<long long> neg;
  for (long long c : want) neg.push_back(-c);
  EXPECT_TRUE(a.coeffs == want || a.coeffs == neg) << core::knots::to_string(a, "t");
}

TEST(knot_objects, links_have_their_components_linking_numbers_jones_and_no_intersections) {
  Harness h;
  std::mt19937 rng(3);
  const struct {
    const char* name;
    size_t components;
    int linking;  // |lk| of every pair
  } cases[] = {{"hopf", 2, 1}, {"whitehead", 2, 0}, {"borromean", 3, 0}, {"unlink", 2, 0}};
  for (const auto& t : cases) {
    const auto g = build(h, "link", {{"name", t.name}});
    ASSERT_EQ(g.curves.size(), t.components) << t.name;
    for (const auto& c : g.curves) EXPECT_LT(check_curve(c, 400), 0.35) << t.name;
    const double size = extent(g.curves[0]);
    EXPECT_GT(clearance(g.curves, 0.05 * size), 0.02 * size) << t.name;
    std::vector<const core::Curve*> ptrs;
    for (const auto& c : g.curves) ptrs.push_back(&c);
    for (int v = 0; v < 5; ++v) {
      std::string error;
      auto d = core::knots::analyse(ptrs, random_view(rng), &error);
      ASSERT_TRUE(d) << t.name << ": " << error;
      EXPECT_EQ(d->components, t.components);
      std::map<std::pair<uint32_t, uint32_t>, int> twice_lk;
      for (const auto& x : d->crossings)
        if (x.over_component != x.under_component)
          twice_lk[{std::min(x.over_component, x.under_component), std::max(x.over_component, x.under_component)}] += x.sign;
      for (uint32_t i = 0; i < t.components; ++i)
        for (uint32_t j = i + 1; j < t.components; ++j)
          EXPECT_EQ(std::abs(twice_lk[{i, j}]), 2 * t.linking) << t.name << " components " << i << "," << j;
      if (reference().count(t.name)) {
        EXPECT_TRUE(same(core::knots::jones(*d), reference().at(t.name)))
            << t.name << ": " << text(core::knots::jones(*d));
      }
    }
  }
}

}  // namespace
}  // namespace sb::loader
