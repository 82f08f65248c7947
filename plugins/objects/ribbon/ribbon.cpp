// ribbon: an annulus in R^4, the circle of radius R in the (x, y) plane thickened along a
// direction that turns `twists` full turns in the (z, w) plane as it goes around:
//   (R cos u, R sin u, 0, 0) + v (0, 0, cos(n u), sin(n u)),  v in [-h, h].
// Embedded ((x, y) fixes u, then v), orientable, two boundary circles, chi = 0. The
// circular ribbons of the thesis' chains (5.3.3, 6.2.3.4). Grid nu by (nv + 1), u fastest,
// wrapping in u. Default 64 x 4: 512 triangles.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { RES_U, RES_V, RADIUS, WIDTH, TWISTS };

class Ribbon final : public sb::IObject {
 public:
  explicit Ribbon(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Steps around", 3, 8192, 64, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps across", 1, 127, 4, SB_PARAM_REBUILD),
                 sb::param_double("radius", "Radius R", 0.01, 100, 1, "su", SB_PARAM_REBUILD),
                 sb::param_double("width", "Width 2h", 0.001, 100, 0.4, "su", SB_PARAM_REBUILD),
                 sb::param_int("twists", "Full turns of the width in (z, w)", -16, 16, 1, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "ribbon build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double r = params_.value(RADIUS), h = 0.5 * params_.value(WIDTH), n = params_.value(TWISTS);
      auto f = [&](double u, double v) {
        const double cu = std::cos(u), su = std::sin(u), cn = std::cos(n * u), sn = std::sin(n * u);
        sg::Sample s;
        s.p = {r * cu, r * su, v * cn, v * sn};
        s.du = {-r * su, r * cu, -v * n * sn, v * n * cn};
        s.dv = {0, 0, cn, sn};
        return s;
      };
      sg::GridSpec g;
      g.nu = nu;
      g.nv = nv;
      g.u1 = 2 * PI;
      g.v0 = -h;
      g.v1 = h;
      g.identify = sg::wrap_u_rule(nu);
      sg::Mesh m;
      sg::build_grid(g, f, &m);
      m.grid_u = nu;
      m.grid_v = nv + 1;
      const SbSurface s = m.surface("ribbon", SB_SURFACE_WRAP_U | SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED, 0);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "ribbon", "Ribbon (annulus)", "1.0.0",
                  "A circular ribbon in R^4 whose width turns in the (z, w) plane.", sb::create_instance<Ribbon>);
