// The rolling manifold's geometry as free functions on plain arrays (thesis 4.5.1-4.5.2),
// header-only so the plugin and its tests share them. Matrices are row-major: a 3D
// rotation g9 is 3 by 3, a view r16 is the 4 by 4 SO(4) matrix of SbShadowView
// (p' = R p, rows 0-2 the shadow axes x, y, z, row 3 the 4D eye depth w).
#pragma once

#include <cmath>

namespace sb::rolling {

inline double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double dot4(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]; }
inline void cross3(const double* a, const double* b, double* out) {
  const double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
  out[0] = x, out[1] = y, out[2] = z;
}
inline double clamp_cos(double c) { return std::fmin(1.0, std::fmax(-1.0, c)); }

// Rotate(theta, axis) (Rodrigues), axis a unit 3-vector: g = I + sin K + (1 - cos) K^2.
inline void axis_angle_matrix(const double* axis, double theta, double* g9) {
  const double k[3][3] = {{0, -axis[2], axis[1]}, {axis[2], 0, -axis[0]}, {-axis[1], axis[0], 0}};
  const double c = std::cos(theta), s = std::sin(theta);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double kk = 0;
      for (int m = 0; m < 3; ++m) kk += k[i][m] * k[m][j];
      g9[i * 3 + j] = (i == j ? 1.0 : 0.0) + s * k[i][j] + (1 - c) * kk;
    }
}

// The angle between unit vectors a and b [rad], in [0, pi].
inline double angle_between3(const double* a, const double* b) { return std::acos(clamp_cos(dot3(a, b))); }

// The shortest rotation taking unit vector from towards unit vector to, by `angle` (at
// most the angle between them): axis from x to. For from = -to any axis normal to from.
// Writes the identity when they already agree.
inline void rotation_towards(const double* from, const double* to, double angle, double* g9) {
  double axis[3];
  cross3(from, to, axis);
  double l = std::sqrt(dot3(axis, axis));
  if (!(l > 1e-15)) {
    if (dot3(from, to) > 0 || !(angle > 0)) {
      for (int i = 0; i < 9; ++i) g9[i] = i % 4 == 0 ? 1.0 : 0.0;
      return;
    }
    // Antiparallel: any axis normal to from.
    const double e[3] = {std::fabs(from[0]) < 0.9 ? 1.0 : 0.0, std::fabs(from[0]) < 0.9 ? 0.0 : 1.0, 0.0};
    cross3(from, e, axis);
    l = std::sqrt(dot3(axis, axis));
  }
  for (double& x : axis) x /= l;
  axis_angle_matrix(axis, angle, g9);
}

// R <- diag(G, 1) R: a 3D rotation of shadow space after the view (the w row untouched,
// so whatever the 4D step achieved for w survives).
inline void rotate_shadow_rows(const double* g9, double* r16) {
  double out[12];
  for (int i = 0; i < 3; ++i)
    for (int col = 0; col < 4; ++col)
      out[i * 4 + col] = g9[i * 3 + 0] * r16[col] + g9[i * 3 + 1] * r16[4 + col] + g9[i * 3 + 2] * r16[8 + col];
  for (int i = 0; i < 12; ++i) r16[i] = out[i];
}

// The unit normal of shadow triangle (q0, q1, q2), signed towards the viewer (n.z >= 0:
// the camera looks down -z from +z, render/camera.h). False when it is degenerate.
inline bool facet_normal_towards_viewer(const double* q0, const double* q1, const double* q2, double* n) {
  const double e1[3] = {q1[0] - q0[0], q1[1] - q0[1], q1[2] - q0[2]};
  const double e2[3] = {q2[0] - q0[0], q2[1] - q0[1], q2[2] - q0[2]};
  cross3(e1, e2, n);
  const double l = std::sqrt(dot3(n, n));
  if (!(l > 1e-300)) return false;
  const double s = n[2] < 0 ? -1.0 / l : 1.0 / l;
  for (int i = 0; i < 3; ++i) n[i] *= s;
  return true;
}

// One eased, bounded step from `from` towards `to` (3D): the step is smoothing times the
// distance, at most max_step. Writes the new point; returns the step's length.
inline double step_towards3(const double* from, const double* to, double smoothing, double max_step, double* out) {
  const double d[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
  const double l = std::sqrt(dot3(d, d));
  if (!(l > 0)) {
    for (int i = 0; i < 3; ++i) out[i] = from[i];
    return 0;
  }
  const double step = std::fmin(max_step, smoothing * l);
  for (int i = 0; i < 3; ++i) out[i] = from[i] + step / l * d[i];
  return step;
}

// The thesis' rotation between facets [4.5.2]: T the walk direction on the old facet, T'
// its projection onto the new one (both unit). The view follows the walk, so the surface
// turns the other way: this is Rotate(acos(T . T'), T' x T), taking T' onto T (the new
// facet into the old facet's plane when T crosses the shared edge at a right angle).
inline void thesis_facet_rotation(const double* t, const double* t_new, double* g9) {
  rotation_towards(t_new, t, angle_between3(t_new, t), g9);
}

}  // namespace sb::rolling
