// Index: [SECTION] Set-up | Geometry upload | Tubes | Frame | Modes: transparency | HUD
#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "core/so4.h"
#include "render/overlay.h"
#include "render/shader_sources.h"
#include "render/tube.h"

namespace sb::render {

namespace {

using Clock = GlAccounting::Clock;

// One surface vertex as the GPU sees it: 48 bytes.
struct GpuVertex {
  glm::vec4 pos, tu, tv;
};

glm::vec4 at_or_zero(const std::vector<glm::dvec4>& v, size_t i) {
  return i < v.size() ? glm::vec4(v[i]) : glm::vec4(0.0f);
}

GpuVertex gpu_vertex(const core::Surface& s, size_t i) {
  return {glm::vec4(s.positions[i]), at_or_zero(s.tangent_u, i), at_or_zero(s.tangent_v, i)};
}

// The largest |p| (the camera frames the scene by it) and a vertex that has it.
void farthest_vertex(const core::Surface& s, double* radius4, uint32_t* farthest) {
  double r = 0.0;
  uint32_t at = 0;
  for (size_t i = 0; i < s.positions.size(); ++i)
    if (const double l = glm::length(s.positions[i]); l > r) r = l, at = uint32_t(i);
  *radius4 = r;
  *farthest = at;
}

// A surface's vertices as the full upload and the positions-only update both send them
// (a ranged update sends some of the same, gpu_vertex each).
std::vector<GpuVertex> gpu_vertices(const core::Surface& s, double* radius4, uint32_t* farthest) {
  std::vector<GpuVertex> verts(s.positions.size());
  for (size_t i = 0; i < verts.size(); ++i) verts[i] = gpu_vertex(s, i);
  farthest_vertex(s, radius4, farthest);
  return verts;
}

// Texture units: 0 curve points, 1 surface vertices, 2 surface indices, 3 previous peel
// depth, 4 compositing source.
constexpr GLint kUnitVerts = 1, kUnitIndices = 2, kUnitPrevDepth = 3, kUnitComposite = 4,
                kUnitCmMarks = 5, kUnitCmSegments = 6, kUnitSheetColours = 7;

}  // namespace

// [SECTION] Set-up

Renderer::Renderer() = default;

Renderer::~Renderer() {
  clear();
  free_peel_targets();
  if (surface_prog_) glDeleteProgram(surface_prog_);
  if (curve_prog_) glDeleteProgram(curve_prog_);
  if (composite_prog_) glDeleteProgram(composite_prog_);
  if (empty_vao_) glDeleteVertexArrays(1, &empty_vao_);
  if (query_) glDeleteQueries(1, &query_);
}

Renderer::Uniforms Renderer::locate(GLuint p) {
  Uniforms u;
  auto at = [p](const char* n) { return glGetUniformLocation(p, n); };
  u.rot4 = at("u_rot4"), u.perspective = at("u_perspective"), u.eye_d = at("u_eye_d");
  u.view3 = at("u_view3"), u.proj3 = at("u_proj3"), u.depth_z = at("u_depth_z");
  u.colour = at("u_colour"), u.depth_colour = at("u_depth_colour"), u.w_range = at("u_w_range");
  u.map = at("u_map"), u.alpha = at("u_alpha"), u.peel = at("u_peel"), u.prev_depth = at("u_prev_depth");
  u.points = at("u_points"), u.point_count = at("u_point_count"), u.viewport = at("u_viewport_px");
  u.width = at("u_width_px"), u.point_mode = at("u_point_mode");
  u.expanded = at("u_expanded"), u.verts = at("u_verts"), u.indices = at("u_indices");
  u.floor = at("u_floor"), u.floor_y = at("u_floor_y"), u.point_px = at("u_point_px");
  u.depth_bias = at("u_depth_bias"), u.unlit = at("u_unlit"), u.screen_door = at("u_screen_door");
  u.sd_t = at("u_sd_t"), u.wire = at("u_wire"), u.wire_px = at("u_wire_px");
  u.tunnel = at("u_tunnel"), u.probe_eye = at("u_probe_eye"), u.tunnel_rs = at("u_tunnel_rs");
  u.tunnel_blend = at("u_tunnel_blend");
  u.cm_mode = at("u_cm_mode"), u.cm_marks = at("u_cm_marks"), u.cm_segments = at("u_cm_segments");
  u.cm_width = at("u_cm_width"), u.cm_cut_width = at("u_cm_cut_width"), u.cm_near = at("u_cm_near_colour");
  u.cm_far = at("u_cm_far_colour"), u.cm_rot4 = at("u_cm_rot4");
  u.sheet_colours = at("u_sheet_colours"), u.sheet_colours_on = at("u_sheet_colours_on");
  return u;
}

bool Renderer::init(std::string* error) {
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 33) {
    if (error)
      *error = "The renderer needs OpenGL 3.3 core; this context is " + std::to_string(major) +
               "." + std::to_string(minor) + ".";
    return false;
  }
  surface_prog_ = build_program({shaders::project4_glsl, shaders::surface_vert},
                                {shaders::shade_glsl, shaders::surface_frag}, "surface", error);
  if (!surface_prog_) return false;
  curve_prog_ = build_program({shaders::project4_glsl, shaders::curve_vert},
                              {shaders::shade_glsl, shaders::flat_frag}, "curve", error);
  if (!curve_prog_) return false;
  composite_prog_ = build_program({shaders::screen_vert}, {shaders::composite_frag}, "composite", error);
  if (!composite_prog_) return false;
  composite_tex_ = glGetUniformLocation(composite_prog_, "u_tex");
  composite_premul_ = glGetUniformLocation(composite_prog_, "u_premultiply");
  surface_u_ = locate(surface_prog_);
  curve_u_ = locate(curve_prog_);
  glGenVertexArrays(1, &empty_vao_);
  glGenQueries(1, &query_);
  hud_ = std::make_unique<Overlay>();
  trail_overlay_ = std::make_unique<Overlay>();
  if (!hud_->init(error) || !trail_overlay_->init(error)) return false;
  trail_overlay_->set_depth_test(true);
  return true;
}

