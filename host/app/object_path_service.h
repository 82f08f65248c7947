// The sb.object_path.v1 host service (shadowbench/object_path.h): the scene's object as a
// path in the coordinates of the device being opened, for scripted hands.
// Thread: main.
#pragma once

#include <vector>

#include <glm/glm.hpp>
#include <haptics/calibration.h>
#include <shadowbench/object_path.h>

#include "scene_model.h"
#include "view_centre_service.h"

namespace sb::app {

// The path in shadow space [su]: the first visible curve's shadow, or a closed loop over
// the front (largest z) of the first visible surface's shadow; empty when there is none.
std::vector<glm::dvec3> object_path_shadow(const SceneModel& scene, bool* closed);

class ObjectPathService final : public sb::IObjectPath {
 public:
  ObjectPathService(const SceneModel& scene, const ViewCentreService& centre) : scene_(scene), centre_(centre) {}
  // [main] The calibration the host will use for the device about to open.
  void set_calibration(const haptics::Calibration& c) { calibration_ = c; }
  int32_t sample_path(double spacing_m, double* xyz_m, uint32_t capacity, uint32_t* count,
                      uint32_t* closed) noexcept override;

 private:
  const SceneModel& scene_;
  const ViewCentreService& centre_;
  haptics::Calibration calibration_;
};

}  // namespace sb::app
