// sticky: touch curves and surfaces through their shadows (thesis 3.3.1, 3.3.3.1, 4.3).
//
// Index: [SECTION] Parameters  [SECTION] Small vector helpers  [SECTION] The mode
//        [SECTION] Surfaces: the local model  [SECTION] Curves  [SECTION] Forces
//
// Force: |f_n| = alpha r^(1+beta) towards the nearest point of the touched item [3.1/4.1],
// no tangential force, radial damping f_d = -K_d (V . n) n [3.2/4.2]. Curves use the 2D
// knot navigation predictor of 3.3.3.1: C_p = C + V/R projected onto the curve image, and
// the same damped spring towards it; 3D curves (knots) are felt as their 2D diagram (shadow
// x, y), curves in R^4 in 3D shadow space.
//
// The local model [4.3, 4.4]: instead of the thesis' w-window we walk the mesh from the
// contact face, best first, through edge neighbours only, examining at most max_faces faces
// within slack of the nearest one found. Every face reached is joined to the contact face
// by a chain of shared edges, so it is continuous in R^4 (and in w) with it: the probe slides
// through illusory self-intersections (the other sheet is far along the mesh) and over folds
// (the walk crosses silhouette edges like any other edge).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>

#include <shadowbench/mode_stats.h>
#include <shadowbench/shadowbench.h>

#include "closest_point.h"
#include "kalman.h"

