// The census knots built as curves (plugins/shared/knot_builder) from their census codes,
// analysed in random views and named (host/core/knots/naming) as themselves; our Jones
// against Regina's, and the view's HOMFLY-PT (Regina, from the view's own diagram) against
// the census code's. Codes typed in: PD, DT and Gauss round trips and clear refusals.
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/knots/diagram_drawing.h"
#include "core/knots/knot_diagram.h"
#include "core/knots/naming.h"
#include "core/so4.h"
#include <link/link.h>

#include "knot_builder.h"
#include "knot_curves.h"
#include "knot_census.h"
#include "knot_codes.h"

namespace sb::core::knots {
namespace {

constexpr double PI = std::numbers::pi;

std::shared_ptr<const sb::knots::KnotCensus> census() {
  std::string err;
  auto c = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &err);
  EXPECT_TRUE(c) << err;
  return c;
}

Curve curve_of(const std::vector<double>& xyz) {
  Curve c;
  c.closed = true;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) c.positions.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2], 0.0);
  return c;
}

// A rotation of R^3 (inside SO(4), w fixed), so the chirality is kept: any spin about the
// view axis, tilted up to 45 degrees from the top view. (Edge-on views of these nearly
// flat curves are valid too, but their 50-crossing diagrams make the test minutes long.)
View4 random_view(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> spin(-PI, PI), tilt(-PI / 4, PI / 4);
  View4 v;
  v.rotation = so4_from_angles({spin(rng), tilt(rng), tilt(rng), 0.0, 0.0, 0.0});
  return v;
}

std::string pd_text(const std::vector<std::array<int, 4>>& pd) {
  std::string s = "PD[";
  for (size_t i = 0; i < pd.size(); ++i)
    s += (i ? ", X[" : "X[") + std::to_string(pd[i][0]) + ", " + std::to_string(pd[i][1]) + ", " +
         std::to_string(pd[i][2]) + ", " + std::to_string(pd[i][3]) + "]";
  return s + "]";
}

// Traczyk's formula for a reduced alternating diagram (P. Traczyk, "A combinatorial formula
// for the signature of alternating diagrams", Fund. Math. 184, 2004): sigma = s_A - n_+ - 1,
// s_A the circles of the all-A smoothing (which joins the corners the over-strand sweeps
// counterclockwise: slots 0-1 and 2-3 paired), n_+ the positive crossings. Independent of
// the Goeritz matrix the workbench uses.
int traczyk_signature(const KnotDiagram& d) {
  std::vector<int> parent(2 * d.pd_tuples.size() + 1);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[static_cast<size_t>(x)] != x) x = parent[static_cast<size_t>(x)] = parent[static_cast<size_t>(parent[static_cast<size_t>(x)])];
    return x;
  };
  int positive = 0;
  for (size_t x = 0; x < d.pd_tuples.size(); ++x) {
    const auto& t = d.pd_tuples[x];
    parent[static_cast<size_t>(find(t[0]))] = find(t[1]);
    parent[static_cast<size_t>(find(t[2]))] = find(t[3]);
    positive += d.crossings[x].sign > 0;
  }
  int circles = 0;
  for (int e = 1; e < static_cast<int>(parent.size()); ++e) circles += find(e) == e;
  return circles - positive - 1;
}

KnotDiagram mirror_diagram(KnotDiagram d) {
  for (auto& t : d.pd_tuples) std::swap(t[1], t[3]);  // the plane reflected: counterclockwise order reversed
  for (auto& c : d.crossings) c.sign = -c.sign;
  return d;
}

