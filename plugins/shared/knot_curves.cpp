// knot_curves: the knot and link catalogue as smooth closed curves (docs/KNOT_CATALOGUE.md).
//
// Most entries are closed braids (Alexander's theorem; thesis 2.x uses the same pictures):
// strand position k runs on the circle of radius R0 + k d about the z axis, the braid
// runs counterclockwise in theta, and generator sigma_i exchanges positions i-1 and i in
// one angular slot. Seen from +z (x right, y up) the inner strand is the braid's left, so
// sigma_i > 0 (the inner strand passes over, z > 0) is a positive crossing. The exchange
// uses the quintic smoothstep h(s) = 6s^5 - 15s^4 + 10s^3 for the radius and the bump
// 64 s^3 (1-s)^3 for z: both have zero first and second derivatives at the slot ends, so
// the curve is C^2 and the closure joins smoothly.
#include "knot_curves.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "sb_math.h"

namespace sb::knots {
namespace {

using sb::math::TAU;

struct Braid {
  const char* name;
  int strands;
  std::vector<int> word;  // +i = sigma_i, -i = sigma_i^-1 (1-based, KnotInfo's notation)
  // The fewest points whose arc-length samples still draw this knot: with fewer, straight
  // pieces cut its strands through each other (9_33 at 20 points is 5_2, 8_18 at 25 a
  // trefoil). Measured with margin; tests/core/knots/census_test.cpp names every count from
  // it to 400.
  uint32_t min_points = 16;
};

// Braid words: KnotInfo's braid notation (3_1 .. 8_19), checked against reference.json by
// tests/objects/tools/braid_search.py (Regina) and by tests/objects; 9_33 from the search
// in that tool against Regina's census knot 9ah_38 (see docs/KNOT_CATALOGUE.md).
const std::vector<Braid>& catalogue() {
  static const std::vector<Braid> c = {
      {"0_1", 1, {}},
      {"3_1", 2, {1, 1, 1}},
      {"4_1", 3, {1, -2, 1, -2}},
      {"5_1", 2, {1, 1, 1, 1, 1}},
      {"5_2", 3, {1, 1, 1, 2, -1, 2}, 24},
      {"6_1", 4, {1, 1, 2, -1, -3, 2, -3}, 40},
      {"6_2", 3, {1, 1, 1, -2, 1, -2}, 24},
      {"6_3", 3, {1, 1, -2, 1, -2, -2}, 24},
      {"7_1", 2, {1, 1, 1, 1, 1, 1, 1}},
      {"8_18", 3, {1, -2, 1, -2, 1, -2, 1, -2}, 32},
      {"8_19", 3, {1, 2, 1, 2, 1, 2, 1, 2}},
      {"9_33", 4, {2, 2, -1, 2, -1, -3, 2, -1, -3}, 40},
  };
  return c;
}

const std::vector<Braid>& link_catalogue() {
  static const std::vector<Braid> c = {
      {"hopf", 2, {1, 1}},
      {"whitehead", 3, {1, -2, 1, -2, -2}},
      {"borromean", 3, {1, -2, 1, -2, 1, -2}},
      {"unlink", 2, {}},  // two concentric circles in a plane: split
  };
  return c;
}

double smoothstep5(double s) { return s * s * s * (s * (6 * s - 15) + 10); }
double bump(double s) { return 64 * s * s * s * (1 - s) * (1 - s) * (1 - s); }

// One component of a closed braid: the strand positions it occupies at the start of each
// lap. The curve parameter u runs over [0, laps).
struct Closure {
  int strands;
  std::vector<int> word;
  std::vector<int> start;  // position at the start of lap k
};

int after(const std::vector<int>& word, int p) {
  for (int g : word) {
    const int a = std::abs(g) - 1;
    if (p == a) p = a + 1;
    else if (p == a + 1) p = a;
  }
  return p;
}

std::vector<Closure> closures(const Braid& b) {
  std::vector<Closure> out;
  std::vector<bool> seen(size_t(b.strands), false);
  for (int s = 0; s < b.strands; ++s) {
    if (seen[size_t(s)]) continue;
    Closure c{b.strands, b.word, {}};
    for (int p = s; !seen[size_t(p)]; p = after(b.word, p)) {
      seen[size_t(p)] = true;
      c.start.push_back(p);
    }
    out.push_back(std::move(c));
  }
  return out;
}

// Geometry of the closed braid. Slot arcs are long against the strand spacing so the
// exchanges turn gently.
constexpr double R0 = 2.0, SPACING = 0.55, LIFT = 0.22;

void eval(const Closure& c, double u, double out[3]) {
  const int laps = int(c.start.size());
  u = std::fmod(u, double(laps));
  if (u < 0) u += laps;
  const int lap = std::min(int(u), laps - 1);
  const double theta_frac = u - lap;
  const int slots = std::max<int>(1, int(c.word.size()));
  int p = c.start[size_t(lap)];
  double r = R0 + SPACING * p, z = 0;
  if (!c.word.empty()) {
    const double x = theta_frac * slots;
    const int j = std::min(int(x), slots - 1);
    const double s = x - j;
    for (int k = 0; k < j; ++k) p = after({c.word[size_t(k)]}, p);
    const int g = c.word[size_t(j)], a = std::abs(g) - 1;
    r = R0 + SPACING * p;
    if (p == a || p == a + 1) {
      const int q = p == a ? a + 1 : a;
      r = R0 + SPACING * (p + (q - p) * smoothstep5(s));
      const bool inner_moving = p == a;
      const bool over = (g > 0) == inner_moving;
      z = (over ? LIFT : -LIFT) * bump(s);
    }
  }
  const double th = TAU * theta_frac;
  out[0] = r * std::cos(th);
  out[1] = r * std::sin(th);
  out[2] = z;
}

// Samples a closed parametric curve f on [0, period) at `points` points equally spaced in
// arc length: a dense table of chord lengths is inverted, then f is evaluated exactly.
template <class F>
std::vector<double> sample_by_arc_length(F f, double period, uint32_t points) {
  const size_t m = std::max<size_t>(size_t(points) * 16, 4096);
  std::vector<double> cum(m + 1, 0.0);
  double prev[3], cur[3];
  f(0.0, prev);
  for (size_t i = 1; i <= m; ++i) {
    f(period * double(i) / double(m), cur);
    cum[i] = cum[i - 1] + std::hypot(cur[0] - prev[0], cur[1] - prev[1], cur[2] - prev[2]);
    std::copy(cur, cur + 3, prev);
  }
  std::vector<double> xyz;
  xyz.reserve(size_t(points) * 3);
  size_t i = 0;
  for (uint32_t k = 0; k < points; ++k) {
    const double target = cum[m] * double(k) / double(points);
    while (i + 1 < m && cum[i + 1] < target) ++i;
    const double span = cum[i + 1] - cum[i];
    const double t = span > 0 ? (target - cum[i]) / span : 0.0;
    double p[3];
    f(period * (double(i) + t) / double(m), p);
    xyz.insert(xyz.end(), p, p + 3);
  }
  return xyz;
}

void scale_to_fit(std::vector<double>* xyz, double extent) {
  double m = 0;
  for (double v : *xyz) m = std::max(m, std::abs(v));
  if (m > 0)
    for (double& v : *xyz) v *= extent / m;
}

bool fail(std::string* error, std::vector<double>* xyz, const std::string& why) {
  if (xyz) xyz->clear();
  if (error) *error = why;
  return false;
}

int gcd(int a, int b) { return b == 0 ? std::abs(a) : gcd(b, a % b); }

}  // namespace

std::vector<std::string> knot_names() {
  std::vector<std::string> n;
  for (const Braid& b : catalogue())
    if (b.strands == 1 || !b.word.empty()) n.push_back(b.name);
  return n;
}

std::vector<std::string> link_names() {
  std::vector<std::string> n;
  for (const Braid& b : link_catalogue()) n.push_back(b.name);
  return n;
}

bool knot_curve(const std::string& name, bool mirror, uint32_t points, std::vector<double>* xyz,
                std::string* error) {
  if (!xyz) return fail(error, xyz, "knot_curve: null output");
  if (points < 16) return fail(error, xyz, "knot_curve: " + std::to_string(points) + " points; at least 16 are needed");
  const auto names = knot_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    return fail(error, xyz, "knot_curve: unknown knot '" + name + "' (known: " + list + ")");
  }
  const Braid& b = *std::find_if(catalogue().begin(), catalogue().end(), [&](const Braid& k) { return name == k.name; });
  if (points < b.min_points)
    return fail(error, xyz,
                "knot_curve: " + std::to_string(points) + " points would draw another knot than " + name +
                    " (straight pieces between so few samples cut its strands through each other); at least " +
                    std::to_string(b.min_points) + " are needed");
  const std::vector<Closure> cs = closures(b);
  const Closure& c = cs.front();  // a knot: one cycle
  *xyz = sample_by_arc_length([&](double u, double* p) { eval(c, u, p); }, double(c.start.size()), points);
  scale_to_fit(xyz, 1.5);
  if (mirror)
    for (size_t i = 2; i < xyz->size(); i += 3) (*xyz)[i] = -(*xyz)[i];
  if (error) error->clear();
  return true;
}

