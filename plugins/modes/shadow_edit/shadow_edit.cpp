// shadow_edit mode: grab a curve point or surface vertex through its shadow and drag it
// (Figure 3.7, 6.1-6.2).
//
// - The grab button (device button `grab_button`) takes the vertex whose shadow is nearest
//   the probe, within `capture`. While it is held the vertex follows the probe with its
//   hidden depth fixed: w for 4D items, the screen depth (shadow z) for 3D curves, whose
//   knot diagram is their xy shadow. With the depth modifier (device button
//   `depth_button`, or Shift) the vertex stays on its shadow ray and the hidden depth
//   follows the probe's z instead.
// - The neighbourhood follows with a smooth falloff (edit_core.h): `radius` of arc length
//   on curves, `rings` mesh rings on surfaces.
// - preserve_type (curves) and preserve_embedding (surfaces, and curves in R^4), on by
//   default, refuse a move that would pass a strand through another in the item's own
//   dimension or make the surface meet itself in R^4; the vertex then stays (a refused
//   move is retried at half, a quarter and an eighth of its length, so the vertex comes
//   as close as allowed) and the probe feels a spring towards it ("stuck", as a bead in
//   KnotPlot's relaxation).
// - One grab, press to release, is one undo step. The 4D view can be turned meanwhile:
//   the target is recomputed under the current view every frame.
// - Relax (parameter `relax`, or the R key) runs the bead model on the last edited curve
//   (or the first curve) as one undo step, plotting its energy live with a progress bar;
//   the no-passage rule keeps the knot type.
//
// Moves are checked and applied on the main thread in frame(), through move_vertices, not
// through the haptic grab channel: the check must pass before a move is applied, and the
// exact check (a grid build and segment or triangle distances over the neighbourhood) is
// neither bounded enough for the tick budget nor allocation-free. Frame rate costs no
// latency the grab channel would save: that channel too is applied once per frame.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <shadowbench/host.h>
#include <shadowbench/mode.h>
#include <shadowbench/plugin.h>
#include <shadowbench/scene_edit.h>

#include "edit_core.h"
#include "relax_run.h"

namespace {

using sb::shadow_edit::CurveEditor;
using sb::shadow_edit::RelaxControl;
using sb::shadow_edit::SurfaceEditor;

enum Param : uint32_t {
  P_RADIUS,
  P_RINGS,
  P_PRESERVE_TYPE,
  P_PRESERVE_EMBEDDING,
  P_BEAD_RADIUS,
  P_GAP,
  P_CAPTURE,
  P_GRAB_BUTTON,
  P_DEPTH_BUTTON,
  P_STUCK_STIFFNESS,
  P_MAX_FORCE,
  P_RELAX,  // the RelaxControl block: relax, relax_steps, relax_per_frame, energy, relax_progress
  P_REFUSED = P_RELAX + RelaxControl::PARAM_COUNT,
};

constexpr int kKeyR = 82, kKeyLeftShift = 340, kKeyRightShift = 344;  // GLFW key codes

class ShadowEdit final : public sb::IMode {
 public:
  explicit ShadowEdit(sb::IHost* host)
      : host_(host),
        params_(decls()),
        relax_(params_, P_RELAX) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  // The table in the order of Param.
  static std::vector<sb::ParamDecl> decls() {
    std::vector<sb::ParamDecl> d{
        sb::param_double("radius", "Falloff radius along the curve", 0, 100, 0.5, "su"),
        sb::param_int("rings", "Falloff on surfaces: mesh rings", 0, 50, 2),
        sb::param_bool("preserve_type", "Curves: refuse moves that change the knot type", true),
        sb::param_bool("preserve_embedding", "Surfaces and curves in R^4: refuse moves that make it meet itself in R^4", true),
        sb::param_double("bead_radius", "Curves: closest non-adjacent segments (0: automatic)", 0, 10, 0, "su"),
        sb::param_double("gap", "Surfaces: closest triangles sharing no vertex", 0, 1, 1e-3, "su"),
        sb::param_double("capture", "Grab a vertex within", 0.001, 100, 0.5, "su"),
        sb::param_int("grab_button", "Device button that grabs", 0, 31, 0),
        sb::param_int("depth_button", "Device button that drags along the shadow ray", 0, 31, 1),
        sb::param_double("stuck_stiffness", "Spring towards a stuck vertex", 0, 100, 5, "N/su"),
        sb::param_double("max_force", "Force limit", 0, 10, 1, "N")};
    for (const sb::ParamDecl& r : RelaxControl::params("Relax (R)")) d.push_back(r);
    d.push_back(sb::param_int("refused_moves", "Moves refused", 0, 2000000000, 0, SB_PARAM_READONLY));
    return d;
  }

