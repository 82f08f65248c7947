// Signature (host/core/knots/signature.cpp): the exact matrix signature against eigenvalue
// counts on random matrices, and the knot signature against known values, in random views
// of curves (an invariant: the same in every view) and under mirror image (negated).
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "core/knots/knot_diagram.h"
#include "core/so4.h"

namespace sb::core::knots {
namespace {

constexpr double PI = std::numbers::pi;

Curve closed_curve(const std::function<glm::dvec3(double)>& f, int n) {
  Curve c;
  c.closed = true;
  for (int i = 0; i < n; ++i) c.positions.emplace_back(f(2.0 * PI * (i + 0.37) / n), 0.0);
  return c;
}
// T(2,q): the right-handed (positive) one for q > 0 in the top view.
Curve torus_2q(int q) {
  return closed_curve([q](double t) {
    return glm::dvec3((2 + std::cos(q * t)) * std::cos(2 * t), (2 + std::cos(q * t)) * std::sin(2 * t), std::sin(q * t));
  }, 60 * q);
}
Curve figure_eight() {
  return closed_curve([](double t) {
    return glm::dvec3((2 + std::cos(2 * t)) * std::cos(3 * t), (2 + std::cos(2 * t)) * std::sin(3 * t), std::sin(4 * t));
  }, 400);
}
Curve mirrored(Curve c) {
  for (auto& p : c.positions) p.z = -p.z;
  return c;
}

// Orientation-keeping rotations of R^3 (w fixed), any direction of view.
View4 random_view(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> a(-PI, PI);
  View4 v;
  v.rotation = so4_from_angles({a(rng), a(rng), a(rng), 0.0, 0.0, 0.0});
  return v;
}

KnotDiagram must_analyse(const Curve& c, const View4& v) {
  std::string err;
  auto d = analyse({&c}, v, &err);
  EXPECT_TRUE(d) << err;
  return d.value_or(KnotDiagram{});
}

TEST(symmetric_signature, equals_the_eigenvalue_count_on_random_integer_matrices) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> entry(-3, 3), size(1, 9);
  for (int trial = 0; trial < 300; ++trial) {
    const size_t n = static_cast<size_t>(size(rng));
    std::vector<std::vector<long long>> m(n, std::vector<long long>(n, 0));
    // Low rank and zero diagonals half the time: the pivots the elimination must work around.
    const bool sparse_diagonal = trial % 2 == 0;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i; j < n; ++j) m[i][j] = m[j][i] = (i == j && sparse_diagonal) ? 0 : entry(rng);
    // Eigenvalues by Jacobi rotations (doubles; these small matrices are well separated from 0
    // or exactly singular, and an exactly zero eigenvalue is below 1e-9).
    std::vector<std::vector<double>> a(n, std::vector<double>(n));
    for (size_t i = 0; i < n; ++i)
      for (size_t j = 0; j < n; ++j) a[i][j] = static_cast<double>(m[i][j]);
    for (int sweep = 0; sweep < 100; ++sweep)
      for (size_t p = 0; p < n; ++p)
        for (size_t q = p + 1; q < n; ++q) {
          if (std::abs(a[p][q]) < 1e-300) continue;
          const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
          const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
          const double c = 1 / std::sqrt(t * t + 1), s = t * c;
          for (size_t k = 0; k < n; ++k) {
            const double akp = a[k][p], akq = a[k][q];
            a[k][p] = c * akp - s * akq, a[k][q] = s * akp + c * akq;
          }
          for (size_t k = 0; k < n; ++k) {
            const double apk = a[p][k], aqk = a[q][k];
            a[p][k] = c * apk - s * aqk, a[q][k] = s * apk + c * aqk;
          }
        }
    int expect = 0;
    for (size_t i = 0; i < n; ++i) expect += a[i][i] > 1e-9 ? 1 : a[i][i] < -1e-9 ? -1 : 0;
    EXPECT_EQ(symmetric_signature(m), expect) << "trial " << trial;
  }
}

// Convention: positive knots have negative signature (sign(V + V^T), as Rolfsen and
// Lickorish): the right trefoil -2, T(2,5) -4, T(2,7) -6; the figure-eight 0.
TEST(signature, torus_knots_and_the_figure_eight_have_their_known_values_in_10_random_views_and_mirrored) {
  std::mt19937_64 rng(12);
  struct Case {
    Curve curve;
    int sigma;
  };
  // T(2,q) as drawn here is the left-handed one (writhe -q in the top view): signature q - 1.
  const std::vector<Case> cases{{torus_2q(3), 2}, {torus_2q(5), 4}, {torus_2q(7), 6}, {figure_eight(), 0}};
  for (const Case& k : cases) {
    if (k.sigma != 0) {
      ASSERT_EQ(must_analyse(k.curve, View4{}).writhe, -k.sigma - 1);
    }
    for (int view = 0; view < 10; ++view) {
      const View4 v = random_view(rng);
      const KnotDiagram d = must_analyse(k.curve, v), m = must_analyse(mirrored(k.curve), v);
      EXPECT_EQ(signature(d), k.sigma) << d.crossings.size() << " crossings: " << d.pd;
      EXPECT_EQ(signature(m), -k.sigma) << m.pd;
    }
  }
}

TEST(signature, of_pd_codes_hopf_links_unknot_kinks_and_a_split_diagram) {
  // The positive Hopf link has signature -1, the negative +1.
  for (const char* pd : {"[[1,3,2,4],[3,1,4,2]]", "[[1,4,2,3],[3,2,4,1]]"}) {
    const auto d = diagram_from_pd(pd, nullptr);
    ASSERT_TRUE(d) << pd;
    ASSERT_EQ(std::abs(d->writhe), 2) << pd;
    EXPECT_EQ(signature(*d), d->writhe > 0 ? -1 : 1) << pd << " writhe " << d->writhe;
  }
  // A curl (Reidemeister I) either way: the unknot.
  for (const char* pd : {"[[1,1,2,2]]", "[[1,2,2,1]]"}) {
    const auto d = diagram_from_pd(pd, nullptr);
    ASSERT_TRUE(d) << pd;
    EXPECT_EQ(signature(*d), 0) << pd;
  }
  EXPECT_EQ(signature(KnotDiagram{}), 0);
}

}  // namespace
}  // namespace sb::core::knots
