// Crossing analysis: the crossings of a curve's 2D shadow and the codes derived from them.
//
// Index
//   [SECTION] Segments and tolerances
//   [SECTION] Candidate pairs (uniform grid)
//   [SECTION] One attempt at a view
//   [SECTION] Codes (Gauss, oriented Gauss, PD)
//   [SECTION] analyse (with deterministic perturbation)
//   [SECTION] diagram_from_pd
#include "core/knots/knot_diagram.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>

namespace sb::core::knots {
namespace {

// [SECTION] Segments and tolerances

struct Seg {
  uint32_t comp, local;        // component, segment index within it
  glm::dvec3 a, b;             // shadow-space endpoints
  double s0;                   // shadow arc length at a
};

struct Comp {
  uint32_t first_seg = 0, nseg = 0;
  bool closed = true;
};

// Relative tolerances, all scaled by the diagram size L. Perturbation moves points by about
// 1e-4 L, far above these, so a nudged view clears them; they are far above double rounding.
constexpr double VERTEX_TOL = 1e-9;    // crossing this close to a segment end [L]
constexpr double TRIPLE_TOL = 1e-8;    // two crossings this close in the plane [L]
constexpr double Z_TOL = 1e-9;         // strands this close in shadow z [L]
constexpr double SIN_TOL = 1e-7;       // |sin| of the crossing angle below this is tangential
constexpr double SHORT_TOL = 1e-12;    // projected segment shorter than this: view along it [L]

double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }
glm::dvec2 xy(const glm::dvec3& v) { return {v.x, v.y}; }

std::string fmt_point(glm::dvec2 p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.6g, %.6g)", p.x, p.y);
  return buf;
}

std::string fmt_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// [SECTION] Candidate pairs (uniform grid)

// The most candidate pairs (and grid entries) one view may cost, for n segments: a
// generic shadow has O(n) of them; only a degenerate one (a curve seen edge-on, collapsed
// to a line or a point) approaches n^2 / 2, which at the 200k points a frame allows would
// be tens of GB. Past the budget the view is refused before anything is allocated.
size_t pair_budget(size_t n) { return 32 * n + 1000000; }

// Pairs (i < j) of segments whose 2D bounding boxes (grown by tol) share a grid cell, or
// nullopt when they would be more than pair_budget (*count says how many).
std::optional<std::vector<std::pair<uint32_t, uint32_t>>> candidate_pairs(const std::vector<Seg>& segs, double tol,
                                                                          size_t* count) {
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const Seg& s : segs) {
    lo = glm::min(lo, glm::min(xy(s.a), xy(s.b)));
    hi = glm::max(hi, glm::max(xy(s.a), xy(s.b)));
  }
  const size_t n = segs.size();
  const size_t budget = pair_budget(n);
  const int g = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(n))), 1, 1024);
  const glm::dvec2 size = glm::max(hi - lo, glm::dvec2(1e-300));
  auto cell = [&](double v, double l, double sz) {
    return std::clamp(static_cast<int>((v - l) / sz * g), 0, g - 1);
  };
  auto span = [&](uint32_t i, int* x0, int* x1, int* y0, int* y1) {
    const glm::dvec2 a = glm::min(xy(segs[i].a), xy(segs[i].b)) - tol;
    const glm::dvec2 b = glm::max(xy(segs[i].a), xy(segs[i].b)) + tol;
    *x0 = cell(a.x, lo.x, size.x), *x1 = cell(b.x, lo.x, size.x);
    *y0 = cell(a.y, lo.y, size.y), *y1 = cell(b.y, lo.y, size.y);
  };
  // Count first: the grid entries, then the pairs, each within the budget.
  size_t entries = 0;
  std::vector<uint32_t> per_cell(static_cast<size_t>(g) * g, 0);
  for (uint32_t i = 0; i < n; ++i) {
    int x0, x1, y0, y1;
    span(i, &x0, &x1, &y0, &y1);
    entries += size_t(x1 - x0 + 1) * size_t(y1 - y0 + 1);
    if (entries > budget) return *count = entries, std::nullopt;
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) ++per_cell[static_cast<size_t>(y) * g + x];
  }
  size_t pairs = 0;
  for (uint32_t c : per_cell) pairs += size_t(c) * (c ? c - 1 : 0) / 2;
  *count = pairs;
  if (pairs > budget) return std::nullopt;
  std::vector<std::vector<uint32_t>> cells(per_cell.size());
  for (size_t k = 0; k < cells.size(); ++k) cells[k].reserve(per_cell[k]);
  for (uint32_t i = 0; i < n; ++i) {
    int x0, x1, y0, y1;
    span(i, &x0, &x1, &y0, &y1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) cells[static_cast<size_t>(y) * g + x].push_back(i);
  }
  std::vector<uint64_t> keys;
  keys.reserve(pairs);
  for (const auto& c : cells)
    for (size_t p = 0; p < c.size(); ++p)
      for (size_t q = p + 1; q < c.size(); ++q)
        keys.push_back((static_cast<uint64_t>(std::min(c[p], c[q])) << 32) | std::max(c[p], c[q]));
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::pair<uint32_t, uint32_t>> out;
  out.reserve(keys.size());
  for (uint64_t k : keys) out.emplace_back(static_cast<uint32_t>(k >> 32), static_cast<uint32_t>(k));
  return out;
}

