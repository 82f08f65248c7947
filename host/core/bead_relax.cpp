#include "bead_relax.h"

#include <algorithm>
#include <cmath>

#include "proximity.h"

namespace sb::core {
namespace {

constexpr uint32_t kMaxDim = 16;

// [SECTION] A hash grid over the first three coordinates
// Projection to (x, y, z) shortens no distance, so cells of a 3D grid bound neighbours in
// any dimension; dims below 3 are padded with zeros.

struct Cell { int64_t x, y, z; };

Cell cell_of(const double* p, uint32_t dim, double size) {
  auto c = [&](uint32_t i) { return i < dim ? int64_t(std::floor(p[i] / size)) : 0; };
  return {c(0), c(1), c(2)};
}

uint32_t bucket_of(const Cell& c, uint32_t mask) {
  uint64_t h = uint64_t(c.x) * 0x9E3779B97F4A7C15ull ^ uint64_t(c.y) * 0xC2B2AE3D27D4EB4Full ^
               uint64_t(c.z) * 0x165667B19E3779F9ull;
  h ^= h >> 29;
  return uint32_t(h) & mask;
}

// Counting sort of items into buckets: items of bucket k are items[start[k] .. start[k+1]).
void fill_buckets(const std::vector<uint32_t>& bucket, uint32_t buckets, std::vector<uint32_t>* start,
                  std::vector<uint32_t>* items) {
  start->assign(buckets + 1, 0);
  for (uint32_t b : bucket) ++(*start)[b + 1];
  for (uint32_t k = 0; k < buckets; ++k) (*start)[k + 1] += (*start)[k];
  items->resize(bucket.size());
  std::vector<uint32_t>& fill = *start;  // advance the starts, then shift them back
  for (uint32_t i = 0; i < bucket.size(); ++i) (*items)[fill[bucket[i]]++] = i;
  for (uint32_t k = buckets; k > 0; --k) fill[k] = fill[k - 1];
  fill[0] = 0;
}

uint32_t table_size(uint32_t n) {
  uint32_t t = 16;
  while (t < 2 * n) t *= 2;
  return t;
}

// The distinct buckets of the 27 cells around c, into out (returns how many).
uint32_t neighbour_buckets(const Cell& c, uint32_t mask, uint32_t* out) {
  uint32_t k = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) out[k++] = bucket_of({c.x + dx, c.y + dy, c.z + dz}, mask);
  std::sort(out, out + k);
  return uint32_t(std::unique(out, out + k) - out);
}

double dist(const double* a, const double* b, uint32_t dim) {
  double s = 0;
  for (uint32_t i = 0; i < dim; ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

uint32_t segment_count(uint32_t n, bool closed) { return closed ? n : (n ? n - 1 : 0); }

bool segments_adjacent(uint32_t a, uint32_t b, uint32_t count, bool closed) {
  const uint32_t d = a > b ? a - b : b - a;
  return d <= 1 || (closed && d == count - 1);
}

bool beads_adjacent(uint32_t i, uint32_t j, uint32_t n, bool closed) {
  const uint32_t d = i > j ? i - j : j - i;
  return d <= 1 || (closed && d == n - 1);
}

double mean_segment_length(const BeadChain& c) {
  const uint32_t n = c.size(), segs = segment_count(n, c.closed);
  double s = 0;
  for (uint32_t k = 0; k < segs; ++k) s += dist(&c.points[k * c.dim], &c.points[((k + 1) % n) * c.dim], c.dim);
  return segs ? s / segs : 0;
}

BeadParams resolved(const BeadChain& c, BeadParams p) {
  if (!(p.rest_length > 0)) p.rest_length = mean_segment_length(c);
  if (!(p.cutoff > 0)) p.cutoff = 3 * p.rest_length;
  if (!(p.d_max > 0)) p.d_max = p.rest_length / 10;
  if (!(p.bead_radius > 0)) p.bead_radius = p.rest_length / 2;
  return p;
}

// [SECTION] Energy and its gradient

// The spring and bending terms (local) and the repulsion through a grid of cutoff cells.
BeadEnergy energy_and_gradient(uint32_t dim, bool closed, uint32_t n, const double* pts, const BeadParams& p,
                               double* grad, std::vector<uint32_t>* keys, std::vector<uint32_t>* start,
                               std::vector<uint32_t>* items) {
  BeadEnergy e;
  if (grad) std::fill(grad, grad + size_t(n) * dim, 0.0);
  const uint32_t segs = segment_count(n, closed);
  auto P = [&](uint32_t i) { return pts + size_t(i % n) * dim; };
  const double L = p.rest_length, ka = p.attraction / (L * L), kr = p.repulsion * L * L;
  // Springs: K_a ((|e| - L) / L)^2.
  for (uint32_t k = 0; k < segs; ++k) {
    const double* a = P(k);
    const double* b = P(k + 1);
    const double len = dist(a, b, dim);
    const double x = len - p.rest_length;
    e.spring += ka * x * x;
    if (grad && len > 0) {
      const double g = 2 * ka * x / len;
      for (uint32_t i = 0; i < dim; ++i) {
        grad[size_t((k + 1) % n) * dim + i] += g * (b[i] - a[i]);
        grad[size_t(k) * dim + i] -= g * (b[i] - a[i]);
      }
    }
  }
  // Bending: K_b (1 - cos theta) at each bead with two segments.
  for (uint32_t j = closed ? 0 : 1; j < (closed ? n : n - 1); ++j) {
    const double* a = P(j + n - 1);
    const double* b = P(j);
    const double* c = P(j + 1);
    double u[kMaxDim], v[kMaxDim], uu = 0, vv = 0, uv = 0;
    for (uint32_t i = 0; i < dim; ++i) {
      u[i] = b[i] - a[i], v[i] = c[i] - b[i];
      uu += u[i] * u[i], vv += v[i] * v[i], uv += u[i] * v[i];
    }
    if (!(uu > 0 && vv > 0)) continue;
    const double lu = std::sqrt(uu), lv = std::sqrt(vv), cs = uv / (lu * lv);
    e.bending += p.bending * (1 - cs);
    if (!grad) continue;
    for (uint32_t i = 0; i < dim; ++i) {
      const double du = -p.bending * (v[i] / (lu * lv) - cs * u[i] / uu);  // dE/du
      const double dv = -p.bending * (u[i] / (lu * lv) - cs * v[i] / vv);  // dE/dv
      grad[size_t((j + n - 1) % n) * dim + i] -= du;
      grad[size_t(j) * dim + i] += du - dv;
      grad[size_t((j + 1) % n) * dim + i] += dv;
    }
  }
  // Repulsion: K_r (L/d - L/c)^2 for non-neighbours closer than c.
  if (p.repulsion > 0) {
    const double c = p.cutoff;
    const uint32_t tsize = table_size(n), mask = tsize - 1;
    std::vector<uint32_t>& bucket = *items;
    keys->resize(n);
    for (uint32_t i = 0; i < n; ++i) (*keys)[i] = bucket_of(cell_of(P(i), dim, c), mask);
    fill_buckets(*keys, tsize, start, &bucket);
    uint32_t near[27];
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t m = neighbour_buckets(cell_of(P(i), dim, c), mask, near);
      for (uint32_t q = 0; q < m; ++q) {
        for (uint32_t k = (*start)[near[q]]; k < (*start)[near[q] + 1]; ++k) {
          const uint32_t j = bucket[k];
          if (j <= i || beads_adjacent(i, j, n, closed)) continue;
          const double d = dist(P(i), P(j), dim);
          if (!(d < c) || !(d > 0)) continue;
          const double x = 1 / d - 1 / c;
          e.repulsion += kr * x * x;
          if (!grad) continue;
          const double g = kr * 2 * x * (-1 / (d * d)) / d;  // dE/dd / d
          for (uint32_t t = 0; t < dim; ++t) {
            const double diff = P(i)[t] - P(j)[t];
            grad[size_t(i) * dim + t] += g * diff;
            grad[size_t(j) * dim + t] -= g * diff;
          }
        }
      }
    }
  }
  return e;
}

}  // namespace

void HashGrid::build(const double* centres, uint32_t n, uint32_t dim, double cell) {
  dim_ = dim;
  cell_ = cell > 0 && std::isfinite(cell) ? cell : 1;
  const uint32_t t = table_size(n);
  mask_ = t - 1;
  keys_.resize(n);
  for (uint32_t i = 0; i < n; ++i) keys_[i] = bucket_of(cell_of(centres + size_t(i) * dim, dim, cell_), mask_);
  fill_buckets(keys_, t, &start_, &items_);
}

uint32_t HashGrid::around(const double* p, uint32_t* buckets) const {
  if (start_.empty()) return 0;
  return neighbour_buckets(cell_of(p, dim_, cell_), mask_, buckets);
}

BeadEnergy bead_energy(const BeadChain& chain, const BeadParams& params) {
  const uint32_t n = chain.size();
  if (chain.dim < 2 || chain.dim > kMaxDim || n < 3) return {};
  const BeadParams p = resolved(chain, params);
  if (!(p.rest_length > 0) || !std::isfinite(p.rest_length)) return {};
  std::vector<uint32_t> keys, start, items;
  return energy_and_gradient(chain.dim, chain.closed, n, chain.points.data(), p, nullptr,
                             &keys, &start, &items);
}

double min_nonadjacent_distance(const BeadChain& chain) {
  const uint32_t n = chain.size(), segs = segment_count(n, chain.closed), dim = chain.dim;
  double best = INFINITY;
  auto P = [&](uint32_t i) { return &chain.points[size_t(i % n) * dim]; };
  for (uint32_t a = 0; a < segs; ++a)
    for (uint32_t b = a + 1; b < segs; ++b) {
      if (segments_adjacent(a, b, segs, chain.closed)) continue;
      best = std::min(best, closest_points_segment_segment(P(a), P(a + 1), P(b), P(b + 1), dim).distance);
    }
  return best;
}

// [SECTION] No passage

NoPassage::Report NoPassage::check(uint32_t dim, bool closed, uint32_t n, const double* before, double* after,
                                   const std::vector<uint32_t>& moved, double bead_radius, bool freeze) {
  Report r;
  const uint32_t segs = segment_count(n, closed);
  if (moved.empty() || segs < 2 || dim == 0 || dim > kMaxDim) return r;
  auto B = [&](uint32_t i) { return before + size_t(i % n) * dim; };
  auto A = [&](uint32_t i) { return after + size_t(i % n) * dim; };
  auto bead_move = [&](uint32_t i) { return dist(B(i), A(i), dim); };
  // The segments touching a moved bead, and how far each of their points moves at most.
  seg_mark_.assign(segs, 0);
  seg_move_.assign(segs, 0.0);
  moved_segs_.clear();
  double max_move = 0;
  for (uint32_t i : moved) {
    if (i >= n) continue;
    const uint32_t around[2] = {closed ? (i + n - 1) % n : (i ? i - 1 : UINT32_MAX), i < segs ? i : UINT32_MAX};
    for (uint32_t s : around) {
      if (s == UINT32_MAX || seg_mark_[s]) continue;
      seg_mark_[s] = 1;
      moved_segs_.push_back(s);
    }
  }
  for (uint32_t s : moved_segs_) {
    seg_move_[s] = std::max(bead_move(s), bead_move(s + 1));
    max_move = std::max(max_move, seg_move_[s]);
  }
  // Candidates: pairs with a moved segment whose distance before is under radius + M;
  // every other pair ends at least radius apart and cannot pass (see the header).
  double max_len = 0;
  for (uint32_t s = 0; s < segs; ++s) max_len = std::max(max_len, dist(B(s), B(s + 1), dim));
  const double reach = bead_radius + 2 * max_move;
  const double cell = std::max(reach + max_len, 1e-300);
  const uint32_t tsize = table_size(segs), mask = tsize - 1;
  std::vector<uint32_t>& bucket = seg_cell_;
  bucket.resize(segs);
  auto mid_cell = [&](uint32_t s) {
    double m[kMaxDim];
    for (uint32_t i = 0; i < dim; ++i) m[i] = 0.5 * (B(s)[i] + B(s + 1)[i]);
    return cell_of(m, dim, cell);
  };
  for (uint32_t s = 0; s < segs; ++s) bucket[s] = bucket_of(mid_cell(s), mask);
  fill_buckets(bucket, tsize, &cell_start_, &cell_items_);
  pairs_.clear();
  uint32_t near[27];
  for (uint32_t a : moved_segs_) {
    const uint32_t m = neighbour_buckets(mid_cell(a), mask, near);
    for (uint32_t q = 0; q < m; ++q)
      for (uint32_t k = cell_start_[near[q]]; k < cell_start_[near[q] + 1]; ++k) {
        const uint32_t b = cell_items_[k];
        if (b == a || segments_adjacent(a, b, segs, closed) || (seg_mark_[b] && b < a)) continue;
        const double limit = bead_radius + seg_move_[a] + seg_move_[b];
        // Bounding spheres first: midpoints apart by more than the half lengths and the limit.
        double mid = 0;
        for (uint32_t t = 0; t < dim; ++t) {
          const double x = 0.5 * (B(a)[t] + B(a + 1)[t] - B(b)[t] - B(b + 1)[t]);
          mid += x * x;
        }
        const double bound = limit + 0.5 * (dist(B(a), B(a + 1), dim) + dist(B(b), B(b + 1), dim));
        if (mid >= bound * bound) continue;
        const double d0 = closest_points_segment_segment(B(a), B(a + 1), B(b), B(b + 1), dim).distance;
        ++r.pairs_checked;
        if (d0 < limit) pairs_.push_back({a, b, d0});
      }
  }
  // Check; when freezing, reset the beads of each offending pair and check again (the
  // moves only shrink, so no pair outside the candidates can start to fail).
  for (;;) {
    bool failed = false;
    for (const Pair& pr : pairs_) {
      const double m = std::max(bead_move(pr.a), bead_move(pr.a + 1)) + std::max(bead_move(pr.b), bead_move(pr.b + 1));
      const double d1 = closest_points_segment_segment(A(pr.a), A(pr.a + 1), A(pr.b), A(pr.b + 1), dim).distance;
      ++r.pairs_checked;
      const bool passes_nothing = pr.d0 + d1 > m || m == 0;
      const bool keeps_radius = d1 >= bead_radius || d1 >= pr.d0;
      if (passes_nothing && keeps_radius) continue;
      if (!failed && r.allowed) r.segment_a = pr.a, r.segment_b = pr.b, r.distance_after = d1;
      failed = true;
      if (!freeze) {
        r.allowed = false;
        return r;
      }
      const uint32_t beads[4] = {pr.a % n, (pr.a + 1) % n, pr.b % n, (pr.b + 1) % n};
      for (uint32_t i : beads) {
        if (bead_move(i) == 0) continue;
        for (uint32_t t = 0; t < dim; ++t) after[size_t(i) * dim + t] = before[size_t(i) * dim + t];
        ++r.frozen;
      }
    }
    if (!failed) return r;
  }
}

// [SECTION] Relaxation

BeadRelaxer::BeadRelaxer(BeadChain chain, const BeadParams& params) : chain_(std::move(chain)) {
  const uint32_t dim = chain_.dim;
  const uint32_t n = chain_.size();
  if (dim < 2 || dim > kMaxDim) error_ = "the dimension must be 2 to 16, not " + std::to_string(dim);
  else if (chain_.points.size() % dim) error_ = "the coordinates are not a whole number of points";
  else if (n < (chain_.closed ? 4u : 3u)) error_ = "too few beads (" + std::to_string(n) + ")";
  for (size_t k = 0; error_.empty() && k < chain_.points.size(); ++k)
    if (!std::isfinite(chain_.points[k])) error_ = "coordinate " + std::to_string(k) + " is not finite";
  for (uint32_t k = 0; error_.empty() && k < segment_count(n, chain_.closed); ++k)
    if (!(dist(&chain_.points[size_t(k) * dim], &chain_.points[size_t((k + 1) % n) * dim], dim) > 0))
      error_ = "beads " + std::to_string(k) + " and " + std::to_string((k + 1) % n) + " coincide";
  const double vals[] = {params.repulsion, params.attraction, params.bending, params.rest_length,
                         params.cutoff,    params.d_max,      params.bead_radius};
  for (double v : vals)
    if (error_.empty() && !(std::isfinite(v) && v >= 0)) error_ = "a parameter is negative or not finite";
  if (!error_.empty()) return;
  params_ = resolved(chain_, params);
  all_beads_.resize(n);
  for (uint32_t i = 0; i < n; ++i) all_beads_[i] = i;
  grad_.resize(chain_.points.size());
  energy_ = evaluate(chain_.points, &grad_);
}

BeadEnergy BeadRelaxer::evaluate(const std::vector<double>& pts, std::vector<double>* grad) {
  return energy_and_gradient(chain_.dim, chain_.closed, chain_.size(), pts.data(), params_, grad->data(),
                             &cell_keys_, &cell_start_, &cell_items_);
}

BeadRelaxer::Step BeadRelaxer::step() {
  Step s;
  s.energy = energy_.total();
  if (!error_.empty()) return s;
  const uint32_t dim = chain_.dim, n = chain_.size();
  double gmax = 0;
  for (uint32_t i = 0; i < n; ++i) {
    double g2 = 0;
    for (uint32_t t = 0; t < dim; ++t) g2 += grad_[size_t(i) * dim + t] * grad_[size_t(i) * dim + t];
    gmax = std::max(gmax, std::sqrt(g2));
  }
  if (!(gmax > 0)) return s;  // at rest
  if (!(h_ > 0)) h_ = params_.d_max / gmax;
  // The overdamped step: move along the force, each bead at most d_max.
  trial_ = chain_.points;
  for (uint32_t i = 0; i < n; ++i) {
    double g2 = 0;
    for (uint32_t t = 0; t < dim; ++t) g2 += grad_[size_t(i) * dim + t] * grad_[size_t(i) * dim + t];
    const double len = h_ * std::sqrt(g2);
    const double k = len > params_.d_max ? params_.d_max / len : 1.0;
    for (uint32_t t = 0; t < dim; ++t) trial_[size_t(i) * dim + t] -= k * h_ * grad_[size_t(i) * dim + t];
  }
  const NoPassage::Report rep =
      no_passage_.check(dim, chain_.closed, n, chain_.points.data(), trial_.data(), all_beads_, params_.bead_radius, true);
  s.stuck = rep.frozen;
  trial_grad_.resize(grad_.size());
  const BeadEnergy e = evaluate(trial_, &trial_grad_);
  if (!(e.total() <= energy_.total())) {
    h_ *= 0.5;
    return s;
  }
  for (uint32_t i = 0; i < n; ++i) s.max_move = std::max(s.max_move, dist(&trial_[size_t(i) * dim], &chain_.points[size_t(i) * dim], dim));
  chain_.points.swap(trial_);
  grad_.swap(trial_grad_);
  energy_ = e;
  h_ *= 1.1;
  s.accepted = true;
  s.energy = e.total();
  return s;
}

}  // namespace sb::core