// [SECTION] Geometry upload: the only place vertices cross to the GPU.

void Renderer::upload_surface(Item& it, const core::Surface& s) {
  ++upload_counts_.full;
  const auto t0 = Clock::now();
  const std::vector<GpuVertex> verts = gpu_vertices(s, &it.radius4, &it.farthest);
  static_assert(sizeof(glm::u32vec3) == 3 * sizeof(uint32_t));
  const auto vbytes = static_cast<GLsizeiptr>(verts.size() * sizeof(GpuVertex));
  const auto ibytes = static_cast<GLsizeiptr>(s.triangles.size() * sizeof(glm::u32vec3));
  {
    GlScope gl(acct_);
    if (!it.vao) glGenVertexArrays(1, &it.vao);
    if (!it.vbo) glGenBuffers(1, &it.vbo);
    if (!it.ibo) glGenBuffers(1, &it.ibo);
    glBindVertexArray(it.vao);
    glBindBuffer(GL_ARRAY_BUFFER, it.vbo);
    glBufferData(GL_ARRAY_BUFFER, vbytes, verts.data(), GL_STATIC_DRAW);
    for (GLuint a = 0; a < 3; ++a) {
      glEnableVertexAttribArray(a);
      glVertexAttribPointer(a, 4, GL_FLOAT, GL_FALSE, sizeof(GpuVertex),
                            reinterpret_cast<const void*>(a * sizeof(glm::vec4)));
    }
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, it.ibo);  // recorded in the VAO
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, ibytes, s.triangles.data(), GL_STATIC_DRAW);
    glBindVertexArray(0);
    // The same buffers seen as buffer textures, for expanded draws (no copy, no upload).
    if (!it.vtex) glGenTextures(1, &it.vtex);
    if (!it.itex) glGenTextures(1, &it.itex);
    glBindTexture(GL_TEXTURE_BUFFER, it.vtex);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, it.vbo);
    glBindTexture(GL_TEXTURE_BUFFER, it.itex);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_R32UI, it.ibo);
    glBindTexture(GL_TEXTURE_BUFFER, 0);
  }
  acct_.add_bytes(static_cast<uint64_t>(vbytes + ibytes));
  it.count = static_cast<GLsizei>(s.triangles.size() * 3);
  it.vertex_count = static_cast<GLsizei>(verts.size());
  // Between frames this is extra host work; inside render() (tubes) the wall time has it.
  if (!in_frame_) acct_.add_host(Clock::now() - t0);  // the GL part is subtracted in finish_frame
}

void Renderer::upload_curve(Item& it, const core::Curve& c) {
  ++upload_counts_.full;
  const auto t0 = Clock::now();
  std::vector<glm::vec4> pts(c.positions.begin(), c.positions.end());
  it.points = c.positions;
  it.closed = c.closed;
  it.in_r3 = true;
  it.radius4 = 0.0;
  for (const auto& p : c.positions) {
    it.in_r3 = it.in_r3 && p.w == 0.0;
    it.radius4 = std::max(it.radius4, glm::length(p));
  }
  it.tube.reset();  // rebuilt on demand
  const auto bytes = static_cast<GLsizeiptr>(pts.size() * sizeof(glm::vec4));
  {
    GlScope gl(acct_);
    if (!it.vbo) glGenBuffers(1, &it.vbo);
    if (!it.tex) glGenTextures(1, &it.tex);
    glBindBuffer(GL_TEXTURE_BUFFER, it.vbo);
    glBufferData(GL_TEXTURE_BUFFER, bytes, pts.data(), GL_STATIC_DRAW);
    glBindTexture(GL_TEXTURE_BUFFER, it.tex);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, it.vbo);
    glBindTexture(GL_TEXTURE_BUFFER, 0);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
  }
  acct_.add_bytes(static_cast<uint64_t>(bytes));
  const size_t n = pts.size();
  const size_t segments = n < 2 ? 0 : (c.closed ? n : n - 1);
  it.count = static_cast<GLsizei>(segments * 6);
  it.point_count = static_cast<GLint>(n);
  acct_.add_host(Clock::now() - t0);
}

ItemHandle Renderer::add_surface(const core::Surface& s, const ItemStyle& style) {
  ItemHandle h = next_handle_++;
  Item& it = items_[h];
  it.style = style;
  upload_surface(it, s);
  return h;
}

ItemHandle Renderer::add_curve(const core::Curve& c, const ItemStyle& style) {
  ItemHandle h = next_handle_++;
  Item& it = items_[h];
  it.is_curve = true;
  it.style = style;
  upload_curve(it, c);
  return h;
}

