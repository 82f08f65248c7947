// Fox colourings of knot and link diagrams (host/core/knots/colourings): known counts, the
// returned colouring checked crossing by crossing on the curve's own segments, and in
// random views of census knots the counts against Regina's determinant (n divides det
// exactly when there are more than the n constant colourings).
#include <cmath>
#include <array>
#include <complex>
#include <algorithm>
#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "core/knots/colourings.h"
#include "core/knots/diagram_drawing.h"
#include "core/knots/knot_diagram.h"
#include "core/knots/naming.h"
#include "core/so4.h"

#include "knot_builder.h"
#include "knot_census.h"
#include "knot_codes.h"
#include "knot_curves.h"

namespace sb::core::knots {
namespace {

Curve curve_of(const std::vector<double>& xyz) {
  Curve c;
  c.closed = true;
  for (size_t i = 0; i + 2 < xyz.size(); i += 3) c.positions.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2], 0.0);
  return c;
}

Curve catalogue_knot(const std::string& name) {
  std::vector<double> xyz;
  std::string err;
  EXPECT_TRUE(sb::knots::knot_curve(name, false, 400, &xyz, &err)) << err;
  return curve_of(xyz);
}

std::vector<Curve> census_knot(const std::string& name) {
  std::string err;
  static const auto census = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &err);
  EXPECT_TRUE(census) << err;
  if (!census) return {};
  const sb::knots::CensusKnot* k = census->find(name, &err);
  EXPECT_TRUE(k) << err;
  if (!k) return {};
  sb::knots::LinkCode code;
  EXPECT_TRUE(sb::knots::census_diagram(k->dt, false, &code, &err)) << name << ": " << err;
  sb::knots::BuiltLink built;
  EXPECT_TRUE(sb::knots::build_from_pd(code.pd, 0, 40 * uint32_t(k->crossings), &built, &err)) << name << ": " << err;
  std::vector<Curve> out;
  for (const auto& c : built.components) out.push_back(curve_of(c));
  return out;
}

// A split link: the catalogue trefoil and, far to its side, a round circle.
std::vector<Curve> trefoil_beside_a_circle() {
  std::vector<Curve> out{catalogue_knot("3_1"), Curve{}};
  out[1].closed = true;
  for (int i = 0; i < 200; ++i) {
    const double t = 2 * 3.14159265358979 * i / 200;
    out[1].positions.emplace_back(8.0 + std::cos(t), std::sin(t), 0.1 * std::sin(t), 0.0);
  }
  return out;
}

// A rotation of R^3 (w fixed), any spin, tilted up to 45 degrees.
View4 random_view(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> spin(-3.14159, 3.14159), tilt(-0.78, 0.78);
  View4 v;
  v.rotation = so4_from_angles({spin(rng), tilt(rng), tilt(rng), 0.0, 0.0, 0.0});
  return v;
}

std::vector<const Curve*> ptrs(const std::vector<Curve>& cs) {
  std::vector<const Curve*> p;
  for (const Curve& c : cs) p.push_back(&c);
  return p;
}

const FoxColourings& mod(const KnotColourings& k, int n) {
  for (const FoxColourings& f : k.colourings)
    if (f.n == n) return f;
  ADD_FAILURE() << "no " << n << "-colourings";
  static const FoxColourings none;
  return none;
}

// The colouring read off the curve: per segment its arc's colour (segment_arcs). At each
// crossing the over-segment's colour, and the colours on the under-strand just before and
// just after it, satisfy 2 over = in + out (mod n), found from the segments alone (not
// from the PD tuples the arcs were made of). Returns how many crossings were checked.
size_t check_on_segments(const KnotDiagram& d, const KnotColourings& k, const FoxColourings& f,
                         const std::vector<Curve>& curves) {
  std::vector<std::vector<int>> colour(curves.size());
  for (uint32_t c = 0; c < curves.size(); ++c) {
    const size_t segments = curves[c].positions.size();
    const std::vector<uint32_t> arcs = segment_arcs(d, k.arcs, c, segments);
    EXPECT_EQ(arcs.size(), segments);
    for (uint32_t a : arcs) colour[c].push_back(a < f.example.size() ? f.example[a] : -1);
  }
  // Passages per segment, so a neighbour with a passage of its own is not trusted.
  std::vector<std::vector<int>> passages(curves.size());
  for (size_t c = 0; c < curves.size(); ++c) passages[c].assign(curves[c].positions.size(), 0);
  for (const Crossing& x : d.crossings) ++passages[x.over_component][x.over_segment], ++passages[x.under_component][x.under_segment];
  size_t checked = 0;
  for (const Crossing& x : d.crossings) {
    const size_t m = curves[x.under_component].positions.size();
    const size_t before = (x.under_segment + m - 1) % m, after = (x.under_segment + 1) % m;
    const auto& p = passages[x.under_component];
    if (p[before] || p[after] || p[x.under_segment] != 1) continue;
    const int o = colour[x.over_component][x.over_segment];
    const int in = colour[x.under_component][before], out = colour[x.under_component][after];
    EXPECT_EQ(((2 * o - in - out) % f.n + f.n) % f.n, 0) << "crossing " << x.index << " mod " << f.n;
    ++checked;
  }
  return checked;
}

