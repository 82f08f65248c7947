#include "bead_relax.h"

#include <algorithm>
#include <cmath>

#include "proximity.h"

namespace sb::core {
namespace {

constexpr uint32_t kMaxDim = 16;

// [SECTION] Helpers

uint64_t hash_cell(int64_t x, int64_t y, int64_t z) {
  uint64_t h = uint64_t(x) * 0x9E3779B97F4A7C15ull ^ uint64_t(y) * 0xC2B2AE3D27D4EB4Full ^
               uint64_t(z) * 0x165667B19E3779F9ull;
  return h ^ (h >> 29);
}

uint32_t table_size(uint32_t n) {
  uint32_t t = 16;
  while (t < 2 * n) t *= 2;
  return t;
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
                               double* grad, HashGrid* grid) {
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
  // Repulsion: K_r (L/d - L/c)^2 for non-neighbours closer than c: the pairs of beads in
  // the same or adjacent cells of size c, each once.
  if (p.repulsion > 0) {
    const double c = p.cutoff, c2 = c * c;
    grid->build(pts, n, dim, c);
    grid->pairs([&](uint32_t i, uint32_t j) {
      const double* pi = P(i);
      const double* pj = P(j);
      double d2 = 0;
      for (uint32_t t = 0; t < dim; ++t) d2 += (pi[t] - pj[t]) * (pi[t] - pj[t]);
      if (!(d2 < c2) || !(d2 > 0) || beads_adjacent(i, j, n, closed)) return;
      const double d = std::sqrt(d2), x = 1 / d - 1 / c;
      e.repulsion += kr * x * x;
      if (!grad) return;
      const double g = kr * 2 * x * (-1 / d2) / d;  // dE/dd / d
      for (uint32_t t = 0; t < dim; ++t) {
        const double diff = pi[t] - pj[t];
        grad[size_t(i) * dim + t] += g * diff;
        grad[size_t(j) * dim + t] -= g * diff;
      }
    });
  }
  return e;
}

}  // namespace

void HashGrid::build(const double* centres, uint32_t n, uint32_t dim, double cell) {
  dim_ = dim;
  // A cell not finite and positive, or centres too far out for it: one cell for all.
  one_cell_ = !(cell > 0 && cell < INFINITY);
  cell_ = one_cell_ ? INFINITY : cell;
  // A margin on the cell, so that rounding in p / cell never sets a point within `cell`
  // of p two cells away: with |p| / cell <= 1e9 it is under 1e-6 of a cell.
  inv_ = one_cell_ ? 0 : 1 / (cell * (1 + 1e-6));
  const uint32_t axes = std::min(dim, 3u);
  for (uint32_t i = 0; i < n && !one_cell_; ++i)
    for (uint32_t t = 0; t < axes; ++t)
      if (!(std::abs(centres[size_t(i) * dim + t]) * inv_ <= 1e9)) one_cell_ = true;
  const uint32_t t = table_size(n);
  mask_ = t - 1;
  slots_.assign(t, Slot{});
  used_.clear();
  item_slot_.resize(n);
  items_.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    const Cell c = cell_of(centres + size_t(i) * dim);
    uint32_t h = uint32_t(hash_cell(c.x, c.y, c.z)) & mask_;
    while (slots_[h].count && !(slots_[h].x == c.x && slots_[h].y == c.y && slots_[h].z == c.z)) h = (h + 1) & mask_;
    Slot& sl = slots_[h];
    if (!sl.count) sl.x = c.x, sl.y = c.y, sl.z = c.z, used_.push_back(h);
    ++sl.count;
    item_slot_[i] = h;
  }
  // Counting sort: each cell's items consecutive (the counts rebuilt as the cursor).
  uint32_t run = 0;
  for (uint32_t h : used_) slots_[h].start = run, run += slots_[h].count, slots_[h].count = 0;
  for (uint32_t i = 0; i < n; ++i) {
    Slot& sl = slots_[item_slot_[i]];
    items_[sl.start + sl.count++] = i;
  }
}