bool torus_knot_curve(int p, int q, double R, double r, uint32_t points, std::vector<double>* xyz,
                      std::string* error) {
  if (!xyz) return fail(error, xyz, "torus_knot_curve: null output");
  if (p == 0 || q == 0) return fail(error, xyz, "torus_knot_curve: p and q must be non-zero");
  if (gcd(p, q) != 1)
    return fail(error, xyz,
                "torus_knot_curve: p = " + std::to_string(p) + " and q = " + std::to_string(q) +
                    " are not coprime (gcd " + std::to_string(gcd(p, q)) + "): T(p,q) would be a link, not a knot");
  if (!(r > 0 && R > r)) return fail(error, xyz, "torus_knot_curve: need R > r > 0 for an embedded torus");
  if (points < 16) return fail(error, xyz, "torus_knot_curve: at least 16 points are needed");
  // Four samples per turn of the larger winding keep each chord within a quarter turn both
  // about the axis and about the tube, so it cannot cut across the neighbouring strands:
  // T(2,11) at 16 points was 5_1.
  const uint32_t least = 4 * uint32_t(std::max(std::abs(p), std::abs(q)));
  if (points < least)
    return fail(error, xyz,
                "torus_knot_curve: T(" + std::to_string(p) + "," + std::to_string(q) + ") at " + std::to_string(points) +
                    " points would be another knot (straight pieces that long cut across its strands); at least " +
                    std::to_string(least) + " are needed");
  // (R + r cos qt) cos pt, (R + r cos qt) sin pt, -r sin qt: p turns about the z axis,
  // q about the core circle.
  *xyz = sample_by_arc_length(
      [&](double t, double* o) {
        const double w = R + r * std::cos(q * t);
        o[0] = w * std::cos(p * t);
        o[1] = w * std::sin(p * t);
        o[2] = -r * std::sin(q * t);  // minus: p, q > 0 is the positive braid (sigma_1..sigma_{p-1})^q
      },
      TAU, points);
  if (error) error->clear();
  return true;
}

