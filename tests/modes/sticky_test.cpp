// The sticky mode through the ABI: a scripted probe on real plugin geometry, a real
// ShadowFrame and the host's query service.
//   - sheet continuity on the flat torus and the spun trefoil, 10 random 4D views each,
//     along closed paths through every self-intersection curve of the shadow;
//   - no snagging along a fold (silhouette) of the spun trefoil;
//   - the trefoil diagram traversed yields its Gauss code's over/under sequence;
//   - faces kept across views and versions of one topology give the answers of faces
//     asked again, tick for tick;
//   - the Kalman filter beats the raw finite difference on velocity.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include <shadowbench/mode_stats.h>
#include <shadowbench/shadowbench.h>

#include <core/knots/knot_diagram.h>
#include <core/surface_intersections.h>

#include "kalman.h"
#include "test_util.h"

namespace sb::modes_test {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct ModeDriver {
  std::unique_ptr<loader::ModeInstance> mode;
  sb::IModeStats* stats = nullptr;
  uint64_t tick = 0;
  double t = 0, prev[3] = {0, 0, 0};
  bool first = true;
  std::vector<SbEvent> events;

  ModeDriver() : ModeDriver(std::map<std::string, std::string>{}) {}
  explicit ModeDriver(const std::map<std::string, std::string>& params) {
    std::string error;
    mode = harness().host.create_mode("sticky", &error);
    EXPECT_TRUE(mode) << error;
    if (!mode) return;
    for (const auto& [k, v] : params) EXPECT_TRUE(loader::set_param_text(mode->get()->parameters(), k, v, &error)) << error;
    EXPECT_EQ(mode->get()->activate(), SB_OK);
    stats = static_cast<sb::IModeStats*>(mode->get()->query_interface(SB_INTERFACE_MODE_STATS));
    EXPECT_NE(stats, nullptr);
  }
  ~ModeDriver() {
    if (mode) mode->get()->deactivate();
  }
  SbTickOutput step(const SbShadowView& view, const double* p) {
    SbTickInput in{};
    in.struct_size = sizeof in;
    in.probe.struct_size = sizeof in.probe;
    in.probe.dt_s = 1e-3;
    t += 1e-3;
    in.probe.t_s = t;
    in.probe.su_per_m = 10;
    for (int i = 0; i < 3; ++i) {
      in.probe.position[i] = p[i];
      in.probe.velocity[i] = first ? 0 : (p[i] - prev[i]) / 1e-3;
      prev[i] = p[i];
    }
    first = false;
    in.view = &view;
    in.tick_index = tick++;
    SbTickOutput out{};
    out.struct_size = sizeof out;
    EXPECT_EQ(mode->get()->tick(&in, &out), SB_OK);
    for (uint32_t k = 0; k < out.event_count; ++k) events.push_back(out.events[k]);
    return out;
  }
  SbModeStats read() const {
    SbModeStats s{};
    s.struct_size = sizeof s;
    EXPECT_EQ(stats->get_stats(&s), SB_OK);
    return s;
  }
};

// [SECTION] (u, v) point location on a surface's parameter domain

struct UvLocator {
  const core::Surface& s;
  double period_u, period_v;  // 0 when that direction does not wrap
  int bins = 64;
  double u0 = 0, u1 = 1, v0 = 0, v1 = 1;
  std::vector<std::vector<uint32_t>> cells;