// Builds k, analyses it in 3 views and checks the name and the invariants.
void check_knot(const sb::knots::CensusKnot& k, std::mt19937_64& rng) {
  sb::knots::LinkCode code;
  std::string err;
  ASSERT_TRUE(sb::knots::census_diagram(k.dt, false, &code, &err)) << k.name << ": " << err;
  sb::knots::BuiltLink built;
  ASSERT_TRUE(sb::knots::build_from_pd(code.pd, 0, 40 * k.crossings, &built, &err)) << k.name << ": " << err;
  ASSERT_EQ(built.components.size(), 1u);
  const Curve c = curve_of(built.components[0]);
  const std::string census_pd = pd_text(code.pd);
  const Polynomial regina_j = regina_jones(census_pd);
  const std::string regina_h = regina_homfly(census_pd);
  // The signature of the census diagram: negated by the mirror, Traczyk's where alternating,
  // and 0 mod 4 exactly when the determinant is 1 mod 4 (both read from the Goeritz form).
  const auto census_d = diagram_from_pd(census_pd, &err);
  ASSERT_TRUE(census_d) << k.name << ": " << err;
  const std::optional<int> sigma = signature(*census_d);
  ASSERT_TRUE(sigma) << k.name;
  EXPECT_EQ(signature(mirror_diagram(*census_d)), -*sigma) << k.name;
  if (k.kind[0] == 'a') {
    EXPECT_EQ(*sigma, traczyk_signature(*census_d)) << k.name << " " << census_pd;
  }
  for (int view = 0; view < 3; ++view) {
    const View4 v = random_view(rng);
    const auto d = analyse({&c}, v, &err);
    ASSERT_TRUE(d) << k.name << " view " << view << ": " << err;
    const Polynomial j = jones(*d);
    EXPECT_EQ(j, regina_j) << k.name << " view " << view << ": our Jones " << to_string(j);
    // The fast path names every view; Regina's HOMFLY-PT of the first view's own diagram
    // (simplified) is the census code's.
    const KnotIdentity id = identify_diagram(*d, j, alexander(*d), SB_KNOT_CENSUS, false, view == 0);
    if (view == 0) {
      EXPECT_EQ(id.homfly, regina_h) << k.name << " view " << view;
    }
    EXPECT_EQ(id.signature, sigma) << k.name << " view " << view << ": " << d->pd;
    ASSERT_TRUE(id.determinant) << k.name;
    EXPECT_EQ(*id.determinant % 4 == 1, *sigma % 4 == 0) << k.name << " det " << *id.determinant << " signature " << *sigma;
    const bool named = id.name == k.display_name() && !id.mirror;
    const bool among = std::find(id.candidates.begin(), id.candidates.end(), k.display_name()) != id.candidates.end();
    EXPECT_TRUE(named || among) << k.name << " view " << view << " (" << d->crossings.size() << " crossings): " << id.verdict;
  }
}

TEST(census, every_knot_to_10_crossings_is_built_and_named_as_itself_in_3_random_views) {
  const auto c = census();
  ASSERT_TRUE(c);
  std::mt19937_64 rng(10);
  size_t n = 0;
  for (const auto& k : c->knots())
    if (k.crossings <= 10) check_knot(k, rng), ++n;
  EXPECT_EQ(n, 249u);  // Rolfsen's table (KnotInfo's numbering) without the unknot
}

// The 500 seeded random knots of 11-14 crossings, in four quarters so that ctest -j runs
// them side by side (each draws the same 500 and takes its quarter).
void check_random_quarter(int quarter) {
  const auto c = census();
  ASSERT_TRUE(c);
  std::vector<const sb::knots::CensusKnot*> big;
  for (const auto& k : c->knots())
    if (k.crossings >= 11) big.push_back(&k);
  ASSERT_GT(big.size(), 59000u);
  std::mt19937_64 pick_rng(1114);
  std::uniform_int_distribution<size_t> pick(0, big.size() - 1);
  std::vector<const sb::knots::CensusKnot*> chosen;
  for (int i = 0; i < 500; ++i) chosen.push_back(big[pick(pick_rng)]);
  std::mt19937_64 rng(1114 + static_cast<uint64_t>(quarter));
  for (size_t i = static_cast<size_t>(quarter) * 125; i < static_cast<size_t>(quarter + 1) * 125; ++i)
    check_knot(*chosen[i], rng);
}

TEST(census, five_hundred_seeded_random_knots_of_11_to_14_crossings_are_built_and_named_first_quarter) {
  check_random_quarter(0);
}
TEST(census, five_hundred_seeded_random_knots_of_11_to_14_crossings_are_built_and_named_second_quarter) {
  check_random_quarter(1);
}
TEST(census, five_hundred_seeded_random_knots_of_11_to_14_crossings_are_built_and_named_third_quarter) {
  check_random_quarter(2);
}
TEST(census, five_hundred_seeded_random_knots_of_11_to_14_crossings_are_built_and_named_fourth_quarter) {
  check_random_quarter(3);
}

