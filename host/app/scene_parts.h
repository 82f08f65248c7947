// Geometry saved with a scene (docs/FORMATS.md, "Saved geometry"): an edited or added
// item's curves inline as point lists, its surfaces as 4OFF files beside the scene. Both
// directions are exact: doubles are written in shortest round-trip form and read back
// correctly rounded, so a reloaded scene has the saved geometry bit for bit.
#pragma once

#include <memory>
#include <string>

#include <core/geometry.h>

#include "scene_model.h"
#include "workshop_files.h"

namespace sb::app {

// [main] The geometry of a saved part: a curve from its points, a surface from its 4OFF
// file. False with *error "FILE:LINE: reason" (the scene's line for a bad point list, the
// 4OFF file's for a bad file).
bool load_saved_part(const SavedPart& part, std::shared_ptr<const core::Surface>* surface,
                     std::shared_ptr<const core::Curve>* curve, std::string* error);

// [main] A curve as a saved part (inline points).
SavedPart saved_curve(const core::Curve& c, uint64_t id);
// [main] A surface as a saved part: writes its 4OFF file atomically beside scene_path
// ("<scene stem>.<id>.4off") and names it relative to the scene's folder. False with
// *error naming the file and the reason.
bool save_surface_part(const core::Surface& s, uint64_t id, const std::string& scene_path, SavedPart* out,
                       std::string* error);

// [main] The scene's items as a scene file saves them: an item built from parameters by its
// object, parameters and part ids; an edited or added one with its geometry too (its
// surfaces written to 4OFF files beside scene_path now). False with *error naming the
// file that could not be written.
bool scene_items_spec(const SceneModel& scene, const std::string& scene_path, std::vector<SceneItemSpec>* out,
                      std::string* error);

}  // namespace sb::app
