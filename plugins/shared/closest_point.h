// The closest point of a triangle: the one implementation the host's shadow index and the
// sticky mode (a plugin, which cannot link the host) share. Header only, plain C++17.
#pragma once

#include <cmath>

namespace sb::geom {

// The barycentrics (of a, b, c) of the point of triangle abc in R^3 closest to p, by
// Ericson's Voronoi-region method (Real-Time Collision Detection 5.1.5; thesis 5.5, 5.6):
// vertex regions, edge regions, then the face. A degenerate triangle gives a.
inline void closest_on_triangle(const double* p, const double* a, const double* b, const double* c, double* bary) {
  auto dot = [](const double* x, const double* y) { return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]; };
  double ab[3], ac[3], ap[3];
  for (int i = 0; i < 3; ++i) ab[i] = b[i] - a[i], ac[i] = c[i] - a[i], ap[i] = p[i] - a[i];
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) { bary[0] = 1, bary[1] = 0, bary[2] = 0; return; }
  double bp[3];
  for (int i = 0; i < 3; ++i) bp[i] = p[i] - b[i];
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) { bary[0] = 0, bary[1] = 1, bary[2] = 0; return; }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    bary[0] = 1 - t, bary[1] = t, bary[2] = 0;
    return;
  }
  double cp[3];
  for (int i = 0; i < 3; ++i) cp[i] = p[i] - c[i];
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) { bary[0] = 0, bary[1] = 0, bary[2] = 1; return; }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    bary[0] = 1 - t, bary[1] = 0, bary[2] = t;
    return;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary[0] = 0, bary[1] = 1 - t, bary[2] = t;
    return;
  }
  const double sum = va + vb + vc;
  if (!(std::abs(sum) > 0)) { bary[0] = 1, bary[1] = 0, bary[2] = 0; return; }  // degenerate
  const double denom = 1.0 / sum;
  const double v = vb * denom, w = vc * denom;
  bary[0] = 1 - v - w, bary[1] = v, bary[2] = w;
}

}  // namespace sb::geom
