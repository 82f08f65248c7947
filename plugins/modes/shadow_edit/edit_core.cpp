#include "edit_core.h"

#include <algorithm>
#include <cmath>

#include "core/proximity.h"

namespace sb::shadow_edit {
namespace {

double dist(const double* a, const double* b, uint32_t dim) {
  double s = 0;
  for (uint32_t i = 0; i < dim; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

}  // namespace

double falloff(double d, double radius) {
  if (!(radius > 0)) return d <= 0 ? 1.0 : 0.0;
  if (!(d < radius)) return 0.0;
  const double x = d / radius;
  return (1 - x * x) * (1 - x * x);
}

Neighbourhood curve_neighbourhood(const std::vector<double>& pts, uint32_t dim, bool closed, uint32_t grabbed,
                                  double radius) {
  Neighbourhood nb;
  const uint32_t n = dim ? uint32_t(pts.size() / dim) : 0;
  if (grabbed >= n) return nb;
  nb.indices.push_back(grabbed);
  nb.weights.push_back(1.0);
  // Walk both ways along the curve, summing arc length, until the radius (or the other
  // walker, on a closed curve: each point once).
  uint32_t reached = 1;
  for (int dir = -1; dir <= 1; dir += 2) {
    double s = 0;
    uint32_t at = grabbed;
    while (reached < n) {
      uint32_t next;
      if (dir > 0) {
        if (at + 1 >= n && !closed) break;
        next = (at + 1) % n;
      } else {
        if (at == 0 && !closed) break;
        next = (at + n - 1) % n;
      }
      s += dist(&pts[size_t(at) * dim], &pts[size_t(next) * dim], dim);
      const double w = falloff(s, radius);
      if (w <= 0) break;
      if (std::find(nb.indices.begin(), nb.indices.end(), next) != nb.indices.end()) break;
      nb.indices.push_back(next);
      nb.weights.push_back(w);
      ++reached;
      at = next;
    }
  }
  return nb;
}

std::vector<std::vector<uint32_t>> vertex_neighbours(uint32_t vertex_count, const std::vector<uint32_t>& triangles) {
  std::vector<std::vector<uint32_t>> adj(vertex_count);
  for (size_t f = 0; f + 2 < triangles.size(); f += 3)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = triangles[f + k], b = triangles[f + (k + 1) % 3];
      if (a >= vertex_count || b >= vertex_count) continue;
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
  for (auto& v : adj) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  return adj;
}

Neighbourhood surface_neighbourhood(const std::vector<std::vector<uint32_t>>& adjacency, uint32_t grabbed,
                                    uint32_t rings) {
  Neighbourhood nb;
  if (grabbed >= adjacency.size()) return nb;
  std::vector<uint32_t> ring_of(adjacency.size(), UINT32_MAX);
  ring_of[grabbed] = 0;
  nb.indices.push_back(grabbed);
  nb.weights.push_back(1.0);
  for (size_t head = 0; head < nb.indices.size(); ++head) {  // breadth first: ring by ring
    const uint32_t v = nb.indices[head];
    if (ring_of[v] >= rings) continue;
    for (uint32_t u : adjacency[v]) {
      if (ring_of[u] != UINT32_MAX) continue;
      ring_of[u] = ring_of[v] + 1;
      nb.indices.push_back(u);
      nb.weights.push_back(falloff(ring_of[u], rings + 1.0));
    }
  }
  return nb;
}

// [SECTION] Curves

CurveEditor::CurveEditor(uint32_t dim, bool closed, std::vector<double> points, double bead_radius)
    : dim_(dim), closed_(closed), points_(std::move(points)), bead_radius_(bead_radius) {}

bool CurveEditor::drag(uint32_t grabbed, const double* delta, double radius, bool preserve_type) {
  const Neighbourhood nb = curve_neighbourhood(points_, dim_, closed_, grabbed, radius);
  if (nb.indices.empty()) return false;
  for (uint32_t i = 0; i < dim_; ++i)
    if (!std::isfinite(delta[i])) return false;
  trial_ = points_;
  for (size_t k = 0; k < nb.indices.size(); ++k)
    for (uint32_t i = 0; i < dim_; ++i) trial_[size_t(nb.indices[k]) * dim_ + i] += nb.weights[k] * delta[i];
  if (preserve_type) {
    const uint32_t n = uint32_t(points_.size() / dim_);
    if (!no_passage_.check(dim_, closed_, n, points_.data(), trial_.data(), nb.indices, bead_radius_, false).allowed) {
      ++refused_;
      return false;
    }
  }
  points_.swap(trial_);
  return true;
}

// [SECTION] Surfaces

SurfaceEditor::SurfaceEditor(std::vector<double> positions4, std::vector<uint32_t> triangles, double gap)
    : pos_(std::move(positions4)), tri_(std::move(triangles)), gap_(gap) {
  const uint32_t nv = uint32_t(pos_.size() / 4);
  adj_ = vertex_neighbours(nv, tri_);
  vertex_tris_.resize(nv);
  for (uint32_t f = 0; f < tri_.size() / 3; ++f)
    for (int k = 0; k < 3; ++k)
      if (tri_[3 * f + k] < nv) vertex_tris_[tri_[3 * f + k]].push_back(f);
  mark_.assign(tri_.size() / 3, 0);
}

bool SurfaceEditor::drag(uint32_t grabbed, const double* delta4, uint32_t rings, bool preserve_embedding) {
  const Neighbourhood nb = surface_neighbourhood(adj_, grabbed, rings);
  if (nb.indices.empty()) return false;
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(delta4[i])) return false;
  trial_ = pos_;
  for (size_t k = 0; k < nb.indices.size(); ++k)
    for (int i = 0; i < 4; ++i) trial_[size_t(nb.indices[k]) * 4 + i] += nb.weights[k] * delta4[i];
  if (preserve_embedding && !allowed(trial_, nb)) {
    ++refused_;
    return false;
  }
  pos_.swap(trial_);
  return true;
}

bool SurfaceEditor::allowed(const std::vector<double>& after, const Neighbourhood& nb) {
  const uint32_t nf = uint32_t(tri_.size() / 3);
  if (++stamp_ == 0) std::fill(mark_.begin(), mark_.end(), 0), stamp_ = 1;
  // The moved triangles, and how far each of their points moves at most.
  std::vector<uint32_t> moved;
  for (uint32_t v : nb.indices)
    for (uint32_t f : vertex_tris_[v])
      if (mark_[f] != stamp_) mark_[f] = stamp_, moved.push_back(f);
  const double* B = pos_.data();
  const double* A = after.data();
  auto vmove = [&](uint32_t v) { return dist(B + 4 * size_t(v), A + 4 * size_t(v), 4); };
  auto tmove = [&](uint32_t f) {
    return std::max(vmove(tri_[3 * f]), std::max(vmove(tri_[3 * f + 1]), vmove(tri_[3 * f + 2])));
  };
  double max_move = 0, diam = 0;
  std::vector<double> centres(size_t(nf) * 4);
  for (uint32_t f = 0; f < nf; ++f) {
    const double* p[3] = {B + 4 * size_t(tri_[3 * f]), B + 4 * size_t(tri_[3 * f + 1]), B + 4 * size_t(tri_[3 * f + 2])};
    for (int i = 0; i < 4; ++i) centres[4 * size_t(f) + i] = (p[0][i] + p[1][i] + p[2][i]) / 3;
    diam = std::max(diam, std::max(dist(p[0], p[1], 4), std::max(dist(p[1], p[2], 4), dist(p[0], p[2], 4))));
  }
  for (uint32_t f : moved) max_move = std::max(max_move, tmove(f));
  // Centres of triangles within gap + 2 M of each other lie within that plus two diameters.
  core::HashGrid grid;
  grid.build(centres.data(), nf, 4, gap_ + 2 * max_move + 2 * diam);
  auto share = [&](uint32_t a, uint32_t b) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (tri_[3 * a + i] == tri_[3 * b + j]) return true;
    return false;
  };
  auto tri = [&](const double* P, uint32_t f, int k) { return P + 4 * size_t(tri_[3 * f + k]); };
  bool ok = true;
  for (uint32_t a : moved) {
    if (!ok) break;
    const double ma = tmove(a);
    grid.near(&centres[4 * size_t(a)], [&](uint32_t b) {
      if (!ok || b == a || share(a, b) || (mark_[b] == stamp_ && b < a)) return;
      const double m = ma + (mark_[b] == stamp_ ? tmove(b) : 0.0);
      ++pairs_tested_;
      const double d0 = core::triangle_triangle_distance(tri(B, a, 0), tri(B, a, 1), tri(B, a, 2), tri(B, b, 0),
                                                         tri(B, b, 1), tri(B, b, 2), 4);
      if (!(d0 < gap_ + m)) return;
      const double d1 = core::triangle_triangle_distance(tri(A, a, 0), tri(A, a, 1), tri(A, a, 2), tri(A, b, 0),
                                                         tri(A, b, 1), tri(A, b, 2), 4);
      if (!(d0 + d1 > m) || !(d1 >= gap_ || d1 >= d0)) ok = false;
    });
  }
  return ok;
}

}  // namespace sb::shadow_edit
