// veronese_rp2: the Veronese surface, RP^2 embedded in R^5 (and in S^4), projected to R^4.
//
// V(x,y,z) = (r3 yz, r3 zx, r3 xy, (r3/2)(x^2 - y^2), (x^2 + y^2 - 2z^2)/2), r3 = sqrt 3,
// maps the unit sphere 2-to-1 onto a surface in the unit sphere S^4 of R^5 (the
// Veronese minimal surface). We keep the first three coordinates and, as the fourth,
// cos(a) V4 + sin(a) V5. Where the first three agree (the Roman surface's double
// segments on z = 0, y = 0, x = 0) the fourth separates the two points, and it also
// lifts the six pinch points, exactly when cos a != 0 and tan a != +-1/sqrt 3; so the
// projection is an EMBEDDING except at a = +-30 and +-90 degrees (the flag says so).
// Closed, non-orientable, chi = 1. Same hemisphere mesh as roman_surface.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { RES_U, RES_V, MIX, SCALE };

class Veronese final : public sb::IObject {
 public:
  explicit Veronese(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Longitude steps (even)", 4, 1024, 40, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps from the pole to the equator", 2, 512, 21, SB_PARAM_REBUILD),
                 sb::param_double("mix", "Angle between V4 and V5 in the 4th axis", -89, 89, 10, "deg",
                                  SB_PARAM_REBUILD),
                 sb::param_double("scale", "Scale", 0.01, 100, 1.5, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "veronese_rp2 build", [&]() -> int32_t {
      const uint32_t nu = 2 * ((uint32_t(params_.value(RES_U)) + 1) / 2), nv = uint32_t(params_.value(RES_V));
      const double k = params_.value(SCALE), a_deg = params_.value(MIX), a = a_deg * PI / 180;
      const double r3 = std::sqrt(3.0), ca = std::cos(a), sa = std::sin(a);
      auto f = [&](double u, double v) {
        const double su = std::sin(u), cu = std::cos(u), sv = std::sin(v), cv = std::cos(v);
        const double x = sv * cu, y = sv * su, z = cv;
        auto dV = [&](double dx, double dy, double dz) {
          const double d4 = r3 * (x * dx - y * dy), d5 = x * dx + y * dy - 2 * z * dz;
          return sg::Vec4{k * r3 * (z * dy + y * dz), k * r3 * (x * dz + z * dx), k * r3 * (y * dx + x * dy),
                          k * (ca * d4 + sa * d5)};
        };
        sg::Sample s;
        const double v4 = 0.5 * r3 * (x * x - y * y), v5 = 0.5 * (x * x + y * y - 2 * z * z);
        s.p = {k * r3 * y * z, k * r3 * z * x, k * r3 * x * y, k * (ca * v4 + sa * v5)};
        s.du = dV(-sv * su, sv * cu, 0);
        s.dv = dV(cv * cu, cv * su, -sv);
        return s;
      };
      sg::Mesh m;
      sg::build_grid(sg::rp2_hemisphere_grid(nu, nv), f, &m);
      const bool embedded = std::abs(std::abs(a_deg) - 30) > 1;  // |a| <= 89 by range
      const SbSurface s = m.surface("Veronese RP^2", SB_SURFACE_CLOSED | (embedded ? SB_SURFACE_EMBEDDED : 0u), 1);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "veronese_rp2", "Veronese RP^2", "1.0.0",
                  "The Veronese surface in S^4 of R^5, projected to R^4: an embedded real projective plane.", sb::create_instance<Veronese>);
