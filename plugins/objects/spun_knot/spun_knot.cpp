// spun_knot: Artin's spun knot and Zeeman's k-twist-spun knot of any catalogue knot, a
// closed, smooth, embedded 2-sphere in R^4 (thesis 4.x, 6.2.3.2; Figures 4.12c-d, 5.3).
//
// Construction (E. Artin 1925, "Zur Isotopie zweidimensionaler Flaechen im R_4";
// E. C. Zeeman 1965, "Twisting spun knots", Trans. AMS 115):
//  1. The closed catalogue knot K (plugins/shared/knot_curves.h) is opened at a point P
//     of maximal distance from its centroid O. In a frame with O = 0 and P on the
//     negative z axis, K minus a short window around P lies in the ball |x| <= |P|.
//  2. The knotted arc: from the spin plane, up the z axis to E1 = (0,0,-rho1), a smooth
//     (Hermite) join to one cut end, the body of K, from the other cut end a circular U
//     (radius 0.22, curvature 4.5) turning down and back outside the ball, a join out to
//     the sphere of radius rho2 > rho1, a meridian of that sphere over to the top, a join
//     back onto the axis at E2 = (0,0,rho2 + m), up the axis, a half circle over, and
//     straight down to the spin plane outside everything. Closing the arc through the
//     plane gives K back (the detour runs outside the ball), so the arc is knotted.
//  3. Spinning: with x3 = z - z_plane >= 0, (x, y, x3) -> (x, y, x3 cos t, x3 sin t).
//     The arc meets the plane x3 = 0 only at its ends, orthogonally, where the surface
//     closes with two smooth poles.
//  4. Twist spinning: while spinning by t, the part of the arc between E1 and E2 (the
//     "tangle", the knotted ball pair) is rotated by k t about the z axis, which holds its
//     two ends fixed. k = 0 is the plain spun knot; Zeeman: the 1-twist spun knot is
//     unknotted, the k-twist spun trefoil for k >= 2 is knotted (fibred).
//  Embedded: at each t the arc is embedded in the open half-space (the rotated tangle
//  stays inside the solid swept about the axis, which the rest of the arc avoids), and
//  different t give different half-planes.
//
// Mesh: (u, v) = (t, s), t in [0, 2 pi) wrapping, s in [0, 1] along the arc;
// the two arc ends are the poles; s spends samples on length and on turning alike. Default 24 x 120: 5712 triangles (Table 4.1: 2800).
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "knot_curves.h"
#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;
using V3 = std::array<double, 3>;