TEST(census, every_rolfsen_name_is_a_census_knot_and_names_outside_the_table_are_refused_with_a_reason) {
  const auto c = census();
  ASSERT_TRUE(c);
  std::string err;
  for (const char* name : {"3_1", "10_161", "10_165", "10a_117", "10ah_003", "10ah_3", "14nh_27433", "12n_842", "12n_0842"})
    EXPECT_TRUE(c->find(name, &err)) << name << ": " << err;
  EXPECT_EQ(c->find("10_161", &err)->crossings, 10);
  EXPECT_FALSE(c->find("10_166", &err));
  EXPECT_NE(err.find("10_165"), std::string::npos) << err;
  EXPECT_NE(err.find("Perko"), std::string::npos) << err;
  EXPECT_FALSE(c->find("15a_1", &err));
  EXPECT_NE(err.find("15a_1"), std::string::npos) << err;
}

// Builds a knot from a code as `knot:code=` does and names it in a random view (Regina's part on).
KnotIdentity name_of_code(const std::string& code, std::mt19937_64& rng, size_t* view_crossings = nullptr,
                          bool with_volume = false) {
  sb::knots::LinkCode diagram;
  std::string err;
  EXPECT_TRUE(sb::knots::read_link_code(code, true, &diagram, &err)) << err;
  sb::knots::BuiltLink built;
  EXPECT_TRUE(sb::knots::build_from_pd(diagram.pd, 0, 600, &built, &err)) << err;
  if (built.components.empty()) return {};
  const Curve c = curve_of(built.components[0]);
  const auto d = analyse({&c}, random_view(rng), &err);
  EXPECT_TRUE(d) << err;
  if (!d) return {};
  if (view_crossings) *view_crossings = d->crossings.size();
  return identify_diagram(*d, jones(*d), alexander(*d), SB_KNOT_CENSUS, with_volume, true);
}

std::string sum_code(const char* a, bool mirror_a, const char* b, bool mirror_b) {
  const auto c = census();
  regina::Link l = regina::Link::fromDT(c->find(a, nullptr)->dt), r = regina::Link::fromDT(c->find(b, nullptr)->dt);
  if (mirror_a) l.reflect();
  if (mirror_b) r.reflect();
  l.composeWith(r);
  return l.pd();
}

TEST(naming, composite_knots_are_named_by_their_factors) {
  std::mt19937_64 rng(31);
  struct Case {
    const char *a, *b;
    bool mirror_b;
    std::vector<std::string> factors;  // in any order
  };
  for (const Case& k : {Case{"3_1", "4_1", false, {"3_1", "4_1"}},  // 4_1 is amphichiral: its chirality is not told
                        Case{"3_1", "3_1", false, {"3_1", "3_1"}},  // the granny knot
                        Case{"3_1", "3_1", true, {"3_1", "3_1 (mirror image)"}},  // the square knot
                        Case{"5_2", "6_1", true, {"5_2", "6_1 (mirror image)"}}}) {
    for (int view = 0; view < 3; ++view) {
      size_t crossings = 0;
      const KnotIdentity id = name_of_code(sum_code(k.a, false, k.b, k.mirror_b), rng, &crossings);
      std::vector<std::string> got = id.factors, want = k.factors;
      std::sort(got.begin(), got.end());
      std::sort(want.begin(), want.end());
      EXPECT_EQ(got, want) << k.a << " # " << k.b << " view " << view << " (" << crossings << " crossings): " << id.verdict;
      EXPECT_NE(id.verdict.find("not a prime knot"), std::string::npos) << id.verdict;
      EXPECT_TRUE(id.name.empty()) << id.verdict;
    }
  }
  // A prime knot is not split: a nugatory-free census diagram of 8_19 has no such circle.
  const KnotIdentity prime = name_of_code(census()->find("8_19", nullptr)->dt, rng);
  EXPECT_TRUE(prime.factors.empty()) << prime.verdict;
  EXPECT_EQ(prime.name, "8_19") << prime.verdict;
}

