// The scene renderer: uploads 4D geometry once per change and projects it to the 3D
// shadow on the GPU, so a 4D rotation changes only uniforms (no per-vertex CPU work).
//
// Supports:
//   - surfaces: 4D positions + tangents, normals from projected tangents, two-sided light
//   - curves: screen-space ribbons of a given pixel width (no geometry shader)
//   - orthographic / perspective 4D projection; depth colour by w
//   - per-frame FrameStats (host time excluding GL, GL time, bytes uploaded)
//   - RenderOptions (render_options.h): depth colour maps + legend, screen door, exact
//     transparency (depth peeling), tubes, floor shadow, tunnel, probe trail, wireframe,
//     vertices, 4D axes gizmo, anaglyph. Cutaway / crossing marks / knot diagrams plug in
//     as extra passes (add_pass below).
//
// Transparency is depth peeling, not weighted-blended OIT: WBOIT only approximates the
// "over" operator (its weights are a heuristic in depth), so two sheets crossing in the
// shadow would blend in a view-dependent, wrong order; peeling extracts the layers
// front to back exactly, so the result is the true back-to-front blend for every 4D
// rotation, up to `layers` layers deep (deeper fragments are dropped). Its price is one
// scene pass per layer, stopped early by an occlusion query when a layer comes out empty.
//
// Threads: everything here is [main], with the GL context current.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "core/geometry.h"
#include "core/so4.h"
#include "render/camera.h"
#include "render/gl.h"
#include "render/gl_util.h"
#include "render/render_options.h"

namespace sb::render {

class Overlay;

using ItemHandle = uint32_t;  // 0 is never a valid handle

struct ItemStyle {
  glm::vec4 colour{0.85f, 0.62f, 0.30f, 1.0f};  // base colour, rgba in [0, 1]
  bool visible = true;
  float line_width_px = 2.0f;                   // curves only
};

// What an extra pass gets (add_pass): it runs after the scene is drawn into target_fbo,
// whose depth buffer then holds the scene's nearest depth (also in transparent mode), and
// before the overlays. GL state on entry: viewport (0, 0, width, height), depth test on
// (GL_LESS), blending off, program 0, target_fbo bound for drawing. Leave it so.
struct PassContext {
  int width = 0, height = 0;       // [px]
  GLuint target_fbo = 0;           // the framebuffer being drawn (0: the window)
  glm::mat4 view3{1.0f}, proj3{1.0f};  // shadow -> camera, camera -> clip (float, as in GLSL)
  glm::dmat4 shadow_to_clip{1.0};
  const core::View4* view = nullptr;        // the 4D view of this frame
  const Camera3* camera = nullptr;
  const RenderOptions* options = nullptr;
  glm::vec2 w_range{-1.0f, 1.0f};  // the depth-colour range in use [su]
  GlAccounting* acct = nullptr;    // wrap GL calls in GlScope(*acct), add uploads to it
};
using PassFn = std::function<void(const PassContext&)>;

// Crossing marks / cutaway on one surface item, drawn by the surface shader itself so they
// compose with every other mode (screen door, wireframe, transparency, tunnel, depth
// colour). The buffer textures belong to a CrossingMarksPass (crossing_marks.h), which
// keeps them alive while they are set here.
struct SurfaceMarks {
  GLuint marks_tex = 0;     // GL_RGBA32I per triangle: near_lo, near_hi, far_lo, far_hi
  GLuint segments_tex = 0;  // GL_RGBA32F, 2 per segment (shadow space)
  glm::dmat4 rotation{1.0};  // the 4D view the marks were computed for
  float width = 0.08f, cut_width = 0.08f;  // [su]
  bool marks = false, cutaway = false;
  glm::vec3 near_colour{0.15f, 0.35f, 0.95f}, far_colour{0.90f, 0.20f, 0.15f};
  // The colouring mode: GL_RGBA32F per triangle, its sheet's colour (a SheetColours'),
  // 0 = drawn plain. The marks' bands are drawn over it.
  GLuint colours_tex = 0;
};

// What the picture is drawn on; the visual modes (depth colour among them) are RenderOptions.
struct RenderSettings {
  glm::vec4 background{0.11f, 0.12f, 0.14f, 1.0f};
  bool sync = false;                // glFinish at the end, so gl_ms includes the GPU work
};

class Renderer {
 public:
  Renderer();  // out of line: members hold unique_ptr<Overlay> (incomplete here)
  ~Renderer();  // frees GL objects; the context must still be current
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Compiles the shaders. false with a sentence in *error when GL 3.3 core is missing.
  bool init(std::string* error);

