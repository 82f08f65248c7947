// SO(4) rotations and the 4D -> 3D shadow projection (thesis Appendix A).
#include "so4.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

namespace sb::core {

namespace {

// The two axes (a, b) of each plane, in enum order.
constexpr std::pair<int, int> PLANE_AXES[6] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
constexpr const char* PLANE_NAMES[6] = {"xy", "yz", "zx", "xw", "yw", "zw"};

int axis_index(char c) {
  switch (std::tolower(static_cast<unsigned char>(c))) {
    case 'x': return 0;
    case 'y': return 1;
    case 'z': return 2;
    case 'w': return 3;
    default: return -1;
  }
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

double det3(double a, double b, double c, double d, double e, double f, double g, double h,
            double i) {
  return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
}

}  // namespace

std::optional<Plane> parse_plane(std::string_view name) {
  if (name.size() != 2) return std::nullopt;
  const int a = axis_index(name[0]), b = axis_index(name[1]);
  if (a < 0 || b < 0 || a == b) return std::nullopt;
  for (int p = 0; p < 6; ++p) {
    const auto [pa, pb] = PLANE_AXES[p];
    if ((a == pa && b == pb) || (a == pb && b == pa)) return static_cast<Plane>(p);
  }
  return std::nullopt;  // unreachable: every pair of distinct axes is a plane
}

const char* plane_name(Plane p) { return PLANE_NAMES[static_cast<int>(p)]; }

glm::dmat4 plane_rotation(Plane p, double theta) {
  const auto [a, b] = PLANE_AXES[static_cast<int>(p)];
  const double c = std::cos(theta), s = std::sin(theta);
  glm::dmat4 r(1.0);
  // Column a is R e_a = c e_a + s e_b; column b is R e_b = -s e_a + c e_b.
  r[a][a] = c;
  r[a][b] = s;
  r[b][a] = -s;
  r[b][b] = c;
  return r;
}

glm::dmat4 so4_from_angles(const std::array<double, 6>& angles) {
  glm::dmat4 r(1.0);
  for (int p = 0; p < 6; ++p) r = plane_rotation(static_cast<Plane>(p), angles[p]) * r;
  return r;
}

// Successive Givens eliminations. Write R = A B with A = ZW(t5) YW(t4) XW(t3) and
// B = ZX(t2) YZ(t1) XY(t0). B fixes e_w, so R's w column is A e_w =
// (-s3, -c3 s4, -c3 c4 s5, c3 c4 c5): hyperspherical coordinates that give t5, t4, t3
// (choosing c3, c4 >= 0). Then B = A^T R is an SO(3) block; its z column
// (c1 s2, -s1, c1 c2) gives t2, t1 (c1 >= 0); what is left, (ZX YZ)^T B, fixes e_z and
// e_w and is XY(t0). Degenerate columns give atan2(0, 0) = 0, which is still exact:
// whatever A is chosen, A^T R fixes e_w because A e_w equals R's w column.
std::array<double, 6> angles_from_so4(const glm::dmat4& r) {
  std::array<double, 6> t{};
  const glm::dvec4 v = r[3];
  t[5] = std::atan2(-v.z, v.w);
  t[4] = std::atan2(-v.y, std::hypot(v.z, v.w));
  t[3] = std::atan2(-v.x, std::sqrt(v.y * v.y + v.z * v.z + v.w * v.w));
  const glm::dmat4 a = plane_rotation(Plane::ZW, t[5]) * plane_rotation(Plane::YW, t[4]) *
                       plane_rotation(Plane::XW, t[3]);
  const glm::dmat4 b = glm::transpose(a) * r;
  const glm::dvec4 u = b[2];
  t[2] = std::atan2(u.x, u.z);
  t[1] = std::atan2(-u.y, std::hypot(u.x, u.z));
  const glm::dmat4 c =
      glm::transpose(plane_rotation(Plane::ZX, t[2]) * plane_rotation(Plane::YZ, t[1])) * b;
  t[0] = std::atan2(c[0][1], c[0][0]);
  return t;
}

namespace {

// |v| without underflow or overflow: scaled by the largest entry first, so a column of
// 1e-320 entries (denormals, whose squares are 0) keeps its direction. 0 for a zero or
// non-finite vector.
double safe_length(const glm::dvec4& v) {
  double m = 0.0;
  for (int i = 0; i < 4; ++i) m = std::max(m, std::abs(v[i]));
  if (!(m > 0.0) || !std::isfinite(m)) return 0.0;
  return m * glm::length(v / m);
}

// v minus its components along q[0..c-1] (orthonormal), two modified Gram-Schmidt passes:
// the second removes what rounding left of the first.
glm::dvec4 orthogonal_part(const glm::dmat4& q, int c, glm::dvec4 v) {
  for (int pass = 0; pass < 2; ++pass)
    for (int k = 0; k < c; ++k) v -= glm::dot(q[k], v) * q[k];
  return v;
}

}  // namespace

glm::dmat4 reorthonormalize(const glm::dmat4& r) {
  glm::dmat4 q = r;
  for (int c = 0; c < 4; ++c) {
    const double before = safe_length(r[c]);
    glm::dvec4 v = before > 0.0 ? orthogonal_part(q, c, r[c] / before) : glm::dvec4(0.0);
    double n = safe_length(v);
    // A column with (numerically) no direction of its own: zero, non-finite, or dependent
    // on the earlier ones. Any completion of the basis is a rotation; the axis with the most
    // left after projection is the best conditioned (with c < 4 unit columns, one keeps
    // at least 1/2 of its length). Never NaN, whatever the input.
    if (!(n > 1e-9)) {
      n = 0.0;
      for (int k = 0; k < 4; ++k) {
        glm::dvec4 e(0.0);
        e[k] = 1.0;
        const glm::dvec4 u = orthogonal_part(q, c, e);
        if (safe_length(u) > n) v = u, n = safe_length(u);
      }
    }
    q[c] = v / n;
  }
  // Gram-Schmidt keeps the handedness of the input; a reflection becomes a rotation.
  if (glm::determinant(q) < 0.0) q[3] = -q[3];
  return q;
}

double orthonormality_error(const glm::dmat4& r) {
  double e = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      e = std::max(e, std::abs(glm::dot(r[i], r[j]) - (i == j ? 1.0 : 0.0)));
  return e;
}

std::optional<glm::dmat4> checked_rotation(const glm::dmat4& r, std::string* error, double tolerance) {
  auto refuse = [&](const std::string& why) -> std::optional<glm::dmat4> {
    if (error) *error = why;
    return std::nullopt;
  };
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col)
      if (!std::isfinite(r[col][row]))
        return refuse("entry (" + std::to_string(row) + ", " + std::to_string(col) + ") is not finite");
  // Finite entries can still overflow the products (1e200): a non-finite error refuses too.
  const double e = orthonormality_error(r);
  if (!(e <= tolerance)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "not a rotation: not orthonormal (max |R^T R - I| = %.3g, tolerance %.3g)", e,
                  tolerance);
    return refuse(buf);
  }
  if (glm::determinant(r) < 0.0) return refuse("not a rotation: determinant -1 (a reflection)");
  return reorthonormalize(r);
}

