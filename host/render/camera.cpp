#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace sb::render {

glm::dvec3 Camera3::eye() const {
  const double cp = std::cos(pitch_rad);
  return target + distance * glm::dvec3(cp * std::sin(yaw_rad), std::sin(pitch_rad),
                                        cp * std::cos(yaw_rad));
}

glm::dmat4 Camera3::view() const { return glm::lookAt(eye(), target, glm::dvec3(0, 1, 0)); }

glm::dmat4 Camera3::projection(double aspect) const {
  // Near/far scale with the distance so zooming never clips the object.
  const double near_z = std::max(1e-3, 0.02 * distance);
  const glm::dmat4 p = glm::perspective(fov_y_rad, std::max(aspect, 1e-6), near_z, 50.0 * distance + 10.0);
  // ndc' = ndc + shift, i.e. clip' = clip + shift * clip.w (glm: [column][row]).
  glm::dmat4 lens(1.0);
  lens[3][0] = lens_shift_ndc.x;
  lens[3][1] = lens_shift_ndc.y;
  return lens * p;
}

double framing_distance(const Camera3& camera, double radius_su, int width, int height, const FreeArea& area,
                        double fill) {
  const double aspect = height > 0 ? double(width) / double(height) : 1.0;
  const double tan_half = std::tan(0.5 * camera.fov_y_rad);
  // The area's half-extents in NDC (the window spans 2 each way).
  const double hx = std::max(1e-3, area.x1 - area.x0), hy = std::max(1e-3, area.y1 - area.y0);
  // tan of the largest half-angle the ball may subtend: vertical and horizontal limits.
  const double t = std::clamp(fill, 1e-3, 1.0) * std::min(hy * tan_half, hx * aspect * tan_half);
  const double s = t / std::sqrt(1.0 + t * t);  // sin(atan t)
  return std::max(radius_su, 1e-6) / s;
}

glm::dvec2 framing_lens_shift(const FreeArea& area) {
  // The area's centre in NDC: x from -1 (left) to 1, y from 1 (top) to -1.
  return {area.x0 + area.x1 - 1.0, 1.0 - (area.y0 + area.y1)};
}

}  // namespace sb::render