  // The face's (u, v) corners unwrapped around its first corner.
  void corners(uint32_t f, glm::dvec2* c) const {
    for (int k = 0; k < 3; ++k) c[k] = s.uv[s.triangles[f][k]];
    for (int k = 1; k < 3; ++k) {
      if (period_u > 0) c[k].x -= period_u * std::round((c[k].x - c[0].x) / period_u);
      if (period_v > 0) c[k].y -= period_v * std::round((c[k].y - c[0].y) / period_v);
    }
  }
  UvLocator(const core::Surface& surf, double pu, double pv) : s(surf), period_u(pu), period_v(pv) {
    u0 = v0 = 1e300, u1 = v1 = -1e300;
    for (const auto& q : s.uv) u0 = std::min(u0, q.x), u1 = std::max(u1, q.x), v0 = std::min(v0, q.y), v1 = std::max(v1, q.y);
    if (period_u > 0) u1 = u0 + period_u;
    if (period_v > 0) v1 = v0 + period_v;
    cells.resize(size_t(bins) * bins);
    for (uint32_t f = 0; f < s.triangles.size(); ++f) {
      glm::dvec2 c[3];
      corners(f, c);
      double lu = std::min({c[0].x, c[1].x, c[2].x}), hu = std::max({c[0].x, c[1].x, c[2].x});
      double lv = std::min({c[0].y, c[1].y, c[2].y}), hv = std::max({c[0].y, c[1].y, c[2].y});
      for (int iu = bin_u(lu); iu <= bin_u(hu) + (period_u > 0 ? 0 : 0); ++iu)
        for (int iv = bin_v(lv); iv <= bin_v(hv); ++iv)
          cells[size_t(((iu % bins) + bins) % bins) * bins + size_t(std::clamp(iv, 0, bins - 1))].push_back(f);
    }
  }
  int bin_u(double u) const { return int(std::floor((u - u0) / (u1 - u0) * bins)); }
  int bin_v(double v) const { return std::clamp(int(std::floor((v - v0) / (v1 - v0) * bins)), 0, bins - 1); }
  glm::dvec2 wrap(glm::dvec2 q) const {
    if (period_u > 0) q.x = u0 + std::fmod(std::fmod(q.x - u0, period_u) + period_u, period_u);
    if (period_v > 0) q.y = v0 + std::fmod(std::fmod(q.y - v0, period_v) + period_v, period_v);
    return q;
  }
  // The face and barycentrics of parameter point q; false when outside the domain.
  bool locate(glm::dvec2 q, uint32_t* face, double* bary) const {
    q = wrap(q);
    const int iu = ((bin_u(q.x) % bins) + bins) % bins, iv = bin_v(q.y);
    double best = -1e300;
    for (uint32_t f : cells[size_t(iu) * bins + iv]) {
      glm::dvec2 c[3];
      corners(f, c);
      for (double shift_u : {0.0, period_u, -period_u}) {
        glm::dvec2 p = q;
        p.x += shift_u;
        const glm::dvec2 e1 = c[1] - c[0], e2 = c[2] - c[0], d = p - c[0];
        const double det = e1.x * e2.y - e1.y * e2.x;
        if (std::abs(det) < 1e-300) continue;
        const double b1 = (d.x * e2.y - d.y * e2.x) / det, b2 = (e1.x * d.y - e1.y * d.x) / det;
        const double b0 = 1 - b1 - b2;
        const double m = std::min({b0, b1, b2});
        if (m > best) {
          best = m;
          *face = f;
          bary[0] = b0, bary[1] = b1, bary[2] = b2;
        }
        if (period_u == 0) break;
      }
    }
    return best > -1e-9;
  }
  glm::dvec2 uv_at(uint32_t f, const double* bary) const {
    glm::dvec2 c[3];
    corners(f, c);
    return wrap(bary[0] * c[0] + bary[1] * c[1] + bary[2] * c[2]);
  }
  // Parameter distance with the wraps.
  double distance(glm::dvec2 a, glm::dvec2 b) const {
    glm::dvec2 d = b - a;
    if (period_u > 0) d.x -= period_u * std::round(d.x / period_u);
    if (period_v > 0) d.y -= period_v * std::round(d.y / period_v);
    return glm::length(d);
  }
  glm::dvec2 delta(glm::dvec2 a, glm::dvec2 b) const {
    glm::dvec2 d = b - a;
    if (period_u > 0) d.x -= period_u * std::round(d.x / period_u);
    if (period_v > 0) d.y -= period_v * std::round(d.y / period_v);
    return d;
  }
};

glm::dvec4 point4(const core::Surface& s, uint32_t f, const double* bary) {
  const auto& t = s.triangles[f];
  return bary[0] * s.positions[t[0]] + bary[1] * s.positions[t[1]] + bary[2] * s.positions[t[2]];
}

bool share_vertex(const core::Surface& s, uint32_t a, uint32_t b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s.triangles[a][i] == s.triangles[b][j]) return true;
  return false;
}

// The barycentrics of shadow point p in the projected triangle f (least squares).
void shadow_bary(const core::Surface& s, uint32_t f, const core::View4& v, const glm::dvec3& p, double* bary) {
  glm::dvec3 q[3];
  for (int k = 0; k < 3; ++k) q[k] = core::project(v, s.positions[s.triangles[f][k]]).position;
  const double pp[3] = {p.x, p.y, p.z}, a[3] = {q[0].x, q[0].y, q[0].z}, b[3] = {q[1].x, q[1].y, q[1].z},
               c[3] = {q[2].x, q[2].y, q[2].z};
  core::closest_on_triangle(pp, a, b, c, bary);
}

struct ContinuityResult {
  size_t ticks = 0, curves = 0, waypoints = 0, crossing_events = 0;
  double max_uv_error = 0;  // in cells
  struct Contact {
    uint32_t face;
    double bary[3];
  };
  std::vector<Contact> contacts;  // per tick
  std::vector<SbEvent> events;    // the mode's, t_s = tick number x 1 ms
};

