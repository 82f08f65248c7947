#include "render/crossing_marks.h"
#include "render/shader_sources.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <thread>
#include <utility>

#include <glm/gtc/type_ptr.hpp>

#include "core/derived_data.h"
#include "render/gl_util.h"

namespace sb::render {

namespace {

// The GLSL lives here, not in assets/shaders: embed_shaders.cmake defines each shader as a
// namespace-scope const (internal linkage) unless render/shader_sources.h declares it
// extern, and that header belongs to the scene renderer; its fragment prelude shade.glsl
// (the depth colour maps) is shared, so both colour depth the same way.
constexpr const char* CROSSING_MARKS_VERT = R"glsl(#version 330 core
// crossing_marks / cutaway: the scene's 4D -> 3D projection (as project4.glsl and
// surface.vert), self-contained so this pass does not follow their changes by accident.
layout(location = 0) in vec4 a_pos;   // object space [su]
layout(location = 1) in vec4 a_tu;
layout(location = 2) in vec4 a_tv;
uniform mat4 u_rot4;
uniform mat4 u_rot4_marks;  // the view the marks were computed for
uniform int u_perspective;
uniform float u_eye_d;
uniform mat4 u_view3, u_proj3;
out vec3 v_pos_eye;
out vec3 v_normal_eye;
out float v_w;
out vec3 v_marks_pos;  // shadow position under the marks' view: the bands stay on the
                       // surface while an asynchronous update catches up with the view

float eye_gap(float w) { return max(u_eye_d - w, 1e-3 * u_eye_d); }
vec3 shadow_under(mat4 r, vec4 p, out float w) {
  vec4 q = r * p;
  w = q.w;
  if (u_perspective == 0) return q.xyz;
  return q.xyz * (u_eye_d / eye_gap(q.w));
}
vec3 shadow_tangent(vec4 p, vec4 t) {
  vec4 q = u_rot4 * p, dq = u_rot4 * t;
  if (u_perspective == 0) return dq.xyz;
  float g = eye_gap(q.w);
  return (u_eye_d / g) * (dq.xyz + q.xyz * (dq.w / g));
}
void main() {
  float w, w_marks;
  vec3 s = shadow_under(u_rot4, a_pos, w);
  v_marks_pos = shadow_under(u_rot4_marks, a_pos, w_marks);
  vec3 n = cross(shadow_tangent(a_pos, a_tu), shadow_tangent(a_pos, a_tv));
  vec4 e = u_view3 * vec4(s, 1.0);
  v_pos_eye = e.xyz;
  v_normal_eye = mat3(u_view3) * n;
  v_w = w;
  gl_Position = u_proj3 * e;
}
)glsl";
constexpr const char* CROSSING_MARKS_FRAG = R"glsl(
// (shade.glsl is prepended: the depth colour maps, as the scene's surfaces have them.)
// crossing_marks / cutaway (thesis 5.1.3.1, Figure 5.6): the scene's surface lighting, plus
// per fragment the exact shadow-space distance to the self-intersection segments this
// triangle lies near (ranges per triangle from the CPU, indexed by gl_PrimitiveID).
in vec3 v_pos_eye;
in vec3 v_normal_eye;
in float v_w;

uniform vec4 u_colour, u_near_colour, u_far_colour;
in vec3 v_marks_pos;           // shadow position under the marks' view [su]
uniform isamplerBuffer u_marks;  // #F: (near_lo, near_hi, far_lo, far_hi), -1 = none
uniform samplerBuffer u_segments;  // 2 per segment: a.xyz, b.xyz [su]
uniform float u_width, u_cut_width;  // [su]
uniform int u_mode;            // bit 0 marks, bit 1 cutaway, bit 2 ID colours

out vec4 frag_colour;

const int MAX_SEGMENTS = 4096;  // per range: a wrapped closed-curve range stays bounded

float distance_to(vec3 p, int lo, int hi) {
  float d = 1e30;
  if (lo < 0) return d;
  int n = min(hi - lo + 1, MAX_SEGMENTS);
  for (int i = 0; i < n; ++i) {
    vec3 a = texelFetch(u_segments, 2 * (lo + i)).xyz;
    vec3 b = texelFetch(u_segments, 2 * (lo + i) + 1).xyz;
    vec3 ab = b - a;
    float l2 = dot(ab, ab);
    float t = l2 > 0.0 ? clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    d = min(d, length(p - (a + t * ab)));
  }
  return d;
}

void main() {
  ivec4 m = texelFetch(u_marks, gl_PrimitiveID);
  vec3 p = v_marks_pos;
  float d_far = distance_to(p, m.z, m.w);
  if ((u_mode & 2) != 0 && d_far < u_cut_width) discard;  // the farther sheet cut away
  if ((u_mode & 4) != 0) {
    int id = gl_PrimitiveID + 1;
    frag_colour = vec4(float(id & 255), float((id >> 8) & 255), float((id >> 16) & 255), 255.0) / 255.0;
    return;
  }
  vec3 base = base_colour(u_colour.rgb, v_w);  // depth colour composes with the marks
  if ((u_mode & 1) != 0) {
    if (d_far < u_width) base = u_far_colour.rgb;
    else if (distance_to(p, m.x, m.y) < u_width) base = u_near_colour.rgb;
  }
  // Lighting as surface.frag: two-sided, headlight and key light.
  vec3 n = v_normal_eye;
  if (dot(n, n) < 1e-20) n = cross(dFdx(v_pos_eye), dFdy(v_pos_eye));
  n = normalize(n);
  vec3 to_eye = normalize(-v_pos_eye);
  if (dot(n, to_eye) < 0.0) n = -n;
  vec3 key = normalize(vec3(0.4, 0.7, 0.6));
  float diffuse = 0.55 * max(dot(n, to_eye), 0.0) + 0.35 * max(dot(n, key), 0.0);
  float spec = pow(max(dot(n, normalize(key + to_eye)), 0.0), 32.0);
  frag_colour = vec4(base * (0.18 + diffuse) + vec3(0.25 * spec), u_colour.a);
}
)glsl";

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Distance from p to the segment [a, b] in the shadow.
double point_segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 ab = b - a;
  const double l2 = glm::dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

