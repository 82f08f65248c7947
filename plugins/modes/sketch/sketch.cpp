// sketch mode: draw a knot through its shadow (thesis 3.3.2, 3.4.1-3.4.3).
//
// - The sketch plane is shadow z = plane_z. The probe is held to it by a contact force
//   (a one-sided spring, `stiffness` N/m of device travel, through the host's safety
//   filter); the pen is down while the probe touches it (within `contact`) or while the
//   draw button is held (the mouse, which has no depth).
// - The pen trails a virtual mass on a damped spring (Dynadraw): a critically damped
//   follower with time constant `smoothing`, integrated in the tick.
// - Near the curve already drawn the probe feels a repulsion (up to `repulsion` N within
//   `repulsion_radius`); with the mouse the host's pseudo-haptics turns it into a slower,
//   stopping cursor. At a crossing the new strand is set over or under the old one by
//   `margin`: over unless the under button is held, or, when `choices` is not empty, its
//   letters in turn ('o' over, 'u' under), one per crossing in the order the pen makes
//   them. In R^3 the depth is shadow z (the host's diagrams: larger z is over); in R^4
//   (`space` R4) it is w, and the stroke's 3D shadow keeps the drawing.
// - The pen's path is resampled to segments of `spacing` arc length (optionally on a grid,
//   thesis 3.4.3.2: each point moved onto the nearest grid line); the stroke closes when
//   the pen comes back within `close_radius` of its start, and is one undo step (a
//   transaction from the first point: the curve is in the scene while it is drawn, so its
//   crossings, Gauss code and name update live). A stroke lifted before it closes is
//   cancelled.
// - Relax (parameter `relax` or R) relaxes the last stroke, as in shadow_edit.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <shadowbench/host.h>
#include <shadowbench/mode.h>
#include <shadowbench/plugin.h>
#include <shadowbench/scene_edit.h>

#include "pseudo_haptics.h"
#include "relax_run.h"

namespace {

enum Param : uint32_t {
  P_SPACE,
  P_PLANE_Z,
  P_CONTACT,
  P_STIFFNESS,
  P_MAX_FORCE,
  P_SMOOTHING,
  P_SPACING,
  P_CLOSE_RADIUS,
  P_MARGIN,
  P_REPULSION,
  P_REPULSION_RADIUS,
  P_DRAW_BUTTON,
  P_UNDER_BUTTON,
  P_CHOICES,
  P_GRID,
  P_RELAX,  // the RelaxControl block: relax, relax_steps, relax_per_frame, energy, relax_progress
  P_CROSSINGS = P_RELAX + sb::shadow_edit::RelaxControl::PARAM_COUNT,
};

constexpr int kKeyR = 82;
constexpr uint32_t kMaxPoints = 8192;  // points one stroke may have (the tick reads them)

class Sketch final : public sb::IMode {
 public:
  explicit Sketch(sb::IHost* host)
      : host_(host),
        params_(decls()),
        relax_(params_, P_RELAX) {}