namespace {

// [SECTION] Parameters

enum Param : uint32_t {
  ALPHA, BETA, DAMPING, MAX_FORCE, CAPTURE, RELEASE, SLACK, MAX_FACES, GAP, W_GAP, CHECK_EVERY,
  PREDICTIVE, KP, KV, LOOKAHEAD, KF_Q, KF_R, NAV_SCALE,
};

constexpr uint32_t kMaxFaces = 256;       // hard cap of the local model (param max_faces <= this)
constexpr uint32_t kHash = 1024;          // visited set slots (> 3 * kMaxFaces)
constexpr uint32_t kHeap = 4 * kMaxFaces;
constexpr uint32_t kNear = 16;            // other-sheet candidates per check
constexpr uint32_t kMaxCrossings = 512;
constexpr uint32_t kHist = kMaxFaces + 1;

// [SECTION] Small vector helpers

double dot3(const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void project(const SbShadowView& v, const double* p4, double* out3, double* w) { sb::project_point(v, p4, out3, w); }

using sb::geom::closest_on_triangle;

struct Hit {
  uint32_t face = SB_NO_NEIGHBOR;
  double bary[3] = {0, 0, 0};
  double pos[3] = {0, 0, 0};
  double w = 0;
  double d = 0;
  double normal[3] = {0, 0, 0};  // unit normal of the projected triangle (0 when degenerate)
  double size = 0;               // its longest projected edge [su]
};

// Projected vertices of the touched item under the current view, direct-mapped by vertex
// id: the walk meets each vertex in ~6 faces and again next tick, so most projections are
// looked up. Invalidated (a new epoch) whenever the view, the item or its positions change.
struct ProjCache {
  static constexpr uint32_t kSlots = 512;
  struct alignas(64) Slot {  // one cache line a lookup
    uint32_t stamp = 0, id = 0;
    double q[4] = {};  // shadow x, y, z and w
  };
  uint32_t epoch = 1;
  Slot slot[kSlots];
  const double* get(const SbShadowView& v, const SbShadowItem& it, uint32_t vid) {
    Slot& e = slot[(vid * 2654435761u) >> 23];  // top 9 bits: 512 slots
    if (e.stamp != epoch || e.id != vid) {
      project(v, it.positions + 4 * size_t(vid), e.q, &e.q[3]);
      e.stamp = epoch, e.id = vid;
    }
    return e.q;
  }
  void invalidate() {
    if (++epoch == 0) {  // wrapped: clear once every 2^32 epochs
      for (Slot& e : slot) e.stamp = 0;
      epoch = 1;
    }
  }
};

// The faces of the touched item that the walk and the check meet, one 128-byte record
// (two cache lines) each: its vertices' projections (from the projection cache) and its
// edge neighbours (from the host), filled once a face and view. In real time the caches
// are cold after every sleep of the servo thread, and a face looked up costs its two lines
// instead of the triangle's, the neighbours' (through the service) and its three vertex
// lookups' (stamp, id and projection each). Direct-mapped by face id; the projection
// cache's epoch. Its vertices and neighbours are the item's topology: a record stamped
// since the topology's first epoch is projected again under a new view or geometry
// version of that topology, its neighbours kept.
struct alignas(64) FaceRec {
  uint32_t face = 0, stamp = 0;
  uint32_t nb[3] = {};   // SB_NO_NEIGHBOR at a boundary, or all of them where the host refused
  uint32_t vid[3] = {};
  double q[3][4] = {};   // each vertex's shadow x, y, z and w
};
static_assert(sizeof(FaceRec) == 128, "two cache lines a face");
constexpr uint32_t kFaceSlots = 1024;
inline uint32_t face_slot(uint32_t f) { return (f * 2654435761u) >> 22; }  // top 10 bits

// The nearest point of a face's triangle to p. full: also the normal and the size (two
// more square roots, only where needed).
Hit face_hit(const FaceRec& r, const double* p, bool full = false) {
  Hit h;
  h.face = r.face;
  const double(&q)[3][4] = r.q;
  closest_on_triangle(p, q[0], q[1], q[2], h.bary);
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    h.pos[i] = h.bary[0] * q[0][i] + h.bary[1] * q[1][i] + h.bary[2] * q[2][i];
    d2 += (h.pos[i] - p[i]) * (h.pos[i] - p[i]);
  }
  h.w = h.bary[0] * q[0][3] + h.bary[1] * q[1][3] + h.bary[2] * q[2][3];
  h.d = std::sqrt(d2);
  if (!full) return h;
  double e1[3], e2[3];
  for (int i = 0; i < 3; ++i) e1[i] = q[1][i] - q[0][i], e2[i] = q[2][i] - q[0][i];
  double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
  const double l = std::sqrt(dot3(n, n));
  if (l > 0) for (int i = 0; i < 3; ++i) h.normal[i] = n[i] / l;
  double e3[3];
  for (int i = 0; i < 3; ++i) e3[i] = q[2][i] - q[1][i];
  h.size = std::sqrt(std::max(dot3(e1, e1), std::max(dot3(e2, e2), dot3(e3, e3))));
  return h;
}

bool share_vertex(const SbShadowItem& it, uint32_t a, uint32_t b) {
  const uint32_t* x = it.triangles + 3 * size_t(a);
  const uint32_t* y = it.triangles + 3 * size_t(b);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (x[i] == y[j]) return true;
  return false;
}

// [SECTION] The mode

class Sticky final : public sb::IMode, public sb::IModeStats {
 public:
  explicit Sticky(sb::IHost* host)
      : host_(host),
        params_({
            sb::param_double("alpha", "Stiffness alpha of |f| = alpha r^(1+beta)", 0, 2000, 40, "N/su^(1+beta)"),
            sb::param_double("beta", "Exponent beta (0 = linear spring)", 0, 4, 0, ""),
            sb::param_double("damping", "Radial damping K_d", 0, 50, 2, "N s/m"),
            sb::param_double("max_force", "Force limit", 0, 20, 3, "N"),
            sb::param_double("capture", "First contact within", 0.001, 10, 0.05, "su"),
            sb::param_double("release", "Release beyond", 0.001, 10, 0.3, "su"),
            sb::param_double("slack", "Local model: faces within nearest + slack", 0, 10, 0.05, "su"),
            sb::param_int("max_faces", "Local model: at most this many faces", 4, int(kMaxFaces), 64),
            sb::param_double("intersection_gap", "Illusory intersection: another sheet within", 0, 1, 0.02, "su"),
            sb::param_double("w_gap", "Illusory intersection: w apart by more than", 0, 10, 0.02, "su"),
            sb::param_int("check_every", "Look for other sheets every n ticks", 1, 100, 4),
            sb::param_bool("predictive", "Predictive assistance (Kalman, 4.3.3)", false),
            sb::param_double("kp", "Predictive stiffness K_p", 0, 500, 10, "N/su"),
            sb::param_double("kv", "Predictive damping K_v", 0, 50, 0.5, "N s/su"),
            sb::param_double("lookahead", "Predictive look-ahead", 0, 1, 0.05, "s"),
            sb::param_double("kf_q", "Kalman process noise (acceleration variance)", 0, 1e9, 100, "su^2/s^4"),
            sb::param_double("kf_r", "Kalman measurement noise variance", 0, 1, 1e-8, "su^2"),
            sb::param_double("nav_scale", "Knot navigation: C_p = C + nav_scale V/R", 0, 100, 1, ""),
        }) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char* id) noexcept override {
    if (id && std::strcmp(id, SB_INTERFACE_MODE_STATS) == 0) return static_cast<sb::IModeStats*>(this);
    return nullptr;
  }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t activate() noexcept override {
    query_ = static_cast<sb::IShadowQuery*>(host_->query_service(SB_SERVICE_SHADOW_QUERY));
    // v2 (a newer host) skips the own sheet inside the index; without it, v1 and a filter.
    query2_ = static_cast<sb::IShadowQuery2*>(host_->query_service(SB_SERVICE_SHADOW_QUERY_V2));
    if (!query_) return SB_ERR_UNSUPPORTED;
    // Everything the tick touches is a member array: nothing to allocate later.
    in_contact_ = false;
    generation_ = ~uint64_t(0);
    crossing_count_ = 0;
    passages_ = 0;
    near_other_ = false;
    pc_item_id_ = 0;  // the records' topology is asked again from the next view on
    for (auto& k : kf_) k = sb::sticky::Kalman1{};
    for (auto& h : hist_) h.store(0, std::memory_order_relaxed);
    contact_ticks_.store(0, std::memory_order_relaxed);
    sheet_jumps_.store(0, std::memory_order_relaxed);
    crossing_events_.store(0, std::memory_order_relaxed);
    max_faces_seen_.store(0, std::memory_order_relaxed);
    return SB_OK;
  }
  void deactivate() noexcept override { query_ = nullptr, query2_ = nullptr; }

  int32_t get_stats(SbModeStats* out) noexcept override {
    if (!out || out->struct_size < sizeof(SbModeStats)) return SB_ERR_INVALID_ARGUMENT;
    uint64_t total = 0;
    for (auto& h : hist_) total += h.load(std::memory_order_relaxed);
    uint32_t median = 0;
    uint64_t acc = 0;
    for (uint32_t i = 0; i < kHist; ++i) {
      acc += hist_[i].load(std::memory_order_relaxed);
      if (total && 2 * acc >= total) { median = i; break; }
    }
    out->contact_ticks = contact_ticks_.load(std::memory_order_relaxed);
    out->sheet_jumps = sheet_jumps_.load(std::memory_order_relaxed);
    out->local_model_samples = total;
    out->local_model_faces_median = median;
    out->local_model_faces_max = max_faces_seen_.load(std::memory_order_relaxed);
    out->crossing_events = crossing_events_.load(std::memory_order_relaxed);
    out->in_contact = pub_contact_.load(std::memory_order_relaxed);
    out->contact_item = pub_item_.load(std::memory_order_relaxed);
    out->contact_element = pub_element_.load(std::memory_order_relaxed);
    for (int i = 0; i < 3; ++i) out->contact_bary[i] = pub_bary_[i].load(std::memory_order_relaxed);
    out->contact_w = pub_w_.load(std::memory_order_relaxed);
    return SB_OK;
  }

  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    if (!query_ || !in || !in->view) return SB_ERR_INVALID_ARGUMENT;
    const SbShadowView& v = *in->view;
    const SbProbe& pr = in->probe;
    in_ = in;
    out_ = out;
    if (v.generation != generation_) new_frame(v);
    const double dt = pr.dt_s > 0 ? pr.dt_s : 1e-3;
    for (int i = 0; i < 3; ++i) sb::sticky::kalman_step(kf_[i], pr.position[i], dt, params_.value(KF_Q), params_.value(KF_R));