void widen(int32_t& lo, int32_t& hi, int32_t g) {
  if (lo < 0) {
    lo = hi = g;
  } else {
    lo = std::min(lo, g);
    hi = std::max(hi, g);
  }
}

struct GpuVertex {  // as the scene renderer's: position, tangent_u, tangent_v (48 B)
  glm::vec4 pos, tu, tv;
};

}  // namespace

namespace {
// The per-triangle marks of out->curves (the shadow curves of s under view).
void mark_curves(const core::Surface& s, const std::vector<glm::u32vec3>& neighbours, const core::View4& view,
                 double reach, CrossingMarksData* out);
}  // namespace

void compute_crossing_marks(const core::Surface& s, const std::vector<glm::u32vec3>& neighbours,
                            const core::View4& view, double reach, CrossingMarksData* out) {
  const auto t0 = Clock::now();
  out->curves = core::shadow_self_intersections(s, view);
  out->intersect_ms = ms_since(t0);
  mark_curves(s, neighbours, view, reach, out);
}

void compute_crossing_marks(const std::shared_ptr<const core::Surface>& s,
                            const std::vector<glm::u32vec3>& neighbours, const core::View4& view, double reach,
                            CrossingMarksData* out) {
  const auto t0 = Clock::now();
  out->curves = *core::derived_data().shadow_curves(s, view);
  out->intersect_ms = ms_since(t0);
  mark_curves(*s, neighbours, view, reach, out);
}

