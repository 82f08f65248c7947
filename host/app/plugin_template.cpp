#include "plugin_template.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace sb::app {
namespace fs = std::filesystem;

namespace {

void replace_all(std::string* s, const std::string& key, const std::string& value) {
  for (size_t at = s->find(key); at != std::string::npos; at = s->find(key, at + value.size()))
    s->replace(at, key.size(), value);
}

// Each template is a whole plugin that passes --validate-plugin: the parts an author
// replaces are marked "Your ...".
const char* object_source() {
  return R"(// @NAME@: an object plugin. Your geometry goes in build(): here a circle in R^3.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

namespace {

class Plugin final : public sb::IObject {
 public:
  explicit Plugin(sb::IHost* host)
      : host_(host),
        params_({sb::param_double("radius", "Radius", 0.1, 10.0, 1.0, "su", SB_PARAM_REBUILD),
                 sb::param_int("points", "Points", 8, 4096, 128, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "build", [&] {
      const double r = params_.value(0);
      const int n = int(params_.value(1));
      std::vector<double> xyz;
      for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * i / n;
        xyz.insert(xyz.end(), {r * std::cos(t), r * std::sin(t), 0.0});
      }
      SbCurve c{};
      c.struct_size = sizeof c;
      c.name = "circle";
      c.dim = 3;
      c.point_count = uint32_t(n);
      c.positions = xyz.data();
      c.closed = 1;
      return sink->add_curve(&c);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "@NAME@", "@NAME@", "0.1.0", "A circle to start from.",
                  sb::create_instance<Plugin>);
)";
}

const char* mode_source() {
  return R"(// @NAME@: a mode plugin. Your force goes in tick(): here the inside of a ball of
// radius r around the shadow origin is a spring wall. tick runs on the haptic thread: no
// allocation, no locks, no waiting, no I/O.
#include <cmath>
#include <cstring>

#include <shadowbench/shadowbench.h>

namespace {

class Plugin final : public sb::IMode {
 public:
  explicit Plugin(sb::IHost* host)
      : params_({sb::param_double("radius", "Ball radius", 0.05, 10.0, 0.5, "su"),
                 sb::param_double("stiffness", "Stiffness", 0.0, 2000.0, 200.0, "N/m")}) {
    (void)host;
  }

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}

  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    if (!in || !out) return SB_ERR_INVALID_ARGUMENT;
    const double* p = in->probe.position;
    const double d = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    const double r = params_.value(0), k = params_.value(1);
    if (d < r && d > 1e-9 && in->probe.su_per_m > 0) {
      const double push = k * (r - d) / in->probe.su_per_m;  // [N] = [N/m] * [su] / [su/m]
      for (int i = 0; i < 3; ++i) out->force_n[i] = push * p[i] / d;
    }
    return SB_OK;
  }
  int32_t frame(const SbFrameInput* in) noexcept override { return in ? SB_OK : SB_ERR_INVALID_ARGUMENT; }

 private:
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_MODE, "@NAME@", "@NAME@", "0.1.0", "A ball to push against.",
                  sb::create_instance<Plugin>);
)";
}

const char* device_source() {
  return R"(// @NAME@: a device plugin. Your hardware goes in open(), read_state() and write_force():
// here a hand that circles the workspace centre and renders no force.
#include <atomic>
#include <cmath>

#include <shadowbench/shadowbench.h>

namespace {

class Plugin final : public sb::IDevice {
 public:
  explicit Plugin(sb::IHost* host) : params_({sb::param_double("radius_m", "Circle radius", 0.0, 0.1, 0.03, "m")}) {
    (void)host;
  }

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t capabilities(SbDeviceCaps* caps) noexcept override {
    if (!caps) return SB_ERR_INVALID_ARGUMENT;
    if (caps->struct_size < sizeof(SbDeviceCaps)) return SB_ERR_SIZE;
    SbDeviceCaps c{};
    c.struct_size = sizeof c;
    c.dof_in = 3;
    c.workspace_min_m[0] = c.workspace_min_m[1] = c.workspace_min_m[2] = -0.1;
    c.workspace_max_m[0] = c.workspace_max_m[1] = c.workspace_max_m[2] = 0.1;
    c.servo_rate_hz = 1000;
    *caps = c;
    return SB_OK;
  }
  int32_t open() noexcept override {
    open_ = true;
    return SB_OK;
  }
  void close() noexcept override { open_ = false; }
  void set_output_enabled(uint32_t) noexcept override {}

  int32_t read_state(double t_s, SbDeviceState* out) noexcept override {
    if (!out) return SB_ERR_INVALID_ARGUMENT;
    if (out->struct_size < sizeof(SbDeviceState)) return SB_ERR_SIZE;
    if (!open_) return SB_ERR_STATE;
    const double r = params_.value(0), w = 2 * M_PI * 0.25;
    SbDeviceState s{};
    s.struct_size = sizeof s;
    s.flags = SB_STATE_VALID;
    s.t_s = t_s;
    s.position_m[0] = r * std::cos(w * t_s);
    s.position_m[1] = r * std::sin(w * t_s);
    s.velocity_m_per_s[0] = -r * w * std::sin(w * t_s);
    s.velocity_m_per_s[1] = r * w * std::cos(w * t_s);
    s.heat = -1;
    *out = s;
    return SB_OK;
  }
  int32_t write_force(const SbForce* f) noexcept override {
    if (!f) return SB_ERR_INVALID_ARGUMENT;
    if (f->struct_size < sizeof(SbForce)) return SB_ERR_SIZE;
    return open_ ? SB_OK : SB_ERR_STATE;
  }
  int32_t start_servo(sb::IServoCallback*) noexcept override { return SB_ERR_UNSUPPORTED; }
  void stop_servo() noexcept override {}

 private:
  sb::ParamTable params_;
  std::atomic<bool> open_{false};
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_DEVICE, "@NAME@", "@NAME@", "0.1.0", "A hand that circles; no force.",
                  sb::create_instance<Plugin>);
)";
}

const char* sonifier_source() {
  return R"(// @NAME@: a sonifier plugin. Your sound goes in on_event() and update(): here a tone
// whose pitch follows the 4D depth w under the probe, heard while in contact.
#include <shadowbench/shadowbench.h>

namespace {

class Plugin final : public sb::ISonifier {
 public:
  explicit Plugin(sb::IHost* host)
      : host_(host), params_({sb::param_double("gain", "Gain", 0.0, 1.0, 0.2),
                              sb::param_double("base_hz", "Base pitch", 50.0, 2000.0, 220.0, "Hz")}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t activate() noexcept override {
    audio_ = static_cast<sb::IAudio*>(host_->query_service(SB_SERVICE_AUDIO));
    if (!audio_) {
      host_->log(SB_LOG_ERROR, "no audio service");
      return SB_ERR_UNSUPPORTED;
    }
    return audio_->create_tone(SB_WAVE_SINE, params_.value(1), 0.0, &tone_);
  }
  void deactivate() noexcept override {
    if (audio_ && tone_) audio_->destroy_tone(tone_);
    tone_ = 0;
  }
  int32_t on_event(const SbEvent* e) noexcept override {
    if (!e) return SB_ERR_INVALID_ARGUMENT;
    return e->struct_size < sizeof(SbEvent) ? SB_ERR_SIZE : SB_OK;
  }
  int32_t update(const SbSonifyInput* in) noexcept override {
    if (!in) return SB_ERR_INVALID_ARGUMENT;
    if (in->struct_size < sizeof(SbSonifyInput)) return SB_ERR_SIZE;
    const double span = in->depth_max - in->depth_min;
    const double x = span > 0 ? (in->depth_w - in->depth_min) / span : 0.5;  // 0 far .. 1 near
    const double gain = in->in_contact ? params_.value(0) : 0.0;
    return audio_->set_tone(tone_, params_.value(1) * (1.0 + x), gain);
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
  sb::IAudio* audio_ = nullptr;
  uint32_t tone_ = 0;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_SONIFIER, "@NAME@", "@NAME@", "0.1.0", "A tone that follows depth.",
                  sb::create_instance<Plugin>);
)";
}

bool valid_name(const std::string& n) {
  if (n.empty() || n.size() > 64) return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

}  // namespace

std::string plugin_template_source(const std::string& kind, const std::string& name) {
  const char* t = kind == "object" ? object_source() : kind == "mode" ? mode_source()
                : kind == "device" ? device_source() : kind == "sonifier" ? sonifier_source() : nullptr;
  if (!t) return "";
  std::string s = t;
  replace_all(&s, "@NAME@", name);
  return s;
}

std::string plugin_template_cmake(const std::string& name) {
  std::string s = R"(cmake_minimum_required(VERSION 3.25)
project(@NAME@ LANGUAGES CXX)
# The installed workbench: cmake -DCMAKE_PREFIX_PATH=<its install prefix> if not in /usr/local.
find_package(Shadowbench 0.1 REQUIRED)
shadowbench_add_plugin(@NAME@ SOURCES @NAME@.cpp)
)";
  replace_all(&s, "@NAME@", name);
  return s;
}

int write_plugin_folder(const std::string& kind, const std::string& name, const std::string& dir) {
  const std::string source = plugin_template_source(kind, name);
  if (source.empty()) {
    std::fprintf(stderr, "shadowbench: --new-plugin: unknown kind '%s' (object, mode, device or sonifier)\n", kind.c_str());
    return 2;
  }
  if (!valid_name(name)) {
    std::fprintf(stderr, "shadowbench: --new-plugin: '%s' is not a plugin id: [a-z0-9_], 1 to 64 characters\n",
                 name.c_str());
    return 2;
  }
  const fs::path folder = fs::path(dir) / name;
  std::error_code ec;
  if (fs::exists(folder, ec)) {
    std::fprintf(stderr, "shadowbench: --new-plugin: %s already exists; nothing written\n", folder.string().c_str());
    return 1;
  }
  fs::create_directories(folder, ec);
  if (ec) {
    std::fprintf(stderr, "shadowbench: --new-plugin: cannot create %s: %s\n", folder.string().c_str(), ec.message().c_str());
    return 1;
  }
  const std::string readme = "# " + name + "\n\nA Shadowbench " + kind + " plugin.\n\n" +
                             "    cmake -S . -B build -DCMAKE_PREFIX_PATH=<shadowbench install prefix>\n"
                             "    cmake --build build\n"
                             "    shadowbench --plugin-dir build/plugins --describe " + name + "\n"
                             "    shadowbench --validate-plugin build/plugins/" + name + ".so\n";
  const std::pair<std::string, std::string> files[] = {
      {"CMakeLists.txt", plugin_template_cmake(name)}, {name + ".cpp", source}, {"README.md", readme}};
  for (const auto& [file, text] : files) {
    std::ofstream out(folder / file, std::ios::binary);
    out << text;
    if (!out.flush()) {
      std::fprintf(stderr, "shadowbench: --new-plugin: cannot write %s\n", (folder / file).string().c_str());
      return 1;
    }
  }
  std::printf("Wrote %s/ (%s plugin '%s'). Build it with:\n  cmake -S %s -B %s/build && cmake --build %s/build\n",
              folder.string().c_str(), kind.c_str(), name.c_str(), folder.string().c_str(), folder.string().c_str(),
              folder.string().c_str());
  return 0;
}

}  // namespace sb::app