// [5.2.1] r_i is the cofactor of entry (i, 3) of the matrix with columns a, b, c, r, so
// det[a b c r] = sum r_i^2 > 0 and r . x = det[a b c x] vanishes for x = a, b, c.
glm::dvec4 cross4(const glm::dvec4& a, const glm::dvec4& b, const glm::dvec4& c) {
  // Minor of [a b c] without row i, rows taken in order.
  auto minor = [&](int i0, int i1, int i2) {
    return det3(a[i0], b[i0], c[i0], a[i1], b[i1], c[i1], a[i2], b[i2], c[i2]);
  };
  // Cofactor sign (-1)^(i+3): - + - + for i = 0..3.
  return {-minor(1, 2, 3), minor(0, 2, 3), -minor(0, 1, 3), minor(0, 1, 2)};
}

ShadowPoint project(const View4& view, const glm::dvec4& p) {
  const glm::dvec4 q = view.rotation * p;
  if (view.projection == Projection::Orthographic) return {glm::dvec3(q), q.w};
  // Pinhole at w = d looking towards -w; a point at the eye (q.w == d) goes to infinity.
  const double s = view.eye_distance / (view.eye_distance - q.w);
  return {glm::dvec3(q) * s, q.w};
}

bool reaches_eye(const View4& view, const glm::dvec4& p) {
  return view.projection == Projection::Perspective && !((view.rotation * p).w < view.eye_distance);
}

glm::dvec3 project_tangent(const View4& view, const glm::dvec4& p, const glm::dvec4& t) {
  const glm::dvec4 dq = view.rotation * t;
  if (view.projection == Projection::Orthographic) return glm::dvec3(dq);
  // d/dq [q.xyz d / (d - q.w)] = s dq.xyz + q.xyz s dq.w / (d - q.w), s = d / (d - q.w).
  const glm::dvec4 q = view.rotation * p;
  const double depth = view.eye_distance - q.w;
  const double s = view.eye_distance / depth;
  return s * (glm::dvec3(dq) + glm::dvec3(q) * (dq.w / depth));
}

std::optional<glm::dmat4> parse_view(std::string_view spec, std::string* error) {
  auto fail = [&](std::string why) -> std::optional<glm::dmat4> {
    if (error) *error = "view \"" + std::string(spec) + "\": " + std::move(why);
    return std::nullopt;
  };
  glm::dmat4 r(1.0);
  if (trim(spec).empty()) return r;  // no rotation asked for
  size_t start = 0;
  for (int index = 1;; ++index) {
    const size_t comma = spec.find(',', start);
    const std::string_view raw =
        spec.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::string_view token = trim(raw);
    const std::string quoted = "token " + std::to_string(index) + " \"" + std::string(token) + "\"";
    if (token.empty()) return fail("token " + std::to_string(index) + " is empty (stray comma?).");
    const size_t eq = token.find('=');
    if (eq == std::string_view::npos)
      return fail(quoted + " has no '='; write plane=angle, e.g. xw=0.7.");
    const std::string_view name = trim(token.substr(0, eq));
    const std::optional<Plane> plane = parse_plane(name);
    if (!plane)
      return fail(quoted + " names no plane \"" + std::string(name) +
                  "\"; planes are xy, yz, zx, xw, yw, zw (or reversed, e.g. wx).");
    const std::string_view number = trim(token.substr(eq + 1));
    double angle = 0.0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), angle);
    if (number.empty() || ec != std::errc() || end != number.data() + number.size() ||
        !std::isfinite(angle))
      return fail(quoted + " has no valid angle \"" + std::string(number) +
                  "\"; give a finite number of radians.");
    // A reversed name ("wx") is the same plane turned the other way.
    const bool reversed = axis_index(name[0]) != PLANE_AXES[static_cast<int>(*plane)].first;
    r = plane_rotation(*plane, reversed ? -angle : angle) * r;  // left to right
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return r;
}

}  // namespace sb::core
