// 4D rotations (SO(4)) and the 4D -> 3D shadow projection, on GLM doubles.
//
// Conventions: column vectors, p' = R p. glm::dmat4 is column-major: R[c][r].
// Plane indices: x=0, y=1, z=2, w=3. A plane rotation in plane (a, b) by theta maps
// e_a -> cos e_a + sin e_b and e_b -> -sin e_a + cos e_b (the standard one; the thesis'
// printed XW matrix is garbled).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

#include <glm/glm.hpp>

namespace sb::core {

enum class Plane { XY, YZ, ZX, XW, YW, ZW };

// "xy", "yz", "zx", "xw", "yw", "zw" (also "yx" etc. with the angle negated by the caller).
std::optional<Plane> parse_plane(std::string_view name);
const char* plane_name(Plane p);

// The rotation by theta [rad] in one coordinate plane.
glm::dmat4 plane_rotation(Plane p, double theta);

// R = rotation(planes[5]) * ... * rotation(planes[0]): applied in order XY, YZ, ZX, XW, YW, ZW.
glm::dmat4 so4_from_angles(const std::array<double, 6>& angles);
// The inverse of so4_from_angles for rotations it produced (and any SO(4), up to the
// usual non-uniqueness of Euler-like angles): so4_from_angles(angles_from_so4(R)) == R.
std::array<double, 6> angles_from_so4(const glm::dmat4& r);

// Nearest orthonormal matrix (Gram-Schmidt on columns, then sign fix to det +1). Total:
// tiny (denormal) columns keep their direction; a zero, non-finite or dependent column
// is replaced by a completion of the basis, so the result is always in SO(4), never NaN.
// Callers that must refuse a matrix that is not a rotation check orthonormality_error.
glm::dmat4 reorthonormalize(const glm::dmat4& r);
// max |R^T R - I| over entries.
double orthonormality_error(const glm::dmat4& r);

// How far a rotation from outside the host (a plugin, a file, the command line) may be
// from orthonormal, as orthonormality_error: what rounding and 4-digit hand-typed entries
// leave, far below what a wrong matrix shows (a zero row, a scale, a shear).
constexpr double ROTATION_TOLERANCE = 1e-3;
// A view rotation from outside the host, checked: every entry finite, orthonormal within
// tolerance, determinant +1. Returns it re-orthonormalised (the drift removed), or
// nullopt with *error (if given) set to a sentence saying why it is not a rotation
// ("entry (2, 3) is not finite", "not orthonormal: max |R^T R - I| = 1 (tolerance
// 0.001)", "determinant -1: a reflection, not a rotation").
std::optional<glm::dmat4> checked_rotation(const glm::dmat4& r, std::string* error,
                                           double tolerance = ROTATION_TOLERANCE);

// The 4D cross product: the vector orthogonal to a, b, c with |result| = 3-volume of the
// parallelepiped and det[a b c result] > 0 [5.1 of the thesis' 5.2.1].
glm::dvec4 cross4(const glm::dvec4& a, const glm::dvec4& b, const glm::dvec4& c);

enum class Projection { Orthographic, Perspective };

// The view: rotation then projection into shadow space.
struct View4 {
  glm::dmat4 rotation{1.0};
  Projection projection = Projection::Orthographic;
  double eye_distance = 5.0;  // d: the 4D eye sits at w = d, perspective only [su]
};

struct ShadowPoint {
  glm::dvec3 position;  // shadow space [su]
  double w;             // 4D eye depth [su]
};

// Projects one point: q = R p; orthographic: (q.x, q.y, q.z); perspective: q.xyz * d/(d - q.w).
ShadowPoint project(const View4& view, const glm::dvec4& p);
// Perspective only: p is at or behind the 4D eye (q.w >= d), where project() sends it
// through infinity; a curve or mesh with such a point has no shadow in this view.
bool reaches_eye(const View4& view, const glm::dvec4& p);
// Maps a 4D tangent t at p into the shadow (the projection's Jacobian at p).
glm::dvec3 project_tangent(const View4& view, const glm::dvec4& p, const glm::dvec4& t);

// Parses "xw=0.7,yz=0.3" into a rotation (planes applied left to right); on error returns
// nullopt and sets *error to a sentence naming the bad token.
std::optional<glm::dmat4> parse_view(std::string_view spec, std::string* error);

}  // namespace sb::core