namespace {
void mark_curves(const core::Surface& s, const std::vector<glm::u32vec3>& neighbours, const core::View4& view,
                 double reach, CrossingMarksData* out) {
  const auto t0 = Clock::now();
  const size_t nf = s.triangles.size(), nv = s.positions.size();
  out->marks.assign(nf, TriangleMark{});
  out->segments.clear();
  out->near_triangles = out->far_triangles = 0;
  if (neighbours.size() != nf) return;  // stale adjacency: no marks rather than a bad read

  // The segments of every curve first (the floods read them), with each curve's window.
  struct CurveBand {
    const core::ShadowCurve* c;
    int32_t base, count, window;
  };
  std::vector<CurveBand> bands;
  for (const core::ShadowCurve& c : out->curves) {
    const size_t np = c.points.size();
    const auto count = static_cast<int32_t>(std::min(c.near_face.size(), c.far_face.size()));
    if (np < 2 || count == 0) continue;
    const auto base = static_cast<int32_t>(out->segments.size() / 2);
    double length = 0;
    for (int32_t k = 0; k < count; ++k) {
      const glm::dvec3 a = c.points[k], b = c.points[(k + 1) % np];
      length += glm::length(b - a);
      out->segments.emplace_back(glm::vec3(a), 0.0f);
      out->segments.emplace_back(glm::vec3(b), 0.0f);
    }
    // Segments within reach of a triangle are within this many of the nearest one
    // (unless the curve folds back within reach; then some may be missed).
    const double mean = length / count;
    const auto window = static_cast<int32_t>(
        std::clamp(mean > 0 ? std::ceil(2.0 * reach / mean) + 2 : 64.0, 2.0, 64.0));
    bands.push_back({&c, base, count, window});
  }

  // Scratch kept by the calling thread between updates, one set per sheet (the near and
  // the far floods run side by side): a view change then allocates and faults in nothing.
  // The vertices are projected only where the bands reach, a small part of the mesh, and
  // each array is cleared by a new generation, not by a pass.
  struct Scratch {
    std::vector<glm::dvec3> shadow;
    std::vector<uint32_t> projected, stamp;  // generation that projected / reached it
    uint32_t generation = 0;
    std::vector<std::pair<uint32_t, int32_t>> queue;  // (face, nearest segment found)
  };
  static thread_local std::array<Scratch, 2> scratch;
  for (Scratch& sc : scratch) {
    if (sc.shadow.size() < nv) sc.shadow.resize(nv), sc.projected.assign(nv, 0);
    if (sc.stamp.size() < nf) sc.stamp.assign(nf, 0);
    if (sc.generation >= UINT32_MAX - 1 - bands.size()) {  // one per call and flood
      std::fill(sc.projected.begin(), sc.projected.end(), 0u);
      std::fill(sc.stamp.begin(), sc.stamp.end(), 0u);
      sc.generation = 0;
    }
  }

  // One multi-source breadth-first search per curve and sheet: every triangle is tested
  // once, against the segments in a window around the one that reached it, so the cost
  // is the band's size, not segments x band (which grows as resolution^3). A far flood
  // writes only the far half of a TriangleMark and far_triangles, a near one the others.
  auto floods = [&](Scratch& sc, bool far) {
    const uint32_t call_generation = ++sc.generation;
    auto shadow = [&](uint32_t v) -> const glm::dvec3& {
      if (sc.projected[v] != call_generation) {
        sc.shadow[v] = core::project(view, s.positions[v]).position;
        sc.projected[v] = call_generation;
      }
      return sc.shadow[v];
    };
    // Conservative test per triangle: its bounding sphere (centroid, farthest corner)
    // comes within reach of the segment; the fragment shader then cuts the band exactly.
    auto bounding_sphere = [&](uint32_t f, glm::dvec3* c, double* r) {
      const auto& t = s.triangles[f];
      if (t[0] >= nv || t[1] >= nv || t[2] >= nv) return false;
      const glm::dvec3 &a = shadow(t[0]), &b = shadow(t[1]), &d = shadow(t[2]);
      *c = (a + b + d) / 3.0;
      *r = std::max({glm::length(a - *c), glm::length(b - *c), glm::length(d - *c)});
      return true;
    };
    size_t& marked = far ? out->far_triangles : out->near_triangles;
    for (const CurveBand& band : bands) {
      const core::ShadowCurve& c = *band.c;
      const int32_t base = band.base, count = band.count, window = band.window;
      const uint32_t stamp_id = ++sc.generation;
      std::vector<uint32_t>& stamp = sc.stamp;
      auto& queue = sc.queue;
      queue.clear();
      const std::vector<uint32_t>& seeds = far ? c.far_face : c.near_face;
      auto segment = [&](int32_t k, glm::dvec3* a, glm::dvec3* b) {
        *a = glm::dvec3(out->segments[2 * (base + k)]);
        *b = glm::dvec3(out->segments[2 * (base + k) + 1]);
      };
      auto index = [&](int32_t k) {  // wraps on closed curves, clamps on open ones
        return c.closed ? ((k % count) + count) % count : std::clamp(k, 0, count - 1);
      };
      auto mark = [&](uint32_t f, int32_t k) {  // segments k +- window as this sheet
        TriangleMark& m = out->marks[f];
        int32_t lo = k - window, hi = k + window;
        if (lo < 0 || hi >= count) {
          if (c.closed) lo = 0, hi = count - 1;  // the window wraps: test the whole curve
          lo = std::max(lo, 0), hi = std::min(hi, count - 1);
        }
        int32_t& mlo = far ? m.far_lo : m.near_lo;
        int32_t& mhi = far ? m.far_hi : m.near_hi;
        marked += mlo < 0;
        widen(mlo, mhi, base + lo), widen(mlo, mhi, base + hi);
      };
      // A face can be the seed of several consecutive segments: mark it for each.
      for (int32_t k = 0; k < count; ++k) {
        if (seeds[k] >= nf) continue;
        mark(seeds[k], k);
        if (stamp[seeds[k]] != stamp_id) stamp[seeds[k]] = stamp_id, queue.emplace_back(seeds[k], k);
      }
      for (size_t q = 0; q < queue.size(); ++q) {
        const auto [f, k] = queue[q];
        mark(f, k);
        for (int e = 0; e < 3; ++e) {
          const uint32_t n = neighbours[f][e];
          if (n >= nf || stamp[n] == stamp_id) continue;
          stamp[n] = stamp_id;
          glm::dvec3 centre;
          double radius = 0;
          if (!bounding_sphere(n, &centre, &radius)) continue;
          // Nearest segments first (0, +1, -1, +2, ...): a neighbour in the band stops early.
          for (int32_t i = 0; i <= 2 * window; ++i) {
            const int32_t j = (i & 1) ? (i + 1) / 2 : -(i / 2);
            glm::dvec3 a, b;
            const int32_t kj = index(k + j);
            segment(kj, &a, &b);
            if (point_segment_distance(centre, a, b) <= reach + radius) {
              queue.emplace_back(n, kj);
              break;
            }
          }
        }
      }
    }
  };
  // Large meshes: the near floods on a second thread while this one does the far ones.
  Scratch &near_scratch = scratch[0], &far_scratch = scratch[1];  // this thread's, by name
  if (nf >= 20000 && std::thread::hardware_concurrency() > 1) {
    std::thread near([&] { floods(near_scratch, false); });
    floods(far_scratch, true);
    near.join();
  } else {
    floods(near_scratch, false);
    floods(far_scratch, true);
  }
  out->mark_ms = ms_since(t0);
}
}  // namespace