TEST(knot_colourings, the_trefoil_has_9_three_colourings_and_the_figure_eight_25_five_colourings) {
  std::mt19937_64 rng(31);
  for (int view = 0; view < 3; ++view) {
    const View4 v = random_view(rng);
    std::string err;
    const Curve trefoil = catalogue_knot("3_1"), eight = catalogue_knot("4_1");
    const auto d3 = analyse({&trefoil}, v, &err);
    ASSERT_TRUE(d3) << err;
    const KnotColourings k3 = knot_colourings(*d3);
    ASSERT_TRUE(k3.has_colourings()) << k3.problem;
    EXPECT_EQ(mod(k3, 3).count, 9u);
    EXPECT_EQ(mod(k3, 5).count, 5u);
    EXPECT_EQ(mod(k3, 7).count, 7u);
    const auto d4 = analyse({&eight}, v, &err);
    ASSERT_TRUE(d4) << err;
    const KnotColourings k4 = knot_colourings(*d4);
    EXPECT_EQ(mod(k4, 3).count, 3u) << "the figure-eight has only the trivial 3-colourings";
    EXPECT_TRUE(mod(k4, 3).example.empty());
    EXPECT_EQ(mod(k4, 5).count, 25u);
    EXPECT_EQ(mod(k4, 7).count, 7u);
    // The first non-trivial colouring is the one painted: n = 3 for 3_1, 5 for 4_1.
    ASSERT_TRUE(k3.to_paint());
    EXPECT_EQ(k3.to_paint()->n, 3);
    ASSERT_TRUE(k4.to_paint());
    EXPECT_EQ(k4.to_paint()->n, 5);
  }
}

// The 2-component unlink has 3^2 3-colourings, one colour per component, and so nothing
// to paint; a trefoil beside a circle has 3^3, more than the unlink, and is painted.
TEST(knot_colourings, the_unlink_has_9_three_colourings_but_none_to_paint) {
  std::vector<std::vector<double>> comps;
  std::string err;
  ASSERT_TRUE(sb::knots::link_curves("unlink", 300, &comps, &err)) << err;
  std::vector<Curve> curves;
  for (const auto& c : comps) curves.push_back(curve_of(c));
  ASSERT_EQ(curves.size(), 2u);
  std::mt19937_64 rng(35);
  for (int view = 0; view < 3; ++view) {
    const auto d = analyse(ptrs(curves), random_view(rng), &err);
    ASSERT_TRUE(d) << err;
    const KnotColourings k = knot_colourings(*d);
    ASSERT_TRUE(k.has_colourings()) << k.problem;
    EXPECT_EQ(mod(k, 3).count, 9u) << "3^2: a colour per component";
    EXPECT_EQ(k.to_paint(), nullptr) << "no more than the unlink's: nothing to paint";
  }
  const std::vector<Curve> split = trefoil_beside_a_circle();
  const auto d = analyse(ptrs(split), random_view(rng), &err);
  ASSERT_TRUE(d) << err;
  const KnotColourings k = knot_colourings(*d);
  EXPECT_EQ(mod(k, 3).count, 27u);
  ASSERT_TRUE(k.to_paint());
  EXPECT_EQ(k.to_paint()->n, 3);
  const auto colours = colouring_segment_colours(*d, k, ptrs(split));
  ASSERT_EQ(colours.size(), 2u);
  EXPECT_EQ(colours[0].size(), split[0].positions.size());
  EXPECT_EQ(colours[1].size(), split[1].positions.size());
}