// [SECTION] One attempt at a view

struct Attempt {
  std::vector<Crossing> crossings;  // unnumbered, sign and strands set
  std::string degenerate;           // non-empty: why this view is not generic
  bool strands_meet = false;        // the degeneracy is strands meeting in shadow space
};

bool adjacent(const std::vector<Comp>& comps, const Seg& p, const Seg& q) {
  if (p.comp != q.comp) return false;
  const Comp& c = comps[p.comp];
  const uint32_t d = p.local > q.local ? p.local - q.local : q.local - p.local;
  return d == 1 || (c.closed && c.nseg > 2 && d == c.nseg - 1);
}

Attempt attempt_view(const std::vector<Seg>& segs, const std::vector<Comp>& comps, double L) {
  Attempt at;
  const double vtol = VERTEX_TOL * L;
  for (const Seg& s : segs)
    if (glm::length(xy(s.b) - xy(s.a)) < SHORT_TOL * L) {
      at.degenerate = "the view looks along segment " + std::to_string(s.local) + " of component " +
                      std::to_string(s.comp) + " (its shadow is a point) near " + fmt_point(xy(s.a));
      return at;
    }
  size_t count = 0;
  const auto candidates = candidate_pairs(segs, vtol, &count);
  if (!candidates) {
    at.degenerate = "the shadow is too concentrated to analyse (" + std::to_string(count) +
                    " candidate segment pairs or grid entries, more than " + std::to_string(pair_budget(segs.size())) +
                    " for " + std::to_string(segs.size()) + " segments; is the curve seen edge-on?)";
    return at;  // a nudged view may spread the shadow out: the next attempt counts again
  }
  for (const auto& [i, j] : *candidates) {
    const Seg& p = segs[i];
    const Seg& q = segs[j];
    const glm::dvec2 r = xy(p.b) - xy(p.a), s = xy(q.b) - xy(q.a);
    const double lr = glm::length(r), ls = glm::length(s);
    const double den = cross2(r, s);
    if (adjacent(comps, p, q)) {
      // Neighbours share a vertex; they can only overlap if the shadow folds back on itself.
      if (std::abs(den) < SIN_TOL * lr * ls && glm::dot(r, s) < 0.0) {
        at.degenerate = "the shadow folds back (view along a tangent) near " + fmt_point(xy(p.b));
        return at;
      }
      continue;
    }
    const glm::dvec2 d = xy(q.a) - xy(p.a);
    if (std::abs(den) < SIN_TOL * lr * ls) {
      // Parallel: a problem only if the two shadows touch.
      const double dist = std::abs(cross2(d, r)) / lr;
      const double t0 = glm::dot(d, r) / (lr * lr), t1 = glm::dot(d + s, r) / (lr * lr);
      if (dist < vtol && std::max(t0, t1) > -vtol / lr && std::min(t0, t1) < 1.0 + vtol / lr) {
        at.degenerate = "two strands are tangent (parallel and touching) near " + fmt_point(xy(q.a));
        return at;
      }
      continue;
    }
    const double t = cross2(d, s) / den, u = cross2(d, r) / den;
    const double mt = vtol / lr, mu = vtol / ls;
    if (t < -mt || t > 1.0 + mt || u < -mu || u > 1.0 + mu) continue;
    const glm::dvec2 pos = xy(p.a) + t * r;
    const double tc = std::clamp(t, 0.0, 1.0), uc = std::clamp(u, 0.0, 1.0);
    const double zp = p.a.z + tc * (p.b.z - p.a.z), zq = q.a.z + uc * (q.b.z - q.a.z);
    if (std::abs(zp - zq) < Z_TOL * L) {
      // Checked first: no perturbation of a 3D curve's view can separate these.
      at.degenerate = "two strands meet in shadow space near " + fmt_point(pos) +
                      " (z gap " + fmt_number(std::abs(zp - zq)) + ", the tolerance " + fmt_number(Z_TOL * L) + ")";
      at.strands_meet = true;
      return at;
    }
    if (t < mt || t > 1.0 - mt || u < mu || u > 1.0 - mu) {
      at.degenerate = "a crossing lies at a vertex near " + fmt_point(pos);
      return at;
    }
    const bool p_over = zp > zq;
    const Seg& o = p_over ? p : q;
    const Seg& un = p_over ? q : p;
    const double to = p_over ? t : u, tu = p_over ? u : t;
    Crossing c{};
    c.over_component = o.comp;
    c.under_component = un.comp;
    c.over_segment = o.local;
    c.under_segment = un.local;
    c.over_t = to;
    c.under_t = tu;
    c.over_s = o.s0 + to * glm::length(o.b - o.a);
    c.under_s = un.s0 + tu * glm::length(un.b - un.a);
    const glm::dvec2 od = xy(o.b) - xy(o.a), ud = xy(un.b) - xy(un.a);
    c.sign = cross2(od, ud) > 0.0 ? 1 : -1;
    c.position = pos;
    c.over_z = std::max(zp, zq);
    c.under_z = std::min(zp, zq);
    at.crossings.push_back(c);
  }
  // Triple points: two crossings (nearly) at the same place in the plane.
  std::vector<size_t> order(at.crossings.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return at.crossings[a].position.x < at.crossings[b].position.x; });
  const double ttol = TRIPLE_TOL * L;
  for (size_t a = 0; a < order.size(); ++a)
    for (size_t b = a + 1; b < order.size(); ++b) {
      const glm::dvec2 pa = at.crossings[order[a]].position, pb = at.crossings[order[b]].position;
      if (pb.x - pa.x > ttol) break;
      if (glm::length(pb - pa) < ttol) {
        at.degenerate = "two crossings coincide (a triple point) near " + fmt_point(pa);
        return at;
      }
    }
  return at;
}

