// The 3D camera that looks at shadow space (x right, y up, z towards the viewer), and its
// framing: the object kept whole inside the part of the window the panels leave free.
#pragma once

#include <glm/glm.hpp>

namespace sb::render {

// A fixed look-at camera orbiting target. yaw = pitch = 0 looks down -z from +z.
struct Camera3 {
  glm::dvec3 target{0.0};  // shadow space [su]
  double yaw_rad = 0.0;    // about +y
  double pitch_rad = 0.0;  // about the camera's x, clamped to (-pi/2, pi/2) by users
  double distance = 4.0;   // eye to target [su]
  double fov_y_rad = 0.7;  // vertical field of view
  // Where the target appears, in normalised device coordinates ([-1, 1], y up): a shift of
  // the image after projection, so the target sits at the centre of the free area.
  glm::dvec2 lens_shift_ndc{0.0};

  glm::dvec3 eye() const;
  glm::dmat4 view() const;                      // shadow space -> camera space (rigid)
  glm::dmat4 projection(double aspect) const;   // camera -> clip, GL conventions
};

// A rectangle of the window as fractions of its size: x0 left .. x1 right, y0 top .. y1
// bottom (the way windows and ImGui count), 0 <= x0 < x1 <= 1, 0 <= y0 < y1 <= 1.
struct FreeArea {
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
  bool operator==(const FreeArea&) const = default;
};

// The camera distance at which a ball of radius_su about the target fits inside `area` of
// a width x height window, with `fill` (0, 1] of the area's shorter half-extent used.
// Exact for the perspective camera: the ball's image is the cone of half-angle
// asin(r / D) about the view axis.
double framing_distance(const Camera3& camera, double radius_su, int width, int height, const FreeArea& area,
                        double fill = 0.9);
// The lens shift that puts the target at the centre of `area`.
glm::dvec2 framing_lens_shift(const FreeArea& area);

}  // namespace sb::render