TEST(knot_colourings, the_unknot_and_8_1_have_only_the_trivial_colourings) {
  std::mt19937_64 rng(32);
  const Curve unknot = catalogue_knot("0_1");
  const std::vector<Curve> k81 = census_knot("8_1");  // determinant 13, prime to 3, 5 and 7
  ASSERT_EQ(k81.size(), 1u);
  for (int view = 0; view < 3; ++view) {
    const View4 v = random_view(rng);
    std::string err;
    for (const Curve* c : {&unknot, &k81[0]}) {
      const auto d = analyse({c}, v, &err);
      ASSERT_TRUE(d) << err;
      const KnotColourings k = knot_colourings(*d);
      ASSERT_TRUE(k.has_colourings()) << k.problem;
      for (const FoxColourings& f : k.colourings) {
        EXPECT_EQ(f.count, unsigned(f.n)) << f.n << "-colourings of a " << d->crossings.size() << "-crossing view";
        EXPECT_TRUE(f.example.empty());
      }
      EXPECT_EQ(k.to_paint(), nullptr);
    }
  }
}

TEST(knot_colourings, the_colouring_holds_at_every_crossing_of_the_curve_and_is_not_constant) {
  std::mt19937_64 rng(33);
  std::vector<std::vector<Curve>> cases = {{catalogue_knot("3_1")}, {catalogue_knot("4_1")}, census_knot("5_2"),
                                           census_knot("8_19"), census_knot("10_161")};
  cases.push_back(trefoil_beside_a_circle());
  for (const char* link : {"hopf", "whitehead", "borromean", "unlink"}) {
    std::vector<std::vector<double>> comps;
    std::string err;
    ASSERT_TRUE(sb::knots::link_curves(link, 300, &comps, &err)) << err;
    cases.emplace_back();
    for (const auto& c : comps) cases.back().push_back(curve_of(c));
  }
  size_t checked = 0, coloured = 0;
  for (const auto& curves : cases) {
    ASSERT_FALSE(curves.empty());
    for (int view = 0; view < 3; ++view) {
      std::string err;
      const auto d = analyse(ptrs(curves), random_view(rng), &err);
      ASSERT_TRUE(d) << err;
      const KnotColourings k = knot_colourings(*d);
      ASSERT_TRUE(k.has_colourings()) << k.problem;
      for (const FoxColourings& f : k.colourings) {
        // count = n^dimension, at least the n constant colourings per split piece
        unsigned long long p = 1;
        for (int i = 0; i < f.dimension; ++i) p *= unsigned(f.n);
        EXPECT_EQ(f.count, p);
        EXPECT_GE(f.dimension, 1);
        if (f.example.empty()) {
          // None beyond one colour per component: at most the unlink's n^components.
          EXPECT_LE(f.dimension, int(curves.size())) << "more colourings than the unlink's, yet none returned";
          continue;
        }
        ++coloured;
        ASSERT_EQ(f.example.size(), k.arcs.count);
        // Not constant on some component (one colour per component proves nothing).
        std::vector<std::set<int>> per_piece(k.arcs.count);
        for (size_t a = 0; a < k.arcs.count; ++a) per_piece[k.arcs.piece_of_arc[a]].insert(f.example[a]);
        EXPECT_TRUE(std::any_of(per_piece.begin(), per_piece.end(), [](const auto& p) { return p.size() > 1; }))
            << "constant on each component";
        for (int c : f.example) EXPECT_TRUE(c >= 0 && c < f.n);
        for (const FoxRelation& r : k.arcs.relations)
          EXPECT_EQ(((2 * f.example[r.over] - f.example[r.back] - f.example[r.front]) % f.n + f.n) % f.n, 0);
        checked += check_on_segments(*d, k, f, curves);
      }
    }
  }
  EXPECT_GT(coloured, 10u);
  EXPECT_GT(checked, 50u) << "crossings checked on the curves' segments";
}

// |V(-1)|: Jones in x = t^(1/2) at x = i.
long long determinant_from_jones(const Polynomial& v) {
  std::complex<double> s = 0;
  for (size_t k = 0; k < v.coeffs.size(); ++k) s += double(v.coeffs[k]) * std::pow(std::complex<double>(0, 1), v.min_power + int(k));
  return std::llround(std::abs(s));
}

