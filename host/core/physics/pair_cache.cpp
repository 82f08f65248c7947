// Candidate pairs kept between steps, with certified distance budgets (see pair_cache.h).
#include "core/physics/pair_cache.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/proximity.h"

namespace sb::core::physics {

namespace {

using glm::dvec4;
constexpr uint64_t NEVER = UINT64_MAX;

double box_gap(const dvec4& alo, const dvec4& ahi, const dvec4& blo, const dvec4& bhi) {
  return glm::length(glm::max(glm::max(alo - bhi, blo - ahi), dvec4(0)));
}
bool shares(const PairCache::Elem& e, uint32_t q) {
  for (uint8_t k = 0; k < e.n; ++k)
    if (e.v[k] == q) return true;
  return false;
}
bool adjacent(const PairCache::Elem& a, const PairCache::Elem& b) {
  for (uint8_t k = 0; k < a.n; ++k)
    if (shares(b, a.v[k])) return true;
  return false;
}
// Rounding allowance of a budget comparison (path lengths only grow: relative to K).
double tol(double K) { return 1e-12 * (std::fabs(K) + 1.0); }

// Exact 4D distance of two elements when it is below cap (two triangles: else a lower
// bound of at least cap).
double elem_distance(const PairCache::Positions& p, const PairCache::Elem& A, const PairCache::Elem& B, double cap) {
  const double *a0 = &p[A.v[0]].x, *a1 = &p[A.v[1]].x, *b0 = &p[B.v[0]].x, *b1 = &p[B.v[1]].x;
  if (A.n == 3 && B.n == 3) return triangle_triangle_distance_below(a0, a1, &p[A.v[2]].x, b0, b1, &p[B.v[2]].x, cap, 4);
  if (A.n == 2 && B.n == 3) return segment_triangle_distance(a0, a1, b0, b1, &p[B.v[2]].x, 4);
  if (A.n == 3 && B.n == 2) return segment_triangle_distance(b0, b1, a0, a1, &p[A.v[2]].x, 4);
  return closest_points_segment_segment(a0, a1, b0, b1, 4).distance;
}
double vertex_elem(const PairCache::Positions& p, uint32_t q, const PairCache::Elem& E) {
  if (E.n == 3) return closest_point_triangle(&p[q].x, &p[E.v[0]].x, &p[E.v[1]].x, &p[E.v[2]].x, 4).distance;
  return closest_point_segment(&p[q].x, &p[E.v[0]].x, &p[E.v[1]].x, 4).distance;
}
// Elements sharing exactly one vertex s: Ao and Bo, the faces of A and B opposite s (their
// other vertices, a point or a segment). Every feature the contact sweep tests for the pair
// (a vertex of one not in the other against the other, two edges with no common end) lies
// in Ao x B or A x Bo: a vertex or an edge without s lies in Ao (Bo), and an edge through s
// meets only edges without s. So the lesser of those two distances, each between convex
// sets (and any lower bound of them), bounds the features' from below (equal for elements
// lying in a common 3-space that do not cross). False when they share more than one vertex.
bool opposite_faces(const PairCache::Elem& A, const PairCache::Elem& B, PairCache::Elem& Ao, PairCache::Elem& Bo) {
  uint8_t shared = 0;
  Ao = {{0, 0, 0}, 0, A.body};
  Bo = {{0, 0, 0}, 0, B.body};
  for (uint8_t k = 0; k < A.n; ++k) {
    if (shares(B, A.v[k]))
      ++shared;
    else
      Ao.v[Ao.n++] = A.v[k];
  }
  for (uint8_t k = 0; k < B.n; ++k)
    if (!shares(A, B.v[k])) Bo.v[Bo.n++] = B.v[k];
  return shared == 1;
}
// Elements sharing a vertex: the least distance among the features the contact sweep
// tests for them (a vertex of one not in the other against the other, edges with no
// common end). +infinity when there are none (two triangles sharing an edge and all).
double feature_distance(const PairCache::Positions& p, const PairCache::Elem& A, const PairCache::Elem& B) {
  double d = std::numeric_limits<double>::infinity();
  for (uint8_t k = 0; k < A.n; ++k)
    if (!shares(B, A.v[k])) d = std::min(d, vertex_elem(p, A.v[k], B));
  for (uint8_t k = 0; k < B.n; ++k)
    if (!shares(A, B.v[k])) d = std::min(d, vertex_elem(p, B.v[k], A));
  const uint8_t na = A.n == 3 ? 3 : 1, nb = B.n == 3 ? 3 : 1;
  for (uint8_t i = 0; i < na; ++i) {
    const uint32_t ea = A.v[i], eb = A.v[(i + 1) % A.n];
    for (uint8_t j = 0; j < nb; ++j) {
      const uint32_t fa = B.v[j], fb = B.v[(j + 1) % B.n];
      if (ea == fa || ea == fb || eb == fa || eb == fb) continue;
      d = std::min(d, closest_points_segment_segment(&p[ea].x, &p[eb].x, &p[fa].x, &p[fb].x, 4).distance);
    }
  }
  return d;
}
// A cheap lower bound of two elements' distance: boxes' gap or centroid balls' gap.
double cheap_bound(const PairCache::Positions& p, const PairCache::Elem& A, const PairCache::Elem& B) {
  dvec4 ca(0), cb(0), alo(p[A.v[0]]), ahi(alo), blo(p[B.v[0]]), bhi(blo);
  for (uint8_t k = 0; k < A.n; ++k) {
    ca += p[A.v[k]];
    alo = glm::min(alo, p[A.v[k]]);
    ahi = glm::max(ahi, p[A.v[k]]);
  }
  for (uint8_t k = 0; k < B.n; ++k) {
    cb += p[B.v[k]];
    blo = glm::min(blo, p[B.v[k]]);
    bhi = glm::max(bhi, p[B.v[k]]);
  }
  ca /= double(A.n);
  cb /= double(B.n);
  double ra = 0, rb = 0;
  for (uint8_t k = 0; k < A.n; ++k) ra = std::max(ra, glm::length(p[A.v[k]] - ca));
  for (uint8_t k = 0; k < B.n; ++k) rb = std::max(rb, glm::length(p[B.v[k]] - cb));
  return std::max(box_gap(alo, ahi, blo, bhi), glm::length(ca - cb) - ra - rb);
}

// The point of segment [a, b] or triangle (a, b, c) closest to p (Voronoi regions of the
// features, dot products only: any dimension).
dvec4 closest_on(const dvec4& p, const dvec4* v, uint8_t n) {
  if (n == 1) return v[0];
  const dvec4 &a = v[0], &b = v[1];
  const dvec4 ab = b - a, ap = p - a;
  if (n == 2) {
    const double l = glm::dot(ab, ab);
    return l > 0 ? a + std::clamp(glm::dot(ap, ab) / l, 0.0, 1.0) * ab : a;
  }
  const dvec4& c = v[2];
  const dvec4 ac = c - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const dvec4 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
  const dvec4 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double den = va + vb + vc;
  if (!(std::fabs(den) > 0)) return a;
  return a + (vb / den) * ab + (vc / den) * ac;
}
// The gap of the elements' projections on direction n: a lower bound of their distance
// whatever n is (projecting is 1-Lipschitz).
double gap_along(const dvec4& n, const dvec4* a, uint8_t na, const dvec4* b, uint8_t nb) {
  const double l = glm::length(n);
  if (!(l > 0)) return 0;
  double hi = -std::numeric_limits<double>::infinity(), lo = std::numeric_limits<double>::infinity();
  for (uint8_t k = 0; k < na; ++k) hi = std::max(hi, glm::dot(n, a[k]));
  for (uint8_t k = 0; k < nb; ++k) lo = std::min(lo, glm::dot(n, b[k]));
  return (lo - hi) / l;
}
// A lower bound of two elements' distance, tighter than cheap_bound for neighbours of a
// bent cloth: the projection gap along the line between the points a few alternating
// closest-point steps reach (they tend to the closest pair; any direction is sound).
double separation_bound(const PairCache::Positions& p, const PairCache::Elem& A, const PairCache::Elem& B, double want) {
  dvec4 a[3], b[3], pa(0), pb(0);
  for (uint8_t k = 0; k < A.n; ++k) pa += (a[k] = p[A.v[k]]);
  for (uint8_t k = 0; k < B.n; ++k) pb += (b[k] = p[B.v[k]]);
  pa /= double(A.n);
  pb /= double(B.n);
  double lb = gap_along(pb - pa, a, A.n, b, B.n);
  for (int it = 0; it < 3 && lb < want; ++it) {
    pb = closest_on(pa, b, B.n);
    pa = closest_on(pb, a, A.n);
    lb = std::max(lb, gap_along(pb - pa, a, A.n, b, B.n));
  }
  return lb;
}

// A lower bound of feature_distance by the same projections, when it is at least want (it
// stops at the first part below want): for elements sharing one vertex, each face opposite
// it against the other element; else each vertex against the other element along the line
// to its closest point there, edges as segment pairs.
double feature_bound(const PairCache::Positions& p, const PairCache::Elem& A, const PairCache::Elem& B, double want) {
  PairCache::Elem Ao, Bo;
  if (opposite_faces(A, B, Ao, Bo)) {
    const double d = separation_bound(p, Ao, B, want);
    return d < want ? d : std::min(d, separation_bound(p, A, Bo, want));
  }
  double d = std::numeric_limits<double>::infinity();
  dvec4 a[3], b[3];
  for (uint8_t k = 0; k < A.n; ++k) a[k] = p[A.v[k]];
  for (uint8_t k = 0; k < B.n; ++k) b[k] = p[B.v[k]];
  for (int side = 0; side < 2; ++side) {
    const PairCache::Elem &E = side ? B : A, &F = side ? A : B;
    const dvec4 *e = side ? b : a, *f = side ? a : b;
    for (uint8_t k = 0; k < E.n; ++k)
      if (!shares(F, E.v[k])) {
        d = std::min(d, gap_along(closest_on(e[k], f, F.n) - e[k], &e[k], 1, f, F.n));
        if (d < want) return d;
      }
  }
  const uint8_t na = A.n == 3 ? 3 : 1, nb = B.n == 3 ? 3 : 1;
  for (uint8_t i = 0; i < na; ++i) {
    const uint32_t ea = A.v[i], eb = A.v[(i + 1) % A.n];
    for (uint8_t j = 0; j < nb; ++j) {
      const uint32_t fa = B.v[j], fb = B.v[(j + 1) % B.n];
      if (ea == fa || ea == fb || eb == fa || eb == fb) continue;
      const PairCache::Elem E{{ea, eb, 0}, 2, 0}, F{{fa, fb, 0}, 2, 0};
      d = std::min(d, separation_bound(p, E, F, want));
      if (d < want) return d;
    }
  }
  return d;
}

}  // namespace

double PairCache::adjacent_feature_bound(const Positions& x, const Elem& a, const Elem& b, double want) {
  return feature_bound(x, a, b, want);
}

void PairCache::add_body(bool movable, bool self_colliding, double self_delta, uint32_t v0, uint32_t vn,
                         const std::vector<Elem>& elems, const Positions& x) {
  const uint32_t id = uint32_t(bodies_.size());
  const size_t nf_old = frames_.size();
  Body b;
  b.movable = movable;
  b.self = self_colliding;
  b.self_delta = self_delta;
  b.v0 = v0;
  b.vn = vn;
  b.f0 = uint32_t(nf_old);
  bodies_.push_back(b);
  // A self-colliding body's patches (about kPatchVertices vertices each) while the frames
  // stay within half the matrix; every other body is one frame.
  uint32_t want = 1;
  if (movable && self_colliding) {
    want = std::max<uint32_t>(1, std::min<uint32_t>(64, vn / kPatchVertices));
    const size_t room = kMatrixFrames / 2 > nf_old ? kMatrixFrames / 2 - nf_old : 1;
    want = uint32_t(std::max<size_t>(1, std::min<size_t>(want, room)));
  }
  vframe_.resize(v0 + vn, b.f0);
  bodies_.back().fn = patch(v0, vn, x, want);
  for (uint32_t f = b.f0; f < frames_.size(); ++f) frames_[f].body = id;
  S0_.resize(elems_.size() + elems.size(), 0.0);
  S1_.resize(elems_.size() + elems.size(), 0.0);
  xref_.resize(v0 + vn);
  xref_self_.resize(v0 + vn);
  const uint32_t e0 = uint32_t(elems_.size());
  bodies_.back().e0 = e0;
  bodies_.back().en = uint32_t(elems.size());
  elems_.insert(elems_.end(), elems.begin(), elems.end());
  for (const Elem& e : elems) {
    edelta_.push_back(self_delta);
    eframe_.push_back(vframe_[e.v[0]]);
    for (uint8_t k = 1; k < e.n; ++k)
      if (vframe_[e.v[k]] != eframe_.back()) border_.push_back({e.v[k], eframe_.back()});
  }
  std::sort(border_.begin(), border_.end());
  border_.erase(std::unique(border_.begin(), border_.end()), border_.end());
  // Each element corner's reference point: its vertex's own, or the border_ entry of the
  // vertex in the element's frame.
  xref_border_.resize(border_.size());
  xfull_.resize(v0 + vn);
  ecref_.resize(elems_.size());
  for (size_t e = 0; e < elems_.size(); ++e)
    for (uint8_t k = 0; k < elems_[e].n; ++k) {
      const uint32_t v = elems_[e].v[k];
      if (vframe_[v] == eframe_[e]) {
        ecref_[e][k] = v;
      } else {
        const auto it = std::lower_bound(border_.begin(), border_.end(), std::pair<uint32_t, uint32_t>{v, eframe_[e]});
        ecref_[e][k] = kBorder | uint32_t(it - border_.begin());
      }
    }
  // Each vertex's elements (a re-reference finds the elements of a point it takes afresh).
  velem_start_.assign(v0 + vn + 1, 0);
  for (const Elem& el : elems_)
    for (uint8_t k = 0; k < el.n; ++k) ++velem_start_[el.v[k] + 1];
  for (size_t v = 0; v < v0 + vn; ++v) velem_start_[v + 1] += velem_start_[v];
  velem_.resize(velem_start_.back());
  {
    std::vector<uint32_t> fill(velem_start_.begin(), velem_start_.end() - 1);
    for (uint32_t e = 0; e < elems_.size(); ++e)
      for (uint8_t k = 0; k < elems_[e].n; ++k) velem_[fill[elems_[e].v[k]]++] = e;
  }
  emark_.assign(elems_.size(), 0);
  emoved_.assign(elems_.size(), 0);
  grids_.assign(bodies_.size(), SelfGrid{});
  // The per-frame-pair accumulators grow with the frame count (kept while it is small).
  const size_t nf = frames_.size();
  off_.resize(v0 + vn, 0.0);
  active_.assign(nf <= kMatrixFrames ? nf * nf : 0, 0);
  gfull_.assign(nf <= kMatrixFrames ? nf * nf : 0, 0);
  sides_.assign(nf <= kMatrixFrames ? nf * nf : 0, 3);
  sides1_ = sides_;
  if (nf <= kMatrixFrames) {
    std::vector<double> D(nf * nf, 0.0), A(nf * nf, std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < nf_old; ++i)
      for (size_t j = 0; j < nf_old; ++j) D[i * nf + j] = D0_[i * nf_old + j];
    D0_ = D;
    D1_ = D;
    allow_ = A;  // rebuilt before use (built_ is cleared below)
  } else if (nf_old <= kMatrixFrames) {
    // From now on D is bounded by the frames' own accumulated translations: a larger
    // bound, so every budget computed with the matrix stays a valid lower bound.
    for (Pair& p : pairs_) p.K = -std::numeric_limits<double>::infinity();
    for (Pair& p : adjacent_) p.K = -std::numeric_limits<double>::infinity();
  }
  // Elements of a self-colliding body that share a vertex: the contact sweep's adjacent
  // pairs, fixed by topology, listed once.
  if (self_colliding) {
    std::vector<std::vector<uint32_t>> around(vn);
    for (uint32_t e = e0; e < elems_.size(); ++e)
      for (uint8_t k = 0; k < elems_[e].n; ++k) around[elems_[e].v[k] - v0].push_back(e);
    std::vector<Pair> adj;
    for (const auto& list : around)
      for (size_t i = 0; i < list.size(); ++i)
        for (size_t j = i + 1; j < list.size(); ++j) adj.push_back({std::min(list[i], list[j]), std::max(list[i], list[j]), 0, NEVER, false, true});
    std::sort(adj.begin(), adj.end(), [](const Pair& p, const Pair& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    adj.erase(std::unique(adj.begin(), adj.end(), [](const Pair& p, const Pair& q) { return p.a == q.a && p.b == q.b; }),
              adj.end());
    for (Pair& p : adj) {
      p.K = feature_distance(x, elems_[p.a], elems_[p.b]);  // S0 = 0 for a new body's elements
      if (!std::isfinite(p.K)) continue;
      adjacent_.push_back(p);
    }
  }
  // Each frame's elements and the vertices they have (the region its pose carries).
  const size_t nfr = frames_.size();
  felem_start_.assign(nfr + 1, 0);
  for (uint32_t f : eframe_) ++felem_start_[f + 1];
  for (size_t f = 0; f < nfr; ++f) felem_start_[f + 1] += felem_start_[f];
  felem_.resize(elems_.size());
  fill_.assign(felem_start_.begin(), felem_start_.end() - 1);
  for (uint32_t e = 0; e < elems_.size(); ++e) felem_[fill_[eframe_[e]]++] = e;
  fvert_start_.assign(nfr + 1, 0);
  for (const Body& bd : bodies_)
    for (uint32_t i = bd.v0; i < bd.v0 + bd.vn; ++i) ++fvert_start_[vframe_[i] + 1];
  for (const auto& bv : border_) ++fvert_start_[bv.second + 1];
  for (size_t f = 0; f < nfr; ++f) fvert_start_[f + 1] += fvert_start_[f];
  fvert_.resize(fvert_start_[nfr]);
  fvert_ref_.resize(fvert_start_[nfr]);
  fill_.assign(fvert_start_.begin(), fvert_start_.end() - 1);
  for (const Body& bd : bodies_)
    for (uint32_t i = bd.v0; i < bd.v0 + bd.vn; ++i) {
      fvert_ref_[fill_[vframe_[i]]] = i;
      fvert_[fill_[vframe_[i]]++] = i;
    }
  for (size_t k = 0; k < border_.size(); ++k) {
    fvert_ref_[fill_[border_[k].second]] = kBorder | uint32_t(k);
    fvert_[fill_[border_[k].second]++] = border_[k].first;
  }
  vdrift_.resize(v0 + vn);
  vproj_.resize(v0 + vn);
  built_ = valid_ = budgets_ = false;
  seen_step_ = UINT64_MAX;
}

// Cuts vertices [v0, v0 + vn) into `want` frames of nearly equal size by recursive median
// splits along the longest axis of their box (ties by index: deterministic); returns how many.
uint32_t PairCache::patch(uint32_t v0, uint32_t vn, const Positions& x, uint32_t want) {
  order_.resize(vn);
  for (uint32_t i = 0; i < vn; ++i) order_[i] = v0 + i;
  uint32_t made = 0;
  auto split = [&](auto& self, uint32_t lo, uint32_t hi, uint32_t k) -> void {
    if (k <= 1 || hi - lo < 2) {
      Frame f;
      f.count = hi - lo;
      for (uint32_t i = lo; i < hi; ++i) vframe_[order_[i]] = uint32_t(frames_.size());
      frames_.push_back(f);
      ++made;
      return;
    }
    dvec4 blo(std::numeric_limits<double>::infinity()), bhi(-std::numeric_limits<double>::infinity());
    for (uint32_t i = lo; i < hi; ++i) {
      blo = glm::min(blo, x[order_[i]]);
      bhi = glm::max(bhi, x[order_[i]]);
    }
    int axis = 0;
    for (int c = 1; c < 4; ++c)
      if (bhi[c] - blo[c] > bhi[axis] - blo[axis]) axis = c;
    const uint32_t mid = lo + uint32_t(uint64_t(hi - lo) * (k / 2) / k);
    std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi, [&](uint32_t p, uint32_t q) {
      return x[p][axis] != x[q][axis] ? x[p][axis] < x[q][axis] : p < q;
    });
    self(self, lo, mid, k / 2);
    self(self, mid, hi, k - k / 2);
  };
  split(split, 0, vn, std::max<uint32_t>(want, 1));
  return made;
}

double PairCache::d_of_many(uint32_t F, uint32_t G, bool committed) const {
  const Frame &a = frames_[F], &b = frames_[G];
  double d = a.P0 + b.P0;
  if (!committed) d += glm::length(a.T) + glm::length(b.T);
  return d;
}

double PairCache::bound(const Pair& p) const {
  return p.K - S1_[p.a] - S1_[p.b] - d_of(eframe_[p.a], eframe_[p.b], false);
}

double PairCache::tighten(Pair& p, const Positions& x0, bool adj) {
  const Elem &A = elems_[p.a], &B = elems_[p.b];
  const double base = S0_[p.a] + S0_[p.b] + d_of(eframe_[p.a], eframe_[p.b], true);
  // The cheap bounds first (boxes, centroid balls, then projection gaps along directions
  // toward the closest points, at x0): when they leave the pair a quarter of its threshold
  // to spare, its exact distance can wait.
  {
    const double now = S1_[p.a] + S1_[p.b] + d_of(eframe_[p.a], eframe_[p.b], false);
    const double want = 1.25 * contact_threshold(p);
    double K = adj ? -std::numeric_limits<double>::infinity() : cheap_bound(x0, A, B) + base;
    if (!(K - now - tol(K) > want)) {
      const double need = want + now - base + 2 * tol(std::fabs(want + now) + 1.0);
      K = std::max(K, (adj ? feature_bound(x0, A, B, need) : separation_bound(x0, A, B, need)) + base);
    }
    if (K > p.K && K - now - tol(K) > want) {
      p.K = K;
      return bound(p);
    }
  }
  // Exact below twice the threshold (the budgets need no more: a pair beyond it keeps a
  // threshold of slack), a lower bound of at least that above.
  const double d = adj ? feature_distance(x0, A, B) : elem_distance(x0, A, B, 2 * contact_threshold(p));
  ++counters_.tightened;
  p.K = std::max(p.K, d + base);
  p.tight = step_;
  p.near = d < contact_threshold(p);
  return bound(p);
}

namespace {

// Frobenius norm (bounds the spectral norm).
double frob(const glm::dmat4& A) {
  double s = 0;
  for (int c = 0; c < 4; ++c) s += glm::dot(A[c], A[c]);
  return std::sqrt(s);
}
// ||A^T A - I||_F: how far A is from orthogonal.
double skew_of_orth(const glm::dmat4& A) { return frob(glm::transpose(A) * A - glm::dmat4(1.0)); }
// An upper bound of 1 - the least singular value of (1 - t) A0 + t A1 over t in [0, 1]:
// with E_k = A_k^T A_k - I and N = (A1 - A0)^T (A1 - A0), the Gram matrix of the blend is
// I + (1 - t) E0 + t E1 - t (1 - t) N, so its least eigenvalue is at least
// 1 - max |E_k| - |N| / 4 =: 1 - v (|N| <= |N^2|_F^(1/2), N symmetric), and the singular
// value at least sqrt(1 - v). (For a rotation by angles up to theta, about theta^2 / 8.)
double blend_loss(double e0, double e1, const glm::dmat4& dA) {
  const glm::dmat4 N = glm::transpose(dA) * dA;
  const double v = std::max(e0, e1) + 0.25 * std::sqrt(frob(N * N));
  if (!(v < 1)) return 1;
  return v / (1 + std::sqrt(1 - v)) * (1 + 1e-9) + 1e-15;
}

}  // namespace

// Each frame's best-fit rotation this step: the skew W minimising
// sum |(x - c1) - (x0 - c0) - W (x0 - c0)|^2 over its vertices (lightly regularised, so the
// turns a flat patch does not show stay 0), made a rotation by the Cayley transform. Any
// R is sound (the residuals off it are what S counts); a good one makes them small.
void PairCache::fit_rotations(const Positions& x0, const Positions& x) {
  const size_t nf = frames_.size();
  mom_.assign(nf, {});
  for (const Body& b : bodies_)
    if (b.movable)
      for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
        const uint32_t f = vframe_[i];
        const dvec4 y = x0[i] - frames_[f].c0, d = x[i] - frames_[f].c1 - y;
        double* m = mom_[f].data();
        m[0] += y.x * y.x, m[1] += y.x * y.y, m[2] += y.x * y.z, m[3] += y.x * y.w, m[4] += y.y * y.y;
        m[5] += y.y * y.z, m[6] += y.y * y.w, m[7] += y.z * y.z, m[8] += y.z * y.w, m[9] += y.w * y.w;
        for (int j = 0; j < 4; ++j)
          for (int k = 0; k < 4; ++k) m[10 + 4 * j + k] += d[j] * y[k];  // C_jk = sum d_j y_k
      }
  static constexpr int J[6] = {0, 0, 0, 1, 1, 2}, K[6] = {1, 2, 3, 2, 3, 3};
  for (size_t f = 0; f < nf; ++f) {
    Frame& F = frames_[f];
    F.R = glm::dmat4(1.0);
    F.u = 0;
    if (!bodies_[F.body].movable || F.count < 3) continue;
    const double* mm = mom_[f].data();
    const double M[4][4] = {{mm[0], mm[1], mm[2], mm[3]}, {mm[1], mm[4], mm[5], mm[6]}, {mm[2], mm[5], mm[7], mm[8]},
                            {mm[3], mm[6], mm[8], mm[9]}};
    auto C = [&](int j, int k) { return mm[10 + 4 * j + k]; };
    // Normal equations in w_jk (j < k), W = sum w_jk (e_j e_k^T - e_k e_j^T):
    // N_(jk)(lm) = d_jl M_km - d_jm M_kl - d_kl M_jm + d_km M_jl, r_jk = C_jk - C_kj.
    double A[6][7];
    const double lam = 1e-4 * (M[0][0] + M[1][1] + M[2][2] + M[3][3]) + 1e-300;
    for (int p = 0; p < 6; ++p) {
      const int j = J[p], k = K[p];
      for (int q = 0; q < 6; ++q) {
        const int l = J[q], m = K[q];
        A[p][q] = (j == l ? M[k][m] : 0) - (j == m ? M[k][l] : 0) - (k == l ? M[j][m] : 0) + (k == m ? M[j][l] : 0);
      }
      A[p][p] += lam;
      A[p][6] = C(j, k) - C(k, j);
    }
    bool ok = true;
    for (int c = 0; c < 6 && ok; ++c) {  // Gaussian elimination, partial pivoting
      int piv = c;
      for (int r = c + 1; r < 6; ++r)
        if (std::fabs(A[r][c]) > std::fabs(A[piv][c])) piv = r;
      if (!(std::fabs(A[piv][c]) > 0)) {
        ok = false;
        break;
      }
      if (piv != c)
        for (int q = 0; q < 7; ++q) std::swap(A[c][q], A[piv][q]);
      for (int r = c + 1; r < 6; ++r) {
        const double t = A[r][c] / A[c][c];
        for (int q = c; q < 7; ++q) A[r][q] -= t * A[c][q];
      }
    }
    if (!ok) continue;
    double w[6];
    for (int r = 5; r >= 0; --r) {
      double t = A[r][6];
      for (int q = r + 1; q < 6; ++q) t -= A[r][q] * w[q];
      w[r] = t / A[r][r];
    }
    glm::dmat4 W(0.0);
    for (int p = 0; p < 6; ++p) {
      W[K[p]][J[p]] = w[p];  // row j, column k
      W[J[p]][K[p]] = -w[p];
    }
    const glm::dmat4 R = glm::inverse(glm::dmat4(1.0) - 0.5 * W) * (glm::dmat4(1.0) + 0.5 * W);
    const double u = blend_loss(0.0, skew_of_orth(R), R - glm::dmat4(1.0));
    if (!std::isfinite(u) || u > 0.5 * kUMax) continue;  // a turn too fast for the lists: translation only
    F.R = R;
    F.u = u;
  }
}

// D's growth this step for frames f, g: for points p of an element of f and q of one of g,
// p1 - q1 = R_f (p0 - q0) + (phi_f(q0) - phi_g(q0)) + residuals, phi the frames' rigid
// motions; |phi_f(q0) - phi_g(q0)| <= |phi_f(c0_g) - c1_g| + |R_f - R_g| r0_g, and the blend's
// shrinking at an instant inside the step costs u_f |p0 - q0| <= u_f (rho_a + |c0_f - c0_g| +
// rho_b) (rho <= r0 of the element's frame: eps r0 goes to the elements' S). Either frame
// may play f: the smaller.
double PairCache::step_drift(const Frame& f, const Frame& g) const {
  const double dR = frob(f.R - g.R), dc = glm::length(f.c0 - g.c0);
  const double a = glm::length(f.c1 + f.R * (g.c0 - f.c0) - g.c1) + dR * g.r0 + f.u * dc;
  const double b = glm::length(g.c1 + g.R * (f.c0 - g.c0) - f.c1) + dR * f.r0 + g.u * dc;
  return std::min(a, b);
}

// D's growth this step for the listed pairs of frames f < g only (group g of the budgets):
// the derivation of step_drift holds with any centre z and radius rho that hold the points
// q0 it ranges over, and those are points of the listed pairs' elements of g's side (or of
// f's, the frames exchanged), so the ball at x0 of those elements' vertices serves: a bent
// cloth's neighbouring patches disagree most far from their shared border, where their
// listed pairs are not. +infinity when the groups are not those of the present frames.
double PairCache::group_drift(uint32_t a, uint32_t c, size_t g, const Positions& x0) const {
  const size_t ng = frames_.size() * frames_.size();
  if (gvert_start_.size() != 2 * ng + 1 || g >= ng) return std::numeric_limits<double>::infinity();
  const Frame &f = frames_[a], &h = frames_[c];
  const double dR = frob(f.R - h.R), dc = glm::length(f.c0 - h.c0);
  double d = std::numeric_limits<double>::infinity();
  for (size_t side = 0; side < 2; ++side) {
    const uint32_t k0 = gvert_start_[2 * g + side], k1 = gvert_start_[2 * g + side + 1];
    if (k0 == k1) continue;
    // The ball about the vertices' box: its centre, half its diagonal (one pass).
    dvec4 lo = x0[gvert_[k0]], hi = lo;
    for (uint32_t q = k0 + 1; q < k1; ++q) {
      lo = glm::min(lo, x0[gvert_[q]]);
      hi = glm::max(hi, x0[gvert_[q]]);
    }
    const dvec4 z = 0.5 * (lo + hi);
    const double rho = 0.5 * glm::length(hi - lo) * (1 + 1e-12) + 1e-300;
    // Side 1 (the higher frame h's points): f's map against h's; side 0: h's against f's.
    const Frame &p = side ? f : h, &o = side ? h : f;
    d = std::min(d, glm::length(p.c1 + p.R * (z - p.c0) - (o.c1 + o.R * (z - o.c0))) + dR * rho + p.u * dc);
  }
  return d;
}

// How far two frames' poses disagree on the region of either (radius ra about a.c, rb
// about b.c): the smaller of the two bounds, as in step_drift.
double PairCache::pose_drift(const Pose& a, const Pose& b, double ra, double rb) {
  const double dQ = frob(a.Q - b.Q);
  return std::min(glm::length(a(b.c) - b(b.c)) + dQ * rb, glm::length(b(a.c) - a(a.c)) + dQ * ra);
}

// The largest distance of a vertex at x from where its frame's pose at x (self1 or inter1)
// puts its reference, and of an element's vertex from where the element's frame puts it
// (border_); over body b_only's vertices, or every body's when b_only is UINT32_MAX.
double PairCache::skin(const Positions& x, const Positions& ref, bool self, uint32_t b_only) const {
  double m = 0;
  for (uint32_t bi = 0; bi < bodies_.size(); ++bi) {
    if (b_only != UINT32_MAX && bi != b_only) continue;
    const Body& b = bodies_[bi];
    for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
      const Frame& f = frames_[vframe_[i]];
      const dvec4 e = x[i] - (self ? f.self1 : f.inter1)(ref[i]);
      m = std::max(m, glm::dot(e, e));
    }
  }
  for (size_t k = 0; k < border_.size(); ++k) {
    const auto [i, g] = border_[k];
    if (b_only != UINT32_MAX && frames_[g].body != b_only) continue;
    const dvec4 e = x[i] - (self ? frames_[g].self1(xref_border_[k]) : frames_[g].inter1(ref[i]));
    m = std::max(m, glm::dot(e, e));
  }
  return std::sqrt(m);
}

