// Shared by the render_knots tests and bench/crossings: the trefoil of the brief and the
// spun trefoil built through the plugin ABI (as tests/surfaces does).
#pragma once

#include <cmath>
#include <numbers>
#include <string>

#include <core/geometry.h>
#include <core/so4.h>
#include <loader/instances.h>
#include <loader/plugin_registry.h>

namespace sb::test {

// (sin t + 2 sin 2t, cos t - 2 cos 2t, -sin 3t), closed, n points.
inline core::Curve trefoil(int n) {
  core::Curve c;
  c.name = "trefoil";
  c.source_dim = 3;
  c.closed = true;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    c.positions.emplace_back(std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t),
                             -std::sin(3 * t), 0.0);
  }
  return c;
}

struct PluginHarness {
  loader::PluginRegistry registry;
  loader::HostLog log;
  loader::ServiceTable services;
  loader::PluginHost host{registry, log, services, "/nonexistent-assets"};
  explicit PluginHarness(const std::string& dir) {
    log.set_echo(false);
    registry.scan({dir});
  }
};

// The spun trefoil at resolution_u x resolution_v (0, 0: the plugin's defaults, 24 x 120,
// 5712 triangles). Empty surface with *error on failure.
inline core::Surface spun_trefoil(PluginHarness& h, int res_u, int res_v, std::string* error) {
  auto obj = h.host.create_object("spun_knot", error);
  if (!obj) return {};
  if (res_u > 0 && (!loader::set_param_text(obj->get()->parameters(), "resolution_u", std::to_string(res_u), error) ||
                    !loader::set_param_text(obj->get()->parameters(), "resolution_v", std::to_string(res_v), error)))
    return {};
  core::Geometry g;
  if (!loader::build_geometry(*obj, &g, error) || g.surfaces.empty()) return {};
  return g.surfaces[0];
}

// A generic 4D view of the spun trefoil and the sphere.
inline core::View4 generic_view() {
  core::View4 v;
  v.rotation = core::so4_from_angles({0.3, 0.2, 0.1, 0.5, 0.4, 0.3});
  return v;
}

// A generic view in which the spun trefoil's double curves lie on the visible outside of
// its shadow (in most views they are inside it, hidden by the outer sheets; found by a
// scan of 24).
inline core::View4 open_view() {
  core::View4 v;
  v.rotation = core::so4_from_angles({0.6, 1.4, 0.2, 1.3, -0.2, 2.1});
  return v;
}

}  // namespace sb::test
