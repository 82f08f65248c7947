#include "commands.h"

#include <string_view>

#include <loader/instances.h>

namespace sb::app {

namespace {

// The index of parameter `key`, or -1.
int param_index(sb::IParameters* params, std::string_view key) {
  for (uint32_t i = 0; i < params->count(); ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (params->info(i, &info) == SB_OK && info.id && key == info.id) return int(i);
  }
  return -1;
}

}  // namespace

bool Commands::select_mode(const std::string& id) { return session_.select_mode(PluginChoice{id, {}}); }

bool Commands::select_device(const std::string& id) { return session_.select_device(PluginChoice{id, {}}); }

void Commands::set_sonifier(const std::string& id, bool enabled) {
  if (enabled) session_.add_sonifier(PluginChoice{id, {}});
  else session_.remove_sonifier(id);
}

void Commands::rearm() { session_.rearm_force(); }

bool Commands::set_calibration(const haptics::Calibration& c) { return session_.set_calibration(c); }

void Commands::calibrate_for_workspace() { session_.calibrate_for_workspace(); }

bool Commands::set_param(size_t item, const std::string& key, const std::string& value, std::string* error) {
  auto& items = scene_.items();
  if (item >= items.size() || !items[item].object || !items[item].object->get()) {
    *error = "there is no item " + std::to_string(item);
    return false;
  }
  sb::IParameters* params = items[item].object->get()->parameters();
  std::string why;
  if (!loader::set_param_text(params, key, value, &why)) {
    *error = "object '" + items[item].object->id() + "' " + why;
    return false;
  }
  param_changed(item, uint32_t(param_index(params, key)));
  return true;
}

void Commands::param_changed(size_t item, uint32_t param_index) {
  auto& items = scene_.items();
  if (item >= items.size() || !items[item].object || !items[item].object->get()) return;
  SbParamInfo info{};
  info.struct_size = sizeof info;
  sb::IParameters* p = items[item].object->get()->parameters();
  if (!p || p->info(param_index, &info) != SB_OK || !(info.flags & SB_PARAM_REBUILD)) return;
  if (items[item].edited) {
    // A rebuild would discard the edits: the UI asks first (answer_rebuild).
    rebuild_pending_.insert(items[item].object.get());
    return;
  }
  std::string error;
  if (!scene_.rebuild(item, &error)) message_(SB_LOG_ERROR, error);
  else view_centre_.reset();  // the object changed: the old centre means nothing now
}

bool Commands::rebuild_pending(size_t item) const {
  const auto& items = scene_.items();
  return item < items.size() && items[item].object && rebuild_pending_.count(items[item].object.get());
}

void Commands::answer_rebuild(size_t item, bool rebuild) {
  if (!rebuild_pending(item)) return;
  rebuild_pending_.erase(scene_.items()[item].object.get());
  if (!rebuild) return;  // the new parameter values stay, for a later rebuild; the geometry stays edited
  std::string error;
  if (!scene_.rebuild(item, &error)) message_(SB_LOG_ERROR, error);
  else view_centre_.reset();
}

bool Commands::undo() {
  if (scene_.undo()) return true;
  message_(SB_LOG_INFO, scene_.edit_open() ? "a mode's edit is open: nothing undone" : "nothing to undo");
  return false;
}

bool Commands::redo() {
  if (scene_.redo()) return true;
  message_(SB_LOG_INFO, scene_.edit_open() ? "a mode's edit is open: nothing redone" : "nothing to redo");
  return false;
}

void Commands::set_item_visible(size_t item, bool visible) {
  auto& items = scene_.items();
  if (item >= items.size()) return;
  items[item].visible = visible;
  ++items[item].geometry_version;
  scene_.publish();
  view_centre_.reset();
}

void Commands::set_projection(bool perspective, double eye_distance) {
  core::View4 v = scene_.view();
  v.projection = perspective ? core::Projection::Perspective : core::Projection::Orthographic;
  v.eye_distance = eye_distance;
  scene_.set_view(v);
}

void Commands::best_view() {
  if (on_best_view) on_best_view();
}

void Commands::reset_view() {
  if (on_reset_view) on_reset_view();
}

}  // namespace sb::app