// Traces a closed (u, v) path through a point of each sheet of every self-intersection
// curve of the shadow, and checks the contact stays on the sheet: faces mesh-adjacent
// tick to tick, the contact's (u, v) within tolerance of the scripted one, no release.
// On frame_of(s, view) unless given a frame of s under view.
ContinuityResult trace_continuity(const std::shared_ptr<const core::Surface>& s, const core::View4& view,
                                  double period_u, double period_v, double cell_u, double cell_v, double pole_margin,
                                  const core::ShadowFrame* given = nullptr,
                                  const std::map<std::string, std::string>& params = {{"alpha", "40"},
                                                                                      {"damping", "0"}}) {
  ContinuityResult res;
  UvLocator loc(*s, period_u, period_v);
  std::unique_ptr<core::ShadowFrame> own = given ? nullptr : frame_of(s, view);
  const core::ShadowFrame* frame = given ? given : own.get();
  const auto curves = core::shadow_self_intersections(*s, view);
  res.curves = curves.size();
  // Waypoints: the first point of each curve, on its near and on its far sheet.
  std::vector<glm::dvec2> way;
  for (const core::ShadowCurve& c : curves) {
    if (c.points.empty() || c.near_face.empty()) continue;
    for (uint32_t f : {c.near_face[0], c.far_face[0]}) {
      double b[3];
      shadow_bary(*s, f, view, c.points[0], b);
      const glm::dvec2 q = loc.uv_at(f, b);
      if (period_v == 0 && (q.y < loc.v0 + pole_margin || q.y > loc.v1 - pole_margin)) continue;
      way.push_back(q);
    }
  }
  res.waypoints = way.size();
  // A start point away from every other sheet, then the waypoints by nearest neighbour.
  glm::dvec2 start(loc.u0 + 0.37 * (loc.u1 - loc.u0), loc.v0 + 0.5 * (loc.v1 - loc.v0));
  {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> uu(0, 1);
    for (int k = 0; k < 200; ++k) {
      glm::dvec2 q(loc.u0 + uu(rng) * (loc.u1 - loc.u0), loc.v0 + (0.2 + 0.6 * uu(rng)) * (loc.v1 - loc.v0));
      uint32_t f;
      double b[3];
      if (!loc.locate(q, &f, b)) continue;
      const core::ShadowPoint sp = core::project(view, point4(*s, f, b));
      SbClosestPoint buf[32];
      uint32_t n = 0;
      const double pp[3] = {sp.position.x, sp.position.y, sp.position.z};
      harness().query.points_within(&frame->abi(), pp, 0.08, buf, 32, &n);
      bool clean = true;
      for (uint32_t i = 0; i < std::min(n, 32u); ++i) clean &= std::abs(buf[i].w - sp.w) < 0.05;
      if (clean) {
        start = q;
        break;
      }
    }
  }
  std::vector<glm::dvec2> order{start};
  std::vector<bool> used(way.size(), false);
  for (size_t k = 0; k < way.size(); ++k) {
    size_t bi = 0;
    double bd = 1e300;
    for (size_t i = 0; i < way.size(); ++i)
      if (!used[i] && loc.distance(order.back(), way[i]) < bd) bd = loc.distance(order.back(), way[i]), bi = i;
    used[bi] = true;
    order.push_back(way[bi]);
  }
  order.push_back(start);  // closed

  ModeDriver d(params);
  const double offset[3] = {0.002, -0.001, 0.0015};  // the hand is never exactly on the surface
  uint32_t last_face = SB_NO_NEIGHBOR;
  bool contact_seen = false;
  const double step = 0.25 * std::min(cell_u, cell_v);
  for (size_t k = 0; k + 1 < order.size(); ++k) {
    const glm::dvec2 a = order[k], dl = loc.delta(a, order[k + 1]);
    const int n = std::max(1, int(std::ceil(glm::length(dl) / step)));
    for (int i = 0; i < n; ++i) {
      const glm::dvec2 q = loc.wrap(a + dl * (double(i) / n));
      uint32_t f;
      double b[3];
      if (!loc.locate(q, &f, b)) continue;
      const core::ShadowPoint sp = core::project(view, point4(*s, f, b));
      const double p[3] = {sp.position.x + offset[0], sp.position.y + offset[1], sp.position.z + offset[2]};
      d.step(frame->abi(), p);
      ++res.ticks;
      const SbModeStats st = d.read();
      if (!contact_seen) {
        EXPECT_EQ(st.in_contact, 1u) << "no first contact";
        if (!st.in_contact) return res;
        contact_seen = true;
      }
      EXPECT_EQ(st.in_contact, 1u) << "released at tick " << res.ticks;
      if (!st.in_contact) return res;
      if (last_face != SB_NO_NEIGHBOR && st.contact_element != last_face) {
        EXPECT_TRUE(share_vertex(*s, last_face, st.contact_element))
            << "jump " << last_face << " -> " << st.contact_element << " at tick " << res.ticks;
      }
      last_face = st.contact_element;
      res.contacts.push_back({st.contact_element, {st.contact_bary[0], st.contact_bary[1], st.contact_bary[2]}});
      const glm::dvec2 got = loc.uv_at(st.contact_element, st.contact_bary);
      const glm::dvec2 err = loc.delta(q, got);
      const double cells = std::max(std::abs(err.x) / cell_u, std::abs(err.y) / cell_v);
      const bool near_pole = period_v == 0 && (q.y < loc.v0 + pole_margin || q.y > loc.v1 - pole_margin);
      if (!near_pole) res.max_uv_error = std::max(res.max_uv_error, cells);
    }
  }
  const SbModeStats st = d.read();
  EXPECT_EQ(st.sheet_jumps, 0u);
  EXPECT_LE(st.local_model_faces_max, 64u);
  res.crossing_events = st.crossing_events;
  res.events = d.events;
  return res;
}

TEST(sticky, sheet_continuity_on_the_flat_torus_over_10_random_views_uv_error_below_2_cells) {
  core::Geometry g = build("flat_torus", {});
  auto s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
  std::mt19937 rng(2024);
  size_t curves = 0, events = 0;
  for (int v = 0; v < 10; ++v) {
    core::View4 view;
    view.rotation = random_rotation(rng);
    const ContinuityResult r = trace_continuity(s, view, 2 * kPi, 2 * kPi, 2 * kPi / 30, 2 * kPi / 30, 0);
    EXPECT_LT(r.max_uv_error, 2.0) << "view " << v;
    EXPECT_EQ(r.waypoints, 2 * r.curves) << "view " << v;
    curves += r.curves;
    events += r.crossing_events;
  }
  EXPECT_GT(curves, 0u) << "the views should show self-intersections";
  EXPECT_GT(events, 0u) << "passing through illusory intersections raises crossing events";
}