  // Uploads the geometry (float32): positions, tangent_u, tangent_v, triangles. Missing
  // or short tangent arrays upload zeros and the shader falls back to facet normals.
  ItemHandle add_surface(const core::Surface& s, const ItemStyle& style = {});
  ItemHandle add_curve(const core::Curve& c, const ItemStyle& style = {});
  // New geometry for an existing item (same handle). false if the handle is unknown.
  bool replace_surface(ItemHandle h, const core::Surface& s);
  bool replace_curve(ItemHandle h, const core::Curve& c);
  // New positions for an existing item of the same vertex count (an edit that keeps the
  // topology): only its vertex buffer is rewritten, in place; the triangles are not sent
  // again and no other item is touched. false if the handle is unknown, of the other kind,
  // or the count differs (then nothing is uploaded).
  bool update_surface_positions(ItemHandle h, const core::Surface& s);
  bool update_curve_positions(ItemHandle h, const core::Curve& c);
  // The same for a few vertices: changed (ascending, each once) names those whose position
  // or tangents differ from what the GPU holds (the rest of s must equal it). They go up
  // as spans (runs of changed vertices, gaps of up to kSpanGap unchanged ones merged in),
  // one glBufferSubData each; as the whole buffer when the spans would cover most of it
  // (or changed is null, or not ascending).
  bool update_surface_positions(ItemHandle h, const core::Surface& s, const uint32_t* changed, size_t count);
  static constexpr size_t kSpanGap = 8;
  // Uploads since init, by kind: whole items (add_*, replace_*) and positions only (of
  // those, ranged: sent as spans, and how many spans); the bytes positions-only updates sent.
  struct UploadCounts {
    uint64_t full = 0, positions = 0;
    uint64_t ranged = 0, spans = 0, position_bytes = 0;
  };
  const UploadCounts& upload_counts() const { return upload_counts_; }
  bool set_style(ItemHandle h, const ItemStyle& style);
  // Marks for a surface item (marks_tex 0 or neither flag: none). false if not a surface.
  bool set_surface_marks(ItemHandle h, const SurfaceMarks& m);
  void remove(ItemHandle h);
  void clear();
  size_t item_count() const { return items_.size(); }

  // Uniform state only: costs O(1) whatever the vertex count.
  void set_view(const core::View4& view) { view_ = view; }
  const core::View4& view() const { return view_; }
  void set_camera(const Camera3& camera) { camera_ = camera; }
  const Camera3& camera() const { return camera_; }
  void set_settings(const RenderSettings& s) { settings_ = s; }
  const RenderSettings& settings() const { return settings_; }

  // Clears and draws every visible item into the bound draw framebuffer (viewport
  // 0,0,width,height), then the overlay if given. Returns this frame's stats (uploads
  // since the previous frame count in this one).
  FrameStats render(int width, int height, Overlay* overlay = nullptr);
  const FrameStats& last_stats() const { return last_stats_; }

  // Shadow space -> clip for the current camera and an aspect (for overlays, picking).
  glm::dmat4 shadow_to_clip(int width, int height) const;

  // The visual modes (render_options.h). Uniform state except tube (rebuilt on the CPU
  // from the curve's shadow when the view or a tube parameter changes) and transparency
  // (allocates its layer textures at the frame size on first use).
  void set_options(const RenderOptions& o) { options_ = o; }
  const RenderOptions& options() const { return options_; }
  // The probe in shadow space, for the tunnel (set it each frame; invalid: no tunnel).
  void set_probe(const glm::dvec3& shadow_pos, bool valid) { probe_ = shadow_pos, probe_valid_ = valid; }
  // One probe sample for probe_trail: shadow position and its 4D depth w. A ring buffer
  // keeps the last options().probe_trail.length samples.
  void add_probe_sample(const glm::dvec3& shadow_pos, double w);
  void clear_probe_trail() { trail_.clear(); }
  size_t probe_trail_size() const { return trail_.size(); }
  // Largest |p| over the uploaded geometry [su]: orthographic w lies in [-r, r].
  double scene_radius4() const;
  // The depth-colour range this frame uses (auto: [-r, r]).
  glm::vec2 depth_range() const;

  // Extra passes (crossing marks, cutaway, knot diagrams): called in id order each frame
  // after the scene pass, with its depth buffer (see PassContext). Returns an id > 0.
  uint32_t add_pass(PassFn fn);
  void remove_pass(uint32_t id);

  // The accounting of this renderer's frames; the overlay adds its uploads to it.
  GlAccounting& accounting() { return acct_; }