HashGrid::Cell HashGrid::cell_of(const double* p) const {
  if (one_cell_) return {0, 0, 0};
  auto c = [&](uint32_t i) -> int64_t {
    if (i >= dim_) return 0;
    const double v = std::floor(p[i] * inv_);
    return v < 1e18 && v > -1e18 ? int64_t(v) : (v > 0 ? int64_t(1e18) : int64_t(-1e18));  // NaN: far below
  };
  return {c(0), c(1), c(2)};
}

uint32_t HashGrid::find(const Cell& c) const {
  uint32_t h = uint32_t(hash_cell(c.x, c.y, c.z)) & mask_;
  while (slots_[h].count) {
    if (slots_[h].x == c.x && slots_[h].y == c.y && slots_[h].z == c.z) return h;
    h = (h + 1) & mask_;
  }
  return kNone;
}

BeadEnergy bead_energy(const BeadChain& chain, const BeadParams& params) {
  const uint32_t n = chain.size();
  if (chain.dim < 2 || chain.dim > kMaxDim || n < 3) return {};
  const BeadParams p = resolved(chain, params);
  if (!(p.rest_length > 0) || !std::isfinite(p.rest_length)) return {};
  HashGrid grid;
  return energy_and_gradient(chain.dim, chain.closed, n, chain.points.data(), p, nullptr, &grid);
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

double NoPassage::mark_moved(uint32_t dim, bool closed, uint32_t n, const double* before, const double* after,
                             const uint32_t* moved, uint32_t count) {
  const uint32_t segs = segment_count(n, closed);
  if (seg_mark_.size() < segs) seg_mark_.resize(segs, 0), seg_move_.resize(segs, 0.0);
  if (++stamp_ == 0) std::fill(seg_mark_.begin(), seg_mark_.end(), 0), stamp_ = 1;
  moved_segs_.clear();
  for (uint32_t k = 0; k < count; ++k) {
    const uint32_t i = moved[k];
    if (i >= n) continue;
    const uint32_t around[2] = {closed ? (i + n - 1) % n : (i ? i - 1 : UINT32_MAX), i < segs ? i : UINT32_MAX};
    for (uint32_t s : around) {
      if (s == UINT32_MAX || marked(s)) continue;
      seg_mark_[s] = stamp_;
      moved_segs_.push_back(s);
    }
  }
  auto bead_move = [&](uint32_t i) { return dist(before + size_t(i % n) * dim, after + size_t(i % n) * dim, dim); };
  double max_move = 0;
  for (uint32_t s : moved_segs_) {
    seg_move_[s] = std::max(bead_move(s), bead_move(s + 1));
    max_move = std::max(max_move, seg_move_[s]);
  }
  return max_move;
}

void NoPassage::consider(uint32_t a, uint32_t b, uint32_t dim, bool closed, uint32_t n, const double* before,
                         double bead_radius, Report* r) {
  const uint32_t segs = segment_count(n, closed);
  if (a == b || segments_adjacent(a, b, segs, closed)) return;
  const double limit = bead_radius + (marked(a) ? seg_move_[a] : 0.0) + (marked(b) ? seg_move_[b] : 0.0);
  // Bounding spheres first: midpoints apart by more than the half lengths and the limit
  // (with a margin for rounding) cannot be closer than the limit.
  const double bound = (limit + half_[a] + half_[b]) * (1 + 1e-12);
  const double* ma = &mids_[size_t(a) * dim];
  const double* mb = &mids_[size_t(b) * dim];
  double m2 = 0;
  for (uint32_t t = 0; t < dim; ++t) m2 += (ma[t] - mb[t]) * (ma[t] - mb[t]);
  if (m2 >= bound * bound) return;
  auto B = [&](uint32_t i) { return before + size_t(i % n) * dim; };
  const double d0 = closest_points_segment_segment(B(a), B(a + 1), B(b), B(b + 1), dim).distance;
  ++r->pairs_checked;
  if (!(d0 >= limit)) pairs_.push_back({a, b, d0});
}

void NoPassage::settle(uint32_t dim, uint32_t n, const double* before, double* after, double bead_radius,
                       bool freeze, Report* r) {
  auto B = [&](uint32_t i) { return before + size_t(i % n) * dim; };
  auto A = [&](uint32_t i) { return after + size_t(i % n) * dim; };
  auto bead_move = [&](uint32_t i) { return dist(B(i), A(i), dim); };
  // When freezing, reset the beads of each offending pair and check again (the moves only
  // shrink, so no pair outside the candidates can start to fail).
  for (;;) {
    bool failed = false;
    for (const Pair& pr : pairs_) {
      const double m = std::max(bead_move(pr.a), bead_move(pr.a + 1)) + std::max(bead_move(pr.b), bead_move(pr.b + 1));
      const double d1 = closest_points_segment_segment(A(pr.a), A(pr.a + 1), A(pr.b), A(pr.b + 1), dim).distance;
      ++r->pairs_checked;
      const bool passes_nothing = pr.d0 + d1 > m || m == 0;
      const bool keeps_radius = d1 >= bead_radius || d1 >= pr.d0;
      if (passes_nothing && keeps_radius) continue;
      if (!failed && r->allowed) r->segment_a = pr.a, r->segment_b = pr.b, r->distance_after = d1;
      failed = true;
      if (!freeze) {
        r->allowed = false;
        return;
      }
      const uint32_t beads[4] = {pr.a % n, (pr.a + 1) % n, pr.b % n, (pr.b + 1) % n};
      for (uint32_t i : beads) {
        if (bead_move(i) == 0) continue;
        for (uint32_t t = 0; t < dim; ++t) after[size_t(i) * dim + t] = before[size_t(i) * dim + t];
        ++r->frozen;
      }
    }
    if (!failed) return;
  }
}

// The midpoint and half length of segment s of pts.
static double segment_mid(const double* pts, uint32_t n, uint32_t dim, uint32_t s, double* mid) {
  const double* a = pts + size_t(s % n) * dim;
  const double* b = pts + size_t((s + 1) % n) * dim;
  for (uint32_t t = 0; t < dim; ++t) mid[t] = 0.5 * (a[t] + b[t]);
  return 0.5 * dist(a, b, dim);
}

NoPassage::Report NoPassage::check(uint32_t dim, bool closed, uint32_t n, const double* before, double* after,
                                   const std::vector<uint32_t>& moved, double bead_radius, bool freeze) {
  Report r;
  const uint32_t segs = segment_count(n, closed);
  if (moved.empty() || segs < 2 || dim == 0 || dim > kMaxDim) return r;
  const double max_move = mark_moved(dim, closed, n, before, after, moved.data(), uint32_t(moved.size()));
  mids_.resize(size_t(segs) * dim);
  half_.resize(segs);
  double max_half = 0;
  for (uint32_t s = 0; s < segs; ++s) max_half = std::max(max_half, half_[s] = segment_mid(before, n, dim, s, &mids_[size_t(s) * dim]));
  // Candidates: pairs with a moved segment whose distance before is under radius + M;
  // every other pair ends at least radius apart and cannot pass (see the header). Their
  // midpoints are within this reach of each other.
  const double reach = bead_radius + 2 * max_move + 2 * max_half;
  grid_.build(mids_.data(), segs, dim, reach);
  pairs_.clear();
  if (moved_segs_.size() * 8 > segs) {  // most of the chain moves (a relaxation step)
    grid_.pairs([&](uint32_t a, uint32_t b) {
      if (marked(a) || marked(b)) consider(a, b, dim, closed, n, before, bead_radius, &r);
    });
  } else {
    for (uint32_t a : moved_segs_)
      grid_.near(&mids_[size_t(a) * dim], [&](uint32_t b) {
        if (!(marked(b) && b < a)) consider(a, b, dim, closed, n, before, bead_radius, &r);
      });
  }
  settle(dim, n, before, after, bead_radius, freeze, &r);
  return r;
}

// [SECTION] An edited chain

void EditableChain::reset(uint32_t dim, bool closed, std::vector<double> points, double bead_radius) {
  dim_ = dim;
  closed_ = closed;
  points_ = std::move(points);
  after_ = points_;
  bead_radius_ = bead_radius;
  usable_ = dim >= 1 && dim <= kMaxDim && points_.size() % dim == 0 && std::isfinite(bead_radius);
  for (size_t k = 0; usable_ && k < points_.size(); ++k) usable_ = std::isfinite(points_[k]);
  grid_valid_ = false;
  drift_ = max_half_ = 0;
  if (!usable_) return;
  const uint32_t n = size(), segs = segment_count(n, closed);
  np_.mids_.resize(size_t(segs) * dim);
  np_.half_.resize(segs);
  for (uint32_t s = 0; s < segs; ++s)
    max_half_ = std::max(max_half_, np_.half_[s] = segment_mid(points_.data(), n, dim, s, &np_.mids_[size_t(s) * dim]));
}

NoPassage::Report EditableChain::move(const uint32_t* beads, uint32_t count, const double* positions, bool check) {
  NoPassage::Report r;
  const uint32_t n = size(), d = dim_;
  bool ok = usable_ || (!check && d >= 1 && d <= kMaxDim);
  for (uint32_t k = 0; ok && k < count; ++k) {
    ok = beads[k] < n;
    for (uint32_t t = 0; ok && t < d; ++t) ok = std::isfinite(positions[size_t(k) * d + t]);
  }
  if (!ok) {
    r.allowed = false;
    return r;
  }
  for (uint32_t k = 0; k < count; ++k) std::copy_n(positions + size_t(k) * d, d, &after_[size_t(beads[k]) * d]);
  const uint32_t segs = segment_count(n, closed_);
  const double max_move = np_.mark_moved(d, closed_, n, points_.data(), after_.data(), beads, count);
  if (check && segs >= 2) {
    double need = bead_radius_ + 2 * max_move + 2 * max_half_;  // candidates' midpoint distance
    if (!(need < INFINITY)) {
      r.allowed = false;  // a move out of range of doubles
    } else {
      // Rebuilt when the move needs more than the cells leave, or (now and then) when they
      // are far coarser than it needs, after a large move.
      ++moves_since_build_;
      if (!grid_valid_ || !(need + drift_ <= grid_cell_) || (grid_cell_ > 8 * need && moves_since_build_ >= 16)) {
        // Rebuild with room to spare: later moves of this size drift as far again first.
        max_half_ = 0;
        for (uint32_t s = 0; s < segs; ++s) max_half_ = std::max(max_half_, np_.half_[s]);
        need = bead_radius_ + 2 * max_move + 2 * max_half_;
        grid_cell_ = 2 * need;
        np_.grid_.build(np_.mids_.data(), segs, d, grid_cell_);
        built_mids_ = np_.mids_;
        drift_ = 0;
        grid_valid_ = true;
        moves_since_build_ = 0;
        ++grid_builds_;
      }
      // A candidate b of a has |mid_a - mid_b| < need, and b sits in the grid at most
      // drift_ from its midpoint now: within the cell of mid_a, so near() reports it.
      np_.pairs_.clear();
      for (uint32_t a : np_.moved_segs_)
        np_.grid_.near(&np_.mids_[size_t(a) * d], [&](uint32_t b) {
          if (!(np_.marked(b) && b < a)) np_.consider(a, b, d, closed_, n, points_.data(), bead_radius_, &r);
        });
      np_.settle(d, n, points_.data(), after_.data(), bead_radius_, false, &r);
    }
  }
  if (!r.allowed) {
    for (uint32_t k = 0; k < count; ++k)
      std::copy_n(&points_[size_t(beads[k]) * d], d, &after_[size_t(beads[k]) * d]);
    return r;
  }
  for (uint32_t k = 0; k < count; ++k) std::copy_n(&after_[size_t(beads[k]) * d], d, &points_[size_t(beads[k]) * d]);
  // The moved window's midpoints, and how far they now are from where the grid has them.
  if (!usable_) return r;  // (unchecked moves only: no broad phase to keep)
  for (uint32_t s : np_.moved_segs_) {
    double* mid = &np_.mids_[size_t(s) * d];
    max_half_ = std::max(max_half_, np_.half_[s] = segment_mid(points_.data(), n, d, s, mid));
    if (grid_valid_) drift_ = std::max(drift_, dist(mid, &built_mids_[size_t(s) * d], d));
  }
  return r;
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
                             &rep_grid_);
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