TEST(knot_colourings, in_random_views_of_census_knots_the_counts_match_reginas_determinant) {
  std::string err;
  const auto census = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &err);
  ASSERT_TRUE(census) << err;
  std::vector<const sb::knots::CensusKnot*> chosen;
  for (const auto& k : census->knots())
    if (k.crossings <= 8) chosen.push_back(&k);
  for (const char* name : {"9_35", "9_46", "10_123", "10_161", "11n_34", "12n_0242", "13ah_0042"}) {
    const sb::knots::CensusKnot* k = census->find(name, &err);
    ASSERT_TRUE(k) << err;
    chosen.push_back(k);
  }
  std::mt19937_64 rng(34);
  std::set<int> seen_dividing;
  for (const sb::knots::CensusKnot* k : chosen) {
    sb::knots::LinkCode code;
    ASSERT_TRUE(sb::knots::census_diagram(k->dt, false, &code, &err)) << k->name << ": " << err;
    std::string pd = "PD[";
    for (size_t i = 0; i < code.pd.size(); ++i)
      pd += (i ? ", X[" : "X[") + std::to_string(code.pd[i][0]) + ", " + std::to_string(code.pd[i][1]) + ", " +
            std::to_string(code.pd[i][2]) + ", " + std::to_string(code.pd[i][3]) + "]";
    pd += "]";
    const long long det = determinant_from_jones(regina_jones(pd));
    ASSERT_GT(det, 0) << k->name;
    // The census code's own diagram: the counts every view must repeat.
    const auto census_d = diagram_from_pd(pd, &err);
    ASSERT_TRUE(census_d) << err;
    const KnotColourings of_code = knot_colourings(*census_d);
    ASSERT_TRUE(of_code.has_colourings()) << of_code.problem;
    sb::knots::BuiltLink built;
    ASSERT_TRUE(sb::knots::build_from_pd(code.pd, 0, 40 * uint32_t(k->crossings), &built, &err)) << k->name << ": " << err;
    const Curve c = curve_of(built.components[0]);
    for (int view = 0; view < 3; ++view) {
      const auto d = analyse({&c}, random_view(rng), &err);
      ASSERT_TRUE(d) << k->name << ": " << err;
      const KnotColourings kc = knot_colourings(*d);
      ASSERT_TRUE(kc.has_colourings()) << kc.problem;
      for (size_t i = 0; i < kc.colourings.size(); ++i) {
        const FoxColourings& f = kc.colourings[i];
        EXPECT_EQ(f.count, of_code.colourings[i].count) << k->name << " view " << view << " mod " << f.n;
        EXPECT_EQ(det % f.n == 0, f.count > unsigned(f.n)) << k->name << " det " << det << ", " << f.count << " "
                                                            << f.n << "-colourings";
        EXPECT_EQ(f.example.empty(), f.count == unsigned(f.n)) << k->name;
        if (det % f.n == 0) seen_dividing.insert(f.n);
      }
    }
  }
  EXPECT_EQ(seen_dividing, (std::set<int>{3, 5, 7})) << "the chosen knots exercise each modulus";
}

// The panel's simplified-diagram inset: each strand (one arc) in its colour of the drawn
// diagram's own colouring; three colours for the trefoil, four arcs of 4_1 in 5-colours,
// none for 8_1.
TEST(knot_colourings, the_simplified_diagram_drawing_colours_each_strand_by_its_arc) {
  std::string err;
  const auto trefoil = draw_diagram("[[1,5,2,4],[3,1,4,6],[5,3,6,2]]", &err);
  ASSERT_TRUE(trefoil) << err;
  ASSERT_EQ(trefoil->strands.size(), 3u);
  ASSERT_EQ(trefoil->strand_colours.size(), 3u);
  std::set<std::array<float, 3>> distinct;
  for (const glm::vec3& c : trefoil->strand_colours) distinct.insert({c.r, c.g, c.b});
  EXPECT_EQ(distinct.size(), 3u) << "a non-trivial 3-colouring of 3 arcs uses all three colours";
  for (const glm::vec3& c : trefoil->strand_colours) {
    bool in_palette = false;
    for (int k = 0; k < 3; ++k) in_palette = in_palette || c == fox_colour(k, 3);
    EXPECT_TRUE(in_palette);
  }
  static const auto census = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &err);
  ASSERT_TRUE(census) << err;
  for (const char* name : {"4_1", "8_1"}) {
    sb::knots::LinkCode code;
    ASSERT_TRUE(sb::knots::census_diagram(census->find(name, nullptr)->dt, false, &code, &err)) << err;
    std::string pd = "[";
    for (size_t i = 0; i < code.pd.size(); ++i)
      pd += std::string(i ? ",[" : "[") + std::to_string(code.pd[i][0]) + "," + std::to_string(code.pd[i][1]) + "," +
            std::to_string(code.pd[i][2]) + "," + std::to_string(code.pd[i][3]) + "]";
    pd += "]";
    const auto drawing = draw_diagram(pd, &err);
    ASSERT_TRUE(drawing) << name << ": " << err;
    if (std::string(name) == "8_1") {
      EXPECT_TRUE(drawing->strand_colours.empty()) << "8_1 has no colouring to paint";
    } else {
      EXPECT_EQ(drawing->strand_colours.size(), drawing->strands.size());
    }
  }
}

}  // namespace
}  // namespace sb::core::knots
