// Self-intersections in R^4 and in the 3D shadow; see surface_intersections.h.
//
// Index:
//   [SECTION] Small linear algebra and closest points in R^4
//   [SECTION] Triangle-triangle in R^4
//   [SECTION] Broad phase: uniform grid of boxes
//   [SECTION] Embedding check
//   [SECTION] Shadow curves: events
//   [SECTION] Shadow curves: exact predicates
//   [SECTION] Shadow curves: triangle-triangle segments in 3D
//   [SECTION] Shadow curves: chaining
#include "surface_intersections.h"

#include "radix_sort.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <thread>
#include <tuple>
#include <utility>
#include <unordered_map>

namespace sb::core {
namespace {

using glm::dvec3;
using glm::dvec4;

// [SECTION] Small linear algebra and closest points in R^4

// Solves the n x n system a x = b (row-major a) by Gaussian elimination with partial
// pivoting. False when a pivot is below pivot_floor (singular for our purposes).
template <int N>
bool solve(std::array<double, N * N> a, std::array<double, N> b, double pivot_floor, std::array<double, N>* x) {
  for (int c = 0; c < N; ++c) {
    int p = c;
    for (int r = c + 1; r < N; ++r)
      if (std::abs(a[r * N + c]) > std::abs(a[p * N + c])) p = r;
    if (!(std::abs(a[p * N + c]) > pivot_floor)) return false;
    if (p != c) {
      for (int k = 0; k < N; ++k) std::swap(a[p * N + k], a[c * N + k]);
      std::swap(b[p], b[c]);
    }
    for (int r = c + 1; r < N; ++r) {
      const double f = a[r * N + c] / a[c * N + c];
      for (int k = c; k < N; ++k) a[r * N + k] -= f * a[c * N + k];
      b[r] -= f * b[c];
    }
  }
  for (int r = N - 1; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < N; ++k) s -= a[r * N + k] * (*x)[k];
    (*x)[r] = s / a[r * N + r];
  }
  return true;
}

// Closest points of segments p0p1 and q0q1 in any dimension, clamped to both segments
// [5.2-5.4] (Ericson, Real-Time Collision Detection 5.1.9). Returns the squared distance.
double segment_segment_dist2(const dvec4& p0, const dvec4& p1, const dvec4& q0, const dvec4& q1) {
  const dvec4 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = glm::dot(d1, d1), e = glm::dot(d2, d2), f = glm::dot(d2, r);
  constexpr double EPS = 1e-300;
  double s, t;
  if (a <= EPS && e <= EPS) return glm::dot(r, r);
  if (a <= EPS) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = glm::dot(d1, r);
    if (e <= EPS) {
      t = 0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = glm::dot(d1, d2), denom = a * e - b * b;
      s = denom > 1e-14 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  const dvec4 d = (p0 + s * d1) - (q0 + t * d2);
  return glm::dot(d, d);
}

// Closest point of triangle abc to p by Voronoi regions, dot products only, so it holds
// in R^4 as in R^3 [5.5, 5.6, Figure 5.11] (Ericson 5.1.5). Returns the squared distance.
double point_triangle_dist2(const dvec4& p, const dvec4& a, const dvec4& b, const dvec4& c) {
  const dvec4 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  auto dist2 = [&](const dvec4& q) { return glm::dot(p - q, p - q); };
  if (d1 <= 0 && d2 <= 0) return dist2(a);
  const dvec4 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return dist2(b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return dist2(a + (d1 / (d1 - d3)) * ab);
  const dvec4 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return dist2(c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return dist2(a + (d2 / (d2 - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return dist2(b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return std::min({dist2(a), dist2(b), dist2(c)});  // degenerate triangle
  const double v = vb / denom, w = vc / denom;
  return dist2(a + ab * v + ac * w);
}

// The segment p + r d (r in [0,1]) against the interior of triangle a + s e1 + t e2:
// the least-squares point of the two affine spans, when it lies inside both. Returns
// the squared distance there, or +inf when that point is not inside (the boundary
// cases are covered by the other feature pairs) or the spans are parallel.
double segment_interior_dist2(const dvec4& p, const dvec4& d, const dvec4& a, const dvec4& e1, const dvec4& e2) {
  // Minimise |p + r d - a - s e1 - t e2|^2: normal equations of [d, -e1, -e2].
  const dvec4 cols[3] = {d, -e1, -e2};
  const dvec4 rhs = a - p;
  std::array<double, 9> g{};
  std::array<double, 3> b{};
  double scale = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) g[i * 3 + j] = glm::dot(cols[i], cols[j]);
    b[i] = glm::dot(cols[i], rhs);
    scale = std::max(scale, g[i * 3 + i]);
  }
  std::array<double, 3> x{};
  if (!solve<3>(g, b, 1e-12 * scale, &x)) return HUGE_VAL;
  const double r = x[0], s = x[1], t = x[2];
  if (r < 0 || r > 1 || s < 0 || t < 0 || s + t > 1) return HUGE_VAL;
  const dvec4 q = p + r * d - (a + s * e1 + t * e2);
  return glm::dot(q, q);
}

// [SECTION] Triangle-triangle in R^4

// The interior-interior case: the two affine planes meet in one point when
// [e1 e2 -f1 -f2] is regular; true and that point's (s1,s2,t1,t2) when it does.
bool plane_plane_point(const dvec4& a0, const dvec4& e1, const dvec4& e2, const dvec4& b0, const dvec4& f1,
                       const dvec4& f2, std::array<double, 4>* x) {
  std::array<double, 16> m{};
  const dvec4 cols[4] = {e1, e2, -f1, -f2};
  double scale = 0;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      m[r * 4 + c] = cols[c][r];
      scale = std::max(scale, std::abs(cols[c][r]));
    }
  const dvec4 rhs = b0 - a0;
  return solve<4>(m, {rhs.x, rhs.y, rhs.z, rhs.w}, 1e-10 * scale, x);
}

bool inside_triangle(double s, double t, double slack) { return s >= -slack && t >= -slack && s + t <= 1 + slack; }

// Squared distance, stopping early once it is known to be <= stop2.
double triangle_dist2(const dvec4& a0, const dvec4& a1, const dvec4& a2, const dvec4& b0, const dvec4& b1,
                      const dvec4& b2, double stop2) {
  const dvec4 e1 = a1 - a0, e2 = a2 - a0, f1 = b1 - b0, f2 = b2 - b0;
  std::array<double, 4> x{};
  if (plane_plane_point(a0, e1, e2, b0, f1, f2, &x) && inside_triangle(x[0], x[1], 0) && inside_triangle(x[2], x[3], 0))
    return 0;  // the transverse case: an isolated common point
  double best = HUGE_VAL;
  auto take = [&](double d2) {
    best = std::min(best, d2);
    return best <= stop2;
  };
  const dvec4* A[3] = {&a0, &a1, &a2};
  const dvec4* B[3] = {&b0, &b1, &b2};
  for (int i = 0; i < 3; ++i) {
    if (take(point_triangle_dist2(*A[i], b0, b1, b2))) return best;
    if (take(point_triangle_dist2(*B[i], a0, a1, a2))) return best;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (take(segment_segment_dist2(*A[i], *A[(i + 1) % 3], *B[j], *B[(j + 1) % 3]))) return best;
  for (int i = 0; i < 3; ++i) {
    if (take(segment_interior_dist2(*A[i], *A[(i + 1) % 3] - *A[i], b0, f1, f2))) return best;
    if (take(segment_interior_dist2(*B[i], *B[(i + 1) % 3] - *B[i], a0, e1, e2))) return best;
  }
  return best;
}

}  // namespace

double triangle_distance_r4(const dvec4& a0, const dvec4& a1, const dvec4& a2, const dvec4& b0, const dvec4& b1,
                            const dvec4& b2) {
  return std::sqrt(triangle_dist2(a0, a1, a2, b0, b1, b2, -1));
}

bool triangles_intersect_r4(const dvec4& a0, const dvec4& a1, const dvec4& a2, const dvec4& b0, const dvec4& b1,
                            const dvec4& b2, double tolerance) {
  const double tol = std::max(tolerance, 0.0);
  return triangle_dist2(a0, a1, a2, b0, b1, b2, tol * tol) <= tol * tol;
}

namespace {

// [SECTION] Broad phase: uniform grid of boxes

// Runs fn(begin, end, slice) over `threads` equal slices of [0, n), the first on this thread.
template <class Fn>
void parallel_ranges(size_t n, unsigned threads, Fn&& fn) {
  if (threads <= 1 || n < 4096) {
    fn(size_t(0), n, 0u);
    return;
  }
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back([&, t] { fn(n * t / threads, n * (t + 1) / threads, t); });
  fn(size_t(0), n / threads, 0u);
  for (std::thread& t : pool) t.join();
}

constexpr double MAX_CELLS = 1000;  // per axis; cell indices fit in 16 bits
// Runs of cells handed to the threads: enough that a slow run does not leave one idle.
constexpr unsigned CHUNKS_PER_THREAD = 32;

// Memory the broad phase reuses from call to call on the same thread, so a view change
// does not map and fault in fresh pages (it holds about 40 bytes per item of the largest
// input this thread has seen, until the thread ends).
template <int D>
struct GridScratch {
  std::vector<double> extents;
  std::vector<char> kind;                          // per item: in the grid, big or empty
  std::vector<uint32_t> big;                       // the big items, tested against all
  struct Ranged {
    std::array<uint16_t, 2 * D> range;
    uint32_t item;
  };
  std::vector<Ranged> by_x;                        // items by the low x of their boxes
  std::vector<uint64_t> sort_keys, sort_keys2;     // (x key << 32 | item) while sorting
  std::vector<std::array<uint16_t, 2 * D>> range;  // per item: first cells, then last cells
  std::vector<std::vector<uint32_t>> part_count;   // counting sort: per thread, per cell
  std::vector<std::pair<uint64_t, uint32_t>> inc, inc2;  // (cell, item): radix-sort fallback
  std::vector<uint32_t> items;                     // items, grouped by cell
  std::vector<uint64_t> keys;                      // per non-empty cell: its index
  std::vector<uint32_t> starts;                    // per non-empty cell: first in items; + end
};

// Calls visit(cell coordinates) for every cell of item i's box range, last axis fastest.
template <int D, class Visit>
void for_cells(const std::array<uint16_t, 2 * D>& r, Visit&& visit) {
  if constexpr (D == 3) {  // the shadow's case, on the hot path: plain loops
    for (uint32_t x = r[0]; x <= r[3]; ++x)
      for (uint32_t y = r[1]; y <= r[4]; ++y)
        for (uint32_t z = r[2]; z <= r[5]; ++z) visit(std::array<uint32_t, 3>{x, y, z});
    return;
  }
  for (int k = 0; k < D; ++k)
    if (r[k] > r[D + k]) return;  // an empty range
  std::array<uint32_t, D> c;
  for (int k = 0; k < D; ++k) c[k] = r[k];
  for (;;) {
    visit(c);
    int k = D - 1;
    for (; k >= 0; --k) {
      if (++c[k] <= r[D + k]) break;
      c[k] = r[k];
    }
    if (k < 0) return;
  }
}

// The box [lo, hi] as floats rounded outwards (low corner, then high corner); an empty or
// NaN box becomes [+inf, -inf], which meets nothing and sorts after every sweep.
template <int D>
std::array<float, 2 * D> float_box(const std::array<double, D>& lo, const std::array<double, D>& hi) {
  std::array<float, 2 * D> b;
  bool empty = false;
  for (int k = 0; k < D; ++k) {
    b[k] = float_down(lo[k]);
    b[D + k] = float_up(hi[k]);
    empty |= !(lo[k] <= hi[k]);
  }
  if (empty)
    for (int k = 0; k < D; ++k) b[k] = HUGE_VALF, b[D + k] = -HUGE_VALF;
  return b;
}

// The sweep's inner loop tests W pairs at once in GCC vector types: W = 8 where an x86-64
// CPU has AVX2 (chosen at run time), else W = 4 (SSE2 on every x86-64, NEON or plain code
// elsewhere). PAD >= the largest W.
constexpr size_t PAD = 8;
template <size_t W>
struct Lanes {
  typedef float Float __attribute__((vector_size(4 * W)));
  typedef int32_t Int __attribute__((vector_size(4 * W)));
};
// The lane code is always inlined, so a 32-byte vector never crosses a call (GCC's note
// that AVX vectors change the calling convention is moot here).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
template <class V, class T>
[[gnu::always_inline]] inline V load_lanes(const T* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// One grid cell's items, gathered axis by axis (floats and 32-bit indices), sorted by the
// x key of their low end, with PAD entries of padding after the last (no mask bits).
template <int D>
struct CellItems {
  std::array<std::vector<float>, D> lo, hi;
  std::vector<int32_t> mask, v[3];  // owner-cell bits; vertex indices, corner by corner
  std::vector<int32_t> key_lo, key_hi;  // x keys of the box's ends (the sweep's order)
  std::vector<uint32_t> id;
  size_t m = 0;
};

// The sweep over one cell: every box meets the boxes whose low x key is at most its high
// one (the boxes that start before it ends), W lanes at a time; a lane passes the box test
// on every axis, the owner cell (the masks together have every bit) and the shared-vertex
// test (adjacent is connectivity, not an intersection). Most lanes fail one or another,
// unpredictably, so the test is branch-free; the rare hits go to pair(chunk, i, j), i < j.
template <int D, size_t W, class Pair>
[[gnu::always_inline]] inline void sweep_cell_lanes(const CellItems<D>& c, size_t chunk, Pair& pair) {
  using F = typename Lanes<W>::Float;
  using I = typename Lanes<W>::Int;
  constexpr int32_t FULL = (1 << D) - 1;
  const size_t m = c.m;
  std::array<const float*, D> lo, hi;  // plain pointers: pair() may not move them
  for (int k = 0; k < D; ++k) lo[k] = c.lo[k].data(), hi[k] = c.hi[k].data();
  const int32_t *mk = c.mask.data(), *v0 = c.v[0].data(), *v1 = c.v[1].data(), *v2 = c.v[2].data();
  for (size_t p = 0; p + 1 < m; ++p) {
    const int32_t end = c.key_hi[p];
    const int32_t* key = c.key_lo.data();
    const I mp = I{} + mk[p], a0 = I{} + v0[p], a1 = I{} + v1[p], a2 = I{} + v2[p];
    F plo[D], phi[D];
    for (int k = 0; k < D; ++k) plo[k] = F{} + lo[k][p], phi[k] = F{} + hi[k][p];
    for (size_t q = p + 1; q < m && key[q] <= end; q += W) {
      I ok = (mp | load_lanes<I>(mk + q)) == FULL;
      for (int k = 0; k < D; ++k) ok &= (load_lanes<F>(lo[k] + q) <= phi[k]) & (plo[k] <= load_lanes<F>(hi[k] + q));
      const I b0 = load_lanes<I>(v0 + q), b1 = load_lanes<I>(v1 + q), b2 = load_lanes<I>(v2 + q);
      ok &= ~((a0 == b0) | (a0 == b1) | (a0 == b2) | (a1 == b0) | (a1 == b1) | (a1 == b2) | (a2 == b0) |
              (a2 == b1) | (a2 == b2));
      uint64_t words[W / 2], any = 0;  // any lane set: an OR of 64-bit words, not of lanes
      std::memcpy(words, &ok, sizeof ok);
      for (size_t w = 0; w < W / 2; ++w) any |= words[w];
      if (!any) continue;
      for (size_t l = 0; l < W; ++l)
        if (ok[l]) pair(chunk, std::min(c.id[p], c.id[q + l]), std::max(c.id[p], c.id[q + l]));
    }
  }
}

#pragma GCC diagnostic pop

#if defined(__x86_64__)
template <int D, class Pair>
[[gnu::target("avx2")]] void sweep_cell_avx2(const CellItems<D>& c, size_t chunk, Pair& pair) {
  sweep_cell_lanes<D, 8>(c, chunk, pair);
}
#endif
template <int D, class Pair>
void sweep_cell_4(const CellItems<D>& c, size_t chunk, Pair& pair) {
  sweep_cell_lanes<D, 4>(c, chunk, pair);
}
template <int D, class Pair>
void sweep_cell(const CellItems<D>& c, size_t chunk, Pair& pair, bool wide) {
#if defined(__x86_64__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && wide) return sweep_cell_avx2<D>(c, chunk, pair);
#endif
  (void)wide;
  sweep_cell_4<D>(c, chunk, pair);
}

// Calls pair(chunk, i, j) (i < j) once for every two items whose closed D-dimensional
// boxes overlap and whose vertex triples share no vertex (adjacent in the mesh). The
// grid's cell is about three times the median box (the median, not the mean: a few long
// slivers must not coarsen the grid for everyone), so a box covers few cells; a pair is
// reported only from the cell holding the low corner of the boxes' overlap. Cells are
// visited in increasing order, split into at most 8 * threads runs of consecutive cells
// (chunks); with threads > 1 the chunks go to worker threads, so pair() may touch only
// per-chunk state. Returns the number of chunks used. With cancel raised (by another
// thread) the sweep stops at the next cell and the pairs reported are incomplete.
template <int D, class Pair>
size_t overlapping_boxes(const std::vector<std::array<float, 2 * D>>& boxes, const std::vector<glm::u32vec3>& verts,
                         unsigned threads, bool wide_lanes, Pair&& pair,
                         const std::atomic<bool>* cancel = nullptr) {
  const size_t n = boxes.size();
  if (n < 2) return 0;
  static thread_local GridScratch<D> tls;
  GridScratch<D>& sc = tls;  // the workers must see this thread's copy, not their own
  // The grid.
  std::array<double, D> lo, hi;
  lo.fill(HUGE_VAL);
  hi.fill(-HUGE_VAL);
  // The median of a sample of at most ~8k boxes: the cell size is only a heuristic (the
  // result does not depend on the grid), and a full nth_element is a serial ~1 ms at 100k.
  // Empty boxes (NaN corners) meet nothing and are left out of everything.
  auto extent = [&](size_t i) {  // the box's longest side; +inf when infinite, -1 when empty
    double e = 0;
    for (int k = 0; k < D; ++k) {
      const double side = double(boxes[i][D + k]) - double(boxes[i][k]);
      e = side >= 0 ? std::max(e, side) : -1;  // NaN side: empty
      if (e < 0) break;
    }
    return e;
  };
  const size_t stride = std::max<size_t>(1, n / 8192);
  sc.extents.clear();
  for (size_t i = 0; i < n; i += stride)
    if (const double e = extent(i); e >= 0) sc.extents.push_back(e);
  const double median = sc.extents.empty() ? 0 : [&] {
    const size_t mid = sc.extents.size() / 2;
    std::nth_element(sc.extents.begin(), sc.extents.begin() + ptrdiff_t(mid), sc.extents.end());
    return sc.extents[mid];
  }();
  // Boxes far larger than the median (a vertex near the 4D eye in perspective, sent far
  // out or to infinity) would cover a great many cells and stretch the grid: they are kept
  // apart and tested against every box instead.
  const double big = 64 * median;
  sc.big.clear();
  std::vector<char>& kind = sc.kind;  // per item: 0 in the grid, 1 big, 2 empty
  kind.resize(n);
  {
    std::array<double, 2 * D> none;
    for (int k = 0; k < D; ++k) none[k] = HUGE_VAL, none[D + k] = -HUGE_VAL;
    std::vector<std::array<double, 2 * D>> part(std::max(1u, threads), none);  // a slice's bounds
    parallel_ranges(n, threads, [&](size_t b, size_t e, unsigned t) {
      std::array<double, 2 * D> r = none;
      for (size_t i = b; i < e; ++i) {
        const double x = extent(i);
        kind[i] = x < 0 ? 2 : (x > big || !std::isfinite(x)) ? 1 : 0;
        if (kind[i] != 0) continue;
        for (int k = 0; k < D; ++k) {
          r[k] = std::min(r[k], double(boxes[i][k]));
          r[D + k] = std::max(r[D + k], double(boxes[i][D + k]));
        }
      }
      part[t] = r;
    });
    for (const auto& r : part)
      for (int k = 0; k < D; ++k) lo[k] = std::min(lo[k], r[k]), hi[k] = std::max(hi[k], r[D + k]);
  }
  for (uint32_t i = 0; i < n; ++i)
    if (kind[i] == 1) sc.big.push_back(i);
  // Three times the median box: measured faster than twice at 100k triangles (fewer cells
  // per box and a smaller counting array outweigh the longer per-cell sweeps).
  double cell = 3 * median;
  double span = 0;
  for (int k = 0; k < D; ++k) span = std::max(span, hi[k] - lo[k]);
  if (!(cell > span / MAX_CELLS)) cell = span / MAX_CELLS;
  if (!(cell > 0)) cell = 1;
  const double inv_cell = 1 / cell;
  // The sweep's order: the low x quantised to 16 bits across the grid (monotone, so boxes
  // that overlap in x have lo key <= the other's hi key; ties in any order).
  const double x_scale = hi[0] > lo[0] ? 65535 / (hi[0] - lo[0]) : 0;
  auto x_key = [&](float v) -> int32_t {
    const double t = (double(v) - lo[0]) * x_scale;
    return t >= 0 ? (t < 65535 ? int32_t(t) : 65535) : 0;
  };
  auto cell_of = [&](double v, int k) {  // floor, clamped to [0, MAX_CELLS + 1]; NaN: 0
    const double x = (v - lo[k]) * inv_cell;
    return x >= 0 ? (x < MAX_CELLS + 1 ? uint16_t(x) : uint16_t(MAX_CELLS + 1)) : uint16_t(0);
  };
  threads = std::max(1u, threads);
  std::vector<std::array<uint64_t, D>> part_cells(threads);
  std::vector<size_t> part_inc(threads, 0);
  sc.range.resize(n);
  sc.sort_keys.resize(n);
  sc.sort_keys2.resize(n);
  parallel_ranges(n, threads, [&](size_t b, size_t e, unsigned t) {
    std::array<uint64_t, D> cl;
    cl.fill(1);
    size_t inc = 0;
    for (size_t i = b; i < e; ++i) {
      sc.sort_keys[i] = uint64_t(x_key(boxes[i][0])) << 32 | i;
      if (kind[i] != 0) {  // in no cell: an empty range
        for (int k = 0; k < D; ++k) sc.range[i][k] = 1, sc.range[i][D + k] = 0;
        continue;
      }
      size_t m = 1;
      for (int k = 0; k < D; ++k) {
        auto& r = sc.range[i];
        r[k] = cell_of(boxes[i][k], k);
        r[D + k] = std::max(r[k], cell_of(boxes[i][D + k], k));  // NaN-safe
        cl[k] = std::max<uint64_t>(cl[k], r[D + k] + 1u);
        m *= size_t(r[D + k] - r[k] + 1);
      }
      inc += m;
    }
    part_cells[t] = cl;
    part_inc[t] = inc;
  });
  std::array<uint64_t, D> cells;
  cells.fill(1);
  size_t incidences = 0;
  for (unsigned t = 0; t < threads; ++t) {
    for (int k = 0; k < D; ++k) cells[k] = std::max(cells[k], part_cells[t][k]);
    incidences += part_inc[t];
  }
  // The items by the low x of their boxes, with their cell ranges beside them: filling the
  // cells in this order leaves every cell sorted for its sweep, and the two passes of the
  // counting sort read memory in order.
  radix_sort(sc.sort_keys, sc.sort_keys2, 32, 48, [](uint64_t x) { return x; });
  sc.by_x.resize(n);
  parallel_ranges(n, threads, [&](size_t b, size_t e, unsigned) {
    for (size_t p = b; p < e; ++p) {
      const uint32_t i = uint32_t(sc.sort_keys[p]);
      sc.by_x[p] = {sc.range[i], i};
    }
  });
  auto key_of = [&](const std::array<uint32_t, D>& c) {
    uint64_t key = 0;
    for (int k = 0; k < D; ++k) key = key * cells[k] + c[k];
    return key;
  };
  uint64_t total = 1;
  for (int k = 0; k < D; ++k) total *= cells[k];
  // Items grouped by cell, cells in increasing index, items by low x within a cell.
  sc.items.resize(incidences);
  sc.keys.clear();
  sc.starts.clear();
  if (total <= 8 * incidences + 4096) {
    // Counting sort, two passes over the incidences: each thread counts, then fills, one
    // slice of the x order; the cells' offsets go cell by cell, thread by thread, so every
    // cell's items stay in x order (the sort is stable).
    const unsigned parts = threads > 1 && n >= 4096 ? threads : 1;
    sc.part_count.resize(std::max<size_t>(sc.part_count.size(), parts));
    parallel_ranges(n, parts, [&](size_t b, size_t e, unsigned t) {
      std::vector<uint32_t>& count = sc.part_count[t];
      count.assign(total, 0);
      for (size_t p = b; p < e; ++p) for_cells<D>(sc.by_x[p].range, [&](const auto& c) { ++count[key_of(c)]; });
    });
    uint32_t running = 0;
    for (uint64_t k = 0; k < total; ++k) {
      const uint32_t first = running;
      for (unsigned t = 0; t < parts; ++t) running += std::exchange(sc.part_count[t][k], running);
      if (running > first) {
        sc.keys.push_back(k);
        sc.starts.push_back(first);
      }
    }
    parallel_ranges(n, parts, [&](size_t b, size_t e, unsigned t) {
      std::vector<uint32_t>& next = sc.part_count[t];
      for (size_t p = b; p < e; ++p) {
        const uint32_t i = sc.by_x[p].item;
        for_cells<D>(sc.by_x[p].range, [&](const auto& c) { sc.items[next[key_of(c)]++] = i; });
      }
    });
  } else {
    // A sparse grid (thin, widely spread input): LSD radix sort of the (cell, item) pairs.
    sc.inc.clear();
    for (const auto& r : sc.by_x)  // LSD radix sort is stable: cells stay sorted by x
      for_cells<D>(r.range, [&](const auto& c) { sc.inc.push_back({key_of(c), r.item}); });
    int bits = 0;
    while (bits < 64 && (uint64_t(1) << bits) < total) ++bits;
    radix_sort(sc.inc, sc.inc2, 0, bits, [](const std::pair<uint64_t, uint32_t>& e) { return e.first; });
    for (size_t p = 0; p < sc.inc.size(); ++p) {
      if (p == 0 || sc.inc[p].first != sc.inc[p - 1].first) {
        sc.keys.push_back(sc.inc[p].first);
        sc.starts.push_back(uint32_t(p));
      }
      sc.items[p] = sc.inc[p].second;
    }
  }
  sc.starts.push_back(uint32_t(incidences));
  const size_t ncells = sc.keys.size();
  // Chunks of about equal work (a cell's work ~ its pair count).
  const size_t nchunks = threads == 1 ? 1 : std::min<size_t>(ncells, threads * CHUNKS_PER_THREAD);
  std::vector<size_t> chunk_begin{0};  // first cell of each chunk, then ncells
  if (nchunks > 1) {
    auto work_of = [&](size_t c) {
      const double m = sc.starts[c + 1] - sc.starts[c];
      return m * (m - 1) / 2;
    };
    double work = 0, acc = 0;
    for (size_t c = 0; c < ncells; ++c) work += work_of(c);
    for (size_t c = 0; c + 1 < ncells && chunk_begin.size() < nchunks; ++c) {
      acc += work_of(c);
      if (acc >= work * double(chunk_begin.size()) / double(nchunks)) chunk_begin.push_back(c + 1);
    }
  }
  chunk_begin.push_back(ncells);
  const size_t used = chunk_begin.size() - 1;
  auto run_chunk = [&](size_t chunk) {
    // A cell's items come sorted by the low x of their boxes (the sweep's order).
    // mask bit k: the item's box starts in this cell's slab of axis k; the cell holds the
    // low corner of two boxes' overlap exactly when their masks together have every bit.
    CellItems<D> ci;
    for (size_t c = chunk_begin[chunk]; c < chunk_begin[chunk + 1]; ++c) {
      if (cancel && cancel->load(std::memory_order_relaxed)) return;
      const uint32_t s = sc.starts[c], e = sc.starts[c + 1];
      if (e - s < 2) continue;
      std::array<uint16_t, D> here;
      uint64_t key = sc.keys[c];
      for (int k = D - 1; k >= 0; --k) {
        here[k] = uint16_t(key % cells[k]);
        key /= cells[k];
      }
      const size_t m = ci.m = e - s;
      for (int k = 0; k < D; ++k) {
        ci.lo[k].assign(m + PAD, HUGE_VALF);
        ci.hi[k].assign(m + PAD, -HUGE_VALF);
      }
      ci.mask.assign(m + PAD, 0);
      for (auto& x : ci.v) x.assign(m + PAD, -1);
      ci.key_lo.resize(m);
      ci.key_hi.resize(m);
      ci.id.resize(m);
      for (size_t p = 0; p < m; ++p) {
        const uint32_t it = sc.items[s + p];
        int32_t bits = 0;
        for (int k = 0; k < D; ++k) {
          ci.lo[k][p] = boxes[it][k];
          ci.hi[k][p] = boxes[it][D + k];
          bits |= int32_t(sc.range[it][k] == here[k]) << k;
        }
        ci.mask[p] = bits;
        ci.key_lo[p] = x_key(boxes[it][0]);
        ci.key_hi[p] = x_key(boxes[it][D]);
        ci.id[p] = it;
        for (int x = 0; x < 3; ++x) ci.v[x][p] = int32_t(verts[it][x]);
      }
      sweep_cell<D>(ci, chunk, pair, wide_lanes);
    }
  };
  if (used == 1) {
    run_chunk(0);
  } else {
    std::atomic<size_t> next{0};
    auto worker = [&] {
      for (size_t c; (c = next.fetch_add(1)) < used;) run_chunk(c);
    };
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(worker);
    worker();
    for (std::thread& t : pool) t.join();
  }
  // Each big box against every box that is not empty (big ones once per pair).
  for (uint32_t b : sc.big) {
    if (cancel && cancel->load(std::memory_order_relaxed)) break;
    const auto& bb = boxes[b];
    const glm::u32vec3 vb = verts[b];
    for (uint32_t j = 0; j < n; ++j) {
      if (j == b || kind[j] == 2 || (kind[j] == 1 && j < b)) continue;
      bool ok = true;
      for (int k = 0; k < D; ++k) ok &= boxes[j][k] <= bb[D + k] && bb[k] <= boxes[j][D + k];
      const glm::u32vec3 vj = verts[j];
      for (int x = 0; x < 3; ++x) ok &= vb[x] != vj.x && vb[x] != vj.y && vb[x] != vj.z;
      if (ok) pair(size_t(0), std::min(b, j), std::max(b, j));
    }
  }
  return used;
}

// [SECTION] Embedding check

struct FlatTriangle {
  uint32_t part, face;
  glm::u32vec3 v;  // indices into the flattened vertex array
};

EmbeddingCheck check_parts(const std::vector<const Surface*>& parts, const EmbeddingOptions& options) {
  EmbeddingCheck out;
  std::vector<dvec4> pos;
  std::vector<FlatTriangle> tris;
  for (uint32_t p = 0; p < parts.size(); ++p) {
    const Surface& s = *parts[p];
    const uint32_t base = uint32_t(pos.size());
    pos.insert(pos.end(), s.positions.begin(), s.positions.end());
    for (uint32_t f = 0; f < s.triangles.size(); ++f) {
      const glm::u32vec3 t = s.triangles[f];
      if (t.x >= s.positions.size() || t.y >= s.positions.size() || t.z >= s.positions.size()) {
        if (out.problem.empty())
          out.problem = "part " + std::to_string(p) + " triangle " + std::to_string(f) + " names a vertex past " +
                        std::to_string(s.positions.size()) + "; it was not checked.";
        continue;
      }
      tris.push_back({p, f, t + glm::u32vec3(base)});
    }
  }
  dvec4 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const dvec4& q : pos) {
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  const double diag = pos.empty() ? 0 : glm::length(hi - lo);
  const double tol = options.tolerance >= 0 ? options.tolerance : 1e-9 * diag;
  out.tolerance = tol;
  std::vector<std::array<float, 8>> boxes(tris.size());
  for (size_t i = 0; i < tris.size(); ++i) {
    const dvec4 &a = pos[tris[i].v.x], &b = pos[tris[i].v.y], &c = pos[tris[i].v.z];
    const dvec4 mn = glm::min(a, glm::min(b, c)) - dvec4(tol), mx = glm::max(a, glm::max(b, c)) + dvec4(tol);
    boxes[i] = float_box<4>({mn.x, mn.y, mn.z, mn.w}, {mx.x, mx.y, mx.z, mx.w});
  }
  std::vector<glm::u32vec3> verts(tris.size());
  for (size_t i = 0; i < tris.size(); ++i) verts[i] = tris[i].v;
  // The pairs kept are the max_reported smallest by (part, face), whatever order the grid
  // finds them in: keep a pool of at most twice that, trimmed to the smallest.
  auto before = [](const TrianglePair& a, const TrianglePair& b) {
    return std::tie(a.part_a, a.face_a, a.part_b, a.face_b) < std::tie(b.part_a, b.face_a, b.part_b, b.face_b);
  };
  auto trim = [&] {
    if (out.pairs.size() <= options.max_reported) return;
    std::nth_element(out.pairs.begin(), out.pairs.begin() + ptrdiff_t(options.max_reported), out.pairs.end(), before);
    out.pairs.resize(options.max_reported);
  };
  overlapping_boxes<4>(boxes, verts, 1, true, [&](size_t, uint32_t i, uint32_t j) {
    const FlatTriangle &A = tris[i], &B = tris[j];
    ++out.candidate_pairs;
    const double d2 = triangle_dist2(pos[A.v.x], pos[A.v.y], pos[A.v.z], pos[B.v.x], pos[B.v.y], pos[B.v.z], tol * tol);
    if (d2 > tol * tol) return;
    ++out.intersecting_pairs;
    TrianglePair tp{A.part, A.face, B.part, B.face, std::sqrt(d2)};
    if (tp.part_a > tp.part_b || (tp.part_a == tp.part_b && tp.face_a > tp.face_b)) {
      std::swap(tp.part_a, tp.part_b);
      std::swap(tp.face_a, tp.face_b);
    }
    out.pairs.push_back(tp);
    if (out.pairs.size() >= 2 * options.max_reported + 64) trim();
  });
  trim();
  std::sort(out.pairs.begin(), out.pairs.end(), before);
  out.embedded = out.intersecting_pairs == 0 && out.problem.empty();
  if (!out.pairs.empty() && out.problem.empty()) {
    const TrianglePair& p = out.pairs.front();
    out.problem = std::to_string(out.intersecting_pairs) + " pair(s) of non-adjacent triangles meet in R^4, e.g. part " +
                  std::to_string(p.part_a) + " triangle " + std::to_string(p.face_a) + " and part " +
                  std::to_string(p.part_b) + " triangle " + std::to_string(p.face_b) + ".";
  }
  return out;
}

}  // namespace

EmbeddingCheck check_embedded_r4(const Surface& s, const EmbeddingOptions& options) {
  return check_parts({&s}, options);
}

EmbeddingCheck check_embedded_r4(const std::vector<Surface>& parts, const EmbeddingOptions& options) {
  std::vector<const Surface*> ptrs;
  for (const Surface& s : parts) ptrs.push_back(&s);
  return check_parts(ptrs, options);
}

double ShadowCurve::min_depth_gap() const {
  double g = HUGE_VAL;
  for (size_t i = 0; i < near_w.size() && i < far_w.size(); ++i) g = std::min(g, near_w[i] - far_w[i]);
  return g;
}

namespace {

// [SECTION] Shadow curves: events

// An end of an intersection segment: where mesh edge (lo, hi) crosses triangle `face`.
// The next segment along the curve has the same end (the other triangle on that edge
// against the same face), which is how segments chain without comparing positions.
struct EndKey {
  uint32_t lo, hi, face;
  bool operator==(const EndKey& o) const { return lo == o.lo && hi == o.hi && face == o.face; }
};
struct EndKeyHash {
  size_t operator()(const EndKey& k) const {
    uint64_t h = (uint64_t(k.lo) * 0x9E3779B97F4A7C15ull) ^ (uint64_t(k.hi) * 0xC2B2AE3D27D4EB4Full) ^
                 (uint64_t(k.face) * 0x165667B19E3779F9ull);
    return size_t(h ^ (h >> 29));
  }
};

struct EndPoint {
  dvec3 p;
  double w_a, w_b;  // depth of sheet a and sheet b at p
  EndKey key;
};

struct Segment {
  uint32_t face_a, face_b;
  EndPoint end[2];
};

struct Shadow {
  std::vector<dvec3> p;  // the projected vertices
  std::vector<double> w;
  std::vector<dvec3> q;  // the same snapped to the integer grid of the exact predicates
};

// Barycentric interpolation of w over triangle t at a point x on its plane.
double depth_at(const Shadow& sh, const glm::u32vec3& t, const dvec3& x) {
  const dvec3 a = sh.p[t.x], e1 = sh.p[t.y] - a, e2 = sh.p[t.z] - a, r = x - a;
  const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
  const double r1 = glm::dot(r, e1), r2 = glm::dot(r, e2), den = d11 * d22 - d12 * d12;
  if (!(std::abs(den) > 0)) return (sh.w[t.x] + sh.w[t.y] + sh.w[t.z]) / 3;
  const double s = (d22 * r1 - d12 * r2) / den, u = (d11 * r2 - d12 * r1) / den;
  return sh.w[t.x] + s * (sh.w[t.y] - sh.w[t.x]) + u * (sh.w[t.z] - sh.w[t.x]);
}

// [SECTION] Shadow curves: exact predicates
//
// The pair tests decide with exact signs, so a mesh edge crosses a triangle in every pair
// test it takes part in or in none, and segments chain through their shared events alone,
// whatever the view's coincidences (a vertex on a plane, an edge through an edge, two
// coplanar triangles). The shadow's vertices are snapped to an integer grid of 2^30 steps
// across its bounding box (1e-9 of its size), and vertex v is moved by eps r(v) for an
// infinitesimal eps and a fixed pseudo-random integer vector r(v): a symbolic perturbation
// in the manner of Edelsbrunner and Mucke's simulation of simplicity. Every orientation is
// then the exact, nonzero sign of one configuration in general position.

using I3 = std::array<int64_t, 3>;
__extension__ typedef __int128 i128;  // GCC and Clang on 64-bit targets

I3 perturbation(uint32_t v) {
  uint64_t h = (uint64_t(v) + 1) * 0x9E3779B97F4A7C15ull;
  I3 r;
  for (int k = 0; k < 3; ++k) {  // splitmix64 steps: 21 bits each, in [-2^20, 2^20)
    h += 0x9E3779B97F4A7C15ull;
    uint64_t z = h;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    r[k] = int64_t(z >> 43) - (int64_t(1) << 20);
  }
  return r;
}

I3 sub(const I3& a, const I3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
I3 to_int(const dvec3& p) { return {int64_t(p.x), int64_t(p.y), int64_t(p.z)}; }

// det[a; b; c] exactly: entries below 2^31, so every product fits in 2^94.
i128 det3(const I3& a, const I3& b, const I3& c) {
  return i128(a[0]) * (i128(b[1]) * c[2] - i128(b[2]) * c[1]) - i128(a[1]) * (i128(b[0]) * c[2] - i128(b[2]) * c[0]) +
         i128(a[2]) * (i128(b[0]) * c[1] - i128(b[1]) * c[0]);
}

int sign_of(i128 v) { return v > 0 ? 1 : -1; }

// The sign of det[b - a, c - a, d - a] for the perturbed points: the first nonzero
// coefficient of the determinant as a polynomial in eps.
[[gnu::noinline]] int orient_exact(const std::vector<dvec3>& q, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  const I3 qa = to_int(q[a]);
  const I3 B = sub(to_int(q[b]), qa), C = sub(to_int(q[c]), qa), D = sub(to_int(q[d]), qa);
  i128 v = det3(B, C, D);
  if (v != 0) return sign_of(v);
  const I3 ra = perturbation(a);
  const I3 Bp = sub(perturbation(b), ra), Cp = sub(perturbation(c), ra), Dp = sub(perturbation(d), ra);
  v = det3(Bp, C, D) + det3(B, Cp, D) + det3(B, C, Dp);
  if (v != 0) return sign_of(v);
  v = det3(Bp, Cp, D) + det3(Bp, C, Dp) + det3(B, Cp, Dp);
  if (v != 0) return sign_of(v);
  v = det3(Bp, Cp, Dp);
  return v != 0 ? sign_of(v) : 1;  // four perturbations coplanar: odds below 2^-40 a call
}

// orient_exact, decided in doubles where they are certain (the grid's coordinates are
// integers, so the differences are exact and only the products round). *det: the double
// determinant (for the coplanarity test).
int orient(const std::vector<dvec3>& q, uint32_t a, uint32_t b, uint32_t c, uint32_t d, double* det = nullptr) {
  const dvec3 pa = q[a], B = q[b] - pa, C = q[c] - pa, D = q[d] - pa;
  const double m1 = C.y * D.z, m2 = C.z * D.y, m3 = C.x * D.z, m4 = C.z * D.x, m5 = C.x * D.y, m6 = C.y * D.x;
  const double v = B.x * (m1 - m2) - B.y * (m3 - m4) + B.z * (m5 - m6);
  if (det) *det = v;
  const double perm = std::abs(B.x) * (std::abs(m1) + std::abs(m2)) + std::abs(B.y) * (std::abs(m3) + std::abs(m4)) +
                      std::abs(B.z) * (std::abs(m5) + std::abs(m6));
  const double bound = 1e-15 * perm;  // above Shewchuk's orient3d bound, 7.8e-16 perm
  if (v > bound) return 1;
  if (v < -bound) return -1;
  return orient_exact(q, a, b, c, d);
}

// [SECTION] Shadow curves: triangle-triangle segments in 3D

// Where mesh edge (va, vb) crosses the plane of triangle t: computed from the edge in
// canonical order (lower vertex index first) and the original coordinates, so the two
// pair tests sharing the event give bit-identical points.
EndPoint event_point(const Shadow& sh, uint32_t va, uint32_t vb, const glm::u32vec3& t, uint32_t face, bool edge_is_a) {
  if (va > vb) std::swap(va, vb);
  const dvec3 a = sh.p[t.x], n = glm::cross(sh.p[t.y] - a, sh.p[t.z] - a);
  const double da = glm::dot(n, sh.p[va] - a), db = glm::dot(n, sh.p[vb] - a);
  double s = da / (da - db);
  if (!(s >= 0)) s = s < 0 ? 0.0 : 0.5;  // NaN: an edge in the plane (decided by the perturbation)
  if (s > 1) s = 1;
  EndPoint e;
  e.p = sh.p[va] + s * (sh.p[vb] - sh.p[va]);
  const double w_edge = sh.w[va] + s * (sh.w[vb] - sh.w[va]), w_face = depth_at(sh, t, e.p);
  e.w_a = edge_is_a ? w_edge : w_face;
  e.w_b = edge_is_a ? w_face : w_edge;
  e.key = {va, vb, face};
  return e;
}

// Two triangles lie on one plane of the shadow (within tol of it, in grid units) and
// overlap there with positive area (more than tol deep on every separating axis): the
// shadow covers that region twice, which no generic view does.
bool coincident(const Shadow& sh, const glm::u32vec3& ta, const glm::u32vec3& tb, const double (&da)[3],
                const double (&db)[3], double tol) {
  const dvec3 na = glm::cross(sh.q[ta.y] - sh.q[ta.x], sh.q[ta.z] - sh.q[ta.x]);
  const dvec3 nb = glm::cross(sh.q[tb.y] - sh.q[tb.x], sh.q[tb.z] - sh.q[tb.x]);
  const double la = glm::length(na), lb = glm::length(nb);
  if (!(la > 0 && lb > 0)) return false;
  for (int i = 0; i < 3; ++i)
    if (!(std::abs(da[i]) <= tol * lb && std::abs(db[i]) <= tol * la)) return false;
  // Separating axes in the plane: the edge normals of both triangles.
  const dvec3* A[3] = {&sh.q[ta.x], &sh.q[ta.y], &sh.q[ta.z]};
  const dvec3* B[3] = {&sh.q[tb.x], &sh.q[tb.y], &sh.q[tb.z]};
  for (int side = 0; side < 2; ++side)
    for (int i = 0; i < 3; ++i) {
      const dvec3* const* T = side == 0 ? A : B;
      const dvec3 e = *T[(i + 1) % 3] - *T[i];
      dvec3 axis = glm::cross(na, e);
      const double len = glm::length(axis);
      if (!(len > 0)) continue;
      axis /= len;
      double lo_a = HUGE_VAL, hi_a = -HUGE_VAL, lo_b = HUGE_VAL, hi_b = -HUGE_VAL;
      for (int k = 0; k < 3; ++k) {
        const double x = glm::dot(axis, *A[k]), y = glm::dot(axis, *B[k]);
        lo_a = std::min(lo_a, x), hi_a = std::max(hi_a, x), lo_b = std::min(lo_b, y), hi_b = std::max(hi_b, y);
      }
      if (std::min(hi_a, hi_b) - std::max(lo_a, lo_b) <= tol) return false;
    }
  return true;
}

// The intersection segment of two shadow triangles, if any: its two ends are the events
// (an edge of one crossing the other) that the exact signs find, so never 1 or 3.
// *coplanar: set when the pair is coincident() (the segment, if any, is the perturbation's).
bool triangle_segment(const Shadow& sh, const std::vector<glm::u32vec3>& tris, uint32_t fa, uint32_t fb,
                      Segment* seg, double coplanar_tol, bool* coplanar) {
  const glm::u32vec3 &ta = tris[fa], &tb = tris[fb];
  int sa[3], sb[3];
  double da[3], db[3];
  for (int i = 0; i < 3; ++i) sa[i] = orient(sh.q, tb.x, tb.y, tb.z, ta[i], &da[i]);
  for (int i = 0; i < 3; ++i) sb[i] = orient(sh.q, ta.x, ta.y, ta.z, tb[i], &db[i]);
  *coplanar = coincident(sh, ta, tb, da, db, coplanar_tol);
  if ((sa[0] == sa[1] && sa[1] == sa[2]) || (sb[0] == sb[1] && sb[1] == sb[2])) return false;
  EndPoint ends[3];
  int n = 0;
  auto edges_through = [&](const glm::u32vec3& t, const int (&s)[3], const glm::u32vec3& o, uint32_t o_face,
                           bool t_is_a) {
    for (int i = 0; i < 3 && n < 3; ++i) {
      const uint32_t u = t[i], v = t[(i + 1) % 3];
      if (s[i] == s[(i + 1) % 3]) continue;
      const int o0 = orient(sh.q, u, v, o.x, o.y);
      if (orient(sh.q, u, v, o.y, o.z) != o0 || orient(sh.q, u, v, o.z, o.x) != o0) continue;
      ends[n++] = event_point(sh, u, v, o, o_face, t_is_a);
    }
  };
  edges_through(ta, sa, tb, fb, true);
  edges_through(tb, sb, ta, fa, false);
  if (n != 2) return false;  // exact signs give 0 or 2
  seg->face_a = fa;
  seg->face_b = fb;
  seg->end[0] = ends[0];
  seg->end[1] = ends[1];
  return true;
}

// [SECTION] Shadow curves: chaining

void append_point(ShadowCurve& c, const EndPoint& e) {
  c.points.push_back(e.p);
  c.near_w.push_back(std::max(e.w_a, e.w_b));
  c.far_w.push_back(std::min(e.w_a, e.w_b));
  c.point_events.push_back({e.key.lo, e.key.hi, e.key.face});
}

void append_segment_faces(ShadowCurve& c, const Segment& s) {
  // Nearer = larger w (the 4D eye is at +w), judged at the segment's midpoint.
  const double wa = s.end[0].w_a + s.end[1].w_a, wb = s.end[0].w_b + s.end[1].w_b;
  c.near_face.push_back(wa >= wb ? s.face_a : s.face_b);
  c.far_face.push_back(wa >= wb ? s.face_b : s.face_a);
}

std::vector<ShadowCurve> chain(const std::vector<Segment>& segs) {
  // Each end's partner: the other segment end with the same event (the other triangle on
  // that edge against the same face). An end without one is a loose end of the curve: at
  // the surface's boundary, or where the partner pair shares a vertex (a branch point).
  const size_t ne = segs.size() * 2;
  std::vector<int64_t> partner(ne, -1);
  std::unordered_map<EndKey, uint32_t, EndKeyHash> first;
  first.reserve(ne);
  for (uint32_t e = 0; e < ne; ++e) {
    const EndKey& k = segs[e / 2].end[e % 2].key;
    auto [it, fresh] = first.try_emplace(k, e);
    if (!fresh && partner[it->second] < 0) {
      partner[it->second] = e;
      partner[e] = it->second;
    }
  }
  std::vector<char> used(segs.size(), 0);
  std::vector<ShadowCurve> curves;
  // Walks from end `e` of segment e/2 out through its other end, appending as it goes.
  auto walk = [&](ShadowCurve& c, uint32_t start_end) {
    uint32_t e = start_end;
    for (;;) {
      const Segment& s = segs[e / 2];
      used[e / 2] = 1;
      append_segment_faces(c, s);
      const uint32_t out = e ^ 1u;
      const int64_t nxt = partner[out];
      if (nxt < 0) {
        append_point(c, s.end[out % 2]);
        return false;  // open end
      }
      if (used[nxt / 2]) return true;  // back at the start: closed
      append_point(c, s.end[out % 2]);
      e = uint32_t(nxt);
    }
  };
  // Open curves first, from their loose ends, so each is walked whole.
  for (uint32_t e = 0; e < ne; ++e) {
    if (partner[e] >= 0 || used[e / 2]) continue;
    ShadowCurve c;
    append_point(c, segs[e / 2].end[e % 2]);
    walk(c, e);
    curves.push_back(std::move(c));
  }
  for (uint32_t s = 0; s < segs.size(); ++s) {
    if (used[s]) continue;
    ShadowCurve c;
    append_point(c, segs[s].end[0]);
    c.closed = walk(c, 2 * s);
    curves.push_back(std::move(c));
  }
  return curves;
}

}  // namespace

namespace {

// The per-call arrays, kept per calling thread between calls (see GridScratch).
struct ShadowScratch {
  Shadow sh;
  std::vector<std::array<float, 6>> boxes;
  std::vector<std::vector<Segment>> chunk_segs;
};

}  // namespace

ShadowDoubleCurves shadow_double_curves(const Surface& s, const View4& view, const ShadowOptions& options) {
  static thread_local ShadowScratch tls;
  ShadowScratch& sc = tls;  // the workers must see this thread's copy, not their own
  Shadow& sh = sc.sh;
  // Small meshes stay on the calling thread: starting workers costs more than it saves.
  unsigned threads = options.threads > 0 ? options.threads : std::min(8u, std::thread::hardware_concurrency());
  if (s.triangles.size() < 2000 || threads == 0) threads = 1;
  const size_t nv = s.positions.size();
  sh.p.resize(nv);
  sh.w.resize(nv);
  sh.q.resize(nv);
  // Projection, shadow bounds and the triangles' index check, each thread its slice.
  std::vector<std::array<dvec3, 2>> part_bounds(threads, {dvec3(HUGE_VAL), dvec3(-HUGE_VAL)});
  parallel_ranges(nv, threads, [&](size_t b, size_t e, unsigned t) {
    dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (size_t i = b; i < e; ++i) {
      const ShadowPoint sp = project(view, s.positions[i]);
      sh.p[i] = sp.position;
      sh.w[i] = sp.w;
      if (std::isfinite(sp.position.x) && std::isfinite(sp.position.y) && std::isfinite(sp.position.z) &&
          std::isfinite(sp.w))
        lo = glm::min(lo, sp.position), hi = glm::max(hi, sp.position);
    }
    part_bounds[t] = {lo, hi};
  });
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const auto& b : part_bounds) lo = glm::min(lo, b[0]), hi = glm::max(hi, b[1]);
  // The exact predicates' grid: 2^30 steps across the largest extent (integers below 2^29
  // in size, so differences stay below 2^31).
  const dvec3 centre = lo.x <= hi.x ? 0.5 * (lo + hi) : dvec3(0);
  const double extent = lo.x <= hi.x ? std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z}) : 0;
  const double to_grid = extent > 0 ? std::ldexp(1.0, 30) / extent : 0, step = extent > 0 ? 1 / to_grid : 0;
  std::vector<char> finite(nv);
  parallel_ranges(nv, threads, [&](size_t b, size_t e, unsigned) {
    for (size_t i = b; i < e; ++i) {
      const dvec3 p = sh.p[i];
      finite[i] = std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) && std::isfinite(sh.w[i]);
      const dvec3 g = finite[i] ? glm::round((p - centre) * to_grid) : dvec3(0);
      sh.q[i] = glm::clamp(g, dvec3(-std::ldexp(1.0, 29)), dvec3(std::ldexp(1.0, 29)));
    }
  });
  // A triangle naming a missing or non-finite vertex (a broken file) gets an empty box:
  // it meets nothing, is never read, and the others keep their face numbers. A box holds
  // the triangle's original and snapped corners (two grid steps of margin).
  const std::vector<glm::u32vec3>& tris = s.triangles;
  sc.boxes.resize(tris.size());
  parallel_ranges(tris.size(), threads, [&](size_t b, size_t e, unsigned) {
    for (size_t i = b; i < e; ++i) {
      const glm::u32vec3& t = tris[i];
      if (!(t.x < nv && t.y < nv && t.z < nv) || !(finite[t.x] && finite[t.y] && finite[t.z])) {
        sc.boxes[i] = float_box<3>({1, 1, 1}, {0, 0, 0});
        continue;
      }
      const dvec3 &p0 = sh.p[t.x], &p1 = sh.p[t.y], &p2 = sh.p[t.z];
      const dvec3 mn = glm::min(p0, glm::min(p1, p2)) - 2 * step, mx = glm::max(p0, glm::max(p1, p2)) + 2 * step;
      sc.boxes[i] = float_box<3>({mn.x, mn.y, mn.z}, {mx.x, mx.y, mx.z});
    }
  });
  const size_t nchunks = threads == 1 ? 1 : threads * CHUNKS_PER_THREAD;
  sc.chunk_segs.resize(std::max<size_t>(sc.chunk_segs.size(), nchunks));
  for (auto& c : sc.chunk_segs) c.clear();
  std::vector<size_t> chunk_coplanar(sc.chunk_segs.size(), 0), chunk_pairs(sc.chunk_segs.size(), 0);
  const double coplanar_tol = 1e-8 * std::ldexp(1.0, 30);  // 1e-8 of the extent, in grid steps
  const std::atomic<bool>* cancel = options.cancel;
  auto pair_test = [&](size_t chunk, uint32_t i, uint32_t j) {
    if (cancel && cancel->load(std::memory_order_relaxed)) return;
    Segment seg;
    bool coplanar = false;
    ++chunk_pairs[chunk];
    if (triangle_segment(sh, tris, i, j, &seg, coplanar_tol, &coplanar)) sc.chunk_segs[chunk].push_back(seg);
    chunk_coplanar[chunk] += coplanar;
  };
  const size_t chunks = overlapping_boxes<3>(sc.boxes, tris, threads, options.wide_lanes, pair_test, cancel);
  if (cancel && cancel->load(std::memory_order_relaxed)) return {};
  ShadowDoubleCurves out;
  std::vector<Segment> segs;
  for (size_t c = 0; c < chunks; ++c) {
    segs.insert(segs.end(), sc.chunk_segs[c].begin(), sc.chunk_segs[c].end());
    out.coincident_pairs += chunk_coplanar[c];
    out.candidate_pairs += chunk_pairs[c];
  }
  // A canonical order (a pair of faces gives at most one segment), so the curves, their
  // order and their starting points depend neither on the grid nor on the threads.
  std::sort(segs.begin(), segs.end(), [](const Segment& a, const Segment& b) {
    return a.face_a < b.face_a || (a.face_a == b.face_a && a.face_b < b.face_b);
  });
  out.curves = chain(segs);
  return out;
}

std::vector<ShadowCurve> shadow_self_intersections(const Surface& s, const View4& view, const ShadowOptions& options) {
  return shadow_double_curves(s, view, options).curves;
}

}  // namespace sb::core
