#include "proximity.h"

#include <algorithm>
#include <cmath>

namespace sb::core {
namespace {

// D: the dimension when it is known at compile time (R^4, the physics': the loops then
// unroll, the same operations in the same order, so the same bits), 0 when only dim says.
template <uint32_t D>
double dot(const double* x, const double* y, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double s = 0;
  for (uint32_t i = 0; i < dim; ++i) s += x[i] * y[i];
  return s;
}

// |x0 + sum_k lambda_k g(k)|: the length of a point of an affine hull, g(k) its directions.
template <uint32_t D, typename G>
double residual(const double* x0, const G& g, const double* lambda, int n, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double s = 0;
  for (uint32_t i = 0; i < dim; ++i) {
    double v = x0[i];
    for (int k = 0; k < n; ++k) v += lambda[k] * g(k)[i];
    s += v * v;
  }
  return std::sqrt(s);
}

// The unconstrained minimiser of |x0 + sum_k lambda_k g(k)|^2, k < n <= 4: the normal
// equations (Gram matrix) by Gaussian elimination with partial pivoting. False when the
// directions are (nearly) dependent: a degenerate face, whose lower faces hold the minimum.
template <uint32_t D, typename G>
bool affine_minimiser(const double* x0, const G& g, int n, uint32_t dim, double* lambda) {
  if constexpr (D != 0) dim = D;
  double m[4][5];
  double scale = 0;
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) m[r][c] = dot<D>(g(r), g(c), dim);
    m[r][n] = -dot<D>(g(r), x0, dim);
    scale = std::max(scale, m[r][r]);
  }
  if (!(scale > 0)) return false;
  for (int c = 0; c < n; ++c) {
    int piv = c;
    for (int r = c + 1; r < n; ++r)
      if (std::abs(m[r][c]) > std::abs(m[piv][c])) piv = r;
    // Relative to the largest squared edge: below this the face is flat to rounding.
    if (!(std::abs(m[piv][c]) > 1e-12 * scale)) return false;
    if (piv != c)
      for (int k = 0; k <= n; ++k) std::swap(m[c][k], m[piv][k]);
    for (int r = c + 1; r < n; ++r) {
      const double f = m[r][c] / m[c][c];
      for (int k = c; k <= n; ++k) m[r][k] -= f * m[c][k];
    }
  }
  for (int r = n - 1; r >= 0; --r) {
    double v = m[r][n];
    for (int k = r + 1; k < n; ++k) v -= m[r][k] * lambda[k];
    lambda[r] = v / m[r][r];
    if (!std::isfinite(lambda[r])) return false;
  }
  return true;
}

constexpr uint32_t kMaxDim = 16;  // scratch size: the documented largest dim
bool bad_dim(uint32_t dim) { return dim == 0 || dim > kMaxDim; }

}  // namespace