bool Renderer::replace_surface(ItemHandle h, const core::Surface& s) {
  auto found = items_.find(h);
  if (found == items_.end() || found->second.is_curve) return false;
  found->second.marks = {};  // they index the old triangles
  upload_surface(found->second, s);
  return true;
}

bool Renderer::replace_curve(ItemHandle h, const core::Curve& c) {
  auto found = items_.find(h);
  if (found == items_.end() || !found->second.is_curve) return false;
  upload_curve(found->second, c);
  return true;
}

bool Renderer::set_surface_marks(ItemHandle h, const SurfaceMarks& m) {
  auto found = items_.find(h);
  if (found == items_.end() || found->second.is_curve) return false;
  found->second.marks = m;
  return true;
}

bool Renderer::update_surface_positions(ItemHandle h, const core::Surface& s) {
  auto found = items_.find(h);
  if (found == items_.end() || found->second.is_curve || !found->second.vbo ||
      GLsizei(s.positions.size()) != found->second.vertex_count)
    return false;
  Item& it = found->second;
  const auto t0 = Clock::now();
  const std::vector<GpuVertex> verts = gpu_vertices(s, &it.radius4, &it.farthest);
  const auto vbytes = static_cast<GLsizeiptr>(verts.size() * sizeof(GpuVertex));
  {
    GlScope gl(acct_);
    glBindBuffer(GL_ARRAY_BUFFER, it.vbo);
    glBufferSubData(GL_ARRAY_BUFFER, 0, vbytes, verts.data());  // same size: the buffer textures stay valid
    glBindBuffer(GL_ARRAY_BUFFER, 0);
  }
  acct_.add_bytes(static_cast<uint64_t>(vbytes));
  ++upload_counts_.positions;
  upload_counts_.position_bytes += static_cast<uint64_t>(vbytes);
  if (!in_frame_) acct_.add_host(Clock::now() - t0);
  return true;
}

bool Renderer::update_surface_positions(ItemHandle h, const core::Surface& s, const uint32_t* changed, size_t count) {
  auto found = items_.find(h);
  if (found == items_.end() || found->second.is_curve || !found->second.vbo ||
      GLsizei(s.positions.size()) != found->second.vertex_count)
    return false;
  Item& it = found->second;
  const size_t nv = s.positions.size();
  if (!changed) return update_surface_positions(h, s);
  for (size_t i = 0; i < count; ++i)
    if (changed[i] >= nv || (i > 0 && changed[i] <= changed[i - 1])) return update_surface_positions(h, s);
  // The spans: [begin, end) runs, a gap of up to kSpanGap unchanged vertices merged in
  // (one call costs more than a few vertices' bytes).
  std::vector<std::pair<uint32_t, uint32_t>> spans;
  size_t covered = 0;
  for (size_t i = 0; i < count;) {
    uint32_t end = changed[i] + 1;
    size_t j = i + 1;
    while (j < count && changed[j] <= end + kSpanGap) end = changed[j++] + 1;
    spans.emplace_back(changed[i], end);
    covered += end - changed[i];
    i = j;
  }
  if (covered * 2 > nv) return update_surface_positions(h, s);  // most moved: one call
  const auto t0 = Clock::now();
  {
    GlScope gl(acct_);
    glBindBuffer(GL_ARRAY_BUFFER, it.vbo);
    for (const auto& [b, e] : spans) {
      span_scratch_.resize(size_t(e - b) * 3);
      for (uint32_t v = b; v < e; ++v) {
        const GpuVertex g = gpu_vertex(s, v);
        span_scratch_[3 * (v - b)] = g.pos, span_scratch_[3 * (v - b) + 1] = g.tu, span_scratch_[3 * (v - b) + 2] = g.tv;
      }
      glBufferSubData(GL_ARRAY_BUFFER, GLintptr(b) * GLintptr(sizeof(GpuVertex)),
                      GLsizeiptr(e - b) * GLsizeiptr(sizeof(GpuVertex)), span_scratch_.data());
    }
    glBindBuffer(GL_ARRAY_BUFFER, 0);
  }
  // The radius as a full upload computes it: only when the farthest vertex came in is
  // every vertex looked at again (nothing is uploaded for that).
  bool rescan = false;
  for (size_t i = 0; i < count; ++i) {
    const double l = glm::length(s.positions[changed[i]]);
    if (l > it.radius4) it.radius4 = l, it.farthest = changed[i];
    else if (changed[i] == it.farthest && l < it.radius4) rescan = true;
  }
  if (rescan) farthest_vertex(s, &it.radius4, &it.farthest);
  const uint64_t bytes = covered * sizeof(GpuVertex);
  acct_.add_bytes(bytes);
  ++upload_counts_.positions, ++upload_counts_.ranged;
  upload_counts_.spans += spans.size();
  upload_counts_.position_bytes += bytes;
  if (!in_frame_) acct_.add_host(Clock::now() - t0);
  return true;
}