    if (in_contact_ && (item_ >= v.item_count || !still_valid(v.items[item_]))) release(v);
    if (!in_contact_) acquire(v, pr.position);
    if (!in_contact_) {
      pub_contact_.store(0, std::memory_order_relaxed);
      return SB_OK;
    }

    const SbShadowItem& it = v.items[item_];
    if (it.triangle_count) sync_cache(v, it);
    bump(contact_ticks_);
    if (it.triangle_count) surface_tick(v, it);
    else curve_tick(v, it);
    publish();
    return SB_OK;
  }

  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }

 private:
  void publish() {
    constexpr auto r = std::memory_order_relaxed;
    pub_contact_.store(in_contact_ ? 1 : 0, r);
    pub_item_.store(item_, r);
    pub_element_.store(element_, r);
    for (int i = 0; i < 3; ++i) pub_bary_[i].store(bary_[i], r);
    pub_w_.store(contact_w_, r);
  }

  static void bump(std::atomic<uint64_t>& a) { a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed); }

  void emit(uint32_t type, int32_t a, int32_t b, const double* pos, double w) {
    if (out_->event_count >= SB_TICK_MAX_EVENTS) return;
    SbEvent& e = out_->events[out_->event_count++];
    e = SbEvent{};
    e.struct_size = sizeof(SbEvent);
    e.type = type;
    e.t_s = in_->probe.t_s;
    e.a = a, e.b = b;
    for (int i = 0; i < 3; ++i) e.value[i] = pos[i];
    e.value[3] = w;
  }

  bool still_valid(const SbShadowItem& it) const {
    return it.triangle_count ? element_ < it.triangle_count : element_ + 1 < it.vertex_count + (it.closed_curve ? 1 : 0);
  }

  // The projection cache stays valid while the view (rotation, projection), the item and
  // its positions do: compared every tick, since frames may reuse a generation or address.
  void sync_cache(const SbShadowView& v, const SbShadowItem& it) {
    if (&v == pc_view_ && v.generation == pc_generation_ && item_ == pc_item_ && it.positions == pc_positions_ &&
        v.projection == pc_projection_ && v.eye_distance == pc_eye_ &&
        std::memcmp(v.rotation, pc_rotation_, sizeof(pc_rotation_)) == 0)
      return;
    pc_.invalidate();
    if (pc_.epoch == 1) {  // wrapped: no record may keep a stamp of the new epochs
      for (FaceRec& r : faces_) r.stamp = 0;
      topology_epoch_ = 1;
    }
    // The same topology: the item's id (never reused, 0 where the host gives none) and its
    // topology version, which a host of ABI 1.1 bumps whenever its counts or triangles
    // change. Otherwise the records of earlier epochs hold another topology.
    const bool known = it.struct_size >= SB_SHADOW_ITEM_SIZE_1_1 && it.item_id != 0;
    if (!known || it.item_id != pc_item_id_ || it.topology_version != pc_topology_version_) {
      topology_epoch_ = pc_.epoch;
      pc_item_id_ = known ? it.item_id : 0;
      pc_topology_version_ = known ? it.topology_version : 0;
    }
    pc_view_ = &v, pc_generation_ = v.generation, pc_item_ = item_, pc_positions_ = it.positions;
    pc_projection_ = v.projection, pc_eye_ = v.eye_distance;
    std::memcpy(pc_rotation_, v.rotation, sizeof(pc_rotation_));
  }

  // A new frame (view or geometry changed): refresh the crossings of curve items.
  void new_frame(const SbShadowView& v) {
    generation_ = v.generation;
    uint32_t n = 0;
    crossing_count_ = 0;
    if (query_->crossings(&v, crossings_, kMaxCrossings, &n) == SB_OK) crossing_count_ = std::min(n, kMaxCrossings);
    // The z extent of 3D curves, so first contact can search the 2D diagram.
    curve_z_ = 0;
    for (uint32_t i = 0; i < v.item_count; ++i) {
      const SbShadowItem& it = v.items[i];
      if (it.triangle_count || it.dim != 3 || it.vertex_count > 100000) continue;
      for (uint32_t k = 0; k < it.vertex_count; ++k) {
        double q[3], w;
        project(v, it.positions + 4 * size_t(k), q, &w);
        curve_z_ = std::max(curve_z_, std::abs(q[2]));
      }
    }
  }

  void acquire(const SbShadowView& v, const double* p) {
    SbClosestPoint c{};
    c.struct_size = sizeof(c);
    const double capture = params_.value(CAPTURE);
    bool found = query_->closest_point(&v, p, capture, &c) == SB_OK;
    if (!found && curve_z_ > 0) {
      // 3D knots are felt in the screen plane: look through the depth for a strand whose
      // diagram passes within capture of the probe.
      SbClosestPoint near[kNear];
      uint32_t count = 0;
      const double reach = std::sqrt(capture * capture + (curve_z_ + std::abs(p[2])) * (curve_z_ + std::abs(p[2])));
      if (query_->points_within(&v, p, reach, near, kNear, &count) == SB_OK) {
        double best = capture;
        for (uint32_t k = 0; k < std::min(count, kNear); ++k) {
          const SbShadowItem& it = v.items[near[k].item];
          if (it.triangle_count || it.dim != 3) continue;
          const double dx = near[k].position[0] - p[0], dy = near[k].position[1] - p[1];
          const double d2 = std::sqrt(dx * dx + dy * dy);
          if (d2 <= best) best = d2, c = near[k], found = true;
        }
      }
    }
    if (!found) return;
    in_contact_ = true;
    item_ = c.item;
    element_ = c.element;
    seg_t_ = c.bary[1];
    contact_w_ = c.w;
    for (int i = 0; i < 3; ++i) bary_[i] = c.bary[i];
    near_other_ = false;
    emit(SB_EVENT_CONTACT, int32_t(item_), int32_t(element_), c.position, c.w);
  }

  void release(const SbShadowView&) {
    if (in_contact_) emit(SB_EVENT_RELEASE, int32_t(item_), int32_t(element_), last_pos_, contact_w_);
    in_contact_ = false;
  }

  void record_local_model(uint32_t n) {
    bump(hist_[std::min(n, kHist - 1)]);
    if (n > max_faces_seen_.load(std::memory_order_relaxed)) max_faces_seen_.store(n, std::memory_order_relaxed);
  }

  // [SECTION] Surfaces: the local model

  // Face f's record under the current view, filled on a miss. The reference lasts until the
  // next call (another face may take the slot): copy what must outlive it.
  const FaceRec& face(const SbShadowView& v, const SbShadowItem& it, uint32_t f) {
    FaceRec& r = faces_[face_slot(f)];
    if (r.stamp == pc_.epoch && r.face == f) return r;
    // Filled under an earlier view or version of this topology: its vertices projected
    // again, its neighbours kept (unless the host refused them: asked again).
    if (r.face == f && r.stamp >= topology_epoch_ &&
        (r.nb[0] != SB_NO_NEIGHBOR || r.nb[1] != SB_NO_NEIGHBOR || r.nb[2] != SB_NO_NEIGHBOR)) {
      for (int k = 0; k < 3; ++k) {
        const double* c = pc_.get(v, it, r.vid[k]);
        for (int i = 0; i < 4; ++i) r.q[k][i] = c[i];
      }
      r.stamp = pc_.epoch;
      return r;
    }
    const uint32_t* t = it.triangles + 3 * size_t(f);
    for (int k = 0; k < 3; ++k) {
      r.vid[k] = t[k];
      const double* c = pc_.get(v, it, t[k]);
      for (int i = 0; i < 4; ++i) r.q[k][i] = c[i];
    }
    if (query_->triangle_neighbors(&v, item_, f, r.nb) != SB_OK) r.nb[0] = r.nb[1] = r.nb[2] = SB_NO_NEIGHBOR;
    r.face = f, r.stamp = pc_.epoch;
    return r;
  }
  Hit hit(const SbShadowView& v, const SbShadowItem& it, uint32_t f, const double* p, bool full = false) {
    return face_hit(face(v, it, f), p, full);
  }
  // Face f's edge neighbours into nb, and their records asked for ahead of use.
  void neighbours(const SbShadowView& v, const SbShadowItem& it, uint32_t f, uint32_t* nb) {
    const FaceRec& r = face(v, it, f);
    for (int e = 0; e < 3; ++e) nb[e] = r.nb[e];
    for (int e = 0; e < 3; ++e) {
      const char* a = reinterpret_cast<const char*>(&faces_[face_slot(nb[e])]);
      __builtin_prefetch(a), __builtin_prefetch(a + 64);
      if (nb[e] < it.triangle_count) __builtin_prefetch(it.triangles + 3 * size_t(nb[e]));  // for a miss's fill
    }
  }

  // An empty visited set (a new generation of stamps).
  void new_visited_set() {
    if (++stamp_now_ == 0) {  // wrapped: clear once every 2^32 generations
      for (auto& e : visited_) e.stamp = 0;
      stamp_now_ = 1;
    }
  }
  bool visited(uint32_t f) const {
    uint32_t h = (f * 2654435761u) & (kHash - 1);
    while (visited_[h].stamp == stamp_now_) {
      if (visited_[h].face == f) return true;
      h = (h + 1) & (kHash - 1);
    }
    return false;
  }
  void mark(uint32_t f) {
    uint32_t h = (f * 2654435761u) & (kHash - 1);
    while (visited_[h].stamp == stamp_now_) h = (h + 1) & (kHash - 1);
    visited_[h] = {stamp_now_, f};
  }
  void heap_push(double d, uint32_t f, uint32_t at) {
    if (heap_n_ >= kHeap) return;
    uint32_t i = heap_n_++;
    while (i > 0) {
      const uint32_t up = (i - 1) / 2;
      if (heap_d_[up] <= d) break;
      heap_d_[i] = heap_d_[up], heap_f_[i] = heap_f_[up], heap_at_[i] = heap_at_[up];
      i = up;
    }
    heap_d_[i] = d, heap_f_[i] = f, heap_at_[i] = at;
  }
  void heap_pop(double* d, uint32_t* f, uint32_t* at) {
    *d = heap_d_[0], *f = heap_f_[0], *at = heap_at_[0];
    --heap_n_;
    const double ld = heap_d_[heap_n_];
    const uint32_t lf = heap_f_[heap_n_], la = heap_at_[heap_n_];
    uint32_t i = 0;
    for (;;) {
      uint32_t c = 2 * i + 1;
      if (c >= heap_n_) break;
      if (c + 1 < heap_n_ && heap_d_[c + 1] < heap_d_[c]) ++c;
      if (heap_d_[c] >= ld) break;
      heap_d_[i] = heap_d_[c], heap_f_[i] = heap_f_[c], heap_at_[i] = heap_at_[c];
      i = c;
    }
    heap_d_[i] = ld, heap_f_[i] = lf, heap_at_[i] = la;
  }

  // Best-first walk over edge neighbours from the contact face. Returns the nearest face
  // of the sheet; *examined = faces whose distance was computed (the local model size).
  Hit walk(const SbShadowView& v, const SbShadowItem& it, const double* p, uint32_t* examined) {
    new_visited_set();
    heap_n_ = 0;
    const uint32_t cap = uint32_t(std::clamp<double>(params_.value(MAX_FACES), 4, kMaxFaces));
    Hit best = hit(v, it, element_, p, true);
    // The walk looks under a face beyond the nearest point, never more than the slack
    // parameter: the local model's size is then independent of the resolution.
    const double slack = std::min(params_.value(SLACK), 0.3 * best.size);
    mark(element_);
    uint32_t n = 1;
    local_[0] = element_;
    parent_[0] = 0;
    best_at_ = 0;
    heap_push(best.d, element_, 0);
    while (heap_n_ > 0 && n < cap) {
      double d;
      uint32_t f;
      uint32_t at;
      heap_pop(&d, &f, &at);
      if (d > best.d + slack) break;  // the heap is ordered: nothing nearer is left
      uint32_t nb[3];
      neighbours(v, it, f, nb);
      for (int e = 0; e < 3 && n < cap; ++e) {
        const uint32_t g = nb[e];
        if (g == SB_NO_NEIGHBOR || g >= it.triangle_count || visited(g)) continue;
        mark(g);
        Hit h = hit(v, it, g, p);
        local_[n] = g;
        parent_[n] = at;
        if (h.d < best.d) best = h, best_at_ = n;
        if (h.d <= best.d + slack) heap_push(h.d, g, n);
        ++n;
      }
    }
    local_n_ = n;
    *examined = n;
    return best;
  }

  void surface_tick(const SbShadowView& v, const SbShadowItem& it) {
    const double* p = in_->probe.position;
    uint32_t examined = 0;
    const uint32_t prev = element_;
    Hit h = walk(v, it, p, &examined);
    record_local_model(examined);
    if (h.face != prev && !share_vertex(it, h.face, prev)) {
      // The nearest face is further along the sheet than one step: the contact moves like a
      // proxy, to the furthest face of the walk's path towards it that still touches the
      // last face, and goes on next tick (the face sequence stays mesh-adjacent).
      uint32_t at = best_at_;
      while (at != 0 && !share_vertex(it, local_[at], prev)) at = parent_[at];
      h = hit(v, it, local_[at], p);
    }
    if (h.face != prev && !share_vertex(it, h.face, prev)) bump(sheet_jumps_);
    element_ = h.face;
    contact_w_ = h.w;
    for (int i = 0; i < 3; ++i) bary_[i] = h.bary[i];
    for (int i = 0; i < 3; ++i) last_pos_[i] = h.pos[i];
    if (h.d > params_.value(RELEASE)) {
      release(v);
      return;
    }
    double f[3];
    normal_force(p, h.pos, f);
    if (params_.value(PREDICTIVE) != 0) predictive_force(hit(v, it, h.face, p, true), f);
    output(f);
    // Illusory intersections: another sheet of the shadow close to the contact point.
    ++check_counter_;
    if (check_counter_ >= uint32_t(params_.value(CHECK_EVERY))) {
      check_counter_ = 0;
      check_other_sheet(v, h);
    }
  }

  void check_other_sheet(const SbShadowView& v, const Hit& h) {
    // A frame of surfaces that carries the curves where their shadows pass through
    // themselves and each other: another sheet is near exactly where one of those curves
    // is, and which sheet is over comes from the curve's own two depths.
    if (query2_) {
      SbSheetCrossing x{};
      x.struct_size = sizeof x;
      if (query2_->nearest_sheet_crossing(&v, item_, h.pos, params_.value(GAP), &x) == SB_OK) {
        const bool found = x.found != 0;
        if (found && !near_other_) {
          ++passages_;
          // Against another item's sheet, ours is the one of our item; against our own,
          // the one whose depth at the curve is nearer our sheet's depth there.
          bool over;
          if (x.struct_size >= sizeof x && x.near_item != x.far_item) {
            over = x.near_item == item_;
          } else {
            const double w = depth_of_own_sheet_at(v, v.items[item_], h, x.position);
            over = std::abs(w - x.near_w) <= std::abs(w - x.far_w);
          }
          emit(SB_EVENT_CROSSING, int32_t(passages_), over ? 1 : 0, h.pos, h.w);
          bump(crossing_events_);
        }
        near_other_ = found;
        return;
      }
    }
    SbClosestPoint near[kNear];
    uint32_t count = 0;
    const double w_gap = params_.value(W_GAP);
    // Candidates: points within the gap in the shadow. Those within w_gap of our depth are
    // our own sheet (continuous in w) or a real near-contact in R^4, not an illusory
    // crossing; v2 leaves them out inside the index, v1's are skipped below.
    const int32_t rc = query2_ ? query2_->points_within_outside_depth(&v, h.pos, params_.value(GAP), h.w - w_gap,
                                                                      h.w + w_gap, near, kNear, &count)
                               : query_->points_within(&v, h.pos, params_.value(GAP), near, kNear, &count);
    if (rc != SB_OK) return;
    // Our item's candidates off the walk's faces, up to the first of another item (which
    // is another sheet whatever follows): is each on our sheet's piece inside the ball?
    uint32_t targets = 0;
    uint32_t target_face[kNear];
    double target_pos[kNear][3];
    const uint32_t kept = std::min(count, kNear);
    for (uint32_t k = 0; k < kept; ++k) {
      const SbClosestPoint& c = near[k];
      if (std::abs(c.w - h.w) <= w_gap) continue;
      if (c.item != item_) break;
      if (in_local_model(c.element)) continue;
      target_face[targets] = c.element;
      for (int i = 0; i < 3; ++i) target_pos[targets][i] = c.position[i];
      ++targets;
    }
    if (targets) build_own_piece(v, v.items[item_], h, target_face, target_pos, targets);
    bool found = false;
    double other_w = 0;
    for (uint32_t k = 0; k < kept; ++k) {
      const SbClosestPoint& c = near[k];
      if (std::abs(c.w - h.w) <= w_gap) continue;
      // Our sheet where it is steep in w?
      if (c.item == item_ && (in_local_model(c.element) || !piece_complete_ || visited(c.element))) continue;
      found = true;
      other_w = c.w;
      break;
    }
    if (found && !near_other_) {
      ++passages_;
      // The larger w is nearer the 4D eye: our sheet is over when it has the larger w.
      emit(SB_EVENT_CROSSING, int32_t(passages_), h.w > other_w ? 1 : 0, h.pos, h.w);
      bump(crossing_events_);
    }
    near_other_ = found;
  }

  // Our sheet's depth at shadow point x (a point of a sheet crossing within the gap): its
  // faces followed from the contact face down the shadow distance to x, a few faces. Near
  // a pinch point, where the sheet is steep in w, the contact's own depth may be nearer
  // the other sheet's at x than its own. When the descent stops short of x: the
  // contact's depth.
  double depth_of_own_sheet_at(const SbShadowView& v, const SbShadowItem& it, const Hit& h, const double* x) {
    const double reached = 1e-3 * params_.value(GAP) + 1e-12;
    Hit at = hit(v, it, h.face, x);
    for (int step = 0; step < 64 && at.d > reached; ++step) {
      uint32_t nb[3];
      neighbours(v, it, at.face, nb);
      Hit best = at;
      for (uint32_t g : nb) {
        if (g == SB_NO_NEIGHBOR || g >= it.triangle_count) continue;
        const Hit t = hit(v, it, g, x);
        if (t.d < best.d) best = t;
      }
      if (best.face == at.face) break;
      at = best;
    }
    return at.d <= reached ? at.w : h.w;
  }

  bool in_local_model(uint32_t f) const {
    for (uint32_t j = 0; j < local_n_; ++j)
      if (local_[j] == f) return true;
    return false;
  }

  // Our sheet's piece inside the check's ball: the faces reached from the contact face
  // through faces within the gap of the contact point, into the visited set (a new
  // generation). Within the ball, a face of our item not in this piece lies on another
  // sheet, however steep our sheet is in w there. A face counts as within by its exact
  // distance: with its box instead, a coarse mesh's piece leaks along the sheet to the
  // other one (a test caught it). At most kMaxFaces; when the cap is hit the piece is
  // incomplete and the check raises nothing (no false crossing).
  // Only whether the target faces (candidates at target_pos) are in it matters, so the
  // piece grows best first towards the nearest target and stops once every target is
  // visited: the answer for each target is the whole piece's (a target reached is in it;
  // one not reached when the piece is exhausted is not; the cap is hit first only where
  // the whole piece has more faces than the cap), at a few faces a target instead of the
  // whole piece (up to kMaxFaces) at each check.
  void build_own_piece(const SbShadowView& v, const SbShadowItem& it, const Hit& h, const uint32_t* target_face,
                       const double (*target_pos)[3], uint32_t targets) {
    new_visited_set();
    heap_n_ = 0;
    const double reach = params_.value(GAP) * (1 + 1e-9) + 1e-12;  // the query's own radius, rounding aside
    bool reached[kNear] = {};
    auto to_targets2 = [&](const double* x) {  // to the nearest target not yet reached
      double best = INFINITY;
      for (uint32_t k = 0; k < targets; ++k) {
        if (reached[k]) continue;
        double d2 = 0;
        for (int i = 0; i < 3; ++i) d2 += (x[i] - target_pos[k][i]) * (x[i] - target_pos[k][i]);
        best = std::min(best, d2);
      }
      return best;
    };
    uint32_t left = targets;  // the host reports each triangle once: distinct faces
    uint32_t n = 1;
    mark(element_);
    for (int i = 0; i < 3; ++i) piece_pos_[0][i] = h.pos[i];
    heap_push(to_targets2(h.pos), element_, 0);
    piece_complete_ = true;
    while (heap_n_ > 0 && left > 0) {
      double d;
      uint32_t f, at;
      heap_pop(&d, &f, &at);
      // Keys are distances to the targets left when pushed: one reached since may have
      // made this face's stale (lazy re-keying; the order is a heuristic only).
      const double now = to_targets2(piece_pos_[at]);
      if (now > d && heap_n_ > 0 && now > heap_d_[0]) {
        heap_push(now, f, at);
        continue;
      }
      uint32_t nb[3];
      neighbours(v, it, f, nb);
      for (uint32_t g : nb) {
        if (g == SB_NO_NEIGHBOR || g >= it.triangle_count || visited(g)) continue;
        mark(g);
        for (uint32_t k = 0; k < targets; ++k)
          if (target_face[k] == g) reached[k] = true, --left;
        const Hit t = hit(v, it, g, h.pos);
        if (t.d > reach) continue;
        if (n == kMaxFaces) {
          piece_complete_ = false;
          return;
        }
        for (int i = 0; i < 3; ++i) piece_pos_[n][i] = t.pos[i];
        heap_push(to_targets2(t.pos), g, n);
        ++n;
      }
    }
  }

  // [SECTION] Curves

  // Distance from p to segment s of a curve: 2D (screen x, y) for 3D curves, else 3D.
  double seg_hit(const SbShadowView& v, const SbShadowItem& it, uint32_t s, const double* p, double* t_out,
                 double* pos, double* w_out) const {
    const uint32_t n = it.vertex_count;
    double a[3], b[3], wa, wb;
    project(v, it.positions + 4 * size_t(s), a, &wa);
    project(v, it.positions + 4 * size_t((s + 1) % n), b, &wb);
    const int dims = it.dim == 3 ? 2 : 3;
    double ab2 = 0, abp = 0;
    for (int i = 0; i < dims; ++i) ab2 += (b[i] - a[i]) * (b[i] - a[i]), abp += (b[i] - a[i]) * (p[i] - a[i]);
    const double t = ab2 > 0 ? std::clamp(abp / ab2, 0.0, 1.0) : 0.0;
    double d2 = 0;
    for (int i = 0; i < 3; ++i) {
      pos[i] = a[i] + t * (b[i] - a[i]);
      if (i < dims) d2 += (pos[i] - p[i]) * (pos[i] - p[i]);
    }
    if (dims == 2) pos[2] = p[2];  // the diagram is flat: no force along the depth
    *t_out = t;
    *w_out = wa + t * (wb - wa);
    return std::sqrt(d2);
  }

  // Walks along the curve from the current segment, both ways, while the distance does not
  // exceed the best + slack (the curve's own continuity, never the other strand).
  uint32_t curve_walk(const SbShadowView& v, const SbShadowItem& it, const double* p, uint32_t start, double* t_best,
                      double* pos_best, double* w_best, double* d_best, uint32_t* examined) const {
    const uint32_t n = it.vertex_count;
    const uint32_t segs = it.closed_curve ? n : n - 1;
    const uint32_t cap = uint32_t(std::clamp<double>(params_.value(MAX_FACES), 4, kMaxFaces));
    const double slack = params_.value(SLACK);
    double t, pos[3], w;
    double best = seg_hit(v, it, start, p, &t, pos, &w);
    uint32_t best_s = start;
    *t_best = t, *w_best = w;
    for (int i = 0; i < 3; ++i) pos_best[i] = pos[i];
    uint32_t count = 1;
    for (int dir = -1; dir <= 1; dir += 2) {
      uint32_t s = start;
      for (uint32_t k = 0; k < cap / 2 && count < cap; ++k) {
        if (dir > 0) {
          if (s + 1 >= segs) { if (!it.closed_curve) break; s = 0; } else ++s;
        } else {
          if (s == 0) { if (!it.closed_curve) break; s = segs - 1; } else --s;
        }
        if (s == start) break;
        const double d = seg_hit(v, it, s, p, &t, pos, &w);
        ++count;
        if (d < best) {
          best = d, best_s = s, *t_best = t, *w_best = w;
          for (int i = 0; i < 3; ++i) pos_best[i] = pos[i];
        } else if (d > best + slack) {
          break;
        }
      }
    }
    *d_best = best;
    *examined = count;
    return best_s;
  }

  void curve_tick(const SbShadowView& v, const SbShadowItem& it) {
    const SbProbe& pr = in_->probe;
    const double* p = pr.position;
    if (it.vertex_count < 2) { release(v); return; }
    double t, pos[3], w, d;
    uint32_t examined = 0;
    const uint32_t prev_s = element_;
    const double prev_t = seg_t_;
    const uint32_t s = curve_walk(v, it, p, element_, &t, pos, &w, &d, &examined);
    record_local_model(examined);
    element_ = s, seg_t_ = t, contact_w_ = w;
    bary_[0] = 1 - t, bary_[1] = t, bary_[2] = 0;
    for (int i = 0; i < 3; ++i) last_pos_[i] = pos[i];
    if (d > params_.value(RELEASE)) {
      release(v);
      return;
    }
    passages_on_curve(it, prev_s, prev_t, s, t, pos, w);
    // 2D knot navigation [3.3.3.1]: C_p = C + V / R, projected onto the curve image.
    const double dt = pr.dt_s > 0 ? pr.dt_s : 1e-3;
    const double k = params_.value(NAV_SCALE) * dt;
    double cp[3];
    for (int i = 0; i < 3; ++i) cp[i] = p[i] + pr.velocity[i] * k;
    double tp, posp[3], wp, dp;
    uint32_t ex2 = 0;
    curve_walk(v, it, cp, s, &tp, posp, &wp, &dp, &ex2);
    if (it.dim == 3) posp[2] = p[2];
    double f[3];
    normal_force(p, posp, f);
    output(f);
  }

  // Events for each crossing strand of this curve passed between (s0, t0) and (s1, t1).
  void passages_on_curve(const SbShadowItem& it, uint32_t s0, double t0, uint32_t s1, double t1, const double* pos,
                         double w) {
    const uint32_t n = it.vertex_count;
    const double len = it.closed_curve ? n : n - 1;
    const double a = s0 + t0, b = s1 + t1;
    double delta = b - a;
    if (it.closed_curve) {
      if (delta > len / 2) delta -= len;
      if (delta < -len / 2) delta += len;
    }
    if (delta == 0) return;
    for (uint32_t k = 0; k < crossing_count_; ++k) {
      const SbCrossingInfo& c = crossings_[k];
      for (int strand = 0; strand < 2; ++strand) {
        const uint32_t item = strand == 0 ? c.over_item : c.under_item;
        if (item != item_) continue;
        const double x = strand == 0 ? c.over_segment + c.over_t : c.under_segment + c.under_t;
        // Signed offset of x from a along the direction of travel, wrapped for closed curves.
        double off = x - a;
        if (it.closed_curve) {
          if (delta > 0 && off <= 0) off += len;
          if (delta < 0 && off >= 0) off -= len;
        }
        const bool passed = delta > 0 ? (off > 0 && off <= delta) : (off < 0 && off >= delta);
        if (!passed) continue;
        emit(SB_EVENT_CROSSING, int32_t(c.index), strand == 0 ? 1 : 0, pos, w);
        bump(crossing_events_);
      }
    }
  }

  // [SECTION] Forces

  // |f_n| = alpha r^(1+beta) along n = (target - p) / r [3.1/4.1], f_d = -K_d (V . n) n [3.2/4.2].
  void normal_force(const double* p, const double* target, double* f) const {
    double n[3];
    for (int i = 0; i < 3; ++i) n[i] = target[i] - p[i];
    const double r = std::sqrt(dot3(n, n));
    for (int i = 0; i < 3; ++i) f[i] = 0;
    if (!(r > 0)) return;
    for (int i = 0; i < 3; ++i) n[i] /= r;
    const double e = 1 + params_.value(BETA);
    const double mag = params_.value(ALPHA) * (e == 1 ? r : std::pow(r, e));  // pow(r, 1) is r
    const double m_per_su = in_->probe.su_per_m > 0 ? 1.0 / in_->probe.su_per_m : 0.0;
    const double vr = dot3(in_->probe.velocity, n) * m_per_su;  // radial velocity [m/s]
    for (int i = 0; i < 3; ++i) f[i] = mag * n[i] - params_.value(DAMPING) * vr * n[i];
  }

  // f_pd = K_p (P_des - P) + K_v (V_des - V) [4.5] with P_des, V_des from the Kalman
  // prediction, projected onto the local facet (no normal component).
  void predictive_force(const Hit& h, double* f) const {
    const double T = params_.value(LOOKAHEAD);
    double fp[3];
    for (int i = 0; i < 3; ++i) {
      const double vdes = kf_[i].v;
      const double pdes = kf_[i].p + vdes * T;
      fp[i] = params_.value(KP) * (pdes - h.pos[i]) + params_.value(KV) * (vdes - in_->probe.velocity[i]);
    }
    const double dn = dot3(fp, h.normal);
    for (int i = 0; i < 3; ++i) f[i] += fp[i] - dn * h.normal[i];
  }

  void output(const double* f) {
    double m = std::sqrt(dot3(f, f));
    const double lim = params_.value(MAX_FORCE);
    const double s = m > lim && m > 0 ? lim / m : 1.0;
    for (int i = 0; i < 3; ++i) out_->force_n[i] = f[i] * s;
  }

  sb::IHost* host_;
  sb::ParamTable params_;

  // What every tick reads or writes, side by side: a few cache lines, cold after each
  // sleep of the servo thread. The tables follow.
  sb::IShadowQuery* query_ = nullptr;
  sb::IShadowQuery2* query2_ = nullptr;
  const SbTickInput* in_ = nullptr;
  SbTickOutput* out_ = nullptr;
  bool in_contact_ = false;
  bool near_other_ = false;
  bool piece_complete_ = true;  // build_own_piece did not hit its cap
  uint32_t item_ = 0, element_ = 0;
  uint32_t check_counter_ = 0, passages_ = 0, crossing_count_ = 0;
  uint32_t stamp_now_ = 0, heap_n_ = 0, best_at_ = 0, local_n_ = 0;
  double seg_t_ = 0, contact_w_ = 0, last_pos_[3] = {0, 0, 0}, bary_[3] = {1, 0, 0};
  uint64_t generation_ = ~uint64_t(0);
  double curve_z_ = 0;
  // What the projection cache and the face records hold: the view, the item, its positions.
  const SbShadowView* pc_view_ = nullptr;
  uint64_t pc_generation_ = 0;
  uint32_t pc_item_ = ~0u;
  uint32_t pc_projection_ = ~0u;
  // The topology the records stamped since topology_epoch_ hold (item id 0: unknown).
  uint64_t pc_item_id_ = 0, pc_topology_version_ = 0;
  uint32_t topology_epoch_ = 1;
  const double* pc_positions_ = nullptr;
  double pc_eye_ = 0;
  double pc_rotation_[16] = {};
  sb::sticky::Kalman1 kf_[3];
  std::atomic<uint64_t> contact_ticks_{0}, sheet_jumps_{0}, crossing_events_{0};
  std::atomic<uint32_t> max_faces_seen_{0};
  std::atomic<uint32_t> pub_contact_{0}, pub_item_{0}, pub_element_{0};
  std::atomic<double> pub_bary_[3] = {}, pub_w_{0};

  SbCrossingInfo crossings_[kMaxCrossings];

  struct VisitedSlot {
    uint32_t stamp, face;  // side by side: one cache line a probe
  };
  VisitedSlot visited_[kHash] = {};
  double heap_d_[kHeap];
  uint32_t heap_f_[kHeap];
  uint32_t heap_at_[kHeap];
  uint32_t parent_[kMaxFaces];  // walk tree: local_[i] was reached from local_[parent_[i]]
  uint32_t local_[kMaxFaces];
  double piece_pos_[kMaxFaces][3];  // build_own_piece: each face's point nearest the contact

  ProjCache pc_;
  FaceRec faces_[kFaceSlots];

  std::atomic<uint64_t> hist_[kHist] = {};
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "sticky", "Sticky exploration",
                  "1.0.0",
                  "Feel curves and surfaces through their shadows: the probe sticks to the sheet it is on and slides "
                  "through illusory intersections; events at crossings.",
                  sb::create_instance<Sticky>);
