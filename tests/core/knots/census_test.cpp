// The census knots built as curves (plugins/shared/knot_builder) from their census codes,
// analysed in random views and named (host/core/knots/naming) as themselves; our Jones
// against Regina's, and the view's HOMFLY-PT (Regina, from the view's own diagram) against
// the census code's. Codes typed in: PD, DT and Gauss round trips and clear refusals.
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/knots/knot_diagram.h"
#include "core/knots/naming.h"
#include "core/so4.h"
#include "knot_builder.h"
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

TEST(census, five_hundred_seeded_random_knots_of_11_to_14_crossings_are_built_and_named) {
  // Not yet cheap enough for every run under the sanitizers (minutes): opt in.
  if (!std::getenv("SB_SLOW_TESTS")) GTEST_SKIP() << "minutes under the sanitizers: set SB_SLOW_TESTS=1 to run it";
  const auto c = census();
  ASSERT_TRUE(c);
  std::vector<const sb::knots::CensusKnot*> big;
  for (const auto& k : c->knots())
    if (k.crossings >= 11) big.push_back(&k);
  ASSERT_GT(big.size(), 59000u);
  std::mt19937_64 rng(1114);
  std::uniform_int_distribution<size_t> pick(0, big.size() - 1);
  for (int i = 0; i < 500; ++i) check_knot(*big[pick(rng)], rng);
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
