// The session: which device, mode and sonifiers are in use, and the servo loop that runs
// them. Selecting, swapping and retiring plugins all happen here, so the force-safety
// rules live in one place: a plugin leaves the loop before it is destroyed, a mode or
// device the loop may still use is parked until it lets go, and shutdown zeroes force,
// disables output, stops the loop and only then closes the device.
// Thread: main only; the servo loop it owns runs the haptic thread.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <core/shadow_frame.h>
#include <haptics/calibration.h>
#include <haptics/servo_loop.h>
#include <loader/instances.h>
#include <trace.h>

#include "cli.h"
#include "report.h"
#include "scene_model.h"
#include "shadow_query_service.h"
#include "object_path_service.h"
#include "view_centre_service.h"
#include "workshop_files.h"

namespace sb::app {

class Session {
 public:
  // To stderr, the UI and the report.
  using MessageFn = std::function<void(int level, const std::string& text)>;

  Session(const Options& options, const ProfileSpec& profile, loader::PluginHost& plugins,
          loader::ServiceTable& services, core::ShadowFrameExchange& frames, SceneModel& scene,
          SceneService& scene_service, ShadowQueryService& shadow_query, ViewCentreService& view_centre,
          Report& report, MessageFn message);
  ~Session();  // withdraws the services it registered
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // [main] Creates the servo loop; from now on every view-centre change reaches the ticks.
  void start_servo(const haptics::ServoConfig& config);
  haptics::ServoLoop* servo() { return servo_.get(); }
  const haptics::ServoLoop* servo() const { return servo_.get(); }

  // [main] Each returns false with a message already given; the previous choice stays.
  // [main] Called when a mode goes, before its deactivate (when no tick can call it any
  // more): the app cancels the mode's open edit transaction and grabs there.
  void set_on_mode_gone(std::function<void()> fn) { on_mode_gone_ = std::move(fn); }
  bool select_device(const PluginChoice& choice);
  bool select_mode(const PluginChoice& choice);
  bool add_sonifier(const PluginChoice& choice);
  void remove_sonifier(const std::string& id);

  // [main] Once per step: a failed mode leaves the loop, disabled plugins are retired,
  // parked devices are closed once the loop let go, nonsense heat values are reported.
  void check_failed_plugins();
  // The servo loop dropped the device (its reads kept failing): say so and let it go.
  void check_failed_device();
  // A disabled mode leaves the servo loop (zero force from the next tick), is deactivated
  // and destroyed; a disabled sonifier is deactivated and destroyed.
  void retire_disabled_plugins();
  // Events of the step -> sonifiers and the report; then the sonifiers' continuous values.
  void sonify(double t_s);
  // The window lost or regained focus: output off, or re-engage (gate, then ramp) and on.
  void focus_changed(bool focused);
  void rearm_force();  // the user re-arms a latched safety fault
  // A calibration the loop took becomes the session's; false when it did not take it.
  bool set_calibration(const haptics::Calibration& c);
  void calibrate_for_workspace();  // the device's workspace box mapped onto the shadow
  // The ordered shutdown (zero force, disable output, stop the loop, close the device),
  // with the report's servo and mode statistics. last_step(t_s) handles the last events
  // once the loop stopped, before the plugins go. Returns false when --record failed.
  bool shutdown(uint64_t log_lines_dropped, const std::function<void(double t_s)>& last_step);

  // The 4D depth w of the scene point nearest the probe's shadow position (0 when empty).
  double probe_depth_w(const haptics::ProbeSnapshot& probe) const;
  haptics::ProbeSnapshot latest_probe() const;
  // Orthographic w of any view lies in [-r, r]: the sonifiers' depth range.
  void set_scene_radius4(double r) { scene_radius4_ = r; }

  loader::ModeInstance* mode() const { return mode_.get(); }
  loader::DeviceInstance* device() const { return device_.get(); }
  const std::vector<std::unique_ptr<loader::SonifierInstance>>& sonifiers() const { return sonifiers_; }
  const haptics::Calibration& calibration() const { return calibration_; }

 private:
  // Parks a mode the loop was given, then settles: it is deactivated and destroyed only
  // once the servo loop can no longer call it (ServoLoop::set_mode's contract).
  void retire_mode(std::unique_ptr<loader::ModeInstance> mode);
  void settle_parked_modes();
  // Closes the devices parked by a timed-out set_device once the loop has let go of them.
  void settle_parked_devices();
  void report_safety_notices();  // once per device: nonsense heat values
  bool write_recording();

  const Options& options_;
  const ProfileSpec& profile_;
  loader::PluginHost& plugins_;
  loader::ServiceTable& services_;
  core::ShadowFrameExchange& frames_;
  SceneModel& scene_;
  SceneService& scene_service_;
  ShadowQueryService& shadow_query_;
  ViewCentreService& view_centre_;
  ObjectPathService object_path_{scene_, view_centre_};  // sb.object_path.v1, for scripted hands
  Report& report_;
  MessageFn message_;

  std::unique_ptr<haptics::ServoLoop> servo_;
  std::unique_ptr<loader::DeviceInstance> device_;
  std::unique_ptr<sb::trace::TraceRecorder> recorder_;  // --record: sits between the loop and device_
  std::unique_ptr<loader::ModeInstance> mode_;
  // Modes handed to the loop whose hand-over has not finished: active and alive until it has.
  std::vector<std::unique_ptr<loader::ModeInstance>> parked_modes_;
  // Devices the loop may still use after a timed-out set_device: open, guarded, alive.
  struct ParkedDevice {
    std::unique_ptr<loader::DeviceInstance> device;
    std::unique_ptr<sb::trace::TraceRecorder> recorder;  // its --record wrapper, if any
    sb::IDevice* served = nullptr;                       // what the loop and the guard held
  };
  std::vector<ParkedDevice> parked_devices_;
  sb::IDevice* served_ = nullptr;  // what the loop and the crash guard hold: recorder_ or device_
  bool heat_reported_ = false;     // the current device's nonsense heat was reported
  bool bad_name_reported_ = false;  // an event name that was no static string was reported
  std::vector<std::unique_ptr<loader::SonifierInstance>> sonifiers_;
  std::function<void()> on_mode_gone_;
  haptics::Calibration calibration_;  // in use for the current device
  double scene_radius4_ = 1.0;
};

}  // namespace sb::app