// The functions of proximity.h for dimension D (0: any dim); the public ones below call
// them with D = 4 when dim is 4.
namespace {
namespace dim_t {

template <uint32_t D>
PointSegment closest_point_segment(const double* p, const double* a, const double* b, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double ab2 = 0, abp = 0;
  for (uint32_t i = 0; i < dim; ++i) ab2 += (b[i] - a[i]) * (b[i] - a[i]), abp += (b[i] - a[i]) * (p[i] - a[i]);
  PointSegment r;
  if (bad_dim(dim)) return r.distance = NAN, r;
  r.t = ab2 > 0 ? std::clamp(abp / ab2, 0.0, 1.0) : 0.0;
  double d2 = 0;
  for (uint32_t i = 0; i < dim; ++i) {
    const double v = a[i] + r.t * (b[i] - a[i]) - p[i];
    d2 += v * v;
  }
  r.distance = std::sqrt(d2);
  return r;
}

template <uint32_t D>
SegmentSegment closest_points_segment_segment(const double* p0, const double* p1, const double* q0,
                                              const double* q1, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  SegmentSegment best;
  if (bad_dim(dim)) return best.distance = NAN, best;
  best.distance = INFINITY;
  // Boundary of the (s, t) square: each endpoint against the other segment.
  auto consider = [&](double s, double t, double d) {
    if (d < best.distance) best.s = s, best.t = t, best.distance = d;
  };
  PointSegment e = closest_point_segment<D>(p0, q0, q1, dim);
  consider(0, e.t, e.distance);
  e = closest_point_segment<D>(p1, q0, q1, dim);
  consider(1, e.t, e.distance);
  e = closest_point_segment<D>(q0, p0, p1, dim);
  consider(e.t, 0, e.distance);
  e = closest_point_segment<D>(q1, p0, p1, dim);
  consider(e.t, 1, e.distance);
  // Interior critical point [5.2-5.4]: (p0 - q0) + s d1 - t d2 orthogonal to d1 and d2.
  double x0[kMaxDim], d1[kMaxDim], d2[kMaxDim];
  {
    for (uint32_t i = 0; i < dim; ++i) x0[i] = p0[i] - q0[i], d1[i] = p1[i] - p0[i], d2[i] = q0[i] - q1[i];
    auto g = [&](int k) -> const double* { return k == 0 ? d1 : d2; };
    double lam[2];
    if (affine_minimiser<D>(x0, g, 2, dim, lam) && lam[0] > 0 && lam[0] < 1 && lam[1] > 0 && lam[1] < 1)
      consider(lam[0], lam[1], residual<D>(x0, g, lam, 2, dim));
  }
  return best;
}

template <uint32_t D>
PointTriangle closest_point_triangle(const double* p, const double* a, const double* b, const double* c,
                                     uint32_t dim) {
  if constexpr (D != 0) dim = D;
  PointTriangle best;
  if (bad_dim(dim)) return best.distance = NAN, best;
  best.distance = INFINITY;
  auto edge = [&](const double* u, const double* v, int iu, int iv) {
    const PointSegment e = closest_point_segment<D>(p, u, v, dim);
    if (e.distance < best.distance) {
      best.distance = e.distance;
      best.bary[0] = best.bary[1] = best.bary[2] = 0;
      best.bary[iu] = 1 - e.t;
      best.bary[iv] += e.t;
    }
  };
  edge(a, b, 0, 1);
  edge(b, c, 1, 2);
  edge(c, a, 2, 0);
  // Interior [5.5-5.6]: (a - p) + u (b - a) + v (c - a) orthogonal to both edges.
  {
    double x0[kMaxDim], e1[kMaxDim], e2[kMaxDim];
    for (uint32_t i = 0; i < dim; ++i) x0[i] = a[i] - p[i], e1[i] = b[i] - a[i], e2[i] = c[i] - a[i];
    auto g = [&](int k) -> const double* { return k == 0 ? e1 : e2; };
    double lam[2];
    if (affine_minimiser<D>(x0, g, 2, dim, lam) && lam[0] > 0 && lam[1] > 0 && lam[0] + lam[1] < 1) {
      const double d = residual<D>(x0, g, lam, 2, dim);
      if (d < best.distance) {
        best.distance = d;
        best.bary[0] = 1 - lam[0] - lam[1], best.bary[1] = lam[0], best.bary[2] = lam[1];
      }
    }
  }
  return best;
}

template <uint32_t D>
double segment_triangle_distance(const double* p0, const double* p1, const double* a, const double* b,
                                 const double* c, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  if (bad_dim(dim)) return NAN;
  // The segment's endpoints against the triangle, the segment against its edges...
  double best = std::min(closest_point_triangle<D>(p0, a, b, c, dim).distance,
                         closest_point_triangle<D>(p1, a, b, c, dim).distance);
  best = std::min(best, closest_points_segment_segment<D>(p0, p1, a, b, dim).distance);
  best = std::min(best, closest_points_segment_segment<D>(p0, p1, b, c, dim).distance);
  best = std::min(best, closest_points_segment_segment<D>(p0, p1, c, a, dim).distance);
  // ... and the segment's interior against the triangle's (where it pierces it in 3D).
  {
    double x0[kMaxDim], d[kMaxDim], e1[kMaxDim], e2[kMaxDim];
    for (uint32_t i = 0; i < dim; ++i)
      x0[i] = p0[i] - a[i], d[i] = p1[i] - p0[i], e1[i] = a[i] - b[i], e2[i] = a[i] - c[i];
    auto g = [&](int k) -> const double* { return k == 0 ? d : k == 1 ? e1 : e2; };
    double lam[3];
    if (affine_minimiser<D>(x0, g, 3, dim, lam) && lam[0] > 0 && lam[0] < 1 && lam[1] > 0 && lam[2] > 0 &&
        lam[1] + lam[2] < 1)
      best = std::min(best, residual<D>(x0, g, lam, 3, dim));
  }
  return best;
}

// The interior candidates of the face pairs, each the unconstrained minimum over the
// affine hulls when it lies strictly inside both faces, else INFINITY.

template <uint32_t D>
double interior_point_triangle(const double* p, const double* a, const double* b, const double* c, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double x0[kMaxDim], e1[kMaxDim], e2[kMaxDim];
  for (uint32_t i = 0; i < dim; ++i) x0[i] = a[i] - p[i], e1[i] = b[i] - a[i], e2[i] = c[i] - a[i];
  auto g = [&](int k) -> const double* { return k == 0 ? e1 : e2; };
  double lam[2];
  if (affine_minimiser<D>(x0, g, 2, dim, lam) && lam[0] > 0 && lam[1] > 0 && lam[0] + lam[1] < 1)
    return residual<D>(x0, g, lam, 2, dim);
  return INFINITY;
}

template <uint32_t D>
double interior_segment_segment(const double* p0, const double* p1, const double* q0, const double* q1, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double x0[kMaxDim], d1[kMaxDim], d2[kMaxDim];
  for (uint32_t i = 0; i < dim; ++i) x0[i] = p0[i] - q0[i], d1[i] = p1[i] - p0[i], d2[i] = q0[i] - q1[i];
  auto g = [&](int k) -> const double* { return k == 0 ? d1 : d2; };
  double lam[2];
  if (affine_minimiser<D>(x0, g, 2, dim, lam) && lam[0] > 0 && lam[0] < 1 && lam[1] > 0 && lam[1] < 1)
    return residual<D>(x0, g, lam, 2, dim);
  return INFINITY;
}

template <uint32_t D>
double interior_segment_triangle(const double* p0, const double* p1, const double* a, const double* b,
                                 const double* c, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double x0[kMaxDim], d[kMaxDim], e1[kMaxDim], e2[kMaxDim];
  for (uint32_t i = 0; i < dim; ++i) x0[i] = p0[i] - a[i], d[i] = p1[i] - p0[i], e1[i] = a[i] - b[i], e2[i] = a[i] - c[i];
  auto g = [&](int k) -> const double* { return k == 0 ? d : k == 1 ? e1 : e2; };
  double lam[3];
  if (affine_minimiser<D>(x0, g, 3, dim, lam) && lam[0] > 0 && lam[0] < 1 && lam[1] > 0 && lam[2] > 0 &&
      lam[1] + lam[2] < 1)
    return residual<D>(x0, g, lam, 3, dim);
  return INFINITY;
}

template <uint32_t D>
double interior_triangle_triangle(const double* a0, const double* a1, const double* a2, const double* b0,
                                  const double* b1, const double* b2, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  double x0[kMaxDim], g4[4][kMaxDim];
  for (uint32_t i = 0; i < dim; ++i) {
    x0[i] = a0[i] - b0[i];
    g4[0][i] = a1[i] - a0[i], g4[1][i] = a2[i] - a0[i];
    g4[2][i] = b0[i] - b1[i], g4[3][i] = b0[i] - b2[i];
  }
  auto g = [&](int k) -> const double* { return g4[k]; };
  double lam[4];
  if (affine_minimiser<D>(x0, g, 4, dim, lam) && lam[0] > 0 && lam[1] > 0 && lam[0] + lam[1] < 1 && lam[2] > 0 &&
      lam[3] > 0 && lam[2] + lam[3] < 1)
    return residual<D>(x0, g, lam, 4, dim);
  return INFINITY;
}

// The unit direction from a's point to b's at the closest points of faces fa of A and fb
// of B (numbered 0-2 vertices, 3-5 edges from vertex k to k + 1, 6 the triangle), or zeros
// (no face pair, a singular solve, or points that coincide).
template <uint32_t D>
void face_pair_direction(const double* const* A, const double* const* B, int fa, int fb, uint32_t dim, double* dir) {
  if constexpr (D != 0) dim = D;
  for (uint32_t i = 0; i < dim; ++i) dir[i] = 0;
  if (fa < 0 || fb < 0) return;
  const double* P[3];
  const double* Q[3];
  auto face = [](const double* const* T, int f, const double** F) {  // its vertices, how many
    if (f < 3) {
      F[0] = T[f];
      return 1;
    }
    if (f < 6) {
      F[0] = T[f - 3];
      F[1] = T[(f - 2) % 3];
      return 2;
    }
    F[0] = T[0];
    F[1] = T[1];
    F[2] = T[2];
    return 3;
  };
  const int np = face(A, fa, P), nq = face(B, fb, Q);
  // p = P0 + sum lam_k (P_k - P0), q = Q0 + sum mu_k (Q_k - Q0); p - q = x0 + sum of the
  // directions, minimised over the hulls (the candidate found it inside both faces; a
  // vertex against an edge is clamped to the edge).
  double x0[kMaxDim], g4[4][kMaxDim], lam[4];
  int n = 0;
  for (uint32_t i = 0; i < dim; ++i) x0[i] = P[0][i] - Q[0][i];
  for (int k = 1; k < np; ++k, ++n)
    for (uint32_t i = 0; i < dim; ++i) g4[n][i] = P[k][i] - P[0][i];
  for (int k = 1; k < nq; ++k, ++n)
    for (uint32_t i = 0; i < dim; ++i) g4[n][i] = Q[0][i] - Q[k][i];
  auto g = [&](int k) -> const double* { return g4[k]; };
  if (n > 0 && !affine_minimiser<D>(x0, g, n, dim, lam)) return;
  if (n == 1) lam[0] = std::clamp(lam[0], 0.0, 1.0);
  double l2 = 0;
  for (uint32_t i = 0; i < dim; ++i) {
    double v = x0[i];
    for (int k = 0; k < n; ++k) v += lam[k] * g4[k][i];
    dir[i] = -v;  // q - p
    l2 += v * v;
  }
  const double l = std::sqrt(l2);
  for (uint32_t i = 0; i < dim; ++i) dir[i] = l > 0 ? dir[i] / l : 0.0;
}

template <uint32_t D>
double triangle_triangle_distance(const double* a0, const double* a1, const double* a2, const double* b0,
                                  const double* b1, const double* b2, uint32_t dim) {
  if constexpr (D != 0) dim = D;
  if (bad_dim(dim)) return NAN;
  // Each face pair once: vertex-edge (with vertex-vertex), vertex-interior, edge-edge,
  // edge-interior and (dim >= 4) interior-interior. A pair's minimum lies in the interior
  // of some pair of faces; singular (degenerate) solves are covered by the lower faces.
  double best = INFINITY;
  const double* A[3] = {a0, a1, a2};
  const double* B[3] = {b0, b1, b2};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      best = std::min(best, closest_point_segment<D>(A[i], B[k], B[(k + 1) % 3], dim).distance);
      best = std::min(best, closest_point_segment<D>(B[i], A[k], A[(k + 1) % 3], dim).distance);
      best = std::min(best, interior_segment_segment<D>(A[i], A[(i + 1) % 3], B[k], B[(k + 1) % 3], dim));
    }
  for (int i = 0; i < 3; ++i) {
    best = std::min(best, interior_point_triangle<D>(A[i], b0, b1, b2, dim));
    best = std::min(best, interior_point_triangle<D>(B[i], a0, a1, a2, dim));
    best = std::min(best, interior_segment_triangle<D>(A[i], A[(i + 1) % 3], b0, b1, b2, dim));
    best = std::min(best, interior_segment_triangle<D>(B[i], B[(i + 1) % 3], a0, a1, a2, dim));
  }
  // Interior against interior: an isolated point for generic triangles in R^4.
  if (dim >= 4) best = std::min(best, interior_triangle_triangle<D>(a0, a1, a2, b0, b1, b2, dim));
  return best;
}

template <uint32_t D>
double triangle_triangle_distance_below(const double* a0, const double* a1, const double* a2, const double* b0,
                                        const double* b1, const double* b2, double cap, uint32_t dim, double* dir) {
  if constexpr (D != 0) dim = D;
  if (bad_dim(dim)) return NAN;
  const double* A[3] = {a0, a1, a2};
  const double* B[3] = {b0, b1, b2};
  // Each triangle's face boxes: vertices 0-2, edges 3-5 (edge k from vertex k to k + 1),
  // the triangle 6.
  double alo[7][kMaxDim], ahi[7][kMaxDim], blo[7][kMaxDim], bhi[7][kMaxDim];
  auto boxes = [dim](const double* const* P, double (*lo)[kMaxDim], double (*hi)[kMaxDim]) {
    for (uint32_t i = 0; i < dim; ++i) {
      for (int k = 0; k < 3; ++k) lo[k][i] = hi[k][i] = P[k][i];
      for (int k = 0; k < 3; ++k) {
        lo[3 + k][i] = std::min(P[k][i], P[(k + 1) % 3][i]);
        hi[3 + k][i] = std::max(P[k][i], P[(k + 1) % 3][i]);
      }
      lo[6][i] = std::min({P[0][i], P[1][i], P[2][i]});
      hi[6][i] = std::max({P[0][i], P[1][i], P[2][i]});
    }
  };
  boxes(A, alo, ahi);
  boxes(B, blo, bhi);
  double best = INFINITY, skipped = INFINITY;
  // The face pair of the least candidate so far (faces numbered as the boxes), for dir.
  int best_fa = -1, best_fb = -1;
  auto take = [&](double d, int fa, int fb) {
    if (d < best) best = d, best_fa = fa, best_fb = fb;
  };
  // Whether face pair (fa of a, fb of b) can hold a candidate below min(best, cap).
  auto want = [&](int fa, int fb) {
    double s = 0;
    for (uint32_t i = 0; i < dim; ++i) {
      const double g = std::max(alo[fa][i] - bhi[fb][i], blo[fb][i] - ahi[fa][i]);
      if (g > 0) s += g * g;
    }
    const double g = std::sqrt(s);
    if (g < std::min(best, cap)) return true;
    skipped = std::min(skipped, g);
    return false;
  };
  // The candidates of triangle_triangle_distance, vertex against interior first (the
  // least for elements lying along each other, so that the rest is passed over sooner).
  for (int i = 0; i < 3; ++i) {
    if (want(i, 6)) take(interior_point_triangle<D>(A[i], b0, b1, b2, dim), i, 6);
    if (want(6, i)) take(interior_point_triangle<D>(B[i], a0, a1, a2, dim), 6, i);
  }
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) {
      if (want(i, 3 + k)) take(closest_point_segment<D>(A[i], B[k], B[(k + 1) % 3], dim).distance, i, 3 + k);
      if (want(3 + k, i)) take(closest_point_segment<D>(B[i], A[k], A[(k + 1) % 3], dim).distance, 3 + k, i);
      if (want(3 + i, 3 + k))
        take(interior_segment_segment<D>(A[i], A[(i + 1) % 3], B[k], B[(k + 1) % 3], dim), 3 + i, 3 + k);
    }
  for (int i = 0; i < 3; ++i) {
    if (want(3 + i, 6)) take(interior_segment_triangle<D>(A[i], A[(i + 1) % 3], b0, b1, b2, dim), 3 + i, 6);
    if (want(6, 3 + i)) take(interior_segment_triangle<D>(B[i], B[(i + 1) % 3], a0, a1, a2, dim), 6, 3 + i);
  }
  if (dim >= 4 && want(6, 6)) take(interior_triangle_triangle<D>(a0, a1, a2, b0, b1, b2, dim), 6, 6);
  if (dir) face_pair_direction<D>(A, B, best_fa, best_fb, dim, dir);
  return std::min(best, skipped);
}

}  // namespace dim_t
}  // namespace

