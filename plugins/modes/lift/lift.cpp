// lift mode: take hold of a simulated item through its shadow and lift it (thesis 5.3.1,
// 6.2.2.3, Figures 5.13, 6.9, 6.10).
//
// - The grab button (device button `grab_button`) takes the vertex whose shadow is nearest
//   the probe, within `capture`, of an item the host simulates (its material is not
//   fixed). While the button is held the hand's 3D motion moves the grab's target in the
//   shadow with its w held at the vertex's w of the grab: the hand cannot reach into the
//   hidden dimension, the simulation moves the item there as contacts and gravity ask.
// - A rubber-band spring of `stiffness` joins the target to the picked vertex
//   (IPhysics::grab). The device renders the spring's 3D part: the tick stretches it from
//   the live probe (plus the grab's offset) to the picked vertex's shadow as the host last
//   published it, so the hand feels the weight of what hangs, friction and the jolt of a
//   collision; `max_force` and then the host's safety filter limit it.
// - Without the host's physics service, or with no simulated item, the mode does nothing.
//
// The target moves at frame rate (the simulation steps on the host's side, never in the
// tick); the tick only reads the published hand state and projects one point.
#include <atomic>
#include <cmath>

#include <shadowbench/host.h>
#include <shadowbench/mode.h>
#include <shadowbench/physics.h>
#include <shadowbench/plugin.h>

namespace {

enum Param : uint32_t { P_STIFFNESS, P_MAX_FORCE, P_CAPTURE, P_GRAB_BUTTON, P_HOLDING };

class Lift final : public sb::IMode {
 public:
  explicit Lift(sb::IHost* host)
      : host_(host),
        params_({
            sb::param_double("stiffness", "Rubber band between hand and picked point", 0.1, 10000, 50, "N/su"),
            sb::param_double("max_force", "Force limit", 0, 10, 3, "N"),
            sb::param_double("capture", "Grab a vertex within", 0.001, 100, 0.5, "su"),
            sb::param_int("grab_button", "Device button that grabs", 0, 31, 0),
            sb::param_bool("holding", "Holding an item", false, SB_PARAM_READONLY),
        }) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t activate() noexcept override {
    physics_ = static_cast<sb::IPhysics*>(host_->query_service(SB_SERVICE_PHYSICS));
    if (!physics_)
      host_->log(SB_LOG_WARN, "this host has no physics service (sb.physics.v1): lift does nothing");
    holding_.store(0);
    return SB_OK;
  }
  void deactivate() noexcept override {
    if (physics_ && held_) physics_->release();
    held_ = false;
    holding_.store(0);
    physics_ = nullptr;
  }

  // The band's 3D part, from the live probe to the picked vertex's latest shadow.
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    if (!in || !out) return SB_ERR_INVALID_ARGUMENT;
    if (!holding_.load(std::memory_order_acquire) || !physics_ || !in->view) return SB_OK;
    SbPhysicsHand h{};
    h.struct_size = sizeof h;
    if (physics_->read_hand(&h) != SB_OK || !h.grabbing) return SB_OK;
    double s[3], w;
    sb::project_point(*in->view, h.point, s, &w);
    const double k = stiffness_.load(std::memory_order_relaxed), cap = max_force_.load(std::memory_order_relaxed);
    double f[3], n2 = 0;
    for (int i = 0; i < 3; ++i) {
      f[i] = k * (s[i] - (in->probe.position[i] + offset_[i].load(std::memory_order_relaxed)));
      n2 += f[i] * f[i];
    }
    const double n = std::sqrt(n2), scale = n > cap && n > 0 ? cap / n : 1.0;
    for (int i = 0; i < 3; ++i) out->force_n[i] = std::isfinite(f[i]) ? f[i] * scale : 0.0;
    return SB_OK;
  }

  int32_t frame(const SbFrameInput* in) noexcept override {
    return sb::guard(host_, "frame", [&] {
      if (!in || !in->view) return SB_ERR_INVALID_ARGUMENT;
      stiffness_.store(params_.value(P_STIFFNESS), std::memory_order_relaxed);
      max_force_.store(params_.value(P_MAX_FORCE), std::memory_order_relaxed);
      const SbProbe* probe = in->struct_size >= SB_FRAME_INPUT_SIZE_1_1 ? in->probe : nullptr;
      if (!physics_ || !physics_->active()) {
        if (held_) let_go();
        return SB_OK;
      }
      const uint32_t buttons = probe ? probe->buttons : 0;
      const bool down = (buttons >> uint32_t(params_.value(P_GRAB_BUTTON))) & 1u;
      if (down && !held_ && !refused_) refused_ = !take(*in->view, probe->position);
      else if (down && held_) follow(*in->view, probe->position);
      else if (!down) {
        if (held_) let_go();
        refused_ = false;
      }
      return SB_OK;
    });
  }

 private:
  bool take(const SbShadowView& view, const double* probe) {
    // The vertex whose shadow is nearest the probe, over the items the host simulates.
    const double capture = params_.value(P_CAPTURE);
    double best = capture * capture;
    uint64_t id = 0;
    uint32_t index = 0;
    const double* p4 = nullptr;
    for (uint32_t i = 0; i < view.item_count; ++i) {
      const SbShadowItem* it = sb::shadow_item(view, i);
      if (!it || !it->positions || !physics_->simulated(sb::shadow_item_id(view, i))) continue;
      for (uint32_t v = 0; v < it->vertex_count; ++v) {
        double s[3], w;
        sb::project_point(view, it->positions + size_t(v) * 4, s, &w);
        const double d2 = (s[0] - probe[0]) * (s[0] - probe[0]) + (s[1] - probe[1]) * (s[1] - probe[1]) +
                          (s[2] - probe[2]) * (s[2] - probe[2]);
        if (d2 < best) best = d2, id = sb::shadow_item_id(view, i), index = v, p4 = it->positions + size_t(v) * 4;
      }
    }
    if (!p4 || physics_->grab(id, index, p4, params_.value(P_STIFFNESS)) != SB_OK) return false;
    double s[3];
    sb::project_point(view, p4, s, &w_);
    for (int i = 0; i < 3; ++i) offset_[i].store(s[i] - probe[i], std::memory_order_relaxed);
    held_ = true;
    params_.set(P_HOLDING, 1);
    holding_.store(1, std::memory_order_release);
    return true;
  }

  void follow(const SbShadowView& view, const double* probe) {
    double target[3], p4[4];
    for (int i = 0; i < 3; ++i) target[i] = probe[i] + offset_[i].load(std::memory_order_relaxed);
    if (sb::unproject_point(view, target, w_, p4)) physics_->move_grab(p4);
  }

  void let_go() {
    holding_.store(0, std::memory_order_release);
    if (physics_) physics_->release();
    held_ = false;
    params_.set(P_HOLDING, 0);
  }

  sb::IHost* host_;
  sb::ParamTable params_;
  sb::IPhysics* physics_ = nullptr;
  bool held_ = false, refused_ = false;
  double w_ = 0;  // the target's w, held from the grab
  std::atomic<uint32_t> holding_{0};
  std::atomic<double> offset_[3] = {};  // picked vertex's shadow - probe at the grab
  std::atomic<double> stiffness_{50}, max_force_{3};
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "lift", "Lift", "1.0.0",
                  "Take hold of a simulated item (material rigid, cloth or immersion) through its shadow and lift "
                  "it: the hand moves the picked point in the shadow with its w held, a rubber band joins them, "
                  "and the device renders the band's 3D part (weight, friction, collisions).",
                  sb::create_instance<Lift>);