// The finer test of two frames' drift in one body's own list, when the cheap one fails: an unlisted pair of elements a (frame f) and b (frame g) lay at least
// L >= G apart at the reference, and now (at any instant of the step) lies at least
// (1 - kUMax) L - |delta(p)| - 2h apart, delta = Phi_f - Phi_g (affine) at a's point p
// (factoring the pair through g's pose). The frames' regions lie on either side of the
// line between their reference centres: with n along it, L >= s_g - n.p, s_g the least
// n.y over g's region. So it suffices that each element a of f's region has
// max |delta| over its vertices <= max(allow, (1 - kUMax)(s_g - max n.v) - 2h - need):
// a pair far from the other frame may drift by what separates them (a hinge between two
// patches moves the far sides most, and those are far from each other). Either side.
// Which sides' tests hold for frames a < c (among `prev`: a side must hold at both ends of
// a step, its bound then holds at every instant between, by convexity): the cheap one (the
// poses' disagreement at the side's centre plus |Q_a - Q_c| its radius), else, inside one
// body's own list, the finer one above.
uint8_t PairCache::drift_sides(uint32_t a, uint32_t c, double allow, bool self, uint8_t prev, bool at0) {
  const Frame &A = frames_[a], &C = frames_[c];
  const Pose &PA = self ? (at0 ? A.self : A.self1) : A.inter1, &PC = self ? (at0 ? C.self : C.self1) : C.inter1;
  const double ra = self ? A.r_self : A.r_inter, rc = self ? C.r_self : C.r_inter;
  // First from per-frame numbers (tau = m - c, q = |Q - I|): over a ball of radius r
  // about A's centre the poses disagree by at most |tau_A - tau_C| + q_C |c_A - c_C| +
  // (q_A + q_C) r (and the same with A and C swapped). Most far frames pass here.
  const double qa = at0 ? frob(PA.Q - glm::dmat4(1.0)) : self ? A.q_self1 : A.q_inter1;
  const double qc = at0 ? frob(PC.Q - glm::dmat4(1.0)) : self ? C.q_self1 : C.q_inter1;
  const dvec4 dtv = (PA.m - PA.c) - (PC.m - PC.c);
  const double dt2 = glm::dot(dtv, dtv), dc = glm::length(PA.c - PC.c);
  const double room1 = allow - qc * dc - (qa + qc) * ra, room2 = allow - qa * dc - (qa + qc) * rc;
  uint8_t out = 0;
  if ((prev & 1) && room1 >= 0 && dt2 <= room1 * room1) out |= 1;
  if ((prev & 2) && room2 >= 0 && dt2 <= room2 * room2) out |= 2;
  if (out) return out;
  const double dQ = frob(PA.Q - PC.Q);
  if ((prev & 1) && (glm::length(PA(PA.c) - PC(PA.c)) + dQ * ra <= allow ||
                     (self && region_drift_side(a, c, allow, bodies_[A.body], at0))))
    out |= 1;
  if ((prev & 2) && (glm::length(PA(PC.c) - PC(PC.c)) + dQ * rc <= allow ||
                     (self && region_drift_side(c, a, allow, bodies_[A.body], at0))))
    out |= 2;
  return out;
}
bool PairCache::region_drift_side(uint32_t f, uint32_t g, double allow, const Body& b, bool at0) {
  const Frame &F = frames_[f], &Gf = frames_[g];
  const Pose &PF = at0 ? F.self : F.self1, &PG = at0 ? Gf.self : Gf.self1;
  const dvec4 dc = Gf.self.c - F.self.c;
  const double l = glm::length(dc);
  if (!(l > 0)) return false;
  const dvec4 n = dc / l;
  double s_g = std::numeric_limits<double>::infinity();
  for (uint32_t k = fvert_start_[g]; k < fvert_start_[g + 1]; ++k) s_g = std::min(s_g, glm::dot(n, ref_point(fvert_ref_[k])));
  const glm::dmat4 A = PF.Q - PG.Q;
  const dvec4 t = PF.m - PF.Q * PF.c - PG.m + PG.Q * PG.c;  // delta(y) = t + A y
  for (uint32_t k = fvert_start_[f]; k < fvert_start_[f + 1]; ++k) {
    const uint32_t v = fvert_[k];
    const dvec4& y = ref_point(fvert_ref_[k]);  // the point of f's elements at v
    vdrift_[v] = glm::length(t + A * y);
    vproj_[v] = glm::dot(n, y);
  }
  const double need = 1.5 * b.self_delta, keep = 2 * b.h_self + need;
  for (uint32_t k = felem_start_[f]; k < felem_start_[f + 1]; ++k) {
    const Elem& el = elems_[felem_[k]];
    double d = 0, p = -std::numeric_limits<double>::infinity();
    for (uint8_t j = 0; j < el.n; ++j) {
      d = std::max(d, vdrift_[el.v[j]]);
      p = std::max(p, vproj_[el.v[j]]);
    }
    if (d > std::max(allow, (1 - kUMax) * (s_g - p) - keep)) return false;
  }
  return true;
}

