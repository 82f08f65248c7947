// The UI's model: what the side panel and the status bar show, read from the parts that
// own it, and every change the user makes sent as an AppCommands command. It edits no
// state of its own accord beyond the panel's view settings (view_).
// Thread: main.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <haptics/servo_loop.h>
#include <loader/host_log.h>
#include <loader/plugin_registry.h>
#include <render/ui_panels.h>

#include "commands.h"
#include "scene_model.h"
#include "session.h"

namespace sb::core::knots {
struct DiagramDrawing;
}
#include "workshop_files.h"

namespace sb::app {

// The workshop's running state the panel shows: the current station, the presenter
// window, a crashed session's autosave offered back. Owned by the application.
struct WorkshopState {
  size_t station = 0;
  bool presenter_available = false;
  bool presenter_on = false;
  std::string restore_offer;                 // "" when there is nothing to offer
  std::function<void(bool)> answer_restore;  // true: restore it, false: discard it
};

// What the panels read; each reference outlives the AppUi.
struct UiSources {
  const loader::PluginRegistry& registry;
  const ProfileSpec& profile;         // the pickers offer its plugin list when it has one
  const Session& session;
  SceneModel& scene;                  // the items' parameter sets, which the panel's widgets edit
  const std::vector<std::string>& item_summaries;  // one line per item
  const std::vector<std::string>& messages;        // the last lines given to the user
  const loader::HostLog& log;
  WorkshopState* workshop = nullptr;  // null: no stations, presenter or restore offer
  // Per item, its simplified knot diagram drawn in the plane (null entries: none).
  const std::vector<std::shared_ptr<const core::knots::DiagramDrawing>>* item_drawings = nullptr;
};

class PhysicsRunner;

class AppUi final : public render::UiModel {
 public:
  AppUi(AppCommands& commands, UiSources sources) : commands_(commands), src_(sources) {}

  std::vector<render::PluginRow> plugins() override;
  std::vector<render::SceneItemRow> items() override;
  void on_param_changed(size_t item, uint32_t param_index) override { commands_.param_changed(item, param_index); }
  void on_item_visible(size_t item, bool visible) override { commands_.set_item_visible(item, visible); }
  render::Picker modes() override;
  void on_mode_selected(const std::string& id) override { commands_.select_mode(id); }
  render::Picker devices() override;
  void on_device_selected(const std::string& id) override { commands_.select_device(id); }
  std::vector<render::SonifierRow> sonifiers() override;
  void on_sonifier_enabled(const std::string& id, bool enabled) override { commands_.set_sonifier(id, enabled); }
  render::ViewUiState view_state() override { return view_; }
  void on_view_state_changed(const render::ViewUiState& s) override;
  void on_best_view() override { commands_.best_view(); }
  void on_rearm() override { commands_.rearm(); }
  bool calibration(Calibration* out) override;
  void on_calibration_changed(const Calibration& in) override;
  void on_calibration_auto() override { commands_.calibrate_for_workspace(); }
  render::EditHistory history() override { return {src_.scene.undo_labels(), src_.scene.redo_labels()}; }
  void on_undo() override { commands_.undo(); }
  void on_redo() override { commands_.redo(); }
  void on_rebuild_answer(size_t item, bool rebuild) override { commands_.answer_rebuild(item, rebuild); }
  render::StatusInfo status() override;
  render::WorkshopInfo workshop() override;
  void on_station(size_t i) override { commands_.go_to_station(i); }
  void on_presenter(bool on) override { commands_.set_presenter(on); }
  void on_restore(bool restore) override;
  bool panel_hidden(const char* name) override;
  void on_item_material(size_t item, int material) override;
  bool physics(render::PhysicsUiState* out) override;
  void on_physics_changed(const render::PhysicsUiState& s) override;
  // The simulation the Physics part reads (null: none shown); it outlives the AppUi.
  void set_physics(const PhysicsRunner* physics) { physics_ = physics; }

  void set_fps(double fps) { fps_ = fps; }
  void sample_live();    // [main] once per frame: the Live plots' next samples
  void refresh_stats();  // the servo statistics the status bar shows (stats() sorts: not every frame)
  // The View section's state: depth range, projection, visual modes.
  render::ViewUiState view_{};

 private:
  // The ids the pickers offer: the profile's list when it has one, else every loaded one.
  std::vector<std::string> offered(uint32_t kind) const;
  static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

  const PhysicsRunner* physics_ = nullptr;
  AppCommands& commands_;
  UiSources src_;
  double fps_ = 0;
  // The Live plots: one sample per frame, the last HISTORY (10 s at 60 fps).
  static constexpr size_t HISTORY = 600;
  std::vector<float> force_history_, tick_history_, rate_history_;
  haptics::TickStats stats_cache_;
  std::string scheduling_cache_;
  uint64_t stalls_cache_ = 0;
};

}  // namespace sb::app
