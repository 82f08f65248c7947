// The crossing_marks and cutaway visual modes (thesis 5.1.3.1, Figures 4.3b, 5.6): near
// each curve where the 3D shadow of a surface passes through itself, the nearer sheet
// (larger w) is marked one colour and the farther another; cutaway removes the farther
// sheet there, the exact analogue of the gap in a knot crossing diagram.
//
// Supports:
//   - update() on each 4D view change: shadow_self_intersections, then per triangle the
//     range of curve segments it lies near, as the near sheet and as the far sheet
//     (breadth-first from each segment's two faces through shared edges)
//   - per-fragment exact distance to those segments (buffer textures, gl_PrimitiveID),
//     so the band is exactly `width` [su] wide in the shadow whatever the mesh density
//   - cutaway: far-sheet fragments within cut_width discarded; marks and cutaway combine
//   - an ID image (triangle index + 1 as RGB) for tests and picking
// Limits:
//   - a triangle far for one curve and near for another at the same place keeps both
//     ranges and the far test wins (only at triple points of the shadow)
//
// The app draws the marks through the scene renderer (surface_marks() for
// Renderer::set_surface_marks), so they compose with every other mode; draw() draws the
// surface alone with the marks (and the ID image) for tests, picking and the bench.
//
// Threads: [main], GL context current.
#pragma once

#include <cstdint>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/geometry.h"
#include "core/shadow_index.h"
#include "core/so4.h"
#include "core/surface_intersections.h"
#include "render/camera.h"
#include "render/gl.h"
#include "render/renderer.h"

namespace sb::render {

struct CrossingMarksStyle {
  glm::vec4 colour{0.85f, 0.62f, 0.30f, 1.0f};       // the surface's base colour
  glm::vec4 near_colour{0.15f, 0.35f, 0.95f, 1.0f};  // blue nearer (larger w)
  glm::vec4 far_colour{0.90f, 0.20f, 0.15f, 1.0f};   // red farther
  bool marks = true;
  bool cutaway = false;
  bool id_colours = false;  // unlit triangle index + 1 as 24-bit RGB (tests, picking)
  bool depth_colour = false;  // the base colour by 4D depth w, as the scene's depth_color
  int map = 0;                // ColourMap
  glm::vec2 w_range{-1.0f, 1.0f};  // w mapped onto the map [su]
};

struct CrossingMarksParams {
  double width = 0.08;      // [su] mark band half width: shadow distance to the curve
  double cut_width = 0.08;  // [su] cutaway: far-sheet removed within this distance
};

// Per triangle: curve segments [lo, hi] (indices into the segment list) it lies near as
// the near sheet and as the far sheet; -1 when none.
struct TriangleMark {
  int32_t near_lo = -1, near_hi = -1, far_lo = -1, far_hi = -1;
};

// CPU result of one update, exposed for tests and the bench.
struct CrossingMarksData {
  std::vector<core::ShadowCurve> curves;
  std::vector<glm::vec4> segments;   // 2 per segment: (a.xyz, 0), (b.xyz, 0) in shadow space
  std::vector<TriangleMark> marks;   // #F
  size_t near_triangles = 0, far_triangles = 0;
  double intersect_ms = 0, mark_ms = 0, upload_ms = 0;  // update() cost by stage
};

// The marks for s under view (no GL): what update() computes before uploading.
// neighbours: core::triangle_adjacency(s). reach: the larger of width and cut_width [su].
void compute_crossing_marks(const core::Surface& s, const std::vector<glm::u32vec3>& neighbours,
                            const core::View4& view, double reach, CrossingMarksData* out);
// The same with the curves from core::derived_data() (computed once per surface and view,
// shared with the shadow frame and --info).
void compute_crossing_marks(const std::shared_ptr<const core::Surface>& s,
                            const std::vector<glm::u32vec3>& neighbours, const core::View4& view, double reach,
                            CrossingMarksData* out);

class CrossingMarksPass {
 public:
  CrossingMarksPass() = default;
  ~CrossingMarksPass();  // waits for a running update; frees GL objects (context current)
  CrossingMarksPass(const CrossingMarksPass&) = delete;
  CrossingMarksPass& operator=(const CrossingMarksPass&) = delete;