// One sheet whose depth climbs fast (w = 5x) and nothing else: within the check's gap the
// sheet's own points differ in w by far more than w_gap, beyond the faces of the walk. The
// check must see they are its own sheet (connected to the contact inside the gap): no
// crossing event, though the probe crosses the whole sheet.
TEST(sticky, a_single_sheet_steep_in_w_raises_no_crossing_event) {
  auto s = std::make_shared<core::Surface>();
  const int n = 100;  // 100 x 100 cells on [-1, 1]^2
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1 + 2.0 * i / n, y = -1 + 2.0 * j / n;
      s->positions.push_back({x, y, 0, 5 * x});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
      s->triangles.push_back({a, b, d});
      s->triangles.push_back({a, d, c});
    }
  std::vector<core::ShadowItemData> items(1);
  items[0].surface = s;
  core::ShadowFrame frame(1, core::View4{}, std::move(items));
  ModeDriver d(std::map<std::string, std::string>{
      {"intersection_gap", "0.1"}, {"slack", "0.001"}, {"check_every", "1"}, {"damping", "0"}});
  for (int k = 0; k <= 2000; ++k) {
    const double t = k / 2000.0;
    const double p[3] = {-0.8 + 1.6 * t, -0.3 + 0.6 * t, 0.002};
    d.step(frame.abi(), p);
  }
  const SbModeStats st = d.read();
  EXPECT_EQ(st.contact_ticks, 2001u);
  EXPECT_EQ(st.crossing_events, 0u);
}

// An older host has no sb.shadow_query.v2: the mode falls back to v1's points_within and
// the same depth filter, and still hears the illusory intersections along the paths.
// (v2 answers from the frame's own self-intersection curves for a lone small surface.)
TEST(sticky, without_shadow_query_v2_the_other_sheet_check_still_raises_crossing_events) {
  core::Geometry g = build("flat_torus", {});
  auto s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
  auto events_over_views = [&] {
    std::mt19937 rng(77);
    size_t events = 0;
    for (int v = 0; v < 4; ++v) {
      core::View4 view;
      view.rotation = random_rotation(rng);
      events += trace_continuity(s, view, 2 * kPi, 2 * kPi, 2 * kPi / 30, 2 * kPi / 30, 0).crossing_events;
    }
    return events;
  };
  const size_t with_v2 = events_over_views();
  harness().services.set(SB_SERVICE_SHADOW_QUERY_V2, nullptr);  // the modes made next see no v2
  const size_t with_v1 = events_over_views();
  harness().services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&harness().query));
  EXPECT_GT(with_v1, 0u);
  EXPECT_GT(with_v2, 0u);
}

// Steps across shared edges from face a to face b (breadth first), at most max_steps.
size_t mesh_steps(const core::SurfaceIndex& idx, uint32_t a, uint32_t b, size_t max_steps) {
  std::vector<uint32_t> seen_at(idx.neighbors.size(), ~0u), ring{a}, next;
  seen_at[a] = 0;
  for (size_t step = 0; step <= max_steps && !ring.empty(); ++step) {
    for (uint32_t f : ring) {
      if (f == b) return step;
      for (int e = 0; e < 3; ++e) {
        const uint32_t g = idx.neighbors[f][e];
        if (g < seen_at.size() && seen_at[g] == ~0u) seen_at[g] = uint32_t(step + 1), next.push_back(g);
      }
    }
    ring.swap(next);
    next.clear();
  }
  return max_steps + 1;
}

struct EventTally {
  size_t events = 0, over = 0, under = 0, between_items = 0;
};

// Walks surfaces[0] (the Clifford torus at 60 x 60) on a frame of all the surfaces that got
// its curves from the exchange's background worker, with a check every tick, and compares
// the mode's crossing events with the passages the curves say the walk made.
void expect_events_are_the_curves_passages(const std::vector<std::shared_ptr<const core::Surface>>& surfaces,
                                           const core::View4& view, int v, EventTally* tally) {
  constexpr double kGap = 0.02;
  const auto& s = surfaces[0];
  core::ShadowFrameExchange frames;
  {
    std::vector<core::ShadowItemData> items;
    for (const auto& x : surfaces) items.push_back({x, nullptr, nullptr, nullptr});
    frames.publish(std::make_unique<core::ShadowFrame>(1, view, std::move(items)));
  }
  ASSERT_TRUE(frames.wait_for_background(60));
  const core::ShadowFrame* frame = frames.latest();
  ASSERT_NE(frame->sheet_crossings(0), nullptr) << "view " << v;
  const ContinuityResult r = trace_continuity(s, view, 2 * kPi, 2 * kPi, 2 * kPi / 60, 2 * kPi / 60, 0, frame,
                                              {{"alpha", "40"}, {"damping", "0"}, {"check_every", "1"}});
  // The truth from one mesh of all the surfaces (item 0's faces first).
  core::Surface all;
  for (const auto& x : surfaces) {
    const uint32_t base = uint32_t(all.positions.size());
    all.positions.insert(all.positions.end(), x->positions.begin(), x->positions.end());
    for (const glm::u32vec3& t : x->triangles) all.triangles.push_back(t + glm::u32vec3(base));
  }
  const auto curves = core::shadow_self_intersections(all, view);
  const core::SurfaceIndex index = core::build_surface_index(all);
  std::vector<std::pair<size_t, int>> expected;  // tick, over (1), under (0), either (-1)
  bool near = false;
  for (size_t k = 0; k < r.contacts.size(); ++k) {
    const core::ShadowPoint c = core::project(view, point4(*s, r.contacts[k].face, r.contacts[k].bary));
    const double p[3] = {c.position.x, c.position.y, c.position.z};
    double best = HUGE_VAL;
    uint32_t near_face = 0, far_face = 0;
    for (const core::ShadowCurve& cc : curves) {
      const size_t n = cc.points.size(), segs = cc.closed ? n : n - 1;
      for (size_t i = 0; i < segs; ++i) {
        const size_t j = (i + 1) % n;
        const double a[3] = {cc.points[i].x, cc.points[i].y, cc.points[i].z};
        const double b[3] = {cc.points[j].x, cc.points[j].y, cc.points[j].z};
        const double t = core::closest_on_segment(p, a, b);
        double d2 = 0;
        for (int e = 0; e < 3; ++e) d2 += (a[e] + t * (b[e] - a[e]) - p[e]) * (a[e] + t * (b[e] - a[e]) - p[e]);
        if (std::sqrt(d2) >= best) continue;
        best = std::sqrt(d2);
        near_face = cc.near_face[i], far_face = cc.far_face[i];
      }
    }
    ASSERT_GT(std::abs(best - kGap), 1e-9) << "tick " << k << " is on the gap's edge: pick another view";
    const bool now = best <= kGap;
    if (now && !near) {
      const size_t to_near = mesh_steps(index, r.contacts[k].face, near_face, 200);
      const size_t to_far = mesh_steps(index, r.contacts[k].face, far_face, 200);
      // Within a step of each other (by a pinch point, where the two sheets are one and
      // the point may lie on more faces of either): either answer.
      const bool clear = to_near > to_far + 1 || to_far > to_near + 1;
      expected.push_back({k, !clear ? -1 : to_near < to_far ? 1 : 0});
      const uint32_t item0 = uint32_t(s->triangles.size());
      tally->between_items += (near_face < item0) != (far_face < item0);
    }
    near = now;
  }
  std::vector<SbEvent> got;
  for (const SbEvent& e : r.events)
    if (e.type == SB_EVENT_CROSSING) got.push_back(e);
  ASSERT_EQ(got.size(), expected.size()) << "view " << v;
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(std::lround(got[i].t_s * 1e3) - 1, long(expected[i].first)) << "view " << v << " event " << i;
    if (expected[i].second >= 0) {
      EXPECT_EQ(got[i].b, expected[i].second) << "view " << v << " event " << i;
    }
    tally->over += expected[i].second == 1;
    tally->under += expected[i].second == 0;
  }
  tally->events += expected.size();
}

