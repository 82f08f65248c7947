#include "commands.h"

#include "physics_runner.h"

#include <cmath>
#include <string_view>

#include <nlohmann/json.hpp>

#include <loader/instances.h>

namespace sb::app {

namespace {

// The index of parameter `key`, or -1.
int param_index(sb::IParameters* params, std::string_view key) {
  const uint32_t n = loader::param_count(params);
  for (uint32_t i = 0; i < n; ++i) {
    SbParamInfo info{};
    info.struct_size = sizeof info;
    if (loader::read_param_info(params, i, &info) == SB_OK && info.id && key == info.id) return int(i);
  }
  return -1;
}

}  // namespace

void Commands::tell(const nlohmann::json& command) {
  if (on_command) on_command(command);
}

bool Commands::select_mode(const std::string& id) {
  tell({{"cmd", "select_mode"}, {"id", id}});
  return session_.select_mode(PluginChoice{id, {}});
}

bool Commands::select_device(const std::string& id) {
  tell({{"cmd", "select_device"}, {"id", id}});
  return session_.select_device(PluginChoice{id, {}});
}

void Commands::set_sonifier(const std::string& id, bool enabled) {
  tell({{"cmd", "set_sonifier"}, {"id", id}, {"enabled", enabled}});
  if (enabled) session_.add_sonifier(PluginChoice{id, {}});
  else session_.remove_sonifier(id);
}

void Commands::rearm() {
  tell({{"cmd", "rearm"}});
  session_.rearm_force();
}

bool Commands::set_calibration(const haptics::Calibration& c) {
  tell({{"cmd", "set_calibration"},
        {"su_per_m", c.su_per_m},
        {"centre_m", {c.centre_m[0], c.centre_m[1], c.centre_m[2]}},
        {"axis", {c.axis[0], c.axis[1], c.axis[2]}},
        {"sign", {c.sign[0], c.sign[1], c.sign[2]}}});
  return session_.set_calibration(c);
}

void Commands::calibrate_for_workspace() {
  tell({{"cmd", "calibrate_for_workspace"}});
  session_.calibrate_for_workspace();
}

bool Commands::set_param(size_t item, const std::string& key, const std::string& value, std::string* error) {
  auto& items = scene_.items();
  if (item >= items.size() || !items[item].object || !items[item].object->get()) {
    *error = "there is no item " + std::to_string(item);
    return false;
  }
  sb::IParameters* params = items[item].object->get()->parameters();
  std::string why;
  tell({{"cmd", "set_param"}, {"item", item}, {"key", key}, {"value", value}});
  if (!loader::set_param_text(params, key, value, &why)) {
    *error = "object '" + items[item].object->id() + "' " + why;
    return false;
  }
  in_set_param_ = true;
  param_changed(item, uint32_t(param_index(params, key)));
  in_set_param_ = false;
  return true;
}

void Commands::param_changed(size_t item, uint32_t param_index) {
  auto& items = scene_.items();
  if (item >= items.size() || !items[item].object || !items[item].object->get()) return;
  scene_.note_params_changed();
  SbParamInfo info{};
  info.struct_size = sizeof info;
  sb::IParameters* p = items[item].object->get()->parameters();
  // A value the panel's widget already set: told as the set_param that gives it again.
  if (!in_set_param_ && on_command && p && loader::read_param_info(p, param_index, &info) == SB_OK && info.id) {
    for (const loader::ParamValue& v : loader::read_params(p))
      if (v.id == info.id) tell({{"cmd", "set_param"}, {"item", item}, {"key", v.id}, {"value", loader::format_param(v, p)}});
  }
  if (!p || loader::read_param_info(p, param_index, &info) != SB_OK || !(info.flags & SB_PARAM_REBUILD)) return;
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
  tell({{"cmd", "set_item_visible"}, {"item", item}, {"visible", visible}});
  auto& items = scene_.items();
  if (item >= items.size()) return;
  items[item].visible = visible;
  ++items[item].geometry_version;
  scene_.publish();
  view_centre_.reset();
}

void Commands::set_item_material(size_t item, const std::string& material) {
  auto& items = scene_.items();
  if (item >= items.size() || !physics) return;
  items[item].material.name = material;
  physics->rebuild();
}

void Commands::set_physics(const PhysicsSpec& spec) {
  if (physics) physics->set_spec(spec);
}

void Commands::set_projection(bool perspective, double eye_distance) {
  tell({{"cmd", "set_projection"}, {"perspective", perspective}, {"eye_distance", eye_distance}});
  core::View4 v = scene_.view();
  v.projection = perspective ? core::Projection::Perspective : core::Projection::Orthographic;
  v.eye_distance = eye_distance;
  scene_.set_view(v);
}

void Commands::best_view() {
  tell({{"cmd", "best_view"}});
  if (on_best_view) on_best_view();
}

void Commands::reset_view() {
  tell({{"cmd", "reset_view"}});
  if (on_reset_view) on_reset_view();
}

bool Commands::go_to_station(size_t i) {
  tell({{"cmd", "go_to_station"}, {"station", i}});
  return on_station ? on_station(i) : false;
}

void Commands::set_presenter(bool on) {
  // Not told: a presenter window belongs to one station's screens, not to the session.
  if (on_presenter) on_presenter(on);
}

bool apply_command(AppCommands& c, const nlohmann::json& j, std::string* error) {
  using nlohmann::json;
  if (!j.is_object() || !j.contains("cmd") || !j["cmd"].is_string()) {
    *error = "a command must be an object with a string \"cmd\"";
    return false;
  }
  const std::string cmd = j["cmd"].get<std::string>();
  // Each field read with its type checked, so a hostile file gives a sentence, not a throw.
  auto field = [&](const char* key, json::value_t type, json* out) {
    const bool number = type == json::value_t::number_float;
    if (!j.contains(key) || (number ? !j[key].is_number() : type == json::value_t::number_unsigned
                                                                  ? !j[key].is_number_unsigned()
                                                                  : j[key].type() != type)) {
      *error = "command '" + cmd + "': \"" + key + "\" is missing or of the wrong type";
      return false;
    }
    *out = j[key];
    return true;
  };
  json a, b, d;
  using V = json::value_t;
  if (cmd == "select_mode" || cmd == "select_device") {
    if (!field("id", V::string, &a)) return false;
    return cmd == "select_mode" ? c.select_mode(a.get<std::string>()) : c.select_device(a.get<std::string>());
  }
  if (cmd == "set_sonifier") {
    if (!field("id", V::string, &a) || !field("enabled", V::boolean, &b)) return false;
    c.set_sonifier(a.get<std::string>(), b.get<bool>());
    return true;
  }
  if (cmd == "rearm") return c.rearm(), true;
  if (cmd == "calibrate_for_workspace") return c.calibrate_for_workspace(), true;
  if (cmd == "set_calibration") {
    haptics::Calibration cal;
    if (!field("su_per_m", V::number_float, &a) || !field("centre_m", V::array, &b) || !field("axis", V::array, &d))
      return false;
    json s;
    if (!field("sign", V::array, &s)) return false;
    if (b.size() != 3 || d.size() != 3 || s.size() != 3) {
      *error = "command 'set_calibration': centre_m, axis and sign have 3 entries each";
      return false;
    }
    cal.su_per_m = a.get<double>();
    for (size_t i = 0; i < 3; ++i) {
      if (!b[i].is_number() || !d[i].is_number_integer() || !s[i].is_number()) {
        *error = "command 'set_calibration': an entry is not a number";
        return false;
      }
      // Checked before the cast to int: 4294967297 would have become axis 1.
      if (d[i].get<int64_t>() < 0 || d[i].get<int64_t>() > 2) {
        *error = "command 'set_calibration': each axis is 0, 1 or 2";
        return false;
      }
      cal.centre_m[i] = b[i].get<double>();
      cal.axis[i] = d[i].get<int>();
      cal.sign[i] = s[i].get<double>();
    }
    return c.set_calibration(cal);
  }
  if (cmd == "set_param") {
    if (!field("item", V::number_unsigned, &a) || !field("key", V::string, &b) || !field("value", V::string, &d))
      return false;
    std::string why;
    if (!c.set_param(a.get<size_t>(), b.get<std::string>(), d.get<std::string>(), &why)) {
      *error = "command 'set_param': " + why;
      return false;
    }
    return true;
  }
  if (cmd == "set_item_visible") {
    if (!field("item", V::number_unsigned, &a) || !field("visible", V::boolean, &b)) return false;
    c.set_item_visible(a.get<size_t>(), b.get<bool>());
    return true;
  }
  if (cmd == "set_projection") {
    if (!field("perspective", V::boolean, &a) || !field("eye_distance", V::number_float, &b)) return false;
    const double d_su = b.get<double>();
    if (!(d_su > 0) || !std::isfinite(d_su)) {
      *error = "command 'set_projection': eye_distance must be a positive number";
      return false;
    }
    c.set_projection(a.get<bool>(), d_su);
    return true;
  }
  if (cmd == "best_view") return c.best_view(), true;
  if (cmd == "reset_view") return c.reset_view(), true;
  if (cmd == "go_to_station") {
    if (!field("station", V::number_unsigned, &a)) return false;
    return c.go_to_station(a.get<size_t>());
  }
  *error = "unknown command '" + cmd + "'";
  return false;
}

}  // namespace sb::app