// [SECTION] Codes (Gauss, oriented Gauss, PD)

struct PassRef {
  uint32_t comp;
  uint32_t seg;
  double t;
  size_t crossing;  // index into the unnumbered crossing list
  bool over;
};

void build_codes(KnotDiagram& d, std::vector<Crossing> raw, uint32_t ncomp,
                 const std::vector<Seg>& segs, const std::vector<Comp>& comps) {
  // Passages per component, ordered along it.
  std::vector<std::vector<PassRef>> per(ncomp);
  for (size_t k = 0; k < raw.size(); ++k) {
    const Crossing& c = raw[k];
    per[c.over_component].push_back({c.over_component, c.over_segment, c.over_t, k, true});
    per[c.under_component].push_back({c.under_component, c.under_segment, c.under_t, k, false});
  }
  for (auto& v : per)
    std::sort(v.begin(), v.end(), [](const PassRef& a, const PassRef& b) {
      return a.seg != b.seg ? a.seg < b.seg : a.t < b.t;
    });
  // Number crossings by first passage.
  std::vector<uint32_t> number(raw.size(), 0);
  uint32_t next = 1;
  for (const auto& v : per)
    for (const PassRef& p : v)
      if (number[p.crossing] == 0) number[p.crossing] = next++;
  d.crossings.assign(raw.size(), Crossing{});
  for (size_t k = 0; k < raw.size(); ++k) {
    raw[k].index = number[k];
    d.crossings[number[k] - 1] = raw[k];
  }
  d.components = ncomp;
  d.writhe = 0;
  for (const Crossing& c : d.crossings) d.writhe += c.sign;
  d.passages.assign(ncomp, {});
  // PD edge labels: the edge entering global passage p (1-based, along components in order)
  // is labelled p; the edge leaving the last passage of a component is its first label.
  std::vector<int> in_under(raw.size() + 1), out_under(raw.size() + 1), in_over(raw.size() + 1),
      out_over(raw.size() + 1);
  int label = 1;
  uint32_t empty_comps = 0;
  for (uint32_t c = 0; c < ncomp; ++c) {
    const int first = label, m = static_cast<int>(per[c].size());
    if (m == 0) ++empty_comps;
    for (int i = 0; i < m; ++i) {
      const PassRef& p = per[c][i];
      const uint32_t n = number[p.crossing];
      d.passages[c].push_back({n, p.over});
      const int in = first + i, out = i + 1 < m ? first + i + 1 : first;
      (p.over ? in_over : in_under)[n] = in;
      (p.over ? out_over : out_under)[n] = out;
    }
    label += m;
  }
  d.pd_tuples.clear();
  std::ostringstream pd;
  pd << "[";
  for (const Crossing& c : d.crossings) {
    const uint32_t n = c.index;
    // Counter-clockwise from the incoming under edge: the next slot is on the under strand's
    // right. The over strand heads right exactly when the crossing is positive.
    const std::array<int, 4> t = c.sign > 0 ? std::array<int, 4>{in_under[n], out_over[n], out_under[n], in_over[n]}
                                            : std::array<int, 4>{in_under[n], in_over[n], out_under[n], out_over[n]};
    d.pd_tuples.push_back(t);
    pd << (n > 1 ? "," : "") << "[" << t[0] << "," << t[1] << "," << t[2] << "," << t[3] << "]";
  }
  pd << "]";
  d.pd = d.crossings.empty() ? "" : pd.str();
  if (empty_comps > 0 && !d.crossings.empty())
    d.note += (d.note.empty() ? "" : "; ") + std::to_string(empty_comps) +
              " component(s) without crossings are not in the PD code";
  d.gauss.clear();
  d.signed_gauss.clear();
  if (ncomp == 1) {
    std::ostringstream g, og;
    for (size_t i = 0; i < d.passages[0].size(); ++i) {
      const Passage& p = d.passages[0][i];
      const Crossing& c = d.crossings[p.crossing - 1];
      g << (i ? " " : "") << (p.over ? "" : "-") << p.crossing;
      // '>' : the other strand passes from left to right as seen walking along this one.
      // Walking over, the under strand heads to our right iff cross(over, under) < 0.
      const bool other_left_to_right = p.over ? c.sign < 0 : c.sign > 0;
      og << (i ? " " : "") << (p.over ? "+" : "-") << (other_left_to_right ? ">" : "<") << p.crossing;
    }
    d.gauss = g.str();
    d.signed_gauss = og.str();
  }
  (void)segs;
  (void)comps;
}

}  // namespace

