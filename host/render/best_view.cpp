#include "render/best_view.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sb::render {

namespace {

void report(const BestViewOptions& o, double fraction) {
  if (o.progress) o.progress->store(float(fraction), std::memory_order_relaxed);
}

struct Seg2 {
  glm::dvec2 a, b;
  uint32_t curve, index, count;  // count: segments of that curve (adjacency test)
  bool closed;
};

double cross2(const glm::dvec2& u, const glm::dvec2& v) { return u.x * v.y - u.y * v.x; }

// Proper crossing of two 2D segments (touching at an end counts: a near-degenerate view
// should score low, not slip through).
bool segments_cross(const Seg2& s, const Seg2& t) {
  const glm::dvec2 r = s.b - s.a, q = t.b - t.a;
  const double d = cross2(r, q);
  if (std::abs(d) < 1e-300) return false;
  const glm::dvec2 w = t.a - s.a;
  const double u = cross2(w, q) / d, v = cross2(w, r) / d;
  return u >= 0 && u <= 1 && v >= 0 && v <= 1;
}

bool adjacent(const Seg2& s, const Seg2& t) {
  if (s.curve != t.curve) return false;
  const uint32_t i = std::min(s.index, t.index), j = std::max(s.index, t.index);
  return j - i <= 1 || (s.closed && i == 0 && j + 1 == s.count);
}

// The shadow polylines of the curves (3D points) under view.
std::vector<std::vector<glm::dvec3>> shadows(const std::vector<const core::Curve*>& curves,
                                             const core::View4& view) {
  std::vector<std::vector<glm::dvec3>> out;
  for (const core::Curve* c : curves) {
    auto& pts = out.emplace_back();
    if (!c) continue;
    for (const auto& p : c->positions) pts.push_back(core::project(view, p).position);
  }
  return out;
}

// The screen-plane segments of the shadow polylines after the 3D rotation r3, with what
// both scores need.
struct Diagram {
  std::vector<Seg2> segs;
  std::vector<double> projected;  // 2D length per segment
  std::vector<double> arc;        // 3D arc length along its curve at the segment's middle
  std::vector<double> curve_length;
  double total = 0;               // L_t: 3D length (rotation invariant)
  double max_len = 0;             // longest 2D segment
  double rms = 0;                 // RMS distance of the points from their centroid (3D)
};

Diagram diagram_of(const std::vector<std::vector<glm::dvec3>>& polys, const std::vector<const core::Curve*>& curves,
                   const glm::dmat3& r3) {
  Diagram d;
  d.curve_length.assign(polys.size(), 0.0);
  glm::dvec3 centroid(0.0);
  size_t points = 0;
  for (const auto& p : polys)
    for (const auto& q : p) centroid += q, ++points;
  if (points > 0) centroid /= double(points);
  for (size_t c = 0; c < polys.size(); ++c) {
    const auto& p = polys[c];
    for (const auto& q : p) d.rms += glm::dot(q - centroid, q - centroid);
    const bool closed = curves[c] && curves[c]->closed;
    const size_t n = p.size();
    const size_t count = n < 2 ? 0 : (closed ? n : n - 1);
    double along = 0;
    for (size_t i = 0; i < count; ++i) {
      const glm::dvec3 a = r3 * p[i], b = r3 * p[(i + 1) % n];
      const double len3 = glm::length(b - a);
      d.segs.push_back({glm::dvec2(a), glm::dvec2(b), uint32_t(c), uint32_t(i), uint32_t(count), closed});
      d.projected.push_back(glm::length(glm::dvec2(b - a)));
      d.arc.push_back(along + 0.5 * len3);
      d.max_len = std::max(d.max_len, d.projected.back());
      along += len3;
    }
    d.curve_length[c] = along;
    d.total += along;
  }
  d.rms = points > 0 ? std::sqrt(d.rms / double(points)) : 0.0;
  return d;
}

// Segment midpoints in a uniform grid of square cells (sorted by cell): pairs closer than
// one cell are found among the 3 x 3 cells around, so a score is about linear in the
// segment count rather than quadratic.
struct Grid {
  double cell = 1;
  std::vector<std::pair<uint64_t, uint32_t>> entries;
  static uint64_t key(int64_t x, int64_t y) { return (uint64_t(x) << 32) ^ (uint64_t(y) & 0xffffffffu); }
  glm::i64vec2 cell_of(const glm::dvec2& p) const {
    return {int64_t(std::floor(p.x / cell)), int64_t(std::floor(p.y / cell))};
  }
  Grid(const std::vector<glm::dvec2>& mids, double c) : cell(c > 0 ? c : 1) {
    entries.reserve(mids.size());
    for (size_t i = 0; i < mids.size(); ++i) {
      const glm::i64vec2 k = cell_of(mids[i]);
      entries.push_back({key(k.x, k.y), uint32_t(i)});
    }
    std::sort(entries.begin(), entries.end());
  }
  // Calls f(j) for every midpoint j in the 3 x 3 cells around p.
  template <class F>
  void near(const glm::dvec2& p, F f) const {
    const glm::i64vec2 c = cell_of(p);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const uint64_t k = key(c.x + dx, c.y + dy);
        for (auto it = std::lower_bound(entries.begin(), entries.end(), std::make_pair(k, uint32_t(0)));
             it != entries.end() && it->first == k; ++it)
          f(it->second);
      }
  }
};