  bool init(std::string* error);
  // Uploads the surface and takes its adjacency (when the geometry changes): `neighbours`
  // when given (core::triangle_adjacency(s), e.g. the shadow index's), else computed here.
  void set_surface(const core::Surface& s, std::shared_ptr<const std::vector<glm::u32vec3>> neighbours = nullptr);
  void set_params(const CrossingMarksParams& p) { params_ = p; }
  const CrossingMarksParams& params() const { return params_; }
  // On each change of the 4D view (or of params): recomputes the curves and the marks
  // and uploads them (per-triangle marks #F x 16 B, segments). Calls set_surface first
  // when s has a different size from the uploaded one.
  void update(const core::Surface& s, const core::View4& view);
  // The same with the curves from core::derived_data() (update_async takes them from there too).
  void update(const std::shared_ptr<const core::Surface>& s, const core::View4& view);
  const CrossingMarksData& data() const { return data_; }

  // The same, off the main thread, for surfaces whose update takes longer than a frame
  // (~200 ms at 100k triangles, dominated by the intersection search): [main] starts the
  // computation on a worker (or queues it, latest request wins, while one is running);
  // the previous marks stay drawn, with their own view, until poll() uploads the result.
  // The surface must have been given to set_surface (or update) with the same geometry.
  void update_async(std::shared_ptr<const core::Surface> s, const core::View4& view);
  // [main] Each frame: uploads a finished result (true when it did) and starts the queued
  // request, if any.
  bool poll();
  bool busy() const { return job_.valid(); }

  // What the scene renderer needs to draw these marks on its own surface item (with every
  // other mode): this pass's buffer textures and the marks' view. Valid while this lives.
  SurfaceMarks surface_marks(bool marks, bool cutaway) const;

  // Each frame: draws the surface with marks/cutaway into the bound framebuffer (depth
  // tested, depth written) under the given camera and 4D view (null: the view of the
  // marks). The bands are placed by the marks' view, so while an asynchronous update
  // runs they stay on the surface as it turns, and move onto the new curves when it lands.
  void draw(const Camera3& camera, int width, int height, const CrossingMarksStyle& style,
            const core::View4* view = nullptr);

 private:
  void upload_data();
  void launch(std::shared_ptr<const core::Surface> s, const core::View4& view);

  struct Result {
    CrossingMarksData data;
    core::View4 view;
  };
  std::future<Result> job_;
  std::shared_ptr<const core::Surface> queued_surface_;
  core::View4 queued_view_;
  GLuint prog_ = 0, vao_ = 0, vbo_ = 0, ibo_ = 0;
  GLuint marks_buf_ = 0, marks_tex_ = 0, seg_buf_ = 0, seg_tex_ = 0;
  GLsizei index_count_ = 0;
  size_t vertex_count_ = 0, face_count_ = 0;
  std::shared_ptr<const std::vector<glm::u32vec3>> neighbours_;  // core::triangle_adjacency
  core::View4 view_;
  CrossingMarksParams params_;
  CrossingMarksData data_;
  struct {
    GLint rot4 = -1, rot4_marks = -1, perspective = -1, eye_d = -1, view3 = -1, proj3 = -1;
    GLint colour = -1, near_colour = -1, far_colour = -1, marks = -1, segments = -1;
    GLint width = -1, cut_width = -1, mode = -1, depth_colour = -1, map = -1, w_range = -1;
  } u_;
};

// The colouring mode's per-triangle colours (one RGBA32F texel each) in a buffer texture,
// for SurfaceMarks::colours_tex. [main], GL context current.
class SheetColours {
 public:
  SheetColours() = default;
  ~SheetColours();
  SheetColours(const SheetColours&) = delete;
  SheetColours& operator=(const SheetColours&) = delete;
  // colours: one per triangle of the item it is set on; empty: none (tex() is then 0).
  void upload(const std::vector<glm::vec3>& colours);
  GLuint tex() const { return count_ ? tex_ : 0; }

 private:
  GLuint buf_ = 0, tex_ = 0;
  size_t count_ = 0;
};

}  // namespace sb::render