bool Renderer::update_curve_positions(ItemHandle h, const core::Curve& c) {
  auto found = items_.find(h);
  if (found == items_.end() || !found->second.is_curve || !found->second.vbo ||
      GLint(c.positions.size()) != found->second.point_count)
    return false;
  Item& it = found->second;
  const auto t0 = Clock::now();
  std::vector<glm::vec4> pts(c.positions.begin(), c.positions.end());
  it.points = c.positions;
  it.in_r3 = true;
  it.radius4 = 0.0;
  for (const auto& p : c.positions) {
    it.in_r3 = it.in_r3 && p.w == 0.0;
    it.radius4 = std::max(it.radius4, glm::length(p));
  }
  if (it.tube) free_item(*it.tube);
  it.tube.reset();  // rebuilt from the new points on demand
  const auto bytes = static_cast<GLsizeiptr>(pts.size() * sizeof(glm::vec4));
  {
    GlScope gl(acct_);
    glBindBuffer(GL_TEXTURE_BUFFER, it.vbo);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, bytes, pts.data());
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
  }
  acct_.add_bytes(static_cast<uint64_t>(bytes));
  ++upload_counts_.positions;
  upload_counts_.position_bytes += static_cast<uint64_t>(bytes);
  acct_.add_host(Clock::now() - t0);
  return true;
}

bool Renderer::set_style(ItemHandle h, const ItemStyle& style) {
  auto found = items_.find(h);
  if (found == items_.end()) return false;
  found->second.style = style;
  return true;
}

void Renderer::free_item(Item& it) {
  if (it.tube) free_item(*it.tube);
  if (it.vao) glDeleteVertexArrays(1, &it.vao);
  if (it.vbo) glDeleteBuffers(1, &it.vbo);
  if (it.ibo) glDeleteBuffers(1, &it.ibo);
  if (it.tex) glDeleteTextures(1, &it.tex);
  if (it.vtex) glDeleteTextures(1, &it.vtex);
  if (it.itex) glDeleteTextures(1, &it.itex);
  it = Item{};
}

void Renderer::remove(ItemHandle h) {
  auto found = items_.find(h);
  if (found == items_.end()) return;
  free_item(found->second);
  items_.erase(found);
}

void Renderer::clear() {
  for (auto& [h, it] : items_) free_item(it);
  items_.clear();
}

double Renderer::scene_radius4() const {
  double r = 0.0;
  for (const auto& [h, it] : items_)
    if (it.style.visible) r = std::max(r, it.radius4);
  return r > 0.0 ? r : 1.0;
}

glm::vec2 Renderer::depth_range() const {
  const auto& dc = options_.depth_colour;
  if (!dc.auto_range) return {dc.w_min, dc.w_max};
  const float r = float(scene_radius4());
  return {-r, r};
}

void Renderer::add_probe_sample(const glm::dvec3& p, double w) {
  trail_.push_back({p, w});
  const size_t cap = size_t(std::max(2, options_.probe_trail.length));
  while (trail_.size() > cap) trail_.pop_front();
}

uint32_t Renderer::add_pass(PassFn fn) {
  const uint32_t id = next_pass_++;
  passes_[id] = std::move(fn);
  return id;
}

void Renderer::remove_pass(uint32_t id) { passes_.erase(id); }

// [SECTION] Tubes: CPU frames from the curve's shadow, rebuilt only when the view changes.

void Renderer::update_tubes() {
  const auto& o = options_.tube;
  TubeKey key{view_.rotation, int(view_.projection), view_.eye_distance, o.radius, o.sides, o.frenet};
  for (auto& [h, it] : items_) {
    if (!it.is_curve || !it.style.visible || it.points.size() < 2) continue;
    if (it.tube && it.tube_key == key) continue;
    std::vector<glm::dvec3> p(it.points.size());
    std::vector<double> depth(it.points.size());
    for (size_t i = 0; i < p.size(); ++i) {
      const core::ShadowPoint s = core::project(view_, it.points[i]);
      p[i] = s.position;
      depth[i] = it.in_r3 ? glm::dvec3(view_.rotation * it.points[i]).z : s.w;
    }
    const core::Surface tube = tube_surface(p, depth, it.closed, o.radius, o.sides, o.frenet);
    if (!it.tube) it.tube = std::make_unique<Item>();
    it.tube->style = it.style;
    upload_surface(*it.tube, tube);
    it.tube->radius4 = it.radius4;
    it.tube_key = key;
  }
}

// [SECTION] Frame

glm::dmat4 Renderer::shadow_to_clip(int width, int height) const {
  const double aspect = height > 0 ? double(width) / double(height) : 1.0;
  return camera_.projection(aspect) * camera_.view();
}

double Renderer::floor_y() const {
  double r = scene_radius4();
  if (view_.projection == core::Projection::Perspective && view_.eye_distance > 1.01 * r)
    r *= view_.eye_distance / (view_.eye_distance - r);  // the shadow grows by d / (d - w)
  if (options_.tube.on) r += options_.tube.radius;
  return -1.15 * r;
}

// tube_space: tube vertices are already in shadow space (xyz, depth): identity, orthographic.
void Renderer::set_common_uniforms(const Uniforms& u, const Frame& f, bool tube_space) {
  const glm::mat4 rot4 = tube_space ? glm::mat4(1.0f) : glm::mat4(view_.rotation);
  glUniformMatrix4fv(u.rot4, 1, GL_FALSE, glm::value_ptr(rot4));
  glUniform1i(u.perspective, !tube_space && view_.projection == core::Projection::Perspective ? 1 : 0);
  glUniform1f(u.eye_d, static_cast<float>(view_.eye_distance));
  glUniformMatrix4fv(u.view3, 1, GL_FALSE, glm::value_ptr(f.view3));
  glUniformMatrix4fv(u.proj3, 1, GL_FALSE, glm::value_ptr(f.proj3));
  glUniform1i(u.depth_z, 0);
  glUniform1i(u.depth_colour, options_.depth_colour.on ? 1 : 0);
  glUniform1i(u.map, options_.depth_colour.map);
  glUniform2f(u.w_range, f.w_range.x, f.w_range.y);
}