namespace {
PairCache::Pose appended(const PairCache::Pose& P, const glm::dvec4& c0, const glm::dvec4& c1, const glm::dmat4& R) {
  PairCache::Pose Q = P;  // y -> c1 + R (P(y) - c0)
  Q.m = c1 + R * (P.m - c0);
  Q.Q = R * P.Q;
  return Q;
}
}  // namespace

// Element e's S with this step's motion: its vertices' largest residual off its frame's map
// (the vertices' own, off_, when they share its frame) and the blend's shrinking (eps r0).
// (Inline: motion() takes it for every element.)
inline double PairCache::step_S(uint32_t e, const Positions& x0, const Positions& x) const {
  const Elem& el = elems_[e];
  const uint32_t F = eframe_[e];
  const Frame& fr = frames_[F];
  double m = 0;
  for (uint8_t k = 0; k < el.n; ++k) {
    const uint32_t v = el.v[k];
    m = std::max(m, vframe_[v] == F ? off_[v] : glm::length(x[v] - fr.c1 - fr.R * (x0[v] - fr.c0)));
  }
  return S0_[e] + m + eps_ * fr.r0;
}

// This step's frames (each frame's mean displacement T and best-fit rotation R), path
// lengths and whether the lists still cover x. Everything from positions: a revert (x back
// to x0) is seen as it is.
void PairCache::motion(const Positions& x0, const Positions& x) {
  const size_t nf = frames_.size();
  const bool rot = nf <= kMatrixFrames;  // many frames: translations only (D from P0)
  for (Frame& f : frames_) f.c0 = f.c1 = dvec4(0);
  for (const Body& b : bodies_)
    for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
      Frame& f = frames_[vframe_[i]];
      f.c0 += x0[i];
      f.c1 += b.movable ? x[i] : x0[i];
    }
  for (Frame& f : frames_) {
    if (f.count) {
      f.c0 /= double(f.count);
      f.c1 /= double(f.count);
    }
    f.T = f.c1 - f.c0;
    f.r0 = 0;
  }
  if (rot) {
    fit_rotations(x0, x);
  } else {
    for (Frame& f : frames_) {
      f.R = glm::dmat4(1.0);
      f.u = 0;
    }
  }
  eps_ = 0;
  for (const Frame& f : frames_) eps_ = std::max(eps_, f.u);
  // Each vertex's residual off its frame's motion; each frame's r0 (its own vertices and
  // those its elements borrow).
  for (const Body& b : bodies_)
    for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
      Frame& f = frames_[vframe_[i]];
      const dvec4 y = x0[i] - f.c0;
      off_[i] = glm::length(x[i] - f.c1 - f.R * y);
      f.r0 = std::max(f.r0, glm::dot(y, y));
    }
  for (const auto& [i, g] : border_) {
    const dvec4 y = x0[i] - frames_[g].c0;
    frames_[g].r0 = std::max(frames_[g].r0, glm::dot(y, y));
  }
  for (Frame& f : frames_) f.r0 = std::sqrt(f.r0);
  // Each element: its vertices' largest residual off its frame's motion (the vertices' own
  // when they share its frame), plus the blend's shrinking inside the step (eps r0, r0 of
  // its frame bounding its vertices' distance to the frame's centre).
  for (uint32_t e = 0; e < elems_.size(); ++e) S1_[e] = step_S(e, x0, x);
  // The lists: each frame's pose since each reference with this step appended; a list
  // covers x while every vertex lies within its skin of where its frames put it, no
  // frame's blend shrinks more than kUMax, and frames drift apart no more than allowed.
  inter_valid_ = built_;
  for (Body& b : bodies_) b.self_valid = built_;
  for (Frame& f : frames_) {
    f.self1 = appended(f.self, f.c0, f.c1, f.R);
    f.q_self1 = frob(f.self1.Q - glm::dmat4(1.0));
    if (bodies_.size() > 1) {  // one body: no pairs between bodies (the list stays empty)
      f.inter1 = appended(f.inter, f.c0, f.c1, f.R);
      f.q_inter1 = frob(f.inter1.Q - glm::dmat4(1.0));
    }
    if (rot) {
      if (inter_valid_ && bodies_.size() > 1 && blend_loss(skew_of_orth(f.inter.Q), skew_of_orth(f.inter1.Q), f.inter1.Q - f.inter.Q) > kUMax)
        inter_valid_ = false;
      Body& body = bodies_[f.body];
      if (body.self && body.self_valid &&
          blend_loss(skew_of_orth(f.self.Q), skew_of_orth(f.self1.Q), f.self1.Q - f.self.Q) > kUMax)
        body.self_valid = false;
    }
  }
  // A body whose vertices left their skin may keep its list by a local re-reference (at the
  // end, when the rest holds).
  for (uint32_t bi = 0; bi < bodies_.size(); ++bi) {
    Body& b = bodies_[bi];
    b.skin_fail = false;
    if (!b.self) continue;
    if (b.self_valid && skin(x, xref_self_, true, bi) > b.h_self) b.skin_fail = true;
  }
  if (inter_valid_ && bodies_.size() > 1 && skin(x, xref_, false, UINT32_MAX) > h_) inter_valid_ = false;
  if (nf <= kMatrixFrames) {
    // D only where pairs are listed (a rebuild brings every other one up to date).
    for (size_t a = 0; a < nf; ++a) {
      const Frame& A = frames_[a];
      for (size_t c = a + 1; c < nf; ++c) {
        const size_t g = a * nf + c;
        const Frame& C = frames_[c];
        if (active_[g]) {
          // The frames' bound or the one of the group's balls, the smaller.
          D1_[g] = D0_[g] + (gfull_[g] ? step_drift(A, C) : std::min(step_drift(A, C), group_drift(uint32_t(a), uint32_t(c), g, x0)));
        }
        const double al = allow_[g];
        if (!(al < std::numeric_limits<double>::infinity())) continue;
        if (A.body == C.body) {
          Body& body = bodies_[A.body];
          if (body.self && body.self_valid && !(sides1_[g] = drift_sides(uint32_t(a), uint32_t(c), al, true, sides_[g])))
            body.self_valid = false;
        } else if (inter_valid_ && !(sides1_[g] = drift_sides(uint32_t(a), uint32_t(c), al, false, sides_[g]))) {
          inter_valid_ = false;
        }
      }
    }
  } else {
    for (const Frame& f : frames_) {
      if (inter_valid_ && glm::length(f.inter1.m - f.inter1.c) > 0.5 * W_) inter_valid_ = false;
      Body& body = bodies_[f.body];
      if (body.self && body.fn > 1 && body.self_valid && glm::length(f.self1.m - f.self1.c) > 0.5 * body.W_self)
        body.self_valid = false;
    }
  }
  rereference_or_invalidate(x0, x);
}

