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

namespace {

// Into nb, reusing its storage.
void curve_neighbourhood_into(const std::vector<double>& pts, uint32_t dim, bool closed, uint32_t grabbed,
                              double radius, Neighbourhood* nb) {
  nb->indices.clear();
  nb->weights.clear();
  const uint32_t n = dim ? uint32_t(pts.size() / dim) : 0;
  if (grabbed >= n) return;
  nb->indices.push_back(grabbed);
  nb->weights.push_back(1.0);
  // Walk both ways along the curve, summing arc length, until the radius (or, on a closed
  // curve, until every point is taken: the walkers then meet, so each point comes once).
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
      nb->indices.push_back(next);
      nb->weights.push_back(w);
      ++reached;
      at = next;
    }
  }
}

// Into nb, reusing its storage; ring_of: one entry per vertex, all UINT32_MAX on entry
// and on return.
void surface_neighbourhood_into(const std::vector<std::vector<uint32_t>>& adjacency, uint32_t grabbed,
                                uint32_t rings, std::vector<uint32_t>* ring_of, Neighbourhood* nb) {
  nb->indices.clear();
  nb->weights.clear();
  if (grabbed >= adjacency.size()) return;
  std::vector<uint32_t>& ring = *ring_of;
  ring[grabbed] = 0;
  nb->indices.push_back(grabbed);
  nb->weights.push_back(1.0);
  for (size_t head = 0; head < nb->indices.size(); ++head) {  // breadth first: ring by ring
    const uint32_t v = nb->indices[head];
    if (ring[v] >= rings) continue;
    for (uint32_t u : adjacency[v]) {
      if (ring[u] != UINT32_MAX) continue;
      ring[u] = ring[v] + 1;
      nb->indices.push_back(u);
      nb->weights.push_back(falloff(ring[u], rings + 1.0));
    }
  }
  for (uint32_t v : nb->indices) ring[v] = UINT32_MAX;
}

}  // namespace

Neighbourhood curve_neighbourhood(const std::vector<double>& pts, uint32_t dim, bool closed, uint32_t grabbed,
                                  double radius) {
  Neighbourhood nb;
  curve_neighbourhood_into(pts, dim, closed, grabbed, radius, &nb);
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
  std::vector<uint32_t> ring_of(adjacency.size(), UINT32_MAX);
  surface_neighbourhood_into(adjacency, grabbed, rings, &ring_of, &nb);
  return nb;
}

// [SECTION] Curves

CurveEditor::CurveEditor(uint32_t dim, bool closed, std::vector<double> points, double bead_radius)
    : dim_(dim), closed_(closed), bead_radius_(bead_radius) {
  chain_.reset(dim, closed, std::move(points), bead_radius);
}

bool CurveEditor::drag(uint32_t grabbed, const double* delta, double radius, bool preserve_type) {
  curve_neighbourhood_into(chain_.points(), dim_, closed_, grabbed, radius, &nb_);
  if (nb_.indices.empty()) return false;
  for (uint32_t i = 0; i < dim_; ++i)
    if (!std::isfinite(delta[i])) return false;
  const std::vector<double>& p = chain_.points();
  moved_to_.resize(nb_.indices.size() * dim_);
  for (size_t k = 0; k < nb_.indices.size(); ++k)
    for (uint32_t i = 0; i < dim_; ++i)
      moved_to_[k * dim_ + i] = p[size_t(nb_.indices[k]) * dim_ + i] + nb_.weights[k] * delta[i];
  if (!chain_.move(nb_.indices.data(), uint32_t(nb_.indices.size()), moved_to_.data(), preserve_type).allowed) {
    ++refused_;
    return false;
  }
  return true;
}

// [SECTION] Surfaces