  // The table in the order of Param.
  static std::vector<sb::ParamDecl> decls() {
    std::vector<sb::ParamDecl> d{
        sb::param_choice("space", "Sketch in", "R3|R4", 0),
        sb::param_double("plane_z", "Sketch plane (shadow z)", -100, 100, 0, "su"),
        sb::param_double("contact", "Pen down within", 0, 1, 0.05, "su"),
        sb::param_double("stiffness", "Plane stiffness", 0, 2000, 400, "N/m"),
        sb::param_double("max_force", "Force limit", 0, 10, 2, "N"),
        sb::param_double("smoothing", "Pen lag (Dynadraw time constant)", 0.001, 1, 0.02, "s"),
        sb::param_double("spacing", "Segment length", 0.005, 10, 0.08, "su"),
        sb::param_double("close_radius", "Close when back within", 0.01, 10, 0.15, "su"),
        sb::param_double("margin", "Over/under margin", 0.001, 10, 0.12, "su"),
        sb::param_double("repulsion", "Repulsion near the curve", 0, 5, 0.4, "N"),
        sb::param_double("repulsion_radius", "Repulsion within", 0, 10, 0.12, "su"),
        sb::param_int("draw_button", "Device button that draws (mouse)", 0, 31, 0),
        sb::param_int("under_button", "Device button: under at a crossing", 0, 31, 1),
        sb::param_string("choices", "Crossings in turn: o over, u under (scripts)", ""),
        sb::param_double("grid", "Grid-constrained drawing (0: off)", 0, 10, 0, "su")};
    for (const sb::ParamDecl& r : sb::shadow_edit::RelaxControl::params("Relax the last stroke (R)")) d.push_back(r);
    d.push_back(sb::param_int("crossings", "Crossings in this stroke", 0, 1000000, 0, SB_PARAM_READONLY));
    return d;
  }

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t activate() noexcept override {
    const sb::shadow_edit::EditServices services = sb::shadow_edit::query_edit_services(host_, "sketch");
    edit_ = services.edit;
    overlay_ = services.overlay;
    pen_valid_.store(0);
    shared_n_.store(0);
    return SB_OK;
  }
  void deactivate() noexcept override {
    if (edit_) {
      if (drawing_) edit_->cancel_edit();
      relax_.finish(*edit_);
    }
    drawing_ = false;
    edit_ = nullptr;
  }

