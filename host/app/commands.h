// The commands the UI (and a script or a test) may give the workbench: the only way the
// panels change the session or the scene. AppCommands is the interface; Commands routes
// each command to the part that owns the state (the session, the scene model, the view
// centre; the view animation and the camera through hooks the application sets).
// Thread: main.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <set>
#include <string>

#include <haptics/calibration.h>
#include <nlohmann/json_fwd.hpp>

#include "scene_model.h"
#include "session.h"
#include "view_centre_service.h"

namespace sb::app {

class PhysicsRunner;

class AppCommands {
 public:
  virtual ~AppCommands() = default;

  // Session. Each returns false (with a message already given) when nothing changed.
  virtual bool select_mode(const std::string& id) = 0;
  virtual bool select_device(const std::string& id) = 0;
  virtual void set_sonifier(const std::string& id, bool enabled) = 0;
  virtual void rearm() = 0;  // clears a latched safety fault
  virtual bool set_calibration(const haptics::Calibration& c) = 0;
  virtual void calibrate_for_workspace() = 0;

  // Scene. set_param sets item `item`'s parameter `key` from text and then acts as
  // param_changed; param_changed is for a value already set (the panel's widgets write
  // it): a parameter flagged SB_PARAM_REBUILD rebuilds the item.
  virtual bool set_param(size_t item, const std::string& key, const std::string& value, std::string* error) = 0;
  virtual void param_changed(size_t item, uint32_t param_index) = 0;
  // An edited item's rebuild waits for the user's answer (the edits would be lost).
  virtual bool rebuild_pending(size_t item) const = 0;
  virtual void answer_rebuild(size_t item, bool rebuild) = 0;
  virtual bool undo() = 0;  // false (and a message) when there is nothing to undo
  virtual bool redo() = 0;
  virtual void set_item_visible(size_t item, bool visible) = 0;
  // Physics: an item's material by name (fixed, rigid, cloth, immersion) and the world's
  // parameters; each rebuilds the simulation from the scene as it is.
  virtual void set_item_material(size_t /*item*/, const std::string& /*material*/) {}
  virtual void set_physics(const PhysicsSpec& /*spec*/) {}
  virtual void set_projection(bool perspective, double eye_distance) = 0;

  // View.
  virtual void best_view() = 0;   // turn smoothly to the most informative view
  virtual void reset_view() = 0;  // the starting rotation, camera and centre

  // Workshop. go_to_station loads the profile's station i (its scene, and its mode when
  // it names one); false with a message when there is no such station or it fails.
  virtual bool go_to_station(size_t) { return false; }
  virtual void set_presenter(bool) {}
};

// A command as JSON, as a session recording and a leader's messages carry it:
// {"cmd": "set_param", "item": 0, "key": "name", "value": "4_1"}, {"cmd": "best_view"}, ...
// (docs/FORMATS.md, "Session recordings"). apply_command gives it to `commands`; false
// with *error naming the command and what is wrong (an unknown command, a missing field).
bool apply_command(AppCommands& commands, const nlohmann::json& command, std::string* error);

class Commands final : public AppCommands {
 public:
  Commands(Session& session, SceneModel& scene, ViewCentreService& view_centre, Session::MessageFn message)
      : session_(session), scene_(scene), view_centre_(view_centre), message_(std::move(message)) {}
  // The frame loop's part of best_view and reset_view; without them the command does nothing.
  std::function<void()> on_best_view;
  std::function<void()> on_reset_view;
  // The application's part of the workshop commands.
  std::function<bool(size_t)> on_station;
  std::function<void(bool)> on_presenter;
  // Told every command given, as apply_command reads it, before it is carried out: the
  // session recorder and a leader's link listen here. Each command is told once.
  std::function<void(const nlohmann::json&)> on_command;

  bool select_mode(const std::string& id) override;
  bool select_device(const std::string& id) override;
  void set_sonifier(const std::string& id, bool enabled) override;
  void rearm() override;
  bool set_calibration(const haptics::Calibration& c) override;
  void calibrate_for_workspace() override;
  bool set_param(size_t item, const std::string& key, const std::string& value, std::string* error) override;
  void param_changed(size_t item, uint32_t param_index) override;
  bool rebuild_pending(size_t item) const override;
  void answer_rebuild(size_t item, bool rebuild) override;
  bool undo() override;
  bool redo() override;
  void set_item_visible(size_t item, bool visible) override;
  void set_item_material(size_t item, const std::string& material) override;
  void set_physics(const PhysicsSpec& spec) override;
  PhysicsRunner* physics = nullptr;  // the application's simulation (null: the commands do nothing)
  void set_projection(bool perspective, double eye_distance) override;
  void best_view() override;
  void reset_view() override;
  bool go_to_station(size_t i) override;
  void set_presenter(bool on) override;

 private:
  void tell(const nlohmann::json& command);
  Session& session_;
  SceneModel& scene_;
  ViewCentreService& view_centre_;
  Session::MessageFn message_;
  bool in_set_param_ = false;  // param_changed called by set_param, already told
  std::set<const loader::ObjectInstance*> rebuild_pending_;  // edited items whose parameters changed
};

}  // namespace sb::app