// [SECTION] analyse (with deterministic perturbation)

std::optional<KnotDiagram> analyse(const std::vector<const Curve*>& curves, const View4& view,
                                   std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<KnotDiagram> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (curves.empty()) return fail("crossing analysis: no curves");
  // Drop a repeated closing point (first == last) so closed curves have distinct vertices.
  std::vector<std::vector<glm::dvec4>> pts(curves.size());
  for (size_t c = 0; c < curves.size(); ++c) {
    if (!curves[c]) return fail("crossing analysis: curve " + std::to_string(c) + " is null");
    pts[c] = curves[c]->positions;
    if (curves[c]->closed && pts[c].size() > 1 && glm::length(pts[c].front() - pts[c].back()) == 0.0)
      pts[c].pop_back();
    const size_t need = curves[c]->closed ? 3 : 2;
    if (pts[c].size() < need)
      return fail("crossing analysis: curve " + std::to_string(c) + " ('" + curves[c]->name + "') has " +
                  std::to_string(pts[c].size()) + " points, needs at least " + std::to_string(need));
    for (const auto& p : pts[c])
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(p.w))
        return fail("crossing analysis: curve " + std::to_string(c) + " has a non-finite point");
  }
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(view.rotation[c][r])) return fail("crossing analysis: the view rotation is not finite");
  // Perspective: the polygon through projected points is the shadow only when no point is
  // sent through infinity. The perturbations keep w, so this holds for every attempt.
  for (size_t c = 0; c < pts.size(); ++c)
    for (const auto& p : pts[c])
      if (reaches_eye(view, p))
        return fail("crossing analysis: curve " + std::to_string(c) + " reaches the 4D eye (a point at w = " +
                    fmt_number((view.rotation * p).w) + ", the eye at w = " + fmt_number(view.eye_distance) +
                    "): its perspective shadow is not a closed curve; move the eye farther out");
  bool all_closed = true;
  for (const Curve* c : curves) all_closed = all_closed && c->closed;

  std::mt19937_64 rng(0x6b6e6f7473ull);  // "knots": deterministic perturbations
  std::string first_reason;
  constexpr int ATTEMPTS = 12;
  for (int attempt = 0; attempt < ATTEMPTS; ++attempt) {
    glm::dmat4 rot = view.rotation;
    double magnitude = 0.0;
    if (attempt > 0) {
      // A tiny rotation of the shadow itself (screen coordinates, w fixed): it turns the
      // shadow in R^3 rigidly, so the shadow's knot type and chirality are this view's
      // exactly, whatever the view; the tilts (YZ, ZX) change the projection to the plane.
      // Never XW/YW/ZW: those change the shadow, and a 3D curve's shadow that a 4D view
      // all but flattens (det of the 3x3 block near 0) would come out either chirality.
      // Growing with each try.
      magnitude = 1e-4 * std::pow(2.0, attempt - 1);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      glm::dmat4 p(1.0);
      for (Plane pl : {Plane::YZ, Plane::ZX, Plane::XY}) p = plane_rotation(pl, magnitude * u(rng)) * p;
      rot = p * view.rotation;
    }
    View4 v = view;
    v.rotation = rot;
    std::vector<Seg> segs;
    std::vector<Comp> comps(curves.size());
    glm::dvec3 lo(1e300), hi(-1e300);
    for (size_t c = 0; c < curves.size(); ++c) {
      std::vector<glm::dvec3> sp;
      sp.reserve(pts[c].size());
      for (const auto& p : pts[c]) {
        sp.push_back(project(v, p).position);
        lo = glm::min(lo, sp.back());
        hi = glm::max(hi, sp.back());
      }
      const size_t n = sp.size();
      comps[c].closed = curves[c]->closed;
      comps[c].first_seg = static_cast<uint32_t>(segs.size());
      comps[c].nseg = static_cast<uint32_t>(curves[c]->closed ? n : n - 1);
      double s = 0.0;
      for (uint32_t i = 0; i < comps[c].nseg; ++i) {
        const glm::dvec3 a = sp[i], b = sp[(i + 1) % n];
        segs.push_back({static_cast<uint32_t>(c), i, a, b, s});
        s += glm::length(b - a);
      }
    }
    if (!std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z))
      return fail("crossing analysis: the shadow is not finite (points too far out for this view)");
    const double L = std::max(glm::length(hi - lo), 1e-300);
    Attempt at = attempt_view(segs, comps, L);
    if (at.degenerate.empty()) {
      KnotDiagram d;
      d.rotation_used = rot;
      d.perturbed = attempt > 0;
      if (d.perturbed) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.1e", magnitude);
        d.note = "view perturbed by a rotation of about " + std::string(buf) + " rad (" +
                 std::to_string(attempt) + " tries): " + first_reason;
      }
      build_codes(d, std::move(at.crossings), static_cast<uint32_t>(curves.size()), segs, comps);
      if (!all_closed) {
        d.gauss.clear();
        d.signed_gauss.clear();
        d.pd.clear();
        d.pd_tuples.clear();
        d.note += (d.note.empty() ? "" : "; ") + std::string("open curve: crossings only, no codes");
      }
      return d;
    }
    if (first_reason.empty()) first_reason = at.degenerate;
    // Strands that meet in shadow space stay met under a rigid turn of the shadow: this
    // view's shadow is not an embedded curve and has no knot type (picking a side would
    // name some nearby view's shadow, of either type).
    if (at.strands_meet)
      return fail("crossing analysis: the curve intersects itself in shadow space in this view" +
                  std::string(attempt > 0 ? " (and in every nudged view)" : "") + ": " + at.degenerate +
                  "; its shadow is not a knot diagram here (a curve in R^4, or one in R^3 that a 4D view "
                  "flattens, crosses itself in its 3D shadow only in such views: turn the view a little)");
    if (attempt == ATTEMPTS - 1)
      return fail("crossing analysis: no generic view found after " + std::to_string(ATTEMPTS) +
                  " perturbations; " + at.degenerate);
  }
  return fail("crossing analysis: unreachable");
}

