// Tests of host/core/knots: crossings, writhe, codes, degenerate views, Jones, Alexander,
// identification. Reference values: tests/data/knots/reference.json (Regina 7.3).
#include "core/knots/knot_diagram.h"
#include "core/knots/curve_embedding.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sb::core::knots {
namespace {

constexpr double PI = std::numbers::pi;

Curve closed_curve(const std::function<glm::dvec3(double)>& f, int n, double phase = 0.37) {
  Curve c;
  c.closed = true;
  for (int i = 0; i < n; ++i) {
    const glm::dvec3 p = f(2.0 * PI * (i + phase) / n);
    c.positions.emplace_back(p, 0.0);
  }
  return c;
}

// T(2,q) on a torus: q crossings in the top view.
Curve torus_2q(int q, int n = 400) {
  return closed_curve([q](double t) {
    return glm::dvec3((2 + std::cos(q * t)) * std::cos(2 * t), (2 + std::cos(q * t)) * std::sin(2 * t), std::sin(q * t));
  }, n);
}
Curve figure_eight(int n = 400) {
  return closed_curve([](double t) {
    return glm::dvec3((2 + std::cos(2 * t)) * std::cos(3 * t), (2 + std::cos(2 * t)) * std::sin(3 * t), std::sin(4 * t));
  }, n);
}
Curve mirrored(Curve c) {
  for (auto& p : c.positions) p.z = -p.z;
  return c;
}

nlohmann::json reference() {
  std::ifstream in(SB_KNOTS_REFERENCE);
  return nlohmann::json::parse(in);
}
Polynomial ref_jones(const std::string& name) {
  const auto j = reference()["knots"][name]["jones_x"];
  return Polynomial{j["min_power"].get<int>(), j["coeffs"].get<std::vector<long long>>()};
}
Polynomial table_alexander(const std::string& name) {
  std::ifstream in(SB_KNOTS_TABLE);
  const auto j = nlohmann::json::parse(in)["knots"][name]["alexander"];
  return Polynomial{j["min_power"].get<int>(), j["coeffs"].get<std::vector<long long>>()};
}

KnotDiagram must_analyse(const Curve& c, const View4& v = {}) {
  std::string err;
  auto d = analyse({&c}, v, &err);
  EXPECT_TRUE(d.has_value()) << err;
  return d.value_or(KnotDiagram{});
}

// A view rotation whose 3x3 block keeps orientation or not: the shadow of a w = 0 curve is
// the image under that block, so det < 0 mirrors the knot.
double det3(const glm::dmat4& r) {
  const glm::dmat3 m{glm::dvec3(r[0]), glm::dvec3(r[1]), glm::dvec3(r[2])};
  return glm::determinant(m);
}

TEST(analyse, trefoil_has_3_crossings_and_writhe_3_by_handedness) {
  const Curve t = torus_2q(3);
  const KnotDiagram d = must_analyse(t);
  EXPECT_EQ(d.crossings.size(), 3u);
  EXPECT_EQ(std::abs(d.writhe), 3);
  EXPECT_FALSE(d.perturbed);
  const KnotDiagram m = must_analyse(mirrored(t));
  EXPECT_EQ(m.writhe, -d.writhe);
  // Positive writhe = right-handed = the chirality reference.json lists (x^2 + x^6 - x^8).
  EXPECT_EQ(jones(d.writhe > 0 ? d : m), ref_jones("3_1"));
}

TEST(analyse, a_non_finite_view_is_refused_with_a_sentence_before_any_work) {
  const Curve t = torus_2q(3);
  View4 v;
  v.rotation[0][0] = std::nan("");
  std::string err;
  EXPECT_FALSE(analyse({&t}, v, &err));
  EXPECT_NE(err.find("view rotation is not finite"), std::string::npos) << err;
  v.rotation = glm::dmat4(1.0);
  v.rotation[1][1] = 1e308, v.rotation[1][0] = 1e308;  // finite, but the shadow overflows
  EXPECT_FALSE(analyse({&t}, v, &err));
  EXPECT_NE(err.find("shadow is not finite"), std::string::npos) << err;
}

TEST(analyse, cinquefoil_has_5_crossings) {
  const KnotDiagram d = must_analyse(torus_2q(5));
  EXPECT_EQ(d.crossings.size(), 5u);
  EXPECT_EQ(std::abs(d.writhe), 5);
}

TEST(analyse, figure_eight_has_4_crossings_and_writhe_0) {
  const KnotDiagram d = must_analyse(figure_eight());
  EXPECT_EQ(d.crossings.size(), 4u);
  EXPECT_EQ(d.writhe, 0);
  EXPECT_FALSE(d.perturbed);
}

TEST(analyse, crossings_are_numbered_by_first_passage_and_alternate_for_trefoil) {
  const KnotDiagram d = must_analyse(torus_2q(3));
  ASSERT_EQ(d.passages.size(), 1u);
  ASSERT_EQ(d.passages[0].size(), 6u);
  uint32_t seen = 0;
  for (size_t i = 0; i < 6; ++i) {
    const Passage& p = d.passages[0][i];
    if (p.crossing > seen) {
      EXPECT_EQ(p.crossing, ++seen);  // new crossings appear as 1, 2, 3
    }
    EXPECT_NE(p.over, d.passages[0][(i + 1) % 6].over);    // alternating diagram
  }
  for (const Crossing& c : d.crossings) {
    EXPECT_GT(c.over_z, c.under_z);
    EXPECT_GE(c.over_t, 0.0);
    EXPECT_LT(c.over_t, 1.0);
  }
}

// The analysis refuses a view whose candidate segment pairs exceed a budget linear in the
// segment count, so a quadratic search would fail here, not merely run slowly (timings
// belong in bench/, not in a pass/fail test on a shared machine).
TEST(analyse, thousands_of_segments_stay_within_the_linear_work_budget) {
  const Curve t = torus_2q(5, 20000);
  const KnotDiagram d = must_analyse(t);
  EXPECT_EQ(d.crossings.size(), 5u);
}

// [degenerate views]

// A rotation taking unit vector dir to +z (orientation preserving).
glm::dmat4 look_along(glm::dvec3 dir) {
  dir = glm::normalize(dir);
  glm::dvec3 a = std::abs(dir.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 e1 = glm::normalize(glm::cross(a, dir)), e2 = glm::cross(dir, e1);
  glm::dmat4 r(1.0);
  for (int c = 0; c < 3; ++c) r[c][0] = e1[c], r[c][1] = e2[c], r[c][2] = dir[c];
  return r;
}

TEST(analyse, view_along_a_segment_is_detected_and_perturbed) {
  const Curve t = torus_2q(3, 60);
  View4 v;
  v.rotation = look_along(glm::dvec3(t.positions[7] - t.positions[6]));
  const KnotDiagram d = must_analyse(t, v);
  EXPECT_TRUE(d.perturbed);
  EXPECT_NE(d.note.find("along"), std::string::npos) << d.note;
  EXPECT_EQ(jones(d), jones(must_analyse(t)));
}

TEST(analyse, crossing_exactly_at_a_vertex_is_detected_and_perturbed) {
  Curve t = torus_2q(3, 90);
  const KnotDiagram d0 = must_analyse(t);
  ASSERT_EQ(d0.crossings.size(), 3u);
  // Insert a vertex on the under strand at the crossing point itself.
  const Crossing& c = d0.crossings[0];
  const size_t n = t.positions.size(), i = c.under_segment;
  const glm::dvec4 p = t.positions[i] + c.under_t * (t.positions[(i + 1) % n] - t.positions[i]);
  t.positions.insert(t.positions.begin() + static_cast<long>(i) + 1, p);
  const KnotDiagram d = must_analyse(t);
  EXPECT_TRUE(d.perturbed);
  EXPECT_NE(d.note.find("vertex"), std::string::npos) << d.note;
  EXPECT_EQ(d.crossings.size(), 3u);
  EXPECT_EQ(d.writhe, d0.writhe);
}

TEST(analyse, triple_point_is_detected_and_perturbed) {
  // Three diameters through the origin at heights 0, 1, 2, joined outside the unit circle on
  // rings of radius 3, 4, 5.
  Curve c;
  c.closed = true;
  for (int k = 0; k < 3; ++k) {
    const double a0 = k * PI / 3, a1 = a0 + PI, next = k < 2 ? (k + 1) * PI / 3 + PI : PI;  // next strand's start
    const double z = k;
    c.positions.emplace_back(std::cos(a1), std::sin(a1), z, 0);  // start of diameter k
    c.positions.emplace_back(std::cos(a0), std::sin(a0), z, 0);  // end (through the origin)
    const double r = 3.0 + k;
    const int steps = 24;
    for (int s = 0; s <= steps; ++s) {  // ring from a0 counter-clockwise to the next start
      const double a = a0 + (std::fmod(next - a0 + 4 * PI, 2 * PI)) * (s + 0.5) / (steps + 1);  // off the radii
      c.positions.emplace_back(r * std::cos(a), r * std::sin(a), z + 0.5 + 0.3 * s / steps, 0);
    }
  }
  const KnotDiagram d = must_analyse(c);
  EXPECT_TRUE(d.perturbed);
  EXPECT_NE(d.note.find("triple"), std::string::npos) << d.note;
  View4 v;
  v.rotation = plane_rotation(Plane::YZ, 0.05) * plane_rotation(Plane::ZX, 0.03);
  const KnotDiagram g = must_analyse(c, v);
  EXPECT_FALSE(g.perturbed);
  EXPECT_EQ(jones(d), jones(g));
}

TEST(analyse, real_self_intersection_is_an_error_not_a_code) {
  // A planar figure-of-eight curve: its two strands meet at the origin in 3D.
  const Curve c = closed_curve([](double t) { return glm::dvec3(std::sin(t), std::sin(t) * std::cos(t), 0.0); }, 200);
  std::string err;
  const auto d = analyse({&c}, View4{}, &err);
  EXPECT_FALSE(d.has_value());
  EXPECT_NE(err.find("intersects itself"), std::string::npos) << err;
}

// curves_meet is the curve's own fact, whatever the view: the planar figure-of-eight
// meets itself, the trefoil does not, nor does it when squashed flat in x (a shadow that a
// 4D view would flatten), and two linked circles do not meet each other.
TEST(curves_meet, finds_a_real_self_intersection_and_no_other) {
  const Curve eight = closed_curve([](double t) { return glm::dvec3(std::sin(t), std::sin(t) * std::cos(t), 0.0); }, 200);
  EXPECT_TRUE(curves_meet({&eight}));
  const Curve trefoil = torus_2q(3, 300);
  EXPECT_FALSE(curves_meet({&trefoil}));
  Curve squashed = trefoil;
  for (auto& p : squashed.positions) p.x *= 1e-6;
  EXPECT_FALSE(curves_meet({&squashed}));
  const Curve a = closed_curve([](double t) { return glm::dvec3(std::cos(t), std::sin(t), 0.0); }, 64),
              b = closed_curve([](double t) { return glm::dvec3(1 + std::cos(t), 0.0, std::sin(t)); }, 64);
  EXPECT_FALSE(curves_meet({&a, &b}));
  const Curve c = closed_curve([](double t) { return glm::dvec3(1 + std::cos(t), std::sin(t), 0.0); }, 64);
  EXPECT_TRUE(curves_meet({&a, &c}));  // coplanar circles crossing in two points
}

TEST(analyse, bad_input_gets_a_clear_error) {
  Curve c;
  c.closed = true;
  c.positions = {glm::dvec4(0), glm::dvec4(1, 0, 0, 0)};
  std::string err;
  EXPECT_FALSE(analyse({&c}, View4{}, &err).has_value());
  EXPECT_NE(err.find("points"), std::string::npos) << err;
}

// [invariants in random views]

void check_random_views(const Curve& c, const std::string& name, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ang(-PI, PI);
  const Polynomial ref = ref_jones(name), alex = table_alexander(name);
  int n = 0;
  while (n < 20) {
    View4 v;
    v.rotation = so4_from_angles({ang(rng), ang(rng), ang(rng), ang(rng), ang(rng), ang(rng)});
    const double det = det3(v.rotation);
    if (std::abs(det) < 0.2) continue;  // shadow of the 3D curve nearly flattened
    ++n;
    std::string err;
    const auto d = analyse({&c}, v, &err);
    ASSERT_TRUE(d) << err;
    // The curve's chirality: writhe-free check via the standard-view Jones.
    const Polynomial got = jones(*d);
    const Polynomial base = jones(must_analyse(c));
    EXPECT_EQ(got, det > 0 ? base : mirror(base)) << name << " view " << n << " det " << det;
    EXPECT_TRUE(got == ref || got == mirror(ref)) << name << ": " << to_string(got);
    EXPECT_EQ(alexander(*d), alex) << name << " view " << n;
  }
}

TEST(jones, torus_knots_and_figure_eight_match_reference_in_20_random_so4_views) {
  check_random_views(torus_2q(3, 300), "3_1", 1);
  check_random_views(torus_2q(5, 300), "5_1", 2);
  check_random_views(figure_eight(300), "4_1", 3);
}

// Views that all but flatten a 3D curve's shadow (a plane through w turned by nearly a
// right angle: det of the 3x3 block tiny, of either sign): the shadow is still the curve's
// image under that block, so its Jones polynomial is the curve's when det > 0 and the
// mirror's when det < 0, or, where the shadow is too flat to read, no diagram and a reason.
// Never the other chirality.
TEST(jones, nearly_flattening_4d_views_keep_the_shadows_chirality) {
  std::mt19937_64 rng(2718);
  std::uniform_real_distribution<double> ang(-PI, PI);
  int read = 0, total = 0;
  for (const Curve& c : {torus_2q(3, 300), torus_2q(5, 300), figure_eight(300)}) {
    const Polynomial base = jones(must_analyse(c));
    for (Plane flat : {Plane::XW, Plane::YW, Plane::ZW})
      for (double delta : {1e-5, 1e-6, 1e-7, 1e-8, 1e-9})
        for (double side : {-1.0, 1.0}) {
          View4 v;
          v.rotation = plane_rotation(flat, PI / 2 + side * delta) *
                       so4_from_angles({ang(rng), ang(rng), ang(rng), 0.0, 0.0, 0.0});
          const double det = det3(v.rotation);
          ++total;
          std::string err;
          const auto d = analyse({&c}, v, &err);
          if (!d) {
            EXPECT_FALSE(err.empty());
            continue;
          }
          ++read;
          EXPECT_EQ(jones(*d), det > 0 ? base : mirror(base))
              << "det " << det << " delta " << delta << " (" << d->crossings.size() << " crossings): " << d->note;
        }
  }
  EXPECT_GE(read, total / 2) << "of " << total << " nearly flat views";
}

// Perspective: the shadow of a curve wholly in front of the 4D eye is its image under a
// projective map, the knot itself (det > 0 here), however near the eye. A curve reaching
// the eye has no closed shadow, so no diagram is read from it: the polygon through its
// projected points is no image of the curve (with the eye at w = 0.3 or 0.1 it is an
// unknot's diagram).
TEST(analyse, a_perspective_view_with_the_curve_reaching_the_eye_is_refused) {
  const Curve c = torus_2q(3, 300);  // |x| <= 3
  const Polynomial base = jones(must_analyse(c));
  View4 v;
  v.rotation = plane_rotation(Plane::XW, 0.6) * plane_rotation(Plane::YZ, 0.3);  // w up to 3 sin 0.6 = 1.7
  v.projection = Projection::Perspective;
  v.eye_distance = 8.0;
  ASSERT_GT(det3(v.rotation), 0.0);
  EXPECT_EQ(jones(must_analyse(c, v)), base);
  v.eye_distance = 1.7;
  EXPECT_EQ(jones(must_analyse(c, v)), base);
  for (double eye : {1.0, 0.3, 0.1}) {
    v.eye_distance = eye;
    std::string err;
    const auto d = analyse({&c}, v, &err);
    EXPECT_FALSE(d) << "eye at w = " << eye << ": " << (d ? to_string(jones(*d)) : "");
    EXPECT_NE(err.find("4D eye"), std::string::npos) << err;
  }
}

TEST(jones, mirror_image_gives_mirrored_jones) {
  for (const Curve& c : {torus_2q(3), torus_2q(5), figure_eight()}) {
    const Polynomial a = jones(must_analyse(c)), b = jones(must_analyse(mirrored(c)));
    EXPECT_EQ(b, mirror(a));
  }
}

// V(T(2,q)) = t^((q-1)/2) (1 + t^2 - t^(q+1)... ) from V(T(p,q)) = t^((p-1)(q-1)/2)
// (1 - t^(p+1) - t^(q+1) + t^(p+q)) / (1 - t^2), in x = t^(1/2).
Polynomial torus_jones(int p, int q) {
  std::vector<long long> num(static_cast<size_t>(p + q + 1), 0);
  num[0] += 1, num[static_cast<size_t>(p + 1)] -= 1, num[static_cast<size_t>(q + 1)] -= 1, num[static_cast<size_t>(p + q)] += 1;
  std::vector<long long> quo(num.size() - 2, 0);  // divide by 1 - t^2
  for (size_t i = 0; i < quo.size(); ++i) quo[i] = num[i] + (i >= 2 ? quo[i - 2] : 0);
  std::vector<long long> x(2 * quo.size() - 1, 0);
  for (size_t i = 0; i < quo.size(); ++i) x[2 * i] = quo[i];
  while (!x.empty() && x.back() == 0) x.pop_back();
  return Polynomial{(p - 1) * (q - 1), x};
}

// 41 crossings: a state sum over 2^41 states would never finish (the ctest timeout fails
// it); the real algorithm is polynomial. How fast it is belongs in bench/.
TEST(jones, forty_one_crossings_match_the_torus_formula) {
  const Curve c = torus_2q(41, 3000);
  const KnotDiagram d = must_analyse(c);
  ASSERT_EQ(d.crossings.size(), 41u);
  const Polynomial j = jones(d);
  EXPECT_EQ(j, d.writhe > 0 ? torus_jones(2, 41) : mirror(torus_jones(2, 41)));
}

TEST(jones, matches_torus_formula_for_t_2_5_and_reference_for_t_2_3) {
  EXPECT_EQ(torus_jones(2, 3), ref_jones("3_1"));
  EXPECT_EQ(torus_jones(2, 5), ref_jones("5_1"));
}

// PD codes of the catalogue knots, printed by `regina_tools.py pd` from reference.json's DT codes.
const std::vector<std::pair<std::string, std::string>> CATALOGUE_PD = {
    {"3_1", "[[2,6,3,5],[4,2,5,1],[6,4,1,3]]"},
    {"4_1", "[[2,5,3,6],[4,8,5,7],[6,1,7,2],[8,4,1,3]]"},
    {"5_1", "[[2,8,3,7],[4,10,5,9],[6,2,7,1],[8,4,9,3],[10,6,1,5]]"},
    {"5_2", "[[2,8,3,7],[4,10,5,9],[6,2,7,1],[8,6,9,5],[10,4,1,3]]"},
    {"6_1", "[[2,7,3,8],[4,12,5,11],[6,10,7,9],[8,1,9,2],[10,6,11,5],[12,4,1,3]]"},
    {"6_2", "[[2,7,3,8],[4,10,5,9],[6,12,7,11],[8,1,9,2],[10,6,11,5],[12,4,1,3]]"},
    {"6_3", "[[2,8,3,7],[4,9,5,10],[6,2,7,1],[8,11,9,12],[10,5,11,6],[12,4,1,3]]"},
    {"7_1", "[[2,10,3,9],[4,12,5,11],[6,14,7,13],[8,2,9,1],[10,4,11,3],[12,6,13,5],[14,8,1,7]]"},
    {"8_18", "[[2,7,3,8],[4,10,5,9],[6,11,7,12],[8,14,9,13],[10,15,11,16],[12,2,13,1],[14,3,15,4],[16,6,1,5]]"},
    {"8_19", "[[2,8,3,7],[5,13,6,12],[6,2,7,1],[9,15,10,14],[11,5,12,4],[13,9,14,8],[15,11,16,10],[16,4,1,3]]"},
};

TEST(identify, every_catalogue_pd_code_is_named_with_jones_and_alexander_from_the_table) {
  for (const auto& [name, pd] : CATALOGUE_PD) {
    std::string err;
    const auto d = diagram_from_pd(pd, &err);
    ASSERT_TRUE(d) << name << ": " << err;
    const Polynomial j = jones(*d), a = alexander(*d);
    EXPECT_EQ(j, ref_jones(name)) << name << ": " << to_string(j);
    EXPECT_EQ(a, table_alexander(name)) << name << ": " << to_string(a, "t");
    bool mir = true;
    EXPECT_EQ(identify(j, a, SB_KNOTS_TABLE, &mir).value_or("none"), name);
    EXPECT_FALSE(mir);
    EXPECT_EQ(identify(mirror(j), a, SB_KNOTS_TABLE, &mir).value_or("none"), name);
    EXPECT_EQ(mir, mirror(j) != j) << name;  // amphichiral knots are never "the mirror"
  }
}

TEST(identify, curves_in_views_are_named_and_unknown_polynomials_are_not) {
  bool mir = false;
  const KnotDiagram d = must_analyse(figure_eight());
  EXPECT_EQ(identify(jones(d), alexander(d), SB_KNOTS_TABLE, &mir).value_or("none"), "4_1");
  const KnotDiagram t = must_analyse(torus_2q(3));
  EXPECT_EQ(identify(jones(t), alexander(t), SB_KNOTS_TABLE, &mir).value_or("none"), "3_1");
  EXPECT_EQ(mir, t.writhe < 0);
  const Polynomial j41 = torus_jones(2, 41);
  EXPECT_FALSE(identify(j41, Polynomial{0, {1}}, SB_KNOTS_TABLE, &mir).has_value());
  EXPECT_FALSE(identify(j41, Polynomial{0, {1}}, "/nonexistent/table.json", &mir).has_value());
}

TEST(alexander, unknot_diagrams_give_one_and_torus_knots_their_values) {
  const Curve circle = closed_curve([](double t) { return glm::dvec3(std::cos(t), std::sin(t), 0.0); }, 50);
  const KnotDiagram d = must_analyse(circle);
  EXPECT_EQ(d.crossings.size(), 0u);
  EXPECT_EQ(alexander(d), (Polynomial{0, {1}}));
  EXPECT_EQ(jones(d), (Polynomial{0, {1}}));
  // A kinked unknot (Reidemeister I loop) in the PD code X[1,1,2,2]... via X[2,1,3,1]? use Regina's form:
  const auto kink = diagram_from_pd("[[1,2,2,1]]", nullptr);
  ASSERT_TRUE(kink);
  EXPECT_EQ(jones(*kink), (Polynomial{0, {1}}));
}

TEST(diagram_from_pd, malformed_text_is_rejected_with_a_reason) {
  std::string err;
  EXPECT_FALSE(diagram_from_pd("[[1,5,2,4],[3,1,4,6],[5,3,6]]", &err));
  EXPECT_NE(err.find("multiple of 4"), std::string::npos) << err;
  EXPECT_FALSE(diagram_from_pd("[[1,5,2,4],[3,1,4,6],[5,3,6,7]]", &err));
  EXPECT_NE(err.find("label"), std::string::npos) << err;
  EXPECT_FALSE(diagram_from_pd("[[1,5,2,4]];rm", &err));
}

TEST(codes, hopf_link_pd_has_two_components_and_jones_of_the_hopf_link) {
  // Two round circles, linked.
  const Curve a = closed_curve([](double t) { return glm::dvec3(std::cos(t), std::sin(t), 0.0); }, 80);
  const Curve b = closed_curve([](double t) { return glm::dvec3(1.0 + std::cos(t), 0.0, std::sin(t)); }, 80);
  View4 v;
  v.rotation = plane_rotation(Plane::YZ, 0.3);
  std::string err;
  const auto d = analyse({&a, &b}, v, &err);
  ASSERT_TRUE(d) << err;
  EXPECT_EQ(d->crossings.size(), 2u);
  EXPECT_TRUE(d->gauss.empty());
  EXPECT_FALSE(d->pd.empty());
  // V(Hopf) = -x - x^5 (positive) or its mirror.
  const Polynomial j = jones(*d), pos{1, {-1, 0, 0, 0, -1}};
  EXPECT_TRUE(j == pos || j == mirror(pos)) << to_string(j);
  EXPECT_EQ(jones(*diagram_from_pd(d->pd, nullptr)), j);
}

// Writes the codes of many diagrams for regina_tools.py check (the ctest
// core.knots.regina_round_trip), and checks our own PD parser agrees with the geometry.
TEST(codes, pd_text_round_trips_through_our_parser_and_is_written_for_regina) {
  std::ofstream out(SB_KNOTS_CODES_OUT);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ang(-PI, PI);
  int written = 0;
  for (const Curve& c : {torus_2q(3, 200), torus_2q(5, 200), figure_eight(200)}) {
    for (int k = 0; k < 5; ++k) {
      View4 v;
      v.rotation = so4_from_angles({ang(rng), ang(rng), ang(rng), 0, 0, 0});
      const KnotDiagram d = must_analyse(c, v);
      const auto back = diagram_from_pd(d.pd, nullptr);
      ASSERT_TRUE(back) << d.pd;
      EXPECT_EQ(back->writhe, d.writhe);
      const Polynomial j = jones(d);
      EXPECT_EQ(jones(*back), j);
      out << "pd " << d.pd << "\ngauss " << d.gauss << "\nogauss " << d.signed_gauss << "\njones " << j.min_power;
      for (long long x : j.coeffs) out << " " << x;
      out << "\nwrithe " << d.writhe << "\nend\n";
      ++written;
    }
  }
  EXPECT_EQ(written, 15);
}

TEST(identify, reads_each_table_once_however_often_it_is_asked) {
  // A path of its own (a copy of the table), so no earlier call in this process has read it.
  const std::string path = ::testing::TempDir() + "identify_once_table.json";
  {
    std::ifstream in(SB_KNOTS_TABLE);
    std::ofstream out(path);
    out << in.rdbuf();
  }
  const KnotDiagram d = must_analyse(figure_eight());
  const Polynomial j = jones(d), a = alexander(d);
  const size_t before = knot_table_parses();
  bool mir = true;
  for (int k = 0; k < 50; ++k) EXPECT_EQ(identify(j, a, path, &mir).value_or("none"), "4_1");
  EXPECT_FALSE(mir);
  EXPECT_EQ(knot_table_parses() - before, 1u);
  // The kept table answers as a fresh read does (every catalogue knot, mirror or not).
  for (const auto& [name, pd] : CATALOGUE_PD) {
    std::string err;
    const auto e = diagram_from_pd(pd, &err);
    ASSERT_TRUE(e) << name;
    const Polynomial ej = jones(*e), ea = alexander(*e);
    EXPECT_EQ(identify(ej, ea, path, &mir).value_or("none"), name);
    EXPECT_EQ(identify(mirror(ej), ea, path, &mir).value_or("none"), name);
  }
  EXPECT_EQ(knot_table_parses() - before, 1u);
}

}  // namespace
}  // namespace sb::core::knots
