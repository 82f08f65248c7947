// The shared Fox colouring solver (host/core/fox_colourings) against brute force: random
// small presentations, every assignment of colours enumerated.
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/fox_colourings.h"

namespace sb::core {
namespace {

bool satisfies(const std::vector<FoxRelation>& rels, const std::vector<int>& c, int n) {
  for (const FoxRelation& r : rels)
    if (((2 * c[r.over] - c[r.back] - c[r.front]) % n + n) % n != 0) return false;
  return true;
}

TEST(fox_colourings, counts_and_examples_agree_with_brute_force_on_random_presentations) {
  std::mt19937_64 rng(7);
  size_t nontrivial = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = std::array<int, 3>{3, 5, 7}[trial % 3];
    const size_t g = 1 + rng() % 5;
    std::vector<FoxRelation> rels(rng() % 6);
    for (FoxRelation& r : rels) r = {uint32_t(rng() % g), uint32_t(rng() % g), uint32_t(rng() % g)};
    // Half the trials split the generators into parts: the example must vary on one.
    std::vector<uint32_t> part;
    if (trial % 2) {
      part.resize(g);
      for (uint32_t& p : part) p = uint32_t(rng() % 2);
    }
    auto varies = [&](const std::vector<int>& c) {
      for (size_t i = 0; i < g; ++i)
        for (size_t j = 0; j < g; ++j)
          if ((part.empty() || part[i] == part[j]) && c[i] != c[j]) return true;
      return false;
    };
    unsigned long long brute = 0;
    bool any_varies = false;
    std::vector<int> c(g, 0);
    for (;;) {
      const bool ok = satisfies(rels, c, n);
      brute += ok;
      any_varies = any_varies || (ok && varies(c));
      size_t i = 0;
      while (i < g && ++c[i] == n) c[i++] = 0;
      if (i == g) break;
    }
    const FoxColourings f = fox_colourings(rels, g, n, part);
    ASSERT_EQ(f.count, brute) << "trial " << trial;
    unsigned long long p = 1;
    for (int i = 0; i < f.dimension; ++i) p *= unsigned(n);
    EXPECT_EQ(p, f.count);
    // An example exactly when some colouring varies on a part (with one part: when there
    // are more than the constant ones).
    EXPECT_EQ(!f.example.empty(), any_varies) << "trial " << trial;
    if (part.empty()) {
      EXPECT_EQ(f.example.empty(), brute == unsigned(n)) << "trial " << trial;
    }
    if (!f.example.empty()) {
      ++nontrivial;
      ASSERT_EQ(f.example.size(), g);
      EXPECT_TRUE(satisfies(rels, f.example, n));
      EXPECT_TRUE(varies(f.example));
    }
  }
  EXPECT_GT(nontrivial, 50u);
}

TEST(fox_colourings, the_summary_says_each_count_as_the_surfaces_do) {
  // The trefoil's Wirtinger relations (arcs 0, 1, 2): 9 3-colourings, 5 and 7 trivial.
  const std::vector<FoxRelation> trefoil = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}};
  const std::vector<FoxColourings> f = fox_colourings_3_5_7(trefoil, 3);
  EXPECT_EQ(colourings_summary(f), "3-colourings 9 (3^2), 5-colourings 5, 7-colourings 7");
  ASSERT_TRUE(first_nontrivial(f));
  EXPECT_EQ(first_nontrivial(f)->n, 3);
  // The palette: n distinct colours for each n.
  for (int n : {3, 5, 7}) {
    std::set<std::array<float, 3>> colours;
    for (int c = 0; c < n; ++c) {
      const glm::vec3 v = fox_colour(c, n);
      colours.insert({v.x, v.y, v.z});
    }
    EXPECT_EQ(colours.size(), size_t(n));
  }
}

}  // namespace
}  // namespace sb::core