SurfaceEditor::SurfaceEditor(std::vector<double> positions4, std::vector<uint32_t> triangles, double gap)
    : pos_(std::move(positions4)), tri_(std::move(triangles)), gap_(gap) {
  const uint32_t nv = uint32_t(pos_.size() / 4), nf = uint32_t(tri_.size() / 3);
  valid_ = pos_.size() % 4 == 0 && tri_.size() % 3 == 0 && std::isfinite(gap);
  for (double x : pos_) valid_ = valid_ && std::isfinite(x);
  for (uint32_t v : tri_) valid_ = valid_ && v < nv;
  trial_ = pos_;
  adj_ = vertex_neighbours(nv, tri_);
  vertex_tris_.resize(nv);
  for (uint32_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (tri_[3 * f + k] < nv) vertex_tris_[tri_[3 * f + k]].push_back(f);
  ring_of_.assign(nv, UINT32_MAX);
  mark_.assign(nf, 0);
  tmove_.assign(nf, 0.0);
  if (!valid_) return;
  centres_.resize(size_t(nf) * 4);
  rad_.resize(nf);
  for (uint32_t f = 0; f < nf; ++f) update_triangle(f);
}

void SurfaceEditor::update_triangle(uint32_t f) {
  const double* p[3] = {&pos_[4 * size_t(tri_[3 * f])], &pos_[4 * size_t(tri_[3 * f + 1])],
                        &pos_[4 * size_t(tri_[3 * f + 2])]};
  double* c = &centres_[4 * size_t(f)];
  for (int i = 0; i < 4; ++i) c[i] = (p[0][i] + p[1][i] + p[2][i]) / 3;
  rad_[f] = std::max(dist(c, p[0], 4), std::max(dist(c, p[1], 4), dist(c, p[2], 4)));
  max_rad_ = std::max(max_rad_, rad_[f]);
}

bool SurfaceEditor::drag(uint32_t grabbed, const double* delta4, uint32_t rings, bool preserve_embedding) {
  if (grabbed >= adj_.size()) return false;
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(delta4[i])) return false;
  surface_neighbourhood_into(adj_, grabbed, rings, &ring_of_, &nb_);
  for (size_t k = 0; k < nb_.indices.size(); ++k)
    for (int i = 0; i < 4; ++i) trial_[size_t(nb_.indices[k]) * 4 + i] += nb_.weights[k] * delta4[i];
  if (preserve_embedding && !allowed()) {
    for (uint32_t v : nb_.indices) std::copy_n(&pos_[size_t(v) * 4], 4, &trial_[size_t(v) * 4]);
    ++refused_;
    return false;
  }
  for (uint32_t v : nb_.indices) std::copy_n(&trial_[size_t(v) * 4], 4, &pos_[size_t(v) * 4]);
  if (!valid_) return true;
  // The moved triangles' centroids, and how far they now are from where the grid has them.
  if (++stamp_ == 0) std::fill(mark_.begin(), mark_.end(), 0), stamp_ = 1;
  for (uint32_t v : nb_.indices)
    for (uint32_t f : vertex_tris_[v]) {
      if (mark_[f] == stamp_) continue;
      mark_[f] = stamp_;
      update_triangle(f);
      if (grid_valid_) drift_ = std::max(drift_, dist(&centres_[4 * size_t(f)], &built_centres_[4 * size_t(f)], 4));
    }
  return true;
}

