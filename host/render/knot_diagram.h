// The knot_diagram visual mode: the 2D crossing diagram of curves as the thesis' Program 1
// draws it (3.3.5.1): every segment is drawn twice, first as a wider stroke in the
// background colour, then as the line in the foreground colour, so a nearer strand's
// background stroke breaks the strand passing under it on each side of the crossing.
//
// Supports:
//   - Program 1 in painter's order: segments sorted far -> near from the 3D camera each
//     frame (for the default camera, looking down -z, that is analyse()'s convention: the
//     strand with the larger shadow z is over), so it is correct in any 4D view and any
//     camera orbit with no per-view analysis and no depth buffer
//   - line width and gap (background clearance each side of the over-strand) in pixels
//   - orthographic and perspective 4D views, any 3D camera (shadow_to_clip)
//   - the colouring mode's arc colours per segment (KnotDiagramStyle::segment_colours)
// Limits:
//   - round joins: long segments at sharp bends show a small notch (curves are dense)
//
// Threads: [main], GL context current. Draws into the bound framebuffer over what is
// there (a 2D overlay: no depth test, no depth writes).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/geometry.h"
#include "core/so4.h"
#include "render/gl.h"

namespace sb::render {

struct KnotDiagramStyle {
  glm::vec4 foreground{0.92f, 0.92f, 0.95f, 1.0f};
  glm::vec4 background{0.11f, 0.12f, 0.14f, 1.0f};  // = RenderSettings::background
  float line_width_px = 3.0f;  // delta of Program 1
  float gap_px = 4.0f;         // background stroke = line_width_px + 2 gap_px (delta + epsilon)
  bool clear = false;          // clear to background first (the diagram alone, as a 2D mode)
  // The colouring mode: per curve (in the order drawn), one colour per segment, for the
  // lines in place of the foreground; null, or an empty or short entry: the foreground.
  // Not owned; it must outlive the call.
  const std::vector<std::vector<glm::vec3>>* segment_colours = nullptr;
};

// One stroke vertex as the GPU sees it (built on the CPU: clip position and colour).
struct KnotStrokeVertex {
  glm::vec4 clip, colour;
};

// The stroke geometry of Program 1 for the curves under view, in draw order: per
// segment (far to near from the camera) its background quad, then its line quad.
// Exposed for tests and for the bench; draw() uploads exactly this.
std::vector<KnotStrokeVertex> knot_diagram_strokes(const std::vector<const core::Curve*>& curves,
                                                   const core::View4& view,
                                                   const glm::dmat4& shadow_to_clip, int width,
                                                   int height, const KnotDiagramStyle& style);

class KnotDiagramPass {
 public:
  KnotDiagramPass() = default;
  ~KnotDiagramPass();  // frees GL objects; the context must still be current
  KnotDiagramPass(const KnotDiagramPass&) = delete;
  KnotDiagramPass& operator=(const KnotDiagramPass&) = delete;

  // Compiles the shaders. false with a sentence in *error.
  bool init(std::string* error);
  // Each frame after the scene (or alone): viewport (0, 0, width, height) of the bound
  // framebuffer. shadow_to_clip: Renderer::shadow_to_clip(width, height).
  void draw(const std::vector<const core::Curve*>& curves, const core::View4& view,
            const glm::dmat4& shadow_to_clip, int width, int height, const KnotDiagramStyle& style);
  size_t last_vertex_count() const { return last_count_; }

 private:
  GLuint prog_ = 0, vao_ = 0, vbo_ = 0;
  std::vector<KnotStrokeVertex> scratch_;
  size_t last_count_ = 0;
};

}  // namespace sb::render
