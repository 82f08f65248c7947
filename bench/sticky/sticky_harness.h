// What the sticky and edit benchmarks share: the shipped plugins, objects built from
// parameters, a walk over a surface's shadow, the scripted probe that follows it, and the
// simulated device held still.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <shadowbench/mode_stats.h>
#include <shadowbench/shadowbench.h>

#include "core/shadow_index.h"
#include "core/so4.h"
#include "loader/instances.h"
#include "loader/plugin_registry.h"
#include "shadow_query_service.h"

namespace sb::bench {

struct Harness {
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;
  app::ShadowQueryService query;
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  Harness() {
    log.set_echo(false);
    registry.scan({SB_BENCH_PLUGIN_DIR});
    services.set(SB_SERVICE_SHADOW_QUERY, static_cast<sb::IShadowQuery*>(&query));
    services.set(SB_SERVICE_SHADOW_QUERY_V2, static_cast<sb::IShadowQuery2*>(&query));
  }
};
inline Harness& harness() {
  static Harness h;
  return h;
}

inline std::shared_ptr<const core::Surface> build(const std::string& id, const std::vector<std::pair<std::string, std::string>>& params) {
  std::string error;
  auto obj = harness().host.create_object(id, &error);
  if (!obj) { std::fprintf(stderr, "%s\n", error.c_str()); std::exit(1); }
  for (const auto& [k, v] : params)
    if (!loader::set_param_text(obj->get()->parameters(), k, v, &error)) { std::fprintf(stderr, "%s\n", error.c_str()); std::exit(1); }
  core::Geometry g;
  if (!loader::build_geometry(*obj, &g, &error) || g.surfaces.empty()) { std::fprintf(stderr, "%s\n", error.c_str()); std::exit(1); }
  return std::make_shared<const core::Surface>(std::move(g.surfaces[0]));
}

// A closed-ish random walk over the mesh: centroid to edge midpoint to the neighbour's
// centroid, `per_hop` probe samples per half hop, a small offset off the surface.
inline std::vector<glm::dvec3> surface_walk(const core::Surface& s, const core::View4& view, size_t hops, int per_hop, uint32_t seed) {
  const auto nb = core::triangle_adjacency(s);
  std::mt19937 rng(seed);
  std::vector<glm::dvec3> path;
  uint32_t f = uint32_t(rng() % s.triangles.size()), prev = UINT32_MAX;
  int heading = int(rng() % 3);
  auto centroid = [&](uint32_t t) {
    const auto& tri = s.triangles[t];
    return (s.positions[tri[0]] + s.positions[tri[1]] + s.positions[tri[2]]) / 3.0;
  };
  for (size_t h = 0; h < hops; ++h) {
    // Mostly keep going the same way across the mesh (a long path, not a jiggle).
    int e = (rng() % 4 == 0) ? int(rng() % 3) : heading;
    uint32_t g = nb[f][e];
    if (g == core::kNoNeighbor || g == prev) {
      for (int k = 0; k < 3; ++k) if (nb[f][k] != core::kNoNeighbor && nb[f][k] != prev) { g = nb[f][k]; e = k; break; }
    }
    if (g == core::kNoNeighbor) break;
    heading = e;
    const auto& tri = s.triangles[f];
    const glm::dvec4 mid = 0.5 * (s.positions[tri[e]] + s.positions[tri[(e + 1) % 3]]);
    const glm::dvec4 a = centroid(f), b = centroid(g);
    for (int i = 0; i < per_hop; ++i) path.push_back(core::project(view, a + (mid - a) * (double(i) / per_hop)).position);
    for (int i = 0; i < per_hop; ++i) path.push_back(core::project(view, mid + (b - mid) * (double(i) / per_hop)).position);
    prev = f;
    f = g;
  }
  for (auto& p : path) p += glm::dvec3(0.002, -0.001, 0.0015);
  return path;
}

// A benchmark's wrapper around a mode the benchmark activates itself: the inner mode's
// interfaces, no lifecycle or parameters of its own; the wrapper says what its tick adds.
class WrappedMode : public sb::IMode {
 public:
  explicit WrappedMode(sb::IMode* inner) : inner_(inner) {}
  void destroy() noexcept override {}
  void* query_interface(const char* id) noexcept override { return inner_->query_interface(id); }
  sb::IParameters* parameters() noexcept override { return nullptr; }
  int32_t activate() noexcept override { return SB_OK; }
  void deactivate() noexcept override {}
  int32_t frame(const SbFrameInput*) noexcept override { return SB_OK; }

 protected:
  ~WrappedMode() = default;  // as IMode's: never deleted through the base
  sb::IMode* inner_;
};

// Wraps the sticky mode: replaces the device probe with the scripted path, so the servo
// loop's whole chain runs while the probe is known to be on the surface.
class ScriptedProbe final : public WrappedMode {
 public:
  ScriptedProbe(sb::IMode* inner, const std::vector<glm::dvec3>* path) : WrappedMode(inner), path_(path) {}
  int32_t tick(const SbTickInput* in, SbTickOutput* out) noexcept override {
    SbTickInput copy = *in;
    const size_t n = path_->size();
    const size_t i = k_ % (2 * n - 2 > 0 ? 2 * n - 2 : 1);
    const glm::dvec3& p = (*path_)[i < n ? i : 2 * n - 2 - i];  // there and back: continuous
    ++k_;
    copy.probe.position[0] = p.x, copy.probe.position[1] = p.y, copy.probe.position[2] = p.z;
    for (int j = 0; j < 3; ++j) copy.probe.velocity[j] = (copy.probe.position[j] - last_[j]) / 1e-3;
    last_[0] = p.x, last_[1] = p.y, last_[2] = p.z;
    return inner_->tick(&copy, out);
  }

 private:
  const std::vector<glm::dvec3>* path_;
  size_t k_ = 0;
  double last_[3] = {0, 0, 0};
};

inline sb::IDevice* make_device(std::unique_ptr<loader::DeviceInstance>* keep) {
  std::string error;
  *keep = harness().host.create_device("simulated", &error);
  if (!*keep) { std::fprintf(stderr, "%s\n", error.c_str()); return nullptr; }
  sb::IDevice* dev = (*keep)->get();
  loader::set_param_text(dev->parameters(), "record_capacity", "1000", &error);
  loader::set_param_text(dev->parameters(), "figure", "still", &error);
  if (dev->open() != SB_OK) return nullptr;
  return dev;
}

inline SbModeStats stats_of(sb::IMode* m) {
  SbModeStats st{};
  st.struct_size = sizeof st;
  if (auto* ms = static_cast<sb::IModeStats*>(m->query_interface(SB_INTERFACE_MODE_STATS))) ms->get_stats(&st);
  return st;
}

}  // namespace sb::bench