  int32_t activate() noexcept override {
    const sb::shadow_edit::EditServices services = sb::shadow_edit::query_edit_services(host_, "shadow_edit");
    edit_ = services.edit;
    overlay_ = services.overlay;
    stuck_.store(0);
    return SB_OK;
  }
  void deactivate() noexcept override {
    if (edit_) {
      if (grab_) edit_->commit_edit();
      relax_.finish(*edit_);
    }
    grab_.reset();
    edit_ = nullptr;
  }

  // The only force: when the grabbed vertex is stuck, a spring towards its shadow, so the
  // hand feels where the drag stopped. The safety filter limits it further.
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    if (!in || !out) return SB_ERR_INVALID_ARGUMENT;
    if (!stuck_.load(std::memory_order_acquire)) return SB_OK;
    const double k = params_.value(P_STUCK_STIFFNESS), cap = params_.value(P_MAX_FORCE);
    double f[3], n2 = 0;
    for (int i = 0; i < 3; ++i) {
      f[i] = k * (stuck_at_[i].load(std::memory_order_relaxed) - in->probe.position[i]);
      n2 += f[i] * f[i];
    }
    const double n = std::sqrt(n2), s = n > cap && n > 0 ? cap / n : 1.0;
    for (int i = 0; i < 3; ++i) out->force_n[i] = std::isfinite(f[i]) ? f[i] * s : 0.0;
    return SB_OK;
  }

  int32_t frame(const SbFrameInput* in) noexcept override {
    return sb::guard(host_, "frame", [&] {
      if (!in || !in->view) return SB_ERR_INVALID_ARGUMENT;
      read_ui(*in);
      const SbCamera* camera = in->struct_size >= SB_FRAME_INPUT_SIZE_1_1 ? in->camera : nullptr;
      if (!edit_) return SB_OK;
      const SbProbe* probe = in->struct_size >= SB_FRAME_INPUT_SIZE_1_1 ? in->probe : nullptr;
      const uint32_t buttons = probe ? probe->buttons : 0;
      const bool grab_down = (buttons >> uint32_t(params_.value(P_GRAB_BUTTON))) & 1u;
      const bool depth = shift_ || ((buttons >> uint32_t(params_.value(P_DEPTH_BUTTON))) & 1u);
      if (grab_down && !grab_ && !grab_refused_) {
        if (relax_.active()) relax_.stop(*edit_);
        grab_refused_ = !start_grab(*in->view, probe->position);
      } else if (grab_down && grab_) {
        drag(*in->view, probe->position, depth);
      } else if (!grab_down) {
        if (grab_) end_grab();
        grab_refused_ = false;
      }
      relax_.frame(*edit_, host_, !grab_, [&](std::string* why) {
        const uint64_t id = curve_to_relax();
        if (id == SB_NO_ITEM) *why = "no curve in the scene";
        return id;
      });
      relax_.draw(overlay_, camera);
      if (overlay_ && grab_) {
        const float rgba[4] = {1.0f, 0.3f, 0.2f, 1.0f};
        overlay_->point(grab_->shadow, rgba, 10.0f);
      }
      return SB_OK;
    });
  }

 private:
  struct Grab {
    uint64_t id = 0;
    uint32_t index = 0;  // grabbed vertex
    uint32_t dim = 3;    // the item's
    bool surface = false;
    std::unique_ptr<CurveEditor> curve;
    std::unique_ptr<SurfaceEditor> mesh;
    double offset[3] = {0, 0, 0};  // vertex shadow - probe, at the grab (or the last mode switch)
    bool depth = false;            // dragging along the shadow ray
    double depth0 = 0, probe_z0 = 0;
    double shadow[3] = {0, 0, 0};  // the vertex's shadow now
    std::vector<double> p4;        // the item's positions, #V by 4, as applied
  };

  void read_ui(const SbFrameInput& in) {
    for (uint32_t i = 0; i < in.ui_event_count && in.ui_events; ++i) {
      const SbUiEvent& e = in.ui_events[i];
      if (e.type != SB_UI_KEY) continue;
      if (e.key == kKeyLeftShift || e.key == kKeyRightShift) shift_ = e.action != 0;
      if (e.key == kKeyR && e.action == 1) relax_.toggle();
    }
  }