PointSegment closest_point_segment(const double* p, const double* a, const double* b, uint32_t dim) {
  return dim == 4 ? dim_t::closest_point_segment<4>(p, a, b, dim) : dim_t::closest_point_segment<0>(p, a, b, dim);
}
SegmentSegment closest_points_segment_segment(const double* p0, const double* p1, const double* q0,
                                              const double* q1, uint32_t dim) {
  return dim == 4 ? dim_t::closest_points_segment_segment<4>(p0, p1, q0, q1, dim)
                  : dim_t::closest_points_segment_segment<0>(p0, p1, q0, q1, dim);
}
PointTriangle closest_point_triangle(const double* p, const double* a, const double* b, const double* c,
                                     uint32_t dim) {
  return dim == 4 ? dim_t::closest_point_triangle<4>(p, a, b, c, dim) : dim_t::closest_point_triangle<0>(p, a, b, c, dim);
}
double segment_triangle_distance(const double* p0, const double* p1, const double* a, const double* b,
                                 const double* c, uint32_t dim) {
  return dim == 4 ? dim_t::segment_triangle_distance<4>(p0, p1, a, b, c, dim)
                  : dim_t::segment_triangle_distance<0>(p0, p1, a, b, c, dim);
}
double triangle_triangle_distance(const double* a0, const double* a1, const double* a2, const double* b0,
                                  const double* b1, const double* b2, uint32_t dim) {
  return dim == 4 ? dim_t::triangle_triangle_distance<4>(a0, a1, a2, b0, b1, b2, dim)
                  : dim_t::triangle_triangle_distance<0>(a0, a1, a2, b0, b1, b2, dim);
}
double triangle_triangle_distance_below(const double* a0, const double* a1, const double* a2, const double* b0,
                                        const double* b1, const double* b2, double cap, uint32_t dim, double* dir) {
  return dim == 4 ? dim_t::triangle_triangle_distance_below<4>(a0, a1, a2, b0, b1, b2, cap, dim, dir)
                  : dim_t::triangle_triangle_distance_below<0>(a0, a1, a2, b0, b1, b2, cap, dim, dir);
}

}  // namespace sb::core