// The end of motion() and motion_pushed(): a body whose vertices left their skin (and whose
// list holds otherwise) keeps its list by a local re-reference if it can; valid_ then says
// whether every list covers x.
void PairCache::rereference_or_invalidate(const Positions& x0, const Positions& x) {
  for (uint32_t bi = 0; bi < bodies_.size(); ++bi) {
    Body& b = bodies_[bi];
    if (b.skin_fail && b.self_valid) b.self_valid = rereference(bi, x0, x);
  }
  valid_ = inter_valid_;
  for (const Body& b : bodies_)
    if (b.self && !b.self_valid) valid_ = false;
}

// A later scan of the step, after the sweep's pushes (or the safety pass's undos) moved
// the vertices `moved` since the last one: the frames' maps that the step's first scan
// fitted are kept (any rigid map per frame is sound while S and D are measured against
// it), so D, the poses and the lists' blend and drift tests stand as that scan left them,
// and only the moved vertices' residuals, their elements' S and their skins are taken
// again (every other vertex lay within its skins after the last scan: it re-referenced
// or rebuilt the lists otherwise).
void PairCache::motion_pushed(const Positions& x0, const Positions& x, const std::vector<uint32_t>& moved) {
  if (++emark_stamp_ == 0) {
    std::fill(emark_.begin(), emark_.end(), 0u);
    emark_stamp_ = 1;
  }
  vmoved_.resize(off_.size(), 0);
  for (uint32_t v : moved) {
    const Frame& f = frames_[vframe_[v]];
    off_[v] = glm::length(x[v] - f.c1 - f.R * (x0[v] - f.c0));
    vmoved_[v] = 1;
  }
  for (Body& b : bodies_) b.skin_fail = false;
  const bool inter = inter_valid_ && bodies_.size() > 1;
  for (uint32_t v : moved) {
    for (uint32_t k = velem_start_[v]; k < velem_start_[v + 1]; ++k) {
      const uint32_t e = velem_[k];
      if (emark_[e] == emark_stamp_) continue;
      emark_[e] = emark_stamp_;
      S1_[e] = step_S(e, x0, x);
    }
    const Frame& f = frames_[vframe_[v]];
    Body& b = bodies_[f.body];
    if (b.self && b.self_valid && glm::length(x[v] - f.self1(xref_self_[v])) > b.h_self) b.skin_fail = true;
    if (inter && glm::length(x[v] - f.inter1(xref_[v])) > h_) inter_valid_ = false;
  }
  for (size_t k = 0; k < border_.size(); ++k) {
    const auto [v, g] = border_[k];
    if (!vmoved_[v]) continue;
    const Frame& f = frames_[g];
    Body& b = bodies_[f.body];
    if (b.self && b.self_valid && glm::length(x[v] - f.self1(xref_border_[k])) > b.h_self) b.skin_fail = true;
    if (inter && glm::length(x[v] - f.inter1(xref_[v])) > h_) inter_valid_ = false;
  }
  for (uint32_t v : moved) vmoved_[v] = 0;
  rereference_or_invalidate(x0, x);
}