TEST(naming, connected_sum_cut_splits_a_sum_into_its_factors_codes) {
  const auto d = diagram_from_pd(sum_code("3_1", false, "4_1", false), nullptr);
  ASSERT_TRUE(d);
  const auto cut = connected_sum_cut(*d);
  ASSERT_TRUE(cut);
  std::vector<size_t> sizes;
  for (const std::string& pd : {cut->first, cut->second}) {
    const auto f = diagram_from_pd(pd, nullptr);
    ASSERT_TRUE(f) << pd;
    sizes.push_back(f->pd_tuples.size());
  }
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes, (std::vector<size_t>{3, 4}));
  // The census diagrams of prime knots show no cut.
  const auto c = census();
  for (const char* name : {"3_1", "4_1", "8_19", "10_161", "12n_0842"}) {
    const auto p = diagram_from_pd(regina::Link::fromDT(c->find(name, nullptr)->dt).pd(), nullptr);
    ASSERT_TRUE(p) << name;
    EXPECT_FALSE(connected_sum_cut(*p)) << name;
  }
}

// Amphichiral to 10 crossings, among those tested (KnotInfo's symmetry type): 4_1, 6_3, 8_3,
// 8_18, 10_17. Every other knot here is chiral.
TEST(naming, a_mirrored_knot_is_named_as_the_mirror_image_when_chiral_and_never_when_amphichiral) {
  std::mt19937_64 rng(44);
  const std::vector<std::string> amphichiral{"4_1", "6_3", "8_3", "8_18", "10_17"};
  std::vector<std::string> names = sb::knots::knot_names();  // the catalogue's hand-made curves
  names.erase(std::remove(names.begin(), names.end(), "0_1"), names.end());
  const std::vector<std::string> census_names{"6_3", "8_3", "9_42", "10_17", "10_124", "12n_0242"};
  for (const std::string& name : names)
    for (bool mirror : {false, true}) {
      std::vector<double> xyz;
      std::string err;
      ASSERT_TRUE(sb::knots::knot_curve(name, mirror, 400, &xyz, &err)) << err;
      const Curve c = curve_of(xyz);
      const auto d = analyse({&c}, random_view(rng), &err);
      ASSERT_TRUE(d) << err;
      const KnotIdentity id = identify_diagram(*d, jones(*d), alexander(*d), SB_KNOT_CENSUS, true, true);
      EXPECT_EQ(id.name, name) << id.verdict;
      const bool amphi = std::find(amphichiral.begin(), amphichiral.end(), name) != amphichiral.end();
      if (amphi) {
        EXPECT_FALSE(id.chirality_known) << name << (mirror ? " mirror: " : ": ") << id.verdict;
      } else {
        EXPECT_TRUE(id.chirality_known) << name << ": " << id.verdict;
        EXPECT_EQ(id.mirror, mirror) << name << (mirror ? " mirror: " : ": ") << id.verdict;
      }
    }
  for (const std::string& name : census_names)
    for (bool mirror : {false, true}) {
      const std::string dt = census()->find(name, nullptr)->dt;
      regina::Link l = regina::Link::fromDT(dt);
      if (mirror) l.reflect();
      const KnotIdentity id = name_of_code(l.pd(), rng, nullptr, true);
      const bool amphi = std::find(amphichiral.begin(), amphichiral.end(), name) != amphichiral.end();
      EXPECT_EQ(id.name, census()->find(name, nullptr)->display_name()) << id.verdict;
      if (amphi) {
        EXPECT_FALSE(id.chirality_known) << name << ": " << id.verdict;
      } else {
        EXPECT_TRUE(id.chirality_known) << name << ": " << id.verdict;
        EXPECT_EQ(id.mirror, mirror) << name << (mirror ? " mirror: " : ": ") << id.verdict;
      }
    }
}

