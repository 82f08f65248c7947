// rolling_manifold: the touched facet of a surface in R^4 faces the viewer at the screen
// centre while the hand rolls the surface under it (thesis 4.5.1-4.5.4, Figures 4.13, 4.16).
//
// Each frame (main thread):
//  1. Walk. The interest point P (face, barycentrics) moves over the mesh in the direction
//     the stylus is displaced from the screen centre: an approximate geodesic, the
//     straightest walk across facets (the displacement is re-projected onto each facet it
//     enters, edges crossed through the adjacency of sb.shadow_query.v1).
//  2. 4D step: the facet's 2-plane is turned orthogonal to the view's w axis (maximally
//     projected from 4D to 3D, the 3D shadow keeps its area): a rotation in the plane of
//     w and w' = w minus its component in the facet, angle acos(w . w').
//  3. 3D step: the facet's 3D normal N (signed towards the viewer, +z: render/camera.h) is
//     turned onto the view axis z by the shortest rotation of the shadow axes, axis N x z,
//     angle acos(N . z) (rows 0-2 of the view only, so step 2's result survives). The
//     facet then lies in the screen plane (4.5.1).
//     Equivalence with the thesis (4.5.2): across an edge from a facet F already in the
//     screen plane into F', the thesis rotates by Rotate(acos(T . T'), T x T'), T the walk
//     direction on F, T' its projection onto F'. When T crosses the edge at a right angle
//     the two rotations are the same (both turn about the shared edge by the dihedral
//     angle; rolling_math.h's thesis_facet_rotation and the test compare them). For an
//     oblique crossing the thesis' rotation lines up the walk direction but leaves F'
//     tilted out of the screen plane by a residual; the normal rotation used here is the
//     one that meets 4.5.1 (facet in the screen plane) exactly, and it is defined every
//     frame, not only at an edge, so the view also settles from any starting view.
//  4. Translation (4.5.1: "translate P' to the screen centre"): the view centre
//     (sb.view_centre.v1: the camera's target AND the probe mapping's offset, moved by the
//     host in tandem) follows P's shadow position. The rotations of steps 2-3 turn about
//     the shadow origin, so the centre is first carried by P's own motion this frame (the
//     picture turns about the screen centre, P stays put), then P's remaining offset from
//     the centre shrinks by `smoothing`; the centre's change is at most `max_centre_step`.
// Steps 2 and 3 share one budget: their angles sum to at most `max_step` per frame (so the
// whole view change, the largest principal angle of R' R^T, is at most max_step), each
// `smoothing` of what is left. The view never jumps.
//
// Without sb.view_centre.v1 (an older host) the mode keeps the rotation-only behaviour:
// step 3 instead rotates P onto the line of sight through the screen centre (axis
// (R P) x z), and the centre stays the shadow origin.
//
// The haptic tick renders the rubber band [4.1] with beta = 3: |f| = alpha r^4 (capped at
// max_force), r = |probe - centre|, towards the centre (4.5.4). The tick reads the centre
// from atomics frame() sets; the host adds the same centre to the probe's shadow position,
// so a still hand feels the same pull whatever the centre.
#include <atomic>
#include <cmath>
#include <cstring>

#include <shadowbench/shadowbench.h>
#include <shadowbench/view_centre.h>

#include "rolling_manifold_state.h"
#include "rolling_math.h"

