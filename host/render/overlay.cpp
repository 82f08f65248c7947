#include "render/overlay.h"

#include <imgui.h>
#include <imgui_internal.h>  // ImGuiContext::WithinFrameScope: labels only inside a frame

#include "core/thread_role.h"
#include "render/shader_sources.h"

namespace sb::render {

Overlay::~Overlay() {
  if (vbo_) glDeleteBuffers(1, &vbo_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (prog_) glDeleteProgram(prog_);
}

bool Overlay::init(std::string* error) {
  prog_ = build_program({shaders::overlay_vert}, {shaders::overlay_frag}, "overlay", error);
  if (!prog_) return false;
  round_loc_ = glGetUniformLocation(prog_, "u_round");
  glGenVertexArrays(1, &vao_);
  glGenBuffers(1, &vbo_);
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, clip)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, rgba)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, sizeof(Vertex),
                        reinterpret_cast<const void*>(offsetof(Vertex, local)));
  glBindVertexArray(0);
  return true;
}

// The ABI methods are noexcept: an allocation failure drops the primitive. They are
// [main, inside IMode::frame]: from a tick they would race the frame's lists, so the
// haptic thread's calls are dropped and logged once.
void Overlay::point(const double* p3, const float* rgba, float size_px) noexcept {
  if (core::refuse_on_haptic("IOverlay::point") || !p3 || !rgba) return;
  try {
    points_.push_back({{p3[0], p3[1], p3[2]}, {rgba[0], rgba[1], rgba[2], rgba[3]}, size_px});
  } catch (...) {
  }
}

void Overlay::line(const double* a3, const double* b3, const float* rgba, float width_px) noexcept {
  if (core::refuse_on_haptic("IOverlay::line") || !a3 || !b3 || !rgba) return;
  try {
    lines_.push_back({{a3[0], a3[1], a3[2]}, {b3[0], b3[1], b3[2]},
                      {rgba[0], rgba[1], rgba[2], rgba[3]}, width_px});
  } catch (...) {
  }
}

void Overlay::label(const double* p3, const float* rgba, const char* text) noexcept {
  if (core::refuse_on_haptic("IOverlay::label") || !p3 || !rgba || !text) return;
  try {
    labels_.push_back({{p3[0], p3[1], p3[2]}, {rgba[0], rgba[1], rgba[2], rgba[3]}, text});
  } catch (...) {
  }
}

void Overlay::begin_frame() {
  points_.clear();
  lines_.clear();
  labels_.clear();
}

bool Overlay::to_screen(const glm::dmat4& m, const glm::dvec3& p, double dw, double dh,
                        glm::dvec2* out) {
  const glm::dvec4 c = m * glm::dvec4(p, 1.0);
  if (c.w <= 1e-9) return false;
  *out = {(c.x / c.w * 0.5 + 0.5) * dw, (0.5 - c.y / c.w * 0.5) * dh};
  return true;
}

void Overlay::draw(const glm::dmat4& m, int width, int height, GlAccounting& acct) {
  const glm::vec2 vp{static_cast<float>(width), static_cast<float>(height)};
  scratch_.clear();
  // Points first (discs), then lines (quads); one buffer, two draws.
  for (const auto& pt : points_) {
    glm::vec4 c(m * glm::dvec4(pt.p, 1.0));
    if (c.w <= 1e-6f) continue;
    const glm::vec2 half = glm::vec2(pt.size_px) / vp * c.w;  // half size in NDC, times w
    const glm::vec2 k[6] = {{-1, -1}, {1, -1}, {-1, 1}, {-1, 1}, {1, -1}, {1, 1}};
    for (const auto& q : k)
      scratch_.push_back({c + glm::vec4(q * half, 0, 0), pt.rgba, q});
  }
  const size_t point_verts = scratch_.size();
  for (const auto& ln : lines_) {
    glm::vec4 ca(m * glm::dvec4(ln.a, 1.0)), cb(m * glm::dvec4(ln.b, 1.0));
    if (ca.w <= 1e-6f || cb.w <= 1e-6f) continue;  // clipping by the near plane: skip
    glm::vec2 d = (glm::vec2(cb) / cb.w - glm::vec2(ca) / ca.w) * vp;
    d = glm::dot(d, d) > 1e-12f ? glm::normalize(d) : glm::vec2(1, 0);
    const glm::vec2 off = glm::vec2(-d.y, d.x) * ln.width_px / vp;
    auto v = [&](const glm::vec4& c, float side) {
      scratch_.push_back({c + glm::vec4(off * side * c.w, 0, 0), ln.rgba, {0, side}});
    };
    v(ca, -1), v(ca, 1), v(cb, -1), v(cb, -1), v(ca, 1), v(cb, 1);
  }

  if (!scratch_.empty()) {
    const auto bytes = static_cast<GLsizeiptr>(scratch_.size() * sizeof(Vertex));
    GlScope gl(acct);
    if (depth_test_) glEnable(GL_DEPTH_TEST); else glDisable(GL_DEPTH_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glUseProgram(prog_);
    glBindVertexArray(vao_);
    glBindBuffer(GL_ARRAY_BUFFER, vbo_);
    glBufferData(GL_ARRAY_BUFFER, bytes, scratch_.data(), GL_STREAM_DRAW);
    acct.add_bytes(static_cast<uint64_t>(bytes));
    glUniform1i(round_loc_, 1);
    if (point_verts) glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(point_verts));
    glUniform1i(round_loc_, 0);
    if (scratch_.size() > point_verts)
      glDrawArrays(GL_TRIANGLES, static_cast<GLint>(point_verts),
                   static_cast<GLsizei>(scratch_.size() - point_verts));
    glBindVertexArray(0);
    glUseProgram(0);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
  }

  ImGuiContext* ctx = ImGui::GetCurrentContext();
  if (ctx && ctx->WithinFrameScope && !labels_.empty()) {
    // ImGui works in window coordinates, which differ from pixels on HiDPI displays.
    const ImVec2 ds = ImGui::GetIO().DisplaySize;
    ImDrawList* dl = ImGui::GetForegroundDrawList();
    for (const auto& lb : labels_) {
      glm::dvec2 s;
      if (!to_screen(m, lb.p, ds.x, ds.y, &s)) continue;
      dl->AddText(ImVec2(float(s.x) + 4.0f, float(s.y) - 7.0f),
                  ImGui::ColorConvertFloat4ToU32(ImVec4(lb.rgba.r, lb.rgba.g, lb.rgba.b, lb.rgba.a)),
                  lb.text.c_str());
    }
  }
}

}  // namespace sb::render