// A body's own list kept by a local re-reference instead of a rebuild, when only the skin
// failed (the frames' blends and drifts hold): every reference point (a vertex's own, or a
// border_ entry's) whose vertex has moved more than half the skin h off where its frame puts
// it is taken afresh, as the point that the frame's committed pose carries to the vertex's
// position at x0 (so the frame puts it there at x0, and off it at x by this step's
// residual), and every element with such a corner gets the pairs it has within G of the
// others at the references now (docs/PHYSICS.md, "Pairs kept between steps"). The poses are
// unchanged, and the drift tests over the frames' balls with them (the radii and gaps were
// reserved for points moving rho_self from the rebuild's); the finer one, which reads the
// points, is taken again. New pairs are watched until the next rebuild.
// False (then a rebuild) when a point would move further, the step's residual is above
// h / 2, or too much of the body has moved.
bool PairCache::rereference(uint32_t bi, const Positions& x0, const Positions& x) {
  const Body& b = bodies_[bi];
  const size_t nf = frames_.size();
  if (!budgets_ || nf > kMatrixFrames || bi >= grids_.size() || !grids_[bi].ok) return false;
  SelfGrid& gr = grids_[bi];
  const double lim = b.h_self;
  if (++emark_stamp_ == 0) {
    std::fill(emark_.begin(), emark_.end(), 0u);
    emark_stamp_ = 1;
  }
  hot_.clear();
  ftouch_.assign(nf, 0);
  auto mark = [&](uint32_t v, uint32_t f) {  // the elements of frame f with corner v
    ftouch_[f] = 1;  // f's region has a new point
    for (uint32_t k = velem_start_[v]; k < velem_start_[v + 1]; ++k) {
      const uint32_t e = velem_[k];
      if (eframe_[e] != f || emark_[e] == emark_stamp_) continue;
      emark_[e] = emark_stamp_;
      hot_.push_back(e);
    }
  };
  auto retake = [&](dvec4& ref, uint32_t v, const Frame& F) {
    const dvec4 X = F.self.c + glm::inverse(F.self.Q) * (x0[v] - F.self.m);
    if (!(glm::length(X - xfull_[v]) <= b.rho_self)) return false;
    if (!(glm::length(x0[v] - F.self(X)) <= 0.25 * lim) || !(glm::length(x[v] - F.self1(X)) <= lim)) return false;
    ref = X;
    return true;
  };
  for (uint32_t v = b.v0; v < b.v0 + b.vn; ++v) {
    const Frame& F = frames_[vframe_[v]];
    if (glm::length(x[v] - F.self1(xref_self_[v])) <= lim) continue;
    if (!retake(xref_self_[v], v, F)) return false;
    mark(v, vframe_[v]);
  }
  for (size_t k = 0; k < border_.size(); ++k) {
    const auto [v, g] = border_[k];
    if (frames_[g].body != bi) continue;
    const Frame& F = frames_[g];
    if (glm::length(x[v] - F.self1(xref_border_[k])) <= lim) continue;
    if (!retake(xref_border_[k], v, F)) return false;
    mark(v, g);
  }
  if (hot_.empty() || 4 * (gr.moved.size() + hot_.size()) > b.en || 4 * extra_keys_.size() > pairs_.size()) return false;
  // The finer drift test reads the reference points: it is taken again with the new ones,
  // at both ends of the step, for the frame pairs with a region that has one (the cheaper
  // tests bound over the frames' reserved balls and do not depend on them).
  for (uint32_t f = b.f0; f < b.f0 + b.fn; ++f)
    for (uint32_t g = f + 1; g < b.f0 + b.fn; ++g) {
      const size_t k = size_t(f) * nf + g;
      if (!(ftouch_[f] || ftouch_[g]) || !(allow_[k] < std::numeric_limits<double>::infinity())) continue;
      const uint8_t s0 = drift_sides(f, g, allow_[k], true, 3, true);
      const uint8_t s1 = s0 ? drift_sides(f, g, allow_[k], true, s0) : 0;
      if (!s1) return false;
      sides_[k] = s0;
      sides1_[k] = s1;
    }
  for (uint32_t e : hot_)
    if (!emoved_[e]) {
      emoved_[e] = 1;
      gr.moved.push_back(e);
    }
  // An element's box and centroid ball at its reference points.
  auto refbox = [&](uint32_t e) {
    const Elem& el = elems_[e];
    RefBox q;
    q.lo = q.hi = ref_point(ecref_[e][0]);
    q.c = dvec4(0);
    for (uint8_t k = 0; k < el.n; ++k) {
      const dvec4& y = ref_point(ecref_[e][k]);
      q.lo = glm::min(q.lo, y);
      q.hi = glm::max(q.hi, y);
      q.c += y;
    }
    q.c /= double(el.n);
    q.r = 0;
    for (uint8_t k = 0; k < el.n; ++k) q.r = std::max(q.r, glm::length(ref_point(ecref_[e][k]) - q.c));
    return q;
  };
  const double G = gr.G, G_in = gr.G_in;
  const CellGrid& cg = gr.grid;
  auto key3 = CellGrid::key;
  // The moved elements by the grid's cell of their present reference boxes' low corners
  // (sorted: a cell's run by binary search), and the largest extent among them.
  double ext_mv = 0;
  mv_.clear();
  for (uint32_t e : gr.moved) {
    const RefBox q = refbox(e);
    const dvec4 d = q.hi - q.lo;
    ext_mv = std::max({ext_mv, d.x, d.y, d.z});
    mv_.push_back({key3(cg.index(q.lo.x, cg.o.x), cg.index(q.lo.y, cg.o.y), cg.index(q.lo.z, cg.o.z)), e});
  }
  std::sort(mv_.begin(), mv_.end());
  std::vector<RefBox>& mbox = mbox_;  // the moved elements' boxes, in mv_'s order
  mbox.resize(mv_.size());
  for (size_t r = 0; r < mv_.size(); ++r) mbox[r] = refbox(mv_[r].second);
  // Whether a pair of a (whose budget-listed partners are stamped in pmark_) is listed.
  auto listed = [&](uint32_t a, uint32_t c) {
    if (pmark_[c] == pstamp_) return true;
    const uint32_t lo = std::min(a, c), hi = std::max(a, c);
    return std::binary_search(extra_keys_.begin(), extra_keys_.end(), uint64_t(lo) << 32 | hi);
  };
  auto add = [&](uint32_t lo, uint32_t hi) {
    Pair p{lo, hi, 0, NEVER, false, true};
    p.watch = p.extra = true;
    const uint32_t A = eframe_[lo], B = eframe_[hi];
    if (A != B) {
      // D from now on over the frames' whole balls (the group's ball may not hold the new
      // pair's points), and kept from now on if it was not.
      const size_t g = size_t(std::min(A, B)) * nf + std::max(A, B);
      active_[g] = 1;
      gfull_[g] = 1;
      D1_[g] = D0_[g] + step_drift(frames_[std::min(A, B)], frames_[std::max(A, B)]);
    }
    p.K = cheap_bound(x0, elems_[lo], elems_[hi]) + S0_[lo] + S0_[hi] + d_of(A, B, true);
    pairs_.push_back(p);
    // No trigger yet: this scan's watch loop looks at it (and gives it one).
    const double none = -std::numeric_limits<double>::infinity();
    watch_.push_back({uint32_t(adjacent_.size() + pairs_.size() - 1), lo, hi, kNoGroup, none, none, none});
    seen_.push_back(0);
    const uint64_t key = uint64_t(lo) << 32 | hi;
    extra_keys_.insert(std::lower_bound(extra_keys_.begin(), extra_keys_.end(), key), key);
  };
  pmark_.resize(elems_.size(), 0);
  for (uint32_t a : hot_) {
    const RefBox ra = refbox(a);
    if (++pstamp_ == 0) {
      std::fill(pmark_.begin(), pmark_.end(), 0u);
      pstamp_ = 1;
    }
    for (uint32_t k = elem_start_[a]; k < elem_start_[a + 1]; ++k) {
      const Pair& p = pair_at(elem_pairs_[k]);
      pmark_[p.a == a ? p.b : p.a] = pstamp_;
    }
    auto test = [&](uint32_t c, const RefBox& rc) {
      if (c == a) return;
      const dvec4 gap = glm::max(glm::max(ra.lo - rc.hi, rc.lo - ra.hi), dvec4(0));
      const double g2 = glm::dot(gap, gap);
      if (g2 > G * G) return;
      const double lbd = std::max(std::sqrt(g2), glm::length(ra.c - rc.c) - ra.r - rc.r);
      if (lbd > (G_in < G && eframe_[a] == eframe_[c] ? G_in : G) || adjacent(elems_[a], elems_[c])) return;
      if (!listed(a, c)) add(std::min(a, c), std::max(a, c));
    };
    // The grid's elements (those not moved since it was built: their reference boxes are
    // the grid's) whose low corners lie within G plus the largest extent below a's box, or
    // G above it, by cell; the grid's big elements; the moved elements the same way.
    // (Widened by 1e-9 of a cell, as in collect(): a corner on a cell's border is not missed.)
    const double lo_w = G + gr.ext_max + 1e-9 * cg.cell, hi_w = G + 1e-9 * cg.cell;
    const double lx = ra.lo.x - G, ly = ra.lo.y - G, lz = ra.lo.z - G, hx = ra.hi.x + G, hy = ra.hi.y + G, hz = ra.hi.z + G;
    const uint64_t i0 = cg.index(ra.lo.x - lo_w, cg.o.x), i1 = cg.index(ra.hi.x + hi_w, cg.o.x);
    const uint64_t j0 = cg.index(ra.lo.y - lo_w, cg.o.y), j1 = cg.index(ra.hi.y + hi_w, cg.o.y);
    const uint64_t k0 = cg.index(ra.lo.z - lo_w, cg.o.z), k1 = cg.index(ra.hi.z + hi_w, cg.o.z);
    for (uint64_t i = i0; i <= i1; ++i)
      for (uint64_t j = j0; j <= j1; ++j)
        for (uint64_t k = k0; k <= k1; ++k) {
          const auto [r0, r1] = cg.run_of(key3(i, j, k));
          for (uint32_t r = r0; r < r1; ++r) {
            const auto& q = cg.box3[r];  // its shadow box (the grid's: it has not moved)
            if (q[0] > hx || q[1] > hy || q[2] > hz || q[3] < lx || q[4] < ly || q[5] < lz) continue;
            const uint32_t c = cg.entries[r].second;
            if (!emoved_[c]) test(c, gr.rbox[c - b.e0]);
          }
        }
    for (uint32_t c : gr.big)
      if (!emoved_[c]) test(c, gr.rbox[c - b.e0]);
    const double lo_m = G + ext_mv;
    const uint64_t mi0 = cg.index(ra.lo.x - lo_m, cg.o.x), mj0 = cg.index(ra.lo.y - lo_m, cg.o.y), mk0 = cg.index(ra.lo.z - lo_m, cg.o.z);
    for (uint64_t i = mi0; i <= i1; ++i)
      for (uint64_t j = mj0; j <= j1; ++j) {
        auto r = std::lower_bound(mv_.begin(), mv_.end(), std::pair<uint64_t, uint32_t>{key3(i, j, mk0), 0});
        for (; r != mv_.end() && r->first <= key3(i, j, k1); ++r) {
          const RefBox& q = mbox[size_t(r - mv_.begin())];
          if (q.lo.x > hx || q.lo.y > hy || q.lo.z > hz || q.hi.x < lx || q.hi.y < ly || q.hi.z < lz) continue;
          test(r->second, q);
        }
      }
  }
  ++rereferences_;
  return true;
}

bool PairCache::covers() const { return valid_; }

// Sorts and dedups fresh_, takes the budgets the old list [o, oe) knew (a budget from an
// exact distance lasts many rebuilds), and appends it to next_.
void PairCache::settle(const Pair* o, const Pair* oe) {
  auto less = [](const Pair& p, const Pair& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; };
  // collect gives a body's own pairs sorted; those between several bodies come per pair
  // of bodies: sorted by a with one counting pass (a < elements), then by b inside each a.
  if (!std::is_sorted(fresh_.begin(), fresh_.end(), less)) {
    bucket_.assign(elems_.size() + 1, 0);
    for (const Pair& p : fresh_) ++bucket_[p.a + 1];
    for (size_t e = 0; e + 1 < bucket_.size(); ++e) bucket_[e + 1] += bucket_[e];
    sorted_.resize(fresh_.size());
    for (const Pair& p : fresh_) sorted_[bucket_[p.a]++] = p;
    for (size_t e = 0, lo = 0; e + 1 < bucket_.size(); ++e) {  // bucket_[e] is now bucket e's end
      const size_t hi = bucket_[e];
      for (size_t i = lo + 1; i < hi; ++i)
        for (size_t j = i; j > lo && sorted_[j].b < sorted_[j - 1].b; --j) std::swap(sorted_[j], sorted_[j - 1]);
      lo = hi;
    }
    fresh_.swap(sorted_);
  }
  fresh_.erase(std::unique(fresh_.begin(), fresh_.end(), [](const Pair& p, const Pair& q) { return p.a == q.a && p.b == q.b; }),
               fresh_.end());
  for (Pair& p : fresh_) {
    while (o < oe && less(*o, p)) ++o;
    if (o < oe && o->a == p.a && o->b == p.b) {
      p.K = std::max(p.K, o->K);
      p.tight = o->tight;
      p.near = o->near;
    }
  }
  next_.insert(next_.end(), fresh_.begin(), fresh_.end());
}