void Renderer::set_mode_uniforms(const Uniforms& u, const Frame& f, DrawKind kind) {
  const bool peel = kind == DrawKind::Peel;
  glUniform1i(u.peel, 0);  // the first layer peels nothing; draw_transparent sets it
  glUniform1i(u.prev_depth, kUnitPrevDepth);
  glUniform1f(u.alpha, peel ? options_.transparent.alpha : 1.0f);
  glUniform1i(u.floor, kind == DrawKind::Floor ? 1 : 0);
  glUniform1f(u.floor_y, float(floor_y()));
  glUniform1i(u.unlit, kind == DrawKind::Floor ? 1 : 0);
  glUniform1i(u.screen_door, options_.screen_door.on && kind != DrawKind::Floor ? 1 : 0);
  glUniform1f(u.sd_t, options_.screen_door.t);
  glUniform1i(u.wire, options_.wireframe.on && kind != DrawKind::Floor ? 1 : 0);
  glUniform1f(u.wire_px, options_.wireframe.width_px);
  glUniform1i(u.verts, kUnitVerts);
  glUniform1i(u.indices, kUnitIndices);
  glUniform1f(u.point_px, options_.vertices.size_px);
  glUniform1f(u.depth_bias, 0.0f);
  const bool tunnel = options_.tunnel.on && probe_valid_ && kind != DrawKind::Floor;
  glUniform1i(u.tunnel, tunnel ? 1 : 0);
  const glm::vec3 pe = glm::vec3(f.view3 * glm::vec4(glm::vec3(probe_), 1.0f));
  glUniform3f(u.probe_eye, pe.x, pe.y, pe.z);
  glUniform2f(u.tunnel_rs, options_.tunnel.radius, options_.tunnel.softness);
  glUniform1i(u.tunnel_blend, peel ? 1 : 0);
  glUniform1i(u.cm_mode, 0);  // per item (draw_geometry)
  glUniform1i(u.cm_marks, kUnitCmMarks);
  glUniform1i(u.cm_segments, kUnitCmSegments);
  glUniform1i(u.sheet_colours, kUnitSheetColours);
  glUniform1i(u.sheet_colours_on, 0);  // per item (draw_geometry)
}

