// The application's workshop part: the profile chooser, stations, autosave and restore,
// session recording and replay, and lead/follow between stations. Each runs on the main
// thread between frames (before_frame); none touches the servo loop's tick.
// Index
// [SECTION] chooser and stations
// [SECTION] autosave, recording, lead and follow: set-up
// [SECTION] before each frame
// [SECTION] the end
#include "app.h"

#include "commands.h"
#include "frame_loop.h"
#include "json_text.h"
#include "profile_chooser.h"
#include "session.h"
#include "station_link.h"
#include "stop_signals.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include <render/renderer.h>
#include <render/window.h>

namespace sb::app {
namespace fs = std::filesystem;
using nlohmann::json;

// [SECTION] chooser and stations

int Application::list_profiles_command() {
  const auto entries = list_profiles(assets_dir() + "/profiles");
  if (options_.json) {
    json arr = json::array();
    for (const ProfileEntry& e : entries) {
      json one{{"file", e.path}, {"title", e.title()}, {"ok", e.profile.has_value()}, {"error", e.error}};
      if (e.profile) {
        one["leader_notes"] = e.profile->leader_notes;
        json st = json::array();
        for (const StationSpec& s : e.profile->stations) st.push_back({{"title", s.title}, {"scene", s.scene}});
        one["stations"] = st;
      }
      arr.push_back(one);
    }
    std::printf("%s\n", json_text(json{{"profiles", arr}}, 2).c_str());
    return 0;
  }
  for (const ProfileEntry& e : entries) {
    if (e.profile)
      std::printf("%-24s %s (%zu stations)\n", fs::path(e.path).filename().c_str(), e.title().c_str(), e.profile->stations.size());
    else
      std::printf("%-24s cannot be opened: %s\n", fs::path(e.path).filename().c_str(), e.error.c_str());
  }
  return 0;
}

bool Application::choose_profile() {
  // Only an interactive start without a profile, with a display, offers the chooser.
  if (!options_.profile.empty() || options_.headless || options_.scripted() || options_.info ||
      !options_.export_format.empty() || options_.list_plugins || !options_.describe.empty() ||
      !options_.follow.empty())
    return true;
  std::vector<ProfileEntry> entries = list_profiles(assets_dir() + "/profiles");
  size_t usable = 0;
  for (const ProfileEntry& e : entries) usable += e.profile.has_value();
  if (usable <= 1) return true;  // nothing to choose: the default workshop
  // The thumbnails need every listed profile's plugins: scan their folders too.
  for (const ProfileEntry& e : entries)
    if (e.profile)
      for (const std::string& d : e.profile->plugin_dirs) options_.plugin_dirs.push_back(d);
  scan_plugins();
  log_.drain([](const loader::LogLine&) {});
  if (!frame_loop_->open_window({*commands_, registry_, profile_, ui_messages_, log_, &workshop_})) {
    frame_loop_->close_window();
    chooser_scanned_ = true;
    return true;  // no display: the run goes on (and says so) as without the chooser
  }
  // Each thumbnail is the profile's first scene rendered now, so it shows what opens.
  std::vector<Thumbnail> thumbs;
  for (const ProfileEntry& e : entries) {
    Thumbnail t;
    std::string error;
    if (e.profile && !e.profile->scene.empty() && !stop_requested()) {
      if (auto scene = read_scene(e.profile->scene, &error)) {
        core::View4 v;
        if (scene->rotation) v.rotation = from_row_major(scene->rotation->data());
        if (!scene->view.empty())
          if (auto r = core::parse_view(scene->view, &error)) v.rotation = *r * v.rotation;
        scene_.set_view(v);
        scene_.add_items(*plugins_, scene->items, [](size_t, const std::string&) {}, stop_requested);
        frame_loop_->render_options() = scene->render ? *scene->render : e.profile->render.value_or(render::RenderOptions{});
        frame_loop_->scene_replaced();
        t.width = 200;
        t.height = 150;
        t.rgba = frame_loop_->render_offscreen(t.width, t.height);
        scene_.remove_all_items();
      }
    }
    thumbs.push_back(std::move(t));
  }
  frame_loop_->render_options() = render::RenderOptions{};
  const auto picked = run_profile_chooser(*frame_loop_->window(), entries, thumbs, stop_requested);
  frame_loop_->close_window();
  chooser_scanned_ = true;
  if (!picked) return false;  // the chooser window was closed: the user left
  options_.profile = entries[*picked].path;
  return true;
}

bool Application::go_to_station(size_t i) {
  if (!options_.follow.empty() && !replay_) {
    message(SB_LOG_WARN, "this station follows its leader: the leader steps the stations");
    return false;
  }
  if (i >= profile_.stations.size()) {
    message(SB_LOG_WARN, "there is no station " + std::to_string(i + 1) + " (the profile has " +
                             std::to_string(profile_.stations.size()) + ")");
    return false;
  }
  const StationSpec& st = profile_.stations[i];
  std::string error;
  auto scene = read_scene(st.scene, &error);
  if (!scene) {
    message(SB_LOG_ERROR, "station " + std::to_string(i + 1) + ": " + error);
    return false;
  }
  if (!replace_scene(*scene, st.scene)) return false;
  workshop_.station = i;
  const std::optional<PluginChoice>& mode = st.mode ? st.mode : profile_.mode;
  if (mode && (!session_->mode() || session_->mode()->id() != mode->id)) session_->select_mode(*mode);
  message(SB_LOG_INFO, "station " + std::to_string(i + 1) + ": " + st.title);
  return true;
}

bool Application::replace_scene(const SceneSpec& scene, const std::string& source) {
  scene_.remove_all_items();
  view_centre_.reset();
  const bool ok = install_scene(scene, source, false);
  frame_loop_->scene_replaced();
  return ok;
}

bool Application::prepare_workshop() {
  if (options_.station > 0) {
    if (options_.station > profile_.stations.size()) {
      message(SB_LOG_ERROR, "--station " + std::to_string(options_.station) + ": the profile has " +
                                std::to_string(profile_.stations.size()) + " stations");
      return false;
    }
    workshop_.station = size_t(options_.station - 1);
    if (options_.scene.empty() && options_.objects.empty()) options_.scene = profile_.stations[workshop_.station].scene;
  }
  // Autosave: every interactive session, a scripted one when --autosave asks.
  autosave_period_s_ = options_.autosave_s.value_or(options_.scripted() ? 0.0 : 30.0);
  const bool inspecting = options_.info || !options_.export_format.empty();
  if (!inspecting && (autosave_period_s_ > 0 || options_.restore)) {
    autosave_ = std::make_unique<Autosave>(options_.state_dir.empty() ? default_state_dir() : options_.state_dir);
    crashed_ = autosave_->find_crashed();
    if (crashed_ && options_.restore) {
      options_.scene = crashed_->autosave;  // an autosave is a scene file
      options_.objects.clear();
      options_.view.clear();
      message(SB_LOG_INFO, "restoring the scene autosaved by a session that did not shut down: " + crashed_->autosave);
    } else if (options_.restore) {
      message(SB_LOG_WARN, "--restore: no session in " + autosave_->dir() + " ended without shutting down");
    } else if (crashed_) {
      char when[64];
      const std::time_t t = std::time_t(crashed_->saved_at);
      std::strftime(when, sizeof when, "%Y-%m-%d %H:%M", std::localtime(&t));
      workshop_.restore_offer = std::string("The last session did not shut down cleanly. Its scene was autosaved at ") +
                                when + ". Restore it?";
      workshop_.answer_restore = [this](bool restore) {
        if (!crashed_) return;
        std::string error;
        if (restore) {
          auto scene = read_scene(crashed_->autosave, &error);
          if (!scene) message(SB_LOG_ERROR, error);
          else if (replace_scene(*scene, crashed_->autosave)) message(SB_LOG_INFO, "the autosaved scene is back");
          autosave_->save(0, scene_to_json(current_scene_spec(autosave_->path(), &error)), &error);  // ours now, before the old one goes
        }
        Autosave::forget_crashed(*crashed_);
        crashed_.reset();
      };
    }
  }
  if (!options_.replay_session.empty()) {
    std::string error;
    replay_ = read_session(options_.replay_session, &error);
    if (!replay_) {
      message(SB_LOG_ERROR, error);
      return false;
    }
    // The recording says what the session used, unless the command line says otherwise.
    if (replay_->scene) options_.view.clear();
    if (!options_.mode && replay_->mode) options_.mode = replay_->mode;
    if (!options_.device && !replay_->trace.empty())
      options_.device = PluginChoice{"replay", {{"file", replay_->trace}}};
    else if (!options_.device && replay_->device)
      options_.device = replay_->device;
    if (options_.sonifiers.empty() && replay_->sonifiers) {
      options_.sonifiers = *replay_->sonifiers;
      if (options_.sonifiers.empty()) options_.no_sonifiers = true;
    }
    if (replay_->servo_rate_hz) options_.servo_rate_hz = *replay_->servo_rate_hz;
    if (replay_->size && !options_.size_given) {
      options_.width = replay_->size->first;
      options_.height = replay_->size->second;
    }
  }
  if (!options_.record_session.empty() && options_.record.empty()) options_.record = options_.record_session + ".trace";
  return true;
}

// [SECTION] autosave, recording, lead and follow: set-up

namespace {

json choice_json(const PluginChoice& c) {
  json params = json::object();
  for (const auto& [k, v] : c.params) params[k] = v;
  return {{"id", c.id}, {"params", params}};
}

PluginChoice current_choice(const std::string& id, sb::IParameters* params) {
  PluginChoice c{id, {}};
  for (const loader::ParamValue& v : loader::read_params(params)) c.params.emplace_back(v.id, loader::format_param(v, params));
  return c;
}

std::array<double, 7> camera_numbers(const render::Camera3& c) {
  return {c.target.x, c.target.y, c.target.z, c.yaw_rad, c.pitch_rad, c.distance, c.fov_y_rad};
}

render::Camera3 camera_of(const std::array<double, 7>& n) {
  render::Camera3 c;
  c.target = glm::dvec3(n[0], n[1], n[2]);
  c.yaw_rad = n[3];
  c.pitch_rad = n[4];
  c.distance = n[5];
  c.fov_y_rad = n[6];
  return c;
}

}  // namespace

bool Application::start_workshop_services() {
  std::string error;
  if (autosave_ && autosave_period_s_ > 0 && !autosave_->begin(&error)) {
    message(SB_LOG_WARN, error + "; no autosave this session");
    autosave_period_s_ = 0;
  }
  if (crashed_ && options_.restore) {  // restored: saved again as ours, then the old files go
    if (autosave_period_s_ > 0) autosave_->save(0, scene_to_json(current_scene_spec(autosave_->path(), &error)), &error);
    Autosave::forget_crashed(*crashed_);
    crashed_.reset();
  }
  if (!options_.record_session.empty()) {
    json header{{"shadowbench_session", 1},
                {"scene", json::parse(scene_to_json(current_scene_spec()))},
                {"servo_rate_hz", session_->servo() ? session_->servo()->rate_hz() : options_.servo_rate_hz},
                {"trace", fs::path(options_.record).filename().string()},
                {"size", {options_.width, options_.height}}};
    if (auto* m = session_->mode(); m && m->get()) header["mode"] = choice_json(current_choice(m->id(), m->get()->parameters()));
    if (auto* d = session_->device(); d && d->get()) header["device"] = choice_json(current_choice(d->id(), d->get()->parameters()));
    json sons = json::array();
    for (auto& son : session_->sonifiers())
      if (son->get()) sons.push_back(choice_json(current_choice(son->id(), son->get()->parameters())));
    header["sonifiers"] = sons;
    session_recorder_ = std::make_unique<SessionRecorder>();
    if (!session_recorder_->open(options_.record_session, header, &error)) {
      message(SB_LOG_ERROR, error);
      return false;
    }
  }
  const std::string address = !options_.lead.empty() ? options_.lead : options_.follow;
  if (!address.empty()) {
    link_ = StationLink::open(address, options_.room, options_.lead.empty() ? StationLink::Role::Follow
                                                                            : StationLink::Role::Lead, &error);
    if (!link_) {
      message(SB_LOG_ERROR, (options_.lead.empty() ? "--follow: " : "--lead: ") + error);
      return false;
    }
    if (!options_.lead.empty()) link_->publish("profile", profile_to_json(profile_));
  }
  commands_->on_presenter = [this](bool on) {
    frame_loop_->set_presenter(on);
    workshop_.presenter_on = frame_loop_->presenter_on();
  };
  workshop_.presenter_available = frame_loop_->window() != nullptr;
  if (options_.presenter) commands_->set_presenter(true);  // a headless run without a window says so and goes on
  commands_->on_command = [this](const json& c) {
    if (session_recorder_) session_recorder_->command(c);
  };
  return true;
}

// [SECTION] before each frame

std::optional<uint64_t> Application::replay_ticks(uint64_t frame) const {
  if (!replay_) return std::nullopt;
  for (size_t k = replay_next_; k < replay_->frames.size(); ++k) {
    if (replay_->frames[k].frame > frame) break;
    if (replay_->frames[k].frame == frame) return replay_->frames[k].ticks;
  }
  return std::nullopt;
}

uint64_t Application::replay_frames() const {
  return replay_ && !replay_->frames.empty() ? replay_->frames.back().frame + 1 : 0;
}

void Application::wait_for_leader() {
  // A scripted follower starts from the leader's state, not its own: up to 5 s for the
  // broker's retained messages (an interactive one simply applies them when they come).
  if (!link_ || options_.follow.empty()) return;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (link_->received() == 0 && std::chrono::steady_clock::now() < until && !stop_requested())
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (link_->received() == 0) message(SB_LOG_WARN, "--follow: nothing from a leader within 5 s; going on alone");
  else std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the rest of the retained set
}

void Application::before_frame(uint64_t frame, uint64_t ticks, double) {
  render::Renderer* renderer = frame_loop_->renderer();
  workshop_.presenter_on = frame_loop_->presenter_on();  // its own close button may have closed it
  // Replay: the frame's commands, then its view, camera and visual modes.
  while (replay_ && replay_next_ < replay_->frames.size() && replay_->frames[replay_next_].frame <= frame) {
    const SessionFrame& f = replay_->frames[replay_next_++];
    for (const json& c : f.commands) {
      std::string error;
      if (!apply_command(*commands_, c, &error)) message(SB_LOG_WARN, f.source + ": " + error);
    }
    if (f.rotation) scene_.set_rotation(from_row_major(f.rotation->data()));
    if (f.camera && renderer) renderer->set_camera(camera_of(*f.camera));
    if (f.render) {
      render::RenderOptions o;
      std::string why, ptr;
      if (render::render_options_from_json(*f.render, &o, &why, &ptr)) {
        frame_loop_->render_options() = o;
        if (frame_loop_->ui()) frame_loop_->ui()->view_.render = o;
      } else {
        message(SB_LOG_WARN, f.source + ": render" + ptr + ": " + why);
      }
    }
  }
  // Follow: the leader's latest profile, scene, station and view, in that order.
  if (link_ && !options_.follow.empty()) {
    std::optional<std::string> profile, scene, station, view;
    for (StationLink::Message& m : link_->take()) {
      if (m.what == "profile") profile = std::move(m.payload);
      else if (m.what == "scene") scene = std::move(m.payload);
      else if (m.what == "station") station = std::move(m.payload);
      else if (m.what == "view") view = std::move(m.payload);
    }
    std::string error;
    if (profile) {
      // The leader's workshop text and stations; this station keeps its own device and plugins.
      if (auto p = parse_profile_text(*profile, "the leader's profile", &error)) {
        profile_.title = p->title.empty() ? p->name : p->title;
        profile_.leader_notes = p->leader_notes;
        profile_.hide_panels = p->hide_panels;
        profile_.stations.clear();
        for (const StationSpec& s : p->stations) profile_.stations.push_back({s.title, s.text, "", s.mode});
      } else {
        // A station scene the leader has and we do not: keep the text, drop the check.
        auto j = json::parse(*profile, nullptr, false);
        // Text fields only, each checked: a hostile message changes nothing else.
        auto text = [](const json& o, const char* key) {
          return o.is_object() && o.contains(key) && o[key].is_string() ? o[key].get<std::string>() : std::string();
        };
        if (j.is_object()) {
          profile_.title = text(j, "title").empty() ? text(j, "name") : text(j, "title");
          profile_.leader_notes = text(j, "leader_notes");
          profile_.stations.clear();
          if (j.contains("stations") && j["stations"].is_array())
            for (const json& s : j["stations"])
              if (s.is_object() && profile_.stations.size() < PROFILE_MAX_STATIONS)
                profile_.stations.push_back({text(s, "title"), text(s, "text"), "", std::nullopt});
        }
      }
    }
    if (scene && *scene != follow_last_scene_) {
      follow_last_scene_ = *scene;
      if (auto s = parse_scene_text(*scene, "the leader's scene", &error)) replace_scene(*s, "the leader's scene");
      else message(SB_LOG_WARN, error);
    }
    if (station) {
      auto j = json::parse(*station, nullptr, false);
      if (j.is_object() && j.contains("index") && j["index"].is_number_unsigned()) workshop_.station = j["index"].get<size_t>();
    }
    if (view) {
      auto j = json::parse(*view, nullptr, false);
      std::array<double, 16> r{};
      std::array<double, 7> c{};
      bool ok = j.is_object() && j.contains("rotation") && j["rotation"].is_array() && j["rotation"].size() == 16;
      for (size_t k = 0; ok && k < 16; ++k) ok = j["rotation"][k].is_number() && std::isfinite(r[k] = j["rotation"][k].get<double>());
      // A leader's matrix that is not a rotation, or a camera that shows nothing, is
      // refused: the follower keeps its own, and says so when the refusal is new.
      std::string refused;
      if (ok) {
        if (const std::string why = rotation_problem(r); why.empty()) scene_.set_rotation(from_row_major(r.data()));
        else refused = "rotation: " + why;
      }
      bool cam = j.is_object() && j.contains("camera") && j["camera"].is_array() && j["camera"].size() == 7;
      for (size_t k = 0; cam && k < 7; ++k) cam = j["camera"][k].is_number() && std::isfinite(c[k] = j["camera"][k].get<double>());
      if (cam) {
        if (const std::string why = camera_problem(c); why.empty()) {
          if (renderer) renderer->set_camera(camera_of(c));
        } else {
          refused += (refused.empty() ? "camera: " : "; camera: ") + why;
        }
      }
      if (!refused.empty() && refused != follow_last_refusal_)
        message(SB_LOG_WARN, "the leader's view is refused (" + refused + "); this station keeps its own");
      follow_last_refusal_ = refused;
    }
  }
  std::array<double, 16> rotation{};
  to_row_major(scene_.view().rotation, rotation.data());
  const std::array<double, 7> camera = renderer ? camera_numbers(renderer->camera()) : std::array<double, 7>{};
  if (session_recorder_)
    session_recorder_->frame(frame, ticks, rotation, camera, render::render_options_to_json(frame_loop_->render_options()));
  publish_lead_state();
  // Autosave (wall clock: a scripted run's servo time may race ahead).
  if (autosave_ && autosave_period_s_ > 0) {
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    if (autosave_->due(now, autosave_period_s_)) {
      std::string error;
      const std::string scene = scene_to_json(current_scene_spec(autosave_->path(), &error));
      if (!error.empty()) message(SB_LOG_WARN, "autosave: " + error);
      if (!autosave_->save(now, scene, &error)) message(SB_LOG_WARN, "autosave: " + error);
    }
  }
}

void Application::publish_lead_state() {
  // What changed since the last frame, as retained messages. Each message is built only
  // when what it depends on changed (LeadKey), and sent only when its text did.
  if (!link_ || options_.lead.empty()) return;
  render::Renderer* renderer = frame_loop_->renderer();
  LeadKey key;
  key.geometry = scene_.geometry_generation();
  key.params = scene_.params_generation();
  key.render = frame_loop_->render_options();
  key.station = workshop_.station;
  to_row_major(scene_.view().rotation, key.rotation.data());
  if (renderer) key.camera = camera_numbers(renderer->camera());
  const bool first = !lead_key_;
  if (first || key.geometry != lead_key_->geometry || key.params != lead_key_->params ||
      !(key.render == lead_key_->render)) {
    const std::string scene = scene_to_json(current_scene_spec());
    // The scene's view part changes with every turn; the view message carries that.
    json items = json::parse(scene)["items"];
    const std::string scene_key = json_text(items) + json_text(render::render_options_to_json(key.render));
    if (scene_key != lead_last_scene_) {
      lead_last_scene_ = scene_key;
      link_->publish("scene", scene);
    }
  }
  if (first || key.station != lead_key_->station) {
    const std::string station = json_text(json{{"index", workshop_.station}});
    if (station != lead_last_station_) {
      lead_last_station_ = station;
      link_->publish("station", station);
    }
  }
  if (first || key.rotation != lead_key_->rotation || key.camera != lead_key_->camera) {
    json v{{"rotation", key.rotation}};
    if (renderer) v["camera"] = key.camera;
    const std::string view = json_text(v);
    if (view != lead_last_view_) {
      lead_last_view_ = view;
      link_->publish("view", view);
    }
  }
  lead_key_ = std::move(key);
}

// [SECTION] the end

void Application::finish_workshop() {
  std::string error;
  if (session_recorder_ && !session_recorder_->close(&error)) {
    message(SB_LOG_ERROR, error);
    workshop_ok_ = false;
  }
  session_recorder_.reset();
  link_.reset();
  if (autosave_) autosave_->finish();  // a clean end: nothing to offer back
}

}  // namespace sb::app
