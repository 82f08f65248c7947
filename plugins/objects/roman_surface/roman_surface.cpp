// roman_surface: Steiner's Roman surface lifted to R^4 (thesis Table 4.1: 1600 polygons).
//
// The Roman surface is the image of the sphere under (x,y,z) -> (yz, zx, xy), which is
// 2-to-1 onto RP^2 away from three double segments and six pinch points. Adding the
// fourth coordinate w = (x^2 - y^2)/2 separates every double point, so
//   F(x,y,z) = (yz, zx, xy, (x^2 - y^2)/2)
// is an EMBEDDING of RP^2 in R^4 (a linear image of the Veronese surface; e.g. Apery,
// "Models of the real projective plane", 1987): on z = 0 the pair (x^2 - y^2, 2xy) is
// (x + iy)^2, which fixes +-(x,y); on y = 0 or x = 0 two of the first three coordinates
// vanish and the third with w fixes the point; elsewhere (yz, zx, xy) alone does. Its
// 3D shadow in the identity view is the classic Roman surface, with its self-
// intersections; rotating in XW, YW, ZW shows other shadows of the same embedded RP^2.
// Closed, non-orientable (so never consistently oriented), chi = 1.
//
// Mesh: the upper hemisphere z >= 0, u = longitude, v = colatitude in [0, pi/2], with
// antipodal equator points welded; default 40 x 21: 1640 triangles.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { RES_U, RES_V, SCALE };

class RomanSurface final : public sb::IObject {
 public:
  explicit RomanSurface(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Longitude steps (even)", 4, 1024, 40, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps from the pole to the equator", 2, 512, 21, SB_PARAM_REBUILD),
                 sb::param_double("scale", "Scale", 0.01, 100, 2, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "roman_surface build", [&]() -> int32_t {
      const uint32_t nu = 2 * ((uint32_t(params_.value(RES_U)) + 1) / 2), nv = uint32_t(params_.value(RES_V));
      const double k = params_.value(SCALE);
      auto f = [&](double u, double v) {
        const double su = std::sin(u), cu = std::cos(u), sv = std::sin(v), cv = std::cos(v);
        const double x = sv * cu, y = sv * su, z = cv;
        // dF = J dp for F = (yz, zx, xy, (x^2 - y^2)/2).
        auto dF = [&](double dx, double dy, double dz) {
          return sg::Vec4{k * (z * dy + y * dz), k * (x * dz + z * dx), k * (y * dx + x * dy), k * (x * dx - y * dy)};
        };
        sg::Sample s;
        s.p = {k * y * z, k * z * x, k * x * y, k * 0.5 * (x * x - y * y)};
        s.du = dF(-sv * su, sv * cu, 0);
        s.dv = dF(cv * cu, cv * su, -sv);
        return s;
      };
      sg::Mesh m;
      sg::build_grid(sg::rp2_hemisphere_grid(nu, nv), f, &m);
      const SbSurface s = m.surface("Roman surface", SB_SURFACE_CLOSED | SB_SURFACE_EMBEDDED, 1);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "roman_surface", "Steiner's Roman surface", "1.0.0",
                  "RP^2 embedded in R^4 as (yz, zx, xy, (x^2-y^2)/2); its 3D shadow is Steiner's Roman surface.",
                  sb::create_instance<RomanSurface>);