// Rebuilds the lists that no longer cover x, at the reference x0: every pair within G, G
// large enough that the skin h and drift W (at least what x already shows) leave room for
// every test. A cloth's own pairs and the pairs between bodies are separate lists: bodies
// drifting apart do not rebuild a cloth's near neighbours.
void PairCache::rebuild(const Positions& x0, const Positions& x) {
  ++rebuilds_;
  const size_t nb = bodies_.size(), nf = frames_.size();
  const double inf = std::numeric_limits<double>::infinity();
  // This step's D for every frame pair (motion() kept only those with listed pairs).
  if (nf <= kMatrixFrames)
    for (size_t a = 0; a < nf; ++a)
      for (size_t c = a + 1; c < nf; ++c) D1_[a * nf + c] = D0_[a * nf + c] + step_drift(frames_[a], frames_[c]);
  ebox_.resize(elems_.size());
  eball_.resize(elems_.size());
  eradius_.resize(elems_.size());
  fbox_.assign(nf, Box{dvec4(inf), dvec4(-inf)});
  for (size_t e = 0; e < elems_.size(); ++e) {
    const Elem& el = elems_[e];
    Box bx{x0[el.v[0]], x0[el.v[0]]};
    for (uint8_t k = 1; k < el.n; ++k) {
      bx.lo = glm::min(bx.lo, x0[el.v[k]]);
      bx.hi = glm::max(bx.hi, x0[el.v[k]]);
    }
    ebox_[e] = bx;
    dvec4 c(0);
    for (uint8_t k = 0; k < el.n; ++k) c += x0[el.v[k]];
    c /= double(el.n);
    double r = 0;
    for (uint8_t k = 0; k < el.n; ++k) r = std::max(r, glm::length(x0[el.v[k]] - c));
    eball_[e] = c;
    eradius_[e] = r;
  }
  // A frame's box and ball hold every element with a vertex in it (what the drift
  // allowance needs): the box of a cloth hanging askew is loose, its ball is not.
  fball_.assign(nf, dvec4(0));
  fradius_.assign(nf, 0.0);
  // Only the cache's bodies' vertices: the world's other bodies (rigid, fixed) sit in the
  // gaps and past the end of these ranges.
  for (const Body& b : bodies_)
    for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) fball_[vframe_[i]] += x0[i];
  for (size_t f = 0; f < nf; ++f)
    if (frames_[f].count) fball_[f] /= double(frames_[f].count);
  for (size_t e = 0; e < elems_.size(); ++e) {
    const Elem& el = elems_[e];
    for (uint8_t k = 0; k < el.n; ++k) {
      const uint32_t f = vframe_[el.v[k]];
      fbox_[f].lo = glm::min(fbox_[f].lo, ebox_[e].lo);
      fbox_[f].hi = glm::max(fbox_[f].hi, ebox_[e].hi);
      for (uint8_t j = 0; j < el.n; ++j) fradius_[f] = std::max(fradius_[f], glm::length(x0[el.v[j]] - fball_[f]));
    }
  }
  std::vector<Box>& bbox = bbox_;
  std::vector<uint32_t>& e_first = e_first_;
  bbox.resize(nb);
  e_first.assign(nb + 1, 0);
  {
    uint32_t e = 0;
    for (size_t b = 0; b < nb; ++b) {
      e_first[b] = e;
      bbox[b] = Box{dvec4(inf), dvec4(-inf)};
      while (e < elems_.size() && elems_[e].body == b) {
        bbox[b].lo = glm::min(bbox[b].lo, ebox_[e].lo);
        bbox[b].hi = glm::max(bbox[b].hi, ebox_[e].hi);
        ++e;
      }
    }
    e_first[nb] = e;
  }
  const bool had = built_;
  next_.clear();
  std::vector<uint32_t>&la = la_, &lb = lb_;
  for (size_t b = 0; b < nb; ++b) {
    Body& B = bodies_[b];
    if (!B.self) continue;
    const Pair* o = pairs_.data() + B.off;
    const Pair* oe = o + (had ? B.len : 0);
    const uint32_t off = uint32_t(next_.size());
    if (had && B.self_valid) {
      next_.insert(next_.end(), o, oe);
      // Its extra pairs (a local re-reference's, past the lists' ends) join its list.
      const size_t tail = size_t(inter_off_) + inter_len_;
      bool any = false;
      for (size_t k = tail; k < pairs_.size(); ++k)
        if (elems_[pairs_[k].a].body == b) {
          next_.push_back(pairs_[k]);
          next_.back().extra = false;
          any = true;
        }
      if (any)
        std::sort(next_.begin() + off, next_.end(), [](const Pair& p, const Pair& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; });
    } else {
      // The reference: x0, each frame's pose the identity about its centre there (so its
      // pose at x is this step's motion). A local re-reference may later move a reference
      // point up to rho_self from x0: the frames' radii and gaps leave room for it.
      B.rho_self = delta_;
      for (uint32_t i = B.v0; i < B.v0 + B.vn; ++i) xref_self_[i] = xfull_[i] = x0[i];
      for (size_t k = 0; k < border_.size(); ++k)
        if (frames_[border_[k].second].body == b) xref_border_[k] = x0[border_[k].first];
      for (uint32_t e = B.e0; e < B.e0 + B.en; ++e) emoved_[e] = 0;
      grids_[b].ok = false;
      grids_[b].moved.clear();
      for (uint32_t f = B.f0; f < B.f0 + B.fn; ++f) {
        Frame& F = frames_[f];
        F.self = Pose{fball_[f], fball_[f], glm::dmat4(1.0)};
        F.self1 = appended(F.self, F.c0, F.c1, F.R);
        F.q_self1 = frob(F.self1.Q - glm::dmat4(1.0));
        F.r_self = fradius_[f] + B.rho_self;
      }
      double w_now = 0;
      const double h_now = skin(x, xref_self_, true, uint32_t(b));
      for (uint32_t f = B.f0; f < B.f0 + B.fn; ++f) {
        const Frame& F = frames_[f];
        for (uint32_t g = f + 1; g < B.f0 + B.fn; ++g)
          w_now = std::max(w_now, pose_drift(F.self1, frames_[g].self1, F.r_self, frames_[g].r_self));
        if (nf > kMatrixFrames) w_now = std::max(w_now, 2 * glm::length(F.self1.m - F.self1.c));
      }
      // The skin: a vertex past it is taken afresh by a local re-reference (cheap), so a
      // tighter one than the lists between bodies' (a smaller G, fewer pairs) pays.
      B.h_self = std::max(kSelfSkin * delta_, h_now) * (1 + 1e-9) + 1e-300;
      B.W_self = std::max(kSelfDrift * delta_, w_now) * (1 + 1e-9) + 1e-300;
      const double need = 1.5 * B.self_delta;  // the contact sweep's threshold
      // Pairs of elements of one frame: no drift. G is grown by the frames' blend (kUMax).
      const double G_in = (need + 2 * B.h_self) / (1 - kUMax);
      // Frames of this body farther apart than G may drift by what separates them.
      if (nf <= kMatrixFrames)
        for (uint32_t f = B.f0; f < B.f0 + B.fn; ++f)
          for (uint32_t g = f + 1; g < B.f0 + B.fn; ++g)
            allow_[size_t(f) * nf + g] =
                std::max(B.W_self, (1 - kUMax) * (frame_gap(f, g) - 2 * B.rho_self) - need - 2 * B.h_self);
      // At the reference the poses agree (every side holds there); at x the sides that hold
      // (one at least: W_self covers what x shows).
      if (nf <= kMatrixFrames)
        for (uint32_t f = B.f0; f < B.f0 + B.fn; ++f)
          for (uint32_t g = f + 1; g < B.f0 + B.fn; ++g) {
            sides_[size_t(f) * nf + g] = 3;
            sides1_[size_t(f) * nf + g] = drift_sides(f, g, allow_[size_t(f) * nf + g], true, 3);
          }
      B.self_valid = true;
      la.clear();
      for (uint32_t e = e_first[b]; e < e_first[b + 1]; ++e) la.push_back(e);
      fresh_.clear();
      if (!la.empty())
        collect(la, {}, true, B.fn > 1 ? (need + 2 * B.h_self + B.W_self) / (1 - kUMax) : G_in, G_in, &grids_[b]);
      // Its elements' boxes and balls at the reference, x0 (refbox's, in the same order).
      grids_[b].rbox.resize(B.en);
      for (uint32_t e = B.e0; e < B.e0 + B.en; ++e) grids_[b].rbox[e - B.e0] = RefBox{ebox_[e].lo, ebox_[e].hi, eball_[e], eradius_[e]};
      settle(o, oe);
    }
    B.off = off;
    B.len = uint32_t(next_.size()) - off;
  }
  const Pair* o = pairs_.data() + inter_off_;
  const Pair* oe = o + (had ? inter_len_ : 0);
  const uint32_t off = uint32_t(next_.size());
  if (had && inter_valid_) {
    next_.insert(next_.end(), o, oe);
  } else {
    xref_ = x0;
    for (size_t f = 0; f < nf; ++f) {
      Frame& F = frames_[f];
      F.inter = Pose{fball_[f], fball_[f], glm::dmat4(1.0)};
      F.inter1 = appended(F.inter, F.c0, F.c1, F.R);
      F.q_inter1 = frob(F.inter1.Q - glm::dmat4(1.0));
      F.r_inter = fradius_[f];
    }
    double w_now = 0;
    const double h_now = skin(x, xref_, false, UINT32_MAX);
    for (size_t a = 0; a < nf; ++a) {
      const Frame& A = frames_[a];
      for (size_t c = a + 1; c < nf; ++c)
        if (A.body != frames_[c].body) w_now = std::max(w_now, pose_drift(A.inter1, frames_[c].inter1, A.r_inter, frames_[c].r_inter));
      if (nf > kMatrixFrames) w_now = std::max(w_now, 2 * glm::length(A.inter1.m - A.inter1.c));
    }
    h_ = std::max(0.5 * delta_, h_now) * (1 + 1e-9) + 1e-300;
    W_ = std::max(delta_, w_now) * (1 + 1e-9) + 1e-300;
    const double need_inter = 1.5 * delta_;  // the contact sweep looks at pairs within delta + delta / 2
    const double G_inter = (need_inter + 2 * h_ + W_) / (1 - kUMax);
    fresh_.clear();
    for (size_t a = 0; a < nb; ++a)
      for (size_t c = a + 1; c < nb; ++c) {
        // Pairs of bodies that cannot meet (fixed with fixed, or no elements) may drift freely.
        const bool can_meet = e_first[a + 1] != e_first[a] && e_first[c + 1] != e_first[c] &&
                              (bodies_[a].movable || bodies_[c].movable);
        const double gap = box_gap(bbox[a].lo, bbox[a].hi, bbox[c].lo, bbox[c].hi);
        // Bodies farther apart than G may drift by what separates them (minus the rest).
        if (nf <= kMatrixFrames) {
          const double al = can_meet ? std::max(W_, (1 - kUMax) * gap - need_inter - 2 * h_) : inf;
          for (uint32_t f = bodies_[a].f0; f < bodies_[a].f0 + bodies_[a].fn; ++f)
            for (uint32_t g = bodies_[c].f0; g < bodies_[c].f0 + bodies_[c].fn; ++g) {
              const size_t k = size_t(f) * nf + g;
              allow_[k] = al;
              sides_[k] = 3;
              sides1_[k] = can_meet ? drift_sides(f, g, al, false, 3) : 3;
            }
        }
        if (!can_meet || gap > G_inter) continue;
        la.clear();
        lb.clear();
        for (uint32_t e = e_first[a]; e < e_first[a + 1]; ++e)
          if (box_gap(ebox_[e].lo, ebox_[e].hi, bbox[c].lo, bbox[c].hi) <= G_inter) la.push_back(e);
        for (uint32_t e = e_first[c]; e < e_first[c + 1]; ++e)
          if (box_gap(ebox_[e].lo, ebox_[e].hi, bbox[a].lo, bbox[a].hi) <= G_inter) lb.push_back(e);
        if (!la.empty() && !lb.empty()) collect(la, lb, false, G_inter, G_inter);
      }
    inter_valid_ = true;
    settle(o, oe);
  }
  inter_off_ = off;
  inter_len_ = uint32_t(next_.size()) - off;
  pairs_.swap(next_);
  extra_keys_.clear();  // every extra pair joined its body's list or was dropped with it
  built_ = valid_ = true;
  budgets_ = false;
}

// A lower bound of the distance between an element with a vertex in frame f and one with
// a vertex in frame g, at the last rebuild's reference.
double PairCache::frame_gap(uint32_t f, uint32_t g) const {
  return std::max(box_gap(fbox_[f].lo, fbox_[f].hi, fbox_[g].lo, fbox_[g].hi),
                  glm::length(fball_[f] - fball_[g]) - fradius_[f] - fradius_[g]);
}

