// The sb.view_centre.v1 service (plugin_api/include/shadowbench/view_centre.h): the shadow
// point at the screen centre, moved by modes (rolling_manifold), applied to graphics and
// haptics in tandem (thesis 4.5.1). Main thread only.
//   - haptics: every change goes to the servo loop at once (ServoLoop::set_view_centre:
//     atomics, never waits), so the probe's shadow position = calibrated + centre;
//   - graphics: the app points the camera's target at centre() before each render.
// The app resets it on "reset view", a mode change and an object change (docs/MODES.md).
#pragma once

#include <glm/glm.hpp>

#include <shadowbench/view_centre.h>

namespace sb::haptics {
class ServoLoop;
}

namespace sb::app {

class ViewCentreService final : public sb::IViewCentre {
 public:
  // [main] IViewCentre. From the haptic thread: refused (SB_ERR_STATE; get_centre writes
  // nothing) and logged once.
  void get_centre(double* xyz3) noexcept override;
  int32_t set_centre(const double* xyz3) noexcept override;

  // [main] The loop that gets every change from now on (null: none); it gets the current
  // centre at once. loop must outlive this service or be detached first.
  void attach(haptics::ServoLoop* loop);
  // [main] Back to the shadow origin.
  void reset();
  // [main] The current centre [su].
  const glm::dvec3& centre() const { return centre_; }

 private:
  void push();  // to the attached loop
  glm::dvec3 centre_{0.0};
  haptics::ServoLoop* loop_ = nullptr;
};

}  // namespace sb::app