CrossingMarksPass::~CrossingMarksPass() {
  if (job_.valid()) job_.wait();
  const GLuint bufs[] = {vbo_, ibo_, marks_buf_, seg_buf_};
  for (GLuint b : bufs)
    if (b) glDeleteBuffers(1, &b);
  if (marks_tex_) glDeleteTextures(1, &marks_tex_);
  if (seg_tex_) glDeleteTextures(1, &seg_tex_);
  if (vao_) glDeleteVertexArrays(1, &vao_);
  if (prog_) glDeleteProgram(prog_);
}

bool CrossingMarksPass::init(std::string* error) {
  if (prog_) return true;
  prog_ = build_program({CROSSING_MARKS_VERT}, {shaders::shade_glsl, CROSSING_MARKS_FRAG},
                        "crossing_marks", error);
  if (!prog_) return false;
  u_.rot4 = glGetUniformLocation(prog_, "u_rot4");
  u_.perspective = glGetUniformLocation(prog_, "u_perspective");
  u_.eye_d = glGetUniformLocation(prog_, "u_eye_d");
  u_.view3 = glGetUniformLocation(prog_, "u_view3");
  u_.proj3 = glGetUniformLocation(prog_, "u_proj3");
  u_.rot4_marks = glGetUniformLocation(prog_, "u_rot4_marks");
  u_.colour = glGetUniformLocation(prog_, "u_colour");
  u_.near_colour = glGetUniformLocation(prog_, "u_near_colour");
  u_.far_colour = glGetUniformLocation(prog_, "u_far_colour");
  u_.marks = glGetUniformLocation(prog_, "u_marks");
  u_.segments = glGetUniformLocation(prog_, "u_segments");
  u_.width = glGetUniformLocation(prog_, "u_width");
  u_.cut_width = glGetUniformLocation(prog_, "u_cut_width");
  u_.mode = glGetUniformLocation(prog_, "u_mode");
  u_.depth_colour = glGetUniformLocation(prog_, "u_depth_colour");
  u_.map = glGetUniformLocation(prog_, "u_map");
  u_.w_range = glGetUniformLocation(prog_, "u_w_range");
  glGenVertexArrays(1, &vao_);
  GLuint bufs[4];
  glGenBuffers(4, bufs);
  vbo_ = bufs[0], ibo_ = bufs[1], marks_buf_ = bufs[2], seg_buf_ = bufs[3];
  glGenTextures(1, &marks_tex_);
  glGenTextures(1, &seg_tex_);
  return true;
}

