// Test helpers: load a built plugin .so through its descriptor (no host loader), a small
// IHost that keeps log lines, and a lockstep rig around ServoLoop + the simulated device.
#pragma once

#include <dlfcn.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <shadowbench/shadowbench.h>

#include "core/shadow_frame.h"
#include "haptics/servo_loop.h"
#include "simulated_record.h"

namespace sb::test {

// [main] Logs go into lines; plugins here log only from main.
class TestHost final : public IHost {
 public:
  void log(int32_t level, const char* message) noexcept override {
    try {
      lines.push_back(std::to_string(level) + " " + (message ? message : ""));
    } catch (...) {
    }
  }
  const char* assets_dir() noexcept override { return "/nonexistent"; }
  void* query_service(const char*) noexcept override { return nullptr; }
  bool logged(const std::string& part) const {
    for (const auto& l : lines)
      if (l.find(part) != std::string::npos) return true;
    return false;
  }
  std::vector<std::string> lines;
};

// [main] The descriptor of a plugin library, checked like the host would; never unloaded.
inline const SbPluginDescriptor* load_descriptor(const char* path) {
  void* h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    ADD_FAILURE() << "dlopen " << path << ": " << dlerror();
    return nullptr;
  }
  auto* d = static_cast<const SbPluginDescriptor*>(dlsym(h, SB_ENTRY_SYMBOL_NAME));
  if (!d || d->struct_size < SB_PLUGIN_DESCRIPTOR_MIN_SIZE || d->magic != SB_PLUGIN_MAGIC ||
      d->abi_major != SB_ABI_MAJOR || !d->create) {
    ADD_FAILURE() << path << ": no valid descriptor";
    return nullptr;
  }
  return d;
}

template <class T>
T* create_instance(const char* path, IHost* host, uint32_t kind) {
  const SbPluginDescriptor* d = load_descriptor(path);
  if (!d) return nullptr;
  EXPECT_EQ(d->kind, kind) << path;
  return static_cast<T*>(d->create(host));
}

inline bool set_param(IParameters* p, const char* id, double v) {
  SbParamInfo info{};
  for (uint32_t i = 0; i < p->count(); ++i) {
    info.struct_size = sizeof info;
    if (p->info(i, &info) == SB_OK && std::strcmp(info.id, id) == 0) return p->set(i, v) == SB_OK;
  }
  ADD_FAILURE() << "no parameter " << id;
  return false;
}

inline bool set_string_param(IParameters* p, const char* id, const char* v) {
  SbParamInfo info{};
  for (uint32_t i = 0; i < p->count(); ++i) {
    info.struct_size = sizeof info;
    if (p->info(i, &info) == SB_OK && std::strcmp(info.id, id) == 0) return p->set_string(i, v) == SB_OK;
  }
  ADD_FAILURE() << "no parameter " << id;
  return false;
}

struct Sample {
  double t, f[3];
  double length() const { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]); }
};

// [main] Every force the simulated device recorded.
inline std::vector<Sample> recorded(IDevice* dev) {
  auto* rec = static_cast<ISimulatedRecord*>(dev->query_interface(SB_SIMULATED_RECORD_V1));
  std::vector<Sample> out;
  if (!rec) {
    ADD_FAILURE() << "no " SB_SIMULATED_RECORD_V1;
    return out;
  }
  for (uint64_t i = 0; i < rec->count(); ++i) {
    Sample s{};
    rec->at(i, &s.t, s.f);
    out.push_back(s);
  }
  return out;
}

// A simulated device (opened) and a lockstep servo loop, torn down in shutdown order.
struct Rig {
  TestHost host;
  core::ShadowFrameExchange frames;
  IDevice* device = nullptr;
  std::vector<IMode*> modes;  // created here, destroyed at the end
  std::unique_ptr<haptics::ServoLoop> loop;

  // The budget is huge by default so that a loaded machine never fakes an overrun; the
  // device is "still" unless setup says otherwise.
  static haptics::ServoConfig quiet_config() {
    haptics::ServoConfig cfg;
    cfg.tick_budget_us = 1e9;
    return cfg;
  }
  explicit Rig(const haptics::ServoConfig& cfg = quiet_config(),
               const std::function<void(IParameters*)>& setup = {}) {
    device = create_instance<IDevice>(SB_TEST_SIMULATED_SO, &host, SB_KIND_DEVICE);
    if (!device) return;
    set_param(device->parameters(), "figure", 4);
    if (setup) setup(device->parameters());
    EXPECT_EQ(device->open(), SB_OK);
    loop = std::make_unique<haptics::ServoLoop>(frames, cfg);
    EXPECT_EQ(loop->set_device(device), SB_OK);
  }
  IMode* mode(const char* so) {
    IMode* m = create_instance<IMode>(so, &host, SB_KIND_MODE);
    if (m) {
      EXPECT_EQ(m->activate(), SB_OK);
      modes.push_back(m);
    }
    return m;
  }
  ~Rig() {
    if (loop) loop->stop();  // zero, disable, stop
    loop.reset();
    for (IMode* m : modes) {
      m->deactivate();
      m->destroy();
    }
    if (device) {
      device->close();
      device->destroy();
    }
  }
};

// An in-process mode around a function, for behaviours no fixture has.
class FnMode final : public IMode {
 public:
  explicit FnMode(std::function<int32_t(const SbTickInput*, SbTickOutput*)> fn) : fn_(std::move(fn)) {}
  void destroy() noexcept override {}
  void* query_interface(const char*) noexcept override { return nullptr; }
  IParameters* parameters() noexcept override { return nullptr; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override { return fn_(in, out); }
  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }

 private:
  std::function<int32_t(const SbTickInput*, SbTickOutput*)> fn_;
};

}  // namespace sb::test
