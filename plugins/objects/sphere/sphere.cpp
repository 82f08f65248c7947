// sphere: a round 2-sphere in R^4, placed anywhere: radius, centre and a rotation by the
// six plane angles (applied XY, YZ, ZX, XW, YW, ZW, as host/core/so4.h). Embedded, closed,
// orientable, chi = 2. The grid is (u = longitude, v = colatitude) with welded poles.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { RES_U, RES_V, RADIUS, CX, CY, CZ, CW, RXY, RYZ, RZX, RXW, RYW, RZW };

class Sphere final : public sb::IObject {
 public:
  explicit Sphere(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Longitude steps", 3, 1024, 40, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Latitude steps", 2, 1024, 20, SB_PARAM_REBUILD),
                 sb::param_double("radius", "Radius", 1e-3, 100, 1, "su", SB_PARAM_REBUILD),
                 sb::param_double("centre_x", "Centre x", -100, 100, 0, "su", SB_PARAM_REBUILD),
                 sb::param_double("centre_y", "Centre y", -100, 100, 0, "su", SB_PARAM_REBUILD),
                 sb::param_double("centre_z", "Centre z", -100, 100, 0, "su", SB_PARAM_REBUILD),
                 sb::param_double("centre_w", "Centre w", -100, 100, 0, "su", SB_PARAM_REBUILD),
                 sb::param_double("rotate_xy", "Rotation in XY", -360, 360, 0, "deg", SB_PARAM_REBUILD),
                 sb::param_double("rotate_yz", "Rotation in YZ", -360, 360, 0, "deg", SB_PARAM_REBUILD),
                 sb::param_double("rotate_zx", "Rotation in ZX", -360, 360, 0, "deg", SB_PARAM_REBUILD),
                 sb::param_double("rotate_xw", "Rotation in XW", -360, 360, 0, "deg", SB_PARAM_REBUILD),
                 sb::param_double("rotate_yw", "Rotation in YW", -360, 360, 0, "deg", SB_PARAM_REBUILD),
                 sb::param_double("rotate_zw", "Rotation in ZW", -360, 360, 0, "deg", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "sphere build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double r = params_.value(RADIUS);
      const sg::Vec4 c{params_.value(CX), params_.value(CY), params_.value(CZ), params_.value(CW)};
      const int planes[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
      double angle[6];
      for (int k = 0; k < 6; ++k) angle[k] = params_.value(RXY + k) * PI / 180;
      auto place = [&](sg::Vec4 p) {  // the rotation only (tangents), in so4.h's order
        for (int k = 0; k < 6; ++k) p = sg::rotate(p, planes[k][0], planes[k][1], angle[k]);
        return p;
      };
      // Outward normal = T_u x T_v in the sphere's 3-space: counter-clockwise (u,v)
      // triangles face outwards.
      auto f = [&](double u, double v) {
        sg::Sample s;
        const double su = std::sin(u), cu = std::cos(u), sv = std::sin(v), cv = std::cos(v);
        s.p = sg::add(c, place({r * sv * cu, r * sv * su, -r * cv, 0}));
        s.du = place({-r * sv * su, r * sv * cu, 0, 0});
        s.dv = place({r * cv * cu, r * cv * su, r * sv, 0});
        return s;
      };
      sg::GridSpec g;
      g.nu = nu;
      g.nv = nv;
      g.u1 = 2 * PI;
      g.v1 = PI;
      g.identify = sg::sphere_rule(nu, nv);
      g.pole_v0 = g.pole_v1 = true;
      sg::Mesh m;
      sg::build_grid(g, f, &m);
      const SbSurface s = m.surface("sphere", SB_SURFACE_WRAP_U | SB_SURFACE_CLOSED | SB_SURFACE_ORIENTABLE |
                                                  SB_SURFACE_EMBEDDED, 2);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "sphere", "Sphere S^2 in R^4", "1.0.0",
                  "A round 2-sphere in R^4 with any centre, radius and rotation.", sb::create_instance<Sphere>);
