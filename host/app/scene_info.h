// --info and --export: what each scene item is under the current view (counts, crossings,
// knot invariants, shadow self-intersections, the R^4 embedding check), and writing it out.
#pragma once

#include <memory>
#include <string>

#include <core/knots/diagram_drawing.h>

#include "scene_model.h"

namespace sb::app {

// [main] The --info text (one block per item) or JSON ({"items": [...]}, docs/FORMATS.md).
// The knot table (assets/knots/invariants.json) names catalogue knots.
std::string scene_info(const SceneModel& scene, bool json, const std::string& knot_table);

// [main] One short line about item i for the UI: crossings, writhe and the catalogue name
// for curves; the R^4 check and shadow self-intersection curves for surfaces when
// with_surfaces (they cost milliseconds, so the caller does them when the view rests).
std::string item_summary(const SceneItem& item, size_t index, const core::View4& view, const std::string& knot_table,
                         bool with_surfaces);

// [main] The simplified diagram of item's curves in this view (Reidemeister moves, the same
// knot_identity --info and item_summary read), drawn in the plane for the panel's inset;
// null for items without curves or crossings, and above 40 simplified crossings.
std::shared_ptr<const core::knots::DiagramDrawing> item_simplified_drawing(const SceneItem& item, const core::View4& view,
                                                                           const std::string& knot_table);

// [main] Writes the scene in one of: 4off, 4mesh (one surface), obj, stl (the 3D shadow),
// knot (curve points, KnotPlot text), crossings (JSON crossing data of the curves).
// False with a sentence naming the file or the reason.
bool export_scene(const SceneModel& scene, const std::string& format, const std::string& path, std::string* error);

// The formats export_scene accepts, for messages and --help.
const char* export_formats();

}  // namespace sb::app
