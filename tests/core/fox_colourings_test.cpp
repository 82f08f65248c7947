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
    unsigned long long brute = 0;
    std::vector<int> c(g, 0);
    for (;;) {
      brute += satisfies(rels, c, n);
      size_t i = 0;
      while (i < g && ++c[i] == n) c[i++] = 0;
      if (i == g) break;
    }
    const FoxColourings f = fox_colourings(rels, g, n);
    ASSERT_EQ(f.count, brute) << "trial " << trial;
    unsigned long long p = 1;
    for (int i = 0; i < f.dimension; ++i) p *= unsigned(n);
    EXPECT_EQ(p, f.count);
    // A non-constant solution exists exactly when there are more than the constant ones.
    EXPECT_EQ(f.example.empty(), brute == unsigned(n)) << "trial " << trial;
    if (!f.example.empty()) {
      ++nontrivial;
      ASSERT_EQ(f.example.size(), g);
      EXPECT_TRUE(satisfies(rels, f.example, n));
      EXPECT_GT(std::set<int>(f.example.begin(), f.example.end()).size(), 1u);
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