void CrossingMarksPass::set_surface(const core::Surface& s, std::shared_ptr<const std::vector<glm::u32vec3>> neighbours) {
  neighbours_ = neighbours && neighbours->size() == s.triangles.size()
                    ? std::move(neighbours)
                    : std::make_shared<const std::vector<glm::u32vec3>>(core::triangle_adjacency(s));
  vertex_count_ = s.positions.size();
  face_count_ = s.triangles.size();
  if (!prog_) return;
  std::vector<GpuVertex> verts(s.positions.size());
  for (size_t i = 0; i < verts.size(); ++i)
    verts[i] = {glm::vec4(s.positions[i]),
                i < s.tangent_u.size() ? glm::vec4(s.tangent_u[i]) : glm::vec4(0.0f),
                i < s.tangent_v.size() ? glm::vec4(s.tangent_v[i]) : glm::vec4(0.0f)};
  glBindVertexArray(vao_);
  glBindBuffer(GL_ARRAY_BUFFER, vbo_);
  glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(verts.size() * sizeof(GpuVertex)), verts.data(), GL_STATIC_DRAW);
  for (GLuint a = 0; a < 3; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, 4, GL_FLOAT, GL_FALSE, sizeof(GpuVertex),
                          reinterpret_cast<const void*>(a * sizeof(glm::vec4)));
  }
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(s.triangles.size() * sizeof(glm::u32vec3)),
               s.triangles.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  index_count_ = GLsizei(s.triangles.size() * 3);
}

void CrossingMarksPass::update(const core::Surface& s, const core::View4& view) {
  if (s.positions.size() != vertex_count_ || s.triangles.size() != face_count_ ||
      !neighbours_ || neighbours_->size() != s.triangles.size() || (prog_ && index_count_ == 0 && !s.triangles.empty()))
    set_surface(s);
  view_ = view;
  compute_crossing_marks(s, *neighbours_, view, std::max(params_.width, params_.cut_width), &data_);
  upload_data();
}

void CrossingMarksPass::update(const std::shared_ptr<const core::Surface>& s, const core::View4& view) {
  if (!s) return;
  if (s->positions.size() != vertex_count_ || s->triangles.size() != face_count_ || !neighbours_ ||
      neighbours_->size() != s->triangles.size() || (prog_ && index_count_ == 0 && !s->triangles.empty()))
    set_surface(*s);
  view_ = view;
  compute_crossing_marks(s, *neighbours_, view, std::max(params_.width, params_.cut_width), &data_);
  upload_data();
}

void CrossingMarksPass::launch(std::shared_ptr<const core::Surface> s, const core::View4& view) {
  // The worker holds what it reads: the main thread may replace neighbours_ meanwhile.
  job_ = std::async(std::launch::async, [s = std::move(s), nb = neighbours_, view,
                                         reach = std::max(params_.width, params_.cut_width)] {
    Result r;
    r.view = view;
    compute_crossing_marks(s, *nb, view, reach, &r.data);
    return r;
  });
}

void CrossingMarksPass::update_async(std::shared_ptr<const core::Surface> s, const core::View4& view) {
  if (!s) return;
  if (s->triangles.size() != face_count_ || s->positions.size() != vertex_count_ ||
      !neighbours_ || neighbours_->size() != s->triangles.size())
    set_surface(*s);
  if (job_.valid()) {  // one at a time; the newest request replaces an older queued one
    queued_surface_ = std::move(s);
    queued_view_ = view;
    return;
  }
  launch(std::move(s), view);
}