 private:
  struct TubeKey {  // what a tube was built for
    glm::dmat4 rotation{0.0};
    int projection = -1;
    double eye_d = 0, radius = 0;
    int sides = 0;
    bool frenet = false;
    bool operator==(const TubeKey&) const = default;
  };
  struct Item {
    bool is_curve = false;
    ItemStyle style;
    GLuint vao = 0, vbo = 0, ibo = 0, tex = 0;  // tex: buffer texture for curves
    GLuint vtex = 0, itex = 0;                  // surfaces: vbo / ibo as buffer textures
    GLsizei count = 0;                          // surface: indices; curve: ribbon vertices
    GLint point_count = 0;
    GLsizei vertex_count = 0;
    double radius4 = 0.0;                       // max |p|
    uint32_t farthest = 0;                      // surfaces: a vertex at radius4
    bool in_r3 = false;                         // curve with w = 0: depth colour by z
    std::vector<glm::dvec4> points;             // curves: kept for tubes
    bool closed = false;
    std::unique_ptr<Item> tube;                 // curves: the tube surface, when built
    TubeKey tube_key;
    SurfaceMarks marks;                         // surfaces: crossing marks / cutaway
  };
  void upload_surface(Item& it, const core::Surface& s);
  void upload_curve(Item& it, const core::Curve& c);
  void free_item(Item& it);
  struct Uniforms {  // looked up once at init: a frame makes no name look-ups
    GLint rot4 = -1, perspective = -1, eye_d = -1, view3 = -1, proj3 = -1, depth_z = -1;
    GLint colour = -1, depth_colour = -1, w_range = -1, map = -1, alpha = -1;
    GLint peel = -1, prev_depth = -1;
    GLint points = -1, point_count = -1, viewport = -1, width = -1, point_mode = -1;  // curves
    GLint expanded = -1, verts = -1, indices = -1, floor = -1, floor_y = -1, point_px = -1;
    GLint depth_bias = -1, unlit = -1, screen_door = -1, sd_t = -1, wire = -1, wire_px = -1;
    GLint tunnel = -1, probe_eye = -1, tunnel_rs = -1, tunnel_blend = -1;
    GLint cm_mode = -1, cm_marks = -1, cm_segments = -1, cm_width = -1, cm_cut_width = -1;
    GLint cm_near = -1, cm_far = -1, cm_rot4 = -1;
    GLint sheet_colours = -1, sheet_colours_on = -1;
  };
  static Uniforms locate(GLuint prog);
  // What one scene draw needs; kind selects the variant.
  enum class DrawKind { Colour, Peel, DepthOnly, Floor };
  struct Frame {
    int width = 0, height = 0;
    glm::mat4 view3{1.0f}, proj3{1.0f};
    glm::vec2 w_range{-1.0f, 1.0f};
    GLuint target = 0;
  };
  void set_common_uniforms(const Uniforms& u, const Frame& f, bool tube_space);
  void set_mode_uniforms(const Uniforms& u, const Frame& f, DrawKind kind);
  void draw_geometry(const Frame& f, DrawKind kind);
  void draw_scene(const Frame& f, const glm::bvec4& mask);
  bool draw_transparent(const Frame& f, const glm::bvec4& mask);
  bool ensure_peel_targets(int width, int height);
  void free_peel_targets();
  void update_tubes();
  double floor_y() const;
  void draw_hud(const Frame& f);

  GLuint surface_prog_ = 0, curve_prog_ = 0, composite_prog_ = 0;
  GLint composite_tex_ = -1, composite_premul_ = -1;
  Uniforms surface_u_, curve_u_;
  // Depth peeling: a layer colour + two ping-pong depth textures, and the accumulation.
  GLuint peel_fbo_[2] = {0, 0}, peel_depth_[2] = {0, 0}, layer_tex_ = 0;
  GLuint accum_fbo_ = 0, accum_tex_ = 0, query_ = 0;
  int peel_w_ = 0, peel_h_ = 0;
  bool peel_active_ = false;
  bool in_frame_ = false;     // inside render(): uploads are already in the frame's wall time  // a layer after the first: test against the previous depth
  RenderOptions options_;
  glm::dvec3 probe_{0.0};
  bool probe_valid_ = false;
  struct TrailSample {
    glm::dvec3 p;
    double w;
  };
  std::deque<TrailSample> trail_;
  std::unique_ptr<Overlay> hud_, trail_overlay_;  // legend + gizmo (in NDC); probe trail
  std::map<uint32_t, PassFn> passes_;
  uint32_t next_pass_ = 1;
  GLuint empty_vao_ = 0;  // attribute-less draws still need a VAO in a core profile
  std::map<ItemHandle, Item> items_;  // ordered: stable draw order
  ItemHandle next_handle_ = 1;
  core::View4 view_;
  Camera3 camera_;
  RenderSettings settings_;
  GlAccounting acct_;
  FrameStats last_stats_;
  UploadCounts upload_counts_;
  std::vector<glm::vec4> span_scratch_;  // a span's vertices as uploaded (3 vec4 each)
};

}  // namespace sb::render