std::vector<glm::dvec2> midpoints(const Diagram& d) {
  std::vector<glm::dvec2> m;
  m.reserve(d.segs.size());
  for (const Seg2& s : d.segs) m.push_back(0.5 * (s.a + s.b));
  return m;
}

// [3.5] of a diagram. Two segments that cross have midpoints within max_len of each other.
KnotViewQuality quality_of(const Diagram& d, const std::vector<glm::dvec2>& mids, const Grid& grid) {
  KnotViewQuality q;
  q.segments = int(d.segs.size());
  if (d.segs.empty() || d.total <= 0) return q;
  std::vector<char> crossed(d.segs.size(), 0);
  for (size_t i = 0; i < d.segs.size(); ++i)
    grid.near(mids[i], [&](uint32_t j) {
      if (j <= i || adjacent(d.segs[i], d.segs[j])) return;
      if (segments_cross(d.segs[i], d.segs[j])) crossed[i] = crossed[j] = 1;
    });
  for (size_t i = 0; i < d.segs.size(); ++i) {
    const double f = d.projected[i] / d.total;
    const double e = f > 0 ? f * std::log(f) : 0.0;  // lim f log f = 0
    q.entropy += e;
    q.crossed_segments += crossed[i];
    q.value += e + (crossed[i] ? -1.0 : 1.0);  // [3.5]
  }
  return q;
}

// strand_separation of a diagram (see best_view.h); delta = rms / 4.
double separation_of(const Diagram& d, const std::vector<glm::dvec2>& mids, const Grid& grid) {
  const double delta = 0.25 * d.rms;
  if (d.segs.empty() || !(delta > 0)) return 0.0;
  double sum = 0;
  for (size_t i = 0; i < d.segs.size(); ++i) {
    double dist = delta;
    grid.near(mids[i], [&](uint32_t j) {
      if (d.segs[j].curve == d.segs[i].curve) {
        double along = std::abs(d.arc[j] - d.arc[i]);
        if (d.segs[i].closed) along = std::min(along, d.curve_length[d.segs[i].curve] - along);
        if (along <= 2.0 * delta) return;  // the strand itself, not another one
      }
      dist = std::min(dist, glm::length(mids[j] - mids[i]));
    });
    sum += dist / delta;
  }
  return sum / double(d.segs.size());
}

struct Evaluation {
  KnotViewQuality quality;
  double separation = 0;
  double score = 0;
};

Evaluation evaluate(const std::vector<std::vector<glm::dvec3>>& polys, const std::vector<const core::Curve*>& curves,
                    const glm::dmat3& r3, double separation_weight, bool with_separation = true) {
  const Diagram d = diagram_of(polys, curves, r3);
  const auto mids = midpoints(d);
  const Grid grid(mids, std::max(d.max_len, with_separation ? 0.25 * d.rms : 0.0));
  Evaluation e;
  e.quality = quality_of(d, mids, grid);
  if (with_separation) e.separation = separation_of(d, mids, grid);
  if (e.quality.segments > 0) e.score = e.quality.value / double(e.quality.segments) + separation_weight * e.separation;
  return e;
}

// The curves' shadows reduced to at most max_segments segments in all (every k-th point),
// with the curves' closure kept: the search's cost stays bounded for dense curves.
struct SearchCurves {
  std::vector<std::vector<glm::dvec3>> polys;
  std::vector<core::Curve> curves;  // positions unused: only `closed` is read
  std::vector<const core::Curve*> ptrs;
};
SearchCurves reduce(const std::vector<std::vector<glm::dvec3>>& polys, const std::vector<const core::Curve*>& curves,
                    int max_segments) {
  size_t total = 0;
  for (const auto& p : polys) total += p.size();
  const size_t k = std::max<size_t>(1, (total + size_t(std::max(16, max_segments)) - 1) / size_t(std::max(16, max_segments)));
  SearchCurves r;
  r.curves.resize(polys.size());
  for (size_t c = 0; c < polys.size(); ++c) {
    auto& out = r.polys.emplace_back();
    for (size_t i = 0; i < polys[c].size(); i += k) out.push_back(polys[c][i]);
    r.curves[c].closed = curves[c] && curves[c]->closed;
  }
  for (const auto& c : r.curves) r.ptrs.push_back(&c);
  return r;
}