std::shared_ptr<const core::Surface> clifford_60() {
  core::Geometry g = build("flat_torus", {{"resolution_u", "60"}, {"resolution_v", "60"}});
  return std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
}

// A surface too large for the frame to compute its shadow's self-intersection curves at
// publish gets them from the exchange's background worker; from then on the mode's
// crossing events are the walk's passages into those curves' gap, one for one: at the
// ticks where the contact point comes within intersection_gap of a curve (brute force over
// every curve segment here), over when the contact's sheet is the upper one there (the
// curve's upper face is fewer mesh steps from the contact face than its lower face). The
// paths pass every curve's end, a pinch point, where the two sheets become one.
TEST(sticky, on_a_large_surface_crossing_events_are_the_passages_through_the_background_curves_one_for_one) {
  const auto s = clifford_60();
  ASSERT_GT(s->triangles.size(), core::ShadowFrame::kSheetCrossingsMaxTriangles);
  std::mt19937 rng(5);
  EventTally tally;
  for (int v = 0; v < 12; ++v) {
    core::View4 view;
    view.rotation = random_rotation(rng);
    expect_events_are_the_curves_passages({s}, view, v, &tally);
  }
  EXPECT_GE(tally.events, 20u);
  EXPECT_GE(tally.over, 5u);  // both sheets are walked on, and most answers are clear
  EXPECT_GE(tally.under, 5u);
}

// Two surfaces (a second, smaller Clifford torus turned in R^4: disjoint from the first,
// their shadows cross): the passages through the curves between them are events too, and
// over/under says whether the walked surface is the upper one there.
TEST(sticky, crossing_events_between_two_surfaces_are_the_passages_through_the_curves_between_them) {
  const auto s = clifford_60();
  auto other = std::make_shared<core::Surface>();
  {
    core::Geometry g = build("flat_torus", {{"resolution_u", "40"}, {"resolution_v", "40"}});
    *other = std::move(g.surfaces.at(0));
    const glm::dmat4 turn = core::so4_from_angles({0.4, -0.3, 0.8, 0.2, -0.6, 0.5});
    for (glm::dvec4& p : other->positions) p = 0.9 * (turn * p);
  }
  std::mt19937 rng(8);
  EventTally tally;
  for (int v = 0; v < 6; ++v) {
    core::View4 view;
    view.rotation = random_rotation(rng);
    expect_events_are_the_curves_passages({s, other}, view, v, &tally);
  }
  EXPECT_GE(tally.between_items, 5u);
  EXPECT_GE(tally.over, 5u);
  EXPECT_GE(tally.under, 5u);
}