int32_t add_closed_curve(sb::IGeometrySink* sink, const std::string& name, const std::vector<double>& pts,
                         uint32_t dim) {
  const std::vector<double> arc = arc_length(pts, dim);
  SbCurve c{};
  c.struct_size = sizeof c;
  c.name = name.c_str();
  c.dim = dim;
  c.point_count = uint32_t(pts.size() / dim);
  c.positions = pts.data();
  c.arc_length = arc.data();
  c.closed = 1;
  return sink->add_curve(&c);
}

std::vector<double> arc_length(const std::vector<double>& pts, uint32_t dim) {
  const size_t n = dim ? pts.size() / dim : 0;
  std::vector<double> s(n, 0.0);
  for (size_t i = 1; i < n; ++i) {
    double d2 = 0;
    for (uint32_t k = 0; k < dim; ++k) d2 += (pts[i * dim + k] - pts[(i - 1) * dim + k]) * (pts[i * dim + k] - pts[(i - 1) * dim + k]);
    s[i] = s[i - 1] + std::sqrt(d2);
  }
  return s;
}

bool link_curves(const std::string& name, uint32_t points, std::vector<std::vector<double>>* components,
                 std::string* error) {
  if (!components) return false;
  components->clear();
  auto it = std::find_if(link_catalogue().begin(), link_catalogue().end(), [&](const Braid& k) { return name == k.name; });
  if (it == link_catalogue().end()) {
    std::string list;
    for (const auto& n : link_names()) list += (list.empty() ? "" : ", ") + n;
    if (error) *error = "link_curves: unknown link '" + name + "' (known: " + list + ")";
    return false;
  }
  if (points < 16) {
    if (error) *error = "link_curves: at least 16 points per component are needed";
    return false;
  }
  double extent = 0;
  for (const Closure& c : closures(*it)) {
    components->push_back(sample_by_arc_length([&](double u, double* p) { eval(c, u, p); }, double(c.start.size()), points));
    for (double v : components->back()) extent = std::max(extent, std::abs(v));
  }
  for (auto& comp : *components)
    for (double& v : comp) v *= 1.5 / extent;
  if (error) error->clear();
  return true;
}

}  // namespace sb::knots