bool CrossingMarksPass::poll() {
  if (!job_.valid() || job_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
  Result r = job_.get();
  const bool fits = r.data.marks.size() == face_count_;  // else the geometry changed meanwhile
  if (fits) {
    data_ = std::move(r.data);
    view_ = r.view;
    upload_data();
  }
  if (queued_surface_) launch(std::move(queued_surface_), queued_view_), queued_surface_.reset();
  return fits;
}

SurfaceMarks CrossingMarksPass::surface_marks(bool marks, bool cutaway) const {
  SurfaceMarks m;
  if (!prog_ || face_count_ == 0 || data_.marks.size() != face_count_) return m;  // none uploaded yet
  m.marks_tex = marks_tex_, m.segments_tex = seg_tex_;
  m.rotation = view_.rotation;
  m.width = float(params_.width), m.cut_width = float(params_.cut_width);
  m.marks = marks, m.cutaway = cutaway;
  return m;
}

void CrossingMarksPass::upload_data() {
  if (!prog_) return;
  const auto t0 = Clock::now();
  static_assert(sizeof(TriangleMark) == 16);
  glBindBuffer(GL_TEXTURE_BUFFER, marks_buf_);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(std::max<size_t>(1, data_.marks.size()) * sizeof(TriangleMark)),
               data_.marks.empty() ? nullptr : data_.marks.data(), GL_STREAM_DRAW);
  glBindTexture(GL_TEXTURE_BUFFER, marks_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32I, marks_buf_);
  glBindBuffer(GL_TEXTURE_BUFFER, seg_buf_);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(std::max<size_t>(2, data_.segments.size()) * sizeof(glm::vec4)),
               data_.segments.empty() ? nullptr : data_.segments.data(), GL_STREAM_DRAW);
  glBindTexture(GL_TEXTURE_BUFFER, seg_tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, seg_buf_);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glBindBuffer(GL_TEXTURE_BUFFER, 0);
  data_.upload_ms = ms_since(t0);
}

void CrossingMarksPass::draw(const Camera3& camera, int width, int height, const CrossingMarksStyle& style,
                             const core::View4* view) {
  if (!prog_ || index_count_ == 0 || width <= 0 || height <= 0) return;
  const double aspect = double(width) / double(height);
  const glm::dmat4 view3 = camera.view();
  const glm::mat4 v3(view3), p3(camera.projection(aspect));
  const core::View4& now = view ? *view : view_;
  const glm::mat4 rot4(now.rotation), rot4_marks(view_.rotation);
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDisable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  glUseProgram(prog_);
  glUniformMatrix4fv(u_.rot4, 1, GL_FALSE, glm::value_ptr(rot4));
  glUniformMatrix4fv(u_.rot4_marks, 1, GL_FALSE, glm::value_ptr(rot4_marks));
  glUniform1i(u_.perspective, now.projection == core::Projection::Perspective ? 1 : 0);
  glUniform1f(u_.eye_d, float(now.eye_distance));
  glUniformMatrix4fv(u_.view3, 1, GL_FALSE, glm::value_ptr(v3));
  glUniformMatrix4fv(u_.proj3, 1, GL_FALSE, glm::value_ptr(p3));
  glUniform4fv(u_.colour, 1, glm::value_ptr(style.colour));
  glUniform4fv(u_.near_colour, 1, glm::value_ptr(style.near_colour));
  glUniform4fv(u_.far_colour, 1, glm::value_ptr(style.far_colour));
  glUniform1f(u_.width, float(params_.width));
  glUniform1f(u_.cut_width, float(params_.cut_width));
  glUniform1i(u_.mode, (style.marks ? 1 : 0) | (style.cutaway ? 2 : 0) | (style.id_colours ? 4 : 0));
  glUniform1i(u_.depth_colour, style.depth_colour ? 1 : 0);
  glUniform1i(u_.map, style.map);
  glUniform2f(u_.w_range, style.w_range.x, style.w_range.y);
  glUniform1i(u_.marks, 0);
  glUniform1i(u_.segments, 1);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_BUFFER, marks_tex_);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_BUFFER, seg_tex_);
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, index_count_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glUseProgram(0);
  glDepthFunc(GL_LESS);
}

SheetColours::~SheetColours() {
  if (tex_) glDeleteTextures(1, &tex_);
  if (buf_) glDeleteBuffers(1, &buf_);
}

void SheetColours::upload(const std::vector<glm::vec3>& colours) {
  count_ = colours.size();
  if (colours.empty()) return;
  if (!buf_) glGenBuffers(1, &buf_);
  if (!tex_) glGenTextures(1, &tex_);
  std::vector<glm::vec4> texels(colours.size());
  for (size_t i = 0; i < colours.size(); ++i) texels[i] = glm::vec4(colours[i], 1.0f);
  glBindBuffer(GL_TEXTURE_BUFFER, buf_);
  glBufferData(GL_TEXTURE_BUFFER, GLsizeiptr(texels.size() * sizeof(glm::vec4)), texels.data(), GL_STATIC_DRAW);
  glBindTexture(GL_TEXTURE_BUFFER, tex_);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, buf_);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glBindBuffer(GL_TEXTURE_BUFFER, 0);
}

}  // namespace sb::render