TEST(sticky, sheet_continuity_on_the_spun_trefoil_over_10_random_views_uv_error_below_2_cells) {
  core::Geometry g = build("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}});  // 2800 triangles
  auto s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
  ASSERT_NEAR(double(s->triangles.size()), 2800, 60);  // Table 4.1's size (2760: the poles are fans)
  std::mt19937 rng(4048);
  size_t curves = 0;
  for (int v = 0; v < 10; ++v) {
    core::View4 view;
    view.rotation = random_rotation(rng);
    const ContinuityResult r = trace_continuity(s, view, 2 * kPi, 0, 2 * kPi / 20, 1.0 / 70, 3.0 / 70);
    EXPECT_LT(r.max_uv_error, 2.0) << "view " << v;
    curves += r.curves;
  }
  EXPECT_GT(curves, 0u);
}

// [SECTION] No snagging at a fold

TEST(sticky, a_path_along_a_fold_of_the_spun_trefoil_keeps_contact_all_along) {
  core::Geometry g = build("spun_knot", {{"resolution_u", "20"}, {"resolution_v", "70"}});
  auto s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
  core::View4 view;
  std::mt19937 rng(99);
  view.rotation = random_rotation(rng);
  auto frame = frame_of(s, view);
  const auto nb = core::triangle_adjacency(*s);
  // Silhouette (fold) edges: the two faces' projected normals face the screen oppositely.
  auto nz = [&](uint32_t f) {
    glm::dvec3 q[3];
    for (int k = 0; k < 3; ++k) q[k] = core::project(view, s->positions[s->triangles[f][k]]).position;
    return glm::cross(q[1] - q[0], q[2] - q[0]).z;
  };
  std::map<uint32_t, std::vector<uint32_t>> graph;  // vertex -> fold neighbours
  for (uint32_t f = 0; f < nb.size(); ++f)
    for (int e = 0; e < 3; ++e) {
      const uint32_t h = nb[f][e];
      if (h == core::kNoNeighbor || h < f || nz(f) * nz(h) >= 0) continue;
      const uint32_t a = s->triangles[f][e], b = s->triangles[f][(e + 1) % 3];
      graph[a].push_back(b);
      graph[b].push_back(a);
    }
  ASSERT_FALSE(graph.empty()) << "no fold in this view";
  // The longest greedy chain of fold edges.
  std::vector<uint32_t> best;
  for (const auto& [v0, _] : graph) {
    std::vector<uint32_t> chain{v0};
    std::set<uint32_t> seen{v0};
    for (;;) {
      uint32_t next = UINT32_MAX;
      for (uint32_t w : graph[chain.back()])
        if (!seen.count(w)) { next = w; break; }
      if (next == UINT32_MAX) break;
      chain.push_back(next);
      seen.insert(next);
    }
    if (chain.size() > best.size()) best = chain;
  }
  ASSERT_GE(best.size(), 5u) << "fold chain too short to test";
  ModeDriver d(std::map<std::string, std::string>{{"alpha", "40"}});
  size_t ticks = 0;
  for (size_t k = 0; k + 1 < best.size(); ++k) {
    const glm::dvec3 a = core::project(view, s->positions[best[k]]).position;
    const glm::dvec3 b = core::project(view, s->positions[best[k + 1]]).position;
    const int n = std::max(1, int(std::ceil(glm::length(b - a) / 0.002)));
    for (int i = 0; i < n; ++i) {
      // Just off the fold towards the viewer, where a proxy would snag on the edge.
      const glm::dvec3 p3 = a + (b - a) * (double(i) / n) + glm::dvec3(0, 0, 0.003);
      const double p[3] = {p3.x, p3.y, p3.z};
      d.step(frame->abi(), p);
      ++ticks;
      ASSERT_EQ(d.read().in_contact, 1u) << "lost contact at tick " << ticks << " of the fold path";
    }
  }
  const SbModeStats st = d.read();
  EXPECT_EQ(st.contact_ticks, ticks);
  EXPECT_EQ(st.sheet_jumps, 0u);
  size_t releases = 0;
  for (const SbEvent& e : d.events) releases += e.type == SB_EVENT_RELEASE;
  EXPECT_EQ(releases, 0u);
}

// [SECTION] Knot diagram: over/under events in Gauss code order

TEST(sticky, a_traversal_of_the_trefoil_diagram_yields_its_gauss_code_over_under_sequence_in_order) {
  core::Geometry g = build("knot", {{"name", "3_1"}});
  auto c = std::make_shared<const core::Curve>(g.curves.at(0));
  std::vector<core::ShadowItemData> items(1);
  items[0].curve = c;
  core::View4 view;
  core::ShadowFrame f(1, view, std::move(items));
  std::string error;
  auto diagram = core::knots::analyse({c.get()}, view, &error);
  ASSERT_TRUE(diagram) << error;
  ASSERT_EQ(diagram->crossings.size(), 3u);
  ModeDriver d;
  const size_t n = c->positions.size();
  // The probe follows the diagram (x, y) at a fixed depth: the 2D diagram is what is felt.
  for (size_t i = 0; i <= n; ++i) {
    const glm::dvec4 a = c->positions[i % n], b = c->positions[(i + 1) % n];
    for (int k = 0; k < 4; ++k) {
      if (i == n && k > 0) break;
      const glm::dvec4 q = a + (b - a) * (k / 4.0);
      const core::ShadowPoint sp = core::project(view, q);
      const double p[3] = {sp.position.x + 0.001, sp.position.y, 0.0};
      d.step(f.abi(), p);
    }
  }
  std::vector<std::pair<int, int>> got, want;
  for (const SbEvent& e : d.events)
    if (e.type == SB_EVENT_CROSSING) got.push_back({e.a, e.b});
  for (const core::knots::Passage& p : diagram->passages.at(0)) want.push_back({int(p.crossing), p.over ? 1 : 0});
  EXPECT_EQ(got, want) << "gauss code " << diagram->gauss;
  EXPECT_EQ(want.size(), 6u);
  EXPECT_EQ(d.read().in_contact, 1u);
}

// [SECTION] Predictive assistance

// A probe path over surface s under view: from face centroid to a neighbour's centroid
// through their shared edge's midpoint, a random number of ticks a hop (1 to 40: fast
// and slow stretches), off the surface by an offset that drifts and a jitter of random
// size each tick.
std::vector<glm::dvec3> random_probe_path(const core::Surface& s, const core::View4& view, size_t ticks, uint32_t seed) {
  const auto nb = core::triangle_adjacency(s);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  auto centroid = [&](uint32_t f) {
    const auto& t = s.triangles[f];
    return (s.positions[t[0]] + s.positions[t[1]] + s.positions[t[2]]) / 3.0;
  };
  std::vector<glm::dvec3> path;
  uint32_t f = uint32_t(rng() % s.triangles.size());
  glm::dvec3 offset(0.002, -0.001, 0.0015);
  while (path.size() < ticks) {
    const int e = int(rng() % 3);
    const uint32_t g = nb[f][e];
    if (g == core::kNoNeighbor) continue;
    const auto& t = s.triangles[f];
    const glm::dvec4 a = centroid(f), mid = 0.5 * (s.positions[t[e]] + s.positions[t[(e + 1) % 3]]), b = centroid(g);
    const int n = 1 + int(rng() % 40);
    const double jitter = std::pow(10.0, -6 + 3 * (u(rng) + 1) / 2);  // 1e-6 to 1e-3 su
    for (int i = 0; i < 2 * n && path.size() < ticks; ++i) {
      const double x = double(i % n) / n;
      const glm::dvec4 q = i < n ? a + (mid - a) * x : mid + (b - mid) * x;
      offset += 1e-4 * glm::dvec3(u(rng), u(rng), u(rng));
      offset = glm::clamp(offset, -0.01, 0.01);
      path.push_back(core::project(view, q).position + offset + jitter * glm::dvec3(u(rng), u(rng), u(rng)));
    }
    f = g;
  }
  return path;
}

// The mode keeps each face's vertices and neighbours while the item's topology stays (its
// id and topology version): the same contact faces, barycentrics, depths, forces and
// events, tick for tick, as a mode shown the same frames with the topology version bumped
// in each (so it asks the host for every face again), over random probe paths on three
// surfaces (the flat torus and the spun trefoil, whose frames carry their sheet crossings,
// and the 60 x 60 Clifford torus, whose check searches the shadow), a new frame every 24
// ticks with the view turned and 20 random vertices moved (a new geometry version), and
// halfway a new topology (the triangles in another order, its topology version bumped).
TEST(sticky, faces_kept_across_views_and_versions_of_one_topology_give_the_answers_of_faces_asked_again) {
  const std::vector<std::shared_ptr<const core::Surface>> surfaces = {
      std::make_shared<const core::Surface>(std::move(build("flat_torus", {}).surfaces.at(0))), test::spun_trefoil(),
      clifford_60()};
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1, 1);
  size_t ticks = 0, contact = 0, crossings = 0;
  for (size_t k = 0; k < surfaces.size(); ++k) {
    core::View4 view;
    view.rotation = random_rotation(rng);
    const auto path = random_probe_path(*surfaces[k], view, 1920, uint32_t(200 + k));
    // f = 40 (x - p), at most 3 N: the contact point x from the force.
    const std::map<std::string, std::string> params = {{"alpha", "40"}, {"damping", "0"}, {"max_force", "3"}};
    ModeDriver kept(params), asked(params);
    auto moved = std::make_shared<core::Surface>(*surfaces[k]);
    core::View4 turned = view;
    std::unique_ptr<core::ShadowFrame> kept_frame, asked_frame;
    uint64_t version = 0, topology = 1;
    for (size_t i = 0; i < path.size(); ++i) {
      if (i % 24 == 0) {
        ++version;
        auto next = std::make_shared<core::Surface>(*moved);
        for (int m = 0; m < 20; ++m) {
          glm::dvec4& x = next->positions[rng() % next->positions.size()];
          x += 1e-3 * glm::dvec4(u(rng), u(rng), u(rng), u(rng));
        }
        if (i == path.size() / 2) {  // halfway: the same shape, its triangles in another order
          std::shuffle(next->triangles.begin(), next->triangles.end(), rng);
          next->grid_u = next->grid_v = 0;
          topology = 2;
        }
        moved = next;
        turned.rotation = core::plane_rotation(core::Plane::XW, 1e-4 * double(i)) * view.rotation;
        auto frame_with = [&](uint64_t topology_version) {
          std::vector<core::ShadowItemData> items(1);
          items[0].surface = moved;
          items[0].id = 7, items[0].geometry_version = version, items[0].topology_version = topology_version;
          return std::make_unique<core::ShadowFrame>(version, turned, std::move(items));
        };
        kept_frame = frame_with(topology);
        asked_frame = frame_with(version);
      }
      const double p[3] = {path[i].x, path[i].y, path[i].z};
      const SbTickOutput a = kept.step(kept_frame->abi(), p), b = asked.step(asked_frame->abi(), p);
      const SbModeStats sa = kept.read(), sb = asked.read();
      ++ticks;
      contact += sa.in_contact;
      ASSERT_EQ(sa.in_contact, sb.in_contact) << "surface " << k << " tick " << i;
      ASSERT_EQ(sa.contact_element, sb.contact_element) << "surface " << k << " tick " << i;
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(sa.contact_bary[c], sb.contact_bary[c]) << "surface " << k << " tick " << i;
        ASSERT_EQ(a.force_n[c], b.force_n[c]) << "surface " << k << " tick " << i;
      }
      ASSERT_EQ(sa.contact_w, sb.contact_w) << "surface " << k << " tick " << i;
      ASSERT_EQ(a.event_count, b.event_count) << "surface " << k << " tick " << i;
      if (sa.in_contact) {  // and the contact point is on the face the frame names so
        const auto& t = moved->triangles.at(sa.contact_element);
        glm::dvec3 x(0);
        for (int c = 0; c < 3; ++c) x += sa.contact_bary[c] * core::project(turned, moved->positions[t[c]]).position;
        glm::dvec3 f = 40.0 * (x - path[i]);
        if (glm::length(f) > 3) f *= 3 / glm::length(f);  // max_force
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(a.force_n[c], f[c], 1e-9) << "surface " << k << " tick " << i;
      }
      for (uint32_t e = 0; e < a.event_count; ++e) {
        EXPECT_EQ(a.events[e].type, b.events[e].type);
        EXPECT_EQ(a.events[e].a, b.events[e].a);
        EXPECT_EQ(a.events[e].b, b.events[e].b);
      }
    }
    const SbModeStats sa = kept.read(), sb = asked.read();
    EXPECT_EQ(sa.crossing_events, sb.crossing_events);
    EXPECT_EQ(sa.local_model_faces_median, sb.local_model_faces_median);
    EXPECT_EQ(sa.local_model_faces_max, sb.local_model_faces_max);
    crossings += sa.crossing_events;
  }
  EXPECT_GT(contact, ticks * 9 / 10);  // the paths stay on the surfaces
  EXPECT_GE(crossings, 5u);            // and pass other sheets
}