// Draws every visible item once with the variant `kind` (programs, uniforms, draws).
void Renderer::draw_geometry(const Frame& f, DrawKind kind) {
  const bool expanded = (options_.screen_door.on || options_.wireframe.on) && kind != DrawKind::Floor;
  const glm::vec4 bg = settings_.background;
  const glm::vec4 floor_colour(glm::vec3(bg) * (1.0f - options_.floor_shadow.darkness), 1.0f);
  auto draw_surface = [&](const Item& it, bool tube_space) {
    glUniform4fv(surface_u_.colour, 1, glm::value_ptr(kind == DrawKind::Floor ? floor_colour : it.style.colour));
    // Marks on the faces only: the floor shadow keeps the whole outline.
    const SurfaceMarks& m = it.marks;
    const int cm_mode = m.marks_tex && m.segments_tex && kind != DrawKind::Floor && !tube_space
                            ? (m.marks ? 1 : 0) | (m.cutaway ? 2 : 0)
                            : 0;
    glUniform1i(surface_u_.cm_mode, cm_mode);
    if (cm_mode) {
      const glm::mat4 r(m.rotation);
      glUniformMatrix4fv(surface_u_.cm_rot4, 1, GL_FALSE, glm::value_ptr(r));
      glUniform1f(surface_u_.cm_width, m.width);
      glUniform1f(surface_u_.cm_cut_width, m.cut_width);
      glUniform3fv(surface_u_.cm_near, 1, glm::value_ptr(m.near_colour));
      glUniform3fv(surface_u_.cm_far, 1, glm::value_ptr(m.far_colour));
      glActiveTexture(GL_TEXTURE0 + kUnitCmMarks);
      glBindTexture(GL_TEXTURE_BUFFER, m.marks_tex);
      glActiveTexture(GL_TEXTURE0 + kUnitCmSegments);
      glBindTexture(GL_TEXTURE_BUFFER, m.segments_tex);
      glActiveTexture(GL_TEXTURE0);
    }
    const bool sheet_colours = m.colours_tex && kind != DrawKind::Floor && !tube_space;
    glUniform1i(surface_u_.sheet_colours_on, sheet_colours ? 1 : 0);
    if (sheet_colours) {
      glActiveTexture(GL_TEXTURE0 + kUnitSheetColours);
      glBindTexture(GL_TEXTURE_BUFFER, m.colours_tex);
      glActiveTexture(GL_TEXTURE0);
    }
    if (expanded) {
      glUniform1i(surface_u_.expanded, 1);
      glActiveTexture(GL_TEXTURE0 + kUnitVerts);
      glBindTexture(GL_TEXTURE_BUFFER, it.vtex);
      glActiveTexture(GL_TEXTURE0 + kUnitIndices);
      glBindTexture(GL_TEXTURE_BUFFER, it.itex);
      glActiveTexture(GL_TEXTURE0);
      glBindVertexArray(empty_vao_);
      glDrawArrays(GL_TRIANGLES, 0, it.count);
    } else {
      glUniform1i(surface_u_.expanded, 0);
      glBindVertexArray(it.vao);
      glDrawElements(GL_TRIANGLES, it.count, GL_UNSIGNED_INT, nullptr);
    }
    // Vertex dots for meshes, not for tubes (their rings are ours, not the object's).
    if (options_.vertices.on && !tube_space && kind != DrawKind::Floor && kind != DrawKind::DepthOnly) {
      glUniform1i(surface_u_.expanded, 0);
      glUniform1i(surface_u_.unlit, 1);
      glUniform1i(surface_u_.screen_door, 0);
      glUniform1i(surface_u_.cm_mode, 0);  // gl_PrimitiveID counts points here
      glUniform1i(surface_u_.sheet_colours_on, 0);
      glUniform1f(surface_u_.depth_bias, 1e-4f);
      const glm::vec4 dot(0.95f, 0.95f, 0.95f, 1.0f);
      glUniform4fv(surface_u_.colour, 1, glm::value_ptr(dot));
      glBindVertexArray(it.vao);
      glDrawArrays(GL_POINTS, 0, it.vertex_count);
      set_mode_uniforms(surface_u_, f, kind);  // back to the faces' state
      if (kind == DrawKind::Peel) glUniform1i(surface_u_.peel, peel_active_ ? 1 : 0);
    }
  };

  glUseProgram(surface_prog_);
  set_common_uniforms(surface_u_, f, false);
  set_mode_uniforms(surface_u_, f, kind);
  if (kind == DrawKind::Peel) glUniform1i(surface_u_.peel, peel_active_ ? 1 : 0);
  for (const auto& [h, it] : items_)
    if (!it.is_curve && it.style.visible && it.count > 0) draw_surface(it, false);
  if (options_.tube.on) {
    set_common_uniforms(surface_u_, f, true);
    for (const auto& [h, it] : items_)
      if (it.is_curve && it.style.visible && it.tube && it.tube->count > 0) draw_surface(*it.tube, true);
  }

  glUseProgram(curve_prog_);
  set_common_uniforms(curve_u_, f, false);
  glUniform1i(curve_u_.peel, kind == DrawKind::Peel && peel_active_ ? 1 : 0);
  glUniform1i(curve_u_.prev_depth, kUnitPrevDepth);
  glUniform1i(curve_u_.floor, kind == DrawKind::Floor ? 1 : 0);
  glUniform1f(curve_u_.floor_y, float(floor_y()));
  glUniform2f(curve_u_.viewport, float(f.width), float(f.height));
  glUniform1i(curve_u_.points, 0);
  glUniform1f(curve_u_.point_px, options_.vertices.size_px);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(empty_vao_);
  for (const auto& [h, it] : items_) {
    if (!it.is_curve || !it.style.visible || it.count == 0) continue;
    glUniform1i(curve_u_.depth_z, it.in_r3 ? 1 : 0);
    glUniform1i(curve_u_.depth_colour, options_.depth_colour.on && kind != DrawKind::Floor);
    glUniform4fv(curve_u_.colour, 1, glm::value_ptr(kind == DrawKind::Floor ? floor_colour : it.style.colour));
    glUniform1i(curve_u_.point_count, it.point_count);
    glUniform1f(curve_u_.width, it.style.line_width_px);
    glBindTexture(GL_TEXTURE_BUFFER, it.tex);
    const bool as_tube = options_.tube.on && it.tube && kind != DrawKind::Floor;
    if (!as_tube) {
      glUniform1i(curve_u_.point_mode, 0);
      glDrawArrays(GL_TRIANGLES, 0, it.count);
    }
    if (options_.vertices.on && kind == DrawKind::Colour) {
      glUniform1i(curve_u_.point_mode, 1);
      const glm::vec4 dot(0.95f, 0.95f, 0.95f, 1.0f);
      glUniform1i(curve_u_.depth_colour, 0);
      glUniform4fv(curve_u_.colour, 1, glm::value_ptr(dot));
      glDrawArrays(GL_POINTS, 0, it.point_count);
      glUniform1i(curve_u_.point_mode, 0);
    }
  }
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glBindVertexArray(0);
  glUseProgram(0);
}

void Renderer::draw_scene(const Frame& f, const glm::bvec4& mask) {
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glColorMask(mask.r, mask.g, mask.b, mask.a);
  if (options_.floor_shadow.on) draw_geometry(f, DrawKind::Floor);
  if (!(options_.transparent.on && draw_transparent(f, mask))) {
    glColorMask(mask.r, mask.g, mask.b, mask.a);
    draw_geometry(f, DrawKind::Colour);
  }
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
}

