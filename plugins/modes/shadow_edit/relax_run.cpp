#include "relax_run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sb::shadow_edit {

bool RelaxRun::start(sb::ISceneEdit& ed, uint64_t id, uint32_t total_steps, std::string* why) {
  SbItemInfo info{};
  info.struct_size = sizeof info;
  if (ed.item_info(id, &info) != SB_OK || info.kind != SB_ITEM_CURVE) return *why = "no curve to relax", false;
  uint32_t n = 0;
  ed.read_positions(id, nullptr, 0, &n);
  std::vector<double> p4(size_t(n) * 4);
  if (n == 0 || ed.read_positions(id, p4.data(), n, &n) != SB_OK) return *why = "cannot read the curve", false;
  core::BeadChain chain;
  chain.dim = info.dim == 4 ? 4 : 3;
  chain.closed = info.closed_curve != 0;
  chain.points.reserve(size_t(n) * chain.dim);
  for (uint32_t v = 0; v < n; ++v)
    for (uint32_t i = 0; i < chain.dim; ++i) chain.points.push_back(p4[size_t(v) * 4 + i]);
  auto relaxer = std::make_unique<core::BeadRelaxer>(std::move(chain));
  if (!relaxer->error().empty()) return *why = relaxer->error(), false;
  if (ed.begin_edit("relax") != SB_OK) return *why = "another edit is open", false;
  relaxer_ = std::move(relaxer);
  id_ = id;
  dim_ = info.dim == 4 ? 4 : 3;
  total_ = std::max(1u, total_steps);
  done_ = refused_in_a_row_ = 0;
  energies_.assign(1, relaxer_->energy().total());
  return true;
}

bool RelaxRun::advance(sb::ISceneEdit& ed, uint32_t steps) {
  if (!relaxer_) return false;
  for (uint32_t k = 0; k < steps && done_ < total_; ++k, ++done_) {
    const core::BeadRelaxer::Step s = relaxer_->step();
    energies_.push_back(s.energy);
    // A refused step halves the step size; many in a row mean a (local) minimum.
    refused_in_a_row_ = s.accepted ? 0 : refused_in_a_row_ + 1;
    if (refused_in_a_row_ >= 30) {
      done_ = total_;
      break;
    }
  }
  const core::BeadChain& c = relaxer_->chain();
  ed.replace_positions(id_, c.points.data(), c.size(), dim_);
  return done_ < total_;
}

void RelaxRun::finish(sb::ISceneEdit& ed) {
  if (!relaxer_) return;
  ed.commit_edit();
  relaxer_.reset();
}

EditServices query_edit_services(sb::IHost* host, const char* mode_id) {
  EditServices s;
  s.edit = static_cast<sb::ISceneEdit*>(host->query_service(SB_SERVICE_SCENE_EDIT));
  s.overlay = static_cast<sb::IOverlay*>(host->query_service(SB_SERVICE_OVERLAY));
  if (!s.edit) {
    const std::string line = std::string("this host has no scene-editing service (") + SB_SERVICE_SCENE_EDIT +
                             "): " + mode_id + " does nothing";
    host->log(SB_LOG_WARN, line.c_str());
  }
  return s;
}

// [SECTION] RelaxControl

namespace {
enum RelaxParam : uint32_t { R_RELAX, R_STEPS, R_PER_FRAME, R_ENERGY, R_PROGRESS };
}  // namespace

std::vector<sb::ParamDecl> RelaxControl::params(const char* relax_label) {
  return {
      sb::param_bool("relax", relax_label, false),
      sb::param_int("relax_steps", "Relax: steps per run", 1, 100000, 500),
      sb::param_int("relax_per_frame", "Relax: steps per frame", 1, 1000, 10),
      sb::param_double("energy", "Relax: energy", 0, 1e12, 0, "", SB_PARAM_READONLY),
      sb::param_double("relax_progress", "Relax: progress", 0, 100, 0, "%", SB_PARAM_READONLY),
  };
}

