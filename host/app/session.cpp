#include "session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <shadowbench/mode_stats.h>

#include <core/padded_struct.h>
#include <haptics/crash_guard.h>

namespace sb::app {

namespace {

// "FILE:LINE: " when a profile gave the choice: refusals name where it was.
std::string from_file(const PluginChoice& choice) { return choice.source.empty() ? "" : choice.source + ": "; }

bool apply_params(sb::IParameters* params, const PluginChoice& choice, const char* kind, std::string* error) {
  for (size_t i = 0; i < choice.params.size(); ++i) {
    const auto& [k, v] = choice.params[i];
    std::string why;
    if (!loader::set_param_text(params, k, v, &why)) {
      const std::string at = i < choice.param_sources.size() ? choice.param_sources[i] + ": " : from_file(choice);
      *error = at + kind + " '" + choice.id + "' " + why;
      return false;
    }
  }
  return true;
}

}  // namespace

Session::Session(const Options& options, const ProfileSpec& profile, loader::PluginHost& plugins,
                 loader::ServiceTable& services, core::ShadowFrameExchange& frames, SceneModel& scene,
                 SceneService& scene_service, ShadowQueryService& shadow_query, ViewCentreService& view_centre,
                 Report& report, MessageFn message)
    : options_(options), profile_(profile), plugins_(plugins), services_(services), frames_(frames), scene_(scene),
      scene_service_(scene_service), shadow_query_(shadow_query), view_centre_(view_centre), report_(report),
      message_(std::move(message)) {
  services_.set(SB_SERVICE_OBJECT_PATH, static_cast<sb::IObjectPath*>(&object_path_));
}

Session::~Session() { services_.set(SB_SERVICE_OBJECT_PATH, nullptr); }

void Session::start_servo(const haptics::ServoConfig& config) {
  servo_ = std::make_unique<haptics::ServoLoop>(frames_, config);
  view_centre_.attach(servo_.get());  // from now on every centre change reaches the ticks
}

bool Session::select_device(const PluginChoice& choice) {
  settle_parked_devices();
  if (!parked_devices_.empty()) {
    message_(SB_LOG_ERROR, "the servo loop has not let go of the previous device yet; choose '" + choice.id +
                              "' again in a moment");
    return false;
  }
  std::string error;
  auto dev = plugins_.create_device(choice.id, &error);
  if (!dev) {
    message_(SB_LOG_ERROR, from_file(choice) + "device: " + error);
    return false;
  }
  if (!apply_params(dev->get()->parameters(), choice, "device", &error)) {
    message_(SB_LOG_ERROR, error);
    return false;
  }
  SbDeviceCaps model{};
  model.struct_size = sizeof model;
  if (core::fill_padded(&model, [&](SbDeviceCaps* c) { return dev->get()->capabilities(c); }) == SB_OK &&
      (model.flags & SB_DEVICE_USES_POINTER) &&
      !services_.get(SB_SERVICE_POINTER)) {
    message_(options_.scripted() ? SB_LOG_INFO : SB_LOG_ERROR,
            "device '" + choice.id + "' needs a window and there is none");
    return false;
  }
  // --record puts a recorder between the servo loop and the first device it is asked for.
  std::unique_ptr<sb::trace::TraceRecorder> recorder;
  if (!options_.record.empty() && !recorder_) {
    const size_t capacity = options_.ticks ? size_t(*options_.ticks) + 16
                            : options_.frames ? size_t(*options_.frames) * 20 + 16
                                              : size_t(600000);  // ten minutes at 1 kHz
    recorder = std::make_unique<sb::trace::TraceRecorder>(dev->get(), choice.id, capacity);
  }
  sb::IDevice* served = recorder ? static_cast<sb::IDevice*>(recorder.get()) : dev->get();
  // The calibration it will get (below), already known to a device that traces the object.
  object_path_.set_calibration(profile_.calibration ? *profile_.calibration
                                                    : haptics::calibration_for_workspace(model, 1.1 * scene_.shadow_radius()));
  const int32_t opened = served->open();
  if (opened == SB_ERR_EXCEPTION) dev->check("open", opened);
  if (opened != SB_OK) {
    const std::string why = dev->context().last_error();
    message_(SB_LOG_ERROR, "device '" + choice.id + "' did not open" + (why.empty() ? "" : ": " + why) +
                              "; going on without a device");
    return false;
  }
  haptics::guard_device(served);  // from now until close, a crash zeroes its force
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  const int32_t caps_rc = core::fill_padded(&caps, [&](SbDeviceCaps* c) { return dev->get()->capabilities(c); });
  const bool have_caps = caps_rc == SB_OK;
  // Hand the new device to the loop first: it zeroes the old one's force and lets go.
  const int32_t handed = servo_->set_device(served);
  // Timed out: the loop took the new device but may still use the old one (parked below).
  const bool timed_out = handed == SB_ERR_STATE && servo_->requested_device() == served;
  if (const int32_t rc = handed; rc != SB_OK && !timed_out) {
    haptics::unguard_device(served);
    dev->get()->close();
    const char* bad_limits = have_caps ? haptics::device_limits_problem(caps) : nullptr;
    if (rc == SB_ERR_INVALID_ARGUMENT && bad_limits) {
      char values[96];
      std::snprintf(values, sizeof values, "max_force_n = %g N, continuous_force_n = %g N", caps.max_force_n,
                    caps.continuous_force_n);
      message_(SB_LOG_ERROR, "device plugin '" + choice.id + "' (" + dev->path() + ") declares " + values + ": " +
                                bad_limits + "; device refused, going on with the previous one");
    } else if (caps_rc == SB_ERR_SIZE || rc == SB_ERR_SIZE) {
      message_(SB_LOG_ERROR, "device plugin '" + choice.id + "' (" + dev->path() +
                                "): capabilities wrote past the SbDeviceCaps it was given; device refused, going on "
                                "with the previous one");
    } else if (rc == SB_ERR_STATE) {
      message_(SB_LOG_ERROR, "device '" + choice.id + "': the servo loop is still busy with an earlier change; "
                            "going on with the previous one");
    } else {
      message_(SB_LOG_ERROR, "device '" + choice.id + "' gave no capabilities; going on with the previous one");
    }
    return false;
  }
  if ((caps.flags & SB_DEVICE_FORCE_OUTPUT) && caps.max_force_n > servo_->force_cap_n()) {
    char line[160];
    std::snprintf(line, sizeof line, "declares a peak force of %g N; forces are capped at %g N", caps.max_force_n,
                  servo_->force_cap_n());
    message_(SB_LOG_WARN, "device '" + choice.id + "' " + line + " (the profile's haptics.max_force_n, default " +
                             std::to_string(int(haptics::DEFAULT_FORCE_CAP_N)) + " N, at most " +
                             std::to_string(int(haptics::ABSOLUTE_FORCE_CAP_N)) + " N)");
  }
  if (const char* bad_box = haptics::workspace_problem(caps); bad_box && !profile_.calibration) {
    char box[200];
    std::snprintf(box, sizeof box, "[%g, %g] x [%g, %g] x [%g, %g] m", caps.workspace_min_m[0], caps.workspace_max_m[0],
                  caps.workspace_min_m[1], caps.workspace_max_m[1], caps.workspace_min_m[2], caps.workspace_max_m[2]);
    message_(SB_LOG_WARN, "device plugin '" + choice.id + "' (" + dev->path() + ") declares the workspace " + box +
                             ": " + bad_box + "; using the default mapping (10 su/m about the origin)");
  }
  heat_reported_ = false;
  // The profile's calibration when it has one, else the workspace box mapped onto the shadow.
  const haptics::Calibration cal = profile_.calibration ? *profile_.calibration
                                   : haptics::calibration_for_workspace(caps, 1.1 * scene_.shadow_radius());
  servo_->set_calibration(cal);
  calibration_ = cal;
  report_.su_per_m = cal.su_per_m;
  for (int i = 0; i < 3; ++i) report_.centre_m[i] = cal.centre_m[i];
  if (timed_out) {
    message_(SB_LOG_WARN, "the servo loop did not take device '" + choice.id +
                             "' in time; the previous device stays open (output off) until it lets go");
    parked_devices_.push_back({std::move(device_), std::move(recorder_), served_});
  } else {
    haptics::unguard_device(served_);
    if (device_ && device_->get()) device_->get()->close();
    if (recorder_) write_recording();  // a device swap ends the recording of the old one
  }
  device_ = std::move(dev);
  if (recorder) recorder_ = std::move(recorder);
  served_ = served;
  report_.device = choice.id;
  return true;
}

bool Session::select_mode(const PluginChoice& choice) {
  std::string error;
  auto mode = plugins_.create_mode(choice.id, &error);
  if (!mode) {
    message_(SB_LOG_ERROR, from_file(choice) + "mode: " + error);
    return false;
  }
  if (!apply_params(mode->get()->parameters(), choice, "mode", &error)) {
    message_(SB_LOG_ERROR, error);
    return false;
  }
  // Never two modes active at once: the loop lets go of the old one (zero force), it is
  // deactivated, then the new one is activated and handed over (the filter is reset).
  if (mode_) {
    retire_mode(std::move(mode_));
    report_.mode.clear();
    view_centre_.reset();  // a new mode starts at the origin
  }
  if (!parked_modes_.empty()) {
    message_(SB_LOG_ERROR, "the servo loop has not let go of the previous mode yet; choose '" + choice.id +
                              "' again in a moment");
    return false;
  }
  if (!mode->check("activate", mode->get()->activate())) {
    message_(SB_LOG_ERROR, "mode '" + choice.id + "' did not activate: " + mode->context().last_error());
    return false;
  }
  if (!servo_->set_mode(mode->get(), mode->abi_minor())) {
    message_(SB_LOG_ERROR, "the servo loop did not take the new mode '" + choice.id + "' in time");
    // Timed out: the haptic thread may take it any moment, so it stays active and alive
    // until the loop has let go of it again. Refused: the loop never saw it.
    if (servo_->requested_mode() == mode->get()) retire_mode(std::move(mode));
    else mode->get()->deactivate();
    return false;
  }
  mode_ = std::move(mode);
  report_.mode = choice.id;
  return true;
}

bool Session::add_sonifier(const PluginChoice& choice) {
  std::string error;
  auto son = plugins_.create_sonifier(choice.id, &error);
  if (!son) {
    message_(SB_LOG_ERROR, from_file(choice) + "sonifier: " + error);
    return false;
  }
  if (!apply_params(son->get()->parameters(), choice, "sonifier", &error)) {
    message_(SB_LOG_ERROR, error);
    return false;
  }
  if (!son->check("activate", son->get()->activate())) {
    message_(SB_LOG_ERROR, "sonifier '" + choice.id + "' did not activate: " + son->context().last_error());
    return false;
  }
  report_.sonifiers.push_back(choice.id);
  sonifiers_.push_back(std::move(son));
  return true;
}

void Session::remove_sonifier(const std::string& id) {
  for (auto it = sonifiers_.begin(); it != sonifiers_.end(); ++it) {
    if ((*it)->id() != id) continue;
    if ((*it)->raw()) (*it)->raw()->deactivate();  // disabled or not: deactivate before destroy
    sonifiers_.erase(it);
    return;
  }
}

void Session::check_failed_plugins() {
  if (std::string where; servo_ && servo_->take_hang(&where)) {
    // The watchdog stopped every device with an emergency stop; one without is told here.
    if (device_ && device_->get()) device_->get()->set_output_enabled(0);
    message_(SB_LOG_ERROR, "the servo tick was stuck in " + where + " for " +
                              std::to_string(int64_t(servo_->hang_ms())) +
                              " ms: zero force commanded and the device's output switched off; "
                              "choose the device again to use it");
  }
  if (servo_) {
    std::string why;
    if (sb::IMode* failed = servo_->take_failed_mode(&why); failed && mode_ && mode_->get() == failed)
      mode_->disable(why);
    retire_disabled_plugins();
    settle_parked_devices();
    report_safety_notices();
  }
}

void Session::retire_disabled_plugins() {
  if (mode_ && mode_->disabled()) {
    message_(SB_LOG_ERROR, mode_->disabled_reason() + "; the force is zero until another mode is chosen");
    retire_mode(std::move(mode_));
  }
  // Sonifiers are called from main only: skipping them stops the calls; they still get
  // their deactivate before destroy.
  for (auto it = sonifiers_.begin(); it != sonifiers_.end();) {
    if (!(*it)->disabled()) {
      ++it;
      continue;
    }
    if ((*it)->raw()) (*it)->raw()->deactivate();
    it = sonifiers_.erase(it);
  }
  settle_parked_modes();
}

void Session::retire_mode(std::unique_ptr<loader::ModeInstance> mode) {
  if (!mode) return;
  const std::string id = mode->id();
  parked_modes_.push_back(std::move(mode));
  settle_parked_modes();
  if (!parked_modes_.empty())
    message_(SB_LOG_WARN, "the servo loop has not let go of mode '" + id + "' yet; it stays loaded until it has");
}

void Session::settle_parked_modes() {
  if (parked_modes_.empty()) return;
  if (servo_) {
    bool held = false;
    for (const auto& m : parked_modes_) held |= servo_->requested_mode() == m->raw();
    // Let go of it; while stopped this also applies a request left over from a timeout.
    if ((held || !servo_->running()) && !servo_->set_mode(nullptr)) return;
    if (servo_->request_pending()) return;  // the haptic thread may still use any of them
  }
  if (on_mode_gone_) on_mode_gone_();  // its open edit and grabs end before it does
  for (auto& m : parked_modes_)
    if (m->raw()) m->raw()->deactivate();
  parked_modes_.clear();  // destroyed only now, when nothing can call them
}

void Session::settle_parked_devices() {
  if (parked_devices_.empty() || (servo_ && servo_->running() && servo_->request_pending())) return;
  for (ParkedDevice& p : parked_devices_) {  // the loop holds the new device now, or is stopped
    haptics::unguard_device(p.served);
    if (p.device && p.device->get()) p.device->get()->close();
    if (p.recorder) {
      recorder_ = std::move(p.recorder);  // null meanwhile: select_device waits for this
      write_recording();
    }
  }
  parked_devices_.clear();
}

void Session::rearm_force() {
  if (!servo_) return;
  const bool was = servo_->fault_latched();
  if (!servo_->rearm()) {
    message_(SB_LOG_ERROR, "re-arm: the servo loop did not answer in time");
    return;
  }
  if (was) message_(SB_LOG_INFO, "force re-armed: it ramps in again once the mode asks for a small force");
}

void Session::report_safety_notices() {
  if (heat_reported_ || servo_->safety_counters().heat_invalid == 0) return;
  heat_reported_ = true;
  message_(SB_LOG_WARN, "device '" + (device_ ? device_->id() : std::string("?")) +
                           "' reports heat values outside 0..1 (or not a number); they count as hot: "
                           "the force limit is the device's continuous force");
}

// The servo loop dropped the device (its reads kept failing): say so and let it go.
void Session::check_failed_device() {
  std::string why;
  if (!servo_ || !servo_->take_failed_device(&why)) return;
  const std::string id = device_ ? device_->id() : "?";
  message_(SB_LOG_ERROR, "device '" + id + "' disabled: " + why +
                            "; its output is off and the force zero, and the run goes on without it");
  if (servo_->set_device(nullptr) != SB_OK) {
    // The loop has not taken the change yet: it may still hold the device, so it is closed
    // only once the loop lets go (settle_parked_devices).
    parked_devices_.push_back({std::move(device_), std::move(recorder_), served_});
  } else {
    haptics::unguard_device(served_);
    if (device_ && device_->get()) device_->get()->close();
    if (recorder_) write_recording();  // the recorder wraps the device that is going
  }
  served_ = nullptr;
  device_.reset();
}

bool Session::write_recording() {
  if (!recorder_) return true;
  std::string error;
  const bool ok = sb::trace::write_trace(options_.record, recorder_->trace(), &error);
  if (!ok) message_(SB_LOG_ERROR, error);
  else if (recorder_->dropped() > 0)
    message_(SB_LOG_WARN, options_.record + ": the recording is full; " + std::to_string(recorder_->dropped()) +
                             " ticks were not recorded");
  recorder_.reset();
  return ok;
}


bool Session::set_calibration(const haptics::Calibration& c) {
  if (!servo_ || !servo_->set_calibration(c)) return false;
  calibration_ = c;
  return true;
}

void Session::calibrate_for_workspace() {
  if (!device_ || !device_->get()) return;
  SbDeviceCaps caps{};
  caps.struct_size = sizeof caps;
  core::fill_padded(&caps, [&](SbDeviceCaps* c) { return device_->get()->capabilities(c); });
  set_calibration(haptics::calibration_for_workspace(caps, 1.1 * scene_.shadow_radius()));
}

void Session::focus_changed(bool focused) {
  if (!device_ || !device_->get()) return;
  if (!focused) {
    device_->get()->set_output_enabled(0);
  } else {
    if (mode_ && mode_->get()) servo_->set_mode(mode_->get(), mode_->abi_minor());  // re-engage: gate, then ramp
    device_->get()->set_output_enabled(1);
  }
}

void Session::sonify(double t_s) {
  const std::string mode_id = mode_ ? mode_->id() : "";
  std::vector<std::pair<SbEvent, uint64_t>> events;  // each with the id of its item, or 0
  servo_->drain_item_events([&](const SbEvent& e, uint64_t item) { events.emplace_back(e, item); });
  for (const auto& ev : scene_service_.take_item_events()) events.push_back(ev);
  // An event's name must be a static string (events.h): one that points elsewhere (the
  // mode's heap, freed memory, nowhere) would be read by the report and every sonifier.
  for (auto& [e, item] : events) {
    if (!e.name || loader::is_static_string(e.name)) continue;
    e.name = "invalid_name";
    if (!bad_name_reported_) {
      bad_name_reported_ = true;
      message_(SB_LOG_ERROR, "mode '" + mode_id + "'" + (mode_ ? " (" + mode_->path() + ")" : std::string()) +
                                " emitted an event whose name is not a static string; it is named invalid_name");
    }
  }
  std::vector<sb::ISonifierItemEvents*> with_items;  // ABI 1.1 sonifiers that take the id
  for (auto& s : sonifiers_)
    with_items.push_back(s->get() && s->abi_minor() >= 1
                             ? static_cast<sb::ISonifierItemEvents*>(s->get()->query_interface(SB_SONIFIER_ITEM_EVENTS))
                             : nullptr);
  for (const auto& [e, item] : events) {
    report_.add_event(e, mode_id, item);
    for (size_t k = 0; k < sonifiers_.size(); ++k) {
      auto& s = sonifiers_[k];
      if (!s->get()) continue;
      if (with_items[k]) s->check("on_item_event", with_items[k]->on_item_event(&e, item));
      else s->check("on_event", s->get()->on_event(&e));
    }
  }
  if (sonifiers_.empty()) return;
  const haptics::ProbeSnapshot probe = servo_->latest_probe();
  SbSonifyInput in{};
  in.struct_size = sizeof in;
  in.t_s = t_s;
  for (int i = 0; i < 3; ++i) in.position[i] = probe.position[i];
  in.depth_w = probe_depth_w(probe);
  in.depth_z = probe.position[2];
  // Orthographic w of any view lies in [-r, r]: the same depth sounds the same in every view.
  in.depth_min = -scene_radius4_;
  in.depth_max = scene_radius4_;
  in.force_n = std::sqrt(probe.force_n[0] * probe.force_n[0] + probe.force_n[1] * probe.force_n[1] +
                         probe.force_n[2] * probe.force_n[2]);
  for (auto& s : sonifiers_)
    if (s->get()) s->check("update", s->get()->update(&in));
}

double Session::probe_depth_w(const haptics::ProbeSnapshot& probe) const {
  // The frame's spatial index answers in O(log n) for any view: no per-vertex work per frame.
  const core::ShadowFrame* frame = frames_.latest();
  if (!frame) return 0;
  SbClosestPoint hit{};
  hit.struct_size = sizeof hit;
  return shadow_query_.closest_point(&frame->abi(), probe.position, 1e300, &hit) == SB_OK ? hit.w : 0.0;
}

haptics::ProbeSnapshot Session::latest_probe() const {
  return servo_ ? servo_->latest_probe() : haptics::ProbeSnapshot{};
}

bool Session::shutdown(uint64_t log_lines_dropped, const std::function<void(double)>& last_step) {
  if (servo_) {
    // Zero force, disable output, stop the loop; then close the device.
    servo_->stop();
    haptics::TickStats ts = servo_->stats();
    report_.ticks = servo_->tick_count();
    report_.servo_rate_hz = servo_->rate_hz();
    report_.tick_median_us = ts.median_us;
    report_.tick_p99_us = ts.p99_us;
    report_.tick_p999_us = ts.p999_us;
    report_.tick_max_us = ts.max_us;
    report_.force_max_n = servo_->force_max_n();
    haptics::SafetyCounters c = servo_->safety_counters();
    report_.safety_clamped = c.clamped_ticks;
    report_.safety_faults = c.faults;
    report_.safety_overruns = c.overruns;
    report_.safety_stalls = c.stalls;
    report_.safety_heat_invalid = c.heat_invalid;
    report_.safety_rearms = c.rearms;
    report_.safety_fault_latched = servo_->fault_latched();
    report_.force_cap_n = servo_->force_cap_n();
    report_.device_stalls = servo_->device_stalls();
    report_.device_jumps = servo_->device_jumps();
    report_.servo_scheduling = servo_->servo_scheduling();
    report_.log_lines_dropped = log_lines_dropped;
    report_.events_dropped = servo_->dropped_events();
    last_step(double(report_.ticks) / std::max(1.0, report_.servo_rate_hz));  // the last events
    servo_->set_mode(nullptr);
    servo_->set_device(nullptr);
    settle_parked_modes();  // stopped: nothing can call them any more
    settle_parked_devices();
  }
  // The mode's own statistics (sb.mode_stats.v1), read once it stopped ticking.
  if (mode_ && mode_->get()) {
    if (auto* ms = static_cast<sb::IModeStats*>(mode_->get()->query_interface(SB_INTERFACE_MODE_STATS))) {
      SbModeStats st{};
      st.struct_size = sizeof st;
      if (ms->get_stats(&st) == SB_OK) {
        report_.has_mode_stats = true;
        report_.contact_ticks = st.contact_ticks;
        report_.sheet_jumps = st.sheet_jumps;
        report_.local_model_faces_median = st.local_model_faces_median;
        report_.local_model_faces_max = st.local_model_faces_max;
      }
    }
  }
  if (mode_ && on_mode_gone_) on_mode_gone_();
  if (mode_ && mode_->raw()) mode_->raw()->deactivate();  // disabled or not: deactivate before destroy
  haptics::unguard_device(served_);
  served_ = nullptr;
  if (device_ && device_->get()) device_->get()->close();
  const bool recording_written = write_recording();
  for (auto& s : sonifiers_)
    if (s->raw()) s->raw()->deactivate();
  sonifiers_.clear();
  mode_.reset();
  device_.reset();
  return recording_written;
}

}  // namespace sb::app