TEST(sticky, predictive_force_lies_in_the_contact_facet_and_pulls_along_the_motion) {
  core::Geometry g = build("flat_torus", {});
  auto s = std::make_shared<const core::Surface>(std::move(g.surfaces.at(0)));
  core::View4 view;
  std::mt19937 rng(8);
  view.rotation = random_rotation(rng);
  auto frame = frame_of(s, view);
  const std::map<std::string, std::string> base{{"alpha", "5"}, {"damping", "0"}, {"max_force", "20"}};
  auto with = base;
  with["predictive"] = "true";
  with["kp"] = "50";
  with["kv"] = "0";
  ModeDriver off(base), on(with);
  UvLocator loc(*s, 2 * kPi, 2 * kPi);
  double along = 0, max_normal = 0;
  int n = 0;
  for (int i = 0; i < 600; ++i) {
    const glm::dvec2 q(0.3 + 0.002 * i, 1.0 + 0.001 * i);  // steady motion over the surface
    uint32_t f;
    double b[3];
    ASSERT_TRUE(loc.locate(q, &f, b));
    const core::ShadowPoint sp = core::project(view, point4(*s, f, b));
    const double p[3] = {sp.position.x + 0.001, sp.position.y, sp.position.z};
    const SbTickOutput a = off.step(frame->abi(), p), c = on.step(frame->abi(), p);
    const SbModeStats st = on.read();
    ASSERT_EQ(st.in_contact, 1u);
    glm::dvec3 tq[3];
    for (int k = 0; k < 3; ++k) tq[k] = core::project(view, s->positions[s->triangles[st.contact_element][k]]).position;
    const glm::dvec3 nrm = glm::normalize(glm::cross(tq[1] - tq[0], tq[2] - tq[0]));
    const glm::dvec3 diff(c.force_n[0] - a.force_n[0], c.force_n[1] - a.force_n[1], c.force_n[2] - a.force_n[2]);
    if (i < 100) continue;  // the filter settles
    max_normal = std::max(max_normal, std::abs(glm::dot(diff, nrm)));
    // Direction of motion: the next scripted point minus this one.
    uint32_t f2;
    double b2[3];
    ASSERT_TRUE(loc.locate(q + glm::dvec2(0.002, 0.001), &f2, b2));
    const glm::dvec3 ahead = core::project(view, point4(*s, f2, b2)).position - sp.position;
    along += glm::dot(diff, glm::normalize(ahead));
    ++n;
  }
  EXPECT_LT(max_normal, 1e-9) << "the predictive force must be projected onto the facet";
  EXPECT_GT(along / n, 0.0) << "it should pull ahead along the motion";
}