namespace {

using namespace sb::rolling;

enum Param : uint32_t { ALPHA, MAX_FORCE, SPEED, MAX_STEP, SMOOTHING, CENTRE_POINT, MAX_CENTRE_STEP };

// Rotation by theta in the plane of orthonormal (u, v) applied to x (4D).
void rotate_in_plane(const double* u, const double* v, double theta, double* x) {
  const double xu = dot4(x, u), xv = dot4(x, v), c = std::cos(theta), s = std::sin(theta);
  const double nu = c * xu - s * xv, nv = s * xu + c * xv;
  for (int i = 0; i < 4; ++i) x[i] += (nu - xu) * u[i] + (nv - xv) * v[i];
}

class RollingManifold final : public sb::IMode, public sb::IRollingState {
 public:
  explicit RollingManifold(sb::IHost* host)
      : host_(host),
        params_({sb::param_double("alpha", "Rubber band stiffness alpha of alpha r^4", 0, 1e5, 200, "N/su^4"),
                 sb::param_double("max_force", "Force limit", 0, 20, 2, "N"),
                 sb::param_double("speed", "Walk speed per su of stylus displacement", 0, 100, 2, "1/s"),
                 sb::param_double("max_step", "Largest view rotation per frame (4D and 3D together)", 0.001, 0.5,
                                  0.03, "rad"),
                 sb::param_double("smoothing", "Fraction of the remaining rotation and offset per frame", 0.01, 1,
                                  0.25, ""),
                 sb::param_bool("centre_point", "Keep the interest point at the screen centre", true),
                 sb::param_double("max_centre_step", "Largest move of the view centre per frame", 0.0001, 10, 0.05,
                                  "su")}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char* id) noexcept override {
    if (id && std::strcmp(id, SB_INTERFACE_ROLLING_STATE) == 0) return static_cast<sb::IRollingState*>(this);
    return nullptr;
  }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t activate() noexcept override {
    scene_ = static_cast<sb::IScene*>(host_->query_service(SB_SERVICE_SCENE));
    query_ = static_cast<sb::IShadowQuery*>(host_->query_service(SB_SERVICE_SHADOW_QUERY));
    centre_service_ = static_cast<sb::IViewCentre*>(host_->query_service(SB_SERVICE_VIEW_CENTRE));  // may be null
    if (!scene_ || !query_) return SB_ERR_UNSUPPORTED;
    have_point_ = false;
    last_t_ = -1;
    frames_ = crossings_ = 0;
    double c[3] = {0, 0, 0};
    if (centre_service_) centre_service_->get_centre(c);
    store_centre(c);
    return SB_OK;
  }
  void deactivate() noexcept override { scene_ = nullptr, query_ = nullptr, centre_service_ = nullptr; }

  // [4.1] with beta = 3 towards the screen centre [4.5.4].
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    const double* p = in->probe.position;
    for (int i = 0; i < 3; ++i) probe_[i].store(p[i], std::memory_order_relaxed);
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = p[i] - centre_[i].load(std::memory_order_relaxed);
    const double r = std::sqrt(dot3(d, d));
    if (!(r > 0)) return SB_OK;
    double mag = params_.value(ALPHA) * r * r * r * r;
    mag = std::fmin(mag, params_.value(MAX_FORCE));
    for (int i = 0; i < 3; ++i) out->force_n[i] = -mag * d[i] / r;
    return SB_OK;
  }

  int32_t frame(const SbFrameInput* in) noexcept override {
    if (!scene_ || !query_ || !in || !in->view) return SB_OK;
    const SbShadowView& v = *in->view;
    const double dt = last_t_ < 0 ? 0.0 : std::fmin(0.1, std::fmax(0.0, in->t_s - last_t_));
    last_t_ = in->t_s;
    ++frames_;
    // The host may have moved or reset the centre (reset view): start from its value.
    double c[3] = {0, 0, 0};
    if (centre_service_) centre_service_->get_centre(c);
    store_centre(c);
    if (!have_point_ || item_ >= v.item_count || face_ >= v.items[item_].triangle_count) {
      if (!pick(v, c)) return SB_OK;
    }
    double r[16];
    scene_->get_view(r);
    // P's offset from the screen centre before this frame's walk and rotation.
    double p_before[3];
    shadow_of_point(v, r, p_before);
    double d[3];
    for (int i = 0; i < 3; ++i) d[i] = probe_[i].load(std::memory_order_relaxed) - c[i];
    walk(v, d, dt * params_.value(SPEED));
    steer(v, r);
    if (centre_service_ && params_.value(CENTRE_POINT) != 0) {
      double p_after[3], want[3], next[3];
      shadow_of_point(v, r, p_after);
      // Carried by P's motion (P keeps its place on screen), then the offset eased.
      const double keep = 1.0 - params_.value(SMOOTHING);
      for (int i = 0; i < 3; ++i) want[i] = p_after[i] - keep * (p_before[i] - c[i]);
      step_towards3(c, want, 1.0, params_.value(MAX_CENTRE_STEP), next);
      if (centre_service_->set_centre(next) == SB_OK) store_centre(next);
    }
    return SB_OK;
  }

