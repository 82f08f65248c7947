// A scripted run of a mode in-process, along the host's own data path: the simulated
// device plugin following a path file (buttons included), the servo loop in lockstep
// (calibration, the mode's tick, the safety filter), and every 1/60 s of servo time the
// grab channel applied and the mode's frame called with the probe, as the host's scripted
// run does. The scene and its scene-editing service are the host's, so a test reads back
// what the mode did: the items, their knot types, the undo history.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <core/so4.h>
#include <haptics/calibration.h>
#include <haptics/servo_loop.h>
#include <scene_edit_service.h>
#include <workshop_files.h>

#include "scene_harness.h"

namespace sb::modes_test {

struct ScriptedModeRig : app::SceneHarness {
  std::vector<std::string> refusals;
  app::SceneEditService edit{scene, [this](const std::string& l) { refusals.push_back(l); }};
  std::unique_ptr<loader::DeviceInstance> device;
  std::unique_ptr<loader::ModeInstance> mode;
  std::unique_ptr<haptics::ServoLoop> servo;
  double t_s = 0;
  // Called each control step after the grab channel (a host part that steps with the
  // run, e.g. the simulation), with the servo time so far.
  std::function<void(double)> on_control_step;
  static constexpr double kSuPerM = 20.0;  // the path's metres to shadow units: 0.1 m = 2 su
  // Set before start: calibrate as the host does without a profile (the device's
  // workspace onto 1.1 x the scene's shadow radius), so that a path written for the
  // program's scripted runs drives the test the same way.
  bool host_calibration = false;
  double su_per_m = kSuPerM;  // the calibration in use

  ScriptedModeRig() { services.set(SB_SERVICE_SCENE_EDIT, static_cast<sb::ISceneEdit*>(&edit)); }
  ~ScriptedModeRig() {
    if (servo) servo->stop();
    if (mode && mode->raw()) mode->raw()->deactivate();
    if (device && device->get()) device->get()->close();
  }

  // Adds an object item ("knot", {{"name", "5_2"}}).
  void add(const std::string& object, std::vector<std::pair<std::string, std::string>> params) {
    std::string error;
    ASSERT_TRUE(scene.add_item(host, {object, std::move(params)}, &error)) << error;
  }

  // Loads a scene file as the program does: its view (plane angles on its rotation) and
  // its items, every one of which must load.
  void load_scene(const std::string& file) {
    std::string error;
    const std::optional<app::SceneSpec> spec = app::read_scene(file, &error);
    ASSERT_TRUE(spec) << error;
    core::View4 view;
    view.projection = spec->projection == "perspective" ? core::Projection::Perspective : core::Projection::Orthographic;
    view.eye_distance = spec->eye_distance;
    if (spec->rotation) view.rotation = app::from_row_major(spec->rotation->data());
    if (!spec->view.empty()) {
      const auto r = core::parse_view(spec->view, &error);
      ASSERT_TRUE(r) << file << ": view: " << error;
      view.rotation = *r * view.rotation;
    }
    scene.set_view(view);
    std::vector<std::string> failures;
    scene.add_items(host, spec->items, [&](size_t i, const std::string& m) { failures.push_back(std::to_string(i) + ": " + m); });
    ASSERT_TRUE(failures.empty()) << failures.front();
  }

  // Device metres for a shadow point (the calibration's inverse), for writing paths.
  static double to_m(double su) { return su / kSuPerM; }

  // Starts the simulated device on path_file and mode with its k=v parameters.
  void start(const std::string& mode_id, const std::vector<std::pair<std::string, std::string>>& mode_params,
             const std::string& path_file) {
    std::string error;
    device = host.create_device("simulated", &error);
    ASSERT_TRUE(device) << error;
    ASSERT_TRUE(loader::set_param_text(device->get()->parameters(), "path", path_file, &error)) << error;
    ASSERT_EQ(device->get()->open(), SB_OK) << "the path file did not open";
    mode = host.create_mode(mode_id, &error);
    ASSERT_TRUE(mode) << error;
    for (const auto& [k, v] : mode_params)
      ASSERT_TRUE(loader::set_param_text(mode->get()->parameters(), k, v, &error)) << error;
    ASSERT_EQ(mode->get()->activate(), SB_OK);
    servo = std::make_unique<haptics::ServoLoop>(frames);
    haptics::Calibration cal;
    cal.su_per_m = kSuPerM;
    if (host_calibration) {
      SbDeviceCaps caps{};
      caps.struct_size = sizeof caps;
      ASSERT_EQ(device->get()->capabilities(&caps), SB_OK);
      cal = haptics::calibration_for_workspace(caps, 1.1 * scene.shadow_radius());
    }
    su_per_m = cal.su_per_m;
    ASSERT_TRUE(servo->set_calibration(cal));
    ASSERT_EQ(servo->set_device(device->get()), SB_OK);
    ASSERT_TRUE(servo->set_mode(mode->get(), mode->abi_minor()));
    ASSERT_EQ(servo->start(haptics::RunKind::Lockstep), SB_OK);
  }

  // Runs seconds of servo time in steps of 1/60 s, each followed by a control step and a
  // mode frame (as Application::run_scripted).
  void run(double seconds) {
    const uint64_t per_frame = 17;  // 1 kHz servo, 60 frames a second (rounded as the host)
    const uint64_t frames_n = uint64_t(seconds * 1000.0 / per_frame) + 1;
    for (uint64_t f = 0; f < frames_n; ++f) {
      ASSERT_EQ(servo->run_ticks(per_frame), SB_OK);
      t_s += per_frame / 1000.0;
      edit.apply_grabs();
      if (on_control_step) on_control_step(t_s);
      SbFrameInput in{};
      in.struct_size = sizeof in;
      in.t_s = t_s;
      in.view = &frames.latest()->abi_for_minor(mode->abi_minor());
      SbProbe probe{};
      const haptics::ProbeSnapshot snap = servo->latest_probe();
      if (snap.valid) {
        probe.struct_size = sizeof probe;
        probe.t_s = snap.t_s;
        for (int i = 0; i < 3; ++i) probe.position[i] = snap.position[i], probe.velocity[i] = snap.velocity[i];
        probe.buttons = snap.buttons;
        probe.su_per_m = su_per_m;
        in.probe = &probe;
      }
      ASSERT_EQ(mode->get()->frame(&in), SB_OK);
    }
  }

  // The curves of the scene (object space, #V by 3), in item order.
  std::vector<std::vector<double>> curves() const {
    std::vector<std::vector<double>> out;
    for (const app::SceneItem& it : scene.items())
      for (const auto& c : it.curves) {
        std::vector<double> p;
        for (const auto& q : c->positions) p.insert(p.end(), {q.x, q.y, q.z});
        out.push_back(std::move(p));
      }
    return out;
  }
};

}  // namespace sb::modes_test