// [SECTION] Kalman filter

TEST(sticky, kalman_velocity_error_is_at_least_5_times_below_the_finite_difference) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 1e-4);  // 0.1 mm-scale jitter in su
  const double T = 1e-3, r = 1e-8, q = 200;
  sb::sticky::Kalman1 k;
  double prev = 0, err_fd = 0, err_kf = 0;
  int n = 0;
  for (int i = 0; i < 5000; ++i) {
    const double t = i * T;
    const double p = 0.1 * std::sin(2 * kPi * 0.7 * t), v = 0.1 * 2 * kPi * 0.7 * std::cos(2 * kPi * 0.7 * t);
    const double y = p + noise(rng);
    sb::sticky::kalman_step(k, y, T, q, r);
    if (i > 500) {  // after the filter has settled
      const double fd = (y - prev) / T;
      err_fd += (fd - v) * (fd - v);
      err_kf += (k.v - v) * (k.v - v);
      ++n;
    }
    prev = y;
  }
  const double rms_fd = std::sqrt(err_fd / n), rms_kf = std::sqrt(err_kf / n);
  std::printf("velocity rms error: finite difference %.4f, Kalman %.4f su/s (ratio %.1f)\n", rms_fd, rms_kf,
              rms_fd / rms_kf);
  EXPECT_LT(rms_kf * 5, rms_fd);
  // And the covariance stays positive (the Riccati form, not the printed S_z^-1 one).
  EXPECT_GT(k.q00, 0);
  EXPECT_GT(k.q11, 0);
}

}  // namespace
}  // namespace sb::modes_test