// Each cell's run in entries, by open addressing (a power of two slots, at least twice the
// cells). The slot is the product's top bits (every bit of the key reaches them; low bits
// would ignore i, so the cells of one (j, k) down a row all collided).
void PairCache::CellGrid::index_runs() {
  size_t cap = 16;
  bits = 4;
  while (cap < 2 * entries.size()) cap *= 2, ++bits;
  hkeys.assign(cap, UINT64_MAX);
  hrun.resize(cap);
  for (size_t s0 = 0; s0 < entries.size();) {
    size_t t = s0;
    while (t < entries.size() && entries[t].first == entries[s0].first) ++t;
    size_t h = size_t((entries[s0].first * 0x9E3779B97F4A7C15ull) >> (64 - bits));
    while (hkeys[h] != UINT64_MAX) h = (h + 1) & (cap - 1);
    hkeys[h] = entries[s0].first;
    hrun[h] = {uint32_t(s0), uint32_t(t)};
    s0 = t;
  }
}
std::pair<uint32_t, uint32_t> PairCache::CellGrid::run_of(uint64_t k) const {
  const size_t cap = hkeys.size();
  size_t h = size_t((k * 0x9E3779B97F4A7C15ull) >> (64 - bits));
  while (hkeys[h] != UINT64_MAX) {
    if (hkeys[h] == k) return hrun[h];
    h = (h + 1) & (cap - 1);
  }
  return {0, 0};
}

// Pairs of la x lb (or of la with itself) whose reference boxes come within G (G_in when
// both elements have one frame), through a grid over the 3D shadow (a 4D contact is also
// a shadow contact; w is the last test). Each element sits in the one cell of its box's
// low corner; cells are G plus the largest extent wide (elements wider than 1.5 times
// the mean go to a list of their own, tested against everything), so the boxes of two
// elements within G have their corners in the same or neighbouring cells. Appends the
// pairs sorted by (a, b) when la and lb are sorted and every la is below every lb.
void PairCache::collect(const std::vector<uint32_t>& la, const std::vector<uint32_t>& lb, bool self, double G,
                        double G_in, SelfGrid* keep) {
  const double inf = std::numeric_limits<double>::infinity();
  Box all{dvec4(inf), dvec4(-inf)};
  double extent = 0;
  const size_t n = la.size() + lb.size();
  for (const auto* L : {&la, &lb})
    for (uint32_t e : *L) {
      all.lo = glm::min(all.lo, ebox_[e].lo);
      all.hi = glm::max(all.hi, ebox_[e].hi);
      const dvec4 d = ebox_[e].hi - ebox_[e].lo;
      extent += std::max({d.x, d.y, d.z});
    }
  const double big_at = 1.5 * extent / double(std::max<size_t>(n, 1));
  // The cells need only the largest extent of the elements in the grid (not big_at): two
  // boxes within G have low corners within that extent plus G on each axis.
  double ext_max = 0;
  for (const auto* L : {&la, &lb})
    for (uint32_t e : *L) {
      const dvec4 d = ebox_[e].hi - ebox_[e].lo;
      const double m = std::max({d.x, d.y, d.z});
      if (!(m > big_at)) ext_max = std::max(ext_max, m);
    }
  const double span = std::max({all.hi.x - all.lo.x, all.hi.y - all.lo.y, all.hi.z - all.lo.z});
  CellGrid& gr = grid_;
  // At most about a million cells an axis (within the key's 21 bits).
  gr.cell = std::max({ext_max + G, span * 1e-6, 1e-12}) * (1 + 1e-9);
  gr.o = all.lo - dvec4(2 * gr.cell);  // every index >= 1: the neighbours below stay >= 0
  const dvec4 o = gr.o;
  std::vector<uint32_t>& big = big_;
  big.clear();
  gr.entries.clear();
  const uint32_t TAG = 0x80000000u;
  for (int side = 0; side < 2; ++side)
    for (uint32_t e : side ? lb : la) {
      const Box& bx = ebox_[e];
      const dvec4 d = bx.hi - bx.lo;
      if (std::max({d.x, d.y, d.z}) > big_at) {
        big.push_back(side ? e | TAG : e);
        continue;
      }
      const uint64_t i = gr.index(bx.lo.x, o.x), j = gr.index(bx.lo.y, o.y), k = gr.index(bx.lo.z, o.z);
      if (!self && side == 0) continue;  // la's elements look up lb's cells
      gr.entries.push_back({CellGrid::key(i, j, k), e});
    }
  std::sort(gr.entries.begin(), gr.entries.end());
  // The entries' shadow boxes beside them (the scan over a cell's run rejects most
  // partners without touching their elements).
  gr.box3.resize(gr.entries.size());
  for (size_t r = 0; r < gr.entries.size(); ++r) {
    const Box& bx = ebox_[gr.entries[r].second];
    gr.box3[r] = {bx.lo.x, bx.lo.y, bx.lo.z, bx.hi.x, bx.hi.y, bx.hi.z};
  }
  gr.index_runs();
  auto consider = [&](uint32_t a, uint32_t b) {  // a < b
    const Elem &A = elems_[a], &B = elems_[b];
    const dvec4 gap = glm::max(glm::max(ebox_[a].lo - ebox_[b].hi, ebox_[b].lo - ebox_[a].hi), dvec4(0));
    const double g2 = glm::dot(gap, gap);
    if (g2 > G * G) return;
    if (self && adjacent(A, B)) return;
    // The cheap bound at the reference (what cheap_bound gives at x0).
    const double lbd = std::max(std::sqrt(g2), glm::length(eball_[a] - eball_[b]) - eradius_[a] - eradius_[b]);
    // Farther than G at the reference: need not be listed (G_in: both of one frame).
    if (lbd > (G_in < G && eframe_[a] == eframe_[b] ? G_in : G)) return;
    fresh_.push_back({a, b, lbd + S0_[a] + S0_[b] + d_of(eframe_[a], eframe_[b], true), NEVER, false, self});
  };
  // Big elements of the partner side (self: all of them), in index order.
  std::vector<uint32_t>& big_b = lb_big_;
  big_b.clear();
  for (uint32_t p : big)
    if (self || (p & TAG)) big_b.push_back(p & ~TAG);
  std::sort(big_b.begin(), big_b.end());
  if (keep) {  // a body's own grid, for its local re-references
    keep->ok = true;
    keep->G = G;
    keep->G_in = G_in;
    keep->ext_max = ext_max;
    keep->grid = gr;
    keep->big = big_b;
  }
  std::vector<uint32_t>& cand = cand_;
  for (uint32_t a : la) {
    cand.clear();
    const Box& bx = ebox_[a];
    const dvec4 d = bx.hi - bx.lo;
    if (std::max({d.x, d.y, d.z}) > big_at) {  // a big one: every partner
      for (uint32_t b : self ? la : lb)
        if (b > a) cand.push_back(b);
    } else {
      const double lx = bx.lo.x - G, ly = bx.lo.y - G, lz = bx.lo.z - G;
      const double hx = bx.hi.x + G, hy = bx.hi.y + G, hz = bx.hi.z + G;
      // A partner within G has its low corner within G plus the largest extent below a's
      // box and G above it: on each axis two of the three neighbouring cells, mostly (a
      // cell is that wide), in the same order as the neighbourhood.
      // (Widened by 1e-9 of a cell: more than the rounding of these sums, since a cell is at
      // least a millionth of the span, so a corner on a cell's border is not missed.)
      const double lo_w = ext_max + 1e-9 * gr.cell;
      const uint64_t i0 = gr.index(lx - lo_w, o.x), i1 = gr.index(hx + 1e-9 * gr.cell, o.x);
      const uint64_t j0 = gr.index(ly - lo_w, o.y), j1 = gr.index(hy + 1e-9 * gr.cell, o.y);
      const uint64_t k0 = gr.index(lz - lo_w, o.z), k1 = gr.index(hz + 1e-9 * gr.cell, o.z);
      for (uint64_t ci = i0; ci <= i1; ++ci)
        for (uint64_t cj = j0; cj <= j1; ++cj)
          for (uint64_t ck = k0; ck <= k1; ++ck) {
            const auto [r0, r1] = gr.run_of(CellGrid::key(ci, cj, ck));
            // A run is sorted by element: start past a.
            const uint32_t rs = uint32_t(std::upper_bound(gr.entries.begin() + r0, gr.entries.begin() + r1, a,
                                                          [](uint32_t v, const std::pair<uint64_t, uint32_t>& en) { return v < en.second; }) -
                                         gr.entries.begin());
            for (uint32_t r = rs; r < r1; ++r) {
              const auto& q = gr.box3[r];
              if (q[0] > hx || q[1] > hy || q[2] > hz || q[3] < lx || q[4] < ly || q[5] < lz) continue;
              cand.push_back(gr.entries[r].second);
            }
          }
      for (uint32_t b : big_b)
        if (b > a) cand.push_back(b);
    }
    const size_t first = fresh_.size();
    for (uint32_t b : cand) consider(a, b);
    std::sort(fresh_.begin() + first, fresh_.end(), [](const Pair& p, const Pair& q) { return p.b < q.b; });
  }
}

// Element and frame-pair budgets. Invariant, for every pair p = (a, b) of frames (A, B):
//   lam_a + lam_b + lam_AB <= K_p - threshold_p   (lam_AB = 0 when A = B).
// An element whose S is within its lam, paired with one within its lam, across a frame
// pair whose D is within its lam, is certified without looking at the pair. So each call
// visits only the pairs of "hot" elements and frame pairs, and refreshes their budgets.
void PairCache::init_budgets() {
  const size_t nf = frames_.size(), ne = elems_.size(), np = adjacent_.size() + pairs_.size();
  const double inf = std::numeric_limits<double>::infinity();
  lam_e_.assign(ne, inf);
  lam_g_.assign(nf <= kMatrixFrames ? nf * nf : 0, inf);
  elem_start_.assign(ne + 1, 0);
  for (uint32_t i = 0; i < np; ++i) {
    const Pair& p = pair_at(i);
    ++elem_start_[p.a + 1];
    ++elem_start_[p.b + 1];
  }
  for (size_t e = 0; e < ne; ++e) elem_start_[e + 1] += elem_start_[e];
  elem_pairs_.resize(elem_start_[ne]);
  fill_.assign(elem_start_.begin(), elem_start_.end() - 1);
  group_start_.assign(lam_g_.size() + 1, 0);
  always_.clear();
  for (uint32_t i = 0; i < np; ++i) {
    const Pair& p = pair_at(i);
    elem_pairs_[fill_[p.a]++] = i;
    elem_pairs_[fill_[p.b]++] = i;
    const uint32_t A = eframe_[p.a], B = eframe_[p.b];
    if (A == B) continue;
    if (nf <= kMatrixFrames) {
      ++group_start_[size_t(std::min(A, B)) * nf + std::max(A, B) + 1];
    } else {
      always_.push_back(i);  // many frames: D is no per-pair accumulator; look every time
    }
  }
  active_.assign(lam_g_.size(), 0);
  gfull_.assign(lam_g_.size(), 0);
  for (size_t g = 0; g + 1 < group_start_.size(); ++g) active_[g] = group_start_[g + 1] > 0;
  for (size_t g = 0; g + 1 < group_start_.size(); ++g) group_start_[g + 1] += group_start_[g];
  group_pairs_.resize(group_start_.back());
  fill_.assign(group_start_.begin(), group_start_.end() - 1);
  for (uint32_t i = 0; i < np; ++i) {
    const Pair& p = pair_at(i);
    const uint32_t A = eframe_[p.a], B = eframe_[p.b];
    if (A != B && nf <= kMatrixFrames) group_pairs_[fill_[size_t(std::min(A, B)) * nf + std::max(A, B)]++] = i;
  }
  // Each group's vertices per side (each once), for group_drift.
  {
    const size_t ng = group_start_.size() - 1;
    gvert_start_.assign(2 * ng + 1, 0);
    gvert_.clear();
    gmark_.assign(xref_self_.size(), UINT32_MAX);
    for (size_t g = 0; g < ng; ++g)
      for (uint32_t side = 0; side < 2; ++side) {
        const uint32_t tag = uint32_t(2 * g + side);
        for (uint32_t k = group_start_[g]; k < group_start_[g + 1]; ++k) {
          const Pair& p = pair_at(group_pairs_[k]);
          // The side's element: the one whose frame is the group's lower (side 0) or higher.
          const bool a_lo = eframe_[p.a] < eframe_[p.b];
          const uint32_t e = (side == 0) == a_lo ? p.a : p.b;
          for (uint8_t j = 0; j < elems_[e].n; ++j) {
            const uint32_t v = elems_[e].v[j];
            if (gmark_[v] == tag) continue;
            gmark_[v] = tag;
            gvert_.push_back(v);
          }
        }
        gvert_start_[tag + 1] = uint32_t(gvert_.size());
      }
  }
  // Split each pair's present slack: half to each element (one frame), a third to each
  // element and to the frame pair (two frames); a pair with little slack is watched.
  watch_.clear();
  for (uint32_t i = 0; i < np; ++i) {
    Pair& p = pair_at(i);
    const uint32_t A = eframe_[p.a], B = eframe_[p.b];
    const double Dg = d_of(A, B, false);
    const double slack = p.K - contact_threshold(p) - tol(p.K) - S1_[p.a] - S1_[p.b] - Dg;
    p.watch = slack < kWatch * contact_threshold(p);
    if (p.watch) {
      watch_.push_back(watch_entry(i));
      continue;
    }
    const double part = A == B ? 0.5 * slack : slack / 3;
    lam_e_[p.a] = std::min(lam_e_[p.a], S1_[p.a] + part);
    lam_e_[p.b] = std::min(lam_e_[p.b], S1_[p.b] + part);
    if (A != B && nf <= kMatrixFrames) {
      double& lg = lam_g_[size_t(std::min(A, B)) * nf + std::max(A, B)];
      lg = std::min(lg, Dg + part);
    }
  }
  seen_.assign(np, 0);
}

