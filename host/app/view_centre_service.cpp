#include "view_centre_service.h"

#include <cmath>

#include <core/thread_role.h>
#include <haptics/servo_loop.h>

namespace sb::app {

void ViewCentreService::get_centre(double* xyz3) noexcept {
  if (core::refuse_on_haptic("IViewCentre::get_centre") || !xyz3) return;
  for (int i = 0; i < 3; ++i) xyz3[i] = centre_[i];
}

int32_t ViewCentreService::set_centre(const double* xyz3) noexcept {
  if (core::refuse_on_haptic("IViewCentre::set_centre")) return SB_ERR_STATE;
  if (!xyz3) return SB_ERR_INVALID_ARGUMENT;
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(xyz3[i])) return SB_ERR_INVALID_ARGUMENT;
  centre_ = glm::dvec3(xyz3[0], xyz3[1], xyz3[2]);
  push();
  return SB_OK;
}

void ViewCentreService::attach(haptics::ServoLoop* loop) {
  loop_ = loop;
  push();
}

void ViewCentreService::reset() {
  centre_ = glm::dvec3(0.0);
  push();
}

void ViewCentreService::push() {
  if (!loop_) return;
  const double c[3] = {centre_.x, centre_.y, centre_.z};
  loop_->set_view_centre(c);
}

}  // namespace sb::app
