// flat_torus: the Clifford torus x(u,v) = (a cos u, a sin u, b cos v, b sin v) in R^4
// (thesis 6.2.3.3). Flat, embedded, and its 3D shadow self-intersects in most views.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "sb_math.h"
#include "surface_grid.h"

namespace {

using sb::math::TAU;

enum Param : uint32_t { RES_U, RES_V, RADIUS_U, RADIUS_V };

class FlatTorus final : public sb::IObject {
 public:
  explicit FlatTorus(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Resolution in u", 3, 1024, 30, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Resolution in v", 3, 1024, 30, SB_PARAM_REBUILD),
                 sb::param_double("radius_u", "Radius of the (x,y) circle", 0.01, 100, 1, "su", SB_PARAM_REBUILD),
                 sb::param_double("radius_v", "Radius of the (z,w) circle", 0.01, 100, 1, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "flat_torus build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double a = params_.value(RADIUS_U), b = params_.value(RADIUS_V);
      sg::Mesh m;
      m.pos.reserve(size_t(nu) * nv * 4);
      // The grid wraps in both directions, so vertex (i, j) is shared, never duplicated:
      // the mesh is closed and manifold with Euler characteristic 0.
      for (uint32_t j = 0; j < nv; ++j) {
        const double v = TAU * j / nv;
        for (uint32_t i = 0; i < nu; ++i) {
          const double u = TAU * i / nu;
          m.pos.insert(m.pos.end(), {a * std::cos(u), a * std::sin(u), b * std::cos(v), b * std::sin(v)});
          m.uv.insert(m.uv.end(), {u, v});
          m.tu.insert(m.tu.end(), {-a * std::sin(u), a * std::cos(u), 0.0, 0.0});
          m.tv.insert(m.tv.end(), {0.0, 0.0, -b * std::sin(v), b * std::cos(v)});
        }
      }
      m.tri.reserve(size_t(nu) * nv * 6);
      auto at = [&](uint32_t i, uint32_t j) { return (j % nv) * nu + (i % nu); };
      for (uint32_t j = 0; j < nv; ++j) {
        for (uint32_t i = 0; i < nu; ++i) {
          m.tri.insert(m.tri.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
          m.tri.insert(m.tri.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
      }
      m.grid_u = nu;
      m.grid_v = nv;
      const SbSurface s = m.surface("Clifford torus", SB_SURFACE_WRAP_U | SB_SURFACE_WRAP_V | SB_SURFACE_CLOSED |
                                                          SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED, 0);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "flat_torus", "Flat (Clifford) torus", "1.0.0",
                  "The Clifford torus (cos u, sin u, cos v, sin v) in R^4.", sb::create_instance<FlatTorus>);