  int32_t get_state(SbRollingState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbRollingState)) return SB_ERR_SIZE;
    SbRollingState s{};
    s.struct_size = sizeof s;
    s.has_point = have_point_ ? 1 : 0;
    s.item = item_, s.face = face_;
    for (int i = 0; i < 3; ++i) s.bary[i] = bary_[i], s.centre[i] = centre_[i].load(std::memory_order_relaxed);
    s.uses_centre_service = centre_service_ && params_.value(CENTRE_POINT) != 0 ? 1 : 0;
    s.frames = frames_;
    s.edge_crossings = crossings_;
    *out = s;
    return SB_OK;
  }

 private:
  void store_centre(const double* c) {
    for (int i = 0; i < 3; ++i) centre_[i].store(c[i], std::memory_order_relaxed);
  }

  // The facet nearest the screen centre c becomes the interest facet.
  bool pick(const SbShadowView& v, const double* c) {
    SbClosestPoint cp{};
    cp.struct_size = sizeof cp;
    if (query_->closest_point(&v, c, 1e9, &cp) != SB_OK) return false;
    if (v.items[cp.item].triangle_count == 0) return false;
    item_ = cp.item, face_ = cp.element;
    for (int i = 0; i < 3; ++i) bary_[i] = cp.bary[i];
    have_point_ = true;
    return true;
  }

  const double* vertex(const SbShadowItem& it, uint32_t f, int k) const {
    return it.positions + 4 * size_t(it.triangles[3 * size_t(f) + k]);
  }

  // P's shadow position under rotation r (the frame's projection otherwise).
  void shadow_of_point(const SbShadowView& v, const double* r, double* out3) const {
    SbShadowView view = v;
    std::memcpy(view.rotation, r, sizeof view.rotation);
    const SbShadowItem& it = v.items[item_];
    double p4[4] = {0, 0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 4; ++i) p4[i] += bary_[k] * vertex(it, face_, k)[i];
    double w;
    sb::project_point(view, p4, out3, &w);
  }

  // Moves the interest point by the shadow displacement d (projected onto the facet),
  // crossing edges into neighbours: the straightest walk (Figure 4.16).
  void walk(const SbShadowView& v, const double* d_shadow, double scale) {
    const SbShadowItem& it = v.items[item_];
    double d[3] = {d_shadow[0] * scale, d_shadow[1] * scale, d_shadow[2] * scale};
    for (int hop = 0; hop < 16; ++hop) {
      double q[3][3], w;
      for (int k = 0; k < 3; ++k) sb::project_point(v, vertex(it, face_, k), q[k], &w);
      double e1[3], e2[3];
      for (int i = 0; i < 3; ++i) e1[i] = q[1][i] - q[0][i], e2[i] = q[2][i] - q[0][i];
      // Least squares a e1 + b e2 = d (the tangential part of d).
      const double g11 = dot3(e1, e1), g12 = dot3(e1, e2), g22 = dot3(e2, e2);
      const double det = g11 * g22 - g12 * g12;
      if (!(std::abs(det) > 1e-300)) return;
      const double r1 = dot3(e1, d), r2 = dot3(e2, d);
      const double a = (g22 * r1 - g12 * r2) / det, b = (g11 * r2 - g12 * r1) / det;
      const double db[3] = {-a - b, a, b};
      // The largest fraction of the step that stays inside the facet.
      double t = 1.0;
      int exit_vertex = -1;
      for (int k = 0; k < 3; ++k)
        if (db[k] < 0 && bary_[k] + t * db[k] < 0) t = -bary_[k] / db[k], exit_vertex = k;
      for (int k = 0; k < 3; ++k) bary_[k] += t * db[k];
      if (exit_vertex < 0) return;
      bary_[exit_vertex] = 0;
      // The edge opposite exit_vertex is edge (exit_vertex + 1, exit_vertex + 2).
      const int edge = (exit_vertex + 1) % 3;
      uint32_t nb[3];
      if (query_->triangle_neighbors(&v, item_, face_, nb) != SB_OK || nb[edge] == SB_NO_NEIGHBOR) return;
      const uint32_t next = nb[edge];
      // Re-express the point in the neighbour (shared vertices keep their weights).
      double nbary[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          if (it.triangles[3 * size_t(next) + j] == it.triangles[3 * size_t(face_) + k]) nbary[j] += bary_[k];
      face_ = next;
      ++crossings_;
      for (int k = 0; k < 3; ++k) bary_[k] = nbary[k];
      for (int i = 0; i < 3; ++i) d[i] *= (1 - t);
    }
  }

  // Turns the view r (in place, then set_view) a bounded eased step towards the interest
  // facet lying in the screen plane (or, without the centre service, P on the line of sight).
  void steer(const SbShadowView& v, double* r) {
    const SbShadowItem& it = v.items[item_];
    const double max_step = params_.value(MAX_STEP), ease = params_.value(SMOOTHING);
    double budget = max_step;  // the 4D and the 3D step share it
    // 4D: the facet plane (object space), orthonormal (a, b).
    double a[4], b[4];
    const double* p0 = vertex(it, face_, 0);
    const double* p1 = vertex(it, face_, 1);
    const double* p2 = vertex(it, face_, 2);
    for (int i = 0; i < 4; ++i) a[i] = p1[i] - p0[i], b[i] = p2[i] - p0[i];
    const double la = std::sqrt(dot4(a, a));
    if (!(la > 0)) return;
    for (double& x : a) x /= la;
    const double ba = dot4(b, a);
    for (int i = 0; i < 4; ++i) b[i] -= ba * a[i];
    const double lb = std::sqrt(dot4(b, b));
    if (!(lb > 0)) return;
    for (double& x : b) x /= lb;
    double ew[4] = {r[12], r[13], r[14], r[15]};  // the view's w axis in object space
    const double ca = dot4(ew, a), cb = dot4(ew, b);
    double target[4];
    for (int i = 0; i < 4; ++i) target[i] = ew[i] - ca * a[i] - cb * b[i];
    const double lt = std::sqrt(dot4(target, target));
    if (lt > 1e-9) {
      for (double& x : target) x /= lt;
      const double angle = std::acos(clamp_cos(dot4(ew, target)));
      // Orthonormal (ew, u) spanning the rotation plane.
      double u[4];
      for (int i = 0; i < 4; ++i) u[i] = target[i] - dot4(ew, target) * ew[i];
      const double lu = std::sqrt(dot4(u, u));
      if (lu > 1e-12 && angle > 1e-12) {
        for (double& x : u) x /= lu;
        const double step = std::fmin(budget, ease * angle);
        for (int row = 0; row < 4; ++row) rotate_in_plane(ew, u, step, r + 4 * row);
        budget -= step;
      }
    }
    // 3D, after the 4D step (the shadow under the rotated view).
    double from[3];
    bool have_from = false;
    const double z[3] = {0, 0, 1};
    if (centre_service_) {
      // The facet's normal onto the view axis: the facet in the screen plane.
      SbShadowView view = v;
      std::memcpy(view.rotation, r, sizeof view.rotation);
      double q[3][3], w;
      for (int k = 0; k < 3; ++k) sb::project_point(view, vertex(it, face_, k), q[k], &w);
      have_from = facet_normal_towards_viewer(q[0], q[1], q[2], from);
    } else if (params_.value(CENTRE_POINT) != 0) {
      // Fallback without a movable centre: P onto the line of sight.
      double p[3];
      shadow_of_point(v, r, p);
      const double lp = std::sqrt(dot3(p, p));
      if (lp > 1e-9) {
        for (int i = 0; i < 3; ++i) from[i] = p[i] / lp;
        have_from = true;
      }
    }
    if (have_from) {
      const double angle = angle_between3(from, z);
      if (angle > 1e-12 && budget > 0) {
        double g[9];
        rotation_towards(from, z, std::fmin(budget, ease * angle), g);
        rotate_shadow_rows(g, r);
      }
    }
    scene_->set_view(r);
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  sb::IScene* scene_ = nullptr;
  sb::IShadowQuery* query_ = nullptr;
  sb::IViewCentre* centre_service_ = nullptr;
  std::atomic<double> probe_[3] = {};
  std::atomic<double> centre_[3] = {};  // main writes (frame), the tick reads
  bool have_point_ = false;
  uint32_t item_ = 0, face_ = 0;
  double bary_[3] = {1, 0, 0};
  double last_t_ = -1;
  uint64_t frames_ = 0, crossings_ = 0;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "rolling_manifold", "Rolling manifold",
                  "1.1.0",
                  "The touched facet faces the viewer at the screen centre; the surface rolls under a rubber-band "
                  "stylus, graphics and haptics translated in tandem (thesis 4.5).",
                  sb::create_instance<RollingManifold>);