// A watched pair's trigger: its present slack (with a second rounding allowance) split
// as the budgets split it, so that while S_a <= ta, S_b <= tb and D_g <= tg its bound
// exceeds its threshold, as a look would find. None (looked at every scan) when it has no
// slack, or when D comes from path lengths (many frames: no per-pair accumulator).
PairCache::Watch PairCache::watch_entry(uint32_t i) const {
  const Pair& p = pair_at(i);
  const double none = -std::numeric_limits<double>::infinity();
  Watch w{i, p.a, p.b, kNoGroup, none, none, none};
  const uint32_t A = eframe_[p.a], B = eframe_[p.b];
  const size_t nf = frames_.size();
  if (A != B && nf > kMatrixFrames) return w;
  if (A != B) w.g = uint32_t(size_t(std::min(A, B)) * nf + std::max(A, B));
  const double Dg = w.g == kNoGroup ? 0.0 : D1_[w.g];
  const double slack = p.K - contact_threshold(p) - 2 * tol(p.K) - S1_[p.a] - S1_[p.b] - Dg;
  if (!(slack > 0)) return w;
  const double part = slack / (w.g == kNoGroup ? 2 : 3);
  w.ta = S1_[p.a] + part;
  w.tb = S1_[p.b] + part;
  if (w.g != kNoGroup) w.tg = Dg + part;
  return w;
}

double PairCache::lam_group(uint32_t A, uint32_t B) const {
  if (A == B) return 0;
  const size_t nf = frames_.size();
  return nf <= kMatrixFrames ? lam_g_[size_t(std::min(A, B)) * nf + std::max(A, B)] : 0.0;
}

// One look at the pairs that budgets do not certify: `safety` true for the safety pass's
// floor (delta_pair / 4, non-adjacent pairs), false for the contact sweep's threshold.
void PairCache::scan(const Positions& x0, const Positions& x, bool safety) {
  // Nothing moved since the last scan of this step (a sweep without contacts): its
  // motion stands. Some of the cache's vertices moved (pushes, undos): its motion with
  // the first scan's maps (motion_pushed). (x0 is the step's start: the same all step.)
  const bool later = seen_step_ == step_ && built_ && valid_ && xs_.size() == x.size();
  moved_.clear();
  if (later)
    for (const Body& b : bodies_)
      for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i)
        if (x[i] != xs_[i]) moved_.push_back(i);
  const bool same = later && moved_.empty();
  if (!same) {
    if (later)
      motion_pushed(x0, x, moved_);
    else
      motion(x0, x);
    xs_ = x;
    seen_step_ = step_;
  }
  if (!valid_) rebuild(x0, x);
  if (!budgets_) {
    init_budgets();
    budgets_ = true;
  }
  // The safety pass at the positions the last contact scan of this step saw: that scan
  // kept the pairs it looked at whose bound was within the floor (every other pair's
  // bound, looked at or certified by the budgets, exceeds the contact threshold or was
  // found above the floor), and the budgets were re-split then, so no element is hot.
  if (safety && same && stash_step_ == step_ && valid_) {
    out_ = stash_;
    return;
  }
  stash_step_ = safety ? UINT64_MAX : step_;
  stash_.clear();
  if (++stamp_ == 0) {  // wrapped: no pair may look visited
    std::fill(seen_.begin(), seen_.end(), 0u);
    stamp_ = 1;
  }
  out_.clear();
  out_c_.clear();
  const uint32_t nadj = uint32_t(adjacent_.size());
  auto visit = [&](uint32_t i) {
    if (seen_[i] == stamp_) return;
    seen_[i] = stamp_;
    if (safety && i < nadj) return;  // adjacent pairs are the contact sweep's only
    ++counters_.visited;
    Pair& p = pair_at(i);
    const double thr = safety ? 0.25 * pair_delta(p) : contact_threshold(p);
    double lb = bound(p) - tol(p.K);
    if (lb > thr) return;
    // The contact sweep skips a listed pair whose bound reaches delta_pair: an exact
    // distance helps only below that, and hardly for a pair found in contact lately. So
    // does a watched pair's (its fresh bound, at most every 2 steps, comes from the watch
    // loop below): handing it to the sweep costs a comparison there, a bound here far more.
    const bool worth = safety || (lb < pair_delta(p) && (!p.near || step_ - p.tight >= 8));
    if (p.tight != step_ && worth && (lb = tighten(p, x0, i < nadj) - tol(p.K)) > thr) return;
    if (!safety && i >= nadj && lb <= 0.25 * pair_delta(p)) stash_.push_back({p.a, p.b});
    if (safety) {
      out_.push_back({p.a, p.b});
    } else {
      out_c_.push_back({p.a, p.b, lb});
    }
  };
  // A hot element (or frame pair) gets a fresh share of each of its pairs' present slack,
  // its partners' budgets cut to their share (never below their present S: they stay
  // certified); a pair with none left first gets a fresh bound (once a step), and one with
  // little is watched, its trigger taken from what it has (a fresh bound for it would
  // cost more than the looks its trigger saves; the watch loop gives it one when it fires).
  const size_t nf = frames_.size();
  auto share = [&](uint32_t i, int hot_kind, uint32_t e) {
    Pair& p = pair_at(i);
    const uint32_t A = eframe_[p.a], B = eframe_[p.b];
    const bool two = A != B && nf <= kMatrixFrames;
    const size_t g = two ? size_t(std::min(A, B)) * nf + std::max(A, B) : 0;
    const double thr = contact_threshold(p);
    const double Dg = d_of(A, B, false);
    auto slack_of = [&] { return p.K - thr - tol(p.K) - S1_[p.a] - S1_[p.b] - Dg; };
    if (p.watch) return std::numeric_limits<double>::infinity();  // its own trigger
    double slack = slack_of();
    if (slack < 0.0 && p.tight != step_) {
      tighten(p, x0, i < nadj);
      slack = slack_of();
    }
    if (slack < kWatch * thr) {  // from now on watched (looked at this scan)
      p.watch = true;
      watch_.push_back(watch_entry(i));
      return std::numeric_limits<double>::infinity();
    }
    const double part = slack / (two ? 3 : 2);
    if (hot_kind != 0 || p.a != e) lam_e_[p.a] = std::min(lam_e_[p.a], std::max(S1_[p.a], S1_[p.a] + part));
    if (hot_kind != 0 || p.b != e) lam_e_[p.b] = std::min(lam_e_[p.b], std::max(S1_[p.b], S1_[p.b] + part));
    if (two && hot_kind == 0) lam_g_[g] = std::min(lam_g_[g], std::max(D1_[g], D1_[g] + part));
    // What the pair leaves to the hot side under the others' budgets.
    if (hot_kind == 0) {
      const uint32_t other = p.a == e ? p.b : p.a;
      return p.K - thr - tol(p.K) - lam_e_[other] - (two ? lam_g_[g] : 0.0);
    }
    return p.K - thr - tol(p.K) - lam_e_[p.a] - lam_e_[p.b];
  };
  // Watched pairs: each certified by its trigger or looked at; one looked at whose slack
  // has grown (a fresh bound, tried at most every 2 steps while it is short) rejoins the
  // budgets with a share of it, its elements' and frame pair's budgets cut to that share
  // (never below their present S and D); one that stays watched gets a new trigger.
  {
    size_t w = 0;
    for (size_t k = 0; k < watch_.size(); ++k) {
      const Watch& t = watch_[k];
      if (S1_[t.a] <= t.ta && S1_[t.b] <= t.tb && (t.g == kNoGroup || D1_[t.g] <= t.tg)) {
        watch_[w++] = t;
        continue;
      }
      const uint32_t i = t.i;
      Pair& p = pair_at(i);
      const uint32_t A = eframe_[p.a], B = eframe_[p.b];
      const bool two = A != B && nf <= kMatrixFrames;
      const double thr = contact_threshold(p), Dg = d_of(A, B, false);
      double slack = p.K - thr - tol(p.K) - S1_[p.a] - S1_[p.b] - Dg;
      // The fresh bound before the look, so that the sweep gets what the pair shows now (its
      // trigger may have held it untouched for many steps).
      if (slack < 2 * kWatch * thr && p.tight != step_ && (p.tried == 0 || uint32_t(step_ + 1) - p.tried >= 2)) {
        p.tried = uint32_t(step_ + 1);
        tighten(p, x0, i < nadj);
      }
      visit(i);
      slack = p.K - thr - tol(p.K) - S1_[p.a] - S1_[p.b] - Dg;  // the fresh bound's or the look's
      if (p.extra || !(slack >= 2 * kWatch * thr)) {  // an extra pair is in no budget list
        watch_[w++] = watch_entry(i);
        continue;
      }
      const double part = slack / (two ? 3 : 2);
      lam_e_[p.a] = std::min(lam_e_[p.a], S1_[p.a] + part);
      lam_e_[p.b] = std::min(lam_e_[p.b], S1_[p.b] + part);
      if (two) {
        double& lg = lam_g_[size_t(std::min(A, B)) * nf + std::max(A, B)];
        lg = std::min(lg, D1_[size_t(std::min(A, B)) * nf + std::max(A, B)] + part);
      }
      p.watch = false;
    }
    watch_.resize(w);
  }
  for (uint32_t e = 0; e < elems_.size(); ++e) {
    if (!(S1_[e] > lam_e_[e])) continue;
    double lam = std::numeric_limits<double>::infinity();
    for (uint32_t k = elem_start_[e]; k < elem_start_[e + 1]; ++k) {
      const uint32_t i = elem_pairs_[k];
      visit(i);
      lam = std::min(lam, share(i, 0, e));
    }
    lam_e_[e] = lam;
  }
  if (nf <= kMatrixFrames) {
    for (size_t A = 0; A < nf; ++A)
      for (size_t B = A + 1; B < nf; ++B) {
        const size_t g = A * nf + B;
        if (!(D1_[g] > lam_g_[g])) continue;
        double lam = std::numeric_limits<double>::infinity();
        for (uint32_t k = group_start_[g]; k < group_start_[g + 1]; ++k) {
          const uint32_t i = group_pairs_[k];
          visit(i);
          lam = std::min(lam, share(i, 1, 0));
        }
        lam_g_[g] = lam;
      }
  } else {
    for (uint32_t i : always_) visit(i);
  }
}

const PairCache::CandidateList& PairCache::contact_pairs(const Positions& x0, const Positions& x) {
  scan(x0, x, false);
  counters_.candidates += out_c_.size();
  return out_c_;
}

double PairCache::moved(uint32_t e, const Positions& x) const {
  const Elem& el = elems_[e];
  double m = 0;
  for (uint8_t k = 0; k < el.n; ++k) m = std::max(m, glm::length(x[el.v[k]] - xs_[el.v[k]]));
  return m;
}

const PairCache::PairList& PairCache::uncertified(const Positions& x0, const Positions& x) {
  scan(x0, x, true);
  counters_.uncertified += out_.size();
  return out_;
}

void PairCache::commit() {
  S0_.swap(S1_);
  D0_.swap(D1_);
  sides_ = sides1_;
  for (Frame& f : frames_) {
    f.self = f.self1;
    f.inter = f.inter1;
    f.P0 += glm::length(f.T);
  }
  ++step_;
}

}  // namespace sb::core::physics