FrameStats Renderer::render(int width, int height, Overlay* overlay) {
  const auto t0 = Clock::now();
  const double aspect = height > 0 ? double(width) / double(height) : 1.0;
  Frame f;
  f.width = width, f.height = height;
  f.view3 = glm::mat4(camera_.view());
  f.proj3 = glm::mat4(camera_.projection(aspect));
  f.w_range = depth_range();
  const auto& bg = settings_.background;
  {
    GlScope gl(acct_);
    GLint target = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
    f.target = GLuint(target);
    glViewport(0, 0, width, height);
    glClearColor(bg.r, bg.g, bg.b, bg.a);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glDisable(GL_CULL_FACE);  // two-sided surfaces
    glEnable(GL_PROGRAM_POINT_SIZE);
  }
  in_frame_ = true;
  if (options_.tube.on) update_tubes();  // CPU work: outside the GL scope
  in_frame_ = false;
  {
    GlScope gl(acct_);
    if (options_.anaglyph.on) {
      // Parallel eyes shifted along the camera's x: red is the left eye, cyan the right.
      const float half = 0.5f * options_.anaglyph.eye_sep * float(camera_.distance);
      Frame left = f, right = f;
      left.view3 = glm::translate(glm::mat4(1.0f), glm::vec3(half, 0, 0)) * f.view3;
      right.view3 = glm::translate(glm::mat4(1.0f), glm::vec3(-half, 0, 0)) * f.view3;
      draw_scene(left, {true, false, false, true});
      glClear(GL_DEPTH_BUFFER_BIT);
      draw_scene(right, {false, true, true, true});
    } else {
      draw_scene(f, {true, true, true, true});
    }
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
  }
  if (!passes_.empty()) {
    PassContext ctx;
    ctx.width = width, ctx.height = height, ctx.target_fbo = f.target;
    ctx.view3 = f.view3, ctx.proj3 = f.proj3, ctx.shadow_to_clip = shadow_to_clip(width, height);
    ctx.view = &view_, ctx.camera = &camera_, ctx.options = &options_, ctx.w_range = f.w_range;
    ctx.acct = &acct_;
    for (auto& [id, pass] : passes_) pass(ctx);
  }
  draw_hud(f);
  if (overlay) overlay->draw(shadow_to_clip(width, height), width, height, acct_);
  if (settings_.sync) {
    GlScope gl(acct_);
    glFinish();
  }
  last_stats_ = acct_.finish_frame(Clock::now() - t0);
  return last_stats_;
}

// [SECTION] Modes: transparency by depth peeling

void Renderer::free_peel_targets() {
  glDeleteFramebuffers(2, peel_fbo_);
  glDeleteTextures(2, peel_depth_);
  if (layer_tex_) glDeleteTextures(1, &layer_tex_);
  if (accum_fbo_) glDeleteFramebuffers(1, &accum_fbo_);
  if (accum_tex_) glDeleteTextures(1, &accum_tex_);
  peel_fbo_[0] = peel_fbo_[1] = peel_depth_[0] = peel_depth_[1] = layer_tex_ = accum_fbo_ = accum_tex_ = 0;
  peel_w_ = peel_h_ = 0;
}

bool Renderer::ensure_peel_targets(int width, int height) {
  if (peel_w_ == width && peel_h_ == height && accum_fbo_) return true;
  free_peel_targets();
  auto tex = [&](GLuint* t, GLint internal, GLenum format, GLenum type) {
    glGenTextures(1, t);
    glBindTexture(GL_TEXTURE_2D, *t);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, width, height, 0, format, type, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  };
  tex(&layer_tex_, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE);
  tex(&accum_tex_, GL_RGBA16F, GL_RGBA, GL_FLOAT);  // many layers: more than 8 bits
  for (int i = 0; i < 2; ++i) tex(&peel_depth_[i], GL_DEPTH_COMPONENT24, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT);
  glBindTexture(GL_TEXTURE_2D, 0);
  glGenFramebuffers(2, peel_fbo_);
  glGenFramebuffers(1, &accum_fbo_);
  bool ok = true;
  for (int i = 0; i < 2; ++i) {
    glBindFramebuffer(GL_FRAMEBUFFER, peel_fbo_[i]);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, layer_tex_, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, peel_depth_[i], 0);
    ok = ok && glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, accum_fbo_);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, accum_tex_, 0);
  ok = ok && glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  acct_.add_bytes(uint64_t(width) * uint64_t(height) * (4 + 8 + 2 * 4));
  if (!ok) free_peel_targets();
  else peel_w_ = width, peel_h_ = height;
  return ok;
}

// Front-to-back peeling: layer k holds the nearest fragments behind layer k-1; each is
// blended *under* the accumulation (C += (1 - A) a c, A += (1 - A) a), which equals the
// back-to-front "over" of all layers. Curves take part as opaque layers. false when the
// targets cannot be made (the caller then draws opaque).
bool Renderer::draw_transparent(const Frame& f, const glm::bvec4& mask) {
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  if (!ensure_peel_targets(f.width, f.height)) {
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, f.target);
    return false;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, accum_fbo_);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT);
  for (int layer = 0; layer < options_.transparent.layers; ++layer) {
    const int cur = layer % 2, prev = 1 - cur;
    glBindFramebuffer(GL_FRAMEBUFFER, peel_fbo_[cur]);
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glActiveTexture(GL_TEXTURE0 + kUnitPrevDepth);
    glBindTexture(GL_TEXTURE_2D, peel_depth_[prev]);
    glActiveTexture(GL_TEXTURE0);
    peel_active_ = layer > 0;
    glBeginQuery(GL_ANY_SAMPLES_PASSED, query_);
    draw_geometry(f, DrawKind::Peel);
    glEndQuery(GL_ANY_SAMPLES_PASSED);
    GLuint any = 0;
    glGetQueryObjectuiv(query_, GL_QUERY_RESULT, &any);
    if (!any) break;  // nothing left behind the last layer
    glBindFramebuffer(GL_FRAMEBUFFER, accum_fbo_);
    glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    glUseProgram(composite_prog_);
    glUniform1i(composite_tex_, kUnitComposite);
    glUniform1i(composite_premul_, 1);
    glActiveTexture(GL_TEXTURE0 + kUnitComposite);
    glBindTexture(GL_TEXTURE_2D, layer_tex_);
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  peel_active_ = false;
  // The accumulation (premultiplied) over what the target holds (background, floor).
  glBindFramebuffer(GL_FRAMEBUFFER, f.target);
  glDisable(GL_DEPTH_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glColorMask(mask.r, mask.g, mask.b, GL_FALSE);
  glUseProgram(composite_prog_);
  glUniform1i(composite_tex_, kUnitComposite);
  glUniform1i(composite_premul_, 0);
  glActiveTexture(GL_TEXTURE0 + kUnitComposite);
  glBindTexture(GL_TEXTURE_2D, accum_tex_);
  glBindVertexArray(empty_vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0 + kUnitPrevDepth);
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0);
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_BLEND);
  // The nearest depth into the target, for extra passes and the overlays.
  glEnable(GL_DEPTH_TEST);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  draw_geometry(f, DrawKind::DepthOnly);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  return true;
}

