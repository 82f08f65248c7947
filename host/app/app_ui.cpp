#include "app_ui.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <shadowbench/sonifier_text.h>

#include <core/knots/diagram_drawing.h>
#include "physics_runner.h"

namespace sb::app {

std::vector<render::PluginRow> AppUi::plugins() {
  std::vector<render::PluginRow> rows;
  for (const loader::PluginRecord& r : src_.registry.records())
    rows.push_back({r.id.empty() ? std::filesystem::path(r.path).filename().string() : r.id, loader::kind_name(r.kind),
                    r.path, r.version, r.loaded, r.reason});
  return rows;
}

std::vector<render::SceneItemRow> AppUi::items() {
  std::vector<render::SceneItemRow> rows;
  auto& items = src_.scene.items();
  for (size_t i = 0; i < items.size(); ++i) {
    SceneItem& it = items[i];
    rows.push_back({it.object_id(), it.object && it.object->get() ? it.object->get()->parameters() : nullptr, it.visible,
                    i < src_.item_summaries.size() ? src_.item_summaries[i] : "", it.edited, commands_.rebuild_pending(i), {},
                    ""});
    if (src_.item_drawings && i < src_.item_drawings->size())
      if (const auto& d = (*src_.item_drawings)[i]) {
        for (const auto& strand : d->strands) {
          auto& line = rows.back().diagram.emplace_back();
          for (const glm::dvec2& p : strand) line.push_back({static_cast<float>(p.x), static_cast<float>(p.y)});
        }
        rows.back().diagram_caption = "simplified diagram: " + std::to_string(d->crossings) + " crossings";
        if (view_.render.colouring.on)
          for (const glm::vec3& c : d->strand_colours) rows.back().diagram_colours.push_back({c.r, c.g, c.b});
      }
    if (physics_) rows.back().material = int(body_params(it.material, it.object_id()).material);
  }
  return rows;
}

void AppUi::on_item_material(size_t item, int material) {
  if (material >= 0 && material < int(std::size(render::MATERIAL_NAMES)))
    commands_.set_item_material(item, render::MATERIAL_NAMES[material]);
}

bool AppUi::physics(render::PhysicsUiState* out) {
  if (!physics_) return false;
  const PhysicsSpec& s = physics_->spec();
  const core::physics::WorldParams defaults;
  out->gravity = s.gravity.value_or(9.81);
  out->dt = physics_->dt();
  out->thickness = s.thickness.value_or(defaults.thickness);
  const auto integrator = core::physics::integrator_from_name(s.integrator).value_or(defaults.integrator);
  out->integrator = integrator == core::physics::Integrator::ExplicitEuler ? 0 : 1;
  out->stable_step = std::isfinite(physics_->stable_step()) ? physics_->stable_step() : 0.0;
  out->simulating = physics_->simulating();
  out->steps = physics_->steps();
  out->speed = physics_->speed();
  return true;
}

void AppUi::on_physics_changed(const render::PhysicsUiState& in) {
  PhysicsSpec s = physics_ ? physics_->spec() : PhysicsSpec{};
  // Values the world cannot use keep the old ones (the file reader's rules).
  if (std::isfinite(in.gravity) && in.gravity >= 0) s.gravity = in.gravity;
  if (std::isfinite(in.dt) && in.dt > 0 && in.dt <= 0.1) s.dt = in.dt;
  if (std::isfinite(in.thickness) && in.thickness > 0) s.thickness = in.thickness;
  s.integrator = in.integrator == 0 ? "explicit_euler" : "semi_implicit_euler";
  commands_.set_physics(s);
}

render::Picker AppUi::modes() {
  return {offered(SB_KIND_MODE), src_.session.mode() ? src_.session.mode()->id() : ""};
}

render::Picker AppUi::devices() {
  return {offered(SB_KIND_DEVICE), src_.session.device() ? src_.session.device()->id() : ""};
}

std::vector<render::SonifierRow> AppUi::sonifiers() {
  std::vector<render::SonifierRow> rows;
  const auto& active = src_.session.sonifiers();
  for (const std::string& id : offered(SB_KIND_SONIFIER)) {
    bool on = std::any_of(active.begin(), active.end(), [&](auto& s) { return s->id() == id; });
    rows.push_back({id, on});
  }
  return rows;
}

render::WorkshopInfo AppUi::workshop() {
  render::WorkshopInfo w;
  const ProfileSpec& p = src_.profile;
  w.title = p.title.empty() ? p.name : p.title;
  w.station_count = p.stations.size();
  if (src_.workshop) {
    w.station = std::min(src_.workshop->station, w.station_count == 0 ? 0 : w.station_count - 1);
    w.presenter_available = src_.workshop->presenter_available;
    w.presenter_on = src_.workshop->presenter_on;
    w.restore_offer = src_.workshop->restore_offer;
  }
  if (w.station < p.stations.size()) {
    w.station_title = p.stations[w.station].title;
    w.station_text = p.stations[w.station].text;
  }
  return w;
}

void AppUi::on_restore(bool restore) {
  if (!src_.workshop || src_.workshop->restore_offer.empty()) return;
  src_.workshop->restore_offer.clear();
  if (src_.workshop->answer_restore) src_.workshop->answer_restore(restore);
}

bool AppUi::panel_hidden(const char* name) {
  for (const std::string& h : src_.profile.hide_panels)
    if (h == name) return true;
  return false;
}

void AppUi::on_view_state_changed(const render::ViewUiState& s) {
  view_ = s;
  commands_.set_projection(s.perspective, s.eye_distance);
}

bool AppUi::calibration(Calibration* out) {
  if (!src_.session.device()) return false;
  const haptics::Calibration& c = src_.session.calibration();
  out->su_per_m = c.su_per_m;
  for (int i = 0; i < 3; ++i) {
    out->centre_m[i] = c.centre_m[i];
    out->flip[i] = c.sign[i] < 0;
  }
  for (int k = 0; k < 6; ++k)
    if (kOrders[k][0] == c.axis[0] && kOrders[k][1] == c.axis[1]) out->axis_order = k;
  return true;
}

void AppUi::on_calibration_changed(const Calibration& in) {
  haptics::Calibration c;
  c.su_per_m = in.su_per_m;
  for (int i = 0; i < 3; ++i) {
    c.centre_m[i] = in.centre_m[i];
    c.axis[i] = kOrders[in.axis_order][i];
    c.sign[i] = in.flip[i] ? -1.0 : 1.0;
  }
  commands_.set_calibration(c);
}

render::StatusInfo AppUi::status() {
  render::StatusInfo st;
  const haptics::ServoLoop* servo = src_.session.servo();
  if (servo) {
    st.servo_hz = servo->rate_hz();
    st.tick_us = stats_cache_.median_us;
  }
  st.fps = fps_;
  st.force_history_n = force_history_;
  st.tick_us_history = tick_history_;
  st.servo_hz_history = rate_history_;
  st.force_fault = servo && servo->fault_latched();
  st.messages = src_.messages;
  st.servo_scheduling = scheduling_cache_;
  st.stalls = stalls_cache_;
  st.log_lines_dropped = src_.log.dropped();
  for (auto& s : src_.session.sonifiers()) {  // e.g. gauss_narrator's code so far
    if (!s->get()) continue;
    auto* text = static_cast<sb::ISonifierText*>(s->get()->query_interface(SB_INTERFACE_SONIFIER_TEXT));
    if (text && text->text() && *text->text()) st.narration += (st.narration.empty() ? "" : "  ") + std::string(text->text());
  }
  return st;
}

void AppUi::sample_live() {
  auto push = [](std::vector<float>& h, double v) {
    if (h.size() >= HISTORY) h.erase(h.begin());
    h.push_back(std::isfinite(v) ? float(v) : 0.0f);
  };
  const haptics::ServoLoop* servo = src_.session.servo();
  const haptics::ProbeSnapshot p = src_.session.latest_probe();
  push(force_history_, std::hypot(p.force_n[0], p.force_n[1], p.force_n[2]));
  push(tick_history_, servo ? stats_cache_.median_us : 0.0);
  push(rate_history_, servo ? servo->rate_hz() : 0.0);
}

void AppUi::refresh_stats() {
  const haptics::ServoLoop* servo = src_.session.servo();
  if (!servo) return;
  stats_cache_ = servo->stats();
  scheduling_cache_ = servo->servo_scheduling();
  stalls_cache_ = servo->safety_counters().stalls;
}

std::vector<std::string> AppUi::offered(uint32_t kind) const {
  std::vector<std::string> ids = src_.registry.ids_of_kind(kind);
  const auto& allow = src_.profile.plugins;
  if (allow.empty()) return ids;
  std::vector<std::string> out;
  for (const std::string& id : ids)
    if (std::find(allow.begin(), allow.end(), id) != allow.end()) out.push_back(id);
  return out;
}

}  // namespace sb::app