// The catalogue's curves at any point count they accept are their knots: a polygon through
// too few samples cuts strands through each other (9_33 at 20 points was 5_2, 8_18 at 25
// a trefoil), so those counts are refused with the count that is needed. Every count from
// the least accepted to 64, then every 29th to 400, is named (fast path) as itself.
TEST(naming, every_point_count_a_catalogue_knot_accepts_draws_that_knot) {
  std::mt19937_64 rng(61);
  for (const std::string& name : sb::knots::knot_names()) {
    std::vector<double> xyz;
    std::string err;
    uint32_t least = 16;
    while (!sb::knots::knot_curve(name, false, least, &xyz, &err)) {
      EXPECT_NE(err.find("at least"), std::string::npos) << name << ": " << err;
      ASSERT_LT(++least, 400u) << name << ": " << err;
    }
    for (uint32_t points = least; points <= 400; points += points < 64 ? 1 : 29) {
      ASSERT_TRUE(sb::knots::knot_curve(name, false, points, &xyz, &err)) << name << " at " << points << ": " << err;
      const Curve c = curve_of(xyz);
      const auto d = analyse({&c}, random_view(rng), &err);
      ASSERT_TRUE(d) << name << " at " << points << ": " << err;
      const KnotIdentity id = identify_diagram(*d, jones(*d), alexander(*d), SB_KNOT_CENSUS, false, false);
      const bool among = std::find(id.candidates.begin(), id.candidates.end(), name) != id.candidates.end();
      EXPECT_TRUE(id.name == name || among) << name << " at " << points << " points: " << id.verdict;
    }
  }
}

// Torus knots at the fewest points they accept (4 per turn of the larger winding) and a
// few more are the torus knot sampled finely (the same Jones polynomial); fewer are refused
// (T(2,11) at 16 points was 5_1).
TEST(naming, a_torus_knot_at_any_point_count_it_accepts_is_that_torus_knot) {
  std::mt19937_64 rng(62);
  std::vector<double> xyz;
  std::string err;
  EXPECT_FALSE(sb::knots::torus_knot_curve(2, 11, 2.0, 0.7, 16, &xyz, &err));
  EXPECT_NE(err.find("at least 44"), std::string::npos) << err;
  for (const auto& [p, q] : std::vector<std::pair<int, int>>{{2, 3}, {2, 7}, {2, 11}, {2, 13}, {3, 4}, {3, 5}, {3, 7}, {4, 5}}) {
    auto jones_at = [&](uint32_t points) {
      EXPECT_TRUE(sb::knots::torus_knot_curve(p, q, 2.0, 0.7, points, &xyz, &err)) << err;
      const Curve c = curve_of(xyz);
      const auto d = analyse({&c}, random_view(rng), &err);
      EXPECT_TRUE(d) << err;
      return d ? jones(*d) : Polynomial{};
    };
    const Polynomial fine = jones_at(1200);
    const uint32_t least = std::max(16u, 4 * uint32_t(std::max(p, q)));
    EXPECT_FALSE(sb::knots::torus_knot_curve(p, q, 2.0, 0.7, least - 1, &xyz, &err));
    for (uint32_t points : {least, least + 1, least + 3, least + 7, 2 * least})
      EXPECT_EQ(jones_at(points), fine) << "T(" << p << "," << q << ") at " << points << " points";
  }
}

