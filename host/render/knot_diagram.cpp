#include "render/knot_diagram.h"

#include <algorithm>
#include <cstddef>
#include <numeric>

#include "render/gl_util.h"

namespace sb::render {

namespace {

// The GLSL lives here, not in assets/shaders: embed_shaders.cmake defines each shader as a
// namespace-scope const (internal linkage) unless render/shader_sources.h declares it
// extern, and that header belongs to the scene renderer.
constexpr const char* KNOT_STROKE_VERT = R"glsl(#version 330 core
// knot_diagram strokes: quads already in clip space, built on the CPU in the painter's
// order of Program 1 (a few thousand vertices per knot), one colour per vertex.
layout(location = 0) in vec4 a_clip;
layout(location = 1) in vec4 a_colour;
out vec4 v_colour;
void main() {
  v_colour = a_colour;
  gl_Position = a_clip;
}
)glsl";
constexpr const char* KNOT_STROKE_FRAG = R"glsl(#version 330 core
// knot_diagram strokes: flat colour (foreground or background), no lighting (Program 1).
in vec4 v_colour;
out vec4 frag_colour;
void main() { frag_colour = v_colour; }
)glsl";

struct Seg {
  glm::dvec4 ca, cb;  // clip positions of the ends
  double z;           // mean nearness to the camera: the painter's key (larger = later)
  glm::vec4 colour;   // the line's
};

// Appends the quad of half width half_px around clip segment (ca, cb) as two triangles.
void push_quad(std::vector<KnotStrokeVertex>& out, const Seg& s, double half_px, double cap_px,
               int width, int height, const glm::vec4& colour) {
  const glm::dvec2 vp(width, height);
  const glm::dvec2 pa = glm::dvec2(s.ca) / s.ca.w * vp * 0.5;
  const glm::dvec2 pb = glm::dvec2(s.cb) / s.cb.w * vp * 0.5;
  glm::dvec2 dir = pb - pa;
  const double len = glm::length(dir);
  dir = len > 1e-12 ? dir / len : glm::dvec2(1, 0);
  // Lines get square caps (cap_px) so consecutive quads overlap at joins; background
  // strokes get none, or a nearer neighbour's would erase the end of this segment's line.
  const glm::dvec2 n = glm::dvec2(-dir.y, dir.x) * half_px, t = dir * cap_px;
  auto corner = [&](const glm::dvec4& c, const glm::dvec2& off_px) {
    glm::dvec4 r = c;
    const glm::dvec2 off_ndc = off_px * 2.0 / vp;
    r.x += off_ndc.x * c.w;
    r.y += off_ndc.y * c.w;
    r.z = 0.0;  // no depth: the order is the painter's
    return KnotStrokeVertex{glm::vec4(r), colour};
  };
  const KnotStrokeVertex a0 = corner(s.ca, -n - t), a1 = corner(s.ca, n - t);
  const KnotStrokeVertex b0 = corner(s.cb, -n + t), b1 = corner(s.cb, n + t);
  out.insert(out.end(), {a0, a1, b0, b0, a1, b1});
}

}  // namespace

std::vector<KnotStrokeVertex> knot_diagram_strokes(const std::vector<const core::Curve*>& curves,
                                                   const core::View4& view,
                                                   const glm::dmat4& shadow_to_clip, int width,
                                                   int height, const KnotDiagramStyle& style) {
  std::vector<Seg> segs;
  for (size_t ci = 0; ci < curves.size(); ++ci) {
    const core::Curve* c = curves[ci];
    if (!c) continue;
    const std::vector<glm::vec3>* colours =
        style.segment_colours && ci < style.segment_colours->size() ? &(*style.segment_colours)[ci] : nullptr;
    const size_t n = c->positions.size();
    if (n < 2) continue;
    std::vector<glm::dvec4> clip(n);
    std::vector<double> z(n);
    for (size_t i = 0; i < n; ++i) {
      const glm::dvec3 p = core::project(view, c->positions[i]).position;
      clip[i] = shadow_to_clip * glm::dvec4(p, 1.0);
      // Nearness to the 3D camera (-NDC z): for the default camera (looking down -z) the
      // order of shadow z, analyse()'s convention, and still right when the camera orbits.
      z[i] = clip[i].w > 1e-9 ? -clip[i].z / clip[i].w : -1e30;
    }
    const size_t count = c->closed ? n : n - 1;
    if (colours && colours->size() < count) colours = nullptr;  // not this curve's
    for (size_t i = 0; i < count; ++i) {
      const size_t j = (i + 1) % n;
      if (clip[i].w <= 1e-9 || clip[j].w <= 1e-9) continue;  // behind the camera
      const glm::vec4 colour = colours ? glm::vec4((*colours)[i], 1.0f) : style.foreground;
      segs.push_back({clip[i], clip[j], 0.5 * (z[i] + z[j]), colour});
    }
  }
  // Program 1 per segment, far to near: a nearer segment's background stroke covers the
  // line of every farther segment it passes over, and only those.
  std::vector<size_t> order(segs.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return segs[a].z < segs[b].z; });
  std::vector<KnotStrokeVertex> out;
  out.reserve(segs.size() * 12);
  const double half_line = 0.5 * style.line_width_px;
  const double half_bg = half_line + style.gap_px;
  for (size_t k : order) {
    push_quad(out, segs[k], half_bg, 0.0, width, height, style.background);
    push_quad(out, segs[k], half_line, half_line, width, height, segs[k].colour);
  }
  return out;
}

KnotDiagramPass::~KnotDiagramPass() {
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (prog_) glDeleteProgram(prog_);
}

bool KnotDiagramPass::init(std::string* error) {
  if (prog_) return true;
  prog_ = build_program({KNOT_STROKE_VERT}, {KNOT_STROKE_FRAG}, "knot_diagram", error);
  if (!prog_) return false;
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(KnotStrokeVertex),
                        reinterpret_cast<const void*>(offsetof(KnotStrokeVertex, clip)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(KnotStrokeVertex),
                        reinterpret_cast<const void*>(offsetof(KnotStrokeVertex, colour)));
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  return true;
}

void KnotDiagramPass::draw(const std::vector<const core::Curve*>& curves, const core::View4& view,
                           const glm::dmat4& shadow_to_clip, int width, int height,
                           const KnotDiagramStyle& style) {
  if (!prog_ || width <= 0 || height <= 0) return;
  scratch_ = knot_diagram_strokes(curves, view, shadow_to_clip, width, height, style);
  last_count_ = scratch_.size();
  glViewport(0, 0, width, height);
  if (style.clear) {
    glClearColor(style.background.r, style.background.g, style.background.b, style.background.a);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  if (scratch_.empty()) return;
  GLboolean depth_was = glIsEnabled(GL_DEPTH_TEST);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glUseProgram(prog_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(scratch_.size() * sizeof(KnotStrokeVertex)), scratch_.data(),
               GL_STREAM_DRAW);
  glDrawArrays(GL_TRIANGLES, 0, GLsizei(scratch_.size()));  // GL keeps primitive order
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glBindVertexArray(0);
  glUseProgram(0);
  if (depth_was) glEnable(GL_DEPTH_TEST);
}

}  // namespace sb::render