bool SurfaceEditor::allowed() {
  if (!valid_) return false;
  const uint32_t nf = uint32_t(tri_.size() / 3);
  if (++stamp_ == 0) std::fill(mark_.begin(), mark_.end(), 0), stamp_ = 1;
  const double* B = pos_.data();
  const double* A = trial_.data();
  auto vmove = [&](uint32_t v) { return dist(B + 4 * size_t(v), A + 4 * size_t(v), 4); };
  // The moved triangles, and how far each of their points moves at most.
  moved_.clear();
  double max_move = 0;
  for (uint32_t v : nb_.indices)
    for (uint32_t f : vertex_tris_[v]) {
      if (mark_[f] == stamp_) continue;
      mark_[f] = stamp_;
      moved_.push_back(f);
      tmove_[f] = std::max(vmove(tri_[3 * f]), std::max(vmove(tri_[3 * f + 1]), vmove(tri_[3 * f + 2])));
      max_move = std::max(max_move, tmove_[f]);
    }
  // A candidate pair has d0 < gap + M_a + M_b, so its centroids are within `need`.
  double need = gap_ + 2 * max_move + 2 * max_rad_;
  if (!(need < INFINITY)) return false;  // a move out of range of doubles
  // Rebuilt when the drag needs more than the cells leave, or (now and then) when they are
  // far coarser than it needs, after a large drag.
  ++drags_since_build_;
  if (!grid_valid_ || !(need + drift_ <= grid_cell_) || (grid_cell_ > 8 * need && drags_since_build_ >= 16)) {
    // Rebuild with room to spare: later drags of this size drift as far again first.
    max_rad_ = 0;
    for (uint32_t f = 0; f < nf; ++f) max_rad_ = std::max(max_rad_, rad_[f]);
    need = gap_ + 2 * max_move + 2 * max_rad_;
    grid_cell_ = 2 * need;
    grid_.build(centres_.data(), nf, 4, grid_cell_);
    built_centres_ = centres_;
    drift_ = 0;
    grid_valid_ = true;
    drags_since_build_ = 0;
    ++grid_builds_;
  }
  auto share = [&](uint32_t a, uint32_t b) {
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (tri_[3 * a + i] == tri_[3 * b + j]) return true;
    return false;
  };
  auto tri = [&](const double* P, uint32_t f, int k) { return P + 4 * size_t(tri_[3 * f + k]); };
  // A lower bound on the distance of triangles a and b of P: their projections on the
  // line from centroid ca to cb lie apart by this much, less a margin for rounding.
  auto separation = [&](const double* P, uint32_t a, uint32_t b, const double* ca, const double* cb) {
    double u[4], len = 0;
    for (int i = 0; i < 4; ++i) u[i] = cb[i] - ca[i], len += u[i] * u[i];
    len = std::sqrt(len);
    if (!(len > 0)) return 0.0;
    double hi_a = -INFINITY, lo_b = INFINITY, scale = 0;
    double box_lo_a[4], box_hi_a[4], box_lo_b[4], box_hi_b[4];
    for (int k = 0; k < 3; ++k) {
      const double* x = tri(P, a, k);
      const double* y = tri(P, b, k);
      double px = 0, py = 0;
      for (int i = 0; i < 4; ++i) {
        px += u[i] * x[i], py += u[i] * y[i], scale += std::abs(u[i] * x[i]) + std::abs(u[i] * y[i]);
        box_lo_a[i] = k ? std::min(box_lo_a[i], x[i]) : x[i], box_hi_a[i] = k ? std::max(box_hi_a[i], x[i]) : x[i];
        box_lo_b[i] = k ? std::min(box_lo_b[i], y[i]) : y[i], box_hi_b[i] = k ? std::max(box_hi_b[i], y[i]) : y[i];
      }
      hi_a = std::max(hi_a, px), lo_b = std::min(lo_b, py);
    }
    // ... or the distance of their 4D boxes, whichever is larger.
    double box2 = 0, box_scale = 0;
    for (int i = 0; i < 4; ++i) {
      const double g = std::max(box_lo_b[i] - box_hi_a[i], box_lo_a[i] - box_hi_b[i]);
      if (g > 0) box2 += g * g;
      box_scale = std::max({box_scale, std::abs(box_lo_a[i]), std::abs(box_hi_a[i]), std::abs(box_lo_b[i]), std::abs(box_hi_b[i])});
    }
    return std::max((lo_b - hi_a - 1e-12 * scale) / len, std::sqrt(box2) - 1e-12 * box_scale);
  };
  bool ok = true;
  // A candidate b of a is at most drift_ from where the grid has it: within the cell of
  // a's centroid, so near() reports it.
  for (uint32_t a : moved_) {
    if (!ok) break;
    const double ma = tmove_[a];
    const double* ca = &centres_[4 * size_t(a)];
    grid_.near(ca, [&](uint32_t b) {
      if (!ok || b == a || (mark_[b] == stamp_ && b < a) || share(a, b)) return;
      const double m = ma + (mark_[b] == stamp_ ? tmove_[b] : 0.0);
      // Bounding spheres first (with a margin for rounding).
      const double bound = (gap_ + m + rad_[a] + rad_[b]) * (1 + 1e-12);
      const double* cb = &centres_[4 * size_t(b)];
      if (!(dist(ca, cb, 4) < bound)) return;
      // Then the gap between their shadows on the line of the centroids (projection to a
      // line shortens no distance), the same limit.
      if (separation(B, a, b, ca, cb) >= (gap_ + m) * (1 + 1e-12)) return;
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