// A messy view's diagram, simplified by Reidemeister moves, drawn in the plane: the drawing
// has the simplified diagram's crossings and its own analysis names the same knot.
TEST(naming, the_simplified_diagram_of_a_messy_view_is_drawn_with_its_own_crossings_and_names_the_knot) {
  const auto c = census();
  ASSERT_TRUE(c);
  std::mt19937_64 rng(52);
  for (const char* name : {"5_2", "8_19", "10_161", "12n_0242"}) {
    const sb::knots::CensusKnot* k = c->find(name, nullptr);
    ASSERT_TRUE(k);
    sb::knots::LinkCode code;
    std::string err;
    ASSERT_TRUE(sb::knots::census_diagram(k->dt, false, &code, &err)) << err;
    sb::knots::BuiltLink built;
    ASSERT_TRUE(sb::knots::build_from_pd(code.pd, 0, 40 * k->crossings, &built, &err)) << err;
    const Curve curve = curve_of(built.components[0]);
    // Steep views of the nearly flat built curve: many more crossings than the knot's.
    std::optional<KnotDiagram> d;
    std::uniform_real_distribution<double> spin(-PI, PI), steep(1.2, 1.5);
    for (int tries = 0; tries < 100 && (!d || d->crossings.size() < static_cast<size_t>(k->crossings) + 6); ++tries) {
      View4 v;
      v.rotation = so4_from_angles({spin(rng), steep(rng), 0.2, 0.0, 0.0, 0.0});
      d = analyse({&curve}, v, &err);
    }
    ASSERT_TRUE(d) << err;
    ASSERT_GE(d->crossings.size(), static_cast<size_t>(k->crossings) + 6) << name;
    const KnotIdentity id = identify_diagram(*d, jones(*d), alexander(*d), SB_KNOT_CENSUS, false, true);
    EXPECT_EQ(id.simplified_crossings, static_cast<uint32_t>(k->crossings)) << name << " from " << d->crossings.size();
    const auto drawing = draw_diagram(id.simplified_pd, &err);
    ASSERT_TRUE(drawing) << err;
    EXPECT_EQ(drawing->crossings, id.simplified_crossings) << name;
    EXPECT_GE(drawing->strands.size(), drawing->crossings) << name;  // one break per under-passage
    for (const auto& s : drawing->strands)
      for (const glm::dvec2& p : s) EXPECT_LE(std::max(std::abs(p.x), std::abs(p.y)), 1.0 + 1e-9);
    ASSERT_EQ(drawing->curves.size(), 1u);
    const auto top = analyse({&drawing->curves[0]}, View4{}, &err);
    ASSERT_TRUE(top) << err;
    const KnotIdentity again = identify_diagram(*top, jones(*top), alexander(*top), SB_KNOT_CENSUS, false, true);
    EXPECT_EQ(again.name, k->display_name()) << again.verdict;
    EXPECT_EQ(again.mirror, id.mirror) << again.verdict;
  }
}

TEST(codes, pd_dt_and_gauss_codes_round_trip_to_the_same_knot) {
  const auto c = census();
  ASSERT_TRUE(c);
  std::mt19937_64 rng(7);
  for (const char* name : {"3_1", "8_19", "10_161", "11n_34", "13ah_0042"}) {
    const sb::knots::CensusKnot* k = c->find(name, nullptr);
    ASSERT_TRUE(k) << name;
    sb::knots::LinkCode from_dt;
    std::string err;
    ASSERT_TRUE(sb::knots::read_link_code(k->dt, true, &from_dt, &err)) << err;
    EXPECT_EQ(from_dt.read_as, "DT");
    sb::knots::BuiltLink built;
    ASSERT_TRUE(sb::knots::build_from_pd(from_dt.pd, 0, 500, &built, &err)) << err;
    const Curve curve = curve_of(built.components[0]);
    const auto d = analyse({&curve}, random_view(rng), &err);
    ASSERT_TRUE(d) << err;
    const Polynomial j = jones(*d);
    // Our codes of the view, read back by Regina: the same knot.
    for (const std::string& text : {d->pd, d->gauss, d->signed_gauss}) {
      sb::knots::LinkCode back;
      ASSERT_TRUE(sb::knots::read_link_code(text, true, &back, &err)) << text << ": " << err;
      const Polynomial got = regina_jones(pd_text(back.pd));
      // A classical Gauss code fixes the knot only up to mirror image (the sphere's reflection).
      if (text == d->gauss)
        EXPECT_TRUE(got == j || got == mirror(j)) << name << " via Gauss " << text;
      else
        EXPECT_EQ(got, j) << name << " via " << back.read_as << " " << text;
    }
    sb::knots::LinkCode back;
    ASSERT_TRUE(sb::knots::read_link_code(d->gauss, true, &back, &err));
    EXPECT_EQ(back.read_as, "Gauss");
    ASSERT_TRUE(sb::knots::read_link_code(d->pd, true, &back, &err));
    EXPECT_EQ(back.read_as, "PD");
  }
}