bool RelaxControl::on() const { return params_.value(first_ + R_RELAX) != 0; }
uint32_t RelaxControl::steps() const { return uint32_t(params_.value(first_ + R_STEPS)); }
uint32_t RelaxControl::per_frame() const { return uint32_t(params_.value(first_ + R_PER_FRAME)); }

void RelaxControl::toggle() { params_.set(first_ + R_RELAX, on() ? 0.0 : 1.0); }

void RelaxControl::refuse(sb::IHost* host, const std::string& why) {
  host->log(SB_LOG_WARN, ("cannot relax: " + why).c_str());
  params_.set(first_ + R_RELAX, 0);
}

void RelaxControl::show() {
  params_.set(first_ + R_ENERGY, run_.energy());
  params_.set(first_ + R_PROGRESS, 100.0 * run_.progress());
}

void RelaxControl::stop(sb::ISceneEdit& ed) {
  show();
  run_.finish(ed);
  params_.set(first_ + R_RELAX, 0);
}

void RelaxControl::draw(sb::IOverlay* overlay, const SbCamera* camera) const {
  if (overlay && camera && run_.energies().size() > 1) draw_energy_plot(*overlay, *camera, run_.energies(), run_.progress());
}

// [SECTION] the energy plot

void draw_energy_plot(sb::IOverlay& overlay, const SbCamera& camera, const std::vector<double>& values,
                      double progress) {
  if (values.size() < 2 || camera.width_px < 64 || camera.height_px < 64) return;
  // A pixel as a shadow point a little beyond the near plane, so it is drawn over the scene.
  auto at = [&](double px, double py, double* p3) {
    double o[3], d[3];
    if (!sb::pixel_ray(camera, px, py, o, d)) return false;
    for (int i = 0; i < 3; ++i) p3[i] = o[i] + 1e-3 * d[i];
    return true;
  };
  const double w = std::min(240.0, camera.width_px * 0.3), h = 90, x0 = camera.width_px - w - 16, y0 = 16;
  double lo = values[0], hi = values[0];
  for (double v : values) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi > lo)) hi = lo + 1;
  const float frame_rgba[4] = {0.7f, 0.7f, 0.7f, 0.8f}, line_rgba[4] = {1.0f, 0.8f, 0.2f, 1.0f},
              bar_rgba[4] = {0.3f, 0.9f, 0.4f, 1.0f};
  double a[3], b[3];
  const double corners[5][2] = {{x0, y0}, {x0 + w, y0}, {x0 + w, y0 + h}, {x0, y0 + h}, {x0, y0}};
  for (int k = 0; k < 4; ++k)
    if (at(corners[k][0], corners[k][1], a) && at(corners[k + 1][0], corners[k + 1][1], b))
      overlay.line(a, b, frame_rgba, 1.0f);
  // At most w samples: the plot stays cheap however long the run.
  const size_t n = values.size(), shown = std::min<size_t>(n, size_t(w));
  auto y_of = [&](size_t i) { return y0 + h - (values[i] - lo) / (hi - lo) * h; };
  for (size_t k = 1; k < shown; ++k) {
    const size_t i0 = (k - 1) * (n - 1) / (shown - 1), i1 = k * (n - 1) / (shown - 1);
    if (at(x0 + w * (k - 1) / (shown - 1), y_of(i0), a) && at(x0 + w * k / (shown - 1), y_of(i1), b))
      overlay.line(a, b, line_rgba, 2.0f);
  }
  if (at(x0, y0 + h + 10, a) && at(x0 + w * std::clamp(progress, 0.0, 1.0), y0 + h + 10, b))
    overlay.line(a, b, bar_rgba, 6.0f);
  char text[64];
  std::snprintf(text, sizeof text, "energy %.4g", values.back());
  if (at(x0, y0 + h + 28, a)) overlay.label(a, line_rgba, text);
}

}  // namespace sb::shadow_edit