  // The positions of the grabbed item in its own dim, from the #V by 4 copy.
  static std::vector<double> in_dim(const std::vector<double>& p4, uint32_t dim) {
    std::vector<double> out;
    out.reserve(p4.size() / 4 * dim);
    for (size_t v = 0; v < p4.size() / 4; ++v)
      for (uint32_t i = 0; i < dim; ++i) out.push_back(p4[v * 4 + i]);
    return out;
  }

  bool start_grab(const SbShadowView& view, const double* probe) {
    // The vertex whose shadow is nearest the probe, over every item.
    double best = params_.value(P_CAPTURE);
    best *= best;
    uint64_t id = 0;
    uint32_t index = 0;
    for (uint32_t i = 0; i < view.item_count; ++i) {
      const SbShadowItem* it = sb::shadow_item(view, i);
      if (!it || !it->positions) continue;
      for (uint32_t v = 0; v < it->vertex_count; ++v) {
        double s[3], w;
        sb::project_point(view, it->positions + size_t(v) * 4, s, &w);
        const double d2 = (s[0] - probe[0]) * (s[0] - probe[0]) + (s[1] - probe[1]) * (s[1] - probe[1]) +
                          (s[2] - probe[2]) * (s[2] - probe[2]);
        if (d2 < best) best = d2, id = sb::shadow_item_id(view, i), index = v;
      }
    }
    if (id == SB_NO_ITEM) return false;
    SbItemInfo info{};
    info.struct_size = sizeof info;
    if (edit_->item_info(id, &info) != SB_OK) return false;
    auto g = std::make_unique<Grab>();
    g->id = id;
    g->index = index;
    g->dim = info.dim == 4 ? 4 : 3;
    g->surface = info.kind == SB_ITEM_SURFACE;
    uint32_t n = 0;
    edit_->read_positions(id, nullptr, 0, &n);
    g->p4.resize(size_t(n) * 4);
    if (n == 0 || index >= n || edit_->read_positions(id, g->p4.data(), n, &n) != SB_OK) return false;
    if (g->surface) {
      uint32_t f = 0;
      edit_->read_triangles(id, nullptr, 0, &f);
      std::vector<uint32_t> tris(size_t(f) * 3);
      if (edit_->read_triangles(id, tris.data(), f, &f) != SB_OK) return false;
      g->mesh = std::make_unique<SurfaceEditor>(g->p4, std::move(tris), params_.value(P_GAP));
    } else {
      core_chain_.dim = g->dim;
      core_chain_.closed = info.closed_curve != 0;
      core_chain_.points = in_dim(g->p4, g->dim);
      double radius = params_.value(P_BEAD_RADIUS);
      if (!(radius > 0)) {
        // Automatic: what the curve keeps now, with a margin, and at most a quarter of a
        // segment so a fine curve can still be drawn close to itself.
        double mean = 0;
        const uint32_t m = core_chain_.size(), segs = core_chain_.closed ? m : m - 1;
        for (uint32_t s = 0; s < segs; ++s) {
          double d2 = 0;
          for (uint32_t i = 0; i < g->dim; ++i) {
            const double d = core_chain_.points[size_t((s + 1) % m) * g->dim + i] - core_chain_.points[size_t(s) * g->dim + i];
            d2 += d * d;
          }
          mean += std::sqrt(d2) / segs;
        }
        radius = std::min(0.9 * sb::core::min_nonadjacent_distance(core_chain_), 0.25 * mean);
      }
      g->curve = std::make_unique<CurveEditor>(g->dim, info.closed_curve != 0, core_chain_.points, radius);
    }
    if (edit_->begin_edit("drag") != SB_OK) return false;
    double w;
    sb::project_point(view, &g->p4[size_t(index) * 4], g->shadow, &w);
    for (int i = 0; i < 3; ++i) g->offset[i] = g->shadow[i] - probe[i];
    grab_ = std::move(g);
    return true;
  }