V3 operator+(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 operator-(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 operator*(double s, const V3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot3(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double len3(const V3& a) { return std::sqrt(dot3(a, a)); }
V3 unit3(const V3& a) { return (1.0 / len3(a)) * a; }
V3 cross3(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The knotted arc as a dense polyline, each point flagged when it belongs to the tangle.
struct Arc {
  std::vector<V3> p;
  std::vector<char> tangle;
  double z_plane = 0;
  void add(const V3& q, bool in_tangle) {
    if (!p.empty() && len3(q - p.back()) < 1e-12) return;
    p.push_back(q);
    tangle.push_back(in_tangle);
  }
};

V3 hermite(const V3& p0, const V3& m0, const V3& p1, const V3& m1, double t) {
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * m1;
}

void add_hermite(Arc* arc, const V3& p0, const V3& d0, const V3& p1, const V3& d1, int n) {
  const double d = len3(p1 - p0);
  const V3 m0 = d * unit3(d0), m1 = d * unit3(d1);
  for (int i = 1; i <= n; ++i) arc->add(hermite(p0, m0, p1, m1, double(i) / n), true);
}

// Steps 1 and 2 above. xyz: the closed knot, 3 doubles per point.
bool knotted_arc(const std::vector<double>& xyz, Arc* arc, std::string* error) {
  const size_t n = xyz.size() / 3;
  if (n < 16) {
    *error = "the knot curve has too few points";
    return false;
  }
  V3 o{0, 0, 0};
  for (size_t i = 0; i < n; ++i) o = o + V3{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
  o = (1.0 / double(n)) * o;
  std::vector<V3> k(n);
  size_t ip = 0;
  for (size_t i = 0; i < n; ++i) {
    k[i] = V3{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]} - o;
    if (len3(k[i]) > len3(k[ip])) ip = i;
  }
  // A right-handed frame (h1, h2, -nhat) with nhat towards P: P goes to (0, 0, -|P|) and
  // chirality is kept (mirror images stay mirrored).
  const V3 nhat = unit3(k[ip]);
  const V3 helper = std::abs(nhat[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
  const V3 h1 = unit3(cross3(helper, nhat));
  const V3 h2 = cross3(-1.0 * nhat, h1);
  for (V3& q : k) q = V3{dot3(q, h1), dot3(q, h2), -dot3(q, nhat)};
  const double r_p = len3(k[ip]);
  // The window around P: about 4% of the length on each side, at least 3 points.
  double total = 0;
  for (size_t i = 0; i < n; ++i) total += len3(k[(i + 1) % n] - k[i]);
  size_t w = 3;
  for (double acc = 0; acc < 0.04 * total && w < n / 8; ++w) acc += len3(k[(ip + w + 1) % n] - k[(ip + w) % n]);
  auto at = [&](long i) { return k[size_t(((i % long(n)) + long(n)) % long(n))]; };
  auto dir = [&](long i) { return unit3(at(i + 1) - at(i - 1)); };
  const long c1 = long(ip + w), c2 = long(ip + n - w);
  const double rho1 = r_p + 0.35, rho2 = r_p + 0.6, lift = 0.35;
  const double gap = 0.3;  // length of the first straight piece on the axis
  arc->z_plane = -rho1 - gap;
  const int seg = 160;  // points per join: the polyline's own corners stay far below the mesh's
  // From the plane up the axis to E1, then onto the body at c1.
  const V3 e1{0, 0, -rho1};
  arc->add({0, 0, arc->z_plane}, false);
  for (int i = 1; i <= 16; ++i) arc->add({0, 0, arc->z_plane + gap * i / 16}, false);
  add_hermite(arc, e1, {0, 0, 1}, at(c1), dir(c1), seg);
  for (long i = c1 + 1; i <= c2; ++i) arc->add(at(i), true);
  // Out to the sphere of radius rho2 on the side of c2, over the top along a meridian.
  V3 hh{at(c2)[0], at(c2)[1], 0};
  hh = len3(hh) > 1e-9 ? unit3(hh) : V3{1, 0, 0};
  const double a1 = PI - 0.6;
  auto meridian = [&](double a) { return rho2 * (std::sin(a) * hh + V3{0, 0, -std::cos(a)}); };
  auto meridian_dir = [&](double a) { return std::cos(a) * hh + V3{0, 0, std::sin(a)}; };
  // The body arrives at c2 heading for the window (towards the axis); the way out turns
  // back in a wide U below c2, outside the knot's ball (radius > r_p), so curvature stays
  // bounded (a single Hermite c2 -> meridian made a hairpin of radius ~0.06 here).
  // The U is a circle of radius r_u curving downwards, left where it heads most along hh.
  const V3 t2 = dir(c2), p2 = at(c2);
  const V3 nu = unit3(V3{0, 0, -1} + t2[2] * t2);  // -z made orthogonal to t2
  const double r_u = 0.22, phi_u = std::atan2(dot3(nu, hh), dot3(t2, hh));
  auto u_turn = [&](double f) { return p2 + r_u * std::sin(f) * t2 + r_u * (1 - std::cos(f)) * nu; };
  for (int i = 1; i <= seg; ++i) arc->add(u_turn(phi_u * i / seg), true);
  // The meridian starts a little above the U's end, so the join to it only climbs.
  const double a0 = std::acos(std::clamp(-(u_turn(phi_u)[2] + 0.1) / rho2, -1.0, 1.0));
  add_hermite(arc, u_turn(phi_u), std::cos(phi_u) * t2 + std::sin(phi_u) * nu, meridian(a0), meridian_dir(a0), seg);
  for (int i = 1; i <= 4 * seg; ++i) arc->add(meridian(a0 + (a1 - a0) * i / (4 * seg)), true);
  const V3 e2{0, 0, rho2 + lift};
  add_hermite(arc, meridian(a1), meridian_dir(a1), e2, {0, 0, 1}, seg);
  // The tangle's reach from the axis and its top: the rest of the arc stays clear.
  double reach = 0, top = e2[2];
  for (size_t i = 0; i < arc->p.size(); ++i)
    if (arc->tangle[i]) {
      reach = std::max(reach, std::hypot(arc->p[i][0], arc->p[i][1]));
      top = std::max(top, arc->p[i][2]);
    }
  arc->tangle.back() = false;  // E2 itself is on the axis
  const double z_top = top + 0.3, r_s = 0.5 * (reach + 0.6);
  for (int i = 1; i <= 4; ++i) arc->add({0, 0, e2[2] + (z_top - e2[2]) * i / 4}, false);
  const V3 d = -1.0 * hh;  // turn over away from the meridian
  for (int i = 1; i <= 2 * seg; ++i) {
    const double f = PI * i / (2 * seg);
    arc->add(r_s * (1 - std::cos(f)) * d + V3{0, 0, z_top + r_s * std::sin(f)}, false);
  }
  const int down = 3 * seg;
  for (int i = 1; i <= down; ++i)
    arc->add(2 * r_s * d + V3{0, 0, z_top + (arc->z_plane - z_top) * i / down}, false);
  return true;
}

enum Param : uint32_t { KNOT, MIRROR, TWIST, RES_T, RES_S, SCALE };

class SpunKnot final : public sb::IObject {
 public:
  explicit SpunKnot(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("knot", "Knot (catalogue name)", "3_1", SB_PARAM_REBUILD),
                 sb::param_bool("mirror", "Mirror image", false, SB_PARAM_REBUILD),
                 sb::param_int("twist", "Twists k (Zeeman; 0 = Artin's spun knot)", -12, 12, 0, SB_PARAM_REBUILD),
                 sb::param_int("resolution_u", "Steps of the spin angle", 3, 512, 24, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps along the arc", 8, 2048, 120, SB_PARAM_REBUILD),
                 sb::param_double("scale", "Scale", 0.01, 100, 0.5, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "spun_knot build", [&]() -> int32_t {
      std::vector<double> xyz;
      std::string error;
      if (!sb::knots::knot_curve(params_.text(KNOT), params_.value(MIRROR) != 0, 1200, &xyz, &error)) {
        host_->log(SB_LOG_ERROR, ("spun_knot: knot '" + params_.text(KNOT) + "': " + error).c_str());
        return SB_ERR_INVALID_ARGUMENT;
      }
      Arc arc;
      if (!knotted_arc(xyz, &arc, &error)) {
        host_->log(SB_LOG_ERROR, ("spun_knot: " + error).c_str());
        return SB_ERR_INVALID_ARGUMENT;
      }
      // Resample: s in [0, 1] runs along the arc with density proportional to length plus
      // turning (half the samples each), so tight bends of the knot get their share.
      const size_t np = arc.p.size();
      std::vector<double> seg(np, 0.0), turn(np, 0.0);
      double length = 0, turning = 0;
      for (size_t i = 1; i < np; ++i) {
        seg[i] = len3(arc.p[i] - arc.p[i - 1]);
        length += seg[i];
        if (i + 1 < np) {
          const double c = dot3(unit3(arc.p[i] - arc.p[i - 1]), unit3(arc.p[i + 1] - arc.p[i]));
          turn[i] = std::acos(std::clamp(c, -1.0, 1.0));
          turning += turn[i];
        }
      }
      const double beta = turning > 0 ? length / turning : 0;
      std::vector<double> cum(np, 0.0);  // cost from the start, cost of segment i = len + beta * turn
      for (size_t i = 1; i < np; ++i) cum[i] = cum[i - 1] + seg[i] + 0.5 * beta * (turn[i - 1] + turn[i]);
      const double cost = cum.back();
      struct ArcPoint {
        V3 p, t;
        bool tangle;
      };
      auto arc_at = [&](double s) {
        const double target = std::clamp(s, 0.0, 1.0) * cost;
        size_t i = size_t(std::upper_bound(cum.begin(), cum.end(), target) - cum.begin());
        i = std::clamp<size_t>(i, 1, np - 1);
        const double f = (target - cum[i - 1]) / std::max(cum[i] - cum[i - 1], 1e-300);
        ArcPoint a;
        a.p = arc.p[i - 1] + f * (arc.p[i] - arc.p[i - 1]);
        const size_t lo = i >= 2 ? i - 2 : 0, hi = std::min(i + 1, np - 1);
        // d/ds: the unit tangent times d(length)/ds = cost * (segment length / segment cost).
        a.t = (cost * seg[i] / std::max(cum[i] - cum[i - 1], 1e-300)) * unit3(arc.p[hi] - arc.p[lo]);
        a.tangle = arc.tangle[i - 1] && arc.tangle[i];
        return a;
      };
      const int k = int(params_.value(TWIST));
      const double sc = params_.value(SCALE), zp = arc.z_plane;
      // Steps 3 and 4: point (t, s) of the twist-spun surface and its derivatives.
      auto f = [&](double t, double s) {
        const ArcPoint a = arc_at(s);
        V3 q = a.p, dq = a.t, dphi{0, 0, 0};
        if (a.tangle && k != 0) {
          const double c = std::cos(k * t), sn = std::sin(k * t);
          q = {c * a.p[0] - sn * a.p[1], sn * a.p[0] + c * a.p[1], a.p[2]};
          dq = {c * a.t[0] - sn * a.t[1], sn * a.t[0] + c * a.t[1], a.t[2]};
          dphi = {-double(k) * q[1], double(k) * q[0], 0};  // d/dt of the twist
        }
        const double x3 = q[2] - zp, ct = std::cos(t), st = std::sin(t);
        sg::Sample out;
        out.p = {sc * q[0], sc * q[1], sc * x3 * ct, sc * x3 * st};
        out.du = {sc * dphi[0], sc * dphi[1], -sc * x3 * st, sc * x3 * ct};
        out.dv = {sc * dq[0], sc * dq[1], sc * dq[2] * ct, sc * dq[2] * st};
        return out;
      };
      sg::GridSpec g;
      g.nu = uint32_t(params_.value(RES_T));
      g.nv = uint32_t(params_.value(RES_S));
      g.u1 = 2 * PI;
      g.identify = sg::sphere_rule(g.nu, g.nv);
      g.pole_v0 = g.pole_v1 = true;
      sg::Mesh m;
      sg::build_grid(g, f, &m);
      const SbSurface s = m.surface(k == 0 ? "spun knot" : "twist-spun knot",
                                    SB_SURFACE_WRAP_U | SB_SURFACE_CLOSED | SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED,
                                    2);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "spun_knot", "Spun and twist-spun knot", "1.0.0",
                  "Artin's spun knot and Zeeman's k-twist-spun knot of a catalogue knot: a knotted 2-sphere in R^4.", sb::create_instance<SpunKnot>);