  // [haptic] The contact force, the pen's Dynadraw step, the repulsion.
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    if (!in || !out) return SB_ERR_INVALID_ARGUMENT;
    const SbProbe& p = in->probe;
    const double plane = params_.value(P_PLANE_Z), su_per_m = p.su_per_m > 0 ? p.su_per_m : 1.0;
    double f[3] = {0, 0, 0};
    // [3.1] the plane pushes back in proportion to how far the probe went into it.
    const double depth_su = plane - p.position[2];
    if (depth_su > 0) f[2] += params_.value(P_STIFFNESS) * depth_su / su_per_m;
    const bool down = depth_su > -params_.value(P_CONTACT) ||
                      ((p.buttons >> uint32_t(params_.value(P_DRAW_BUTTON))) & 1u);
    // [3.4] Dynadraw: the pen is a mass on a damped spring to the probe (critically damped).
    const double dt = std::clamp(p.dt_s, 0.0, 0.01), omega = 1.0 / params_.value(P_SMOOTHING);
    if (!pen_valid_.load(std::memory_order_relaxed) || !(dt > 0)) {
      for (int i = 0; i < 3; ++i) pen_[i] = p.position[i], pen_v_[i] = 0;
    } else {
      for (int i = 0; i < 3; ++i) {
        const double a = omega * omega * (p.position[i] - pen_[i]) - 2 * omega * pen_v_[i];
        pen_v_[i] += a * dt;
        pen_[i] += pen_v_[i] * dt;
      }
    }
    if (down) pen_[2] = plane;  // on the plane, the pen draws in it
    for (int i = 0; i < 3; ++i) pen_pub_[i].store(pen_[i], std::memory_order_relaxed);
    pen_down_.store(down ? 1 : 0, std::memory_order_relaxed);
    pen_valid_.store(1, std::memory_order_release);
    // [3.3] repulsion from the points drawn, but not the latest ones (the pen is on them)
    // nor the first ones (it comes back to them to close).
    const double r = params_.value(P_REPULSION_RADIUS), fmax = params_.value(P_REPULSION);
    const uint32_t n = shared_n_.load(std::memory_order_acquire), skip = shared_skip_.load(std::memory_order_relaxed);
    if (down && r > 0 && fmax > 0 && n > 2 * skip) {
      double best = r * r, q[2] = {0, 0};
      for (uint32_t k = skip; k + skip < n; ++k) {
        const double dx = p.position[0] - shared_[2 * k].load(std::memory_order_relaxed);
        const double dy = p.position[1] - shared_[2 * k + 1].load(std::memory_order_relaxed);
        if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, q[0] = dx, q[1] = dy;
      }
      const double d = std::sqrt(best);
      if (d < r && d > 1e-9) {
        const double s = fmax * (1 - d / r) / d;
        f[0] += s * q[0];
        f[1] += s * q[1];
      }
    }
    const double fn = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), cap = params_.value(P_MAX_FORCE);
    const double scale = fn > cap && fn > 0 ? cap / fn : 1.0;
    for (int i = 0; i < 3; ++i) out->force_n[i] = std::isfinite(f[i]) ? f[i] * scale : 0.0;
    return SB_OK;
  }

  int32_t frame(const SbFrameInput* in) noexcept override {
    return sb::guard(host_, "frame", [&] {
      if (!in || !in->view) return SB_ERR_INVALID_ARGUMENT;
      for (uint32_t i = 0; i < in->ui_event_count && in->ui_events; ++i)
        if (in->ui_events[i].type == SB_UI_KEY && in->ui_events[i].key == kKeyR && in->ui_events[i].action == 1)
          relax_.toggle();
      if (!edit_) return SB_OK;
      const SbProbe* probe = in->struct_size >= SB_FRAME_INPUT_SIZE_1_1 ? in->probe : nullptr;
      if (pen_valid_.load(std::memory_order_acquire)) {
        const bool down = pen_down_.load(std::memory_order_relaxed) != 0;
        const double pen[3] = {pen_pub_[0].load(), pen_pub_[1].load(), pen_pub_[2].load()};
        const bool under = probe && ((probe->buttons >> uint32_t(params_.value(P_UNDER_BUTTON))) & 1u);
        if (down && !closed_wait_) draw_to(*in->view, pen, under);
        if (!down) {
          if (drawing_) abandon();
          closed_wait_ = false;  // the pen lifted after a closed stroke: the next may start
        }
      }
      relax_.frame(*edit_, host_, !drawing_, [&](std::string* why) {
        if (last_stroke_ == SB_NO_ITEM) *why = "no stroke yet";
        return last_stroke_;
      });
      const SbCamera* camera = in->struct_size >= SB_FRAME_INPUT_SIZE_1_1 ? in->camera : nullptr;
      relax_.draw(overlay_, camera);
      return SB_OK;
    });
  }

 private:
  // The stroke: shadow points (x, y, z) and each one's hidden depth (z offset in R^3, w in R^4).
  struct Point {
    double s[3];
    double depth;
  };

  bool r4() const { return params_.value(P_SPACE) != 0; }

  void draw_to(const SbShadowView& view, const double* pen, bool under_button) {
    double p[3] = {pen[0], pen[1], pen[2]};
    const double grid = params_.value(P_GRID);
    if (grid > 0) {
      double g[2];
      sb::pseudo_haptics::grid_constrain(p, grid, g);
      p[0] = g[0], p[1] = g[1];
    }
    last_view_ = &view;  // valid during this frame: close_stroke uses it
    if (!drawing_) {
      if (relax_.active()) relax_.stop(*edit_);  // a stroke ends a relax run
      if (edit_->begin_edit("stroke") != SB_OK) return;
      drawing_ = true;
      shared_written_ = 0;
      stroke_.clear();
      stroke_.push_back({{p[0], p[1], p[2]}, 0});
      last_raw_[0] = p[0], last_raw_[1] = p[1], last_raw_[2] = p[2];
      carried_ = 0;
      stroke_id_ = SB_NO_ITEM;
      choice_at_ = 0;
      params_.set(P_CROSSINGS, 0);
      publish_shared();
      return;
    }
    // Resample: a point every `spacing` of arc length along the pen's path.
    const double spacing = params_.value(P_SPACING);
    double d[3] = {p[0] - last_raw_[0], p[1] - last_raw_[1], p[2] - last_raw_[2]};
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double along = spacing - carried_;
    bool added = false;
    while (len > 0 && along <= len && stroke_.size() < kMaxPoints) {
      const double t = along / len;
      add_point(last_raw_[0] + t * d[0], last_raw_[1] + t * d[1], last_raw_[2] + t * d[2], under_button);
      added = true;
      along += spacing;
      if (!drawing_) return;  // closed
    }
    carried_ = len - (along - spacing);
    for (int i = 0; i < 3; ++i) last_raw_[i] = p[i];
    if (added) update_item(view, false);
  }

  // 2D segment intersection in the sketch plane: parameters along both, or false.
  static bool cross2(const double* a, const double* b, const double* c, const double* e, double* ta, double* tc) {
    const double den = (b[0] - a[0]) * (e[1] - c[1]) - (b[1] - a[1]) * (e[0] - c[0]);
    if (std::fabs(den) < 1e-300) return false;
    const double s = ((c[0] - a[0]) * (e[1] - c[1]) - (c[1] - a[1]) * (e[0] - c[0])) / den;
    const double u = ((c[0] - a[0]) * (b[1] - a[1]) - (c[1] - a[1]) * (b[0] - a[0])) / den;
    if (s < 0 || s >= 1 || u < 0 || u >= 1) return false;
    *ta = s, *tc = u;
    return true;
  }

  bool choose_over(bool under_button) {
    const std::string& c = params_.text(P_CHOICES);
    if (choice_at_ < c.size()) return c[choice_at_++] != 'u';
    return !under_button;
  }

  // The new segment a -> b crosses the old ones: set its ends over or under each.
  void resolve_crossings(uint32_t ia, uint32_t ib, uint32_t skip_first, bool under_button) {
    const double* a = stroke_[ia].s;
    const double* b = stroke_[ib].s;
    for (uint32_t k = skip_first; k + 1 < stroke_.size(); ++k) {
      const uint32_t k1 = k + 1;
      if (k == ia || k == ib || k1 == ia || k1 == ib) continue;  // adjacent
      double ta, tc;
      if (!cross2(a, b, stroke_[k].s, stroke_[k1].s, &ta, &tc)) continue;
      const double old = stroke_[k].depth + tc * (stroke_[k1].depth - stroke_[k].depth);
      const double h = old + (choose_over(under_button) ? 1 : -1) * params_.value(P_MARGIN);
      stroke_[ia].depth = stroke_[ib].depth = h;
      params_.set(P_CROSSINGS, params_.value(P_CROSSINGS) + 1);
    }
  }

  void add_point(double x, double y, double z, bool under_button) {
    stroke_.push_back({{x, y, z}, 0});
    const uint32_t n = uint32_t(stroke_.size());
    resolve_crossings(n - 2, n - 1, 0, under_button);
    publish_shared();
    // Closed: back near the start after going well away from it.
    const double r = params_.value(P_CLOSE_RADIUS);
    const double dx = x - stroke_[0].s[0], dy = y - stroke_[0].s[1];
    if (n >= 8 && dx * dx + dy * dy < r * r && double(n) * params_.value(P_SPACING) > 4 * r) close_stroke();
  }

  void close_stroke() {
    // The last point is within close_radius of the first: drop it when very near, so the
    // closing segment is about as long as the others, and check the closing segment too.
    if (stroke_.size() > 8) {
      const double dx = stroke_.back().s[0] - stroke_[0].s[0], dy = stroke_.back().s[1] - stroke_[0].s[1];
      if (std::sqrt(dx * dx + dy * dy) < 0.5 * params_.value(P_SPACING)) stroke_.pop_back();
    }
    stroke_.push_back(stroke_[0]);  // temporarily: the closing segment as the newest
    resolve_crossings(uint32_t(stroke_.size() - 2), uint32_t(stroke_.size() - 1), 1, false);
    stroke_[0].depth = stroke_.back().depth;
    stroke_.pop_back();
    update_item(*last_view_, true);
    edit_->commit_edit();
    last_stroke_ = stroke_id_;
    drawing_ = false;
    closed_wait_ = true;
    shared_n_.store(0, std::memory_order_release);
  }

  void abandon() {
    edit_->cancel_edit();  // bit for bit as before the stroke
    host_->log(SB_LOG_INFO, "the stroke was lifted before it closed: cancelled");
    drawing_ = false;
    shared_n_.store(0, std::memory_order_release);
  }

  // Hands the stroke to the scene (object space) as a curve: added at its first points,
  // replaced as it grows, closed at the end.
  void update_item(const SbShadowView& view, bool closed) {
    if (stroke_.size() < 2) return;
    const bool in_r4 = r4();
    std::vector<double> p4(stroke_.size() * 4);
    bool flat = true;
    for (size_t k = 0; k < stroke_.size(); ++k) {
      const Point& q = stroke_[k];
      const double s[3] = {q.s[0], q.s[1], q.s[2] + (in_r4 ? 0.0 : q.depth)};
      if (!sb::unproject_point(view, s, in_r4 ? q.depth : 0.0, &p4[k * 4])) return;
      flat = flat && std::fabs(p4[k * 4 + 3]) < 1e-12;
    }
    // A curve in R^3 when it is (the view keeps w out of the shadow), else in R^4.
    const uint32_t dim = !in_r4 && flat ? 3 : 4;
    std::vector<double> pts;
    pts.reserve(stroke_.size() * dim);
    for (size_t k = 0; k < stroke_.size(); ++k)
      for (uint32_t i = 0; i < dim; ++i) pts.push_back(p4[k * 4 + i]);
    SbCurve c{};
    c.struct_size = sizeof c;
    c.name = "sketch";
    c.dim = dim;
    c.point_count = uint32_t(stroke_.size());
    c.positions = pts.data();
    c.closed = closed ? 1 : 0;
    if (stroke_id_ == SB_NO_ITEM)
      edit_->add_curve(&c, &stroke_id_);
    else
      edit_->replace_curve(stroke_id_, &c);
  }

  // The stroke's plane positions for the tick's repulsion (lock-free: points are written
  // before the count that covers them is released).
  void publish_shared() {
    const uint32_t n = std::min<uint32_t>(uint32_t(stroke_.size()), kMaxPoints);
    for (uint32_t k = std::min(shared_written_, n); k < n; ++k) {
      shared_[2 * k].store(stroke_[k].s[0], std::memory_order_relaxed);
      shared_[2 * k + 1].store(stroke_[k].s[1], std::memory_order_relaxed);
    }
    shared_written_ = n;
    const double r = params_.value(P_REPULSION_RADIUS), spacing = params_.value(P_SPACING);
    const double close = params_.value(P_CLOSE_RADIUS);
    shared_skip_.store(uint32_t(std::ceil(std::max(r, close) / spacing)) + 2, std::memory_order_relaxed);
    shared_n_.store(n, std::memory_order_release);
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  sb::ISceneEdit* edit_ = nullptr;
  sb::IOverlay* overlay_ = nullptr;
  // Main thread.
  std::vector<Point> stroke_;
  bool drawing_ = false, closed_wait_ = false;
  double last_raw_[3] = {0, 0, 0}, carried_ = 0;
  uint64_t stroke_id_ = SB_NO_ITEM, last_stroke_ = SB_NO_ITEM;
  size_t choice_at_ = 0;
  const SbShadowView* last_view_ = nullptr;
  uint32_t shared_written_ = 0;
  sb::shadow_edit::RelaxControl relax_;
  // Haptic thread.
  double pen_[3] = {0, 0, 0}, pen_v_[3] = {0, 0, 0};
  // Shared.
  std::atomic<double> pen_pub_[3] = {};
  std::atomic<uint32_t> pen_down_{0}, pen_valid_{0};
  std::atomic<double> shared_[2 * kMaxPoints] = {};
  std::atomic<uint32_t> shared_n_{0}, shared_skip_{0};
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "sketch", "Sketching", "1.0.0",
                  "Draw a knot through its shadow on a plane the probe is held to: crossings over or under by a "
                  "button (or a script's choices), closed when the pen comes back to its start; in R^3 or R^4.",
                  sb::create_instance<Sketch>);