  void drag(const SbShadowView& view, const double* probe, bool depth) {
    Grab& g = *grab_;
    double s[3], w;
    sb::project_point(view, &g.p4[size_t(g.index) * 4], s, &w);
    for (int i = 0; i < 3; ++i) g.shadow[i] = s[i];
    // The hidden depth: w for 4D items; for 3D curves the screen depth (shadow z).
    const bool hidden_is_w = g.dim == 4;
    if (depth != g.depth) {  // a mode switch: no jump, start from where things are
      g.depth = depth;
      g.depth0 = hidden_is_w ? w : s[2];
      g.probe_z0 = probe[2];
      for (int i = 0; i < 3; ++i) g.offset[i] = s[i] - probe[i];
    }
    double target[3] = {s[0], s[1], s[2]}, target_w = w;
    if (depth) {
      const double d = g.depth0 + (probe[2] - g.probe_z0);
      (hidden_is_w ? target_w : target[2]) = d;
    } else {
      for (int i = 0; i < (hidden_is_w ? 3 : 2); ++i) target[i] = probe[i] + g.offset[i];
    }
    double p4[4];
    if (!sb::unproject_point(view, target, target_w, p4)) return;
    double delta[4];
    for (uint32_t i = 0; i < 4; ++i) delta[i] = p4[i] - g.p4[size_t(g.index) * 4 + i];
    if (std::sqrt(delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2] + delta[3] * delta[3]) < 1e-12) return;
    // Refused: try shorter moves in the same direction, so the vertex stops at the obstacle.
    // A closed curve in R^4 has one type, the unknot's, kept exactly as long as the curve
    // stays embedded: for it either switch asks for the 4D no-passage check (its shadow's
    // knot type may change where strands pass at different w, thesis 6.2.3.1).
    const bool embedding = params_.value(P_PRESERVE_EMBEDDING) != 0;
    const bool check_curve = params_.value(P_PRESERVE_TYPE) != 0 || (g.dim == 4 && embedding);
    bool moved = false;
    for (int halving = 0; halving < 4 && !moved; ++halving) {
      moved = g.surface ? g.mesh->drag(g.index, delta, uint32_t(params_.value(P_RINGS)), embedding)
                        : g.curve->drag(g.index, delta, params_.value(P_RADIUS), check_curve);
      if (!moved)
        for (double& d : delta) d *= 0.5;
    }
    if (!moved) {
      params_.set(P_REFUSED, params_.value(P_REFUSED) + 1);
      for (int i = 0; i < 3; ++i) stuck_at_[i].store(s[i], std::memory_order_relaxed);
      stuck_.store(1, std::memory_order_release);
      return;
    }
    stuck_.store(0, std::memory_order_release);
    if (g.surface) {
      g.p4 = g.mesh->positions();
      const std::vector<double> pts = g.dim == 4 ? g.p4 : in_dim(g.p4, 3);  // a 3D surface keeps w = 0
      edit_->replace_positions(g.id, pts.data(), uint32_t(g.p4.size() / 4), g.dim);
    } else {
      const std::vector<double>& pts = g.curve->points();
      edit_->replace_positions(g.id, pts.data(), uint32_t(pts.size() / g.dim), g.dim);
      for (size_t v = 0; v < pts.size() / g.dim; ++v)
        for (uint32_t i = 0; i < g.dim; ++i) g.p4[v * 4 + i] = pts[v * g.dim + i];
    }
    last_curve_ = g.surface ? last_curve_ : g.id;
  }

  void end_grab() {
    edit_->commit_edit();  // the whole grab: one undo step (none when nothing moved)
    grab_.reset();
    stuck_.store(0, std::memory_order_release);
  }

  uint64_t curve_to_relax() {
    SbItemInfo info{};
    info.struct_size = sizeof info;
    if (last_curve_ && edit_->item_info(last_curve_, &info) == SB_OK) return last_curve_;
    for (uint32_t i = 0; i < edit_->item_count(); ++i) {
      const uint64_t id = edit_->item_id_at(i);
      if (edit_->item_info(id, &info) == SB_OK && info.kind == SB_ITEM_CURVE) return id;
    }
    return SB_NO_ITEM;
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  sb::ISceneEdit* edit_ = nullptr;
  sb::IOverlay* overlay_ = nullptr;
  std::unique_ptr<Grab> grab_;
  bool grab_refused_ = false;  // the press found nothing: wait for the release
  bool shift_ = false;
  uint64_t last_curve_ = 0;
  sb::core::BeadChain core_chain_;
  RelaxControl relax_;
  std::atomic<uint32_t> stuck_{0};
  std::atomic<double> stuck_at_[3] = {};
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "shadow_edit", "Shadow editing", "1.0.0",
                  "Grab a curve point or surface vertex through its shadow and drag it, keeping the knot type "
                  "(preserve_type) or the surface's embedding in R^4 (preserve_embedding); relax curves with the "
                  "bead model.",
                  sb::create_instance<ShadowEdit>);
