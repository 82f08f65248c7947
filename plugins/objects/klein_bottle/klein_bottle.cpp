// klein_bottle: the Klein bottle embedded in R^4,
//   ((R + r cos v) cos u, (R + r cos v) sin u, r sin v cos(u/2), r sin v sin(u/2)),
// u, v in [0, 2 pi): a tube about the circle of radius R whose cross-section circle turns
// half-way round in the (z, w) plane as u goes once around, so (u + 2 pi, v) and (u, -v)
// are the same point. Embedded: (x, y) fixes u mod 2 pi and R + r cos v; then the (z, w)
// pair fixes r sin v. Closed, non-orientable, chi = 0.
//
// Mesh: a nu by nv grid (u fastest) wrapping in v; in u it closes with the flip
// (nu, j) ~ (0, nv - j), so only SB_SURFACE_WRAP_V is set. Default 40 x 20: 1600 triangles.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;

enum Param : uint32_t { RES_U, RES_V, RADIUS, TUBE };

class KleinBottle final : public sb::IObject {
 public:
  explicit KleinBottle(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Steps around the core circle", 3, 1024, 40, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps around the tube", 3, 1024, 20, SB_PARAM_REBUILD),
                 sb::param_double("radius", "Core circle radius R", 0.01, 100, 1.5, "su", SB_PARAM_REBUILD),
                 sb::param_double("tube_radius", "Tube radius r (< R)", 0.01, 100, 0.6, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "klein_bottle build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double big = params_.value(RADIUS), r = params_.value(TUBE);
      if (!(r < big)) {
        host_->log(SB_LOG_ERROR, "klein_bottle: tube_radius must be below radius, or the tube meets the axis");
        return SB_ERR_INVALID_ARGUMENT;
      }
      auto f = [&](double u, double v) {
        const double su = std::sin(u), cu = std::cos(u), sv = std::sin(v), cv = std::cos(v);
        const double sh = std::sin(u / 2), ch = std::cos(u / 2), a = big + r * cv;
        sg::Sample s;
        s.p = {a * cu, a * su, r * sv * ch, r * sv * sh};
        s.du = {-a * su, a * cu, -0.5 * r * sv * sh, 0.5 * r * sv * ch};
        s.dv = {-r * sv * cu, -r * sv * su, r * cv * ch, r * cv * sh};
        return s;
      };
      sg::GridSpec g;
      g.nu = nu;
      g.nv = nv;
      g.u1 = 2 * PI;
      g.v1 = 2 * PI;
      g.identify = sg::klein_rule(nu, nv);
      sg::Mesh m;
      sg::build_grid(g, f, &m);
      m.grid_u = nu;
      m.grid_v = nv;
      const SbSurface s = m.surface("Klein bottle", SB_SURFACE_WRAP_V | SB_SURFACE_CLOSED | SB_SURFACE_EMBEDDED, 0);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "klein_bottle", "Klein bottle in R^4", "1.0.0",
                  "The Klein bottle embedded in R^4: a tube whose cross-section turns half-way in (z, w).", sb::create_instance<KleinBottle>);