// The rotation taking unit direction d to +z (the viewer's axis), shortest arc.
glm::dmat3 rotation_to_z(const glm::dvec3& d) {
  const glm::dvec3 z(0, 0, 1);
  const glm::dvec3 axis = glm::cross(d, z);
  const double s = glm::length(axis), c = glm::dot(d, z);
  if (s < 1e-12) return c > 0 ? glm::dmat3(1.0) : glm::dmat3(glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, -1));
  const glm::dvec3 k = axis / s;
  const glm::dmat3 kx(glm::dvec3(0, k.z, -k.y), glm::dvec3(-k.z, 0, k.x), glm::dvec3(k.y, -k.x, 0));
  return glm::dmat3(1.0) + s * kx + (1 - c) * kx * kx;  // Rodrigues
}

glm::dmat3 axis_rotation(int axis, double a) {
  const glm::dmat4 r = core::plane_rotation(axis == 0 ? core::Plane::YZ : core::Plane::ZX, a);
  return glm::dmat3(r);
}

glm::dmat4 embed(const glm::dmat3& r3) {
  glm::dmat4 r(1.0);
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < 3; ++k) r[c][k] = r3[c][k];
  return r;
}

double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

// A deterministic stream in [0, 1) (no global RNG state in a library).
struct Lcg {
  uint64_t s = 0x9e3779b97f4a7c15ull;
  double next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) * (1.0 / 9007199254740992.0);
  }
};

}  // namespace

KnotViewQuality knot_view_quality(const std::vector<const core::Curve*>& curves,
                                  const core::View4& view) {
  return evaluate(shadows(curves, view), curves, glm::dmat3(1.0), 0.0, false).quality;
}

double strand_separation(const std::vector<const core::Curve*>& curves, const core::View4& view) {
  return evaluate(shadows(curves, view), curves, glm::dmat3(1.0), 1.0).separation;
}

BestView best_knot_view(const std::vector<const core::Curve*>& curves, const core::View4& current,
                        const BestViewOptions& o) {
  const auto full = shadows(curves, current);
  const SearchCurves red = reduce(full, curves, o.max_search_segments);
  BestView best;
  auto score = [&](const glm::dmat3& r) {
    ++best.evaluations;
    return evaluate(red.polys, red.ptrs, r, o.separation_weight).score;
  };
  // Candidates: the current view and Fibonacci points on the upper hemisphere (I(d) =
  // I(-d): the diagram is mirrored); the best few are refined.
  std::vector<std::pair<double, glm::dmat3>> cands;
  cands.push_back({score(glm::dmat3(1.0)), glm::dmat3(1.0)});
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < o.samples; ++i) {
    const double z = 1.0 - (i + 0.5) / o.samples;
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    const glm::dvec3 d(r * std::cos(golden * i), r * std::sin(golden * i), z);
    const glm::dmat3 rot = rotation_to_z(d);
    cands.push_back({score(rot), rot});
    report(o, 0.5 * (i + 1) / o.samples);
  }
  const size_t starts = std::min(cands.size(), size_t(std::max(1, o.starts)));
  std::partial_sort(cands.begin(), cands.begin() + long(starts), cands.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  // Hill climbing with small tilts about the screen axes, from r down to step min_step.
  auto score_full = [&](const glm::dmat3& r) {
    ++best.evaluations;
    return evaluate(full, curves, r, o.separation_weight).score;
  };
  auto climb = [&](auto&& score, double v, glm::dmat3 r, double first_step, double min_step) {
    double step = first_step;
    for (int it = 0; it < o.refine_iterations && step >= min_step; ++it) {
      bool improved = false;
      for (int axis = 0; axis < 2; ++axis)
        for (double sgn : {1.0, -1.0}) {
          const glm::dmat3 rot = axis_rotation(axis, sgn * step) * r;
          const double s = score(rot);
          if (s > v) v = s, r = rot, improved = true;
        }
      if (!improved) step *= 0.5;
    }
    return std::make_pair(v, r);
  };
  // Each start climbs coarsely (to about a degree) on the reduced curves; the best of them
  // is refined on the full curves, whose optimum the reduction's sampling can shift.
  const double coarse = std::max(o.min_step_rad, 0.02);
  std::pair<double, glm::dmat3> top{-1e300, glm::dmat3(1.0)};
  for (size_t s = 0; s < starts; ++s) {
    const auto c = climb(score, cands[s].first, cands[s].second, o.initial_step_rad, coarse);
    if (c.first > top.first) top = c;
    report(o, 0.5 + 0.4 * double(s + 1) / double(starts));
  }
  top = climb(score_full, score_full(top.second), top.second, 2.0 * coarse, o.min_step_rad);
  glm::dmat3 r_best = top.second;
  // Judged on the full curves: the current view stays if the search found nothing better.
  const Evaluation e_start = evaluate(full, curves, glm::dmat3(1.0), o.separation_weight);
  const Evaluation e_best = evaluate(full, curves, r_best, o.separation_weight);
  KnotViewQuality q_start = e_start.quality, q_best = e_best.quality;
  best.start_score = e_start.score;
  best.score = e_best.score;
  best.evaluations += 2;
  if (!(best.score > best.start_score)) best.score = best.start_score, q_best = q_start, r_best = glm::dmat3(1.0);
  best.start_quality = q_start.value;
  best.quality = q_best.value;
  best.rotation = core::reorthonormalize(embed(r_best) * current.rotation);
  report(o, 1.0);
  return best;
}