// [SECTION] HUD: depth legend, 4D axes gizmo (in NDC), probe trail (in shadow space)

void Renderer::draw_hud(const Frame& f) {
  const glm::dmat4 identity(1.0);
  const double px_x = 2.0 / std::max(1, f.width), px_y = 2.0 / std::max(1, f.height);
  bool any = false;
  hud_->begin_frame();
  if (options_.depth_colour.on && options_.depth_colour.legend) {
    // A vertical bar in the lower right: far (w_min) at the bottom, near (w_max) at the top.
    const double x = 1.0 - 24 * px_x, y0 = -1.0 + 40 * px_y, y1 = y0 + std::min(160.0, 0.5 * f.height) * px_y;
    const int steps = 32;
    for (int k = 0; k < steps; ++k) {
      float rgb[3];
      colour_map_rgb(options_.depth_colour.map, (k + 0.5f) / steps, rgb);
      const float c[4] = {rgb[0], rgb[1], rgb[2], 1.0f};
      const double a[3] = {x, y0 + (y1 - y0) * k / steps, 0}, b[3] = {x, y0 + (y1 - y0) * (k + 1) / steps, 0};
      hud_->line(a, b, c, 8.0f);
    }
    const float white[4] = {0.9f, 0.9f, 0.9f, 1.0f};
    char near_s[48], far_s[48];
    std::snprintf(near_s, sizeof near_s, "near w=%.2f", f.w_range.y);
    std::snprintf(far_s, sizeof far_s, "far w=%.2f", f.w_range.x);
    const double pn[3] = {x - 80 * px_x, y1, 0}, pf[3] = {x - 80 * px_x, y0 - 14 * px_y, 0};
    hud_->label(pn, white, near_s);
    hud_->label(pf, white, far_s);
    any = true;
  }
  if (options_.gizmo.on) {
    // Axis i's image is column i of the rotation: its xyz (turned by the camera) is drawn,
    // its w shows as the length lost and as brightness.
    const double s = options_.gizmo.size_px;
    const glm::dvec2 c(-1.0 + (s + 12) * px_x, -1.0 + (s + 40) * px_y);
    const glm::dmat3 cam(camera_.view());
    const float colours[4][3] = {{0.95f, 0.3f, 0.3f}, {0.3f, 0.9f, 0.3f}, {0.35f, 0.5f, 1.0f}, {0.95f, 0.85f, 0.2f}};
    const char* names[4] = {"x", "y", "z", "w"};
    for (int i = 0; i < 4; ++i) {
      const glm::dvec4 img = view_.rotation[i];
      const glm::dvec3 v = cam * glm::dvec3(img);
      const double a[3] = {c.x, c.y, 0}, b[3] = {c.x + v.x * s * px_x, c.y + v.y * s * px_y, 0};
      const float k = float(0.55 + 0.45 * std::sqrt(std::max(0.0, 1.0 - img.w * img.w)));
      const float col[4] = {colours[i][0] * k, colours[i][1] * k, colours[i][2] * k, 1.0f};
      hud_->line(a, b, col, 2.0f);
      hud_->point(b, col, 3.0f);
      hud_->label(b, col, names[i]);
    }
    any = true;
  }
  if (any) hud_->draw(identity, f.width, f.height, acct_);

  if (options_.probe_trail.on && trail_.size() >= 2) {
    trail_overlay_->begin_frame();
    const float span = f.w_range.y - f.w_range.x;
    for (size_t i = 1; i < trail_.size(); ++i) {
      float rgb[3];
      const double w = 0.5 * (trail_[i - 1].w + trail_[i].w);
      colour_map_rgb(options_.depth_colour.on ? options_.depth_colour.map : 0,
                     span != 0.0f ? float((w - f.w_range.x) / span) : 0.5f, rgb);
      const float c[4] = {rgb[0], rgb[1], rgb[2], 1.0f};
      trail_overlay_->line(&trail_[i - 1].p.x, &trail_[i].p.x, c, options_.probe_trail.width_px);
    }
    trail_overlay_->draw(shadow_to_clip(f.width, f.height), f.width, f.height, acct_);
  }
}

}  // namespace sb::render