TEST(codes, malformed_and_unrealisable_codes_are_refused_naming_the_code_and_the_reason) {
  sb::knots::LinkCode out;
  for (const std::string code : {"PD[X[1, 2, 3]]", "4 6 2 7", "hello world", "1 -2 3 -1 2 4", "", "PD[X[1, 4, 2, 5], X[3, 6, 4, 1]]",
                                 "8 10 2 4 6"}) {
    std::string err;
    EXPECT_FALSE(sb::knots::read_link_code(code, true, &out, &err)) << code;
    EXPECT_FALSE(err.empty()) << code;
    if (!code.empty()) {
      EXPECT_NE(err.find(code), std::string::npos) << err;
    }
  }
  std::string err;
  EXPECT_FALSE(sb::knots::read_link_code("PD[X[1, 3, 2, 4], X[3, 1, 4, 2]]", true, &out, &err));  // Hopf link
  EXPECT_NE(err.find("link of 2 components"), std::string::npos) << err;
  EXPECT_TRUE(sb::knots::read_link_code("PD[X[1, 3, 2, 4], X[3, 1, 4, 2]]", false, &out, &err)) << err;
}

// The DT code of the (2, n) torus knot, n odd: n + 1, n + 3, ..., 2n, 2, 4, ..., n - 1.
std::string torus_knot_dt(int n) {
  std::string code;
  for (int v = n + 1; v <= 2 * n; v += 2) code += std::to_string(v) + " ";
  for (int v = 2; v < n; v += 2) code += std::to_string(v) + " ";
  return code;
}

TEST(codes, a_code_over_the_crossing_or_length_limit_is_refused_before_its_long_build) {
  sb::knots::LinkCode out;
  std::string err;
  // 301 crossings: a minute or more to lay out at 3001; refused at once, naming the limit.
  EXPECT_TRUE(sb::knots::read_link_code(torus_knot_dt(299), true, &out, &err)) << err;
  EXPECT_EQ(out.pd.size(), 299u);
  EXPECT_FALSE(sb::knots::read_link_code(torus_knot_dt(301), true, &out, &err));
  EXPECT_NE(err.find("301 crossings, over the limit of 300"), std::string::npos) << err;
  std::string padded = "4 6 2";
  padded.resize(sb::knots::CODE_MAX_CHARS + 1, ' ');
  EXPECT_FALSE(sb::knots::read_link_code(padded, true, &out, &err));
  EXPECT_NE(err.find("65537 characters long, over the limit of 65536"), std::string::npos) << err;
}

TEST(codes, the_most_negative_long_is_a_number_of_a_code_like_any_other) {
  // Telling Gauss from DT took |k| of each number: |LONG_MIN| overflows (the sanitizers'
  // report). Regina then refuses the code for what it is.
  sb::knots::LinkCode out;
  std::string err;
  EXPECT_FALSE(sb::knots::read_link_code("-9223372036854775808 9223372036854775807", true, &out, &err));
  EXPECT_NE(err.find("is refused"), std::string::npos) << err;
}

TEST(codes, a_link_code_builds_one_curve_per_component_with_its_linking_number) {
  sb::knots::LinkCode code;
  std::string err;
  ASSERT_TRUE(sb::knots::read_link_code("PD[X[1, 3, 2, 4], X[3, 1, 4, 2]]", false, &code, &err)) << err;
  sb::knots::BuiltLink built;
  ASSERT_TRUE(sb::knots::build_from_pd(code.pd, code.unknots, 400, &built, &err)) << err;
  ASSERT_EQ(built.components.size(), 2u);
  const Curve a = curve_of(built.components[0]), b = curve_of(built.components[1]);
  std::mt19937_64 rng(3);
  const auto d = analyse({&a, &b}, random_view(rng), &err);
  ASSERT_TRUE(d) << err;
  const KnotIdentity id = identify_diagram(*d, jones(*d), std::nullopt, SB_KNOT_CENSUS, false);
  ASSERT_EQ(id.linking.size(), 1u);
  EXPECT_EQ(std::abs(id.linking[0]), 1);
  EXPECT_EQ(id.components, 2u);
}

}  // namespace
}  // namespace sb::core::knots
