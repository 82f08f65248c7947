// A knot or link diagram drawn in the plane from its PD code, as the panel shows a view's
// simplified diagram ("this 19-crossing view is 5_2") beside the view: the knot builder's
// planar embedding (plugins/shared/knot_builder.h), each strand broken where it passes
// under. The drawing's own crossing analysis (top view) gives back the code's diagram.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace sb::core::knots {

struct DiagramDrawing {
  // Polylines in [-1, 1]^2 (x right, y up), broken at each under-passage.
  std::vector<std::vector<glm::dvec2>> strands;
  uint32_t crossings = 0;     // of the drawing itself (its top view), = the code's
  std::vector<Curve> curves;  // the built curves in R^3 (w = 0) whose top view is the drawing
  // The colouring mode: per strand (each is one arc), its colour in the drawn diagram's
  // own colouring (KnotColourings::to_paint, the same n and palette as the view's, though
  // the arcs are the simplified diagram's); empty when it has none.
  std::vector<glm::vec3> strand_colours;
};

// Draws the diagram of pd_text (Regina's PD text, e.g. KnotIdentity::simplified_pd); kept
// per text for the life of the process (a drag asks for the same few every frame). Null
// and *error (a sentence) when the text is not a planar diagram. [any thread]
std::shared_ptr<const DiagramDrawing> draw_diagram(const std::string& pd_text, std::string* error);

}  // namespace sb::core::knots