std::vector<uint32_t> faces_near(const core::Surface& s, const glm::dvec4& centre, double radius) {
  std::vector<uint32_t> out;
  const size_t nv = s.positions.size();
  for (size_t f = 0; f < s.triangles.size(); ++f) {
    const auto& t = s.triangles[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < nv && glm::length(s.positions[t[k]] - centre) <= radius) {
        out.push_back(uint32_t(f));
        break;
      }
  }
  return out;
}

double shadow_area(const core::Surface& s, const std::vector<uint32_t>& faces, const core::View4& view) {
  double area = 0;
  const size_t nv = s.positions.size();
  for (uint32_t f : faces) {
    if (f >= s.triangles.size()) continue;
    const auto& t = s.triangles[f];
    if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
    const glm::dvec3 a = core::project(view, s.positions[t[0]]).position;
    const glm::dvec3 b = core::project(view, s.positions[t[1]]).position;
    const glm::dvec3 c = core::project(view, s.positions[t[2]]).position;
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return area;
}

BestView best_area_view(const core::Surface& s, const std::vector<uint32_t>& faces,
                        const core::View4& current, const BestViewOptions& o) {
  BestView best;
  core::View4 v = current;
  best.start_quality = best.quality = shadow_area(s, faces, v);
  best.rotation = current.rotation;
  best.evaluations = 1;
  Lcg rng;
  const int samples = std::max(0, o.samples / 4);
  for (int i = 0; i < samples; ++i) {
    std::array<double, 6> a{};
    for (double& x : a) x = (rng.next() * 2 - 1) * std::numbers::pi;
    v.rotation = core::so4_from_angles(a);
    const double q = shadow_area(s, faces, v);
    ++best.evaluations;
    if (q > best.quality) best.quality = q, best.rotation = v.rotation;
    report(o, 0.5 * (i + 1) / samples);
  }
  double step = o.initial_step_rad;
  for (int it = 0; it < o.refine_iterations && step >= o.min_step_rad; ++it) {
    bool improved = false;
    for (int p = 0; p < 6; ++p)
      for (double sgn : {1.0, -1.0}) {
        v.rotation = core::plane_rotation(core::Plane(p), sgn * step) * best.rotation;
        const double q = shadow_area(s, faces, v);
        ++best.evaluations;
        if (q > best.quality) best.quality = q, best.rotation = v.rotation, improved = true;
      }
    if (!improved) step *= 0.5;
    report(o, 0.5 + 0.5 * (it + 1) / std::max(1, o.refine_iterations));
  }
  best.rotation = core::reorthonormalize(best.rotation);
  best.score = best.quality, best.start_score = best.start_quality;
  report(o, 1.0);
  return best;
}

void ViewAnimation::start(const glm::dmat4& from, const glm::dmat4& to, double duration_s) {
  from_ = from;
  to_ = to;
  angles_ = core::angles_from_so4(to * glm::transpose(from));
  duration_s_ = std::max(0.0, duration_s);
}

glm::dmat4 ViewAnimation::at(double t_s) const {
  if (duration_s_ <= 0 || t_s >= duration_s_) return to_;
  const double e = smoothstep(t_s / duration_s_);
  std::array<double, 6> a{};
  for (int i = 0; i < 6; ++i) a[i] = e * angles_[i];
  return core::reorthonormalize(core::so4_from_angles(a) * from_);
}

}  // namespace sb::render
