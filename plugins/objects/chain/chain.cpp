// chain: a 4D chain of alternating round 2-spheres and circular ribbons (thesis 5.3.3,
// 6.2.3.4, Figure 5.13), `links` parts in all: sphere 1, ribbon 1, sphere 2, ...
//
// In R^4 a 2-sphere and a circle can link (2 + 1 = 4 - 1). Sphere m is the unit sphere
// of the hyperplane w = 0 centred at (3m, 0, 0, 0). Ribbon m's core circle, of radius
// 1.25 about (3m + 1.5, 0, 0, 0) in the plane of e_x and cos(b) e_z + sin(b) e_w
// (b = +-60 degrees, alternating), meets w = 0 in two points only, (3m + 0.25, 0, 0, 0)
// inside sphere m's ball and (3m + 2.75, 0, 0, 0) inside sphere m + 1's ball, so it
// links both: it cannot be pulled off either without passing through it. The ribbon
// is the core thickened along e_y by +-0.2 (orthogonal to its plane). All parts are
// embedded and pairwise disjoint in R^4 (the ribbon is at |w| > 0 wherever its xyz-
// shadow crosses a sphere's shadow), while their 3D shadows pass through each other.
#include <cmath>
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { LINKS, SPHERE_RES, RIBBON_RES };

class Chain final : public sb::IObject {
 public:
  explicit Chain(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("links", "Number of parts (spheres and ribbons)", 1, 31, 5, SB_PARAM_REBUILD),
                 sb::param_int("resolution_sphere", "Sphere longitude steps", 4, 256, 24, SB_PARAM_REBUILD),
                 sb::param_int("resolution_ribbon", "Ribbon steps around", 8, 2048, 48, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "chain build", [&]() -> int32_t {
      const int parts = int(params_.value(LINKS));
      const uint32_t ns = uint32_t(params_.value(SPHERE_RES)), nr = uint32_t(params_.value(RIBBON_RES));
      constexpr double SPACING = 3, RING = 1.25, HALF_WIDTH = 0.2, TILT = PI / 3;
      for (int part = 0; part < parts; ++part) {
        const int m = part / 2;
        sg::Mesh mesh;
        sg::GridSpec g;
        uint32_t flags = SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED;
        int32_t euler = 2;
        std::string name;
        if (part % 2 == 0) {
          const double cx = SPACING * m;
          auto f = [cx](double u, double v) {
            const double su = std::sin(u), cu = std::cos(u), sv = std::sin(v), cv = std::cos(v);
            sg::Sample s;
            s.p = {cx + sv * cu, sv * su, -cv, 0};
            s.du = {-sv * su, sv * cu, 0, 0};
            s.dv = {cv * cu, cv * su, sv, 0};
            return s;
          };
          g.nu = ns;
          g.nv = std::max(2u, ns / 2);
          g.u1 = 2 * PI;
          g.v1 = PI;
          g.identify = sg::sphere_rule(g.nu, g.nv);
          g.pole_v0 = g.pole_v1 = true;
          sg::build_grid(g, f, &mesh);
          flags |= SB_SURFACE_WRAP_U | SB_SURFACE_CLOSED;
          name = "sphere " + std::to_string(m + 1);
        } else {
          const double cx = SPACING * m + SPACING / 2, b = (m % 2 == 0) ? TILT : -TILT;
          const sg::Vec4 ex{1, 0, 0, 0}, ep{0, 0, std::cos(b), std::sin(b)}, ey{0, 1, 0, 0};
          auto f = [&](double u, double v) {
            const double cu = std::cos(u), su = std::sin(u);
            sg::Sample s;
            s.p = sg::add(sg::add({cx, 0, 0, 0}, sg::add(sg::scale(ex, RING * cu), sg::scale(ep, RING * su))),
                          sg::scale(ey, v));
            s.du = sg::add(sg::scale(ex, -RING * su), sg::scale(ep, RING * cu));
            s.dv = ey;
            return s;
          };
          g.nu = nr;
          g.nv = 2;
          g.u1 = 2 * PI;
          g.v0 = -HALF_WIDTH;
          g.v1 = HALF_WIDTH;
          g.identify = sg::wrap_u_rule(nr);
          sg::build_grid(g, f, &mesh);
          mesh.grid_u = nr;
          mesh.grid_v = 3;
          flags |= SB_SURFACE_WRAP_U;
          euler = 0;
          name = "ribbon " + std::to_string(m + 1);
        }
        const SbSurface s = mesh.surface(name.c_str(), flags, euler);
        const int32_t rc = sink->add_surface(&s);
        if (rc != SB_OK) return rc;
      }
      return SB_OK;
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "chain", "4D chain of spheres and ribbons", "1.0.0",
                  "Alternating linked 2-spheres and ribbons in R^4 (thesis 5.3.3).", sb::create_instance<Chain>);