// [SECTION] diagram_from_pd

std::optional<KnotDiagram> diagram_from_pd(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<KnotDiagram> {
    if (error) *error = "PD code: " + why;
    return std::nullopt;
  };
  // Accept any bracket/letter decoration: read the integers in order, four per crossing.
  std::vector<long long> nums;
  for (size_t i = 0; i < text.size();) {
    if (std::isdigit(static_cast<unsigned char>(text[i])) || (text[i] == '-' && i + 1 < text.size() &&
                                                              std::isdigit(static_cast<unsigned char>(text[i + 1])))) {
      size_t used = 0;
      nums.push_back(std::stoll(text.substr(i, 19), &used));
      i += used;
    } else if (std::string(" \t\r\n[](),XxPDpd").find(text[i]) != std::string::npos) {
      ++i;
    } else {
      return fail(std::string("unexpected character '") + text[i] + "' at offset " + std::to_string(i));
    }
  }
  if (nums.size() % 4 != 0) return fail(std::to_string(nums.size()) + " labels is not a multiple of 4");
  const size_t n = nums.size() / 4;
  std::vector<int> count(2 * n + 1, 0);
  for (long long v : nums) {
    if (v < 1 || v > static_cast<long long>(2 * n))
      return fail("label " + std::to_string(v) + " outside 1.." + std::to_string(2 * n));
    ++count[v];
  }
  for (size_t e = 1; e <= 2 * n; ++e)
    if (count[e] != 2) return fail("label " + std::to_string(e) + " appears " + std::to_string(count[e]) + " times, not twice");
  // Components: union the two ends of each strand through each crossing.
  std::vector<int> parent(2 * n + 1);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (size_t c = 0; c < n; ++c) {
    parent[find(static_cast<int>(nums[4 * c]))] = find(static_cast<int>(nums[4 * c + 2]));
    parent[find(static_cast<int>(nums[4 * c + 1]))] = find(static_cast<int>(nums[4 * c + 3]));
  }
  std::vector<int> lo(2 * n + 1, 1 << 30), hi(2 * n + 1, 0);
  for (int e = 1; e <= static_cast<int>(2 * n); ++e) {
    lo[find(e)] = std::min(lo[find(e)], e);
    hi[find(e)] = std::max(hi[find(e)], e);
  }
  auto next = [&](int e) { return e == hi[find(e)] ? lo[find(e)] : e + 1; };
  KnotDiagram d;
  // Map under "a -> c" for two-edge components, where next() cannot tell the direction.
  std::vector<int> under_next(2 * n + 1, 0);
  for (size_t c = 0; c < n; ++c) under_next[nums[4 * c]] = static_cast<int>(nums[4 * c + 2]);
  for (size_t c = 0; c < n; ++c) {
    const int a = static_cast<int>(nums[4 * c]), b = static_cast<int>(nums[4 * c + 1]),
              cc = static_cast<int>(nums[4 * c + 2]), dd = static_cast<int>(nums[4 * c + 3]);
    if (next(a) != cc && !(a == cc))
      return fail("crossing " + std::to_string(c + 1) + ": under strand " + std::to_string(a) + " -> " +
                  std::to_string(cc) + " is not consecutive along its component");
    int sign;
    if (hi[find(b)] - lo[find(b)] == 1 && b != dd) {
      // Two edges {b, d}: the over passage enters on the edge the under passage left by.
      const bool b_is_in = under_next[dd] == b ? true : under_next[b] == dd ? false : b > dd;
      sign = b_is_in ? -1 : 1;
    } else if (next(dd) == b) {
      sign = 1;
    } else if (next(b) == dd) {
      sign = -1;
    } else {
      return fail("crossing " + std::to_string(c + 1) + ": over strand " + std::to_string(b) + ", " +
                  std::to_string(dd) + " is not consecutive along its component");
    }
    Crossing x{};
    x.index = static_cast<uint32_t>(c + 1);
    x.sign = sign;
    d.crossings.push_back(x);
    d.pd_tuples.push_back({a, b, cc, dd});
    d.writhe += sign;
  }
  std::vector<int> roots;
  for (int e = 1; e <= static_cast<int>(2 * n); ++e)
    if (std::find(roots.begin(), roots.end(), find(e)) == roots.end()) roots.push_back(find(e));
  d.components = static_cast<uint32_t>(roots.size());
  std::ostringstream pd;
  pd << "[";
  for (size_t c = 0; c < n; ++c)
    pd << (c ? "," : "") << "[" << nums[4 * c] << "," << nums[4 * c + 1] << "," << nums[4 * c + 2] << ","
       << nums[4 * c + 3] << "]";
  pd << "]";
  d.pd = n ? pd.str() : "";
  if (n == 0) d.components = 1;
  return d;
}

}  // namespace sb::core::knots
