// bench_render_modes: the frame time of each visual mode at 10k, 100k and 1M
// triangles on this machine's GL (llvmpipe under Xvfb), the host-code share of it, and
// the cost of exact transparency (depth peeling) against the plain render. The 4D view
// turns every frame (an XW step), as when a user rotates. Plain main, not Google
// Benchmark: a fixed, small number of frames keeps the run under a minute.
//   xvfb-run -a build/release/bin/bench_render_modes
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "render/screenshot.h"
#include "render/window.h"
#include "torus_fixture.h"

namespace {

using namespace sb;
constexpr int W = 320, H = 240;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

core::Curve torus_knot(int n) {  // a (3, 7) torus knot in R^4 (w = 0.3 sin)
  core::Curve c;
  c.closed = true;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    c.positions.push_back({(1 + 0.4 * std::cos(7 * t)) * std::cos(3 * t), (1 + 0.4 * std::cos(7 * t)) * std::sin(3 * t),
                           0.4 * std::sin(7 * t), 0.3 * std::sin(3 * t)});
  }
  return c;
}

struct Result {
  double frame_ms, host_ms;
};

Result run(render::Renderer& r, render::OffscreenTarget& target, const render::RenderOptions& o, int frames) {
  r.set_options(o);
  std::vector<double> total, host;
  for (int k = -1; k < frames; ++k) {  // frame -1 warms up (tube build, peel targets)
    core::View4 v;
    v.rotation = render::test::plane_rot(0, 3, 0.05 * k) * render::test::plane_rot(1, 2, 0.6);
    r.set_view(v);
    target.bind();
    const auto t0 = std::chrono::steady_clock::now();
    const render::FrameStats s = r.render(W, H);
    const double wall = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (k < 0) continue;
    total.push_back(wall);
    host.push_back(s.host_ms);
  }
  return {median(total), median(host)};
}

}  // namespace

int main() {
  render::WindowOptions wo;
  wo.width = W, wo.height = H, wo.visible = false, wo.vsync = false, wo.imgui = false;
  std::string error;
  auto window = render::Window::create(wo, &error);
  if (!window) {
    std::fprintf(stderr, "bench_render_modes: %s (run under xvfb-run -a)\n", error.c_str());
    return 1;
  }
  std::printf("bench_render_modes: %s, %dx%d, median of N frames, glFinish each frame\n", window->gl_renderer().c_str(), W, H);
  const char* modes[] = {"",         "depth_color",  "screen_door:t=0.5", "transparent:layers=4", "transparent",
                         "wireframe", "vertices",    "floor_shadow",      "tunnel",               "gizmo",
                         "anaglyph", "probe_trail",  "tube"};
  std::printf("%-22s %10s %12s %10s %8s\n", "mode", "triangles", "frame_ms", "host_ms", "host%");
  for (int tris : {10000, 100000, 1000000}) {
    const auto n = static_cast<uint32_t>(std::lround(std::sqrt(tris / 2.0)));
    const int frames = tris >= 1000000 ? 2 : tris >= 100000 ? 3 : 6;
    render::OffscreenTarget target;
    if (!target.create(W, H, &error)) return std::fprintf(stderr, "%s\n", error.c_str()), 1;
    render::Renderer r;
    if (!r.init(&error)) return std::fprintf(stderr, "%s\n", error.c_str()), 1;
    render::RenderSettings rs;
    rs.sync = true;
    r.set_settings(rs);
    r.set_probe({0.0, 0.0, -0.5}, true);
    for (int k = 0; k < 600; ++k) r.add_probe_sample({std::cos(k * 0.01), std::sin(k * 0.02), 0.5}, std::sin(k * 0.03));
    const render::ItemHandle torus = r.add_surface(render::test::clifford_torus(n, n));
    double plain_ms = 0;
    for (const char* m : modes) {
      render::RenderOptions o;
      std::string text = m;
      if (!render::parse_render_options(text, &o, &error)) return std::fprintf(stderr, "%s\n", error.c_str()), 1;
      int shown = int(2 * n * n);
      render::ItemHandle knot = 0;
      if (o.tube.on) {  // tubes are for curves: a knot whose tube has about `tris` triangles
        r.set_style(torus, {glm::vec4(1), false, 2.0f});
        knot = r.add_curve(torus_knot(std::max(16, tris / (2 * o.tube.sides))));
        shown = (tris / (2 * o.tube.sides)) * 2 * o.tube.sides;
      }
      const Result res = run(r, target, o, frames);
      if (text.empty()) plain_ms = res.frame_ms;
      std::printf("%-22s %10d %12.2f %10.3f %7.1f%%", text.empty() ? "plain" : m, shown, res.frame_ms, res.host_ms,
                  100.0 * res.host_ms / std::max(1e-9, res.frame_ms));
      if (o.transparent.on) std::printf("   x%.2f plain", res.frame_ms / std::max(1e-9, plain_ms));
      std::printf("\n");
      std::fflush(stdout);
      if (knot) {
        r.remove(knot);
        r.set_style(torus, {});
      }
    }
  }
  return 0;
}
